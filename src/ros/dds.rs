//! The DDS participant from the ROS 2 environment, as rcl and the DDS rmws read it:
//! `ROS_DOMAIN_ID` (ros2-client's `Context::new()` always uses domain 0),
//! `ROS_AUTOMATIC_DISCOVERY_RANGE` (`OFF`, `LOCALHOST`, `SUBNET`, `SYSTEM_DEFAULT`),
//! the deprecated `ROS_LOCALHOST_ONLY=1`, and `ROS_STATIC_PEERS`.
//!
//! Mapping onto RustDDS 0.15.1:
//! - `SUBNET` / `SYSTEM_DEFAULT`: every interface, multicast discovery, plus RustDDS's own
//!   localhost unicast discovery peers.
//! - `LOCALHOST`: only the loopback interface (`with_only_networks([127.0.0.1])`): multicast is
//!   joined and sent on `lo` only, only `127.0.0.1` locators are announced, and discovery also
//!   goes to the localhost unicast peers. Nothing is sent to another host.
//! - `OFF`: no interface and no localhost peers: the participant discovers no one.
//! - `ROS_STATIC_PEERS`: RustDDS 0.15.1 has no unicast initial-peer list, so peers on this host
//!   (`localhost`, `127.x.x.x`, `::1`) are reached anyway and any other peer is reported and
//!   left out.

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::Context;
use std::net::{IpAddr, Ipv4Addr};

/// The type hashes of every type nosecap knows, by DDS type name (for USER_DATA).
pub fn type_hashes() -> ros2_client::dds::TypeHashes {
    std::sync::Arc::new(|dds_name: &str| {
        crate::msgs::type_hash_of_dds_name(dds_name).map(str::to_string)
    })
}

/// Largest domain id whose RTPS ports fit in 16 bits (7400 + 250 d + 11 + 2 * 119).
pub const MAX_DOMAIN_ID: u16 = 232;

/// `ROS_AUTOMATIC_DISCOVERY_RANGE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    Off,
    Localhost,
    Subnet,
    SystemDefault,
}

impl DiscoveryRange {
    pub fn name(self) -> &'static str {
        match self {
            DiscoveryRange::Off => "OFF",
            DiscoveryRange::Localhost => "LOCALHOST",
            DiscoveryRange::Subnet => "SUBNET",
            DiscoveryRange::SystemDefault => "SYSTEM_DEFAULT",
        }
    }
}

/// The DDS settings of the environment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DdsEnv {
    pub domain_id: u16,
    pub range: DiscoveryRange,
    /// `ROS_STATIC_PEERS` entries on this host (reached without configuration).
    pub local_peers: Vec<String>,
    /// `ROS_STATIC_PEERS` entries on other hosts (not supported by RustDDS 0.15.1).
    pub remote_peers: Vec<String>,
    /// Notes to log (deprecations, ignored settings).
    pub notes: Vec<String>,
}

/// Why a secured participant could not be created.
#[cfg(feature = "security")]
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SecurityError {
    /// The enclave's credentials were refused (missing, unreadable or not verifying).
    #[error("DDS Security with the enclave {enclave}: {reason}")]
    Credentials { enclave: String, reason: String },
    /// The participant was created but the ROS 2 context on it was not.
    #[error("cannot create the secured DDS context: {0}")]
    Context(String),
}

/// An environment variable with a value the ROS 2 tools would refuse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("environment variable {var}='{value}': {rule}")]
pub struct EnvError {
    pub var: &'static str,
    pub value: String,
    pub rule: String,
}

/// The Jazzy rmw implementations that speak DDS (RTPS), which this node interoperates with.
pub const DDS_RMWS: [&str; 5] = [
    "rmw_fastrtps_cpp",
    "rmw_fastrtps_dynamic_cpp",
    "rmw_cyclonedds_cpp",
    "rmw_connextdds",
    "rmw_gurumdds_cpp",
];

/// The warning for an `RMW_IMPLEMENTATION` that is not a DDS rmw (`None` for a DDS one or an
/// empty value).
fn rmw_note(rmw: &str) -> Option<String> {
    if rmw.is_empty() || DDS_RMWS.contains(&rmw) {
        return None;
    }
    let what = if rmw.starts_with("rmw_zenoh") {
        "names Zenoh, a non-DDS middleware"
    } else {
        "is not a DDS rmw this node knows"
    };
    Some(format!(
        "RMW_IMPLEMENTATION={rmw} {what}: this node speaks DDS only (RTPS, through RustDDS), so \
         nodes using {rmw} will not see it nor it them; run them with a DDS rmw ({}) on the same \
         ROS_DOMAIN_ID",
        DDS_RMWS.join(", ")
    ))
}

