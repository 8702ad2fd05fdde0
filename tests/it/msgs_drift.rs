//! The Rust message types cannot drift from their definitions (`msg/msg/*.msg` and
//! `src/msgs/defs/`): every type is filled with a distinct value per primitive field (by a serde
//! deserializer driven by the Rust type itself), encoded with the crate's CDR encoder, and decoded
//! by the dynamic decoder driven by the parsed `.msg`. Names, order, types, array kinds and
//! nesting must all agree for the two trees to be equal and for the bytes to be used exactly.
//!
//! With `NOSECAP_TYPES_JSON=FILE` set, also writes every type's TypeInfo and one filled sample
//! (CDR bytes and expected values) to FILE: the input of `tests/peers/rosbags_hashes.py`, which
//! `peer_rosbags_hashes_and_cdr` runs when the `rosbags` Python library is installed.

use nosecap::msgs::{
    self, builtin_interfaces, diagnostic_msgs, dynamic, geometry_msgs, lifecycle_msgs,
    nosecap_msgs, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs, visualization_msgs, RosMessage,
};
use serde::de::{self, DeserializeSeed, SeqAccess, Visitor};
use std::path::Path;

/// A serde Deserializer that invents a value for whatever the target type asks for: each
/// primitive a new value from a counter (signed ones negative), each sequence two elements.
struct Filler<'a> {
    n: &'a mut u64,
}

#[derive(Debug)]
struct FillError(String);
impl std::fmt::Display for FillError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for FillError {}
impl de::Error for FillError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        FillError(msg.to_string())
    }
}

impl Filler<'_> {
    fn next(&mut self) -> u64 {
        *self.n += 1;
        *self.n
    }
}

struct Elements<'a, 'b> {
    filler: &'b mut Filler<'a>,
    left: usize,
}

impl<'de> SeqAccess<'de> for Elements<'_, '_> {
    type Error = FillError;
    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, FillError> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        seed.deserialize(Filler { n: self.filler.n }).map(Some)
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.left)
    }
}

impl<'de> de::Deserializer<'de> for Filler<'_> {
    type Error = FillError;
    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("self-describing value requested".into()))
    }
    fn deserialize_bool<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_bool(n % 2 == 1)
    }
    fn deserialize_i8<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_i8(-((n % 100) as i8) - 1)
    }
    fn deserialize_i16<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_i16(-((n % 30000) as i16) - 300)
    }
    fn deserialize_i32<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_i32(-(n as i32) * 1000 - 7)
    }
    fn deserialize_i64<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_i64(-(n as i64) * 10_000_000_000 - 11)
    }
    fn deserialize_u8<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_u8((n % 200) as u8 + 50)
    }
    fn deserialize_u16<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_u16((n % 30000) as u16 + 300)
    }
    fn deserialize_u32<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_u32(n as u32 * 1000 + 70_000)
    }
    fn deserialize_u64<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_u64(n * 10_000_000_000 + 13)
    }
    fn deserialize_f32<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_f32(n as f32 + 0.5)
    }
    fn deserialize_f64<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_f64(-(n as f64) - 0.125)
    }
    fn deserialize_char<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("char is not a ROS type".into()))
    }
    fn deserialize_str<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        let n = self.next();
        v.visit_string(format!("s{n}"))
    }
    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, FillError> {
        self.deserialize_str(v)
    }
    fn deserialize_bytes<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("bytes".into()))
    }
    fn deserialize_byte_buf<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("byte_buf".into()))
    }
    fn deserialize_option<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("Option is not a ROS type".into()))
    }
    fn deserialize_unit<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("unit".into()))
    }
    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: V,
    ) -> Result<V::Value, FillError> {
        Err(FillError("unit struct".into()))
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        v: V,
    ) -> Result<V::Value, FillError> {
        v.visit_newtype_struct(self)
    }
    fn deserialize_seq<V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, FillError> {
        v.visit_seq(Elements {
            filler: &mut self,
            left: 2,
        })
    }
    fn deserialize_tuple<V: Visitor<'de>>(
        mut self,
        len: usize,
        v: V,
    ) -> Result<V::Value, FillError> {
        v.visit_seq(Elements {
            filler: &mut self,
            left: len,
        })
    }
    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        len: usize,
        v: V,
    ) -> Result<V::Value, FillError> {
        self.deserialize_tuple(len, v)
    }
    fn deserialize_map<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("map".into()))
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, FillError> {
        self.deserialize_tuple(fields.len(), v)
    }
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, FillError> {
        Err(FillError("enum".into()))
    }
    fn deserialize_identifier<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("identifier".into()))
    }
    fn deserialize_ignored_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, FillError> {
        Err(FillError("ignored".into()))
    }
}

/// A value of `T` with distinct primitive values.
fn filled<T: RosMessage>() -> T {
    let mut n = 0;
    T::deserialize(Filler { n: &mut n }).expect("fillable")
}

