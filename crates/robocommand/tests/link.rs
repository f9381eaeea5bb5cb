//! The link against a real mosquitto: heartbeat rate, sequence numbers and delivery across a
//! broker restart, the run lifecycle, malformed messages.

mod common;

use common::{Broker, briefing, init_tracing, wait};
use robotx_robocommand::proto::{self, rx_report};
use robotx_robocommand::{Judges, JudgesConfig, Link, LinkConfig, LinkEvent, VehicleStatus, convert};
use std::time::{Duration, Instant};

fn link(b: &Broker, team: &str) -> Link {
    Link::connect(LinkConfig::new("127.0.0.1", b.port, team)).expect("link")
}

fn judges(b: &Broker) -> Judges {
    Judges::connect(JudgesConfig::new("127.0.0.1", b.port)).expect("judges")
}

fn connected(l: &Link) -> bool {
    l.stats().session.connected
}

#[test]
fn heartbeats_arrive_at_two_hertz_within_ten_percent() {
    init_tracing();
    let b = Broker::start();
    let j = judges(&b);
    let l = link(&b, "aus");
    assert!(wait(Duration::from_secs(10), || connected(&l) && j.session_stats().connected));
    l.set_status("wamv", VehicleStatus::new(proto::VehicleType::Usv));
    // Skip the first beats (connection set-up), then measure over 6 s at the judges' side.
    std::thread::sleep(Duration::from_millis(700));
    let from = Instant::now();
    std::thread::sleep(Duration::from_secs(6));
    let to = Instant::now();
    let v = j.view();
    let times: Vec<Instant> = v
        .heartbeats
        .iter()
        .filter(|h| h.vehicle == "wamv")
        .map(|h| h.received)
        .filter(|t| *t >= from && *t < to)
        .collect();
    assert!(times.len() >= 2, "{} heartbeats", times.len());
    let span = times.last().unwrap().duration_since(times[0]).as_secs_f64();
    let rate = (times.len() - 1) as f64 / span;
    let gaps: Vec<f64> = times.windows(2).map(|w| w[1].duration_since(w[0]).as_secs_f64()).collect();
    let worst = gaps.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "heartbeat rate at the judges: {rate:.3} Hz over {span:.2} s ({} beats), longest gap {worst:.3} s",
        times.len()
    );
    assert!((rate - 2.0).abs() <= 0.2, "rate {rate} Hz");
    assert!((11..=13).contains(&times.len()), "{} beats in 6 s", times.len());
    assert_eq!(v.counts.seq_violations, 0);
    assert_eq!(v.counts.duplicates, 0);
    let hb = &v.heartbeats[0].heartbeat;
    assert_eq!(hb.vehicle_type, proto::VehicleType::Usv as i32);
    assert_eq!(hb.state, proto::VehicleState::Killed as i32);
}

