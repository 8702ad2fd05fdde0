//! Time for the node: ROS time (system time, or `/clock` with `use_sim_time`; 0 until the first
//! `/clock`), and the wall-clock form of the step schedule ([`crate::engine::schedule`]): with
//! `time_scale` > 0, step k of a run started at instant t0 is due at `t0 + k * step /
//! time_scale`.

use crate::engine::schedule::step_offset_ns;
use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};
use std::sync::Arc;
use tokio::time::{Duration, Instant};

/// System time, ns since the Unix epoch.
pub fn system_now_ns() -> i64 {
    match std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
        Ok(d) => i64::try_from(d.as_nanos()).unwrap_or(i64::MAX),
        Err(_) => 0,
    }
}

/// The node's ROS clock: system time, or the latest `/clock` when `use_sim_time` is on.
#[derive(Debug, Default)]
pub struct RosClock {
    use_sim_time: AtomicBool,
    sim_ns: AtomicI64,
    sim_seen: AtomicBool,
}

impl RosClock {
    pub fn new(use_sim_time: bool) -> Arc<Self> {
        let c = Self::default();
        c.use_sim_time.store(use_sim_time, Ordering::SeqCst);
        Arc::new(c)
    }

    /// ROS time now, ns.
    pub fn now_ns(&self) -> i64 {
        if self.use_sim_time() {
            self.sim_ns.load(Ordering::SeqCst)
        } else {
            system_now_ns()
        }
    }

    pub fn use_sim_time(&self) -> bool {
        self.use_sim_time.load(Ordering::SeqCst)
    }

    pub fn set_use_sim_time(&self, on: bool) {
        self.use_sim_time.store(on, Ordering::SeqCst);
    }

    /// Record a `/clock` value, ns.
    pub fn set_sim_ns(&self, ns: i64) {
        self.sim_ns.store(ns, Ordering::SeqCst);
        self.sim_seen.store(true, Ordering::SeqCst);
    }

    /// The latest `/clock`, if one arrived.
    pub fn sim_ns(&self) -> Option<i64> {
        self.sim_seen
            .load(Ordering::SeqCst)
            .then(|| self.sim_ns.load(Ordering::SeqCst))
    }
}

/// The deadlines of one real-time (or accelerated) run.
#[derive(Debug, Clone, Copy)]
pub struct Pacer {
    /// When the run started (step 0).
    pub t0: Instant,
    /// ROS time at the start, ns.
    pub ros_t0_ns: i64,
    pub step_s: f64,
    pub scale: f64,
}

impl Pacer {
    /// When step `k` is due.
    pub fn due(&self, k: u64) -> Instant {
        self.t0 + Duration::from_nanos(step_offset_ns(k, self.step_s, self.scale).max(0) as u64)
    }

    /// The ROS stamp of step `k`, ns (the ROS time at which it is due).
    pub fn stamp_ns(&self, k: u64) -> i64 {
        self.ros_t0_ns + step_offset_ns(k, self.step_s, self.scale)
    }
}

/// Pacing errors of a run (actual minus due, ns), for the log and the benchmark.
#[derive(Debug, Default, Clone)]
pub struct PacingStats {
    errors_ns: Vec<i64>,
}

impl PacingStats {
    pub fn push(&mut self, error_ns: i64) {
        self.errors_ns.push(error_ns);
    }

    pub fn len(&self) -> usize {
        self.errors_ns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.errors_ns.is_empty()
    }

    /// (p50, p99, max) in ns.
    pub fn summary(&self) -> Option<(i64, i64, i64)> {
        if self.errors_ns.is_empty() {
            return None;
        }
        let mut v = self.errors_ns.clone();
        v.sort_unstable();
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        Some((at(0.5), at(0.99), *v.last().unwrap_or(&0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_are_absolute_and_do_not_drift() {
        let t0 = Instant::now();
        let p = Pacer {
            t0,
            ros_t0_ns: 1_000,
            step_s: 0.003_906_25,
            scale: 1.0,
        };
        // Step 256 000 is exactly 1000 s after the start, to the nanosecond.
        assert_eq!(p.due(256_000) - t0, Duration::from_secs(1000));
        assert_eq!(p.stamp_ns(256_000), 1_000 + 1_000_000_000_000);
        let fast = Pacer { scale: 4.0, ..p };
        assert_eq!(fast.due(4) - t0, Duration::from_nanos(3_906_250));
        // A step size that is not a binary fraction: still no accumulated error.
        let q = Pacer { step_s: 0.001, ..p };
        assert_eq!(q.due(1_000_000) - t0, Duration::from_secs(1000));
    }

    /// The paced loop as the node runs it, under tokio's paused clock: every step fires exactly
    /// at t0 + k*step/scale, and a late step (the process stalled) is caught up at once without
    /// moving the later deadlines.
    #[tokio::test(start_paused = true)]
    async fn paced_steps_fire_on_absolute_deadlines_under_a_paused_clock() {
        let t0 = Instant::now();
        let p = Pacer {
            t0,
            ros_t0_ns: 0,
            step_s: 0.003_906_25,
            scale: 2.0,
        };
        let mut fired = Vec::new();
        for k in 1..=2000u64 {
            tokio::time::sleep_until(p.due(k)).await;
            fired.push(Instant::now());
            if k == 100 {
                // A 50 ms stall: steps 101.. are overdue and run back to back.
                tokio::time::advance(Duration::from_millis(50)).await;
            }
        }
        // tokio's timer fires on whole milliseconds, so each step is up to 1 ms late; with
        // absolute deadlines that lateness never accumulates (relative sleeps of one step each
        // would be 2000 * 46.875 us = 94 ms late by the end).
        let ms = Duration::from_millis(1);
        for (i, at) in fired.iter().enumerate() {
            let k = i as u64 + 1;
            assert!(*at >= p.due(k), "step {k} early");
            if !(101..=125).contains(&k) {
                assert!(*at - p.due(k) < ms, "step {k} late by {:?}", *at - p.due(k));
            }
        }
        // Steps 101..=125 fell due during the stall and ran at once, back to back.
        assert!(fired[100..125].iter().all(|t| *t == fired[100]));
        assert!(fired[1999] - p.due(2000) < ms);
        assert_eq!(p.due(2000) - t0, Duration::from_nanos(3_906_250_000));
    }

    #[test]
    fn clock_reads_zero_until_the_first_clock() {
        let c = RosClock::new(true);
        assert_eq!(c.now_ns(), 0);
        assert_eq!(c.sim_ns(), None);
        c.set_sim_ns(5);
        assert_eq!((c.now_ns(), c.sim_ns()), (5, Some(5)));
        c.set_use_sim_time(false);
        assert!(c.now_ns() > 1_600_000_000_000_000_000);
    }

    #[test]
    fn stats_percentiles() {
        let mut s = PacingStats::default();
        for i in 0..100 {
            s.push(i);
        }
        assert_eq!(s.summary(), Some((50, 98, 99)));
    }
}
