//! The console's screen under egui_kittest (no window, no GPU): clicking E-STOP sends an e-stop
//! and the mode reads E-STOP; manual mode sends the thrust the operator set, at 20 Hz, and the
//! heartbeat goes at 5 Hz otherwise; the boat's messages build the picture; the keyboard drives.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use robotx_bus::log::FixedFormat;
use robotx_groundstation::{CommandSink, Console};
use robotx_link::{CommandKind, ShoreMode};
use robotx_msgs::{NavState, Pose2, Stamp, topic};
use std::cell::RefCell;
use std::rc::Rc;

type Sent = Rc<RefCell<Vec<(f64, CommandKind, (f32, f32))>>>;

/// Records what the console sends, with the screen's time.
struct Recorder {
    sent: Sent,
    now: Rc<RefCell<f64>>,
}

impl CommandSink for Recorder {
    fn send(&mut self, kind: CommandKind, thrust: (f32, f32)) {
        self.sent.borrow_mut().push((*self.now.borrow(), kind, thrust));
    }
}

fn harness() -> (Harness<'static, Console<Recorder>>, Sent) {
    let sent: Sent = Default::default();
    let now = Rc::new(RefCell::new(0.0));
    let console = Console::new(Recorder { sent: sent.clone(), now: now.clone() });
    let h = Harness::builder().with_size(egui::vec2(1280.0, 800.0)).with_step_dt(0.01).build_ui_state(
        move |ui, c: &mut Console<Recorder>| {
            *now.borrow_mut() = ui.input(|i| i.time);
            c.ui(ui)
        },
        console,
    );
    (h, sent)
}

fn kinds(sent: &Sent, k: CommandKind) -> Vec<(f64, (f32, f32))> {
    sent.borrow().iter().filter(|s| s.1 == k).map(|s| (s.0, s.2)).collect()
}

#[test]
fn clicking_estop_sends_an_estop_and_the_mode_says_so() {
    let (mut h, sent) = harness();
    h.run_steps(5);
    assert!(h.query_by_label("AUTO").is_some(), "the mode is on screen");
    h.get_by_role_and_label(Role::Button, "E-STOP").click();
    h.run_steps(3);
    assert_eq!(kinds(&sent, CommandKind::EStop).len(), 1);
    assert!(h.state().estop_pressed);
    assert_eq!(h.query_all_by_label("E-STOP").count(), 2, "the button and the mode both read E-STOP");
    // Release is an explicit second action.
    h.get_by_role_and_label(Role::Button, "Release").click();
    h.run_steps(3);
    assert_eq!(kinds(&sent, CommandKind::Release).len(), 1);
    assert!(h.query_by_label("AUTO").is_some());
}

#[test]
fn manual_mode_sends_the_thrust_set_at_20_hz_and_auto_a_heartbeat_at_5_hz() {
    let (mut h, sent) = harness();
    // Two seconds in auto: heartbeats at 5 Hz, no thrust.
    h.run_steps(200);
    let beats = kinds(&sent, CommandKind::Heartbeat).len();
    assert!((9..=12).contains(&beats), "{beats} heartbeats in 2 s");
    assert!(kinds(&sent, CommandKind::Thrust).is_empty());
    // Take the boat; W four times and D once: 0.5 / 0.3.
    h.get_by_role_and_label(Role::Button, "Manual").click();
    h.run_steps(2);
    assert_eq!(kinds(&sent, CommandKind::Manual).len(), 1);
    assert_eq!(h.state().mode, ShoreMode::Manual);
    for _ in 0..4 {
        h.key_press(egui::Key::W);
        h.run_steps(1);
    }
    h.key_press(egui::Key::D);
    h.run_steps(1);
    let t0 = kinds(&sent, CommandKind::Thrust).len();
    h.run_steps(100);
    let thrust = kinds(&sent, CommandKind::Thrust);
    let n = thrust.len() - t0;
    assert!((18..=22).contains(&n), "{n} thrust commands in 1 s");
    let (l, r) = thrust.last().unwrap().1;
    assert!((l - 0.5).abs() < 1e-5 && (r - 0.3).abs() < 1e-5, "{l} {r}");
    // Space is E-STOP: no thrust after it, only heartbeats.
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    let after = kinds(&sent, CommandKind::Thrust).len();
    h.run_steps(50);
    assert_eq!(kinds(&sent, CommandKind::Thrust).len(), after, "no thrust while e-stopped");
    assert_eq!(kinds(&sent, CommandKind::EStop).len(), 1);
}

