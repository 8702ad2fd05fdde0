//! Continuous contact of the cap outline with the pack outline.
//!
//! Contact is an overlap of the two outlines in the pitch plane; it first happens where a vertex
//! of one meets the other (in 2-D vertex-edge contacts cover edge-edge ones), so the check follows
//! every vertex of the cap outline against the pack outline (in the booster-fixed mated frame)
//! and, when the cap outline is a region, every vertex of the pack outline against the cap outline
//! (in the cap's body frame). The clearance is the smallest of these signed distances.
//!
//! Between step ends a point follows the integrator's own continuous trajectory: the cubic
//! Hermite curve through its positions and velocities at both ends (the dense output of the step),
//! refined, for `rk4`, by partial RK4 steps from the step's start where a contact is located.
//! Per step and point, cheapest first:
//! 1. a running lower bound of the point's clearance, lowered each step by the most the point
//!    can move in a step (speed bound times the step); a point far from the other outline is
//!    passed over without computing anything about it. For a cap vertex against a convex pack
//!    outline a second one: the pack line with the largest value at the point when it was last
//!    evaluated (its "witness"). The signed distance to a convex region is at least any of its
//!    supporting lines' values, everywhere, and a line's value moves at the point's velocity
//!    along its normal: at least the CG velocity's smaller end value along it, less the
//!    velocity's change over the step, less the spin's `rate * radius`. Lowered by that each
//!    step (once per line and step, shared by every vertex), it stays a lower bound of the
//!    clearance over every step; a vertex gliding along a pack side is passed over for as long
//!    as it does not close on that side. A cap vertex's two bounds are not lowered one by one:
//!    the check sums the per-step falls once per step for all of them (`Travel`), and a vertex
//!    keeps its bounds plus the sums when they were set, so passing it over costs a few
//!    subtractions and one comparison;
//! 2. the convex parts' supporting lines: each line's value is linear in the position, so over
//!    the step it is at least the smaller end value less `h^2/8` times the point's acceleration
//!    bound; the smallest over the parts of the largest over their lines bounds the clearance
//!    from below over the whole step;
//! 3. where neither bound clears the point (above zero before the contact, and above the run's
//!    minimum so far), against a convex outline the step's end is the minimum when the
//!    supporting line through its nearest boundary point shows the clearance still falling
//!    faster than the curve can turn (`end_minimum`); otherwise the Hermite curve is sampled,
//!    every interval whose bounds (Lipschitz, and the supporting lines) may hold a value below
//!    the least sample and the run's minimum, or below zero, is searched for its minimum
//!    (golden section), and a negative minimum is a contact whose first instant is located by
//!    [`newton_root`] on the integrator's trajectory. Against a convex outline an interval is
//!    first bounded by the supporting lines through its ends' nearest boundary points
//!    (`Interval::shortcut`): where they show its least value at one of its ends, or above what
//!    the search looks for, the search would return that end or change nothing, and is not run
//!    (the same result, bit for bit). Against the cap outline, which is not convex, outside it,
//!    the same bound is taken per convex part through each part's nearest points (the distance
//!    to a union is the least distance to its parts): where it is positive and above what the
//!    search looks for, the search is not run.
//!
//! The check runs over a window starting at an exact instant (the vehicle's `check_after_s`):
//! the step containing it is checked from there on the same curve restricted to that part
//! ([`ContactCheck::step`]'s `span`), its bounds still taken over the whole step; a point inside
//! the other outline at the window's first instant is a contact there. Every point that dips
//! into the other outline in a step is located, and the earliest is the contact. Before the
//! window a second check ([`ContactCheck::tracking_only`]) tracks the minimum clearance only.
//!
//! The speed and acceleration bounds, and the witness lines' rates, take the larger of the two
//! ends' values plus their change over the step: they assume the accelerations do not reverse
//! inside a step, which holds when the forces vary on the time scale of the flow (tens of ms)
//! rather than of the step. The running bounds also serve [`ContactCheck::clearance_now`] (the
//! clearance of the samples): a point whose bound is not below the least distance computed is
//! not computed.

use super::geometry::{Feature, Outline};
use super::roots::{golden_min, newton_root, Hermite};
use super::vehicle::Vehicle;
use nalgebra::{Rotation2, Vector2};

/// The motion of the cap at one instant, booster-relative, in the report's frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// CG position relative to the mated CG, the report's frame (X, Z), m.
    pub cg: Vector2<f64>,
    /// Body -> the report's frame.
    pub rotation: Rotation2<f64>,
    /// CG velocity relative to the booster, the report's frame, m/s.
    pub velocity: Vector2<f64>,
    /// Pitch rate theta', rad/s.
    pub rate: f64,
    /// Bound of the CG's acceleration relative to the booster, m/s^2.
    pub acceleration: f64,
    /// Pitch acceleration theta'', rad/s^2.
    pub angular_acceleration: f64,
}

impl Kinematics {
    /// `omega x r` in the report's sign convention (theta nose-up, Z down).
    #[inline(always)]
    fn spin(&self, r: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(r.y, -r.x) * self.rate
    }

    /// A body point's velocity relative to the booster, the report's frame, m/s.
    #[inline(always)]
    pub fn point_velocity(&self, body: Vector2<f64>) -> Vector2<f64> {
        self.velocity + self.spin(self.rotation * body)
    }
}

/// The frames the check works in: the report's frame to the mated frame.
#[derive(Debug, Clone, Copy)]
pub struct Frames {
    /// The report's frame (inertial, booster-relative) -> mated body frame.
    pub to_mated: Rotation2<f64>,
}

impl Frames {
    /// Cap body point `b`: position and velocity in the mated frame.
    #[inline(always)]
    fn cap_point(&self, k: &Kinematics, b: Vector2<f64>) -> (Vector2<f64>, Vector2<f64>) {
        let r = k.rotation * b;
        (
            self.to_mated * (k.cg + r),
            self.to_mated * (k.velocity + k.spin(r)),
        )
    }

