//! RIHS01 type hashes and the dynamic decoder against values no one here computed.
//!
//! - `peer_rosbag2_*`: bags recorded by ROS 2 itself, committed in ros2/rosbag2 (branch `jazzy`,
//!   commit 64717ee802a29b15acdcecd36f3f8ef286ad18b8) as test resources and copied unchanged to
//!   `tests/data/msgs/`:
//!   `rosbag2_cpp/test/rosbag2_cpp/bags/only_topics.mcap` -> `rosbag2_only_topics.mcap`,
//!   `rosbag2_cpp/test/rosbag2_cpp/bags/topics_and_services.mcap` ->
//!   `rosbag2_topics_and_services.mcap`,
//!   `rosbag2_tests/resources/mcap/bag_with_topics_and_service_events/...mcap` ->
//!   `rosbag2_topics_and_service_events.mcap`.
//!   Each channel carries the `ros2msg` schema rosbag2 wrote and the `topic_type_hash` that
//!   rosidl_generator_type_description generated at build time; the hash computed here from the
//!   schema text must equal it, and every recorded message must decode completely.
//! - `published_jazzy_*`: hashes of the standard types as listed from a ROS 2 Jazzy
//!   installation's generated type descriptions in copper-project/copper-rs,
//!   `components/payloads/cu_ros2_payloads/all_rihs.md` (commit
//!   8d6368251c571b89063916be8385da257b777432); the same values appear in several other
//!   independent projects' tables.

use nosecap::msgs::{self, dynamic};
use std::path::Path;

fn fixture(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/msgs")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

struct Checked {
    hashes: usize,
    messages: usize,
    skipped_services: usize,
}

/// Check every channel's schema hash and decode every message of `bag`.
fn check_rosbag2_bag(name: &str) -> Checked {
    let bytes = fixture(name);
    let summary = mcap::read::Summary::read(&bytes)
        .expect("readable MCAP")
        .expect("with a summary");
    let mut checked = Checked {
        hashes: 0,
        messages: 0,
        skipped_services: 0,
    };
    let mut sets = std::collections::BTreeMap::new();
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().expect("schema");
        assert_eq!(schema.encoding, "ros2msg", "{}", channel.topic);
        let text = std::str::from_utf8(&schema.data).expect("UTF-8 schema");
        if schema.name.contains("/srv/") {
            // Service events: rosbag2 stored the bare .srv text; not a message definition.
            let e = dynamic::TypeSet::from_schema(&schema.name, text).unwrap_err();
            assert!(e.to_string().contains("not a message type"), "{e}");
            checked.skipped_services += 1;
            continue;
        }
        let (set, root) = dynamic::TypeSet::from_schema(&schema.name, text)
            .unwrap_or_else(|e| panic!("{name} {}: {e}", channel.topic));
        // Rebuilding the schema from its parts gives rosbag2's text back, byte for byte: the
        // form TypeInfo::schema_text uses for nosecap's own bags.
        assert_eq!(
            set.schema_text(&root).unwrap(),
            text,
            "{name}: {} schema",
            channel.topic
        );
        if let Some(expected) = channel.metadata.get("topic_type_hash") {
            if !expected.is_empty() {
                let got = dynamic::rihs01(&set, &root).unwrap();
                assert_eq!(
                    &got, expected,
                    "{name}: {} ({})",
                    channel.topic, schema.name
                );
                checked.hashes += 1;
            }
        }
        sets.insert(channel.id, (set, root));
    }
    for message in mcap::MessageStream::new(&bytes).expect("messages") {
        let message = message.expect("message");
        let Some((set, root)) = sets.get(&message.channel.id) else {
            continue;
        };
        let (value, used) = dynamic::decode_value_counted(set, root, &message.data)
            .unwrap_or_else(|e| panic!("{name} {}: {e}", message.channel.topic));
        // Everything but the final alignment padding (< 4 bytes) is consumed.
        let payload = message.data.len() - 4;
        assert!(
            used <= payload && payload - used < 4,
            "{name} {}: used {used} of {payload} bytes",
            message.channel.topic
        );
        assert!(matches!(value, dynamic::Value::Struct(_)));
        checked.messages += 1;
    }
    eprintln!(
        "{name}: {} hashes, {} messages, {} service channels",
        checked.hashes, checked.messages, checked.skipped_services
    );
    checked
}

