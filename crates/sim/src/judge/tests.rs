use super::*;
use robotx_msgs::{Colour, Point2};

const DT: f64 = 0.05;

fn judge() -> Judge {
    Judge::new(&Course::robotx2014().unwrap(), JudgeConfig::default()).unwrap()
}

/// Drives a straight line `from` -> `to` at 1 m/s from `t0`, sampled every 0.05 s; returns the end time.
fn drive(j: &mut Judge, t0: f64, from: [f64; 2], to: [f64; 2]) -> f64 {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    let len = dx.hypot(dy);
    let yaw = dy.atan2(dx);
    let n = (len / DT).ceil().max(1.0) as usize;
    for k in 0..=n {
        let f = k as f64 / n as f64;
        j.observe(t0 + f * len, Pose2 { x: from[0] + f * dx, y: from[1] + f * dy, yaw }, &[]);
    }
    t0 + len
}

/// Drives through the points in turn from `t0`; returns the end time.
fn route(j: &mut Judge, t0: f64, points: &[[f64; 2]]) -> f64 {
    points.windows(2).fold(t0, |t, w| drive(j, t, w[0], w[1]))
}

/// Holds the pose still for `dur_s`, sampled every 0.05 s.
fn hold(j: &mut Judge, t0: f64, p: [f64; 2], yaw: f64, dur_s: f64) -> f64 {
    let n = (dur_s / DT).round() as usize;
    for k in 1..=n {
        j.observe(t0 + k as f64 * DT, Pose2 { x: p[0], y: p[1], yaw }, &[]);
    }
    t0 + dur_s
}

fn contacts(j: &mut Judge, t_s: f64, task: TaskId, n: usize) {
    let c: Vec<_> =
        (0..n).map(|i| ContactEvent { time_s: t_s + i as f64, object: i, in_task: Some(task), how: None }).collect();
    j.observe(t_s, Pose2 { x: f64::NAN, y: 0.0, yaw: 0.0 }, &c);
}

fn score(j: &Judge, task: TaskId) -> TaskScore {
    j.scorecard().task(task).unwrap().clone()
}

fn has_note(s: &TaskScore, text: &str) -> bool {
    s.notes.iter().any(|n| n.contains(text))
}

#[test]
fn navigation_both_gates_in_order_and_direction_scores_full() {
    let mut j = judge();
    drive(&mut j, 0.0, [0.0, 0.0], [70.0, 0.0]);
    let s = score(&j, TaskId::Navigation);
    assert_eq!(s.score, 21.0);
    assert_eq!(s.max, 21.0);
}

#[test]
fn navigation_gate_crossed_backwards_scores_nothing_and_is_noted() {
    let mut j = judge();
    drive(&mut j, 0.0, [40.0, 0.0], [10.0, 0.0]);
    let s = score(&j, TaskId::Navigation);
    assert_eq!(s.score, 0.0);
    assert!(has_note(&s, "gate 1 crossed backwards"), "{:?}", s.notes);
}

#[test]
fn navigation_skipped_gate_does_not_score_until_the_earlier_gate_is_passed() {
    let mut j = judge();
    let t = drive(&mut j, 0.0, [40.0, 2.0], [70.0, 2.0]);
    let s = score(&j, TaskId::Navigation);
    assert_eq!(s.score, 0.0);
    assert!(has_note(&s, "gate 2 passed at") && has_note(&s, "out of order"), "{:?}", s.notes);
    // Back around outside both gates, then through gate 1 and gate 2: both score.
    route(&mut j, t, &[[70.0, 2.0], [70.0, 20.0], [10.0, 20.0], [10.0, 0.0], [70.0, 0.0]]);
    assert_eq!(score(&j, TaskId::Navigation).score, 21.0);
}

#[test]
fn navigation_crossing_outside_the_gate_width_does_not_count() {
    let mut j = judge();
    drive(&mut j, 0.0, [0.0, 10.0], [70.0, 10.0]);
    let s = score(&j, TaskId::Navigation);
    assert_eq!(s.score, 0.0);
    assert!(s.notes.is_empty(), "{:?}", s.notes);
}

