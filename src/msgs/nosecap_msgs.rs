//! The `nosecap_msgs` interface package as Rust types. The definitions (with units and frames)
//! are `msg/msg/*.msg`; each field here is that file's field, in its order.

use super::geometry_msgs::{Point, Vector3};
use super::ros_message;
use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `nosecap_msgs/msg/BoosterState`: the booster's state, the separation's initial conditions.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BoosterState {
    pub header: Header,
    /// Altitude, m.
    pub altitude: f64,
    /// Dynamic pressure, Pa.
    pub dynamic_pressure: f64,
    /// Angle of attack, rad.
    pub angle_of_attack: f64,
    /// Flight-path angle, rad, climbing positive.
    pub flight_path_angle: f64,
    /// Pitch rate, rad/s, nose-up positive.
    pub pitch_rate: f64,
    /// Air density, kg/m^3 (0 = from altitude).
    pub air_density: f64,
    /// Gravity, m/s^2 (0 = from altitude).
    pub gravity: f64,
}

/// `nosecap_msgs/msg/SeparationCommand`: start a separation.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SeparationCommand {
    pub header: Header,
    /// Echoed as `command_id` in every output of this separation.
    pub id: u32,
    /// Velocity increment along the cap axis, m/s.
    pub delta_v: f64,
    /// No afterbody (free-stream aerodynamics).
    pub free_flight: bool,
    /// Run length, s (0 = the node's default).
    pub duration: f64,
}

/// `nosecap_msgs/msg/ClearanceStatus`: phase and clearance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ClearanceStatus {
    pub header: Header,
    /// One of [`ClearanceStatus::IDLE`] ... [`ClearanceStatus::CANCELED`].
    pub phase: u8,
    pub command_id: u32,
    /// Time since separation, s.
    pub elapsed: f64,
    /// Signed clearance to the pack outline, m (positive outside).
    pub clearance: f64,
    /// Smallest clearance this run, m.
    pub min_clearance: f64,
    /// Axial separation, m.
    pub axial_separation: f64,
    /// Reason for REJECTED.
    pub detail: String,
}

impl ClearanceStatus {
    pub const IDLE: u8 = 0;
    pub const SEPARATING: u8 = 1;
    pub const CLEARED: u8 = 2;
    pub const CONTACT: u8 = 3;
    pub const REJECTED: u8 = 4;
    /// The run was stopped by canceling its `~/separate` goal.
    pub const CANCELED: u8 = 5;

    /// The constant's name for a phase value (`UNKNOWN` for others).
    pub fn phase_name(phase: u8) -> &'static str {
        match phase {
            Self::IDLE => "IDLE",
            Self::SEPARATING => "SEPARATING",
            Self::CLEARED => "CLEARED",
            Self::CONTACT => "CONTACT",
            Self::REJECTED => "REJECTED",
            Self::CANCELED => "CANCELED",
            _ => "UNKNOWN",
        }
    }
}

/// `nosecap_msgs/msg/ContactEvent`: the cap outline met the pack outline.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ContactEvent {
    pub header: Header,
    pub command_id: u32,
    /// Time since separation, s.
    pub elapsed: f64,
    /// Distance up the pack side, m (DISTIN).
    pub distance_up_pack: f64,
    /// Contact point, booster frame, m.
    pub point: Point,
    /// Speed relative to the booster, m/s.
    pub relative_speed: f64,
    pub point_name: String,
    /// Located inside the step (false: values at the end of the first checked step).
    pub located: bool,
    /// The pack feature in contact.
    pub pack_feature: String,
    /// Contact normal, out of the pack, booster frame.
    pub normal: Vector3,
    /// Normal and tangential velocity of the cap point, m/s.
    pub normal_velocity: f64,
    pub tangential_velocity: f64,
    /// Effective mass at the point along the normal, kg.
    pub effective_mass: f64,
    /// Normal impact energy, J.
    pub impact_energy: f64,
}

