//! A campaign: a base case, a spec, a seed and a number of runs; its runs (or a shard's) on
//! the current rayon pool, each in the [`Runner`] of its thread, with every applied input read
//! back and checked against the drawn one; and their [`Tally`].

use super::draws::{draw_from, settle, stream_id};
use super::spec::Spec;
use super::tally::{Extreme, Tally};
use crate::analysis::params::{Applier, Param};
use crate::analysis::rng::Draws;
use crate::analysis::shard::Shard;
use crate::analysis::AnalysisError;
use crate::model::{Case, Outcome, RunSummary};
use crate::msgs::hex;
use rayon::prelude::*;
use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};
use std::ops::Range;
use std::sync::{Mutex, OnceLock, PoisonError};

/// Most runs a rayon task takes at once: small, so that no core idles long at the end of a
/// campaign (or of a reliability campaign's point) while the other finishes a large share.
const RUNS_PER_TASK: usize = 8;

/// Largest relative difference accepted between a drawn and an applied value.
pub const APPLIED_TOLERANCE: f64 = 1e-9;

/// One run of a campaign.
#[derive(Debug, Clone)]
pub struct RunRecord {
    pub run: u64,
    /// Drawn values, in spec order, in each name's unit.
    pub drawn: Vec<f64>,
    /// The same, read back from the case that was run.
    pub applied: Vec<f64>,
    pub summary: RunSummary,
}

/// The case of one run of a campaign, as [`Campaign::run_case`] builds it.
#[derive(Debug, Clone)]
pub struct RunCase {
    /// The base case with the run's draws applied, named after the run.
    pub case: Case,
    /// Drawn values, in spec order, in each name's unit.
    pub drawn: Vec<f64>,
    /// The same, read back from the case.
    pub applied: Vec<f64>,
}

/// A campaign: a base case, a spec, a seed and a number of runs.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The base case (angles settled, see `settle_angle`).
    pub base: Case,
    pub spec: Spec,
    pub seed: u64,
    pub runs: u64,
    nominals: Vec<f64>,
    streams: Vec<u32>,
    /// SHA-256 of the base case, computed when a tally first needs it.
    case_digest: OnceLock<String>,
}

impl Campaign {
    pub fn new(base: &Case, spec: Spec, seed: u64, runs: u64) -> Result<Self, AnalysisError> {
        if runs == 0 {
            return Err(AnalysisError::input("--runs must be at least 1"));
        }
        let mut base = base.clone();
        settle(&mut base);
        let nominals = spec
            .parameters
            .iter()
            .map(|(p, _)| {
                p.nominal(&base).ok_or_else(|| {
                    AnalysisError::input(format!("{}: the case has no nominal value", p.name))
                })
            })
            .collect::<Result<_, _>>()?;
        let streams = spec
            .parameters
            .iter()
            .map(|(p, _)| stream_id(p.quantity))
            .collect();
        Ok(Self {
            base,
            spec,
            seed,
            runs,
            nominals,
            streams,
            case_digest: OnceLock::new(),
        })
    }

    /// SHA-256 of the base case (vehicle, tables, conditions, options).
    pub fn case_digest(&self) -> &str {
        self.case_digest
            .get_or_init(|| hex(&Sha256::digest(format!("{:?}", self.base))))
    }

    /// The drawn values of run `run`, in spec order.
    pub fn draws(&self, run: u64) -> Result<Vec<f64>, AnalysisError> {
        self.spec
            .parameters
            .iter()
            .zip(self.nominals.iter().zip(&self.streams))
            .map(|((p, d), (nominal, id))| {
                draw_from(Draws::new(self.seed, *id, run), p.quantity, d, *nominal)
            })
            .collect()
    }

