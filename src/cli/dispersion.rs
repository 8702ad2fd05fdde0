//! `nosecap dispersion`: Monte Carlo over stated input uncertainties (see
//! `nosecap::analysis::dispersion`), with shards that merge into the unsharded answer.

use super::campaign_args::{read_parts, Format, OutputArgs, ShardArgs};
use super::case_args::CaseArgs;
use super::output::{emit, pool, pretty, progress, warn_if_no_font};
use super::{cli_error, InputError};
use crate::analysis::dispersion::{self, Campaign, Spec, Tally};
use crate::analysis::plot::{self, ScatterPoint};
use crate::analysis::shard::Shard;
use crate::analysis::stats;
use crate::model::Outcome;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `nosecap dispersion`.
#[derive(Debug, clap::Args)]
// A merge runs nothing: it takes none of the per-run outputs.
#[command(group = clap::ArgGroup::new("per_run")
    .args(["log", "plot", "failed_dir"])
    .multiple(true)
    .conflicts_with("merge"))]
#[command(after_long_help = "\
Every draw comes from a counter-based generator (Philox4x32-10 keyed by the seed, the counter \
naming the run, the parameter and the draw), so a run's inputs depend on (seed, parameter, run) \
alone and a campaign gives the same answer on any number of threads and in any sharding. p_contact_interval is the two-sided Clopper-Pearson interval at the \
spec's confidence (default 95 %); success is the one-sided order-statistics statement at \
success_confidence (default 90 %): with no contact in N runs, (1 - C)^(1/N), e.g. 1,705 runs \
show 99.865 % success at 90 % confidence.

The JSON (--format json): runs, contacts, p_contact, p_contact_interval, success and more. \
The log (--log): every run's drawn and applied inputs and its outcome, one JSON object a line. \
The figure (--plot): the scatter of minimum clearance against a drawn input (--plot-x), \
contacts marked. A merge (--merge) runs nothing, so it takes neither --log, --plot nor \
--failed-dir.

Sharded campaign (any scheduler), then the merge:
  nosecap dispersion --runs 10000 --seed 7 --shard 1/2 -o part1.json
  nosecap dispersion --runs 10000 --seed 7 --shard 2/2 -o part2.json
  nosecap dispersion --merge part1.json part2.json")]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Nominal separation velocity increment DV, m/s (overrides the case's; the spec's
    /// delta_v_mps scatter is drawn around it).
    #[arg(long, value_name = "M_PER_S", allow_negative_numbers = true)]
    pub delta_v: Option<f64>,
    /// Dispersion spec (TOML; default: the built-in config/dispersions/default.toml).
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Runs in the campaign.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub runs: u64,
    /// Seed of the random streams.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub out: OutputArgs<Format>,
    #[command(flatten)]
    pub shards: ShardArgs,
    /// Write each run with contact as a case file DIR/run-NNNNNN.toml (plus its vehicle file)
    /// that `nosecap simulate --case` re-runs alone.
    #[arg(long, value_name = "DIR")]
    pub failed_dir: Option<PathBuf>,
    /// The drawn input on the scatter's horizontal axis (default: delta_v_mps if dispersed,
    /// else the first parameter of the spec).
    #[arg(long, value_name = "NAME")]
    pub plot_x: Option<String>,
}

fn render(tally: &Tally, format: Format) -> anyhow::Result<String> {
    Ok(match format {
        Format::Json => pretty(&tally.to_json()),
        Format::Text => {
            let v = tally.to_json();
            let (lo, hi) = (
                v["p_contact_interval"][0].as_f64().unwrap_or(0.0),
                v["p_contact_interval"][1].as_f64().unwrap_or(1.0),
            );
            let mut t = format!(
                "{} ({}): {} runs (seed {}), {} with contact: p_contact = {} ({} % \
                 Clopper-Pearson interval {:.6} .. {:.6})\n{}\n",
                tally.case,
                plot::mode_name(tally.aero_mode),
                tally.runs,
                tally.seed,
                tally.contacts,
                v["p_contact"],
                stats::percent(v["p_contact_interval_confidence"].as_f64().unwrap_or(0.95)),
                lo,
                hi,
                v["success"]["statement"].as_str().unwrap_or("")
            );
            if let Some(m) = tally.min_clearance {
                t.push_str(&format!(
                    "smallest minimum clearance {:.4} m (run {})\n",
                    m.value, m.run
                ));
            }
            for f in &tally.failed_cases {
                t.push_str(&format!("failed case: {f}\n"));
            }
            t
        }
    })
}

