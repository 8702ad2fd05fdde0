//! The options of the analysis commands' campaigns, declared once: the workers, the format, the
//! figure and the output of `sweep`, `dispersion` and `reliability` ([`OutputArgs`]), and the
//! shards, their merge and the log of `dispersion` and `reliability` ([`ShardArgs`]). Each
//! command's own help says what its format, figure and log hold.

use super::InputError;
use std::path::{Path, PathBuf};

/// `--threads --format --plot --output`; `F` is the command's format, its `Default` the
/// default ([`OutputArgs::format`]).
#[derive(Debug, Clone, clap::Args)]
pub struct OutputArgs<F>
where
    F: clap::ValueEnum + Default + Clone + Send + Sync + 'static,
{
    /// Worker threads (default: all cores). The results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Output format (the default is marked below).
    // Not `default_value_t`: clap keeps a default's text in one static for every `F`.
    #[arg(long, value_enum)]
    pub format: Option<F>,
    /// Also draw the command's figure (.svg or .png; what it shows is said below).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write the result to FILE instead of standard output.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,
}

impl<F> OutputArgs<F>
where
    F: clap::ValueEnum + Default + Clone + Send + Sync + 'static,
{
    /// The format given, or the command's default.
    pub fn format(&self) -> F {
        self.format.clone().unwrap_or_default()
    }
}

/// The format of `dispersion` and `reliability` (`sweep` writes CSV or JSON).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The default: one JSON object (what it holds is said below).
    #[default]
    Json,
    /// A few lines for a person.
    Text,
}

/// `--shard --shard-count --merge --log`.
#[derive(Debug, Clone, clap::Args)]
pub struct ShardArgs {
    /// Run shard i of n only (1 <= i <= n): runs [(i-1) N/n, i N/n) of the campaign (of every
    /// campaign point); or `auto`: the index and count from the scheduler's environment (a
    /// Slurm job array's SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT, or a Kubernetes
    /// Indexed Job's JOB_COMPLETION_INDEX with --shard-count).
    #[arg(long, value_name = "i/n|auto")]
    pub shard: Option<String>,
    /// Number of shards for --shard auto where the scheduler does not say (Kubernetes).
    #[arg(long, value_name = "N")]
    pub shard_count: Option<u64>,
    /// Merge shard results (the JSON outputs of --shard runs with the same campaign
    /// arguments) into the campaign's answer.
    #[arg(long, value_name = "FILE", num_args = 1.., conflicts_with = "shard")]
    pub merge: Vec<PathBuf>,
    /// Log the campaign, one JSON object a line (what a line holds is said below).
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
}

/// The shard files of `--merge`, each read and parsed by `parse` (given the file's name).
pub(crate) fn read_parts<T>(
    paths: &[PathBuf],
    parse: impl Fn(&str, &serde_json::Value) -> anyhow::Result<T>,
) -> anyhow::Result<Vec<(String, T)>> {
    paths
        .iter()
        .map(|p: &PathBuf| {
            let name = p.display().to_string();
            let v = read_json(p, &name)?;
            Ok((name.clone(), parse(&name, &v)?))
        })
        .collect()
}

fn read_json(path: &Path, name: &str) -> anyhow::Result<serde_json::Value> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("{name}: cannot read: {e}")))?;
    Ok(serde_json::from_str(&text).map_err(|e| InputError(format!("{name}: not JSON: {e}")))?)
}
