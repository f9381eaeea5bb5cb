//! MCAP logs: round trip of every topic, validation by the independent PyPI `mcap` reader with
//! CRC checks, and a recorder killed with SIGKILL.

use robotx_bus::log::{FixedFormat, Log, Recorder, RecorderOptions, SliceFormat};
use robotx_msgs::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// The Python with the `mcap` package: `ROBOTX_PYTHON`, else a venv the tests make once under
/// the target directory.
fn python() -> PathBuf {
    robotx_bus::testing::python_with(Path::new(env!("CARGO_TARGET_TMPDIR")), &["mcap"])
        .unwrap_or_else(|e| panic!("{e}"))
}

fn run_python(script: &str, file: &Path) -> String {
    let out = Command::new(python()).arg("-c").arg(script).arg(file).output().expect("run python");
    assert!(out.status.success(), "python failed:\n{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn sample_scan(n: usize) -> (LidarScanMeta, Vec<LidarPoint>) {
    let pts = (0..n)
        .map(|i| {
            let a = i as f32 * 0.01;
            LidarPoint {
                x: 10.0 * a.cos(),
                y: 10.0 * a.sin(),
                z: 0.25 - a.fract(),
                intensity: (i % 256) as f32,
                time: i as f32 * 5.5e-5,
                ring: (i % 16) as u16,
                return_index: 0,
                flags: 0,
            }
        })
        .collect();
    let meta = LidarScanMeta {
        stamp: Stamp(1_000_000_123),
        stamp_end: Stamp(1_100_000_000),
        seq: 3,
        model: LidarModel::Vlp16,
        beams: 16,
        points: n as u32,
        frame_id: FixedStr::truncated("velodyne"),
        mount: Mount { x: 0.7, z: 1.8, ..Default::default() },
        ..Default::default()
    };
    (meta, pts)
}

/// What `write_sample` wrote: one message of each kind.
type Sample = (
    GpsFix,
    ObstacleList,
    NavState,
    (LidarScanMeta, Vec<LidarPoint>),
    (CameraFrameMeta, Vec<u8>),
    (HydrophoneBlockMeta, Vec<i16>),
);

fn write_sample(path: &Path) -> Sample {
    let rec = Recorder::create(path, RecorderOptions::deterministic()).unwrap();
    let sink = rec.sink();
    let fix = GpsFix {
        stamp: Stamp(5),
        lat_deg: -33.724223,
        lon_deg: 150.679736,
        alt_m: 1.25,
        quality: FixQuality::Dgps,
        satellites: 11,
        hdop: 0.8,
        sigma_h_m: 0.6,
        velocity_valid: true,
        sog_mps: 1.5,
        cog_rad: 0.3,
        receive_latency_s: 0.05,
        stale: false,
        jump: true,
    };
    let mut obs = ObstacleList { stamp: Stamp(7), ..Default::default() };
    for id in 0..3u32 {
        let mut o = Obstacle { id, feature_id: 100 + id, buffer_m: 1.0, colour: Colour::Green, ..Default::default() };
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            o.polygon.push(Point2 { x: 20.0 + id as f64 * 5.0 + a.cos(), y: -4.0 + a.sin() }).unwrap();
        }
        obs.obstacles.push(o).unwrap();
    }
    obs.resolved.push(9).unwrap();
    let nav = NavState {
        stamp: Stamp(9),
        pose: Pose2 { x: 1.0 / 3.0, y: -2.0, yaw: 0.1 },
        vx: 1e-7,
        valid: true,
        ..Default::default()
    };
    let scan = sample_scan(20_000);
    let img_meta = CameraFrameMeta {
        stamp: Stamp(11),
        seq: 1,
        width: 64,
        height: 32,
        stride: 192,
        format: PixelFormat::Rgb8,
        exposure_s: 0.004,
        gain: 1.0,
        camera: FixedStr::truncated("bow"),
    };
    let img: Vec<u8> = (0..64 * 32 * 3).map(|i| (i * 7 % 251) as u8).collect();
    let hyd_meta = HydrophoneBlockMeta {
        stamp: Stamp(13),
        seq: 2,
        sample_rate_hz: 250_000.0,
        channels: 4,
        samples_per_channel: 100,
        full_scale_pa: 10.0,
        gap_samples: 0,
    };
    let hyd: Vec<i16> = (0..400).map(|i| ((i * 331) % 65536 - 32768) as i16).collect();
    for k in 0..10 {
        let t = Stamp(k * 100_000_000);
        assert!(sink.record::<topic::Fix>(t, t, &fix));
        assert!(sink.record::<topic::Obstacles>(t, t, &obs));
        assert!(sink.record::<topic::NavState>(t, t, &nav));
        assert!(sink.record_slice::<topic::LidarScan>(t, t, &scan.0, &scan.1));
        assert!(sink.record_slice::<topic::CameraFrame>(t, t, &img_meta, &img));
        assert!(sink.record_slice::<topic::Hydrophones>(t, t, &hyd_meta, &hyd));
    }
    drop(sink);
    let s = rec.finish().unwrap();
    assert_eq!((s.written, s.dropped, s.encode_errors), (60, 0, 0));
    (fix, obs, nav, scan, (img_meta, img), (hyd_meta, hyd))
}

