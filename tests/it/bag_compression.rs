//! rosbag2's compression (zstd, file and message mode), splitting and `bag reindex`, checked
//! against the `rosbags` reader and writer (PyPI), a second implementation of rosbag2's format,
//! and against the splitting rule of rosbag2's `SequentialWriter` worked out by hand.

use crate::support::bags::{cdr_string, rosbags_read, string_spec, write_bag};
use nosecap::bag::compression::{CompressionMode, ZSTD_MAGIC};
use nosecap::bag::{self, BagMetadata, BagReader, BagWriter, WriterOptions};
use std::path::Path;
use std::time::Duration;

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Every /chatter text our reader returns, in order.
fn chatter(dir: &Path) -> Vec<String> {
    let mut r = BagReader::open(dir).unwrap();
    let i = r.require_topic("/chatter").unwrap();
    r.messages()
        .map(|m| m.unwrap())
        .filter(|m| m.topic == i)
        .map(|m| {
            let d = &m.data;
            assert_eq!(&d[..4], &[0, 1, 0, 0], "CDR header");
            let n = u32::from_le_bytes(d[4..8].try_into().unwrap()) as usize;
            String::from_utf8(d[8..8 + n - 1].to_vec()).unwrap()
        })
        .collect()
}

fn check_rosbags_chatter(v: &serde_json::Value, n: u64) {
    assert_eq!(v["topics"]["/chatter"]["count"], n);
    assert_eq!(v["topics"]["/status"]["count"], n.div_ceil(10));
    let msgs = v["messages"]["/chatter"].as_array().unwrap();
    for (i, m) in msgs.iter().enumerate() {
        assert_eq!(m["msg"]["data"], format!("hello {i}"));
    }
    assert_eq!(
        v["topics"]["/status"]["qos"][0]["durability"],
        "transient_local"
    );
}

#[test]
fn file_mode_split_by_size_is_read_by_rosbags_and_by_us() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("fz");
    let n = 2000;
    let s = write_bag(
        &dir,
        n,
        1_000_000,
        WriterOptions {
            compression_mode: CompressionMode::File,
            max_bag_size: 16 * 1024,
            chunk_size_bytes: 4096,
            ..Default::default()
        },
    );
    // Every file compressed, the originals gone.
    let files = names(&dir);
    assert!(files.len() > 4, "{files:?}");
    assert!(files
        .iter()
        .all(|f| f == "metadata.yaml" || f.ends_with(".mcap.zstd")));
    let m = BagMetadata::read_dir(&dir).unwrap();
    assert_eq!(m.compression_format, "zstd");
    assert_eq!(m.compression_mode, "FILE");
    assert_eq!(m.relative_file_paths.len(), files.len() - 1);
    assert_eq!(m.files.len(), m.relative_file_paths.len());
    for (i, (rel, f)) in m.relative_file_paths.iter().zip(&m.files).enumerate() {
        assert_eq!(rel, &format!("fz_{i}.mcap.zstd"));
        assert_eq!(
            f.path,
            format!("fz_{i}.mcap"),
            "rosbag2 keeps the storage name"
        );
        assert!(f.message_count > 0);
    }
    assert_eq!(
        m.files.iter().map(|f| f.message_count).sum::<u64>(),
        m.message_count
    );
    assert_eq!(m.message_count, n + n / 10);
    assert_eq!(s.files.len(), m.files.len());
    // Each file, decompressed, stays near the limit: the size check runs before each message
    // and counts the open chunk, so a file ends within one message of 16 KiB (plus summary).
    for rel in &m.relative_file_paths {
        let z = std::fs::read(dir.join(rel)).unwrap();
        assert_eq!(&z[..4], &ZSTD_MAGIC);
        let plain = zstd::decode_all(&z[..]).unwrap();
        let summary = mcap::Summary::read(&plain).unwrap().unwrap();
        assert_eq!(summary.channels.len(), 2, "every file has every channel");
        assert!(plain.len() < 24 * 1024, "{}", plain.len());
    }
    // Consecutive files: start times increase, and they hold the messages in order.
    let starts: Vec<u64> = m.files.iter().map(|f| f.starting_time_ns).collect();
    assert!(starts.windows(2).all(|w| w[0] < w[1]));
    let texts = chatter(&dir);
    assert_eq!(texts.len() as u64, n);
    assert!(texts
        .iter()
        .enumerate()
        .all(|(i, t)| *t == format!("hello {i}")));
    check_rosbags_chatter(&rosbags_read(&dir, &[]), n);
}

