//! The DDS form of the QoS of the node's topics ([`crate::engine::topics`]): ros2-client's
//! profile with every policy set explicitly (its defaults differ from rclcpp's).

use crate::engine::topics::{self, Qos};
use ros2_client::qos::{Durability, History, QosProfile, Reliability, WhenFull};
use std::time::Duration;

/// The ros2-client profile of `q` (a full reliable writer history blocks up to 100 ms).
pub fn dds(q: &Qos) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(match q.reliability {
            topics::Reliability::Reliable => Reliability::Reliable {
                when_full: WhenFull::Wait(Duration::from_millis(100)),
            },
            topics::Reliability::BestEffort => Reliability::BestEffort,
        })
        .durability(match q.durability {
            topics::Durability::Volatile => Durability::Volatile,
            topics::Durability::TransientLocal => Durability::TransientLocal,
        })
        .history(History::KeepLast { depth: q.depth })
}

/// The profile of topic `t` of the table.
pub fn of(t: &topics::Topic) -> QosProfile {
    dds(&t.qos)
}

/// rmw's services default QoS (`rmw_qos_profile_services_default`): reliable, volatile, keep
/// last 10.
pub fn services() -> QosProfile {
    dds(&Qos {
        reliability: topics::Reliability::Reliable,
        durability: topics::Durability::Volatile,
        depth: 10,
    })
}
