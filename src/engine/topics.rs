//! The node's topics, as data: the one table of every topic the node subscribes to or publishes
//! (its relative name, so that a namespace and remapping apply; its message type; its QoS; its
//! direction). The live node creates its endpoints from it, replay and `nosecap bag make` name
//! their bag topics from it, the demo talks to the node through it.
//!
//! QoS is set explicitly (ros2-client's defaults differ from rclcpp's): what a Jazzy subscriber
//! or publisher on the other end expects. Its DDS form is [`Qos::dds`] (ros2-client's profile,
//! as data: the live node's endpoints and the profiles a recording stores, through
//! `crate::bag::qos::from_dds`); `crate::ros::qos` applies it.

use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::geometry_msgs::PoseStamped;
use crate::msgs::nosecap_msgs::{
    BoosterState, CapState, ClearanceStatus, ContactEvent, SeparationCommand,
};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::tf2_msgs::TFMessage;
use crate::msgs::visualization_msgs::MarkerArray;
use crate::msgs::RosMessage;
use std::time::Duration;

/// Delivery guarantee.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    /// Reliable; a full writer history blocks the writer up to 100 ms.
    Reliable,
    BestEffort,
}

/// Whether late joiners get the last samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    Volatile,
    TransientLocal,
}

/// A topic's QoS: keep-last history of `depth`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    pub reliability: Reliability,
    pub durability: Durability,
    pub depth: usize,
}

impl Qos {
    /// The ros2-client profile of this QoS, every policy set explicitly (its defaults differ
    /// from rclcpp's; a full reliable writer history blocks up to 100 ms).
    pub fn dds(&self) -> ros2_client::qos::QosProfile {
        use ros2_client::qos::{self as dds, History, QosProfile, WhenFull};
        QosProfile::publisher_default()
            .reliability(match self.reliability {
                Reliability::Reliable => dds::Reliability::Reliable {
                    when_full: WhenFull::Wait(Duration::from_millis(100)),
                },
                Reliability::BestEffort => dds::Reliability::BestEffort,
            })
            .durability(match self.durability {
                Durability::Volatile => dds::Durability::Volatile,
                Durability::TransientLocal => dds::Durability::TransientLocal,
            })
            .history(History::KeepLast { depth: self.depth })
    }
}

/// Whether the node reads or writes a topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// The node subscribes (its inputs).
    In,
    /// The node publishes.
    Out,
}

/// One topic of the node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topic {
    /// Relative (or absolute, for `/tf`, `/tf_static`, `/clock`) name, before namespace and
    /// remapping.
    pub name: &'static str,
    /// `pkg/msg/Type`.
    pub type_name: &'static str,
    /// The node's reader QoS (inputs) or writer QoS (outputs).
    pub qos: Qos,
    pub direction: Direction,
}

impl Topic {
    /// Its name for a node in namespace `/` without remapping.
    pub fn default_name(&self) -> String {
        if self.name.starts_with('/') {
            self.name.to_string()
        } else {
            format!("/{}", self.name)
        }
    }
}

const fn qos(reliability: Reliability, durability: Durability, depth: usize) -> Qos {
    Qos {
        reliability,
        durability,
        depth,
    }
}

use Direction::{In, Out};
use Durability::{TransientLocal, Volatile};
use Reliability::{BestEffort, Reliable};

