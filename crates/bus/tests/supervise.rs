//! The Realtime executor's supervisor: a node whose tick panics is restarted from its factory
//! after the back-off and runs again; one that panics every time is given up at the policy's
//! limit while the others run on; a node without a factory is given up at once; a tick that
//! runs past its stall limit is reported while it still runs, and again when it returns.
//! Every event is on `system/events`, the counts on `system/health`.

use robotx_bus::{
    Bus, BusConfig, BusError, CleanupGuard, Context, ExecConfig, Node, NodeError, Output, Realtime, RestartPolicy,
    Setup,
};
use robotx_msgs::{NodeEvent, NodeEventKind, NodeHealth, TaskStatus, topic};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Publishes a count on `mission/status` every 20 ms (in `progress`), panics on the ticks the
/// shared plan says, sleeps on the one it says.
struct Worker {
    name: &'static str,
    out: Option<Output<topic::TaskStatus>>,
    ticks: u64,
    /// Instances made so far (the factory counts them).
    instance: u64,
    /// Panic on this tick of the first instance (0: never), or on every tick (u64::MAX).
    panic_at: u64,
    /// Sleep this long on tick 10 of the first instance (ms, 0: never).
    stall_ms: u64,
    /// Publishes nothing (a second node of this kind: a topic has one writer).
    quiet: bool,
}

impl Node for Worker {
    fn name(&self) -> &str {
        self.name
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        s.period(Duration::from_millis(20));
        if !self.quiet {
            self.out = Some(s.publish::<topic::TaskStatus>()?);
        }
        Ok(())
    }
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        self.ticks += 1;
        if self.panic_at == u64::MAX || (self.instance == 1 && self.ticks == self.panic_at) {
            panic!("{}: tick {} of instance {} hit a bad case", self.name, self.ticks, self.instance);
        }
        if self.instance == 1 && self.ticks == 10 && self.stall_ms > 0 {
            std::thread::sleep(Duration::from_millis(self.stall_ms));
        }
        let Some(out) = self.out else { return Ok(()) };
        let progress = (self.instance * 1000 + self.ticks) as f32;
        ctx.publish(&out, &TaskStatus { stamp: ctx.now(), progress, ..Default::default() });
        Ok(())
    }
}

fn factory(name: &'static str, panic_at: u64, stall_ms: u64, made: Arc<AtomicU64>) -> robotx_bus::NodeFactory {
    Box::new(move || {
        let instance = made.fetch_add(1, Ordering::Relaxed) + 1;
        Ok(Box::new(Worker { name, out: None, ticks: 0, instance, panic_at, stall_ms, quiet: false }) as Box<dyn Node>)
    })
}

struct Seen {
    events: Vec<(Instant, NodeEvent)>,
    health: Vec<NodeHealth>,
    status: Vec<(Instant, TaskStatus)>,
}

fn run(cfg: &BusConfig, rt: Realtime, for_s: f64) -> (Seen, Vec<(String, robotx_bus::NodeStats)>) {
    let monitor = Bus::new(cfg, "monitor").unwrap();
    let mut events = monitor.subscriber::<topic::Events>().unwrap();
    let mut health = monitor.subscriber::<topic::Health>().unwrap();
    let mut status = monitor.subscriber::<topic::TaskStatus>().unwrap();
    let handle = rt.start().unwrap();
    let mut seen = Seen { events: Vec::new(), health: Vec::new(), status: Vec::new() };
    let t0 = Instant::now();
    let mut drain = |seen: &mut Seen| {
        let now = Instant::now();
        events.drain(|e| seen.events.push((now, *e))).unwrap();
        health.drain(|h| seen.health.push(*h)).unwrap();
        status.drain(|s| seen.status.push((now, *s))).unwrap();
    };
    while t0.elapsed().as_secs_f64() < for_s {
        drain(&mut seen);
        std::thread::sleep(Duration::from_millis(2));
    }
    let stats = handle.stop();
    drain(&mut seen);
    (seen, stats)
}

fn kinds(seen: &Seen, node: &str) -> Vec<NodeEventKind> {
    seen.events.iter().filter(|(_, e)| e.node.as_str() == node).map(|(_, e)| e.kind).collect()
}

#[test]
fn a_panicking_node_is_restarted_and_runs_again() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let made = Arc::new(AtomicU64::new(0));
    let mut rt = Realtime::new(cfg.clone(), ExecConfig::default());
    rt.add_restartable(factory("worker", 25, 0, made.clone())).unwrap();
    let (seen, stats) = run(&cfg, rt, 2.0);
    assert_eq!(kinds(&seen, "worker"), [NodeEventKind::Panicked, NodeEventKind::Restarted]);
    let (at_panic, panicked) = seen.events[0];
    assert!(panicked.detail.as_str().contains("tick 25 of instance 1 hit a bad case"), "{panicked:?}");
    assert_eq!(panicked.duration_ns, 100_000_000, "the first back-off is the policy's 100 ms");
    assert_eq!(made.load(Ordering::Relaxed), 2, "one fresh instance");
    // The output stopped at the first instance's tick 24 and resumed from the second's tick 1
    // within the back-off and a setup.
    let counts: Vec<f32> = seen.status.iter().map(|(_, s)| s.progress).collect();
    let last_first = seen.status.iter().rfind(|(_, s)| s.progress < 2000.0).unwrap();
    let first_second = seen.status.iter().find(|(_, s)| s.progress >= 2000.0).unwrap();
    assert_eq!((last_first.1.progress, first_second.1.progress), (1024.0, 2001.0), "{counts:?}");
    let gap = first_second.0.duration_since(at_panic);
    eprintln!("panic to the fresh instance's first output: {:.0} ms", gap.as_secs_f64() * 1e3);
    assert!(gap < Duration::from_millis(400), "back in {gap:?}");
    assert!(counts.iter().filter(|&&c| c >= 2000.0).count() > 40, "the fresh instance runs on");
    let st = stats.iter().find(|(n, _)| n == "worker").unwrap().1;
    assert_eq!((st.restarts, st.errors), (1, 1));
    assert!(seen.health.iter().any(|h| h.node.as_str() == "worker" && h.restarts == 1), "restarts on system/health");
}