    /// A runner of this campaign's runs (what a run works in, reused by the runs given to it).
    pub fn runner(&self) -> Runner<'_> {
        Runner {
            campaign: self,
            applier: Applier::new(&self.base),
            values: self.spec.parameters.iter().map(|(p, _)| (p, 0.0)).collect(),
            applied: vec![0.0; self.spec.parameters.len()],
        }
    }

    /// The case of run `run` (named after the run) with its drawn and applied values; the
    /// applied values are checked against the drawn ones.
    pub fn run_case(&self, run: u64) -> Result<RunCase, AnalysisError> {
        let mut runner = self.runner();
        let mut case = runner.case(run)?.clone();
        case.name = format!("{} dispersion seed {} run {run}", self.base.name, self.seed);
        Ok(RunCase {
            case,
            drawn: runner.drawn().collect(),
            applied: runner.applied.clone(),
        })
    }

    /// Run one run (with a runner of its own: [`Runner::run`] reuses one).
    pub fn run_one(&self, run: u64) -> Result<RunRecord, AnalysisError> {
        self.runner().run(run)
    }

    /// `f` on every run of `range` on the current rayon pool, in run order, each with the
    /// runner of the thread it runs on (one per thread, made on its first run); `on_run` after
    /// each.
    fn each_run<T: Send>(
        &self,
        range: Range<u64>,
        on_run: &(dyn Fn() + Sync),
        f: impl Fn(&mut Runner<'_>, u64) -> Result<T, AnalysisError> + Sync,
    ) -> Result<Vec<T>, AnalysisError> {
        self.check_range(&range)?;
        let runners: Vec<Mutex<Option<Runner<'_>>>> = (0..rayon::current_num_threads().max(1))
            .map(|_| Mutex::new(None))
            .collect();
        runs_of(range)
            .map(|r| {
                let thread = rayon::current_thread_index().unwrap_or(0) % runners.len();
                let mut slot = runners[thread]
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner);
                let result = f(slot.get_or_insert_with(|| self.runner()), r);
                on_run();
                result
            })
            .collect()
    }

    /// Run a range of runs on the current rayon pool, in run order; `on_run` after each.
    pub fn run_range(
        &self,
        range: Range<u64>,
        on_run: &(dyn Fn() + Sync),
    ) -> Result<Vec<RunRecord>, AnalysisError> {
        self.each_run(range, on_run, |runner, r| runner.run(r))
    }

    fn check_range(&self, range: &Range<u64>) -> Result<(), AnalysisError> {
        if range.end > self.runs || range.start > range.end {
            return Err(AnalysisError::input(format!(
                "runs {}..{} lie outside the campaign's 0..{}",
                range.start, range.end, self.runs
            )));
        }
        Ok(())
    }

    fn describe(&self, drawn: &[f64]) -> String {
        self.spec
            .parameters
            .iter()
            .zip(drawn)
            .map(|((p, _), v)| format!("{} = {v}", p.name))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// A run's inputs and outcome as one JSON line of the log (its case is built again: runs
    /// are deterministic, and records stay small).
    pub fn log_line(&self, rec: &RunRecord) -> Result<Value, AnalysisError> {
        let RunCase { case, .. } = self.run_case(rec.run)?;
        let named = |vals: &[f64]| {
            let mut m = Map::new();
            for ((p, _), v) in self.spec.parameters.iter().zip(vals) {
                m.insert(p.name.clone(), json!(v));
            }
            Value::Object(m)
        };
        Ok(json!({
            "run": rec.run,
            "seed": self.seed,
            "drawn": named(&rec.drawn),
            "applied": named(&rec.applied),
            "outcome": rec.summary.outcome,
            "min_clearance": rec.summary.min_clearance_m,
            "result": crate::config::report::summary_json(&case, &rec.summary),
        }))
    }

    /// Tally records (a whole campaign, or one shard's range).
    pub fn tally(&self, records: &[RunRecord], shard: Option<Shard>) -> Tally {
        let outcomes: Vec<RunOutcome> = records.iter().map(RunOutcome::of).collect();
        self.tally_of(&outcomes, shard)
    }

    /// Run and tally runs `range` on the current rayon pool without keeping their records; `on_run`
    /// after each.
    pub fn tally_outcomes(
        &self,
        range: Range<u64>,
        on_run: &(dyn Fn() + Sync),
    ) -> Result<Tally, AnalysisError> {
        let outcomes = self.outcomes(range.clone(), on_run)?;
        let shard = (range != (0..self.runs)).then_some(Shard {
            index: 0,
            count: 0,
            first_run: range.start,
            end_run: range.end,
        });
        Ok(self.tally_of(&outcomes, shard))
    }

    /// What a reliability campaign needs of each point: runs `range` run on the current rayon
    /// pool, their contacts counted and the smallest minimum clearance (the lowest run on a
    /// tie), as [`Self::tally_outcomes`] tallies them; `on_run` after each.
    pub fn contacts(
        &self,
        range: Range<u64>,
        on_run: &(dyn Fn() + Sync),
    ) -> Result<Contacts, AnalysisError> {
        let outcomes = self.outcomes(range, on_run)?;
        let mut e = Extremes::default();
        outcomes.iter().for_each(|r| e.add(r));
        Ok(Contacts {
            runs: outcomes.len() as u64,
            contacts: e.contacts,
            min_clearance: e.min_clearance,
        })
    }

    fn outcomes(
        &self,
        range: Range<u64>,
        on_run: &(dyn Fn() + Sync),
    ) -> Result<Vec<RunOutcome>, AnalysisError> {
        self.each_run(range, on_run, |runner, r| runner.outcome(r))
    }

    fn tally_of(&self, outcomes: &[RunOutcome], shard: Option<Shard>) -> Tally {
        let mut e = Extremes::default();
        let mut contact_runs = Vec::new();
        let mut max_applied_difference: f64 = 0.0;
        for r in outcomes {
            e.add(r);
            if r.contact {
                contact_runs.push(r.run);
            }
            max_applied_difference = max_applied_difference.max(r.max_applied_difference);
        }
        Tally {
            case: self.base.name.clone(),
            aero_mode: self.base.options.aero_mode,
            integrator: self.base.options.integrator,
            case_digest: self.case_digest().to_string(),
            seed: self.seed,
            spec: self.spec.to_json(),
            campaign_runs: self.runs,
            shard,
            runs: outcomes.len() as u64,
            contacts: e.contacts,
            contact_runs,
            min_clearance: e.min_clearance,
            max_clearance: e.max_clearance,
            max_applied_difference,
            failed_cases: Vec::new(),
        }
    }
}

