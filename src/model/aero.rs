//! Proximity aerodynamics of the nose cap (the report's section II.C, Reference 3).
//!
//! CN, CA and CM are tabulated against angle of attack (0..180 deg) with the separation ratio
//! dX/D as parameter. Interpolation is linear in alpha (subroutine TBL) and linear between the
//! two bracketing dX/D curves (listing: `XCM = ((XCHK-XCHK1)/(XCHK1-XCHK2))*(XCM1-XCM2)+XCM1`).
//! In free flight (the sled test, no afterbody) only the largest-ratio curve is used.
//! Negative alpha uses the axisymmetric extension: CN and CM odd, CA even.

use super::tables::{locate, validate, Clamp, Grid};
use super::ModelError;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Whether the booster afterbody is present.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AeroMode {
    /// Near the booster: coefficients depend on alpha and dX/D (the report's default).
    #[default]
    Proximity,
    /// No afterbody (rocket-sled test): the dX/D = 1 curves only (listing line 146, XCHK = 1).
    FreeFlight,
}

/// One coefficient curve at a fixed separation ratio.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// dX/D of this curve.
    pub separation_ratio: f64,
    /// Coefficient at each of the table's alpha breakpoints.
    pub values: Vec<f64>,
}

/// A family of curves for one coefficient, sorted by ascending separation ratio (validation
/// and resampling only: evaluation goes through [`AeroTables`]' common grid).
#[derive(Debug, Clone, PartialEq)]
struct Family {
    ratios: Vec<f64>,
    /// The curves, row after row (one row per ratio, one column per alpha breakpoint).
    flat: Vec<f64>,
    /// Alpha breakpoints per row.
    n: usize,
}

impl Family {
    fn new(name: &str, alpha_len: usize, curves: &[Curve]) -> Result<Self, ModelError> {
        if curves.is_empty() {
            return Err(ModelError::InvalidTable {
                table: name.to_string(),
                rule: "needs at least one curve".into(),
            });
        }
        let mut sorted: Vec<&Curve> = curves.iter().collect();
        sorted.sort_by(|a, b| a.separation_ratio.total_cmp(&b.separation_ratio));
        let ratios: Vec<f64> = sorted.iter().map(|c| c.separation_ratio).collect();
        validate("", &ratios, &ratios, true)
            .map_err(|e| e.in_table(|| format!("{name} separation ratios")))?;
        for c in &sorted {
            if c.values.len() != alpha_len {
                return Err(ModelError::InvalidTable {
                    table: format!("{name} at dX/D = {}", c.separation_ratio),
                    rule: format!(
                        "has {} values but the alpha breakpoints are {alpha_len}: the lengths must be equal",
                        c.values.len()
                    ),
                });
            }
            if let Some((i, v)) = c.values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ModelError::InvalidTable {
                    table: format!("{name} at dX/D = {}", c.separation_ratio),
                    rule: format!("value {i} ({v}) is not finite"),
                });
            }
        }
        Ok(Self {
            ratios,
            flat: sorted
                .iter()
                .flat_map(|c| c.values.iter().copied())
                .collect(),
            n: alpha_len,
        })
    }

    /// The family's values at every alpha breakpoint for separation ratio `ratio`, into `out`
    /// (one per breakpoint): linear between the bracketing curves, the end curve beyond either
    /// end.
    fn row_at(&self, ratio: f64, mut out: impl FnMut(usize, f64)) {
        let (ir, fr, _) = locate(&self.ratios, ratio);
        let lo = &self.flat[ir * self.n..(ir + 1) * self.n];
        if self.ratios.len() == 1 || fr == 0.0 {
            lo.iter().enumerate().for_each(|(ia, &v)| out(ia, v));
            return;
        }
        let hi = &self.flat[(ir + 1) * self.n..(ir + 2) * self.n];
        for (ia, (&lo, &hi)) in lo.iter().zip(hi).enumerate() {
            out(ia, if fr == 1.0 { hi } else { lo + fr * (hi - lo) });
        }
    }
}

