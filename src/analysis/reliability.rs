//! The design answer with its confidence: for each condition of a grid, the curve of the contact
//! probability against the nominal DV (each point a seeded dispersion campaign with its
//! Clopper-Pearson interval) and the smallest DV that meets a required reliability at a stated
//! confidence.
//!
//! - **Common random numbers**: the campaign at every DV is [`Campaign`] with that nominal DV and
//!   the same seed, so run `i` has the same draws at every DV (the DV scatter is the same
//!   deviation around each nominal): the curve is smooth and monotone in expectation, and the
//!   point at DV `x` is exactly `nosecap dispersion --delta-v x` with the same seed and runs.
//! - **Criteria** ([`Criterion`]): zero-failure (no contact in N runs, N at least
//!   [`Requirement::zero_failure_runs`]: 2,302 for 0.999 at 90 %), or binomial (the one-sided
//!   Clopper-Pearson upper bound on p_contact at confidence C at most 1 - R, which allows a few
//!   contacts in a larger campaign).
//! - **Search**: the DV grid is evaluated, then DV is refined by bisection where the curve
//!   crosses the requirement (between the highest grid DV that fails and the lowest of the top
//!   run that meets) down to the tolerance.
//! - **Shards**: shard `i/n` evaluates runs `[(i-1) N/n, i N/n)` of every grid point; the
//!   grid's tallies merge exactly ([`Reliability::merge`]), and the refinement then runs in the
//!   merging process, so a merged campaign is the single-process answer, bit for bit.

use super::dispersion::{Campaign, Distribution, Extreme, Spec};
use super::params::{self, Param};
use super::shard::Shard;
use super::stats;
use super::sweep::{self, Axis};
use super::AnalysisError;
use crate::model::Case;
use crate::msgs::hex;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};

/// Most bisection steps of one refinement.
const MAX_REFINEMENTS: usize = 60;

/// How a campaign point is judged against the requirement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    /// No contact in the point's runs (which must be at least the zero-failure count).
    ZeroFailure,
    /// The one-sided Clopper-Pearson upper bound on p_contact at most 1 - R.
    Binomial,
}

impl Criterion {
    pub fn name(self) -> &'static str {
        match self {
            Criterion::ZeroFailure => "zero-failure",
            Criterion::Binomial => "binomial",
        }
    }
}

/// A required reliability (1 - p_contact) at a confidence, and the criterion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Requirement {
    pub reliability: f64,
    pub confidence: f64,
    pub criterion: Criterion,
}

impl Requirement {
    /// Check the numbers; errors name the option and the value.
    pub fn new(
        reliability: f64,
        confidence: f64,
        criterion: Criterion,
    ) -> Result<Self, AnalysisError> {
        for (name, v) in [("--reliability", reliability), ("--confidence", confidence)] {
            if !(v > 0.0 && v < 1.0) {
                return Err(AnalysisError::input(format!(
                    "{name} {v}: must lie strictly between 0 and 1"
                )));
            }
        }
        Ok(Self {
            reliability,
            confidence,
            criterion,
        })
    }

    /// Runs that demonstrate the reliability at the confidence with no contact: the smallest N
    /// with R^N <= 1 - C.
    pub fn zero_failure_runs(&self) -> u64 {
        stats::runs_needed(self.reliability, self.confidence)
    }

    /// The most contacts `runs` runs may have and still meet the requirement (`None`: not even
    /// zero). Zero-failure: 0 when `runs` is enough.
    pub fn allowed_contacts(&self, runs: u64) -> Option<u64> {
        if runs < self.zero_failure_runs() {
            return None;
        }
        match self.criterion {
            Criterion::ZeroFailure => Some(0),
            Criterion::Binomial => {
                // The upper bound grows with k: the last k that meets.
                let mut k = 0;
                while k < runs && self.meets(k + 1, runs) {
                    k += 1;
                }
                Some(k)
            }
        }
    }