/// One type checked against its definition; returns (name, CDR, expected JSON).
fn check<T: RosMessage + PartialEq + std::fmt::Debug>() -> (String, Vec<u8>, serde_json::Value) {
    let name = T::TYPE_NAME;
    let value: T = filled();
    let bytes = msgs::encode(&value);
    // Round trip through the static decoder.
    let back: T = msgs::decode(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(back, value, "{name}: static round trip");
    // The dynamic decoder, driven by the .msg text, sees the same tree.
    let (dynamic_value, used) = dynamic::decode_value_counted(msgs::type_set(), name, &bytes)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(
        used,
        bytes.len() - 4,
        "{name}: bytes used by the .msg layout"
    );
    let expected = serde_json::to_value(&value).unwrap();
    assert_eq!(
        dynamic_value.to_json(),
        expected,
        "{name}: the Rust type and its .msg disagree"
    );
    // And the field names in order (JSON objects above compare unordered).
    let msg_names: Vec<String> = msgs::type_set()
        .get(name)
        .unwrap()
        .fields
        .iter()
        .map(|f| f.name.clone())
        .collect();
    let dyn_names: Vec<String> = match &dynamic_value {
        dynamic::Value::Struct(fields) => fields.iter().map(|(n, _)| n.clone()).collect(),
        other => panic!("{name}: {other:?}"),
    };
    assert_eq!(dyn_names, msg_names, "{name}");
    // The `ros2 topic echo` style YAML reads back (with a YAML parser) as the same values.
    let yaml = dynamic::to_yaml(&dynamic_value);
    let parsed: serde_json::Value =
        serde_yaml_ng::from_str(&yaml).unwrap_or_else(|e| panic!("{name}: {e}\n{yaml}"));
    assert_eq!(parsed, expected, "{name}: YAML\n{yaml}");
    (name.to_string(), bytes, expected)
}

fn check_all() -> Vec<(String, Vec<u8>, serde_json::Value)> {
    vec![
        check::<builtin_interfaces::Time>(),
        check::<builtin_interfaces::Duration>(),
        check::<std_msgs::Header>(),
        check::<std_msgs::ColorRGBA>(),
        check::<geometry_msgs::Point>(),
        check::<geometry_msgs::Vector3>(),
        check::<geometry_msgs::Quaternion>(),
        check::<geometry_msgs::Pose>(),
        check::<geometry_msgs::PoseStamped>(),
        check::<geometry_msgs::Transform>(),
        check::<geometry_msgs::TransformStamped>(),
        check::<sensor_msgs::CompressedImage>(),
        check::<tf2_msgs::TFMessage>(),
        check::<visualization_msgs::UVCoordinate>(),
        check::<visualization_msgs::MeshFile>(),
        check::<visualization_msgs::Marker>(),
        check::<visualization_msgs::MarkerArray>(),
        check::<rosgraph_msgs::Clock>(),
        check::<diagnostic_msgs::KeyValue>(),
        check::<diagnostic_msgs::DiagnosticStatus>(),
        check::<diagnostic_msgs::DiagnosticArray>(),
        check::<lifecycle_msgs::State>(),
        check::<lifecycle_msgs::Transition>(),
        check::<lifecycle_msgs::TransitionDescription>(),
        check::<lifecycle_msgs::TransitionEvent>(),
        check::<nosecap_msgs::BoosterState>(),
        check::<nosecap_msgs::SeparationCommand>(),
        check::<nosecap_msgs::ClearanceStatus>(),
        check::<nosecap_msgs::ContactEvent>(),
        check::<nosecap_msgs::CapState>(),
    ]
}

#[test]
fn every_rust_type_matches_its_msg_definition() {
    let checked = check_all();
    // Every definition has a Rust type checked here.
    let mut names: Vec<&str> = checked.iter().map(|(n, _, _)| n.as_str()).collect();
    names.sort();
    let mut defs: Vec<&str> = msgs::DEFINITIONS.iter().map(|(n, _)| *n).collect();
    defs.sort();
    assert_eq!(names, defs);
}

#[test]
fn nosecap_definitions_are_read_from_msg_dir() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("msg/msg");
    let mut on_disk = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "msg") {
            let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
            let text = std::fs::read_to_string(&path).unwrap();
            let name = format!("nosecap_msgs/msg/{stem}");
            let (_, builtin) = msgs::DEFINITIONS
                .iter()
                .find(|(n, _)| *n == name)
                .unwrap_or_else(|| panic!("{name} on disk but not built in"));
            assert_eq!(*builtin, text, "{name}");
            on_disk.push(name);
        }
    }
    assert_eq!(on_disk.len(), 5, "{on_disk:?}");
    // The standard definitions too: one file each under src/msgs/defs.
    for (name, text) in msgs::DEFINITIONS {
        if name.starts_with("nosecap_msgs/") {
            continue;
        }
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("src/msgs/defs")
            .join(format!("{name}.msg"));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), *text, "{name}");
    }
}

