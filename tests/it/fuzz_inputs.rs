//! Malformed input, by a bounded proptest campaign: every reader of outside input gets random,
//! mutated and truncated input and must answer with a value or an error that names the source,
//! never a panic.
//!
//! Readers covered: CDR decoding of every subscribed type (`BoosterState`, `SeparationCommand`,
//! `rosgraph_msgs/msg/Clock`) statically and by the dynamic decoder (which must agree with the
//! static one), the params-file reader, the `--ros-args` parser, vehicle files, case files, DCAP
//! decks, and bags (MCAP and sqlite3 bytes, metadata.yaml), opened, read to the end and
//! replayed. A case or vehicle that parses is also run, and its summary must be finite.
//!
//! Seeds are the project's own files; mutations flip, insert, delete, duplicate and truncate
//! bytes or lines and replace numbers by special values (NaN, infinities, huge, zero, negative).
//! The number of cases per property is `NOSECAP_FUZZ_CASES` (default 256; `.ci/hardening.sh`
//! runs a longer campaign). Inputs that once failed are kept under `tests/data/fuzz/<reader>/`
//! and replayed by [`regression_corpus_replays_cleanly`]; proptest's own failure seeds go to
//! `tests/data/fuzz/proptest-regressions.txt`.

use crate::support::mutate::*;
use nosecap::bag::BagReader;
use nosecap::config;
use nosecap::model::Case;
use nosecap::msgs::dynamic::{self, Value};
use nosecap::msgs::nosecap_msgs::{BoosterState, SeparationCommand};
use nosecap::msgs::rosgraph_msgs::Clock;
use nosecap::msgs::{self, RosMessage};
use nosecap::pipeline::replay::{self, ReplayOptions};
use nosecap::ros::params::NodeParams;
use nosecap::ros::{args, params_file, NodeSetup};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::FileFailurePersistence;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn text(rel: &str) -> String {
    String::from_utf8(read(rel)).unwrap()
}

/// Cases per property: `NOSECAP_FUZZ_CASES`, else 256.
fn cases() -> u32 {
    std::env::var("NOSECAP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

fn config(scale: u32) -> ProptestConfig {
    ProptestConfig {
        cases: (cases() / scale).max(8),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "tests/data/fuzz/proptest-regressions.txt",
        ))),
        max_shrink_iters: 2000,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Checks: one per reader, shared by the campaign and the regression corpus.

/// Tokens of a magnitude near the f64 limit: geometry given in such numbers overflows to
/// infinity in the clearance (a finding recorded in docs/hardening.md), never to NaN.
const HUGE_TOKENS: &[&str] = &[
    "1e308",
    "1e400",
    "1.0E+400",
    "1.0D+99",
    "9.9E99",
    "18446744073709551616",
    "9223372036854775807",
];

fn huge(t: &str) -> bool {
    HUGE_TOKENS.iter().any(|h| t.contains(h))
}

/// A summary's Debug text shows every float it holds; none may be NaN or (unless the input
/// holds numbers near the f64 limit, `allow_inf`) infinite.
fn assert_finite_debug_with(what: &str, dbg: &str, allow_inf: bool) {
    let bad: &[&str] = if allow_inf { &["NaN"] } else { &["NaN", "inf"] };
    for bad in bad {
        assert!(
            !dbg.contains(bad),
            "{what}: a {bad} in the outputs of an accepted run: {dbg}"
        );
    }
}

fn assert_finite_debug(what: &str, dbg: &str) {
    assert_finite_debug_with(what, dbg, false)
}

/// Run a case that parsed (when it is short enough for a test): it runs or is refused, and a
/// run's summary is finite.
fn run_if_short(what: &str, case: &Case, allow_inf: bool) {
    let steps = case.options.total_steps().unwrap_or(u64::MAX);
    if steps > 4000 {
        return;
    }
    if let Ok(s) = case.run() {
        let dbg = format!(
            "{:?} {:?} {:?} {}",
            s.final_sample.booster, s.crossing, s.contact, s.min_clearance_m
        );
        assert_finite_debug_with(what, &dbg, allow_inf);
    }
}

fn check_error_names(what: &str, err: &str, source: &str) {
    assert!(
        err.contains(source),
        "{what}: the error does not name its source '{source}': {err}"
    );
    assert!(!err.trim().is_empty(), "{what}: empty error");
}

fn check_vehicle(t: &str) {
    match config::parse_vehicle("fuzz_vehicle.toml", t) {
        Ok(v) => {
            let mut case = config::builtin_case("run0464_proximity").unwrap();
            case.vehicle = std::sync::Arc::new(v);
            run_if_short("vehicle", &case, huge(t));
        }
        Err(e) => check_error_names("vehicle", &e.to_string(), "fuzz_vehicle.toml"),
    }
}

fn check_case(t: &str) {
    let base = root().join("config/cases");
    match config::parse_case("fuzz_case.toml", t, Some(&base)) {
        Ok(case) => run_if_short("case", &case, huge(t)),
        Err(e) => {
            let e = e.to_string();
            // A mutated `vehicle` path is reported under the vehicle file's own name.
            if !e.contains("fuzz_case.toml") {
                assert!(
                    e.contains("cannot read") || e.contains(".toml"),
                    "case: {e}"
                );
            }
        }
    }
}

fn check_dcap(t: &str) {
    match config::parse_dcap("fuzz.dcap", t) {
        Ok(case) => run_if_short("dcap", &case, huge(t)),
        Err(e) => check_error_names("dcap", &e.to_string(), "fuzz.dcap"),
    }
}

fn check_params(t: &str) {
    match params_file::parse_params_text(t, "fuzz.params.yaml") {
        Ok(o) => {
            for node in ["/nosecap", "/ns/nosecap", "/other"] {
                if let Err(e) = NodeParams::from_overrides(&o.for_node(node)) {
                    assert!(!e.to_string().trim().is_empty());
                }
            }
        }
        Err(e) => check_error_names("params", &e.to_string(), "fuzz.params.yaml"),
    }
}

fn check_ros_args(argv: &[String]) {
    match args::parse(argv) {
        Ok(p) => {
            if let Err(e) = NodeSetup::from_ros_args(&p.ros) {
                assert!(!e.to_string().trim().is_empty());
            }
        }
        Err(e) => assert!(!e.to_string().trim().is_empty(), "{argv:?}"),
    }
}

/// Floats compared by bits (NaN equals NaN), everything else by value.
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Float64(x), Value::Float64(y)) => x.to_bits() == y.to_bits(),
        (Value::Float32(x), Value::Float32(y)) => x.to_bits() == y.to_bits(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b))
        }
        (Value::Struct(x), Value::Struct(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|((n, a), (m, b))| n == m && same(a, b))
        }
        // A string whose last byte is not the NUL the CDR length counts: the static decoder
        // drops that byte whatever it is, the dynamic one keeps it (see docs/hardening.md).
        (Value::String(s), Value::String(d)) => {
            s == d || (d.starts_with(s.as_str()) && d[s.len()..].chars().count() == 1)
        }
        _ => a == b,
    }
}

