//! `nosecap demo` end to end: the binary starts the node and its driver over loopback DDS,
//! prints YAML documents as `ros2 topic echo` does, agrees with the batch runner, exits 0.

use crate::support::dds::{domain, require_netns};
use std::process::Command;

#[test]
#[ignore = "needs a network namespace"]
fn demo_prints_the_sled_and_afterbody_runs_as_topic_echo_would() {
    require_netns();
    let out = Command::new(env!("CARGO_BIN_EXE_nosecap"))
        .args(["demo", "--time-scale", "0", "--quiet"])
        .env("ROS_DOMAIN_ID", domain().to_string())
        .output()
        .expect("nosecap demo runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "exit {}: {stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    // Every document between '---' separators is YAML; collect the statuses.
    let mut phases = Vec::new();
    for doc in stdout.split("\n---") {
        let body: String = doc
            .lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n");
        if body.trim().is_empty() {
            continue;
        }
        let v: serde_yaml_ng::Value =
            serde_yaml_ng::from_str(&body).unwrap_or_else(|e| panic!("not YAML: {e}\n{body}"));
        if let (Some(p), Some(id)) = (v.get("phase"), v.get("command_id")) {
            phases.push((id.as_u64().unwrap(), p.as_u64().unwrap()));
        }
    }
    // SEPARATING (1) then CLEARED (2) for the sled; SEPARATING then CONTACT (3) with the afterbody.
    assert_eq!(phases, [(1, 1), (1, 2), (2, 1), (2, 3)], "{stdout}");
    assert!(stdout.contains("# /contact_event"));
    assert!(stdout.contains("(same as `nosecap simulate`)"));
    assert!(stdout.contains("ros2 topic echo /clearance_status"));
    assert!(stdout.contains("ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"));
}
