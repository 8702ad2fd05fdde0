//! The `legacy` integrator against an independent reconstruction of NOSECAP.
//!
//! `tests/fortran/nosecap.f90` is NOSECAP rebuilt in Fortran from the memorandum's listing
//! (Table 2) and the reference page's readings, in the report's British units, with the original
//! program's structure (subroutines TBL, RUNGE driven one stage per call, DIST, the XCHK cascade
//! between dX/D curves). It is compiled here with gfortran and run on DCAP decks; the crate reads
//! the same decks with `config::load_dcap`, converts to SI and steps `Separation` with
//! `Integrator::Legacy`. Both compute the same algorithm in double precision, so they must agree
//! to rounding: the state at every step to 1e-9 of each component's largest magnitude over the
//! run, and DISTIN to 1e-9 in at the same step.
//!
//! Without gfortran the tests print why and pass, except under CI (`CI=true`), where a missing
//! compiler is a failure (`.ci/run` installs it).

use nosecap::model::units::M_PER_FT;
use nosecap::model::{AeroMode, Integrator};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Largest accepted difference, relative to the component's largest magnitude over the run.
const STATE_REL_TOL: f64 = 1e-9;
/// Largest accepted DISTIN difference, in.
const DISTIN_TOL_IN: f64 = 1e-9;
const IN_PER_M: f64 = 1.0 / 0.0254;

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn work_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("seed_fortran");
    std::fs::create_dir_all(&d).expect("create the test's work directory");
    d
}

/// Compile the reference once per test binary; `None` (with the reason printed) without gfortran.
fn reference_binary() -> Option<&'static Path> {
    static BIN: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    let r = BIN.get_or_init(|| {
        let have = Command::new("gfortran")
            .arg("--version")
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false);
        if !have {
            return Err("gfortran is not installed".into());
        }
        let dir = work_dir();
        let exe = dir.join("nosecap_f90");
        let out = Command::new("gfortran")
            .args(["-O2", "-std=f2018", "-Wall", "-o"])
            .arg(&exe)
            .arg(manifest().join("tests/fortran/nosecap.f90"))
            .current_dir(&dir)
            .output()
            .expect("run gfortran");
        assert!(
            out.status.success(),
            "gfortran failed on tests/fortran/nosecap.f90:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        Ok(exe)
    });
    match r {
        Ok(p) => Some(p.as_path()),
        Err(why) => {
            if std::env::var("CI").as_deref() == Ok("true") {
                panic!("{why}: CI must install it (see .ci/run)");
            }
            eprintln!("skipped: {why}; the Fortran reference comparison did not run");
            None
        }
    }
}

/// One run of the reference: per-step states and DIST's report.
#[derive(Debug, Default)]
struct Reference {
    /// (step, elapsed s, [X, Z, theta, theta_dot, U1, W1] in SI).
    steps: Vec<(u64, f64, [f64; 6])>,
    /// (elapsed s, DISTIN in, located).
    distin: Option<(f64, f64, bool)>,
    /// Clamped look-ups: alpha, dX/D, pressure.
    clamps: [u64; 3],
}

fn run_reference(exe: &Path, deck: &Path, mode: AeroMode) -> Reference {
    let mode_arg = match mode {
        AeroMode::Proximity => "proximity",
        AeroMode::FreeFlight => "sled",
    };
    let out = Command::new(exe)
        .arg(deck)
        .arg(mode_arg)
        .output()
        .expect("run the Fortran reference");
    assert!(
        out.status.success(),
        "the Fortran reference failed on {}: {}",
        deck.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("ASCII output");
    let mut r = Reference::default();
    let num = |s: &str| -> f64 { s.parse().unwrap_or_else(|_| panic!("number '{s}'")) };
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f.first().copied() {
            Some("STEP") => {
                assert_eq!(f.len(), 9, "STEP line: {line}");
                let v: Vec<f64> = f[3..].iter().map(|s| num(s)).collect();
                // ft, ft, rad, rad/s, ft/s, ft/s -> SI.
                let y = [
                    v[0] * M_PER_FT,
                    v[1] * M_PER_FT,
                    v[2],
                    v[3],
                    v[4] * M_PER_FT,
                    v[5] * M_PER_FT,
                ];
                r.steps.push((f[1].parse().unwrap(), num(f[2]), y));
            }
            Some("DISTIN") => {
                assert!(r.distin.is_none(), "DIST reports once");
                r.distin = Some((num(f[1]), num(f[2]), f[3] == "1"));
            }
            Some("CLAMPS") => {
                for (i, c) in r.clamps.iter_mut().enumerate() {
                    *c = f[i + 1].parse().unwrap();
                }
            }
            _ => {}
        }
    }
    assert!(!r.steps.is_empty(), "no STEP lines from the reference");
    r
}