    /// Pack point `p` (mated frame): position and velocity in the cap's body frame.
    #[inline(always)]
    fn pack_point(&self, k: &Kinematics, p: Vector2<f64>) -> (Vector2<f64>, Vector2<f64>) {
        let r = self.to_mated.inverse() * p - k.cg;
        let inv = k.rotation.inverse();
        (inv * r, -(inv * (k.velocity + k.spin(r))))
    }

    /// Cap outline, booster frame (REP-103: x = x1, z = -z1 of the mated frame), at `k`.
    pub fn cap_outline_booster(&self, cap: &Outline, k: &Kinematics) -> Vec<Vector2<f64>> {
        cap.vertices()
            .iter()
            .map(|b| {
                let m = self.cap_point(k, *b).0;
                Vector2::new(m.x, -m.y)
            })
            .collect()
    }
}

/// The first contact of the cap outline with the pack outline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    pub elapsed_s: f64,
    /// The contact point's distance up the pack side (DIST's coordinate, on its side of the
    /// axis), m.
    pub distance_up_pack_m: f64,
    /// The cap's feature in contact (a vertex or an edge of the cap outline).
    pub cap_feature: Feature,
    /// The pack's feature in contact (a vertex or an edge of the pack outline).
    pub pack_feature: Feature,
    /// Contact point in the booster frame (x, z), m, from the mated CG.
    pub point_booster: Vector2<f64>,
    /// Unit normal of the contact, out of the pack toward the cap, booster frame (x, z).
    pub normal_booster: Vector2<f64>,
    /// Speed of the cap's material point at the contact relative to the booster, m/s.
    pub relative_speed_mps: f64,
    /// Its component along `normal_booster`, m/s (negative: closing).
    pub normal_velocity_mps: f64,
    /// Its component along the tangent (the normal turned +90 deg in (x, z)), m/s.
    pub tangential_velocity_mps: f64,
    /// The cap's effective mass at the point along the normal, 1/(1/m + (r x n)^2 / I), kg.
    pub effective_mass_kg: f64,
    /// Normal impact energy 1/2 m_eff v_n^2, J.
    pub impact_energy_j: f64,
    /// False when the cap was already in contact at the first check (nothing to locate; the
    /// values are those at the end of that step).
    pub located: bool,
}

/// The features an event names (the cap's and the pack's, nearest to each other), and their
/// names in the vehicle's outlines: one naming for the contact ([`ContactEvent`]) and the
/// clearance before the check window (`separation::PreCheck`).
pub trait FeatureNames {
    /// The cap's feature and the pack's.
    fn features(&self) -> (Feature, Feature);

    /// The name of the cap's feature (the `point_name` of the outputs).
    fn point_name<'a>(&self, vehicle: &'a Vehicle) -> &'a str {
        vehicle.cap.feature_name(self.features().0)
    }

    /// The name of the pack's feature (a side, the top, the base or a corner).
    fn pack_feature_name<'a>(&self, vehicle: &'a Vehicle) -> &'a str {
        vehicle.envelope.outline().feature_name(self.features().1)
    }
}

impl FeatureNames for ContactEvent {
    fn features(&self) -> (Feature, Feature) {
        (self.cap_feature, self.pack_feature)
    }
}

/// What one moving point is: a cap vertex (against the pack) or a pack vertex (against the cap).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mover {
    Cap(usize),
    Pack(usize),
}

/// The check's state over a run.
#[derive(Debug, Clone)]
pub struct ContactCheck {
    /// Per moving point: a lower bound of its clearance at the current step's start, m. For a
    /// cap vertex it is kept as a key ([`Travel`]): the bound when it was set plus what the
    /// vertex could have travelled until then.
    lower: Vec<f64>,
    /// Per moving point: the point and, for a cap vertex, its distance from the CG, m.
    slots: Vec<(Mover, f64)>,
    /// Per cap vertex against a convex pack outline of at most [`MAX_WITNESS_LINES`] lines: the
    /// pack line with the largest value at the point when it was last evaluated, and a lower
    /// bound of that line's value when it was set, as a key ([`Travel`]; [`NO_WITNESS`]
    /// otherwise).
    witness: Vec<(usize, f64)>,
    /// How far the cap's vertices could have moved since the check started.
    travel: Travel,
    /// The largest distance of a cap vertex from the CG, m.
    cap_radius_m: f64,
    /// The running bounds are used (off only to check that they change nothing).
    running_bounds: bool,
    /// Only the minimum clearance is tracked, no contact is raised (the clearance before the
    /// vehicle's check window).
    track_only: bool,
    started: bool,
    pub min_clearance_m: f64,
    pub min_clearance_elapsed_s: f64,
    /// The point of the minimum clearance: its mover and its position in its check's frame.
    min_at: Option<(Mover, Vector2<f64>)>,
    pub contact: Option<ContactEvent>,
    /// Steps in which some point was searched (for the benchmarks' and tests' insight).
    pub searched_steps: u64,
}

/// The most a cap vertex can have moved since the check started, summed step by step from the
/// same per-step bounds as the running bounds: a vertex at distance `r` from the CG moves in a
/// step by at most `h speed + h rate r`, and closes on a witness line by at most
/// `fall[line] + h rate r`. So a bound `b` set when the sums were `(S, R, F)` still holds when
/// they are `(S', R', F')` after lowering it by `(S' - S) + r (R' - R)` (by the line:
/// `(F' - F) + r (R' - R)`). The check keeps `b + S + r R` (`b + F + r R`), a key that does not
/// change while the vertex is passed over, and compares the key less the current sums with
/// its target: the same bound as lowering `b` step by step, without a store per vertex and
/// step. Both forms take at each step the larger of the speed bound and the line bound; the
/// key's is the larger of the two over the whole interval, at most the step-by-step value
/// (the line bound falls no faster than the speed bound, `fall <= h speed`), and still a lower
/// bound: each of its two terms is one. `slack_m` covers the rounding of the sums and keys.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Travel {
    /// Sum of `h speed`, m.
    speed_m: f64,
    /// Sum of `h rate`, rad.
    turn_rad: f64,
    /// Per witness line, sum of its falls, m (the last entry, no line's, stays 0).
    falls_m: [f64; MAX_WITNESS_LINES + 1],
    /// What the bounds from the keys are lowered by, m: [`KEY_MARGIN_M`] plus 8 ulps of the
    /// largest sum a key holds (`speed_m + turn_rad` times the largest cap radius; a line's
    /// falls are no larger than `speed_m`). The bounds that decide anything are near their
    /// target, a clearance of the outlines' size (coordinates are within 1000 m, where
    /// [`KEY_MARGIN_M`] is some 4,000 ulps), so a key's own rounding is within that.
    slack_m: f64,
}

