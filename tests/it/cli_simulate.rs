//! `nosecap simulate` as a process: the run 0464 regression file, the output formats, and every
//! bad input's message and exit status (issue 2).

use crate::support::process::nosecap;
use serde_json::Value;

fn json(args: &[&str]) -> Value {
    let out = nosecap(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

fn close(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-9 * y.abs().max(1e-6),
                "{path}: {x} vs {y}"
            );
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: keys differ");
            for (k, v) in x {
                close(v, &y[k], &format!("{path}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn regress_run0464_both_integrators_both_modes() {
    let golden: Value =
        serde_json::from_str(include_str!("../data/regress_run0464.json")).expect("golden parses");
    let golden = golden.as_array().unwrap();
    let mut i = 0;
    for integrator in ["legacy", "rk4"] {
        for mode in ["--proximity", "--free-flight"] {
            let got = json(&[
                "simulate",
                "--dcap",
                "config/dcap/run0464.dcap",
                "--integrator",
                integrator,
                mode,
                "--format",
                "json",
            ]);
            close(&got, &golden[i], &format!("{integrator} {mode}"));
            i += 1;
        }
    }
}

#[test]
fn seed_run0464_case_file_and_deck_agree() {
    // The project's case file and NOSECAP's deck describe the same run.
    for (case, mode) in [
        ("config/cases/run0464_proximity.toml", "--proximity"),
        ("config/cases/run0464_sled.toml", "--free-flight"),
    ] {
        let a = json(&["simulate", "--case", case, "--format", "json"]);
        let b = json(&[
            "simulate",
            "--dcap",
            "config/dcap/run0464.dcap",
            mode,
            "--format",
            "json",
        ]);
        assert_eq!(a["outcome"], b["outcome"]);
        let da = a["envelope_crossing"]["distance_up_pack"].as_f64().unwrap();
        let db = b["envelope_crossing"]["distance_up_pack"].as_f64().unwrap();
        assert!((da - db).abs() < 1e-6, "{case}: {da} vs {db}");
    }
}

#[test]
fn json_contract_keys_and_frames() {
    let v = json(&["simulate", "--format", "json"]);
    for key in [
        "outcome",
        "envelope_crossing",
        "contact",
        "min_clearance",
        "final",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in ["elapsed", "x", "z", "theta", "theta_dot"] {
        assert!(v["final"][key].is_number(), "final.{key}");
    }
    assert_eq!(v["outcome"], "contact");
    let c = &v["contact"];
    assert!(
        c["elapsed"].is_number() && c["distance_up_pack"].is_number() && c["point"].is_object()
    );
    // The cap moves up the booster axis, away from the nose's mated position.
    assert!(v["final"]["x"].as_f64().unwrap() > 3.0);
    // The run ends at the first step boundary at or after 0.16 s: 41 steps of 2^-8 s.
    assert_eq!(v["final"]["elapsed"].as_f64().unwrap(), 41.0 / 256.0);
    // --delta-v overrides: a large increment clears.
    let fast = json(&["simulate", "--delta-v", "60", "--format", "json"]);
    assert_eq!(fast["outcome"], "cleared");
    assert!(fast["contact"].is_null());
}

#[test]
fn csv_and_report_formats() {
    let out = nosecap(&["simulate", "--format", "csv"]);
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("elapsed_s,x_m,z_m,theta_rad"));
    assert_eq!(lines.count(), 42, "initial sample plus 41 steps");
    let out = nosecap(&[
        "simulate",
        "--dcap",
        "config/dcap/run0464.dcap",
        "--integrator",
        "legacy",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    for mnemonic in [
        "TIME", "ALPHA", "FN", "FA", "MOMENT", "UEL", "XCM=", "AA=", "XCG", "XQ", "XP", "W1B=",
        "DISTIN",
    ] {
        assert!(text.contains(mnemonic), "report lacks {mnemonic}");
    }
    assert!(
        text.contains("   0.390625E-02"),
        "the first step's TIME in E15.6"
    );
}

fn refused(args: &[&str], expect: &[&str]) {
    let out = nosecap(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for e in expect {
        assert!(err.contains(e), "{args:?}: expected '{e}' in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_gets_a_message_and_exit_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    let deck = include_str!("../../config/dcap/run0464.dcap");
    let case = include_str!("../../config/cases/run0464_proximity.toml");
    let vehicle = include_str!("../../config/vehicles/srb_nose_cap.toml");
    refused(
        &["simulate", "--dcap", "/no/such/deck"],
        &["/no/such/deck", "cannot read"],
    );
    let p = write("bad.dcap", &deck.replace("52.,80.", "52.,eighty"));
    refused(
        &["simulate", "--dcap", &p],
        &["bad.dcap", "line 7", "ALPH = 'eighty'"],
    );
    let p = write("neg.dcap", &deck.replace("300.,.66", "-300.,.66"));
    refused(
        &["simulate", "--dcap", &p],
        &["neg.dcap", "WT", "greater than zero"],
    );
    let p = write(
        "nan.toml",
        &case.replace("delta_v_mps = 23.1648", "delta_v_mps = nan"),
    );
    refused(
        &["simulate", "--case", &p],
        &["nan.toml", "conditions.delta_v_mps = NaN"],
    );
    let v = write(
        "v.toml",
        &vehicle.replace("mass_kg = 135.9680398", "mass_kg = -5.0"),
    );
    let p = write(
        "c.toml",
        &case.replace("vehicle = \"builtin\"", &format!("vehicle = {v:?}")),
    );
    refused(
        &["simulate", "--case", &p],
        &["v.toml", "mass_properties.mass_kg = -5"],
    );
    let v = write(
        "t.toml",
        &vehicle.replace("45.0, 60.0, 75.0", "60.0, 45.0, 75.0"),
    );
    let p = write(
        "c2.toml",
        &case.replace("vehicle = \"builtin\"", &format!("vehicle = {v:?}")),
    );
    refused(
        &["simulate", "--case", &p],
        &["t.toml", "alpha_deg", "strictly ascending"],
    );
    refused(&["simulate", "--step", "nan"], &["step = NaN"]);
    refused(&["simulate", "--integrator", "euler"], &["euler"]);
}

/// The clearance before the check window (issue 21): `pre_check` is null for the built-in
/// vehicle (checked from t = 0) and, for the report's DIST vehicle (window from 0.0195313 s),
/// the overlap its corner makes with the pack before the window, named; the CSV's `checking`
/// column is 0 on the rows before the window and 1 from it.
#[test]
fn pre_check_in_json_and_csv_marks_the_rows_before_the_window() {
    let dist = "config/vehicles/srb_nose_cap_dist.toml";
    for mode in ["--proximity", "--free-flight"] {
        let v = json(&[
            "simulate",
            "--dcap",
            "config/dcap/run0464.dcap",
            mode,
            "--format",
            "json",
        ]);
        assert!(v["pre_check"].is_null(), "{mode}: {}", v["pre_check"]);
        let v = json(&[
            "simulate",
            "--dcap",
            "config/dcap/run0464.dcap",
            mode,
            "--vehicle",
            dist,
            "--format",
            "json",
        ]);
        let p = &v["pre_check"];
        assert_eq!(p["until"].as_f64(), Some(0.0195313), "{p}");
        let (min, at) = (
            p["min_clearance"].as_f64().unwrap(),
            p["elapsed"].as_f64().unwrap(),
        );
        assert!(min < -1e-3 && at > 0.0 && at < 0.0195313, "{p}");
        assert_eq!(p["point_name"], "thruster_post_corner");
        assert_eq!(p["pack_feature"], "side_plus_z1");
        // The window's minimum is in the window.
        assert!(
            v["min_clearance_elapsed"].as_f64().unwrap() >= 0.0195313,
            "{v}"
        );
    }
    let out = nosecap(&["simulate", "--vehicle", dist, "--format", "csv"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().ends_with(",checking"));
    let mut before = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let elapsed: f64 = cells[0].parse().unwrap();
        let want = if elapsed >= 0.0195313 { "1" } else { "0" };
        before += usize::from(want == "0");
        assert_eq!(cells.last().copied(), Some(want), "{line}");
    }
    // Steps 0..5 at 2^-8 s (t = 0 .. 0.01953125 s) are before the window.
    assert_eq!(before, 6);
}
