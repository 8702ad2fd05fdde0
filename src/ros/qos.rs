//! The DDS QoS of the node's topics ([`crate::engine::topics`]), in the form the endpoints take:
//! the profile [`Qos::dds`] makes of the table's QoS, and rmw's services default.

use crate::engine::topics::{self, Qos};
use ros2_client::qos::QosProfile;

/// The ros2-client profile of `q` ([`Qos::dds`]).
pub fn dds(q: &Qos) -> QosProfile {
    q.dds()
}

/// The profile of topic `t` of the table.
pub fn of(t: &topics::Topic) -> QosProfile {
    t.qos.dds()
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