/// The aerodynamic data of a vehicle, as written in its data file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AeroData {
    /// Angle-of-attack breakpoints, deg, ascending, within 0..=180.
    pub alpha_deg: Vec<f64>,
    /// CN curves.
    pub normal_force: Vec<Curve>,
    /// CA curves.
    pub axial_force: Vec<Curve>,
    /// CM curves (reference length: the reference diameter).
    pub pitching_moment: Vec<Curve>,
}

/// Validated, ready-to-evaluate aerodynamic tables.
///
/// The three families are resampled onto one grid: alpha breakpoints by the union of their dX/D
/// breakpoints, each node holding (CN, CA, CM). Piecewise-linear curves resampled at a superset of
/// their breakpoints are the same functions, so one alpha location and one dX/D location serve
/// all three coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct AeroTables {
    /// Alpha breakpoints, rad.
    alpha_rad: Grid,
    /// The union of the families' separation ratios, ascending.
    ratios: Grid,
    /// Below this ratio at least one family of two or more curves is off its smallest curve
    /// (counted as clamped).
    smallest_common_ratio: f64,
    /// The cells between ratio rows `r`, `r + 1` and alpha columns `a`, `a + 1`:
    /// `cells[r * (alpha_len - 1) + a]`.
    cells: Vec<Cell>,
    /// The largest-ratio curves (free flight, and any ratio at or beyond the largest), between
    /// alpha columns `a` and `a + 1`: (CN, CA, CM) = `start + fa * slope`.
    last_row: Vec<[[f64; 3]; 2]>,
    alpha_len: usize,
    data: Arc<AeroData>,
}

/// One (dX/D, alpha) cell of the tables for (CN, CA, CM), as the terms of its bilinear
/// interpolant: value = (a + fr c) + fa (b + fr d), with fr, fa the fractions across the cell in
/// dX/D and alpha. At fr = 0 this is the lower curve's linear interpolation in alpha exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cell {
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
    d: [f64; 3],
}

/// (CN, CA, CM) at |alpha| (CN and CM not yet given the sign of alpha), and which inputs were
/// clamped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Magnitudes {
    pub values: [f64; 3],
    pub alpha_clamped: bool,
    pub ratio_below_table: bool,
}

/// The three coefficients at one point, and which inputs were clamped.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Coefficients {
    /// Normal force coefficient CN.
    pub cn: f64,
    /// Axial force coefficient CA.
    pub ca: f64,
    /// Pitching moment coefficient CM (the report's XCM).
    pub cm: f64,
    /// |alpha| fell outside the alpha breakpoints.
    pub alpha_clamped: bool,
    /// dX/D fell below the smallest curve's ratio (the cap behind its mated position).
    pub ratio_below_table: bool,
}

impl AeroTables {
    /// Validate the data: alpha ascending within [0, 180] deg, every curve the same length.
    pub fn new(data: AeroData) -> Result<Self, ModelError> {
        Self::from_shared(Arc::new(data))
    }

