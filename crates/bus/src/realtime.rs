//! `Realtime`: each node in its own thread with its own iceoryx2 node, woken by a WaitSet, under
//! a supervisor.
//!
//! A node's period becomes a WaitSet interval, each waking input a notification, each watched
//! input a deadline. Ticks are stamped from the wall clock (UTC ns); a tick that starts later
//! than the node's deadline after it was due is a deadline miss. Every node's counters are
//! published once a second on `system/health`. No node ticks before every node is set up and
//! no topic has two writers. A node's thread takes the CPUs and SCHED_FIFO priority of its
//! config (`cpus`, `rt_priority`) after its setup, or runs on without them where the OS
//! refuses (a warning, and `sched_refused` on `system/health`).
//!
//! **Supervision.** A tick that panics is caught on the node's thread: the instance is dropped
//! with its ports, and a node added with a factory ([`Realtime::add_restartable`]) gets a fresh
//! instance after a back-off that doubles with each restart in the policy's window; past the
//! policy's limit it is given up and stays down. A tick that runs past the node's stall limit
//! (its deadline, else its period, else [`DEFAULT_STALL`]) is reported while it still runs, and
//! again when it returns. Every such event is logged and published on `system/events`, and the
//! counts go out on `system/health`. While a node is down or stalled its outputs stop, and the
//! consumers' own staleness rules (the helm's navigation and obstacle timeouts) act on that.

use crate::clock::RunClock;
use crate::ipc::Bus;
use crate::latency::Window;
use crate::node::{Backend, Context, Node, NodeSpec, NodeStats, Setup, TickCause, Writers};
use crate::shm::IpcPorts;
use crate::{BusConfig, BusError, ExecConfig};
use iceoryx2::prelude::*;
use robotx_msgs::{FixedStr, NodeEvent, NodeEventKind, NodeHealth, Stamp, topic};
use std::collections::VecDeque;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, mpsc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Makes a fresh instance of a node: what a restart after a panic runs.
pub type NodeFactory = Box<dyn FnMut() -> Result<Box<dyn Node>, String> + Send>;

/// How the supervisor restarts a node whose tick panicked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestartPolicy {
    /// Restarts allowed within `window`; the next panic gives the node up.
    pub max_restarts: u32,
    /// The window restarts are counted over.
    pub window: Duration,
    /// Back-off before a restart, doubled for each earlier restart in the window.
    pub backoff: Duration,
    /// The longest back-off.
    pub backoff_max: Duration,
}

impl Default for RestartPolicy {
    /// Five restarts a minute, 100 ms doubling to 2 s: a node that panics on every input is
    /// given up within seconds, one that hit a rare case is back within a tenth of a second.
    fn default() -> Self {
        Self {
            max_restarts: 5,
            window: Duration::from_secs(60),
            backoff: Duration::from_millis(100),
            backoff_max: Duration::from_secs(2),
        }
    }
}

/// The stall limit of a node with neither a deadline nor a period.
pub const DEFAULT_STALL: Duration = Duration::from_secs(1);
/// How often the supervisor looks at the running ticks.
const WATCH_EVERY: Duration = Duration::from_millis(5);

/// The multi-threaded executor on shared memory.
pub struct Realtime {
    bus: BusConfig,
    exec: ExecConfig,
    clock: RunClock,
    policy: RestartPolicy,
    nodes: Vec<(Box<dyn Node>, Option<NodeFactory>)>,
}

/// A running [`Realtime`] executor.
pub struct RealtimeHandle {
    stop: Arc<AtomicBool>,
    threads: Vec<(String, JoinHandle<NodeStats>)>,
    supervisor: Option<JoinHandle<()>>,
    sup_stop: Arc<AtomicBool>,
    bus: BusConfig,
}

/// What the supervisor watches of one node: the running tick's start, its limit, the counts.
struct Watch {
    name: String,
    /// Wall time the running tick started, ns since the executor's start plus one; 0: idle.
    started: AtomicU64,
    /// The stall limit, ns.
    limit_ns: AtomicU64,
    /// The running tick was reported stalled.
    flagged: AtomicBool,
    stalls: AtomicU64,
}

