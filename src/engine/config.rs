//! The engine's settings: what a separation needs besides its booster state and command. The
//! node's parameters ([`crate::ros::params::NodeParams`]) wrap one; replay and `bag make` take
//! one from the same parameters.

use crate::model::separation::{DEFAULT_DURATION_S, DEFAULT_STEP_S};
use crate::model::{Integrator, Vehicle};
use crate::msgs::outputs::FrameIds;
use std::sync::Arc;

/// How the engine runs a separation and names its outputs.
#[derive(Debug, Clone)]
pub struct EngineConfig {
    /// Integration step, s.
    pub step_s: f64,
    /// Run length when a command gives 0, s.
    pub duration_s: f64,
    pub integrator: Integrator,
    pub vehicle: Arc<Vehicle>,
    /// The booster frame (`cap_pose` frame, `/tf` parent) and the cap's frame.
    pub frames: FrameIds,
    /// Publish the per-step streams every Nth step (the first, last and event steps always);
    /// at least 1.
    pub publish_every: u32,
}

impl EngineConfig {
    /// The defaults with `vehicle`.
    pub fn with_vehicle(vehicle: Arc<Vehicle>) -> Self {
        Self {
            step_s: DEFAULT_STEP_S,
            duration_s: DEFAULT_DURATION_S,
            integrator: Integrator::Rk4,
            vehicle,
            frames: FrameIds::default(),
            publish_every: 1,
        }
    }
}