/// A campaign's runs of one thread: what a run works in, made once and reused by every run
/// given to it (the campaign's [`Campaign::run_range`] and the others keep one per thread of
/// the pool). Its case is the campaign's base case with each run's draws applied in place
/// ([`Applier`]: no case or vehicle is built per run, the tables stay shared, the outlines are
/// moved in place), and its buffers hold the run's drawn and applied values. A run's result
/// depends on its index alone, not on the runs the runner did before.
#[derive(Debug)]
pub struct Runner<'c> {
    campaign: &'c Campaign,
    applier: Applier,
    /// The spec's parameters and the last run's drawn values, in spec order.
    values: Vec<(&'c Param, f64)>,
    /// The last run's applied values (read back from its case), in spec order.
    applied: Vec<f64>,
}

impl Runner<'_> {
    /// Run run `run`.
    pub fn run(&mut self, run: u64) -> Result<RunRecord, AnalysisError> {
        let summary = self.summary(run)?;
        Ok(RunRecord {
            run,
            drawn: self.drawn().collect(),
            applied: self.applied.clone(),
            summary,
        })
    }

    /// Run run `run` and keep what a tally needs of it.
    fn outcome(&mut self, run: u64) -> Result<RunOutcome, AnalysisError> {
        let summary = self.summary(run)?;
        Ok(RunOutcome::new(run, &summary, self.drawn(), &self.applied))
    }

    fn summary(&mut self, run: u64) -> Result<RunSummary, AnalysisError> {
        self.case(run)?
            .run()
            .map_err(|source| AnalysisError::Model {
                context: format!(
                    "run {run} ({})",
                    self.campaign.describe(&self.drawn().collect::<Vec<_>>())
                ),
                source,
            })
    }

    /// The last run's drawn values, in spec order.
    pub fn drawn(&self) -> impl Iterator<Item = f64> + '_ {
        self.values.iter().map(|(_, v)| *v)
    }

    /// The last run's applied values (read back from its case), in spec order.
    pub fn applied(&self) -> &[f64] {
        &self.applied
    }

    /// The case of run `run` (named as the base case), its drawn and applied values in this
    /// runner's buffers; the applied values are checked against the drawn ones.
    pub fn case(&mut self, run: u64) -> Result<&Case, AnalysisError> {
        let c = self.campaign;
        for (((p, d), (nominal, id)), (_, v)) in c
            .spec
            .parameters
            .iter()
            .zip(c.nominals.iter().zip(&c.streams))
            .zip(&mut self.values)
        {
            *v = draw_from(Draws::new(c.seed, *id, run), p.quantity, d, *nominal)?;
        }
        let case = self
            .applier
            .apply(&self.values)
            .map_err(|e| AnalysisError::input(format!("run {run}: {e}")))?;
        settle(case);
        for ((p, v), a) in self.values.iter().zip(&mut self.applied) {
            *a = p.applied(case, &c.base, *v);
            // NaN (an input that cannot be read back) fails too.
            let diff = relative_difference(*v, *a);
            if diff.is_nan() || diff > APPLIED_TOLERANCE {
                return Err(AnalysisError::Check(format!(
                    "run {run}: {} was drawn as {v} but {a} was applied",
                    p.name
                )));
            }
        }
        Ok(case)
    }
}