#[test]
fn every_kind_of_topic_round_trips_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("all.mcap");
    let (fix, obs, nav, scan, img, hyd) = write_sample(&path);
    let log = Log::read(&path).unwrap();
    assert!(log.truncated.is_none());
    assert_eq!(log.messages.len(), 60);
    assert_eq!(log.schemas["nav/fix"], "foxglove.LocationFix");
    assert_eq!(log.schemas["tracking/obstacles"], "foxglove.SceneUpdate");
    assert_eq!(log.schemas["sensors/lidar"], "foxglove.PointCloud");
    assert_eq!(log.schemas["sensors/camera"], "foxglove.RawImage");
    assert_eq!(log.schemas["nav/state"], "robotx.NavState");
    assert_eq!(log.schemas["sensors/hydrophones"], "robotx.HydrophoneBlock");
    assert!(log.decode::<topic::Fix>().unwrap().iter().all(|(_, m)| *m == fix));
    assert!(log.decode::<topic::Obstacles>().unwrap().iter().all(|(_, m)| *m == obs));
    assert!(log.decode::<topic::NavState>().unwrap().iter().all(|(_, m)| *m == nav));
    for (_, h, d) in log.decode_slice::<topic::LidarScan>().unwrap() {
        assert_eq!(h, scan.0);
        assert!(d == scan.1);
    }
    for (_, h, d) in log.decode_slice::<topic::CameraFrame>().unwrap() {
        assert_eq!((h, d), img);
    }
    for (_, h, d) in log.decode_slice::<topic::Hydrophones>().unwrap() {
        assert_eq!((h, d), hyd);
    }
    let times: Vec<u64> = log.topic("nav/state").map(|m| m.log_time).collect();
    assert_eq!(times, (0..10).map(|k| k * 100_000_000).collect::<Vec<_>>());
}

#[test]
fn every_topic_has_a_schema_that_parses_and_describes_its_messages() {
    macro_rules! check {
        (fixed $t:ident) => {{
            let s: serde_json::Value = serde_json::from_str(&<topic::$t as FixedFormat>::schema()).unwrap();
            assert_eq!(s["title"], <topic::$t as FixedFormat>::schema_name().as_str(), "{}", stringify!($t));
            let mut b = Vec::new();
            <topic::$t as FixedFormat>::encode(&Default::default(), &mut b).unwrap();
            let v: serde_json::Value = serde_json::from_slice(&b).unwrap();
            for key in v.as_object().unwrap().keys() {
                assert!(s["properties"].get(key).is_some(), "{}: {key} is not in the schema", stringify!($t));
            }
        }};
        (slice $t:ident) => {{
            let s: serde_json::Value = serde_json::from_str(&<topic::$t as SliceFormat>::schema()).unwrap();
            assert_eq!(s["title"], <topic::$t as SliceFormat>::schema_name().as_str());
            let mut b = Vec::new();
            <topic::$t as SliceFormat>::encode(&Default::default(), &[], &mut b).unwrap();
            let v: serde_json::Value = serde_json::from_slice(&b).unwrap();
            for key in v.as_object().unwrap().keys() {
                assert!(s["properties"].get(key).is_some(), "{}: {key} is not in the schema", stringify!($t));
            }
        }};
    }
    use robotx_msgs::topic;
    robotx_msgs::for_each_topic!(check);
}

const PY_VALIDATE: &str = r#"
import sys, json, base64
from mcap.reader import make_reader
counts, schemas = {}, {}
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, validate_crcs=True)
    summary = reader.get_summary()
    assert summary is not None and summary.statistics.message_count == 60, summary
    for schema, channel, message in reader.iter_messages():
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        json.loads(schema.data)
        m = json.loads(message.data)
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        schemas[channel.topic] = schema.name
        if schema.name == "foxglove.PointCloud":
            n = len(base64.b64decode(m["data"]))
            assert n == m["point_stride"] * m["robotx"]["points"], (n, m["point_stride"])
            assert [f["name"] for f in m["fields"]][:4] == ["x", "y", "z", "intensity"]
        if schema.name == "foxglove.RawImage":
            assert len(base64.b64decode(m["data"])) == m["step"] * m["height"]
        if schema.name == "foxglove.LocationFix":
            assert abs(m["latitude"] + 33.724223) < 1e-9
        if schema.name == "foxglove.SceneUpdate":
            assert len(m["entities"]) == 3 and len(m["entities"][0]["lines"][0]["points"]) == 8
print(json.dumps({"counts": counts, "schemas": schemas}, sort_keys=True))
"#;

#[test]
fn the_pypi_mcap_reader_validates_our_files_with_crcs() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("py.mcap");
    write_sample(&path);
    let out = run_python(PY_VALIDATE, &path);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for t in ["nav/fix", "tracking/obstacles", "nav/state", "sensors/lidar", "sensors/camera", "sensors/hydrophones"] {
        assert_eq!(v["counts"][t], 10, "{t}: {out}");
    }
    // And a corrupted chunk must fail the CRC check: flip a byte in the middle of the file.
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xFF;
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, bytes).unwrap();
    let out = Command::new(python()).arg("-c").arg(PY_VALIDATE).arg(&bad).output().unwrap();
    assert!(!out.status.success(), "a corrupted file passed validation");
}