#[test]
fn a_broker_restart_loses_no_report_and_seqs_keep_increasing() {
    init_tracing();
    let mut b = Broker::start();
    let j = judges(&b);
    let l = link(&b, "aus");
    assert!(wait(Duration::from_secs(10), || connected(&l) && j.session_stats().connected));
    l.set_status("wamv", VehicleStatus::new(proto::VehicleType::Usv));
    let report = |i: u32| proto::TaskReport {
        body: Some(proto::task_report::Body::Navigation(proto::NavigationReport {})),
        confidence: 1.0,
        text: format!("report {i}"),
    };
    let mut sent = Vec::new();
    for i in 0..10 {
        sent.push(l.send_report("wamv", rx_report::Body::TaskReport(report(i))));
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(wait(Duration::from_secs(10), || j.view().task_reports.len() == 10), "before the restart");
    b.stop();
    assert!(wait(Duration::from_secs(5), || !connected(&l)), "the link noticed the broker go");
    // 3 s down: reports and heartbeats keep being made.
    let down = Instant::now();
    let mut i = 10;
    while down.elapsed() < Duration::from_secs(3) {
        sent.push(l.send_report("wamv", rx_report::Body::TaskReport(report(i))));
        i += 1;
        std::thread::sleep(Duration::from_millis(100));
    }
    let made_down = i - 10;
    assert!(l.stats().session.outbox_len >= u64::from(made_down), "{:?}", l.stats());
    b.restart();
    for _ in 0..5 {
        sent.push(l.send_report("wamv", rx_report::Body::TaskReport(report(i))));
        i += 1;
    }
    assert!(sent.windows(2).all(|w| w[0] < w[1]), "seqs made strictly increasing: {sent:?}");
    let all = wait(Duration::from_secs(20), || j.view().task_reports.len() == sent.len());
    let v = j.view();
    let got: Vec<u64> = v.task_reports.iter().map(|r| r.seq).collect();
    assert!(
        all,
        "judges got {} of {} reports; missing {:?}; log:\n{}",
        got.len(),
        sent.len(),
        sent.iter().filter(|s| !got.contains(s)).collect::<Vec<_>>(),
        b.log()
    );
    // Every report once, in order, and the heartbeats too: strictly increasing at the judges.
    let mut sorted = got.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), got.len(), "a report accepted twice");
    assert!(got.windows(2).all(|w| w[0] < w[1]), "{got:?}");
    assert_eq!(v.counts.seq_violations, 0, "{:?}", v.counts);
    let hb_seqs: Vec<u64> = v.heartbeats.iter().map(|h| h.seq).collect();
    assert!(hb_seqs.windows(2).all(|w| w[0] < w[1]), "{hb_seqs:?}");
    // Heartbeats made while the broker was down arrive too: no gap in the vehicle's seqs.
    assert!(wait(Duration::from_secs(5), || j.view().counts.accepted >= 1));
    let seen = &j.view().seqs[&("aus".to_string(), "wamv".to_string())];
    let max = *seen.last().unwrap();
    assert_eq!(
        seen.len() as u64,
        max,
        "every seq 1..={max} received once (gaps: {:?})",
        (1..=max).filter(|s| !seen.contains(s)).collect::<Vec<_>>()
    );
    let st = l.stats().session;
    eprintln!("made while down: {made_down}; link {st:?}; judges counts {:?}", v.counts);
    assert!(st.connects >= 2, "{st:?}");
    // Everything acknowledged: the outbox empties (else the next reconnection would re-send it).
    assert!(wait(Duration::from_secs(5), || l.stats().session.outbox_len <= 1), "{:?}", l.stats().session);
}

#[test]
fn the_run_lifecycle_and_old_runs_not_counted() {
    init_tracing();
    let b = Broker::start();
    let j = judges(&b);
    let l = link(&b, "aus");
    assert!(wait(Duration::from_secs(10), || connected(&l) && j.session_stats().connected));
    let vehicles =
        vec![proto::DeclaredVehicle { vehicle_id: "wamv".into(), vehicle_type: proto::VehicleType::Usv as i32 }];
    let tiers = vec![proto::TaskTier { task: proto::Task::Navigation as i32, tier: 1 }];
    let d1 = l.declare_run(vehicles.clone(), tiers.clone());
    let ev = l.events().recv_timeout(Duration::from_secs(10)).expect("a RunStart");
    let LinkEvent::RunStarted(rs1) = ev else { panic!("{ev:?}") };
    assert_eq!(rs1.declaration_seq, d1);
    assert!(!rs1.run_id.is_empty());
    assert_eq!(l.run_id().as_deref(), Some(rs1.run_id.as_str()));
    let report = |t: &str| {
        rx_report::Body::TaskReport(proto::TaskReport {
            body: Some(proto::task_report::Body::Obstacles(proto::ObstaclesReport {})),
            confidence: 0.5,
            text: t.into(),
        })
    };
    l.send_report("wamv", report("run 1"));
    assert!(wait(Duration::from_secs(10), || j.view().task_reports.len() == 1));

    // A second run: reports made under the first run's id (queued late, as after a link drop)
    // must not count in it.
    let d2 = l.declare_run(vehicles, tiers);
    assert!(d2 > d1);
    let ev = l.events().recv_timeout(Duration::from_secs(10)).expect("a second RunStart");
    let LinkEvent::RunStarted(rs2) = ev else { panic!("{ev:?}") };
    assert_eq!(rs2.declaration_seq, d2);
    assert_ne!(rs2.run_id, rs1.run_id);
    assert!(wait(Duration::from_secs(5), || j.view().current_run.get("aus") == Some(&rs2.run_id)));
    // An old-run report, made by hand on the wire (the link tags with the current run).
    let stale = proto::RxReport {
        team_id: "aus".into(),
        vehicle_id: "wamv".into(),
        seq: 1000,
        sent_at: None,
        body: Some(report("late, run 1")),
        run_id: rs1.run_id.clone(),
    };
    raw_publish(&b, "robocommand/robotx/aus/wamv/report", &prost::Message::encode_to_vec(&stale));
    assert!(wait(Duration::from_secs(10), || j.view().counts.other_run == 1), "{:?}", j.view().counts);
    l.send_report("wamv", report("run 2"));
    assert!(wait(Duration::from_secs(10), || j.view().task_reports.len() == 2));
    let v = j.view();
    assert_eq!(v.task_reports[1].run_id, rs2.run_id);
    assert_eq!(v.task_reports[1].report.text, "run 2");
    assert!(v.task_reports.iter().all(|r| r.report.text != "late, run 1"));
    // The link ignores a RunStart for a declaration it did not make.
    let bogus = proto::RxCommand {
        body: Some(proto::rx_command::Body::RunStart(proto::RunStart { declaration_seq: 99, run_id: "x".into() })),
        ..Default::default()
    };
    raw_publish(&b, "robocommand/robotx/aus/command", &prost::Message::encode_to_vec(&bogus));
    assert!(wait(Duration::from_secs(10), || l.stats().stale_commands == 1), "{:?}", l.stats());
    assert_eq!(l.run_id().as_deref(), Some(rs2.run_id.as_str()));
}