impl Travel {
    const ZERO: Travel = Travel {
        speed_m: 0.0,
        turn_rad: 0.0,
        falls_m: [0.0; MAX_WITNESS_LINES + 1],
        slack_m: KEY_MARGIN_M,
    };

    /// The slack after a step's `h speed`, `h rate` and line falls were added to the sums;
    /// `radius_m` is the largest cap radius.
    #[inline(always)]
    fn settle(&mut self, radius_m: f64) {
        self.slack_m =
            KEY_MARGIN_M + 8.0 * f64::EPSILON * (self.speed_m + self.turn_rad * radius_m);
    }

    /// The key of a bound `value` of a vertex at `radius_m` from the CG (the speed bound's).
    #[inline(always)]
    fn key(&self, value: f64, radius_m: f64) -> f64 {
        value + (self.speed_m + radius_m * self.turn_rad)
    }

    /// The key of a bound `value` on witness `line`.
    #[inline(always)]
    fn line_key(&self, value: f64, line: usize, radius_m: f64) -> f64 {
        value + (self.falls_m[line] + radius_m * self.turn_rad)
    }

    /// The bound a vertex's keys give now.
    #[inline(always)]
    fn bound(&self, key: f64, (line, line_key): (usize, f64), radius_m: f64) -> f64 {
        let spin = radius_m * self.turn_rad;
        let by_speed = key - (self.speed_m + spin);
        // A vertex without a witness line: -inf - (0 + spin) = -inf.
        let by_line = line_key - (self.falls_m[line] + spin);
        by_speed.max(by_line) - self.slack_m
    }
}

/// A margin on the running bounds' keys, m: far above the rounding of a run's sums (a few
/// metres over run 0464, each addition rounded to 1e-16 of them: about 1e-14 m).
const KEY_MARGIN_M: f64 = 1e-12;

/// The step being checked.
pub struct Step<'a> {
    pub start: &'a Kinematics,
    pub end: &'a Kinematics,
    /// Elapsed time at the step's start, s.
    pub t0: f64,
    pub h: f64,
}

/// Most lines of a convex pack outline whose per-line bounds the check keeps.
const MAX_WITNESS_LINES: usize = 8;
/// No witness line (the index of the check's infinite fall).
const NO_WITNESS: (usize, f64) = (MAX_WITNESS_LINES, f64::NEG_INFINITY);

/// Path spacing of the search's samples, m.
const SAMPLE_SPACING_M: f64 = 0.02;
/// Location tolerance of a contact's instant, as a fraction of the step.
const LOCATE_TOLERANCE: f64 = 1e-13;

impl ContactCheck {
    pub fn new(vehicle: &Vehicle) -> Self {
        let slots: Vec<(Mover, f64)> = movers(vehicle)
            .map(|m| match m {
                Mover::Cap(i) => (m, vehicle.cap.vertices()[i].norm()),
                Mover::Pack(_) => (m, 0.0),
            })
            .collect();
        let cap_radius_m = slots.iter().map(|s| s.1).fold(0.0, f64::max);
        Self {
            // No running bound before the first step: every point is bounded on its lines.
            lower: vec![f64::NEG_INFINITY; slots.len()],
            witness: vec![NO_WITNESS; slots.len()],
            slots,
            travel: Travel::ZERO,
            cap_radius_m,
            running_bounds: true,
            track_only: false,
            started: false,
            min_clearance_m: f64::INFINITY,
            min_clearance_elapsed_s: 0.0,
            min_at: None,
            contact: None,
            searched_steps: 0,
        }
    }

