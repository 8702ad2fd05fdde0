//! The minimum-DV search and the sweep (issue 5): bisection results checked against direct
//! `Case::run` calls on both sides of the reported DV, non-monotonic outcomes and bad brackets
//! reported, the same answer on any number of threads, the golden grid, argument parsing.

use clap::Parser;
use nosecap::analysis::search::{self, SearchOptions, SearchStatus};
use nosecap::analysis::sweep::{self, Axis};
use nosecap::cli::{Cli, Command};
use nosecap::config::builtin_case;
use nosecap::model::{Case, Outcome};

/// The rule of the issue, written out again here: no contact and a minimum clearance over the
/// run of at least the margin.
fn direct_clears(case: &Case, delta_v: f64, margin: f64) -> bool {
    let mut c = case.clone();
    c.conditions.delta_v_mps = delta_v;
    let s = c.run().expect("run");
    s.outcome == Outcome::Cleared && s.min_clearance_m >= margin
}

fn opts(lo: f64, hi: f64, margin: f64) -> SearchOptions {
    SearchOptions {
        delta_v_lo_mps: lo,
        delta_v_hi_mps: hi,
        tolerance_mps: 1e-3,
        margin_m: margin,
        scan_points: 25,
    }
}

#[test]
fn bisection_is_bracketed_by_direct_runs() {
    for name in ["run0464_proximity", "run0464_sled"] {
        let case = builtin_case(name).unwrap();
        for margin in [0.0, 0.05] {
            let o = opts(5.0, 60.0, margin);
            let r = search::min_delta_v(&case, &o);
            assert_eq!(r.status, SearchStatus::Ok, "{name} {margin}: {}", r.note);
            let dv = r.min_delta_v.unwrap();
            let below = r.fails_below.unwrap();
            assert!(dv - below <= o.tolerance_mps && dv > below, "{dv} {below}");
            // Just above: clears; just below (one tolerance down, and the reported failing DV):
            // fails.
            assert!(
                direct_clears(&case, dv, margin),
                "{name}: {dv} should clear"
            );
            assert!(direct_clears(&case, dv + 0.01, margin));
            assert!(
                !direct_clears(&case, below, margin),
                "{name}: {below} should fail"
            );
            assert!(!direct_clears(&case, dv - o.tolerance_mps, margin));
            // The clearance reported at the minimum DV is that run's.
            let mut c = case.clone();
            c.conditions.delta_v_mps = dv;
            assert_eq!(
                r.min_clearance_at_min_delta_v,
                Some(c.run().unwrap().min_clearance_m)
            );
            assert!(r.min_clearance_at_min_delta_v.unwrap() >= margin);
        }
    }
}

#[test]
fn a_margin_asks_for_more_dv() {
    let case = builtin_case("run0464_proximity").unwrap();
    let a = search::min_delta_v(&case, &opts(5.0, 60.0, 0.0));
    let b = search::min_delta_v(&case, &opts(5.0, 60.0, 0.05));
    assert!(b.min_delta_v.unwrap() > a.min_delta_v.unwrap() + 0.5);
}

/// Run 0464 with the report's DIST geometry (one corner against the pack).
fn dist_case() -> Case {
    let mut case = builtin_case("run0464_proximity").unwrap();
    case.vehicle = nosecap::config::load_vehicle(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/vehicles/srb_nose_cap_dist.toml"
    )))
    .unwrap();
    case
}

#[test]
fn whole_outline_dv_is_monotonic_from_zero() {
    // With the whole cap outline, every DV below the threshold contacts (at low DV the cap's
    // inner surface and post strike the pack's side and base corner): one change, contact to
    // clear, and the search from 0 is not marked non-monotonic.
    let case = builtin_case("run0464_proximity").unwrap();
    let r = search::min_delta_v(&case, &opts(0.0, 60.96, 0.0));
    assert_eq!(r.status, SearchStatus::Ok, "{}", r.note);
    assert_eq!(r.transitions.len(), 1, "{:?}", r.transitions);
    assert!(r.transitions[0].to_clear);
    let dv = r.min_delta_v.unwrap();
    // Direct runs on a fine grid from 0 to the threshold all contact; above it all clear.
    for k in 0..=60 {
        let v = dv * k as f64 / 60.0 - 1e-3;
        if v >= 0.0 {
            assert!(!direct_clears(&case, v, 0.0), "DV {v} clears below {dv}");
        }
    }
    for k in 0..=20 {
        let v = dv + 1e-3 + k as f64;
        assert!(direct_clears(&case, v, 0.0), "DV {v} contacts above {dv}");
    }
}

