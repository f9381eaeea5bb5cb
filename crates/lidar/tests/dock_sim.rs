//! The dock fitter against the simulator: random courses (their docks jittered and turned
//! +-0.3 rad), the boat placed at views 8-40 m in front of the bays and up to 60 degrees off
//! their axis, and driven into each bay to hold at the berth.
//!
//! The truth is compared where the navigation puts it (as in `crates/tracking/tests/sim.rs`):
//! the dock's true pose relative to the boat's true pose (`sim/truth_nav`), placed relative to
//! the pose the node's navigation gives at the scan's middle. The GPS's wandering error moves
//! the whole frame, the dock with the boat; the fit must follow it, not correct it.

use robotx_bus::testing::Script;
use robotx_bus::{BusError, Context, Input, LockStep, Node, NodeError, Output, Setup, Trigger};
use robotx_calib::Calibration;
use robotx_lidar::{DockConfig, DockNode};
use robotx_msgs::{
    Briefing, DockEstimate, NavState, Pose2, Region, Stamp, TaskBrief, TaskId, ThrustCommand, ThrustSource, topic,
    wrap_pi,
};
use robotx_nav::NavPose;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Course, Environment, SimNode, Wind};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

/// One estimate and the truth it is judged against.
#[derive(Clone, Copy, Debug)]
struct Record {
    /// Simulated time, s.
    t: f64,
    est: DockEstimate,
    /// The dock's pose in the navigation's frame.
    truth: Pose2,
    /// The boat's true position in the dock frame (x, y), m.
    boat: [f64; 2],
}

impl Record {
    fn pos_err(&self) -> f64 {
        (self.est.pose.x - self.truth.x).hypot(self.est.pose.y - self.truth.y)
    }
    fn yaw_err_deg(&self) -> f64 {
        wrap_pi(self.est.pose.yaw - self.truth.yaw).abs().to_degrees()
    }
    /// Wrong by more than 0.5 m or 3 degrees.
    fn wrong(&self) -> bool {
        self.pos_err() > 0.5 || self.yaw_err_deg() > 3.0
    }
    /// Within 0.15 m and 1 degree.
    fn good(&self) -> bool {
        self.est.valid && self.pos_err() <= 0.15 && self.yaw_err_deg() <= 1.0
    }
}

#[derive(Default)]
struct Seen {
    nav: Option<NavState>,
    truth_nav: Option<NavState>,
    records: Vec<Record>,
}

/// The true dock pose.
fn dock_pose(course: &Course) -> Pose2 {
    let d = &course.tasks.docking.dock;
    Pose2 { x: d.position_m[0], y: d.position_m[1], yaw: d.yaw_rad }
}

