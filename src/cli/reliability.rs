//! `nosecap reliability`: the smallest nominal DV that meets a reliability at a confidence, with
//! the curve p_contact(DV), for a case or a grid of conditions (see
//! `nosecap::analysis::reliability`); shards for a batch scheduler and their merge.

use super::campaign_args::{read_parts, Format, OutputArgs, ShardArgs};
use super::case_args::CaseArgs;
use super::grid_args::{parse_range, GridArgs};
use super::output::{emit, pool, pretty, progress, warn_if_no_font};
use super::{cli_error, InputError};
use crate::analysis::dispersion::Spec;
use crate::analysis::plot;
use crate::analysis::reliability::{Criterion, Definition, Point, Reliability, Requirement, Study};
use crate::analysis::shard::Shard;
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

/// Arguments of `nosecap reliability`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Each campaign point is a dispersion campaign (`nosecap dispersion --delta-v DV`, same seed, \
same runs) at one nominal DV: run i has the same draws at every DV (common random numbers). The \
DV grid is evaluated, then DV is bisected where the curve crosses the requirement, down to \
--tolerance. Criteria: zero-failure (no contact in N runs; N >= ln(1 - C) / ln(R): 2,302 runs for \
0.999 at 90 %) or binomial (one-sided Clopper-Pearson upper bound on p_contact at C <= 1 - R, \
which allows a few contacts in a larger campaign: 5 in 10,000 runs for 0.999 at 90 %).

The JSON (--format json): the campaign, then `rows` (condition, points, min_delta_v, runs, \
statement); the text: one line per condition. The log (--log): one JSON line per campaign \
point (condition, DV, runs, contacts, interval, seconds). The figure (--plot): p_contact \
against DV with its interval band and the requirement, one curve per condition. A shard \
(--shard) runs its part of every grid point; a merge (--merge) takes the same campaign \
arguments, then refines and decides.

On a batch scheduler: the same command with --shard auto in every task of an array \
(Slurm: SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT; Kubernetes Indexed Job: \
JOB_COMPLETION_INDEX with --shard-count), then once more with --merge and the shards' outputs \
(the merge refines the crossing itself; see config/slurm/reliability.sbatch):
  nosecap reliability --shard 1/2 -o part1.json
  nosecap reliability --shard 2/2 -o part2.json
  nosecap reliability --merge part1.json part2.json")]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    #[command(flatten)]
    pub grid: GridArgs,
    /// Dispersion spec (TOML; default: the built-in config/dispersions/default.toml).
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Required reliability: 1 - p_contact, strictly between 0 and 1.
    #[arg(
        long,
        value_name = "R",
        default_value_t = 0.999,
        allow_negative_numbers = true
    )]
    pub reliability: f64,
    /// Confidence of the statement, strictly between 0 and 1.
    #[arg(
        long,
        value_name = "C",
        default_value_t = 0.9,
        allow_negative_numbers = true
    )]
    pub confidence: f64,
    /// How a campaign point is judged.
    #[arg(long, value_enum, default_value = "zero-failure")]
    pub criterion: Criterion,
    /// Runs per campaign point (default: the zero-failure count for R and C).
    #[arg(long, value_name = "N")]
    pub runs: Option<u64>,
    /// Seed of the draws.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Nominal DV range, m/s (its low end at least the spec's DV scatter above zero).
    #[arg(long, value_name = "LO:HI", default_value = "2:62")]
    pub delta_v_range: String,
    /// DVs of the grid, evenly over the range, both ends included.
    #[arg(long, value_name = "N", default_value_t = 13)]
    pub delta_v_points: usize,
    /// The refinement stops when the DV bracket is at most this wide, m/s.
    #[arg(
        long,
        value_name = "M_PER_S",
        default_value_t = 0.05,
        allow_negative_numbers = true
    )]
    pub tolerance: f64,
    #[command(flatten)]
    pub out: OutputArgs<Format>,
    #[command(flatten)]
    pub shards: ShardArgs,
}

