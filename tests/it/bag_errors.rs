//! Bad bags and faults: empty, truncated, corrupt, wrong-type and unknown-topic bags each get a
//! clear error or warning (never a panic); a killed writer's file and a disk-full writer's file
//! are recovered up to their last whole chunk, and nothing written before is lost.

use crate::support::bags::{cdr_string, rosbags_read, rosbags_try_read, string_spec, MSG_DIR};
use nosecap::bag::{
    BagError, BagMessage, BagReader, BagWriter, QosProfile, TopicSpec, WriterOptions,
};
use nosecap::msgs;
use nosecap::pipeline::replay::{self, ReplayError, ReplayOptions};
use nosecap::pipeline::scenario::Scenario;
use nosecap::pipeline::MakeStorage;
use std::path::{Path, PathBuf};
use std::process::Command;

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bags")
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_nosecap"))
}

fn all(path: &Path) -> Result<Vec<BagMessage>, BagError> {
    let mut r = BagReader::open(path)?;
    r.messages().collect()
}

/// A bag of the `several` scenario with small chunks (many of them), into `dir`.
fn chunky(dir: &Path) -> PathBuf {
    let s = Scenario::load(&data().join("scenarios/several.toml")).unwrap();
    let opts = WriterOptions {
        chunk_size_bytes: 4096,
        ..Default::default()
    };
    nosecap::pipeline::make(&s, dir, MakeStorage::Mcap, opts).unwrap();
    dir.join(format!(
        "{}_0.mcap",
        dir.file_name().unwrap().to_string_lossy()
    ))
}

fn rosbags_refuses(path: &Path) -> String {
    match rosbags_try_read(path, &[]) {
        Ok(_) => panic!("rosbags read {} without complaint", path.display()),
        Err(e) => e,
    }
}

fn rosbags_count(path: &Path) -> u64 {
    let v = rosbags_read(path, &["--msg-dir", MSG_DIR, "--max-per-topic", "0"]);
    v["topics"]
        .as_object()
        .unwrap()
        .values()
        .map(|t| t["count"].as_u64().unwrap())
        .sum()
}

#[test]
fn empty_file_and_empty_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("x.mcap");
    std::fs::write(&f, b"").unwrap();
    let e = BagReader::open(&f).unwrap_err().to_string();
    assert!(
        e.contains("x.mcap") && e.contains("the file is empty"),
        "{e}"
    );
    let d = tmp.path().join("nothing");
    std::fs::create_dir(&d).unwrap();
    let e = BagReader::open(&d).unwrap_err().to_string();
    assert!(
        e.contains("not a bag: no metadata.yaml and no .mcap or .db3 file"),
        "{e}"
    );
    let o = bin().args(["bag", "info"]).arg(&f).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("the file is empty"));
    // Not a bag at all.
    std::fs::write(&f, b"hello, this is text and not a storage file").unwrap();
    let e = BagReader::open(&f).unwrap_err().to_string();
    assert!(e.contains("neither an MCAP file"), "{e}");
    // A bag with no message: readable, and replay says there is nothing to replay.
    let empty = tmp.path().join("nomsg");
    let mut w = BagWriter::create(&empty, WriterOptions::default()).unwrap();
    w.add_topic(TopicSpec::of::<
        nosecap::msgs::nosecap_msgs::SeparationCommand,
    >("/separation_command", QosProfile::default_reliable()))
        .unwrap();
    w.finish().unwrap();
    let text = std::fs::read_to_string(empty.join("metadata.yaml")).unwrap();
    assert!(
        text.contains("nanoseconds_since_epoch: 9223372036854775807"),
        "{text}"
    );
    assert_eq!(all(&empty).unwrap().len(), 0);
    let r = replay::replay(
        &empty,
        &tmp.path().join("o"),
        &ReplayOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    assert!(r.separations.is_empty());
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("no topic /booster_state")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn truncated_file_is_refused_then_recovered_to_its_last_whole_chunk() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("full");
    let file = chunky(&bag);
    let original = all(&bag).unwrap();
    let bytes = std::fs::read(&file).unwrap();
    let cut_dir = tmp.path().join("cut");
    std::fs::create_dir(&cut_dir).unwrap();
    let cut = cut_dir.join("cut_0.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let e = BagReader::open(&cut).unwrap_err().to_string();
    assert!(
        e.contains("ends before the MCAP footer") && e.contains("nosecap bag recover"),
        "{e}"
    );
    // The foreign reader refuses it too: that is why recovery exists.
    rosbags_refuses(&cut);
    let out = tmp.path().join("recovered");
    let o = bin()
        .args(["bag", "recover"])
        .arg(&cut)
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("whole chunks") && said.contains("trailing bytes dropped"),
        "{said}"
    );
    let got = all(&out).unwrap();
    assert!(
        got.len() > original.len() / 3 && got.len() < original.len(),
        "{} of {}",
        got.len(),
        original.len()
    );
    // Nothing before the cut is lost or altered: the recovered messages are the first ones.
    let r = BagReader::open(&out).unwrap();
    let names: Vec<String> = r.topics().iter().map(|t| t.name.clone()).collect();
    let orig_reader = BagReader::open(&bag).unwrap();
    for (g, o) in got.iter().zip(&original) {
        assert_eq!(
            (names[g.topic].as_str(), g.log_time_ns, &g.data),
            (
                orig_reader.topics()[o.topic].name.as_str(),
                o.log_time_ns,
                &o.data
            )
        );
    }
    assert_eq!(rosbags_count(&out), got.len() as u64);
    // The recovered bag keeps QoS and hashes.
    let t = &r.topics()[r.topic("/booster_state").unwrap()];
    assert_eq!(t.qos[0].reliability, nosecap::bag::Reliability::BestEffort);
    assert!(t.type_hash.starts_with("RIHS01_"));
}

