//! The node's output messages built from the stepper's samples and step results
//! ([`SampleMessages`] from a [`StepResult`]): the one mapping shared by the
//! live node and bag replay, so both publish the same numbers. Pure: no DDS, no I/O, no clock
//! (stamps are given).
//!
//! Frames (REP-103): `booster` is fixed to the booster with its origin at the cap's mated centre
//! of gravity, x along the booster axis toward the nose, z up in the pitch plane (minus the
//! report's Z1 at separation), y to the left. `nose_cap` is fixed to the cap at its CG, x toward
//! its nose, z up; it equals `booster` at separation. The cap's pitch `theta` is nose-up positive
//! (the report's sense); a nose-up rotation turns x toward +z, which in a right-handed frame with
//! y to the left is a rotation of `-theta` about y. So the orientation of `nose_cap` in `booster`
//! is the quaternion of `-theta` about y: (0, -sin(theta/2), 0, cos(theta/2)).

use super::builtin_interfaces::{Duration, Time};
use super::geometry_msgs::{
    Point, Pose, PoseStamped, Quaternion, Transform, TransformStamped, Vector3,
};
use super::nosecap_msgs::{CapState, ClearanceStatus, ContactEvent};
use super::std_msgs::{ColorRGBA, Header};
use super::tf2_msgs::TFMessage;
use super::visualization_msgs::{Marker, MarkerArray};
use crate::model::contact::FeatureNames;
use crate::model::dynamics::idx;
use crate::model::separation::BoosterFrame;
use crate::model::{self, Outcome, Sample, Separation, StepResult};
use nalgebra::Vector2;

/// Frame names of the outputs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameIds {
    /// The booster frame (parent), default `booster`.
    pub booster: String,
    /// The cap's frame (child of `booster` in `/tf`), default `nose_cap`.
    pub nose_cap: String,
}

impl Default for FrameIds {
    fn default() -> Self {
        Self {
            booster: "booster".into(),
            nose_cap: "nose_cap".into(),
        }
    }
}

/// Most CG positions kept for the trail marker by default.
pub const DEFAULT_TRAIL_POINTS: usize = 1024;

/// Marker namespaces (with id 0 each).
pub const MARKER_NS_PACK: &str = "pack";
pub const MARKER_NS_CAP: &str = "cap";
pub const MARKER_NS_TRACKED: &str = "tracked_points";
pub const MARKER_NS_TRAIL: &str = "trail";
pub const MARKER_NS_CONTACT: &str = "contact";
/// The cap's outline at its mated position, on `markers_static`.
pub const MARKER_NS_CAP_MATED: &str = "cap_mated";

/// The cap's pose in the booster frame.
pub fn cap_pose_in_booster(b: &BoosterFrame) -> Pose {
    Pose {
        position: Point::new(b.x_m, 0.0, b.z_m),
        orientation: Quaternion::about_y(-b.theta_rad),
    }
}

/// `stamp` moved by `dt_s` seconds.
pub fn offset_stamp(stamp: Time, dt_s: f64) -> Time {
    Time::from_nanos(stamp.to_nanos() + (dt_s * 1e9).round() as i64)
}

/// A status message with no sample (IDLE, REJECTED, or a phase reported between runs).
pub fn status(
    phase: u8,
    command_id: u32,
    detail: impl Into<String>,
    stamp: Time,
    frame: &str,
) -> ClearanceStatus {
    ClearanceStatus {
        header: Header::new(stamp, frame),
        phase,
        command_id,
        detail: detail.into(),
        ..Default::default()
    }
}

/// `cap_pose`: the cap CG and attitude in the booster frame.
pub fn cap_pose(sample: &Sample, stamp: Time, frames: &FrameIds) -> PoseStamped {
    PoseStamped {
        header: Header::new(stamp, &frames.booster),
        pose: cap_pose_in_booster(&sample.booster),
    }
}

/// `/tf`: booster -> nose_cap.
pub fn cap_transform(sample: &Sample, stamp: Time, frames: &FrameIds) -> TransformStamped {
    let pose = cap_pose_in_booster(&sample.booster);
    TransformStamped {
        header: Header::new(stamp, &frames.booster),
        child_frame_id: frames.nose_cap.clone(),
        transform: Transform {
            translation: Vector3::new(pose.position.x, pose.position.y, pose.position.z),
            rotation: pose.orientation,
        },
    }
}

