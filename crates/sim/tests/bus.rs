//! The simulator on the bus under LockStep: thrust in from another node, ground truth out, the
//! judge fed, deterministic.

use robotx_bus::LockStep;
use robotx_bus::log::{Log, Recorder, RecorderOptions, record_lockstep};
use robotx_msgs::{Stamp, TaskId, topic};
use robotx_sim::{Course, Environment, Helmsman, JudgeView, Judged, Placed, SimNode};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

fn run(
    seconds: u64,
    stop_at: f64,
    record: Option<&std::path::Path>,
) -> (Vec<(Stamp, f64, f64)>, robotx_sim::Scorecard) {
    let (track, card, _) = run_on(Course::robotx2014().unwrap(), seconds, stop_at, record);
    (track, card)
}

fn run_on(
    course: Course,
    seconds: u64,
    stop_at: f64,
    record: Option<&std::path::Path>,
) -> (Vec<(Stamp, f64, f64)>, robotx_sim::Scorecard, Judged) {
    let (sim, handle) = SimNode::new(&course, Environment::CALM).unwrap();
    let mut ls = LockStep::new();
    ls.add(Helmsman::new(move |t| (t < stop_at).then_some((1.0, 1.0)))).unwrap();
    ls.add(robotx_drivers::estop::EStopChain::new(robotx_drivers::estop::ChainParams::default())).unwrap();
    ls.add(sim).unwrap();
    let (view, judged) = JudgeView::new();
    ls.add(view).unwrap();
    let track: Rc<RefCell<Vec<(Stamp, f64, f64)>>> = Rc::default();
    let t2 = track.clone();
    ls.tap::<topic::TruthNav>(move |_, m| t2.borrow_mut().push((m.stamp, m.pose.x, m.pose.y))).unwrap();
    let rec = record.map(|p| Recorder::create(p, RecorderOptions::deterministic()).unwrap());
    if let Some(r) = &rec {
        record_lockstep(&mut ls, &r.sink()).unwrap();
    }
    ls.run_for(Duration::from_secs(seconds));
    drop(ls);
    if let Some(r) = rec {
        r.finish().unwrap();
    }
    let v = track.borrow().clone();
    (v, handle.scorecard(), judged.snapshot())
}

#[test]
fn the_judges_log_keeps_the_true_track_at_2_hz_and_every_contact() {
    // A buoy in the port pontoon's way east from the start (on the centre line it would pass
    // between the hulls): the boat at ~1.5 m/s meets it after ~9 s.
    let mut course = Course::robotx2014().unwrap();
    course.objects.push(Placed::new("polyform_a3", robotx_msgs::Colour::Black, [15.0, 1.0]));
    let (truth, _, log) = run_on(course, 30, 25.0, None);
    // One sample every half second, each the truth of that instant.
    assert!((59..=61).contains(&log.track.len()), "{} samples in 30 s", log.track.len());
    for w in log.track.windows(2) {
        assert!((w[1].0 - w[0].0 - 0.5).abs() < 1e-6, "{:?}", w);
    }
    for &(t, p) in &log.track {
        let at = Stamp::from_secs_f64(t);
        let Some(&(_, x, y)) = truth.iter().find(|m| m.0 == at) else { panic!("no truth at {t} s") };
        assert!((p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9, "at {t} s: {p:?} against ({x}, {y})");
    }
    // The ram is a contact, at the buoy, when the boat's bow reaches it; nothing else is.
    assert!(!log.contacts.is_empty(), "the buoy in the pontoon's way was not hit");
    let c = log.contacts[0];
    assert!((c.position.x - 15.0).abs() < 1.0 && (c.position.y - 1.0).abs() < 1.0, "{c:?}");
    let at = c.stamp.secs_f64();
    assert!((5.0..14.0).contains(&at), "contact at {at} s");
    assert!(log.contacts.iter().all(|c| (c.position.x - 15.0).abs() < 3.0), "{:?}", log.contacts);
}

#[test]
fn thrust_from_the_bus_drives_the_boat_through_both_gates_and_the_judge_scores_them() {
    let (track, card) = run(50, 40.0, None);
    // One truth message per 10 ms step, stamped with the time it describes.
    assert_eq!(track.len(), 5001);
    assert_eq!(track[100].0, Stamp::from_secs_f64(1.0));
    // Straight east from (0, 0) at the thrust/drag balance speed (~1.52 m/s).
    let (_, x40, y40) = track[4000];
    assert!((50.0..62.0).contains(&x40), "x at 40 s: {x40}");
    assert!(y40.abs() < 0.5, "y at 40 s: {y40}");
    // Commands stop at 40 s: after the e-stop chain's 0.5 s timeout the motors get zero and the
    // boat coasts down.
    let (_, x50, _) = track[5000];
    let (_, x49, _) = track[4900];
    assert!(x50 - x49 < 0.1, "still under way at {} m/s", (x50 - x49) / 1.0);
    let nav = card.task(TaskId::Navigation).unwrap();
    assert_eq!(nav.score, 21.0, "{card}");
    assert_eq!(nav.contacts, 0);
    assert_eq!(card.task(TaskId::Acoustic).unwrap().score, 0.0, "nothing reported");
}

#[test]
fn two_simulated_runs_write_identical_logs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    run(10, 5.0, Some(&a));
    run(10, 5.0, Some(&b));
    let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(ba == bb, "same inputs, same bytes");
    let log = Log::read(&a).unwrap();
    assert_eq!(log.decode::<topic::TruthNav>().unwrap().len(), 1001);
    assert_eq!(log.decode::<topic::TruthObjects>().unwrap().len(), 101);
    // The helmsman's 10 Hz requests, and the chain's 20 Hz choice the simulator obeys.
    assert_eq!(log.decode::<topic::ThrustAuto>().unwrap().len(), 50);
    assert_eq!(log.decode::<topic::Thrust>().unwrap().len(), 201);
}
