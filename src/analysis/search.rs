//! The minimum separation velocity increment DV that clears the pack with a margin.
//!
//! A DV *clears* when its run has no contact with the pack outline and its minimum clearance
//! (over the checking period) is at least the margin. The search:
//!
//! 1. runs a coarse scan of `scan_points` DVs evenly over the bracket `[lo, hi]`, both ends
//!    included. The high end must clear and the low end must fail; otherwise the result says
//!    which end is wrong (with one exception: a low end of DV = 0 that clears means no DV is
//!    needed, and the answer is 0).
//! 2. If the scan's outcomes change more than once (clear, then fail again at a higher DV), the
//!    result is marked non-monotonic and every change is listed: nothing is hidden. The answer
//!    is then the DV above which every scanned DV clears (the last fail-to-clear change), and
//!    the first scanned DV that clears is given beside it.
//! 3. Bisection on the last fail-to-clear interval down to `tolerance`: `min_delta_v` is the
//!    upper end of the final interval (a DV whose run clears) and `fails_below` its lower end
//!    (a DV whose run fails), so `min_delta_v - fails_below <= tolerance`.
//!
//! Outcome changes narrower than the scan spacing can escape step 2; the spacing is reported.

use super::AnalysisError;
use crate::model::{Case, Outcome, RunSummary};
use rayon::prelude::*;
use serde::Serialize;

/// How the minimum DV is searched for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// Bracket low end, m/s: its run must fail.
    pub delta_v_lo_mps: f64,
    /// Bracket high end, m/s: its run must clear.
    pub delta_v_hi_mps: f64,
    /// Width of the final bisection interval, m/s.
    pub tolerance_mps: f64,
    /// Minimum clearance that counts as clear, m.
    pub margin_m: f64,
    /// DVs of the coarse scan over the bracket (ends included), at least 2.
    pub scan_points: usize,
}

/// The default bracket, m/s (0 to 200 ft/s, well past the report's 76 ft/s).
pub const DEFAULT_DELTA_V_RANGE_MPS: (f64, f64) = (0.0, 60.96);
/// The default bisection tolerance, m/s.
pub const DEFAULT_TOLERANCE_MPS: f64 = 1e-3;
/// The default number of scan points.
pub const DEFAULT_SCAN_POINTS: usize = 25;

impl Default for SearchOptions {
    fn default() -> Self {
        Self {
            delta_v_lo_mps: DEFAULT_DELTA_V_RANGE_MPS.0,
            delta_v_hi_mps: DEFAULT_DELTA_V_RANGE_MPS.1,
            tolerance_mps: DEFAULT_TOLERANCE_MPS,
            margin_m: 0.0,
            scan_points: DEFAULT_SCAN_POINTS,
        }
    }
}

impl SearchOptions {
    /// Check the options; the error names the option and the rule.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let (lo, hi) = (self.delta_v_lo_mps, self.delta_v_hi_mps);
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            return Err(AnalysisError::input(format!(
                "delta-v range {lo}:{hi}: needs 0 <= LO < HI (m/s)"
            )));
        }
        if hi > crate::model::dynamics::MAX_DELTA_V_MPS {
            return Err(AnalysisError::input(format!(
                "delta-v range {lo}:{hi}: HI must be at most {} m/s",
                crate::model::dynamics::MAX_DELTA_V_MPS
            )));
        }
        if !(self.tolerance_mps.is_finite() && self.tolerance_mps > 0.0) {
            return Err(AnalysisError::input(format!(
                "tolerance {}: must be a number greater than zero (m/s)",
                self.tolerance_mps
            )));
        }
        if !self.margin_m.is_finite() {
            return Err(AnalysisError::input(format!(
                "margin {}: must be a finite number (m)",
                self.margin_m
            )));
        }
        if self.scan_points < 2 {
            return Err(AnalysisError::input(format!(
                "scan points {}: must be at least 2 (the two ends of the bracket)",
                self.scan_points
            )));
        }
        Ok(())
    }
}

