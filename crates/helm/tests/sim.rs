//! The helm in the simulator, apart from perception: the world's truth becomes features
//! (`TruthFeed`), the tracker and obstacle manager make the obstacles, the helm decides, the
//! e-stop chain passes its thrust to the simulated WAM-V. Contacts are the simulator's.

use robotx_bus::LockStep;
use robotx_bus::testing::Script;
use robotx_drivers::estop::{ChainParams, EStopChain};
use robotx_helm::{HelmConfig, HelmNode};
use robotx_msgs::{Colour, HelmCommand, HelmDecision, HelmGoal, HelmMode, Point2, Pose2, SimContact, topic};
use robotx_sim::{
    BoatWorld, Catalogue, Course, DEFAULT_DT_S, Environment, JudgeConfig, Placed, SimNode, SimWorld, TruthFeed,
    VehicleParams, Wind, WorldParams,
};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

/// One run's setting.
struct Setting {
    buoys: Vec<[f64; 2]>,
    vehicle: VehicleParams,
    wind: Wind,
    seed: u64,
    start: Pose2,
    command: HelmCommand,
    helm: HelmConfig,
    reveal: Option<robotx_sim::truth::Reveal>,
    seconds: f64,
    /// Stop early once the boat's x passes this.
    until_x: f64,
    /// Objects other than the white buoys (a dock).
    objects: Vec<Placed>,
    /// The commands from simulated time, when `command` alone is not the script.
    script: Option<Box<dyn FnMut(robotx_msgs::Stamp) -> Option<HelmCommand> + Send>>,
}

/// What happened.
#[derive(Default)]
struct Outcome {
    /// (t, x, y, yaw, speed over ground).
    track: Vec<(f64, f64, f64, f64, f64)>,
    contacts: Vec<SimContact>,
    decisions: Vec<(f64, HelmDecision)>,
}

fn calm() -> Wind {
    Wind { mean_speed_m_s: 0.0, toward_rad: 0.0, gust_sigma_m_s: 0.0, gust_tau_s: 2.0 }
}

fn setting(command: HelmCommand) -> Setting {
    Setting {
        buoys: Vec::new(),
        vehicle: VehicleParams::wamv().unwrap(),
        wind: calm(),
        seed: 1,
        start: Pose2 { x: 0.0, y: 0.0, yaw: 0.0 },
        command,
        helm: HelmConfig::default(),
        reveal: None,
        seconds: 120.0,
        until_x: f64::INFINITY,
        objects: Vec::new(),
        script: None,
    }
}

fn waypoints(pts: &[[f64; 2]], speed: f64) -> HelmCommand {
    let mut c = HelmCommand { seq: 1, goal: HelmGoal::Waypoints, speed, avoid: true, ..Default::default() };
    for p in pts {
        c.waypoints.push(Point2 { x: p[0], y: p[1] }).unwrap();
    }
    c
}

fn run(s: Setting) -> Outcome {
    run_with(s, |_, _| {})
}

