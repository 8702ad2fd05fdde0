//! The [`Separation`] stepper: one separation, advanced step by step by every front end (the CLI,
//! the ROS node, bag replay, sweeps), and its batch runner [`Case::run`].
//!
//! Each step yields a [`Sample`] (the seed's Table 3 quantities, SI) and, once per run, the
//! envelope crossing (the seed's DISTIN) and the contact with the pack outline, each located
//! inside its step: by root finding on the integrated trajectory for `rk4`, by the seed's linear
//! interpolation between the step ends for `legacy`.

use super::dynamics::{
    body_to_inertial, idx, inertial_to_body, Conditions, Dynamics, Forces, State, StateVector,
};
use super::envelope::{side_of, Envelope, PointFix};
use super::integrator::{advance, advance_from, Integrator};
use super::tables::Table1;
use super::vehicle::Vehicle;
use super::{require_positive, AeroMode, ModelError};
use nalgebra::{Rotation2, Vector2};
use std::sync::Arc;

/// The seed's integration step, s (2^-8).
pub const DEFAULT_STEP_S: f64 = 0.003_906_25;
/// The seed's stop time TSTOP, s.
pub const DEFAULT_DURATION_S: f64 = 0.16;
/// Most steps one run may take.
pub const MAX_STEPS: u64 = 10_000_000;

/// How a run is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    pub integrator: Integrator,
    /// Integration step, s.
    pub step_s: f64,
    /// Stop time, s: the run ends at the first step boundary at or after it.
    pub duration_s: f64,
    pub aero_mode: AeroMode,
    /// Aerodynamic and pressure forces on (off only for analytic checks).
    pub aero_on: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            integrator: Integrator::Rk4,
            step_s: DEFAULT_STEP_S,
            duration_s: DEFAULT_DURATION_S,
            aero_mode: AeroMode::Proximity,
            aero_on: true,
        }
    }
}

impl RunOptions {
    /// Check step and duration; returns the number of steps the run takes.
    pub fn total_steps(&self) -> Result<u64, ModelError> {
        super::require_range("step", self.step_s, 1e-9, 1.0, "must lie within 1e-9..1 s")?;
        require_positive("duration", self.duration_s)?;
        // The first step boundary at or after the stop time (the seed's IF(TIME-TSTOP)24,251,251),
        // with a relative tolerance so that 0.16 / 2^-8 style ratios are not pushed one step on.
        let ratio = self.duration_s / self.step_s;
        let steps = (ratio - ratio * 1e-12).ceil().max(1.0);
        if steps > MAX_STEPS as f64 {
            return Err(ModelError::InvalidValue {
                field: "duration".into(),
                value: self.duration_s,
                rule: "needs more than 10 000 000 steps at this step size",
            });
        }
        Ok(steps as u64)
    }
}

/// Everything one run needs: vehicle, pressure table, conditions and options.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub vehicle: Arc<Vehicle>,
    /// Internal-pressure difference (ambient minus internal), Pa, versus axial separation, m.
    pub pressure: Arc<Table1>,
    pub conditions: Conditions,
    pub options: RunOptions,
}

impl Case {
    /// Start a separation.
    pub fn start(&self) -> Result<Separation, ModelError> {
        Separation::new(self.clone())
    }

    /// Run to the end and summarise.
    pub fn run(&self) -> Result<RunSummary, ModelError> {
        let mut sep = self.start()?;
        while sep.step()?.is_some() {}
        Ok(sep.summary())
    }
}

/// The booster-frame view of the cap (REP-103): x along the booster axis toward the nose, z
/// perpendicular in the pitch plane (minus the seed's body Z1), from the mated CG position.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoosterFrame {
    /// CG position along the booster axis, m.
    pub x_m: f64,
    /// CG position perpendicular to the booster axis, m.
    pub z_m: f64,
    /// CG velocity relative to the booster along x, m/s.
    pub vx_mps: f64,
    /// CG velocity relative to the booster along z, m/s.
    pub vz_mps: f64,
    /// Attitude change since separation, rad, nose-up positive.
    pub theta_rad: f64,
}