/// What the search found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchStatus {
    /// One change from fail to clear in the bracket: `min_delta_v` found.
    Ok,
    /// The outcome changes more than once across the bracket; `min_delta_v` is the DV above
    /// which every scanned DV clears, and the changes are listed.
    NonMonotonic,
    /// The low end already clears: lower the bracket.
    LowEndClears,
    /// The high end fails: raise the bracket.
    HighEndFails,
    /// A run failed (the model refused the case or its state became non-finite).
    Error,
}

impl SearchStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            SearchStatus::Ok => "ok",
            SearchStatus::NonMonotonic => "non_monotonic",
            SearchStatus::LowEndClears => "low_end_clears",
            SearchStatus::HighEndFails => "high_end_fails",
            SearchStatus::Error => "error",
        }
    }
}

/// A scan interval across which the outcome changes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transition {
    /// Lower scanned DV, m/s.
    pub from_delta_v: f64,
    /// Upper scanned DV, m/s.
    pub to_delta_v: f64,
    /// True for fail -> clear, false for clear -> fail.
    pub to_clear: bool,
}

/// The search's result for one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchResult {
    pub status: SearchStatus,
    /// Smallest DV found to clear, m/s (see the module docs).
    pub min_delta_v: Option<f64>,
    /// Largest DV found to fail just below it, m/s.
    pub fails_below: Option<f64>,
    /// The first scanned DV that clears, m/s.
    pub first_clear_delta_v: Option<f64>,
    /// Minimum clearance of the run at `min_delta_v`, m.
    pub min_clearance_at_min_delta_v: Option<f64>,
    /// Every scan interval where the outcome changes.
    pub transitions: Vec<Transition>,
    /// Spacing of the coarse scan, m/s.
    pub scan_spacing: f64,
    /// Runs made.
    pub runs: u32,
    /// Why, when the status is not `ok`.
    pub note: String,
}

/// One judged run.
#[derive(Debug, Clone)]
pub struct Verdict {
    pub delta_v_mps: f64,
    pub clears: bool,
    pub summary: RunSummary,
}

/// Whether a finished run clears with `margin_m`: no contact and minimum clearance >= margin.
pub fn clears(summary: &RunSummary, margin_m: f64) -> bool {
    summary.outcome == Outcome::Cleared && summary.min_clearance_m >= margin_m
}

/// Run `case` at DV and judge it.
pub fn judge(case: &Case, delta_v_mps: f64, margin_m: f64) -> Result<Verdict, AnalysisError> {
    let mut c = case.clone();
    c.conditions.delta_v_mps = delta_v_mps;
    let summary = c.run().map_err(|source| AnalysisError::Model {
        context: format!("{} at DV = {delta_v_mps} m/s", case.name),
        source,
    })?;
    Ok(Verdict {
        delta_v_mps,
        clears: clears(&summary, margin_m),
        summary,
    })
}

fn describe_fail(v: &Verdict, margin_m: f64) -> String {
    match &v.summary.contact {
        Some(c) => format!(
            "contact at {:.4} s, {:.3} m up the pack",
            c.elapsed_s, c.distance_up_pack_m
        ),
        None => format!(
            "minimum clearance {:.4} m < margin {margin_m} m",
            v.summary.min_clearance_m
        ),
    }
}

/// Find the minimum DV that clears `case` (see the module docs). The scan runs in parallel on
/// the current rayon pool; the result does not depend on the number of threads.
pub fn min_delta_v(case: &Case, opts: &SearchOptions) -> SearchResult {
    match search(case, opts) {
        Ok(r) => r,
        Err(e) => SearchResult {
            status: SearchStatus::Error,
            min_delta_v: None,
            fails_below: None,
            first_clear_delta_v: None,
            min_clearance_at_min_delta_v: None,
            transitions: Vec::new(),
            scan_spacing: spacing(opts),
            runs: 0,
            note: e.to_string(),
        },
    }
}

fn spacing(opts: &SearchOptions) -> f64 {
    (opts.delta_v_hi_mps - opts.delta_v_lo_mps) / (opts.scan_points.max(2) - 1) as f64
}

