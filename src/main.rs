//! The `nosecap` binary: parse, run, map the outcome to an exit status (see `nosecap::cli`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = nosecap::cli::Cli::parse();
    match nosecap::cli::run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.chain().any(|c| {
                c.is::<nosecap::cli::InputError>() || c.is::<nosecap::config::ConfigError>()
            }) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
