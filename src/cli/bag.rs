//! `nosecap bag`.

/// Arguments of `nosecap bag`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Arguments not yet defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Run `nosecap bag`.
pub fn run(_args: Args) -> anyhow::Result<u8> {
    anyhow::bail!("nosecap bag is not available yet")
}
