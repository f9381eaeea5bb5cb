//! The main screen rendered on a software wgpu adapter (Mesa's lavapipe in CI:
//! `mesa-vulkan-drivers`) and compared pixel by pixel with the committed snapshots in
//! `tests/snapshots`: a change to what the operator sees fails here until the snapshot is
//! looked at and renewed (`UPDATE_SNAPSHOTS=1 cargo test -p robotx-groundstation --test snapshot`).
//!
//! The scene is the middle of a run: the boundary, the trail so far, buoys and hulls, a gate,
//! the helm's waypoints, bearings, the pinger's particles and ellipse, the objective, the camera
//! with a placard box and two colour votes, tasks, health and the link.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use robotx_bus::log::{FixedFormat, SliceFormat};
use robotx_groundstation::{CommandSink, Console};
use robotx_link::CommandKind;
use robotx_link::bridge::Received;
use robotx_msgs::*;

struct Nowhere;

impl CommandSink for Nowhere {
    fn send(&mut self, _: CommandKind, _: (f32, f32)) {}
}

/// The scene's UTC clock (the link panel's rates are measured on it).
const NOW_NS: i64 = 1_766_000_010_000_000_000;

fn clock() -> i64 {
    NOW_NS
}

fn p(x: f64, y: f64) -> Point2 {
    Point2 { x, y }
}

