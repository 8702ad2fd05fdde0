//! `nosecap sweep` and `nosecap dispersion` as processes (issue 5's command-line contract):
//! outputs, exit statuses, thread-count independence, sharded runs merged by the command.

use crate::support::process::nosecap;
use serde_json::Value;

fn ok(args: &[&str]) -> Vec<u8> {
    let out = nosecap(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn json(args: &[&str]) -> Value {
    serde_json::from_slice(&ok(args)).expect("JSON")
}

fn refused(args: &[&str], want: &str) {
    let out = nosecap(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(want), "{args:?}: {err}");
}

#[test]
fn sweep_without_vary_is_one_row_for_the_case() {
    let v = json(&["sweep", "--format", "json", "--delta-v-range", "5:60"]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1);
    let dv = rows[0]["min_delta_v"].as_f64().unwrap();
    assert!(dv > 5.0 && dv < 60.0, "{dv}");
    assert_eq!(rows[0]["status"], "ok");
    // CSV: the same number.
    let csv = String::from_utf8(ok(&["sweep", "--delta-v-range", "5:60"])).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("min_delta_v,status"));
    let first: f64 = lines
        .next()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(first, dv);
}

#[test]
fn sweep_rows_carry_their_inputs_and_do_not_depend_on_threads() {
    let args = |t: &'static str| {
        vec![
            "sweep",
            "--free-flight",
            "--vary",
            "angle_of_attack_deg=70:90:3",
            "--vary",
            "mass_kg=120:150:2",
            "--margin",
            "0.05",
            "--threads",
            t,
            "--format",
            "json",
            "--delta-v-range",
            "5:60",
        ]
    };
    let one = ok(&args("1"));
    let two = ok(&args("2"));
    assert_eq!(one, two);
    let v: Value = serde_json::from_slice(&one).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    assert_eq!(rows[0]["angle_of_attack_deg"], 70.0);
    assert_eq!(rows[0]["mass_kg"], 120.0);
    assert_eq!(rows[1]["mass_kg"], 150.0);
    assert_eq!(rows[5]["angle_of_attack_deg"], 90.0);
    assert_eq!(v["margin"], 0.05);
    assert_eq!(v["aero_mode"], "free_flight");
    // A heavier cap is pushed about less by the cross-flow: it needs less DV.
    for pair in rows.chunks(2) {
        let (light, heavy) = (
            pair[0]["min_delta_v"].as_f64().unwrap(),
            pair[1]["min_delta_v"].as_f64().unwrap(),
        );
        assert!(heavy < light, "{light} {heavy}");
    }
}

#[test]
fn sweep_bad_input_is_refused_with_status_2() {
    refused(
        &["sweep", "--vary", "wingspan_m=1:2:3"],
        "unknown input name 'wingspan_m'",
    );
    refused(&["sweep", "--vary", "alpha=60:90:3"], "alpha_deg");
    refused(&["sweep", "--vary", "mass_kg=-5:10:2"], "mass_kg = -5");
    refused(&["sweep", "--delta-v-range", "20:10"], "LO < HI");
    refused(&["sweep", "--tolerance", "0"], "tolerance");
    refused(&["sweep", "--plot", "x.pdf"], ".svg or .png");
    refused(
        &["sweep", "--case", "no/such/case.toml"],
        "no/such/case.toml",
    );
}

#[test]
fn dispersion_json_contract() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("runs.jsonl");
    let failed = dir.path().join("failed");
    let v = json(&[
        "dispersion",
        "--runs",
        "40",
        "--seed",
        "3",
        "--format",
        "json",
        "--log",
        log.to_str().unwrap(),
        "--failed-dir",
        failed.to_str().unwrap(),
    ]);
    assert_eq!(v["runs"], 40);
    let contacts = v["contacts"].as_u64().unwrap();
    let p = v["p_contact"].as_f64().unwrap();
    assert_eq!(p, contacts as f64 / 40.0);
    let (lo, hi) = (
        v["p_contact_interval"][0].as_f64().unwrap(),
        v["p_contact_interval"][1].as_f64().unwrap(),
    );
    assert!(lo <= p && p <= hi && lo >= 0.0 && hi <= 1.0);
    assert_eq!(v["p_contact_interval_confidence"], 0.95);
    assert!(v["success"]["statement"]
        .as_str()
        .unwrap()
        .contains("40 runs"));
    // The log: one line per run, in run order, inputs drawn and applied, the outcome.
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 40);
    let mut logged_contacts = 0;
    for (i, l) in lines.iter().enumerate() {
        assert_eq!(l["run"], i as u64);
        assert_eq!(
            l["drawn"].as_object().unwrap().len(),
            l["applied"].as_object().unwrap().len()
        );
        assert_eq!(l["result"]["outcome"], l["outcome"]);
        if l["outcome"] == "contact" {
            logged_contacts += 1;
        }
    }
    assert_eq!(logged_contacts, contacts);
    // Every failed run is a case file that re-runs alone to the logged result.
    let files = v["failed_cases"].as_array().unwrap();
    assert_eq!(files.len() as u64, contacts);
    for f in files.iter().take(3) {
        let path = f.as_str().unwrap();
        let run: usize = path
            .rsplit("run-")
            .next()
            .unwrap()
            .trim_end_matches(".toml")
            .parse()
            .unwrap();
        let again = json(&["simulate", "--case", path, "--format", "json"]);
        assert_eq!(again["outcome"], "contact");
        assert_eq!(again["min_clearance"], lines[run]["min_clearance"]);
    }
}

#[test]
fn dispersion_shards_merge_into_the_unsharded_answer() {
    let dir = tempfile::tempdir().unwrap();
    let common = ["dispersion", "--free-flight", "--runs", "90", "--seed", "8"];
    let whole = json(&[&common[..], &["--threads", "2"]].concat());
    let mut files = Vec::new();
    for s in ["1/2", "2/2"] {
        let f = dir.path().join(format!("part{}.json", &s[..1]));
        ok(&[
            &common[..],
            &["--threads", "1", "--shard", s, "-o", f.to_str().unwrap()],
        ]
        .concat());
        files.push(f.to_str().unwrap().to_string());
    }
    let mut merge = vec!["dispersion", "--merge"];
    merge.extend(files.iter().map(String::as_str));
    let merged = json(&merge);
    assert_eq!(merged, whole);
    // A shard alone is not the campaign.
    let part: Value = serde_json::from_str(&std::fs::read_to_string(&files[0]).unwrap()).unwrap();
    assert_eq!(part["runs"], 45);
    assert_eq!(part["shard"]["index"], 1);
    refused(&["dispersion", "--merge", &files[0]], "missing");
    refused(
        &["dispersion", "--runs", "10", "--shard", "0/2"],
        "count from 1",
    );
    refused(&["dispersion", "--runs", "0"], "--runs");
    refused(&["dispersion", "--spec", "Cargo.toml"], "Cargo.toml");
}
