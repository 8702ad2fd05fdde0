//! Real-time pacing of the node's loop (`ros::driver::Driver`, `Timer::Precise`) at
//! `time_scale` 1: 200 runs of run 0464 (the sled, 41 steps of 2^-8 s each), one after the other
//! on a multi-threaded runtime with two workers as the node has, with the node's own outputs
//! built for every step and handed to a sink that encodes them to CDR (what a publish costs
//! before DDS). No DDS: this measures the loop, its timer and its waits.
//!
//! For every step: the wake-up lateness (when the driver took the step, minus its deadline t0 +
//! k * step) and the publish lateness (when the step's `cap_pose` reached the sink, minus the
//! deadline; timed at its `cap_state`, handed out right after the `cap_pose`). Printed: p50, p99 and max of both over all steps of all runs, the p99 of the
//! per-run p99s, and the worst step of the campaign (run, step, lateness).
//!
//! Run: `cargo bench --bench pacing` (NOSECAP_PACING_RUNS to change the 200).

use nosecap::engine::Output;
use nosecap::msgs::nosecap_msgs::{BoosterState, SeparationCommand};
use nosecap::ros::driver::{Driver, DriverInput, Inputs, Sink, Timer};
use nosecap::ros::log::{Console, Logger, Severity};
use nosecap::ros::params::NodeParams;
use nosecap::ros::time::RosClock;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

struct Chan(mpsc::UnboundedReceiver<DriverInput>);

impl Inputs for Chan {
    async fn next(&mut self) -> Option<DriverInput> {
        self.0.recv().await
    }
}

/// When each step's outputs reached the sink (its `cap_state`, which comes with its `cap_pose`),
/// per run.
#[derive(Default)]
struct Clocked {
    runs: Vec<Vec<Instant>>,
}

impl Sink for Clocked {
    fn output(&mut self, o: Output) {
        let at = Instant::now();
        std::hint::black_box(o.encode().ok());
        if let Output::CapState(s) = &o {
            if s.step == 0 {
                self.runs.push(Vec::new());
            }
            if let Some(r) = self.runs.last_mut() {
                r.push(at);
            }
        }
    }
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let runs: u32 = std::env::var("NOSECAP_PACING_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    let case = nosecap::config::builtin_case("run0464_sled").expect("built-in case");
    let c = case.conditions;
    let booster = BoosterState {
        dynamic_pressure: c.dynamic_pressure_pa,
        angle_of_attack: c.angle_of_attack_rad,
        air_density: c.air_density_kg_m3,
        gravity: c.gravity_mps2,
        ..Default::default()
    };
    let step_s = case.options.step_s;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let (wake, publish) = rt.block_on(async move {
        let clock = RosClock::new(false);
        let log = Logger::new("pacing", Severity::Warn, Console::Off, || 0);
        let params = NodeParams::default();
        assert_eq!(params.time_scale, 1.0);
        let mut d = Driver::new(clock, Arc::new(Mutex::new(params)), log, Timer::Precise);
        d.keep_pacing_history();
        let (tx, rx) = mpsc::unbounded_channel();
        let task = tokio::spawn(async move {
            let mut sink = Clocked::default();
            d.run(&mut Chan(rx), &mut sink, std::future::pending())
                .await;
            (d, sink)
        });
        tx.send(DriverInput::Booster(booster)).unwrap();
        // Each run's step 0 is taken when its command is handled; t0 is then.
        let mut starts = Vec::new();
        for id in 0..runs {
            starts.push(Instant::now());
            tx.send(DriverInput::Command(SeparationCommand {
                id,
                delta_v: c.delta_v_mps,
                free_flight: true,
                ..Default::default()
            }))
            .unwrap();
            // 41 steps of 3.9 ms, then a pause before the next command.
            tokio::time::sleep(Duration::from_millis(250)).await;
        }
        drop(tx);
        let (d, sink) = task.await.unwrap();
        (d.pacing_history().to_vec(), sink.runs)
    });
    let full = publish.iter().filter(|r| r.len() == 42).count();
    println!(
        "{} runs completed all 42 steps, {} paced steps (of {})",
        full,
        wake.len(),
        runs as usize * 41
    );
    // Publish lateness: each run's step k reached the sink at t, due at t(step 0) + k * step.
    let mut pub_late = Vec::new();
    let mut per_run_p99 = Vec::new();
    let mut worst = (0usize, 0usize, f64::MIN);
    for (r, times) in publish.iter().enumerate() {
        let Some(&t0) = times.first() else { continue };
        let mut this = Vec::new();
        for (k, t) in times.iter().enumerate().skip(1) {
            let due = t0 + Duration::from_secs_f64(k as f64 * step_s);
            let late = t.saturating_duration_since(due).as_secs_f64() * 1e6
                - due.saturating_duration_since(*t).as_secs_f64() * 1e6;
            if late > worst.2 {
                worst = (r, k, late);
            }
            this.push(late);
        }
        per_run_p99.push(quantile(&mut this.clone(), 0.99));
        pub_late.extend(this);
    }
    let mut wake_us: Vec<f64> = wake.iter().map(|ns| *ns as f64 / 1e3).collect();
    println!("real-time pacing, time_scale 1, {runs} runs x 41 steps (no DDS; Timer::Precise)");
    println!("| lateness | p50 us | p99 us | max us |");
    println!("|---|---|---|---|");
    let (a, b, m) = (
        quantile(&mut wake_us, 0.5),
        quantile(&mut wake_us, 0.99),
        quantile(&mut wake_us, 1.0),
    );
    println!("| step taken (driver) | {a:.1} | {b:.1} | {m:.1} |");
    let (a, b, m) = (
        quantile(&mut pub_late, 0.5),
        quantile(&mut pub_late, 0.99),
        quantile(&mut pub_late, 1.0),
    );
    println!("| cap_pose at the sink | {a:.1} | {b:.1} | {m:.1} |");
    println!(
        "p99 of the per-run p99s (sink): {:.1} us",
        quantile(&mut per_run_p99, 0.99)
    );
    println!(
        "worst step of the campaign: run {}, step {}, {:.1} us late",
        worst.0, worst.1, worst.2
    );
}