    /// Whether `contacts` in `runs` meet the requirement.
    pub fn meets(&self, contacts: u64, runs: u64) -> bool {
        if runs < self.zero_failure_runs() {
            return false;
        }
        match self.criterion {
            Criterion::ZeroFailure => contacts == 0,
            Criterion::Binomial => {
                stats::upper_bound(contacts, runs, self.confidence) <= 1.0 - self.reliability
            }
        }
    }
}

/// Everything that defines a reliability campaign.
#[derive(Debug, Clone)]
pub struct Definition {
    pub spec: Spec,
    pub seed: u64,
    /// Runs per campaign point.
    pub runs: u64,
    pub requirement: Requirement,
    /// The DV grid, m/s, ascending.
    pub delta_v_grid: Vec<f64>,
    /// The refinement stops when the bracket is at most this wide, m/s.
    pub tolerance_mps: f64,
}

impl Definition {
    /// Check the campaign: `points` DVs evenly over `[lo, hi]`, runs enough for the
    /// requirement, a positive tolerance.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        spec: Spec,
        seed: u64,
        runs: Option<u64>,
        requirement: Requirement,
        (lo, hi): (f64, f64),
        points: usize,
        tolerance_mps: f64,
    ) -> Result<Self, AnalysisError> {
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            return Err(AnalysisError::input(format!(
                "--delta-v-range {lo}:{hi}: an empty DV range (needs 0 <= LO < HI, m/s)"
            )));
        }
        if points < 2 {
            return Err(AnalysisError::input(format!(
                "--delta-v-points {points}: at least 2 (the range's ends)"
            )));
        }
        if !(tolerance_mps.is_finite() && tolerance_mps > 0.0) {
            return Err(AnalysisError::input(format!(
                "--tolerance {tolerance_mps}: must be a finite number greater than zero"
            )));
        }
        let needed = requirement.zero_failure_runs();
        let runs = runs.unwrap_or(needed);
        if runs < needed {
            return Err(AnalysisError::input(format!(
                "--runs {runs}: too few to demonstrate reliability {} at {} % confidence: \
                 at least {needed} runs (with no contact)",
                requirement.reliability,
                stats::percent(requirement.confidence)
            )));
        }
        let delta_v_grid = (0..points)
            .map(|k| lo + (hi - lo) * k as f64 / (points - 1) as f64)
            .collect();
        Ok(Self {
            spec,
            seed,
            runs,
            requirement,
            delta_v_grid,
            tolerance_mps,
        })
    }
}

/// One campaign point of a curve: only quantities that merge exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Nominal DV, m/s.
    pub delta_v_mps: f64,
    /// Added by the refinement (not a grid DV).
    pub refined: bool,
    pub runs: u64,
    pub contacts: u64,
    /// The smallest minimum clearance of any run, m (the lowest run on a tie).
    pub min_clearance: Option<Extreme>,
}

impl Point {
    fn to_json(&self, def: &Definition) -> Value {
        let c = def.requirement.confidence;
        let (lo, hi) = stats::clopper_pearson(self.contacts, self.runs, c);
        json!({
            "delta_v_mps": self.delta_v_mps,
            "refined": self.refined,
            "runs": self.runs,
            "contacts": self.contacts,
            "p_contact": if self.runs == 0 { 0.0 } else { self.contacts as f64 / self.runs as f64 },
            "p_contact_interval": [lo, hi],
            "p_contact_upper_bound": stats::upper_bound(self.contacts, self.runs, c),
            "meets": def.requirement.meets(self.contacts, self.runs),
            "min_clearance": self.min_clearance,
        })
    }
}

/// One condition's curve and answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The varied inputs of the condition, by name (empty: the case itself).
    pub condition: Map<String, Value>,
    /// Ascending in DV.
    pub points: Vec<Point>,
    /// The smallest DV meeting the requirement: the lowest of the highest DVs that all meet.
    pub min_delta_v: Option<f64>,
    /// The evaluated DV just below `min_delta_v`, which does not meet it.
    pub fails_below: Option<f64>,
    /// `met`, `met_at_low_end` (the lowest DV meets: the answer is at or below it),
    /// `not_met_in_range` (even the highest DV fails), `pending` (a shard: merge to decide).
    pub status: String,
    /// A DV below `fails_below` meets the requirement (the curve is not monotone there).
    pub non_monotonic: bool,
    /// The sentence that states the answer.
    pub statement: String,
}