    /// The clearance of the outlines at `k`, m: the smallest signed distance of any vertex of
    /// either outline to the other.
    pub fn clearance_at(vehicle: &Vehicle, frames: &Frames, k: &Kinematics) -> f64 {
        movers(vehicle)
            .map(|m| mover_distance(vehicle, frames, m, k).0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Check without the running bounds: every point is bounded on its step's lines (and
    /// searched where those do not clear it) at every step. The same contact and minimum,
    /// at a higher cost: for the tests of the running bounds.
    pub fn without_running_bounds(mut self) -> Self {
        self.running_bounds = false;
        self
    }

    /// Track the minimum clearance only, raising no contact: the clearance before the check
    /// window, where the outlines may overlap (reported, not a contact).
    pub fn tracking_only(mut self) -> Self {
        self.track_only = true;
        self
    }

    /// The features of the minimum clearance: the cap's and the pack's, nearest to each other
    /// there (None before any step).
    pub fn min_features(&self, vehicle: &Vehicle) -> Option<(Feature, Feature)> {
        let (mover, p) = self.min_at?;
        Some(match mover {
            Mover::Cap(i) => (
                Feature::Vertex(i),
                vehicle.envelope.outline().nearest(p).feature,
            ),
            Mover::Pack(i) => (vehicle.cap.nearest(p).feature, Feature::Vertex(i)),
        })
    }

    /// The running lower bound of `slot`'s clearance at the current step's start, m.
    #[inline(always)]
    fn lower_now(&self, slot: usize) -> f64 {
        match self.slots[slot] {
            (Mover::Cap(_), radius) => {
                self.travel
                    .bound(self.lower[slot], self.witness[slot], radius)
            }
            (Mover::Pack(_), _) => self.lower[slot],
        }
    }

    /// Set `slot`'s running bound to `value` at the current step's start (the sums as they are).
    #[inline(always)]
    fn set_lower(&mut self, slot: usize, value: f64) {
        self.lower[slot] = match self.slots[slot] {
            (Mover::Cap(_), radius) => self.travel.key(value, radius),
            (Mover::Pack(_), _) => value,
        };
    }

    /// Set `slot`'s witness line and its value there (a cap vertex against a convex pack).
    #[inline(always)]
    fn set_witness(&mut self, slot: usize, line: usize, value: f64) {
        let radius = self.slots[slot].1;
        self.witness[slot] = (line, self.travel.line_key(value, line, radius));
    }

    /// [`Self::clearance_at`] at the state the check has reached (the end of its last step),
    /// the same value: once checking, each point's running lower bound holds there, so a point
    /// whose bound is not below the least distance computed so far cannot be the least and is
    /// passed over (the point with the smallest bound is computed first).
    pub fn clearance_now(&self, vehicle: &Vehicle, frames: &Frames, k: &Kinematics) -> f64 {
        if !self.started {
            return Self::clearance_at(vehicle, frames, k);
        }
        let first = (0..self.slots.len())
            .min_by(|&i, &j| self.lower_now(i).total_cmp(&self.lower_now(j)))
            .unwrap_or(0);
        let mut best = f64::INFINITY;
        for slot in std::iter::once(first).chain((0..self.slots.len()).filter(|&i| i != first)) {
            if self.running_bounds && self.lower_now(slot) >= best {
                continue;
            }
            let mover = self.slots[slot].0;
            let p = mover_point(vehicle, frames, mover, k).0;
            let other = other_outline(vehicle, mover);
            // A convex outline's line bound is a lower bound everywhere.
            if self.running_bounds && other.is_convex() && other.line_bound(p) >= best {
                continue;
            }
            best = best.min(other.signed_distance(p));
        }
        best
    }

    /// Check one step over the part `span` of it (fractions of the step, `0 <= from < to <= 1`:
    /// the whole step but where the check window starts or, for [`Self::tracking_only`], ends
    /// inside it). `refine(tau)` gives the integrator's own state `tau` into the step (a
    /// partial RK4 step) where the trajectory is refined; `None`: the Hermite curve is final
    /// (the `legacy` integrator). Returns the contact, once, in the step it happens.
    ///
    /// Every bound is taken over the whole step (a lower bound over any part of it); the
    /// search runs on the step's Hermite curve restricted to `span` (the same cubic, on the
    /// part). At the first step a point already inside the other outline at `span.0` is a
    /// contact there, not located. After a span ending inside the step the running bounds hold
    /// at its end, not the step's: such a span is a run's last for this check.
    pub fn step(
        &mut self,
        vehicle: &Vehicle,
        frames: &Frames,
        step: &Step<'_>,
        refine: Option<&dyn Fn(f64) -> Kinematics>,
        span: (f64, f64),
    ) -> Option<ContactEvent> {
        let (from, to) = span;
        let width = to - from;
        let mut at_start = None;
        if !self.started {
            self.started = true;
            if !self.track_only {
                self.inside_at_start(vehicle, frames, step, refine, from);
                at_start = self.contact;
            }
        }
        let (k0, k1, h) = (step.start, step.end, step.h);
        let speed = k0.velocity.norm().max(k1.velocity.norm()) + (k1.velocity - k0.velocity).norm();
        let rate = k0.rate.abs().max(k1.rate.abs()) + (k1.rate - k0.rate).abs();
        let accel = k0.acceleration.max(k1.acceleration) * 1.5;
        let angular = k0
            .angular_acceleration
            .abs()
            .max(k1.angular_acceleration.abs())
            * 1.5;
        let cg_mated = (frames.to_mated * k0.cg, frames.to_mated * k1.cg);
        // The most each line of a convex pack outline can fall over the step from the CG's
        // motion: its rate is `n . v` (mated frame), at least the smaller end value less the
        // velocity's change over the step (the assumption of the speed bound).
        let pack = vehicle.envelope.outline();
        let pack_lines = match pack.parts() {
            [lines] if lines.len() <= MAX_WITNESS_LINES => lines.as_slice(),
            _ => &[],
        };
        if !pack_lines.is_empty() {
            let (vm0, vm1) = (frames.to_mated * k0.velocity, frames.to_mated * k1.velocity);
            let change = (k1.velocity - k0.velocity).norm();
            for (sum, line) in self.travel.falls_m.iter_mut().zip(pack_lines) {
                let slowest = line.normal.dot(&vm0).min(line.normal.dot(&vm1));
                *sum += h * (change - slowest).max(0.0);
            }
        }
        let (h_speed, h_rate) = (h * speed, h * rate);
        // The cap vertices' bounds over this step come from the sums to its end.
        self.travel.speed_m += h_speed;
        self.travel.turn_rad += h_rate;
        self.travel.settle(self.cap_radius_m);
        // The earliest contact located in the step (each point's first dip is located: the
        // point whose dip starts first need not be the first to touch).
        let mut first: Option<ContactEvent> = None;
        let mut searched = false;
        // Before the contact a point is searched where it may cross zero or go below the run's
        // minimum; after it, only where it may go below the minimum.
        let detect = self.contact.is_none() && !self.track_only;
        let threshold_of = |min: f64| if detect { min.max(0.0) } else { min };
        let mut threshold = threshold_of(self.min_clearance_m);
        for slot in 0..self.slots.len() {
            let (mover, cap_radius) = self.slots[slot];
            let radius = match mover {
                Mover::Cap(_) => {
                    // Its keys hold over the whole step (the sums include it).
                    if self.running_bounds
                        && self
                            .travel
                            .bound(self.lower[slot], self.witness[slot], cap_radius)
                            > threshold
                    {
                        continue;
                    }
                    cap_radius
                }
                Mover::Pack(i) => {
                    let p = vehicle.envelope.outline().vertices()[i];
                    let radius = (p - cg_mated.0).norm().max((p - cg_mated.1).norm()) + h_speed;
                    let lower = self.lower[slot] - (h_speed + h_rate * radius);
                    if self.running_bounds && lower > threshold {
                        self.lower[slot] = lower;
                        continue;
                    }
                    radius
                }
            };
            let coriolis = match mover {
                Mover::Cap(_) => 0.0,
                Mover::Pack(_) => 2.0 * rate * (speed + rate * radius),
            };
            let (p0, v0) = mover_point(vehicle, frames, mover, k0);
            let (p1, v1) = mover_point(vehicle, frames, mover, k1);
            let other = other_outline(vehicle, mover);
            // How far the point's path may stray from a chord, from the motion's bounds: it sets
            // the search's samples and their Lipschitz bounds.
            let sag = h * h / 8.0 * (accel + angular * radius + rate * rate * radius + coriolis);
            let curve = Hermite::new(p0, v0 * h, p1, v1 * h);
            let (part, part_sag) = if span == (0.0, 1.0) {
                (curve, sag)
            } else {
                (curve.part(from, to), sag * width * width)
            };
            // The line bounds are bounds on the curve itself, which strays from its chord by at
            // most its own sag.
            let curve_sag = curve.sag();
            let (segment, end_line, best) = other.segment_and_end_bounds(p0, p1);
            if matches!(mover, Mover::Cap(_)) && !pack_lines.is_empty() {
                self.set_witness(slot, best, end_line);
            }
            let bound = segment - curve_sag;
            // A negative line bound holds only for a convex outline.
            if bound > threshold && (bound > 0.0 || other.is_convex()) {
                self.set_lower(slot, end_line.max(bound));
                continue;
            }
            let part_curve_sag = if span == (0.0, 1.0) {
                curve_sag
            } else {
                part.sag()
            };
            let found = match end_minimum(other, part.p1, part.m1, part_curve_sag, detect) {
                Some(end) => Found {
                    min: end,
                    s_min: 1.0,
                    end,
                    negative: None,
                },
                None => {
                    searched = true;
                    search(other, &part, self.min_clearance_m, detect, part_sag)
                }
            };
            // Fractions of the part as fractions of the step.
            let of_step = |s: f64| if s == 1.0 { to } else { from + s * width };
            self.set_lower(slot, found.end);
            if found.min < self.min_clearance_m {
                self.min_clearance_m = found.min;
                self.min_clearance_elapsed_s = step.t0 + of_step(found.s_min) * h;
                self.min_at = Some((mover, part.at(found.s_min)));
                threshold = threshold_of(self.min_clearance_m);
            }
            let negative = found.negative.map(|(l, a)| (of_step(l), of_step(a)));
            if let (None, Some((left, at)), true) = (self.contact, negative, detect) {
                if first.is_none_or(|e| step.t0 + left * h < e.elapsed_s) {
                    if let Some(e) = self.locate(vehicle, frames, step, refine, mover, left, at) {
                        if first.is_none_or(|f| e.elapsed_s < f.elapsed_s) {
                            first = Some(e);
                        }
                    }
                }
            }
        }
        self.searched_steps += u64::from(searched);
        if first.is_none() {
            return at_start;
        }
        self.contact = first;
        first
    }

    /// The window's first instant, `from` into the first checked step: a point already inside
    /// the other outline there is a contact at that instant (not located; the deepest point's).
    fn inside_at_start(
        &mut self,
        vehicle: &Vehicle,
        frames: &Frames,
        step: &Step<'_>,
        refine: Option<&dyn Fn(f64) -> Kinematics>,
        from: f64,
    ) {
        let k = match (refine, from) {
            (_, 0.0) => *step.start,
            (Some(refine), _) => refine(from * step.h),
            (None, _) => interpolate(step.start, step.end, from),
        };
        let deepest = movers(vehicle)
            .map(|m| (mover_distance(vehicle, frames, m, &k), m))
            .filter(|((d, _), _)| *d <= 0.0)
            .min_by(|a, b| a.0 .0.total_cmp(&b.0 .0));
        if let Some(((_, p), mover)) = deepest {
            let at = step.t0 + from * step.h;
            self.contact = Some(contact_event(vehicle, frames, mover, &k, (p, p), at, false));
        }
    }

    /// Locate the first instant of a contact of `mover` in the step: its clearance on the
    /// Hermite curve is positive at `left` and negative at `at` (fractions of the step).
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &self,
        vehicle: &Vehicle,
        frames: &Frames,
        step: &Step<'_>,
        refine: Option<&dyn Fn(f64) -> Kinematics>,
        mover: Mover,
        left: f64,
        at: f64,
    ) -> Option<ContactEvent> {
        let h = step.h;
        let (p0, v0) = mover_point(vehicle, frames, mover, step.start);
        let (p1, v1) = mover_point(vehicle, frames, mover, step.end);
        let curve = Hermite::new(p0, v0 * h, p1, v1 * h);
        let other = other_outline(vehicle, mover);
        let g = |s: f64| other.signed_distance(curve.at(s));
        let rate = |p: Vector2<f64>, v: Vector2<f64>| other.gradient(p).map(|n| n.dot(&v));
        let tol = LOCATE_TOLERANCE * h.max(1e-3);
        let (tau, k, before) = match refine {
            None => {
                // The Hermite curve is the trajectory: regula falsi on it.
                let s = super::roots::illinois(g, left, at, g(left), g(at), LOCATE_TOLERANCE);
                let k = interpolate(step.start, step.end, s);
                (s * h, k, curve.at(left))
            }
            Some(refine) => {
                let (tau_l, tau_a) = (left * h, at * h);
                let k_at = refine(tau_a);
                let (pa, va) = mover_point(vehicle, frames, mover, &k_at);
                let ga = other.signed_distance(pa);
                if ga >= 0.0 {
                    // The curve's dip is not on the integrator's trajectory (a graze within the
                    // curve's error): no contact here.
                    return None;
                }
                let start = (g(left), rate(curve.at(left), curve.velocity(left) / h));
                let eval = |s: f64| {
                    let k = refine(tau_l + s);
                    let (p, v) = mover_point(vehicle, frames, mover, &k);
                    (other.signed_distance(p), rate(p, v), k)
                };
                let root = newton_root(tau_a - tau_l, start, (ga, rate(pa, va)), tol, eval);
                let tau = tau_l + root.tau;
                let k = match root.last {
                    Some((k, 0.0)) => k,
                    _ => refine(tau),
                };
                (tau, k, curve.at(left))
            }
        };
        let p = mover_point(vehicle, frames, mover, &k).0;
        Some(contact_event(
            vehicle,
            frames,
            mover,
            &k,
            (p, before),
            step.t0 + tau,
            true,
        ))
    }
}

/// Every moving point of a vehicle: the cap outline's vertices, then (when the cap outline is a
/// region) the pack outline's.
fn movers(vehicle: &Vehicle) -> impl Iterator<Item = Mover> + '_ {
    let caps = (0..vehicle.cap.vertices().len()).map(Mover::Cap);
    let packs = if vehicle.cap.is_region() {
        vehicle.envelope.outline().vertices().len()
    } else {
        0
    };
    caps.chain((0..packs).map(Mover::Pack))
}