/// `booster_state` reader: best effort, keep last 10 (matches reliable and best-effort writers).
pub const BOOSTER_STATE: Topic = Topic {
    name: "booster_state",
    type_name: BoosterState::TYPE_NAME,
    qos: qos(BestEffort, Volatile, 10),
    direction: In,
};
/// `separation_command` reader: reliable, volatile, depth 10 (rclcpp's default).
pub const SEPARATION_COMMAND: Topic = Topic {
    name: "separation_command",
    type_name: SeparationCommand::TYPE_NAME,
    qos: qos(Reliable, Volatile, 10),
    direction: In,
};
/// `/clock` reader (with `use_sim_time`): rclcpp's ClockQoS (best effort, volatile, keep last 1).
pub const CLOCK: Topic = Topic {
    name: "/clock",
    type_name: Clock::TYPE_NAME,
    qos: qos(BestEffort, Volatile, 1),
    direction: In,
};
/// `/tf_static` writer: reliable, transient local, depth 1 (as tf2_ros's
/// StaticTransformBroadcaster).
pub const TF_STATIC: Topic = Topic {
    name: "/tf_static",
    type_name: TFMessage::TYPE_NAME,
    qos: qos(Reliable, TransientLocal, 1),
    direction: Out,
};
/// `cap_pose` writer: reliable, volatile, depth 10.
pub const CAP_POSE: Topic = Topic {
    name: "cap_pose",
    type_name: PoseStamped::TYPE_NAME,
    qos: qos(Reliable, Volatile, 10),
    direction: Out,
};
/// `cap_state` writer: reliable, volatile, depth 10.
pub const CAP_STATE: Topic = Topic {
    name: "cap_state",
    type_name: CapState::TYPE_NAME,
    qos: qos(Reliable, Volatile, 10),
    direction: Out,
};
/// `/tf` writer: reliable, volatile, depth 100 (as tf2_ros's TransformBroadcaster).
pub const TF: Topic = Topic {
    name: "/tf",
    type_name: TFMessage::TYPE_NAME,
    qos: qos(Reliable, Volatile, 100),
    direction: Out,
};
/// `markers` writer: reliable, volatile, depth 10.
pub const MARKERS: Topic = Topic {
    name: "markers",
    type_name: MarkerArray::TYPE_NAME,
    qos: qos(Reliable, Volatile, 10),
    direction: Out,
};
/// `markers_static` writer: reliable, transient local, depth 1 (one MarkerArray with the pack
/// and the cap's mated outline, which an RViz started later still receives).
pub const MARKERS_STATIC: Topic = Topic {
    name: "markers_static",
    type_name: MarkerArray::TYPE_NAME,
    qos: qos(Reliable, TransientLocal, 1),
    direction: Out,
};
/// `clearance_status` writer: reliable, transient local, depth 1 (a late subscriber sees the
/// current phase).
pub const CLEARANCE_STATUS: Topic = Topic {
    name: "clearance_status",
    type_name: ClearanceStatus::TYPE_NAME,
    qos: qos(Reliable, TransientLocal, 1),
    direction: Out,
};
/// `contact_event` writer: reliable, transient local, depth 10.
pub const CONTACT_EVENT: Topic = Topic {
    name: "contact_event",
    type_name: ContactEvent::TYPE_NAME,
    qos: qos(Reliable, TransientLocal, 10),
    direction: Out,
};

/// `/diagnostics` writer (the node's own health, not the engine's): reliable, volatile, depth 1
/// (as diagnostic_updater).
pub const DIAGNOSTICS: Topic = Topic {
    name: "/diagnostics",
    type_name: DiagnosticArray::TYPE_NAME,
    qos: qos(Reliable, Volatile, 1),
    direction: Out,
};

/// Every topic of the node: inputs, then the engine's outputs in the order of
/// [`super::Output`], then the node's own.
pub const TOPICS: [Topic; 12] = [
    BOOSTER_STATE,
    SEPARATION_COMMAND,
    CLOCK,
    TF_STATIC,
    MARKERS_STATIC,
    CAP_POSE,
    CAP_STATE,
    TF,
    MARKERS,
    CLEARANCE_STATUS,
    CONTACT_EVENT,
    DIAGNOSTICS,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_types_known() {
        for (i, t) in TOPICS.iter().enumerate() {
            assert!(
                TOPICS[..i].iter().all(|u| u.name != t.name),
                "{} twice",
                t.name
            );
            assert!(crate::msgs::type_info(t.type_name).is_some(), "{}", t.name);
        }
        assert_eq!(
            TOPICS.iter().filter(|t| t.direction == In).count(),
            3,
            "booster_state, separation_command, /clock"
        );
    }
}
