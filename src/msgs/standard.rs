//! The standard ROS 2 Jazzy messages nosecap uses, field for field as their definitions in
//! `src/msgs/defs/` (copied from the Jazzy branches of ros2/rcl_interfaces,
//! ros2/common_interfaces and ros2/geometry2; `lifecycle_msgs` from ros2/rcl_interfaces as the
//! Jazzy `ros-jazzy-lifecycle-msgs` build installs them).

use super::ros_message;

/// `builtin_interfaces`: time and duration.
pub mod builtin_interfaces {
    use serde::{Deserialize, Serialize};

    /// `builtin_interfaces/msg/Time`: ROS time, seconds and nanoseconds.
    #[derive(
        Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
    )]
    pub struct Time {
        /// Seconds, s.
        pub sec: i32,
        /// Nanoseconds within the second, `0..1e9`.
        pub nanosec: u32,
    }

    impl Time {
        /// From nanoseconds since the epoch (saturating at the `i32` seconds range).
        pub fn from_nanos(ns: i64) -> Self {
            let sec = ns.div_euclid(1_000_000_000);
            let nanosec = ns.rem_euclid(1_000_000_000) as u32;
            if sec > i64::from(i32::MAX) {
                Self {
                    sec: i32::MAX,
                    nanosec: 999_999_999,
                }
            } else if sec < i64::from(i32::MIN) {
                Self {
                    sec: i32::MIN,
                    nanosec: 0,
                }
            } else {
                Self {
                    sec: sec as i32,
                    nanosec,
                }
            }
        }

        /// Nanoseconds since the epoch.
        pub fn to_nanos(self) -> i64 {
            i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
        }

        /// From seconds (rounded to the nanosecond; NaN gives 0).
        pub fn from_secs_f64(s: f64) -> Self {
            let ns = (s * 1e9).round();
            Self::from_nanos(if ns.is_nan() { 0 } else { ns as i64 })
        }

        /// Seconds.
        pub fn as_secs_f64(self) -> f64 {
            f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
        }
    }

    /// `builtin_interfaces/msg/Duration`: a signed span of time.
    #[derive(
        Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
    )]
    pub struct Duration {
        /// Seconds, s.
        pub sec: i32,
        /// Nanoseconds, `0..1e9`.
        pub nanosec: u32,
    }

    impl Duration {
        /// From seconds (rounded to the nanosecond; NaN gives 0).
        pub fn from_secs_f64(s: f64) -> Self {
            let t = Time::from_secs_f64(s);
            Self {
                sec: t.sec,
                nanosec: t.nanosec,
            }
        }

        /// Seconds.
        pub fn as_secs_f64(self) -> f64 {
            f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
        }
    }
}

/// `std_msgs`: header and colour.
pub mod std_msgs {
    use super::builtin_interfaces::Time;
    use serde::{Deserialize, Serialize};

    /// `std_msgs/msg/Header`: time stamp and coordinate frame.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct Header {
        pub stamp: Time,
        pub frame_id: String,
    }

    impl Header {
        pub fn new(stamp: Time, frame_id: impl Into<String>) -> Self {
            Self {
                stamp,
                frame_id: frame_id.into(),
            }
        }
    }

    /// `std_msgs/msg/ColorRGBA`: colour, each channel 0..1.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct ColorRGBA {
        pub r: f32,
        pub g: f32,
        pub b: f32,
        pub a: f32,
    }

    impl ColorRGBA {
        pub const fn new(r: f32, g: f32, b: f32, a: f32) -> Self {
            Self { r, g, b, a }
        }
    }
}

/// `geometry_msgs`: points, vectors, rotations, poses, transforms.
pub mod geometry_msgs {
    use super::std_msgs::Header;
    use serde::{Deserialize, Serialize};

