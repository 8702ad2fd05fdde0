//! Recorded-bag tests: replay each committed input bag (tests/data/bags, made by
//! `nosecap bag make` from the committed scenarios; see regenerate.sh there) and compare with the
//! committed expectations, which come from the batch runner `Case::run()` on the same inputs.
//! Every output bag is then read by the Python `rosbags` library with types built from msg/.
//!
//! Tolerances: DISTIN, minimum clearance and final position within 1e-9 m, final attitude within
//! 1e-9 rad, final elapsed time within 1e-12 s (replay and the batch runner run the same stepper,
//! so the figures agree to rounding).

use crate::support::bags::{rosbags_read, MSG_DIR};
use nosecap::bag::{BagReader, WriterOptions};
use nosecap::pipeline::replay::{self, ReplayOptions, ReplayReport};
use nosecap::pipeline::scenario::Scenario;
use nosecap::pipeline::MakeStorage;
use serde_json::Value;
use std::path::{Path, PathBuf};

const TOL_M: f64 = 1e-9;
const TOL_RAD: f64 = 1e-9;
const TOL_S: f64 = 1e-12;

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bags")
}

fn expected(name: &str) -> Vec<Value> {
    let text =
        std::fs::read_to_string(data().join("expected").join(format!("{name}.json"))).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    v["commands"].as_array().unwrap().clone()
}

fn close(what: &str, got: f64, want: &Value, tol: f64) {
    let want = want
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: no expectation"));
    assert!(
        (got - want).abs() <= tol,
        "{what}: replay {got}, expected {want} (tolerance {tol})"
    );
}

fn replay_into(bag: &Path, out: &Path) -> ReplayReport {
    replay::replay(bag, out, &ReplayOptions::default(), &mut |_, _| {}).unwrap()
}

/// Compare a replay with the committed expectations of `name`.
fn check(name: &str, report: &ReplayReport) {
    let exp = expected(name);
    let accepted: Vec<&Value> = exp.iter().filter(|c| c["accepted"] == true).collect();
    assert_eq!(
        report.separations.len(),
        accepted.len(),
        "{name}: separations {:?}",
        report.separations
    );
    for (s, e) in report.separations.iter().zip(&accepted) {
        assert_eq!(u64::from(s.command_id), e["id"].as_u64().unwrap(), "{name}");
        assert_eq!(s.start_ns, e["t_ns"].as_u64().unwrap(), "{name}");
        let outcome = match s.outcome {
            nosecap::model::Outcome::Cleared => "cleared",
            nosecap::model::Outcome::Contact => "contact",
        };
        assert_eq!(outcome, e["outcome"], "{name} command {}", s.command_id);
        match s.distin_m {
            Some(d) => close(
                &format!("{name} {} DISTIN", s.command_id),
                d,
                &e["distin_m"],
                TOL_M,
            ),
            None => assert!(e["distin_m"].is_null(), "{name}: DISTIN expected"),
        }
        match s.contact_distance_up_pack_m {
            Some(d) => close(
                "contact distance",
                d,
                &e["contact_distance_up_pack_m"],
                TOL_M,
            ),
            None => assert!(e["contact_distance_up_pack_m"].is_null()),
        }
        close(
            "min clearance",
            s.min_clearance_m,
            &e["min_clearance_m"],
            TOL_M,
        );
        close("final x", s.final_x_m, &e["final_x_m"], TOL_M);
        close("final z", s.final_z_m, &e["final_z_m"], TOL_M);
        close(
            "final theta",
            s.final_theta_rad,
            &e["final_theta_rad"],
            TOL_RAD,
        );
        close(
            "final elapsed",
            s.final_elapsed_s,
            &e["final_elapsed_s"],
            TOL_S,
        );
    }
    let refused: Vec<&Value> = exp.iter().filter(|c| c["accepted"] == false).collect();
    assert_eq!(
        report.rejected.len(),
        refused.len(),
        "{name}: {:?}",
        report.rejected
    );
    for (r, e) in report.rejected.iter().zip(&refused) {
        assert_eq!(u64::from(r.command_id), e["id"].as_u64().unwrap());
        let why = e["outcome"].as_str().unwrap();
        assert!(
            r.detail.contains(why),
            "{name}: `{}` should say `{why}`",
            r.detail
        );
    }
}

