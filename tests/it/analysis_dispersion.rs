//! Monte Carlo dispersions (issue 5): the same seed gives the same campaign on 1 thread or all,
//! merged shards equal the unsharded campaign, draws follow the stated distributions from
//! independent streams, the applied values equal the drawn ones, failed runs re-run alone from
//! their case files (in the library and through `nosecap simulate`), the order statistics.

use clap::Parser;
use nosecap::analysis::dispersion::{self, Campaign, Distribution, Spec, Tally};
use nosecap::analysis::params::Param;
use nosecap::analysis::shard::Shard;
use nosecap::analysis::stats;
use nosecap::cli::{Cli, Command};
use nosecap::config::{builtin_case, load_case};
use nosecap::model::Outcome;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn all_threads() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get().max(2))
}

fn sled(runs: u64, seed: u64) -> Campaign {
    Campaign::new(
        &builtin_case("run0464_sled").unwrap(),
        Spec::builtin(),
        seed,
        runs,
    )
    .unwrap()
}

#[test]
fn same_seed_same_campaign_on_one_thread_or_all() {
    let c = sled(300, 11);
    let one = pool(1).install(|| c.run_range(0..300, &|| {}).unwrap());
    let all = pool(all_threads()).install(|| c.run_range(0..300, &|| {}).unwrap());
    for (a, b) in one.iter().zip(&all) {
        assert_eq!(a.run, b.run);
        assert_eq!(a.drawn, b.drawn);
        assert_eq!(a.summary, b.summary);
    }
    let (ta, tb) = (c.tally(&one, None), c.tally(&all, None));
    assert_eq!(ta, tb);
    assert_eq!(ta.to_json(), tb.to_json());
    // The campaign is not degenerate: it has both outcomes, and another seed differs.
    assert!(ta.contacts > 0 && ta.contacts < 300, "{}", ta.contacts);
    let other = sled(300, 12);
    let o = pool(1).install(|| other.run_range(0..300, &|| {}).unwrap());
    assert_ne!(o[0].drawn, one[0].drawn);
}

#[test]
fn merged_shards_equal_the_unsharded_campaign() {
    let runs = 250;
    let c = sled(runs, 5);
    let whole = pool(all_threads()).install(|| c.run_range(0..runs, &|| {}).unwrap());
    let unsharded = c.tally(&whole, None);
    let mut parts = Vec::new();
    for i in 1..=3 {
        let s = Shard::parse(&format!("{i}/3"), runs).unwrap();
        let recs = pool(1).install(|| c.run_range(s.range(), &|| {}).unwrap());
        // Through JSON, as shard files are.
        let t = c.tally(&recs, Some(s)).to_json();
        parts.push((format!("part{i}"), Tally::from_json("part", &t).unwrap()));
    }
    // In any order.
    parts.reverse();
    let merged = Tally::merge(&parts).unwrap();
    assert_eq!(merged, unsharded);
    assert_eq!(merged.to_json(), unsharded.to_json());
    // Missing, overlapping and foreign parts are refused with the reason.
    let e = Tally::merge(&parts[..2]).unwrap_err().to_string();
    assert!(e.contains("missing"), "{e}");
    let mut twice = parts.clone();
    twice.push(parts[0].clone());
    let e = Tally::merge(&twice).unwrap_err().to_string();
    assert!(e.contains("overlaps"), "{e}");
    let mut foreign = parts.clone();
    foreign[0].1.seed = 6;
    let e = Tally::merge(&foreign).unwrap_err().to_string();
    assert!(
        e.contains("different campaigns") && e.contains("seed"),
        "{e}"
    );
}