/// The outline a mover is checked against.
fn other_outline(vehicle: &Vehicle, m: Mover) -> &Outline {
    match m {
        Mover::Cap(_) => vehicle.envelope.outline(),
        Mover::Pack(_) => &vehicle.cap,
    }
}

/// A mover's position and velocity in its check's frame.
#[inline(always)]
fn mover_point(
    vehicle: &Vehicle,
    frames: &Frames,
    m: Mover,
    k: &Kinematics,
) -> (Vector2<f64>, Vector2<f64>) {
    match m {
        Mover::Cap(i) => frames.cap_point(k, vehicle.cap.vertices()[i]),
        Mover::Pack(i) => frames.pack_point(k, vehicle.envelope.outline().vertices()[i]),
    }
}

/// A mover's signed distance to the other outline at `k`, and its position.
fn mover_distance(
    vehicle: &Vehicle,
    frames: &Frames,
    m: Mover,
    k: &Kinematics,
) -> (f64, Vector2<f64>) {
    let p = mover_point(vehicle, frames, m, k).0;
    (other_outline(vehicle, m).signed_distance(p), p)
}

/// The contact event of `mover` at `k`: `at` is the mover's position there (in its check's
/// frame; the features are those nearest to it) and `from` a position it came from, outside,
/// from which the contact normal is seen (the same when nothing was located).
fn contact_event(
    vehicle: &Vehicle,
    frames: &Frames,
    mover: Mover,
    k: &Kinematics,
    (at, from): (Vector2<f64>, Vector2<f64>),
    elapsed_s: f64,
    located: bool,
) -> ContactEvent {
    let other = other_outline(vehicle, mover);
    let nearest = other.nearest(at);
    let n_local = other.outward_normal(nearest.feature, from);
    let (cap_feature, pack_feature, point_mated, normal_mated) = match mover {
        Mover::Cap(i) => (
            Feature::Vertex(i),
            nearest.feature,
            mover_point(vehicle, frames, mover, k).0,
            n_local,
        ),
        Mover::Pack(i) => {
            // The cap's outward normal, into the pack: turn it round and into the mated frame.
            let n = -(frames.to_mated * (k.rotation * n_local));
            (
                nearest.feature,
                Feature::Vertex(i),
                vehicle.envelope.outline().vertices()[i],
                n,
            )
        }
    };
    let side = super::envelope::side_of(point_mated.y);
    let normal_booster = Vector2::new(normal_mated.x, -normal_mated.y);
    let (speed, vn, vt, m_eff) = contact_with_normal(vehicle, frames, mover, k, normal_booster);
    ContactEvent {
        elapsed_s,
        distance_up_pack_m: vehicle.envelope.along_across(point_mated, side).0,
        cap_feature,
        pack_feature,
        point_booster: Vector2::new(point_mated.x, -point_mated.y),
        normal_booster,
        relative_speed_mps: speed,
        normal_velocity_mps: vn,
        tangential_velocity_mps: vt,
        effective_mass_kg: m_eff,
        impact_energy_j: 0.5 * m_eff * vn * vn,
        located,
    }
}

