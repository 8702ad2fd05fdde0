//! Integrators behind one interface. A Runge-Kutta method is data (a Butcher tableau) behind one
//! step loop; `rk4` and `legacy` differ only in what they integrate with it.

use super::dynamics::{body_to_inertial_from, idx, Dynamics, Forces, StateVector};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Which integrator advances the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classical RK4 on the full state, positions included (the default).
    #[default]
    Rk4,
    /// The original program's step (subroutine RUNGE as NOSECAP calls it): dX/D and FP held from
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

/// An explicit Runge-Kutta method with `S` stages.
#[derive(Debug, Clone, Copy)]
pub struct ButcherTableau<const S: usize> {
    /// Stage coefficients (strictly lower triangular).
    pub a: [[f64; S]; S],
    /// Weights.
    pub b: [f64; S],
}

/// The classical fourth-order method (stages at t, t+h/2, t+h/2, t+h), as in subroutine RUNGE.
pub const RK4: ButcherTableau<4> = ButcherTableau {
    a: [
        [0.0, 0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ],
    b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
};

/// One explicit Runge-Kutta step of size `h` for an autonomous system `f`.
#[inline]
pub fn rk_step<const S: usize>(
    tableau: &ButcherTableau<S>,
    y: &StateVector,
    h: f64,
    f: impl Fn(&StateVector) -> StateVector,
) -> StateVector {
    let k1 = f(y);
    rk_step_from(tableau, y, h, k1, f)
}

/// [`rk_step`] given the first stage `k1 = f(y)`, already evaluated (the derivative at the end
/// of the previous step: first same as last).
#[inline]
pub fn rk_step_from<const S: usize>(
    tableau: &ButcherTableau<S>,
    y: &StateVector,
    h: f64,
    k1: StateVector,
    f: impl Fn(&StateVector) -> StateVector,
) -> StateVector {
    let mut k = [StateVector::zeros(); S];
    k[0] = k1;
    for i in 1..S {
        let mut yi = *y;
        for (j, kj) in k.iter().enumerate().take(i) {
            let a = tableau.a[i][j];
            if a != 0.0 {
                yi += kj * (a * h);
            }
        }
        k[i] = f(&yi);
    }
    let mut out = *y;
    for (ki, b) in k.iter().zip(tableau.b) {
        out += ki * (b * h);
    }
    out
}

/// Advance `y` by `h` with the chosen integrator: the new state and the forces at it (dX/D and
/// FP from its own position), which are the first stage of the next step.
#[inline]
pub fn advance(
    integrator: Integrator,
    dynamics: &Dynamics,
    y: &StateVector,
    h: f64,
) -> (StateVector, Forces) {
    advance_from(integrator, dynamics, y, h, &dynamics.forces(y, None))
}

/// [`advance`] given the forces at `y` (dX/D and FP from its own position), already evaluated.
#[inline]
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
            (out, dynamics.forces(&out, None))
        }
        Integrator::Legacy => legacy_step(dynamics, y, h, forces),
    }
}

/// The `rk4` state after a step of `h` from `y`, given the forces at `y`.
#[inline]
pub fn rk4_state(dynamics: &Dynamics, y: &StateVector, h: f64, forces: &Forces) -> StateVector {
    rk_step_from(&RK4, y, h, dynamics.derivative_with(y, forces), |s| {
        dynamics.derivative(s, None)
    })
}

/// The original program's step (reference page, section 5).
fn legacy_step(
    dynamics: &Dynamics,
    y: &StateVector,
    h: f64,
    forces: &Forces,
) -> (StateVector, Forces) {
    // (1) dX/D and FP from the position at the start of the step, held through the stages.
    let held = Dynamics::held_from(forces);
    // (2) RK4 on theta, theta_dot, W1, U1 with the forces re-evaluated at every stage; the
    // positions do not move inside the stages.
    let k1 = dynamics.attitude_velocity_derivative(y, forces);
    let mut out = rk_step_from(&RK4, y, h, k1, |s| {
        dynamics.attitude_velocity_derivative(s, &dynamics.forces(s, Some(&held)))
    });
    // (3) U, W from the new U1, W1, theta; (4) X, Z by Euler with the end-of-step velocity.
    let attitude_sin_cos = out[idx::THETA].sin_cos();
    let rel = body_to_inertial_from(attitude_sin_cos) * Vector2::new(out[idx::U1], out[idx::W1])
        - dynamics.booster_velocity;
    out[idx::X] = y[idx::X] + rel.x * h;
    out[idx::Z] = y[idx::Z] + rel.y * h;
    (out, dynamics.forces_with(&out, None, attitude_sin_cos))
}
