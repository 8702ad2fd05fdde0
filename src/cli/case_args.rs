//! The case options every model command shares (`simulate`, `sweep`, `dispersion`,
//! `reliability`).

use crate::config;
use crate::model::{AeroMode, Case, Integrator};
use std::path::PathBuf;

/// Which case to run and how: `--case FILE` or `--dcap FILE` (default: the built-in run 0464,
/// afterbody present), the vehicle, the aerodynamic mode, the integrator, the step and the stop
/// time.
#[derive(Debug, Clone, clap::Args)]
pub struct CaseArgs {
    /// Case file (TOML, SI; see config/cases/run0464_proximity.toml).
    #[arg(long, value_name = "FILE", conflicts_with = "dcap")]
    pub case: Option<PathBuf>,
    /// NOSECAP's DCAP deck (Table 1 format, British units); runs with the afterbody present.
    #[arg(long, value_name = "FILE")]
    pub dcap: Option<PathBuf>,
    /// No afterbody (the sled test): the dX/D = 1 aerodynamic curves only.
    #[arg(long, conflicts_with = "proximity")]
    pub free_flight: bool,
    /// Afterbody present: coefficients depend on dX/D.
    #[arg(long)]
    pub proximity: bool,
    /// Integrator: rk4 (full-state RK4) or legacy (the original program's step).
    #[arg(long, value_name = "rk4|legacy")]
    pub integrator: Option<Integrator>,
    /// Integration step, s (default 2^-8 = 0.00390625).
    #[arg(long, value_name = "S")]
    pub step: Option<f64>,
    /// Stop time, s (default 0.16): the run ends at the first step at or after it.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Vehicle file (TOML; see config/vehicles/), overriding the case's vehicle: e.g.
    /// config/vehicles/srb_nose_cap_dist.toml for the report's single-corner DIST geometry.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
}

impl CaseArgs {
    /// Load the case and apply the overrides, validating them.
    pub fn load(&self) -> anyhow::Result<Case> {
        let mut case = match (&self.case, &self.dcap) {
            (Some(p), _) => config::load_case(p)?,
            (None, Some(p)) => config::load_dcap(p)?,
            (None, None) => config::builtin_case("run0464_proximity")
                .ok_or_else(|| anyhow::anyhow!("the built-in case is missing"))?,
        };
        if let Some(p) = &self.vehicle {
            case.vehicle = config::load_vehicle(p)?;
        }
        if self.free_flight {
            case.options.aero_mode = AeroMode::FreeFlight;
        }
        if self.proximity {
            case.options.aero_mode = AeroMode::Proximity;
        }
        if let Some(i) = self.integrator {
            case.options.integrator = i;
        }
        if let Some(s) = self.step {
            case.options.step_s = s;
        }
        if let Some(d) = self.duration {
            case.options.duration_s = d;
        }
        case.options
            .total_steps()
            .map_err(|e| super::InputError(format!("--step/--duration: {e}")))?;
        Ok(case)
    }
}
