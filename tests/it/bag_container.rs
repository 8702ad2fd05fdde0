//! The bag container on its own: write a bag with a standard type, read it back with our reader,
//! with the `mcap` crate's indexed reader, and with the Python `rosbags` reader.

use nosecap::bag::{self, BagReader, BagWriter, QosProfile, TopicSpec, WriterOptions};
use std::path::Path;

/// `std_msgs/msg/String` as Jazzy describes it (schema text and REP-2016 hash; the hash is the
/// value `rosbags`' Jazzy typestore computes for it).
fn string_spec(name: &str) -> TopicSpec {
    TopicSpec {
        name: name.into(),
        type_name: "std_msgs/msg/String".into(),
        schema_encoding: "ros2msg".into(),
        schema_text: "string data\n".into(),
        type_hash: "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18".into(),
        qos: vec![QosProfile::default_reliable()],
    }
}

/// CDR of a `std_msgs/String`: encapsulation header, uint32 length with NUL, bytes, NUL.
fn cdr_string(s: &str) -> Vec<u8> {
    let mut v = vec![0, 1, 0, 0];
    v.extend_from_slice(&((s.len() + 1) as u32).to_le_bytes());
    v.extend_from_slice(s.as_bytes());
    v.push(0);
    v
}

fn write_bag(dir: &Path, n: u64, options: WriterOptions) -> bag::BagSummary {
    let mut w = BagWriter::create(dir, options).unwrap();
    let a = w.add_topic(string_spec("/chatter")).unwrap();
    let mut spec_b = string_spec("/status");
    spec_b.qos = vec![QosProfile::transient_local(1)];
    let b = w.add_topic(spec_b).unwrap();
    for i in 0..n {
        let t = 1_000_000_000 + i * 1_000_000;
        w.write(a, t + 10, t, &cdr_string(&format!("hello {i}")))
            .unwrap();
        if i % 10 == 0 {
            w.write(b, t + 20, t + 5, &cdr_string(&format!("status {i}")))
                .unwrap();
        }
    }
    w.finish().unwrap()
}

#[test]
fn round_trip_through_our_reader() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rt");
    let s = write_bag(
        &dir,
        1000,
        WriterOptions {
            chunk_size_bytes: 4096,
            ..Default::default()
        },
    );
    assert_eq!(s.message_count, 1100);
    assert!(dir.join("rt_0.mcap").exists());
    let text = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    assert!(
        text.contains("  version: 9\n  storage_identifier: mcap\n"),
        "{text}"
    );
    assert!(text.contains("    - rt_0.mcap\n"), "{text}");
    assert!(text.contains("ros_distro: jazzy"), "{text}");

    for path in [dir.clone(), dir.join("rt_0.mcap")] {
        let mut r = BagReader::open(&path).unwrap();
        assert_eq!(r.topics().len(), 2);
        let chatter = r.require_topic("/chatter").unwrap();
        assert_eq!(r.topics()[chatter].message_count, 1000);
        assert_eq!(
            r.topics()[chatter].qos,
            vec![QosProfile::default_reliable()]
        );
        let status = r.topic("/status").unwrap();
        assert_eq!(r.topics()[status].qos, vec![QosProfile::transient_local(1)]);
        let mut last = 0;
        let mut n = 0;
        for m in r.messages() {
            let m = m.unwrap();
            assert!(m.log_time_ns >= last, "log-time order");
            last = m.log_time_ns;
            if m.topic == chatter {
                let i = (m.publish_time_ns - 1_000_000_000) / 1_000_000;
                assert_eq!(m.data, cdr_string(&format!("hello {i}")));
                assert_eq!(m.log_time_ns, m.publish_time_ns + 10);
            }
            n += 1;
        }
        assert_eq!(n, 1100);
    }
}

#[test]
fn zstd_bag_reads_back() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("z");
    write_bag(
        &dir,
        500,
        WriterOptions {
            compression: bag::writer::Compression::Zstd,
            chunk_size_bytes: 2048,
            ..Default::default()
        },
    );
    let mut r = BagReader::open(&dir).unwrap();
    assert_eq!(r.messages().filter(|m| m.is_ok()).count(), 550);
}

