//! The gateway between two computers' buses over zenoh (two iceoryx2 prefixes, two zenoh peers
//! on loopback): a topic at its rate with the newest message each time, the camera thinned to
//! one frame a second and bit for bit, every task report, nothing that was not chosen.

use robotx_bus::{Bus, BusConfig, CleanupGuard};
use robotx_link::bridge::{BridgeStats, OutTopic, run_inbound, run_outbound};
use robotx_link::transport::{self, Endpoints};
use robotx_msgs::{CameraFrameMeta, FeatureList, FixedStr, NavState, PixelFormat, Stamp, TaskReport, topic};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// The boat's peer listening on a free loopback port, and the shore's connected to it.
fn peers() -> (robotx_link::zenoh::Session, robotx_link::zenoh::Session) {
    let port = free_port();
    let boat = transport::open(&Endpoints { listen: vec![format!("tcp/127.0.0.1:{port}")], connect: vec![] }).unwrap();
    let shore = transport::open(&Endpoints { listen: vec![], connect: vec![format!("tcp/127.0.0.1:{port}")] }).unwrap();
    (boat, shore)
}

#[test]
fn chosen_topics_cross_at_their_rates_and_nothing_else_does() {
    let (boat_session, shore_session) = peers();
    let (boat_cfg, shore_cfg) = (BusConfig::unique(), BusConfig::unique());
    let _c1 = CleanupGuard(boat_cfg.clone());
    let _c2 = CleanupGuard(shore_cfg.clone());
    let stop = Arc::new(AtomicBool::new(false));
    let (out_stats, in_stats) = (Arc::new(BridgeStats::default()), Arc::new(BridgeStats::default()));

    let out = vec![
        OutTopic { topic: "nav/state".into(), rate_hz: 10.0 },
        OutTopic { topic: "sensors/camera".into(), rate_hz: 1.0 },
        OutTopic { topic: "mission/report".into(), rate_hz: 0.0 },
    ];
    let inbound: Vec<String> = out.iter().map(|o| o.topic.clone()).collect();
    let gw_out = {
        let (cfg, s, st, stop) = (boat_cfg.clone(), boat_session.clone(), out_stats.clone(), stop.clone());
        std::thread::spawn(move || run_outbound(&Bus::new(&cfg, "gateway").unwrap(), &s, "wamv", &out, &st, &stop))
    };
    let gw_in = {
        let (cfg, s, st, stop) = (shore_cfg.clone(), shore_session.clone(), in_stats.clone(), stop.clone());
        std::thread::spawn(move || run_inbound(&Bus::new(&cfg, "gateway").unwrap(), &s, "wamv", &inbound, &st, &stop))
    };
    let shore = Bus::new(&shore_cfg, "console").unwrap();
    let mut navs = shore.subscriber::<topic::NavState>().unwrap();
    let mut frames = shore.slice_subscriber::<topic::CameraFrame>().unwrap();
    let mut reports = shore.subscriber::<topic::TaskReport>().unwrap();
    let mut features = shore.subscriber::<topic::LidarFeatures>().unwrap();

    let boat = Bus::new(&boat_cfg, "boat").unwrap();
    let mut nav_pub = boat.publisher::<topic::NavState>(false).unwrap();
    let mut cam_pub = boat.slice_publisher::<topic::CameraFrame>(false).unwrap();
    let mut rep_pub = boat.publisher::<topic::TaskReport>(false).unwrap();
    let mut feat_pub = boat.publisher::<topic::LidarFeatures>(false).unwrap();
    // Until the peers have found each other: a nav message a tick until one crosses.
    let t0 = Instant::now();
    let mut got_first = false;
    while !got_first {
        nav_pub.send(Stamp(1), &NavState { stamp: Stamp(1), ..Default::default() }).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        navs.drain(|_| got_first = true).unwrap();
        assert!(t0.elapsed() < Duration::from_secs(10), "the gateway never connected");
    }

    // 3 s on the boat: nav at 50 Hz, camera at 10 Hz, a report each 0.5 s, features at 10 Hz.
    let (w, h) = (1280u32, 720u32);
    let mut sent_nav: Vec<NavState> = Vec::new();
    let mut sent_frames: Vec<Vec<u8>> = Vec::new();
    let mut x = 0x1234_5678_9abc_def0u64;
    let start = Instant::now();
    let mut k = 0u64;
    let mut seen_nav: Vec<NavState> = Vec::new();
    let mut seen_frames: Vec<(CameraFrameMeta, Vec<u8>)> = Vec::new();
    let mut seen_reports: Vec<TaskReport> = Vec::new();
    let mut seen_features = 0;
    let mut drain = |navs: &mut robotx_bus::Subscriber<topic::NavState>| {
        navs.drain(|m| seen_nav.push(*m)).unwrap();
        frames.drain(|m, px| seen_frames.push((*m, px.to_vec()))).unwrap();
        reports.drain(|m| seen_reports.push(*m)).unwrap();
        features.drain(|_| seen_features += 1).unwrap();
    };
    while start.elapsed() < Duration::from_secs(3) {
        let stamp = Stamp(1_000 + k as i64);
        let nav = NavState {
            stamp,
            pose: robotx_msgs::Pose2 { x: k as f64 * 0.01, ..Default::default() },
            ..Default::default()
        };
        nav_pub.send(stamp, &nav).unwrap();
        sent_nav.push(nav);
        if k.is_multiple_of(5) {
            let px: Vec<u8> = (0..w * h * 3)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            let meta = CameraFrameMeta {
                stamp,
                seq: k / 5,
                width: w,
                height: h,
                stride: w * 3,
                format: PixelFormat::Rgb8,
                camera: FixedStr::truncated("front"),
                ..Default::default()
            };
            cam_pub.send(stamp, &meta, &px).unwrap();
            sent_frames.push(px);
            feat_pub.send(stamp, &FeatureList::default()).unwrap();
        }
        if k.is_multiple_of(25) {
            let r = TaskReport { stamp, ..Default::default() };
            rep_pub.send(stamp, &r).unwrap();
        }
        k += 1;
        drain(&mut navs);
        std::thread::sleep(Duration::from_millis(20));
    }
    let reports_sent = k.div_ceil(25);
    std::thread::sleep(Duration::from_millis(500));
    drain(&mut navs);
    stop.store(true, Ordering::Relaxed);
    gw_out.join().unwrap().unwrap();
    gw_in.join().unwrap().unwrap();

    // The warm-up's messages (stamp 1) that crossed late are not the run's.
    seen_nav.retain(|m| m.stamp.0 != 1);
    // Nav at 10 Hz (give or take the start and the scheduling), each one a message sent.
    assert!((24..=33).contains(&seen_nav.len()), "{} nav messages in 3 s at 10 Hz", seen_nav.len());
    assert!(seen_nav.iter().all(|m| sent_nav.contains(m)), "every nav message one the boat sent");
    assert!(seen_nav.windows(2).all(|p| p[1].stamp > p[0].stamp), "in order");
    // The camera at 1 Hz, bit for bit.
    assert!((2..=4).contains(&seen_frames.len()), "{} frames in 3 s at 1 Hz", seen_frames.len());
    for (m, px) in &seen_frames {
        assert!(px == &sent_frames[m.seq as usize], "frame {} differs", m.seq);
        assert_eq!((m.width, m.height, m.format), (w, h, PixelFormat::Rgb8));
    }
    // Every report (rate 0), and nothing of what was not chosen.
    assert_eq!(seen_reports.len() as u64, reports_sent);
    assert_eq!(seen_features, 0);
    let (seen, sent) = (out_stats.seen.load(Ordering::Relaxed), out_stats.sent.load(Ordering::Relaxed));
    assert!(seen > sent * 3, "thinned: {seen} seen, {sent} sent");
    assert_eq!(in_stats.refused.load(Ordering::Relaxed), 0);
}

