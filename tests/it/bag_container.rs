//! The bag container on its own: write a bag with a standard type, read it back with our reader,
//! with the `mcap` crate's indexed reader, and with the Python `rosbags` reader.

use crate::support::bags::{cdr_string, rosbags_read, rosbags_try_read, string_spec, write_bag};
use nosecap::bag::{self, BagReader, BagWriter, QosProfile, WriterOptions};

#[test]
fn round_trip_through_our_reader() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rt");
    let s = write_bag(
        &dir,
        1000,
        1_000_000,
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
        1_000_000,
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
        1_000_000,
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

#[test]
fn rosbags_reads_directory_and_bare_mcap() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("peer");
    write_bag(
        &dir,
        200,
        1_000_000,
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
    let e = rosbags_try_read(&dir, &[]).expect_err("rosbags refuses a wrong type hash");
    assert!(e.contains("hash mismatch"), "{e}");
}

#[test]
fn rosbags_reads_zstd_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("zpeer");
    write_bag(
        &dir,
        300,
        1_000_000,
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