/// A reliability campaign's result (or one shard's part of it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reliability {
    pub case: String,
    pub aero_mode: crate::model::AeroMode,
    pub integrator: crate::model::Integrator,
    /// SHA-256 of everything that defines the campaign (the cases of every condition, the
    /// spec, seed, runs, requirement, DV grid and tolerance): shards merge only when it agrees.
    pub campaign_digest: String,
    pub seed: u64,
    pub spec: Value,
    pub requirement: Requirement,
    pub runs_per_point: u64,
    pub delta_v_grid: Vec<f64>,
    pub tolerance_mps: f64,
    pub varied: Vec<String>,
    pub shard: Option<Shard>,
    pub rows: Vec<Row>,
}

/// One condition of a grid: the varied values by name, and its case.
pub type Condition = (Map<String, Value>, Case);

/// The conditions of a grid.
pub fn conditions(base: &Case, axes: &[Axis]) -> Result<Vec<Condition>, AnalysisError> {
    sweep::grid(axes)?
        .into_iter()
        .map(|p| {
            let values: Vec<(Param, f64)> = axes
                .iter()
                .zip(&p)
                .map(|(a, v)| (a.param.clone(), *v))
                .collect();
            let case = params::apply(base, &values)?;
            let named = values
                .iter()
                .map(|(p, v)| (p.name.clone(), json!(v)))
                .collect();
            Ok((named, case))
        })
        .collect()
}

/// A reliability campaign ready to run: its definition and conditions.
pub struct Study {
    pub base_name: String,
    pub def: Definition,
    pub axes: Vec<Axis>,
    pub conditions: Vec<Condition>,
    digest: String,
}

/// Called after each campaign point: the condition, the point.
pub type OnPoint<'a> = &'a (dyn Fn(&Map<String, Value>, &Point) + Sync);

impl Study {
    pub fn new(base: &Case, axes: &[Axis], def: Definition) -> Result<Self, AnalysisError> {
        let conditions = conditions(base, axes)?;
        // The DV scatter must not draw a negative DV at the range's low end.
        let lo = def.delta_v_grid[0];
        for (p, d) in &def.spec.parameters {
            if p.quantity == params::Quantity::DeltaV {
                let reach = match *d {
                    Distribution::Normal {
                        sigma,
                        truncate_sigma,
                        relative,
                    } => sigma * truncate_sigma * if relative { lo } else { 1.0 },
                    Distribution::Uniform {
                        half_width,
                        relative,
                    } => half_width * if relative { lo } else { 1.0 },
                };
                if lo - reach < 0.0 {
                    return Err(AnalysisError::input(format!(
                        "--delta-v-range: the spec's {} scatter reaches {reach} m/s below the \
                         nominal DV, so DV {lo} m/s could draw a negative DV: start the range at \
                         {reach} m/s or more",
                        p.name
                    )));
                }
            }
        }
        // Every DV of the grid must be a valid case at every condition.
        for (named, case) in &conditions {
            for &dv in &def.delta_v_grid {
                let mut c = case.conditions;
                c.delta_v_mps = dv;
                c.validate().map_err(|e| {
                    AnalysisError::input(format!(
                        "{}DV {dv} m/s: {e}",
                        if named.is_empty() {
                            String::new()
                        } else {
                            format!("{}: ", Value::Object(named.clone()))
                        }
                    ))
                })?;
            }
        }
        let mut h = Sha256::new();
        for (_, case) in &conditions {
            h.update(format!("{case:?}"));
        }
        h.update(
            serde_json::to_string(&json!({
                "spec": def.spec.to_json(),
                "seed": def.seed,
                "runs": def.runs,
                "requirement": def.requirement,
                "grid": def.delta_v_grid,
                "tolerance": def.tolerance_mps,
            }))
            .unwrap_or_default(),
        );
        Ok(Self {
            base_name: base.name.clone(),
            def,
            axes: axes.to_vec(),
            digest: hex(&h.finalize()),
            conditions,
        })
    }

