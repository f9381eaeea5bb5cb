//! Supervision on the boat's executor: the whole stack and the simulator under Realtime on
//! iceoryx2, in real time, with the lidar node killed (its tick panics) 12 s into the run.
//! The supervisor restarts it from the stack's factory, the lidar's features come back, and
//! the boat goes on through the navigation gates with no contact. (The helm's obstacle timeout
//! is 1 s; the restart takes about 0.15 s, so the boat does not need to stop for it.)

use robotx::stack::{self, StackConfig};
use robotx_bus::{
    Bus, BusConfig, BusError, CleanupGuard, Context, ExecConfig, Node, NodeError, NodeFactory, Realtime, RunClock,
    Setup,
};
use robotx_msgs::{NodeEventKind, Stamp, topic};
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::{Course, Environment, JudgeConfig, JudgeView, SimNode};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A node whose first instance's tick panics once the run's clock passes `at`.
struct KillAt {
    inner: Box<dyn Node>,
    at: Option<Stamp>,
}

impl Node for KillAt {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.inner.setup(s)
    }
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        if self.at.is_some_and(|t| ctx.now() >= t) {
            panic!("injected fault: {} killed mid-run", self.inner.name());
        }
        self.inner.tick(ctx)
    }
}

#[test]
fn the_lidar_node_killed_mid_run_is_restarted_and_the_boat_goes_on() {
    let course = Course::robotx2014().unwrap();
    let brief = course.briefing(JudgeConfig::default().dock_dwell_s);
    let cfg = StackConfig::embedded().unwrap();
    let bus = BusConfig::unique();
    let _clean = CleanupGuard(bus.clone());
    let monitor = Bus::new(&bus, "monitor").unwrap();
    let mut events = monitor.subscriber::<topic::Events>().unwrap();
    let mut features = monitor.subscriber::<topic::LidarFeatures>().unwrap();

    // The run's clock starts at 0 with the simulator's (as `robotx run` follows a served one).
    let mut rt = Realtime::new(bus.clone(), ExecConfig::default()).with_clock(RunClock::follow(Stamp(0), 1.0).unwrap());
    let (sim, _) =
        SimNode::with_sensors(&course, Environment::CALM, SensorConfig::robotx().unwrap(), &cfg.calib, 11).unwrap();
    rt.add(sim);
    let (view, judged) = JudgeView::new();
    rt.add(view);
    let kill_at = Stamp(12_000_000_000);
    let made = Arc::new(AtomicU64::new(0));
    for mut f in stack::factories(&brief, &cfg).unwrap() {
        let probe = f().unwrap();
        if probe.name() != "lidar" {
            rt.add_restartable(f).unwrap();
            continue;
        }
        drop(probe);
        let made = made.clone();
        let wrapped: NodeFactory = Box::new(move || {
            let first = made.fetch_add(1, Ordering::Relaxed) == 0;
            Ok(Box::new(KillAt { inner: f()?, at: first.then_some(kill_at) }) as Box<dyn Node>)
        });
        rt.add_restartable(wrapped).unwrap();
    }
    let handle = rt.start().unwrap();
    let t0 = Instant::now();
    let (mut seen, mut scans) = (Vec::new(), Vec::new());
    while t0.elapsed() < Duration::from_secs(30) {
        let now = Instant::now();
        events.drain(|e| seen.push((now, *e))).unwrap();
        features.drain(|f| scans.push((now, f.stamp))).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    let stats = handle.stop();
    let j = judged.snapshot();

    let lidar: Vec<_> = seen.iter().filter(|(_, e)| e.node.as_str() == "lidar").collect();
    let kinds: Vec<NodeEventKind> = lidar.iter().map(|(_, e)| e.kind).collect();
    let kinds: Vec<NodeEventKind> =
        kinds.into_iter().filter(|k| !matches!(k, NodeEventKind::Stalled | NodeEventKind::Recovered)).collect();
    assert_eq!(kinds, [NodeEventKind::Panicked, NodeEventKind::Restarted], "{lidar:?}");
    assert_eq!(made.load(Ordering::Relaxed), 2, "one fresh lidar node");
    let st = stats.iter().find(|(n, _)| n == "lidar").unwrap().1;
    assert_eq!(st.restarts, 1);
    // The features stop with the kill and come back from the fresh instance.
    let at_panic = lidar.iter().find(|(_, e)| e.kind == NodeEventKind::Panicked).unwrap().0;
    let back = scans.iter().find(|(t, _)| *t > at_panic).map(|(t, _)| t.duration_since(at_panic));
    eprintln!(
        "lidar killed at {:.1} s; features back {:?} later; {} scans in all; {} track points, contacts {}",
        at_panic.duration_since(t0).as_secs_f64(),
        back,
        scans.len(),
        j.track.len(),
        j.contacts.len()
    );
    let back = back.expect("features after the restart");
    assert!(back < Duration::from_secs(1), "features back after {back:?}");
    assert!(scans.iter().filter(|(t, _)| *t > at_panic).count() > 100, "and they go on");
    // The boat goes on, and touches nothing.
    assert!(j.contacts.is_empty(), "contacts: {:?}", j.contacts);
    let (first, last) = (j.track.first().unwrap().1, j.track.last().unwrap().1);
    assert!((last[0] - first[0]).hypot(last[1] - first[1]) > 20.0, "the boat moved: {first:?} -> {last:?}");
    let card = robotx_sim::Scorecard::from_msg(&j.score.unwrap());
    let nav = card.tasks.iter().find(|t| t.task == "navigation").unwrap();
    eprintln!("{card}");
    assert!(nav.score > 0.0, "{card}");
}
