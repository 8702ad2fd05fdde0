//! `nosecap reliability` (issue 14): common random numbers across DV, shards that merge into the
//! single-process answer (1, 2 and 7 shards), merges that refuse another campaign, `--shard
//! auto` from a scheduler's environment, bad input refused with status 2, and the committed run
//! 0464 answer re-checked by direct dispersion campaigns.

use crate::support::process::nosecap;
use nosecap::analysis::dispersion::{Campaign, Spec};
use nosecap::analysis::params::Quantity;
use nosecap::analysis::reliability::{Criterion, Definition, Reliability, Requirement, Study};
use nosecap::analysis::shard::Shard;
use nosecap::config::builtin_case;
use nosecap::model::Outcome;
use proptest::prelude::*;
use serde_json::Value;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// A small study on the sled: 0.99 at 90 % (230 runs a point), DV 2..42 on 5 points.
fn small_study(seed: u64) -> Study {
    let req = Requirement::new(0.99, 0.9, Criterion::ZeroFailure).unwrap();
    let def = Definition::new(Spec::builtin(), seed, None, req, (2.0, 42.0), 5, 0.5).unwrap();
    Study::new(&builtin_case("run0464_sled").unwrap(), &[], def).unwrap()
}

fn single(study: &Study) -> Reliability {
    let grid = study.grid(None, &|| {}, &|_, _| {}).unwrap();
    study.finish(grid, &|| {}, &|_, _| {}).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Run i has the same draws at every nominal DV: every parameter but DV draws the same value,
    /// and the DV draw moves with the nominal by exactly the same deviation.
    #[test]
    fn run_i_draws_the_same_at_every_delta_v(run in 0u64..1_000_000, a in 0.0f64..60.0, b in 0.0f64..60.0, seed in any::<u64>()) {
        let base = builtin_case("run0464_proximity").unwrap();
        let at = |dv: f64| {
            let mut c = base.clone();
            c.conditions.delta_v_mps = dv;
            Campaign::new(&c, Spec::builtin(), seed, 1_000_000).unwrap().draws(run).unwrap()
        };
        let (da, db) = (at(a), at(b));
        let spec = Spec::builtin();
        for (i, (p, _)) in spec.parameters.iter().enumerate() {
            if p.quantity == Quantity::DeltaV {
                let (dev_a, dev_b) = (da[i] - a, db[i] - b);
                prop_assert!((dev_a - dev_b).abs() <= 1e-12 * (1.0 + a.max(b)), "{} {}", dev_a, dev_b);
            } else {
                prop_assert_eq!(da[i], db[i], "{}", p.name);
            }
        }
    }
}

#[test]
fn the_curve_falls_with_delta_v_and_each_point_is_a_dispersion_campaign() {
    let study = small_study(3);
    let r = pool(2).install(|| single(&study));
    let row = &r.rows[0];
    assert_eq!(row.status, "met", "{}", row.statement);
    // Common random numbers: above the DV of most contacts (at the lowest DVs the slow cap
    // is still short of the pack when the run ends), the count never rises with DV.
    let peak = row
        .points
        .iter()
        .max_by_key(|p| p.contacts)
        .unwrap()
        .delta_v_mps;
    for w in row.points.windows(2).filter(|w| w[0].delta_v_mps >= peak) {
        assert!(w[1].contacts <= w[0].contacts, "{:?}", row.points);
    }
    // Each point is exactly `nosecap dispersion --delta-v DV` with the same seed and runs.
    for p in row.points.iter().step_by(3) {
        let mut c = builtin_case("run0464_sled").unwrap();
        c.conditions.delta_v_mps = p.delta_v_mps;
        let camp = Campaign::new(&c, Spec::builtin(), 3, 230).unwrap();
        let t = camp.tally(&camp.run_range(0..230, &|| {}).unwrap(), None);
        assert_eq!(
            (t.runs, t.contacts),
            (p.runs, p.contacts),
            "DV {}",
            p.delta_v_mps
        );
        assert_eq!(t.min_clearance, p.min_clearance);
    }
    // The refinement closed the bracket to the tolerance around the crossing.
    let (lo, hi) = (row.fails_below.unwrap(), row.min_delta_v.unwrap());
    assert!(hi - lo <= 0.5 && hi > lo, "{lo} {hi}");
    assert!(row.points.iter().any(|p| p.refined));
}

