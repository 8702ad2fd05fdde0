//! What a campaign (or a shard of one) found, in quantities that merge exactly (counts, run
//! lists, extremes with their run index), its output object with the contact probability's
//! interval and the success statement, and the merge of shards into the whole campaign.

use super::spec::{default_confidence, default_success_confidence};
use crate::analysis::shard::Shard;
use crate::analysis::stats;
use crate::analysis::AnalysisError;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// A clearance extreme and the run it came from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Extreme {
    /// Minimum clearance over the run, m.
    pub value: f64,
    pub run: u64,
}

/// What a campaign (or a shard of one) found: only quantities that merge exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    pub case: String,
    /// "proximity" (afterbody present) or "free_flight" (the sled).
    pub aero_mode: crate::model::AeroMode,
    /// "rk4" or "legacy".
    pub integrator: crate::model::Integrator,
    /// SHA-256 of the base case (vehicle, tables, conditions, options).
    pub case_digest: String,
    pub seed: u64,
    pub spec: Value,
    /// Runs in the whole campaign.
    pub campaign_runs: u64,
    /// The shard, or null for a whole (or merged) campaign.
    pub shard: Option<Shard>,
    /// Runs tallied here.
    pub runs: u64,
    pub contacts: u64,
    /// Indices of the runs with contact, ascending.
    pub contact_runs: Vec<u64>,
    /// Smallest minimum clearance of any run, m (the lowest run index on a tie).
    pub min_clearance: Option<Extreme>,
    /// Largest minimum clearance of any run, m.
    pub max_clearance: Option<Extreme>,
    /// Largest relative difference between a drawn and an applied value.
    pub max_applied_difference: f64,
    /// Case files written for the runs with contact.
    pub failed_cases: Vec<String>,
}

impl Tally {
    fn confidences(&self) -> (f64, f64) {
        let get = |k: &str, d: f64| self.spec.get(k).and_then(Value::as_f64).unwrap_or(d);
        (
            get("confidence", default_confidence()),
            get("success_confidence", default_success_confidence()),
        )
    }

    /// The output object: the tally plus `p_contact`, `p_contact_interval` [lower, upper]
    /// (Clopper-Pearson, two-sided, at the spec's `confidence`), and `success` (the
    /// order-statistics statement at `success_confidence`).
    pub fn to_json(&self) -> Value {
        let (conf, success_conf) = self.confidences();
        let mut v = serde_json::to_value(self).unwrap_or(Value::Null);
        let p = if self.runs == 0 {
            0.0
        } else {
            self.contacts as f64 / self.runs as f64
        };
        let (lo, hi) = stats::clopper_pearson(self.contacts, self.runs, conf);
        let success = stats::success_statement(self.contacts, self.runs, success_conf);
        if let Value::Object(m) = &mut v {
            m.insert("p_contact".into(), json!(p));
            m.insert("p_contact_interval".into(), json!([lo, hi]));
            m.insert("p_contact_interval_method".into(), json!("clopper-pearson"));
            m.insert("p_contact_interval_confidence".into(), json!(conf));
            m.insert("success".into(), json!(success));
        }
        v
    }

    /// Read a tally back from [`Tally::to_json`] output; `path` names it in errors.
    pub fn from_json(path: &str, v: &Value) -> Result<Self, AnalysisError> {
        serde_json::from_value(v.clone())
            .map_err(|e| AnalysisError::input(format!("{path}: not a dispersion result: {e}")))
    }

    /// Merge shard tallies into the tally of the whole campaign. The parts must come from the
    /// same campaign (case, spec, seed, number of runs) and cover every run exactly once.
    pub fn merge(parts: &[(String, Tally)]) -> Result<Tally, AnalysisError> {
        let Some((first_name, first)) = parts.first() else {
            return Err(AnalysisError::input("nothing to merge"));
        };
        let mut sorted: Vec<&(String, Tally)> = parts.iter().collect();
        for (name, t) in &sorted {
            for (what, same) in [
                ("case", t.case_digest == first.case_digest),
                ("seed", t.seed == first.seed),
                ("spec", t.spec == first.spec),
                ("number of runs", t.campaign_runs == first.campaign_runs),
            ] {
                if !same {
                    return Err(AnalysisError::input(format!(
                        "{name} and {first_name} come from different campaigns (their {what} \
                         differs)"
                    )));
                }
            }
        }
        Shard::check_cover(
            &mut sorted,
            first.campaign_runs,
            |t| t.shard,
            |name, t, runs| {
                (t.runs != runs)
                    .then(|| format!("{name}: tallies {} runs but its shard holds {runs}", t.runs))
            },
        )?;
        let mut m = Tally {
            shard: None,
            runs: 0,
            contacts: 0,
            contact_runs: Vec::new(),
            min_clearance: None,
            max_clearance: None,
            max_applied_difference: 0.0,
            failed_cases: Vec::new(),
            ..first.clone()
        };
        for (_, t) in sorted {
            m.runs += t.runs;
            m.contacts += t.contacts;
            m.contact_runs.extend(&t.contact_runs);
            m.failed_cases.extend(t.failed_cases.iter().cloned());
            m.max_applied_difference = m.max_applied_difference.max(t.max_applied_difference);
            // Parts come in run order, so strict comparisons keep the lowest run on a tie.
            if let Some(e) = t.min_clearance {
                if m.min_clearance.is_none_or(|x| e.value < x.value) {
                    m.min_clearance = Some(e);
                }
            }
            if let Some(e) = t.max_clearance {
                if m.max_clearance.is_none_or(|x| e.value > x.value) {
                    m.max_clearance = Some(e);
                }
            }
        }
        Ok(m)
    }
}