#[test]
fn split_by_duration_follows_rosbag2s_rule() {
    // SequentialWriter splits before a message received more than max_bagfile_duration after
    // the open file's first message. /chatter i at t(i) = 1 s + i * 100 ms + 10 ns, /status
    // after every tenth at t(i) + 10 ns; limit 1 s. File 0 starts at t(0) and keeps chatter 10
    // (exactly 1 s later: not more); status 10, 10 ns later, opens file 1. File 1 keeps chatter
    // 11..20 and status 20 (exactly 1 s after status 10); chatter 21 opens file 2, which keeps
    // 22..31 and status 30; chatter 32 opens file 3 (32..34).
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("dur");
    write_bag(
        &dir,
        35,
        100_000_000,
        WriterOptions {
            max_bag_duration: Some(Duration::from_secs(1)),
            ..Default::default()
        },
    );
    let m = BagMetadata::read_dir(&dir).unwrap();
    assert_eq!(m.compression_mode, "");
    assert_eq!(
        m.relative_file_paths,
        ["dur_0.mcap", "dur_1.mcap", "dur_2.mcap", "dur_3.mcap"]
    );
    let t = |i: u64| 1_000_000_000 + i * 100_000_000 + 10;
    let got: Vec<(u64, u64, u64)> = m
        .files
        .iter()
        .map(|f| (f.starting_time_ns, f.duration_ns, f.message_count))
        .collect();
    assert_eq!(
        got,
        [
            (t(0), t(10) - t(0), 11 + 1),
            (t(10) + 10, t(20) - t(10), 1 + 10 + 1),
            (t(21), t(31) - t(21), 11 + 1),
            (t(32), t(34) - t(32), 3),
        ]
    );
    assert_eq!(m.starting_time_ns, t(0));
    assert_eq!(m.duration_ns, t(34) - t(0));
    // Each file is a whole bag of its own that rosbags reads.
    let v = rosbags_read(&dir.join("dur_1.mcap"), &[]);
    assert_eq!(v["topics"]["/chatter"]["count"], 10);
    assert_eq!(v["topics"]["/status"]["count"], 2);
    assert_eq!(v["messages"]["/chatter"][0]["msg"]["data"], "hello 11");
    check_rosbags_chatter(&rosbags_read(&dir, &[]), 35);
    assert_eq!(chatter(&dir).len(), 35);
}

#[test]
fn message_mode_is_zstd_frames_read_by_rosbags_and_by_us() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("mz");
    write_bag(
        &dir,
        300,
        1_000_000,
        WriterOptions {
            compression_mode: CompressionMode::Message,
            max_bag_size: 8 * 1024,
            ..Default::default()
        },
    );
    let m = BagMetadata::read_dir(&dir).unwrap();
    assert_eq!(m.compression_mode, "MESSAGE");
    assert!(m.relative_file_paths.len() > 1);
    assert!(m.relative_file_paths.iter().all(|p| p.ends_with(".mcap")));
    // In the MCAP, each message is one zstd frame of its CDR bytes.
    let bytes = std::fs::read(dir.join("mz_0.mcap")).unwrap();
    let mut k = 0;
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        assert_eq!(&msg.data[..4], &ZSTD_MAGIC);
        if msg.channel.topic == "/chatter" {
            assert_eq!(
                zstd::decode_all(&msg.data[..]).unwrap(),
                cdr_string(&format!("hello {k}"))
            );
            k += 1;
        }
    }
    assert!(k > 10);
    let texts = chatter(&dir);
    assert!(texts
        .iter()
        .enumerate()
        .all(|(i, t)| *t == format!("hello {i}")));
    assert_eq!(texts.len(), 300);
    check_rosbags_chatter(&rosbags_read(&dir, &[]), 300);
    // A bare file of the bag: its rosbag2 record says MESSAGE, so it reads too.
    let mut r = BagReader::open(&dir.join("mz_1.mcap")).unwrap();
    assert_eq!(r.compression(), CompressionMode::Message);
    assert!(r
        .messages()
        .all(|m| m.unwrap().data.starts_with(&[0, 1, 0, 0])));
}