    /// Runs in the grid phase (every condition and grid DV, `runs` each).
    pub fn grid_runs(&self, runs: u64) -> u64 {
        self.conditions.len() as u64 * self.def.delta_v_grid.len() as u64 * runs
    }

    /// One campaign point: runs `range` of the campaign at nominal DV `dv` of condition `case`.
    pub fn point(
        &self,
        case: &Case,
        dv: f64,
        refined: bool,
        range: std::ops::Range<u64>,
        on_run: &(dyn Fn() + Sync),
    ) -> Result<Point, AnalysisError> {
        let mut c = case.clone();
        c.conditions.delta_v_mps = dv;
        let campaign = Campaign::new(&c, self.def.spec.clone(), self.def.seed, self.def.runs)?;
        let t = campaign.contacts(range, on_run)?;
        Ok(Point {
            delta_v_mps: dv,
            refined,
            runs: t.runs,
            contacts: t.contacts,
            min_clearance: t.min_clearance,
        })
    }

    /// The grid phase on the current rayon pool: every condition at every grid DV, runs of
    /// `shard` (all runs when `None`). Rows are `pending` until [`Self::finish`].
    pub fn grid(
        &self,
        shard: Option<Shard>,
        on_run: &(dyn Fn() + Sync),
        on_point: OnPoint,
    ) -> Result<Reliability, AnalysisError> {
        let range = shard.map(|s| s.range()).unwrap_or(0..self.def.runs);
        let mut rows = Vec::new();
        for (named, case) in &self.conditions {
            let mut points = Vec::new();
            for &dv in &self.def.delta_v_grid {
                let p = self.point(case, dv, false, range.clone(), on_run)?;
                on_point(named, &p);
                points.push(p);
            }
            rows.push(Row {
                condition: named.clone(),
                points,
                min_delta_v: None,
                fails_below: None,
                status: "pending".into(),
                non_monotonic: false,
                statement: "a shard: merge the shards to decide".into(),
            });
        }
        let first = &self.conditions[0].1;
        Ok(Reliability {
            case: self.base_name.clone(),
            aero_mode: first.options.aero_mode,
            integrator: first.options.integrator,
            campaign_digest: self.digest.clone(),
            seed: self.def.seed,
            spec: self.def.spec.to_json(),
            requirement: self.def.requirement,
            runs_per_point: self.def.runs,
            delta_v_grid: self.def.delta_v_grid.clone(),
            tolerance_mps: self.def.tolerance_mps,
            varied: self.axes.iter().map(|a| a.param.name.clone()).collect(),
            shard,
            rows,
        })
    }

    /// Decide every row of a whole (unsharded or merged) grid, refining DV where the curve
    /// crosses the requirement.
    pub fn finish(
        &self,
        mut grid: Reliability,
        on_run: &(dyn Fn() + Sync),
        on_point: OnPoint,
    ) -> Result<Reliability, AnalysisError> {
        if grid.campaign_digest != self.digest {
            return Err(AnalysisError::input(
                "the shards come from a different campaign than these arguments (their \
                 campaign_digest differs): give --merge the arguments the shards ran with",
            ));
        }
        if grid.shard.is_some() {
            return Err(AnalysisError::input(
                "one shard is not a campaign: merge every shard",
            ));
        }
        let req = self.def.requirement;
        for (row, (named, case)) in grid.rows.iter_mut().zip(&self.conditions) {
            for _ in 0..MAX_REFINEMENTS {
                let Some((a, b)) = bracket(&row.points, &req) else {
                    break;
                };
                if b - a <= self.def.tolerance_mps {
                    break;
                }
                let mid = 0.5 * (a + b);
                if mid <= a || mid >= b {
                    break;
                }
                let p = self.point(case, mid, true, 0..self.def.runs, on_run)?;
                on_point(named, &p);
                let at = row.points.partition_point(|q| q.delta_v_mps < mid);
                row.points.insert(at, p);
            }
            decide(row, &self.def);
        }
        Ok(grid)
    }
}