#[test]
fn peer_rosbag2_embedded_builtin_definitions_equal_ours() {
    // The Time definition rosbag2 embedded (from a ROS 2 installation) is our
    // src/msgs/defs/builtin_interfaces/msg/Time.msg, byte for byte.
    let bytes = fixture("rosbag2_only_topics.mcap");
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let log = summary
        .channels
        .values()
        .find(|c| {
            c.schema
                .as_ref()
                .is_some_and(|s| s.name == "rcl_interfaces/msg/Log")
        })
        .expect("a rosout channel");
    let text = std::str::from_utf8(&log.schema.as_ref().unwrap().data).unwrap();
    let (set, _) = dynamic::TypeSet::from_schema("rcl_interfaces/msg/Log", text).unwrap();
    let theirs = &set.get("builtin_interfaces/msg/Time").unwrap().text;
    let (_, ours) = msgs::DEFINITIONS
        .iter()
        .find(|(n, _)| *n == "builtin_interfaces/msg/Time")
        .unwrap();
    assert_eq!(theirs, ours);
}

#[test]
fn peer_rosbag2_only_topics_hashes_and_messages() {
    // rcl_interfaces/msg/Log (rosout) and rcl_interfaces/msg/ParameterEvent: nested sequences of
    // structures with strings, bools, byte/int/double/string arrays.
    let c = check_rosbag2_bag("rosbag2_only_topics.mcap");
    assert!(c.hashes >= 2, "{} hashes", c.hashes);
    assert!(c.messages >= 7, "{} messages", c.messages);
}

#[test]
fn peer_rosbag2_topics_and_services_hashes_and_messages() {
    // rcl_interfaces and rosbag2_interfaces/msg/WriteSplitEvent; the service event channel
    // (example_interfaces/srv/AddTwoInts_Event) is refused with a clear error.
    let c = check_rosbag2_bag("rosbag2_topics_and_services.mcap");
    assert!(c.hashes >= 3, "{} hashes", c.hashes);
    assert!(c.messages >= 1, "{} messages", c.messages);
    assert_eq!(c.skipped_services, 2);
}

#[test]
fn peer_rosbag2_service_events_hashes_and_messages() {
    // test_msgs/msg/Strings: bounded strings, string defaults and constants.
    let c = check_rosbag2_bag("rosbag2_topics_and_service_events.mcap");
    assert!(c.hashes >= 1, "{} hashes", c.hashes);
    assert!(c.messages >= 2, "{} messages", c.messages);
    assert_eq!(c.skipped_services, 2);
}

#[test]
fn published_jazzy_hashes_of_the_standard_types() {
    let expected = [
        (
            "builtin_interfaces/msg/Time",
            "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
        ),
        (
            "builtin_interfaces/msg/Duration",
            "RIHS01_e8d009f659816f758b75334ee1a9ca5b5c0b859843261f14c7f937349599d93b",
        ),
        (
            "std_msgs/msg/Header",
            "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
        ),
        (
            "std_msgs/msg/ColorRGBA",
            "RIHS01_77a7a5b9ae477306097665106e0413ba74440245b1f3d0c6d6405fe5c7813fe8",
        ),
        (
            "geometry_msgs/msg/Point",
            "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
        ),
        (
            "geometry_msgs/msg/Vector3",
            "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d",
        ),
        (
            "geometry_msgs/msg/Quaternion",
            "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
        ),
        (
            "geometry_msgs/msg/Pose",
            "RIHS01_d501954e9476cea2996984e812054b68026ae0bfae789d9a10b23daf35cc90fa",
        ),
        (
            "geometry_msgs/msg/PoseStamped",
            "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
        ),
        (
            "geometry_msgs/msg/Transform",
            "RIHS01_beb83fbe698636351461f6f35d1abb20010c43d55374d81bd041f1ba2581fddc",
        ),
        (
            "geometry_msgs/msg/TransformStamped",
            "RIHS01_0a241f87d04668d94099cbb5ba11691d5ad32c2f29682e4eb5653424bd275206",
        ),
        (
            "sensor_msgs/msg/CompressedImage",
            "RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
        ),
        (
            "tf2_msgs/msg/TFMessage",
            "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
        ),
        (
            "visualization_msgs/msg/UVCoordinate",
            "RIHS01_f27f7ed21fe360c6066944f856b801a0c0d1e94e815b6886444b42d90b196a26",
        ),
        (
            "visualization_msgs/msg/MeshFile",
            "RIHS01_7710ece15a148fb7c9b546364cfb215bb06098087bd6394fe5b73a493508f8c4",
        ),
        (
            "visualization_msgs/msg/Marker",
            "RIHS01_45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0",
        ),
        (
            "visualization_msgs/msg/MarkerArray",
            "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf",
        ),
        (
            "rosgraph_msgs/msg/Clock",
            "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
        ),
    ];
    for (name, hash) in expected {
        let info = msgs::type_info(name).unwrap_or_else(|| panic!("{name} not registered"));
        assert_eq!(info.hash, hash, "{name}");
    }
    // Every standard type is covered (diagnostic_msgs and lifecycle_msgs by the rosidl golden
    // below).
    let standard = msgs::DEFINITIONS
        .iter()
        .filter(|(n, _)| {
            !n.starts_with("nosecap_msgs/")
                && !n.starts_with("diagnostic_msgs/")
                && !n.starts_with("lifecycle_msgs/")
        })
        .count();
    assert_eq!(standard, expected.len());
}