/// The cap's material point at the contact of `mover` at `k`: its speed relative to the
/// booster, the normal and tangential components along `normal_booster`, and the effective
/// mass there.
fn contact_with_normal(
    vehicle: &Vehicle,
    frames: &Frames,
    mover: Mover,
    k: &Kinematics,
    normal_booster: Vector2<f64>,
) -> (f64, f64, f64, f64) {
    let body = match mover {
        Mover::Cap(i) => vehicle.cap.vertices()[i],
        Mover::Pack(i) => {
            frames
                .pack_point(k, vehicle.envelope.outline().vertices()[i])
                .0
        }
    };
    let (point_mated, v_mated) = frames.cap_point(k, body);
    let v = Vector2::new(v_mated.x, -v_mated.y);
    let n = normal_booster;
    let t = Vector2::new(-n.y, n.x);
    let r_mated = point_mated - frames.to_mated * k.cg;
    let r = Vector2::new(r_mated.x, -r_mated.y);
    let arm = r.perp(&n);
    let m_eff = 1.0 / (1.0 / vehicle.mass_kg() + arm * arm / vehicle.inertia_kg_m2());
    (v.norm(), v.dot(&n), v.dot(&t), m_eff)
}

/// Kinematics a fraction `s` of the way between two step ends (linear; the `legacy`
/// integrator's state between its ends).
fn interpolate(a: &Kinematics, b: &Kinematics, s: f64) -> Kinematics {
    let lerp = |x: f64, y: f64| x + (y - x) * s;
    let angle_a = a.rotation.angle();
    let mut d = b.rotation.angle() - angle_a;
    if d > std::f64::consts::PI {
        d -= 2.0 * std::f64::consts::PI;
    } else if d < -std::f64::consts::PI {
        d += 2.0 * std::f64::consts::PI;
    }
    Kinematics {
        cg: a.cg + (b.cg - a.cg) * s,
        rotation: Rotation2::new(angle_a + d * s),
        velocity: a.velocity + (b.velocity - a.velocity) * s,
        rate: lerp(a.rate, b.rate),
        acceleration: lerp(a.acceleration, b.acceleration),
        angular_acceleration: lerp(a.angular_acceleration, b.angular_acceleration),
    }
}

