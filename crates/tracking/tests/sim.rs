//! Tracking in the simulator, under LockStep with the lidar and colour nodes: robotx2014 in a
//! 4 m/s gusting wind (every moored buoy swings about its anchor), the boat circling slowly
//! among the first gates for 10 minutes, two extra buoys with 4 m of water between them.
//! Checked against the simulator's truth: no buoy more than 2 m from any other object switches
//! track ids, every marker buoy's footprint is inside its obstacle polygon, the 4 m passage
//! stays open for the boat, and the gates come out green to port, red to starboard.
//!
//! The truth is compared where the boat's navigation puts it: each object relative to the
//! boat's true pose, placed relative to the pose the GPS compass gives (the frame the tracks,
//! and the helm, live in). The GPS's slowly wandering error moves the whole frame by up to a
//! metre, the boat with the buoys.

use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_lidar::{LidarConfig, LidarNode};
use robotx_msgs::{Colour, GateList, NavState, ObstacleList, Point2, TrackList, TruthObjects, topic};
use robotx_nav::NavSource;
use robotx_sim::course::Placed;
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Course, Environment, Helmsman, SimNode, Wind};
use robotx_tracking::{GateParams, ObstacleParams, TrackerParams, TrackingNode};
use robotx_vision::ColourNode;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;
use std::time::Duration;

struct State {
    truth: Option<TruthObjects>,
    nav: NavSource,
    truth_nav: Option<NavState>,
    /// Per truth object, the track ids it has had (in order, no repeats).
    ids: BTreeMap<u32, Vec<u32>>,
    lists: u32,
    hulls_checked: u32,
    hull_misses: Vec<String>,
    /// The polygons' gap and the footprints' gap at each check.
    passage: Vec<(f64, f64)>,
    last_gates: Option<GateList>,
    last_tracks: Option<TrackList>,
}

impl State {
    /// The truth with its objects moved into the navigation's frame.
    fn truth_in_nav(&mut self) -> Option<TruthObjects> {
        let (mut truth, t) = (self.truth?, self.truth_nav?);
        let n = self.nav.pose()?.at(t.stamp);
        let (st, ct) = t.pose.yaw.sin_cos();
        let (sn, cn) = n.yaw.sin_cos();
        for o in truth.objects.as_mut_slice() {
            let (dx, dy) = (o.position.x - t.pose.x, o.position.y - t.pose.y);
            let (rx, ry) = (ct * dx + st * dy, -st * dx + ct * dy);
            o.position = Point2 { x: n.x + cn * rx - sn * ry, y: n.y + sn * rx + cn * ry };
        }
        Some(truth)
    }
}

fn inside(poly: &[Point2], x: f64, y: f64) -> bool {
    (0..poly.len()).all(|k| {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x) >= -1e-9
    })
}