#[test]
fn non_monotonic_outcomes_are_reported_not_hidden() {
    // Run 0464 from DV = 0 with the report's single corner: with no DV the tracked corner
    // passes behind the pack base (the crossing lies below the pack, DISTIN < 0) and clears; a
    // few m/s fail; enough DV clears.
    let case = dist_case();
    let o = opts(0.0, 60.96, 0.0);
    let r = search::min_delta_v(&case, &o);
    assert_eq!(r.status, SearchStatus::NonMonotonic, "{}", r.note);
    assert_eq!(r.transitions.len(), 2, "{:?}", r.transitions);
    assert!(!r.transitions[0].to_clear && r.transitions[1].to_clear);
    assert_eq!(r.first_clear_delta_v, Some(0.0));
    assert!(r.note.contains("changes 2 times"), "{}", r.note);
    // Each listed change is real.
    for t in &r.transitions {
        assert_eq!(direct_clears(&case, t.from_delta_v, 0.0), !t.to_clear);
        assert_eq!(direct_clears(&case, t.to_delta_v, 0.0), t.to_clear);
    }
    // The answer is still the threshold above which every scanned DV clears, and it is the
    // one the monotonic bracket finds.
    let monotonic = search::min_delta_v(&case, &opts(5.0, 60.0, 0.0));
    let (a, b) = (r.min_delta_v.unwrap(), monotonic.min_delta_v.unwrap());
    // The whole outline asks for more DV than the one corner.
    let whole = search::min_delta_v(
        &builtin_case("run0464_proximity").unwrap(),
        &opts(5.0, 60.0, 0.0),
    );
    assert!(whole.min_delta_v.unwrap() >= b, "{whole:?}");
    assert!((a - b).abs() <= 1e-3, "{a} {b}");
    assert!(direct_clears(&case, a, 0.0) && !direct_clears(&case, r.fails_below.unwrap(), 0.0));
}

#[test]
fn bracket_ends_are_checked_and_explained() {
    let case = builtin_case("run0464_proximity").unwrap();
    let r = search::min_delta_v(&case, &opts(5.0, 20.0, 0.0));
    assert_eq!(r.status, SearchStatus::HighEndFails);
    assert!(r.min_delta_v.is_none());
    assert!(
        r.note.contains("high end DV = 20") && r.note.contains("raise"),
        "{}",
        r.note
    );
    let r = search::min_delta_v(&case, &opts(30.0, 60.0, 0.0));
    assert_eq!(r.status, SearchStatus::LowEndClears);
    assert!(
        r.note.contains("low end DV = 30") && r.note.contains("lower"),
        "{}",
        r.note
    );
    // A case that clears at DV = 0 needs no DV: answer 0 (a sled case at low dynamic pressure).
    let mut gentle = builtin_case("run0464_sled").unwrap();
    gentle.conditions.dynamic_pressure_pa = 50.0;
    let r = search::min_delta_v(&gentle, &opts(0.0, 10.0, 0.0));
    if r.transitions.is_empty() {
        assert_eq!(r.status, SearchStatus::Ok);
        assert_eq!(r.min_delta_v, Some(0.0));
        assert!(direct_clears(&gentle, 0.0, 0.0));
    }
}

fn small_grid() -> Vec<Axis> {
    vec![
        Axis::parse("angle_of_attack_deg=70:90:3").unwrap(),
        Axis::parse("free_flight=0:1:2").unwrap(),
    ]
}

#[test]
fn threads_do_not_change_the_sweep() {
    let case = builtin_case("run0464_proximity").unwrap();
    let o = opts(5.0, 45.0, 0.02);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sweep::run(&case, &small_grid(), &o, &|| {}).unwrap())
    };
    let one = run(1);
    let all = run(std::thread::available_parallelism().map_or(2, |n| n.get().max(2)));
    assert_eq!(one, all);
    assert_eq!(one.to_csv().unwrap(), all.to_csv().unwrap());
    assert_eq!(one.rows.len(), 6);
}

