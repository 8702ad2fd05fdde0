//! `nosecap sweep`: the minimum separation velocity increment DV that clears the pack, over a
//! grid of case inputs (see `nosecap::analysis::sweep` and `nosecap::analysis::search`).

use super::campaign_args::OutputArgs;
use super::case_args::CaseArgs;
use super::grid_args::{parse_range, GridArgs};
use super::output::{emit, pool, pretty, progress, warn_if_no_font};
use super::{cli_error, InputError};
use crate::analysis::search::{self, SearchOptions};
use crate::analysis::{plot, sweep};

/// Output format.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The default: one row per grid point: the inputs, then min_delta_v (m/s), status, ...
    #[default]
    Csv,
    /// One object {"case", "margin", "delta_v_range", "tolerance", "varied", "rows": [...]}.
    Json,
}

/// Arguments of `nosecap sweep`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
A DV clears when its run has no contact with the pack and a minimum clearance of at least \
--margin. Per grid point the DV bracket is scanned at --scan-points DVs (the low end must \
fail and the high end clear, or the row says which end is wrong); when the outcome changes \
more than once the row is marked non_monotonic and lists every change; then bisection to \
--tolerance gives min_delta_v (a DV that clears) and fails_below (a DV that fails).

The figure (--plot): the minimum DV over the grid (one or two varied inputs).

Example (the report's design-limit condition, afterbody present, 5 cm margin):
  nosecap sweep --margin 0.05 --format json")]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    #[command(flatten)]
    pub grid: GridArgs,
    /// Minimum clearance that counts as clear, m.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub margin: f64,
    /// DV bracket, m/s: the low end must fail, the high end must clear.
    #[arg(long, value_name = "LO:HI", default_value = "0:60.96")]
    pub delta_v_range: String,
    /// Width of the final bisection interval on DV, m/s.
    #[arg(long, value_name = "M_PER_S", default_value_t = search::DEFAULT_TOLERANCE_MPS)]
    pub tolerance: f64,
    /// DVs of the coarse scan over the bracket that detects non-monotonic outcomes.
    #[arg(long, value_name = "N", default_value_t = search::DEFAULT_SCAN_POINTS)]
    pub scan_points: usize,
    #[command(flatten)]
    pub out: OutputArgs<Format>,
}

/// Run `nosecap sweep`.
pub fn run(args: Args) -> anyhow::Result<u8> {
    let base = args.case.load()?;
    let axes = args.grid.axes()?;
    let (lo, hi) = parse_range(&args.delta_v_range)?;
    let opts = SearchOptions {
        delta_v_lo_mps: lo,
        delta_v_hi_mps: hi,
        tolerance_mps: args.tolerance,
        margin_m: args.margin,
        scan_points: args.scan_points,
    };
    opts.validate().map_err(cli_error)?;
    if let Some(p) = &args.out.plot {
        plot::format_of(p).map_err(cli_error)?;
        if axes.len() > 2 {
            return Err(InputError(format!(
                "--plot {}: draws one or two varied inputs, not {}",
                p.display(),
                axes.len()
            ))
            .into());
        }
    }
    let points = sweep::grid(&axes).map_err(cli_error)?.len();
    let pool = pool(args.out.threads)?;
    let pb = progress(points as u64, "grid points");
    let result = pool.install(|| sweep::run(&base, &axes, &opts, &|| pb.inc(1)));
    pb.finish_and_clear();
    let result = result.map_err(cli_error)?;
    let text = match args.out.format() {
        Format::Csv => result.to_csv().map_err(cli_error)?,
        Format::Json => pretty(&result.to_json()),
    };
    emit(args.out.output.as_deref(), &text)?;
    if let Some(p) = &args.out.plot {
        warn_if_no_font();
        plot::sweep_figure(&result, p).map_err(cli_error)?;
    }
    Ok(0)
}