#[test]
fn draws_follow_the_stated_distributions() {
    let base = builtin_case("run0464_sled").unwrap();
    let spec = Spec::builtin();
    let n = 4000u64;
    let c = Campaign::new(&base, spec.clone(), 3, n).unwrap();
    let i_mass = spec
        .parameters
        .iter()
        .position(|(p, _)| p.name == "mass_kg")
        .unwrap();
    let i_dv = spec
        .parameters
        .iter()
        .position(|(p, _)| p.name == "delta_v_mps")
        .unwrap();
    let draws: Vec<Vec<f64>> = (0..n).map(|r| c.draws(r).unwrap()).collect();
    let check = |i: usize, nominal: f64, sigma: f64| {
        let xs: Vec<f64> = draws.iter().map(|d| d[i]).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        // Mean within 4 standard errors; a normal truncated at 3 sigma has sd 0.9866 sigma.
        assert!(
            (mean - nominal).abs() < 4.0 * sigma / (n as f64).sqrt(),
            "mean {mean}"
        );
        assert!(
            (sd / (0.9866 * sigma) - 1.0).abs() < 0.06,
            "sd {sd} vs {sigma}"
        );
        assert!(xs
            .iter()
            .all(|x| (x - nominal).abs() <= 3.0 * sigma + 1e-12));
    };
    check(i_mass, 135.9680398, 0.02 * 135.9680398);
    check(i_dv, base.conditions.delta_v_mps, 0.5);
    // Each parameter has its own stream: mass draws do not move when the spec changes.
    let mut only_mass = spec.clone();
    only_mass.parameters.retain(|(p, _)| p.name == "mass_kg");
    let c2 = Campaign::new(&base, only_mass, 3, n).unwrap();
    for r in [0, 17, 3999] {
        assert_eq!(c2.draws(r).unwrap()[0], draws[r as usize][i_mass]);
    }
    // Mass and DV draws are uncorrelated (independent streams).
    let (mx, my) = (
        draws.iter().map(|d| d[i_mass]).sum::<f64>() / n as f64,
        draws.iter().map(|d| d[i_dv]).sum::<f64>() / n as f64,
    );
    let cov: f64 = draws
        .iter()
        .map(|d| (d[i_mass] - mx) * (d[i_dv] - my))
        .sum::<f64>()
        / n as f64;
    let corr = cov / (0.9866 * 0.02 * 135.9680398 * 0.9866 * 0.5);
    assert!(corr.abs() < 0.06, "correlation {corr}");
}

#[test]
fn applied_values_are_the_drawn_values() {
    let c = sled(50, 9);
    for run in [0, 1, 49] {
        let dispersion::RunCase {
            case,
            drawn,
            applied,
        } = c.run_case(run).unwrap();
        for (d, a) in drawn.iter().zip(&applied) {
            assert!((d - a).abs() <= 1e-9 * d.abs().max(1.0), "{d} {a}");
        }
        // Read the case directly, independently of `Param::applied`.
        let named = |name: &str| {
            drawn[c
                .spec
                .parameters
                .iter()
                .position(|(p, _)| p.name == name)
                .unwrap()]
        };
        assert_eq!(case.vehicle.data.mass_properties.mass_kg, named("mass_kg"));
        assert_eq!(case.conditions.delta_v_mps, named("delta_v_mps"));
        assert!(
            (case.conditions.angle_of_attack_rad.to_degrees() - named("angle_of_attack_deg")).abs()
                < 1e-12
        );
        // The factor is applied to the coefficients; the tables are the base vehicle's.
        assert_eq!(case.vehicle.data.aero_scale.cn, named("cn_scale"));
        assert!(std::sync::Arc::ptr_eq(
            &case.vehicle.aero,
            &c.base.vehicle.aero
        ));
        let alpha = 60f64.to_radians();
        let mode = nosecap::model::AeroMode::FreeFlight;
        let scaled = nosecap::model::dynamics::Dynamics::new(
            case.vehicle.clone(),
            case.pressure.clone(),
            &case.conditions,
            mode,
            true,
        )
        .0;
        let u = nosecap::model::dynamics::StateVector::from_row_slice(&[
            0.0,
            0.0,
            0.0,
            0.0,
            100.0 * alpha.cos(),
            100.0 * alpha.sin(),
        ]);
        let f = scaled.forces(&u, None);
        let table = c.base.vehicle.aero.coefficients(alpha, 10.0, mode);
        assert_eq!(f.coefficients.cn, table.cn * named("cn_scale"));
        assert_eq!(f.coefficients.ca, table.ca * named("ca_scale"));
    }
    let t = c.tally(&c.run_range(0..50, &|| {}).unwrap(), None);
    assert!(t.max_applied_difference <= dispersion::APPLIED_TOLERANCE);
}