/// [`run`], with `hook` called on every decision with its time, s.
fn run_with(s: Setting, mut hook: impl FnMut(f64, &HelmDecision) + 'static) -> Outcome {
    let env = Environment { wind: s.wind, current_m_s: [0.0, 0.0], seed: s.seed };
    let boat = BoatWorld::new(s.vehicle, env, DEFAULT_DT_S, s.start).unwrap();
    let catalogue = Catalogue::robotx().unwrap();
    let objects: Vec<(String, Placed)> = s
        .buoys
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let b = Placed { kind: "marker_buoy".into(), colour: Some(Colour::White), position_m: *p, yaw_rad: 0.0 };
            (format!("objects[{i}]"), b)
        })
        .chain(s.objects.iter().enumerate().map(|(i, o)| (format!("others[{i}]"), o.clone())))
        .collect();
    let world = SimWorld::from_objects(boat, &catalogue, &objects, WorldParams::default()).unwrap();
    let course = Course::robotx2014().unwrap();
    let (sim, _) = SimNode::from_world(world, &course).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    let mut feed = TruthFeed::new(&catalogue, 60.0, Duration::from_millis(100));
    if let Some(r) = s.reveal {
        feed = feed.with_reveal(r);
    }
    ls.add(feed).unwrap();
    ls.add(robotx_tracking::TrackingNode::new(Default::default(), Default::default(), Default::default())).unwrap();
    ls.add(HelmNode::new(s.helm, Duration::from_millis(100)).unwrap()).unwrap();
    ls.add(EStopChain::new(ChainParams::default())).unwrap();
    let command = s.command;
    let script = s.script.unwrap_or_else(|| Box::new(move |_| Some(command)));
    ls.add(Script::<topic::HelmCommand>::new("mission", Duration::from_secs(1), script)).unwrap();
    let out: Rc<RefCell<Outcome>> = Default::default();
    let o = out.clone();
    ls.tap::<topic::TruthNav>(move |t, n| {
        let mut o = o.borrow_mut();
        let k = o.track.len();
        // Every 0.1 s is plenty.
        if k == 0 || t.secs_f64() - o.track[k - 1].0 >= 0.099 {
            o.track.push((t.secs_f64(), n.pose.x, n.pose.y, n.pose.yaw, n.vx.hypot(n.vy)));
        }
    })
    .unwrap();
    let o = out.clone();
    ls.tap::<topic::Contacts>(move |_, c| o.borrow_mut().contacts.push(*c)).unwrap();
    let o = out.clone();
    ls.tap::<topic::HelmDecision>(move |t, d| {
        hook(t.secs_f64(), d);
        o.borrow_mut().decisions.push((t.secs_f64(), *d));
    })
    .unwrap();
    let mut t = 0.0;
    while t < s.seconds {
        t += 1.0;
        ls.run_for(Duration::from_secs(1));
        if out.borrow().track.last().is_some_and(|p| p.1 > s.until_x) {
            break;
        }
    }
    drop(ls);
    Rc::try_unwrap(out).map(|c| c.into_inner()).unwrap_or_default()
}

/// Distance from `p` to the line through `a` and `b`.
fn cross_track(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    ((p[0] - a[0]) * dy - (p[1] - a[1]) * dx).abs() / dx.hypot(dy)
}

#[test]
fn waypoints_are_tracked_within_a_metre_in_calm_water() {
    // A 50 m square, counter-clockwise, at the default 1.4 m/s.
    let pts = [[50.0, 0.0], [50.0, 50.0], [0.0, 50.0], [0.0, 0.0]];
    let mut s = setting(waypoints(&pts, 0.0));
    s.start = Pose2 { x: 0.0, y: 0.0, yaw: 0.0 };
    s.seconds = 200.0;
    let o = run(s);
    let legs = [[0.0, 0.0], pts[0], pts[1], pts[2], pts[3]];
    // Each leg, from 10 m after its start (two boat lengths: the turn onto it) to its end.
    let mut worst = 0.0f64;
    let mut samples = 0;
    for w in legs.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        for &(_, x, y, _, _) in &o.track {
            let along = ((x - a[0]) * (b[0] - a[0]) + (y - a[1]) * (b[1] - a[1])) / len;
            if (10.0..len - 3.0).contains(&along) && cross_track([x, y], a, b) < 10.0 {
                worst = worst.max(cross_track([x, y], a, b));
                samples += 1;
            }
        }
    }
    let done = o.decisions.iter().find(|(_, d)| d.reason.as_str().starts_with("goal complete")).map(|(t, _)| *t);
    let speed = o.track.iter().filter(|p| p.0 > 10.0 && p.0 < 30.0).map(|p| p.4).sum::<f64>() / 200.0;
    println!("cross-track: worst {worst:.2} m over {samples} samples; square done at {done:?} s; speed {speed:.2} m/s");
    assert!(samples > 900, "{samples}");
    assert!(worst < 1.0, "worst cross-track {worst:.2} m");
    assert!(done.is_some(), "the last point reached");
    assert!((speed - 1.4).abs() < 0.1, "cruise {speed:.2}");
    assert!(o.contacts.is_empty());
}