/// The node threads' line to the supervisor.
#[derive(Clone)]
struct Supervision {
    events: mpsc::Sender<NodeEvent>,
    watch: Arc<Watch>,
    base: Instant,
    policy: RestartPolicy,
}

impl Supervision {
    fn event(&self, now: Stamp, kind: NodeEventKind, restarts: u64, duration: Duration, detail: &str) {
        let e = NodeEvent {
            stamp: now,
            node: FixedStr::truncated(&self.watch.name),
            kind,
            restarts: restarts as u32,
            duration_ns: duration.as_nanos() as u64,
            detail: FixedStr::truncated(detail),
        };
        match kind {
            NodeEventKind::Restarted | NodeEventKind::Recovered => {
                tracing::warn!(node = %self.watch.name, ?kind, restarts, ?duration, detail, "supervisor")
            }
            _ => tracing::error!(node = %self.watch.name, ?kind, restarts, ?duration, detail, "supervisor"),
        }
        let _ = self.events.send(e);
    }
}

/// How long a node thread sleeps at most before checking for a stop request.
const STOP_POLL: Duration = Duration::from_millis(50);
/// Stack of node threads: messages are plain data and some are large.
const NODE_STACK: usize = 16 << 20;

impl Realtime {
    /// An executor on the run `bus`, with per-node overrides `exec`.
    pub fn new(bus: BusConfig, exec: ExecConfig) -> Self {
        Self { bus, exec, clock: RunClock::wall(), policy: RestartPolicy::default(), nodes: Vec::new() }
    }

    /// Restarts by `policy` instead of the default.
    pub fn with_restart_policy(mut self, policy: RestartPolicy) -> Self {
        self.policy = policy;
        self
    }

    /// Runs on `clock` instead of the wall clock (a simulator's, followed from `system/clock`).
    pub fn with_clock(mut self, clock: RunClock) -> Self {
        self.clock = clock;
        self
    }

    /// Adds a node. If its tick panics it is given up (no way to make a fresh one).
    pub fn add(&mut self, node: impl Node + 'static) {
        self.nodes.push((Box::new(node), None));
    }

    /// Adds a boxed node (given up if it panics).
    pub fn add_boxed(&mut self, node: Box<dyn Node>) {
        self.nodes.push((node, None));
    }

    /// Adds a node made by `factory`, which the supervisor calls again for a fresh instance
    /// after a panic. The first call's error is returned here.
    pub fn add_restartable(&mut self, mut factory: NodeFactory) -> Result<(), BusError> {
        let node = factory().map_err(|what| BusError::Node { node: "factory".into(), what })?;
        self.nodes.push((node, Some(factory)));
        Ok(())
    }

    /// Starts a thread per node; returns once every node's setup has succeeded (or the first
    /// failure, after stopping the others).
    pub fn start(self) -> Result<RealtimeHandle, BusError> {
        let stop = Arc::new(AtomicBool::new(false));
        let sup_stop = Arc::new(AtomicBool::new(false));
        let mut threads = Vec::new();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(String, NodeSpec), BusError>>();
        let (events_tx, events_rx) = mpsc::channel::<NodeEvent>();
        let go = Arc::new(Go::default());
        let base = Instant::now();
        let mut watches = Vec::new();
        for (node, factory) in self.nodes {
            let name = node.name().to_string();
            let watch = Arc::new(Watch {
                name: name.clone(),
                started: AtomicU64::new(0),
                limit_ns: AtomicU64::new(DEFAULT_STALL.as_nanos() as u64),
                flagged: AtomicBool::new(false),
                stalls: AtomicU64::new(0),
            });
            watches.push(watch.clone());
            let sup = Supervision { events: events_tx.clone(), watch, base, policy: self.policy };
            let (bus, exec, stop2, ready) = (self.bus.clone(), self.exec.clone(), stop.clone(), ready_tx.clone());
            let (go2, clock) = (go.clone(), self.clock.clone());
            let h = std::thread::Builder::new()
                .name(name.clone())
                .stack_size(NODE_STACK)
                .spawn(move || run_node(node, factory, sup, &bus, &exec, &clock, &stop2, ready, &go2))?;
            threads.push((name, h));
        }
        drop(ready_tx);
        let supervisor = {
            let (bus, clock, sup_stop, tx) = (self.bus.clone(), self.clock.clone(), sup_stop.clone(), events_tx);
            std::thread::Builder::new()
                .name("supervisor".into())
                .spawn(move || supervise(&bus, &clock, &watches, base, &events_rx, &tx, &sup_stop))?
        };
        let handle = RealtimeHandle { stop, threads, supervisor: Some(supervisor), sup_stop, bus: self.bus.clone() };
        let mut writers = Writers::default();
        let mut failed = None;
        for _ in 0..handle.threads.len() {
            let r = match ready_rx.recv() {
                Ok(Ok((name, spec))) => writers.claim(&name, &spec),
                Ok(Err(e)) => Err(e),
                Err(_) => Err(BusError::Node { node: "realtime".into(), what: "a node thread died in setup".into() }),
            };
            if let Err(e) = r {
                failed.get_or_insert(e);
            }
        }
        go.open(failed.is_none());
        match failed {
            Some(e) => {
                handle.stop();
                Err(e)
            }
            None => Ok(handle),
        }
    }
}