#[test]
fn recovering_a_message_mode_bag_keeps_its_compression_mode() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("mk");
    write_bag(
        &dir,
        3000,
        1_000_000,
        WriterOptions {
            compression_mode: CompressionMode::Message,
            chunk_size_bytes: 4096,
            ..Default::default()
        },
    );
    let whole = chatter(&dir);
    // What a killed writer leaves: the file cut off, no metadata.yaml beside it (so the mode can
    // come only from the file's opening rosbag2 record).
    let cut_dir = tmp.path().join("cut");
    std::fs::create_dir(&cut_dir).unwrap();
    let bytes = std::fs::read(dir.join("mk_0.mcap")).unwrap();
    let cut = cut_dir.join("mk_0.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    for (name, input) in [("from_dir", &cut_dir), ("from_file", &cut)] {
        let out = tmp.path().join(name);
        let rep = bag::recover(input, &out, WriterOptions::default()).unwrap();
        assert!(!rep.was_complete && rep.messages > 100, "{rep:?}");
        let m = BagMetadata::read_dir(&out).unwrap();
        assert_eq!(m.compression_mode, "MESSAGE");
        assert_eq!(m.compression_format, "zstd");
        // The frames are copied as they are (not compressed twice): both readers get the CDR.
        let bytes = std::fs::read(out.join(&m.relative_file_paths[0])).unwrap();
        for msg in mcap::MessageStream::new(&bytes).unwrap() {
            let msg = msg.unwrap();
            let cdr = zstd::decode_all(&msg.data[..]).unwrap();
            assert_eq!(&cdr[..4], &[0, 1, 0, 0]);
        }
        let texts = chatter(&out);
        assert!(texts.len() > 100 && texts.len() < whole.len());
        assert_eq!(texts[..], whole[..texts.len()]);
        let v = rosbags_read(&out, &[]);
        assert_eq!(v["topics"]["/chatter"]["count"], texts.len() as u64);
        assert_eq!(v["messages"]["/chatter"][0]["msg"]["data"], "hello 0");
    }
}

#[test]
fn a_corrupt_message_frame_is_an_error_naming_file_and_topic() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bad");
    let mut w = BagWriter::create(
        &dir,
        WriterOptions {
            compression_mode: CompressionMode::Message,
            ..Default::default()
        },
    )
    .unwrap();
    let a = w.add_topic(string_spec("/chatter")).unwrap();
    w.write(a, 1, 1, &cdr_string("fine")).unwrap();
    w.finish().unwrap();
    // Rewrite the MCAP with a plain CDR payload where a frame should be.
    let plain = tmp.path().join("plain");
    let mut w = BagWriter::create(&plain, WriterOptions::default()).unwrap();
    let a = w.add_topic(string_spec("/chatter")).unwrap();
    w.write(a, 1, 1, &cdr_string("fine")).unwrap();
    w.finish().unwrap();
    std::fs::copy(plain.join("plain_0.mcap"), dir.join("bad_0.mcap")).unwrap();
    let mut r = BagReader::open(&dir).unwrap();
    let err = r.messages().next().unwrap().unwrap_err().to_string();
    assert!(
        err.contains("bad_0.mcap") && err.contains("/chatter") && err.contains("zstd"),
        "{err}"
    );
}

#[test]
fn bags_rosbags_writes_compressed_read_as_their_uncompressed_twin() {
    // rosbags writes the same input bag three times: plain, file mode, message mode. Our reader
    // must give the same messages, byte for byte, from all three.
    let tmp = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/rosbags_write.py");
    let msg = Path::new(env!("CARGO_MANIFEST_DIR")).join("msg/msg");
    let mut all = Vec::new();
    for mode in [None, Some("file"), Some("message")] {
        let bag = tmp.path().join(mode.unwrap_or("plain"));
        let mut cmd = std::process::Command::new("python3");
        cmd.arg(&script).arg(&bag).arg("--msg-dir").arg(&msg);
        if let Some(m) = mode {
            cmd.arg("--compression").arg(m);
        }
        let o = cmd.output().expect("python3 with rosbags");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut r = BagReader::open(&bag).unwrap();
        let want = match mode {
            None => CompressionMode::None,
            Some("file") => CompressionMode::File,
            _ => CompressionMode::Message,
        };
        assert_eq!(r.compression(), want);
        let msgs: Vec<_> = r.messages().map(|m| m.unwrap()).collect();
        assert_eq!(msgs.len(), 103);
        all.push(msgs);
        // The node's replay takes it as input, as it takes the uncompressed one.
        let out = tmp.path().join(format!("out_{}", mode.unwrap_or("plain")));
        let report = nosecap::pipeline::replay::replay(
            &bag,
            &out,
            &nosecap::pipeline::replay::ReplayOptions::default(),
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(report.separations.len(), 2, "{mode:?}");
    }
    assert_eq!(all[0], all[1]);
    assert_eq!(all[0], all[2]);
}

fn nosecap_cmd() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_nosecap"))
}