#[test]
fn corrupt_chunk_is_an_error_and_no_byte_flip_panics() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("c");
    let file = chunky(&bag);
    let bytes = std::fs::read(&file).unwrap();
    let n = all(&bag).unwrap().len();
    // A flipped byte in the middle of the data section: the chunk's CRC catches it.
    let mut bad = bytes.clone();
    let at = bytes.len() / 3;
    bad[at] ^= 0x55;
    std::fs::write(&file, &bad).unwrap();
    let e = all(&bag).unwrap_err().to_string();
    assert!(e.contains("corrupt MCAP"), "{e}");
    // Every 61st byte flipped in turn: an error or a (shorter) read, never a panic.
    let mut errors = 0;
    for at in (0..bytes.len()).step_by(61) {
        let mut b = bytes.clone();
        b[at] ^= 0xA5;
        std::fs::write(&file, &b).unwrap();
        match all(&bag) {
            Ok(v) => assert!(v.len() <= n + 1),
            Err(e) => {
                assert!(!e.to_string().is_empty());
                errors += 1;
            }
        }
    }
    assert!(errors > 0);
    // Replay of a corrupt bag stops with the error, and what it wrote is a complete bag.
    std::fs::write(&file, &bad).unwrap();
    let out = tmp.path().join("out");
    let e = replay::replay(&bag, &out, &ReplayOptions::default(), &mut |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("corrupt MCAP"), "{e}");
    assert!(BagReader::open(&out).is_ok());
}

#[test]
fn broken_metadata_names_the_file_and_field() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("m");
    chunky(&bag);
    let meta = bag.join("metadata.yaml");
    let text = std::fs::read_to_string(&meta).unwrap();
    std::fs::write(&meta, text.replace("version: 9", "version: 10")).unwrap();
    let e = BagReader::open(&bag).unwrap_err().to_string();
    assert!(
        e.contains("metadata.yaml") && e.contains("metadata version 10 is not supported"),
        "{e}"
    );
    std::fs::write(
        &meta,
        text.replace("message_count: 581", "message_count: many"),
    )
    .unwrap();
    let e = BagReader::open(&bag).unwrap_err().to_string();
    assert!(
        e.contains("metadata.yaml") && e.contains("message_count"),
        "{e}"
    );
    std::fs::write(&meta, "rosbag2_bagfile_information: [unclosed").unwrap();
    let e = BagReader::open(&bag).unwrap_err().to_string();
    assert!(e.contains("not valid YAML"), "{e}");
    std::fs::write(&meta, text.replace("m_0.mcap", "gone_0.mcap")).unwrap();
    let e = BagReader::open(&bag).unwrap_err().to_string();
    assert!(
        e.contains("gone_0.mcap") && e.contains("does not exist"),
        "{e}"
    );
    // Without metadata.yaml the MCAP alone is read (with a warning), as ros2 bag play does.
    std::fs::remove_file(&meta).unwrap();
    let r = BagReader::open(&bag).unwrap();
    assert!(r.warnings()[0].contains("no metadata.yaml"));
}