fn has_bad_string(v: &Value) -> bool {
    match v {
        Value::String(s) => s.contains('\u{fffd}'),
        Value::Array(a) => a.iter().any(has_bad_string),
        Value::Struct(f) => f.iter().any(|(_, v)| has_bad_string(v)),
        _ => false,
    }
}

/// Decode `bytes` as `T` statically and dynamically. Neither panics; when the static decoder
/// accepts, the dynamic one must too and give the same values; when only the dynamic one
/// accepts, the static refusal must be one it is entitled to (invalid UTF-8 in a string, a bool
/// byte other than 0 or 1).
fn check_cdr_as<T: RosMessage>(bytes: &[u8]) {
    let s = msgs::decode::<T>(bytes);
    let d = dynamic::decode_value(msgs::type_set(), T::TYPE_NAME, bytes);
    match (&s, &d) {
        (Ok(m), Ok(v)) => {
            let again = dynamic::decode_value(msgs::type_set(), T::TYPE_NAME, &msgs::encode(m))
                .expect("a decoded message re-encodes to decodable CDR");
            assert!(
                same(&again, v) || has_bad_string(v),
                "{}: static and dynamic decoders disagree on {bytes:02x?}:\n{again:?}\n{v:?}",
                T::TYPE_NAME
            );
        }
        (Ok(_), Err(e)) => panic!(
            "{}: the static decoder accepts {bytes:02x?}, the dynamic one refuses: {e}",
            T::TYPE_NAME
        ),
        (Err(e), Ok(v)) => {
            let e = format!("{e} {:?}", std::error::Error::source(e));
            assert!(
                has_bad_string(v) || e.contains("bool") || e.contains("Bool") || e.contains("utf"),
                "{}: the dynamic decoder accepts {bytes:02x?} ({v:?}), the static one refuses: {e}",
                T::TYPE_NAME
            );
        }
        (Err(_), Err(_)) => {}
    }
}

