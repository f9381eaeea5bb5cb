//! The course world: moorings, hull contacts, the fixed dock, determinism.
//! Run with `--nocapture` to see the numbers.

use robotx_msgs::Pose2;
use robotx_sim::{Class, Course, Environment, SimWorld, Wind};

fn gusty(seed: u64) -> Environment {
    Environment {
        wind: Wind { mean_speed_m_s: 6.0, toward_rad: 0.7, gust_sigma_m_s: 2.0, gust_tau_s: 2.0 },
        current_m_s: [0.5, 0.0],
        seed,
    }
}

fn index_of(w: &SimWorld, path: &str) -> usize {
    w.objects().iter().position(|o| o.path == path).unwrap()
}

/// Full thrust (or `c`) for `seconds`, re-commanded every step.
fn drive(w: &mut SimWorld, c: f64, seconds: f64) {
    let n = (seconds / w.boat().dt()).round() as u64;
    for _ in 0..n {
        w.boat_mut().set_command(c, c);
        w.step();
    }
}

#[test]
fn moored_buoys_drift_but_stay_within_their_swing_radius() {
    let course = Course::robotx2014().unwrap();
    let mut w = SimWorld::robotx(&course, gusty(7)).unwrap();
    // Keep the drifting boat clear of the field.
    w.boat_mut().set_pose(Pose2 { x: -200.0, y: -200.0, yaw: 0.0 });
    let moored: Vec<usize> = (0..w.objects().len()).filter(|&i| w.objects()[i].drag.is_some()).collect();
    assert!(moored.len() > 20, "{}", moored.len());
    let mut worst_ratio: f64 = 0.0;
    let mut max_drift = vec![0.0_f64; w.objects().len()];
    for _ in 0..12_000 {
        w.step();
        for &i in &moored {
            let o = &w.objects()[i];
            let t = w.truth(i).unwrap();
            let d = (t.position_m[0] - o.anchor_m[0]).hypot(t.position_m[1] - o.anchor_m[1]);
            let r = o.drag.unwrap().swing_radius_m;
            assert!(d <= r, "{} at {d} m of its anchor, swing radius {r} m, t {}", o.path, w.time_s());
            worst_ratio = worst_ratio.max(d / r);
            max_drift[i] = max_drift[i].max(d);
        }
    }
    let least = moored.iter().map(|&i| max_drift[i]).fold(f64::INFINITY, f64::min);
    let most = moored.iter().map(|&i| max_drift[i]).fold(0.0, f64::max);
    eprintln!(
        "{} moored objects over 120 s: max drift from anchor {least:.3}..{most:.3} m, worst d / swing radius {worst_ratio:.4}",
        moored.len()
    );
    assert!(least > 0.01, "{least}");
    assert_eq!(w.total_contacts(), 0);
}

/// Puts the boat, keeping its velocity, `dx` metres west of object `i` with its port pontoon's
/// centreline through the object's centre, heading east.
fn line_up(w: &mut SimWorld, i: usize, dx: f64) {
    let at = w.truth(i).unwrap().position_m;
    let y_pontoon = w.boat().params().hull.pontoons[0].y_m;
    w.boat_mut().set_pose(Pose2 { x: at[0] - dx, y: at[1] - y_pontoon, yaw: 0.0 });
}

#[test]
fn bumps_within_the_debounce_are_one_contact_and_a_later_ram_is_another() {
    let course = Course::robotx2014().unwrap();
    let mut w = SimWorld::robotx(&course, Environment::CALM).unwrap();
    let totem = index_of(&w, "objects[0]");
    // Clear water east of the totem (the first gate is 30 m further and 4 m to the side).
    line_up(&mut w, totem, 15.0);
    let mut steps = 0;
    while w.total_contacts() == 0 && steps < 2000 {
        drive(&mut w, 1.0, 0.01);
        steps += 1;
    }
    let t_first = w.time_s();
    let u_at_hit = w.boat().body_velocity().u;
    drive(&mut w, 1.0, 1.0);
    let first = w.drain_contacts();
    assert_eq!(first.len(), 1, "{first:?}");
    assert_eq!((first[0].object, first[0].kind.as_str()), (totem, "surmark_46104"));
    let touched_until = w.last_touch_s(totem).unwrap();

    // A second bump 1-2 s after the last touch: the same contact.
    line_up(&mut w, totem, 3.0);
    drive(&mut w, 1.0, 2.0);
    let rebump = w.last_touch_s(totem).unwrap();
    assert!(rebump > touched_until + 0.5, "the boat bumped again ({touched_until} -> {rebump})");
    assert!(rebump - touched_until < w.params().debounce_s);
    assert!(w.drain_contacts().is_empty());
    assert_eq!(w.contact_counts()[totem], 1);

    // Clear for more than the debounce, then a new ram: a new contact.
    drive(&mut w, 0.0, 6.0);
    line_up(&mut w, totem, 15.0);
    drive(&mut w, 1.0, 20.0);
    let second = w.drain_contacts();
    eprintln!(
        "first contact at {t_first:.2} s (u {u_at_hit:.2} m/s), touching until {touched_until:.2} s, rebump at \
         {rebump:.2} s (same contact), second ram {second:?}"
    );
    assert_eq!(second.len(), 1, "{second:?}");
    assert!(second[0].time_s - rebump > w.params().debounce_s);
    assert_eq!(w.contact_counts()[totem], 2);
    assert_eq!(w.total_contacts(), 2);
}

#[test]
fn the_boat_stopped_against_the_dock_does_not_move_it() {
    let course = Course::robotx2014().unwrap();
    let mut w = SimWorld::robotx(&course, Environment::CALM).unwrap();
    let dock = index_of(&w, "tasks.docking.dock");
    assert_eq!(w.objects()[dock].class, Class::Dock);
    let before = w.truth(dock).unwrap();
    // Into the middle bay (centre y = 0 of the dock frame) along +x, up to the back wall.
    let at = w.objects()[dock].anchor_m;
    w.boat_mut().set_pose(Pose2 { x: at[0] - 10.0, y: at[1], yaw: 0.0 });
    drive(&mut w, 1.0, 30.0);
    let after = w.truth(dock).unwrap();
    let (pose, u) = (w.boat().pose(), w.boat().body_velocity().u);
    eprintln!(
        "against the dock wall: boat x {:.3} (wall at {}), u {u:.4} m/s; dock {before:?} -> {after:?}",
        pose.x,
        at[0] + 6.0
    );
    assert_eq!(before, after);
    assert!(u.abs() < 0.05, "{u}");
    assert!(pose.x < at[0] + 6.0);
    assert_eq!(w.contact_counts()[dock], 1);
}

#[test]
fn two_runs_with_the_same_seed_are_identical_bit_for_bit() {
    let run = || {
        let course = Course::random(11);
        let mut w = SimWorld::robotx(&course, gusty(3)).unwrap();
        for k in 0..3000 {
            let c = if k < 1500 { 0.8 } else { -0.3 };
            w.boat_mut().set_command(c, 0.6);
            w.step();
        }
        let p = w.boat().pose();
        let pos: Vec<[u64; 2]> =
            w.truths().iter().map(|t| [t.position_m[0].to_bits(), t.position_m[1].to_bits()]).collect();
        (pos, [p.x.to_bits(), p.y.to_bits(), p.yaw.to_bits()], w.contact_counts().to_vec())
    };
    let (a, b) = (run(), run());
    eprintln!("{} objects compared after 30 s", a.0.len());
    assert_eq!(a, b);
}