fn scene(s: &mut robotx_groundstation::BoatState) {
    s.briefing = Some(Briefing {
        course: FixedStr::truncated("robotx2014"),
        boundary: FixedVec::try_from_slice(&[p(-20.0, -60.0), p(160.0, -60.0), p(160.0, 70.0), p(-20.0, 70.0)])
            .unwrap(),
        ..Default::default()
    });
    // A lazy S from the start to (70, 10), 10 Hz.
    for k in 0..1200 {
        let t = k as f64 * 0.1;
        s.push_trail([t * 0.6, 12.0 * (t / 25.0).sin()]);
    }
    s.nav = Some(NavState {
        stamp: Stamp(120_000_000_000),
        pose: Pose2 { x: 72.0, y: 5.7, yaw: 0.35 },
        vx: 1.4,
        valid: true,
        ..Default::default()
    });
    let colours = [Colour::Red, Colour::Green, Colour::White, Colour::Black, Colour::Yellow, Colour::Blue];
    for k in 0..12u32 {
        let (x, y) = (20.0 + 10.0 * k as f64, if k % 2 == 0 { -15.0 } else { 20.0 } + (k as f64 * 1.7).sin() * 6.0);
        s.tracks
            .tracks
            .push(Track {
                id: 100 + k,
                position: p(x, y),
                colour: colours[k as usize % colours.len()],
                hits: 30,
                confidence: 0.9,
                ..Default::default()
            })
            .unwrap();
        let ring: Vec<Point2> = (0..8)
            .map(|j| j as f64 * std::f64::consts::TAU / 8.0)
            .map(|a| p(x + 2.0 * a.cos(), y + 2.0 * a.sin()))
            .collect();
        if k < 8 {
            s.obstacles
                .obstacles
                .push(Obstacle {
                    id: k,
                    feature_id: 100 + k,
                    polygon: FixedVec::try_from_slice(&ring).unwrap(),
                    buffer_m: 2.0,
                    colour: colours[k as usize % colours.len()],
                })
                .unwrap();
        }
    }
    s.gates
        .gates
        .push(Gate {
            id: 1,
            left: p(90.0, 8.0),
            right: p(90.0, -6.0),
            left_colour: Colour::Green,
            right_colour: Colour::Red,
            direction: 0.0,
            ..Default::default()
        })
        .unwrap();
    s.command = Some(HelmCommand {
        seq: 4,
        goal: HelmGoal::Waypoints,
        waypoints: FixedVec::try_from_slice(&[p(80.0, 4.0), p(110.0, 10.0), p(130.0, 40.0)]).unwrap(),
        speed: 1.5,
        avoid: true,
        ..Default::default()
    });
    let pinger = p(120.0, 45.0);
    for k in 0..12 {
        let at = p(40.0 + 4.0 * k as f64, -5.0 + k as f64);
        let azimuth = (pinger.y - at.y).atan2(pinger.x - at.x) + 0.02 * ((k % 3) as f64 - 1.0);
        s.bearings.push_back(Bearing {
            stamp: Stamp(k),
            azimuth,
            vehicle: Pose2 { x: at.x, y: at.y, yaw: 0.3 },
            ..Default::default()
        });
    }
    let mut cloud = PingerParticles { total: 5000, ..Default::default() };
    for k in 0..PingerParticles::DRAW {
        // A deterministic elongated cloud: a Halton-like spread along the last bearing.
        let (u, v) = ((k as f64 * 0.618_034).fract() - 0.5, (k as f64 * 0.754_878).fract() - 0.5);
        cloud.particles.push(p(pinger.x + 6.0 * u + 1.0 * v, pinger.y + 3.0 * u + 1.5 * v)).unwrap();
    }
    s.particles = Some(cloud);
    s.pinger = Some(PingerEstimate {
        position: pinger,
        covariance: [3.2, 1.4, 1.3],
        n_eff: 1800.0,
        bearings: 12,
        ..Default::default()
    });
    let (nc, ns) = (360usize, 21usize);
    let g: Vec<f32> = (0..nc * ns)
        .map(|k| {
            let (i, j) = (k / ns, k % ns);
            let d = ((i as f32 - 20.0 + 180.0).rem_euclid(360.0) - 180.0).abs();
            100.0 - d * 0.4 - (15.0 - j as f32).abs() * 2.0
        })
        .collect();
    s.helm_grid = Some((
        HelmGridMeta {
            courses: nc as u16,
            speeds: ns as u16,
            speed_max: 2.0,
            best_course: 20,
            best_speed: 15,
            ..Default::default()
        },
        g,
    ));
    s.thrust = Some(ThrustCommand { left: 0.42, right: 0.55, ..Default::default() });
    for (task, state, progress, detail) in [
        (TaskId::Navigation, TaskState::Done, 1.0, "both gates passed"),
        (TaskId::Acoustic, TaskState::Active, 0.6, "fusing bearings: 12"),
        (TaskId::Docking, TaskState::Pending, 0.0, ""),
    ] {
        s.tasks.insert(
            format!("{task:?}"),
            TaskStatus { task, state, progress, detail: FixedStr::truncated(detail), ..Default::default() },
        );
    }
    for (node, p99, ages) in [("lidar", 4_100_000, 0), ("helm", 2_900_000, 0), ("estop_chain", 40_000, 600)] {
        s.health.insert(
            node.into(),
            NodeHealth {
                node: FixedStr::truncated(node),
                ticks: 6000,
                tick_p99_ns: p99,
                ages,
                age_p99_ns: if ages > 0 { 58_300_000 } else { 0 },
                ..Default::default()
            },
        );
    }
    // A 320x180 frame: sky over water, a red and a green buoy, a white placard with a black
    // triangle; the detectors' output on that frame.
    let (w, h) = (320u32, 180u32);
    let mut px = vec![0u8; (w * h * 3) as usize];
    for y in 0..h {
        for x in 0..w {
            let i = ((y * w + x) * 3) as usize;
            let c: [u8; 3] = if y < 80 { [150, 190, 230] } else { [30, 70, 110] };
            let buoy = |cx: i32, cy: i32| (x as i32 - cx).pow(2) + (y as i32 - cy).pow(2) < 49;
            let c = if buoy(100, 95) {
                [200, 30, 30]
            } else if buoy(220, 97) {
                [30, 170, 60]
            } else if (140..180).contains(&x) && (40..80).contains(&y) {
                let (dx, dy) = (x as i32 - 160, y as i32 - 45);
                if (0..30).contains(&dy) && dx.abs() * 2 < dy { [10, 10, 10] } else { [245, 245, 245] }
            } else {
                c
            };
            px[i..i + 3].copy_from_slice(&c);
        }
    }
    let stamp = Stamp(119_933_333_333);
    s.camera = Some((
        CameraFrameMeta {
            stamp,
            seq: 1798,
            width: w,
            height: h,
            stride: w * 3,
            format: PixelFormat::Rgb8,
            ..Default::default()
        },
        px,
    ));
    s.placards.push_back(PlacardDetections {
        stamp,
        frame_seq: 1798,
        detections: FixedVec::try_from_slice(&[PlacardDetection {
            shape: Shape::Triangle,
            confidence: 0.91,
            bbox: [145, 44, 30, 32],
            bearing: 0.05,
        }])
        .unwrap(),
    });
    s.colours.push_back(ColourVotes {
        stamp,
        votes: FixedVec::try_from_slice(&[
            ColourVote { feature_id: 104, colour: Colour::Red, confidence: 0.9, u: 100.0, v: 95.0 },
            ColourVote { feature_id: 105, colour: Colour::Green, confidence: 0.85, u: 220.0, v: 97.0 },
        ])
        .unwrap(),
    });
    s.light = Some(LightSequence {
        colours: [Colour::Red, Colour::Green, Colour::Unknown],
        confidence: 0.5,
        ..Default::default()
    });
    // The link: nav at 10 Hz 12 ms on the way, the camera at 1 Hz 95 ms (the same frame).
    let (nav, (m, px)) = (s.nav.unwrap(), s.camera.clone().unwrap());
    let mut nav_bytes = Vec::new();
    <topic::NavState as FixedFormat>::encode(&nav, &mut nav_bytes).unwrap();
    let mut frame_bytes = Vec::new();
    <topic::CameraFrame as SliceFormat>::encode(&m, &px, &mut frame_bytes).unwrap();
    let trail = s.trail.clone();
    for k in 0..50i64 {
        let at = NOW_NS - 5_000_000_000 + k * 100_000_000;
        let r = Received { topic: "nav/state".into(), bytes: nav_bytes.clone(), sent_ns: Some(at - 12_000_000) };
        s.receive(&r, at);
        if k % 10 == 0 {
            let r =
                Received { topic: "sensors/camera".into(), bytes: frame_bytes.clone(), sent_ns: Some(at - 95_000_000) };
            s.receive(&r, at);
        }
    }
    s.trail = trail;
}

fn harness() -> Harness<'static, Console<Nowhere>> {
    let mut console = Console::new(Nowhere);
    console.clock = clock;
    scene(&mut console.state);
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .with_step_dt(0.05)
        .wgpu()
        .build_ui_state(|ui, c: &mut Console<Nowhere>| c.ui(ui), console)
}

#[test]
fn the_main_screen_in_auto_mode() {
    let mut h = harness();
    h.run_steps(4);
    h.snapshot("main_auto");
}

#[test]
fn the_main_screen_after_estop() {
    let mut h = harness();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, "E-STOP").click();
    h.run_steps(4);
    assert!(h.state().estop_pressed);
    h.snapshot("main_estop");
}