/// A run's vehicle moves the base's cap outline with the drawn CG instead of splitting it into
/// convex parts again: it must be the vehicle built again from the run's vehicle data, bit for
/// bit, for both built-in vehicles.
#[test]
fn a_runs_vehicle_is_its_data_built_again() {
    for name in ["run0464_sled", "run0464_proximity"] {
        let c = Campaign::new(&builtin_case(name).unwrap(), Spec::builtin(), 11, 2000).unwrap();
        for run in 0..2000 {
            let case = c.run_case(run).unwrap().case;
            let again = nosecap::model::Vehicle::with_tables(
                case.vehicle.data.clone(),
                c.base.vehicle.aero.clone(),
            )
            .unwrap();
            assert_eq!(*case.vehicle, again, "{name} run {run}");
            assert_eq!(
                format!("{:?}", case.vehicle.cap),
                format!("{:?}", again.cap),
                "{name} run {run}"
            );
        }
    }
}

#[test]
fn failed_runs_rerun_alone_from_their_case_files() {
    // With the afterbody and the report's 76 ft/s, most dispersed runs touch the pack.
    let c = Campaign::new(
        &builtin_case("run0464_proximity").unwrap(),
        Spec::builtin(),
        21,
        12,
    )
    .unwrap();
    let recs = c.run_range(0..12, &|| {}).unwrap();
    let failed: Vec<_> = recs
        .iter()
        .filter(|r| r.summary.outcome == Outcome::Contact)
        .collect();
    assert!(failed.len() >= 2, "{}", failed.len());
    let dir = tempfile::tempdir().unwrap();
    for rec in &failed {
        let path = dispersion::write_failed_case(&c, rec, dir.path()).unwrap();
        // In the library: the very same run, bit for bit.
        let again = load_case(&path).unwrap().run().unwrap();
        assert_eq!(again.outcome, Outcome::Contact);
        assert_eq!(again.min_clearance_m, rec.summary.min_clearance_m);
        assert_eq!(again.contact, rec.summary.contact);
        assert_eq!(again.final_sample.y, rec.summary.final_sample.y);
        // Through the command line, as a user would.
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_nosecap"))
            .args(["simulate", "--format", "json", "--case"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["outcome"], "contact");
        // The printed number is the shortest one that reads back as the same f64: compare the
        // text (JSON parsers need not round the last bit the same way).
        let printed = serde_json::to_string(&rec.summary.min_clearance_m).unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains(&format!("\"min_clearance\": {printed}")),
            "{printed} not in {stdout}"
        );
    }
}

