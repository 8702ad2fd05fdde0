//! `/diagnostics` (`diagnostic_msgs/msg/DiagnosticArray`, 1 Hz, as diagnostic_updater
//! publishes it): the node's health in four statuses (five for a managed node), each with its
//! level.
//!
//! | name | OK | WARN | ERROR |
//! |---|---|---|---|
//! | `<node>: pacing` | last paced run's p99 step lateness within 0.5 ms (or no paced run yet) | p99 above 0.5 ms | - |
//! | `<node>: inputs` | no undecodable message since the last report | some since the last report | - |
//! | `<node>: commands` | no rejected command since the last report | a command rejected since the last report | - |
//! | `<node>: recorder` | not recording, or recording | - | recording stopped on an error |
//! | `<node>: lifecycle` (managed only) | active | unconfigured, inactive or finalized | the last configure failed (the reason is the message) |
//!
//! Every status carries its counts as key/value pairs (totals since the node started).

use crate::msgs::builtin_interfaces::Time;
use crate::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::msgs::std_msgs::Header;

/// Step lateness above which a paced run is reported (p99), ns.
pub const PACING_WARN_NS: i64 = 500_000;

/// The recorder's state, as the node last saw it.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum RecorderState {
    #[default]
    Off,
    Recording(String),
    Closed(String),
    Failed(String),
}

/// What `/diagnostics` reports; updated by the node loop.
#[derive(Debug, Clone, Default)]
pub struct Diagnostics {
    /// Last paced run: (p50, p99, max) lateness in ns and its step count.
    pub pacing: Option<((i64, i64, i64), usize)>,
    pub paced_runs: u64,
    /// Undecodable messages per input topic (totals).
    pub undecodable: Vec<(String, u64)>,
    pub reported_undecodable: u64,
    pub accepted: u64,
    pub rejected: u64,
    pub repeated: u64,
    pub reported_rejected: u64,
    pub last_rejection: String,
    pub recorder: RecorderState,
    /// A managed node: its lifecycle state label, and why its last configure failed (cleared
    /// by a successful one).
    pub lifecycle: Option<(String, Option<String>)>,
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.into(),
        value: value.to_string(),
    }
}

impl Diagnostics {
    /// Set the undecodable count of `topic`.
    pub fn set_undecodable(&mut self, topic: &str, count: u64) {
        match self.undecodable.iter_mut().find(|(t, _)| t == topic) {
            Some((_, c)) => *c = count,
            None => self.undecodable.push((topic.to_string(), count)),
        }
    }

    pub fn note_rejected(&mut self, detail: &str) {
        self.rejected += 1;
        self.last_rejection = detail.to_string();
    }

    pub fn note_paced_run(&mut self, summary: (i64, i64, i64), steps: usize) {
        self.pacing = Some((summary, steps));
        self.paced_runs += 1;
    }

