//! Monte Carlo dispersion: many runs of one case with its inputs drawn from stated
//! uncertainties, the probability of contact with its Clopper-Pearson interval, and the
//! order-statistics success statement.
//!
//! Reproducibility: every draw comes from the counter-based generator of [`crate::analysis::rng`]
//! (Philox4x32-10 keyed by the seed, the counter naming the run, the parameter and the draw), so
//! a run's inputs depend on (seed, parameter, run index) alone: not on the number of threads, on
//! sharding, or on the other parameters, and no generator is seeded per run.
//!
//! Sharding: shard `i/n` (1-based) takes runs `[(i-1) N / n, i N / n)`; [`Tally`] holds only
//! quantities that merge exactly (counts, run lists, extremes with their run index), so merged
//! shards equal the unsharded campaign field for field.
//!
//! Cost: a run builds no case. Each thread of a campaign keeps one [`Runner`], whose case the
//! run's draws are written into ([`Applier`]: the vehicle's numbers in place, its outlines moved
//! in place, the tables shared), so a run costs its trajectory, its draws and a few thousand
//! instructions more, and allocates only its record.
//!
//! Every run's applied inputs are read back from the case actually run
//! ([`Param::applied`]) and checked against the drawn values; a run that fails is written out
//! as a case file (and its vehicle file) that `nosecap simulate --case FILE` re-runs alone with
//! the same result, bit for bit.

use crate::analysis::params::{Applier, Param, Quantity};
use crate::analysis::rng::{self, Draws};
use crate::analysis::stats;
use crate::analysis::{hex, AnalysisError};
use crate::config::case::{AtmosphereFile, CaseFile, ConditionsFile, PressureFile, RunFile};
use crate::model::{Case, Outcome, RunSummary};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock, PoisonError};

/// Most runs a rayon task takes at once: small, so that no core idles long at the end of a
/// campaign (or of a reliability campaign's point) while the other finishes a large share.
const RUNS_PER_TASK: usize = 8;

/// The built-in spec (`config/dispersions/default.toml`).
pub const DEFAULT_SPEC: &str = include_str!("../../../config/dispersions/default.toml");

/// Largest relative difference accepted between a drawn and an applied value.
pub const APPLIED_TOLERANCE: f64 = 1e-9;

/// How one parameter is distributed around its nominal value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Normal with 1-sigma `sigma`, redrawn beyond +-`truncate_sigma` sigma.
    Normal {
        sigma: f64,
        #[serde(default = "default_truncate")]
        truncate_sigma: f64,
        #[serde(default)]
        relative: bool,
    },
    /// Uniform within +-`half_width`.
    Uniform {
        half_width: f64,
        #[serde(default)]
        relative: bool,
    },
}

fn default_truncate() -> f64 {
    3.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    #[serde(default = "default_confidence")]
    confidence: f64,
    #[serde(default = "default_success_confidence")]
    success_confidence: f64,
    #[serde(default)]
    parameters: BTreeMap<String, Distribution>,
}

fn default_confidence() -> f64 {
    0.95
}

fn default_success_confidence() -> f64 {
    0.90
}

/// A validated dispersion spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Two-sided confidence of the interval on the contact probability.
    pub confidence: f64,
    /// One-sided confidence of the success statement.
    pub success_confidence: f64,
    /// The dispersed parameters, sorted by name.
    pub parameters: Vec<(Param, Distribution)>,
}

