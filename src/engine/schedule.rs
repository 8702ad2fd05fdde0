//! The step schedule of a separation, in ROS or bag time (ns), for every way of pacing it.
//!
//! Step k of a run started at t0 is due at `t0 + k * step / scale`, computed from k each time
//! (absolute deadlines: a late step does not delay the next ones and the run does not drift).
//! In real time `scale` is the node's `time_scale` (its wall-clock form is
//! `crate::ros::time::Pacer`); in sim time and in bag time (replay) `scale` is 1 and t0 is the
//! clock at the command (sim time: the first `/clock` at or after it), so a clock jump is caught
//! up in whole steps.

/// Offset of step `k` from the start of a run, ns: `k * step / scale`.
pub fn step_offset_ns(k: u64, step_s: f64, scale: f64) -> i64 {
    (k as f64 * step_s / scale * 1e9).round() as i64
}

/// When step `k` of a run started at `start_ns` is due, in sim or bag time, ns.
pub fn due_ns(start_ns: u64, k: u64, step_s: f64) -> u64 {
    start_ns.saturating_add(step_offset_ns(k, step_s, 1.0).max(0) as u64)
}

/// The sim-time schedule of one run: starts at the first `/clock` at or after the command.
#[derive(Debug, Clone, Copy)]
pub struct SimSchedule {
    /// Sim time of step 0, ns (set by the first clock when none had arrived).
    pub t0_ns: Option<i64>,
    pub step_s: f64,
}

impl SimSchedule {
    /// The sim stamp of step `k`, ns.
    pub fn stamp_ns(&self, k: u64) -> Option<i64> {
        self.t0_ns
            .map(|t0| t0 + step_offset_ns(k, self.step_s, 1.0))
    }

    /// Whether step `k` is due at sim time `now_ns`.
    pub fn is_due(&self, k: u64, now_ns: i64) -> bool {
        self.stamp_ns(k).is_some_and(|t| t <= now_ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_are_absolute() {
        // Step 256 000 of 2^-8 s is exactly 1000 s, at any scale a power of two.
        assert_eq!(
            step_offset_ns(256_000, 0.003_906_25, 1.0),
            1_000_000_000_000
        );
        assert_eq!(step_offset_ns(4, 0.003_906_25, 4.0), 3_906_250);
        assert_eq!(step_offset_ns(1_000_000, 0.001, 1.0), 1_000_000_000_000);
        assert_eq!(due_ns(5, 2, 0.5), 1_000_000_005);
    }

    #[test]
    fn sim_schedule_waits_for_the_first_clock() {
        let mut s = SimSchedule {
            t0_ns: None,
            step_s: 0.5,
        };
        assert!(!s.is_due(0, i64::MAX));
        s.t0_ns = Some(10_000_000_000);
        assert!(s.is_due(2, 11_000_000_000));
        assert!(!s.is_due(3, 11_000_000_000));
    }
}