/// `cap_state`: the report's Table 3 quantities of one sample (see `CapState.msg`).
pub fn cap_state(
    sep: &Separation,
    command_id: u32,
    sample: &Sample,
    stamp: Time,
    frames: &FrameIds,
) -> CapState {
    let f = &sample.forces;
    let b = &sample.booster;
    let y = &sample.y;
    let [p, q] = model::base_points_booster(sep.theta0_rad(), sample);
    let booster_velocity = sep.booster_velocity();
    CapState {
        header: Header::new(stamp, &frames.booster),
        command_id,
        elapsed: sample.elapsed_s,
        step: u32::try_from(sample.step).unwrap_or(u32::MAX),
        step_size: sep.case().options.step_s,
        angle_of_attack: f.alpha_rad,
        dynamic_pressure_area: f.q_area_n,
        normal_coefficient: f.coefficients.cn,
        axial_coefficient: f.coefficients.ca,
        moment_coefficient: f.coefficients.cm,
        normal_force: -f.normal_n,
        axial_force: f.axial_n,
        pressure_force: f.pressure_n,
        aero_moment: f.aero_moment_nm,
        moment: f.moment_nm,
        cg_to_cp: sep.case().vehicle.c1p_m(),
        separation_ratio: f.separation_ratio,
        axial_separation: f.axial_separation_m,
        cg: Point::new(b.x_m, 0.0, b.z_m),
        u: b.vx_mps,
        w: b.vz_mps,
        velocity: sample.relative_velocity.norm(),
        point_p: Point::new(p.x, 0.0, p.y),
        point_q: Point::new(q.x, 0.0, q.y),
        pitch: b.theta_rad,
        pitch_rate: y[idx::THETA_DOT],
        u1: y[idx::U1],
        w1: -y[idx::W1],
        attitude: y[idx::THETA],
        flight_path_angle: sample.flight_path_angle_rad,
        booster_velocity_x: booster_velocity.x,
        booster_velocity_z: -booster_velocity.y,
        clearance: sample.clearance_m,
        checking: sample.checking,
    }
}

/// The smallest clearance of the run so far (the current one before checks start), m.
pub fn min_clearance(sep: &Separation, sample: &Sample) -> f64 {
    let m = sep.min_clearance_m();
    if m.is_finite() {
        m
    } else {
        sample.clearance_m
    }
}

/// `clearance_status` for a sample.
pub fn clearance_status(
    sep: &Separation,
    command_id: u32,
    phase: u8,
    sample: &Sample,
    stamp: Time,
    frames: &FrameIds,
) -> ClearanceStatus {
    ClearanceStatus {
        header: Header::new(stamp, &frames.booster),
        phase,
        command_id,
        elapsed: sample.elapsed_s,
        clearance: sample.clearance_m,
        min_clearance: min_clearance(sep, sample),
        axial_separation: sample.forces.axial_separation_m,
        detail: String::new(),
    }
}

/// The phase a finished run ends in.
pub fn final_phase(sep: &Separation) -> u8 {
    match sep.summary().outcome {
        Outcome::Contact => ClearanceStatus::CONTACT,
        Outcome::Cleared => ClearanceStatus::CLEARED,
    }
}

/// `contact_event` for the model's contact, stamped at the contact instant.
pub fn contact_event(
    sep: &Separation,
    command_id: u32,
    contact: &model::ContactEvent,
    stamp: Time,
    frames: &FrameIds,
) -> ContactEvent {
    let vehicle = &sep.case().vehicle;
    ContactEvent {
        header: Header::new(stamp, &frames.booster),
        command_id,
        elapsed: contact.elapsed_s,
        distance_up_pack: contact.distance_up_pack_m,
        point: Point::new(contact.point_booster.x, 0.0, contact.point_booster.y),
        relative_speed: contact.relative_speed_mps,
        point_name: contact.point_name(vehicle).to_string(),
        located: contact.located,
        pack_feature: contact.pack_feature_name(vehicle).to_string(),
        normal: Vector3::new(contact.normal_booster.x, 0.0, contact.normal_booster.y),
        normal_velocity: contact.normal_velocity_mps,
        tangential_velocity: contact.tangential_velocity_mps,
        effective_mass: contact.effective_mass_kg,
        impact_energy: contact.impact_energy_j,
    }
}

/// CG positions for the trail marker, bounded: when full, every other point is dropped and
/// only every second new one is kept from then on, so the trail spans the whole run.
#[derive(Debug, Clone)]
pub struct Trail {
    points: Vec<Point>,
    capacity: usize,
    stride: u64,
    seen: u64,
}

