//! NOSECAP's DCAP deck (Table 1): nine lines of free-format values in British units, read by
//! NOSECAP's seven READ statements (each starting on a new line and continuing onto the next
//! until it has its values). A deck alone runs with the afterbody present, the report's default.

use super::{builtin_vehicle, read_text, ConfigError};
use crate::model::tables::Table1;
use crate::model::units::*;
use crate::model::vehicle::Vehicle;
use crate::model::{Case, Conditions, RunOptions};
use std::path::Path;
use std::sync::Arc;

/// The READ groups of the deck: names of the values, in order.
const GROUPS: [&[&str]; 7] = [
    &["A01"; 12],
    &["DPR"; 12],
    &["G", "RHO", "XLENG"],
    &["CPP", "REFD"],
    &["XI", "ALPH", "DYNPR", "GAMMA", "THID", "DV"],
    &["WT", "CGP", "XCG", "ZCG", "AREA"],
    &["XCONE", "ZCONE"],
];

/// The deck's values, in the report's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Deck {
    /// Separation distances, in.
    pub a01_in: Vec<f64>,
    /// Pressure differences, psi.
    pub dpr_psi: Vec<f64>,
    pub g_ft_s2: f64,
    pub rho_slug_ft3: f64,
    pub xleng_in: f64,
    pub cpp: f64,
    pub refd_in: f64,
    pub xi_slug_ft2: f64,
    pub alph_deg: f64,
    pub dynpr_psf: f64,
    pub gamma_deg: f64,
    pub thid_deg_s: f64,
    pub dv_ft_s: f64,
    pub wt_lb: f64,
    pub cgp: f64,
    pub xcg_ft: f64,
    pub zcg_ft: f64,
    pub area_ft2: f64,
    pub xcone_ft: f64,
    pub zcone_ft: f64,
}

/// Parse one Fortran real: `5.`, `.667`, `1.E3`, `1.D3`, `-2.5`.
fn parse_real(token: &str) -> Option<f64> {
    let t = token.replace(['D', 'd'], "E");
    let v: f64 = t.parse().ok()?;
    v.is_finite().then_some(v)
}

/// Parse a deck's text; `path` names it in errors.
pub fn parse_deck(path: &str, text: &str) -> Result<Deck, ConfigError> {
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    let mut next = 0;
    let mut values: Vec<Vec<f64>> = Vec::with_capacity(GROUPS.len());
    for names in GROUPS {
        let mut group = Vec::with_capacity(names.len());
        while group.len() < names.len() {
            let Some(&(line_no, line)) = lines.get(next) else {
                return Err(ConfigError::invalid(
                    path,
                    format!(
                        "ends before {} (value {} of {}): a DCAP deck has {} values on 9 lines",
                        names[group.len()],
                        group.len() + 1,
                        names.len(),
                        GROUPS.iter().map(|g| g.len()).sum::<usize>()
                    ),
                ));
            };
            next += 1;
            for token in line.split([',', ' ', '\t']).filter(|t| !t.is_empty()) {
                if group.len() == names.len() {
                    return Err(ConfigError::invalid(
                        path,
                        format!(
                            "line {line_no}: extra value '{token}' after {}: this line's READ takes {} values",
                            names[names.len() - 1],
                            names.len()
                        ),
                    ));
                }
                let v = parse_real(token).ok_or_else(|| {
                    ConfigError::invalid(
                        path,
                        format!(
                            "line {line_no}: {} = '{token}' is not a finite number",
                            names[group.len()]
                        ),
                    )
                })?;
                group.push(v);
            }
        }
        values.push(group);
    }
    if let Some(&(line_no, _)) = lines.get(next) {
        return Err(ConfigError::invalid(
            path,
            format!("line {line_no}: unexpected data after XCONE, ZCONE (a deck ends there)"),
        ));
    }
    let s = |g: usize, i: usize| values[g][i];
    Ok(Deck {
        a01_in: values[0].clone(),
        dpr_psi: values[1].clone(),
        g_ft_s2: s(2, 0),
        rho_slug_ft3: s(2, 1),
        xleng_in: s(2, 2),
        cpp: s(3, 0),
        refd_in: s(3, 1),
        xi_slug_ft2: s(4, 0),
        alph_deg: s(4, 1),
        dynpr_psf: s(4, 2),
        gamma_deg: s(4, 3),
        thid_deg_s: s(4, 4),
        dv_ft_s: s(4, 5),
        wt_lb: s(5, 0),
        cgp: s(5, 1),
        xcg_ft: s(5, 2),
        zcg_ft: s(5, 3),
        area_ft2: s(5, 4),
        xcone_ft: s(6, 0),
        zcone_ft: s(6, 1),
    })
}