/// A DCAP deck in Table 1 layout, starting from run 0464's values.
#[derive(Clone)]
struct Deck {
    dpr_psi: [f64; 12],
    alph_deg: f64,
    dynpr_psf: f64,
    gamma_deg: f64,
    thid_deg_s: f64,
    dv_ft_s: f64,
}

impl Deck {
    fn run0464() -> Self {
        Self {
            dpr_psi: [0.0; 12],
            alph_deg: 80.0,
            dynpr_psf: 200.0,
            gamma_deg: 0.0,
            thid_deg_s: 0.0,
            dv_ft_s: 76.0,
        }
    }

    fn write(&self, name: &str) -> PathBuf {
        let base = std::fs::read_to_string(manifest().join("config/dcap/run0464.dcap"))
            .expect("config/dcap/run0464.dcap");
        let lines: Vec<&str> = base.lines().collect();
        assert_eq!(lines.len(), 9, "run0464.dcap has Table 1's nine lines");
        let list = |v: &[f64]| v.iter().map(|x| format!("{x:?},")).collect::<String>();
        let text = [
            lines[0].to_string(),
            lines[1].to_string(),
            list(&self.dpr_psi[..6]),
            list(&self.dpr_psi[6..]),
            lines[4].to_string(),
            lines[5].to_string(),
            format!(
                "52.,{}",
                list(&[
                    self.alph_deg,
                    self.dynpr_psf,
                    self.gamma_deg,
                    self.thid_deg_s,
                    self.dv_ft_s
                ])
            ),
            lines[7].to_string(),
            lines[8].to_string(),
        ]
        .join("\n")
            + "\n";
        let path = work_dir().join(format!("{name}.dcap"));
        std::fs::write(&path, text).expect("write the deck");
        path
    }
}

/// What one comparison found.
#[derive(Debug)]
struct Comparison {
    steps: usize,
    /// Largest difference per component, relative to its largest magnitude over the run.
    max_rel: [f64; 6],
    /// DISTIN (reference, in) and |crate - reference| in.
    distin: Option<(f64, f64)>,
}

