//! The Foxglove server as the Foxglove app meets it: a WebSocket client written here from the
//! ws-protocol spec (`serverInfo` and `advertise` as JSON text, `subscribe`, then binary
//! `messageData`: opcode 1, subscription id u32 LE, log time u64 LE, payload) under the SDK's
//! subprotocol name `foxglove.sdk.v1` (the same protocol as `foxglove.websocket.v1`, renamed; the
//! old name alone is refused), against a server fed from an iceoryx2 bus: the console's topics
//! advertised with the logs' schemas and nothing else, navigation at its 10 Hz decoding to the
//! very messages published, the camera thinned to 1 Hz and bit for bit, log times the
//! publishers' stamps (when they sent, not the measurement's stamp).

use robotx_bus::log::{FixedFormat, SliceFormat};
use robotx_bus::{Bus, BusConfig, CleanupGuard};
use robotx_link::bridge::console_topics;
use robotx_link::foxglove::{FoxgloveThread, parse_addr};
use robotx_msgs::{CameraFrameMeta, FixedStr, NavState, PixelFormat, Stamp, for_each_topic, topic};
use serde_json::{Value, json};
use std::collections::{BTreeMap, HashMap};
use std::net::TcpStream;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use tungstenite::{ClientRequestBuilder, Message, WebSocket};

/// The codec's (schema name, schema) of every topic of the table.
fn codec_schemas() -> HashMap<&'static str, (String, String)> {
    use robotx_msgs::topic::*;
    let mut m = HashMap::new();
    macro_rules! schema {
        (fixed $t:ident) => {
            m.insert(<$t as Topic>::NAME, (<$t as FixedFormat>::schema_name(), <$t as FixedFormat>::schema()))
        };
        (slice $t:ident) => {
            m.insert(<$t as SliceTopic>::NAME, (<$t as SliceFormat>::schema_name(), <$t as SliceFormat>::schema()))
        };
    }
    for_each_topic!(schema);
    m
}

/// How long after its measurement each message is published.
const LATE_NS: i64 = 3_000_000;

/// One `messageData` frame: (subscription id, log time, payload).
fn message_data(b: &[u8]) -> (u32, u64, &[u8]) {
    assert!(b.len() >= 13 && b[0] == 0x01, "not a messageData frame: {:?}", &b[..b.len().min(13)]);
    (u32::from_le_bytes(b[1..5].try_into().unwrap()), u64::from_le_bytes(b[5..13].try_into().unwrap()), &b[13..])
}

/// The WebSocket handshake offering `subprotocol`.
fn handshake(
    url: &str,
    subprotocol: &str,
) -> Result<(WebSocket<TcpStream>, tungstenite::handshake::client::Response), String> {
    let stream = TcpStream::connect(url.strip_prefix("ws://").unwrap()).unwrap();
    let req = ClientRequestBuilder::new(url.parse().unwrap()).with_sub_protocol(subprotocol);
    tungstenite::client::client(req, stream).map_err(|e| e.to_string())
}

fn connect(url: &str) -> WebSocket<TcpStream> {
    let (ws, resp) = handshake(url, "foxglove.sdk.v1").expect("the WebSocket handshake");
    let proto = resp.headers().get("sec-websocket-protocol").map(|v| v.to_str().unwrap().to_owned());
    assert_eq!(proto.as_deref(), Some("foxglove.sdk.v1"));
    ws.get_ref().set_read_timeout(Some(Duration::from_millis(5))).unwrap();
    ws
}

/// The next message, or None when none came within the read timeout.
fn read(ws: &mut WebSocket<TcpStream>) -> Option<Message> {
    match ws.read() {
        Ok(m) => Some(m),
        Err(tungstenite::Error::Io(e))
            if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) =>
        {
            None
        }
        Err(e) => panic!("reading the server: {e}"),
    }
}

fn frame(seq: u64, x: &mut u64, w: u32, h: u32) -> (CameraFrameMeta, Vec<u8>) {
    let px = (0..w * h * 3)
        .map(|_| {
            *x ^= *x << 13;
            *x ^= *x >> 7;
            *x ^= *x << 17;
            *x as u8
        })
        .collect();
    let meta = CameraFrameMeta {
        stamp: Stamp(0),
        seq,
        width: w,
        height: h,
        stride: w * 3,
        format: PixelFormat::Rgb8,
        camera: FixedStr::truncated("front"),
        ..Default::default()
    };
    (meta, px)
}

