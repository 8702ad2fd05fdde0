//! The [`Separation`] stepper: one separation, advanced step by step by every front end (the CLI,
//! the ROS node, bag replay, sweeps), and its batch runner [`Case::run`].
//!
//! Each step yields a [`Sample`] (the seed's Table 3 quantities, SI) and, once per run, the
//! envelope crossing (the seed's DISTIN) and the contact with the pack outline, each located
//! inside its step: by root finding on the integrated trajectory for `rk4`, by the seed's linear
//! interpolation between the step ends for `legacy`.

use super::angles::Reference;
use super::dynamics::{
    body_to_inertial_from, idx, inertial_to_body, Conditions, Dynamics, Forces, State, StateVector,
};
use super::envelope::{side_of, Envelope, PointFix};
use super::integrator::{advance_from, rk4_state, Integrator};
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

    /// Run to the end and summarise. The same steps and checks as [`Separation::step`], without
    /// building a sample at every step (only the final one).
    pub fn run(&self) -> Result<RunSummary, ModelError> {
        let mut run = Run::new(self)?;
        while run.advance(self)?.is_some() {}
        Ok(run.summary(run.sample(self)))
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
    run: Run,
    current: Sample,
}

impl Separation {
    /// Validate the case and set up the initial state.
    pub fn new(case: Case) -> Result<Self, ModelError> {
        let run = Run::new(&case)?;
        let current = run.sample(&case);
        Ok(Self { case, run, current })
    }

    /// The case being run.
    pub fn case(&self) -> &Case {
        &self.case
    }

    /// The pack envelope.
    pub fn envelope(&self) -> &Envelope {
        &self.case.vehicle.envelope
    }

    /// Attitude at separation, rad (the seed's TH11).
    pub fn theta0_rad(&self) -> f64 {
        self.run.dynamics.theta0_rad
    }

    /// Booster velocity (U1B, W1B), m/s.
    pub fn booster_velocity(&self) -> Vector2<f64> {
        self.run.dynamics.booster_velocity
    }

    /// The latest sample (the initial one before the first step).
    pub fn current(&self) -> &Sample {
        &self.current
    }

    /// Steps the run takes in all.
    pub fn total_steps(&self) -> u64 {
        self.run.total_steps
    }

    /// Whether the run has taken its last step.
    pub fn is_finished(&self) -> bool {
        self.run.is_finished()
    }

    /// The current state.
    pub fn state(&self) -> State {
        State {
            elapsed_s: self.current.elapsed_s,
            y: self.run.y,
        }
    }

    /// Advance one step. `Ok(None)` once the run is finished.
    pub fn step(&mut self) -> Result<Option<StepOutput>, ModelError> {
        let Some((crossing, contact)) = self.run.advance(&self.case)? else {
            return Ok(None);
        };
        self.current = self.run.sample(&self.case);
        Ok(Some(StepOutput {
            sample: self.current,
            crossing,
            contact,
            finished: self.is_finished(),
        }))
    }

    /// The summary so far (final once the run is finished).
    pub fn summary(&self) -> RunSummary {
        self.run.summary(self.current)
    }

    /// The smallest clearance seen while checking, m (infinite before checks start).
    pub fn min_clearance_m(&self) -> f64 {
        self.run.min_clearance_m
    }
}

/// The integration and the envelope checks of one separation, without the per-step [`Sample`]:
/// what [`Case::run`] drives directly and [`Separation`] wraps. It holds no reference to its
/// case; every method is given the same one it was built from.
#[derive(Debug, Clone)]
struct Run {
    dynamics: Dynamics,
    /// Inertial -> mated body frame (a rotation by theta0), computed once.
    to_mated: Rotation2<f64>,
    y: StateVector,
    /// The forces at `y` (the first stage of the next step).
    forces: Forces,
    /// The first tracked point (the thruster-post corner) at `y` and the smallest signed
    /// clearance of any tracked point, m, once computed.
    fixes: Option<(PointFix, f64)>,
    step: u64,
    total_steps: u64,
    prev: Vec<Option<PrevFix>>,
    crossing: Option<CrossingEvent>,
    contact: Option<ContactEvent>,
    min_clearance_m: f64,
    min_clearance_elapsed_s: f64,
    clamps: ClampCounts,
}