impl Deck {
    /// The case this deck describes, in SI: the built-in vehicle's envelope, tracked point and
    /// aerodynamic tables (program constants in NOSECAP) with the deck's mass properties and
    /// geometry; the afterbody present; the report's step and stop time.
    pub fn to_case(&self, path: &str) -> Result<Case, ConfigError> {
        let err = |field: &str, value: f64, rule: &str| {
            ConfigError::invalid(path, format!("{field} = {value}: {rule}"))
        };
        if self.g_ft_s2 <= 0.0 {
            return Err(err(
                "G",
                self.g_ft_s2,
                "must be greater than zero (the mass is WT/G)",
            ));
        }
        if self.xcg_ft != 0.0 || self.zcg_ft != 0.0 {
            return Err(err(
                if self.xcg_ft != 0.0 { "XCG" } else { "ZCG" },
                if self.xcg_ft != 0.0 {
                    self.xcg_ft
                } else {
                    self.zcg_ft
                },
                "must be 0: positions are measured from the cap CG's mated position",
            ));
        }
        let base = builtin_vehicle();
        let mut data = base.data.clone();
        data.name = format!("{} ({path})", data.name);
        let m = &mut data.mass_properties;
        m.mass_kg = self.wt_lb / self.g_ft_s2 * KG_PER_SLUG;
        m.pitch_inertia_kg_m2 = self.xi_slug_ft2 * KG_M2_PER_SLUG_FT2;
        let g = &mut data.geometry;
        g.length_m = self.xleng_in * M_PER_IN;
        g.reference_diameter_m = self.refd_in * M_PER_IN;
        g.reference_area_m2 = self.area_ft2 * M_PER_FT * M_PER_FT;
        g.cg_fraction_from_nose = self.cgp;
        g.cp_fraction_from_nose = self.cpp;
        g.base_offset_m = self.xcone_ft * M_PER_FT;
        g.base_half_width_m = self.zcone_ft * M_PER_FT;
        let vehicle = Vehicle::new(data).map_err(|e| deck_error(path, e))?;
        let pressure = Table1::new(
            "A01/DPR",
            self.a01_in.iter().map(|v| v * M_PER_IN).collect(),
            self.dpr_psi.iter().map(|v| v * PA_PER_PSI).collect(),
        )
        .map_err(|e| ConfigError::model(path, e))?;
        let conditions = Conditions {
            angle_of_attack_rad: self.alph_deg.to_radians(),
            dynamic_pressure_pa: self.dynpr_psf * PA_PER_PSF,
            flight_path_angle_rad: self.gamma_deg.to_radians(),
            pitch_rate_rad_s: self.thid_deg_s.to_radians(),
            delta_v_mps: self.dv_ft_s * M_PER_FT,
            air_density_kg_m3: self.rho_slug_ft3 * KG_M3_PER_SLUG_FT3,
            gravity_mps2: self.g_ft_s2 * M_PER_FT,
        };
        conditions.validate().map_err(|e| deck_error(path, e))?;
        Ok(Case {
            name: Path::new(path)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| path.to_string()),
            vehicle: Arc::new(vehicle),
            pressure: Arc::new(pressure),
            conditions,
            options: RunOptions::default(),
        })
    }
}