#[test]
fn a_node_that_always_panics_is_given_up_and_the_others_run_on() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let (made, healthy) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let policy = RestartPolicy {
        max_restarts: 3,
        window: Duration::from_secs(60),
        backoff: Duration::from_millis(10),
        backoff_max: Duration::from_millis(40),
    };
    let mut rt = Realtime::new(cfg.clone(), ExecConfig::default()).with_restart_policy(policy);
    rt.add_restartable(factory("doomed", u64::MAX, 0, made.clone())).unwrap();
    // A node with no factory: given up at its first panic.
    rt.add(Worker { name: "fragile", out: None, ticks: 0, instance: 1, panic_at: 5, stall_ms: 0, quiet: true });
    rt.add_restartable(Box::new(move || {
        healthy.fetch_add(1, Ordering::Relaxed);
        Ok(Box::new(Idle) as Box<dyn Node>)
    }))
    .unwrap();
    let (seen, stats) = run(&cfg, rt, 1.5);
    use NodeEventKind::{GaveUp, Panicked, Recovered, Restarted, Stalled};
    // A panicking tick may also run past the 20 ms stall limit (the panic hook writing a
    // backtrace): those reports are true, and not what this test is about.
    let mut doomed = kinds(&seen, "doomed");
    doomed.retain(|k| !matches!(k, Stalled | Recovered));
    assert_eq!(doomed, [Panicked, Restarted, Panicked, Restarted, Panicked, Restarted, GaveUp]);
    let backoffs: Vec<u64> = seen
        .events
        .iter()
        .filter(|(_, e)| e.node.as_str() == "doomed" && e.kind == Panicked)
        .map(|(_, e)| e.duration_ns)
        .collect();
    assert_eq!(backoffs, [10_000_000, 20_000_000, 40_000_000], "doubling to the cap");
    let gave_up = seen.events.iter().find(|(_, e)| e.kind == GaveUp && e.node.as_str() == "doomed").unwrap().1;
    assert!(gave_up.detail.as_str().starts_with("3 restarts within 60s"), "{gave_up:?}");
    assert_eq!(made.load(Ordering::Relaxed), 4);
    let mut fragile = kinds(&seen, "fragile");
    fragile.retain(|k| !matches!(k, Stalled | Recovered));
    assert_eq!(fragile, [GaveUp]);
    let f = seen.events.iter().find(|(_, e)| e.node.as_str() == "fragile" && e.kind == GaveUp).unwrap().1;
    assert!(f.detail.as_str().starts_with("no factory to restart it"), "{f:?}");
    let idle = stats.iter().find(|(n, _)| n == "idle").unwrap().1;
    assert!(idle.ticks >= 50 && idle.restarts == 0, "the healthy node ran on: {idle:?}");
}

/// Ticks every 20 ms, does nothing.
struct Idle;
impl Node for Idle {
    fn name(&self) -> &str {
        "idle"
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        s.period(Duration::from_millis(20));
        Ok(())
    }
    fn tick(&mut self, _: &mut Context<'_>) -> Result<(), NodeError> {
        Ok(())
    }
}

#[test]
fn a_stalled_tick_is_reported_within_its_deadline_and_its_return_too() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let made = Arc::new(AtomicU64::new(0));
    // A 50 ms deadline on the 20 ms worker; its tick 10 sleeps 400 ms.
    let exec = ExecConfig::from_toml("[nodes.worker]\ndeadline_ms = 50.0\n").unwrap();
    let mut rt = Realtime::new(cfg.clone(), exec);
    rt.add_restartable(factory("worker", 0, 400, made)).unwrap();
    let (seen, stats) = run(&cfg, rt, 1.5);
    assert_eq!(kinds(&seen, "worker"), [NodeEventKind::Stalled, NodeEventKind::Recovered]);
    let (at, stalled) = seen.events[0];
    // Detected after 50 ms of the tick (and the supervisor's 5 ms look), long before it returns.
    let ran = stalled.duration_ns as f64 * 1e-6;
    eprintln!("stall reported {ran:.1} ms into the tick (limit 50 ms)");
    assert!((50.0..=70.0).contains(&ran), "reported {ran} ms into the tick");
    let recovered = seen.events[1];
    let took = recovered.1.duration_ns as f64 * 1e-6;
    assert!((395.0..=500.0).contains(&took), "the tick took {took} ms");
    assert!(recovered.0.duration_since(at) > Duration::from_millis(300), "the stall was seen while the tick ran");
    // The output paused with the tick (the last before it, tick 9; the next, tick 10).
    let gap = seen.status.windows(2).map(|w| w[1].0.duration_since(w[0].0)).max().unwrap();
    assert!(gap >= Duration::from_millis(380), "the output paused {gap:?}");
    let st = stats.iter().find(|(n, _)| n == "worker").unwrap().1;
    assert_eq!((st.stalls, st.restarts), (1, 0));
    assert!(seen.health.iter().any(|h| h.node.as_str() == "worker" && h.stalls == 1), "stalls on system/health");
}