/// One instant of a separation: the seed's printout quantities, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Steps taken.
    pub step: u64,
    /// Elapsed time since separation, s.
    pub elapsed_s: f64,
    /// `[X, Z, theta, theta_dot, U1, W1]` in the seed's frames.
    pub y: StateVector,
    pub forces: Forces,
    /// Cap CG velocity in the inertial axes (U1I, W1I), m/s.
    pub inertial_velocity: Vector2<f64>,
    /// Cap CG velocity relative to the booster (U, W), m/s.
    pub relative_velocity: Vector2<f64>,
    /// Flight-path angle of the cap, rad (FPA, climbing positive).
    pub flight_path_angle_rad: f64,
    /// Point P (base edge at -Z1) relative to the mated CG, seed frame (XP, ZP), m.
    pub point_p: Vector2<f64>,
    /// Point Q (base edge at +Z1), seed frame (XQ, ZQ), m.
    pub point_q: Vector2<f64>,
    pub booster: BoosterFrame,
    /// The first tracked point (the thruster-post corner) against the envelope.
    pub corner: PointFix,
    /// Smallest signed clearance of any tracked point, m (positive outside the pack).
    pub clearance_m: f64,
    /// Whether clearance checks have started (elapsed > the envelope's `check_after_s`).
    pub checking: bool,
}

/// DIST's event: the first crossing of the envelope line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossingEvent {
    pub elapsed_s: f64,
    /// Distance up the pack side from its base corner, m (the seed's DISTIN).
    pub distance_up_pack_m: f64,
    pub point_index: usize,
    /// False when the point was already across at the first check (nothing to interpolate).
    pub located: bool,
}

/// The first entry of a tracked point into the pack outline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    pub elapsed_s: f64,
    /// Distance up the pack side from its base corner, m.
    pub distance_up_pack_m: f64,
    pub point_index: usize,
    /// Contact point in the booster frame (x, z), m, from the mated CG.
    pub point_booster: Vector2<f64>,
    /// Speed of the point relative to the booster, m/s.
    pub relative_speed_mps: f64,
    pub located: bool,
}

/// What one step yields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    pub sample: Sample,
    pub crossing: Option<CrossingEvent>,
    pub contact: Option<ContactEvent>,
    /// This was the last step.
    pub finished: bool,
}

/// How a separation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Cleared,
    Contact,
}

/// Counts of table look-ups that fell off a table and were clamped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct ClampCounts {
    /// Steps with |alpha| outside the aerodynamic alpha breakpoints.
    pub alpha: u64,
    /// Steps with dX/D below the smallest curve (the cap behind its mated position).
    pub separation_ratio: u64,
    /// Steps with the separation outside the pressure table.
    pub pressure: u64,
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub outcome: Outcome,
    pub crossing: Option<CrossingEvent>,
    pub contact: Option<ContactEvent>,
    /// Smallest clearance while checking, m.
    pub min_clearance_m: f64,
    pub min_clearance_elapsed_s: f64,
    pub final_sample: Sample,
    pub clamps: ClampCounts,
}

#[derive(Debug, Clone, Copy)]
struct PrevFix {
    across_m: f64,
    clearance_m: f64,
}

/// One separation in progress.
#[derive(Debug, Clone)]
pub struct Separation {
    case: Case,
    envelope: Envelope,
    booster_velocity: Vector2<f64>,
    theta0_rad: f64,
    theta0_sin_cos: (f64, f64),
    /// Inertial -> mated body frame (a rotation by theta0), computed once.
    to_mated: Rotation2<f64>,
    y: StateVector,
    step: u64,
    total_steps: u64,
    prev: Vec<Option<PrevFix>>,
    crossing: Option<CrossingEvent>,
    contact: Option<ContactEvent>,
    min_clearance_m: f64,
    min_clearance_elapsed_s: f64,
    clamps: ClampCounts,
    current: Sample,
}

impl Separation {
    /// Validate the case and set up the initial state.
    pub fn new(case: Case) -> Result<Self, ModelError> {
        case.conditions.validate()?;
        let total_steps = case.options.total_steps()?;
        let (state, booster_velocity, theta0_rad) = Dynamics::initial_state(&case.conditions);
        let envelope = Envelope::new(&case.vehicle.data.envelope);
        let n = case.vehicle.data.tracked_points.len();
        let mut sep = Self {
            envelope,
            booster_velocity,
            theta0_rad,
            theta0_sin_cos: theta0_rad.sin_cos(),
            to_mated: inertial_to_body(theta0_rad),
            y: state.y,
            step: 0,
            total_steps,
            prev: vec![None; n],
            crossing: None,
            contact: None,
            min_clearance_m: f64::INFINITY,
            min_clearance_elapsed_s: 0.0,
            clamps: ClampCounts::default(),
            current: empty_sample(),
            case,
        };
        sep.current = sep.sample_at(0, &state.y);
        Ok(sep)
    }

    /// The case being run.
    pub fn case(&self) -> &Case {
        &self.case
    }

    /// The pack envelope.
    pub fn envelope(&self) -> &Envelope {
        &self.envelope
    }

