//! The contact check against its committed reference: 3,000 envelope runs (1,000 cases x both
//! integrators with the afterbody's whole outline, 500 cases x both integrators with the
//! report's one corner, `srb_nose_cap_dist.toml`, whose window starts after t = 0), drawn as in
//! `model_envelope` (seed 2_3000 and 2_3001). `tests/data/envelope/check_reference.json` holds what
//! the check found on each (`tests/data/envelope/README.md` says where it comes from and how it is
//! regenerated). A change to the check's cost must leave, on every run, the trajectory bit for
//! bit (the final state), the outcome and the features of the contact and of the pre-window minimum
//! the same, and the clearances and instants within 1e-12 (m, s).

use super::model_envelope::envelope_case;
use crate::support::fixtures;
use nosecap::config::load_vehicle;
use nosecap::model::contact::FeatureNames;
use nosecap::model::geometry::Feature;
use nosecap::model::{Integrator, Outcome, RunSummary, Vehicle};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;

/// Cases per integrator: the whole outline, the one corner.
const WHOLE_OUTLINE_CASES: usize = 1000;
const ONE_CORNER_CASES: usize = 500;
/// Clearances (m) and instants (s) may move by this much; nothing else may move.
const TOLERANCE: f64 = 1e-12;

/// What the check found on one run: one row of the reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Record(
    /// The case's index in its group.
    usize,
    /// Contact (true) or cleared.
    bool,
    /// The minimum clearance over the window, m, and its instant, s.
    f64,
    f64,
    /// The contact's instant, s, and its cap and pack features.
    Option<f64>,
    Option<(String, String)>,
    /// The pre-window minimum, m, its instant, s, and its features.
    Option<f64>,
    Option<f64>,
    Option<(String, String)>,
    /// The final state `[X, Z, theta, theta_dot, U1, W1]`, bit for bit: FNV-1a of its 48
    /// little-endian bytes.
    String,
);

/// The runs of one vehicle and integrator.
#[derive(Debug, Serialize, Deserialize)]
struct Group {
    vehicle: String,
    integrator: String,
    seed: u64,
    /// The names of each row's fields, in order.
    fields: Vec<String>,
    rows: Vec<Record>,
}

#[derive(Debug, Serialize, Deserialize)]
struct Reference {
    origin: String,
    groups: Vec<Group>,
}

const FIELDS: [&str; 10] = [
    "case",
    "contact",
    "min_clearance_m",
    "min_clearance_elapsed_s",
    "contact_elapsed_s",
    "contact_features",
    "pre_min_clearance_m",
    "pre_elapsed_s",
    "pre_features",
    "final_state_fnv1a",
];

fn path() -> PathBuf {
    fixtures::root().join("tests/data/envelope/check_reference.json")
}

