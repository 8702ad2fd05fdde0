//! Test inputs loaded from the project's own files, so that each has one source: run 0464 (the
//! design-limit condition of the report, Table 1) is `config/cases/run0464_sled.toml` and
//! `run0464_proximity.toml`; the booster state and command below are read from them.

use nosecap::config::load_case;
use nosecap::engine::inputs_for;
use nosecap::model::Case;
use nosecap::msgs::nosecap_msgs::{BoosterState, SeparationCommand};
use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A case of `config/cases/` by file stem (`run0464_sled`, `run0464_proximity`).
pub fn case(stem: &str) -> Case {
    let p = root().join("config/cases").join(format!("{stem}.toml"));
    load_case(Path::new(&p)).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Run 0464's booster state (80 deg, 200 lb/ft^2, gamma 0, rate 0, 0.002378 slug/ft^3 and
/// 32.2 ft/s^2, in SI), as `config/cases/run0464_sled.toml` gives it (the proximity case has the
/// same conditions).
pub fn run0464_booster() -> BoosterState {
    inputs_for(&case("run0464_sled").conditions).0
}

/// Run 0464's separation velocity increment, m/s (DV = 76 ft/s).
pub fn run0464_delta_v() -> f64 {
    case("run0464_sled").conditions.delta_v_mps
}

/// A separation command: `id`, run 0464's DV, with (`free_flight` false) or without the
/// afterbody.
pub fn run0464_command(id: u32, free_flight: bool) -> SeparationCommand {
    command(id, run0464_delta_v(), free_flight)
}

/// A separation command with the run's duration left to the node's parameter.
pub fn command(id: u32, delta_v: f64, free_flight: bool) -> SeparationCommand {
    SeparationCommand {
        id,
        delta_v,
        free_flight,
        duration: 0.0,
        ..Default::default()
    }
}
