//! Algorithm 1 on the simulator: the boat drives a gentle curve up the robotx2014 course while
//! the lidar node turns scans into features; the simulator's ground truth (which objects each
//! scan hit, where every object is) says what should have become a feature.

use robotx_bus::LockStep;
use robotx_calib::Calibration;
use robotx_lidar::{LidarConfig, LidarNode};
use robotx_msgs::{FeatureList, LidarHits, NavState, Stamp, TruthObjects, topic};
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Catalogue, Course, Environment, Helmsman, SimNode, WAMV_BEAM_M, Wind};
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::rc::Rc;
use std::time::Duration;

/// Forward with a slow turn to port.
fn gentle_curve(_: f64) -> (f32, f32) {
    (0.35, 0.45)
}

#[derive(Default)]
struct Seen {
    hits: Vec<LidarHits>,
    features: Vec<(Stamp, FeatureList)>,
    nav: Vec<NavState>,
    /// The objects' truth, as often as the simulator publishes it.
    objects: Vec<(Stamp, TruthObjects)>,
}

impl Seen {
    /// The objects' truth nearest `t`.
    fn objects_at(&self, t: Stamp) -> &TruthObjects {
        &self.objects.iter().min_by_key(|(s, _)| (s.0 - t.0).abs()).unwrap().1
    }
}

