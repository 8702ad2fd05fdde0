//! The files of config/ that other programs read: the RViz configuration, the Foxglove layout,
//! the launch file and the colcon install list. Each is checked against what the node really
//! publishes (its QoS from `ros::qos`, its frame names from the parameter defaults, its message
//! fields from msg/), and the cameras against the formulas of the viewers' own sources (RViz's
//! `OrbitViewController::updateCamera`, Foxglove's `Renderer#updateCameras`), so a renamed
//! topic or field, a QoS a display could not match, or a camera that no longer faces the pitch
//! plane fails here.

use nosecap::bag::qos::{from_dds, Durability, Reliability};
use std::path::{Path, PathBuf};

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("config")
        .join(name)
}

/// The field names of msg/msg/`ty`.msg.
fn msg_fields(ty: &str) -> Vec<String> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("msg/msg/{ty}.msg"));
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim().to_string())
        .filter(|l| !l.is_empty() && !l.contains('='))
        .filter_map(|l| l.split_whitespace().nth(1).map(str::to_string))
        .collect()
}

/// Whether a reader with (reliability, durability) matches the node's writer `writer`.
fn compatible(reader: (&str, &str), writer: &ros2_client::qos::QosProfile) -> bool {
    let w = from_dds(writer);
    let rel_ok = match reader.0 {
        "Reliable" => w.reliability == Reliability::Reliable,
        "Best Effort" => true,
        _ => false,
    };
    let dur_ok = match reader.1 {
        "Transient Local" => w.durability == Durability::TransientLocal,
        "Volatile" => true,
        _ => false,
    };
    rel_ok && dur_ok
}

#[test]
fn rviz_config_shows_the_nodes_topics_in_the_booster_frame_facing_the_pitch_plane() {
    let text = std::fs::read_to_string(config("nosecap.rviz")).unwrap();
    let doc: serde_yaml_ng::Value = serde_yaml_ng::from_str(&text).unwrap();
    let vm = &doc["Visualization Manager"];
    let params = nosecap::ros::params::NodeParams::default();
    assert_eq!(
        vm["Global Options"]["Fixed Frame"].as_str(),
        Some(params.engine.frames.booster.as_str())
    );
    let displays = vm["Displays"].as_sequence().unwrap();
    let class_of = |c: &str| -> Vec<&serde_yaml_ng::Value> {
        displays
            .iter()
            .filter(|d| d["Class"].as_str() == Some(c))
            .collect()
    };
    assert_eq!(class_of("rviz_default_plugins/TF").len(), 1);
    assert_eq!(
        class_of("rviz_default_plugins/Grid")[0]["Plane"].as_str(),
        Some("XZ")
    );
    // Every topic display: a topic of the node, with a QoS that matches the node's writer.
    let writers = [
        (
            "/markers",
            nosecap::ros::qos::of(&nosecap::engine::topics::MARKERS),
        ),
        (
            "/markers_static",
            nosecap::ros::qos::of(&nosecap::engine::topics::MARKERS_STATIC),
        ),
        (
            "/cap_pose",
            nosecap::ros::qos::of(&nosecap::engine::topics::CAP_POSE),
        ),
    ];
    let mut seen = Vec::new();
    for d in displays.iter().filter(|d| !d["Topic"].is_null()) {
        let t = &d["Topic"];
        let topic = t["Value"].as_str().unwrap();
        let (_, writer) = writers
            .iter()
            .find(|(n, _)| *n == topic)
            .unwrap_or_else(|| panic!("{topic} is not a topic the node publishes"));
        let reader = (
            t["Reliability Policy"].as_str().unwrap(),
            t["Durability Policy"].as_str().unwrap(),
        );
        assert!(
            compatible(reader, writer),
            "{topic}: {reader:?} does not match the node's writer"
        );
        seen.push((d["Class"].as_str().unwrap().to_string(), topic.to_string()));
    }
    seen.sort();
    assert_eq!(
        seen,
        [
            ("rviz_default_plugins/MarkerArray".into(), "/markers".into()),
            (
                "rviz_default_plugins/MarkerArray".into(),
                "/markers_static".into()
            ),
            ("rviz_default_plugins/Pose".into(), "/cap_pose".into()),
        ]
    );
    // The static markers must be transient local (not merely allowed to be): that is what lets
    // an RViz started after a run see the pack.
    let st = displays
        .iter()
        .find(|d| d["Topic"]["Value"].as_str() == Some("/markers_static"))
        .unwrap();
    assert_eq!(
        st["Topic"]["Durability Policy"].as_str(),
        Some("Transient Local")
    );
    // OrbitViewController::updateCamera: the camera sits at focal + distance * (cos yaw cos
    // pitch, sin yaw cos pitch, sin pitch) and looks at the focal point, z up. Facing the pitch
    // plane (x-z) means looking along +y from -y (then x runs to the right).
    let view = &vm["Views"]["Current"];
    assert_eq!(view["Class"].as_str(), Some("rviz_default_plugins/Orbit"));
    let f = |k: &str| view[k].as_f64().unwrap();
    let (yaw, pitch) = (f("Yaw"), f("Pitch"));
    let offset = [
        yaw.cos() * pitch.cos(),
        yaw.sin() * pitch.cos(),
        pitch.sin(),
    ];
    assert!(offset[0].abs() < 1e-9 && offset[2].abs() < 1e-9 && offset[1] < -0.999_999);
    // Screen right = view direction x up = (0, 1, 0) x (0, 0, 1) = +x.
    assert!(f("Distance") > 0.0);
}