/// What the search of one point over one step found.
#[derive(Debug, Clone, Copy)]
struct Found {
    /// The smallest clearance found, m, and where (fraction of the step).
    min: f64,
    s_min: f64,
    /// The clearance at the step's end, m.
    end: f64,
    /// The first dip below zero: a fraction where the clearance is positive and a later one
    /// where it is negative.
    negative: Option<(f64, f64)>,
}

/// Search the clearance of the point on `curve` against `other` over the step: samples every
/// [`SAMPLE_SPACING_M`] of path, then a golden-section search of each interval whose Lipschitz
/// bound (the clearance moves no faster than the point) may hold a value below both the run's
/// minimum so far (`floor`) and the smallest sample, or, with `detect`, a value below zero.
/// Other intervals cannot change what the search finds: their least value exceeds a sample's.
/// `sag` bounds how far the curve strays from the chord of a sampled interval's ends.
fn search(other: &Outline, curve: &Hermite, floor: f64, detect: bool, sag: f64) -> Found {
    const MOST: usize = 64;
    let chord = (curve.p1 - curve.p0).norm() + sag;
    let n = ((chord / SAMPLE_SPACING_M).ceil() as usize).clamp(2, MOST);
    let curve_sag = curve.sag();
    // The curve stays within its sag of its chord: within this disc (a point outside it takes
    // the whole outline, so the disc only saves work).
    let near = other.near(
        (curve.p0 + curve.p1) * 0.5,
        0.5 * (curve.p1 - curve.p0).norm() + curve_sag,
    );
    // The samples: fraction, clearance, position.
    let mut samples = [(0.0, 0.0, Vector2::zeros()); MOST + 1];
    let mut found = Found {
        min: f64::INFINITY,
        s_min: 0.0,
        end: 0.0,
        negative: None,
    };
    let consider = |found: &mut Found, s: f64, value: f64| {
        if value < found.min {
            found.min = value;
            found.s_min = s;
        }
    };
    for (j, sample) in samples.iter_mut().enumerate().take(n + 1) {
        let s = j as f64 / n as f64;
        let p = curve.at(s);
        let value = near.signed_distance(p);
        consider(&mut found, s, value);
        *sample = (s, value, p);
    }
    found.end = samples[n].1;
    let below = floor.min(found.min);
    for j in 1..=n {
        let (prev, (s, value, p)) = (samples[j - 1], samples[j]);
        let length = (p - prev.2).norm() + sag / n as f64;
        let lipschitz = prev.1.min(value) - 0.5 * length;
        // The bound below is at least this one: passed over already on it alone.
        if lipschitz > below && !(detect && lipschitz <= 0.0) {
            continue;
        }
        let lines = other.segment_bound(prev.2, p) - curve_sag / (n * n) as f64;
        let bound = if lines > 0.0 || other.is_convex() {
            lipschitz.max(lines)
        } else {
            lipschitz
        };
        if bound <= below || (detect && bound <= 0.0) {
            let interval = Interval {
                a: prev,
                b: (s, value, p),
                chord_sag: curve_sag / (n * n) as f64,
            };
            let (s_min, g_min) =
                match interval.shortcut(other, curve, curve_sag, bound, below, detect) {
                    // The ends' values are the samples' (the same `g` at the same fractions).
                    Shortcut::Search => {
                        // The interval's part of the curve is within its own sag of its chord.
                        let near = other.near(
                            (prev.2 + p) * 0.5,
                            0.5 * (p - prev.2).norm() + interval.chord_sag,
                        );
                        let g = |s: f64| near.signed_distance(curve.at(s));
                        golden_min(&g, (prev.0, prev.1), (s, value))
                    }
                    Shortcut::AtEnd => (s, value),
                    Shortcut::Nothing => continue,
                };
            consider(&mut found, s_min, g_min);
            if found.negative.is_none() && prev.1 > 0.0 {
                if g_min < 0.0 {
                    found.negative = Some((prev.0, s_min));
                } else if value <= 0.0 {
                    found.negative = Some((prev.0, s));
                }
            }
        }
    }
    found
}

/// One sampled interval of [`search`]: its ends (fraction of the step, clearance, position) and
/// how far the curve strays from its chord there.
struct Interval {
    a: (f64, f64, Vector2<f64>),
    b: (f64, f64, Vector2<f64>),
    chord_sag: f64,
}

/// What the golden-section search of an interval would find, when bounds alone tell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shortcut {
    /// Search it.
    Search,
    /// Its least value is its end's: the search returns the end (its value already a sample).
    AtEnd,
    /// It holds no value below both the floor and the least sample (nor below zero, with
    /// `detect`), or its least value is its start's: the search would change nothing.
    Nothing,
}