/// Run `nosecap dispersion`.
pub fn run(args: Args) -> anyhow::Result<u8> {
    if !args.shards.merge.is_empty() {
        let parts = read_parts(&args.shards.merge, |name, v| {
            Tally::from_json(name, v).map_err(cli_error)
        })?;
        let merged = Tally::merge(&parts).map_err(cli_error)?;
        emit(
            args.out.output.as_deref(),
            &render(&merged, args.out.format())?,
        )?;
        return Ok(0);
    }
    let mut base = args.case.load()?;
    if let Some(dv) = args.delta_v {
        base.conditions.delta_v_mps = dv;
        base.conditions
            .validate()
            .map_err(|e| InputError(format!("--delta-v {dv}: {e}")))?;
    }
    let spec = match &args.spec {
        Some(p) => Spec::load(p),
        None => Ok(Spec::builtin()),
    }
    .map_err(cli_error)?;
    let x_index = match &args.plot_x {
        Some(name) => Some(
            spec.parameters
                .iter()
                .position(|(p, _)| p.name == *name)
                .ok_or_else(|| {
                    InputError(format!(
                        "--plot-x {name}: not a parameter of the spec (they are: {})",
                        spec.parameters
                            .iter()
                            .map(|(p, _)| p.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })?,
        ),
        None => None,
    };
    if let Some(p) = &args.out.plot {
        plot::format_of(p).map_err(cli_error)?;
        if spec.parameters.is_empty() {
            return Err(InputError("--plot: the spec disperses nothing".into()).into());
        }
    }
    let campaign = Campaign::new(&base, spec, args.seed, args.runs).map_err(cli_error)?;
    let shard = args
        .shards
        .shard
        .as_deref()
        .map(|s| Shard::from_arg(s, args.shards.shard_count, args.runs))
        .transpose()
        .map_err(cli_error)?;
    let range = shard.map(|s| s.range()).unwrap_or(0..args.runs);
    let pool = pool(args.out.threads)?;
    let pb = progress(range.end - range.start, "runs");
    let records = pool.install(|| campaign.run_range(range.clone(), &|| pb.inc(1)));
    pb.finish_and_clear();
    let records = records.map_err(cli_error)?;
    let mut tally = campaign.tally(&records, shard);
    if let Some(dir) = &args.failed_dir {
        for rec in records
            .iter()
            .filter(|r| r.summary.outcome == Outcome::Contact)
        {
            let path = dispersion::write_failed_case(&campaign, rec, dir).map_err(cli_error)?;
            tally.failed_cases.push(path.display().to_string());
        }
    }
    if let Some(path) = &args.shards.log {
        let file = std::fs::File::create(path)
            .map_err(|e| InputError(format!("{}: cannot write: {e}", path.display())))?;
        let mut w = std::io::BufWriter::new(file);
        for rec in &records {
            serde_json::to_writer(&mut w, &campaign.log_line(rec).map_err(cli_error)?)?;
            w.write_all(b"\n")?;
        }
        w.flush()?;
    }
    emit(
        args.out.output.as_deref(),
        &render(&tally, args.out.format())?,
    )?;
    if let Some(path) = &args.out.plot {
        let xi = x_index.unwrap_or_else(|| {
            campaign
                .spec
                .parameters
                .iter()
                .position(|(p, _)| p.quantity == crate::analysis::params::Quantity::DeltaV)
                .unwrap_or(0)
        });
        let points: Vec<ScatterPoint> = records
            .iter()
            .map(|r| ScatterPoint {
                x: r.drawn[xi],
                min_clearance_m: r.summary.min_clearance_m,
                contact: r.summary.outcome == Outcome::Contact,
            })
            .collect();
        let v = tally.to_json();
        let title = format!(
            "{} ({}): {} runs, {} contacts, p_contact {:.4} [{:.4}, {:.4}]",
            tally.case,
            plot::mode_name(tally.aero_mode),
            tally.runs,
            tally.contacts,
            v["p_contact"].as_f64().unwrap_or(0.0),
            v["p_contact_interval"][0].as_f64().unwrap_or(0.0),
            v["p_contact_interval"][1].as_f64().unwrap_or(1.0),
        );
        warn_if_no_font();
        plot::dispersion_figure(&points, &campaign.spec.parameters[xi].0.name, &title, path)
            .map_err(cli_error)?;
    }
    Ok(0)
}
