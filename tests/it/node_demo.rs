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

/// `sh -c` script that runs `exec "$@"` in a new network namespace whose multicast route is
/// not the loopback (here: none, as on a host whose multicast goes out of its Ethernet
/// interface), while the node discovers on `lo` only. Leaving a multicast group on "any
/// interface" then fails, which is what a clean stop on such a machine used to print as errors.
const MULTICAST_NOT_ON_LO: &str = "ip link set lo up && ip link set lo multicast on && exec \"$@\"";

fn nested(args: &[&str]) -> Command {
    let mut c = Command::new("unshare");
    c.args(["-n", "sh", "-c", MULTICAST_NOT_ON_LO, "sh"])
        .arg(env!("CARGO_BIN_EXE_nosecap"))
        .args(args);
    c
}

/// Lines at ERROR or WARN level that are not about the user's inputs (a CONTACT is the
/// result of the command the user sent).
fn own_complaints(output: &str) -> Vec<&str> {
    output
        .lines()
        .filter(|l| {
            let l = l.to_ascii_uppercase();
            l.contains("ERROR") || l.contains("WARN")
        })
        .filter(|l| !l.contains("CONTACT"))
        .collect()
}

#[test]
#[ignore = "needs a network namespace"]
fn demo_prints_no_error_or_warning_of_its_own() {
    require_netns();
    let out = nested(&["demo", "--time-scale", "0"])
        .env("ROS_DOMAIN_ID", domain().to_string())
        .env_remove("RUST_LOG")
        .env_remove("RMW_IMPLEMENTATION")
        .output()
        .expect("nosecap demo runs");
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "exit {}: {all}", out.status);
    assert!(all.contains("CONTACT"), "the demo ran: {all}");
    assert_eq!(own_complaints(&all), Vec::<&str>::new(), "{all}");
}

#[test]
#[ignore = "needs a network namespace"]
fn node_stops_on_sigint_and_sigterm_without_an_error() {
    require_netns();
    for signal in ["INT", "TERM"] {
        let child = nested(&["node", "--ros-args", "-p", "time_scale:=0.0"])
            .env("ROS_DOMAIN_ID", domain().to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env_remove("RUST_LOG")
            .env_remove("RMW_IMPLEMENTATION")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("nosecap node starts");
        // Up and discovering for a while, then the signal (to the node: `sh` exec'd it).
        std::thread::sleep(std::time::Duration::from_secs(2));
        let status = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .expect("kill runs");
        assert!(status.success());
        let out = child.wait_with_output().expect("the node stops");
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.status.success(),
            "SIG{signal}: exit {}: {all}",
            out.status
        );
        assert!(all.contains("shutting down"), "SIG{signal}: {all}");
        assert_eq!(
            own_complaints(&all),
            Vec::<&str>::new(),
            "SIG{signal}: {all}"
        );
    }
}

#[test]
#[ignore = "needs a network namespace"]
fn a_zenoh_rmw_gets_a_warning_that_the_node_speaks_dds_only() {
    require_netns();
    let child = nested(&["node"])
        .env("ROS_DOMAIN_ID", domain().to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("RMW_IMPLEMENTATION", "rmw_zenoh_cpp")
        .env_remove("RUST_LOG")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("nosecap node starts");
    std::thread::sleep(std::time::Duration::from_secs(1));
    Command::new("kill")
        .args(["-INT".to_string(), child.id().to_string()])
        .status()
        .expect("kill runs");
    let out = child.wait_with_output().expect("the node stops");
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let warnings = own_complaints(&all);
    assert_eq!(warnings.len(), 1, "{all}");
    assert!(
        warnings[0].contains("RMW_IMPLEMENTATION=rmw_zenoh_cpp")
            && warnings[0].contains("DDS only"),
        "{all}"
    );
}