#[test]
fn the_boats_messages_build_the_picture_and_junk_is_counted() {
    let (mut h, _) = harness();
    for k in 0..50 {
        let n = NavState {
            stamp: Stamp(k),
            pose: Pose2 { x: k as f64, y: 2.0 * k as f64, yaw: 0.0 },
            vx: 1.5,
            valid: true,
            ..Default::default()
        };
        let mut b = Vec::new();
        <topic::NavState as FixedFormat>::encode(&n, &mut b).unwrap();
        h.state_mut().state.apply("nav/state", &b);
    }
    let brief = robotx_msgs::Briefing {
        course: robotx_msgs::FixedStr::truncated("robotx2014"),
        boundary: robotx_msgs::FixedVec::try_from_slice(&[
            robotx_msgs::Point2 { x: -20.0, y: -80.0 },
            robotx_msgs::Point2 { x: 200.0, y: -80.0 },
            robotx_msgs::Point2 { x: 200.0, y: 80.0 },
        ])
        .unwrap(),
        ..Default::default()
    };
    let mut b = Vec::new();
    <topic::Briefing as FixedFormat>::encode(&brief, &mut b).unwrap();
    h.state_mut().state.apply("mission/briefing", &b);
    h.state_mut().state.apply("nav/state", b"{not json");
    h.state_mut().state.apply("no/such/topic", b"{}");
    h.run_steps(2);
    let s = &h.state().state;
    assert_eq!((s.messages, s.ignored, s.refused, s.trail.len()), (51, 1, 1, 50));
    assert_eq!(s.briefing.map(|b| b.boundary.len()), Some(3));
    assert!(h.query_by_label("course robotx2014").is_some(), "the course's name on screen");
    assert_eq!(s.trail.back(), Some(&[49.0, 98.0]));
    assert!(h.query_by_label_contains("x 49.0 y 98.0 m").is_some(), "the boat's position on screen");
    assert!(h.query_by_label_contains("51 messages, 1 not drawn, 1 refused").is_some());
}

#[test]
fn replay_scrubbing_moves_the_boat() {
    use robotx_bus::log::{Log, Recorder, RecorderOptions};
    use robotx_groundstation::replay::Replay;
    // A 20 s log: the boat going east at 1 m/s, 10 Hz.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let rec = Recorder::create(&path, RecorderOptions::deterministic()).unwrap();
    let sink = rec.sink();
    for k in 0..=200i64 {
        let t = Stamp(k * 100_000_000);
        let n = NavState {
            stamp: t,
            pose: Pose2 { x: k as f64 * 0.1, y: 0.0, yaw: 0.0 },
            valid: true,
            ..Default::default()
        };
        assert!(sink.record::<topic::NavState>(t, t, &n));
    }
    drop(sink);
    rec.finish().unwrap();
    let (mut h, sent) = harness();
    h.state_mut().replay = Some(Replay::new(Log::read(&path).unwrap()));
    // The harness drew one live frame before the log was attached; from here on, nothing.
    sent.borrow_mut().clear();
    h.run_steps(2);
    assert_eq!(h.state().state.nav.map(|n| n.pose.x), Some(0.0), "the start");
    // Scrub to 12.5 s: the boat at 12.5 m.
    h.get_by_role_and_label(Role::Slider, "s").set_value_accesskit(12.5);
    h.run_steps(2);
    let x = h.state().state.nav.map(|n| n.pose.x).unwrap();
    assert!((x - 12.5).abs() < 1e-9, "at 12.5 s the boat is at {x} m");
    // Back to 3 s: the picture is rebuilt, the trail holds only what came before.
    h.get_by_role_and_label(Role::Slider, "s").set_value_accesskit(3.0);
    h.run_steps(2);
    let s = &h.state().state;
    assert!((s.nav.unwrap().pose.x - 3.0).abs() < 1e-9);
    assert_eq!(s.trail.len(), 31);
    // Play at 4x for 1 s of screen time: 4 s further.
    h.get_by_role_and_label(Role::Button, "Play").click();
    h.run_steps(1);
    assert!(h.state().replay.as_ref().unwrap().playing, "Play pressed");
    h.state_mut().replay.as_mut().unwrap().speed = 4.0;
    h.run_steps(100);
    let x = h.state().state.nav.unwrap().pose.x;
    assert!((6.5..=7.5).contains(&x), "played 4 s at 4x: at {x} m");
    // A replay sends nothing.
    assert!(sent.borrow().is_empty(), "{:?}", sent.borrow());
}