#[test]
fn reindex_restores_a_deleted_metadata_yaml() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, mode) in [
        ("plain", CompressionMode::None),
        ("file", CompressionMode::File),
        ("message", CompressionMode::Message),
    ] {
        let dir = tmp.path().join(name);
        let mut options = WriterOptions {
            compression_mode: mode,
            max_bag_size: 8 * 1024,
            chunk_size_bytes: 2048,
            ..Default::default()
        };
        options.custom_data.insert("vehicle".into(), "srb".into());
        write_bag(&dir, 500, 1_000_000, options);
        let original = BagMetadata::read_dir(&dir).unwrap();
        assert!(original.files.len() > 2, "{name}");
        std::fs::remove_file(dir.join("metadata.yaml")).unwrap();
        let o = nosecap_cmd()
            .args(["bag", "reindex"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("metadata.yaml rebuilt"),
            "{}",
            String::from_utf8_lossy(&o.stdout)
        );
        let mut back = BagMetadata::read_dir(&dir).unwrap();
        // The reindexer orders topics by name (as rosbag2's does); the writer in order added.
        let mut want = original.clone();
        want.topics.sort_by(|a, b| a.topic.name.cmp(&b.topic.name));
        back.topics.sort_by(|a, b| a.topic.name.cmp(&b.topic.name));
        assert_eq!(back, want, "{name}");
        check_rosbags_chatter(&rosbags_read(&dir, &[]), 500);
        assert_eq!(chatter(&dir).len(), 500);
    }
}

#[test]
fn reindex_errors_name_the_problem() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    std::fs::write(empty.join("notes.txt"), "x").unwrap();
    let o = nosecap_cmd()
        .args(["bag", "reindex"])
        .arg(&empty)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("<name>_<N>.<ext>"), "{err}");
    // A file that is not storage at all.
    std::fs::write(empty.join("x_0.mcap"), "not an mcap").unwrap();
    let o = nosecap_cmd()
        .args(["bag", "reindex"])
        .arg(&empty)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("x_0.mcap"));
    assert!(!empty.join("metadata.yaml").exists());
}

#[test]
fn cli_flags_as_ros2_bag_record_names_them() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/example.toml");
    let out = tmp.path().join("made");
    let o = nosecap_cmd()
        .args(["bag", "make"])
        .arg(&scenario)
        .arg("-o")
        .arg(&out)
        .args(["--compression-mode", "file", "--compression-format", "zstd"])
        .args(["--max-bag-size", "20000"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = BagMetadata::read_dir(&out).unwrap();
    assert!(m.relative_file_paths.len() > 1);
    assert!(m
        .relative_file_paths
        .iter()
        .all(|p| p.ends_with(".mcap.zstd")));
    // The replay of the compressed, split input writes a compressed, split output rosbags reads.
    let replayed = tmp.path().join("replayed");
    let o = nosecap_cmd()
        .arg("replay")
        .arg(&out)
        .arg("-o")
        .arg(&replayed)
        .args(["--quiet", "--compression-mode", "message", "-d", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m2 = BagMetadata::read_dir(&replayed).unwrap();
    assert_eq!(m2.compression_mode, "MESSAGE");
    let v = rosbags_read(&replayed, &[]);
    let total: u64 = v["topics"]
        .as_object()
        .unwrap()
        .values()
        .map(|t| t["count"].as_u64().unwrap())
        .sum();
    assert_eq!(total, m2.message_count);
    assert!(m.message_count < m2.message_count);
    // Refusals with the rule.
    for (args, want) in [
        (
            &["--compression-format", "zstd"][..],
            "without a compression mode",
        ),
        (&["--max-bag-size", "100"][..], "at least 1024"),
        (&["--compression-mode", "chunk"][..], "chunk"),
    ] {
        let o = nosecap_cmd()
            .args(["bag", "make"])
            .arg(&scenario)
            .arg("-o")
            .arg(tmp.path().join("never"))
            .args(args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(want),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!tmp.path().join("never").exists());
    }
}