/// Name a model error by the deck's mnemonic.
fn deck_error(path: &str, e: crate::model::ModelError) -> ConfigError {
    use crate::model::ModelError::InvalidValue;
    if let InvalidValue { field, rule, .. } = &e {
        let mnemonic = match field.as_str() {
            "mass_properties.mass_kg" => "WT",
            "mass_properties.pitch_inertia_kg_m2" => "XI",
            "geometry.length_m" => "XLENG",
            "geometry.reference_diameter_m" => "REFD",
            "geometry.reference_area_m2" => "AREA",
            "geometry.cg_fraction_from_nose" => "CGP",
            "geometry.cp_fraction_from_nose" => "CPP",
            "geometry.base_offset_m" => "XCONE",
            "geometry.base_half_width_m" => "ZCONE",
            "angle_of_attack" => "ALPH",
            "dynamic_pressure" => "DYNPR",
            "flight_path_angle" => "GAMMA",
            "pitch_rate" => "THID",
            "delta_v" => "DV",
            "air_density" => "RHO",
            "gravity" => "G",
            _ => "",
        };
        if !mnemonic.is_empty() {
            let _ = rule;
            return ConfigError::invalid(path, format!("{mnemonic}: {e} (converted to SI)"));
        }
    }
    ConfigError::model(path, e)
}

/// Parse a deck into a case; `path` names it in errors.
pub fn parse_dcap(path: &str, text: &str) -> Result<Case, ConfigError> {
    parse_deck(path, text)?.to_case(path)
}

/// Load a DCAP deck.
pub fn load_dcap(path: &Path) -> Result<Case, ConfigError> {
    let text = read_text(path)?;
    parse_dcap(&path.display().to_string(), &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DECK: &str = include_str!("../../config/dcap/run0464.dcap");

    #[test]
    fn run0464_deck_reads_as_table_1() {
        let d = parse_deck("run0464.dcap", DECK).unwrap();
        assert_eq!(d.a01_in[11], 300.0);
        assert_eq!(
            (d.g_ft_s2, d.rho_slug_ft3, d.xleng_in),
            (32.2, 0.002378, 75.0)
        );
        assert_eq!(
            (d.xi_slug_ft2, d.alph_deg, d.dynpr_psf, d.dv_ft_s),
            (52.0, 80.0, 200.0, 76.0)
        );
        assert_eq!((d.wt_lb, d.cgp, d.area_ft2), (300.0, 0.66, 25.24));
        assert_eq!((d.xcone_ft, d.zcone_ft), (2.125, 2.83333));
    }

    #[test]
    fn deck_case_matches_the_builtin_vehicle_and_case() {
        let c = parse_dcap("run0464.dcap", DECK).unwrap();
        let v = builtin_vehicle();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(c.vehicle.mass_kg(), v.mass_kg()) < 1e-9);
        assert!(rel(c.vehicle.inertia_kg_m2(), v.inertia_kg_m2()) < 1e-9);
        let (a, b) = (&c.vehicle.data.geometry, &v.data.geometry);
        assert!(rel(a.reference_area_m2, b.reference_area_m2) < 1e-9);
        assert!(rel(a.base_half_width_m, b.base_half_width_m) < 1e-9);
        let t = crate::config::builtin_case("run0464_proximity").unwrap();
        assert!(
            rel(
                c.conditions.air_density_kg_m3,
                t.conditions.air_density_kg_m3
            ) < 1e-9
        );
        assert!(
            rel(
                c.conditions.dynamic_pressure_pa,
                t.conditions.dynamic_pressure_pa
            ) < 1e-9
        );
        assert_eq!(c.conditions.delta_v_mps, t.conditions.delta_v_mps);
        assert_eq!(c.options.aero_mode, crate::model::AeroMode::Proximity);
    }

    #[test]
    fn malformed_decks_name_the_line_and_value() {
        let e = parse_dcap("d", &DECK.replace("52.,80.", "52.,8O."))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 7: ALPH = '8O.' is not a finite number"),
            "{e}"
        );
        let e = parse_dcap("d", "0.,5.0\n").unwrap_err().to_string();
        assert!(e.contains("ends before A01 (value 3 of 12)"), "{e}");
        let e = parse_dcap("d", &DECK.replace(".667,68.03,", ".667,68.03,1.0"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 6: extra value '1.0' after REFD"), "{e}");
        let e = parse_dcap("d", &DECK.replace("300.,.66", "-300.,.66"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("WT") && e.contains("greater than zero"), "{e}");
        let e = parse_dcap("d", &DECK.replace("30.0,35.0", "30.0,3.0"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("A01/DPR") && e.contains("ascending"), "{e}");
    }
}