impl Trail {
    /// A trail of at most `capacity` points (at least 2).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(2);
        Self {
            points: Vec::with_capacity(capacity),
            capacity,
            stride: 1,
            seen: 0,
        }
    }

    /// Add a position.
    pub fn push(&mut self, p: Point) {
        let index = self.seen;
        self.seen += 1;
        if !index.is_multiple_of(self.stride) {
            return;
        }
        if self.points.len() >= self.capacity {
            // Stored points are the samples 0, s, 2s, ...: keep 0, 2s, 4s, ...
            let mut i = 0;
            self.points.retain(|_| {
                i += 1;
                i % 2 == 1
            });
            self.stride *= 2;
            if !index.is_multiple_of(self.stride) {
                return;
            }
        }
        self.points.push(p);
    }

    /// The stored points.
    pub fn points(&self) -> &[Point] {
        &self.points
    }

    pub fn clear(&mut self) {
        self.points.clear();
        self.stride = 1;
        self.seen = 0;
    }
}

fn line_marker(
    ns: &str,
    frame: &str,
    stamp: Time,
    kind: i32,
    points: Vec<Point>,
    width_m: f64,
    color: ColorRGBA,
) -> Marker {
    Marker {
        header: Header::new(stamp, frame),
        ns: ns.into(),
        id: 0,
        r#type: kind,
        action: Marker::ADD,
        pose: Pose::default(),
        scale: Vector3::new(width_m, width_m, width_m),
        color,
        lifetime: Duration::default(),
        points,
        ..Default::default()
    }
}

const PACK_COLOR: ColorRGBA = ColorRGBA::new(1.0, 0.55, 0.0, 1.0);
const CAP_COLOR: ColorRGBA = ColorRGBA::new(0.85, 0.85, 0.9, 1.0);
const TRACKED_COLOR: ColorRGBA = ColorRGBA::new(1.0, 1.0, 0.0, 1.0);
const TRAIL_COLOR: ColorRGBA = ColorRGBA::new(0.0, 0.8, 1.0, 1.0);
const CONTACT_COLOR: ColorRGBA = ColorRGBA::new(1.0, 0.0, 0.0, 1.0);

/// A closed line through (x, z) points (y = 0).
fn closed(v: Vec<Vector2<f64>>) -> Vec<Point> {
    let mut out: Vec<Point> = v.iter().map(|p| Point::new(p.x, 0.0, p.y)).collect();
    if out.len() > 2 {
        out.push(out[0]);
    }
    out
}

/// The pack outline (booster frame), closed, from the model.
fn pack_marker(vehicle: &model::Vehicle, stamp: Time, frames: &FrameIds) -> Marker {
    let pack = closed(vehicle.pack_outline_booster());
    line_marker(
        MARKER_NS_PACK,
        &frames.booster,
        stamp,
        Marker::LINE_STRIP,
        pack,
        0.02,
        PACK_COLOR,
    )
}

/// The cap outline in the cap's own frame (`frame`), closed, from the model (the vehicle file's
/// cap outline).
fn cap_marker(vehicle: &model::Vehicle, ns: &str, frame: &str, stamp: Time) -> Marker {
    let cap = closed(vehicle.cap_outline_cap_frame());
    line_marker(ns, frame, stamp, Marker::LINE_STRIP, cap, 0.02, CAP_COLOR)
}

/// `markers_static` (transient local, so a viewer started later has it): the pack outline and
/// the cap's outline at its mated position, both in the booster frame (where `nose_cap` is at
/// separation). The same outlines `markers` draws, from the same vehicle data.
pub fn static_markers(vehicle: &model::Vehicle, stamp: Time, frames: &FrameIds) -> MarkerArray {
    let mut mated = cap_marker(vehicle, MARKER_NS_CAP_MATED, &frames.booster, stamp);
    mated.color.a = 0.5;
    MarkerArray {
        markers: vec![pack_marker(vehicle, stamp, frames), mated],
    }
}

/// A `DELETEALL` marker: it clears every marker the display holds (what the previous run left,
/// a contact point among them).
pub fn delete_all(stamp: Time, frames: &FrameIds) -> Marker {
    Marker {
        header: Header::new(stamp, &frames.booster),
        action: Marker::DELETEALL,
        ..Default::default()
    }
}

