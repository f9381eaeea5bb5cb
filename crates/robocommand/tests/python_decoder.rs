//! The independent check of `proto/robocommand.proto` against the hand-written prost mirror:
//! Debian's `protoc` generates Python from the `.proto`, PyPI `protobuf` decodes what Rust
//! encoded (every field compared), and encodes a course that Rust decodes.
//!
//! Needs `protoc` (Debian `protobuf-compiler`) and a Python with `google.protobuf`
//! (`ROBOTX_PYTHON`, else a venv made once under the target dir with `protobuf==4.21.12`); a
//! missing `protoc` or Python fails the test with what to install.

mod common;

use prost::Message;
use robotx_robocommand::convert;
use robotx_robocommand::proto::{self, rx_report, task_report::Body};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

const PROTO_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/proto");
const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/decode.py");

fn python() -> PathBuf {
    // ROBOTX_PYTHON (CI's venv), else a venv with the pinned runtime made once under the target
    // dir, as the MCAP tests make theirs.
    let p = robotx_bus::testing::python_with(Path::new(env!("CARGO_TARGET_TMPDIR")), &["protobuf==4.21.12"])
        .unwrap_or_else(|e| panic!("a Python with PyPI protobuf==4.21.12: {e}"));
    let ok = Command::new(&p).args(["-c", "import google.protobuf"]).output().map(|o| o.status.success());
    assert!(
        matches!(ok, Ok(true)),
        "{} cannot import google.protobuf: set ROBOTX_PYTHON to a Python with PyPI protobuf==4.21.12 \
         (python3 -m venv /tmp/venv-rc && /tmp/venv-rc/bin/pip install protobuf==4.21.12)",
        p.display()
    );
    p
}

/// protoc --python_out into `dir`.
fn generate(dir: &Path) {
    let protoc = std::env::var("PROTOC").unwrap_or_else(|_| "protoc".into());
    let out = Command::new(&protoc)
        .arg(format!("-I{PROTO_DIR}"))
        .arg(format!("--python_out={}", dir.display()))
        .arg("robocommand.proto")
        .current_dir(PROTO_DIR)
        .output()
        .unwrap_or_else(|e| panic!("running {protoc}: {e} (Debian: apt-get install protobuf-compiler)"));
    assert!(out.status.success(), "protoc failed:\n{}", String::from_utf8_lossy(&out.stderr));
}