/// The briefing's docking area: the dock's footprint (x 0..8, y -10..10 of its frame) grown by
/// 15 m, its box in ENU, shifted by `shift` (never the dock's exact place).
fn docking_area(course: &Course, shift: [f64; 2]) -> Region {
    let d = dock_pose(course);
    let corners = [[0.0, -10.0], [8.0, -10.0], [8.0, 10.0], [0.0, 10.0]].map(|c| d.to_world(c));
    let lo =
        [corners.iter().map(|c| c[0]).fold(f64::MAX, f64::min), corners.iter().map(|c| c[1]).fold(f64::MAX, f64::min)];
    let hi =
        [corners.iter().map(|c| c[0]).fold(f64::MIN, f64::max), corners.iter().map(|c| c[1]).fold(f64::MIN, f64::max)];
    let (x0, y0, x1, y1) =
        (lo[0] - 15.0 + shift[0], lo[1] - 15.0 + shift[1], hi[0] + 15.0 + shift[0], hi[1] + 15.0 + shift[1]);
    Region::from_corners(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
}

fn briefing(course: &Course, shift: [f64; 2]) -> Briefing {
    let mut b = Briefing { origin: course.origin, ..Default::default() };
    let _ = b.tasks.push(TaskBrief { task: TaskId::Docking, area: docking_area(course, shift), time_limit_s: 600.0 });
    b
}

/// Drives the boat (from the simulator's truth: a test's helmsman, not perception) along the
/// line through `berth` at heading `axis` and holds it at `berth`.
struct BerthDriver {
    berth: [f64; 2],
    axis: f64,
    truth: Option<Input<topic::TruthNav>>,
    out: Option<Output<topic::ThrustAuto>>,
}

impl BerthDriver {
    /// Per-thruster command that holds surge speed `v` against the hull's damping
    /// (`100 v + 150 v^2` N; 250 N full ahead, 100 N full astern per thruster).
    fn feed_forward(v: f64) -> f64 {
        let f = 100.0 * v.abs() + 150.0 * v * v;
        if v >= 0.0 { f / 500.0 } else { -f / 200.0 }
    }
}

impl Node for BerthDriver {
    fn name(&self) -> &str {
        "berth_driver"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.truth = Some(s.subscribe::<topic::TruthNav>(Trigger::Poll)?);
        self.out = Some(s.publish::<topic::ThrustAuto>()?);
        s.period(Duration::from_millis(100));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let (Some(input), Some(out)) = (self.truth, self.out) else { return Err("not set up".into()) };
        let Some(n) = ctx.latest(&input) else { return Ok(()) };
        let line = Pose2 { x: self.berth[0], y: self.berth[1], yaw: self.axis };
        let p = line.to_body([n.pose.x, n.pose.y]);
        let (s, c) = self.axis.sin_cos();
        let u = c * n.vx + s * n.vy;
        // Along the line: short of the berth p[0] < 0. Back onto the line over 5 m.
        let v_d = (-0.3 * p[0]).clamp(-0.3, 0.8);
        let common = (Self::feed_forward(v_d) + 1.5 * (v_d - u)).clamp(-1.0, 1.0);
        let heading = self.axis - (p[1] / 5.0).atan();
        let diff = (1.5 * wrap_pi(heading - n.pose.yaw) - 1.0 * n.yaw_rate).clamp(-0.5, 0.5);
        let cmd = ThrustCommand {
            stamp: ctx.now(),
            left: (common - diff).clamp(-1.0, 1.0) as f32,
            right: (common + diff).clamp(-1.0, 1.0) as f32,
            source: ThrustSource::Auto,
            scan_stamp: Default::default(),
        };
        ctx.publish(&out, &cmd);
        Ok(())
    }
}

/// How a run goes: the wind, whether the judges brief the docking area, who drives, how long.
struct Scenario {
    wind_m_s: f64,
    briefing: bool,
    driver: Option<Box<dyn Node>>,
    seconds: f64,
    seed: u64,
}

impl Scenario {
    /// `seconds` of a boat left to itself in calm water, briefed.
    fn still(seconds: f64, seed: u64) -> Self {
        Self { wind_m_s: 0.0, briefing: true, driver: None, seconds, seed }
    }
}

/// `course` with `n` marker buoys moored among the dock's approaches (clutter in the area).
fn cluttered(course: &Course, n: usize, rng: &mut Rng) -> Course {
    let mut c = course.clone();
    let d = dock_pose(course);
    for _ in 0..n {
        let p = d.to_world([rng.range(-14.0, -3.0), rng.range(-14.0, 14.0)]);
        c.objects.push(robotx_sim::course::Placed::new("marker_buoy", robotx_msgs::Colour::White, p));
    }
    c
}

/// Runs `course` with the boat starting at `start` (dock frame: x, y, yaw) and the dock node;
/// the estimates with their truth.
fn run(course: &Course, start: Pose2, sc: Scenario) -> Vec<Record> {
    let mut course = course.clone();
    let dock = dock_pose(&course);
    let s = dock.to_world([start.x, start.y]);
    course.start = robotx_sim::course::Pose { x_m: s[0], y_m: s[1], yaw_rad: wrap_pi(dock.yaw + start.yaw) };
    let calib = Calibration::wamv().unwrap();
    let mut sensors = SensorConfig::robotx().unwrap();
    sensors.enabled.camera = false;
    sensors.enabled.hydrophones = false;
    let w = sc.wind_m_s;
    let wind = Wind { mean_speed_m_s: w, toward_rad: 0.3 * sc.seed as f64, gust_sigma_m_s: 0.3 * w, gust_tau_s: 2.0 };
    let env = Environment { wind, current_m_s: [0.0, 0.0], seed: sc.seed };
    let (mut sim, _) = SimNode::with_sensors(&course, env, sensors, &calib, sc.seed).unwrap();
    // The test plays the judges: its own briefing (the area shifted), or none.
    sim.set_announce(false);
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    if sc.briefing {
        let shift = [((sc.seed * 7) % 7) as f64 - 3.0, ((sc.seed * 5) % 7) as f64 - 3.0];
        let b = briefing(&course, shift);
        let judges =
            Script::<topic::Briefing>::new("judges", Duration::from_secs(1), move |t| Some(Briefing { stamp: t, ..b }));
        ls.add(judges).unwrap();
    }
    if let Some(d) = sc.driver {
        ls.add_boxed(d).unwrap();
        ls.add(robotx_drivers::estop::EStopChain::new(robotx_drivers::estop::ChainParams::default())).unwrap();
    }
    ls.add(robotx_nav::NavNode::new(course.origin)).unwrap();
    ls.add(DockNode::new(DockConfig::default()).unwrap()).unwrap();
    let inputs = &ls.spec("dock").unwrap().inputs;
    assert!(inputs.iter().all(|(_, name, _)| !name.starts_with("sim/")), "the dock node reads {inputs:?}");
    let seen: Rc<RefCell<Seen>> = Rc::default();
    let st = seen.clone();
    ls.tap::<topic::NavState>(move |_, m| st.borrow_mut().nav = Some(*m)).unwrap();
    let st = seen.clone();
    ls.tap::<topic::TruthNav>(move |_, m| st.borrow_mut().truth_nav = Some(*m)).unwrap();
    let st = seen.clone();
    // The node's navigation, as the node reads it: the newest state at each scan.
    ls.tap::<topic::Dock>(move |t, e| {
        let mut s = st.borrow_mut();
        let (Some(nav), Some(tn)) = (s.nav, s.truth_nav) else { return };
        let Some(n) = nav.valid.then(|| NavPose::from_state(&nav)) else { return };
        let mid = Stamp(e.stamp.0 - 50_000_000);
        let (n, tr) = (n.at(mid), NavPose::from_state(&tn).at(mid));
        let (np, tp) = (Pose2 { x: n.x, y: n.y, yaw: n.yaw }, Pose2 { x: tr.x, y: tr.y, yaw: tr.yaw });
        // The dock relative to the true boat, placed relative to the navigation's boat.
        let rel = tp.to_body([dock.x, dock.y]);
        let w = np.to_world(rel);
        let truth = Pose2 { x: w[0], y: w[1], yaw: wrap_pi(dock.yaw + np.yaw - tp.yaw) };
        let boat = dock.to_body([tp.x, tp.y]);
        s.records.push(Record { t: t.secs_f64(), est: *e, truth, boat });
    })
    .unwrap();
    ls.run_for(Duration::from_secs_f64(sc.seconds));
    drop(ls);
    Rc::try_unwrap(seen).ok().unwrap().into_inner().records
}

/// A small deterministic generator for the views (splitmix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// One view: the boat at `range` m from the middle bay's mouth, `off` rad off the dock's axis,
/// heading for the dock give or take `turn`; its estimates over `seconds`.
struct View {
    range: f64,
    off_deg: f64,
    records: Vec<Record>,
}

/// `n` views of the random course `seed` with `clutter` buoys about the dock, in `wind_m_s` of
/// wind, `seconds` each.
fn views(seed: u64, n: usize, seconds: f64, clutter: usize, wind_m_s: f64) -> Vec<View> {
    let mut rng = Rng(seed);
    let course = cluttered(&Course::random(seed), clutter, &mut rng);
    (0..n)
        .map(|k| {
            let range = rng.range(8.0, 40.0);
            let off = rng.range(-60.0, 60.0).to_radians();
            let turn = rng.range(-0.5, 0.5);
            let at = [-range * off.cos(), range * off.sin()];
            let yaw = wrap_pi((-at[1]).atan2(-at[0]) + turn);
            let sc = Scenario { wind_m_s, ..Scenario::still(seconds, seed * 100 + k as u64) };
            let records = run(&course, Pose2 { x: at[0], y: at[1], yaw }, sc);
            View { range, off_deg: off.to_degrees(), records }
        })
        .collect()
}

/// Summary of views by range band: (views, good at the end, valid at the end).
#[derive(Default, Debug)]
struct Band {
    views: u32,
    good: u32,
    valid: u32,
    worst_pos: f64,
    worst_yaw: f64,
}

fn summarise(all: &[View]) -> ([Band; 4], Vec<Record>) {
    let mut bands: [Band; 4] = Default::default();
    let mut wrong = Vec::new();
    for v in all {
        let b = &mut bands[match v.range {
            r if r < 15.0 => 0,
            r if r < 22.0 => 1,
            r if r < 30.0 => 2,
            _ => 3,
        }];
        b.views += 1;
        if let Some(last) = v.records.last() {
            b.valid += u32::from(last.est.valid);
            b.good += u32::from(last.good());
            if last.est.valid {
                b.worst_pos = b.worst_pos.max(last.pos_err());
                b.worst_yaw = b.worst_yaw.max(last.yaw_err_deg());
            }
        }
        wrong.extend(v.records.iter().filter(|r| r.est.valid && r.wrong()).copied());
    }
    (bands, wrong)
}

/// The `p`-quantile of `v` (sorted in place), 0 for none.
fn quantile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { 0.0 } else { v[((v.len() - 1) as f64 * p).round() as usize] }
}