/// Index of the lowest point of the top run of points that meet (`None`: the highest fails).
fn top_run(points: &[Point], req: &Requirement) -> Option<usize> {
    let meets = |p: &Point| req.meets(p.contacts, p.runs);
    if !points.last().is_some_and(meets) {
        return None;
    }
    let mut i = points.len() - 1;
    while i > 0 && meets(&points[i - 1]) {
        i -= 1;
    }
    Some(i)
}

/// The DVs either side of the crossing: (highest failing, lowest meeting).
fn bracket(points: &[Point], req: &Requirement) -> Option<(f64, f64)> {
    let i = top_run(points, req)?;
    (i > 0).then(|| (points[i - 1].delta_v_mps, points[i].delta_v_mps))
}

fn decide(row: &mut Row, def: &Definition) {
    let req = &def.requirement;
    let crit = format!(
        "reliability {} at {} % confidence ({} criterion",
        req.reliability,
        stats::percent(req.confidence),
        req.criterion.name()
    );
    let describe = |p: &Point| {
        format!(
            "{} contact{} in {} runs (one-sided upper bound on p_contact {:.3e}; 1 - R = {:.3e})",
            p.contacts,
            if p.contacts == 1 { "" } else { "s" },
            p.runs,
            stats::upper_bound(p.contacts, p.runs, req.confidence),
            1.0 - req.reliability
        )
    };
    let allowed = req
        .allowed_contacts(def.runs)
        .map(|k| {
            format!(
                ", at most {k} contact{} in {} runs",
                if k == 1 { "" } else { "s" },
                def.runs
            )
        })
        .unwrap_or_default();
    let crit = format!("{crit}{allowed})");
    match top_run(&row.points, req) {
        None => {
            let p = row.points.last();
            row.min_delta_v = None;
            row.fails_below = p.map(|p| p.delta_v_mps);
            row.status = "not_met_in_range".into();
            row.non_monotonic = row.points.iter().any(|p| req.meets(p.contacts, p.runs));
            row.statement = match p {
                Some(p) => format!(
                    "no DV up to {} m/s meets {crit}: at {} m/s, {}",
                    p.delta_v_mps,
                    p.delta_v_mps,
                    describe(p)
                ),
                None => "no campaign point".into(),
            };
        }
        Some(i) => {
            let p = &row.points[i];
            row.min_delta_v = Some(p.delta_v_mps);
            row.non_monotonic = i > 1
                && row.points[..i - 1]
                    .iter()
                    .any(|q| req.meets(q.contacts, q.runs));
            if i == 0 {
                row.fails_below = None;
                row.status = "met_at_low_end".into();
                row.statement = format!(
                    "DV {} m/s (the low end of the range) meets {crit}: {}; the smallest DV \
                     may lie below the range",
                    p.delta_v_mps,
                    describe(p)
                );
            } else {
                let q = &row.points[i - 1];
                row.fails_below = Some(q.delta_v_mps);
                row.status = "met".into();
                row.statement = format!(
                    "DV {} m/s meets {crit}: {}; DV {} m/s does not: {}",
                    p.delta_v_mps,
                    describe(p),
                    q.delta_v_mps,
                    describe(q)
                );
            }
        }
    }
}

impl Reliability {
    /// The output object.
    pub fn to_json(&self, def: &Definition) -> Value {
        let mut v = serde_json::to_value(self).unwrap_or(Value::Null);
        if let Value::Object(m) = &mut v {
            m.insert("command".into(), json!("reliability"));
            m.insert(
                "zero_failure_runs".into(),
                json!(self.requirement.zero_failure_runs()),
            );
            m.insert(
                "allowed_contacts".into(),
                json!(self.requirement.allowed_contacts(self.runs_per_point)),
            );
            m.insert("p_contact_interval_method".into(), json!("clopper-pearson"));
            m.insert(
                "p_contact_interval_confidence".into(),
                json!(self.requirement.confidence),
            );
            if let Some(Value::Array(rows)) = m.get_mut("rows") {
                for (r, row) in rows.iter_mut().zip(&self.rows) {
                    r["points"] = Value::Array(row.points.iter().map(|p| p.to_json(def)).collect());
                    r["runs"] = json!(self.runs_per_point);
                    r["total_runs"] = json!(row.points.iter().map(|p| p.runs).sum::<u64>());
                }
            }
        }
        v
    }