/// `nosecap_msgs/msg/CapState`: the report's Table 3 quantities, SI (see `CapState.msg` for
/// frames and signs).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CapState {
    pub header: Header,
    pub command_id: u32,
    /// s.
    pub elapsed: f64,
    pub step: u32,
    /// s.
    pub step_size: f64,
    /// rad.
    pub angle_of_attack: f64,
    /// N.
    pub dynamic_pressure_area: f64,
    pub normal_coefficient: f64,
    pub axial_coefficient: f64,
    pub moment_coefficient: f64,
    /// N, nose_cap z.
    pub normal_force: f64,
    /// N, nose_cap x.
    pub axial_force: f64,
    /// N, nose_cap x.
    pub pressure_force: f64,
    /// N m, nose-up positive.
    pub aero_moment: f64,
    /// N m, nose-up positive.
    pub moment: f64,
    /// m.
    pub cg_to_cp: f64,
    pub separation_ratio: f64,
    /// m.
    pub axial_separation: f64,
    /// booster frame, m.
    pub cg: Point,
    /// m/s, booster x.
    pub u: f64,
    /// m/s, booster z.
    pub w: f64,
    /// m/s.
    pub velocity: f64,
    /// booster frame, m.
    pub point_p: Point,
    /// booster frame, m.
    pub point_q: Point,
    /// rad, relative to the booster.
    pub pitch: f64,
    /// rad/s.
    pub pitch_rate: f64,
    /// m/s, nose_cap x.
    pub u1: f64,
    /// m/s, nose_cap z.
    pub w1: f64,
    /// rad above the horizontal.
    pub attitude: f64,
    /// rad, climbing positive.
    pub flight_path_angle: f64,
    /// m/s, horizontal.
    pub booster_velocity_x: f64,
    /// m/s, up.
    pub booster_velocity_z: f64,
    /// m.
    pub clearance: f64,
    pub checking: bool,
}

/// `nosecap_msgs/action/Separate` goal: the fields of [`SeparationCommand`]
/// (`msg/action/Separate.action`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SeparateGoal {
    pub header: Header,
    pub id: u32,
    /// m/s.
    pub delta_v: f64,
    pub free_flight: bool,
    /// s; 0 = the `duration` parameter.
    pub duration: f64,
}

impl SeparateGoal {
    /// The separation command this goal asks for.
    pub fn command(&self) -> SeparationCommand {
        SeparationCommand {
            header: self.header.clone(),
            id: self.id,
            delta_v: self.delta_v,
            free_flight: self.free_flight,
            duration: self.duration,
        }
    }
}

/// `nosecap_msgs/action/Separate` result.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SeparateResult {
    /// [`ClearanceStatus::CLEARED`], [`ClearanceStatus::CONTACT`] or
    /// [`ClearanceStatus::CANCELED`].
    pub outcome: u8,
    /// DISTIN, m (NaN without a crossing).
    pub distin: f64,
    /// m.
    pub min_clearance: f64,
    pub contact: bool,
}

/// `nosecap_msgs/action/Separate` feedback: the step's clearance numbers.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SeparateFeedback {
    /// s.
    pub elapsed: f64,
    /// m.
    pub clearance: f64,
    /// m.
    pub min_clearance: f64,
    /// m.
    pub axial_separation: f64,
}

impl ros2_client::Message for SeparateGoal {}
impl ros2_client::Message for SeparateResult {}
impl ros2_client::Message for SeparateFeedback {}

ros_message!(BoosterState, "nosecap_msgs/msg/BoosterState");
ros_message!(SeparationCommand, "nosecap_msgs/msg/SeparationCommand");
ros_message!(ClearanceStatus, "nosecap_msgs/msg/ClearanceStatus");
ros_message!(ContactEvent, "nosecap_msgs/msg/ContactEvent");
ros_message!(CapState, "nosecap_msgs/msg/CapState");
