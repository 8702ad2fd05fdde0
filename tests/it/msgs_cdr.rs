//! CDR layout against bytes derived by hand from the rules (shared/reference/ros2-jazzy-facts.md,
//! "CDR"): header `00 01 00 00`; alignment counted from after the header; each primitive aligned
//! to its size; strings as uint32 length including the NUL, the bytes, the NUL; sequences as a
//! uint32 count then the elements; fixed arrays without a count. And malformed input: every
//! decoder returns an error, never panics.

use crate::support::mutate::{apply_bytes, byte_edit};
use nosecap::msgs::{
    self, builtin_interfaces::Time, dynamic, geometry_msgs::*, nosecap_msgs::*, std_msgs::Header,
    tf2_msgs::TFMessage, visualization_msgs::*,
};
use proptest::prelude::*;

fn le_u32(v: u32) -> [u8; 4] {
    v.to_le_bytes()
}

fn le_f64(v: f64) -> [u8; 8] {
    v.to_le_bytes()
}

#[test]
fn header_is_sec_nanosec_then_string_with_nul() {
    let h = Header::new(Time { sec: 1, nanosec: 2 }, "ab");
    let expected: Vec<u8> = [
        &[0x00, 0x01, 0x00, 0x00][..],
        &le_u32(1), // sec @0
        &le_u32(2), // nanosec @4
        &le_u32(3), // frame_id length, "ab" + NUL, @8
        b"ab\0",    // @12..15
    ]
    .concat();
    assert_eq!(msgs::encode(&h), expected);
    assert_eq!(msgs::decode::<Header>(&expected).unwrap(), h);
}

#[test]
fn float64_after_a_string_is_padded_to_eight_counted_after_the_header() {
    let p = PoseStamped {
        header: Header::new(Time { sec: 5, nanosec: 6 }, "ab"),
        pose: Pose {
            position: Point::new(1.0, 2.0, 3.0),
            orientation: Quaternion {
                x: 4.0,
                y: 5.0,
                z: 6.0,
                w: 7.0,
            },
        },
    };
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    expected.extend(le_u32(5));
    expected.extend(le_u32(6));
    expected.extend(le_u32(3));
    expected.extend(b"ab\0"); // ends at payload offset 15
    expected.push(0); // one byte of padding: x at payload offset 16, buffer offset 20
    for v in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0] {
        expected.extend(le_f64(v));
    }
    assert_eq!(msgs::encode(&p), expected);
    assert_eq!(msgs::decode::<PoseStamped>(&expected).unwrap(), p);
}

#[test]
fn first_float64_needs_no_padding_after_the_encapsulation_header() {
    // Buffer offset 4 is not a multiple of 8, payload offset 0 is.
    let bytes = msgs::encode(&Point::new(1.5, -2.0, 0.25));
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    for v in [1.5, -2.0, 0.25] {
        expected.extend(le_f64(v));
    }
    assert_eq!(bytes, expected);
}

#[test]
fn sequence_is_a_count_then_elements() {
    let tf = TFMessage {
        transforms: vec![TransformStamped {
            header: Header::new(Time { sec: 7, nanosec: 8 }, "booster"),
            child_frame_id: "nose_cap".into(),
            transform: Transform {
                translation: Vector3::new(1.0, 0.0, -1.0),
                rotation: Quaternion::IDENTITY,
            },
        }],
    };
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    expected.extend(le_u32(1)); // count @0
    expected.extend(le_u32(7)); // sec @4
    expected.extend(le_u32(8)); // nanosec @8
    expected.extend(le_u32(8)); // "booster" + NUL @12
    expected.extend(b"booster\0"); // @16..24
    expected.extend(le_u32(9)); // "nose_cap" + NUL @24
    expected.extend(b"nose_cap\0"); // @28..37
    expected.extend([0, 0, 0]); // pad to 40
    for v in [1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0] {
        expected.extend(le_f64(v));
    }
    assert_eq!(msgs::encode(&tf), expected);
    assert_eq!(msgs::decode::<TFMessage>(&expected).unwrap(), tf);
}