const PY_STREAM: &str = r#"
import sys
from mcap.stream_reader import StreamReader
from mcap.records import Message
n = 0
try:
    for r in StreamReader(open(sys.argv[1], "rb"), skip_magic=False).records:
        if isinstance(r, Message):
            n += 1
except Exception as e:
    print("stopped:", type(e).__name__, file=sys.stderr)
print(n)
"#;

#[test]
fn a_sigkilled_recorder_leaves_a_readable_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_robotx-bus-peer"))
        .arg("record")
        .arg(&path)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: plain kill(2) on our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGKILL) };
    let status = child.wait().unwrap();
    assert!(!status.success(), "the recorder was killed");
    let log = Log::read(&path).unwrap();
    assert!(log.truncated.is_some(), "a killed recorder writes no summary or footer");
    let navs = log.decode::<topic::NavState>().unwrap();
    assert!(navs.len() > 100, "only {} messages survived", navs.len());
    // Messages are complete and in order up to the cut.
    for (k, (t, m)) in navs.iter().enumerate() {
        assert_eq!(*t, k as u64 * 10_000_000);
        assert_eq!(m.stamp, Stamp(k as i64 * 10_000_000));
    }
    assert!(!log.decode_slice::<topic::LidarScan>().unwrap().is_empty());
    let py: usize = run_python(PY_STREAM, &path).trim().parse().unwrap();
    assert!(py >= log.messages.len(), "python read {py}, we read {}", log.messages.len());
}

#[test]
fn garbage_is_refused_with_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("junk.mcap");
    std::fs::write(&path, b"this is not a log at all").unwrap();
    let e = Log::read(&path).unwrap_err().to_string();
    assert!(e.contains("not an MCAP file"), "{e}");
    assert!(Log::read(&dir.path().join("missing.mcap")).is_err());
}

#[test]
fn a_recorder_that_falls_behind_drops_and_counts_but_never_blocks() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("behind.mcap");
    // A tiny budget: at most ~2 scans may wait for the writer.
    let opts = RecorderOptions { max_pending_bytes: 1 << 20, ..RecorderOptions::default() };
    let rec = Recorder::create(&path, opts).unwrap();
    let sink = rec.sink();
    let (meta, pts) = sample_scan(20_000);
    let mut accepted = 0u64;
    for k in 0..200 {
        let t = Stamp(k * 1_000_000);
        if sink.record_slice::<topic::LidarScan>(t, t, &meta, &pts) {
            accepted += 1;
        }
    }
    drop(sink);
    let s = rec.finish().unwrap();
    assert_eq!(s.received, 200);
    // Had the caller waited for the writer, nothing would have been dropped.
    assert!(s.dropped > 0, "the writer kept up with 200 scans handed over at once? {s:?}");
    assert_eq!(s.written + s.dropped, s.received, "{s:?}");
    assert_eq!(s.written, accepted);
    let log = Log::read(&path).unwrap();
    assert_eq!(log.decode_slice::<topic::LidarScan>().unwrap().len() as u64, accepted);
}

#[test]
fn replay_keeps_the_recorded_pace_or_goes_as_fast_as_possible() {
    use robotx_bus::log::{Pace, replay_to_bus};
    use robotx_bus::{Bus, BusConfig, CleanupGuard};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("paced.mcap");
    let rec = Recorder::create(&path, RecorderOptions::deterministic()).unwrap();
    let sink = rec.sink();
    // 6 s of navigation at 5 Hz: long enough that set-up time on a loaded machine (opening the
    // bus's services, seen near 1 s in CI) cannot pass for pacing or hide it.
    for k in 0..31 {
        let t = Stamp(k * 200_000_000);
        sink.record::<topic::NavState>(t, t, &NavState { stamp: t, ..Default::default() });
    }
    drop(sink);
    rec.finish().unwrap();
    let log = Log::read(&path).unwrap();
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let bus = Bus::new(&cfg, "replayer").unwrap();
    let timed = |pace| {
        let t0 = std::time::Instant::now();
        let counts = replay_to_bus(&bus, &log, pace, None).unwrap();
        (counts, t0.elapsed())
    };
    let (counts, fast) = timed(Pace::Fast);
    assert_eq!(counts, (31, 0));
    let (_, paced) = timed(Pace::Recorded(1.0));
    let (_, triple) = timed(Pace::Recorded(3.0));
    // Sleeps never end early, so the lower bounds are exact; the upper ones allow set-up time.
    assert!(paced >= Duration::from_millis(5990), "as recorded: {paced:?}");
    assert!(triple >= Duration::from_millis(1995), "three times: {triple:?}");
    assert!(triple + Duration::from_secs(2) < paced, "three times {triple:?}, as recorded {paced:?}");
    assert!(fast + Duration::from_secs(1) < triple, "fast {fast:?}, three times {triple:?}");
}
