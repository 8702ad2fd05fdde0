//! The pipelines from file to file, above the [`crate::engine`] and the [`crate::bag`]
//! container: what `nosecap replay` and `nosecap bag make` do, as library code (the CLI only
//! parses arguments and prints).
//!
//! - [`scenario`]: scenario files (a booster-state history and separation commands) and what a
//!   replay of their bag must give.
//! - [`mod@make`]: a scenario's input bag.
//! - [`bag_time`]: the engine driven in bag time, without I/O: the node's inputs ([`ReplayInput`])
//!   at their bag times in, every output the node would publish out with the time it is due.
//! - [`mod@replay`]: a recorded bag through [`bag_time`] into a new bag.

pub mod bag_time;
pub mod make;
pub mod replay;
pub mod scenario;

pub use bag_time::{Replay, ReplayInput};
pub use make::{default_output, make, MakeStorage};
pub use replay::{replay, ReplayError, ReplayOptions, ReplayReport, ReplayTopics};
pub use scenario::Scenario;

use crate::bag::qos::from_dds;
use crate::bag::QosProfile;
use crate::engine::topics::Topic;

/// The rosbag2 QoS a topic of the node's table is recorded with: the profile the node offers
/// (or reads) it with over DDS.
fn recorded_qos(t: &Topic) -> QosProfile {
    from_dds(&t.qos.dds())
}