fn compare(name: &str, deck: &Path, mode: AeroMode) -> Option<Comparison> {
    let exe = reference_binary()?;
    let reference = run_reference(exe, deck, mode);
    assert_eq!(
        reference.clamps[0], 0,
        "{name}: the reference clamped alpha, where the crate uses the axisymmetric extension: \
         choose a case that stays within 0..180 deg"
    );

    let mut case = nosecap::config::load_dcap(deck).expect("the crate reads the deck");
    case.options.integrator = Integrator::Legacy;
    case.options.aero_mode = mode;
    let mut sep = case.start().expect("start");
    let mut ours = vec![(0u64, 0.0, sep.current().y)];
    let mut crossing = None;
    for out in sep.steps() {
        let out = out.expect("step");
        if let Some(c) = out.crossing {
            assert!(crossing.is_none(), "one crossing per run");
            crossing = Some((out.sample.step, c));
        }
        ours.push((out.sample.step, out.sample.elapsed_s, out.sample.y));
    }

    assert_eq!(
        ours.len(),
        reference.steps.len(),
        "{name}: step counts (NOSECAP's loop ends at the first step at or after TSTOP)"
    );
    let mut scale = [0.0f64; 6];
    for (_, _, y) in &reference.steps {
        for (s, v) in scale.iter_mut().zip(y) {
            *s = s.max(v.abs());
        }
    }
    let mut max_rel = [0.0f64; 6];
    for ((k, t, y), (rk, rt, ry)) in ours.iter().zip(&reference.steps) {
        assert_eq!(k, rk, "{name}: step numbering");
        assert!(
            (t - rt).abs() < 1e-15,
            "{name}: step {k} at {t} s vs {rt} s"
        );
        for i in 0..6 {
            let rel = (y[i] - ry[i]).abs() / scale[i].max(f64::MIN_POSITIVE);
            max_rel[i] = max_rel[i].max(rel);
            assert!(
                rel <= STATE_REL_TOL,
                "{name}: step {k} component {i} (X, Z, theta, theta_dot, U1, W1): crate {} vs \
                 reference {} (relative {rel:e})",
                y[i],
                ry[i]
            );
        }
    }

    let distin = match (reference.distin, crossing) {
        (None, None) => None,
        (Some((t, d_in, located)), Some((step, c))) => {
            let ours_in = c.distance_up_pack_m * IN_PER_M;
            let step_time = ours[step as usize].1;
            assert!(
                (step_time - t).abs() < 1e-15,
                "{name}: DIST reports at {t} s, the crate at step {step} ({step_time} s)"
            );
            assert_eq!(c.located, located, "{name}: crossing located");
            assert!(
                (ours_in - d_in).abs() <= DISTIN_TOL_IN,
                "{name}: DISTIN crate {ours_in} in vs reference {d_in} in"
            );
            Some((d_in, (ours_in - d_in).abs()))
        }
        (r, o) => panic!("{name}: reference DISTIN {r:?} but crate crossing {o:?}"),
    };
    let c = Comparison {
        steps: ours.len(),
        max_rel,
        distin,
    };
    println!(
        "{name}: {} states, max relative difference X {:.1e} Z {:.1e} theta {:.1e} \
         theta_dot {:.1e} U1 {:.1e} W1 {:.1e}; DISTIN {}",
        c.steps,
        c.max_rel[0],
        c.max_rel[1],
        c.max_rel[2],
        c.max_rel[3],
        c.max_rel[4],
        c.max_rel[5],
        match c.distin {
            Some((d, e)) => format!("{d:.9} in, difference {e:.1e} in"),
            None => "none".into(),
        }
    );
    Some(c)
}

#[test]
fn seed_fortran_run0464_proximity() {
    let deck = manifest().join("config/dcap/run0464.dcap");
    if let Some(c) = compare("run0464 proximity", &deck, AeroMode::Proximity) {
        // The corner crosses the envelope line on the pack side (0..64.8 in): contact.
        let (d, _) = c
            .distin
            .expect("run 0464 with the afterbody crosses the envelope");
        assert!((0.0..=64.8).contains(&d), "{d}");
    }
}

#[test]
fn seed_fortran_run0464_sled() {
    let deck = manifest().join("config/dcap/run0464.dcap");
    if let Some(c) = compare("run0464 sled", &deck, AeroMode::FreeFlight) {
        assert!(c.distin.is_some(), "the sled run crosses the envelope line");
    }
}

#[test]
fn seed_fortran_delta_v_changed() {
    for dv in [40.0, 120.0] {
        let deck = Deck {
            dv_ft_s: dv,
            ..Deck::run0464()
        }
        .write(&format!("dv{dv}"));
        compare(
            &format!("DV = {dv} ft/s proximity"),
            &deck,
            AeroMode::Proximity,
        );
        compare(&format!("DV = {dv} ft/s sled"), &deck, AeroMode::FreeFlight);
    }
}

#[test]
fn seed_fortran_pressure_table() {
    // A retarding internal-pressure difference decaying with separation (psi at A01 = 0, 5, ..,
    // 50, 300 in): exercises the held FP and the A01/DPR look-up.
    let deck = Deck {
        dpr_psi: [
            0.8, 0.62, 0.47, 0.35, 0.26, 0.19, 0.14, 0.1, 0.07, 0.05, 0.04, 0.0,
        ],
        ..Deck::run0464()
    }
    .write("dpr");
    compare("non-zero DPR proximity", &deck, AeroMode::Proximity);
}

#[test]
fn seed_fortran_flight_path_angle_and_pitch_rate() {
    let deck = Deck {
        alph_deg: 55.0,
        dynpr_psf: 150.0,
        gamma_deg: -12.0,
        thid_deg_s: 25.0,
        dv_ft_s: 60.0,
        ..Deck::run0464()
    }
    .write("gamma_thid");
    compare(
        "GAMMA -12 deg, THID 25 deg/s proximity",
        &deck,
        AeroMode::Proximity,
    );
    compare(
        "GAMMA -12 deg, THID 25 deg/s sled",
        &deck,
        AeroMode::FreeFlight,
    );
}