/// Run the rosbags peer (types from msg/) on an output bag.
fn rosbags(bag: &Path) -> Value {
    rosbags_read(bag, &["--msg-dir", MSG_DIR])
}

/// What the foreign reader decoded must agree with the replay.
fn check_with_rosbags(name: &str, report: &ReplayReport) {
    let v = rosbags(&report.output.dir);
    for (topic, n) in &report.output.topics {
        assert_eq!(
            v["topics"][topic]["count"].as_u64(),
            Some(*n),
            "{name}: count of {topic} read by rosbags"
        );
    }
    assert_eq!(
        v["topics"]["/cap_pose"]["type"],
        "geometry_msgs/msg/PoseStamped"
    );
    assert_eq!(
        v["topics"]["/clearance_status"]["qos"][0]["durability"],
        "transient_local"
    );
    let statuses = v["messages"]["/clearance_status"].as_array().unwrap();
    // As the node comes up: one merged /tf_static and an IDLE status.
    assert_eq!(v["topics"]["/tf_static"]["count"], 1, "{name}");
    let fixed = &v["messages"]["/tf_static"][0]["msg"]["transforms"];
    assert_eq!(fixed[1]["child_frame_id"], "drogue_pack", "{name}");
    assert_eq!(statuses[0]["msg"]["phase"], 0, "{name}: IDLE first");
    for s in &report.separations {
        // The final status of each separation: phase and minimum clearance.
        let last = statuses
            .iter()
            .rfind(|m| m["msg"]["command_id"].as_u64() == Some(u64::from(s.command_id)))
            .unwrap_or_else(|| panic!("{name}: no status for {}", s.command_id));
        let phase = match s.outcome {
            nosecap::model::Outcome::Cleared => 2,
            nosecap::model::Outcome::Contact => 3,
        };
        assert_eq!(last["msg"]["phase"].as_u64(), Some(phase), "{name}");
        let mc = last["msg"]["min_clearance"].as_f64().unwrap();
        assert!(
            (mc - s.min_clearance_m).abs() <= TOL_M,
            "{name}: {mc} vs {}",
            s.min_clearance_m
        );
        let stamp = &last["msg"]["header"]["stamp"];
        let t = stamp["sec"].as_u64().unwrap() * 1_000_000_000 + stamp["nanosec"].as_u64().unwrap();
        assert_eq!(
            last["t"].as_u64(),
            Some(t),
            "{name}: log time = header stamp (bag time)"
        );
        if let Some(d) = s.contact_distance_up_pack_m {
            let ev = v["messages"]["/contact_event"]
                .as_array()
                .unwrap()
                .iter()
                .find(|m| m["msg"]["command_id"].as_u64() == Some(u64::from(s.command_id)))
                .expect("contact event");
            assert!((ev["msg"]["distance_up_pack"].as_f64().unwrap() - d).abs() <= TOL_M);
        }
    }
    // The final cap pose of the last separation as rosbags decodes it.
    if let Some(s) = report.separations.last() {
        let last_pose = v["messages"]["/cap_pose"]
            .as_array()
            .unwrap()
            .last()
            .unwrap();
        let x = last_pose["msg"]["pose"]["position"]["x"].as_f64().unwrap();
        assert!(
            (x - s.final_x_m).abs() <= TOL_M,
            "{name}: pose x {x} vs {}",
            s.final_x_m
        );
        assert_eq!(last_pose["msg"]["header"]["frame_id"], "booster");
    }
}

fn replay_committed(name: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join(format!("{name}_out"));
    let report = replay_into(&data().join(name), &out);
    check(name, &report);
    check_with_rosbags(name, &report);
}

#[test]
fn run0464_sled() {
    replay_committed("run0464_sled");
}

#[test]
fn run0464_afterbody() {
    replay_committed("run0464_afterbody");
}

#[test]
fn clearing_case() {
    replay_committed("clearing");
}

#[test]
fn contact_case() {
    replay_committed("contact");
}