fn search(case: &Case, opts: &SearchOptions) -> Result<SearchResult, AnalysisError> {
    opts.validate()?;
    let (lo, hi) = (opts.delta_v_lo_mps, opts.delta_v_hi_mps);
    let n = opts.scan_points;
    let dv = |i: usize| {
        if i + 1 == n {
            hi
        } else {
            lo + (hi - lo) * i as f64 / (n - 1) as f64
        }
    };
    let scan: Vec<Verdict> = (0..n)
        .into_par_iter()
        .map(|i| judge(case, dv(i), opts.margin_m))
        .collect::<Result<_, _>>()?;
    let mut runs = n as u32;
    let transitions: Vec<Transition> = scan
        .windows(2)
        .filter(|w| w[0].clears != w[1].clears)
        .map(|w| Transition {
            from_delta_v: w[0].delta_v_mps,
            to_delta_v: w[1].delta_v_mps,
            to_clear: w[1].clears,
        })
        .collect();
    let first_clear = scan.iter().find(|v| v.clears).map(|v| v.delta_v_mps);
    let mut result = SearchResult {
        status: SearchStatus::Ok,
        min_delta_v: None,
        fails_below: None,
        first_clear_delta_v: first_clear,
        min_clearance_at_min_delta_v: None,
        transitions,
        scan_spacing: spacing(opts),
        runs,
        note: String::new(),
    };
    let top = &scan[n - 1];
    if !top.clears {
        result.status = SearchStatus::HighEndFails;
        result.note = format!(
            "the high end DV = {hi} m/s does not clear ({}): raise the bracket",
            describe_fail(top, opts.margin_m)
        );
        return Ok(result);
    }
    let Some(last_fail) = scan.iter().rposition(|v| !v.clears) else {
        if lo == 0.0 {
            result.min_delta_v = Some(0.0);
            result.min_clearance_at_min_delta_v = Some(scan[0].summary.min_clearance_m);
            result.note = "clears with no DV at all".into();
        } else {
            result.status = SearchStatus::LowEndClears;
            result.note = format!(
                "the low end DV = {lo} m/s already clears (minimum clearance {:.4} m): \
                 lower the bracket",
                scan[0].summary.min_clearance_m
            );
        }
        return Ok(result);
    };
    // The top clears and some DV fails: more than one change (including clear at the low end,
    // fail higher up, clear again) is non-monotonic.
    if result.transitions.len() > 1 {
        result.status = SearchStatus::NonMonotonic;
        let list = result
            .transitions
            .iter()
            .map(|t| {
                format!(
                    "{} between {:.4} and {:.4} m/s",
                    if t.to_clear {
                        "fail -> clear"
                    } else {
                        "clear -> fail"
                    },
                    t.from_delta_v,
                    t.to_delta_v
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        result.note = format!(
            "the outcome changes {} times over the bracket ({list}); min_delta_v is the DV \
             above which every scanned DV clears",
            result.transitions.len()
        );
    }
    let (mut a, mut b) = (scan[last_fail].clone(), scan[last_fail + 1].clone());
    while b.delta_v_mps - a.delta_v_mps > opts.tolerance_mps {
        let mid = 0.5 * (a.delta_v_mps + b.delta_v_mps);
        if mid <= a.delta_v_mps || mid >= b.delta_v_mps {
            break;
        }
        let v = judge(case, mid, opts.margin_m)?;
        runs += 1;
        if v.clears {
            b = v;
        } else {
            a = v;
        }
    }
    result.runs = runs;
    result.min_delta_v = Some(b.delta_v_mps);
    result.fails_below = Some(a.delta_v_mps);
    result.min_clearance_at_min_delta_v = Some(b.summary.min_clearance_m);
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_checked() {
        let o = SearchOptions {
            delta_v_lo_mps: 5.0,
            delta_v_hi_mps: 1.0,
            ..Default::default()
        };
        assert!(o.validate().unwrap_err().to_string().contains("LO < HI"));
        let o = SearchOptions {
            scan_points: 1,
            ..Default::default()
        };
        assert!(o.validate().unwrap_err().to_string().contains("at least 2"));
    }
}
