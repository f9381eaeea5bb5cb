//! The conversions: a realistic briefing through the course message and back, malformed inputs
//! refused with a reason.

mod common;

use prost::Message;
use robotx_msgs::{Briefing, NavState, Pose2, TaskId, TaskReport, TaskState, TaskStatus, ThrustSource};
use robotx_robocommand::VehicleStatus;
use robotx_robocommand::convert::{self, ConvertError};
use robotx_robocommand::proto;

/// Equal, coordinates within 1 um (the ENU -> lat/lng -> ENU round trip is exact up to
/// floating-point rounding), everything else exactly.
fn assert_same(a: &Briefing, b: &Briefing) {
    let pts = |x: &[robotx_msgs::Point2], y: &[robotx_msgs::Point2], what: &str| {
        assert_eq!(x.len(), y.len(), "{what}");
        for (p, q) in x.iter().zip(y) {
            assert!((p.x - q.x).abs() < 1e-6 && (p.y - q.y).abs() < 1e-6, "{what}: {p:?} vs {q:?}");
        }
    };
    pts(a.boundary.as_slice(), b.boundary.as_slice(), "boundary");
    pts(a.entry_area.corners.as_slice(), b.entry_area.corners.as_slice(), "entry_area");
    pts(a.exit_area.corners.as_slice(), b.exit_area.corners.as_slice(), "exit_area");
    assert_eq!(a.tasks.len(), b.tasks.len());
    for (s, t) in a.tasks.iter().zip(b.tasks.iter()) {
        assert_eq!((s.task, s.time_limit_s), (t.task, t.time_limit_s));
        pts(s.area.corners.as_slice(), t.area.corners.as_slice(), "task area");
    }
    // Everything else bit for bit: copy the points over and compare whole.
    let mut b2 = *b;
    b2.boundary = a.boundary;
    b2.entry_area = a.entry_area;
    b2.exit_area = a.exit_area;
    b2.tasks = a.tasks;
    assert_eq!(*a, b2);
}

#[test]
fn a_briefing_survives_the_course_message_and_its_bytes() {
    let b = common::briefing();
    let c = convert::course_from_briefing(&b).unwrap();
    assert_eq!(c.boundary.len(), 13, "closed: first corner repeated");
    assert_eq!(c.boundary[0], c.boundary[12]);
    let bytes = c.encode_to_vec();
    let back = convert::briefing_from_course(&convert::decode("RxCourse", &bytes).unwrap()).unwrap();
    assert_same(&b, &back);
    // An open boundary is taken as well.
    let mut open = c.clone();
    open.boundary.pop();
    assert_same(&b, &convert::briefing_from_course(&open).unwrap());
}

#[test]
fn malformed_courses_are_refused_with_the_field() {
    let good = convert::course_from_briefing(&common::briefing()).unwrap();
    let refuse = |c: &proto::RxCourse| convert::briefing_from_course(c).unwrap_err();

    assert!(matches!(
        convert::decode::<proto::RxCourse>("RxCourse", b"\x0a\xff\x01x"),
        Err(ConvertError::Decode { .. })
    ));
    let mut c = good.clone();
    c.boundary = (0..18).map(|k| proto::LatLng { latitude: -33.7 - f64::from(k) * 1e-4, longitude: 150.7 }).collect();
    assert!(matches!(refuse(&c), ConvertError::TooMany { count: 18, max: 16, .. }), "{}", refuse(&c));
    let mut c = good.clone();
    c.boundary[3].latitude = f64::NAN;
    let e = refuse(&c);
    assert!(matches!(e, ConvertError::NotFinite { ref field, .. } if field == "boundary[3].latitude"), "{e}");
    let mut c = good.clone();
    c.boundary[1].longitude = 200.0;
    assert!(matches!(refuse(&c), ConvertError::OutOfRange { .. }));
    let mut c = good.clone();
    c.boundary.truncate(2);
    assert!(matches!(refuse(&c), ConvertError::TooFewCorners { .. }));
    let mut c = good.clone();
    c.gate_left = 42;
    let e = refuse(&c);
    assert_eq!(e.to_string(), "gate_left: unknown Colour value 42");
    let mut c = good.clone();
    c.tasks[2].task = -1;
    assert!(matches!(refuse(&c), ConvertError::UnknownEnum { kind: "Task", .. }));
    let mut c = good.clone();
    c.tasks[0].area.as_mut().unwrap().corners = vec![proto::LatLng { latitude: -33.7, longitude: 150.7 }; 9];
    assert!(matches!(refuse(&c), ConvertError::TooMany { max: 8, .. }));
    let mut c = good.clone();
    c.course_id = "x".repeat(40);
    assert!(matches!(refuse(&c), ConvertError::Invalid { .. }));
    let mut c = good.clone();
    c.sent_at = Some(proto::Timestamp { seconds: 1, nanos: -5 });
    assert!(matches!(refuse(&c), ConvertError::Invalid { .. }));
    let mut c = good.clone();
    c.sent_at = Some(proto::Timestamp { seconds: i64::MAX, nanos: 0 });
    assert!(matches!(refuse(&c), ConvertError::Invalid { .. }));
    let mut c = good.clone();
    c.pinger_frequency_hz = f64::INFINITY;
    assert!(matches!(refuse(&c), ConvertError::NotFinite { .. }));
    let mut c = good;
    c.tasks = vec![c.tasks[0].clone(); 6];
    assert!(matches!(refuse(&c), ConvertError::TooMany { max: 5, .. }));
    // A briefing with NaN is refused on the way out too.
    let mut b = common::briefing();
    b.dock_dwell_s = f64::NAN;
    assert!(convert::course_from_briefing(&b).is_err());
}