/// The supervisor's thread: every [`WATCH_EVERY`] it looks for ticks past their stall limit;
/// it publishes every event on `system/events` as it comes.
fn supervise(
    bus_cfg: &BusConfig,
    clock: &RunClock,
    watches: &[Arc<Watch>],
    base: Instant,
    events: &mpsc::Receiver<NodeEvent>,
    tx: &mpsc::Sender<NodeEvent>,
    stop: &AtomicBool,
) {
    let mut publisher =
        match Bus::new(bus_cfg, "supervisor").and_then(|b| Ok((b.publisher::<topic::Events>(false)?, b))) {
            Ok(p) => Some(p),
            Err(e) => {
                tracing::error!(error = %e, "supervisor: cannot publish system/events; events are only logged");
                None
            }
        };
    loop {
        let stopping = stop.load(Ordering::Relaxed);
        let now_ns = base.elapsed().as_nanos() as u64 + 1;
        for w in watches {
            let started = w.started.load(Ordering::Acquire);
            let limit = w.limit_ns.load(Ordering::Relaxed);
            if started != 0 && now_ns.saturating_sub(started) > limit && !w.flagged.swap(true, Ordering::AcqRel) {
                w.stalls.fetch_add(1, Ordering::Relaxed);
                let ran = Duration::from_nanos(now_ns - started);
                tracing::error!(node = %w.name, ?ran, limit_ms = limit / 1_000_000, "supervisor: tick stalled");
                let _ = tx.send(NodeEvent {
                    stamp: clock.now(),
                    node: FixedStr::truncated(&w.name),
                    kind: NodeEventKind::Stalled,
                    duration_ns: ran.as_nanos() as u64,
                    detail: FixedStr::truncated("tick running past its stall limit"),
                    ..Default::default()
                });
            }
        }
        while let Ok(e) = events.try_recv() {
            if let Some((p, _)) = publisher.as_mut()
                && p.send(e.stamp, &e).is_err()
            {
                tracing::warn!(node = e.node.as_str(), "supervisor: an event could not be published");
            }
        }
        if stopping {
            return;
        }
        std::thread::sleep(WATCH_EVERY);
    }
}

impl RealtimeHandle {
    /// Asks every node to stop, waits, and returns each node's counters. The run's shared
    /// memory is removed if no other participant is left on its prefix.
    pub fn stop(mut self) -> Vec<(String, NodeStats)> {
        self.stop.store(true, Ordering::Relaxed);
        let stats = std::mem::take(&mut self.threads)
            .into_iter()
            .map(|(n, h)| {
                let s = h.join().unwrap_or_default();
                (n, s)
            })
            .collect();
        // After the nodes: their last events go out too.
        self.sup_stop.store(true, Ordering::Relaxed);
        if let Some(s) = self.supervisor.take() {
            let _ = s.join();
        }
        self.bus.cleanup_if_unused();
        stats
    }

