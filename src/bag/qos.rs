//! QoS profiles as rosbag2 stores them: `offered_qos_profiles` in `metadata.yaml`, in the MCAP
//! channel metadata and in the sqlite3 `topics` table.
//!
//! Jazzy (metadata version 9) writes the policies as strings (`keep_last`, `reliable`, ...);
//! earlier versions wrote the rmw enum integers. Both are read; version 9 is written. The
//! integer values are those of `rmw/types.h`; the strings those of `rmw/qos_string_conversions.c`.

use super::yaml::Yaml;
use super::BagError;

/// A QoS duration (`rmw_time_t`): seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct QosDuration {
    pub sec: u64,
    pub nsec: u64,
}

impl QosDuration {
    /// `RMW_DURATION_INFINITE` as rmw reports it: {9223372036, 854775807}.
    pub const INFINITE: QosDuration = QosDuration {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
    /// The unspecified duration {0, 0}.
    pub const UNSPECIFIED: QosDuration = QosDuration { sec: 0, nsec: 0 };

    /// Foxy-era "infinite" values that rosbag2 maps to [`QosDuration::INFINITE`] on reading.
    fn normalise(self) -> Self {
        const CYCLONE_FOXY: QosDuration = QosDuration {
            sec: 0x7FFF_FFFF_FFFF_FFFF / 1_000_000_000,
            nsec: 0x7FFF_FFFF_FFFF_FFFF % 1_000_000_000,
        };
        const FASTRTPS_FOXY: QosDuration = QosDuration {
            sec: 0x7FFF_FFFF,
            nsec: 0xFFFF_FFFF,
        };
        const CONNEXT_FOXY: QosDuration = QosDuration {
            sec: 0x7FFF_FFFF,
            nsec: 0x7FFF_FFFF,
        };
        if self == CYCLONE_FOXY || self == FASTRTPS_FOXY || self == CONNEXT_FOXY {
            Self::INFINITE
        } else {
            self
        }
    }
}

macro_rules! policy {
    ($(#[$doc:meta])* $name:ident { $($variant:ident = $value:literal, $text:literal;)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $($variant,)*
        }

        impl $name {
            /// The rmw enum value.
            pub fn as_int(self) -> i64 {
                match self { $(Self::$variant => $value,)* }
            }
            /// The rmw string (`rmw_qos_*_policy_to_str`), as Jazzy's `metadata.yaml` writes it.
            pub fn as_str(self) -> &'static str {
                match self { $(Self::$variant => $text,)* }
            }
            fn from_int(v: i64) -> Option<Self> {
                match v { $($value => Some(Self::$variant),)* _ => None }
            }
            fn from_str(s: &str) -> Option<Self> {
                match s { $($text => Some(Self::$variant),)* _ => None }
            }
        }
    };
}

policy!(
    /// History policy.
    History {
        SystemDefault = 0, "system_default";
        KeepLast = 1, "keep_last";
        KeepAll = 2, "keep_all";
        Unknown = 3, "unknown";
    }
);
policy!(
    /// Reliability policy.
    Reliability {
        SystemDefault = 0, "system_default";
        Reliable = 1, "reliable";
        BestEffort = 2, "best_effort";
        Unknown = 3, "unknown";
        BestAvailable = 4, "best_available";
    }
);
policy!(
    /// Durability policy.
    Durability {
        SystemDefault = 0, "system_default";
        TransientLocal = 1, "transient_local";
        Volatile = 2, "volatile";
        Unknown = 3, "unknown";
        BestAvailable = 4, "best_available";
    }
);
policy!(
    /// Liveliness policy.
    Liveliness {
        SystemDefault = 0, "system_default";
        Automatic = 1, "automatic";
        ManualByNode = 2, "manual_by_node";
        ManualByTopic = 3, "manual_by_topic";
        Unknown = 4, "unknown";
        BestAvailable = 5, "best_available";
    }
);

/// One offered QoS profile (`rmw_qos_profile_t` as rosbag2 serialises it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct QosProfile {
    pub history: History,
    pub depth: u32,
    pub reliability: Reliability,
    pub durability: Durability,
    pub deadline: QosDuration,
    pub lifespan: QosDuration,
    pub liveliness: Liveliness,
    pub liveliness_lease_duration: QosDuration,
    pub avoid_ros_namespace_conventions: bool,
}