/// Median and 95th percentile of the position (m) and yaw (deg) errors of `records`' valid
/// estimates, and how many.
fn error_quantiles<'a>(records: impl Iterator<Item = &'a Record>) -> (usize, [f64; 4]) {
    let (mut pos, mut yaw): (Vec<f64>, Vec<f64>) =
        records.filter(|r| r.est.valid).map(|r| (r.pos_err(), r.yaw_err_deg())).unzip();
    let n = pos.len();
    (n, [quantile(&mut pos, 0.5), quantile(&mut pos, 0.95), quantile(&mut yaw, 0.5), quantile(&mut yaw, 0.95)])
}

fn print_views(all: &[View]) {
    for v in all {
        let Some(last) = v.records.last() else { continue };
        let first_valid = v.records.iter().find(|r| r.est.valid).map(|r| r.t);
        eprintln!(
            "  range {:5.1} off {:6.1}: valid {} pos {:.3} yaw {:.2} deg rms {:.3} points {} first valid {:?}",
            v.range,
            v.off_deg,
            last.est.valid,
            last.pos_err(),
            last.yaw_err_deg(),
            last.est.rms_m,
            last.est.points,
            first_valid
        );
    }
}

/// A drive into `bay` of `course` from 25 m out on its axis (`lateral` m to the side), held at
/// the berth (the boat's centre at the bay's centre, heading into the bay) to `seconds`.
fn berth_run(course: &Course, bay: usize, lateral: f64, seconds: f64, seed: u64, wind_m_s: f64) -> Vec<Record> {
    let d = dock_pose(course);
    let centre = [3.0, -6.0 + 6.0 * bay as f64];
    let driver = BerthDriver { berth: d.to_world(centre), axis: d.yaw, truth: None, out: None };
    let sc = Scenario { wind_m_s, driver: Some(Box::new(driver)), ..Scenario::still(seconds, seed) };
    run(course, Pose2 { x: -25.0, y: centre[1] + lateral, yaw: 0.0 }, sc)
}