fn check_cdr(bytes: &[u8]) {
    check_cdr_as::<BoosterState>(bytes);
    check_cdr_as::<SeparationCommand>(bytes);
    check_cdr_as::<Clock>(bytes);
}

/// Read a bag to its end (bounded); every error names the bag.
fn read_bag(path: &Path) -> Result<u64, String> {
    let name = path.display().to_string();
    let mut r = BagReader::open(path).map_err(|e| e.to_string())?;
    let _ = r.topics().len();
    let _ = r.time_range_ns();
    let mut n = 0u64;
    for m in r.messages().take(200_000) {
        match m {
            Ok(_) => n += 1,
            Err(e) => {
                let e = e.to_string();
                check_error_names("bag message", &e, &name);
                return Err(e);
            }
        }
    }
    Ok(n)
}

/// Open, read and replay a bag at `path` (a file or a directory); errors name it.
fn check_bag(path: &Path, out_dir: &Path) {
    let name = path.display().to_string();
    match read_bag(path) {
        Ok(_) => {
            let out = out_dir.join("replayed");
            match replay::replay(path, &out, &ReplayOptions::default(), &mut |_, _| {}) {
                Ok(rep) => {
                    for s in &rep.separations {
                        assert_finite_debug("replay", &format!("{s:?}"));
                    }
                }
                Err(e) => assert!(!e.to_string().trim().is_empty()),
            }
            let _ = std::fs::remove_dir_all(&out);
        }
        Err(e) => {
            // Errors about a file of a bag directory name that file, which is inside it.
            check_error_names("bag", &e, &name)
        }
    }
}

/// Write `bytes` as a bare storage file named `<stem>_0.<ext>` and check it.
fn check_bag_bytes(bytes: &[u8], ext: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join(format!("fuzz_0.{ext}"));
    std::fs::write(&file, bytes).unwrap();
    check_bag(&file, tmp.path());
}

/// A bag directory: a mutated metadata.yaml next to an intact storage file.
fn check_bag_metadata(metadata: &str, storage: &[u8], storage_name: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("metadata.yaml"), metadata).unwrap();
    std::fs::write(dir.join(storage_name), storage).unwrap();
    check_bag(&dir, tmp.path());
}

// ---------------------------------------------------------------------------------------------
// Seeds

fn booster_strategy() -> impl Strategy<Value = BoosterState> {
    let f = || {
        prop_oneof![
            any::<f64>(),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(0.0),
            -1e4..1e4f64
        ]
    };
    (
        (any::<i32>(), any::<u32>(), "\\PC{0,24}"),
        (f(), f(), f(), f()),
        (f(), f(), f()),
    )
        .prop_map(|((sec, nsec, frame), (a, q, aoa, fpa), (rate, rho, g))| {
            let mut b = BoosterState {
                altitude: a,
                dynamic_pressure: q,
                angle_of_attack: aoa,
                flight_path_angle: fpa,
                pitch_rate: rate,
                air_density: rho,
                gravity: g,
                ..Default::default()
            };
            b.header.stamp.sec = sec;
            b.header.stamp.nanosec = nsec;
            b.header.frame_id = frame;
            b
        })
}

fn command_strategy() -> impl Strategy<Value = SeparationCommand> {
    (
        any::<u32>(),
        any::<f64>(),
        any::<bool>(),
        any::<f64>(),
        "\\PC{0,24}",
    )
        .prop_map(|(id, dv, ff, dur, frame)| {
            let mut c = SeparationCommand {
                id,
                delta_v: dv,
                free_flight: ff,
                duration: dur,
                ..Default::default()
            };
            c.header.frame_id = frame;
            c
        })
}

fn cdr_seed() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        booster_strategy().prop_map(|b| msgs::encode(&b)),
        command_strategy().prop_map(|c| msgs::encode(&c)),
        (any::<i32>(), any::<u32>()).prop_map(|(s, n)| {
            let mut c = Clock::default();
            c.clock.sec = s;
            c.clock.nanosec = n;
            msgs::encode(&c)
        }),
    ]
}

