//! Conversions between the report's British units and SI (exact definitions).

/// Metres per foot.
pub const M_PER_FT: f64 = 0.3048;
/// Metres per inch.
pub const M_PER_IN: f64 = 0.0254;
/// Newtons per pound-force.
pub const N_PER_LBF: f64 = 4.448_221_615_260_5;
/// Kilograms per slug.
pub const KG_PER_SLUG: f64 = 14.593_902_937_206_364;
/// Kilograms per cubic metre per slug per cubic foot.
pub const KG_M3_PER_SLUG_FT3: f64 = KG_PER_SLUG / (M_PER_FT * M_PER_FT * M_PER_FT);
/// Pascals per pound-force per square foot.
pub const PA_PER_PSF: f64 = N_PER_LBF / (M_PER_FT * M_PER_FT);
/// Pascals per pound-force per square inch.
pub const PA_PER_PSI: f64 = N_PER_LBF / (M_PER_IN * M_PER_IN);
/// Kilogram square metres per slug square foot.
pub const KG_M2_PER_SLUG_FT2: f64 = KG_PER_SLUG * M_PER_FT * M_PER_FT;
/// Newton metres per foot pound-force.
pub const NM_PER_FT_LBF: f64 = N_PER_LBF * M_PER_FT;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_constants_match_published_values() {
        // NIST SP 811 appendix B figures.
        assert!((KG_M3_PER_SLUG_FT3 - 515.378_818).abs() < 1e-5);
        assert!((PA_PER_PSF - 47.880_259).abs() < 1e-5);
        assert!((PA_PER_PSI - 6_894.757).abs() < 1e-3);
        assert!((KG_M2_PER_SLUG_FT2 - 1.355_817_948).abs() < 1e-8);
    }
}
