//! The whole stack against the simulator's judge: each task of the 2014 course alone, the whole
//! course on random courses it has never seen, and a run with faults injected. Every sensor is
//! simulated with its noise and clutter; the stack sees only the announcement and its sensors.
//!
//! Seeds: the random courses here (7001-7003) are not the ones the mission was tuned on
//! (robotx2014 and seeds 0-39) nor the README's campaign (100-199).

use robotx::run::{RunOptions, RunReport, run};
use robotx::stack::StackConfig;
use robotx_msgs::TaskId;
use robotx_sim::Course;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::sensors::faults::{Fault, FaultKind, SensorId};

fn options(course: Course, order: Option<Vec<TaskId>>) -> RunOptions {
    let mut stack = StackConfig::embedded().unwrap();
    if let Some(o) = order {
        stack.plan.order = o;
    }
    let mut sensors = SensorConfig::robotx().unwrap();
    // Tests run side by side: one render thread each.
    sensors.camera.threads = 1;
    RunOptions {
        course,
        duration_s: None,
        wind_m_s: 3.0,
        seed: 1,
        sensors: Some(sensors),
        stack,
        faults: Vec::new(),
        stop_when_done: true,
        dump_frames: None,
        record: None,
        record_topics: Vec::new(),
    }
}

fn explain(r: &RunReport) -> String {
    let events: Vec<String> =
        r.events.iter().map(|e| format!("{:.1} s {:?} {:?} {}", e.time_s, e.task, e.state, e.detail)).collect();
    format!("{}\ncontacts: {:?}\nevents:\n{}", r.scorecard, r.contacts, events.join("\n"))
}

/// `task` alone on robotx2014: full points, no contact, the mission through.
fn one_task(task: TaskId) {
    let r = run(&options(Course::robotx2014().unwrap(), Some(vec![task])), |_| {}).unwrap();
    let s = r.scorecard.task(task).unwrap();
    assert!((s.score - s.max).abs() < 1e-9, "{task:?} short of full points:\n{}", explain(&r));
    assert!(r.contacts.is_empty(), "{task:?}: contacts:\n{}", explain(&r));
    assert!(r.mission_done, "{}", explain(&r));
}

#[test]
fn navigation_alone_at_full_points_without_contact() {
    one_task(TaskId::Navigation);
}

#[test]
fn acoustic_alone_at_full_points_without_contact() {
    one_task(TaskId::Acoustic);
}

#[test]
fn docking_alone_at_full_points_without_contact() {
    one_task(TaskId::Docking);
}

#[test]
fn light_buoy_alone_at_full_points_without_contact() {
    one_task(TaskId::LightBuoy);
}

#[test]
fn obstacles_alone_at_full_points_without_contact() {
    one_task(TaskId::Obstacles);
}

/// The whole course of random seed `seed`, the default plan.
fn whole_course(seed: u64) {
    let r = run(&options(Course::random(seed), None), |_| {}).unwrap();
    assert!(r.full_points(), "course {seed} short of full points:\n{}", explain(&r));
    assert!(r.contacts.is_empty(), "course {seed}: contacts:\n{}", explain(&r));
    assert!(r.simulated_s < r.course_run_time_s, "{}", explain(&r));
}

#[test]
fn random_course_7001_at_full_points_without_contact() {
    whole_course(7001);
}

#[test]
fn random_course_7002_at_full_points_without_contact() {
    whole_course(7002);
}

// A dense field: under the plain sum of the avoidance penalties the boat brushed buoys on its
// way across and back (3 contacts); it crosses clean with `avoid.others_share = 0.5`.
#[test]
fn random_course_7003_at_full_points_without_contact() {
    whole_course(7003);
}

// The GPS jump comes at 100 s, in the obstacle field of the default plan's round.
#[test]
fn the_course_is_completed_through_a_gps_jump_a_lidar_dropout_and_a_camera_blackout() {
    let mut o = options(Course::robotx2014().unwrap(), None);
    o.faults = vec![
        // In the first gate, the field and the light buoy's watch of the default plan's round.
        Fault { sensor: SensorId::Lidar, start_s: 20.0, duration_s: 2.0, kind: FaultKind::Dropout },
        Fault {
            sensor: SensorId::Gps,
            start_s: 100.0,
            duration_s: 5.0,
            kind: FaultKind::GpsJump { offset_m: [21.2, 21.2] },
        },
        Fault { sensor: SensorId::Camera, start_s: 200.0, duration_s: 3.0, kind: FaultKind::Dropout },
    ];
    let r = run(&o, |_| {}).unwrap();
    assert!(r.full_points(), "short of full points with faults:\n{}", explain(&r));
    assert!(r.contacts.is_empty(), "contacts with faults:\n{}", explain(&r));
}