impl QosProfile {
    /// A publisher profile as a Jazzy rmw reports it for a recorded topic: the given history
    /// depth, reliability and durability, automatic liveliness, infinite deadline, lifespan and
    /// lease.
    pub fn keep_last(depth: u32, reliability: Reliability, durability: Durability) -> Self {
        Self {
            history: History::KeepLast,
            depth,
            reliability,
            durability,
            deadline: QosDuration::INFINITE,
            lifespan: QosDuration::INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: QosDuration::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }

    /// rclcpp's default: reliable, volatile, keep last 10.
    pub fn default_reliable() -> Self {
        Self::keep_last(10, Reliability::Reliable, Durability::Volatile)
    }

    /// Sensor data: best effort, volatile, keep last 5.
    pub fn sensor_data() -> Self {
        Self::keep_last(5, Reliability::BestEffort, Durability::Volatile)
    }

    /// rclcpp's ClockQoS: best effort, volatile, keep last 1.
    pub fn clock() -> Self {
        Self::keep_last(1, Reliability::BestEffort, Durability::Volatile)
    }

    /// Reliable, transient local, keep last `depth` (latched status topics, `/tf_static`).
    pub fn transient_local(depth: u32) -> Self {
        Self::keep_last(depth, Reliability::Reliable, Durability::TransientLocal)
    }

    fn to_yaml(self, version: u32) -> Yaml {
        let dur = |d: QosDuration| {
            Yaml::map(vec![
                ("sec", Yaml::int(d.sec as i128)),
                ("nsec", Yaml::int(d.nsec as i128)),
            ])
        };
        let v9 = version >= 9;
        let policy = |int: i64, s: &str| {
            if v9 {
                Yaml::str(s)
            } else {
                Yaml::int(int as i128)
            }
        };
        Yaml::map(vec![
            (
                "history",
                policy(self.history.as_int(), self.history.as_str()),
            ),
            ("depth", Yaml::int(self.depth as i128)),
            (
                "reliability",
                policy(self.reliability.as_int(), self.reliability.as_str()),
            ),
            (
                "durability",
                policy(self.durability.as_int(), self.durability.as_str()),
            ),
            ("deadline", dur(self.deadline)),
            ("lifespan", dur(self.lifespan)),
            (
                "liveliness",
                policy(self.liveliness.as_int(), self.liveliness.as_str()),
            ),
            (
                "liveliness_lease_duration",
                dur(self.liveliness_lease_duration),
            ),
            (
                "avoid_ros_namespace_conventions",
                Yaml::Bool(self.avoid_ros_namespace_conventions),
            ),
        ])
    }
}

/// The profile a Jazzy rmw reports for a DDS endpoint with these policies (what `ros2 bag
/// record` stores): history and depth, reliability and durability from `dds`; deadline,
/// lifespan and liveliness lease infinite unless set.
pub fn from_dds(dds: &ros2_client::qos::QosProfile) -> QosProfile {
    use ros2_client::qos::{Durability as D, History as H, Liveliness as L, Reliability as R};
    let to_dur = |d: Option<std::time::Duration>| match d {
        Some(d) if d.as_secs() < QosDuration::INFINITE.sec => QosDuration {
            sec: d.as_secs(),
            nsec: u64::from(d.subsec_nanos()),
        },
        _ => QosDuration::INFINITE,
    };
    let (history, depth) = match dds.history {
        H::KeepLast { depth } => (History::KeepLast, depth.min(u32::MAX as usize) as u32),
        H::KeepAll => (History::KeepAll, 0),
    };
    QosProfile {
        history,
        depth,
        reliability: match dds.reliability {
            R::Reliable { .. } => Reliability::Reliable,
            R::BestEffort => Reliability::BestEffort,
        },
        durability: match dds.durability {
            D::Volatile => Durability::Volatile,
            D::TransientLocal => Durability::TransientLocal,
        },
        deadline: to_dur(dds.deadline),
        lifespan: to_dur(dds.lifespan),
        liveliness: match dds.liveliness {
            L::Automatic => Liveliness::Automatic,
            L::ManualByTopic => Liveliness::ManualByTopic,
        },
        liveliness_lease_duration: to_dur(dds.liveliness_lease),
        avoid_ros_namespace_conventions: false,
    }
}

/// The profiles as a YAML sequence node (metadata version 9 nests it in `metadata.yaml`).
pub(crate) fn profiles_to_yaml(profiles: &[QosProfile], version: u32) -> Yaml {
    Yaml::Seq(profiles.iter().map(|p| p.to_yaml(version)).collect())
}

/// The profiles as rosbag2 serialises them into a string (`serialize_rclcpp_qos_vector`): the
/// MCAP channel metadata `offered_qos_profiles`, and the whole field up to metadata version 8.
pub fn profiles_to_string(profiles: &[QosProfile], version: u32) -> String {
    profiles_to_yaml(profiles, version).dump()
}

/// Parse `offered_qos_profiles` from a string (any version) or a YAML sequence (version 9).
pub fn parse_profiles(
    value: &serde_yaml_ng::Value,
    what: &str,
) -> Result<Vec<QosProfile>, BagError> {
    use serde_yaml_ng::Value;
    match value {
        Value::Null => Ok(Vec::new()),
        Value::String(s) => parse_profiles_str(s, what),
        Value::Sequence(items) => items
            .iter()
            .enumerate()
            .map(|(i, item)| parse_one(item, &format!("{what}[{i}]")))
            .collect(),
        other => Err(BagError::metadata(
            what,
            format!("expected a list of QoS profiles, found {}", describe(other)),
        )),
    }
}

/// Parse a serialised profile list (channel metadata, sqlite3 `topics.offered_qos_profiles`).
pub fn parse_profiles_str(text: &str, what: &str) -> Result<Vec<QosProfile>, BagError> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text)
        .map_err(|e| BagError::metadata(what, format!("not valid YAML: {e}")))?;
    if value.is_string() {
        return Err(BagError::metadata(what, "expected a list of QoS profiles"));
    }
    parse_profiles(&value, what)
}

