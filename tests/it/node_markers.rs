//! The node's markers over DDS, as RViz receives them: each run's first `markers` array starts
//! with a `DELETEALL` (so a CONTACT point does not outlive its run), the contact is marked at
//! the located point the `ContactEvent` names, and a subscriber that joins after the runs still
//! gets the pack and the cap's mated outline on the transient-local `markers_static`.

use crate::support::dds::*;
use crate::support::fixtures::{run0464_booster, run0464_command};
use nosecap::model::Vehicle;
use nosecap::msgs::nosecap_msgs::{ClearanceStatus, ContactEvent};
use nosecap::msgs::outputs;
use nosecap::msgs::visualization_msgs::{Marker, MarkerArray};
use ros2_client::qos::Durability;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

fn is_final(s: &ClearanceStatus) -> bool {
    matches!(s.phase, ClearanceStatus::CLEARED | ClearanceStatus::CONTACT)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn each_run_starts_with_deleteall_and_a_late_subscriber_gets_the_pack() {
    let mut rig = Rig::start(&["--ros-args", "-p", "time_scale:=0.0"], "marker_tester");
    let domain = rig.domain;
    let io = rig.io().await;
    let markers = rig
        .peer
        .subscription::<MarkerArray>("/markers", reliable(1000, Durability::Volatile));
    rig.peer.wait_publisher(&markers, "markers").await;
    let contacts = rig.contacts().await;
    send_booster(&io.booster, &run0464_booster()).await;
    // Afterbody present: CONTACT; then the sled: CLEARED.
    for (id, free_flight) in [(41, false), (42, true)] {
        io.commands
            .publish(run0464_command(id, free_flight))
            .unwrap();
        collect_until(&io.status, T, |s| {
            s.iter().any(|m| m.command_id == id && is_final(m))
        })
        .await;
    }
    let contact: Vec<ContactEvent> = collect_until(&contacts, T, |c| !c.is_empty()).await;
    assert_eq!(contact[0].command_id, 41);
    // Every array of both runs, in order: the last of run 42 carries its final trail.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mut arrays = Vec::new();
    while let Ok(Some((m, _))) = markers.take() {
        arrays.push(m);
    }
    assert!(arrays.len() > 40, "{} arrays", arrays.len());
    let starts: Vec<usize> = arrays
        .iter()
        .enumerate()
        .filter(|(_, a)| a.markers.iter().any(|m| m.action == Marker::DELETEALL))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(starts.len(), 2, "one DELETEALL per run: {starts:?}");
    assert_eq!(
        starts[0], 0,
        "the first array of the first run clears the display"
    );
    for &i in &starts {
        // First in its array, so the markers after it are the new run's.
        assert_eq!(arrays[i].markers[0].action, Marker::DELETEALL);
        assert!(arrays[i].markers[1..]
            .iter()
            .all(|m| m.action == Marker::ADD));
    }
    let contact_marker = |a: &MarkerArray| {
        a.markers
            .iter()
            .find(|m| m.ns == outputs::MARKER_NS_CONTACT)
            .cloned()
    };
    // Run 41: the contact is drawn from the step it happens on, at the located point.
    let run41 = &arrays[starts[0]..starts[1]];
    let first = run41
        .iter()
        .position(|a| contact_marker(a).is_some())
        .expect("a contact marker in run 41");
    assert!(run41[first..].iter().all(|a| contact_marker(a).is_some()));
    let m = contact_marker(run41.last().unwrap()).unwrap();
    assert_eq!(m.pose.position, contact[0].point);
    assert_eq!(m.header.frame_id, contact[0].header.frame_id);
    // Run 42 (cleared) shows no contact: the DELETEALL removed run 41's.
    assert!(arrays[starts[1]..]
        .iter()
        .all(|a| contact_marker(a).is_none()));

    // A subscriber joining after both runs, as an RViz opened late: markers_static, transient
    // local, still has the pack and the cap's mated outline.
    let mut late = Peer::new(domain, "late_rviz");
    let st = late
        .subscription::<MarkerArray>("/markers_static", reliable(1, Durability::TransientLocal));
    let got = collect_until(&st, T, |a| !a.is_empty()).await;
    let a = &got[0];
    let pack = a
        .markers
        .iter()
        .find(|m| m.ns == outputs::MARKER_NS_PACK)
        .expect("the pack");
    assert_eq!(pack.header.frame_id, "booster");
    assert_eq!(pack.r#type, Marker::LINE_STRIP);
    // The vehicle's pack outline, closed, in the booster frame (z = -z1); both sides along
    // DIST's side (at its angle to the axis), symmetric about the booster axis.
    let v = Vehicle::srb_nose_cap();
    let e = &v.data.envelope;
    let outline = v.envelope.outline().vertices();
    let n = outline.len();
    assert_eq!(pack.points.len(), n + 1);
    assert_eq!(pack.points[0], pack.points[n]);
    for (p, q) in pack.points.iter().zip(outline) {
        assert_eq!((p.x, p.z), (q.x, -q.y));
    }
    let sides = pack
        .points
        .windows(2)
        .filter(|w| {
            let angle = (w[1].z - w[0].z).abs().atan2((w[1].x - w[0].x).abs());
            (angle - e.side_angle_rad).abs() < 1e-9
        })
        .count();
    assert_eq!(sides, 2);
    let z_sum: f64 = pack.points[..n].iter().map(|p| p.z).sum();
    assert!(z_sum.abs() < 1e-12);
    let cap = a
        .markers
        .iter()
        .find(|m| m.ns == outputs::MARKER_NS_CAP_MATED)
        .expect("the cap at its mated position");
    assert_eq!(cap.header.frame_id, "booster");
    // The vehicle's cap outline, closed: its nose one body length ahead of the base plane.
    assert_eq!(cap.points.len(), v.cap.vertices().len() + 1);
    let nose = cap.points.iter().map(|p| p.x).fold(f64::MIN, f64::max);
    let g = &v.data.geometry;
    assert!((nose + g.base_offset_m - g.length_m).abs() < 1e-9, "{nose}");
    rig.stop().await;
}