    /// [`Self::new`] from data held elsewhere too (a vehicle's data file).
    pub fn from_shared(data: Arc<AeroData>) -> Result<Self, ModelError> {
        validate("aero alpha_deg", &data.alpha_deg, &data.alpha_deg, false)?;
        let (first, last) = (data.alpha_deg[0], data.alpha_deg[data.alpha_deg.len() - 1]);
        if first < 0.0 || last > 180.0 {
            return Err(ModelError::InvalidTable {
                table: "aero alpha_deg".into(),
                rule: format!(
                    "breakpoints span {first}..{last} deg but must lie within 0..180 deg \
                     (negative angles come from the axisymmetric extension)"
                ),
            });
        }
        let n = data.alpha_deg.len();
        let families = [
            Family::new("aero normal_force", n, &data.normal_force)?,
            Family::new("aero axial_force", n, &data.axial_force)?,
            Family::new("aero pitching_moment", n, &data.pitching_moment)?,
        ];
        let mut ratios: Vec<f64> = families.iter().flat_map(|f| f.ratios.clone()).collect();
        ratios.sort_by(f64::total_cmp);
        ratios.dedup();
        // A family of one curve does not depend on the ratio: it is never off its table.
        let smallest_common_ratio = families
            .iter()
            .filter(|f| f.ratios.len() > 1)
            .map(|f| f.ratios[0])
            .fold(f64::NEG_INFINITY, f64::max);
        let mut nodes = vec![[0.0; 3]; ratios.len() * n];
        for (ir, &r) in ratios.iter().enumerate() {
            for (k, family) in families.iter().enumerate() {
                family.row_at(r, |ia, v| nodes[ir * n + ia][k] = v);
            }
        }
        let node = |ir: usize, ia: usize| nodes[ir * n + ia];
        let diff = |x: [f64; 3], y: [f64; 3]| std::array::from_fn(|k| x[k] - y[k]);
        let cells = (0..ratios.len() - 1)
            .flat_map(|ir| (0..n - 1).map(move |ia| (ir, ia)))
            .map(|(ir, ia)| {
                let (v00, v01) = (node(ir, ia), node(ir, ia + 1));
                let (v10, v11) = (node(ir + 1, ia), node(ir + 1, ia + 1));
                Cell {
                    a: v00,
                    b: diff(v01, v00),
                    c: diff(v10, v00),
                    d: std::array::from_fn(|k| (v11[k] - v10[k]) - (v01[k] - v00[k])),
                }
            })
            .collect();
        let last = ratios.len() - 1;
        let last_row = (0..n - 1)
            .map(|ia| [node(last, ia), diff(node(last, ia + 1), node(last, ia))])
            .collect();
        Ok(Self {
            alpha_rad: Grid::new(data.alpha_deg.iter().map(|a| a.to_radians()).collect()),
            ratios: Grid::new(ratios),
            smallest_common_ratio,
            cells,
            last_row,
            alpha_len: n,
            data,
        })
    }

    /// The separation ratios dX/D at which the proximity coefficients have a kink (the curves'
    /// ratios, where there are two or more curves; none otherwise).
    pub fn separation_ratio_breakpoints(&self) -> &[f64] {
        if self.cells.is_empty() {
            &[]
        } else {
            self.ratios.points()
        }
    }

    /// The angles of attack |alpha|, rad, at which the coefficients have a kink (the alpha
    /// breakpoints).
    pub fn alpha_breakpoints_rad(&self) -> &[f64] {
        self.alpha_rad.points()
    }

    /// The data these tables were built from.
    pub fn data(&self) -> &AeroData {
        &self.data
    }

    /// The same, shared.
    pub fn shared_data(&self) -> &Arc<AeroData> {
        &self.data
    }

    /// Coefficients at angle of attack `alpha_rad` (any sign, within +-pi) and separation ratio
    /// `ratio` (dX/D), in the given mode.
    #[inline(always)]
    pub fn coefficients(&self, alpha_rad: f64, ratio: f64, mode: AeroMode) -> Coefficients {
        let sign = if alpha_rad < 0.0 { -1.0 } else { 1.0 };
        let m = self.magnitudes(alpha_rad.abs(), ratio, mode);
        Coefficients {
            cn: sign * m.values[0],
            ca: m.values[1],
            cm: sign * m.values[2],
            alpha_clamped: m.alpha_clamped,
            ratio_below_table: m.ratio_below_table,
        }
    }