    /// `geometry_msgs/msg/Point`, m.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Point {
        pub x: f64,
        pub y: f64,
        pub z: f64,
    }

    impl Point {
        pub const fn new(x: f64, y: f64, z: f64) -> Self {
            Self { x, y, z }
        }
    }

    /// `geometry_msgs/msg/Vector3`.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Vector3 {
        pub x: f64,
        pub y: f64,
        pub z: f64,
    }

    impl Vector3 {
        pub const fn new(x: f64, y: f64, z: f64) -> Self {
            Self { x, y, z }
        }
    }

    /// `geometry_msgs/msg/Quaternion`; the default is the identity, as the definition's
    /// defaults (`w 1`).
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct Quaternion {
        pub x: f64,
        pub y: f64,
        pub z: f64,
        pub w: f64,
    }

    impl Default for Quaternion {
        fn default() -> Self {
            Self::IDENTITY
        }
    }

    impl Quaternion {
        pub const IDENTITY: Self = Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        };

        /// The rotation of `angle_rad` about the y axis (right-handed).
        pub fn about_y(angle_rad: f64) -> Self {
            let (s, c) = (0.5 * angle_rad).sin_cos();
            Self {
                x: 0.0,
                y: s,
                z: 0.0,
                w: c,
            }
        }
    }

    /// `geometry_msgs/msg/Pose`.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Pose {
        pub position: Point,
        pub orientation: Quaternion,
    }

    /// `geometry_msgs/msg/PoseStamped`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct PoseStamped {
        pub header: Header,
        pub pose: Pose,
    }

    /// `geometry_msgs/msg/Transform`: of a child frame in its parent, m.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Transform {
        pub translation: Vector3,
        pub rotation: Quaternion,
    }

    /// `geometry_msgs/msg/TransformStamped`: `header.frame_id` is the parent frame.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct TransformStamped {
        pub header: Header,
        pub child_frame_id: String,
        pub transform: Transform,
    }
}

/// `sensor_msgs`: only what `visualization_msgs/Marker` needs.
pub mod sensor_msgs {
    use super::std_msgs::Header;
    use serde::{Deserialize, Serialize};

    /// `sensor_msgs/msg/CompressedImage`.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct CompressedImage {
        pub header: Header,
        pub format: String,
        pub data: Vec<u8>,
    }
}

/// `tf2_msgs`: the `/tf` and `/tf_static` message.
pub mod tf2_msgs {
    use super::geometry_msgs::TransformStamped;
    use serde::{Deserialize, Serialize};

    /// `tf2_msgs/msg/TFMessage`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct TFMessage {
        pub transforms: Vec<TransformStamped>,
    }
}

/// `visualization_msgs`: RViz markers (Jazzy definitions, with texture and mesh-file fields).
pub mod visualization_msgs {
    use super::builtin_interfaces::Duration;
    use super::geometry_msgs::{Point, Pose, Vector3};
    use super::sensor_msgs::CompressedImage;
    use super::std_msgs::{ColorRGBA, Header};
    use serde::{Deserialize, Serialize};

    /// `visualization_msgs/msg/UVCoordinate`: a texture coordinate, 0..1.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct UVCoordinate {
        pub u: f32,
        pub v: f32,
    }

    /// `visualization_msgs/msg/MeshFile`: a mesh sent in the message.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct MeshFile {
        pub filename: String,
        pub data: Vec<u8>,
    }

    /// `visualization_msgs/msg/Marker`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Marker {
        pub header: Header,
        pub ns: String,
        pub id: i32,
        pub r#type: i32,
        pub action: i32,
        pub pose: Pose,
        pub scale: Vector3,
        pub color: ColorRGBA,
        pub lifetime: Duration,
        pub frame_locked: bool,
        pub points: Vec<Point>,
        pub colors: Vec<ColorRGBA>,
        pub texture_resource: String,
        pub texture: CompressedImage,
        pub uv_coordinates: Vec<UVCoordinate>,
        pub text: String,
        pub mesh_resource: String,
        pub mesh_file: MeshFile,
        pub mesh_use_embedded_materials: bool,
    }

    impl Marker {
        pub const ARROW: i32 = 0;
        pub const CUBE: i32 = 1;
        pub const SPHERE: i32 = 2;
        pub const CYLINDER: i32 = 3;
        pub const LINE_STRIP: i32 = 4;
        pub const LINE_LIST: i32 = 5;
        pub const CUBE_LIST: i32 = 6;
        pub const SPHERE_LIST: i32 = 7;
        pub const POINTS: i32 = 8;
        pub const TEXT_VIEW_FACING: i32 = 9;
        pub const MESH_RESOURCE: i32 = 10;
        pub const TRIANGLE_LIST: i32 = 11;
        pub const ARROW_STRIP: i32 = 12;
        pub const ADD: i32 = 0;
        pub const MODIFY: i32 = 0;
        pub const DELETE: i32 = 2;
        pub const DELETEALL: i32 = 3;
    }

    /// `visualization_msgs/msg/MarkerArray`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct MarkerArray {
        pub markers: Vec<Marker>,
    }
}

