//! The grid of conditions that `sweep` and `reliability` share: the `--vary` axes, and the
//! `LO:HI` DV range both take with `--delta-v-range` (each with its own default and meaning).

use super::InputError;
use crate::analysis::{params, sweep::Axis};

fn vary_help() -> String {
    format!(
        "Vary a case input over COUNT values from START to STOP, both included \
         (repeatable: the grid of conditions is the product, the first --vary slowest). Units \
         are SI, with degrees where the name says deg. Names: {}",
        params::NAMES_HELP
    )
}

/// `--vary NAME=START:STOP:COUNT`, repeatable: the grid of conditions (none: the case alone).
#[derive(Debug, Clone, clap::Args)]
pub struct GridArgs {
    #[arg(
        long = "vary",
        value_name = "NAME=START:STOP:COUNT",
        allow_hyphen_values = true,
        help = "Vary a case input: NAME=START:STOP:COUNT (repeatable; see --help for the names)",
        long_help = vary_help()
    )]
    pub vary: Vec<String>,
}

impl GridArgs {
    /// The axes of the grid, in the order given (the first slowest); bad input exits 2.
    pub fn axes(&self) -> anyhow::Result<Vec<Axis>> {
        self.vary
            .iter()
            .map(|v| Axis::parse(v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(super::cli_error)
    }
}

/// A `--delta-v-range` value, `LO:HI` in m/s (the order of the ends is checked where the range
/// is used).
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse() {
        assert_eq!(parse_range("1.5:20").unwrap(), (1.5, 20.0));
        assert!(parse_range("20").unwrap_err().0.contains("LO:HI"));
        assert!(parse_range("a:b").is_err());
    }
}