#[test]
fn the_trail_is_drawn_at_the_screens_resolution_and_keeps_its_ends() {
    use robotx_groundstation::app::decimate;
    // 10,000 points 1 cm apart along x, then a turn north.
    let mut pts: Vec<[f64; 2]> = (0..10_000).map(|k| [k as f64 * 0.01, 0.0]).collect();
    pts.extend((1..=100).map(|k| [99.99, k as f64 * 0.01]));
    let d = decimate(pts.iter().copied(), 0.5);
    assert_eq!(d.first(), Some(&[0.0, 0.0]));
    assert_eq!(d.last(), pts.last());
    assert!((200..=205).contains(&d.len()), "{} points", d.len());
    assert!(d.windows(2).all(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt() >= 0.5 - 1e-9
        || w[1] == *pts.last().unwrap()));
    assert_eq!(decimate(pts.iter().copied(), 0.0).len(), pts.len(), "a zero resolution keeps every point");
}

#[test]
fn the_helms_objective_is_drawn_with_the_chosen_course_and_speed() {
    use robotx_bus::log::SliceFormat;
    use robotx_msgs::HelmGridMeta;
    let (mut h, _) = harness();
    // 360 courses x 21 speeds, utility peaking at ENU yaw 90 deg (north) and full speed.
    let (nc, ns) = (360usize, 21usize);
    let g: Vec<f32> = (0..nc * ns)
        .map(|k| {
            let (i, j) = (k / ns, k % ns);
            100.0 - ((i as f32 - 90.0).abs() + (20 - j) as f32)
        })
        .collect();
    let m = HelmGridMeta {
        courses: nc as u16,
        speeds: ns as u16,
        speed_max: 2.0,
        best_course: 90,
        best_speed: 20,
        ..Default::default()
    };
    let mut b = Vec::new();
    <topic::HelmGrid as SliceFormat>::encode(&m, &g, &mut b).unwrap();
    h.state_mut().state.apply("helm/grid", &b);
    let mut short = Vec::new();
    <topic::HelmGrid as SliceFormat>::encode(&m, &g[..100], &mut short).unwrap();
    h.state_mut().state.apply("helm/grid", &short);
    h.run_steps(2);
    assert_eq!(h.state().state.refused, 1, "a grid of the wrong size is refused");
    assert!(h.query_by_label("Helm objective").is_some());
    assert!(h.query_by_label_contains("course 0 deg, speed 2.00 m/s").is_some(), "north at full speed");
}

#[test]
fn the_pingers_ellipse_is_its_95_percent_contour_and_bearings_are_capped() {
    use robotx_groundstation::app::ellipse95;
    // Every point of the ring at Mahalanobis distance^2 5.991 (chi-square, 2 dof, 95 %).
    for cov in [[4.0, 0.0, 1.0], [2.0, 1.2, 3.0], [0.5, -0.4, 0.6]] {
        let ring = ellipse95(10.0, -5.0, cov);
        assert_eq!(ring.len(), 49);
        let det = cov[0] * cov[2] - cov[1] * cov[1];
        for p in &ring {
            let (dx, dy) = (p[0] - 10.0, p[1] + 5.0);
            let m2 = (cov[2] * dx * dx - 2.0 * cov[1] * dx * dy + cov[0] * dy * dy) / det;
            assert!((m2 - 5.991).abs() < 1e-9, "{cov:?}: {m2}");
        }
    }
    assert!(ellipse95(0.0, 0.0, [1.0, 2.0, 1.0]).is_empty(), "not a covariance");
    assert!(ellipse95(0.0, 0.0, [f64::NAN, 0.0, 1.0]).is_empty());
    let (mut h, _) = harness();
    for k in 0..30 {
        let b = robotx_msgs::Bearing { stamp: Stamp(k), azimuth: 0.1 * k as f64, ..Default::default() };
        let mut bytes = Vec::new();
        <topic::Bearing as FixedFormat>::encode(&b, &mut bytes).unwrap();
        h.state_mut().state.apply("acoustic/bearing", &bytes);
    }
    h.run_steps(2);
    let s = &h.state().state;
    assert_eq!(s.bearings.len(), 20);
    assert_eq!(s.bearings.front().map(|b| b.stamp), Some(Stamp(10)), "the newest 20");
}