/// The VRX classic WAM-V (gazebo classic damping: 2.3 m/s flat out), and a helm told so.
fn classic() -> (VehicleParams, HelmConfig) {
    let mut v = VehicleParams::wamv().unwrap();
    (v.damping.x_u, v.damping.x_uu, v.damping.y_v, v.damping.y_vv, v.damping.n_r, v.damping.n_rr) =
        (51.3, 72.4, 40.0, 0.0, 400.0, 0.0);
    let mut h = HelmConfig::default();
    (h.control.plant.x_u, h.control.plant.x_uu) = (51.3, 72.4);
    (v, h)
}

#[test]
fn a_buoy_that_appears_15_m_ahead_at_2_m_s_is_avoided() {
    // East at 2 m/s towards (200, 0); a buoy on the line at (90, 0), unseen until 15 m away
    // (a low buoy in glare, say).
    let (vehicle, helm) = classic();
    let mut s = setting(waypoints(&[[200.0, 0.0]], 2.0));
    (s.vehicle, s.helm) = (vehicle, helm);
    s.buoys = vec![[90.0, 0.0]];
    s.reveal = Some(Box::new(|o, n| (o.position.x - n.pose.x).hypot(o.position.y - n.pose.y) <= 15.0));
    s.seconds = 100.0;
    s.until_x = 110.0;
    let o = run(s);
    // The speed when it appeared.
    let seen = o.track.iter().find(|p| (90.0 - p.1).hypot(p.2) <= 15.0).copied().unwrap();
    let passed = o.track.iter().any(|p| p.1 > 100.0);
    let closest = o.track.iter().map(|p| (90.0 - p.1).hypot(p.2)).fold(f64::MAX, f64::min);
    let spawned = o
        .decisions
        .iter()
        .find(|(_, d)| d.behaviors.iter().any(|b| b.name.as_str().starts_with("avoid_")))
        .map(|(t, _)| *t);
    println!(
        "appeared at t {:.1} s, {:.2} m/s; avoidance from t {spawned:?}; closest centre {closest:.2} m; contacts {}",
        seen.0,
        seen.4,
        o.contacts.len()
    );
    assert!(seen.4 > 1.9, "not at speed: {:.2} m/s", seen.4);
    assert!(spawned.is_some_and(|t| t - seen.0 <= 0.35), "spawned late: {spawned:?} after {}", seen.0);
    assert!(o.contacts.is_empty(), "{:?}", o.contacts);
    assert!(passed, "did not get past");
}

/// A field of `n` marker buoys in x 20..80, y -20..20, centres at least `gap` apart, from a
/// seed.
fn field(seed: u64, n: usize, gap: f64) -> Vec<[f64; 2]> {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut u = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut b: Vec<[f64; 2]> = Vec::new();
    while b.len() < n {
        let p = [20.0 + 60.0 * u(), -20.0 + 40.0 * u()];
        if b.iter().all(|q| (q[0] - p[0]).hypot(q[1] - p[1]) >= gap) {
            b.push(p);
        }
    }
    b
}