/// The events of one step.
type StepEvents = (Option<CrossingEvent>, Option<ContactEvent>);

impl Run {
    fn new(case: &Case) -> Result<Self, ModelError> {
        case.conditions.validate()?;
        let total_steps = case.options.total_steps()?;
        let (dynamics, state) = Dynamics::new(
            case.vehicle.clone(),
            case.pressure.clone(),
            &case.conditions,
            case.options.aero_mode,
            case.options.aero_on,
        );
        let n = case.vehicle.data.tracked_points.len();
        let forces = dynamics.forces(&state.y, None);
        Ok(Self {
            to_mated: inertial_to_body(dynamics.theta0_rad),
            dynamics,
            y: state.y,
            forces,
            fixes: None,
            step: 0,
            total_steps,
            prev: vec![None; n],
            crossing: None,
            contact: None,
            min_clearance_m: f64::INFINITY,
            min_clearance_elapsed_s: 0.0,
            clamps: ClampCounts::default(),
        })
    }

    fn is_finished(&self) -> bool {
        self.step >= self.total_steps
    }

    /// Advance one step and check the envelope. `Ok(None)` once the run is finished.
    fn advance(&mut self, case: &Case) -> Result<Option<StepEvents>, ModelError> {
        if self.is_finished() {
            return Ok(None);
        }
        let h = case.options.step_s;
        let (y0, f0) = (self.y, self.forces);
        let (y1, f1) = advance_from(case.options.integrator, &self.dynamics, &y0, h, &f0);
        let step = self.step + 1;
        let elapsed = step as f64 * h;
        if !y1.iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite {
                elapsed_s: elapsed,
                what: "integrated state",
            });
        }
        if !f1.moment_nm.is_finite() {
            return Err(ModelError::NonFinite {
                elapsed_s: elapsed,
                what: "forces",
            });
        }
        self.clamps.alpha += u64::from(f1.coefficients.alpha_clamped);
        self.clamps.separation_ratio += u64::from(f1.coefficients.ratio_below_table);
        self.clamps.pressure += u64::from(f1.pressure_clamped);

        let checking = elapsed > case.vehicle.envelope.check_after_s;
        let mut events: StepEvents = (None, None);
        let step_ends = StepEnds {
            y0: &y0,
            f0: &f0,
            y1: &y1,
            near: Dynamics::reference(&y0, &f0),
            elapsed,
        };
        // Before the checks start the tracked points are only needed for a sample (on demand).
        self.fixes = None;
        if checking {
            let to_inertial = body_to_inertial_from(f1.attitude_sin_cos);
            let mut fixes = (PointFix::default(), f64::INFINITY);
            for i in 0..case.vehicle.data.tracked_points.len() {
                let fix = self.fix_with(case, i, &y1, &to_inertial);
                let (crossing, contact) = self.check_point(case, i, &step_ends, fix);
                events = (events.0.or(crossing), events.1.or(contact));
                fixes = merge_fix(fixes, i, fix);
            }
            if fixes.1 < self.min_clearance_m {
                self.min_clearance_m = fixes.1;
                self.min_clearance_elapsed_s = elapsed;
            }
            self.fixes = Some(fixes);
        }
        self.y = y1;
        self.forces = f1;
        self.step = step;
        Ok(Some(events))
    }

    /// The first tracked point's fix and the smallest clearance of all, at the current state.
    fn fixes(&self, case: &Case) -> (PointFix, f64) {
        if let Some(fixes) = self.fixes {
            return fixes;
        }
        let to_inertial = body_to_inertial_from(self.forces.attitude_sin_cos);
        (0..case.vehicle.data.tracked_points.len())
            .fold((PointFix::default(), f64::INFINITY), |fixes, i| {
                merge_fix(fixes, i, self.fix_with(case, i, &self.y, &to_inertial))
            })
    }

    /// The sample at the current state.
    fn sample(&self, case: &Case) -> Sample {
        let y = &self.y;
        let theta = y[idx::THETA];
        let to_inertial = body_to_inertial_from(self.forces.attitude_sin_cos);
        let inertial = self.dynamics.inertial_velocity(y, &to_inertial);
        let relative = inertial - self.dynamics.booster_velocity;
        let g = &case.vehicle.data.geometry;
        let cg = Vector2::new(y[idx::X], y[idx::Z]);
        let point_p = cg + to_inertial * Vector2::new(-g.base_offset_m, -g.base_half_width_m);
        let point_q = cg + to_inertial * Vector2::new(-g.base_offset_m, g.base_half_width_m);
        let pos = self.to_mated * cg;
        let vel = self.to_mated * relative;
        let elapsed = self.step as f64 * case.options.step_s;
        let (corner, clearance_m) = self.fixes(case);
        Sample {
            step: self.step,
            elapsed_s: elapsed,
            y: *y,
            forces: self.forces,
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
                theta_rad: theta - self.dynamics.theta0_rad,
            },
            corner,
            clearance_m,
            checking: elapsed > case.vehicle.envelope.check_after_s,
        }
    }

    /// The summary so far, ending at `final_sample` (the sample at the current state).
    fn summary(&self, final_sample: Sample) -> RunSummary {
        debug_assert_eq!(final_sample.step, self.step);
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
                final_sample.clearance_m
            },
            min_clearance_elapsed_s: self.min_clearance_elapsed_s,
            final_sample,
            clamps: self.clamps,
        }
    }

    /// Position of tracked point `i` in the mated body frame at state `y`.
    /// `to_inertial` is `body_to_inertial(y[THETA])`.
    #[inline(always)]
    fn point_mated(
        &self,
        case: &Case,
        i: usize,
        y: &StateVector,
        to_inertial: &Rotation2<f64>,
    ) -> Vector2<f64> {
        let p = &case.vehicle.data.tracked_points[i];
        let seed = Vector2::new(y[idx::X], y[idx::Z]) + to_inertial * Vector2::new(p.x1_m, p.z1_m);
        self.to_mated * seed
    }

    #[inline(always)]
    fn fix_with(
        &self,
        case: &Case,
        i: usize,
        y: &StateVector,
        to_inertial: &Rotation2<f64>,
    ) -> PointFix {
        let side = side_of(&case.vehicle.data.tracked_points[i]);
        case.vehicle
            .envelope
            .fix(self.point_mated(case, i, y, to_inertial), side)
    }

    /// Detect and locate the crossing and the contact of point `i` over the step.
    fn check_point(
        &mut self,
        case: &Case,
        i: usize,
        ends: &StepEnds<'_>,
        new: PointFix,
    ) -> StepEvents {
        let h = case.options.step_s;
        let t0 = ends.elapsed - h;
        let prev = self.prev[i];
        self.prev[i] = Some(PrevFix {
            across_m: new.across_m,
            clearance_m: new.clearance_m,
        });
        let mut crossing = None;
        if self.crossing.is_none() && new.across_m < 0.0 {
            let event = match prev {
                Some(p) if p.across_m >= 0.0 => {
                    let (tau, fix, _) = self.locate(case, i, ends, Boundary::Line, p.across_m, new);
                    Some(CrossingEvent {
                        elapsed_s: t0 + tau,
                        distance_up_pack_m: fix.along_m,
                        point_index: i,
                        located: true,
                    })
                }
                Some(_) => None,
                None => Some(CrossingEvent {
                    elapsed_s: ends.elapsed,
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
            let located = match prev {
                Some(p) if p.clearance_m > 0.0 => Some((
                    self.locate(case, i, ends, Boundary::Outline, p.clearance_m, new),
                    true,
                )),
                Some(_) => None,
                None => Some(((h, new, *ends.y1), false)),
            };
            if let Some(((tau, fix, y_at), located)) = located {
                let event = ContactEvent {
                    elapsed_s: t0 + tau,
                    distance_up_pack_m: fix.along_m,
                    point_index: i,
                    point_booster: Vector2::new(fix.mated.x, -fix.mated.y),
                    relative_speed_mps: self
                        .point_relative_velocity(case, i, &y_at, &ends.rotation(&y_at))
                        .norm(),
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
    #[inline(always)]
    fn state_at(&self, case: &Case, ends: &StepEnds<'_>, tau: f64) -> StateVector {
        let h = case.options.step_s;
        match case.options.integrator {
            Integrator::Rk4 => rk4_state(&self.dynamics, ends.y0, tau, ends.f0),
            Integrator::Legacy => ends.y0 + (ends.y1 - ends.y0) * (tau / h),
        }
    }

    /// Locate where point `i` crosses `boundary` inside the step, given the boundary's value
    /// at the step's start (`g0`) and the point's fix at its end: the time into the step, the
    /// fix and the state there.
    fn locate(
        &self,
        case: &Case,
        i: usize,
        ends: &StepEnds<'_>,
        boundary: Boundary,
        g0: f64,
        end: PointFix,
    ) -> (f64, PointFix, StateVector) {
        let h = case.options.step_s;
        let g1 = boundary.value(&end);
        match case.options.integrator {
            Integrator::Legacy => {
                // The seed's DIST: linear interpolation between the two step ends.
                let frac = g0 / (g0 - g1);
                let f0 = self.fix_with(case, i, ends.y0, &ends.rotation(ends.y0));
                let f1 = end;
                let lerp = |a: f64, b: f64| a + frac * (b - a);
                let fix = PointFix {
                    mated: f0.mated + (f1.mated - f0.mated) * frac,
                    along_m: lerp(f0.along_m, f1.along_m),
                    across_m: lerp(f0.across_m, f1.across_m),
                    clearance_m: lerp(f0.clearance_m, f1.clearance_m),
                };
                (frac * h, fix, self.state_at(case, ends, frac * h))
            }
            Integrator::Rk4 => {
                // Root finding on the integrator's own trajectory (a partial step from y0), by
                // Newton's method from the root of the cubic through both ends' values and rates.
                let fix_rate = |y: &StateVector| {
                    let rotation = ends.rotation(y);
                    let fix = self.fix_with(case, i, y, &rotation);
                    let rate = self.boundary_rate(case, i, y, &rotation, &fix, boundary);
                    (fix, rate)
                };
                let start = (g0, fix_rate(ends.y0).1);
                let end_rotation = ends.rotation(ends.y1);
                let finish = (
                    g1,
                    self.boundary_rate(case, i, ends.y1, &end_rotation, &end, boundary),
                );
                let at = |tau: f64| {
                    let y = self.state_at(case, ends, tau);
                    let (fix, rate) = fix_rate(&y);
                    (boundary.value(&fix), rate, (fix, y))
                };
                let root = newton_root(h, start, finish, 1e-13 * h.max(1e-3), at);
                let (fix, y) = match root.last {
                    Some((fix_y, 0.0)) => fix_y,
                    // The last correction, first order from the evaluated state.
                    Some(((_, y), s)) => {
                        let f = self.dynamics.forces_near(&y, None, &ends.near);
                        let y = y + self.dynamics.derivative_with(&y, &f) * s;
                        (fix_rate(&y).0, y)
                    }
                    None => {
                        let y = self.state_at(case, ends, root.tau);
                        (fix_rate(&y).0, y)
                    }
                };
                let tau = root.tau;
                (tau, fix, y)
            }
        }
    }

    /// How fast `boundary`'s value for point `i` changes at state `y` (where its fix is `fix`),
    /// m/s: the point's velocity in the mated frame along the value's gradient. `None` where the
    /// gradient is undefined (on the outline itself).
    fn boundary_rate(
        &self,
        case: &Case,
        i: usize,
        y: &StateVector,
        to_inertial: &Rotation2<f64>,
        fix: &PointFix,
        boundary: Boundary,
    ) -> Option<f64> {
        let velocity = self.to_mated * self.point_relative_velocity(case, i, y, to_inertial);
        let gradient = match boundary {
            Boundary::Line => case
                .vehicle
                .envelope
                .line_normal(side_of(&case.vehicle.data.tracked_points[i])),
            Boundary::Outline => case.vehicle.envelope.outline_gradient(fix.mated)?,
        };
        Some(gradient.dot(&velocity))
    }

    /// Velocity of tracked point `i` relative to the booster, seed frame, m/s, at state `y`
    /// (`to_inertial` is `body_to_inertial(y[THETA])`).
    fn point_relative_velocity(
        &self,
        case: &Case,
        i: usize,
        y: &StateVector,
        to_inertial: &Rotation2<f64>,
    ) -> Vector2<f64> {
        let p = &case.vehicle.data.tracked_points[i];
        let r = to_inertial * Vector2::new(p.x1_m, p.z1_m);
        // d/dt of R(-theta) r_b = -theta_dot J R r_b, with J = [[0, -1], [1, 0]].
        let spin = Vector2::new(r.y, -r.x) * y[idx::THETA_DOT];
        self.dynamics.relative_velocity(y, to_inertial) + spin
    }
}

/// `fixes` with point `i`'s fix added: the first point's fix, the smallest clearance.
fn merge_fix((first, clearance): (PointFix, f64), i: usize, fix: PointFix) -> (PointFix, f64) {
    (
        if i == 0 { fix } else { first },
        clearance.min(fix.clearance_m),
    )
}

/// The two ends of the step being checked, and the forces at its start.
struct StepEnds<'a> {
    y0: &'a StateVector,
    f0: &'a Forces,
    y1: &'a StateVector,
    /// The step's start as the reference for the attitude's sine and cosine inside the step.
    near: Reference,
    /// Elapsed time at the step's end, s.
    elapsed: f64,
}

impl StepEnds<'_> {
    /// `body_to_inertial` at a state inside the step.
    fn rotation(&self, y: &StateVector) -> Rotation2<f64> {
        body_to_inertial_from(self.near.sin_cos(y[idx::THETA]))
    }
}

/// The boundary an event is located on.
#[derive(Debug, Clone, Copy)]
enum Boundary {
    /// DIST's line: a fix's `across_m`.
    Line,
    /// The pack outline: a fix's `clearance_m`.
    Outline,
}

impl Boundary {
    fn value(self, fix: &PointFix) -> f64 {
        match self {
            Boundary::Line => fix.across_m,
            Boundary::Outline => fix.clearance_m,
        }
    }
}

/// Largest last Newton correction, as a fraction of the step, applied to the evaluated point by
/// first-order extrapolation instead of another evaluation: the extrapolation's error, of the
/// order of the correction squared over the time scale of the motion, is then far below the
/// root-finding tolerance.
pub const EXTRAPOLATED_CORRECTION: f64 = 1e-7;

/// A root found by [`newton_root`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root<T> {
    /// Where g vanishes, within the tolerance.
    pub tau: f64,
    /// The data of the point evaluated last, and the time from it to `tau` (zero when that point
    /// is the root; at most [`EXTRAPOLATED_CORRECTION`] steps otherwise). `None` when the root
    /// was not an evaluated point's neighbour (an end of the bracket, or Illinois's finish).
    pub last: Option<(T, f64)>,
}

/// A root of g on [0, h], given g and its rate at both ends (of opposite signs, or one zero),
/// to within `tol`. `eval(tau)` returns g, its rate (if defined) and data kept for the caller.
///
/// Newton's method from the root of the cubic Hermite model of g, kept inside the bracket; where
/// a Newton step would leave it, or a rate is undefined, [`illinois`] finishes on the bracket.
pub fn newton_root<T>(
    h: f64,
    (g0, rate0): (f64, Option<f64>),
    (g1, rate1): (f64, Option<f64>),
    tol: f64,
    eval: impl Fn(f64) -> (f64, Option<f64>, T),
) -> Root<T> {
    let root = |tau: f64, last: Option<(T, f64)>| Root { tau, last };
    if g0 == 0.0 {
        return root(0.0, None);
    }
    if g1 == 0.0 {
        return root(h, None);
    }
    let (mut a, mut ga, mut b, mut gb) = (0.0, g0, h, g1);
    let mut tau = match (rate0, rate1) {
        (Some(r0), Some(r1)) => hermite_root(g0, r0 * h, g1, r1 * h) * h,
        _ => g0 / (g0 - g1) * h,
    };
    for _ in 0..8 {
        let (g, rate, data) = eval(tau);
        if g == 0.0 {
            return root(tau, Some((data, 0.0)));
        }
        if (g > 0.0) == (ga > 0.0) {
            (a, ga) = (tau, g);
        } else {
            (b, gb) = (tau, g);
        }
        let step = rate.map(|r| -g / r).filter(|s| s.is_finite());
        let inside = |s: f64| tau + s > a.min(b) && tau + s < a.max(b);
        match step {
            // The correction is below the tolerance: this point is the root.
            Some(s) if s.abs() < tol => return root(tau, Some((data, 0.0))),
            Some(s) if s.abs() < EXTRAPOLATED_CORRECTION * h && inside(s) => {
                return root(tau + s, Some((data, s)))
            }
            Some(s) if inside(s) => tau += s,
            _ => break,
        }
    }
    let g = |tau: f64| eval(tau).0;
    root(illinois(g, a, b, ga, gb, tol), None)
}

/// The root in [0, 1] of the cubic Hermite polynomial with values `p0`, `p1` and slopes `m0`,
/// `m1` at 0 and 1 (p0, p1 of opposite signs); the linear root where Newton's method on the
/// cubic does not settle inside.
fn hermite_root(p0: f64, m0: f64, p1: f64, m1: f64) -> f64 {
    let linear = p0 / (p0 - p1);
    let mut s = linear;
    for _ in 0..6 {
        let (s2, s3) = (s * s, s * s * s);
        let p = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
            + (s3 - 2.0 * s2 + s) * m0
            + (3.0 * s2 - 2.0 * s3) * p1
            + (s3 - s2) * m1;
        let dp = (6.0 * s2 - 6.0 * s) * (p0 - p1)
            + (3.0 * s2 - 4.0 * s + 1.0) * m0
            + (3.0 * s2 - 2.0 * s) * m1;
        let next = s - p / dp;
        if !(next > 0.0 && next < 1.0) {
            return linear;
        }
        let settled = (next - s).abs() < 1e-15;
        s = next;
        if settled {
            break;
        }
    }
    s
}

/// The Illinois variant of regula falsi: a bracketed root of `f` on [a, b] with f(a) = fa and
/// f(b) = fb of opposite signs (or one zero), to within `tol` of it. Superlinear, never leaves
/// the bracket.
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
    let mut last_evaluated = f64::NAN;
    for _ in 0..100 {
        c = (a * fb - b * fa) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        // Converged when the estimate moves by less than the tolerance (it is returned without
        // another evaluation) or the bracket is narrower than it.
        if (c - last_evaluated).abs() < tol {
            return c;
        }
        let fc = f(c);
        last_evaluated = c;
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
    fn newton_root_converges_from_the_hermite_model() {
        // g(t) = cos(t) - 0.5 on [0, 2]: root at pi/3, rate -sin(t).
        let g = |t: f64| (t.cos() - 0.5, Some(-t.sin()), t);
        let evaluations = std::cell::Cell::new(0);
        let eval = |t: f64| {
            evaluations.set(evaluations.get() + 1);
            g(t)
        };
        let end = (2f64.cos() - 0.5, Some(-2f64.sin()));
        let root = newton_root(2.0, (0.5, Some(0.0)), end, 1e-14, eval);
        assert!(
            (root.tau - std::f64::consts::FRAC_PI_3).abs() < 1e-14,
            "{root:?}"
        );
        let (evaluated, offset) = root.last.unwrap();
        assert_eq!(evaluated + offset, root.tau);
        assert!(offset.abs() <= EXTRAPOLATED_CORRECTION * 2.0);
        assert!(evaluations.get() <= 4, "{} evaluations", evaluations.get());
        // Without rates it still converges (regula falsi start, Illinois finish).
        let root = newton_root(2.0, (0.5, None), (2f64.cos() - 0.5, None), 1e-14, |t| {
            (t.cos() - 0.5, None, ())
        });
        assert!(
            (root.tau - std::f64::consts::FRAC_PI_3).abs() < 1e-13,
            "{root:?}"
        );
    }

    #[test]
    fn illinois_finds_roots_inside_the_bracket() {
        let r = illinois(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0, 1e-15);
        assert!((r - 2f64.sqrt()).abs() < 1e-12, "{r}");
        let r = illinois(|x| (x - 0.3f64).powi(3), 0.0, 1.0, -0.027, 0.343, 1e-15);
        assert!((r - 0.3).abs() < 1e-4, "{r}");
    }
}
