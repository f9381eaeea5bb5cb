//! The helm node on its inputs: a new obstacle list wakes it, its period is only a fallback
//! while lists keep coming, and its thrust carries the stamp of the list's scan.

use robotx_bus::LockStep;
use robotx_bus::testing::Script;
use robotx_helm::{HelmConfig, HelmNode};
use robotx_msgs::{ObstacleList, Stamp, topic};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

/// Obstacle lists every 100 ms, half a period out of phase with the helm's 100 ms period:
/// the helm decides once per list, on the list, and skips the period ticks between.
#[test]
fn obstacle_lists_wake_the_helm_and_the_period_is_only_a_fallback() {
    let mut ls = LockStep::new();
    // Published at 50, 150, 250 ... ms (the helm's period ticks fall at 0, 100, 200 ...),
    // stamped like a scan 30 ms before.
    ls.add(Script::<topic::Obstacles>::new("tracking", Duration::from_millis(50), |t| {
        ((t.0 / 50_000_000) % 2 == 1).then(|| ObstacleList { stamp: Stamp(t.0 - 30_000_000), ..Default::default() })
    }))
    .unwrap();
    ls.add(HelmNode::new(HelmConfig::default(), Duration::from_millis(100)).unwrap()).unwrap();
    let decisions = Rc::new(RefCell::new(Vec::new()));
    let d = decisions.clone();
    ls.tap::<topic::ThrustAuto>(move |t, m| d.borrow_mut().push((t, m.scan_stamp))).unwrap();
    ls.run_for(Duration::from_secs(10));
    let d = decisions.borrow();
    // 100 lists in 10 s: one decision each (and none on the period ticks 50 ms after them).
    assert!((95..=101).contains(&d.len()), "{} decisions in 10 s", d.len());
    // Each decision is made when its list arrives and carries that list's scan stamp.
    for (t, scan) in d.iter().skip(1) {
        assert_eq!(t.0 - scan.0, 30_000_000, "decision at {t:?} on scan {scan:?}");
    }
}

/// No lists at all: the helm still decides on its period.
#[test]
fn without_obstacle_lists_the_helm_ticks_on_its_period() {
    let mut ls = LockStep::new();
    ls.add(HelmNode::new(HelmConfig::default(), Duration::from_millis(100)).unwrap()).unwrap();
    let n = Rc::new(RefCell::new(0usize));
    let c = n.clone();
    ls.tap::<topic::ThrustAuto>(move |_, m| {
        assert_eq!(m.scan_stamp, Stamp::ZERO, "no scan behind a command made without obstacles");
        *c.borrow_mut() += 1;
    })
    .unwrap();
    ls.run_for(Duration::from_secs(10));
    assert!((99..=101).contains(&*n.borrow()), "{} decisions in 10 s", n.borrow());
}