impl Spec {
    /// Parse a spec; `path` names it in errors.
    pub fn parse(path: &str, text: &str) -> Result<Self, AnalysisError> {
        let file: SpecFile = crate::config::parse_toml(path, text)
            .map_err(|e| AnalysisError::input(e.to_string()))?;
        let bad = |msg: String| AnalysisError::input(format!("{path}: {msg}"));
        for (key, v) in [
            ("confidence", file.confidence),
            ("success_confidence", file.success_confidence),
        ] {
            if !(v > 0.0 && v < 1.0) {
                return Err(bad(format!(
                    "{key} = {v}: must lie strictly between 0 and 1"
                )));
            }
        }
        let mut parameters: Vec<(Param, Distribution)> = Vec::new();
        for (name, dist) in file.parameters {
            let param = Param::parse(&name).map_err(|e| bad(format!("parameters.{name}: {e}")))?;
            match param.quantity {
                Quantity::Altitude => {
                    return Err(bad(format!(
                        "parameters.{name}: a case holds density and gravity, not an altitude: \
                         disperse air_density_kg_m3 and gravity_mps2"
                    )))
                }
                Quantity::FreeFlight => {
                    return Err(bad(format!(
                        "parameters.{name}: the aerodynamic mode is not a continuous input: \
                         run one campaign per mode (--free-flight / --proximity)"
                    )))
                }
                _ => {}
            }
            if let Some((other, _)) = parameters
                .iter()
                .find(|(p, _)| p.quantity == param.quantity)
            {
                return Err(bad(format!(
                    "parameters.{name} and parameters.{} are the same input",
                    other.name
                )));
            }
            let check = |field: &str, v: f64, positive: bool| {
                let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
                if ok {
                    Ok(())
                } else {
                    Err(bad(format!(
                        "parameters.{name}.{field} = {v}: must be a finite number {}",
                        if positive {
                            "greater than zero"
                        } else {
                            "zero or more"
                        }
                    )))
                }
            };
            match &dist {
                Distribution::Normal {
                    sigma,
                    truncate_sigma,
                    ..
                } => {
                    check("sigma", *sigma, false)?;
                    check("truncate_sigma", *truncate_sigma, true)?;
                    if *truncate_sigma < 0.5 {
                        return Err(bad(format!(
                            "parameters.{name}.truncate_sigma = {truncate_sigma}: must be at \
                             least 0.5 (draws beyond it are drawn again)"
                        )));
                    }
                }
                Distribution::Uniform { half_width, .. } => {
                    check("half_width", *half_width, false)?
                }
            }
            parameters.push((param, dist));
        }
        Ok(Self {
            confidence: file.confidence,
            success_confidence: file.success_confidence,
            parameters,
        })
    }

    /// The built-in spec.
    pub fn builtin() -> Self {
        // The built-in file is part of the program and is checked by the test suite.
        Self::parse("config/dispersions/default.toml", DEFAULT_SPEC)
            .expect("built-in dispersion spec is valid")
    }

    /// Load a spec file.
    pub fn load(path: &Path) -> Result<Self, AnalysisError> {
        let text = std::fs::read_to_string(path).map_err(|e| AnalysisError::io(path, e))?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// The spec as JSON (as written in outputs, and compared when shards merge).
    pub fn to_json(&self) -> Value {
        let mut params = Map::new();
        for (p, d) in &self.parameters {
            params.insert(p.name.clone(), json!(d));
        }
        json!({
            "confidence": self.confidence,
            "success_confidence": self.success_confidence,
            "parameters": params,
        })
    }
}

/// The counter word of a parameter ([`rng::param_id`] of its canonical name).
pub fn stream_id(quantity: Quantity) -> u32 {
    rng::param_id(quantity.canonical())
}

/// Draw one value: `nominal` plus a deviation from `dist`, for run `run` of seed `seed`.
pub fn draw(
    seed: u64,
    quantity: Quantity,
    dist: &Distribution,
    nominal: f64,
    run: u64,
) -> Result<f64, AnalysisError> {
    draw_from(
        Draws::new(seed, stream_id(quantity), run),
        quantity,
        dist,
        nominal,
    )
}

fn draw_from(
    mut rng: Draws,
    quantity: Quantity,
    dist: &Distribution,
    nominal: f64,
) -> Result<f64, AnalysisError> {
    match *dist {
        Distribution::Normal {
            sigma,
            truncate_sigma,
            relative,
        } => {
            let s = if relative {
                sigma * nominal.abs()
            } else {
                sigma
            };
            for _ in 0..10_000 {
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                if z.abs() <= truncate_sigma {
                    return Ok(nominal + s * z);
                }
            }
            Err(AnalysisError::Check(format!(
                "{}: no draw within {truncate_sigma} sigma in 10000 tries",
                quantity.canonical()
            )))
        }
        Distribution::Uniform {
            half_width,
            relative,
        } => {
            let h = if relative {
                half_width * nominal.abs()
            } else {
                half_width
            };
            let u: f64 = rng.random_range(-1.0..=1.0);
            Ok(nominal + h * u)
        }
    }
}

/// An angle in radians moved to the nearest value that survives a trip through degrees
/// (`r.to_degrees().to_radians() == r`), so that a case file written in degrees re-runs with the
/// very same bits.
fn settle_angle(r: f64) -> f64 {
    let mut r = r;
    for _ in 0..8 {
        let n = r.to_degrees().to_radians();
        if n == r {
            break;
        }
        r = n;
    }
    r
}

fn settle(case: &mut Case) {
    let c = &mut case.conditions;
    c.angle_of_attack_rad = settle_angle(c.angle_of_attack_rad);
    c.flight_path_angle_rad = settle_angle(c.flight_path_angle_rad);
    c.pitch_rate_rad_s = settle_angle(c.pitch_rate_rad_s);
}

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

