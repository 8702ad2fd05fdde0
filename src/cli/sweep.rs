//! `nosecap sweep`: the minimum separation velocity increment DV that clears the pack, over a
//! grid of case inputs (see `nosecap::analysis::sweep` and `nosecap::analysis::search`).

use super::case_args::CaseArgs;
use super::InputError;
use crate::analysis::search::{self, SearchOptions};
use crate::analysis::{params, plot, sweep, AnalysisError};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// One row per grid point: the inputs, then min_delta_v (m/s), status, ...
    Csv,
    /// One object {"case", "margin", "delta_v_range", "tolerance", "varied", "rows": [...]}.
    Json,
}

fn vary_help() -> String {
    format!(
        "Vary a case input over COUNT values from START to STOP, both included \
         (repeatable: the grid is the product, the first --vary slowest). Units are SI, \
         with degrees where the name says deg. Names: {}",
        params::NAMES_HELP
    )
}

/// Arguments of `nosecap sweep`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
A DV clears when its run has no contact with the pack and a minimum clearance of at least \
--margin. Per grid point the DV bracket is scanned at --scan-points DVs (the low end must \
fail and the high end clear, or the row says which end is wrong); when the outcome changes \
more than once the row is marked non_monotonic and lists every change; then bisection to \
--tolerance gives min_delta_v (a DV that clears) and fails_below (a DV that fails).

Example (the report's design-limit condition, afterbody present, 5 cm margin):
  nosecap sweep --margin 0.05 --format json")]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    #[arg(
        long = "vary",
        value_name = "NAME=START:STOP:COUNT",
        allow_hyphen_values = true,
        help = "Vary a case input: NAME=START:STOP:COUNT (repeatable; see --help for the names)",
        long_help = vary_help()
    )]
    pub vary: Vec<String>,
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
    /// Worker threads (default: all cores). The results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: Format,
    /// Also draw the minimum DV over the grid (.svg or .png; one or two varied inputs).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write the table to FILE instead of standard output.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// An analysis error at the command line: bad input maps to exit status 2.
pub(crate) fn cli_error(e: AnalysisError) -> anyhow::Error {
    if e.is_input() {
        InputError(e.to_string()).into()
    } else {
        anyhow::Error::new(e)
    }
}

/// `LO:HI` in m/s.
pub fn parse_range(text: &str) -> Result<(f64, f64), InputError> {
    let bad = || {
        InputError(format!(
            "--delta-v-range '{text}': expected LO:HI in m/s, e.g. 0:60"
        ))
    };
    let (lo, hi) = text.split_once(':').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    Ok((lo, hi))
}

/// A rayon pool of `threads` workers (all cores when `None` or 0).
pub(crate) fn pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let n = match threads {
        Some(0) | None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        Some(n) if n > 1024 => {
            return Err(InputError(format!("--threads {n}: at most 1024")).into());
        }
        Some(n) => n,
    };
    Ok(rayon::ThreadPoolBuilder::new().num_threads(n).build()?)
}

/// A progress bar on standard error, hidden when it is not a terminal.
pub(crate) fn progress(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what} ({{per_sec}}, eta {{eta}})"
    )) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

/// JSON pretty-printed with arrays of plain values on one line (long run lists stay short),
/// ending in a newline.
pub(crate) fn pretty(v: &serde_json::Value) -> String {
    use serde_json::Value;
    fn scalar(v: &Value) -> bool {
        !matches!(v, Value::Array(_) | Value::Object(_))
    }
    fn go(v: &Value, indent: usize, out: &mut String) {
        let pad = |n: usize| "  ".repeat(n);
        match v {
            Value::Array(a) if a.iter().all(scalar) => {
                out.push_str(&serde_json::to_string(v).unwrap_or_default())
            }
            Value::Array(a) if !a.is_empty() => {
                out.push_str("[\n");
                for (i, x) in a.iter().enumerate() {
                    out.push_str(&pad(indent + 1));
                    go(x, indent + 1, out);
                    out.push_str(if i + 1 < a.len() { ",\n" } else { "\n" });
                }
                out.push_str(&pad(indent));
                out.push(']');
            }
            Value::Object(m) if !m.is_empty() => {
                out.push_str("{\n");
                for (i, (k, x)) in m.iter().enumerate() {
                    out.push_str(&pad(indent + 1));
                    out.push_str(&serde_json::to_string(k).unwrap_or_default());
                    out.push_str(": ");
                    go(x, indent + 1, out);
                    out.push_str(if i + 1 < m.len() { ",\n" } else { "\n" });
                }
                out.push_str(&pad(indent));
                out.push('}');
            }
            other => out.push_str(&serde_json::to_string(other).unwrap_or_default()),
        }
    }
    let mut out = String::new();
    go(v, 0, &mut out);
    out.push('\n');
    out
}

/// Say once on standard error when figures will have no text (no font found).
pub(crate) fn warn_if_no_font() {
    if plot::font().is_none() {
        eprintln!(
            "warning: no font found (install fonts-dejavu-core or set NOSECAP_FONT to a .ttf \
             file): the figure is drawn without text"
        );
    }
}

/// Write `text` to `path`, or to standard output.
pub(crate) fn emit(path: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match path {
        Some(p) => std::fs::write(p, text)
            .map_err(|e| InputError(format!("{}: cannot write: {e}", p.display())).into()),
        None => {
            let mut out = std::io::stdout().lock();
            // A closed pipe (e.g. `| head`) is not an error worth a message.
            let _ = out.write_all(text.as_bytes());
            Ok(())
        }
    }
}

/// Run `nosecap sweep`.
pub fn run(args: Args) -> anyhow::Result<u8> {
    let base = args.case.load()?;
    let axes = args
        .vary
        .iter()
        .map(|v| sweep::Axis::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(cli_error)?;
    let (lo, hi) = parse_range(&args.delta_v_range)?;
    let opts = SearchOptions {
        delta_v_lo_mps: lo,
        delta_v_hi_mps: hi,
        tolerance_mps: args.tolerance,
        margin_m: args.margin,
        scan_points: args.scan_points,
    };
    opts.validate().map_err(cli_error)?;
    if let Some(p) = &args.plot {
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
    let pool = pool(args.threads)?;
    let pb = progress(points as u64, "grid points");
    let result = pool.install(|| sweep::run(&base, &axes, &opts, &|| pb.inc(1)));
    pb.finish_and_clear();
    let result = result.map_err(cli_error)?;
    let text = match args.format {
        Format::Csv => result.to_csv().map_err(cli_error)?,
        Format::Json => pretty(&result.to_json()),
    };
    emit(args.output.as_deref(), &text)?;
    if let Some(p) = &args.plot {
        warn_if_no_font();
        plot::sweep_figure(&result, p).map_err(cli_error)?;
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pretty_json_parses_back_and_keeps_number_lists_inline() {
        let v = serde_json::json!({"a": [1, 2, 3], "b": [{"c": null}], "d": {}, "e": "x"});
        let t = pretty(&v);
        assert!(t.contains("\"a\": [1,2,3]"), "{t}");
        assert_eq!(serde_json::from_str::<serde_json::Value>(&t).unwrap(), v);
    }

    #[test]
    fn ranges_parse() {
        assert_eq!(parse_range("1.5:20").unwrap(), (1.5, 20.0));
        assert!(parse_range("20").unwrap_err().0.contains("LO:HI"));
        assert!(parse_range("a:b").is_err());
    }
}