/// `markers`: the pack outline (booster frame), the cap outline and its tracked points
/// (nose_cap frame, moved by `/tf`), the CG trail (booster frame) and, after a contact, the
/// contact point, at the located contact point in the booster frame.
pub fn markers(
    sep: &Separation,
    trail: &Trail,
    contact: Option<Point>,
    stamp: Time,
    frames: &FrameIds,
) -> MarkerArray {
    let vehicle = &sep.case().vehicle;
    let tracked = vehicle
        .tracked_points_cap_frame()
        .iter()
        .map(|p| Point::new(p.x, 0.0, p.y))
        .collect();
    let mut out = vec![
        pack_marker(vehicle, stamp, frames),
        cap_marker(vehicle, MARKER_NS_CAP, &frames.nose_cap, stamp),
        line_marker(
            MARKER_NS_TRACKED,
            &frames.nose_cap,
            stamp,
            Marker::SPHERE_LIST,
            tracked,
            0.05,
            TRACKED_COLOR,
        ),
        line_marker(
            MARKER_NS_TRAIL,
            &frames.booster,
            stamp,
            Marker::LINE_STRIP,
            trail.points().to_vec(),
            0.01,
            TRAIL_COLOR,
        ),
    ];
    if let Some(p) = contact {
        let mut m = line_marker(
            MARKER_NS_CONTACT,
            &frames.booster,
            stamp,
            Marker::SPHERE,
            Vec::new(),
            0.08,
            CONTACT_COLOR,
        );
        m.pose.position = p;
        out.push(m);
    }
    MarkerArray { markers: out }
}

/// Every message the node may publish for one sample (which of them are due at a step is the
/// engine's `StepOutputs`).
#[derive(Debug, Clone, PartialEq)]
pub struct SampleMessages {
    pub cap_pose: PoseStamped,
    pub cap_state: CapState,
    pub clearance_status: ClearanceStatus,
    /// `/tf`: booster -> nose_cap.
    pub tf: TFMessage,
    pub markers: MarkerArray,
    /// Once per run, at the located contact instant.
    pub contact_event: Option<ContactEvent>,
}

/// Builds the output messages of one separation, sample by sample (keeps the trail and the
/// contact point between steps).
#[derive(Debug, Clone)]
pub struct OutputBuilder {
    command_id: u32,
    frames: FrameIds,
    trail: Trail,
    contact: Option<Point>,
}

impl OutputBuilder {
    /// For the separation answering command `command_id`; the trail keeps at most
    /// `trail_points` positions.
    pub fn new(command_id: u32, frames: FrameIds, trail_points: usize) -> Self {
        Self {
            command_id,
            frames,
            trail: Trail::new(trail_points),
            contact: None,
        }
    }

    pub fn command_id(&self) -> u32 {
        self.command_id
    }

    pub fn frames(&self) -> &FrameIds {
        &self.frames
    }

    fn build(
        &mut self,
        sep: &Separation,
        sample: &Sample,
        phase: u8,
        contact: Option<&model::ContactEvent>,
        stamp: Time,
    ) -> SampleMessages {
        let pose = cap_pose(sample, stamp, &self.frames);
        self.trail.push(pose.pose.position);
        let contact_event = contact.map(|c| {
            let at = offset_stamp(stamp, c.elapsed_s - sample.elapsed_s);
            let event = contact_event(sep, self.command_id, c, at, &self.frames);
            self.contact = Some(event.point);
            event
        });
        SampleMessages {
            cap_state: cap_state(sep, self.command_id, sample, stamp, &self.frames),
            clearance_status: clearance_status(
                sep,
                self.command_id,
                phase,
                sample,
                stamp,
                &self.frames,
            ),
            tf: TFMessage {
                transforms: vec![cap_transform(sample, stamp, &self.frames)],
            },
            markers: markers(sep, &self.trail, self.contact, stamp, &self.frames),
            cap_pose: pose,
            contact_event,
        }
    }

    /// The messages of the initial sample (before the first step), phase SEPARATING. Its
    /// markers start with a `DELETEALL`, so a viewer drops what the previous run left.
    pub fn initial(&mut self, sep: &Separation, stamp: Time) -> SampleMessages {
        let sample = *sep.current();
        let mut m = self.build(sep, &sample, ClearanceStatus::SEPARATING, None, stamp);
        m.markers.markers.insert(0, delete_all(stamp, &self.frames));
        m
    }

    /// The messages of one step, stamped `stamp` (the sample's time). The status is SEPARATING,
    /// or CLEARED/CONTACT on the last step; a contact in this step gives a ContactEvent stamped
    /// at the contact instant.
    pub fn step(&mut self, sep: &Separation, out: &StepResult, stamp: Time) -> SampleMessages {
        let phase = if out.finished {
            final_phase(sep)
        } else {
            ClearanceStatus::SEPARATING
        };
        self.build(sep, &out.sample, phase, out.contact.as_ref(), stamp)
    }

    /// The final status of the run (CLEARED or CONTACT) for the current sample, for a caller
    /// that ends a run before its last step.
    pub fn final_status(&self, sep: &Separation, stamp: Time) -> ClearanceStatus {
        clearance_status(
            sep,
            self.command_id,
            final_phase(sep),
            sep.current(),
            stamp,
            &self.frames,
        )
    }
}