#[test]
fn foxglove_layout_panels_read_the_nodes_topics_and_fields() {
    let text = std::fs::read_to_string(config("nosecap.foxglove.json")).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let panels = doc["configById"].as_object().unwrap();
    // Every leaf of the layout tree is a configured panel, and every panel is in the layout.
    fn leaves(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::String(s) => out.push(s.clone()),
            serde_json::Value::Object(o) => {
                leaves(&o["first"], out);
                leaves(&o["second"], out);
            }
            _ => panic!("layout node {v}"),
        }
    }
    let mut ids = Vec::new();
    leaves(&doc["layout"], &mut ids);
    ids.sort();
    let mut configured: Vec<String> = panels.keys().cloned().collect();
    configured.sort();
    assert_eq!(ids, configured);
    let kinds: Vec<&str> = ids.iter().map(|i| i.split('!').next().unwrap()).collect();
    for k in ["3D", "Plot", "StateTransitions", "RawMessages"] {
        assert!(kinds.contains(&k), "no {k} panel");
    }

    // The 3D panel: display frame `booster`, the node's marker and pose topics, and a camera
    // facing the pitch plane. Foxglove places the camera at spherical (distance, phi, theta =
    // -thetaOffset) turned +90 deg about x: (r sin phi sin theta, -r sin phi cos theta,
    // r cos phi) from the target.
    let p3 = &panels["3D!nosecap"];
    let params = nosecap::ros::params::NodeParams::default();
    assert_eq!(
        p3["followTf"].as_str(),
        Some(params.engine.frames.booster.as_str())
    );
    for t in ["/markers", "/markers_static", "/cap_pose"] {
        assert_eq!(p3["topics"][t]["visible"], true, "{t}");
    }
    let cam = &p3["cameraState"];
    let phi = cam["phi"].as_f64().unwrap().to_radians();
    let theta = -cam["thetaOffset"].as_f64().unwrap().to_radians();
    let pos = [phi.sin() * theta.sin(), -phi.sin() * theta.cos(), phi.cos()];
    assert!(pos[0].abs() < 1e-9 && pos[2].abs() < 1e-9 && pos[1] < -0.999_999);

    // Message paths: topic.field with the field in msg/.
    let mut paths = Vec::new();
    for (id, p) in panels {
        if let Some(ps) = p["paths"].as_array() {
            for x in ps {
                paths.push((id.clone(), x["value"].as_str().unwrap().to_string()));
            }
        }
    }
    let fields = |topic: &str| match topic {
        "/clearance_status" => msg_fields("ClearanceStatus"),
        "/contact_event" => msg_fields("ContactEvent"),
        other => panic!("{other} is not a nosecap_msgs topic of the node"),
    };
    for (id, path) in &paths {
        let (topic, field) = path.split_once('.').unwrap();
        assert!(
            fields(topic).iter().any(|f| f == field),
            "{id}: {path}: no field {field}"
        );
    }
    let plotted: Vec<&str> = paths
        .iter()
        .filter(|(id, _)| id.starts_with("Plot!"))
        .map(|(_, p)| p.as_str())
        .collect();
    assert_eq!(
        plotted,
        [
            "/clearance_status.clearance",
            "/clearance_status.min_clearance"
        ]
    );
    assert!(paths
        .iter()
        .any(|(id, p)| id.starts_with("StateTransitions!") && p == "/clearance_status.phase"));
    assert_eq!(
        panels["RawMessages!contact"]["topicPath"].as_str(),
        Some("/contact_event")
    );
}

#[test]
fn colcon_installs_config_with_the_launch_file_rviz_and_foxglove() {
    // cargo-ament-build copies each `install_to_share` entry into share/<package>/ (its
    // `install_files_from_metadata`); `ros2 launch nosecap nosecap.launch.py` walks
    // share/nosecap for the file name and wants exactly one match. .ci/check_install.sh runs
    // the real cargo-ament-build; this checks the manifest side without it.
    let manifest: toml::Value = toml::from_str(
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml")).unwrap(),
    )
    .unwrap();
    let share: Vec<&str> = manifest["package"]["metadata"]["ros"]["install_to_share"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(share, ["config"]);
    for f in [
        "nosecap.launch.py",
        "nosecap.params.yaml",
        "nosecap.rviz",
        "nosecap.foxglove.json",
    ] {
        assert!(config(f).is_file(), "config/{f}");
    }
    let launch = std::fs::read_to_string(config("nosecap.launch.py")).unwrap();
    // The launch file finds its params and RViz files next to itself, installed or not.
    assert!(launch.contains("os.path.join(here, \"nosecap.params.yaml\")"));
    assert!(launch.contains("os.path.join(here, \"nosecap.rviz\")"));
}

/// `nosecap bag view` draws the RViz configuration's view from a bag the node wrote: the
/// replay of the committed run 0464 input (afterbody: CONTACT). The picture must hold RViz's
/// background, the pack in its marker colour (orange) and the contact point (red).
#[test]
fn the_rviz_view_is_drawn_from_the_markers_of_a_run() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_nosecap");
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bags/run0464_afterbody");
    let out = tmp.path().join("out");
    let o = std::process::Command::new(bin)
        .arg("replay")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = tmp.path().join("view.png");
    let o = std::process::Command::new(bin)
        .args(["bag", "view"])
        .arg(&out)
        .arg("-o")
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px: Vec<[u8; 3]> = buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let count = |rgb: [u8; 3]| px.iter().filter(|p| **p == rgb).count();
    assert!(count([48, 48, 48]) > px.len() / 2, "RViz's background");
    // outputs.rs: the pack's colour (1.0, 0.55, 0.0), the contact's (1, 0, 0).
    assert!(count([255, 140, 0]) > 200, "the pack");
    assert!(count([255, 0, 0]) > 50, "the contact point");
}