#[test]
fn navigation_contacts_subtract_the_score_never_goes_below_zero_and_late_ones_are_ignored() {
    let mut j = judge();
    drive(&mut j, 0.0, [0.0, 0.0], [70.0, 0.0]);
    contacts(&mut j, 80.0, TaskId::Navigation, 2);
    contacts(&mut j, 400.0, TaskId::Navigation, 5);
    let s = score(&j, TaskId::Navigation);
    assert_eq!((s.score, s.contacts), (15.0, 2));
    contacts(&mut j, 100.0, TaskId::Navigation, 10);
    assert_eq!(score(&j, TaskId::Navigation).score, 0.0);
}

#[test]
fn navigation_events_before_a_start_task_do_not_count() {
    let mut j = judge();
    j.start_task(TaskId::Navigation, 400.0);
    let t = drive(&mut j, 0.0, [0.0, 0.0], [70.0, 0.0]);
    assert_eq!(score(&j, TaskId::Navigation).score, 0.0);
    route(&mut j, t.max(400.0), &[[70.0, 0.0], [70.0, 20.0], [0.0, 20.0], [0.0, 0.0], [70.0, 0.0]]);
    assert_eq!(score(&j, TaskId::Navigation).score, 21.0);
}

fn pinger_report(x: f64, y: f64, colour: Colour) -> TaskReport {
    TaskReport { task: TaskId::Acoustic, position: Point2 { x, y }, colour, ..Default::default() }
}

#[test]
fn acoustic_report_within_a_metre_with_the_right_colour_scores_full() {
    let mut j = judge();
    j.report(100.0, &pinger_report(100.6, 45.6, Colour::Green));
    let s = score(&j, TaskId::Acoustic);
    assert_eq!((s.score, s.max), (30.0, 30.0));
}

#[test]
fn acoustic_report_six_metres_off_scores_partial_position_points() {
    let mut j = judge();
    j.report(100.0, &pinger_report(106.0, 45.0, Colour::Green));
    let want = PINGER_POINTS * (10.0 - 6.0) / 7.0 + PINGER_COLOUR_POINTS;
    assert!((score(&j, TaskId::Acoustic).score - want).abs() < 1e-9);
}

#[test]
fn acoustic_wrong_colour_scores_no_colour_points() {
    let mut j = judge();
    j.report(100.0, &pinger_report(100.0, 45.0, Colour::Red));
    let s = score(&j, TaskId::Acoustic);
    assert_eq!(s.score, PINGER_POINTS);
    assert!(has_note(&s, "wrong"), "{:?}", s.notes);
}

#[test]
fn acoustic_the_last_report_counts_and_one_after_the_time_limit_is_ignored() {
    let mut j = judge();
    j.report(700.0, &pinger_report(100.0, 45.0, Colour::Green));
    assert_eq!(score(&j, TaskId::Acoustic).score, 0.0);
    j.report(100.0, &pinger_report(100.0, 45.0, Colour::Green));
    j.report(200.0, &pinger_report(150.0, 45.0, Colour::Green));
    assert_eq!(score(&j, TaskId::Acoustic).score, PINGER_COLOUR_POINTS);
    j.report(650.0, &pinger_report(100.0, 45.0, Colour::Green));
    assert_eq!(score(&j, TaskId::Acoustic).score, PINGER_COLOUR_POINTS);
}

/// Drives into the bay centred at north `y`, holds `dwell_s`, backs out.
fn dock(j: &mut Judge, y: f64, dwell_s: f64) {
    let t = drive(j, 0.0, [150.0, y], [163.0, y]);
    let t = hold(j, t, [163.0, y], 0.0, dwell_s);
    drive(j, t, [163.0, y], [150.0, y]);
}

#[test]
fn docking_in_the_right_bay_for_twelve_seconds_scores_twenty() {
    let mut j = judge();
    dock(&mut j, 0.0, 12.0);
    let s = score(&j, TaskId::Docking);
    assert_eq!((s.score, s.max), (20.0, 20.0));
    assert!(has_note(&s, "docked in bay 1"), "{:?}", s.notes);
}