fn fnv1a(y: &[f64]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in y.iter().flat_map(|v| v.to_le_bytes()) {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn record(case: usize, v: &Vehicle, s: &RunSummary) -> Record {
    let names = |(c, p): (Feature, Feature)| {
        (
            v.cap.feature_name(c).to_string(),
            v.envelope.outline().feature_name(p).to_string(),
        )
    };
    Record(
        case,
        s.outcome == Outcome::Contact,
        s.min_clearance_m,
        s.min_clearance_elapsed_s,
        s.contact.map(|c| c.elapsed_s),
        s.contact.map(|c| names(c.features())),
        s.pre_check.map(|p| p.min_clearance_m),
        s.pre_check.map(|p| p.elapsed_s),
        s.pre_check.map(|p| names((p.cap_feature, p.pack_feature))),
        fnv1a(s.final_sample.y.as_slice()),
    )
}

/// Every run of the reference, computed by the check as it is.
fn compute() -> Vec<Group> {
    let whole = fixtures::case("run0464_proximity").vehicle;
    let corner: Arc<Vehicle> =
        load_vehicle(&fixtures::root().join("config/vehicles/srb_nose_cap_dist.toml")).unwrap();
    let mut out = Vec::new();
    for (name, vehicle, seed, n) in [
        ("whole_outline", &whole, 23_000, WHOLE_OUTLINE_CASES),
        ("one_corner", &corner, 23_001, ONE_CORNER_CASES),
    ] {
        for integrator in [Integrator::Rk4, Integrator::Legacy] {
            let rows = (0..n)
                .map(|k| {
                    let mut case = envelope_case(seed, k, integrator);
                    case.vehicle = vehicle.clone();
                    let summary = case.run().unwrap();
                    // The trajectory alone is the checked run's, bit for bit.
                    let bare = case.trajectory().unwrap();
                    assert_eq!(
                        bare.as_slice()
                            .iter()
                            .map(|v| v.to_bits())
                            .collect::<Vec<_>>(),
                        summary
                            .final_sample
                            .y
                            .as_slice()
                            .iter()
                            .map(|v| v.to_bits())
                            .collect::<Vec<_>>(),
                        "{name} {integrator:?} case {k}: Case::trajectory"
                    );
                    record(k, vehicle, &summary)
                })
                .collect();
            out.push(Group {
                vehicle: name.to_string(),
                integrator: integrator.name().to_string(),
                seed,
                fields: FIELDS.iter().map(|f| f.to_string()).collect(),
                rows,
            });
        }
    }
    out
}

/// The reference as committed: compact, one row a line.
fn write(reference: &Reference) -> String {
    let mut text = format!(
        "{{\"origin\":{},\"groups\":[\n",
        serde_json::to_string(&reference.origin).unwrap()
    );
    for (i, g) in reference.groups.iter().enumerate() {
        text += &format!(
            "{{\"vehicle\":{},\"integrator\":{},\"seed\":{},\"fields\":{},\"rows\":[\n",
            serde_json::to_string(&g.vehicle).unwrap(),
            serde_json::to_string(&g.integrator).unwrap(),
            g.seed,
            serde_json::to_string(&g.fields).unwrap()
        );
        for (j, r) in g.rows.iter().enumerate() {
            text += &serde_json::to_string(r).unwrap();
            text += if j + 1 < g.rows.len() { ",\n" } else { "\n" };
        }
        text += if i + 1 < reference.groups.len() {
            "]},\n"
        } else {
            "]}\n"
        };
    }
    text + "]}\n"
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= TOLERANCE
}

fn close_opt(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => close(a, b),
        (a, b) => a == b,
    }
}

#[test]
fn the_check_reproduces_its_committed_reference_over_3000_envelope_runs() {
    let now = compute();
    if let Some(origin) = std::env::var_os("NOSECAP_WRITE_CHECK_REFERENCE") {
        let reference = Reference {
            origin: origin.to_string_lossy().into_owned(),
            groups: now,
        };
        std::fs::write(path(), write(&reference)).unwrap();
        println!("wrote {}", path().display());
        return;
    }
    let text = std::fs::read_to_string(path()).unwrap();
    let reference: Reference = serde_json::from_str(&text).unwrap();
    assert_eq!(reference.groups.len(), now.len(), "groups in the reference");
    let (mut runs, mut contacts) = (0, 0);
    let (mut worst_clearance, mut worst_instant) = (0.0f64, 0.0f64);
    for (rg, ng) in reference.groups.iter().zip(&now) {
        assert_eq!(
            (&rg.vehicle, &rg.integrator, rg.seed),
            (&ng.vehicle, &ng.integrator, ng.seed)
        );
        assert_eq!(
            rg.rows.len(),
            ng.rows.len(),
            "{} {}: rows",
            rg.vehicle,
            rg.integrator
        );
        for (r, n) in rg.rows.iter().zip(&ng.rows) {
            let what = format!("{} {} case {}", rg.vehicle, rg.integrator, r.0);
            assert_eq!(r.0, n.0, "{what}: case index");
            assert_eq!(r.9, n.9, "{what}: the trajectory moved");
            assert_eq!(r.1, n.1, "{what}: outcome");
            assert_eq!(r.5, n.5, "{what}: contact features");
            assert_eq!(r.8, n.8, "{what}: features at the pre-window minimum");
            assert!(
                close(r.2, n.2),
                "{what}: min clearance {} -> {} m",
                r.2,
                n.2
            );
            assert!(close(r.3, n.3), "{what}: minimum at {} -> {} s", r.3, n.3);
            assert!(
                close_opt(r.4, n.4),
                "{what}: contact at {:?} -> {:?} s",
                r.4,
                n.4
            );
            assert!(
                close_opt(r.6, n.6),
                "{what}: pre-window minimum {:?} -> {:?} m",
                r.6,
                n.6
            );
            assert!(
                close_opt(r.7, n.7),
                "{what}: pre-window minimum at {:?} -> {:?} s",
                r.7,
                n.7
            );
            worst_clearance = worst_clearance
                .max((r.2 - n.2).abs())
                .max((r.6.unwrap_or(0.0) - n.6.unwrap_or(0.0)).abs());
            worst_instant = worst_instant
                .max((r.3 - n.3).abs())
                .max((r.4.unwrap_or(0.0) - n.4.unwrap_or(0.0)).abs())
                .max((r.7.unwrap_or(0.0) - n.7.unwrap_or(0.0)).abs());
            runs += 1;
            contacts += usize::from(n.1);
        }
    }
    println!(
        "check reference: {runs} runs ({contacts} contacts) match; worst clearance change \
         {worst_clearance:.1e} m, worst instant change {worst_instant:.1e} s"
    );
}