#[test]
fn opens_in_the_mcap_crate_with_summary_and_index() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("idx");
    write_bag(
        &dir,
        300,
        WriterOptions {
            chunk_size_bytes: 1024,
            ..Default::default()
        },
    );
    let bytes = std::fs::read(dir.join("idx_0.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count, 330);
    assert_eq!(stats.channel_count, 2);
    assert!(
        summary.chunk_indexes.len() > 5,
        "chunked: {}",
        summary.chunk_indexes.len()
    );
    assert_eq!(
        summary
            .metadata_indexes
            .iter()
            .filter(|m| m.name == "rosbag2")
            .count(),
        2
    );
    // Every message through the chunk indexes.
    let mut n = 0;
    for ci in &summary.chunk_indexes {
        let idx = summary.read_message_indexes(&bytes, ci).unwrap();
        for entries in idx.values() {
            for e in entries {
                let m = summary.seek_message(&bytes, ci, e).unwrap();
                assert_eq!(m.log_time, e.log_time);
                n += 1;
            }
        }
    }
    assert_eq!(n, 330);
    // The header profile and the channel metadata rosbag2 writes.
    let mut header = None;
    for rec in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::Header(h) = rec.unwrap() {
            header = Some(h);
            break;
        }
    }
    assert_eq!(header.unwrap().profile, "ros2");
    let ch = summary
        .channels
        .values()
        .find(|c| c.topic == "/chatter")
        .unwrap();
    assert_eq!(ch.message_encoding, "cdr");
    let schema = ch.schema.as_ref().unwrap();
    assert_eq!(
        (schema.name.as_str(), schema.encoding.as_str()),
        ("std_msgs/msg/String", "ros2msg")
    );
    assert!(ch.metadata["offered_qos_profiles"].starts_with("- history: keep_last\n  depth: 10\n"));
    assert!(ch.metadata["topic_type_hash"].starts_with("RIHS01_"));
    let meta = mcap::read::metadata(&bytes, summary.metadata_indexes.last().unwrap()).unwrap();
    let serialized = &meta.metadata["serialized_metadata"];
    let parsed = bag::BagMetadata::parse_serialized(serialized).unwrap();
    assert_eq!(parsed.message_count, 330);
    assert_eq!(parsed, bag::BagMetadata::read_dir(&dir).unwrap());
}

/// Run the `rosbags` peer on `bag`; returns its JSON.
pub fn rosbags_read(bag: &Path, extra: &[&str]) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/rosbags_read.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(bag)
        .args(extra)
        .output()
        .expect("python3 runs (the rosbags peer needs python3 with `pip install rosbags`)");
    assert!(
        out.status.success(),
        "rosbags could not read {}: {}",
        bag.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn rosbags_reads_directory_and_bare_mcap() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("peer");
    write_bag(
        &dir,
        200,
        WriterOptions {
            chunk_size_bytes: 2048,
            ..Default::default()
        },
    );
    for path in [dir.clone(), dir.join("peer_0.mcap")] {
        let v = rosbags_read(&path, &[]);
        let chatter = &v["topics"]["/chatter"];
        assert_eq!(chatter["type"], "std_msgs/msg/String");
        assert_eq!(chatter["count"], 200);
        assert_eq!(v["topics"]["/status"]["count"], 20);
        assert_eq!(chatter["qos"][0]["reliability"], "reliable");
        assert_eq!(
            v["topics"]["/status"]["qos"][0]["durability"],
            "transient_local"
        );
        let msgs = v["messages"]["/chatter"].as_array().unwrap();
        assert_eq!(msgs[0]["msg"]["data"], "hello 0");
        assert_eq!(msgs[199]["msg"]["data"], "hello 199");
        assert_eq!(msgs[5]["t"], 1_005_000_010u64);
    }
}

#[test]
fn rosbags_refuses_a_wrong_hash() {
    // The peer is not lenient: the same bag with a corrupted hash fails, so the test above
    // proves our hash, not the reader's indifference.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("badhash");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let mut spec = string_spec("/chatter");
    spec.type_hash = format!("RIHS01_{}", "0".repeat(64));
    let a = w.add_topic(spec).unwrap();
    w.write(a, 1, 1, &cdr_string("x")).unwrap();
    w.finish().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/rosbags_read.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("hash mismatch"));
}

#[test]
fn rosbags_reads_zstd_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("zpeer");
    write_bag(
        &dir,
        300,
        WriterOptions {
            compression: bag::writer::Compression::Zstd,
            chunk_size_bytes: 2048,
            ..Default::default()
        },
    );
    let bytes = std::fs::read(dir.join("zpeer_0.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary
        .chunk_indexes
        .iter()
        .all(|c| c.compression == "zstd"));
    let v = rosbags_read(&dir, &[]);
    assert_eq!(v["topics"]["/chatter"]["count"], 300);
    assert_eq!(v["messages"]["/chatter"][299]["msg"]["data"], "hello 299");
}