    /// The case of run `run` (named after the run) and its drawn and applied values; the applied
    /// values are checked against the drawn ones.
    pub fn case_for(&self, run: u64) -> Result<(Case, Vec<f64>, Vec<f64>), AnalysisError> {
        let mut runner = self.runner();
        let mut case = runner.case(run)?.clone();
        case.name = format!("{} dispersion seed {} run {run}", self.base.name, self.seed);
        Ok((case, runner.drawn().collect(), runner.applied.clone()))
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
        let (case, _, _) = self.case_for(rec.run)?;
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

/// One shard of a campaign: `index` of `count`, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
    /// First run of the shard.
    pub first_run: u64,
    /// One past the last run.
    pub end_run: u64,
}

impl Shard {
    /// Parse `i/n` (1 <= i <= n) and place it in a campaign of `runs` runs.
    pub fn parse(text: &str, runs: u64) -> Result<Self, AnalysisError> {
        let bad = |why: &str| {
            AnalysisError::input(format!(
                "--shard '{text}': {why} (expected i/n with 1 <= i <= n, e.g. 1/4)"
            ))
        };
        let (i, n) = text.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let i: u64 = i
            .trim()
            .parse()
            .map_err(|_| bad("i is not a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| bad("n is not a whole number"))?;
        if n == 0 || i == 0 || i > n {
            return Err(bad(if i == 0 {
                "shards count from 1"
            } else {
                "i must lie within 1..n"
            }));
        }
        let at = |k: u64| (u128::from(k) * u128::from(runs) / u128::from(n)) as u64;
        Ok(Self {
            index: i,
            count: n,
            first_run: at(i - 1),
            end_run: at(i),
        })
    }

    /// `--shard auto`: the index and count a batch scheduler sets, from `env`:
    /// Slurm job arrays (`SLURM_ARRAY_TASK_ID`, with `SLURM_ARRAY_TASK_COUNT`, or
    /// `SLURM_ARRAY_TASK_MIN`/`MAX`; the index counts from the array's first task) or
    /// Kubernetes Indexed Jobs (`JOB_COMPLETION_INDEX`, 0-based, with `count`, the Job's
    /// `completions`). `count`, when given, must agree with Slurm's.
    pub fn auto(
        env: impl Fn(&str) -> Option<String>,
        count: Option<u64>,
        runs: u64,
    ) -> Result<Self, AnalysisError> {
        let num = |name: &str| -> Result<Option<u64>, AnalysisError> {
            env(name)
                .map(|v| {
                    v.trim().parse::<u64>().map_err(|_| {
                        AnalysisError::input(format!(
                            "--shard auto: {name}={v:?} is not a whole number"
                        ))
                    })
                })
                .transpose()
        };
        let (index, n) = if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let slurm_count = match (num("SLURM_ARRAY_TASK_COUNT")?, num("SLURM_ARRAY_TASK_MAX")?) {
                (Some(c), _) => Some(c),
                (None, Some(max)) if max >= min => Some(max - min + 1),
                _ => None,
            };
            let n = match (slurm_count, count) {
                (Some(a), Some(b)) if a != b => {
                    return Err(AnalysisError::input(format!(
                        "--shard auto: the Slurm array has {a} tasks but --shard-count is {b}"
                    )))
                }
                (Some(a), _) | (None, Some(a)) => a,
                (None, None) => {
                    return Err(AnalysisError::input(
                        "--shard auto: SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX (give --shard-count)",
                    ))
                }
            };
            if id < min {
                return Err(AnalysisError::input(format!(
                    "--shard auto: SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
                )));
            }
            (id - min + 1, n)
        } else if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            let n = count.ok_or_else(|| {
                AnalysisError::input(
                    "--shard auto: JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job): give the Job's completions as --shard-count",
                )
            })?;
            (i + 1, n)
        } else {
            return Err(AnalysisError::input(
                "--shard auto: neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) is set",
            ));
        };
        Self::parse(&format!("{index}/{n}"), runs)
    }

