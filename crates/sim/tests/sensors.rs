//! The simulator's sensors on the bus: rates, formats, ground truth of lidar hits, clutter, and
//! faults scheduled from a course file.

use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_msgs::{FixQuality, GpsFix, Heading, LidarHits, LidarPoint, LidarScanMeta, topic};
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Catalogue, Course, Environment, SimNode, WAMV_BEAM_M};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

#[derive(Default)]
struct Seen {
    scans: Vec<(LidarScanMeta, Vec<LidarPoint>)>,
    hits: Vec<LidarHits>,
    fixes: Vec<GpsFix>,
    headings: Vec<Heading>,
}

fn lidar_and_gnss_only() -> SensorConfig {
    let mut c = SensorConfig::robotx().unwrap();
    c.enabled.camera = false;
    c.enabled.hydrophones = false;
    c
}

fn run(course: &Course, config: SensorConfig, seconds: f64) -> Seen {
    let calib = Calibration::wamv().unwrap();
    let (sim, _) = SimNode::with_sensors(course, Environment::CALM, config, &calib, 7).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    let seen: Rc<RefCell<Seen>> = Rc::default();
    let s = seen.clone();
    ls.tap_slice::<topic::LidarScan>(move |_, m, p| s.borrow_mut().scans.push((*m, p.to_vec()))).unwrap();
    let s = seen.clone();
    ls.tap::<topic::LidarHits>(move |_, m| s.borrow_mut().hits.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::Fix>(move |_, m| s.borrow_mut().fixes.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::Heading>(move |_, m| s.borrow_mut().headings.push(*m)).unwrap();
    ls.run_for(Duration::from_secs_f64(seconds));
    drop(ls);
    Rc::try_unwrap(seen).ok().unwrap().into_inner()
}

#[test]
fn sensors_publish_at_their_rates_with_truth_of_what_the_lidar_hit() {
    let course = Course::robotx2014().unwrap();
    let seen = run(&course, lidar_and_gnss_only(), 3.0);
    // 10 Hz lidar, 20 Hz fixes and headings (minus the latency at the end).
    assert_eq!(seen.scans.len(), 30);
    assert_eq!(seen.hits.len(), 30);
    assert!((58..=60).contains(&seen.fixes.len()), "{} fixes", seen.fixes.len());
    assert!((58..=60).contains(&seen.headings.len()));
    assert!(seen.fixes.iter().all(|f| f.quality == FixQuality::Simulated));
    for ((meta, pts), hits) in seen.scans.iter().zip(&seen.hits) {
        assert_eq!(meta.points as usize, pts.len());
        assert_eq!((hits.seq, hits.stamp), (meta.seq, meta.stamp));
        assert!((meta.stamp_end.0 - meta.stamp.0 - 99_946_667).abs() < 1000, "sweep of 0.1 s");
        assert!(pts.iter().all(|p| p.range() <= 130.0 && p.ring < 16 && p.time >= 0.0 && p.time < 0.1));
        let on_objects: u32 = hits.objects.iter().map(|h| h.points).sum();
        assert_eq!(on_objects + hits.water_points + hits.shore_points, meta.points);
        assert!(hits.water_points > 0 && hits.shore_points > 0, "{hits:?}");
    }
    // The first gate (25 m ahead, 7 m either side) is seen in every scan.
    let world = robotx_sim::SimWorld::robotx(&course, Environment::CALM).unwrap();
    let gate: Vec<u32> = world
        .objects()
        .iter()
        .enumerate()
        .filter(|(_, o)| o.path.starts_with("tasks.navigation.gates[0]"))
        .map(|(i, _)| i as u32)
        .collect();
    assert_eq!(gate.len(), 2);
    for hits in &seen.hits {
        for g in &gate {
            assert!(hits.objects.iter().any(|h| h.object == *g && h.points >= 2), "gate buoy {g} unseen: {hits:?}");
        }
    }
}

#[test]
fn water_and_shore_clutter_is_weak_and_buoys_are_strong() {
    let course = Course::robotx2014().unwrap();
    let seen = run(&course, lidar_and_gnss_only(), 1.0);
    let (meta, pts) = &seen.scans[5];
    assert!(meta.points > 500);
    // Mount 1.8 m up: points near the water level are water (weak) unless they are buoys.
    let low: Vec<&LidarPoint> = pts.iter().filter(|p| p.z < -1.7 && p.range_xy() < 15.0).collect();
    assert!(!low.is_empty());
    assert!(low.iter().all(|p| p.intensity < 12.0), "strong return off the water");
    let strong = pts.iter().filter(|p| p.intensity > 100.0).count();
    assert!(strong > 10, "{strong} strong points");
}

#[test]
fn faults_from_the_course_file_drop_and_freeze_sensors() {
    let text = format!(
        "{}\n{}",
        robotx_sim::course::ROBOTX2014_TOML,
        r#"
[[faults]]
sensor = "lidar"
start_s = 0.95
duration_s = 0.5
kind = { type = "dropout" }

[[faults]]
sensor = "gps"
start_s = 2.0
duration_s = 0.5
kind = { type = "frozen" }

[[faults]]
sensor = "gps"
start_s = 2.5
duration_s = 1.0
kind = { type = "gps_jump", offset_m = [30.0, 0.0] }
"#
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("faulty.toml");
    std::fs::write(&path, text).unwrap();
    let course = Course::from_file(&path, &Catalogue::robotx().unwrap(), WAMV_BEAM_M).unwrap();
    let seen = run(&course, lidar_and_gnss_only(), 4.0);
    // Lidar turns end every 0.1 s; those ending in [0.95, 1.45) are lost.
    let ends: Vec<f64> = seen.scans.iter().map(|(m, _)| m.stamp_end.secs_f64()).collect();
    assert!(ends.iter().all(|t| !(0.95..1.45).contains(t)), "{ends:?}");
    assert_eq!(seen.scans.len(), 40 - 5);
    // GPS frozen: identical positions in [2.0, 2.5); then 30 m east for a second.
    let frozen: Vec<&GpsFix> = seen.fixes.iter().filter(|f| (2.0..2.5).contains(&f.stamp.secs_f64())).collect();
    assert!(frozen.len() >= 9 && frozen.windows(2).all(|w| w[0].lat_deg == w[1].lat_deg));
    // A frozen receiver repeats its fix: flagged stale, as the driver flags a repeated fix time.
    assert!(frozen.iter().all(|f| f.stale));
    assert!(seen.fixes.iter().filter(|f| f.stamp.secs_f64() < 1.9).all(|f| !f.stale));
    let o = course.origin;
    let east = |f: &GpsFix| o.to_enu(f.lat_deg, f.lon_deg).0;
    let jumped: Vec<f64> = seen.fixes.iter().filter(|f| (2.6..3.4).contains(&f.stamp.secs_f64())).map(east).collect();
    assert!(jumped.iter().all(|e| (*e - 30.0).abs() < 3.0), "{jumped:?}");
    let after: Vec<f64> = seen.fixes.iter().filter(|f| f.stamp.secs_f64() >= 3.5).map(east).collect();
    assert!(after.iter().all(|e| e.abs() < 3.0));
}

#[test]
fn a_bad_fault_is_refused_naming_the_field() {
    let text = format!(
        "{}\n[[faults]]\nsensor = \"camera\"\nstart_s = 1.0\nduration_s = 1.0\nkind = {{ type = \"gps_jump\", offset_m = [1.0, 0.0] }}\n",
        robotx_sim::course::ROBOTX2014_TOML
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let e = Course::from_file(&path, &Catalogue::robotx().unwrap(), WAMV_BEAM_M).unwrap_err().to_string();
    assert!(e.contains("faults[0].kind"), "{e}");
}

/// Power at `f` Hz of channel `ch` over `n` samples from `start` (a one-bin DFT).
fn tone_power(samples: &[i16], channels: usize, ch: usize, start: usize, n: usize, f: f64, fs: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for i in 0..n {
        let x = samples[(start + i) * channels + ch] as f64;
        let w = std::f64::consts::TAU * f * i as f64 / fs;
        re += x * w.cos();
        im += x * w.sin();
    }
    (re * re + im * im) / (n * n) as f64
}

#[test]
fn hydrophones_stream_continuous_blocks_with_pings_every_two_seconds() {
    let course = Course::robotx2014().unwrap();
    let mut config = SensorConfig::robotx().unwrap();
    config.enabled.camera = false;
    config.enabled.lidar = false;
    let calib = Calibration::wamv().unwrap();
    let (sim, _) = SimNode::with_sensors(&course, Environment::CALM, config, &calib, 3).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    type Blocks = Vec<(robotx_msgs::HydrophoneBlockMeta, Vec<i16>)>;
    let blocks: Rc<RefCell<Blocks>> = Rc::default();
    let b = blocks.clone();
    ls.tap_slice::<topic::Hydrophones>(move |_, m, s| b.borrow_mut().push((*m, s.to_vec()))).unwrap();
    ls.run_for(Duration::from_secs_f64(5.0));
    drop(ls);
    let blocks = blocks.borrow();
    assert_eq!(blocks.len(), 50);
    let mut all = Vec::new();
    for (i, (m, s)) in blocks.iter().enumerate() {
        assert_eq!((m.channels, m.samples_per_channel, m.gap_samples), (4, 25_000, 0));
        assert_eq!(m.stamp, robotx_msgs::Stamp::from_secs_f64(0.1 * i as f64));
        assert_eq!(s.len(), 100_000);
        all.extend_from_slice(s);
    }
    // The 37 kHz ping: find the loudest 4 ms windows; two of them, 2 s apart.
    let fs = 250e3;
    let win = 1000;
    let powers: Vec<f64> =
        (0..all.len() / 4 / win).map(|k| tone_power(&all, 4, 1, k * win, win, 37_000.0, fs)).collect();
    let median = {
        let mut p = powers.clone();
        p.sort_by(f64::total_cmp);
        p[p.len() / 2]
    };
    let loud: Vec<usize> = (0..powers.len()).filter(|&k| powers[k] > 20.0 * median).collect();
    assert!(!loud.is_empty(), "no ping above the noise");
    let first = loud[0];
    assert!(loud.iter().any(|&k| (k as i64 - first as i64 - 500).abs() <= 1), "no ping 2 s later: {loud:?}");
    assert!(loud.iter().all(|&k| (k - first) % 500 <= 1 || (k - first) % 500 >= 499), "{loud:?}");
}

#[test]
fn camera_frames_arrive_at_ten_hertz_and_a_dropout_loses_them() {
    let text = format!(
        "{}\n[[faults]]\nsensor = \"camera\"\nstart_s = 0.5\nduration_s = 0.3\nkind = {{ type = \"dropout\" }}\n",
        robotx_sim::course::ROBOTX2014_TOML
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("camera_fault.toml");
    std::fs::write(&path, text).unwrap();
    let course = Course::from_file(&path, &Catalogue::robotx().unwrap(), WAMV_BEAM_M).unwrap();
    let mut config = SensorConfig::robotx().unwrap();
    (config.enabled.lidar, config.enabled.hydrophones, config.enabled.gnss) = (false, false, false);
    let calib = Calibration::wamv().unwrap();
    let (sim, _) = SimNode::with_sensors(&course, Environment::CALM, config, &calib, 3).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    let frames: Rc<RefCell<Vec<(robotx_msgs::CameraFrameMeta, u64)>>> = Rc::default();
    let f = frames.clone();
    ls.tap_slice::<topic::CameraFrame>(move |_, m, px| {
        let sum: u64 = px.iter().step_by(97).map(|&b| b as u64).sum();
        f.borrow_mut().push((*m, sum))
    })
    .unwrap();
    ls.run_for(Duration::from_secs_f64(2.0));
    drop(ls);
    let frames = frames.borrow();
    // Frames at 0.15, 0.25, .. 1.95 s: 19, minus the three in [0.5, 0.8).
    let stamps: Vec<f64> = frames.iter().map(|(m, _)| m.stamp.secs_f64()).collect();
    assert_eq!(frames.len(), 16, "{stamps:?}");
    assert!(stamps.iter().all(|t| !(0.5..0.8).contains(t)));
    for (m, sum) in frames.iter() {
        assert_eq!((m.width, m.height, m.stride), (1280, 720, 1280 * 3));
        assert_eq!(m.camera.as_str(), "front");
        assert!(*sum > 0);
    }
    // Noise and exposure make every frame differ.
    assert!(frames.windows(2).all(|w| w[0].1 != w[1].1));
}

/// Mean absolute difference of the top-left 64x64 patch (sky) between consecutive frames.
fn sky_flicker(a: &[u8], b: &[u8]) -> f64 {
    let mut sum = 0u64;
    for y in 0..64 {
        for x in 0..64 * 3 {
            let i = y * 1280 * 3 + x;
            sum += (a[i] as i64 - b[i] as i64).unsigned_abs();
        }
    }
    sum as f64 / (64.0 * 64.0 * 3.0)
}

#[test]
fn noise_bursts_raise_the_gps_and_camera_noise_only_while_they_last() {
    let text = format!(
        "{}\n{}",
        robotx_sim::course::ROBOTX2014_TOML,
        r#"
[[faults]]
sensor = "gps"
start_s = 2.0
duration_s = 2.0
kind = { type = "noise_burst", gain = 10.0 }

[[faults]]
sensor = "camera"
start_s = 0.6
duration_s = 0.5
kind = { type = "noise_burst", gain = 8.0 }
"#
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bursts.toml");
    std::fs::write(&path, text).unwrap();
    let course = Course::from_file(&path, &Catalogue::robotx().unwrap(), WAMV_BEAM_M).unwrap();
    let mut config = SensorConfig::robotx().unwrap();
    (config.enabled.lidar, config.enabled.hydrophones) = (false, false);
    config.camera.auto_exposure = false;
    config.camera.exposure_jitter = 0.0;
    let calib = Calibration::wamv().unwrap();
    let (sim, _) = SimNode::with_sensors(&course, Environment::CALM, config, &calib, 5).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    type Frames = Vec<(f64, Vec<u8>)>;
    let frames: Rc<RefCell<Frames>> = Rc::default();
    let f = frames.clone();
    ls.tap_slice::<topic::CameraFrame>(move |_, m, px| f.borrow_mut().push((m.stamp.secs_f64(), px.to_vec()))).unwrap();
    let fixes: Rc<RefCell<Vec<GpsFix>>> = Rc::default();
    let g = fixes.clone();
    ls.tap::<topic::Fix>(move |_, m| g.borrow_mut().push(*m)).unwrap();
    ls.run_for(Duration::from_secs_f64(6.0));
    drop(ls);
    // GPS: fix-to-fix steps (the white part of the error) ten times larger in the burst.
    let o = course.origin;
    let fixes = fixes.borrow();
    let step_rms = |lo: f64, hi: f64| {
        let e: Vec<(f64, f64)> = fixes
            .iter()
            .filter(|f| (lo..hi).contains(&f.stamp.secs_f64()))
            .map(|f| o.to_enu(f.lat_deg, f.lon_deg))
            .collect();
        let s: f64 = e.windows(2).map(|w| (w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sum();
        (s / (e.len() - 1) as f64).sqrt()
    };
    let (calm, burst, after) = (step_rms(0.1, 2.0), step_rms(2.05, 4.0), step_rms(4.05, 6.0));
    assert!(burst > 6.0 * calm && burst > 6.0 * after, "steps {calm} {burst} {after} m");
    // Camera: the sky patch flickers more between frames inside the burst.
    let frames = frames.borrow();
    let flicker = |lo: f64, hi: f64| {
        let in_win: Vec<&(f64, Vec<u8>)> = frames.iter().filter(|(t, _)| (lo..hi).contains(t)).collect();
        in_win.windows(2).map(|w| sky_flicker(&w[0].1, &w[1].1)).sum::<f64>() / (in_win.len() - 1) as f64
    };
    let (quiet, noisy) = (flicker(1.2, 2.0), flicker(0.6, 1.1));
    assert!(noisy > 4.0 * quiet, "sky flicker {quiet} vs {noisy}");
}