impl Interval {
    /// For a convex outline, from the supporting lines `l_a`, `l_b` through the nearest boundary
    /// points of the interval's ends (the signed distance is at least each, everywhere, and
    /// equals `l_a` at `a`, `l_b` at `b`; see [`Outline::supporting_line_at`]):
    /// - the least value is at `b` when the clearance still falls there faster than the curve
    ///   can turn over the interval: with `|c''| <= 8 curve_sag` and width `w`,
    ///   `l_b(c(b - d)) >= l_b(b) + d (|l_b'(b)| - 4 curve_sag d) > l_b(b)` for `d` in (0, w]
    ///   when `|l_b'(b)| > 4 curve_sag w`; the golden-section search, which keeps its ends,
    ///   then returns `b` itself. Likewise at `a` when it rises from there: the search returns
    ///   `a`, a sample, and changes nothing.
    /// - otherwise each line is linear along the chord, and the curve within `chord_sag` of it,
    ///   so the clearance over the interval is at least `min_t max(L_a(t), L_b(t)) - chord_sag`
    ///   (`L` the lines along the chord; the max of two linear functions is least at an end or
    ///   where they cross). When that, or `bound`, exceeds `below` (and zero, with `detect`),
    ///   no value the search could find would change the result: skip it.
    fn shortcut(
        &self,
        other: &Outline,
        curve: &Hermite,
        curve_sag: f64,
        bound: f64,
        below: f64,
        detect: bool,
    ) -> Shortcut {
        if !other.is_convex() {
            return self.parts_shortcut(other, below);
        }
        let (Some((ua, qa, _)), Some((ub, qb, _))) = (
            other.supporting_line_at(self.a.2),
            other.supporting_line_at(self.b.2),
        ) else {
            return Shortcut::Search;
        };
        let turn = 4.0 * curve_sag * (self.b.0 - self.a.0);
        if ub.dot(&curve.velocity(self.b.0)) < -turn {
            return Shortcut::AtEnd;
        }
        if ua.dot(&curve.velocity(self.a.0)) > turn {
            return Shortcut::Nothing;
        }
        let lines = self.two_lines((ua, qa), (ub, qb)) - self.chord_sag - LINE_MARGIN_M;
        let bound = bound.max(lines);
        if bound > below && (!detect || bound > 0.0) {
            Shortcut::Nothing
        } else {
            Shortcut::Search
        }
    }
}

impl Interval {
    /// The least over the chord of the larger of two lines' values (each given by its unit
    /// normal and a point on it): the larger of two linear functions is least at an end or
    /// where they cross.
    fn two_lines(
        &self,
        (ua, qa): (Vector2<f64>, Vector2<f64>),
        (ub, qb): (Vector2<f64>, Vector2<f64>),
    ) -> f64 {
        let (la0, la1) = (ua.dot(&(self.a.2 - qa)), ua.dot(&(self.b.2 - qa)));
        let (lb0, lb1) = (ub.dot(&(self.a.2 - qb)), ub.dot(&(self.b.2 - qb)));
        let mut least = la0.max(lb0).min(la1.max(lb1));
        let (d0, d1) = (la0 - lb0, la1 - lb1);
        if (d0 < 0.0) != (d1 < 0.0) {
            let t = d0 / (d0 - d1);
            let at = (la0 + t * (la1 - la0)).min(lb0 + t * (lb1 - lb0));
            least = least.min(at);
        }
        least
    }

    /// [`Self::shortcut`] against a region that is not convex, outside it: the distance to the
    /// region is the least of the distances to its convex parts, and each of those is at least
    /// the supporting lines of that part through its nearest points to the interval's ends
    /// ([`Outline::part_support`]), or its own edge lines, whichever is larger. Their least over
    /// the chord, less the chord's sag, bounds the clearance over the interval from below where
    /// it is positive (a path that stays outside every part's lines stays outside the region).
    /// When that bound is positive and above `below` the search would change nothing.
    fn parts_shortcut(&self, other: &Outline, below: f64) -> Shortcut {
        // Each part's bound must exceed this (and zero) for the interval to be passed over.
        let target = below.max(0.0) + self.chord_sag + LINE_MARGIN_M;
        for (part, lines) in other.parts().iter().enumerate() {
            // A part already clear of the target on its own edge lines (the distance to a
            // convex part is at least its largest line value, and each line is least at an
            // end of the chord) needs no nearest points.
            let edges = lines.iter().fold(f64::NEG_INFINITY, |m, l| {
                m.max(l.value(self.a.2).min(l.value(self.b.2)))
            });
            if edges > target {
                continue;
            }
            let (Some(a), Some(b)) = (
                other.part_support(part, self.a.2),
                other.part_support(part, self.b.2),
            ) else {
                return Shortcut::Search;
            };
            if self.two_lines(a, b) <= target {
                return Shortcut::Search;
            }
        }
        Shortcut::Nothing
    }
}

/// A margin on the interval line bounds, m: far above the rounding of their few products.
const LINE_MARGIN_M: f64 = 1e-12;

/// The clearance at the step's end, when it is the least over the step, from a bound alone.
/// For a convex outline, take the line through the nearest boundary point `q` to the end `p1`
/// with the unit normal `u` of the clearance's gradient there (`(p1 - q) / d`, `d` the signed
/// distance; inside, `q` on an edge and `u` its outward normal). It supports the outline, so the
/// signed distance is at least `l(x) = u . (x - q)` everywhere, with equality at `p1`. When the
/// clearance is still falling at the end (`l'(1) = u . m1 < 0` per step fraction), then with the
/// curve's second derivative bounded by `8 sag`, `l(1 - d) >= l(1) + d (|l'(1)| - 4 sag d)`,
/// above `l(1)` for every `d` in (0, 1] when `|l'(1)| > 4 sag`: the end is the minimum, which
/// the search would find by evaluating it. With `detect`, only for a positive end (no zero
/// crossing is then possible).
fn end_minimum(
    other: &Outline,
    p1: Vector2<f64>,
    m1: Vector2<f64>,
    sag: f64,
    detect: bool,
) -> Option<f64> {
    let (u, _, d) = other.supporting_line_at(p1)?;
    if detect && d <= 0.0 {
        return None;
    }
    (u.dot(&m1) < -4.0 * sag).then_some(d)
}