fn run(course: &Course, env: Environment, seconds: f64, pattern: fn(f64) -> (f32, f32)) -> Seen {
    let calib = Calibration::wamv().unwrap();
    let mut sensors = SensorConfig::robotx().unwrap();
    sensors.enabled.camera = false;
    sensors.enabled.hydrophones = false;
    let (sim, _) = SimNode::with_sensors(course, env, sensors, &calib, 11).unwrap();
    let config = LidarConfig { boundary_enu_m: course.boundary_m.clone(), ..Default::default() };
    let lidar = LidarNode::new(config).unwrap();
    let mut ls = LockStep::new();
    ls.add(sim).unwrap();
    ls.add(robotx_nav::NavNode::new(course.origin)).unwrap();
    ls.add(Helmsman::new(move |t| Some(pattern(t)))).unwrap();
    ls.add(robotx_drivers::estop::EStopChain::new(robotx_drivers::estop::ChainParams::default())).unwrap();
    ls.add(lidar).unwrap();
    let seen: Rc<RefCell<Seen>> = Rc::default();
    let s = seen.clone();
    ls.tap::<topic::LidarHits>(move |_, m| s.borrow_mut().hits.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::LidarFeatures>(move |t, m| s.borrow_mut().features.push((t, *m))).unwrap();
    let s = seen.clone();
    ls.tap::<topic::TruthNav>(move |_, m| s.borrow_mut().nav.push(*m)).unwrap();
    let s = seen.clone();
    ls.tap::<topic::TruthObjects>(move |t, m| s.borrow_mut().objects.push((t, *m))).unwrap();
    ls.run_for(Duration::from_secs_f64(seconds));
    drop(ls);
    Rc::try_unwrap(seen).ok().unwrap().into_inner()
}

fn point_like(kind: &str) -> bool {
    !(kind.contains("dock") || kind.contains("placard") || kind.contains("pinger"))
}

/// Every point-like object within 60 m that the beams hit in three consecutive scans is a
/// feature within 1 s of the third, within 2 m of where it is then (buoys swing on their
/// moorings). Returns how many objects were checked.
fn hit_three_scans_become_features(seen: &Seen) -> usize {
    let end = seen.features.last().unwrap().0;
    let mut checked = BTreeSet::new();
    for w in seen.hits.windows(3) {
        let t = w[2].stamp;
        if t.secs_since(Stamp(0)) + 1.0 > end.secs_f64() {
            break;
        }
        let objects = seen.objects_at(t);
        for o in objects.objects.iter().filter(|o| point_like(o.kind.as_str())) {
            let pos = [o.position.x, o.position.y];
            let hit = w.iter().all(|h| h.objects.iter().any(|x| x.object == o.id && x.points > 0));
            if !hit || dist(pos, boat_at(&seen.nav, t)) > 60.0 || checked.contains(&o.id) {
                continue;
            }
            let found = seen
                .features
                .iter()
                .filter(|(s, _)| s.0 >= t.0 && s.secs_since(t) <= 1.0)
                .any(|(_, l)| l.features.iter().any(|f| dist([f.position.x, f.position.y], pos) < 2.0));
            assert!(found, "object {} ({}) at {pos:?}, hit 3 scans to {t:?}, no feature", o.id, o.kind.as_str());
            checked.insert(o.id);
        }
    }
    checked.len()
}

/// Feature ids that were never near an object: within 3 m of a point-like one (where it was
/// at that time) or 12 m of a dock. Water, shore or noise.
fn false_features(seen: &Seen) -> BTreeMap<u32, robotx_msgs::Feature> {
    let mut false_ids = BTreeMap::new();
    let mut true_ids = BTreeSet::new();
    for (t, l) in &seen.features {
        let objects = seen.objects_at(*t);
        for f in l.features.iter() {
            let p = [f.position.x, f.position.y];
            let near = objects.objects.iter().any(|o| {
                let d = dist(p, [o.position.x, o.position.y]);
                if point_like(o.kind.as_str()) { d < 3.0 } else { d < 12.0 }
            });
            if near {
                true_ids.insert(f.id);
            } else {
                false_ids.insert(f.id, *f);
            }
        }
    }
    false_ids.retain(|id, _| !true_ids.contains(id));
    false_ids
}

/// The boat's truth pose nearest `t`.
fn boat_at(nav: &[NavState], t: Stamp) -> [f64; 2] {
    let n = nav.iter().min_by_key(|n| (n.stamp.0 - t.0).abs()).unwrap();
    [n.pose.x, n.pose.y]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[test]
fn buoys_hit_three_scans_running_become_features_within_a_second_and_little_else_does() {
    let course = Course::robotx2014().unwrap();
    let seen = run(&course, Environment::CALM, 12.0, gentle_curve);
    let boat_start = boat_at(&seen.nav, Stamp(0));
    let boat_end = boat_at(&seen.nav, seen.nav.last().unwrap().stamp);
    assert!(dist(boat_start, boat_end) > 5.0, "the boat moved {boat_start:?} -> {boat_end:?}");
    let checked = hit_three_scans_become_features(&seen);
    assert!(checked >= 6, "only {checked} objects checked");
    let false_ids = false_features(&seen);
    assert!(false_ids.len() <= 1, "{} false features: {false_ids:?}", false_ids.len());
    // The water returned points in every scan, so the false-feature count above covers them:
    // a water return that became a feature would be one far from every object.
    assert!(seen.hits.iter().all(|h| h.water_points > 0));
    let ids: BTreeSet<u32> = seen.features.iter().flat_map(|(_, l)| l.features.iter().map(|f| f.id)).collect();
    eprintln!("{checked} objects checked, {} feature ids, {} false", ids.len(), false_ids.len());
}

/// Full ahead, a slow weave either side of the course line, now and then a hard turn.
fn weave(t: f64) -> (f32, f32) {
    let w = 0.12 * (t * std::f64::consts::TAU / 40.0).sin() as f32;
    (0.5 + w, 0.5 - w)
}

#[test]
fn fewer_than_one_false_feature_a_minute_on_a_cluttered_windy_course() {
    // A random course (the obstacle field's 15-30 buoys among the tasks'), a 6 m/s wind with
    // gusts that swings every moored buoy about its anchor and heels the boat, waves (the
    // sensor's roll and pitch), the water's sparse weak returns, 3 minutes.
    let course = Course::random(5);
    let env = Environment {
        wind: Wind { mean_speed_m_s: 6.0, toward_rad: 0.6, gust_sigma_m_s: 1.8, gust_tau_s: 2.0 },
        current_m_s: [0.1, 0.05],
        seed: 3,
    };
    let seen = run(&course, env, 180.0, weave);
    let start = boat_at(&seen.nav, Stamp(0));
    let far = seen.nav.iter().map(|n| dist(start, [n.pose.x, n.pose.y])).fold(0.0, f64::max);
    assert!(far > 60.0, "the boat went only {far:.0} m from its start");
    // The buoys drifted: someone moved more than half a metre from where it started.
    let (first, last) = (&seen.objects[0].1, &seen.objects.last().unwrap().1);
    let drift = first
        .objects
        .iter()
        .zip(last.objects.iter())
        .map(|(a, b)| dist([a.position.x, a.position.y], [b.position.x, b.position.y]))
        .fold(0.0, f64::max);
    assert!(drift > 0.5, "the buoys drifted at most {drift:.2} m");
    let checked = hit_three_scans_become_features(&seen);
    assert!(checked >= 15, "only {checked} objects checked");
    let false_ids = false_features(&seen);
    let minutes = seen.features.last().unwrap().0.secs_f64() / 60.0;
    eprintln!("{checked} objects checked over {minutes:.1} min, {} false features: {false_ids:?}", false_ids.len());
    assert!(
        (false_ids.len() as f64) < minutes,
        "{} false features in {minutes:.1} min: {false_ids:?}",
        false_ids.len()
    );
    assert!(seen.hits.iter().all(|h| h.water_points > 0), "the water returned points in every scan");
    // Ids hold: a buoy the beams lose now and then (far, hidden behind another, swept by the
    // roll) comes back as the same feature. Each feature id goes to its nearest object.
    let mut per: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();
    for (t, l) in &seen.features {
        let objects = seen.objects_at(*t);
        for f in l.features.iter() {
            let p = [f.position.x, f.position.y];
            let nearest = objects
                .objects
                .iter()
                .min_by(|a, b| dist(p, [a.position.x, a.position.y]).total_cmp(&dist(p, [b.position.x, b.position.y])));
            if let Some(o) = nearest.filter(|o| point_like(o.kind.as_str())) {
                per.entry(o.id).or_default().insert(f.id);
            }
        }
    }
    let most = per.values().map(BTreeSet::len).max().unwrap_or(0);
    let total: usize = per.values().map(BTreeSet::len).sum();
    eprintln!("{} point-like objects were features, with {total} ids, at most {most} each", per.len());
    assert!(total <= per.len() * 3 / 2 && most <= 4, "{total} ids for {} objects, at most {most} each", per.len());
}

#[test]
fn two_buoys_a_metre_and_a_half_apart_stay_two_features() {
    // Two markers side by side, 1.5 m between centres (1.05 m of water between them), across
    // the line of sight; the boat drives past them at ~3 m.
    let text = robotx_sim::course::ROBOTX2014_TOML.replacen(
        "position_m = [-5.0, 12.0]\n",
        "position_m = [-5.0, 12.0]\n\n[[objects]]\nkind = \"surmark_46104\"\nposition_m = [20.0, -3.75]\n\n[[objects]]\nkind = \"surmark_46104\"\nposition_m = [20.0, -2.25]\n",
        1,
    );
    let course = Course::from_toml_str(&text, &Catalogue::robotx().unwrap(), WAMV_BEAM_M).unwrap();
    let mid = [20.0, -3.0];
    let seen = run(&course, Environment::CALM, 12.0, |_| (0.3, 0.3));
    // World positions carry the GPS's error (~0.6 m), the same for both buoys in one scan: count
    // the features about the pair, and measure their separation within a scan.
    let (mut lists, mut two, mut separations) = (0, 0, Vec::new());
    let mut ids = BTreeSet::new();
    for (_, l) in &seen.features {
        let near: Vec<&robotx_msgs::Feature> =
            l.features.iter().filter(|f| dist([f.position.x, f.position.y], mid) < 3.0).collect();
        assert!(near.len() <= 2, "{} features about the pair: {near:?}", near.len());
        if ids.len() == 2 || near.len() == 2 {
            lists += 1;
        }
        ids.extend(near.iter().map(|f| f.id));
        if let [a, b] = near[..] {
            two += 1;
            if (a.stamp.0 - b.stamp.0).abs() < 100_000_000 {
                separations.push(dist([a.position.x, a.position.y], [b.position.x, b.position.y]));
            }
        }
    }
    eprintln!("{two} of {lists} lists with both, ids {ids:?}, separations {separations:.2?}");
    assert_eq!(ids.len(), 2, "each buoy kept one id: {ids:?}");
    assert!(lists >= 50 && two * 10 >= lists * 9, "both buoys in only {two} of {lists} lists");
    assert!(separations.len() >= 20, "{} same-scan pairs", separations.len());
    assert!(separations.iter().all(|d| (d - 1.5).abs() < 0.4), "separations {separations:.2?}");
}
