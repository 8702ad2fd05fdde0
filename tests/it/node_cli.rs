//! `nosecap node` as a process: rcutils-format console lines, a clean stop on SIGTERM and
//! SIGINT, and bad command lines and environments refused with exit status 2 and a message
//! naming the culprit.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use crate::support::dds::{collect_until, domain, reliable, require_netns, Peer};

fn nosecap() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_nosecap"));
    c.env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env_remove("RCUTILS_CONSOLE_OUTPUT_FORMAT");
    c
}

/// A rcutils console line: `[SEVERITY] [secs.nanos] [logger]: message`.
fn rcutils_line(l: &str) -> Option<(&str, &str, &str)> {
    let rest = l.strip_prefix('[')?;
    let (sev, rest) = rest.split_once("] [")?;
    let (time, rest) = rest.split_once("] [")?;
    let (name, msg) = rest.split_once("]: ")?;
    let (s, n) = time.split_once('.')?;
    (s.parse::<u64>().is_ok() && n.len() == 9 && n.parse::<u32>().is_ok()).then_some(())?;
    ["DEBUG", "INFO", "WARN", "ERROR", "FATAL"]
        .contains(&sev)
        .then_some(())?;
    let _ = msg;
    Some((sev, name, msg))
}

fn stops_cleanly_on(signal: &str, domain: u16) {
    let mut child = nosecap()
        .args([
            "node",
            "--ros-args",
            "-r",
            "__node:=cap",
            "-r",
            "__ns:=/cli",
            "--ros-args",
        ])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("nosecap node starts");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let ready = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("a ready line within 20 s");
    let (sev, name, msg) = rcutils_line(&ready).unwrap_or_else(|| panic!("not rcutils: {ready}"));
    assert_eq!((sev, name), ("INFO", "cli.cap"), "{ready}");
    assert!(msg.starts_with("/cli/cap ready"), "{ready}");
    let ok = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let mut status = None;
    for _ in 0..500 {
        if let Some(s) = child.try_wait().unwrap() {
            status = Some(s);
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let Some(status) = status else {
        let _ = child.kill();
        panic!("no exit within 10 s of {signal}");
    };
    assert!(status.success(), "{signal}: {status}");
    let rest: Vec<String> = rx.try_iter().collect();
    assert!(
        rest.iter().any(|l| l.ends_with("/cli/cap shutting down")),
        "{rest:?}"
    );
}

#[test]
#[ignore = "needs a network namespace"]
fn node_stops_cleanly_on_sigterm_and_sigint() {
    require_netns();
    stops_cleanly_on("-TERM", domain());
    stops_cleanly_on("-INT", domain());
}

/// `ROS_DOMAIN_ID` decides who sees the node: a peer on the same domain receives its IDLE
/// status, a peer on another domain does not.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn ros_domain_id_is_honoured() {
    use nosecap::msgs::nosecap_msgs::ClearanceStatus;
    use ros2_client::qos::Durability;
    require_netns();
    let (d_same, d_other) = (domain(), domain());
    let mut child = nosecap()
        .args(["node"])
        .env("ROS_DOMAIN_ID", d_same.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("nosecap node starts");
    let qos = reliable(10, Durability::TransientLocal);
    let mut same = Peer::new(d_same, "same_domain");
    let mut other = Peer::new(d_other, "other_domain");
    let s_same = same.subscription::<ClearanceStatus>("/clearance_status", qos.clone());
    let s_other = other.subscription::<ClearanceStatus>("/clearance_status", qos);
    let got = collect_until(&s_same, Duration::from_secs(30), |s| !s.is_empty()).await;
    assert_eq!(got[0].phase, ClearanceStatus::IDLE);
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(s_other.get_publisher_count(&other.node), 0);
    assert!(
        s_other.take().unwrap().is_none(),
        "domain {d_other} must not see a domain-{d_same} node"
    );
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    assert!(child.wait().unwrap().success());
}

/// With `ROS_AUTOMATIC_DISCOVERY_RANGE=OFF` the node runs but nobody discovers it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn discovery_range_off_keeps_the_node_to_itself() {
    use nosecap::msgs::nosecap_msgs::ClearanceStatus;
    use ros2_client::qos::Durability;
    require_netns();
    let d = domain();
    let mut child = nosecap()
        .args(["node"])
        .env("ROS_DOMAIN_ID", d.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("nosecap node starts");
    let stdout = child.stdout.take().unwrap();
    let mut lines = BufReader::new(stdout).lines();
    let ready = lines.next().and_then(Result::ok).unwrap_or_default();
    assert!(ready.contains("/nosecap ready"), "{ready}");
    let mut peer = Peer::new(d, "looking");
    let qos = reliable(10, Durability::TransientLocal);
    let s = peer.subscription::<ClearanceStatus>("/clearance_status", qos);
    tokio::time::sleep(Duration::from_secs(3)).await;
    assert_eq!(s.get_publisher_count(&peer.node), 0);
    assert!(s.take().unwrap().is_none());
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    assert!(child.wait().unwrap().success());
}

#[test]
fn bad_command_lines_and_environments_exit_2_naming_the_culprit() {
    // These fail before any DDS participant exists, so they need no network namespace.
    let dir = tempfile::tempdir().unwrap();
    let bad_yaml = dir.path().join("bad.yaml");
    std::fs::write(
        &bad_yaml,
        "/**:\n  ros__parameters:\n    time_scale: -1.0\n",
    )
    .unwrap();
    let bad_yaml = bad_yaml.to_str().unwrap().to_string();
    let bad_yaml_error =
        format!("{bad_yaml}:3: parameter 'time_scale' = -1: must lie within 0..1e6");
    // (arguments after `node`, environment, what stderr must say)
    type Case<'a> = (Vec<&'a str>, Vec<(&'a str, &'a str)>, &'a str);
    let cases: Vec<Case> = vec![
        (
            vec!["--ros-args", "--bogus"],
            vec![],
            "unknown ROS argument(s) '--bogus'",
        ),
        (
            vec!["--ros-args", "-r"],
            vec![],
            "ROS argument -r needs a value",
        ),
        (
            vec!["--ros-args", "-r", "__ns:=sim"],
            vec![],
            "bad remap rule '__ns:=sim'",
        ),
        (
            vec!["--ros-args", "-p", "time_scale:=fast"],
            vec![],
            "-p time_scale:=fast: parameter 'time_scale' = 'fast': must be a double",
        ),
        (
            vec!["--ros-args", "-p", "integrator:=euler"],
            vec![],
            "unknown integrator 'euler'",
        ),
        (
            vec!["--ros-args", "--params-file", &bad_yaml],
            vec![],
            &bad_yaml_error,
        ),
        (
            vec!["--ros-args", "--params-file", "/no/such/file.yaml"],
            vec![],
            "/no/such/file.yaml: cannot read params file",
        ),
        (vec!["stray"], vec![], "unexpected argument(s) [\"stray\"]"),
        (
            vec![],
            vec![("ROS_DOMAIN_ID", "999")],
            "ROS_DOMAIN_ID='999'",
        ),
        (
            vec![],
            vec![("ROS_AUTOMATIC_DISCOVERY_RANGE", "WIDE")],
            "ROS_AUTOMATIC_DISCOVERY_RANGE='WIDE'",
        ),
    ];
    for (args, env, want) in cases {
        let mut c = nosecap();
        c.arg("node").args(&args);
        for (k, v) in &env {
            c.env(k, v);
        }
        let out = c.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?} {env:?}: {err}");
        assert!(err.contains(want), "{args:?} {env:?}: {err}");
    }
}