fn py(dir: &Path, args: &[&str]) -> String {
    let out = Command::new(python()).arg(SCRIPT).arg(dir).args(args).output().expect("running python");
    assert!(out.status.success(), "decode.py {args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn decode_in_python(dir: &Path, ty: &str, bytes: &[u8]) -> Value {
    let f = dir.join(format!("{ty}-{}.bin", bytes.len()));
    std::fs::write(&f, bytes).unwrap();
    let v: Value = serde_json::from_str(&py(dir, &["decode", ty, f.to_str().unwrap()])).unwrap();
    eprintln!("python protobuf {}", v["protobuf"]);
    v["message"].clone()
}

fn ts(t: &Option<proto::Timestamp>) -> Value {
    t.map_or(Value::Null, |t| json!({"seconds": t.seconds, "nanos": t.nanos}))
}
fn ll(p: &proto::LatLng) -> Value {
    json!({"latitude": p.latitude, "longitude": p.longitude})
}
fn area(a: &Option<proto::Area>) -> Value {
    a.as_ref().map_or(Value::Null, |a| json!({"corners": a.corners.iter().map(ll).collect::<Vec<_>>()}))
}

fn course_json(c: &proto::RxCourse) -> Value {
    json!({
        "course_id": c.course_id, "pinger_frequency_hz": c.pinger_frequency_hz,
        "boundary": c.boundary.iter().map(ll).collect::<Vec<_>>(), "sent_at": ts(&c.sent_at),
        "run_time_s": c.run_time_s,
        "tasks": c.tasks.iter().map(|t| json!({"task": t.task, "area": area(&t.area), "time_limit_s": t.time_limit_s})).collect::<Vec<_>>(),
        "gate_left": c.gate_left, "gate_right": c.gate_right, "dock_symbol": c.dock_symbol,
        "dock_dwell_s": c.dock_dwell_s, "entry_colour": c.entry_colour, "exit_colour": c.exit_colour,
        "entry_area": area(&c.entry_area), "exit_area": area(&c.exit_area),
        "origin": c.origin.map_or(Value::Null, |o| json!({"latitude": o.latitude, "longitude": o.longitude, "altitude_m": o.altitude_m})),
    })
}

fn task_report_json(r: &proto::TaskReport) -> Value {
    let (mut nav, mut ac, mut dock, mut light, mut obs) =
        (Value::Null, Value::Null, Value::Null, Value::Null, Value::Null);
    let which = match &r.body {
        Some(Body::Navigation(_)) => {
            nav = json!({});
            "navigation"
        }
        Some(Body::Acoustic(a)) => {
            ac = json!({"position": a.position.as_ref().map_or(Value::Null, ll), "colour": a.colour});
            "acoustic"
        }
        Some(Body::Docking(d)) => {
            dock = json!({"shape": d.shape, "bay": d.bay});
            "docking"
        }
        Some(Body::LightBuoy(l)) => {
            light = json!({"sequence": l.sequence});
            "light_buoy"
        }
        Some(Body::Obstacles(_)) => {
            obs = json!({});
            "obstacles"
        }
        None => unreachable!(),
    };
    json!({"navigation": nav, "acoustic": ac, "docking": dock, "light_buoy": light, "obstacles": obs,
        "confidence": r.confidence, "text": r.text, "oneof body": which})
}

fn report_json(r: &proto::RxReport) -> Value {
    let (hb, tr, which) = match r.body.as_ref().unwrap() {
        rx_report::Body::Heartbeat(h) => (
            json!({"state": h.state, "latitude": h.latitude, "longitude": h.longitude, "speed_mps": h.speed_mps,
                "heading_deg": h.heading_deg, "roll_deg": h.roll_deg, "pitch_deg": h.pitch_deg,
                "altitude_m": h.altitude_m, "depth_m": h.depth_m, "current_task": h.current_task,
                "vehicle_type": h.vehicle_type}),
            Value::Null,
            "heartbeat",
        ),
        rx_report::Body::TaskReport(t) => (Value::Null, task_report_json(t), "task_report"),
    };
    json!({"team_id": r.team_id, "vehicle_id": r.vehicle_id, "seq": r.seq, "sent_at": ts(&r.sent_at),
        "heartbeat": hb, "task_report": tr, "run_id": r.run_id, "oneof body": which})
}

/// f32 fields come back as Python floats of the f32's value: compare as f32.
fn same(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut kx: Vec<_> = x.keys().collect();
            let mut ky: Vec<_> = y.keys().collect();
            kx.sort();
            ky.sort();
            assert_eq!(kx, ky, "fields of {path}");
            for k in kx {
                same(&x[k], &y[k], &format!("{path}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "length of {path}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                same(p, q, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(x), Value::Number(y)) if x.is_f64() || y.is_f64() => {
            assert_eq!(x.as_f64(), y.as_f64(), "{path}");
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn python_decodes_what_rust_encodes_field_by_field() {
    let dir = tempfile::tempdir().unwrap();
    generate(dir.path());
    let course = convert::course_from_briefing(&common::briefing()).unwrap();
    let got = decode_in_python(dir.path(), "RxCourse", &course.encode_to_vec());
    same(&got, &course_json(&course), "RxCourse");

    let hb = proto::Heartbeat {
        state: proto::VehicleState::Auto as i32,
        latitude: -33.7231234567891,
        longitude: 150.6801234567891,
        speed_mps: 1.75,
        heading_deg: 271.125,
        roll_deg: -1.5,
        pitch_deg: 0.25,
        altitude_m: 0.0,
        depth_m: 0.0,
        current_task: proto::Task::LightBuoy as i32,
        vehicle_type: proto::VehicleType::Usv as i32,
    };
    let bodies = [
        rx_report::Body::Heartbeat(hb),
        rx_report::Body::TaskReport(proto::TaskReport {
            body: Some(Body::Navigation(proto::NavigationReport {})),
            confidence: 1.0,
            text: "both gates".into(),
        }),
        rx_report::Body::TaskReport(proto::TaskReport {
            body: Some(Body::Acoustic(proto::AcousticReport {
                position: Some(proto::LatLng { latitude: -33.72345678901, longitude: 150.68012345678 }),
                colour: proto::Colour::Yellow as i32,
            })),
            confidence: 0.8125,
            text: "pinger by the yellow buoy".into(),
        }),
        rx_report::Body::TaskReport(proto::TaskReport {
            body: Some(Body::Docking(proto::DockingReport { shape: proto::Shape::Triangle as i32, bay: 2 })),
            confidence: 0.6,
            text: String::new(),
        }),
        rx_report::Body::TaskReport(proto::TaskReport {
            body: Some(Body::LightBuoy(proto::LightBuoyReport {
                sequence: vec![proto::Colour::Red as i32, proto::Colour::Blue as i32, proto::Colour::Green as i32],
            })),
            confidence: 0.9,
            text: "rbg".into(),
        }),
        rx_report::Body::TaskReport(proto::TaskReport {
            body: Some(Body::Obstacles(proto::ObstaclesReport {})),
            confidence: 0.0,
            text: "ünïcode ✓".into(),
        }),
    ];
    for (i, body) in bodies.into_iter().enumerate() {
        let r = proto::RxReport {
            team_id: "aus".into(),
            vehicle_id: "wamv".into(),
            seq: u64::MAX - 5 + i as u64,
            sent_at: Some(proto::Timestamp { seconds: 1_700_000_000 + i as i64, nanos: 999_999_999 }),
            body: Some(body),
            run_id: format!("aus-run-{i}"),
        };
        let got = decode_in_python(dir.path(), "RxReport", &r.encode_to_vec());
        same(&got, &report_json(&r), &format!("RxReport {i}"));
    }
}

#[test]
fn rust_decodes_what_python_encodes() {
    let dir = tempfile::tempdir().unwrap();
    generate(dir.path());
    let f = dir.path().join("course.bin");
    py(dir.path(), &["encode-course", f.to_str().unwrap()]);
    let c: proto::RxCourse = convert::decode("RxCourse", &std::fs::read(&f).unwrap()).unwrap();
    assert_eq!(c.course_id, "python-course");
    assert_eq!(c.pinger_frequency_hz, 25000.5);
    assert_eq!(c.run_time_s, 1200.0);
    let corners: Vec<(f64, f64)> = c.boundary.iter().map(|p| (p.latitude, p.longitude)).collect();
    assert_eq!(corners, [(-33.7240, 150.6790), (-33.7240, 150.6810), (-33.7225, 150.6810), (-33.7240, 150.6790)]);
    assert_eq!(c.sent_at, Some(proto::Timestamp { seconds: 1_700_000_000, nanos: 250 }));
    assert_eq!(c.tasks.len(), 1);
    assert_eq!(c.tasks[0].task, proto::Task::Docking as i32);
    assert_eq!(c.tasks[0].time_limit_s, 300.0);
    assert_eq!(c.tasks[0].area.as_ref().unwrap().corners.len(), 3);
    assert_eq!(
        (c.gate_left, c.gate_right, c.dock_symbol, c.entry_colour, c.exit_colour),
        (
            proto::Colour::Green as i32,
            proto::Colour::Red as i32,
            proto::Shape::Cross as i32,
            proto::Colour::White as i32,
            proto::Colour::Black as i32
        )
    );
    assert_eq!(c.dock_dwell_s, 4.0);
    assert_eq!(c.origin, Some(proto::GeoOrigin { latitude: -33.7240, longitude: 150.6790, altitude_m: 2.0 }));
    assert_eq!((c.entry_area.as_ref(), c.exit_area.as_ref()), (None, None));
    // And it is a briefing: closed boundary opened, areas in ENU about the origin.
    let b = convert::briefing_from_course(&c).unwrap();
    assert_eq!(b.boundary.len(), 3);
    assert!(b.boundary.as_slice()[0].x.abs() < 1e-9 && b.boundary.as_slice()[0].y.abs() < 1e-9);
    assert!((b.boundary.as_slice()[1].x - 185.3).abs() < 1.0, "{:?}", b.boundary);
    assert_eq!(b.dock_symbol, robotx_msgs::Shape::Cross);
    assert_eq!(b.stamp, robotx_msgs::Stamp(1_700_000_000_000_000_250));
}
