//! An `rk4` step split where the right-hand side has a kink.
//!
//! The coefficients are linear in alpha between the table's breakpoints and linear between the
//! dX/D curves, and the pressure difference is linear between its table's separations (section
//! II.C), so the forces have a kink wherever |alpha| or the axial separation passes one of those
//! breakpoints. Classical RK4 keeps its fourth order only where the right-hand side is smooth: a
//! step across a kink is locally of lower order, and its error depends on where in the step the
//! kink falls, so the trajectory (and every clearance and design answer computed from it) would
//! change with the step size far more than the method's order promises. The step is therefore
//! integrated in pieces that end exactly at each crossed breakpoint (found by root finding on
//! the step's own trajectory); the printed states stay on the step grid. The `legacy` step is
//! the report's and is never split.

use super::dynamics::{Dynamics, Forces, StateVector};
use super::integrator::{advance_from, rk4_state, Integrator};
use super::roots::newton_root;

/// A state inside a step where it was split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot {
    /// Time from the step's start, s.
    pub tau_s: f64,
    pub y: StateVector,
    /// The forces at `y` (the first stage of the piece that starts there).
    pub forces: Forces,
}

/// Most pieces a step is split into beyond the first.
pub const MAX_KNOTS_PER_STEP: usize = 8;

/// A piece shorter than this fraction of the step is not split off.
const MIN_PIECE: f64 = 1e-9;

/// The table coordinates the forces are piecewise linear in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Coordinate {
    /// The axial separation, m (dX/D times D; the pressure table's argument).
    Axial,
    /// |alpha|, rad.
    Alpha,
}

impl Coordinate {
    fn value(self, f: &Forces) -> f64 {
        match self {
            Coordinate::Axial => f.axial_separation_m,
            Coordinate::Alpha => f.alpha_rad.abs(),
        }
    }

    fn rate(self, dynamics: &Dynamics, y: &StateVector, f: &Forces) -> f64 {
        match self {
            Coordinate::Axial => dynamics.axial_separation_rate_mps(y, f),
            Coordinate::Alpha => dynamics.alpha_abs_rate_rad_s(y, f),
        }
    }
}

/// Where a run's steps are split: the breakpoints of each table coordinate, ascending.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Breakpoints {
    axial_m: Vec<f64>,
    alpha_rad: Vec<f64>,
}

impl Breakpoints {
    /// The kinks of `dynamics`' right-hand side.
    pub fn of(dynamics: &Dynamics) -> Self {
        Self {
            axial_m: dynamics.axial_breakpoints_m(),
            alpha_rad: dynamics.alpha_breakpoints_rad(),
        }
    }

    /// No kinks (nothing to split at).
    pub fn is_empty(&self) -> bool {
        self.axial_m.is_empty() && self.alpha_rad.is_empty()
    }

    fn of_coordinate(&self, c: Coordinate) -> &[f64] {
        match c {
            Coordinate::Axial => &self.axial_m,
            Coordinate::Alpha => &self.alpha_rad,
        }
    }
}

/// The earliest breakpoint crossing found in what is left of a step.
struct Crossing {
    /// Time from the piece's start, s.
    tau: f64,
    coordinate: Coordinate,
    breakpoint: f64,
    /// The state and forces there, when the root finder evaluated exactly that instant.
    state: Option<(StateVector, Forces)>,
}

/// The first breakpoint met moving from `from` towards `to` (both excluded), skipping `last`
/// (the breakpoint the piece starts on).
fn first_crossed(breakpoints: &[f64], from: f64, to: f64, last: Option<f64>) -> Option<f64> {
    let skip = |b: f64| Some(b) == last;
    if to > from {
        breakpoints
            .iter()
            .copied()
            .find(|&b| b > from && b < to && !skip(b))
    } else {
        breakpoints
            .iter()
            .rev()
            .copied()
            .find(|&b| b < from && b > to && !skip(b))
    }
}

/// Advance `y0` (forces `f0` there) by `h` with `rk4`, given the unsplit step's end `end`: where
/// a table coordinate crosses one of its `breakpoints` inside the step, the step is integrated
/// in pieces ending there (the earliest crossing first), whose starts are pushed to `knots`
/// (cleared first). Returns the step's end state and the forces there (`end` itself when
/// nothing is crossed).
pub fn rk4_across_breakpoints(
    dynamics: &Dynamics,
    breakpoints: &Breakpoints,
    (y0, f0): (&StateVector, &Forces),
    h: f64,
    end: (StateVector, Forces),
    knots: &mut Vec<Knot>,
) -> (StateVector, Forces) {
    knots.clear();
    let (mut ya, mut fa, mut ta) = (*y0, *f0, 0.0);
    let (mut yb, mut fb) = end;
    let mut last: Option<(Coordinate, f64)> = None;
    while knots.len() < MAX_KNOTS_PER_STEP {
        let rest = h - ta;
        let near = Dynamics::reference(&ya, &fa);
        let at = |tau: f64| {
            let y = rk4_state(dynamics, &ya, tau, &fa);
            let f = dynamics.forces_near(&y, None, &near);
            (y, f)
        };
        // The earliest crossing of any coordinate in what is left of the step.
        let mut first: Option<Crossing> = None;
        for c in [Coordinate::Axial, Coordinate::Alpha] {
            let skip = last.and_then(|(lc, b)| (lc == c).then_some(b));
            let (va, vb) = (c.value(&fa), c.value(&fb));
            let Some(b) = first_crossed(breakpoints.of_coordinate(c), va, vb, skip) else {
                continue;
            };
            let root = newton_root(
                rest,
                (va - b, Some(c.rate(dynamics, &ya, &fa))),
                (vb - b, Some(c.rate(dynamics, &yb, &fb))),
                1e-13 * rest,
                |tau| {
                    let (y, f) = at(tau);
                    (c.value(&f) - b, Some(c.rate(dynamics, &y, &f)), (y, f))
                },
            );
            if first.as_ref().is_none_or(|f| root.tau < f.tau) {
                let state = match root.last {
                    Some((data, 0.0)) => Some(data),
                    _ => None,
                };
                first = Some(Crossing {
                    tau: root.tau,
                    coordinate: c,
                    breakpoint: b,
                    state,
                });
            }
        }
        let Some(Crossing {
            tau,
            coordinate: c,
            breakpoint: b,
            state,
        }) = first
        else {
            break;
        };
        if tau < MIN_PIECE * h || rest - tau < MIN_PIECE * h {
            break;
        }
        let (y, f) = state.unwrap_or_else(|| at(tau));
        ta += tau;
        knots.push(Knot {
            tau_s: ta,
            y,
            forces: f,
        });
        (ya, fa, last) = (y, f, Some((c, b)));
        (yb, fb) = advance_from(Integrator::Rk4, dynamics, &ya, h - ta, &fa);
    }
    (yb, fb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_breakpoint_in_the_direction_of_motion() {
        let b = [0.0, 0.1, 0.2, 0.5];
        assert_eq!(first_crossed(&b, 0.05, 0.3, None), Some(0.1));
        assert_eq!(first_crossed(&b, 0.1, 0.3, Some(0.1)), Some(0.2));
        assert_eq!(first_crossed(&b, 0.3, 0.05, None), Some(0.2));
        // Ends excluded: starting or ending on a breakpoint crosses nothing.
        assert_eq!(first_crossed(&b, 0.0, 0.1, None), None);
        assert_eq!(first_crossed(&b, 0.2, 0.2, None), None);
    }
}
