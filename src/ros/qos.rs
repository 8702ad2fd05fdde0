//! The QoS of every topic the node uses, set explicitly (ros2-client's defaults differ from
//! rclcpp's): what a Jazzy subscriber or publisher on the other end expects.

use ros2_client::qos::{Durability, History, QosProfile, Reliability, WhenFull};
use std::time::Duration;

fn reliable() -> Reliability {
    Reliability::Reliable {
        when_full: WhenFull::Wait(Duration::from_millis(100)),
    }
}

fn profile(reliability: Reliability, durability: Durability, depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(reliability)
        .durability(durability)
        .history(History::KeepLast { depth })
}

/// `booster_state` reader: best effort, keep last (matches reliable and best-effort writers).
pub fn booster_state() -> QosProfile {
    profile(Reliability::BestEffort, Durability::Volatile, 10)
}

/// `separation_command` reader: reliable, volatile, depth 10 (rclcpp's default).
pub fn separation_command() -> QosProfile {
    profile(reliable(), Durability::Volatile, 10)
}

/// `/clock` reader: rclcpp's ClockQoS (best effort, volatile, keep last 1).
pub fn clock() -> QosProfile {
    profile(Reliability::BestEffort, Durability::Volatile, 1)
}

/// `cap_pose`, `cap_state`, `markers` writers: reliable, volatile, depth 10.
pub fn stream() -> QosProfile {
    profile(reliable(), Durability::Volatile, 10)
}

/// `markers_static` writer: reliable, transient local, depth 1 (one MarkerArray with the pack
/// and the cap's mated outline, which an RViz started later still receives).
pub fn markers_static() -> QosProfile {
    profile(reliable(), Durability::TransientLocal, 1)
}

/// `clearance_status` writer: reliable, transient local, depth 1 (a late subscriber sees the
/// current phase).
pub fn clearance_status() -> QosProfile {
    profile(reliable(), Durability::TransientLocal, 1)
}

/// `contact_event` writer: reliable, transient local, depth 10.
pub fn contact_event() -> QosProfile {
    profile(reliable(), Durability::TransientLocal, 10)
}

/// `/tf` writer: reliable, volatile, depth 100 (as tf2_ros's TransformBroadcaster).
pub fn tf() -> QosProfile {
    profile(reliable(), Durability::Volatile, 100)
}

/// `/tf_static` writer: reliable, transient local, depth 1 (as tf2_ros's
/// StaticTransformBroadcaster).
pub fn tf_static() -> QosProfile {
    profile(reliable(), Durability::TransientLocal, 1)
}

/// `/diagnostics` writer: reliable, volatile, depth 1 (as diagnostic_updater).
pub fn diagnostics() -> QosProfile {
    profile(reliable(), Durability::Volatile, 1)
}