#[test]
fn task_reports_convert_out_and_back() {
    let o = common::briefing().origin;
    let (lat, lon) = o.to_geodetic(70.0, 66.0);
    let reports = [
        TaskReport { task: TaskId::Navigation, confidence: 1.0, ..Default::default() },
        TaskReport {
            task: TaskId::Acoustic,
            position: robotx_msgs::Point2 { x: 70.0, y: 66.0 },
            lat_deg: lat,
            lon_deg: lon,
            colour: robotx_msgs::Colour::Yellow,
            confidence: 0.75,
            text: robotx_msgs::FixedStr::truncated("closest buoy yellow"),
            ..Default::default()
        },
        TaskReport {
            task: TaskId::Docking,
            shape: robotx_msgs::Shape::Circle,
            bay: 1,
            confidence: 0.5,
            ..Default::default()
        },
        TaskReport {
            task: TaskId::LightBuoy,
            sequence: [robotx_msgs::Colour::Red, robotx_msgs::Colour::Green, robotx_msgs::Colour::Blue],
            confidence: 0.9,
            ..Default::default()
        },
        TaskReport { task: TaskId::Obstacles, ..Default::default() },
    ];
    for r in reports {
        let p = convert::task_report_to_proto(&r).unwrap();
        let back =
            convert::task_report_from_proto(&proto::TaskReport::decode(&*p.encode_to_vec()).unwrap(), &o).unwrap();
        assert_eq!(back.task, r.task);
        assert_eq!(
            (back.colour, back.shape, back.sequence, back.confidence, back.text),
            (r.colour, r.shape, r.sequence, r.confidence, r.text)
        );
        if r.task == TaskId::Docking {
            assert_eq!(back.bay, r.bay);
        }
        if r.task == TaskId::Acoustic {
            assert!((back.position.x - 70.0).abs() < 1e-6 && (back.position.y - 66.0).abs() < 1e-6);
        }
    }
    assert!(matches!(convert::task_report_to_proto(&TaskReport::default()), Err(ConvertError::Missing { .. })));
    let nan = TaskReport { task: TaskId::Acoustic, lat_deg: f64::NAN, ..Default::default() };
    assert!(matches!(convert::task_report_to_proto(&nan), Err(ConvertError::NotFinite { .. })));
    assert!(matches!(
        convert::task_report_from_proto(&proto::TaskReport::default(), &o),
        Err(ConvertError::Missing { .. })
    ));
    let two = proto::TaskReport {
        body: Some(proto::task_report::Body::LightBuoy(proto::LightBuoyReport { sequence: vec![1, 2] })),
        ..Default::default()
    };
    assert!(matches!(convert::task_report_from_proto(&two, &o), Err(ConvertError::Invalid { .. })));
}

#[test]
fn the_heartbeat_says_what_the_topics_say() {
    let o = common::briefing().origin;
    let mut s = VehicleStatus::new(proto::VehicleType::Usv);
    assert_eq!(s.heartbeat().unwrap().state, proto::VehicleState::Killed as i32, "nothing heard: killed");
    s.thrust_source = Some(ThrustSource::Auto);
    assert_eq!(s.heartbeat().unwrap().state, proto::VehicleState::Auto as i32);
    s.thrust_source = Some(ThrustSource::Manual);
    assert_eq!(s.heartbeat().unwrap().state, proto::VehicleState::Manual as i32);
    s.estop_engaged = true;
    assert_eq!(s.heartbeat().unwrap().state, proto::VehicleState::Killed as i32);
    s.estop_engaged = false;
    s.thrust_source = Some(ThrustSource::EStop);
    assert_eq!(s.heartbeat().unwrap().state, proto::VehicleState::Killed as i32);
    s.nav = Some(NavState {
        origin: o,
        pose: Pose2 { x: 100.0, y: 50.0, yaw: 0.0 },
        vx: 3.0,
        vy: 4.0,
        valid: true,
        ..Default::default()
    });
    let hb = s.heartbeat().unwrap();
    let (lat, lon) = o.to_geodetic(100.0, 50.0);
    assert_eq!((hb.latitude, hb.longitude, hb.speed_mps, hb.heading_deg), (lat, lon, 5.0, 90.0));
    // Attempts follow mission/status.
    let st = |task, state| TaskStatus { task, state, ..Default::default() };
    s.on_task_status(&st(TaskId::Docking, TaskState::Active));
    assert_eq!(s.heartbeat().unwrap().current_task, proto::Task::Docking as i32);
    s.on_task_status(&st(TaskId::None, TaskState::Active));
    s.on_task_status(&st(TaskId::Navigation, TaskState::Done));
    assert_eq!(s.heartbeat().unwrap().current_task, proto::Task::Docking as i32);
    s.on_task_status(&st(TaskId::Docking, TaskState::Failed));
    assert_eq!(s.heartbeat().unwrap().current_task, proto::Task::None as i32);
    s.nav.as_mut().unwrap().vx = f64::NAN;
    assert!(s.heartbeat().is_err());
}