/// The contacts and the clearance extremes of runs added in run order (strict comparisons:
/// the lowest run on a tie).
#[derive(Debug, Default)]
struct Extremes {
    contacts: u64,
    min_clearance: Option<Extreme>,
    max_clearance: Option<Extreme>,
}

impl Extremes {
    fn add(&mut self, r: &RunOutcome) {
        self.contacts += u64::from(r.contact);
        let e = Extreme {
            value: r.min_clearance_m,
            run: r.run,
        };
        if self.min_clearance.is_none_or(|m| e.value < m.value) {
            self.min_clearance = Some(e);
        }
        if self.max_clearance.is_none_or(|m| e.value > m.value) {
            self.max_clearance = Some(e);
        }
    }
}

/// The runs of `range` as an indexed parallel iterator, split into tasks of at most
/// [`RUNS_PER_TASK`] runs.
fn runs_of(range: Range<u64>) -> impl IndexedParallelIterator<Item = u64> {
    let first = range.start;
    (0..(range.end - first) as usize)
        .into_par_iter()
        .with_max_len(RUNS_PER_TASK)
        .map(move |i| first + i as u64)
}

/// The contacts in runs of a campaign (a reliability campaign's point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contacts {
    pub runs: u64,
    pub contacts: u64,
    /// The smallest minimum clearance of any run, m (the lowest run on a tie).
    pub min_clearance: Option<Extreme>,
}

/// What a tally keeps of one run.
struct RunOutcome {
    run: u64,
    contact: bool,
    min_clearance_m: f64,
    max_applied_difference: f64,
}

impl RunOutcome {
    fn of(r: &RunRecord) -> Self {
        Self::new(r.run, &r.summary, r.drawn.iter().copied(), &r.applied)
    }

    fn new(
        run: u64,
        summary: &RunSummary,
        drawn: impl Iterator<Item = f64>,
        applied: &[f64],
    ) -> Self {
        Self {
            run,
            contact: summary.outcome == Outcome::Contact,
            min_clearance_m: summary.min_clearance_m,
            max_applied_difference: drawn
                .zip(applied)
                .map(|(d, a)| relative_difference(d, *a))
                .fold(0.0, f64::max),
        }
    }
}

fn relative_difference(drawn: f64, applied: f64) -> f64 {
    (applied - drawn).abs() / drawn.abs().max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A runner reused over runs in any order gives each run what a runner of its own gives it,
    /// bit for bit, and so do the per-thread runners of `run_range` and `tally_outcomes`.
    #[test]
    fn a_reused_runner_runs_as_a_fresh_one() {
        let base = crate::config::builtin_case("run0464_sled").unwrap();
        let c = Campaign::new(&base, Spec::builtin(), 11, 40).unwrap();
        let fresh: Vec<String> = (0..40)
            .map(|r| format!("{:?}", c.run_one(r).unwrap()))
            .collect();
        let mut runner = c.runner();
        for r in (0..40).rev().chain([7, 3, 7]) {
            let rec = runner.run(r).unwrap();
            assert_eq!(format!("{rec:?}"), fresh[r as usize], "run {r}");
            let RunCase {
                case,
                drawn,
                applied,
            } = c.run_case(r).unwrap();
            assert_eq!((drawn, applied), (rec.drawn, rec.applied), "run {r}");
            assert_eq!(
                format!("{:?}", case.run().unwrap()),
                format!("{:?}", rec.summary)
            );
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let recs = pool.install(|| c.run_range(5..40, &|| {}).unwrap());
        for rec in &recs {
            assert_eq!(format!("{rec:?}"), fresh[rec.run as usize]);
        }
        let whole = c.tally(&pool.install(|| c.run_range(0..40, &|| {}).unwrap()), None);
        assert_eq!(
            pool.install(|| c.tally_outcomes(0..40, &|| {}).unwrap()),
            whole
        );
        let contacts = pool.install(|| c.contacts(0..40, &|| {}).unwrap());
        assert_eq!(
            (contacts.runs, contacts.contacts, contacts.min_clearance),
            (40, whole.contacts, whole.min_clearance)
        );
    }
}
