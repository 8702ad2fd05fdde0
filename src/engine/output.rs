//! What the engine emits: one [`Output`] per message, each on its topic of [`super::topics`], in
//! one order for the live node, replay and the recording: the start-up messages (`/tf_static`,
//! `markers_static`, then an IDLE status), and per step the per-step streams (`cap_pose`,
//! `cap_state`, `/tf`, `markers`, `clearance_status`, when due) followed by the step's
//! `contact_event` (and, at step 0 of a run, `markers_static` for the run's vehicle).

use super::topics::{self, Topic};
use super::EngineConfig;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::geometry_msgs::{PoseStamped, Quaternion, Transform, TransformStamped, Vector3};
use crate::msgs::nosecap_msgs::{CapState, ClearanceStatus, ContactEvent};
use crate::msgs::outputs;
use crate::msgs::std_msgs::Header;
use crate::msgs::tf2_msgs::TFMessage;
use crate::msgs::visualization_msgs::MarkerArray;
use crate::msgs::{self, RosMessage};

/// One message the node publishes.
// Each output is built once and moved to its writer: boxing the larger ones would add an
// allocation per message for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    TfStatic(TFMessage),
    CapPose(PoseStamped),
    CapState(CapState),
    Tf(TFMessage),
    Markers(MarkerArray),
    /// The pack and the cap's mated outline: at start-up and with each accepted command (the
    /// run's vehicle).
    MarkersStatic(MarkerArray),
    ClearanceStatus(ClearanceStatus),
    ContactEvent(ContactEvent),
}

impl Output {
    /// The topics of the outputs, in their order.
    pub const TOPICS: [&'static Topic; 8] = [
        &topics::TF_STATIC,
        &topics::MARKERS_STATIC,
        &topics::CAP_POSE,
        &topics::CAP_STATE,
        &topics::TF,
        &topics::MARKERS,
        &topics::CLEARANCE_STATUS,
        &topics::CONTACT_EVENT,
    ];

    /// The topic it goes on.
    pub fn topic(&self) -> &'static Topic {
        match self {
            Output::TfStatic(_) => &topics::TF_STATIC,
            Output::CapPose(_) => &topics::CAP_POSE,
            Output::CapState(_) => &topics::CAP_STATE,
            Output::Tf(_) => &topics::TF,
            Output::Markers(_) => &topics::MARKERS,
            Output::MarkersStatic(_) => &topics::MARKERS_STATIC,
            Output::ClearanceStatus(_) => &topics::CLEARANCE_STATUS,
            Output::ContactEvent(_) => &topics::CONTACT_EVENT,
        }
    }

    /// Its CDR bytes (with the encapsulation header).
    pub fn encode(&self) -> Result<Vec<u8>, String> {
        fn e<M: RosMessage>(m: &M) -> Result<Vec<u8>, String> {
            msgs::try_encode(m).map_err(|e| format!("encoding {}: {e}", M::TYPE_NAME))
        }
        match self {
            Output::TfStatic(m) | Output::Tf(m) => e(m),
            Output::CapPose(m) => e(m),
            Output::CapState(m) => e(m),
            Output::Markers(m) | Output::MarkersStatic(m) => e(m),
            Output::ClearanceStatus(m) => e(m),
            Output::ContactEvent(m) => e(m),
        }
    }
}

/// Fixed frames, merged in one `/tf_static` message as tf2's static broadcaster does:
/// `<child>_mated` (the cap at separation) and `drogue_pack` (the pack's base plane on the
/// axis), both children of the booster frame.
pub fn static_transforms(cfg: &EngineConfig, stamp: Time) -> TFMessage {
    let e = &cfg.vehicle.data.envelope;
    let frame = |child: String, x: f64| TransformStamped {
        header: Header::new(stamp, &cfg.frames.booster),
        child_frame_id: child,
        transform: Transform {
            translation: Vector3::new(x, 0.0, 0.0),
            rotation: Quaternion::IDENTITY,
        },
    };
    TFMessage {
        transforms: vec![
            frame(format!("{}_mated", cfg.frames.nose_cap), 0.0),
            frame("drogue_pack".into(), e.base_corner_x1_m),
        ],
    }
}

/// `markers_static` for the vehicle of `cfg`.
pub fn static_markers(cfg: &EngineConfig, stamp: Time) -> MarkerArray {
    outputs::static_markers(&cfg.vehicle, stamp, &cfg.frames)
}

/// What the node publishes when it comes up, stamped `stamp`: the fixed frames, the static
/// markers, then IDLE.
pub fn startup(cfg: &EngineConfig, stamp: Time) -> [Output; 3] {
    [
        Output::TfStatic(static_transforms(cfg, stamp)),
        Output::MarkersStatic(static_markers(cfg, stamp)),
        Output::ClearanceStatus(outputs::status(
            ClearanceStatus::IDLE,
            0,
            "",
            stamp,
            &cfg.frames.booster,
        )),
    ]
}