#[test]
fn byte_sequence_count_is_aligned_to_four() {
    let m = MeshFile {
        filename: "m".into(),
        data: vec![1, 2, 3],
    };
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    expected.extend(le_u32(2)); // "m" + NUL @0
    expected.extend(b"m\0"); // @4..6
    expected.extend([0, 0]); // pad to 8
    expected.extend(le_u32(3)); // count @8
    expected.extend([1, 2, 3]); // @12..15
    assert_eq!(msgs::encode(&m), expected);
}

#[test]
fn clearance_status_layout() {
    let s = ClearanceStatus {
        header: Header::default(),
        phase: ClearanceStatus::CONTACT,
        command_id: 9,
        elapsed: 0.5,
        clearance: -0.25,
        min_clearance: -0.5,
        axial_separation: 1.0,
        detail: "x".into(),
    };
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    expected.extend(le_u32(0)); // sec
    expected.extend(le_u32(0)); // nanosec
    expected.extend(le_u32(1)); // empty frame_id: length 1, just the NUL
    expected.push(0); // @12
    expected.push(3); // phase (uint8) @13
    expected.extend([0, 0]); // pad to 16
    expected.extend(le_u32(9)); // command_id @16
    expected.extend([0, 0, 0, 0]); // pad to 24
    for v in [0.5, -0.25, -0.5, 1.0] {
        expected.extend(le_f64(v)); // @24, 32, 40, 48
    }
    expected.extend(le_u32(2)); // detail @56
    expected.extend(b"x\0");
    assert_eq!(msgs::encode(&s), expected);
    assert_eq!(msgs::decode::<ClearanceStatus>(&expected).unwrap(), s);
}

#[test]
fn bool_is_one_byte_and_the_next_float64_realigns() {
    let c = SeparationCommand {
        header: Header::default(),
        id: 4,
        delta_v: 2.0,
        free_flight: true,
        duration: 0.16,
    };
    let bytes = msgs::encode(&c);
    assert_eq!(bytes.len(), 4 + 48);
    assert_eq!(&bytes[4 + 16..4 + 20], &le_u32(4)); // id @16
    assert_eq!(&bytes[4 + 24..4 + 32], &le_f64(2.0)); // delta_v @24
    assert_eq!(bytes[4 + 32], 1); // free_flight @32
    assert_eq!(&bytes[4 + 33..4 + 40], &[0; 7]); // pad
    assert_eq!(&bytes[4 + 40..4 + 48], &le_f64(0.16)); // duration @40
                                                       // A bool byte other than 0 or 1 is refused.
    let mut bad = bytes.clone();
    bad[4 + 32] = 2;
    assert!(msgs::decode::<SeparationCommand>(&bad).is_err());
    assert!(
        dynamic::decode_value(msgs::type_set(), "nosecap_msgs/msg/SeparationCommand", &bad)
            .is_err()
    );
}

#[test]
fn big_endian_payloads_decode_too() {
    let mut bytes = vec![0x00, 0x00, 0x00, 0x00];
    for v in [1.5f64, -2.0, 0.25] {
        bytes.extend(v.to_be_bytes());
    }
    assert_eq!(
        msgs::decode::<Point>(&bytes).unwrap(),
        Point::new(1.5, -2.0, 0.25)
    );
    let v = dynamic::decode_value(msgs::type_set(), "geometry_msgs/msg/Point", &bytes).unwrap();
    assert_eq!(v.field("y").and_then(|y| y.as_f64()), Some(-2.0));
}