/// Records with the boat within `r` m of `bay`'s centre.
fn at_berth(records: &[Record], bay: usize, r: f64) -> impl Iterator<Item = &Record> {
    let c = [3.0, -6.0 + 6.0 * bay as f64];
    records.iter().filter(move |x| (x.boat[0] - c[0]).hypot(x.boat[1] - c[1]) < r)
}

/// The tuning tool: `DOCK_SEEDS=1,2,3 cargo test -p robotx-lidar --test dock_sim tune -- --ignored --nocapture`.
/// It asserts what the README states of its runs (bounds: [`TOOL_MAX_M`], [`TOOL_MAX_DEG`],
/// 95 % of views 8-30 m good, no valid estimate wrong).
#[test]
#[ignore]
fn tune() {
    let seeds: Vec<u64> = std::env::var("DOCK_SEEDS")
        .unwrap_or_else(|_| "1,2,3".into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let n: usize = std::env::var("DOCK_VIEWS").ok().and_then(|s| s.parse().ok()).unwrap_or(8);
    let wind: f64 = std::env::var("DOCK_WIND").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    if std::env::var("DOCK_DRIVEBY").is_ok() {
        // Full ahead across the bays' mouths 15 m out (about 1.5 m/s).
        for &seed in &seeds {
            let course = Course::random(seed);
            let start = Pose2 { x: -15.0, y: -35.0, yaw: std::f64::consts::FRAC_PI_2 };
            let helm = robotx_sim::Helmsman::constant(1.0, 1.0);
            let rec = run(
                &course,
                start,
                Scenario { wind_m_s: wind, driver: Some(Box::new(helm)), ..Scenario::still(45.0, seed) },
            );
            let near: Vec<&Record> = rec.iter().filter(|r| r.boat[1].abs() < 25.0).collect();
            let (n, q) = error_quantiles(near.iter().copied());
            let wrong = rec.iter().filter(|r| r.est.valid && r.wrong()).count();
            let worst = near.iter().filter(|r| r.est.valid).map(|r| r.pos_err()).fold(0.0, f64::max);
            eprintln!(
                "seed {seed}: {n} of {} valid within 25 m of the axis, median {:.3} 95 % {:.3} worst {worst:.3} m, yaw 95 % {:.2} deg; {wrong} wrong; end {:.1?}",
                near.len(),
                q[0],
                q[1],
                q[3],
                rec.last().map(|r| r.boat)
            );
            assert!(near.iter().all(|r| r.est.valid), "seed {seed}: an estimate within 25 m of the axis invalid");
            assert!(worst < TOOL_MAX_M && wrong == 0, "seed {seed}: worst {worst:.3} m, {wrong} wrong");
        }
        return;
    }
    if std::env::var("DOCK_COLD_BERTH").is_ok() {
        // The fit started afresh with the boat already at the berth.
        for &seed in &seeds {
            let course = Course::random(seed);
            for bay in 0..3 {
                let at = Pose2 { x: 3.0, y: -6.0 + 6.0 * bay as f64, yaw: 0.0 };
                let rec = run(&course, at, Scenario { wind_m_s: wind, ..Scenario::still(5.0, seed * 10 + bay) });
                let valid: Vec<&Record> = rec.iter().filter(|r| r.est.valid).collect();
                let worst = valid.iter().map(|r| r.pos_err()).fold(0.0, f64::max);
                eprintln!("seed {seed} bay {bay}: {} of {} valid, worst {worst:.3} m", valid.len(), rec.len());
                assert!(valid.len() == rec.len() && worst < TOOL_MAX_M, "seed {seed} bay {bay}");
            }
        }
        return;
    }
    if std::env::var("DOCK_BERTH").is_ok() {
        for &seed in &seeds {
            let course = Course::random(seed);
            for bay in 0..3 {
                let rec = berth_run(&course, bay, 0.0, 60.0, seed * 10 + bay as u64, wind);
                let berth: Vec<&Record> = at_berth(&rec, bay, 0.5).collect();
                let worst = berth.iter().map(|r| r.pos_err()).fold(0.0, f64::max);
                let worst_yaw = berth.iter().map(|r| r.yaw_err_deg()).fold(0.0, f64::max);
                let valid = berth.iter().filter(|r| r.est.valid).count();
                let wrong = rec.iter().filter(|r| r.est.valid && r.wrong()).count();
                let all_valid = rec.iter().filter(|r| r.est.valid).count();
                eprintln!(
                    "seed {seed} bay {bay}: {} at berth, {valid} valid, worst {worst:.3} m {worst_yaw:.2} deg; {all_valid}/{} valid overall, {wrong} wrong; end boat {:.2?}",
                    berth.len(),
                    rec.len(),
                    rec.last().map(|r| r.boat)
                );
                assert!(all_valid == rec.len() && wrong == 0, "seed {seed} bay {bay}: an estimate invalid or wrong");
                assert!(
                    worst < TOOL_MAX_M && worst_yaw < TOOL_MAX_DEG,
                    "seed {seed} bay {bay}: at the berth {worst:.3} m"
                );
                if std::env::var("DOCK_TRACE").is_ok() {
                    for r in rec.iter().step_by(5) {
                        eprintln!(
                            "    t {:4.1} valid {} pos {:.3} yaw {:.2} rms {:.3} points {} boat {:.1?}",
                            r.t,
                            r.est.valid,
                            r.pos_err(),
                            r.yaw_err_deg(),
                            r.est.rms_m,
                            r.est.points,
                            r.boat
                        );
                    }
                }
            }
        }
        return;
    }
    let mut all = Vec::new();
    for seed in seeds {
        let clutter = std::env::var("DOCK_CLUTTER").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
        let v = views(seed, n, 3.0, clutter, wind);
        eprintln!("seed {seed}");
        print_views(&v);
        all.extend(v);
    }
    if std::env::var("DOCK_TRACE").is_ok() {
        for v in &all {
            eprintln!("view range {:.1} off {:.1}", v.range, v.off_deg);
            for r in &v.records {
                eprintln!(
                    "    t {:4.1} valid {} pos {:.3} yaw {:.2} rms {:.3} points {} boat {:.1?}",
                    r.t,
                    r.est.valid,
                    r.pos_err(),
                    r.yaw_err_deg(),
                    r.est.rms_m,
                    r.est.points,
                    r.boat
                );
            }
        }
    }
    let (bands, wrong) = summarise(&all);
    for (name, b) in ["8-15", "15-22", "22-30", "30-40"].iter().zip(&bands) {
        eprintln!("{name} m: {b:?}");
    }
    eprintln!("{} wrong valid estimates: {:?}", wrong.len(), wrong.iter().take(5).collect::<Vec<_>>());
    let (views, good) = bands[..3].iter().fold((0, 0), |(v, g), b| (v + b.views, g + b.good));
    assert!(good * 100 >= views * 95, "{good} of {views} views 8-30 m off good");
    assert!(wrong.is_empty(), "valid estimates wrong by > 0.5 m or 3 deg");
}

/// The tool's bounds on every run (the README's figures from it lie within them): a valid
/// estimate at the berth, or from a cold start there, or driving past, within this, m ...
const TOOL_MAX_M: f64 = 0.1;
/// ... and at the berth within this, deg.
const TOOL_MAX_DEG: f64 = 1.0;

/// The fitter was tuned on random courses 1-12 (`tune`); the tests run on others.
const VIEW_SEEDS: std::ops::RangeInclusive<u64> = 101..=110;

#[test]
fn fits_views_8_to_40_m_in_front_of_random_docks() {
    // 8 views of each course, every other one with three buoys moored in front of the dock,
    // the others in a 4 m/s gusting wind; 3 s each, the fit acquired afresh.
    let mut all = Vec::new();
    for (i, seed) in VIEW_SEEDS.enumerate() {
        let (clutter, wind) = if i % 2 == 0 { (3, 0.0) } else { (0, 4.0) };
        all.extend(views(seed, 8, 3.0, clutter, wind));
    }
    let (bands, wrong) = summarise(&all);
    let names = ["8-15", "15-22", "22-30", "30-40"];
    for (k, (name, b)) in names.iter().zip(&bands).enumerate() {
        let lo = [8.0, 15.0, 22.0, 30.0][k];
        let hi = [15.0, 22.0, 30.0, 40.1][k];
        let in_band = all.iter().filter(|v| v.range >= lo && v.range < hi);
        let (n, q) = error_quantiles(in_band.flat_map(|v| v.records.iter()));
        eprintln!(
            "{name} m: {} views, {} valid and within 0.15 m and 1 deg at the end, {} valid; \
             {n} valid estimates: position median {:.3} m, 95 % {:.3} m; yaw median {:.2} deg, 95 % {:.2} deg",
            b.views, b.good, b.valid, q[0], q[1], q[2], q[3]
        );
    }
    let (views, good) = bands[..3].iter().fold((0, 0), |(v, g), b| (v + b.views, g + b.good));
    eprintln!("8-30 m: {good} of {views} views good; {} wrong valid estimates of all", wrong.len());
    assert!(views >= 40, "only {views} views 8-30 m off");
    assert!(good * 100 >= views * 95, "{good} of {views} views 8-30 m off within 0.15 m and 1 deg");
    assert!(wrong.is_empty(), "valid estimates wrong by > 0.5 m or 3 deg: {wrong:?}");
}

#[test]
fn holds_the_berth_in_each_bay() {
    // Driven in from 25 m out along each bay's axis (the middle bay from 1 m to the side), then
    // held for 10 s and more with the boat's centre at the bay's centre (within 0.8 m: in the
    // 4 m/s wind the test's helmsman, which cannot push the hull sideways, holds it 0.6 m to
    // leeward).
    for (seed, wind) in [(101, 0.0), (102, 4.0)] {
        let course = Course::random(seed);
        for bay in 0..3 {
            let lateral = if bay == 1 { 1.0 } else { 0.0 };
            let rec = berth_run(&course, bay, lateral, 52.0, seed * 10 + bay as u64, wind);
            let berth: Vec<&Record> = at_berth(&rec, bay, 0.8).collect();
            let valid: Vec<&&Record> = berth.iter().filter(|r| r.est.valid).collect();
            let (n, q) = error_quantiles(berth.iter().copied());
            let worst = valid.iter().map(|r| r.pos_err()).fold(0.0, f64::max);
            let worst_yaw = valid.iter().map(|r| r.yaw_err_deg()).fold(0.0, f64::max);
            let wrong: Vec<&Record> = rec.iter().filter(|r| r.est.valid && r.wrong()).collect();
            eprintln!(
                "seed {seed} bay {bay}: {} scans at the berth, {n} valid; position median {:.3} 95 % {:.3} worst \
                 {worst:.3} m; yaw median {:.2} 95 % {:.2} worst {worst_yaw:.2} deg; {} of {} estimates of the run valid",
                berth.len(),
                q[0],
                q[1],
                q[2],
                q[3],
                rec.iter().filter(|r| r.est.valid).count(),
                rec.len()
            );
            assert!(berth.len() >= 100, "seed {seed} bay {bay}: only {} scans at the berth", berth.len());
            assert!(valid.len() * 100 >= berth.len() * 95, "seed {seed} bay {bay}: {n} of {} valid", berth.len());
            assert!(worst <= 0.2, "seed {seed} bay {bay}: {worst:.3} m off at the berth");
            assert!(wrong.is_empty(), "seed {seed} bay {bay}: wrong valid estimates {wrong:?}");
        }
    }
}

#[test]
fn idles_without_a_briefing_and_far_from_the_docking_area() {
    let course = Course::random(111);
    let front = Pose2 { x: -20.0, y: 0.0, yaw: 0.0 };
    let briefed = run(&course, front, Scenario::still(3.0, 1));
    assert!(briefed.len() >= 28, "{} estimates in 3 s", briefed.len());
    assert!(briefed.last().is_some_and(|r| r.est.valid && r.good()), "{:?}", briefed.last());
    let unbriefed = run(&course, front, Scenario { briefing: false, ..Scenario::still(3.0, 1) });
    assert!(unbriefed.is_empty(), "{} estimates without a briefing", unbriefed.len());
    // 110 m in front of the dock: more than 70 m from the docking area.
    let far = run(&course, Pose2 { x: -110.0, y: 0.0, yaw: 0.0 }, Scenario::still(3.0, 1));
    assert!(far.is_empty(), "{} estimates from 110 m", far.len());
}