    /// A flag that stops the executor when set (for signal handlers).
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        self.stop.clone()
    }
}

fn health(name: &str, s: &NodeStats, now: Stamp, last_ns: u64, ticks: &Window, ages: &Window) -> NodeHealth {
    let (t, a) = (ticks.percentiles(), ages.percentiles());
    NodeHealth {
        stamp: now,
        node: FixedStr::truncated(name),
        ticks: s.ticks,
        deadline_misses: s.deadline_misses,
        input_timeouts: s.input_timeouts,
        errors: s.errors,
        dropped: s.dropped,
        max_tick_ns: t.max,
        last_tick_ns: last_ns,
        tick_p50_ns: t.p50,
        tick_p99_ns: t.p99,
        ages: a.count,
        age_p50_ns: a.p50,
        age_p99_ns: a.p99,
        age_max_ns: a.max,
        sched_refused: s.sched_refused,
        restarts: s.restarts,
        stalls: s.stalls,
    }
}

/// The start gate every node thread waits at after its setup: open to run, or closed for good
/// when any setup failed.
#[derive(Default)]
struct Go {
    state: Mutex<Option<bool>>,
    cv: Condvar,
}

impl Go {
    fn open(&self, run: bool) {
        if let Ok(mut s) = self.state.lock() {
            *s = Some(run);
        }
        self.cv.notify_all();
    }

    /// Waits for the decision; true to run.
    fn wait(&self) -> bool {
        let Ok(mut s) = self.state.lock() else { return false };
        loop {
            if let Some(run) = *s {
                return run;
            }
            s = match self.cv.wait(s) {
                Ok(s) => s,
                Err(_) => return false,
            };
        }
    }
}

/// What one instance's setup made.
type Made =
    (IpcPorts, Vec<Box<dyn std::any::Any>>, NodeSpec, WaitSet<ipc::Service>, crate::ipc::Publisher<topic::Health>);

fn setup_node(node: &mut Box<dyn Node>, bus_cfg: &BusConfig, exec: &ExecConfig, name: &str) -> Result<Made, BusError> {
    let bus = Bus::new(bus_cfg, name)?;
    let health_pub = bus.publisher::<topic::Health>(false)?;
    let mut ports = IpcPorts { bus, listeners: Vec::new() };
    let mut port_vec = Vec::new();
    let mut spec = NodeSpec::default();
    node.setup(&mut Setup { backend: Backend::Ipc(&mut ports), ports: &mut port_vec, spec: &mut spec })
        .map_err(|e| BusError::Node { node: name.to_string(), what: e.to_string() })?;
    exec.apply(name, &mut spec);
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| BusError::ipc("waitset", e))?;
    Ok((ports, port_vec, spec, waitset, health_pub))
}

