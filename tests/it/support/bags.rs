//! What the bag tests share: a `std_msgs/msg/String` topic as Jazzy describes it and its CDR, a
//! two-topic bag written with our writer, and the `rosbags` reader (PyPI; a second
//! implementation of rosbag2's format) run on a bag.

use nosecap::bag::{BagSummary, BagWriter, QosProfile, TopicSpec, WriterOptions};
use std::path::Path;

/// `msg/msg`: the nosecap_msgs definitions, for `rosbags_read(bag, &["--msg-dir", MSG_DIR])`.
pub const MSG_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/msg/msg");

/// `std_msgs/msg/String` as Jazzy describes it (schema text and REP-2016 hash; the hash is the
/// value `rosbags`' Jazzy typestore computes for it), reliable volatile.
pub fn string_spec(name: &str) -> TopicSpec {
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
pub fn cdr_string(s: &str) -> Vec<u8> {
    let mut v = vec![0, 1, 0, 0];
    v.extend_from_slice(&((s.len() + 1) as u32).to_le_bytes());
    v.extend_from_slice(s.as_bytes());
    v.push(0);
    v
}

/// `n` messages `hello {i}` on /chatter every `dt_ns` from t = 1 s (received 10 ns after they
/// were sent), and one `status {i}` on /status (transient local, depth 1) every tenth.
pub fn write_bag(dir: &Path, n: u64, dt_ns: u64, options: WriterOptions) -> BagSummary {
    let mut w = BagWriter::create(dir, options).unwrap();
    let a = w.add_topic(string_spec("/chatter")).unwrap();
    let mut spec_b = string_spec("/status");
    spec_b.qos = vec![QosProfile::transient_local(1)];
    let b = w.add_topic(spec_b).unwrap();
    for i in 0..n {
        let t = 1_000_000_000 + i * dt_ns;
        w.write(a, t + 10, t, &cdr_string(&format!("hello {i}")))
            .unwrap();
        if i % 10 == 0 {
            w.write(b, t + 20, t + 5, &cdr_string(&format!("status {i}")))
                .unwrap();
        }
    }
    w.finish().unwrap()
}

/// Run the `rosbags` peer (tests/peers/rosbags_read.py) on `bag` with `args`: its JSON, or its
/// standard error when it refuses the bag.
pub fn rosbags_try_read(bag: &Path, args: &[&str]) -> Result<serde_json::Value, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/rosbags_read.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(bag)
        .args(args)
        .output()
        .expect("python3 runs (the rosbags peer needs python3 with `pip install rosbags`)");
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("rosbags peer output: {e}"))
}

/// [`rosbags_try_read`], failing the test when rosbags refuses the bag.
pub fn rosbags_read(bag: &Path, args: &[&str]) -> serde_json::Value {
    rosbags_try_read(bag, args)
        .unwrap_or_else(|e| panic!("rosbags could not read {}: {e}", bag.display()))
}