    /// `--shard i/n` or `--shard auto` (from the process environment).
    pub fn from_arg(text: &str, count: Option<u64>, runs: u64) -> Result<Self, AnalysisError> {
        if text.trim() == "auto" {
            Self::auto(|k| std::env::var(k).ok(), count, runs)
        } else {
            Self::parse(text, runs)
        }
    }

    pub fn range(&self) -> Range<u64> {
        self.first_run..self.end_run
    }

    /// Sort `parts` (named, each with its shard or `None` for a whole campaign) by their runs
    /// and check that they cover runs `0..runs` exactly once; `misfit` says what is wrong with
    /// a part whose own counts do not fit its shard's number of runs.
    pub fn check_cover<T>(
        parts: &mut [&(String, T)],
        runs: u64,
        shard: impl Fn(&T) -> Option<Shard>,
        misfit: impl Fn(&str, &T, u64) -> Option<String>,
    ) -> Result<(), AnalysisError> {
        let range = |t: &T| shard(t).map_or((0, runs), |s| (s.first_run, s.end_run));
        parts.sort_by_key(|(_, t)| range(t));
        let mut next = 0;
        for (name, t) in parts.iter() {
            let (a, b) = range(t);
            if a != next {
                return Err(AnalysisError::input(if a < next {
                    format!("{name} overlaps another part (runs {a}..{b})")
                } else {
                    format!("runs {next}..{a} are missing from the parts")
                }));
            }
            if let Some(why) = misfit(name, t, b - a) {
                return Err(AnalysisError::input(why));
            }
            next = b;
        }
        if next != runs {
            return Err(AnalysisError::input(format!(
                "runs {next}..{runs} are missing from the parts"
            )));
        }
        Ok(())
    }
}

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

/// Write `case` as a case file `DIR/STEM.toml` with its vehicle `DIR/STEM.vehicle.toml`, so that
/// `nosecap simulate --case DIR/STEM.toml` runs exactly this case. `header` lines become
/// comments at the top. Returns the case file's path.
pub fn write_case_file(
    case: &Case,
    dir: &Path,
    stem: &str,
    header: &[String],
) -> Result<PathBuf, AnalysisError> {
    std::fs::create_dir_all(dir).map_err(|e| AnalysisError::io(dir, e))?;
    let vehicle_name = format!("{stem}.vehicle.toml");
    let c = &case.conditions;
    let file = CaseFile {
        name: case.name.clone(),
        vehicle: vehicle_name.clone(),
        aero_mode: case.options.aero_mode,
        conditions: ConditionsFile {
            angle_of_attack_deg: c.angle_of_attack_rad.to_degrees(),
            dynamic_pressure_pa: c.dynamic_pressure_pa,
            flight_path_angle_deg: c.flight_path_angle_rad.to_degrees(),
            pitch_rate_deg_s: c.pitch_rate_rad_s.to_degrees(),
            delta_v_mps: c.delta_v_mps,
        },
        atmosphere: AtmosphereFile {
            altitude_m: None,
            air_density_kg_m3: Some(c.air_density_kg_m3),
            gravity_mps2: Some(c.gravity_mps2),
        },
        pressure: Some(PressureFile {
            separation_m: case.pressure.x().to_vec(),
            pressure_difference_pa: case.pressure.y().to_vec(),
        }),
        run: RunFile {
            integrator: case.options.integrator,
            step_s: case.options.step_s,
            duration_s: case.options.duration_s,
        },
    };
    let ser = |e: toml::ser::Error| AnalysisError::Check(format!("writing a case file: {e}"));
    let mut text: String = header.iter().map(|l| format!("# {l}\n")).collect();
    text.push_str(&toml::to_string(&file).map_err(ser)?);
    let vehicle_text = format!(
        "# The vehicle of {}.toml (SI, as the model ran it).\n{}",
        stem,
        toml::to_string(&case.vehicle.data).map_err(ser)?
    );
    let path = dir.join(format!("{stem}.toml"));
    let vpath = dir.join(vehicle_name);
    std::fs::write(&vpath, vehicle_text).map_err(|e| AnalysisError::io(&vpath, e))?;
    std::fs::write(&path, text).map_err(|e| AnalysisError::io(&path, e))?;
    Ok(path)
}

/// Write the case file of a run with contact into `dir` (`run-NNNNNN.toml`).
pub fn write_failed_case(
    campaign: &Campaign,
    rec: &RunRecord,
    dir: &Path,
) -> Result<PathBuf, AnalysisError> {
    let mut header = vec![
        format!(
            "Dispersion run {} of seed {} ({} runs): {:?}, minimum clearance {} m.",
            rec.run, campaign.seed, campaign.runs, rec.summary.outcome, rec.summary.min_clearance_m
        ),
        format!(
            "Re-run alone: nosecap simulate --case {}",
            dir.join(format!("run-{:06}.toml", rec.run)).display()
        ),
        "Drawn inputs:".to_string(),
    ];
    for ((p, _), v) in campaign.spec.parameters.iter().zip(&rec.drawn) {
        header.push(format!("  {} = {v}", p.name));
    }
    let (case, _, _) = campaign.case_for(rec.run)?;
    write_case_file(&case, dir, &format!("run-{:06}", rec.run), &header)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_spec_parses_and_bad_specs_name_the_key() {
        let s = Spec::builtin();
        assert_eq!(s.parameters.len(), 10);
        assert_eq!(s.confidence, 0.95);
        for (text, want) in [
            ("[parameters.mass_kg]\ndistribution = \"normal\"\nsigma = -1\n", "sigma = -1"),
            ("[parameters.wingspan]\ndistribution = \"normal\"\nsigma = 1\n", "wingspan"),
            ("[parameters.mass_kg]\ndistribution = \"cauchy\"\n", "cauchy"),
            ("confidence = 1.5\n", "confidence = 1.5"),
            ("[parameters.altitude_m]\ndistribution = \"uniform\"\nhalf_width = 1\n", "altitude"),
            (
                "[parameters.mass]\ndistribution = \"normal\"\nsigma = 1\n[parameters.mass_kg]\ndistribution = \"normal\"\nsigma = 1\n",
                "same input",
            ),
        ] {
            let e = Spec::parse("s.toml", text).unwrap_err().to_string();
            assert!(e.starts_with("s.toml: ") && e.contains(want), "{want}: {e}");
        }
    }

    #[test]
    fn shards_partition_the_runs() {
        let runs = 10;
        let mut next = 0;
        for i in 1..=3 {
            let s = Shard::parse(&format!("{i}/3"), runs).unwrap();
            assert_eq!(s.first_run, next);
            next = s.end_run;
        }
        assert_eq!(next, runs);
        assert!(Shard::parse("0/3", runs)
            .unwrap_err()
            .to_string()
            .contains("count from 1"));
        assert!(Shard::parse("4/3", 10).is_err());
    }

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
            let (case, drawn, applied) = c.case_for(r).unwrap();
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

    #[test]
    fn streams_are_independent_of_each_other() {
        let d = Distribution::Normal {
            sigma: 1.0,
            truncate_sigma: 3.0,
            relative: false,
        };
        let a = draw(7, Quantity::Mass, &d, 0.0, 3).unwrap();
        assert_eq!(a, draw(7, Quantity::Mass, &d, 0.0, 3).unwrap());
        assert_ne!(a, draw(7, Quantity::Mass, &d, 0.0, 4).unwrap());
        assert_ne!(a, draw(7, Quantity::PitchInertia, &d, 0.0, 3).unwrap());
        assert_ne!(a, draw(8, Quantity::Mass, &d, 0.0, 3).unwrap());
    }
}