#[test]
fn docking_in_a_wrong_bay_scores_fifteen() {
    let mut j = judge();
    dock(&mut j, -6.0, 12.0);
    assert_eq!(score(&j, TaskId::Docking).score, 15.0);
}

#[test]
fn docking_with_an_eight_second_dwell_scores_nothing() {
    let mut j = judge();
    dock(&mut j, 0.0, 8.0);
    let s = score(&j, TaskId::Docking);
    assert_eq!(s.score, 0.0);
    assert!(has_note(&s, "short of the"), "{:?}", s.notes);
}

#[test]
fn docking_contacts_with_the_dock_subtract() {
    let mut j = judge();
    dock(&mut j, 0.0, 12.0);
    contacts(&mut j, 5.0, TaskId::Docking, 2);
    let s = score(&j, TaskId::Docking);
    assert_eq!((s.score, s.contacts), (14.0, 2));
}

fn light_report(sequence: [Colour; 3]) -> TaskReport {
    TaskReport { task: TaskId::LightBuoy, sequence, ..Default::default() }
}

const RGB: [Colour; 3] = [Colour::Red, Colour::Green, Colour::Blue];
const RBG: [Colour; 3] = [Colour::Red, Colour::Blue, Colour::Green];

#[test]
fn light_right_sequence_scores_ten_and_a_wrong_one_nothing() {
    let mut j = judge();
    j.report(10.0, &light_report(RGB));
    assert_eq!(score(&j, TaskId::LightBuoy).score, 10.0);
    let mut j = judge();
    j.report(10.0, &light_report(RBG));
    assert_eq!(score(&j, TaskId::LightBuoy).score, 0.0);
}

#[test]
fn light_only_the_first_report_counts() {
    let mut j = judge();
    j.report(10.0, &light_report(RBG));
    j.report(20.0, &light_report(RGB));
    let s = score(&j, TaskId::LightBuoy);
    assert_eq!(s.score, 0.0);
    assert!(has_note(&s, "only the first report counts"), "{:?}", s.notes);
    let mut j = judge();
    j.report(10.0, &light_report(RGB));
    j.report(20.0, &light_report(RBG));
    assert_eq!(score(&j, TaskId::LightBuoy).score, 10.0);
}

#[test]
fn obstacles_entry_and_exit_through_the_right_gates_score() {
    let mut j = judge();
    // Green entry gate at y -46..-54, red exit gate at y -46..-54.
    drive(&mut j, 0.0, [30.0, -50.0], [100.0, -50.0]);
    let s = score(&j, TaskId::Obstacles);
    assert_eq!((s.score, s.max), (20.0, 20.0));
}

#[test]
fn obstacles_wrong_colour_gates_score_nothing() {
    let mut j = judge();
    // Red entry gate (want green), blue exit gate (want red).
    drive(&mut j, 0.0, [30.0, -62.0], [100.0, -62.0]);
    let s = score(&j, TaskId::Obstacles);
    assert_eq!(s.score, 0.0);
    assert!(has_note(&s, "wanted Green") && has_note(&s, "wanted Red"), "{:?}", s.notes);
}

#[test]
fn obstacles_contacts_subtract_and_the_score_never_goes_below_zero() {
    let mut j = judge();
    drive(&mut j, 0.0, [30.0, -50.0], [100.0, -50.0]);
    contacts(&mut j, 20.0, TaskId::Obstacles, 3);
    assert_eq!(score(&j, TaskId::Obstacles).score, 11.0);
    contacts(&mut j, 40.0, TaskId::Obstacles, 5);
    let s = score(&j, TaskId::Obstacles);
    assert_eq!((s.score, s.contacts), (0.0, 8));
}