#[test]
fn no_contact_gives_the_order_statistics_statement() {
    // DV 40 m/s on the sled clears with a wide margin whatever the dispersions.
    let mut base = builtin_case("run0464_sled").unwrap();
    base.conditions.delta_v_mps = 40.0;
    let n = 60;
    let c = Campaign::new(&base, Spec::builtin(), 1, n).unwrap();
    let t = c.tally(&c.run_range(0..n, &|| {}).unwrap(), None);
    assert_eq!(t.contacts, 0);
    let v = t.to_json();
    assert_eq!(v["runs"], 60);
    assert_eq!(v["p_contact"], 0.0);
    let success = v["success"]["success_probability"].as_f64().unwrap();
    assert!(
        (success - 0.1f64.powf(1.0 / 60.0)).abs() < 1e-15,
        "{success}"
    );
    let hi = v["p_contact_interval"][1].as_f64().unwrap();
    // Two-sided 95 %: the upper bound solves (1 - p)^n = 0.025.
    assert!(
        (hi - (1.0 - 0.025f64.powf(1.0 / 60.0))).abs() < 1e-12,
        "{hi}"
    );
    assert_eq!(v["p_contact_interval"][0], 0.0);
    assert_eq!(v["p_contact_interval_method"], "clopper-pearson");
    // The engineers' figure.
    assert!(stats::success_statement(0, 1705, 0.9)
        .statement
        .contains("1705 runs with 0 contacts demonstrate 99.865 % success at 90 % confidence"));
}

#[test]
fn a_spec_file_can_state_its_own_uncertainties() {
    let text = "confidence = 0.9\n[parameters.mass]\ndistribution = \"uniform\"\nhalf_width = 10\n";
    let spec = Spec::parse("s.toml", text).unwrap();
    assert_eq!(spec.parameters.len(), 1);
    assert_eq!(spec.parameters[0].0, Param::parse("mass").unwrap());
    assert!(matches!(
        spec.parameters[0].1,
        Distribution::Uniform { half_width, .. } if half_width == 10.0
    ));
    let c = Campaign::new(&builtin_case("run0464_sled").unwrap(), spec, 4, 500).unwrap();
    let xs: Vec<f64> = (0..500).map(|r| c.draws(r).unwrap()[0]).collect();
    let nominal = 135.9680398;
    assert!(xs.iter().all(|x| (x - nominal).abs() <= 10.0));
    assert!(xs.iter().any(|x| x - nominal > 9.0) && xs.iter().any(|x| x - nominal < -9.0));
    // The commented example files parse.
    for entry in
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/config/dispersions")).unwrap()
    {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            Spec::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        }
    }
}

#[test]
fn dispersion_arguments_parse() {
    let cli = Cli::try_parse_from([
        "nosecap",
        "dispersion",
        "--dcap",
        "d.dcap",
        "--proximity",
        "--runs",
        "10000",
        "--seed",
        "42",
        "--threads",
        "1",
        "--format",
        "json",
        "--shard",
        "2/4",
        "--log",
        "runs.jsonl",
        "--failed-dir",
        "failed",
        "--spec",
        "s.toml",
    ])
    .unwrap();
    let Command::Dispersion(a) = cli.command else {
        panic!("not dispersion")
    };
    assert_eq!((a.runs, a.seed, a.out.threads), (10000, 42, Some(1)));
    assert_eq!(a.shards.shard.as_deref(), Some("2/4"));
    assert!(a.case.proximity && a.case.dcap.is_some());
    let Command::Dispersion(m) =
        Cli::try_parse_from(["nosecap", "dispersion", "--merge", "a.json", "b.json"])
            .unwrap()
            .command
    else {
        panic!()
    };
    assert_eq!(m.shards.merge.len(), 2);
    for bad in [
        vec!["nosecap", "dispersion", "--runs", "-3"],
        vec!["nosecap", "dispersion", "--format", "yaml"],
        vec![
            "nosecap",
            "dispersion",
            "--merge",
            "a.json",
            "--shard",
            "1/2",
        ],
        vec!["nosecap", "dispersion", "--seed", "x"],
        vec!["nosecap", "dispersion", "--merge", "a.json", "--log", "l"],
        vec![
            "nosecap",
            "dispersion",
            "--merge",
            "a.json",
            "--plot",
            "p.svg",
        ],
        vec![
            "nosecap",
            "dispersion",
            "--merge",
            "a.json",
            "--failed-dir",
            "d",
        ],
    ] {
        assert!(Cli::try_parse_from(&bad).is_err(), "{bad:?}");
    }
}