#[test]
fn one_two_and_seven_shards_merge_into_the_single_process_answer() {
    let study = small_study(8);
    let whole = pool(2).install(|| single(&study));
    for n in [1u64, 2, 7] {
        let parts: Vec<(String, Reliability)> = (1..=n)
            .map(|i| {
                let shard = Shard::parse(&format!("{i}/{n}"), study.def.runs).unwrap();
                let part = pool(1).install(|| study.grid(Some(shard), &|| {}, &|_, _| {}).unwrap());
                // Through JSON text, as the files a scheduler's tasks write.
                let text = serde_json::to_string(&part.to_json(&study.def)).unwrap();
                let v: Value = serde_json::from_str(&text).unwrap();
                (
                    format!("part{i}"),
                    Reliability::from_json("part", &v).unwrap(),
                )
            })
            .collect();
        let merged = Reliability::merge(&parts).unwrap();
        let done = pool(2).install(|| study.finish(merged, &|| {}, &|_, _| {}).unwrap());
        assert_eq!(done, whole, "{n} shards");
        assert_eq!(
            serde_json::to_string(&done.to_json(&study.def)).unwrap(),
            serde_json::to_string(&whole.to_json(&study.def)).unwrap()
        );
    }
}

#[test]
fn merges_refuse_parts_of_other_campaigns_and_missing_runs() {
    let a = small_study(8);
    let b = small_study(9);
    let part = |s: &Study, i: u64| {
        let shard = Shard::parse(&format!("{i}/2"), s.def.runs).unwrap();
        s.grid(Some(shard), &|| {}, &|_, _| {}).unwrap()
    };
    let e =
        Reliability::merge(&[("a1".into(), part(&a, 1)), ("b2".into(), part(&b, 2))]).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("different campaigns"),
        "{e}"
    );
    let e = Reliability::merge(&[("a1".into(), part(&a, 1))]).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
    // A merged grid finished with other arguments is refused too.
    let merged =
        Reliability::merge(&[("a1".into(), part(&a, 1)), ("a2".into(), part(&a, 2))]).unwrap();
    let e = b.finish(merged, &|| {}, &|_, _| {}).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("different campaign"),
        "{e}"
    );
}

#[test]
fn shard_auto_reads_slurm_and_kubernetes() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    let s = Shard::auto(
        env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]),
        None,
        100,
    )
    .unwrap();
    assert_eq!((s.index, s.count, s.first_run, s.end_run), (3, 4, 50, 75));
    // 0-based arrays (--array=0-3) and MIN/MAX only.
    let s = Shard::auto(
        env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ]),
        None,
        100,
    )
    .unwrap();
    assert_eq!((s.index, s.count), (1, 4));
    let s = Shard::auto(env(&[("JOB_COMPLETION_INDEX", "6")]), Some(7), 700).unwrap();
    assert_eq!((s.index, s.count, s.first_run), (7, 7, 600));
    for (e, count, want) in [
        (env(&[]), None, "neither SLURM_ARRAY_TASK_ID"),
        (env(&[("JOB_COMPLETION_INDEX", "0")]), None, "--shard-count"),
        (
            env(&[("SLURM_ARRAY_TASK_ID", "x")]),
            None,
            "\"x\" is not a whole number",
        ),
        (
            env(&[
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]),
            Some(5),
            "4 tasks but --shard-count is 5",
        ),
        (
            env(&[("JOB_COMPLETION_INDEX", "7")]),
            Some(7),
            "i must lie within 1..n",
        ),
    ] {
        let msg = Shard::auto(e, count, 10).unwrap_err().to_string();
        assert!(msg.contains(want), "{want}: {msg}");
    }
}

