//! Load: the `nosecap node` binary under `booster_state` at 10 kHz and separation commands in
//! bursts, for a bounded soak (`NOSECAP_SOAK_S` seconds, default 15; `.ci/hardening.sh` runs
//! 90). Checked:
//! - every command id sent gets exactly one final status (CLEARED or CONTACT when it ran,
//!   REJECTED "busy" when a separation was running): nothing missed, nothing answered twice;
//! - a repeated id is ignored (no second final status);
//! - every accepted run's final status is finite;
//! - the node's resident memory (VmRSS, sampled from /proc every second) is flat: the mean of
//!   the last quarter of the samples exceeds the mean of the second quarter by less than 1 MiB
//!   (4 MiB in runs shorter than 60 s, which end within the first seconds' warm-up);
//! - the node exits 0 on SIGTERM and logged no panic.
//!
//! Printed (with `--nocapture`): messages sent, commands, outcomes, RSS samples, node CPU time.
//! The figures are quoted in docs/hardening.md; no timing is asserted.

use crate::support::dds::*;
use crate::support::process::*;
use nosecap::msgs::nosecap_msgs::ClearanceStatus;
use std::collections::BTreeMap;
use std::io::Read as _;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn soak_seconds() -> u64 {
    std::env::var("NOSECAP_SOAK_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn booster_state_at_10_khz_and_command_bursts() {
    require_netns();
    let secs = soak_seconds();
    let domain = domain();
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("node.log");
    let mut node = spawn_node(domain, &["-p", "time_scale:=1.0"], &log);
    let pid = node.id();

    let mut peer = Peer::new(domain, "soak");
    let Io {
        booster,
        commands,
        status,
    } = peer.io().await;

    let stop = Arc::new(AtomicBool::new(false));
    // Statuses, read on a thread of their own.
    let statuses: Arc<Mutex<Vec<ClearanceStatus>>> = Arc::default();
    let reader = {
        let (stop, statuses) = (stop.clone(), statuses.clone());
        std::thread::spawn(move || {
            let mut quiet_since = None;
            loop {
                match status.take() {
                    Ok(Some((m, _))) => {
                        statuses.lock().unwrap().push(m);
                        quiet_since = None;
                    }
                    _ => {
                        if stop.load(Ordering::Relaxed) {
                            let q = *quiet_since.get_or_insert_with(Instant::now);
                            if q.elapsed() > Duration::from_secs(3) {
                                return;
                            }
                        }
                        std::thread::sleep(Duration::from_micros(200));
                    }
                }
            }
        })
    };
    // booster_state at 10 kHz: 10 samples every millisecond, on schedule (no drift).
    let sent_booster = Arc::new(AtomicU64::new(0));
    let booster_rate = Arc::new(AtomicU64::new(0));
    let booster_thread = {
        let (stop, sent, rate_bits) = (stop.clone(), sent_booster.clone(), booster_rate.clone());
        std::thread::spawn(move || {
            let t0 = Instant::now();
            let mut k: u64 = 0;
            let mut b = run0464_booster();
            while !stop.load(Ordering::Relaxed) {
                for _ in 0..10 {
                    k += 1;
                    // A slowly varying state, as an upstream simulation publishes.
                    b.header.stamp =
                        nosecap::msgs::builtin_interfaces::Time::from_nanos((k * 100_000) as i64);
                    b.pitch_rate = 1e-3 * ((k % 1000) as f64 / 1000.0);
                    let _ = booster.publish(b.clone());
                }
                sent.store(k, Ordering::Relaxed);
                rate_bits.store(
                    (k as f64 / t0.elapsed().as_secs_f64()).to_bits(),
                    Ordering::Relaxed,
                );
                let due = t0 + Duration::from_micros(k * 100);
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
        })
    };

    // Let the booster state reach the node before the first command.
    tokio::time::sleep(Duration::from_millis(300)).await;
    // Commands in bursts of 1..=6 every 0.4 s (a run takes 0.16 s in real time), with now and
    // then a repeat of an id already sent.
    let t0 = Instant::now();
    let mut next_id: u32 = 1;
    let mut sent_ids: Vec<u32> = Vec::new();
    let mut repeats = 0u32;
    let mut rss: Vec<u64> = Vec::new();
    let mut last_sample = Instant::now() - Duration::from_secs(1);
    let mut burst = 0u32;
    while t0.elapsed() < Duration::from_secs(secs) {
        burst += 1;
        let n = 1 + (burst * 7) % 6;
        for _ in 0..n {
            let free = next_id % 2 == 1;
            commands.publish(run0464_command(next_id, free)).unwrap();
            sent_ids.push(next_id);
            next_id += 1;
        }
        if burst.is_multiple_of(5) {
            commands
                .publish(run0464_command(sent_ids[sent_ids.len() / 2], true))
                .unwrap();
            repeats += 1;
        }
        if last_sample.elapsed() >= Duration::from_secs(1) {
            last_sample = Instant::now();
            if let Some(r) = rss_kib(pid) {
                rss.push(r);
            }
        }
        tokio::time::sleep(Duration::from_millis(400)).await;
    }
    // Let the last run finish.
    tokio::time::sleep(Duration::from_millis(500)).await;
    stop.store(true, Ordering::Relaxed);
    booster_thread.join().unwrap();
    reader.join().unwrap();
    let cpu = cpu_s(pid);
    let code = terminate(&mut node);
    let mut text = String::new();
    std::fs::File::open(&log)
        .unwrap()
        .read_to_string(&mut text)
        .unwrap();

    // Every id: exactly one final status.
    let statuses = statuses.lock().unwrap();
    let mut finals: BTreeMap<u32, Vec<&ClearanceStatus>> = BTreeMap::new();
    let mut separating: BTreeMap<u32, u32> = BTreeMap::new();
    for s in statuses.iter() {
        match s.phase {
            ClearanceStatus::CLEARED | ClearanceStatus::CONTACT | ClearanceStatus::REJECTED => {
                finals.entry(s.command_id).or_default().push(s)
            }
            ClearanceStatus::SEPARATING => *separating.entry(s.command_id).or_default() += 1,
            _ => {}
        }
    }
    let missed: Vec<u32> = sent_ids
        .iter()
        .copied()
        .filter(|id| !finals.contains_key(id))
        .collect();
    let twice: Vec<u32> = finals
        .iter()
        .filter(|(_, v)| v.len() > 1)
        .map(|(k, _)| *k)
        .collect();
    let unknown: Vec<u32> = finals
        .keys()
        .copied()
        .filter(|id| !sent_ids.contains(id))
        .collect();
    let (mut ran, mut busy, mut other) = (0, 0, Vec::new());
    for v in finals.values() {
        let s = v[0];
        match s.phase {
            ClearanceStatus::REJECTED if s.detail.starts_with("busy") => busy += 1,
            ClearanceStatus::REJECTED => other.push(s.detail.clone()),
            _ => {
                ran += 1;
                assert!(
                    s.elapsed.is_finite() && s.min_clearance.is_finite() && s.clearance.is_finite(),
                    "{s:?}"
                );
            }
        }
    }
    let per_run: Vec<u32> = separating.values().copied().collect();
    let q = rss.len() / 4;
    let mean = |s: &[u64]| s.iter().sum::<u64>() as f64 / s.len().max(1) as f64;
    let (second, last) = (mean(&rss[q..2 * q]), mean(&rss[rss.len() - q..]));
    println!(
        "soak {secs} s: {} booster_state sent ({:.0} Hz), {} commands in {burst} bursts + {repeats} \
         repeats; {ran} ran (CLEARED/CONTACT), {busy} REJECTED busy, {} other; missed {}, \
         answered twice {}; SEPARATING statuses per run min {} max {}; node RSS KiB first {} \
         second-quarter mean {second:.0} last-quarter mean {last:.0} max {}; node CPU {:.1} s \
         ({:.0} % of one core)",
        sent_booster.load(Ordering::Relaxed),
        f64::from_bits(booster_rate.load(Ordering::Relaxed)),
        sent_ids.len(),
        other.len(),
        missed.len(),
        twice.len(),
        per_run.iter().min().unwrap_or(&0),
        per_run.iter().max().unwrap_or(&0),
        rss.first().unwrap_or(&0),
        rss.iter().max().unwrap_or(&0),
        cpu.unwrap_or(f64::NAN),
        100.0 * cpu.unwrap_or(f64::NAN) / t0.elapsed().as_secs_f64(),
    );
    println!("RSS samples (KiB): {rss:?}");
    assert!(missed.is_empty(), "commands never answered: {missed:?}");
    assert!(twice.is_empty(), "commands answered twice: {twice:?}");
    assert!(unknown.is_empty(), "answers to ids never sent: {unknown:?}");
    assert!(other.is_empty(), "unexpected rejections: {other:?}");
    assert!(ran >= 2 && busy >= 1, "ran {ran}, busy {busy}");
    assert!(
        text.matches("this id was already handled").count() == repeats as usize,
        "repeats logged: {} of {repeats}",
        text.matches("this id was already handled").count()
    );
    assert!(rss.len() >= 8, "{} RSS samples", rss.len());
    let allowed_kib = if secs >= 60 { 1024.0 } else { 4096.0 };
    assert!(
        last - second < allowed_kib,
        "node memory grew from {second:.0} KiB to {last:.0} KiB: {rss:?}"
    );
    assert!(!text.contains("panicked"), "{text}");
    assert_eq!(code, Some(0), "the node's exit on SIGTERM; log:\n{text}");
}