/// Least distance between two convex polygons' vertices and edges.
fn poly_gap(a: &[Point2], b: &[Point2]) -> f64 {
    let seg = |p: Point2, u: Point2, v: Point2| {
        let (dx, dy) = (v.x - u.x, v.y - u.y);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 { (((p.x - u.x) * dx + (p.y - u.y) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
        (p.x - u.x - t * dx).hypot(p.y - u.y - t * dy)
    };
    let one = |a: &[Point2], b: &[Point2]| {
        a.iter()
            .map(|&p| (0..b.len()).map(|k| seg(p, b[k], b[(k + 1) % b.len()])).fold(f64::MAX, f64::min))
            .fold(f64::MAX, f64::min)
    };
    one(a, b).min(one(b, a))
}

#[test]
fn ten_minutes_of_drifting_buoys_keep_their_ids_hulls_and_gates() {
    let mut course = Course::robotx2014().unwrap();
    let s = course.start;
    // The passage: two marker buoys 4.65 m apart centre to centre (4 m of water), 14 m out.
    let pair = [[s.x_m + 14.0, s.y_m - 14.0], [s.x_m + 14.0, s.y_m - 14.0 + 4.65]];
    for p in pair {
        course.tasks.obstacles.buoys.push(Placed {
            kind: "marker_buoy".into(),
            colour: Some(Colour::White),
            position_m: p,
            yaw_rad: 0.0,
        });
    }
    let env = Environment {
        wind: Wind { mean_speed_m_s: 4.0, toward_rad: 0.6, gust_sigma_m_s: 1.2, gust_tau_s: 2.0 },
        current_m_s: [0.0, 0.0],
        seed: 4,
    };
    let calib = Calibration::wamv().unwrap();
    let mut sensors = SensorConfig::robotx().unwrap();
    sensors.enabled.hydrophones = false;
    let (sim, _) = SimNode::with_sensors(&course, env, sensors, &calib, 9).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    ls.add(robotx_nav::NavNode::new(course.origin)).unwrap();
    // A slow circle among the first gates.
    ls.add(Helmsman::constant(0.32, 0.2)).unwrap();
    ls.add(robotx_drivers::estop::EStopChain::new(robotx_drivers::estop::ChainParams::default())).unwrap();
    ls.add(LidarNode::new(LidarConfig { boundary_enu_m: course.boundary_m.clone(), ..Default::default() }).unwrap())
        .unwrap();
    ls.add(ColourNode::new(calib.camera("front").unwrap().clone())).unwrap();
    ls.add(TrackingNode::new(TrackerParams::default(), ObstacleParams::default(), GateParams::default())).unwrap();
    let state = Rc::new(RefCell::new(State {
        truth: None,
        nav: NavSource::new(),
        truth_nav: None,
        ids: BTreeMap::new(),
        lists: 0,
        hulls_checked: 0,
        hull_misses: Vec::new(),
        passage: Vec::new(),
        last_gates: None,
        last_tracks: None,
    }));
    let st = state.clone();
    ls.tap::<topic::TruthObjects>(move |_, m| st.borrow_mut().truth = Some(*m)).unwrap();
    let st = state.clone();
    ls.tap::<topic::TruthNav>(move |_, m| st.borrow_mut().truth_nav = Some(*m)).unwrap();
    let st = state.clone();
    ls.tap::<topic::NavState>(move |_, m| st.borrow_mut().nav.on_state(*m)).unwrap();
    let st = state.clone();
    ls.tap::<topic::Tracks>(move |_, m| {
        let mut s = st.borrow_mut();
        s.lists += 1;
        let Some(truth) = s.truth_in_nav() else { return };
        let objs: Vec<_> = truth.objects.iter().filter(|o| o.kind.as_str().contains("buoy")).copied().collect();
        for o in &objs {
            let crowded = truth
                .objects
                .iter()
                .any(|q| q.id != o.id && (q.position.x - o.position.x).hypot(q.position.y - o.position.y) < 2.0);
            if crowded {
                continue;
            }
            // Confirmed tracks only (10 sightings): a tentative id is provisional, and one that
            // a far buoy seen twice got may lapse before it is seen again.
            let near = m
                .tracks
                .iter()
                .filter(|f| f.hits >= TrackerParams::default().confirm_hits)
                .map(|f| ((f.position.x - o.position.x).hypot(f.position.y - o.position.y), f.id))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((_, id)) = near.filter(|(d, _)| *d < 1.0) {
                let ids = s.ids.entry(o.id).or_default();
                if ids.last() != Some(&id) {
                    ids.push(id);
                }
            }
        }
        s.last_tracks = Some(*m);
    })
    .unwrap();
    let st = state.clone();
    let mut k = 0u32;
    ls.tap::<topic::Obstacles>(move |_, m: &ObstacleList| {
        k += 1;
        if !k.is_multiple_of(20) {
            return;
        }
        let mut s = st.borrow_mut();
        let (Some(truth), Some(tracks)) = (s.truth_in_nav(), s.last_tracks) else { return };
        // Every marker buoy within the lidar's 60 m with a track within 1 m: its footprint
        // inside that track's polygon. (Beyond, a buoy is one ring's few points.)
        let Some(boat) = s.nav.pose() else { return };
        for o in truth.objects.iter().filter(|o| o.kind.as_str() == "marker_buoy") {
            if (o.position.x - boat.x).hypot(o.position.y - boat.y) > 60.0 {
                continue;
            }
            let Some(t) = tracks.tracks.iter().find(|f| (f.position.x - o.position.x).hypot(f.position.y - o.position.y) < 1.0) else { continue };
            let Some(ob) = m.obstacles.iter().find(|ob| ob.id == t.id) else { continue };
            s.hulls_checked += 1;
            let ok = (0..16).all(|a| {
                let th = a as f64 * std::f64::consts::TAU / 16.0;
                inside(ob.polygon.as_slice(), o.position.x + 0.325 * th.cos(), o.position.y + 0.325 * th.sin())
            });
            if !ok {
                let off = (t.position.x - o.position.x).hypot(t.position.y - o.position.y);
                s.hull_misses.push(format!("buoy {} at ({:.2}, {:.2}): track at ({:.2}, {:.2}) {off:.2} m off, extent {:?}, obstacle {} buffer {}", o.id, o.position.x, o.position.y, t.position.x, t.position.y, t.extent, ob.id, ob.buffer_m));
            }
        }
        // The passage between the pair's polygons.
        let near_pair = |p: [f64; 2]| {
            let t = tracks.tracks.iter().find(|f| (f.position.x - p[0]).hypot(f.position.y - p[1]) < 1.5)?;
            m.obstacles.iter().find(|ob| ob.id == t.id)
        };
        if let (Some(a), Some(b)) = (near_pair(pair[0]), near_pair(pair[1])) {
            let g = poly_gap(a.polygon.as_slice(), b.polygon.as_slice());
            // The water between the two footprints just then (they swing on their moorings).
            let at = |p: [f64; 2]| truth.objects.iter().find(|o| (o.position.x - p[0]).hypot(o.position.y - p[1]) < 1.5).map(|o| o.position);
            if let (Some(u), Some(v)) = (at(pair[0]), at(pair[1])) {
                s.passage.push((g, (u.x - v.x).hypot(u.y - v.y) - 0.65));
            }
        }
    })
    .unwrap();
    let st = state.clone();
    ls.tap::<topic::Gates>(move |_, m| st.borrow_mut().last_gates = Some(*m)).unwrap();
    ls.run_for(Duration::from_secs_f64(600.0));
    drop(ls);
    let s = Rc::try_unwrap(state).ok().unwrap().into_inner();
    let switched: Vec<_> = s.ids.iter().filter(|(_, v)| v.len() > 1).collect();
    eprintln!("{} track lists; {} buoys tracked, {} switched ids: {switched:?}", s.lists, s.ids.len(), switched.len());
    eprintln!(
        "{} hulls checked, {} missed: {:?}",
        s.hulls_checked,
        s.hull_misses.len(),
        s.hull_misses.iter().take(5).collect::<Vec<_>>()
    );
    let pn = s.passage.len();
    let (pmin, at) = s.passage.iter().copied().fold((f64::MAX, 0.0), |m, p| if p.0 < m.0 { p } else { m });
    let wmin = s.passage.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    eprintln!("passage: {pn} checks, narrowest {pmin:.2} m (the water then {at:.2} m; at its narrowest {wmin:.2} m)");
    // The README's figures: the run is deterministic (seeded wind, sensors and simulator), so
    // they are held exactly: 17 buoys, 1,697 hull checks, the passage at its narrowest 2.92 m
    // (for 4.00 m of water).
    assert_eq!(s.ids.len(), 17, "buoys tracked");
    assert!(switched.is_empty(), "{switched:?}");
    assert_eq!(s.hulls_checked, 1697, "hull checks");
    assert!(s.hull_misses.is_empty(), "{:?}", s.hull_misses);
    assert!(pn > 50, "the pair was seen in {pn} checks");
    assert!((pmin - 2.92).abs() < 0.005, "the passage at its narrowest {pmin} m, not 2.92");
    assert!((at - 4.00).abs() < 0.005, "the water then {at} m, not 4.00");
    assert!(pmin >= robotx_sim::WAMV_BEAM_M + 0.1, "the passage closed to {pmin} m");
    // Gates: each one's left buoy green and right one red in truth, passing east-ish.
    let gates = s.last_gates.expect("a gate list");
    let mut s = s;
    let truth = s.truth_in_nav().unwrap();
    let colour_at = |p: Point2| {
        truth.objects.iter().filter(|o| (o.position.x - p.x).hypot(o.position.y - p.y) < 1.5).map(|o| o.colour).next()
    };
    eprintln!(
        "{} gates: {:?}",
        gates.gates.len(),
        gates.gates.iter().map(|g| (g.left, g.right, g.direction)).collect::<Vec<_>>()
    );
    assert!(!gates.gates.is_empty());
    // Every gate's buoys are what the gate says they are; the green-red gates (there must be
    // some: the navigation gates) are passed eastward, green to port.
    assert!(gates.gates.iter().any(|g| g.left_colour == Colour::Green && g.right_colour == Colour::Red));
    for g in gates.gates.iter() {
        assert_eq!(colour_at(g.left), Some(g.left_colour), "{g:?}");
        assert_eq!(colour_at(g.right), Some(g.right_colour), "{g:?}");
        if g.left_colour == g.right_colour {
            continue;
        }
        assert_eq!((g.left_colour, g.right_colour), (Colour::Green, Colour::Red), "{g:?}");
        assert!(g.direction.cos() > 0.7, "the course's gates are passed eastward: {g:?}");
    }
}
