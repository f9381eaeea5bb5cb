//! The shore_link node under LockStep against a real mosquitto: the judges' course becomes
//! `mission/briefing`, `mission/report` reaches the judges, the heartbeat follows the topics.

mod common;

use common::{Broker, briefing, init_tracing, wait};
use robotx_bus::LockStep;
use robotx_bus::testing::Script;
use robotx_msgs::{Briefing, NavState, Pose2, Stamp, TaskId, TaskReport, ThrustCommand, ThrustSource, topic};
use robotx_robocommand::{Judges, JudgesConfig, Link, LinkConfig, ShoreLinkNode, convert, proto};
use std::sync::{Arc, Mutex};
use std::time::Duration;

#[test]
fn the_node_carries_the_briefing_in_and_reports_and_state_out() {
    init_tracing();
    let b = Broker::start();
    let j = Judges::connect(JudgesConfig::new("127.0.0.1", b.port)).unwrap();
    let link = Link::connect(LinkConfig::new("127.0.0.1", b.port, "aus")).unwrap();
    assert!(wait(Duration::from_secs(10), || link.stats().session.connected && j.session_stats().connected));
    let sent = briefing();
    j.publish_course(&convert::course_from_briefing(&sent).unwrap());

    let mut ls = LockStep::new();
    ls.add(ShoreLinkNode::new(link.handle(), "wamv", proto::VehicleType::Usv)).unwrap();
    let origin = sent.origin;
    ls.add(Script::<topic::NavState>::new("nav", Duration::from_millis(100), move |now| {
        Some(NavState {
            stamp: now,
            origin,
            pose: Pose2 { x: 10.0, y: 20.0, yaw: 0.0 },
            vx: 1.0,
            valid: true,
            ..Default::default()
        })
    }))
    .unwrap();
    ls.add(Script::<topic::Thrust>::new("estop_chain", Duration::from_millis(100), |now| {
        Some(ThrustCommand::zero(now, ThrustSource::Auto))
    }))
    .unwrap();
    let mut once = true;
    ls.add(Script::<topic::TaskReport>::new("mission", Duration::from_millis(500), move |now| {
        (std::mem::take(&mut once)).then(|| TaskReport {
            stamp: now,
            task: TaskId::Docking,
            bay: 2,
            confidence: 0.7,
            ..Default::default()
        })
    }))
    .unwrap();
    let got: Arc<Mutex<Vec<Briefing>>> = Arc::default();
    let g = got.clone();
    ls.tap::<topic::Briefing>(move |_, m| g.lock().unwrap().push(*m)).unwrap();

    // Simulated time advances 100 ms per 20 ms of wall time, so the MQTT side keeps up.
    let ok = wait(Duration::from_secs(20), || {
        ls.run_for(Duration::from_millis(100));
        std::thread::sleep(Duration::from_millis(20));
        let v = j.view();
        !got.lock().unwrap().is_empty()
            && v.task_reports.len() == 1
            && v.heartbeats.iter().any(|h| h.heartbeat.state == proto::VehicleState::Auto as i32)
    });
    let v = j.view();
    assert!(ok, "briefings {}, judges {:?}", got.lock().unwrap().len(), v.counts);
    let b0 = got.lock().unwrap()[0];
    assert_eq!(b0.course, sent.course);
    assert_eq!(b0.tasks.len(), 5);
    assert!(b0.stamp > Stamp::ZERO, "stamped on the run's clock");
    let r = &v.task_reports[0].report;
    assert!(matches!(r.body, Some(proto::task_report::Body::Docking(proto::DockingReport { bay: 2, .. }))), "{r:?}");
    let hb = v.heartbeats.iter().rev().find(|h| h.heartbeat.state == proto::VehicleState::Auto as i32).unwrap();
    let (lat, lon) = origin.to_geodetic(10.0, 20.0);
    assert_eq!((hb.heartbeat.latitude, hb.heartbeat.longitude, hb.heartbeat.speed_mps), (lat, lon, 1.0));
    // Republished every simulated second.
    let n = got.lock().unwrap().len();
    ls.run_for(Duration::from_secs(3));
    assert!(got.lock().unwrap().len() >= n + 2, "{} then {}", n, got.lock().unwrap().len());
}