/// Publishes raw bytes with a throwaway rumqttc client, QoS 1, waiting for the PUBACK.
fn raw_publish(b: &Broker, topic: &str, payload: &[u8]) {
    let mut o = rumqttc::MqttOptions::new(format!("raw-{}", std::process::id()), "127.0.0.1", b.port);
    o.set_keep_alive(Duration::from_secs(5));
    let (c, mut conn) = rumqttc::Client::new(o, 10);
    c.publish(topic, rumqttc::QoS::AtLeastOnce, false, payload.to_vec()).expect("queue publish");
    for ev in conn.iter() {
        match ev {
            Ok(rumqttc::Event::Incoming(rumqttc::Packet::PubAck(_))) => break,
            Ok(_) => {}
            Err(e) => panic!("raw publish: {e}"),
        }
    }
    let _ = c.disconnect();
}

#[test]
fn garbage_from_the_broker_is_refused_counted_and_survived() {
    init_tracing();
    let b = Broker::start();
    let j = judges(&b);
    let l = link(&b, "aus");
    assert!(wait(Duration::from_secs(10), || connected(&l) && j.session_stats().connected));
    raw_publish(&b, "robocommand/robotx/aus/command", b"\xff\xff\xff\xffnot protobuf");
    raw_publish(&b, "robocommand/robotx/course", b"\x0a\xff\x01garbage");
    assert!(
        wait(Duration::from_secs(10), || {
            let s = l.stats();
            s.malformed_command == 1 && s.malformed_course == 1
        }),
        "{:?}",
        l.stats()
    );
    // A well-formed command without a body is refused too.
    raw_publish(&b, "robocommand/robotx/aus/command", &prost::Message::encode_to_vec(&proto::RxCommand::default()));
    assert!(wait(Duration::from_secs(10), || l.stats().malformed_command == 2), "{:?}", l.stats());
    // A course the briefing cannot hold: 20 corners.
    let mut big = convert::course_from_briefing(&briefing()).unwrap();
    big.boundary =
        (0..20).map(|k| proto::LatLng { latitude: -33.72 + f64::from(k) * 1e-4, longitude: 150.68 }).collect();
    raw_publish(&b, "robocommand/robotx/course", &prost::Message::encode_to_vec(&big));
    assert!(wait(Duration::from_secs(10), || l.stats().malformed_course == 2), "{:?}", l.stats());
    // Still working: the judges' course arrives, a run starts, a report goes through.
    let course = convert::course_from_briefing(&briefing()).unwrap();
    j.publish_course(&course);
    let ev = l.events().recv_timeout(Duration::from_secs(10)).expect("the course");
    let LinkEvent::Course { briefing: got, .. } = ev else { panic!("{ev:?}") };
    assert_eq!(got.course.as_str(), "sydney-2014-course-b");
    let d = l.declare_run(vec![], vec![]);
    let ev = l.events().recv_timeout(Duration::from_secs(10)).expect("a RunStart");
    assert!(matches!(ev, LinkEvent::RunStarted(ref rs) if rs.declaration_seq == d), "{ev:?}");
    l.send_report("wamv", rx_report::Body::Heartbeat(proto::Heartbeat::default()));
    assert!(wait(Duration::from_secs(10), || j.view().heartbeats.len() == 1));
    // The judges refuse garbage reports the same way.
    raw_publish(&b, "robocommand/robotx/aus/wamv/report", b"\x08");
    assert!(wait(Duration::from_secs(10), || j.view().counts.malformed == 1), "{:?}", j.view().counts);
}
