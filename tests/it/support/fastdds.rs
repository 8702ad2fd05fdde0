//! eProsima Fast DDS 2.9 (Debian `libfastrtps-dev`, `fastddsgen`) as a foreign peer: the C++
//! program of `benches/fastdds/` (`nosecap_fastdds verify`), built once per test binary by
//! `benches/fastdds/build.sh` into `target/tmp/fastdds`, on UDPv4 over 127.0.0.1 only, on a
//! domain of its own.

use super::dds::{domain, require_netns};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::Duration;

/// How long one run of the peer may take (its own waits for discovery are shorter).
const PEER_TIMEOUT: Duration = Duration::from_secs(90);

/// How many times the peer is started again with a fresh process when one of its readers
/// matched and received nothing (its exit status 3).
const FRESH_STARTS: usize = 3;

/// build.sh's exit status when a package it needs is missing.
const MISSING: i32 = 3;

/// The built program, or why there is none: `Err((true, why))` when a package is missing,
/// `Err((false, why))` when the build failed.
fn executable() -> &'static Result<PathBuf, (bool, String)> {
    static EXE: OnceLock<Result<PathBuf, (bool, String)>> = OnceLock::new();
    EXE.get_or_init(|| {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/fastdds/build.sh");
        let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fastdds");
        let out = Command::new("sh")
            .arg(&script)
            .arg(&out_dir)
            .output()
            .map_err(|e| (false, format!("cannot run {}: {e}", script.display())))?;
        let stderr = String::from_utf8_lossy(&out.stderr).trim().to_string();
        match out.status.code() {
            Some(0) => {
                let stdout = String::from_utf8_lossy(&out.stdout);
                let exe = PathBuf::from(stdout.lines().last().unwrap_or("").trim());
                if exe.is_file() {
                    Ok(exe)
                } else {
                    Err((false, format!("build.sh printed no executable: {stdout:?}")))
                }
            }
            Some(MISSING) => Err((true, stderr)),
            _ => Err((
                false,
                format!("build.sh failed ({}):\n{stderr}", out.status),
            )),
        }
    })
}

/// The Fast DDS peer on a DDS domain of its own.
pub struct FastDds {
    /// The domain id the node under test must join.
    pub domain: u16,
    exe: &'static Path,
}

impl FastDds {
    /// The peer for the running test, on a new domain; fails outside a network namespace
    /// ([`require_netns`]) and when the build fails. `None` (after saying SKIPPED and why) when
    /// a Debian package the build needs is missing, which fails the test in CI instead.
    pub fn start() -> Option<FastDds> {
        require_netns();
        let test = std::thread::current()
            .name()
            .unwrap_or("a Fast DDS test")
            .to_string();
        match executable() {
            Ok(exe) => Some(FastDds {
                domain: domain(),
                exe,
            }),
            Err((true, why)) => {
                assert!(
                    std::env::var("CI").map_or(true, |v| v != "true"),
                    "{test}: Fast DDS is required in CI ({why})"
                );
                eprintln!("SKIPPED {test}: {why}");
                None
            }
            Err((false, why)) => panic!("{test}: the Fast DDS peer does not build: {why}"),
        }
    }

    /// `nosecap_fastdds verify --id <id> <args>` on the domain; returns the JSON of its last
    /// line. When the peer says one of its readers matched and received nothing (exit status
    /// 3), it is started again, a fresh process with the next id, at most [`FRESH_STARTS`] times
    /// in all, each time said on stderr.
    pub async fn verify(&self, id: u32, args: &[&str]) -> serde_json::Value {
        for start in 0..FRESH_STARTS {
            // Ids apart, in case a command of the process before reached the node.
            let id = id + 10 * start as u32;
            let mut cmd = tokio::process::Command::new(self.exe);
            cmd.args(["verify", "--id", &id.to_string()])
                .args(args)
                .env("ROS_DOMAIN_ID", self.domain.to_string())
                .kill_on_drop(true);
            let out = tokio::time::timeout(PEER_TIMEOUT, cmd.output())
                .await
                .unwrap_or_else(|_| panic!("fastdds verify finishes within {PEER_TIMEOUT:?}"))
                .expect("fastdds verify starts");
            let stdout = String::from_utf8_lossy(&out.stdout);
            let stderr = String::from_utf8_lossy(&out.stderr);
            if out.status.code() == Some(3) && start + 1 < FRESH_STARTS {
                eprintln!(
                    "fastdds verify --id {id}: {}; starting it again",
                    stderr.trim()
                );
                tokio::time::sleep(Duration::from_secs(1)).await;
                continue;
            }
            assert!(
                out.status.success(),
                "fastdds verify --id {id} failed: {}\nstdout: {stdout}\nstderr: {stderr}",
                out.status
            );
            let line = stdout.lines().last().unwrap_or("");
            let mut v: serde_json::Value = serde_json::from_str(line)
                .unwrap_or_else(|e| panic!("peer output {stdout:?}: {e}"));
            v["first_id"] = id.into();
            return v;
        }
        unreachable!("the last start returns or fails")
    }
}