#[test]
fn scorecard_json_has_exactly_the_documented_keys() {
    let mut j = judge();
    drive(&mut j, 0.0, [0.0, 0.0], [70.0, 0.0]);
    let card = j.scorecard();
    let v: serde_json::Value = serde_json::from_str(&card.to_json().unwrap()).unwrap();
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(keys(&v), ["max_total", "tasks", "total"]);
    let tasks = v["tasks"].as_array().unwrap();
    let names: Vec<&str> = tasks.iter().map(|t| t["task"].as_str().unwrap()).collect();
    assert_eq!(names, ["navigation", "acoustic", "docking", "light_buoy", "obstacles"]);
    for t in tasks {
        assert_eq!(keys(t), ["contacts", "max", "name", "notes", "score", "task"]);
        assert!(t["score"].is_f64() && t["max"].is_f64() && t["contacts"].is_u64() && t["notes"].is_array());
    }
    assert_eq!(v["total"].as_f64(), Some(21.0));
    assert_eq!(v["max_total"].as_f64(), Some(21.0 + 30.0 + 20.0 + 10.0 + 20.0));
    let table = card.to_string();
    assert!(table.contains("navigation gates") && table.contains("total"), "{table}");
}

#[test]
fn only_the_change_to_active_starts_a_task_not_the_status_repeated_every_second() {
    use robotx_msgs::TaskState;
    let mut j = judge();
    // Entered at 400 s and the status repeated every second after: the window stays
    // [400, 700] and a report at 650 s counts, one at 720 s does not.
    for t in 400..=720 {
        j.status(TaskId::Acoustic, TaskState::Active, t as f64);
        if t == 650 {
            j.report(650.0, &pinger_report(100.5, 45.0, Colour::Green));
        }
    }
    // The acoustic limit is 600 s: 650 is inside [400, 1000].
    assert_eq!(score(&j, TaskId::Acoustic).score, 30.0);
    let mut j = judge();
    for t in 0..=400 {
        j.status(TaskId::LightBuoy, TaskState::Active, t as f64);
    }
    // The light buoy's 300 s run out at 300 s whatever the repeats say.
    j.report(
        350.0,
        &TaskReport {
            task: TaskId::LightBuoy,
            sequence: [Colour::Red, Colour::Green, Colour::Blue],
            ..Default::default()
        },
    );
    let s = score(&j, TaskId::LightBuoy);
    assert_eq!(s.score, 0.0, "{:?}", s.notes);
    // Leaving and entering again restarts it.
    j.status(TaskId::LightBuoy, TaskState::Pending, 400.0);
    j.status(TaskId::LightBuoy, TaskState::Active, 410.0);
    j.report(
        420.0,
        &TaskReport {
            task: TaskId::LightBuoy,
            sequence: [Colour::Red, Colour::Green, Colour::Blue],
            ..Default::default()
        },
    );
    assert_eq!(score(&j, TaskId::LightBuoy).score, 10.0);
}

#[test]
fn a_contact_note_says_where_on_the_hull_and_how_the_boat_moved() {
    // Heading north; the buoy 2.15 m astern and 1.59 m to port (west), turning right.
    let boat = Pose2 { x: 10.0, y: 20.0, yaw: std::f64::consts::FRAC_PI_2 };
    let how = super::ContactHow::new(boat, [10.0 - 1.59, 20.0 - 2.15], 0.69, (-18.5f64).to_radians());
    assert!((how.ahead_m + 2.15).abs() < 1e-9 && (how.port_m - 1.59).abs() < 1e-9, "{how:?}");
    assert_eq!(how.to_string(), "stern, port side, 0.69 m/s ahead, turning to starboard at 18 deg/s");
    let bow = super::ContactHow::new(Pose2 { x: 0.0, y: 0.0, yaw: 0.0 }, [2.0, -0.5], 1.2, 0.01);
    assert_eq!(bow.to_string(), "bow, starboard side, 1.20 m/s ahead, steady");
    // In the task's notes, after the time.
    let mut j = Judge::new(&Course::robotx2014().unwrap(), JudgeConfig::default()).unwrap();
    j.start_task(TaskId::Obstacles, 0.0);
    let c = ContactEvent { time_s: 5.0, object: 7, in_task: Some(TaskId::Obstacles), how: Some(how) };
    j.observe(5.0, boat, &[c]);
    let s = score(&j, TaskId::Obstacles);
    assert_eq!(s.contacts, 1);
    assert!(
        s.notes.iter().any(|n| n
            == "contact with object 7 at 5.00 s (stern, port side, 0.69 m/s ahead, turning to starboard at 18 deg/s)"),
        "{:?}",
        s.notes
    );
}