/// `rosgraph_msgs`: the `/clock` message.
pub mod rosgraph_msgs {
    use super::builtin_interfaces::Time;
    use serde::{Deserialize, Serialize};

    /// `rosgraph_msgs/msg/Clock`.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct Clock {
        pub clock: Time,
    }
}

/// `diagnostic_msgs`: the `/diagnostics` aggregate.
pub mod diagnostic_msgs {
    use serde::{Deserialize, Serialize};

    /// `diagnostic_msgs/msg/KeyValue`.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct KeyValue {
        pub key: String,
        pub value: String,
    }

    /// `diagnostic_msgs/msg/DiagnosticStatus`: one component's state.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct DiagnosticStatus {
        /// [`DiagnosticStatus::OK`] .. [`DiagnosticStatus::STALE`] (a `byte` on the wire).
        pub level: u8,
        pub name: String,
        pub message: String,
        pub hardware_id: String,
        pub values: Vec<KeyValue>,
    }

    impl DiagnosticStatus {
        pub const OK: u8 = 0;
        pub const WARN: u8 = 1;
        pub const ERROR: u8 = 2;
        pub const STALE: u8 = 3;
    }

    /// `diagnostic_msgs/msg/DiagnosticArray`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct DiagnosticArray {
        pub header: super::std_msgs::Header,
        pub status: Vec<DiagnosticStatus>,
    }
}

/// `lifecycle_msgs`: the managed-node (lifecycle) state machine's states and transitions, as
/// rcl_lifecycle publishes and serves them.
pub mod lifecycle_msgs {
    use serde::{Deserialize, Serialize};

    /// `lifecycle_msgs/msg/State`: a state's id ([`State::PRIMARY_STATE_UNCONFIGURED`] ..) and
    /// label.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct State {
        pub id: u8,
        pub label: String,
    }

    impl State {
        pub const PRIMARY_STATE_UNKNOWN: u8 = 0;
        pub const PRIMARY_STATE_UNCONFIGURED: u8 = 1;
        pub const PRIMARY_STATE_INACTIVE: u8 = 2;
        pub const PRIMARY_STATE_ACTIVE: u8 = 3;
        pub const PRIMARY_STATE_FINALIZED: u8 = 4;
        pub const TRANSITION_STATE_CONFIGURING: u8 = 10;
        pub const TRANSITION_STATE_CLEANINGUP: u8 = 11;
        pub const TRANSITION_STATE_SHUTTINGDOWN: u8 = 12;
        pub const TRANSITION_STATE_ACTIVATING: u8 = 13;
        pub const TRANSITION_STATE_DEACTIVATING: u8 = 14;
        pub const TRANSITION_STATE_ERRORPROCESSING: u8 = 15;
    }

    /// `lifecycle_msgs/msg/Transition`: a transition's id ([`Transition::TRANSITION_CONFIGURE`]
    /// ..) and label.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct Transition {
        pub id: u8,
        pub label: String,
    }

    impl Transition {
        pub const TRANSITION_CREATE: u8 = 0;
        pub const TRANSITION_CONFIGURE: u8 = 1;
        pub const TRANSITION_CLEANUP: u8 = 2;
        pub const TRANSITION_ACTIVATE: u8 = 3;
        pub const TRANSITION_DEACTIVATE: u8 = 4;
        pub const TRANSITION_UNCONFIGURED_SHUTDOWN: u8 = 5;
        pub const TRANSITION_INACTIVE_SHUTDOWN: u8 = 6;
        pub const TRANSITION_ACTIVE_SHUTDOWN: u8 = 7;
        pub const TRANSITION_DESTROY: u8 = 8;
        pub const TRANSITION_ON_CONFIGURE_SUCCESS: u8 = 10;
        pub const TRANSITION_ON_CONFIGURE_FAILURE: u8 = 11;
        pub const TRANSITION_ON_CONFIGURE_ERROR: u8 = 12;
        pub const TRANSITION_ON_CLEANUP_SUCCESS: u8 = 20;
        pub const TRANSITION_ON_CLEANUP_FAILURE: u8 = 21;
        pub const TRANSITION_ON_CLEANUP_ERROR: u8 = 22;
        pub const TRANSITION_ON_ACTIVATE_SUCCESS: u8 = 30;
        pub const TRANSITION_ON_ACTIVATE_FAILURE: u8 = 31;
        pub const TRANSITION_ON_ACTIVATE_ERROR: u8 = 32;
        pub const TRANSITION_ON_DEACTIVATE_SUCCESS: u8 = 40;
        pub const TRANSITION_ON_DEACTIVATE_FAILURE: u8 = 41;
        pub const TRANSITION_ON_DEACTIVATE_ERROR: u8 = 42;
        pub const TRANSITION_ON_SHUTDOWN_SUCCESS: u8 = 50;
        pub const TRANSITION_ON_SHUTDOWN_FAILURE: u8 = 51;
        pub const TRANSITION_ON_SHUTDOWN_ERROR: u8 = 52;
        pub const TRANSITION_ON_ERROR_SUCCESS: u8 = 60;
        pub const TRANSITION_ON_ERROR_FAILURE: u8 = 61;
        pub const TRANSITION_ON_ERROR_ERROR: u8 = 62;
        pub const TRANSITION_CALLBACK_SUCCESS: u8 = 97;
        pub const TRANSITION_CALLBACK_FAILURE: u8 = 98;
        pub const TRANSITION_CALLBACK_ERROR: u8 = 99;
    }

    /// `lifecycle_msgs/msg/TransitionDescription`: a transition and the states it joins.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct TransitionDescription {
        pub transition: Transition,
        pub start_state: State,
        pub goal_state: State,
    }

    /// `lifecycle_msgs/msg/TransitionEvent`: one change of state (`~/transition_event`).
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct TransitionEvent {
        /// The time point of the event (rcl_lifecycle leaves it 0).
        pub timestamp: u64,
        pub transition: Transition,
        pub start_state: State,
        pub goal_state: State,
    }
}

