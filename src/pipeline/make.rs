//! `bag make`: the input bag of a scenario file ([`super::scenario`]), as an upstream node would
//! record it: `booster_state` and `separation_command` with the QoS the node's readers take,
//! `/clock` as `ros2 bag play --clock` offers it. Jazzy's MCAP layout, or a Humble-era sqlite3
//! bag.

use super::bag_time::ReplayInput;
use super::recorded_qos;
use super::scenario::Scenario;
use crate::bag::writer::{BagSummary, BagWriter, TopicId, WriterOptions};
use crate::bag::{BagError, QosProfile, TopicSpec};
use crate::msgs::nosecap_msgs::{BoosterState, SeparationCommand};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::{self, RosMessage};
use std::path::{Path, PathBuf};

/// Storage of a made bag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MakeStorage {
    /// Jazzy: metadata.yaml v9 and MCAP.
    Mcap,
    /// Humble: metadata.yaml v5 and a sqlite3 `.db3` with Humble's schema.
    HumbleSqlite3,
}

/// The topics of a scenario's bag, with the QoS an upstream node would offer them with (the
/// node's own reader QoS; `/clock` as `ros2 bag play --clock` offers it).
fn topic_specs(s: &Scenario) -> [TopicSpec; 3] {
    use crate::engine::topics as t;
    [
        TopicSpec::of::<BoosterState>(&s.topics.booster_state, recorded_qos(&t::BOOSTER_STATE)),
        TopicSpec::of::<SeparationCommand>(
            &s.topics.separation_command,
            recorded_qos(&t::SEPARATION_COMMAND),
        ),
        TopicSpec::of::<Clock>(&s.topics.clock, QosProfile::clock()),
    ]
}

fn encode<M: RosMessage>(m: &M, out: &Path) -> Result<Vec<u8>, BagError> {
    msgs::try_encode(m)
        .map_err(|e| BagError::invalid(out, format!("encoding {}: {e}", M::TYPE_NAME)))
}

/// Write the input bag of `scenario` into new bag directory `out`.
pub fn make(
    scenario: &Scenario,
    out: &Path,
    storage: MakeStorage,
    options: WriterOptions,
) -> Result<BagSummary, BagError> {
    let specs = topic_specs(scenario);
    match storage {
        MakeStorage::Mcap => {
            let mut w = BagWriter::create(out, options)?;
            let mut ids: Vec<TopicId> = Vec::new();
            for (i, s) in specs.into_iter().enumerate() {
                if i == 2 && scenario.clock_hz == 0.0 {
                    continue;
                }
                ids.push(w.add_topic(s)?);
            }
            scenario.for_each_message(|t, m| match m {
                ReplayInput::Booster(b) => {
                    let d = encode(&b, out)?;
                    w.write(ids[0], t, t, &d)
                }
                ReplayInput::Command(c) => {
                    let d = encode(&c, out)?;
                    w.write(ids[1], t, t, &d)
                }
                ReplayInput::Clock(c) => {
                    let d = encode(&c, out)?;
                    w.write(ids[2], t, t, &d)
                }
            })?;
            w.finish()
        }
        MakeStorage::HumbleSqlite3 => {
            let topics: Vec<TopicSpec> = specs
                .into_iter()
                .enumerate()
                .filter(|(i, _)| *i != 2 || scenario.clock_hz > 0.0)
                .map(|(_, s)| s)
                .collect();
            let mut w = crate::bag::humble::HumbleWriter::create(out, &topics)?;
            scenario.for_each_message(|t, m| match m {
                ReplayInput::Booster(b) => w.write(0, t, &encode(&b, out)?),
                ReplayInput::Command(c) => w.write(1, t, &encode(&c, out)?),
                ReplayInput::Clock(c) => w.write(2, t, &encode(&c, out)?),
            })?;
            w.finish()
        }
    }
}

/// The path of a scenario's default output bag: its name in the current directory.
pub fn default_output(s: &Scenario) -> PathBuf {
    PathBuf::from(s.name.replace(['/', ' '], "_"))
}