    /// Attitude at separation, rad (the seed's TH11).
    pub fn theta0_rad(&self) -> f64 {
        self.theta0_rad
    }

    /// Booster velocity (U1B, W1B), m/s.
    pub fn booster_velocity(&self) -> Vector2<f64> {
        self.booster_velocity
    }

    /// The latest sample (the initial one before the first step).
    pub fn current(&self) -> &Sample {
        &self.current
    }

    /// Steps the run takes in all.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// Whether the run has taken its last step.
    pub fn is_finished(&self) -> bool {
        self.step >= self.total_steps
    }

    /// The current state.
    pub fn state(&self) -> State {
        State {
            elapsed_s: self.current.elapsed_s,
            y: self.y,
        }
    }

    fn dynamics(&self) -> Dynamics<'_> {
        Dynamics {
            vehicle: &self.case.vehicle,
            pressure: &self.case.pressure,
            mode: self.case.options.aero_mode,
            aero_on: self.case.options.aero_on,
            density_kg_m3: self.case.conditions.air_density_kg_m3,
            gravity_mps2: self.case.conditions.gravity_mps2,
            booster_velocity: self.booster_velocity,
            theta0_rad: self.theta0_rad,
            theta0_sin_cos: self.theta0_sin_cos,
        }
    }

    /// Advance one step. `Ok(None)` once the run is finished.
    pub fn step(&mut self) -> Result<Option<StepOutput>, ModelError> {
        if self.is_finished() {
            return Ok(None);
        }
        let h = self.case.options.step_s;
        let integrator = self.case.options.integrator;
        let y0 = self.y;
        // The forces at y0 are the current sample's: the first stage needs no new evaluation.
        let y1 = advance_from(integrator, &self.dynamics(), &y0, h, &self.current.forces);
        let step = self.step + 1;
        let elapsed = step as f64 * h;
        if !y1.iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite {
                elapsed_s: elapsed,
                what: "integrated state",
            });
        }
        let sample = self.sample_at(step, &y1);
        if !sample.forces.moment_nm.is_finite() {
            return Err(ModelError::NonFinite {
                elapsed_s: elapsed,
                what: "forces",
            });
        }
        let f = &sample.forces;
        self.clamps.alpha += u64::from(f.coefficients.alpha_clamped);
        self.clamps.separation_ratio += u64::from(f.coefficients.ratio_below_table);
        self.clamps.pressure += u64::from(f.pressure_clamped);

        let (mut crossing, mut contact) = (None, None);
        if sample.checking {
            for i in 0..self.prev.len() {
                let fix = if i == 0 {
                    sample.corner
                } else {
                    self.fix(i, &y1)
                };
                let (c1, k1) = self.check_point(i, &y0, &y1, elapsed, fix);
                crossing = crossing.or(c1);
                contact = contact.or(k1);
            }
            if sample.clearance_m < self.min_clearance_m {
                self.min_clearance_m = sample.clearance_m;
                self.min_clearance_elapsed_s = elapsed;
            }
        }
        self.y = y1;
        self.step = step;
        self.current = sample;
        Ok(Some(StepOutput {
            sample,
            crossing,
            contact,
            finished: self.is_finished(),
        }))
    }

    /// The summary so far (final once the run is finished).
    pub fn summary(&self) -> RunSummary {
        RunSummary {
            outcome: if self.contact.is_some() {
                Outcome::Contact
            } else {
                Outcome::Cleared
            },
            crossing: self.crossing,
            contact: self.contact,
            min_clearance_m: if self.min_clearance_m.is_finite() {
                self.min_clearance_m
            } else {
                self.current.clearance_m
            },
            min_clearance_elapsed_s: self.min_clearance_elapsed_s,
            final_sample: self.current,
            clamps: self.clamps,
        }
    }

    /// The smallest clearance seen while checking, m (infinite before checks start).
    pub fn min_clearance_m(&self) -> f64 {
        self.min_clearance_m
    }

    /// Position of tracked point `i` in the mated body frame at state `y`.
    /// `to_inertial` is `body_to_inertial(y[THETA])`.
    fn point_mated(&self, i: usize, y: &StateVector, to_inertial: &Rotation2<f64>) -> Vector2<f64> {
        let p = &self.case.vehicle.data.tracked_points[i];
        let seed = Vector2::new(y[idx::X], y[idx::Z]) + to_inertial * Vector2::new(p.x1_m, p.z1_m);
        self.to_mated * seed
    }

    fn fix(&self, i: usize, y: &StateVector) -> PointFix {
        self.fix_with(i, y, &body_to_inertial(y[idx::THETA]))
    }

    fn fix_with(&self, i: usize, y: &StateVector, to_inertial: &Rotation2<f64>) -> PointFix {
        let side = side_of(&self.case.vehicle.data.tracked_points[i]);
        self.envelope.fix(self.point_mated(i, y, to_inertial), side)
    }

    /// Detect and locate the crossing and the contact of point `i` over the step y0 -> y1.
    fn check_point(
        &mut self,
        i: usize,
        y0: &StateVector,
        y1: &StateVector,
        elapsed: f64,
        new: PointFix,
    ) -> (Option<CrossingEvent>, Option<ContactEvent>) {
        let h = self.case.options.step_s;
        let t0 = elapsed - h;
        let prev = self.prev[i];
        self.prev[i] = Some(PrevFix {
            across_m: new.across_m,
            clearance_m: new.clearance_m,
        });
        let mut crossing = None;
        if self.crossing.is_none() && new.across_m < 0.0 {
            let event = match prev {
                Some(p) if p.across_m >= 0.0 => {
                    let (tau, fix) =
                        self.locate(i, y0, y1, p.across_m, new.across_m, |f| f.across_m);
                    Some(CrossingEvent {
                        elapsed_s: t0 + tau,
                        distance_up_pack_m: fix.along_m,
                        point_index: i,
                        located: true,
                    })
                }
                Some(_) => None,
                None => Some(CrossingEvent {
                    elapsed_s: elapsed,
                    distance_up_pack_m: new.along_m,
                    point_index: i,
                    located: false,
                }),
            };
            if event.is_some() {
                self.crossing = event;
                crossing = event;
            }
        }
        let mut contact = None;
        if self.contact.is_none() && new.clearance_m <= 0.0 {
            let (tau, fix, located) = match prev {
                Some(p) if p.clearance_m > 0.0 => {
                    let (tau, fix) =
                        self.locate(i, y0, y1, p.clearance_m, new.clearance_m, |f| f.clearance_m);
                    (tau, fix, true)
                }
                Some(_) => (f64::NAN, new, false),
                None => (h, new, false),
            };
            if !tau.is_nan() {
                let y_at = self.state_at(y0, y1, tau);
                let event = ContactEvent {
                    elapsed_s: t0 + tau,
                    distance_up_pack_m: fix.along_m,
                    point_index: i,
                    point_booster: Vector2::new(fix.mated.x, -fix.mated.y),
                    relative_speed_mps: self.point_relative_velocity(i, &y_at).norm(),
                    located,
                };
                self.contact = Some(event);
                contact = Some(event);
            }
        }
        (crossing, contact)
    }

    /// The state a fraction of the way through the step: the integrator's own trajectory for
    /// `rk4` (a step of `tau` from y0), linear between the step ends for `legacy`.
    fn state_at(&self, y0: &StateVector, y1: &StateVector, tau: f64) -> StateVector {
        let h = self.case.options.step_s;
        match self.case.options.integrator {
            Integrator::Rk4 => advance(Integrator::Rk4, &self.dynamics(), y0, tau),
            Integrator::Legacy => y0 + (y1 - y0) * (tau / h),
        }
    }

    /// Find where `g` of point `i` crosses zero inside the step, given its end values.
    fn locate(
        &self,
        i: usize,
        y0: &StateVector,
        y1: &StateVector,
        g0: f64,
        g1: f64,
        g: impl Fn(&PointFix) -> f64,
    ) -> (f64, PointFix) {
        let h = self.case.options.step_s;
        match self.case.options.integrator {
            Integrator::Legacy => {
                // The seed's DIST: linear interpolation between the two step ends.
                let frac = g0 / (g0 - g1);
                let f0 = self.fix(i, y0);
                let f1 = self.fix(i, y1);
                let lerp = |a: f64, b: f64| a + frac * (b - a);
                let fix = PointFix {
                    mated: f0.mated + (f1.mated - f0.mated) * frac,
                    along_m: lerp(f0.along_m, f1.along_m),
                    across_m: lerp(f0.across_m, f1.across_m),
                    clearance_m: lerp(f0.clearance_m, f1.clearance_m),
                };
                (frac * h, fix)
            }
            Integrator::Rk4 => {
                let eval = |tau: f64| g(&self.fix(i, &self.state_at(y0, y1, tau)));
                let tau = illinois(eval, 0.0, h, g0, g1, 1e-13 * h.max(1e-3));
                (tau, self.fix(i, &self.state_at(y0, y1, tau)))
            }
        }
    }

    /// Velocity of tracked point `i` relative to the booster, seed frame, m/s.
    fn point_relative_velocity(&self, i: usize, y: &StateVector) -> Vector2<f64> {
        let p = &self.case.vehicle.data.tracked_points[i];
        let r = body_to_inertial(y[idx::THETA]) * Vector2::new(p.x1_m, p.z1_m);
        // d/dt of R(-theta) r_b = -theta_dot J R r_b, with J = [[0, -1], [1, 0]].
        let spin = Vector2::new(r.y, -r.x) * y[idx::THETA_DOT];
        self.dynamics().relative_velocity(y) + spin
    }

    fn sample_at(&self, step: u64, y: &StateVector) -> Sample {
        let d = self.dynamics();
        let forces = d.forces(y, None);
        let theta = y[idx::THETA];
        let to_inertial = body_to_inertial(theta);
        let inertial = to_inertial * Vector2::new(y[idx::U1], y[idx::W1]);
        let relative = inertial - self.booster_velocity;
        let g = &self.case.vehicle.data.geometry;
        let cg = Vector2::new(y[idx::X], y[idx::Z]);
        let point_p = cg + to_inertial * Vector2::new(-g.base_offset_m, -g.base_half_width_m);
        let point_q = cg + to_inertial * Vector2::new(-g.base_offset_m, g.base_half_width_m);
        let to_mated = self.to_mated;
        let pos = to_mated * cg;
        let vel = to_mated * relative;
        let elapsed = step as f64 * self.case.options.step_s;
        let corner = self.fix_with(0, y, &to_inertial);
        let clearance = (1..self.prev.len())
            .map(|i| self.fix_with(i, y, &to_inertial).clearance_m)
            .fold(corner.clearance_m, f64::min);
        Sample {
            step,
            elapsed_s: elapsed,
            y: *y,
            forces,
            inertial_velocity: inertial,
            relative_velocity: relative,
            flight_path_angle_rad: (-inertial.y).atan2(inertial.x),
            point_p,
            point_q,
            booster: BoosterFrame {
                x_m: pos.x,
                z_m: -pos.y,
                vx_mps: vel.x,
                vz_mps: -vel.y,
                theta_rad: theta - self.theta0_rad,
            },
            corner,
            clearance_m: clearance,
            checking: elapsed > self.envelope.check_after_s,
        }
    }
}