/// `tests/data/analysis/sweep_golden.csv`: written by `tests/data/analysis/regenerate.sh` (the
/// program's own `nosecap sweep` on a 3 x 2 grid). Each of its rows is checked here against
/// direct runs on both sides of its DV, so the file is evidence and not only a snapshot; then
/// the sweep is run again and must agree with it.
#[test]
fn regress_sweep_golden_grid() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/analysis/sweep_golden.csv"
    ))
    .unwrap();
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "angle_of_attack_deg");
    assert_eq!(header[1], "free_flight");
    assert_eq!(header[2], "min_delta_v");
    let golden: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(golden.len(), 6);
    let base = builtin_case("run0464_proximity").unwrap();
    let margin = 0.02;
    for g in &golden {
        let alpha: f64 = g[0].parse().unwrap();
        let ff: f64 = g[1].parse().unwrap();
        let dv: f64 = g[2].parse().unwrap();
        let below: f64 = g[4].parse().unwrap();
        assert_eq!(&g[3], "ok");
        let mut c = base.clone();
        c.conditions.angle_of_attack_rad = alpha.to_radians();
        c.options.aero_mode = if ff == 1.0 {
            nosecap::model::AeroMode::FreeFlight
        } else {
            nosecap::model::AeroMode::Proximity
        };
        assert!(direct_clears(&c, dv, margin), "golden {alpha} {ff}: {dv}");
        assert!(
            !direct_clears(&c, below, margin),
            "golden {alpha} {ff}: {below}"
        );
    }
    let now = sweep::run(&base, &small_grid(), &opts(5.0, 45.0, margin), &|| {}).unwrap();
    for (g, row) in golden.iter().zip(&now.rows) {
        assert_eq!(g[0].parse::<f64>().unwrap(), row.inputs[0].1);
        assert_eq!(g[1].parse::<f64>().unwrap(), row.inputs[1].1);
        assert_eq!(&g[3], row.result.status.as_str());
        let (a, b) = (
            g[2].parse::<f64>().unwrap(),
            row.result.min_delta_v.unwrap(),
        );
        // Bit-equal on the machine that wrote it; within one bisection step elsewhere.
        assert!((a - b).abs() <= 1e-3, "{a} vs {b}");
    }
}

#[test]
fn sweep_arguments_parse() {
    let cli = Cli::try_parse_from([
        "nosecap",
        "sweep",
        "--case",
        "c.toml",
        "--free-flight",
        "--integrator",
        "legacy",
        "--vary",
        "alpha_deg=60:90:4",
        "--vary",
        "pitch_rate_deg_s=-10:10:3",
        "--margin",
        "0.05",
        "--threads",
        "2",
        "--format",
        "json",
        "--delta-v-range",
        "3:60",
        "--tolerance",
        "0.01",
        "--plot",
        "m.svg",
    ])
    .unwrap();
    let Command::Sweep(a) = cli.command else {
        panic!("not sweep")
    };
    assert_eq!(
        a.grid.vary,
        ["alpha_deg=60:90:4", "pitch_rate_deg_s=-10:10:3"]
    );
    assert_eq!(a.margin, 0.05);
    assert_eq!(a.out.threads, Some(2));
    assert_eq!(a.out.format(), nosecap::cli::sweep::Format::Json);
    assert_eq!(a.delta_v_range, "3:60");
    assert_eq!(a.tolerance, 0.01);
    assert!(a.case.free_flight);
    assert_eq!(a.case.integrator, Some(nosecap::model::Integrator::Legacy));
    // Defaults.
    let Command::Sweep(d) = Cli::try_parse_from(["nosecap", "sweep"]).unwrap().command else {
        panic!()
    };
    assert!(d.grid.vary.is_empty());
    assert_eq!(d.margin, 0.0);
    assert_eq!(d.out.format(), nosecap::cli::sweep::Format::Csv);
    assert_eq!(d.delta_v_range, "0:60.96");
    for bad in [
        vec!["nosecap", "sweep", "--format", "xml"],
        vec!["nosecap", "sweep", "--case", "a", "--dcap", "b"],
        vec!["nosecap", "sweep", "--free-flight", "--proximity"],
        vec!["nosecap", "sweep", "--integrator", "euler"],
        vec!["nosecap", "sweep", "--threads", "many"],
    ] {
        assert!(Cli::try_parse_from(&bad).is_err(), "{bad:?}");
    }
}