fn arg_token() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(&[
            "--ros-args", "--", "-r", "--remap", "-p", "--param", "--params-file", "--log-level",
            "-e", "--enclave", "--log-file-name", "--disable-stdout-logs", "--enable-stdout-logs",
            "--disable-rosout-logs", "--disable-external-lib-logs", "__node:=n", "__ns:=/a/b",
            "__ns:=a", "__name:=x", "nosecap:__node:=y", "a:=b", "/a:=/b", "~/x:=y", ":=", "a:=",
            ":=b", "time_scale:=0", "time_scale:=-1", "time_scale:=nan", "time_scale:=.inf",
            "step:=1e-12", "step:=0.00390625", "duration:=1e300", "integrator:=legacy",
            "integrator:=euler", "publish_every:=0", "publish_every:=[1, 2]", "use_sim_time:=true",
            "use_sim_time:=maybe", "vehicle:=/nonexistent.toml", "frame_id:=", "frame_id:=a b",
            "DEBUG", "info", "rcl:=WARN", "nosecap:=debug", "x:=FATAL", "bogus",
            "/nonexistent.yaml", "config/nosecap.params.yaml", "tests/data/fuzz/params/empty.yaml",
        ][..])
        .prop_map(str::to_string),
        1 => "\\PC{0,16}",
        1 => ("[a-z_~/]{0,8}", "[a-z_:=/.]{0,8}").prop_map(|(a, b)| format!("{a}:={b}")),
    ]
}

// ---------------------------------------------------------------------------------------------
// The campaign

proptest! {
    #![proptest_config(config(1))]

    /// Valid CDR of every subscribed type round-trips; mutated CDR never panics and both
    /// decoders agree.
    #[test]
    fn cdr_of_subscribed_types(seed in cdr_seed(), edits in prop::collection::vec(byte_edit(), 0..6)) {
        check_cdr(&seed);
        let bytes = apply_bytes(seed, &edits);
        check_cdr(&bytes);
        // Big-endian framing of the same body.
        if bytes.len() >= 4 {
            let mut be = bytes.clone();
            be[1] = 0;
            check_cdr(&be);
        }
    }

    /// Pure garbage behind a valid header.
    #[test]
    fn cdr_garbage(body in prop::collection::vec(any::<u8>(), 0..200), le in any::<bool>()) {
        let mut bytes = vec![0, u8::from(le), 0, 0];
        bytes.extend(body);
        check_cdr(&bytes);
    }

    #[test]
    fn vehicle_files(edits in prop::collection::vec(text_edit(), 1..6)) {
        let seed = text("config/vehicles/srb_nose_cap.toml");
        with_diff(&seed, &apply_text(seed.clone(), &edits), check_vehicle);
    }

    #[test]
    fn case_files(
        seed in prop::sample::select(&["config/cases/run0464_sled.toml", "config/cases/run0464_proximity.toml"][..]),
        edits in prop::collection::vec(text_edit(), 1..6),
    ) {
        let seed = text(seed);
        with_diff(&seed, &apply_text(seed.clone(), &edits), check_case);
    }

    #[test]
    fn dcap_decks(edits in prop::collection::vec(text_edit(), 1..6)) {
        let seed = text("config/dcap/run0464.dcap");
        with_diff(&seed, &apply_text(seed.clone(), &edits), check_dcap);
    }

    #[test]
    fn params_files(edits in prop::collection::vec(text_edit(), 1..6)) {
        let seed = text("config/nosecap.params.yaml");
        with_diff(&seed, &apply_text(seed.clone(), &edits), check_params);
    }

    #[test]
    fn params_garbage(t in "\\PC{0,200}") {
        check_params(&t);
    }

    #[test]
    fn ros_args(argv in prop::collection::vec(arg_token(), 0..12)) {
        check_ros_args(&argv);
    }
}

proptest! {
    // Bags are written to disk, read and replayed: fewer cases.
    #![proptest_config(config(4))]

    #[test]
    fn mcap_bytes(
        seed in prop::sample::select(&[
            "tests/data/bags/clearing/clearing_0.mcap",
            "tests/data/bags/run0464_sled/run0464_sled_0.mcap",
            "tests/data/msgs/rosbag2_topics_and_services.mcap",
        ][..]),
        edits in prop::collection::vec(byte_edit(), 1..5),
    ) {
        check_bag_bytes(&apply_bytes(read(seed), &edits), "mcap");
    }

    #[test]
    fn db3_bytes(edits in prop::collection::vec(byte_edit(), 1..5)) {
        let seed = read("tests/data/bags/humble_run0464_afterbody/humble_run0464_afterbody_0.db3");
        check_bag_bytes(&apply_bytes(seed, &edits), "db3");
    }

    #[test]
    fn bag_metadata(
        bag in prop::sample::select(&["clearing", "humble_run0464_afterbody"][..]),
        edits in prop::collection::vec(text_edit(), 1..5),
    ) {
        let dir = format!("tests/data/bags/{bag}");
        let storage = if bag == "clearing" { "clearing_0.mcap".to_string() } else { format!("{bag}_0.db3") };
        let md = apply_text(text(&format!("{dir}/metadata.yaml")), &edits);
        check_bag_metadata(&md, &read(&format!("{dir}/{storage}")), &storage);
    }

    #[test]
    fn bag_garbage(bytes in prop::collection::vec(any::<u8>(), 0..300), mcap_magic in any::<bool>()) {
        let mut b = if mcap_magic { b"\x89MCAP0\r\n".to_vec() } else { Vec::new() };
        b.extend(bytes);
        check_bag_bytes(&b, "mcap");
        check_bag_bytes(&b, "db3");
    }
}