#[test]
fn several_separations_on_clock_time() {
    replay_committed("several");
}

#[test]
fn humble_sqlite3_bag() {
    let bag = data().join("humble_run0464_afterbody");
    let r = BagReader::open(&bag).unwrap();
    assert_eq!(r.kind(), nosecap::bag::StorageKind::Sqlite3);
    assert_eq!(r.metadata().unwrap().version, 5);
    // The Humble schema, as rosbag2_storage_default_plugins creates it.
    let db = bag.join("humble_run0464_afterbody_0.db3");
    let conn = rusqlite::Connection::open(&db).unwrap();
    let v: (i64, String) = conn
        .query_row("SELECT schema_version, ros_distro FROM schema", [], |r| {
            Ok((r.get(0)?, r.get(1)?))
        })
        .unwrap();
    assert_eq!(v, (3, "humble".to_string()));
    let cols: Vec<String> = conn
        .prepare("PRAGMA table_info(topics)")
        .unwrap()
        .query_map([], |r| r.get(1))
        .unwrap()
        .map(|c| c.unwrap())
        .collect();
    assert_eq!(
        cols,
        [
            "id",
            "name",
            "type",
            "serialization_format",
            "offered_qos_profiles"
        ]
    );
    drop(conn);
    replay_committed("humble_run0464_afterbody");
    // rosbags reads the Humble input too (its sqlite3 reader, Humble metadata).
    let v = rosbags(&bag);
    assert_eq!(v["topics"]["/booster_state"]["count"], 51);
}

#[test]
fn committed_bags_are_what_the_scenarios_make() {
    // Guards the committed files against drifting from their scenarios and from the model:
    // re-make each bag and compare every message, and recompute each expectation.
    let tmp = tempfile::tempdir().unwrap();
    for (name, scenario, storage) in [
        ("run0464_sled", "run0464_sled", MakeStorage::Mcap),
        ("run0464_afterbody", "run0464_afterbody", MakeStorage::Mcap),
        ("clearing", "clearing", MakeStorage::Mcap),
        ("contact", "contact", MakeStorage::Mcap),
        ("several", "several", MakeStorage::Mcap),
        (
            "humble_run0464_afterbody",
            "run0464_afterbody",
            MakeStorage::HumbleSqlite3,
        ),
    ] {
        let s = Scenario::load(&data().join("scenarios").join(format!("{scenario}.toml"))).unwrap();
        let out = tmp.path().join(name);
        nosecap::pipeline::make(&s, &out, storage, WriterOptions::default()).unwrap();
        let mut a = BagReader::open(&data().join(name)).unwrap();
        let mut b = BagReader::open(&out).unwrap();
        let ta: Vec<String> = a.topics().iter().map(|t| t.name.clone()).collect();
        let tb: Vec<String> = b.topics().iter().map(|t| t.name.clone()).collect();
        assert_eq!(ta, tb, "{name}: topics (run tests/data/bags/regenerate.sh)");
        let ma: Vec<_> = a.messages().map(|m| m.unwrap()).collect();
        let mb: Vec<_> = b.messages().map(|m| m.unwrap()).collect();
        assert_eq!(
            ma, mb,
            "{name}: messages differ from the scenario's (run tests/data/bags/regenerate.sh)"
        );
        let exp = s.expectations(&nosecap::ros::params::NodeParams::default().engine);
        let committed = expected(name);
        assert_eq!(
            exp.len(),
            committed.len(),
            "{name}: commands (run tests/data/bags/regenerate.sh)"
        );
        for (e, c) in exp.iter().zip(&committed) {
            let e = serde_json::to_value(e).unwrap();
            for (k, v) in e.as_object().unwrap() {
                match (v.as_f64(), c[k].as_f64()) {
                    (Some(a), Some(b)) if !v.is_u64() => assert!(
                        (a - b).abs() <= TOL_M,
                        "{name} {k}: {a} now, {b} committed (run tests/data/bags/regenerate.sh)"
                    ),
                    _ => assert_eq!(v, &c[k], "{name} {k} (run tests/data/bags/regenerate.sh)"),
                }
            }
        }
    }
}

