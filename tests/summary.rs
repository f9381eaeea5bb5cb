//! The run's summary comes from topics (`robotx::summary::SummaryNode` for the stack's,
//! `robotx_sim::JudgeView` for the judges'), so it is the same under either executor: here the
//! simulator with a scripted helmsman and the e-stop chain under LockStep and under Realtime on
//! iceoryx2, each summarised by the two nodes.

use robotx::summary::{Seen, SummaryNode};
use robotx_bus::{BusConfig, CleanupGuard, ExecConfig, LockStep, Node, Realtime};
use robotx_drivers::estop::{ChainParams, EStopChain};
use robotx_sim::{Course, Environment, Helmsman, JudgeView, Judged, Scorecard, SimNode};
use std::time::Duration;

fn nodes() -> Vec<Box<dyn Node>> {
    let (sim, _) = SimNode::new(&Course::robotx2014().unwrap(), Environment::CALM).unwrap();
    vec![Box::new(sim), Box::new(Helmsman::constant(1.0, 1.0)), Box::new(EStopChain::new(ChainParams::default()))]
}

fn check(s: &Judged, seen: &Seen, seconds: f64, what: &str) {
    let score = s.score.unwrap_or_else(|| panic!("{what}: no sim/score"));
    let card = Scorecard::from_msg(&score);
    assert_eq!(card.tasks.len(), 5, "{what}: {card}");
    assert_eq!(card.max_total, card.tasks.iter().map(|t| t.max).sum::<f64>(), "{what}");
    // The true track at 2 Hz, moving east under full thrust.
    let n = s.track.len() as f64;
    assert!((n - 2.0 * seconds).abs() <= 2.0, "{what}: {n} track points in {seconds} s");
    let (first, last) = (s.track[0].1, s.track[s.track.len() - 1].1);
    assert!(last[0] - first[0] > 0.5 * seconds, "{what}: moved {:?} -> {:?}", first, last);
    assert!(s.contacts.is_empty(), "{what}: {:?}", s.contacts);
    // No mission runs: the stack's side saw no task, no track, no report.
    assert!(seen.events.is_empty() && seen.tracks.is_empty() && seen.reports.is_empty(), "{what}: {seen:?}");
}

#[test]
fn the_same_summary_node_works_under_lockstep_and_realtime() {
    let seconds = 4.0;
    let mut ls = LockStep::new();
    for n in nodes() {
        ls.add_boxed(n).unwrap();
    }
    let (node, lock_seen) = SummaryNode::new();
    ls.add(node).unwrap();
    let (node, lock_judged) = JudgeView::new();
    ls.add(node).unwrap();
    ls.run_for(Duration::from_secs_f64(seconds));
    check(&lock_judged.snapshot(), &lock_seen.snapshot(), seconds, "LockStep");

    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let mut rt = Realtime::new(cfg, ExecConfig::default());
    for n in nodes() {
        rt.add_boxed(n);
    }
    let (node, rt_seen) = SummaryNode::new();
    rt.add(node);
    let (node, rt_judged) = JudgeView::new();
    rt.add(node);
    let h = rt.start().unwrap();
    std::thread::sleep(Duration::from_secs_f64(seconds));
    h.stop();
    check(&rt_judged.snapshot(), &rt_seen.snapshot(), seconds, "Realtime");
}
