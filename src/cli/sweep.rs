//! `nosecap sweep`.

/// Arguments of `nosecap sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Arguments not yet defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Run `nosecap sweep`.
pub fn run(_args: Args) -> anyhow::Result<u8> {
    anyhow::bail!("nosecap sweep is not available yet")
}