fn empty_sample() -> Sample {
    Sample {
        step: 0,
        elapsed_s: 0.0,
        y: StateVector::zeros(),
        forces: Forces::default(),
        inertial_velocity: Vector2::zeros(),
        relative_velocity: Vector2::zeros(),
        flight_path_angle_rad: 0.0,
        point_p: Vector2::zeros(),
        point_q: Vector2::zeros(),
        booster: BoosterFrame::default(),
        corner: PointFix {
            mated: Vector2::zeros(),
            along_m: 0.0,
            across_m: 0.0,
            clearance_m: 0.0,
        },
        clearance_m: 0.0,
        checking: false,
    }
}

/// The Illinois variant of regula falsi: a bracketed root of `f` on [a, b] with f(a) = fa and
/// f(b) = fb of opposite signs (or one zero). Superlinear, never leaves the bracket.
pub fn illinois(
    f: impl Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    tol: f64,
) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let mut side = 0i8;
    let mut c = b;
    for _ in 0..100 {
        c = (a * fb - b * fa) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        let fc = f(c);
        if fc == 0.0 || (b - a).abs() < tol {
            return c;
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_count_is_the_first_boundary_at_or_after_the_stop_time() {
        let o = RunOptions::default();
        // 0.16 / 2^-8 = 40.96: the seed's loop stops after step 41 (t = 0.16015625 s).
        assert_eq!(o.total_steps().unwrap(), 41);
        let o = RunOptions {
            duration_s: 0.15625,
            ..o
        };
        assert_eq!(o.total_steps().unwrap(), 40);
        let o = RunOptions {
            step_s: 0.1 / 3.0,
            duration_s: 0.1,
            ..o
        };
        assert_eq!(o.total_steps().unwrap(), 3);
        let o = RunOptions {
            step_s: f64::NAN,
            ..o
        };
        assert!(o
            .total_steps()
            .unwrap_err()
            .to_string()
            .contains("step = NaN"));
    }

    #[test]
    fn illinois_finds_roots_inside_the_bracket() {
        let r = illinois(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0, 1e-15);
        assert!((r - 2f64.sqrt()).abs() < 1e-12, "{r}");
        let r = illinois(|x| (x - 0.3f64).powi(3), 0.0, 1.0, -0.027, 0.343, 1e-15);
        assert!((r - 0.3).abs() < 1e-4, "{r}");
    }
}