#[test]
fn the_console_topics_reach_a_foxglove_client_at_their_rates_with_the_logs_schemas() {
    let cfg = BusConfig::unique();
    let _c = CleanupGuard(cfg.clone());
    let topics = console_topics();
    let server = FoxgloveThread::start(&cfg, parse_addr("127.0.0.1:0").unwrap(), &topics).unwrap();
    assert!(server.url().starts_with("ws://127.0.0.1:") && !server.url().ends_with(":0"), "{}", server.url());
    // The protocol's old name alone is refused (clients from before the SDK's rename).
    let old = handshake(server.url(), "foxglove.websocket.v1").expect_err("the old subprotocol refused");
    assert!(old.contains("400"), "{old}");
    let mut ws = connect(server.url());

    // serverInfo, then the channels.
    let mut info: Option<Value> = None;
    let mut channels: BTreeMap<String, Value> = BTreeMap::new();
    let t0 = Instant::now();
    while info.is_none() || channels.len() < topics.len() {
        assert!(t0.elapsed() < Duration::from_secs(10), "serverInfo {info:?}, {} channels", channels.len());
        if let Some(Message::Text(t)) = read(&mut ws) {
            let v: Value = serde_json::from_str(&t).unwrap();
            match v["op"].as_str().unwrap() {
                "serverInfo" => info = Some(v),
                "advertise" => {
                    for c in v["channels"].as_array().unwrap() {
                        assert!(channels.insert(c["topic"].as_str().unwrap().to_owned(), c.clone()).is_none());
                    }
                }
                _ => {}
            }
        }
    }
    // A moment for any further advertisement (there must be none).
    let t1 = Instant::now();
    while t1.elapsed() < Duration::from_millis(300) {
        if let Some(Message::Text(t)) = read(&mut ws) {
            let v: Value = serde_json::from_str(&t).unwrap();
            assert_ne!(v["op"], "advertise", "advertised late: {t}");
        }
    }
    assert_eq!(info.unwrap()["name"], "robotx");
    // Exactly the chosen topics, named as on the bus and in the logs, with the codec's schemas.
    let chosen: Vec<&str> = topics.iter().map(|t| t.topic.as_str()).collect();
    assert_eq!(channels.keys().map(String::as_str).collect::<Vec<_>>(), {
        let mut c = chosen.clone();
        c.sort();
        c
    });
    let schemas = codec_schemas();
    for (topic, c) in &channels {
        let (name, schema) = &schemas[topic.as_str()];
        assert_eq!(c["encoding"], "json", "{topic}");
        assert_eq!(c["schemaEncoding"], "jsonschema", "{topic}");
        assert_eq!(c["schemaName"], name.as_str(), "{topic}");
        assert_eq!(c["schema"], schema.as_str(), "{topic}");
    }
    assert_eq!(channels["sensors/camera"]["schemaName"], "foxglove.RawImage");
    assert!(!channels.contains_key("sim/truth_nav") && !channels.keys().any(|t| t.starts_with("sim/")));

    // Subscribe to navigation (1), the camera (2) and the simulator's truth by its would-be
    // channel id (3: there is no such channel; the server must send nothing for it).
    let id = |t: &str| channels[t]["id"].as_u64().unwrap();
    let used: Vec<u64> = channels.values().map(|c| c["id"].as_u64().unwrap()).collect();
    let unused = (1..).find(|i| !used.contains(i)).unwrap();
    let sub = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": id("nav/state")},
        {"id": 2, "channelId": id("sensors/camera")},
        {"id": 3, "channelId": unused},
    ]});
    ws.send(Message::text(sub.to_string())).unwrap();

    let bus = Bus::new(&cfg, "stack").unwrap();
    let mut nav_pub = bus.publisher::<topic::NavState>(false).unwrap();
    let mut truth_pub = bus.publisher::<topic::TruthNav>(false).unwrap();
    let mut cam_pub = bus.slice_publisher::<topic::CameraFrame>(false).unwrap();
    let mut tracks_pub = bus.publisher::<topic::Tracks>(false).unwrap();
    let mut got: Vec<(u32, u64, Vec<u8>)> = Vec::new();
    let drain = |ws: &mut WebSocket<TcpStream>, got: &mut Vec<(u32, u64, Vec<u8>)>| {
        while let Some(m) = read(ws) {
            if let Message::Binary(b) = m {
                let (s, t, p) = message_data(&b);
                got.push((s, t, p.to_vec()));
            }
        }
    };
    // Until the subscription is in place: a navigation message a tick until one arrives.
    let warm = NavState { stamp: Stamp(1), ..Default::default() };
    let t0 = Instant::now();
    while got.is_empty() {
        nav_pub.send(Stamp(1), &warm).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        drain(&mut ws, &mut got);
        assert!(t0.elapsed() < Duration::from_secs(10), "no navigation message ever arrived");
    }
    got.clear();

    // 3 s: navigation and the simulator's truth each 20 ms tick, tracks (chosen, not subscribed) and
    // 1280x720 frames each 5th tick, on stamps of a run's clock (the simulator's: from 5 s).
    let (w, h) = (1280u32, 720u32);
    let mut x = 0x1234_5678_9abc_def0u64;
    let (mut sent_nav, mut sent_frames) = (Vec::new(), Vec::new());
    let start = Instant::now();
    let mut k = 0u64;
    while start.elapsed() < Duration::from_secs(3) {
        let stamp = Stamp(5_000_000_000 + k as i64 * 20_000_000);
        let nav = NavState {
            stamp,
            pose: robotx_msgs::Pose2 { x: 0.1 + k as f64 * 0.013, y: -7.3 / (k + 1) as f64, yaw: 1.0 / 3.0 },
            ..Default::default()
        };
        // Sent 3 ms after its measurement: the log time is when it was sent.
        let sent_at = Stamp(stamp.0 + LATE_NS);
        nav_pub.send(sent_at, &nav).unwrap();
        truth_pub.send(sent_at, &nav).unwrap();
        sent_nav.push(nav);
        if k.is_multiple_of(5) {
            let (mut meta, px) = frame(k / 5, &mut x, w, h);
            meta.stamp = stamp;
            cam_pub.send(sent_at, &meta, &px).unwrap();
            sent_frames.push(px);
            tracks_pub.send(stamp, &Default::default()).unwrap();
        }
        k += 1;
        drain(&mut ws, &mut got);
        std::thread::sleep(Duration::from_millis(20));
    }
    let t1 = Instant::now();
    while t1.elapsed() < Duration::from_millis(500) {
        drain(&mut ws, &mut got);
    }
    let stats = server.stats.clone();
    drop(server);

    // Only the two subscriptions, nothing for the truth.
    assert!(got.iter().all(|(s, ..)| *s == 1 || *s == 2), "{:?}", got.iter().map(|g| g.0).collect::<Vec<_>>());
    let navs: Vec<(u64, NavState)> = got
        .iter()
        .filter(|g| g.0 == 1)
        .map(|(_, t, p)| (*t, <topic::NavState as FixedFormat>::decode(p).unwrap()))
        .filter(|(_, m)| m.stamp != warm.stamp)
        .collect();
    let frames: Vec<(u64, (CameraFrameMeta, Vec<u8>))> = got
        .iter()
        .filter(|g| g.0 == 2)
        .map(|(_, t, p)| (*t, <topic::CameraFrame as SliceFormat>::decode(p).unwrap()))
        .collect();
    // Navigation at 10 Hz (give or take the start and the scheduling), each message one published,
    // to the bit, in order, at its stamp.
    assert!((24..=33).contains(&navs.len()), "{} navigation messages in 3 s at 10 Hz", navs.len());
    for (t, m) in &navs {
        let s = sent_nav.iter().find(|s| s.stamp == m.stamp).expect("a message that was published");
        assert_eq!(m, s);
        assert_eq!(
            [m.pose.x, m.pose.y, m.pose.yaw].map(f64::to_bits),
            [s.pose.x, s.pose.y, s.pose.yaw].map(f64::to_bits)
        );
        assert_eq!(*t, (m.stamp.0 + LATE_NS) as u64, "log time is the publisher's stamp");
    }
    assert!(navs.windows(2).all(|p| p[1].1.stamp > p[0].1.stamp), "in order");
    // The camera at 1 Hz, bit for bit.
    assert!((2..=4).contains(&frames.len()), "{} frames in 3 s at 1 Hz", frames.len());
    for (t, (m, px)) in &frames {
        assert!(px == &sent_frames[m.seq as usize], "frame {} differs", m.seq);
        assert_eq!((m.width, m.height, m.format), (w, h, PixelFormat::Rgb8));
        assert_eq!(*t, (m.stamp.0 + LATE_NS) as u64, "log time is the publisher's stamp");
    }
    let (seen, sent, refused) =
        (stats.seen.load(Ordering::Relaxed), stats.sent.load(Ordering::Relaxed), stats.refused.load(Ordering::Relaxed));
    println!(
        "{} navigation messages and {} frames of {k} and {} sent; server: {seen} seen, {sent} sent, {refused} refused",
        navs.len(),
        frames.len(),
        sent_frames.len()
    );
    assert_eq!(refused, 0);
    // Tracks were seen, but nobody subscribed to them: none sent (the few more are the warm-up's).
    assert!(seen >= k + sent_frames.len() as u64 * 2, "{seen} seen");
    assert!(sent as usize <= navs.len() + frames.len() + 5, "{sent} sent");
}

#[test]
fn a_bad_or_busy_address_is_an_error() {
    for bad in ["nowhere", "127.0.0.1", "127.0.0.1:99999", ":8765x"] {
        let e = parse_addr(bad).expect_err(bad);
        assert!(e.to_string().contains(bad), "{e}");
    }
    let cfg = BusConfig::unique();
    let _c = CleanupGuard(cfg.clone());
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let e = FoxgloveThread::start(&cfg, taken.local_addr().unwrap(), &console_topics()).err().expect("a busy port");
    assert!(e.to_string().contains("listening on"), "{e}");
    let unknown = vec![robotx_link::bridge::OutTopic { topic: "nav/nowhere".into(), rate_hz: 1.0 }];
    let e = FoxgloveThread::start(&cfg, parse_addr("127.0.0.1:0").unwrap(), &unknown).err().expect("an unknown topic");
    assert!(e.to_string().contains("nav/nowhere"), "{e}");
}