/// Seeds `seed0..seed0 + n` of the field crossing, on two threads, each setting changed by
/// `tune`: per seed, (seed, contacts, crossed, seconds).
fn cross_fields(seed0: u64, n: u64, tune: impl Fn(&mut Setting) + Sync) -> Vec<(u64, usize, bool, f64)> {
    let tune = &tune;
    std::thread::scope(|sc| {
        let jobs: Vec<_> = (0..2u64)
            .map(|k| {
                sc.spawn(move || {
                    (0..n.div_ceil(2))
                        .map(|i| seed0 + 2 * i + k)
                        .filter(|&seed| seed < seed0 + n)
                        .map(|seed| {
                            // A 3 m/s gusting wind from a different side each time.
                            let mut s = setting(waypoints(&[[100.0, 0.0]], 0.0));
                            s.buoys = field(seed, 30, 5.0);
                            s.wind = Wind {
                                mean_speed_m_s: 3.0,
                                toward_rad: seed as f64,
                                gust_sigma_m_s: 0.9,
                                gust_tau_s: 2.0,
                            };
                            s.seed = seed;
                            // The 2014 obstacle task's time limit (`tasks.obstacles` in the
                            // course file); most crossings take 70-120 s.
                            s.seconds = 600.0;
                            s.until_x = 98.0;
                            tune(&mut s);
                            let o = run(s);
                            let crossed = o.track.last().is_some_and(|p| p.1 > 98.0);
                            (seed, o.contacts.len(), crossed, o.track.last().map_or(0.0, |p| p.0))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().unwrap()).collect()
    })
}

/// The README's figure on the tuning seeds 0-99: all 100 crossed (the target is 98).
#[test]
fn fields_of_30_random_buoys_are_crossed_without_contact() {
    let results = cross_fields(0, 100, |_| {});
    let good = results.iter().filter(|r| r.1 == 0 && r.2).count();
    let bad: Vec<_> = results.iter().filter(|r| !(r.1 == 0 && r.2)).collect();
    let mean_t = results.iter().map(|r| r.3).sum::<f64>() / results.len() as f64;
    let slowest = results.iter().filter(|r| r.2).map(|r| r.3).fold(0.0, f64::max);
    println!(
        "{good} of 100 fields crossed without contact, mean {mean_t:.0} s, slowest {slowest:.0} s; the rest: {bad:?}"
    );
    assert_eq!(results.len(), 100);
    assert!(good >= 100, "{good} of 100: {bad:?}");
    // The README's times (the runs are deterministic): mean 92 s, slowest 140 s.
    assert_eq!((mean_t.round(), slowest.round()), (92.0, 140.0), "mean {mean_t:.1} s, slowest {slowest:.1} s");
}

/// The README's figures on seeds the avoidance parameters were not tuned on: 100 of 100 on
/// seeds 100-199 and on 300-399. The runs are deterministic, so the misses (none) are held
/// exactly.
#[test]
fn fields_on_untuned_seeds_are_crossed_as_the_readme_says() {
    for seed0 in [100, 300] {
        let results = cross_fields(seed0, 100, |_| {});
        let bad: Vec<_> = results.iter().filter(|r| !(r.1 == 0 && r.2)).collect();
        assert_eq!(results.len(), 100);
        assert!(bad.is_empty(), "seeds {seed0}..: the misses (seed, contacts, crossed, s): {bad:?}");
    }
}

#[test]
fn station_keeping_holds_within_a_metre_in_the_default_wind() {
    // `robotx sim`'s default weather: 3 m/s, gusts 0.9 m/s; the point 20 m off.
    let mut c = HelmCommand { seq: 1, goal: HelmGoal::StationKeep, avoid: true, ..Default::default() };
    c.point = Point2 { x: 20.0, y: 8.0 };
    let mut s = setting(c);
    s.wind = Wind { mean_speed_m_s: 3.0, toward_rad: 0.6, gust_sigma_m_s: 0.9, gust_tau_s: 2.0 };
    s.seconds = 200.0;
    let o = run(s);
    let dist = |p: &(f64, f64, f64, f64, f64)| (p.1 - 20.0).hypot(p.2 - 8.0);
    let arrived = o.track.iter().find(|p| dist(p) < 1.0).map(|p| p.0).unwrap();
    let after: Vec<f64> = o.track.iter().filter(|p| p.0 > arrived + 10.0).map(dist).collect();
    let worst = after.iter().copied().fold(0.0, f64::max);
    println!("arrived at {arrived:.1} s; then {} s held, worst {worst:.2} m", after.len() / 10);
    assert!(after.len() > 1200, "held for {} samples", after.len());
    assert!(worst < 1.0, "drifted {worst:.2} m");
}

/// The longest stretch of `track` (s) with the judge's hull footprint inside the rectangle
/// `x0..x1` by `y0..y1`.
fn longest_inside(track: &[(f64, f64, f64, f64, f64)], x: [f64; 2], y: [f64; 2]) -> f64 {
    let [l, b] = JudgeConfig::default().hull_size_m.map(|v| v / 2.0);
    let inside = |p: &(f64, f64, f64, f64, f64)| {
        let (sn, cs) = p.3.sin_cos();
        [(l, b), (l, -b), (-l, b), (-l, -b)].iter().all(|&(a, b)| {
            let (cx, cy) = (p.1 + a * cs - b * sn, p.2 + a * sn + b * cs);
            (x[0]..=x[1]).contains(&cx) && (y[0]..=y[1]).contains(&cy)
        })
    };
    let (mut best, mut since) = (0.0f64, None);
    for p in track {
        match (inside(p), since) {
            (true, None) => since = Some(p.0),
            (true, Some(t0)) => best = best.max(p.0 - t0),
            (false, _) => since = None,
        }
    }
    best
}

/// The dock's middle bay (4 m between the fingers, the axis along +x through y = 0, the berth
/// at x = 33), lined up along y = `line_up_y`, in `robotx sim`'s default weather blowing
/// toward `toward`: entered, held 11 s from the first tick the helm holds the berth (as the
/// mission's hold), backed out to x = 20. The outcome, and when the hold began, s.
fn bay_run(line_up_y: f64, toward: f64, seed: u64, seconds: f64, helm: HelmConfig) -> (Outcome, Option<f64>) {
    let dock = Placed { kind: "dock".into(), colour: None, position_m: [30.0, 0.0], yaw_rad: 0.0 };
    let exempt = robotx_msgs::Region::from_corners(&[[27.0, -13.0], [41.0, -13.0], [41.0, 13.0], [27.0, 13.0]]);
    let mut enter = waypoints(&[[16.0, line_up_y], [24.0, line_up_y]], 1.2);
    enter.goal = HelmGoal::Dock;
    enter.point = Point2 { x: 33.0, y: 0.0 };
    enter.heading = 0.0;
    enter.exempt = exempt;
    let leave = HelmCommand {
        seq: 2,
        goal: HelmGoal::Undock,
        point: Point2 { x: 20.0, y: 0.0 },
        heading: 0.0,
        exempt,
        avoid: true,
        ..Default::default()
    };
    let held = std::sync::Arc::new(std::sync::Mutex::new(None::<f64>));
    let h = held.clone();
    let mut s = setting(enter);
    s.script = Some(Box::new(move |now| {
        let since = h.lock().ok().and_then(|g| *g);
        Some(if since.is_some_and(|t| now.secs_f64() > t + 11.0) { leave } else { enter })
    }));
    s.objects = vec![dock];
    s.start = Pose2 { x: 0.0, y: 2.0, yaw: 0.0 };
    s.wind = Wind { mean_speed_m_s: 3.0, toward_rad: toward, gust_sigma_m_s: 0.9, gust_tau_s: 2.0 };
    s.seed = seed;
    s.seconds = seconds;
    s.helm = helm;
    let h = held.clone();
    let o = run_with(s, move |t, d| {
        if d.mode == HelmMode::Docking
            && d.goal_reached
            && d.seq == 1
            && let Ok(mut g) = h.lock()
        {
            g.get_or_insert(t);
        }
    });
    let since = held.lock().ok().and_then(|g| *g);
    (o, since)
}

#[test]
fn a_bay_is_entered_held_and_left_in_a_crosswind_without_touching_the_fingers() {
    // The dock's middle bay (4 m between the fingers, the axis along +x through y = 0, the
    // berth at x = 33) across `robotx sim`'s default weather (3 m/s, gusts 0.9), from either
    // side. At rest the wind drifts the hull 3 to 5 cm/s across: over the 11 s hold and the
    // 11 s the bow takes to back out, further than the 0.75 m either side of the beam.
    for (toward, seed) in [(std::f64::consts::FRAC_PI_2, 11), (-std::f64::consts::FRAC_PI_2, 12)] {
        let (o, since) = bay_run(0.0, toward, seed, 150.0, HelmConfig::default());
        // The judge's inner zone: the bay (x 30..36, y -2..2) less its margin on every side.
        let m = JudgeConfig::default().dock_margin_m;
        let docked = longest_inside(&o.track, [30.0 + m, 36.0 - m], [-2.0 + m, 2.0 - m]);
        let across = o.track.iter().filter(|p| p.1 > 28.0).map(|p| p.2.abs()).fold(0.0, f64::max);
        let end = o.track.last().copied().unwrap_or_default();
        println!(
            "wind toward {:.0} deg: held from {since:?} s, in the inner zone {docked:.1} s, at most {across:.2} m \
             off the axis past the mouth, {} contacts, at the end ({:.1}, {:.1})",
            toward.to_degrees(),
            o.contacts.len(),
            end.1,
            end.2
        );
        assert!(o.contacts.is_empty(), "wind toward {toward}: {:?}", o.contacts);
        assert!(docked >= 10.0, "wind toward {toward}: in the inner zone only {docked:.1} s");
        assert!(end.1 < 21.0, "wind toward {toward}: not backed out, at {:?}", end);
    }
}

#[test]
fn a_bay_entered_off_its_axis_is_gone_round_and_entered_square() {
    // The line-up ends 2 m to the side of the bay's axis (campaign course 180: the approach's
    // last point counted as passed 2 m off, then a touch on a finger at 0.39 m/s), in the
    // default weather across the bay; held 11 s, then backed out, as the mission does.
    // Straight in, the bow meets a finger. Going round, the boat backs out, lines up and
    // reaches the mouth again square to it; what follows in this gusty seed is the open case
    // of course 172 (the crab and the turn toward the upwind line take the boat to 15 deg
    // inside the bay, and the hold drifts it onto a finger: docs/mission-tuning.md), so the
    // scene asserts the go-around's part, the second entry, and prints the rest.
    for go_around_m in [0.0, HelmConfig::default().dock.go_around_m] {
        let mut helm = HelmConfig::default();
        helm.dock.go_around_m = go_around_m;
        let (o, _) = bay_run(2.0, std::f64::consts::FRAC_PI_2, 13, 200.0, helm);
        let m = JudgeConfig::default().dock_margin_m;
        let docked = longest_inside(&o.track, [30.0 + m, 36.0 - m], [-2.0 + m, 2.0 - m]);
        let round = o.decisions.iter().filter(|(_, d)| d.reason.as_str().contains("line up again")).count();
        let end = o.track.last().copied().unwrap_or_default();
        println!(
            "go_around_m = {go_around_m}: contacts at {:?} s, {round} decisions going round, in the inner zone \
             {docked:.1} s, at the end ({:.1}, {:.1})",
            o.contacts.iter().map(|c| c.stamp.secs_f64()).collect::<Vec<_>>(),
            end.1,
            end.2
        );
        if go_around_m > 0.0 {
            // The last tick going round, then the bow at the mouth (x 30) again.
            let last = o.decisions.iter().rev().find(|(_, d)| d.reason.as_str().contains("line up again"));
            let t_round = last.map_or(f64::INFINITY, |(t, _)| *t);
            let half_length = HelmConfig::default().dock.half_length_m;
            let mouth = o.track.iter().find(|p| p.0 > t_round && p.1 + half_length >= 30.0).copied();
            println!("second entry: bow at the mouth {mouth:?}");
            assert!(round > 0, "never went round");
            let Some(at) = mouth else { panic!("never entered again") };
            assert!(at.2.abs() <= 0.6 && at.3.abs() <= 5f64.to_radians(), "not square at the mouth: {at:?}");
            assert!(o.contacts.iter().all(|c| c.stamp.secs_f64() > at.0), "{:?}", o.contacts);
        } else {
            assert!(!o.contacts.is_empty(), "straight in from 2 m off: no touch, so the scene shows nothing");
        }
    }
}

#[test]
fn observation_mode_turns_in_place_to_the_hold_heading() {
    // Facing east; watch a point to the north-west (bearing 150 deg).
    let target = [-17.32, 10.0];
    let c = HelmCommand {
        seq: 1,
        goal: HelmGoal::Observe,
        point: Point2 { x: target[0], y: target[1] },
        hold_tolerance: 5f64.to_radians(),
        ..Default::default()
    };
    let mut s = setting(c);
    s.seconds = 40.0;
    let o = run(s);
    let bearing = |p: &(f64, f64, f64, f64, f64)| (target[1] - p.2).atan2(target[0] - p.1);
    let err = |p: &(f64, f64, f64, f64, f64)| robotx_msgs::wrap_pi(bearing(p) - p.3).abs();
    let reached = o.track.iter().find(|p| err(p) < 5f64.to_radians()).map(|p| p.0).unwrap();
    let later: Vec<_> = o.track.iter().filter(|p| p.0 > reached + 5.0).collect();
    let worst = later.iter().map(|p| err(p)).fold(0.0, f64::max).to_degrees();
    let moved = o.track.iter().map(|p| p.1.hypot(p.2)).fold(0.0, f64::max);
    let modes: std::collections::BTreeSet<_> = o.decisions.iter().map(|(_, d)| format!("{:?}", d.mode)).collect();
    println!("within 5 deg at {reached:.1} s; afterwards worst {worst:.1} deg; moved at most {moved:.2} m; {modes:?}");
    assert!(reached < 20.0, "{reached}");
    assert!(worst < 6.0, "{worst}");
    assert!(moved < 1.5, "not in place: {moved:.2} m");
    assert!(o.decisions.iter().skip(2).all(|(_, d)| d.mode == HelmMode::Observation));
}

/// The field test over `N` seeds from `SEED0`, avoid parameters from the environment (`SWEEP=0`
/// turns the hull's sweep check off). With `EXPECT=k` it asserts that `k` fields were crossed
/// without contact, and with `MISSES=a,b,..` that those seeds were the misses: the README's
/// figures for other settings are reproduced so.
#[test]
#[ignore = "a tool: the field test over N seeds from SEED0, with avoid parameters from the environment"]
fn field_sweep() {
    let env = |k: &str, d: f64| std::env::var(k).ok().and_then(|s| s.parse().ok()).unwrap_or(d);
    let results = cross_fields(env("SEED0", 0.0) as u64, env("N", 20.0) as u64, |s| {
        let a = &mut s.helm.avoid;
        (a.outer_m, a.inner_m, a.weight) = (env("OUTER", a.outer_m), env("INNER", a.inner_m), env("W", a.weight));
        (a.max_clearance_m, a.allowable_ttc_s, a.clear_ttc_s) =
            (env("MAXC", a.max_clearance_m), env("ALLOW", a.allowable_ttc_s), env("CLEAR", a.clear_ttc_s));
        a.bow_m = env("BOW", a.bow_m);
        a.half_beam_m = env("HB", a.half_beam_m);
        a.others_share = env("SHARE", a.others_share);
        a.sweep_m = env("SWEEP", a.sweep_m);
        s.helm.turn.rate = env("RATE", s.helm.turn.rate);
        s.helm.persistence_weight = env("PERSIST", s.helm.persistence_weight);
        s.helm.route.clearance_m = env("CLR", s.helm.route.clearance_m);
        s.seconds = env("SECS", s.seconds);
    });
    let good = results.iter().filter(|r| r.1 == 0 && r.2).count();
    let bad: Vec<_> = results.iter().filter(|r| !(r.1 == 0 && r.2)).collect();
    println!("SWEEP {good}/{} {bad:?}", results.len());
    if let Some(want) = std::env::var("EXPECT").ok().and_then(|s| s.parse::<usize>().ok()) {
        assert_eq!(good, want, "crossed without contact; the misses: {bad:?}");
    }
    if let Ok(want) = std::env::var("MISSES") {
        let want: Vec<u64> = want.split(',').filter_map(|s| s.trim().parse().ok()).collect();
        let mut got: Vec<u64> = bad.iter().map(|r| r.0).collect();
        got.sort_unstable();
        assert_eq!(got, want, "the seeds missed: {bad:?}");
    }
}

/// The turn model's skid against the simulated WAM-V: thrust held for a hard left turn in
/// calm water until the turn is steady, the sway the hull settles at is the model's
/// `m u r = -(Y_v + Y_vv |v|) v` (about 0.3 m/s outward at 0.7 m/s and 19 deg/s).
#[test]
fn the_simulated_wamv_skids_in_a_hard_turn_as_the_turn_model_says() {
    let mut boat = BoatWorld::wamv(Environment::CALM).unwrap();
    for _ in 0..(40.0 / boat.dt()) as usize {
        boat.set_command(0.1, 1.0);
        boat.step();
    }
    let b = boat.body_velocity();
    let model = robotx_helm::behavior::turn::TurnParams::default().steady_sway(b.u, b.r);
    assert!(b.r > 0.2 && b.u > 0.3, "a hard left turn under way: {b:?}");
    assert!(b.v < -0.2, "skids to starboard, outward: {b:?}");
    assert!((b.v - model).abs() < 0.1 * model.abs(), "simulated {b:?}, model {model}");
}