#[test]
fn remapped_topics_and_params_file() {
    // The inputs under other names, found through `-r`, and a params file that changes the
    // step: the same parser and rules as the node.
    let tmp = tempfile::tempdir().unwrap();
    let mut s = Scenario::load(&data().join("scenarios/run0464_sled.toml")).unwrap();
    s.topics.booster_state = "/sim/state".into();
    s.topics.separation_command = "/sim/go".into();
    let bag = tmp.path().join("remapped");
    nosecap::pipeline::make(&s, &bag, MakeStorage::Mcap, WriterOptions::default()).unwrap();
    let params = tmp.path().join("p.yaml");
    std::fs::write(
        &params,
        "/**:\n  ros__parameters:\n    step: 0.001953125\n    frame_id: base\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_nosecap"))
        .args(["replay"])
        .arg(&bag)
        .arg("-o")
        .arg(&out)
        .args([
            "--quiet",
            "--ros-args",
            "-r",
            "booster_state:=/sim/state",
            "-r",
            "separation_command:=/sim/go",
            "-r",
            "cap_pose:=/viz/pose",
            "--params-file",
        ])
        .arg(&params)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        status.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert!(
        stdout.contains("separation 464 at 1700000000.105000000 s: CLEARED, DISTIN"),
        "{stdout}"
    );
    let mut r = BagReader::open(&out).unwrap();
    let pose = r.require_topic("/viz/pose").unwrap();
    // 0.16 s at 2^-9 s: 82 steps and the initial sample.
    assert_eq!(r.topics()[pose].message_count, 83);
    let first = r
        .messages()
        .map(|m| m.unwrap())
        .find(|m| m.topic == pose)
        .unwrap();
    let p: nosecap::msgs::geometry_msgs::PoseStamped = nosecap::msgs::decode(&first.data).unwrap();
    assert_eq!(p.header.frame_id, "base");
    // Without the remap the inputs are not found, and the message says how to fix it.
    let out2 = tmp.path().join("out2");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_nosecap"))
        .arg("replay")
        .arg(&bag)
        .arg("-o")
        .arg(&out2)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no topic /separation_command")
            && err.contains("/sim/go")
            && err.contains("-r separation_command:="),
        "{err}"
    );
}

#[test]
fn an_input_bag_written_by_rosbags_replays() {
    // rosbags writes the bag (Jazzy typestore plus nosecap_msgs from msg/); the expectation is
    // Case::run() on the same booster state and command.
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("from_rosbags");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/rosbags_write.py");
    let msg = Path::new(env!("CARGO_MANIFEST_DIR")).join("msg/msg");
    let o = std::process::Command::new("python3")
        .arg(&script)
        .arg(&bag)
        .arg("--msg-dir")
        .arg(&msg)
        .output()
        .expect("python3 with rosbags");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = tmp.path().join("out");
    let report = replay_into(&bag, &out);
    assert_eq!(report.separations.len(), 2, "{report:?}");
    // What the script wrote: booster state of run 0464 (afterbody), commands 1 (afterbody) at
    // 0.2 s (+1 us) and 2 (sled) at 0.6 s (+1 us).
    let b = crate::support::fixtures::run0464_booster();
    let p = nosecap::ros::params::NodeParams::default().engine;
    let engine = nosecap::engine::Engine::new();
    for (s, free_flight) in report.separations.iter().zip([false, true]) {
        let c = crate::support::fixtures::run0464_command(s.command_id, free_flight);
        let want = engine.case_for(&p, &b, &c).unwrap().run().unwrap();
        assert_eq!(s.outcome, want.outcome);
        assert!((s.distin_m.unwrap() - want.crossing.unwrap().distance_up_pack_m).abs() <= TOL_M);
        assert!((s.final_x_m - want.final_sample.booster.x_m).abs() <= TOL_M);
        assert!((s.min_clearance_m - want.min_clearance_m).abs() <= TOL_M);
    }
    assert_eq!(report.separations[0].start_ns, 1_700_000_000_200_001_000);
    check_with_rosbags("from_rosbags", &report);
}
