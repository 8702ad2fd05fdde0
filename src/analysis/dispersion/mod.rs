//! Monte Carlo dispersion ([`campaign`]).

pub mod campaign;

pub use campaign::*;
