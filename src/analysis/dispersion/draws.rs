//! One input's draw for one run: `nominal` plus a deviation from its distribution, from the
//! counter-based stream of (seed, parameter, run) ([`crate::analysis::rng`]); and the angles
//! of a case settled so that a drawn value is applied exactly.

use super::spec::Distribution;
use crate::analysis::params::Quantity;
use crate::analysis::rng::{self, Draws};
use crate::analysis::AnalysisError;
use crate::model::Case;
use rand::Rng;

/// The counter word of a parameter ([`rng::param_id`] of its canonical name).
pub fn stream_id(quantity: Quantity) -> u32 {
    rng::param_id(quantity.canonical())
}

/// Draw one value: `nominal` plus a deviation from `dist`, for run `run` of seed `seed`.
pub fn draw(
    seed: u64,
    quantity: Quantity,
    dist: &Distribution,
    nominal: f64,
    run: u64,
) -> Result<f64, AnalysisError> {
    draw_from(
        Draws::new(seed, stream_id(quantity), run),
        quantity,
        dist,
        nominal,
    )
}

pub(super) fn draw_from(
    mut rng: Draws,
    quantity: Quantity,
    dist: &Distribution,
    nominal: f64,
) -> Result<f64, AnalysisError> {
    match *dist {
        Distribution::Normal {
            sigma,
            truncate_sigma,
            relative,
        } => {
            let s = if relative {
                sigma * nominal.abs()
            } else {
                sigma
            };
            for _ in 0..10_000 {
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                if z.abs() <= truncate_sigma {
                    return Ok(nominal + s * z);
                }
            }
            Err(AnalysisError::Check(format!(
                "{}: no draw within {truncate_sigma} sigma in 10000 tries",
                quantity.canonical()
            )))
        }
        Distribution::Uniform {
            half_width,
            relative,
        } => {
            let h = if relative {
                half_width * nominal.abs()
            } else {
                half_width
            };
            let u: f64 = rng.random_range(-1.0..=1.0);
            Ok(nominal + h * u)
        }
    }
}

/// An angle in radians moved to the nearest value that survives a trip through degrees
/// (`r.to_degrees().to_radians() == r`), so that a case file written in degrees re-runs with the
/// very same bits.
fn settle_angle(r: f64) -> f64 {
    let mut r = r;
    for _ in 0..8 {
        let n = r.to_degrees().to_radians();
        if n == r {
            break;
        }
        r = n;
    }
    r
}

pub(super) fn settle(case: &mut Case) {
    let c = &mut case.conditions;
    c.angle_of_attack_rad = settle_angle(c.angle_of_attack_rad);
    c.flight_path_angle_rad = settle_angle(c.flight_path_angle_rad);
    c.pitch_rate_rad_s = settle_angle(c.pitch_rate_rad_s);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_independent_of_each_other() {
        let d = Distribution::Normal {
            sigma: 1.0,
            truncate_sigma: 3.0,
            relative: false,
        };
        let a = draw(7, Quantity::Mass, &d, 0.0, 3).unwrap();
        assert_eq!(a, draw(7, Quantity::Mass, &d, 0.0, 3).unwrap());
        assert_ne!(a, draw(7, Quantity::Mass, &d, 0.0, 4).unwrap());
        assert_ne!(a, draw(7, Quantity::PitchInertia, &d, 0.0, 3).unwrap());
        assert_ne!(a, draw(8, Quantity::Mass, &d, 0.0, 3).unwrap());
    }
}