fn render(r: &Reliability, def: &Definition, format: Format) -> String {
    match format {
        Format::Json => pretty(&r.to_json(def)),
        Format::Text => {
            let mut t = format!(
                "{} ({}): reliability {} at {} % confidence, {} criterion, {} runs per point \
                 (seed {}; zero-failure needs {})\n",
                r.case,
                plot::mode_name(r.aero_mode),
                r.requirement.reliability,
                crate::analysis::stats::percent(r.requirement.confidence),
                r.requirement.criterion.name(),
                r.runs_per_point,
                r.seed,
                r.requirement.zero_failure_runs()
            );
            for row in &r.rows {
                if !row.condition.is_empty() {
                    t.push_str(&format!("{}: ", Value::Object(row.condition.clone())));
                }
                t.push_str(&row.statement);
                t.push('\n');
            }
            t
        }
    }
}

/// Run `nosecap reliability`.
pub fn run(args: Args) -> anyhow::Result<u8> {
    let requirement =
        Requirement::new(args.reliability, args.confidence, args.criterion).map_err(cli_error)?;
    let base = args.case.load()?;
    let axes = args.grid.axes()?;
    let spec = match &args.spec {
        Some(p) => Spec::load(p),
        None => Ok(Spec::builtin()),
    }
    .map_err(cli_error)?;
    let range = parse_range(&args.delta_v_range)?;
    let def = Definition::new(
        spec,
        args.seed,
        args.runs,
        requirement,
        range,
        args.delta_v_points,
        args.tolerance,
    )
    .map_err(cli_error)?;
    if let Some(p) = &args.out.plot {
        plot::format_of(p).map_err(cli_error)?;
    }
    let study = Study::new(&base, &axes, def).map_err(cli_error)?;
    let shard = args
        .shards
        .shard
        .as_deref()
        .map(|s| Shard::from_arg(s, args.shards.shard_count, study.def.runs))
        .transpose()
        .map_err(cli_error)?;
    let parts = if args.shards.merge.is_empty() {
        None
    } else {
        Some(read_parts(&args.shards.merge, |name, v| {
            Reliability::from_json(name, v).map_err(cli_error)
        })?)
    };
    let log = match &args.shards.log {
        Some(path) => Some(Mutex::new(std::io::BufWriter::new(
            std::fs::File::create(path)
                .map_err(|e| InputError(format!("{}: cannot write: {e}", path.display())))?,
        ))),
        None => None,
    };
    let started = Mutex::new(Instant::now());
    let on_point = |condition: &Map<String, Value>, p: &Point| {
        if let Some(w) = &log {
            let mut t = started.lock().unwrap_or_else(|e| e.into_inner());
            let line = json!({
                "condition": condition,
                "delta_v_mps": p.delta_v_mps,
                "refined": p.refined,
                "runs": p.runs,
                "contacts": p.contacts,
                "p_contact_interval": crate::analysis::stats::clopper_pearson(
                    p.contacts, p.runs, study.def.requirement.confidence),
                "meets": study.def.requirement.meets(p.contacts, p.runs),
                "seconds": t.elapsed().as_secs_f64(),
            });
            *t = Instant::now();
            let mut w = w.lock().unwrap_or_else(|e| e.into_inner());
            let _ = serde_json::to_writer(&mut *w, &line);
            let _ = w.write_all(b"\n");
            let _ = w.flush();
        }
    };
    let pool = pool(args.out.threads)?;
    let per_point = shard
        .map(|s| s.end_run - s.first_run)
        .unwrap_or(study.def.runs);
    let pb = progress(
        if parts.is_some() {
            0
        } else {
            study.grid_runs(per_point)
        },
        "runs",
    );
    let on_run = || pb.inc(1);
    let result = pool.install(|| -> anyhow::Result<Reliability> {
        let grid = match &parts {
            Some(parts) => Reliability::merge(parts).map_err(cli_error)?,
            None => study.grid(shard, &on_run, &on_point).map_err(cli_error)?,
        };
        if shard.is_some() {
            return Ok(grid);
        }
        // The refinement's runs are not known in advance: the bar grows with them.
        let grow = || {
            pb.inc_length(1);
            pb.inc(1)
        };
        study.finish(grid, &grow, &on_point).map_err(cli_error)
    });
    pb.finish_and_clear();
    let result = result?;
    emit(
        args.out.output.as_deref(),
        &render(&result, &study.def, args.out.format()),
    )?;
    if let Some(p) = &args.out.plot {
        if result.shard.is_none() {
            warn_if_no_font();
            plot::reliability_figure(&result, p).map_err(cli_error)?;
        } else {
            eprintln!("--plot: a shard draws nothing (plot the merged campaign)");
        }
    }
    Ok(0)
}
