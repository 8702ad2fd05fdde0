//! Figures ([`trajectory`]).

pub mod trajectory;

pub use trajectory::*;
