//! The dock fitter on one simulated VLP-16 scan: a random course's dock (seed 3) seen from 15 m
//! in front, 20 degrees off its axis, the scan culled and put in the world as the node does.
//! Times a tracked fit (from the previous scan's pose: the per-scan case) and an acquisition
//! (no previous fit: every start). (Not run in CI: `cargo bench -p robotx-lidar --bench dock`.)

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_lidar::cull::cull;
use robotx_lidar::dock::DockConfig;
use robotx_lidar::math::Transform;
use robotx_lidar::world::to_world;
use robotx_lidar::{DockFitter, DockModel};
use robotx_msgs::{NavState, Region, Stamp, topic};
use robotx_nav::NavPose;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Course, Environment, SimNode};
use std::cell::RefCell;
use std::hint::black_box;
use std::rc::Rc;
use std::time::Duration;

/// One scan's culled points in the world (east, north, height) and the sensor's position.
type Scan = (Vec<[f64; 3]>, [f64; 2]);

/// One scan and a docking area, a 50 m square about the dock.
fn scene() -> Option<(Vec<[f64; 3]>, [f64; 2], Region)> {
    let mut course = Course::random(3);
    let d = course.tasks.docking.dock.clone();
    let (s, c) = d.yaw_rad.sin_cos();
    let off = 20f64.to_radians();
    let at = [-15.0 * off.cos(), 15.0 * off.sin()];
    course.start.x_m = d.position_m[0] + c * at[0] - s * at[1];
    course.start.y_m = d.position_m[1] + s * at[0] + c * at[1];
    course.start.yaw_rad = d.yaw_rad - off;
    let calib = Calibration::wamv().ok()?;
    let mut sensors = SensorConfig::robotx().ok()?;
    sensors.enabled.camera = false;
    sensors.enabled.hydrophones = false;
    let (sim, _) = SimNode::with_sensors(&course, Environment::CALM, sensors, &calib, 1).ok()?;
    let mut ls = LockStep::new();
    ls.add(sim).ok()?;
    let nav: Rc<RefCell<Option<NavState>>> = Rc::default();
    let n2 = nav.clone();
    ls.tap::<topic::TruthNav>(move |_, m| *n2.borrow_mut() = Some(*m)).ok()?;
    let out: Rc<RefCell<Option<Scan>>> = Rc::default();
    let o2 = out.clone();
    let cull_params = DockConfig::default().cull.params();
    ls.tap_slice::<topic::LidarScan>(move |_, meta, points| {
        let Some(n) = *nav.borrow() else { return };
        let pose = NavPose::from_state(&n);
        let level = Transform::level_from_sensor(&meta.mount, 0.0, 0.0);
        let mut kept = Vec::new();
        cull(points, &cull_params, &level, &mut kept);
        let world = kept
            .iter()
            .map(|p| {
                let w = to_world(&pose.at(Stamp(meta.stamp.0 + (p.time as f64 * 1e9) as i64)), p.p);
                [w[0], w[1], p.p[2] as f64]
            })
            .collect();
        *o2.borrow_mut() = Some((world, to_world(&pose, [meta.mount.x, meta.mount.y, 0.0])));
    })
    .ok()?;
    ls.run_for(Duration::from_secs_f64(1.05));
    drop(ls);
    let (points, sensor) = out.borrow_mut().take()?;
    let centre = [d.position_m[0] + 4.0 * c, d.position_m[1] + 4.0 * s];
    let r = 25.0;
    let area = Region::from_corners(&[
        [centre[0] - r, centre[1] - r],
        [centre[0] + r, centre[1] - r],
        [centre[0] + r, centre[1] + r],
        [centre[0] - r, centre[1] + r],
    ]);
    Some((points, sensor, area))
}

fn bench(c: &mut Criterion) {
    let Some((points, sensor, area)) = scene() else { return };
    let config = DockConfig::default();
    let Ok(mut fitter) = DockFitter::new(DockModel::default(), config.fit) else { return };
    let first = fitter.fit(&points, sensor, &area);
    eprintln!("{} culled points; acquired: {first:?}", points.len());
    c.bench_function("dock_fit_tracked", |b| b.iter(|| black_box(fitter.fit(black_box(&points), sensor, &area))));
    c.bench_function("dock_fit_acquired", |b| {
        b.iter(|| {
            fitter.reset();
            black_box(fitter.fit(black_box(&points), sensor, &area))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