// ---------------------------------------------------------------------------------------------
// Fixed checks

/// The mutators do what they say (so the campaign explores what it claims to).
#[test]
fn mutators_edit_numbers_lines_and_bytes() {
    let t = "a = 1.5e3\nb = [.002378, 76.]\nc = -2\n";
    let spans: Vec<&str> = number_spans(t).iter().map(|&(s, e)| &t[s..e]).collect();
    assert_eq!(spans, ["1.5e3", ".002378", "76.", "-2"]);
    let idx = |i: usize, n: usize| {
        // An Index that maps to i out of n.
        let mut runner = proptest::test_runner::TestRunner::deterministic();
        loop {
            let v = any::<prop::sample::Index>()
                .new_tree(&mut runner)
                .unwrap()
                .current();
            if v.index(n) == i {
                return v;
            }
        }
    };
    let out = apply_text(
        t.into(),
        &[TextEdit::Number(idx(3, 4), idx(0, SPECIAL_TOKENS.len()))],
    );
    assert_eq!(out, "a = 1.5e3\nb = [.002378, 76.]\nc = nan\n");
    let out = apply_text(t.into(), &[TextEdit::DeleteLine(idx(0, 3))]);
    assert_eq!(out, "b = [.002378, 76.]\nc = -2\n");
    let b = apply_bytes(
        vec![1, 2, 3, 4, 5, 6, 7, 8],
        &[ByteEdit::Word(idx(4, 5), u32::MAX)],
    );
    assert_eq!(b, [1, 2, 3, 4, 0xff, 0xff, 0xff, 0xff]);
    let b = apply_bytes(vec![1, 2, 3], &[ByteEdit::Truncate(idx(1, 3))]);
    assert_eq!(b, [1]);
}

/// Every subscribed type round-trips exactly (all bits), including NaN payloads and odd
/// strings, so the campaign's mutations start from real messages.
#[test]
fn seeds_round_trip() {
    let mut b = BoosterState {
        altitude: f64::NAN,
        dynamic_pressure: f64::NEG_INFINITY,
        angle_of_attack: -0.0,
        ..Default::default()
    };
    b.header.frame_id = "bøøster \u{1F680}".into();
    let bytes = msgs::encode(&b);
    let back: BoosterState = msgs::decode(&bytes).unwrap();
    assert_eq!(msgs::encode(&back), bytes);
    assert!(back.altitude.is_nan() && back.angle_of_attack.is_sign_negative());
    check_cdr(&bytes);
}

/// The committed corpus: seeds and every input that once failed, replayed by the same checks.
/// Layout: `tests/data/fuzz/<reader>/<name>` with reader `cdr` (raw CDR bytes), `vehicle`,
/// `case`, `dcap`, `params` (text), `ros_args` (one argument per line), `mcap`, `db3` (bytes).
#[test]
fn regression_corpus_replays_cleanly() {
    let dir = root().join("tests/data/fuzz");
    let mut counts = Vec::new();
    for reader in [
        "cdr", "vehicle", "case", "dcap", "params", "ros_args", "mcap", "db3",
    ] {
        let mut n = 0;
        let Ok(entries) = std::fs::read_dir(dir.join(reader)) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for f in files {
            let bytes = std::fs::read(&f).unwrap();
            let lossy = || String::from_utf8_lossy(&bytes).into_owned();
            eprintln!("corpus {}", f.display());
            match reader {
                "cdr" => check_cdr(&bytes),
                "vehicle" => check_vehicle(&lossy()),
                "case" => check_case(&lossy()),
                "dcap" => check_dcap(&lossy()),
                "params" => check_params(&lossy()),
                "ros_args" => {
                    let argv: Vec<String> = lossy().lines().map(str::to_string).collect();
                    check_ros_args(&argv)
                }
                "mcap" | "db3" => check_bag_bytes(&bytes, reader),
                _ => unreachable!(),
            }
            n += 1;
        }
        counts.push((reader, n));
    }
    assert!(
        counts.iter().map(|c| c.1).sum::<usize>() > 0,
        "the corpus under {} is empty",
        dir.display()
    );
}