#[test]
fn the_camera_shows_the_detections_of_its_own_frame() {
    use robotx_bus::log::SliceFormat;
    use robotx_msgs::{
        CameraFrameMeta, Colour, ColourVote, ColourVotes, FixedStr, FixedVec, PixelFormat, PlacardDetection,
        PlacardDetections, Shape,
    };
    let (mut h, _) = harness();
    let (w, hgt) = (640u32, 360u32);
    let px: Vec<u8> = (0..w * hgt * 3).map(|i| (i % 251) as u8).collect();
    let meta = CameraFrameMeta {
        stamp: Stamp(3_000_000_000),
        seq: 45,
        width: w,
        height: hgt,
        stride: w * 3,
        format: PixelFormat::Rgb8,
        camera: FixedStr::truncated("front"),
        ..Default::default()
    };
    let enc = |t: &str, f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = Vec::new();
        f(&mut b);
        (t.to_string(), b)
    };
    let placard = |stamp, shape| PlacardDetections {
        stamp: Stamp(stamp),
        frame_seq: 0,
        detections: FixedVec::try_from_slice(&[PlacardDetection {
            shape,
            confidence: 0.93,
            bbox: [100, 80, 60, 60],
            bearing: 0.1,
        }])
        .unwrap(),
    };
    let votes = ColourVotes {
        stamp: meta.stamp,
        votes: FixedVec::try_from_slice(&[
            ColourVote { feature_id: 7, colour: Colour::Red, confidence: 0.9, u: 300.0, v: 200.0 },
            ColourVote { feature_id: 9, colour: Colour::Green, confidence: 0.8, u: 420.0, v: 210.0 },
        ])
        .unwrap(),
    };
    let msgs = [
        // The frame before (another stamp): its detection must not be drawn on this one.
        enc("perception/placards", &|b| {
            <topic::Placards as FixedFormat>::encode(&placard(2_933_333_333, Shape::Circle), b).unwrap()
        }),
        enc("sensors/camera", &|b| <topic::CameraFrame as SliceFormat>::encode(&meta, &px, b).unwrap()),
        // The detectors' output comes after the frame it was made on.
        enc("perception/placards", &|b| {
            <topic::Placards as FixedFormat>::encode(&placard(3_000_000_000, Shape::Triangle), b).unwrap()
        }),
        enc("perception/colours", &|b| <topic::Colours as FixedFormat>::encode(&votes, b).unwrap()),
        // A frame whose pixels do not fill its size is refused, the last good one stays.
        enc("sensors/camera", &|b| {
            <topic::CameraFrame as SliceFormat>::encode(&CameraFrameMeta { seq: 46, ..meta }, &px[..1000], b).unwrap()
        }),
    ];
    for (t, b) in &msgs {
        h.state_mut().state.apply(t, b);
    }
    h.run_steps(3);
    let s = &h.state().state;
    assert_eq!((s.messages, s.refused), (4, 1));
    let (p, c) = s.frame_detections();
    assert_eq!(
        p.and_then(|p| p.detections.iter().next().map(|d| d.shape)),
        Some(Shape::Triangle),
        "the frame's own placard"
    );
    assert_eq!(c.map(|c| c.votes.len()), Some(2));
    assert!(
        h.query_by_label("frame 45 (640x360): 1 placards: Triangle 0.93, 2 colour votes").is_some(),
        "the overlay's caption"
    );
}

static NOW_NS: std::sync::atomic::AtomicI64 = std::sync::atomic::AtomicI64::new(0);

fn test_clock() -> i64 {
    NOW_NS.load(std::sync::atomic::Ordering::Relaxed)
}