#[test]
fn hash_ignores_comments_constants_and_defaults_but_not_names_or_types() {
    let hash = |text: &str| {
        let mut set = dynamic::TypeSet::new();
        set.add_msg("pkg/msg/T", text).unwrap();
        dynamic::rihs01(&set, "pkg/msg/T").unwrap()
    };
    let base = hash("float64 x\nuint8 y\n");
    assert_eq!(base, hash("# c\nuint8 K=3\nfloat64 x 1.5 # d\nuint8 y 2\n"));
    assert_ne!(base, hash("float64 x\nuint8 z\n"));
    assert_ne!(base, hash("float64 x\nint8 y\n"));
    assert_ne!(base, hash("uint8 y\nfloat64 x\n"));
    assert_ne!(base, hash("float64 x\nuint8[2] y\n"));
}

/// Every message and service type nosecap registers (its own, the standard ones it publishes,
/// and those of the endpoints ros2-client creates: rosout, parameter events and services, ROS
/// discovery, type description) against `tests/data/jazzy_type_hashes.json`: the hashes that
/// ROS 2 Jazzy's rosidl_generator_type_description (ros2/rosidl, branch `jazzy`) computes from
/// the same definition files (`tests/data/jazzy_type_hashes.py` made the file). Services are
/// hashed as rosidl describes them (request, response and event messages).
#[test]
fn rosidl_jazzy_hashes_of_every_registered_type_and_service() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/jazzy_type_hashes.json");
    let golden_json: std::collections::BTreeMap<String, serde_json::Value> =
        serde_json::from_slice(&std::fs::read(&path).expect("golden")).expect("json");
    // Actions also have `<name> parts`: the hashes of their services and messages.
    let golden: std::collections::BTreeMap<String, String> = golden_json
        .iter()
        .filter_map(|(k, v)| v.as_str().map(|h| (k.clone(), h.to_string())))
        .collect();
    let mut checked = 0;
    for info in msgs::every_type_info() {
        assert_eq!(Some(&info.hash), golden.get(info.name), "{}", info.name);
        assert_eq!(
            msgs::type_hash_of_dds_name(&info.dds_name),
            Some(info.hash.as_str())
        );
        checked += 1;
    }
    for info in msgs::all_service_infos() {
        assert_eq!(Some(&info.hash), golden.get(info.name), "{}", info.name);
        for dds in [&info.request_dds_name, &info.response_dds_name] {
            assert_eq!(msgs::type_hash_of_dds_name(dds), Some(info.hash.as_str()));
        }
        checked += 1;
    }
    let mut actions = 0;
    for info in msgs::all_action_infos() {
        assert_eq!(Some(&info.hash), golden.get(info.name), "{}", info.name);
        let parts = &golden_json[&format!("{} parts", info.name)];
        for (suffix, got) in [
            ("_SendGoal", &info.send_goal_hash),
            ("_GetResult", &info.get_result_hash),
            ("_FeedbackMessage", &info.feedback_message_hash),
            ("_Goal", &info.goal_hash),
            ("_Result", &info.result_hash),
            ("_Feedback", &info.feedback_hash),
        ] {
            assert_eq!(
                parts[suffix].as_str(),
                Some(got.as_str()),
                "{}{suffix}",
                info.name
            );
        }
        // The DDS types of the action's topics carry them as the rmws announce them.
        for (dds, want) in [
            (
                "nosecap_msgs::action::dds_::Separate_SendGoal_Request_",
                &info.send_goal_hash,
            ),
            (
                "nosecap_msgs::action::dds_::Separate_GetResult_Response_",
                &info.get_result_hash,
            ),
            (
                "nosecap_msgs::action::dds_::Separate_FeedbackMessage_",
                &info.feedback_message_hash,
            ),
        ] {
            assert_eq!(
                msgs::type_hash_of_dds_name(dds),
                Some(want.as_str()),
                "{dds}"
            );
        }
        // The action's entry and its `parts` entry.
        checked += 2;
        actions += 1;
    }
    assert_eq!(actions, 1);
    assert_eq!(
        checked,
        golden_json.len(),
        "every golden entry is a registered type"
    );
    assert_eq!(
        msgs::service_info("rcl_interfaces/srv/GetParameters")
            .unwrap()
            .request_dds_name,
        "rcl_interfaces::srv::dds_::GetParameters_Request_"
    );
}