    /// (CN, CA, CM) at |alpha| = `alpha_abs_rad` (0..pi), before the axisymmetric extension
    /// gives CN and CM the sign of alpha.
    #[inline(always)]
    pub fn magnitudes(&self, alpha_abs_rad: f64, ratio: f64, mode: AeroMode) -> Magnitudes {
        let (ia, fa, alpha_clamp) = self.alpha_rad.locate(alpha_abs_rad);
        let values = match mode {
            // Free flight: the largest-ratio curves (NOSECAP's XCHK = 1).
            AeroMode::FreeFlight => self.last_row_at(ia, fa),
            AeroMode::Proximity if self.cells.is_empty() => self.last_row_at(ia, fa),
            AeroMode::Proximity => {
                let (ir, fr, _) = self.ratios.locate(ratio);
                if fr == 1.0 {
                    // At or beyond the largest ratio: that curve exactly (NOSECAP's XCHK >= 1).
                    self.last_row_at(ia, fa)
                } else {
                    let cell = &self.cells[ir * (self.alpha_len - 1) + ia];
                    let at =
                        |k: usize| (cell.a[k] + fr * cell.c[k]) + fa * (cell.b[k] + fr * cell.d[k]);
                    [at(0), at(1), at(2)]
                }
            }
        };
        Magnitudes {
            values,
            alpha_clamped: alpha_clamp != Clamp::None,
            ratio_below_table: mode == AeroMode::Proximity && ratio < self.smallest_common_ratio,
        }
    }

    /// (CN, CA, CM) of the largest-ratio curves at a located alpha.
    #[inline(always)]
    fn last_row_at(&self, ia: usize, fa: f64) -> [f64; 3] {
        let [start, slope] = &self.last_row[ia];
        let at = |k: usize| start[k] + fa * slope[k];
        [at(0), at(1), at(2)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tables() -> AeroTables {
        let alpha = vec![0.0, 90.0, 180.0];
        AeroTables::new(AeroData {
            alpha_deg: alpha,
            normal_force: vec![
                Curve {
                    separation_ratio: 1.0,
                    values: vec![0.0, 1.0, 0.0],
                },
                Curve {
                    separation_ratio: 0.0,
                    values: vec![0.0, 3.0, 0.0],
                },
            ],
            axial_force: vec![Curve {
                separation_ratio: 1.0,
                values: vec![0.4, 0.0, -1.4],
            }],
            pitching_moment: vec![
                Curve {
                    separation_ratio: 0.0,
                    values: vec![0.0, -0.2, 0.0],
                },
                Curve {
                    separation_ratio: 1.0,
                    values: vec![0.0, -0.1, 0.0],
                },
            ],
        })
        .unwrap()
    }

    #[test]
    fn exact_at_breakpoints_linear_between_and_symmetric() {
        let t = tables();
        let c = t.coefficients(90f64.to_radians(), 0.0, AeroMode::Proximity);
        assert!((c.cn - 3.0).abs() < 1e-12 && (c.cm + 0.2).abs() < 1e-12);
        let c = t.coefficients(90f64.to_radians(), 0.25, AeroMode::Proximity);
        assert!((c.cn - 2.5).abs() < 1e-12, "{}", c.cn);
        let c = t.coefficients(45f64.to_radians(), 1.0, AeroMode::Proximity);
        assert!((c.cn - 0.5).abs() < 1e-12 && (c.ca - 0.2).abs() < 1e-12);
        let m = t.coefficients(-45f64.to_radians(), 1.0, AeroMode::Proximity);
        assert_eq!((m.cn, m.ca, m.cm), (-c.cn, c.ca, -c.cm));
        // Free flight: the dX/D = 1 curve whatever the ratio.
        let f = t.coefficients(90f64.to_radians(), 0.0, AeroMode::FreeFlight);
        assert!((f.cn - 1.0).abs() < 1e-12);
        // Beyond the largest ratio: that curve, not counted; below the smallest: clamped, counted.
        let a = t.coefficients(90f64.to_radians(), 7.0, AeroMode::Proximity);
        assert!((a.cn - 1.0).abs() < 1e-12 && !a.ratio_below_table);
        let b = t.coefficients(90f64.to_radians(), -0.5, AeroMode::Proximity);
        assert!((b.cn - 3.0).abs() < 1e-12 && b.ratio_below_table);
    }

    #[test]
    fn mismatched_curve_is_refused_with_its_name() {
        let mut d = tables().data().clone();
        d.normal_force[0].values.pop();
        let e = AeroTables::new(d).unwrap_err().to_string();
        assert!(
            e.contains("normal_force at dX/D = 1") && e.contains("lengths must be equal"),
            "{e}"
        );
    }
}
