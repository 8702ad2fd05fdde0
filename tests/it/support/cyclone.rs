//! Eclipse Cyclone DDS (PyPI `cyclonedds`) as a foreign peer: tests/peers/cyclonedds_peer.py on
//! the loopback interface only (CYCLONEDDS_URI), run on a domain of its own.

use super::dds::{domain, require_netns};
use std::process::Command;
use std::time::Duration;

/// Cyclone DDS on `lo` only, with 127.0.0.1 as a discovery peer.
const CYCLONE_LOOPBACK: &str = "<CycloneDDS><Domain id=\"any\"><General><Interfaces>\
<NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General><Discovery>\
<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>\
<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";

/// How long one run of the peer may take (its own waits for discovery are shorter).
const PEER_TIMEOUT: Duration = Duration::from_secs(90);

fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

/// The Cyclone peer on a DDS domain of its own.
pub struct Cyclone {
    /// The domain id the node under test must join.
    pub domain: u16,
}

impl Cyclone {
    /// The peer for the running test, on a new domain; fails outside a network namespace
    /// ([`require_netns`]). `None` (after saying SKIPPED and why) when the `cyclonedds` Python
    /// package is missing, which fails the test in CI instead.
    pub fn start() -> Option<Cyclone> {
        require_netns();
        let test = std::thread::current()
            .name()
            .unwrap_or("a Cyclone DDS test")
            .to_string();
        let ok = Command::new(python())
            .args(["-c", "import cyclonedds.domain"])
            .output()
            .is_ok_and(|o| o.status.success());
        if !ok {
            assert!(
                std::env::var("CI").map_or(true, |v| v != "true"),
                "{test}: the cyclonedds Python package is required in CI (pip install cyclonedds)"
            );
            eprintln!(
                "SKIPPED {test}: the cyclonedds Python package is not installed (pip install \
                 cyclonedds)"
            );
            return None;
        }
        Some(Cyclone { domain: domain() })
    }

    /// Run the peer's `command` on the domain with `args`; returns the JSON of its last line.
    pub async fn run(&self, command: &str, args: &[&str]) -> serde_json::Value {
        let script = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/peers/cyclonedds_peer.py"
        );
        let mut cmd = tokio::process::Command::new(python());
        cmd.arg(script)
            .arg(command)
            .args(["--domain", &self.domain.to_string()])
            .args(args)
            .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK)
            .kill_on_drop(true);
        let out = tokio::time::timeout(PEER_TIMEOUT, cmd.output())
            .await
            .unwrap_or_else(|_| panic!("cyclone peer {command} finishes within {PEER_TIMEOUT:?}"))
            .expect("cyclone peer starts");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "cyclone peer {command} failed: {}\nstdout: {stdout}\nstderr: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let line = stdout.lines().last().unwrap_or("");
        serde_json::from_str(line).unwrap_or_else(|e| panic!("peer output {stdout:?}: {e}"))
    }
}
