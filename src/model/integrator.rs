//! Integrators behind one interface: one classical RK4 step; `rk4` and `legacy` differ only in
//! what they integrate with it.

use super::dynamics::{body_to_inertial_from, idx, Dynamics, Forces, StateVector};
use serde::{Deserialize, Serialize};

/// Which integrator advances the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classical RK4 on the full state, positions included (the default).
    #[default]
    Rk4,
    /// NOSECAP's step (subroutine RUNGE as NOSECAP calls it): dX/D and FP held from
    /// the start of the step, RK4 on theta, theta_dot, W1, U1, then X, Z advanced by Euler with
    /// the end-of-step velocity.
    Legacy,
}

impl Integrator {
    /// The name used on the command line and in parameters.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::Legacy => "legacy",
        }
    }
}

impl std::str::FromStr for Integrator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "rk4" => Ok(Integrator::Rk4),
            "legacy" => Ok(Integrator::Legacy),
            other => Err(format!(
                "unknown integrator '{other}': expected 'rk4' or 'legacy'"
            )),
        }
    }
}

/// One classical fourth-order Runge-Kutta step (subroutine RUNGE: stages at t, t+h/2, t+h/2,
/// t+h) of size `h` for an autonomous system `f`, given the first stage `k1 = f(y)` already
/// evaluated (the derivative at the end of the previous step: first same as last).
#[inline(always)]
pub fn rk4_step_from(
    y: &StateVector,
    h: f64,
    k1: StateVector,
    f: impl Fn(&StateVector) -> StateVector,
) -> StateVector {
    let half = 0.5 * h;
    let k2 = f(&(y + k1 * half));
    let k3 = f(&(y + k2 * half));
    let k4 = f(&(y + k3 * h));
    y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// Advance `y` by `h` with the chosen integrator: the new state and the forces at it (dX/D and
/// FP from its own position), which are the first stage of the next step.
#[inline(always)]
pub fn advance(
    integrator: Integrator,
    dynamics: &Dynamics,
    y: &StateVector,
    h: f64,
) -> (StateVector, Forces) {
    advance_from(integrator, dynamics, y, h, &dynamics.forces(y, None))
}

/// [`advance`] given the forces at `y` (dX/D and FP from its own position), already evaluated.
#[inline(always)]
pub fn advance_from(
    integrator: Integrator,
    dynamics: &Dynamics,
    y: &StateVector,
    h: f64,
    forces: &Forces,
) -> (StateVector, Forces) {
    match integrator {
        Integrator::Rk4 => {
            let out = rk4_state(dynamics, y, h, forces);
            (
                out,
                dynamics.forces_near(&out, None, &Dynamics::reference(y, forces)),
            )
        }
        Integrator::Legacy => legacy_step(dynamics, y, h, forces),
    }
}

/// The `rk4` state after a step of `h` from `y`, given the forces at `y`.
#[inline(always)]
pub fn rk4_state(dynamics: &Dynamics, y: &StateVector, h: f64, forces: &Forces) -> StateVector {
    let near = Dynamics::reference(y, forces);
    rk4_step_from(
        y,
        h,
        dynamics.derivative_with(y, forces),
        #[inline(always)]
        |s| dynamics.derivative_with(s, &dynamics.forces_near(s, None, &near)),
    )
}

/// NOSECAP's step (reference page, section 5).
#[inline(always)]
fn legacy_step(
    dynamics: &Dynamics,
    y: &StateVector,
    h: f64,
    forces: &Forces,
) -> (StateVector, Forces) {
    let near = Dynamics::reference(y, forces);
    // (1) dX/D and FP from the position at the start of the step, held through the stages.
    let held = Dynamics::held_from(forces);
    // (2) RK4 on theta, theta_dot, W1, U1 with the forces re-evaluated at every stage; the
    // positions do not move inside the stages.
    let k1 = dynamics.attitude_velocity_derivative(y, forces);
    let mut out = rk4_step_from(
        y,
        h,
        k1,
        #[inline(always)]
        |s| dynamics.attitude_velocity_derivative(s, &dynamics.forces_near(s, Some(&held), &near)),
    );
    // (3) U, W from the new U1, W1, theta; (4) X, Z by Euler with the end-of-step velocity.
    let attitude_sin_cos = near.sin_cos(out[idx::THETA]);
    let rel = dynamics.relative_velocity(&out, &body_to_inertial_from(attitude_sin_cos));
    out[idx::X] = y[idx::X] + rel.x * h;
    out[idx::Z] = y[idx::Z] + rel.y * h;
    let alpha = near.alpha(out[idx::U1], out[idx::W1]);
    (
        out,
        dynamics.forces_with(&out, None, attitude_sin_cos, alpha),
    )
}
