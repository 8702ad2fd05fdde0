//! `nosecap simulate`: one case, printed as NOSECAP's printout, a CSV time history or JSON.

use super::case_args::CaseArgs;
use super::InputError;
use crate::config::report::{self, LegacyReport};
use std::io::Write;
use std::path::PathBuf;

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// NOSECAP's printout (Table 3 mnemonics, British units).
    Report,
    /// The time history, SI, one row per step.
    Csv,
    /// One JSON object: outcome, envelope crossing, contact, minimum clearance, final state.
    Json,
}

/// Arguments of `nosecap simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Separation velocity increment DV, m/s (overrides the case's).
    #[arg(long, value_name = "M_PER_S", allow_negative_numbers = true)]
    pub delta_v: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value = "report")]
    pub format: Format,
    /// Also draw the trajectory relative to the pack (the report's Figure 3): .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Run `nosecap simulate`.
pub fn run(args: Args) -> anyhow::Result<u8> {
    if let Some(path) = &args.plot {
        crate::analysis::plot::format_of(path).map_err(|e| InputError(e.to_string()))?;
    }
    let mut case = args.case.load()?;
    if let Some(dv) = args.delta_v {
        case.conditions.delta_v_mps = dv;
    }
    let mut sep = case
        .start()
        .map_err(|e| InputError(format!("{}: {e}", case.name)))?;
    let mut samples = vec![*sep.current()];
    let mut legacy = (args.format == Format::Report).then(|| LegacyReport::new(&case));
    let booster_w = sep.booster_velocity().y;
    for out in sep.steps() {
        let out = out?;
        if let (Some(r), Some(c)) = (legacy.as_mut(), out.crossing.as_ref()) {
            r.crossing(c);
        }
        if let Some(r) = legacy.as_mut() {
            r.step(&out.sample, booster_w, case.options.step_s);
        }
        samples.push(out.sample);
    }
    let summary = sep.summary();
    let text = match args.format {
        Format::Report => {
            let mut r = legacy.take().unwrap_or_else(|| LegacyReport::new(&case));
            r.line(&report::summary_line(&case, &summary));
            r.finish()
        }
        Format::Csv => report::csv(&samples),
        Format::Json => {
            let mut s = serde_json::to_string_pretty(&report::summary_json(&case, &summary))?;
            s.push('\n');
            s
        }
    };
    if let Some(path) = &args.plot {
        crate::analysis::plot::trajectory_figure(&case, &samples, &summary, path)?;
    }
    let mut stdout = std::io::stdout().lock();
    // A closed pipe (e.g. `| head`) is not an error worth a message.
    let _ = stdout.write_all(text.as_bytes());
    Ok(0)
}