ros_message!(builtin_interfaces::Time, "builtin_interfaces/msg/Time");
ros_message!(lifecycle_msgs::State, "lifecycle_msgs/msg/State");
ros_message!(lifecycle_msgs::Transition, "lifecycle_msgs/msg/Transition");
ros_message!(
    lifecycle_msgs::TransitionDescription,
    "lifecycle_msgs/msg/TransitionDescription"
);
ros_message!(
    lifecycle_msgs::TransitionEvent,
    "lifecycle_msgs/msg/TransitionEvent"
);
ros_message!(diagnostic_msgs::KeyValue, "diagnostic_msgs/msg/KeyValue");
ros_message!(
    diagnostic_msgs::DiagnosticStatus,
    "diagnostic_msgs/msg/DiagnosticStatus"
);
ros_message!(
    diagnostic_msgs::DiagnosticArray,
    "diagnostic_msgs/msg/DiagnosticArray"
);
ros_message!(
    builtin_interfaces::Duration,
    "builtin_interfaces/msg/Duration"
);
ros_message!(std_msgs::Header, "std_msgs/msg/Header");
ros_message!(std_msgs::ColorRGBA, "std_msgs/msg/ColorRGBA");
ros_message!(geometry_msgs::Point, "geometry_msgs/msg/Point");
ros_message!(geometry_msgs::Vector3, "geometry_msgs/msg/Vector3");
ros_message!(geometry_msgs::Quaternion, "geometry_msgs/msg/Quaternion");
ros_message!(geometry_msgs::Pose, "geometry_msgs/msg/Pose");
ros_message!(geometry_msgs::PoseStamped, "geometry_msgs/msg/PoseStamped");
ros_message!(geometry_msgs::Transform, "geometry_msgs/msg/Transform");
ros_message!(
    geometry_msgs::TransformStamped,
    "geometry_msgs/msg/TransformStamped"
);
ros_message!(
    sensor_msgs::CompressedImage,
    "sensor_msgs/msg/CompressedImage"
);
ros_message!(tf2_msgs::TFMessage, "tf2_msgs/msg/TFMessage");
ros_message!(
    visualization_msgs::UVCoordinate,
    "visualization_msgs/msg/UVCoordinate"
);
ros_message!(
    visualization_msgs::MeshFile,
    "visualization_msgs/msg/MeshFile"
);
ros_message!(visualization_msgs::Marker, "visualization_msgs/msg/Marker");
ros_message!(
    visualization_msgs::MarkerArray,
    "visualization_msgs/msg/MarkerArray"
);
ros_message!(rosgraph_msgs::Clock, "rosgraph_msgs/msg/Clock");
