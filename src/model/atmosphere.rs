//! US Standard Atmosphere 1976 (0 to 86 km geometric) and inverse-square gravity.
//!
//! The report takes density and gravity as inputs "calculated or determined from tabular data
//! beforehand" (section II.D); this computes them from the separation altitude instead.

use super::ModelError;

/// Standard gravity at sea level, m/s^2 (USSA 1976).
pub const G0_MPS2: f64 = 9.806_65;
/// Earth radius used by USSA 1976 for geopotential altitude, m.
pub const EARTH_RADIUS_M: f64 = 6_356_766.0;
/// Gas constant for air, J/(kg K) (R* / M0 of USSA 1976).
const R_AIR: f64 = 8_314.32 / 28.964_4;
/// Highest geometric altitude covered, m (86 km).
pub const MAX_ALTITUDE_M: f64 = 86_000.0;
/// Lowest geometric altitude accepted, m (the tables start at -5 km geopotential).
pub const MIN_ALTITUDE_M: f64 = -5_000.0;

/// Layer bases: geopotential altitude (m), temperature lapse (K/m).
const LAYERS: [(f64, f64); 7] = [
    (0.0, -0.0065),
    (11_000.0, 0.0),
    (20_000.0, 0.001),
    (32_000.0, 0.0028),
    (47_000.0, 0.0),
    (51_000.0, -0.0028),
    (71_000.0, -0.002),
];
const T0_K: f64 = 288.15;
const P0_PA: f64 = 101_325.0;

/// Air state at an altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Air {
    /// Temperature, K.
    pub temperature_k: f64,
    /// Pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
}

/// USSA 1976 air at geometric altitude `altitude_m` (-5 km to 86 km).
pub fn standard_air(altitude_m: f64) -> Result<Air, ModelError> {
    super::require_range(
        "altitude",
        altitude_m,
        MIN_ALTITUDE_M,
        MAX_ALTITUDE_M,
        "must lie within -5000..86000 m (US Standard Atmosphere 1976, lower atmosphere)",
    )?;
    let h = EARTH_RADIUS_M * altitude_m / (EARTH_RADIUS_M + altitude_m);
    let gmr = G0_MPS2 / R_AIR;
    let (mut tb, mut pb) = (T0_K, P0_PA);
    let mut layer = 0;
    // Walk up to the layer holding h, carrying base temperature and pressure.
    while layer + 1 < LAYERS.len() && h >= LAYERS[layer + 1].0 {
        let (hb, lapse) = LAYERS[layer];
        let top = LAYERS[layer + 1].0;
        let (t_top, p_top) = layer_state(tb, pb, lapse, top - hb, gmr);
        tb = t_top;
        pb = p_top;
        layer += 1;
    }
    let (hb, lapse) = LAYERS[layer];
    let (t, p) = layer_state(tb, pb, lapse, h - hb, gmr);
    Ok(Air {
        temperature_k: t,
        pressure_pa: p,
        density_kg_m3: p / (R_AIR * t),
    })
}

fn layer_state(tb: f64, pb: f64, lapse: f64, dh: f64, gmr: f64) -> (f64, f64) {
    if lapse == 0.0 {
        (tb, pb * (-gmr * dh / tb).exp())
    } else {
        let t = tb + lapse * dh;
        (t, pb * (tb / t).powf(gmr / lapse))
    }
}

/// Gravity at geometric altitude, m/s^2: g0 (R / (R + h))^2.
pub fn gravity(altitude_m: f64) -> Result<f64, ModelError> {
    super::require_range(
        "altitude",
        altitude_m,
        MIN_ALTITUDE_M,
        MAX_ALTITUDE_M,
        "must lie within -5000..86000 m (US Standard Atmosphere 1976, lower atmosphere)",
    )?;
    let r = EARTH_RADIUS_M / (EARTH_RADIUS_M + altitude_m);
    Ok(G0_MPS2 * r * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published USSA 1976 table values (NOAA-S/T 76-1562, Table I): geometric altitude (m),
    /// temperature (K), pressure (Pa), density (kg/m^3).
    const TABLE: [(f64, f64, f64, f64); 7] = [
        (0.0, 288.150, 101_325.0, 1.2250),
        (5_000.0, 255.676, 54_048.0, 0.736_43),
        (11_000.0, 216.774, 22_700.0, 0.364_80),
        (20_000.0, 216.650, 5_529.3, 0.088_910),
        (32_000.0, 228.490, 889.06, 0.013_555),
        (50_000.0, 270.650, 79.779, 0.001_026_9),
        (80_000.0, 198.639, 1.052_4, 0.000_018_458),
    ];

    #[test]
    fn matches_the_published_table() {
        for (z, t, p, rho) in TABLE {
            let a = standard_air(z).unwrap();
            assert!(
                (a.temperature_k - t).abs() < 0.01,
                "T at {z}: {}",
                a.temperature_k
            );
            assert!(
                ((a.pressure_pa - p) / p).abs() < 2e-4,
                "p at {z}: {}",
                a.pressure_pa
            );
            assert!(
                ((a.density_kg_m3 - rho) / rho).abs() < 3e-4,
                "rho at {z}: {}",
                a.density_kg_m3
            );
        }
    }

    #[test]
    fn gravity_is_inverse_square_and_range_checked() {
        assert_eq!(gravity(0.0).unwrap(), G0_MPS2);
        // USSA 1976 Table I: g(10 km) = 9.7759 m/s^2.
        assert!((gravity(10_000.0).unwrap() - 9.7759).abs() < 1e-4);
        let e = standard_air(90_000.0).unwrap_err().to_string();
        assert!(e.contains("altitude = 90000") && e.contains("86000"), "{e}");
        assert!(gravity(f64::NAN).is_err());
    }
}
