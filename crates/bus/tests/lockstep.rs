//! LockStep: determinism, replay through a node, wake-ups and timeouts on a simulated clock.

mod common;

use common::{Beater, Filter, Source, Watchdog};
use robotx_bus::log::{FixedFormat, Log, Recorder, RecorderOptions, ReplayNode, record_lockstep};
use robotx_bus::{LockStep, TickCause};
use robotx_msgs::{SliceTopic, Stamp, Topic, topic};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A recorded output: topic, log time, JSON bytes.
type Output = (String, u64, Vec<u8>);

fn run_pipeline(path: &std::path::Path, seed: u64, secs: u64) {
    let mut ls = LockStep::new();
    ls.add(Source::new(seed)).unwrap();
    ls.add(Filter::new()).unwrap();
    let rec = Recorder::create(path, RecorderOptions::deterministic()).unwrap();
    record_lockstep(&mut ls, &rec.sink()).unwrap();
    ls.run_for(Duration::from_secs(secs));
    let s = ls.stats("filter").unwrap();
    assert_eq!(s.ticks, secs * 10 + 1, "the filter ticks once per NavState (t = 0 ..= secs)");
    drop(ls);
    let sum = rec.finish().unwrap();
    assert_eq!(sum.dropped, 0);
    assert!(sum.written > secs * 20, "{sum:?}");
}

#[test]
fn two_runs_write_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"), dir.path().join("c.mcap"));
    run_pipeline(&a, 42, 30);
    run_pipeline(&b, 42, 30);
    run_pipeline(&c, 43, 30);
    let (ba, bb, bc) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), std::fs::read(&c).unwrap());
    assert!(ba.len() > 100_000, "a real log: {} bytes", ba.len());
    assert!(ba == bb, "same seed, same bytes");
    assert!(ba != bc, "another seed must change the log (the test can fail)");
}

#[test]
fn a_log_fed_through_a_node_reproduces_its_outputs_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    run_pipeline(&path, 7, 20);
    let log = Log::read(&path).unwrap();
    assert!(log.truncated.is_none());

    let mut ls = LockStep::new();
    let replay = ReplayNode::new("replay", &log, &[topic::NavState::NAME, topic::LidarScan::NAME]).unwrap();
    ls.add(replay).unwrap();
    ls.add(Filter::new()).unwrap();
    let outputs: Rc<RefCell<Vec<Output>>> = Rc::default();
    let o1 = outputs.clone();
    ls.tap::<topic::Heading>(move |t, m| {
        let mut b = Vec::new();
        topic::Heading::encode(m, &mut b).unwrap();
        o1.borrow_mut().push((topic::Heading::NAME.into(), t.0 as u64, b));
    })
    .unwrap();
    let o2 = outputs.clone();
    ls.tap::<topic::LidarFeatures>(move |t, m| {
        let mut b = Vec::new();
        topic::LidarFeatures::encode(m, &mut b).unwrap();
        o2.borrow_mut().push((topic::LidarFeatures::NAME.into(), t.0 as u64, b));
    })
    .unwrap();
    ls.run_for(Duration::from_secs(21));

    let recorded: Vec<Output> = log
        .messages
        .iter()
        .filter(|m| m.topic == topic::Heading::NAME || m.topic == topic::LidarFeatures::NAME)
        .map(|m| (m.topic.clone(), m.log_time, m.data.clone()))
        .collect();
    let replayed = outputs.borrow();
    assert_eq!(recorded.len(), 201 + 41);
    assert_eq!(replayed.len(), recorded.len());
    for (i, (r, p)) in recorded.iter().zip(replayed.iter()).enumerate() {
        assert_eq!(r, p, "output {i} differs");
    }
}

#[test]
fn a_silent_input_times_out_on_simulated_time() {
    let mut ls = LockStep::new();
    ls.add(Beater::new(Stamp::from_secs_f64(2.05))).unwrap();
    ls.add(Watchdog::new(Duration::from_millis(350))).unwrap();
    let engaged: Rc<RefCell<Vec<Stamp>>> = Rc::default();
    let e2 = engaged.clone();
    ls.tap::<topic::EStop>(move |t, m| {
        assert!(m.engaged);
        e2.borrow_mut().push(t);
    })
    .unwrap();
    ls.run_for(Duration::from_secs(5));
    // Beats at 0.0, 0.1, .., 2.0 s; the last one at 2.0 s, so the timeout is 2.35 s.
    assert_eq!(*engaged.borrow(), vec![Stamp::from_secs_f64(2.35)]);
    let s = ls.stats("watchdog").unwrap();
    assert_eq!(s.ticks, 21 + s.input_timeouts, "one tick per beat plus one per timeout");
    // After the first timeout it re-arms: 2.35, 2.70, ... 4.80 s.
    assert_eq!(s.input_timeouts, 8);
}

#[test]
fn woken_nodes_run_at_the_publish_time_in_registration_order() {
    struct Probe {
        input: Option<robotx_bus::Input<topic::Heartbeat>>,
        seen: Arc<Mutex<Vec<(Stamp, TickCause, u64)>>>,
    }
    impl robotx_bus::Node for Probe {
        fn name(&self) -> &str {
            "probe"
        }
        fn setup(&mut self, s: &mut robotx_bus::Setup<'_>) -> Result<(), robotx_bus::BusError> {
            self.input = Some(s.subscribe::<topic::Heartbeat>(robotx_bus::Trigger::Wake)?);
            Ok(())
        }
        fn tick(&mut self, ctx: &mut robotx_bus::Context<'_>) -> Result<(), robotx_bus::NodeError> {
            let i = self.input.ok_or("no input")?;
            let mut last = 0;
            ctx.read(&i, |m| last = m.seq);
            self.seen.lock().unwrap().push((ctx.now(), ctx.cause(), last));
            Ok(())
        }
    }
    let seen: Arc<Mutex<Vec<(Stamp, TickCause, u64)>>> = Arc::default();
    let mut ls = LockStep::new();
    // The probe is added first, so at each instant it runs before the beater; it is then woken
    // by the beat and runs again at the same simulated time.
    ls.add(Probe { input: None, seen: seen.clone() }).unwrap();
    ls.add(Beater::new(Stamp::from_secs_f64(0.25))).unwrap();
    ls.run_for(Duration::from_secs(1));
    let v = seen.lock().unwrap();
    assert_eq!(
        *v,
        vec![
            (Stamp(0), TickCause::Input, 1),
            (Stamp(100_000_000), TickCause::Input, 2),
            (Stamp(200_000_000), TickCause::Input, 3)
        ]
    );
}
