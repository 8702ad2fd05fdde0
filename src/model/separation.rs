//! The [`Separation`] stepper: one separation, advanced step by step by every front end (the CLI,
//! the ROS node, bag replay, sweeps), and its batch runner [`Case::run`].
//!
//! Each step yields a [`Sample`] (the report's Table 3 quantities, SI) and, once per run, the
//! envelope crossing (the report's DISTIN) and the contact with the pack outline, each located
//! inside its step: by root finding on the integrated trajectory for `rk4`, by the report's linear
//! interpolation between the step ends for `legacy`.

use super::angles::Reference;
use super::breakpoints::{rk4_across_breakpoints, Breakpoints, Knot};
use super::contact::{ContactCheck, Frames, Kinematics, Step};
pub use super::contact::{ContactEvent, FeatureNames};
use super::dynamics::{
    body_to_inertial_from, idx, inertial_to_body, Conditions, Dynamics, Forces, State, StateVector,
};
use super::envelope::{side_of, Envelope, PointFix};
use super::geometry::Feature;
use super::integrator::{advance_from, rk4_state, Integrator};
use super::roots::newton_root;
use super::tables::Table1;
use super::vehicle::Vehicle;
use super::{require_positive, AeroMode, ModelError};
use nalgebra::{Rotation2, Vector2};
use std::sync::Arc;

/// The report's integration step, s (2^-8).
pub const DEFAULT_STEP_S: f64 = 0.003_906_25;
/// The report's stop time TSTOP, s.
pub const DEFAULT_DURATION_S: f64 = 0.16;
/// Most steps one run may take.
pub const MAX_STEPS: u64 = 10_000_000;
/// DIST is called at the step ends after this elapsed time, s, for every vehicle: the report's
/// `IF(TIME .LE. 0.0195313) GO TO 201` (the envelope-line crossing and DISTIN are its
/// quantities). The whole-outline contact check has the vehicle's own window
/// (`envelope.check_after_s`).
pub const DIST_FIRST_CALL_S: f64 = 0.0195313;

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
        // The first step boundary at or after the stop time (NOSECAP's IF(TIME-TSTOP)24,251,251),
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
        Ok(run.summary(self, run.sample(self)))
    }

    /// The trajectory alone: the same integrator steps as [`Self::run`] (for `rk4`, split at the
    /// tables' breakpoints), without DIST, the contact check or any sample; the final state, bit
    /// for bit [`Self::run`]'s. What the benchmarks set the checks' cost against.
    pub fn trajectory(&self) -> Result<StateVector, ModelError> {
        let mut run = Run::new(self)?;
        let mut knots = std::mem::take(&mut run.knots);
        for _ in 0..run.total_steps {
            (run.y, run.forces) =
                run.integrate(self.options.integrator, self.options.step_s, &mut knots);
        }
        Ok(run.y)
    }

    /// [`Self::run`] with the contact check's running bounds off: every point of the outlines
    /// is bounded on its step's lines, and searched where they do not clear it, at every step.
    /// The same summary, bit for bit, at a higher cost (what the tests of the bounds compare).
    pub fn run_without_running_bounds(&self) -> Result<RunSummary, ModelError> {
        let mut run = Run::new(self)?;
        run.check = run.check.without_running_bounds();
        run.pre = run.pre.map(ContactCheck::without_running_bounds);
        while run.advance(self)?.is_some() {}
        Ok(run.summary(self, run.sample(self)))
    }
}

/// The booster-frame view of the cap (REP-103): x along the booster axis toward the nose, z
/// perpendicular in the pitch plane (minus the report's body Z1), from the mated CG position.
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