#[test]
fn the_link_panel_gives_each_topics_rate_and_latency() {
    use robotx_link::bridge::Received;
    use std::sync::atomic::Ordering;
    let (mut h, _) = harness();
    h.state_mut().clock = test_clock;
    let t0 = 1_766_000_000_000_000_000i64;
    let nav = |k: i64| {
        let mut b = Vec::new();
        <topic::NavState as FixedFormat>::encode(&NavState { stamp: Stamp(k), ..Default::default() }, &mut b).unwrap();
        b
    };
    // 4 s of nav at 10 Hz, 25 ms (then one 80 ms) on the way; health at 1 Hz with no send time.
    for k in 0..40i64 {
        let at = t0 + k * 100_000_000;
        let lat = if k == 20 { 80_000_000 } else { 25_000_000 };
        let r = Received { topic: "nav/state".into(), bytes: nav(k), sent_ns: Some(at - lat) };
        h.state_mut().state.receive(&r, at);
        if k % 10 == 0 {
            let mut b = Vec::new();
            let hl = robotx_msgs::NodeHealth {
                node: robotx_msgs::FixedStr::truncated("estop_chain"),
                ticks: 10,
                ages: 5,
                age_p99_ns: 61_400_000,
                ..Default::default()
            };
            <topic::Health as FixedFormat>::encode(&hl, &mut b).unwrap();
            h.state_mut().state.receive(&Received { topic: "system/health".into(), bytes: b, sent_ns: None }, at);
        }
    }
    let end = t0 + 39 * 100_000_000;
    NOW_NS.store(end, Ordering::Relaxed);
    let s = &h.state().state;
    let navl = &s.link["nav/state"];
    assert_eq!(navl.count, 40);
    let rate = navl.rate_hz(end);
    assert!((9.5..=10.5).contains(&rate), "{rate} Hz");
    let (p50, max) = navl.latency_s().unwrap();
    assert!((p50 - 0.025).abs() < 1e-9 && (max - 0.080).abs() < 1e-9, "{p50} {max}");
    assert!(s.link["system/health"].latency_s().is_none(), "no send time, no latency");
    assert!((0.9..=1.1).contains(&s.link["system/health"].rate_hz(end)));
    h.run_steps(2);
    assert!(h.query_by_label("Link").is_some());
    assert!(h.query_by_label("61.4").is_some(), "the chain's scan-to-thrust age p99 on screen");
    assert!(h.query_by_label("25.0").is_some() && h.query_by_label("80.0").is_some(), "latency p50 and max");
    // The link goes quiet: 6 s later the rates are zero.
    NOW_NS.store(end + 6_000_000_000, Ordering::Relaxed);
    assert_eq!(h.state().state.link["nav/state"].rate_hz(end + 6_000_000_000), 0.0);
    h.run_steps(2);
    assert_eq!(h.query_all_by_label("0.0").count(), 2, "both topics read 0.0 Hz");
}

#[test]
fn the_helms_order_and_the_pingers_particles_reach_the_map() {
    use robotx_msgs::{FixedVec, HelmCommand, HelmGoal, PingerParticles, Point2};
    let (mut h, _) = harness();
    let cmd = HelmCommand {
        seq: 3,
        goal: HelmGoal::Waypoints,
        waypoints: FixedVec::try_from_slice(&[Point2 { x: 10.0, y: 0.0 }, Point2 { x: 40.0, y: 20.0 }]).unwrap(),
        speed: 1.5,
        ..Default::default()
    };
    let mut b = Vec::new();
    <topic::HelmCommand as FixedFormat>::encode(&cmd, &mut b).unwrap();
    h.state_mut().state.apply("helm/command", &b);
    let mut cloud = PingerParticles { total: 5000, ..Default::default() };
    for k in 0..PingerParticles::DRAW {
        cloud.particles.push(Point2 { x: 60.0 + (k % 23) as f64 * 0.1, y: 30.0 + (k % 17) as f64 * 0.1 }).unwrap();
    }
    let mut b = Vec::new();
    <topic::PingerParticles as FixedFormat>::encode(&cloud, &mut b).unwrap();
    h.state_mut().state.apply("acoustic/particles", &b);
    h.run_steps(2);
    let s = &h.state().state;
    assert_eq!((s.messages, s.ignored, s.refused), (2, 0, 0));
    assert_eq!(s.command.map(|c| c.waypoints.len()), Some(2));
    assert_eq!(s.particles.map(|c| c.particles.len()), Some(PingerParticles::DRAW));
}

#[test]
fn the_supervisors_events_are_listed_newest_first_and_capped() {
    use robotx_msgs::{FixedStr, NodeEvent, NodeEventKind};
    let (mut h, _) = harness();
    for k in 0..25i64 {
        let e = NodeEvent {
            stamp: Stamp(12_000_000_000 + k * 100_000_000),
            node: FixedStr::truncated("lidar"),
            kind: if k % 2 == 0 { NodeEventKind::Panicked } else { NodeEventKind::Restarted },
            restarts: (k / 2) as u32,
            detail: FixedStr::truncated(if k % 2 == 0 { "injected fault" } else { "" }),
            ..Default::default()
        };
        let mut b = Vec::new();
        <topic::Events as FixedFormat>::encode(&e, &mut b).unwrap();
        h.state_mut().state.apply("system/events", &b);
    }
    h.run_steps(2);
    assert_eq!(h.state().state.events.len(), 20, "the newest 20");
    assert!(h.query_by_label("Supervisor").is_some());
    assert!(h.query_by_label("14.4 s lidar Panicked: injected fault").is_some(), "the newest on screen");
    assert!(h.query_by_label("14.3 s lidar Restarted").is_some());
}