#[test]
fn the_issue_contract_field_names_are_present() {
    // Issue 3 names these fields; more may be added, none renamed.
    let contract: &[(&str, &[&str])] = &[
        (
            "nosecap_msgs/msg/BoosterState",
            &[
                "header",
                "altitude",
                "dynamic_pressure",
                "angle_of_attack",
                "flight_path_angle",
                "pitch_rate",
                "air_density",
                "gravity",
            ],
        ),
        (
            "nosecap_msgs/msg/SeparationCommand",
            &["header", "id", "delta_v", "free_flight", "duration"],
        ),
        (
            "nosecap_msgs/msg/ClearanceStatus",
            &[
                "header",
                "phase",
                "command_id",
                "elapsed",
                "clearance",
                "min_clearance",
                "axial_separation",
                "detail",
            ],
        ),
        (
            "nosecap_msgs/msg/ContactEvent",
            &[
                "header",
                "command_id",
                "elapsed",
                "distance_up_pack",
                "point",
                "relative_speed",
                "point_name",
                "located",
                "pack_feature",
                "normal",
                "normal_velocity",
                "tangential_velocity",
                "effective_mass",
                "impact_energy",
            ],
        ),
        (
            "nosecap_msgs/msg/CapState",
            &["header", "command_id", "elapsed"],
        ),
    ];
    for (name, fields) in contract {
        let def = msgs::type_set().get(name).unwrap();
        let have: Vec<&str> = def.fields.iter().map(|f| f.name.as_str()).collect();
        // In the contract's order (extra fields may sit between).
        let mut it = have.iter();
        for f in *fields {
            assert!(
                it.any(|h| h == f),
                "{name}: `{f}` missing or out of order in {have:?}"
            );
        }
    }
    let status = msgs::type_set()
        .get("nosecap_msgs/msg/ClearanceStatus")
        .unwrap();
    let constants: Vec<(&str, &str)> = status
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c.value.as_str()))
        .collect();
    assert_eq!(
        constants,
        [
            ("IDLE", "0"),
            ("SEPARATING", "1"),
            ("CLEARED", "2"),
            ("CONTACT", "3"),
            ("REJECTED", "4"),
            ("CANCELED", "5")
        ]
    );
    assert_eq!(
        (
            nosecap_msgs::ClearanceStatus::IDLE,
            nosecap_msgs::ClearanceStatus::SEPARATING,
            nosecap_msgs::ClearanceStatus::CLEARED,
            nosecap_msgs::ClearanceStatus::CONTACT,
            nosecap_msgs::ClearanceStatus::REJECTED,
            nosecap_msgs::ClearanceStatus::CANCELED
        ),
        (0, 1, 2, 3, 4, 5)
    );
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Type infos and samples as JSON; written when `NOSECAP_TYPES_JSON` names a file.
fn types_json() -> serde_json::Value {
    let samples: std::collections::BTreeMap<String, (Vec<u8>, serde_json::Value)> = check_all()
        .into_iter()
        .map(|(n, b, v)| (n, (b, v)))
        .collect();
    let types: Vec<serde_json::Value> = msgs::all_type_infos()
        .map(|t| {
            let (cdr, value) = &samples[t.name];
            serde_json::json!({
                "name": t.name,
                "dds_name": t.dds_name,
                "hash": t.hash,
                "schema_text": t.schema_text,
                "sample_cdr_hex": hex(cdr),
                "sample_value": value,
            })
        })
        .collect();
    serde_json::json!({ "types": types })
}

#[test]
fn type_infos_are_written_on_request() {
    let json = types_json();
    assert_eq!(
        json["types"].as_array().unwrap().len(),
        msgs::DEFINITIONS.len()
    );
    if let Ok(path) = std::env::var("NOSECAP_TYPES_JSON") {
        let text = serde_json::to_string_pretty(&json).unwrap();
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("cannot write {path}: {e}"));
    }
}

/// The `rosbags` Python library (PyPI), a ROS 2 bag implementation no one here wrote, computes
/// every type's RIHS01 hash from `msg/` and from our schema text, and decodes and re-encodes our
/// CDR samples. Runs when rosbags is importable; in CI (`CI` set) its absence is a failure.
#[test]
fn peer_rosbags_hashes_and_cdr() {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let available = std::process::Command::new(&python)
        .args(["-c", "import rosbags.typesys"])
        .status()
        .is_ok_and(|s| s.success());
    if !available {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs the rosbags Python library (pip install rosbags)"
        );
        eprintln!("skipped: {python} cannot import rosbags (pip install rosbags)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("types.json");
    std::fs::write(&path, serde_json::to_string(&types_json()).unwrap()).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new(&python)
        .arg(root.join("tests/peers/rosbags_hashes.py"))
        .arg(&path)
        .arg("--msg-dir")
        .arg(root.join("msg/msg"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "rosbags peer failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains(" 0 failed"), "{stdout}");
}