/// One instant of a separation: NOSECAP's printout quantities, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Steps taken.
    pub step: u64,
    /// Elapsed time since separation, s.
    pub elapsed_s: f64,
    /// `[X, Z, theta, theta_dot, U1, W1]` in the report's frames.
    pub y: StateVector,
    pub forces: Forces,
    /// Cap CG velocity in the inertial axes (U1I, W1I), m/s.
    pub inertial_velocity: Vector2<f64>,
    /// Cap CG velocity relative to the booster (U, W), m/s.
    pub relative_velocity: Vector2<f64>,
    /// Flight-path angle of the cap, rad (FPA, climbing positive).
    pub flight_path_angle_rad: f64,
    /// Point P (base edge at -Z1) relative to the mated CG, the report's frame (XP, ZP), m.
    pub point_p: Vector2<f64>,
    /// Point Q (base edge at +Z1), the report's frame (XQ, ZQ), m.
    pub point_q: Vector2<f64>,
    pub booster: BoosterFrame,
    /// The first tracked point (the thruster-post corner) against the envelope.
    pub corner: PointFix,
    /// Smallest signed clearance of the outlines, m (positive outside the pack).
    pub clearance_m: f64,
    /// Whether the contact check's window has started (elapsed >= the vehicle's
    /// `envelope.check_after_s`; from t = 0 when that is 0).
    pub checking: bool,
}

/// DIST's event: the first crossing of the envelope line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossingEvent {
    pub elapsed_s: f64,
    /// Distance up the pack side from its base corner, m (the report's DISTIN).
    pub distance_up_pack_m: f64,
    pub point_index: usize,
    /// False when the point was already across at the first check (nothing to interpolate).
    pub located: bool,
}

/// A step's result: what one step of the stepper yields, its sample and its events.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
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

/// The clearance before the contact check's window: tracked continuously as in the window, but
/// an overlap there is no contact (it is reported here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreCheck {
    /// The window's start (the vehicle's `envelope.check_after_s`), s.
    pub until_s: f64,
    /// Smallest clearance of the outlines before it, m (negative: they overlap).
    pub min_clearance_m: f64,
    /// When it happened, s.
    pub elapsed_s: f64,
    /// The cap's and the pack's features there (nearest to each other).
    pub cap_feature: Feature,
    pub pack_feature: Feature,
}

impl FeatureNames for PreCheck {
    fn features(&self) -> (Feature, Feature) {
        (self.cap_feature, self.pack_feature)
    }
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub outcome: Outcome,
    pub crossing: Option<CrossingEvent>,
    pub contact: Option<ContactEvent>,
    /// Smallest clearance over the check window, m (from `envelope.check_after_s` on).
    pub min_clearance_m: f64,
    pub min_clearance_elapsed_s: f64,
    /// The clearance before the window (None when the window starts at 0).
    pub pre_check: Option<PreCheck>,
    pub final_sample: Sample,
    pub clamps: ClampCounts,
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

    /// Attitude at separation, rad (the report's TH11).
    pub fn theta0_rad(&self) -> f64 {
        self.run.dynamics.theta0_rad
    }

    /// Booster velocity (U1B, W1B), m/s.
    pub fn booster_velocity(&self) -> Vector2<f64> {
        self.run.dynamics.booster_velocity
    }

    /// The cap outline in the booster frame (x, z), m, at the current state.
    pub fn cap_outline_booster(&self) -> Vec<Vector2<f64>> {
        self.run.cap_outline_booster(&self.case)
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
    pub fn step(&mut self) -> Result<Option<StepResult>, ModelError> {
        let Some((crossing, contact)) = self.run.advance(&self.case)? else {
            return Ok(None);
        };
        self.current = self.run.sample(&self.case);
        Ok(Some(StepResult {
            sample: self.current,
            crossing,
            contact,
            finished: self.is_finished(),
        }))
    }

    /// The results of the remaining steps, in order: what [`Self::step`] yields at each, until
    /// the last step; an error is the last item.
    pub fn steps(&mut self) -> impl Iterator<Item = Result<StepResult, ModelError>> + '_ {
        let mut failed = false;
        std::iter::from_fn(move || {
            if failed {
                return None;
            }
            self.step().inspect_err(|_| failed = true).transpose()
        })
    }