#[test]
fn wrong_type_on_an_input_topic_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("w");
    let mut w = BagWriter::create(&bag, WriterOptions::default()).unwrap();
    let a = w.add_topic(string_spec("/booster_state")).unwrap();
    let b = w
        .add_topic(TopicSpec::of::<
            nosecap::msgs::nosecap_msgs::SeparationCommand,
        >(
            "/separation_command", QosProfile::default_reliable()
        ))
        .unwrap();
    w.write(a, 1, 1, &cdr_string("hi")).unwrap();
    w.write(
        b,
        2,
        2,
        &msgs::encode(&nosecap::msgs::nosecap_msgs::SeparationCommand::default()),
    )
    .unwrap();
    w.finish().unwrap();
    let e = replay::replay(
        &bag,
        &tmp.path().join("o"),
        &ReplayOptions::default(),
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(matches!(e, ReplayError::Input { .. }));
    let s = e.to_string();
    assert!(
        s.contains("topic /booster_state has type std_msgs/msg/String; replay reads nosecap_msgs/msg/BoosterState"),
        "{s}"
    );
    let o = bin()
        .arg("replay")
        .arg(&bag)
        .arg("-o")
        .arg(tmp.path().join("o2"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn unknown_topics_are_ignored_with_a_warning_and_echo_names_the_topics() {
    let tmp = tempfile::tempdir().unwrap();
    let s = Scenario::load(&data().join("scenarios/run0464_sled.toml")).unwrap();
    let bag = tmp.path().join("u");
    // The scenario's messages plus a /chatter topic and an undecodable booster_state.
    let mut w = BagWriter::create(&bag, WriterOptions::default()).unwrap();
    let bs = w
        .add_topic(TopicSpec::of::<nosecap::msgs::nosecap_msgs::BoosterState>(
            "/booster_state",
            QosProfile::sensor_data(),
        ))
        .unwrap();
    let sc = w
        .add_topic(TopicSpec::of::<
            nosecap::msgs::nosecap_msgs::SeparationCommand,
        >(
            "/separation_command", QosProfile::default_reliable()
        ))
        .unwrap();
    let ch = w.add_topic(string_spec("/chatter")).unwrap();
    w.write(bs, 1_699_999_999_000_000_000, 0, &[0, 1, 0, 0, 1])
        .unwrap();
    s.for_each_message(|t, m| match m {
        nosecap::pipeline::ReplayInput::Booster(b) => w.write(bs, t, t, &msgs::encode(&b)),
        nosecap::pipeline::ReplayInput::Command(c) => {
            w.write(ch, t, t, &cdr_string("go"))?;
            w.write(sc, t, t, &msgs::encode(&c))
        }
        nosecap::pipeline::ReplayInput::Clock(_) => Ok(()),
    })
    .unwrap();
    w.finish().unwrap();
    let r = replay::replay(
        &bag,
        &tmp.path().join("o"),
        &ReplayOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(r.separations.len(), 1);
    assert!(
        r.warnings.iter().any(|w| w
            .contains("ignored topics that are not replay inputs: /chatter (std_msgs/msg/String)")),
        "{:?}",
        r.warnings
    );
    assert!(
        r.warnings
            .iter()
            .any(|w| w
                .contains("1 messages on /booster_state could not be decoded and were skipped")),
        "{:?}",
        r.warnings
    );
    let o = bin()
        .args(["bag", "echo"])
        .arg(&bag)
        .arg("/nope")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no topic `/nope`")
            && e.contains("/booster_state, /separation_command, /chatter"),
        "{e}"
    );
}

#[test]
fn info_and_echo_show_what_is_inside() {
    let bag = data().join("run0464_afterbody");
    let o = bin().args(["bag", "info"]).arg(&bag).output().unwrap();
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("Storage id:        mcap"), "{s}");
    assert!(s.contains("Messages:          52"), "{s}");
    assert!(s.contains("Duration:          0.500000000s"), "{s}");
    assert!(s.contains("Topic: /booster_state | Type: nosecap_msgs/msg/BoosterState | Count: 51 | Serialization Format: cdr"), "{s}");
    let o = bin()
        .args(["bag", "echo"])
        .arg(&bag)
        .args(["/separation_command"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    // As `ros2 topic echo` prints it.
    assert!(s.contains("header:\n  stamp:\n    sec: 1700000000\n    nanosec: 105000000\n  frame_id: booster\nid: 464\ndelta_v: 23.1648\nfree_flight: false\nduration: 0.0\n---\n"), "{s}");
    // The Humble bag has no schemas: echo uses this build's definitions.
    let o = bin()
        .args(["bag", "echo", "-n", "2"])
        .arg(data().join("humble_run0464_afterbody"))
        .arg("/booster_state")
        .output()
        .unwrap();
    let s = String::from_utf8_lossy(&o.stdout);
    assert_eq!(s.matches("---").count(), 2, "{s}");
    assert!(s.contains("dynamic_pressure: 9576.051797"), "{s}");
}

/// A scenario of `n` booster states at 1 kHz with a few commands.
fn long_scenario(dir: &Path, seconds: u32) -> PathBuf {
    let p = dir.join("long.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"long\"\nduration_s = {seconds}.0\nbooster_rate_hz = 1000.0\n\
             [[booster]]\nt = 0.0\ndynamic_pressure = 9576.051797\nangle_of_attack_deg = 80.0\n\
             air_density = 1.2255708292\ngravity = 9.81456\n\
             [[command]]\nt = 0.5\nid = 1\ndelta_v = 23.1648\nrepeat = {{ count = {seconds}, every_s = 1.0 }}\n"
        ),
    )
    .unwrap();
    p
}

#[test]
fn killed_writer_leaves_whole_chunks_that_recover_restores() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = long_scenario(tmp.path(), 4000);
    let bag = tmp.path().join("killed");
    let file = bag.join("killed_0.mcap");
    let mut child = bin()
        .args(["bag", "make"])
        .arg(&scenario)
        .arg("-o")
        .arg(&bag)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it (SIGKILL: no chance to close anything) once a few chunks are on disk.
    let t0 = std::time::Instant::now();
    loop {
        let len = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
        if len > 3_000_000 {
            break;
        }
        assert!(t0.elapsed().as_secs() < 120, "writer too slow");
        assert!(
            child.try_wait().unwrap().is_none(),
            "writer finished before it could be killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!bag.join("metadata.yaml").exists());
    let e = BagReader::open(&bag).unwrap_err().to_string();
    assert!(e.contains("ends before the MCAP footer"), "{e}");
    let out = tmp.path().join("rec");
    let rep = nosecap::bag::recover(&bag, &out, WriterOptions::default()).unwrap();
    assert!(!rep.was_complete && rep.chunks >= 3, "{rep:?}");
    let got = all(&out).unwrap();
    assert_eq!(got.len() as u64, rep.messages);
    // The recovered messages are exactly the scenario's first ones.
    let s = Scenario::load(&scenario).unwrap();
    let mut k = 0usize;
    s.for_each_message(|t, m| {
        if k < got.len() {
            let data = match m {
                nosecap::pipeline::ReplayInput::Booster(b) => msgs::encode(&b),
                nosecap::pipeline::ReplayInput::Command(c) => msgs::encode(&c),
                nosecap::pipeline::ReplayInput::Clock(c) => msgs::encode(&c),
            };
            assert_eq!(
                (got[k].log_time_ns, &got[k].data),
                (t, &data),
                "message {k}"
            );
        }
        k += 1;
        Ok::<(), ()>(())
    })
    .unwrap();
    assert_eq!(rosbags_count(&out), got.len() as u64);
}

#[test]
fn disk_full_is_reported_and_the_written_chunks_survive() {
    // A real full disk: a 2 MiB tmpfs in a private mount namespace.
    let tmp = tempfile::tempdir().unwrap();
    let scenario = long_scenario(tmp.path(), 200);
    let mnt = tmp.path().join("mnt");
    std::fs::create_dir(&mnt).unwrap();
    let rec = tmp.path().join("rec");
    let script = format!(
        "mount -t tmpfs -o size=2m tmpfs {m} || exit 90; \
         {bin} bag make {s} -o {m}/bag 2>{t}/err; echo $? > {t}/rc; \
         {bin} bag recover {m}/bag {rec} > {t}/recover 2>&1; echo $? > {t}/rc2",
        m = mnt.display(),
        bin = env!("CARGO_BIN_EXE_nosecap"),
        s = scenario.display(),
        t = tmp.path().display(),
        rec = rec.display()
    );
    let st = Command::new("unshare")
        .args(["-m", "sh", "-c", &script])
        .status()
        .unwrap();
    assert!(
        st.success(),
        "unshare -m (a private mount namespace) is needed: {st}"
    );
    let rc = std::fs::read_to_string(tmp.path().join("rc")).unwrap();
    let err = std::fs::read_to_string(tmp.path().join("err")).unwrap();
    assert_eq!(rc.trim(), "1", "{err}");
    assert!(
        err.contains("writing failed")
            && err.contains("No space left on device")
            && err.contains("the bag keeps every chunk written before"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let rc2 = std::fs::read_to_string(tmp.path().join("rc2")).unwrap();
    assert_eq!(
        rc2.trim(),
        "0",
        "{}",
        std::fs::read_to_string(tmp.path().join("recover")).unwrap()
    );
    let got = all(&rec).unwrap();
    // 2 MiB holds well over 10 000 booster states of ~130 bytes.
    assert!(got.len() > 10_000, "{}", got.len());
}

#[test]
fn recorder_writes_a_bag_rosbags_reads() {
    use nosecap::bag::Recorder;
    use nosecap::msgs::nosecap_msgs::ClearanceStatus;
    use nosecap::msgs::RosMessage;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec");
    let mut r = Recorder::open(&dir).unwrap();
    let q = nosecap::bag::qos::from_dds(&nosecap::ros::qos::of(
        &nosecap::engine::topics::CLEARANCE_STATUS,
    ));
    for i in 0..100u32 {
        let st = ClearanceStatus {
            phase: ClearanceStatus::SEPARATING,
            command_id: i,
            ..Default::default()
        };
        let t = 1_000 + u64::from(i) * 1_000_000;
        r.write(
            "/clearance_status",
            ClearanceStatus::type_info(),
            &q,
            t + 5,
            t,
            &msgs::encode(&st),
        )
        .unwrap();
        if i == 50 {
            r.flush().unwrap();
        }
    }
    let pose = nosecap::msgs::geometry_msgs::PoseStamped::default();
    r.record(
        "/cap_pose",
        &QosProfile::default_reliable(),
        200_000_000,
        &pose,
    )
    .unwrap();
    assert!(r.failure().is_none());
    let s = r.close().unwrap();
    assert_eq!(s.message_count, 101);
    assert_eq!(rosbags_count(&dir), 101);
    let rd = BagReader::open(&dir).unwrap();
    assert_eq!(rd.topics()[0].qos, vec![q]);
    assert_eq!(q.durability, nosecap::bag::Durability::TransientLocal);
    // A writer dropped without close (an error path) still leaves a complete bag.
    let dir2 = tmp.path().join("dropped");
    {
        let mut r = Recorder::open(&dir2).unwrap();
        r.write(
            "/clearance_status",
            ClearanceStatus::type_info(),
            &q,
            1,
            1,
            &msgs::encode(&ClearanceStatus::default()),
        )
        .unwrap();
    }
    assert_eq!(all(&dir2).unwrap().len(), 1);
    assert!(dir2.join("metadata.yaml").exists());
}