fn describe(v: &serde_yaml_ng::Value) -> &'static str {
    use serde_yaml_ng::Value;
    match v {
        Value::Null => "nothing",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Sequence(_) => "a list",
        Value::Mapping(_) => "a mapping",
        Value::Tagged(_) => "a tagged value",
    }
}

fn parse_one(v: &serde_yaml_ng::Value, what: &str) -> Result<QosProfile, BagError> {
    let field = |name: &str| {
        v.get(name)
            .ok_or_else(|| BagError::metadata(what, format!("QoS profile has no `{name}`")))
    };
    fn policy<T>(
        v: &serde_yaml_ng::Value,
        what: &str,
        name: &str,
        from_int: fn(i64) -> Option<T>,
        from_str: fn(&str) -> Option<T>,
    ) -> Result<T, BagError> {
        let bad = || {
            BagError::metadata(
                what,
                format!("QoS `{name}` has an unknown value {}", yaml_inline(v)),
            )
        };
        if let Some(i) = v.as_i64() {
            from_int(i).ok_or_else(bad)
        } else if let Some(s) = v.as_str() {
            from_str(&s.to_ascii_lowercase()).ok_or_else(bad)
        } else {
            Err(bad())
        }
    }
    let duration = |name: &str| -> Result<QosDuration, BagError> {
        let d = field(name)?;
        let part = |p: &str| {
            d.get(p).and_then(|x| x.as_u64()).ok_or_else(|| {
                BagError::metadata(
                    what,
                    format!("QoS `{name}.{p}` must be a non-negative integer"),
                )
            })
        };
        Ok(QosDuration {
            sec: part("sec")?,
            nsec: part("nsec")?,
        }
        .normalise())
    };
    let depth = field("depth")?
        .as_u64()
        .filter(|d| *d <= u32::MAX as u64)
        .ok_or_else(|| BagError::metadata(what, "QoS `depth` must be a non-negative integer"))?;
    Ok(QosProfile {
        history: policy(
            field("history")?,
            what,
            "history",
            History::from_int,
            History::from_str,
        )?,
        depth: depth as u32,
        reliability: policy(
            field("reliability")?,
            what,
            "reliability",
            Reliability::from_int,
            Reliability::from_str,
        )?,
        durability: policy(
            field("durability")?,
            what,
            "durability",
            Durability::from_int,
            Durability::from_str,
        )?,
        deadline: duration("deadline")?,
        lifespan: duration("lifespan")?,
        liveliness: policy(
            field("liveliness")?,
            what,
            "liveliness",
            Liveliness::from_int,
            Liveliness::from_str,
        )?,
        liveliness_lease_duration: duration("liveliness_lease_duration")?,
        avoid_ros_namespace_conventions: field("avoid_ros_namespace_conventions")?
            .as_bool()
            .ok_or_else(|| {
                BagError::metadata(
                    what,
                    "QoS `avoid_ros_namespace_conventions` must be a boolean",
                )
            })?,
    })
}

fn yaml_inline(v: &serde_yaml_ng::Value) -> String {
    serde_yaml_ng::to_string(v)
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "?".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn v9_string_matches_rosbag2_layout() {
        let s = profiles_to_string(&[QosProfile::default_reliable()], 9);
        assert_eq!(
            s,
            "- history: keep_last\n  depth: 10\n  reliability: reliable\n  durability: volatile\n  \
             deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    \
             nsec: 854775807\n  liveliness: automatic\n  liveliness_lease_duration:\n    sec: 9223372036\n    \
             nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        );
    }

    #[test]
    fn reads_v8_integers_and_v9_strings() {
        // The v8 text is copied from rosbag2's own test bag (rosbag2_tests/resources/cdr_test).
        let v8 = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false";
        let p = parse_profiles_str(v8, "test").unwrap();
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].history, History::Unknown);
        assert_eq!(p[0].reliability, Reliability::Reliable);
        assert_eq!(p[0].durability, Durability::Volatile);
        let all = [
            QosProfile::sensor_data(),
            QosProfile::transient_local(1),
            QosProfile::clock(),
        ];
        for v in [8, 9] {
            let back = parse_profiles_str(&profiles_to_string(&all, v), "test").unwrap();
            assert_eq!(back, all);
        }
    }

    #[test]
    fn bad_policy_is_named() {
        let e = parse_profiles_str("- history: sometimes\n  depth: 1", "topic /x").unwrap_err();
        let s = e.to_string();
        assert!(s.contains("topic /x") && s.contains("history"), "{s}");
    }
}