    /// The run's samples from here: the current one (the initial sample before the first step),
    /// then each remaining step's ([`Self::steps`]); an error is the last item.
    pub fn samples(&mut self) -> impl Iterator<Item = Result<Sample, ModelError>> + '_ {
        let current = self.current;
        std::iter::once(Ok(current)).chain(self.steps().map(|r| r.map(|out| out.sample)))
    }

    /// The summary so far (final once the run is finished).
    pub fn summary(&self) -> RunSummary {
        self.run.summary(&self.case, self.current)
    }

    /// The states inside the last step where `rk4` split it at a table breakpoint (see
    /// [`super::breakpoints`]), as samples (`step` is the steps taken before them), in order;
    /// empty for most steps. With the step's ends they are the pieces the contact check covers.
    pub fn knot_samples(&self) -> Vec<Sample> {
        self.run.knot_samples(&self.case)
    }

    /// The smallest clearance over the check window, m (infinite before it starts).
    pub fn min_clearance_m(&self) -> f64 {
        self.run.check.min_clearance_m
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
    step: u64,
    total_steps: u64,
    /// Each tracked point's DIST `across` at the previous check (None before the first).
    prev: Vec<Option<f64>>,
    crossing: Option<CrossingEvent>,
    /// The continuous contact check of the outlines over the window (the contact, the run's
    /// minimum clearance).
    check: ContactCheck,
    /// The same before the window (its minimum only; None when the window starts at 0).
    pre: Option<ContactCheck>,
    /// The cap's kinematics at `y`, once the checks have started.
    kinematics: Option<Kinematics>,
    clamps: ClampCounts,
    /// Where the right-hand side has a kink (`rk4` only: its steps are split there; see
    /// [`super::breakpoints`]).
    breakpoints: Breakpoints,
    /// Where the last step was split (its interior knots, in order; empty for most steps).
    knots: Vec<Knot>,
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
        let breakpoints = match case.options.integrator {
            Integrator::Rk4 => Breakpoints::of(&dynamics),
            Integrator::Legacy => Breakpoints::default(),
        };
        Ok(Self {
            to_mated: inertial_to_body(dynamics.theta0_rad),
            dynamics,
            y: state.y,
            forces,
            step: 0,
            total_steps,
            prev: vec![None; n],
            crossing: None,
            check: ContactCheck::new(&case.vehicle),
            pre: (case.vehicle.envelope.check_after_s > 0.0)
                .then(|| ContactCheck::new(&case.vehicle).tracking_only()),
            kinematics: None,
            clamps: ClampCounts::default(),
            breakpoints,
            knots: Vec::with_capacity(super::breakpoints::MAX_KNOTS_PER_STEP),
        })
    }

    fn is_finished(&self) -> bool {
        self.step >= self.total_steps
    }

    /// The integrator's step of `h` from the current state: the state and forces at its end,
    /// and in `knots` where it was split (cleared first).
    #[inline(always)]
    fn integrate(
        &self,
        integrator: Integrator,
        h: f64,
        knots: &mut Vec<Knot>,
    ) -> (StateVector, Forces) {
        let (y0, f0) = (&self.y, &self.forces);
        let (y1, f1) = advance_from(integrator, &self.dynamics, y0, h, f0);
        knots.clear();
        if self.breakpoints.is_empty() {
            (y1, f1)
        } else {
            rk4_across_breakpoints(
                &self.dynamics,
                &self.breakpoints,
                (y0, f0),
                h,
                (y1, f1),
                knots,
            )
        }
    }

    /// Advance one step and check the envelope. `Ok(None)` once the run is finished.
    fn advance(&mut self, case: &Case) -> Result<Option<StepEvents>, ModelError> {
        if self.is_finished() {
            return Ok(None);
        }
        let h = case.options.step_s;
        let (y0, f0) = (self.y, self.forces);
        // Kept apart from `self` for the step (its checks borrow both), and put back after.
        let mut knots = std::mem::take(&mut self.knots);
        let (y1, f1) = self.integrate(case.options.integrator, h, &mut knots);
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

        let t0 = elapsed - h;
        let mut events: StepEvents = (None, None);
        let step_ends = StepEnds {
            y0: &y0,
            f0: &f0,
            y1: &y1,
            knots: &knots,
            near: Dynamics::reference(&y0, &f0),
            elapsed,
        };
        if elapsed > DIST_FIRST_CALL_S {
            let to_inertial = body_to_inertial_from(f1.attitude_sin_cos);
            for i in 0..case.vehicle.data.tracked_points.len() {
                let fix = self.along_across_with(case, i, &y1, &to_inertial);
                let crossing = self.check_crossing(case, i, &step_ends, fix);
                events.0 = events.0.or(crossing);
            }
        }
        // The contact check, piece by piece where the step was split (each piece smooth).
        let end = self.kinematics_of(&y1, &f1);
        let mut start = match self.kinematics {
            Some(k) => k,
            None => self.kinematics_of(&y0, &f0),
        };
        let frames = Frames {
            to_mated: self.to_mated,
        };
        let dynamics = &self.dynamics;
        let mut from = (0.0, &y0, &f0);
        for i in 0..=knots.len() {
            let (tau1, piece_end) = match knots.get(i) {
                Some(k) => (k.tau_s, self.kinematics_of(&k.y, &k.forces)),
                None => (h, end),
            };
            let (tau0, ya, fa) = from;
            let (piece_t0, piece_h) = (t0 + tau0, tau1 - tau0);
            // The window starts at exactly `check_after_s` on the continuous trajectory: the
            // piece containing that instant is checked from there; before it, the clearance is
            // tracked.
            let (window, pre) = spans(case.vehicle.envelope.check_after_s, piece_t0, piece_h);
            let step_view = Step {
                start: &start,
                end: &piece_end,
                t0: piece_t0,
                h: piece_h,
            };
            let refine = |tau: f64| {
                let y = rk4_state(dynamics, ya, tau, fa);
                kinematics_at(dynamics, &y, &step_ends.rotation(&y))
            };
            let refine: Option<&dyn Fn(f64) -> Kinematics> = match case.options.integrator {
                Integrator::Rk4 => Some(&refine),
                Integrator::Legacy => None,
            };
            if let (Some(span), Some(pre)) = (pre, self.pre.as_mut()) {
                pre.step(&case.vehicle, &frames, &step_view, refine, span);
            }
            if let Some(span) = window {
                let contact = self
                    .check
                    .step(&case.vehicle, &frames, &step_view, refine, span);
                events.1 = events.1.or(contact);
            }
            start = piece_end;
            if let Some(k) = knots.get(i) {
                from = (k.tau_s, &k.y, &k.forces);
            }
        }
        self.knots = knots;
        self.kinematics = Some(end);
        self.y = y1;
        self.forces = f1;
        self.step = step;
        Ok(Some(events))
    }

    /// The cap's kinematics at state `y` with the forces `f` there.
    #[inline(always)]
    fn kinematics_of(&self, y: &StateVector, f: &Forces) -> Kinematics {
        let rotation = body_to_inertial_from(f.attitude_sin_cos);
        let d = self.dynamics.derivative_with(y, f);
        let body_velocity = Vector2::new(y[idx::U1], y[idx::W1]);
        Kinematics {
            acceleration: Vector2::new(d[idx::U1], d[idx::W1]).norm()
                + y[idx::THETA_DOT].abs() * body_velocity.norm(),
            angular_acceleration: d[idx::THETA_DOT],
            ..self.kinematics_at(y, &rotation)
        }
    }

    #[inline(always)]
    fn kinematics_at(&self, y: &StateVector, rotation: &Rotation2<f64>) -> Kinematics {
        kinematics_at(&self.dynamics, y, rotation)
    }

    /// The first tracked point's fix and the smallest clearance of the outlines, at state `y`
    /// with forces `forces` there.
    fn fixes(&self, case: &Case, y: &StateVector, forces: &Forces) -> (PointFix, f64) {
        let to_inertial = body_to_inertial_from(forces.attitude_sin_cos);
        let first = if case.vehicle.data.tracked_points.is_empty() {
            PointFix::default()
        } else {
            self.fix_with(case, 0, y, &to_inertial)
        };
        let frames = Frames {
            to_mated: self.to_mated,
        };
        let k = self.kinematics_at(y, &to_inertial);
        (first, self.check.clearance_now(&case.vehicle, &frames, &k))
    }

    /// The cap outline in the booster frame (x, z), m, at the current state.
    fn cap_outline_booster(&self, case: &Case) -> Vec<Vector2<f64>> {
        let to_inertial = body_to_inertial_from(self.forces.attitude_sin_cos);
        let frames = Frames {
            to_mated: self.to_mated,
        };
        frames.cap_outline_booster(
            &case.vehicle.cap,
            &self.kinematics_at(&self.y, &to_inertial),
        )
    }

    /// The sample at the current state.
    fn sample(&self, case: &Case) -> Sample {
        let elapsed = self.step as f64 * case.options.step_s;
        self.sample_of(case, &self.y, &self.forces, self.step, elapsed)
    }

    /// The samples at the knots inside the last step (where it was split), in order.
    fn knot_samples(&self, case: &Case) -> Vec<Sample> {
        let step = self.step.saturating_sub(1);
        let t0 = step as f64 * case.options.step_s;
        self.knots
            .iter()
            .map(|k| self.sample_of(case, &k.y, &k.forces, step, t0 + k.tau_s))
            .collect()
    }

    /// The sample at state `y` (forces `forces` there), `step` steps and `elapsed` s in.
    fn sample_of(
        &self,
        case: &Case,
        y: &StateVector,
        forces: &Forces,
        step: u64,
        elapsed: f64,
    ) -> Sample {
        let theta = y[idx::THETA];
        let to_inertial = body_to_inertial_from(forces.attitude_sin_cos);
        let inertial = self.dynamics.inertial_velocity(y, &to_inertial);
        let relative = inertial - self.dynamics.booster_velocity;
        let g = &case.vehicle.data.geometry;
        let cg = Vector2::new(y[idx::X], y[idx::Z]);
        let point_p = cg + to_inertial * Vector2::new(-g.base_offset_m, -g.base_half_width_m);
        let point_q = cg + to_inertial * Vector2::new(-g.base_offset_m, g.base_half_width_m);
        let pos = self.to_mated * cg;
        let vel = self.to_mated * relative;
        let (corner, clearance_m) = self.fixes(case, y, forces);
        Sample {
            step,
            elapsed_s: elapsed,
            y: *y,
            forces: *forces,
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
            checking: elapsed >= case.vehicle.envelope.check_after_s,
        }
    }

    /// The summary so far, ending at `final_sample` (the sample at the current state).
    fn summary(&self, case: &Case, final_sample: Sample) -> RunSummary {
        debug_assert_eq!(final_sample.step, self.step);
        RunSummary {
            outcome: if self.check.contact.is_some() {
                Outcome::Contact
            } else {
                Outcome::Cleared
            },
            crossing: self.crossing,
            contact: self.check.contact,
            min_clearance_m: if self.check.min_clearance_m.is_finite() {
                self.check.min_clearance_m
            } else {
                final_sample.clearance_m
            },
            min_clearance_elapsed_s: self.check.min_clearance_elapsed_s,
            pre_check: self.pre.as_ref().and_then(|pre| {
                let (cap_feature, pack_feature) = pre.min_features(&case.vehicle)?;
                Some(PreCheck {
                    until_s: case.vehicle.envelope.check_after_s,
                    min_clearance_m: pre.min_clearance_m,
                    elapsed_s: pre.min_clearance_elapsed_s,
                    cap_feature,
                    pack_feature,
                })
            }),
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
        let booster_rel =
            Vector2::new(y[idx::X], y[idx::Z]) + to_inertial * Vector2::new(p.x1_m, p.z1_m);
        self.to_mated * booster_rel
    }

    #[inline(always)]
    fn fix_with(
        &self,
        case: &Case,
        i: usize,
        y: &StateVector,
        to_inertial: &Rotation2<f64>,
    ) -> PointFix {
        let side = side_of(case.vehicle.data.tracked_points[i].z1_m);
        case.vehicle
            .envelope
            .fix(self.point_mated(case, i, y, to_inertial), side)
    }

    /// Tracked point `i`'s DIST coordinates (along, across) at state `y`.
    #[inline(always)]
    fn along_across_with(
        &self,
        case: &Case,
        i: usize,
        y: &StateVector,
        to_inertial: &Rotation2<f64>,
    ) -> (f64, f64) {
        let side = side_of(case.vehicle.data.tracked_points[i].z1_m);
        case.vehicle
            .envelope
            .along_across(self.point_mated(case, i, y, to_inertial), side)
    }

    /// Detect and locate DIST's crossing of point `i` over the step; `new` is its (along,
    /// across) at the step's end.
    fn check_crossing(
        &mut self,
        case: &Case,
        i: usize,
        ends: &StepEnds<'_>,
        new: (f64, f64),
    ) -> Option<CrossingEvent> {
        let h = case.options.step_s;
        let t0 = ends.elapsed - h;
        let prev = self.prev[i];
        self.prev[i] = Some(new.1);
        if self.crossing.is_some() || new.1 >= 0.0 {
            return None;
        }
        let event = match prev {
            Some(p) if p >= 0.0 => {
                let (tau, along) = self.locate(case, i, ends, p, new);
                Some(CrossingEvent {
                    elapsed_s: t0 + tau,
                    distance_up_pack_m: along,
                    point_index: i,
                    located: true,
                })
            }
            Some(_) => None,
            None => Some(CrossingEvent {
                elapsed_s: ends.elapsed,
                distance_up_pack_m: new.0,
                point_index: i,
                located: false,
            }),
        };
        self.crossing = event;
        event
    }

    /// The state a fraction of the way through the step: the integrator's own trajectory for
    /// `rk4` (a step of `tau` from y0), linear between the step ends for `legacy`.
    #[inline(always)]
    fn state_at(&self, case: &Case, ends: &StepEnds<'_>, tau: f64) -> StateVector {
        let h = case.options.step_s;
        match case.options.integrator {
            Integrator::Rk4 => match ends.knots.iter().rev().find(|k| k.tau_s <= tau) {
                Some(k) => rk4_state(&self.dynamics, &k.y, tau - k.tau_s, &k.forces),
                None => rk4_state(&self.dynamics, ends.y0, tau, ends.f0),
            },
            Integrator::Legacy => ends.y0 + (ends.y1 - ends.y0) * (tau / h),
        }
    }

    /// Locate where point `i` crosses DIST's line inside the step, given its `across` at the
    /// step's start (`g0`) and its (along, across) at the end: the time into the step and the
    /// distance up the side there.
    fn locate(
        &self,
        case: &Case,
        i: usize,
        ends: &StepEnds<'_>,
        g0: f64,
        end: (f64, f64),
    ) -> (f64, f64) {
        let h = case.options.step_s;
        let g1 = end.1;
        match case.options.integrator {
            Integrator::Legacy => {
                // NOSECAP's DIST: linear interpolation between the two step ends.
                let frac = g0 / (g0 - g1);
                let a0 = self
                    .along_across_with(case, i, ends.y0, &ends.rotation(ends.y0))
                    .0;
                (frac * h, a0 + frac * (end.0 - a0))
            }
            Integrator::Rk4 => {
                // Root finding on the integrator's own trajectory (a partial step from y0), by
                // Newton's method from the root of the cubic through both ends' values and rates.
                let normal = case
                    .vehicle
                    .envelope
                    .line_normal(side_of(case.vehicle.data.tracked_points[i].z1_m));
                let fix_rate = |y: &StateVector| {
                    let rotation = ends.rotation(y);
                    let fix = self.along_across_with(case, i, y, &rotation);
                    let velocity =
                        self.to_mated * self.point_relative_velocity(case, i, y, &rotation);
                    (fix, Some(normal.dot(&velocity)))
                };
                let start = (g0, fix_rate(ends.y0).1);
                let finish = (g1, fix_rate(ends.y1).1);
                let at = |tau: f64| {
                    let y = self.state_at(case, ends, tau);
                    let (fix, rate) = fix_rate(&y);
                    (fix.1, rate, (fix, y))
                };
                let root = newton_root(h, start, finish, 1e-13 * h.max(1e-3), at);
                let along = match root.last {
                    Some(((fix, _), 0.0)) => fix.0,
                    // The last correction, first order from the evaluated state.
                    Some(((_, y), s)) => {
                        let f = self.dynamics.forces_near(&y, None, &ends.near);
                        let y = y + self.dynamics.derivative_with(&y, &f) * s;
                        fix_rate(&y).0 .0
                    }
                    None => {
                        let y = self.state_at(case, ends, root.tau);
                        fix_rate(&y).0 .0
                    }
                };
                (root.tau, along)
            }
        }
    }

    /// Velocity of tracked point `i` relative to the booster, the report's frame, m/s, at state `y`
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

/// A part of a step, as fractions of it (from, to).
type Span = (f64, f64);

/// The parts of the step `[t0, t0 + h]` (fractions of it) the contact check covers and the
/// clearance before the window is tracked over, for a window starting at `check_after_s`: the
/// step containing that instant is split there (the window from it; with `check_after_s = 0`
/// the first step is the window's whole).
fn spans(check_after_s: f64, t0: f64, h: f64) -> (Option<Span>, Option<Span>) {
    if check_after_s <= t0 {
        return (Some((0.0, 1.0)), None);
    }
    let from = (check_after_s - t0) / h;
    if from >= 1.0 {
        (None, Some((0.0, 1.0)))
    } else {
        (Some((from, 1.0)), Some((0.0, from)))
    }
}

/// The cap's position and velocity at state `y` (no accelerations); `rotation` is
/// `body_to_inertial(y[THETA])`.
#[inline(always)]
fn kinematics_at(dynamics: &Dynamics, y: &StateVector, rotation: &Rotation2<f64>) -> Kinematics {
    Kinematics {
        cg: Vector2::new(y[idx::X], y[idx::Z]),
        rotation: *rotation,
        velocity: dynamics.relative_velocity(y, rotation),
        rate: y[idx::THETA_DOT],
        acceleration: 0.0,
        angular_acceleration: 0.0,
    }
}

/// A position relative to the mated CG in the report's frame (X, Z, as [`Sample::point_p`]) in
/// the booster frame (x, z), m, for a separation whose attitude at separation is `theta0_rad`.
pub fn mated_to_booster(theta0_rad: f64, v: Vector2<f64>) -> Vector2<f64> {
    let mated = inertial_to_body(theta0_rad) * v;
    Vector2::new(mated.x, -mated.y)
}

/// A cap body point (x1, z1 from the CG, m) in the booster frame (x, z), m, at `sample`, for
/// a separation whose attitude at separation is `theta0_rad`.
pub fn booster_point(theta0_rad: f64, sample: &Sample, body: Vector2<f64>) -> Vector2<f64> {
    let cg = Vector2::new(sample.y[idx::X], sample.y[idx::Z]);
    let booster_rel = cg + body_to_inertial_from(sample.forces.attitude_sin_cos) * body;
    mated_to_booster(theta0_rad, booster_rel)
}

/// The cap base's ends P and Q (the report's XP, ZP and XQ, ZQ) in the booster frame (x, z), m,
/// at `sample` (see [`mated_to_booster`]).
pub fn base_points_booster(theta0_rad: f64, sample: &Sample) -> [Vector2<f64>; 2] {
    [
        mated_to_booster(theta0_rad, sample.point_p),
        mated_to_booster(theta0_rad, sample.point_q),
    ]
}

/// The cap outline in the booster frame (x, z), m, at `sample` (see [`booster_point`]).
pub fn cap_outline_booster(
    vehicle: &Vehicle,
    theta0_rad: f64,
    sample: &Sample,
) -> Vec<Vector2<f64>> {
    vehicle
        .cap
        .vertices()
        .iter()
        .map(|b| booster_point(theta0_rad, sample, *b))
        .collect()
}

/// The two ends of the step being checked, and the forces at its start.
struct StepEnds<'a> {
    y0: &'a StateVector,
    f0: &'a Forces,
    y1: &'a StateVector,
    /// Where the step was split (see [`super::breakpoints`]).
    knots: &'a [Knot],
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_count_is_the_first_boundary_at_or_after_the_stop_time() {
        let o = RunOptions::default();
        // 0.16 / 2^-8 = 40.96: NOSECAP's loop stops after step 41 (t = 0.16015625 s).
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
}