    /// Read a result back; `path` names it in errors.
    pub fn from_json(path: &str, v: &Value) -> Result<Self, AnalysisError> {
        if v.get("command").and_then(Value::as_str) != Some("reliability") {
            return Err(AnalysisError::input(format!(
                "{path}: not a reliability result (no \"command\": \"reliability\")"
            )));
        }
        serde_json::from_value(v.clone())
            .map_err(|e| AnalysisError::input(format!("{path}: not a reliability result: {e}")))
    }

    /// Merge the shards of one campaign's grid phase into the whole grid. They must share the
    /// campaign digest and cover every run exactly once.
    pub fn merge(parts: &[(String, Reliability)]) -> Result<Reliability, AnalysisError> {
        let Some((first_name, first)) = parts.first() else {
            return Err(AnalysisError::input("nothing to merge"));
        };
        for (name, p) in parts {
            if p.campaign_digest != first.campaign_digest {
                return Err(AnalysisError::input(format!(
                    "{name} and {first_name} come from different campaigns (their \
                     campaign_digest differs: {} and {})",
                    p.campaign_digest, first.campaign_digest
                )));
            }
            if p.rows.len() != first.rows.len()
                || p.rows.iter().zip(&first.rows).any(|(a, b)| {
                    a.points.len() != b.points.len() || a.points.iter().any(|q| q.refined)
                })
            {
                return Err(AnalysisError::input(format!(
                    "{name}: not a shard's grid of the same campaign as {first_name}"
                )));
            }
        }
        let mut sorted: Vec<&(String, Reliability)> = parts.iter().collect();
        Shard::check_cover(
            &mut sorted,
            first.runs_per_point,
            |p| p.shard,
            |name, p, runs| {
                p.rows
                    .iter()
                    .flat_map(|r| &r.points)
                    .any(|q| q.runs != runs)
                    .then(|| {
                        format!("{name}: a point tallies other than the {runs} runs of its shard")
                    })
            },
        )?;
        let mut merged = Reliability {
            shard: None,
            ..first.clone()
        };
        for row in &mut merged.rows {
            for p in &mut row.points {
                p.runs = 0;
                p.contacts = 0;
                p.min_clearance = None;
            }
        }
        for (_, part) in sorted {
            for (row, prow) in merged.rows.iter_mut().zip(&part.rows) {
                for (p, q) in row.points.iter_mut().zip(&prow.points) {
                    p.runs += q.runs;
                    p.contacts += q.contacts;
                    // Parts in run order: strict comparison keeps the lowest run on a tie.
                    if let Some(e) = q.min_clearance {
                        if p.min_clearance.is_none_or(|x| e.value < x.value) {
                            p.min_clearance = Some(e);
                        }
                    }
                }
            }
        }
        Ok(merged)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_counts_of_the_criteria() {
        let z = Requirement::new(0.999, 0.9, Criterion::ZeroFailure).unwrap();
        assert_eq!(z.zero_failure_runs(), 2302);
        assert!(z.meets(0, 2302) && !z.meets(0, 2301) && !z.meets(1, 100_000));
        let b = Requirement::new(0.999, 0.9, Criterion::Binomial).unwrap();
        assert_eq!(b.allowed_contacts(2302), Some(0));
        assert_eq!(b.allowed_contacts(2301), None);
        // 3,890 runs with one contact: upper bound 0.1 quantile of Beta(2, 3889) ~ 3.89/3890.
        let k = b.allowed_contacts(10_000).unwrap();
        assert!(b.meets(k, 10_000) && !b.meets(k + 1, 10_000));
        assert!((4..=6).contains(&k), "{k}");
        for (r, c) in [
            (1.0, 0.9),
            (0.0, 0.9),
            (0.9, 1.0),
            (0.9, -0.1),
            (f64::NAN, 0.5),
        ] {
            let e = Requirement::new(r, c, Criterion::Binomial)
                .unwrap_err()
                .to_string();
            assert!(e.contains("strictly between 0 and 1"), "{e}");
        }
    }
}