fn is_local_peer(peer: &str) -> bool {
    if peer.eq_ignore_ascii_case("localhost") {
        return true;
    }
    let host = peer.trim_start_matches('[').trim_end_matches(']');
    host.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

impl DdsEnv {
    /// Read the process environment.
    pub fn from_env() -> Result<Self, EnvError> {
        Self::from_lookup(|k| std::env::var(k).ok())
    }

    /// Read settings through `get` (a variable's value, or `None` when unset).
    pub fn from_lookup(get: impl Fn(&str) -> Option<String>) -> Result<Self, EnvError> {
        let mut notes = Vec::new();
        let domain_id = match get("ROS_DOMAIN_ID").map(|v| v.trim().to_string()) {
            None => 0,
            Some(v) if v.is_empty() => 0,
            Some(v) => match v.parse::<u32>() {
                Ok(d) if d <= MAX_DOMAIN_ID as u32 => d as u16,
                Ok(_) => {
                    return Err(EnvError {
                        var: "ROS_DOMAIN_ID",
                        value: v,
                        rule: format!(
                            "must be at most {MAX_DOMAIN_ID} (the RTPS port numbers of larger \
                             domains do not fit; 0..101 is the safe range)"
                        ),
                    })
                }
                Err(_) => {
                    return Err(EnvError {
                        var: "ROS_DOMAIN_ID",
                        value: v,
                        rule: "must be a whole number from 0 to 232".into(),
                    })
                }
            },
        };
        let localhost_only = get("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1");
        let mut range = match get("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .as_deref()
            .map(str::trim)
        {
            None | Some("") => DiscoveryRange::Subnet,
            Some("OFF") => DiscoveryRange::Off,
            Some("LOCALHOST") => DiscoveryRange::Localhost,
            Some("SUBNET") => DiscoveryRange::Subnet,
            Some("SYSTEM_DEFAULT") => DiscoveryRange::SystemDefault,
            Some(other) => {
                return Err(EnvError {
                    var: "ROS_AUTOMATIC_DISCOVERY_RANGE",
                    value: other.to_string(),
                    rule: "must be OFF, LOCALHOST, SUBNET or SYSTEM_DEFAULT".into(),
                })
            }
        };
        if let Some(note) = get("RMW_IMPLEMENTATION").and_then(|v| rmw_note(v.trim())) {
            notes.push(note);
        }
        let peers: Vec<String> = get("ROS_STATIC_PEERS")
            .unwrap_or_default()
            .split(';')
            .map(|p| p.trim().to_string())
            .filter(|p| !p.is_empty())
            .collect();
        let (mut local_peers, mut remote_peers): (Vec<_>, Vec<_>) =
            peers.into_iter().partition(|p| is_local_peer(p));
        if localhost_only {
            notes.push(
                "ROS_LOCALHOST_ONLY is deprecated (use ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST); \
                 discovery is limited to this host and ROS_STATIC_PEERS is ignored"
                    .into(),
            );
            range = DiscoveryRange::Localhost;
            local_peers.clear();
            remote_peers.clear();
        }
        if !remote_peers.is_empty() {
            notes.push(format!(
                "ROS_STATIC_PEERS entries {remote_peers:?} are not used: RustDDS 0.15.1 has no \
                 unicast initial-peer list (peers on other hosts are found by multicast with \
                 ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET)"
            ));
        }
        Ok(Self {
            domain_id,
            range,
            local_peers,
            remote_peers,
            notes,
        })
    }

    /// Settings for loopback-only operation on `domain_id` (tests, the demo).
    pub fn localhost(domain_id: u16) -> Self {
        Self {
            domain_id,
            range: DiscoveryRange::Localhost,
            local_peers: Vec::new(),
            remote_peers: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// A RustDDS participant builder configured for these settings.
    pub fn participant_builder(&self) -> DomainParticipantBuilder {
        let b = DomainParticipantBuilder::new(self.domain_id);
        match self.range {
            DiscoveryRange::Subnet | DiscoveryRange::SystemDefault => b,
            DiscoveryRange::Localhost => b
                .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
                .same_host_loopback(true),
            DiscoveryRange::Off => b
                .with_only_networks(Vec::<IpAddr>::new())
                .same_host_loopback(false),
        }
    }

    /// A ros2-client context on a participant built for these settings. Every endpoint it
    /// creates announces its type hash in USER_DATA (`typehash=RIHS01_...;`) as the Jazzy DDS
    /// rmws do.
    pub fn context(&self) -> Result<Context, ros2_client::CreateError> {
        let dp = self.participant_builder().build()?;
        Context::from_domain_participant_with_type_hashes(dp, type_hashes())
    }

    /// A ros2-client context on a participant built for these settings with DDS Security from
    /// the enclave directory `enclave_dir` (rcl's file names: identity, permissions, governance).
    #[cfg(feature = "security")]
    pub fn secure_context(&self, enclave_dir: &std::path::Path) -> Result<Context, SecurityError> {
        use ros2_client::dds::rustdds::DomainParticipantSecurityConfigFiles;
        let dp = self
            .participant_builder()
            .builtin_security(
                DomainParticipantSecurityConfigFiles::with_ros_default_names(
                    enclave_dir,
                    String::new(),
                ),
            )
            .build()
            .map_err(|e| SecurityError::Credentials {
                enclave: enclave_dir.display().to_string(),
                reason: e.to_string(),
            })?;
        Context::from_domain_participant_with_type_hashes(dp, type_hashes())
            .map_err(|e| SecurityError::Context(e.to_string()))
    }

    /// One line describing the settings (for the startup log).
    pub fn describe(&self) -> String {
        format!(
            "ROS_DOMAIN_ID={} ROS_AUTOMATIC_DISCOVERY_RANGE={}",
            self.domain_id,
            self.range.name()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> Result<DdsEnv, EnvError> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        DdsEnv::from_lookup(|k| m.get(k).cloned())
    }

    #[test]
    fn defaults_and_domain_id() {
        let e = env(&[]).unwrap();
        assert_eq!((e.domain_id, e.range), (0, DiscoveryRange::Subnet));
        assert_eq!(env(&[("ROS_DOMAIN_ID", "42")]).unwrap().domain_id, 42);
        assert_eq!(env(&[("ROS_DOMAIN_ID", "")]).unwrap().domain_id, 0);
        let e = env(&[("ROS_DOMAIN_ID", "233")]).unwrap_err();
        assert!(e.to_string().contains("ROS_DOMAIN_ID='233'"), "{e}");
        let e = env(&[("ROS_DOMAIN_ID", "x1")]).unwrap_err();
        assert!(e.to_string().contains("whole number"), "{e}");
    }

    #[test]
    fn discovery_range_and_localhost_only() {
        for (v, r) in [
            ("OFF", DiscoveryRange::Off),
            ("LOCALHOST", DiscoveryRange::Localhost),
            ("SUBNET", DiscoveryRange::Subnet),
            ("SYSTEM_DEFAULT", DiscoveryRange::SystemDefault),
        ] {
            assert_eq!(
                env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", v)]).unwrap().range,
                r
            );
        }
        let e = env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "lan")]).unwrap_err();
        assert!(e.to_string().contains("OFF, LOCALHOST"), "{e}");
        let e = env(&[
            ("ROS_LOCALHOST_ONLY", "1"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET"),
            ("ROS_STATIC_PEERS", "192.0.2.7"),
        ])
        .unwrap();
        assert_eq!(e.range, DiscoveryRange::Localhost);
        assert!(e.remote_peers.is_empty());
        assert!(e.notes[0].contains("deprecated"));
    }

    #[test]
    fn a_non_dds_rmw_is_warned_about() {
        let e = env(&[("RMW_IMPLEMENTATION", "rmw_zenoh_cpp")]).unwrap();
        assert_eq!(e.notes.len(), 1);
        assert!(
            e.notes[0].contains("rmw_zenoh_cpp names Zenoh"),
            "{}",
            e.notes[0]
        );
        assert!(e.notes[0].contains("DDS only"));
        for dds in ["rmw_cyclonedds_cpp", "rmw_fastrtps_cpp", ""] {
            assert!(env(&[("RMW_IMPLEMENTATION", dds)])
                .unwrap()
                .notes
                .is_empty());
        }
        let e = env(&[("RMW_IMPLEMENTATION", "rmw_email_cpp")]).unwrap();
        assert!(e.notes[0].contains("not a DDS rmw"));
    }

    #[test]
    fn static_peers_split_local_and_remote() {
        let e = env(&[("ROS_STATIC_PEERS", "localhost; 127.0.0.2;[::1];192.0.2.7;")]).unwrap();
        assert_eq!(e.local_peers, ["localhost", "127.0.0.2", "[::1]"]);
        assert_eq!(e.remote_peers, ["192.0.2.7"]);
        assert!(e.notes.iter().any(|n| n.contains("192.0.2.7")));
    }
}