#[test]
fn errors_say_what_is_wrong() {
    let e = msgs::decode::<Header>(&[0x00, 0x01, 0x00, 0x00, 1, 0, 0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("Header") && e.contains("7 bytes"), "{e}");
    let e = dynamic::decode_value(
        msgs::type_set(),
        "std_msgs/msg/Header",
        &[
            0x00, 0x01, 0x00, 0x00, 1, 0, 0, 0, 2, 0, 0, 0, 50, 0, 0, 0, b'a',
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("frame_id") && e.contains("more bytes needed"),
        "{e}"
    );
}

#[test]
fn a_huge_sequence_count_fails_fast() {
    let mut bytes = vec![0x00, 0x01, 0x00, 0x00];
    bytes.extend(le_u32(u32::MAX)); // markers: 4 billion, then nothing
    assert!(msgs::decode::<MarkerArray>(&bytes).is_err());
    let e = dynamic::decode_value(
        msgs::type_set(),
        "visualization_msgs/msg/MarkerArray",
        &bytes,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("markers"), "{e}");
}

fn sample_marker_array() -> MarkerArray {
    let marker = Marker {
        header: Header::new(Time { sec: 3, nanosec: 4 }, "booster"),
        ns: "trail".into(),
        id: 1,
        r#type: Marker::LINE_STRIP,
        points: vec![Point::new(1.0, 0.0, 2.0), Point::new(3.0, 0.0, 4.0)],
        colors: vec![Default::default()],
        texture: msgs::sensor_msgs::CompressedImage {
            data: vec![9, 8, 7],
            ..Default::default()
        },
        uv_coordinates: vec![UVCoordinate { u: 0.5, v: 0.25 }],
        text: "t".into(),
        mesh_file: MeshFile {
            filename: "f".into(),
            data: vec![1],
        },
        ..Default::default()
    };
    MarkerArray {
        markers: vec![marker.clone(), marker],
    }
}

#[test]
fn every_truncation_of_a_message_is_an_error() {
    let bytes = msgs::encode(&sample_marker_array());
    for cut in 0..bytes.len() {
        let head = &bytes[..cut];
        assert!(msgs::decode::<MarkerArray>(head).is_err(), "cut at {cut}");
        assert!(
            dynamic::decode_value(msgs::type_set(), "visualization_msgs/msg/MarkerArray", head)
                .is_err(),
            "dynamic, cut at {cut}"
        );
    }
    assert_eq!(
        msgs::decode::<MarkerArray>(&bytes).unwrap(),
        sample_marker_array()
    );
}

/// Decode garbage as every type, statically and dynamically: errors are fine, panics are not.
fn decode_everything(bytes: &[u8]) {
    let _ = msgs::decode::<Header>(bytes);
    let _ = msgs::decode::<PoseStamped>(bytes);
    let _ = msgs::decode::<TFMessage>(bytes);
    let _ = msgs::decode::<MarkerArray>(bytes);
    let _ = msgs::decode::<msgs::rosgraph_msgs::Clock>(bytes);
    let _ = msgs::decode::<BoosterState>(bytes);
    let _ = msgs::decode::<SeparationCommand>(bytes);
    let _ = msgs::decode::<ClearanceStatus>(bytes);
    let _ = msgs::decode::<ContactEvent>(bytes);
    let _ = msgs::decode::<CapState>(bytes);
    for info in msgs::all_type_infos() {
        let _ = dynamic::decode_value(msgs::type_set(), info.name, bytes);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn garbage_never_panics(body in proptest::collection::vec(any::<u8>(), 0..600), le in any::<bool>()) {
        let mut bytes = vec![0x00, if le { 0x01 } else { 0x00 }, 0x00, 0x00];
        bytes.extend(&body);
        decode_everything(&bytes);
        decode_everything(&body);
    }

    #[test]
    fn corrupted_messages_never_panic(
        edits in proptest::collection::vec(byte_edit(), 1..8)
    ) {
        // The encapsulation header stays; the body gets the campaigns' edits.
        let bytes = msgs::encode(&sample_marker_array());
        let mut out = bytes[..4].to_vec();
        out.extend(apply_bytes(bytes[4..].to_vec(), &edits));
        decode_everything(&out);
    }
}