    /// The array to publish now; levels of `inputs` and `commands` compare with the previous
    /// report.
    pub fn report(&mut self, node: &str, stamp: Time) -> DiagnosticArray {
        let status =
            |level: u8, what: &str, message: String, values: Vec<KeyValue>| DiagnosticStatus {
                level,
                name: format!("{node}: {what}"),
                message,
                hardware_id: node.to_string(),
                values,
            };
        let pacing = match self.pacing {
            None => status(
                DiagnosticStatus::OK,
                "pacing",
                "no paced run yet".into(),
                vec![kv("paced_runs", 0)],
            ),
            Some(((p50, p99, max), steps)) => status(
                if p99 > PACING_WARN_NS {
                    DiagnosticStatus::WARN
                } else {
                    DiagnosticStatus::OK
                },
                "pacing",
                format!(
                    "last run: step lateness p99 {:.1} us, max {:.1} us over {steps} steps",
                    p99 as f64 / 1e3,
                    max as f64 / 1e3
                ),
                vec![
                    kv("paced_runs", self.paced_runs),
                    kv("lateness_p50_us", format!("{:.1}", p50 as f64 / 1e3)),
                    kv("lateness_p99_us", format!("{:.1}", p99 as f64 / 1e3)),
                    kv("lateness_max_us", format!("{:.1}", max as f64 / 1e3)),
                    kv("steps", steps),
                ],
            ),
        };
        let total: u64 = self.undecodable.iter().map(|(_, c)| c).sum();
        let new = total.saturating_sub(self.reported_undecodable);
        self.reported_undecodable = total;
        let inputs = status(
            if new > 0 {
                DiagnosticStatus::WARN
            } else {
                DiagnosticStatus::OK
            },
            "inputs",
            if new > 0 {
                format!("{new} undecodable messages dropped in the last second")
            } else {
                "every input decoded".into()
            },
            self.undecodable
                .iter()
                .map(|(t, c)| kv(&format!("undecodable {t}"), c))
                .collect(),
        );
        let new_rejected = self.rejected.saturating_sub(self.reported_rejected);
        self.reported_rejected = self.rejected;
        let commands = status(
            if new_rejected > 0 {
                DiagnosticStatus::WARN
            } else {
                DiagnosticStatus::OK
            },
            "commands",
            if new_rejected > 0 {
                format!("{new_rejected} rejected: {}", self.last_rejection)
            } else {
                format!("{} accepted, {} rejected", self.accepted, self.rejected)
            },
            vec![
                kv("accepted", self.accepted),
                kv("rejected", self.rejected),
                kv("repeated", self.repeated),
            ],
        );
        let recorder = match &self.recorder {
            RecorderState::Off => status(DiagnosticStatus::OK, "recorder", "off".into(), vec![]),
            RecorderState::Recording(dir) => status(
                DiagnosticStatus::OK,
                "recorder",
                format!("recording to {dir}"),
                vec![kv("directory", dir)],
            ),
            RecorderState::Closed(dir) => status(
                DiagnosticStatus::OK,
                "recorder",
                format!("closed {dir}"),
                vec![kv("directory", dir)],
            ),
            RecorderState::Failed(e) => status(
                DiagnosticStatus::ERROR,
                "recorder",
                format!("recording stopped: {e}"),
                vec![],
            ),
        };
        let mut all = vec![pacing, inputs, commands, recorder];
        if let Some((state, failure)) = &self.lifecycle {
            all.push(match failure {
                Some(why) => status(
                    DiagnosticStatus::ERROR,
                    "lifecycle",
                    format!("configure failed: {why}"),
                    vec![kv("state", state)],
                ),
                None => status(
                    if state == "active" {
                        DiagnosticStatus::OK
                    } else {
                        DiagnosticStatus::WARN
                    },
                    "lifecycle",
                    state.clone(),
                    vec![kv("state", state)],
                ),
            });
        }
        DiagnosticArray {
            header: Header::new(stamp, ""),
            status: all,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_follow_what_happened_since_the_last_report() {
        let mut d = Diagnostics::default();
        let r = d.report("/nosecap", Time::default());
        assert!(r.status.iter().all(|s| s.level == DiagnosticStatus::OK));
        assert_eq!(r.status[0].name, "/nosecap: pacing");
        d.set_undecodable("/booster_state", 3);
        d.note_rejected("delta_v must be positive");
        d.note_paced_run((100_000, 700_000, 900_000), 41);
        d.recorder = RecorderState::Failed("disk full".into());
        let r = d.report("/nosecap", Time::default());
        let levels: Vec<u8> = r.status.iter().map(|s| s.level).collect();
        assert_eq!(levels, [1, 1, 1, 2]);
        assert!(r.status[2].message.contains("delta_v"));
        // Nothing new: inputs and commands are OK again, the counts stay.
        let r = d.report("/nosecap", Time::default());
        assert_eq!(r.status[1].level, 0);
        assert_eq!(r.status[2].level, 0);
        assert!(r.status[1].values.iter().any(|v| v.value == "3"));
        assert_eq!(r.status.len(), 4, "no lifecycle status unmanaged");
    }

    #[test]
    fn a_managed_node_reports_its_state_and_a_failed_configure() {
        let mut d = Diagnostics {
            lifecycle: Some(("unconfigured".into(), Some("vehicle: no such file".into()))),
            ..Diagnostics::default()
        };
        let r = d.report("/nosecap", Time::default());
        let s = &r.status[4];
        assert_eq!((s.name.as_str(), s.level), ("/nosecap: lifecycle", 2));
        assert_eq!(s.message, "configure failed: vehicle: no such file");
        d.lifecycle = Some(("active".into(), None));
        assert_eq!(d.report("/nosecap", Time::default()).status[4].level, 0);
        d.lifecycle = Some(("inactive".into(), None));
        assert_eq!(d.report("/nosecap", Time::default()).status[4].level, 1);
    }
}
