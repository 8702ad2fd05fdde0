//! `nosecap dispersion`.

/// Arguments of `nosecap dispersion`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Arguments not yet defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Run `nosecap dispersion`.
pub fn run(_args: Args) -> anyhow::Result<u8> {
    anyhow::bail!("nosecap dispersion is not available yet")
}