/// How an instance's run ended.
enum Exit {
    Stopped,
    Panicked(String),
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

#[allow(clippy::too_many_arguments)]
fn run_node(
    mut node: Box<dyn Node>,
    mut factory: Option<NodeFactory>,
    sup: Supervision,
    bus_cfg: &BusConfig,
    exec: &ExecConfig,
    clock: &RunClock,
    stop: &AtomicBool,
    ready: std::sync::mpsc::Sender<Result<(String, NodeSpec), BusError>>,
    go: &Go,
) -> NodeStats {
    let name = node.name().to_string();
    let made = match setup_node(&mut node, bus_cfg, exec, &name) {
        Ok(v) => {
            let _ = ready.send(Ok((name.clone(), v.2.clone())));
            if !go.wait() {
                return NodeStats::default();
            }
            v
        }
        Err(e) => {
            let _ = ready.send(Err(e));
            return NodeStats::default();
        }
    };
    drop(ready);

    // On the node's own thread, after its setup (which may allocate and touch files at the
    // default policy) and before its first tick.
    let sched_refused = crate::sched::apply(&name, &exec.sched(&name));
    let mut stats = NodeStats { sched_refused, ..NodeStats::default() };
    let mut made = Some(made);
    let mut restarts: VecDeque<Instant> = VecDeque::new();
    loop {
        let Some(m) = made.take() else { return stats };
        let why = match serve(&mut node, m, &sup, clock, stop, &name, &mut stats) {
            Exit::Stopped => return stats,
            Exit::Panicked(why) => why,
        };
        // The instance and its ports are gone with the panic's tick; a fresh one, if we may.
        let policy = sup.policy;
        while restarts.front().is_some_and(|t| t.elapsed() > policy.window) {
            restarts.pop_front();
        }
        let Some(f) = factory.as_mut() else {
            sup.event(
                clock.now(),
                NodeEventKind::GaveUp,
                stats.restarts,
                Duration::ZERO,
                &format!("no factory to restart it: {why}"),
            );
            return stats;
        };
        if restarts.len() as u32 >= policy.max_restarts {
            let detail = format!("{} restarts within {:?}: {why}", restarts.len(), policy.window);
            sup.event(clock.now(), NodeEventKind::GaveUp, stats.restarts, Duration::ZERO, &detail);
            return stats;
        }
        let backoff = policy.backoff.saturating_mul(1 << restarts.len().min(16)).min(policy.backoff_max);
        sup.event(clock.now(), NodeEventKind::Panicked, stats.restarts, backoff, &why);
        let until = Instant::now() + backoff;
        while Instant::now() < until {
            if stop.load(Ordering::Relaxed) {
                return stats;
            }
            std::thread::sleep(until.saturating_duration_since(Instant::now()).min(STOP_POLL));
        }
        let fresh = f().map_err(|what| BusError::Node { node: name.clone(), what }).and_then(|mut n| {
            let m = setup_node(&mut n, bus_cfg, exec, &name)?;
            Ok((n, m))
        });
        match fresh {
            Ok((n, m)) => {
                node = n;
                made = Some(m);
                restarts.push_back(Instant::now());
                stats.restarts += 1;
                sup.event(clock.now(), NodeEventKind::Restarted, stats.restarts, backoff, "");
            }
            Err(e) => {
                sup.event(
                    clock.now(),
                    NodeEventKind::GaveUp,
                    stats.restarts,
                    Duration::ZERO,
                    &format!("restart failed: {e}"),
                );
                return stats;
            }
        }
    }
}

/// Runs one instance until the stop flag or a panic.
fn serve(
    node: &mut Box<dyn Node>,
    made: Made,
    sup: &Supervision,
    clock: &RunClock,
    stop: &AtomicBool,
    name: &str,
    stats: &mut NodeStats,
) -> Exit {
    let (ports, mut port_vec, spec, waitset, mut health_pub) = made;
    // Periods and timeouts are in the run's time; the WaitSet counts wall time.
    let period_guard = match spec.period.map(|p| waitset.attach_interval(clock.to_wall(p))) {
        Some(Ok(g)) => Some(g),
        Some(Err(e)) => {
            tracing::error!(node = %name, error = ?e, "cannot attach the period; the node will only wake on inputs");
            None
        }
        None => None,
    };
    let mut guards = Vec::new();
    for (port, l, trig) in &ports.listeners {
        let g = match trig.timeout() {
            Some(d) => waitset.attach_deadline(l, clock.to_wall(d)),
            None => waitset.attach_notification(l),
        };
        match g {
            Ok(g) => guards.push((*port, *trig, g, l)),
            Err(e) => tracing::error!(node = %name, port, error = ?e, "cannot attach an input"),
        }
    }

    let deadline = spec.deadline.or(spec.period).map(|d| clock.to_wall(d));
    let stall = deadline.unwrap_or(DEFAULT_STALL);
    sup.watch.limit_ns.store(stall.as_nanos() as u64, Ordering::Relaxed);
    let period_wall = spec.period.map(|p| clock.to_wall(p));
    let start = Instant::now();
    let mut next_due = period_wall.map(|p| start + p);
    let mut next_tick: Option<Stamp> = spec.first_tick;
    let mut dropped = stats.dropped;
    let mut last_ns = 0u64;
    let (mut tick_times, mut ages) = (Window::default(), Window::default());
    let mut last_health = Instant::now();

    let exit = loop {
        if stop.load(Ordering::Relaxed) {
            break Exit::Stopped;
        }
        let mut cause: Option<TickCause> = None;
        let timeout = match next_tick {
            Some(t) => clock.to_wall(Duration::from_nanos((t.0 - clock.now().0).max(0) as u64)).min(STOP_POLL),
            None => STOP_POLL,
        };
        let r = waitset.wait_and_process_once_with_timeout(
            |id| {
                if period_guard.as_ref().is_some_and(|g| id.has_event_from(g)) {
                    cause.get_or_insert(TickCause::Period);
                }
                for (port, trig, g, _) in &guards {
                    if id.has_missed_deadline(g) {
                        stats.input_timeouts += 1;
                        cause = Some(TickCause::InputTimeout(*port));
                    } else if id.has_event_from(g) && trig.wakes() && cause.is_none() {
                        cause = Some(TickCause::Input);
                    }
                }
                CallbackProgression::Continue
            },
            timeout,
        );
        if let Err(e) = r {
            tracing::error!(node = %name, error = ?e, "waitset failed");
            stats.errors += 1;
            std::thread::sleep(STOP_POLL);
        }
        // Drained so the next wait blocks. A notification that came after the wait returned
        // (on its timeout, or the period) is taken here: it must wake the node now, or its
        // sample would sit unread until the next one (a lost scan on `robotx run`).
        for (_, trig, _, l) in &guards {
            if l.try_wait(|_| {}).is_ok_and(|n| n > 0) && trig.wakes() && cause.is_none() {
                cause = Some(TickCause::Input);
            }
        }
        let now = clock.now();
        if cause.is_none() && next_tick.is_some_and(|t| t <= now) {
            cause = Some(TickCause::Scheduled);
        }
        let Some(cause) = cause else { continue };
        if next_tick.is_some_and(|t| t <= now) {
            next_tick = None;
        }
        if cause == TickCause::Period
            && let (Some(due), Some(p)) = (next_due.as_mut(), period_wall)
        {
            let late = Instant::now().saturating_duration_since(*due);
            if deadline.is_some_and(|d| late > d) {
                stats.deadline_misses += 1;
            }
            while *due <= Instant::now() {
                *due += p;
            }
        }
        let t0 = Instant::now();
        let mut ctx = Context {
            now,
            cause,
            ports: &mut port_vec,
            dropped: &mut dropped,
            next_tick: &mut next_tick,
            node: name,
            ages: &mut ages,
        };
        stats.ticks += 1;
        sup.watch.started.store(t0.duration_since(sup.base).as_nanos() as u64 + 1, Ordering::Release);
        let r = std::panic::catch_unwind(AssertUnwindSafe(|| node.tick(&mut ctx)));
        sup.watch.started.store(0, Ordering::Release);
        last_ns = t0.elapsed().as_nanos() as u64;
        // A stalled tick that returned has recovered; one that panicked is reported as that.
        if sup.watch.flagged.swap(false, Ordering::AcqRel) && r.is_ok() {
            sup.event(clock.now(), NodeEventKind::Recovered, stats.restarts, t0.elapsed(), "");
        }
        match r {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                stats.errors += 1;
                tracing::warn!(node = %name, error = %e, "tick failed");
            }
            Err(p) => {
                stats.errors += 1;
                break Exit::Panicked(panic_text(p.as_ref()));
            }
        }
        tick_times.push(last_ns);
        stats.dropped = dropped;
        stats.stalls = sup.watch.stalls.load(Ordering::Relaxed);
        if last_health.elapsed() >= Duration::from_secs(1) {
            last_health = Instant::now();
            let h = health(name, stats, now, last_ns, &tick_times, &ages);
            if health_pub.send(now, &h).is_err() {
                dropped += 1;
            }
        }
    };
    stats.dropped = dropped;
    stats.stalls = sup.watch.stalls.load(Ordering::Relaxed);
    let now = clock.now();
    let _ = health_pub.send(now, &health(name, stats, now, last_ns, &tick_times, &ages));
    exit
}