#[test]
fn bad_input_names_the_value_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let small = [
        "--case",
        "config/cases/run0464_sled.toml",
        "--reliability",
        "0.9",
        "--runs",
        "30",
        "--delta-v-points",
        "2",
        "--delta-v-range",
        "30:40",
    ];
    let mut parts = Vec::new();
    for (seed, i) in [("1", 1), ("2", 2)] {
        let out = dir.path().join(format!("p{i}.json"));
        let mut a: Vec<&str> = vec!["reliability"];
        a.extend(small);
        let o = out.to_str().unwrap().to_string();
        a.extend([
            "--seed",
            seed,
            "--shard",
            if i == 1 { "1/2" } else { "2/2" },
            "-o",
            &o,
        ]);
        let r = nosecap(&a);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        parts.push(o);
    }
    let mut merge: Vec<&str> = vec!["reliability"];
    merge.extend(small);
    merge.push("--merge");
    merge.extend(parts.iter().map(String::as_str));
    for (args, want) in [
        (
            vec!["reliability", "--reliability", "1.5"],
            "--reliability 1.5",
        ),
        (vec!["reliability", "--reliability", "0"], "--reliability 0"),
        (vec!["reliability", "--confidence", "1"], "--confidence 1"),
        (
            vec!["reliability", "--confidence", "-0.2"],
            "--confidence -0.2",
        ),
        (
            vec!["reliability", "--delta-v-range", "20:20"],
            "--delta-v-range 20:20: an empty DV range",
        ),
        (
            vec!["reliability", "--delta-v-range", "30:10"],
            "--delta-v-range 30:10",
        ),
        (vec!["reliability", "--runs", "100"], "--runs 100: too few"),
        (
            vec!["reliability", "--delta-v-range", "0:40"],
            "could draw a negative DV",
        ),
        (
            vec!["reliability", "--shard", "auto"],
            "--shard auto: neither",
        ),
        (merge, "different campaigns"),
    ] {
        let r = nosecap(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

/// The committed run 0464 answers (README; `tests/data/analysis/regenerate.sh`), re-checked by
/// direct dispersion campaigns (not through the reliability module): at `min_delta_v` no
/// contact in the zero-failure count of runs, at the evaluated DV just below at least one.
#[test]
fn run0464_reported_delta_v_meets_the_requirement_and_the_next_lower_does_not() {
    for (case, file) in [
        (
            "run0464_proximity",
            "tests/data/analysis/reliability_run0464_proximity.json",
        ),
        (
            "run0464_sled",
            "tests/data/analysis/reliability_run0464_sled.json",
        ),
    ] {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        assert_eq!(v["requirement"]["reliability"], 0.999);
        assert_eq!(v["requirement"]["confidence"], 0.9);
        assert_eq!(v["requirement"]["criterion"], "zero-failure");
        let runs = v["runs_per_point"].as_u64().unwrap();
        // (1 - 0.999)^N <= 0.1, written out: N = ceil(ln 0.1 / ln 0.999).
        assert_eq!(runs, 2302);
        assert!(0.999f64.powi(2302) <= 0.1 && 0.999f64.powi(2301) > 0.1);
        let row = &v["rows"][0];
        assert_eq!(row["status"], "met", "{file}");
        let dv = row["min_delta_v"].as_f64().unwrap();
        let below = row["fails_below"].as_f64().unwrap();
        // `fails_below` is the evaluated DV just under the answer.
        let dvs: Vec<f64> = row["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["delta_v_mps"].as_f64().unwrap())
            .collect();
        let i = dvs.iter().position(|x| *x == dv).unwrap();
        assert_eq!(dvs[i - 1], below);
        let contacts = |x: f64| {
            let mut c = builtin_case(case).unwrap();
            c.conditions.delta_v_mps = x;
            let seed = v["seed"].as_u64().unwrap();
            let camp = Campaign::new(&c, Spec::builtin(), seed, runs).unwrap();
            camp.run_range(0..runs, &|| {})
                .unwrap()
                .iter()
                .filter(|r| r.summary.outcome == Outcome::Contact)
                .count()
        };
        assert_eq!(contacts(dv), 0, "{case}: DV {dv}");
        assert!(contacts(below) > 0, "{case}: DV {below}");
    }
}

#[test]
fn the_figure_draws_the_curve_its_band_and_the_requirement() {
    let file = "tests/data/analysis/reliability_run0464_proximity.json";
    let v: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    let r = Reliability::from_json(file, &v).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("reliability.svg");
    nosecap::analysis::plot::reliability_figure(&r, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let count = |tag: &str| doc.descendants().filter(|n| n.has_tag_name(tag)).count();
    // The band (a polygon), the requirement line, the curve and the min-DV marker (polylines),
    // a dot per campaign point.
    assert!(count("polygon") >= 1, "{text}");
    assert!(count("polyline") >= 3);
    assert!(count("circle") >= r.rows[0].points.len());
}