#[test]
fn each_message_carries_the_gateways_send_time() {
    let (boat_session, shore_session) = peers();
    let cfg = BusConfig::unique();
    let _c = CleanupGuard(cfg.clone());
    let stop = Arc::new(AtomicBool::new(false));
    let stats = Arc::new(BridgeStats::default());
    let out = vec![OutTopic { topic: "nav/state".into(), rate_hz: 0.0 }];
    let gw = {
        let (cfg, s, st, stop) = (cfg.clone(), boat_session.clone(), stats.clone(), stop.clone());
        std::thread::spawn(move || run_outbound(&Bus::new(&cfg, "gateway").unwrap(), &s, "wamv", &out, &st, &stop))
    };
    let (tx, rx) = crossbeam_channel::bounded(64);
    let dropped = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let _sub = robotx_link::bridge::subscribe(&shore_session, "wamv", "**", tx, dropped.clone()).unwrap();
    let boat = Bus::new(&cfg, "boat").unwrap();
    let mut nav_pub = boat.publisher::<topic::NavState>(false).unwrap();
    let t0 = Instant::now();
    let got = loop {
        let before = robotx_link::boat::utc_ns();
        nav_pub.send(Stamp(7), &NavState { stamp: Stamp(7), ..Default::default() }).unwrap();
        if let Ok(r) = rx.recv_timeout(Duration::from_millis(50)) {
            break (before, r, robotx_link::boat::utc_ns());
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "nothing crossed");
    };
    stop.store(true, Ordering::Relaxed);
    gw.join().unwrap().unwrap();
    let (before, r, after) = got;
    assert_eq!(r.topic, "nav/state");
    let sent = r.sent_ns.expect("a send time attached");
    // The message may be an earlier attempt's: sent after the first attempt began, before it
    // arrived here.
    assert!(sent <= after && sent >= before - 10_000_000_000, "sent {sent}, window {before}..{after}");
    assert_eq!(<topic::NavState as robotx_bus::log::FixedFormat>::decode(&r.bytes).unwrap().stamp, Stamp(7));
    eprintln!("link latency on loopback: {:.3} ms", (after - sent) as f64 * 1e-6);
    assert_eq!(dropped.load(Ordering::Relaxed), 0);
}
