//! `Realtime`: each node in its own thread with its own iceoryx2 node, woken by a WaitSet.
//!
//! A node's period becomes a WaitSet interval, each waking input a notification, each watched
//! input a deadline. Ticks are stamped from the wall clock (UTC ns); a tick that starts later
//! than the node's deadline after it was due is a deadline miss. Every node's counters are
//! published once a second on `system/health`. No node ticks before every node is set up and
//! no topic has two writers. A node's thread takes the CPUs and SCHED_FIFO priority of its
//! config (`cpus`, `rt_priority`) after its setup, or runs on without them where the OS
//! refuses (a warning, and `sched_refused` on `system/health`).

use crate::clock::RunClock;
use crate::ipc::Bus;
use crate::latency::Window;
use crate::node::{Backend, Context, Node, NodeSpec, NodeStats, Setup, TickCause, Writers};
use crate::shm::IpcPorts;
use crate::{BusConfig, BusError, ExecConfig};
use iceoryx2::prelude::*;
use robotx_msgs::{FixedStr, NodeHealth, Stamp, topic};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The multi-threaded executor on shared memory.
pub struct Realtime {
    bus: BusConfig,
    exec: ExecConfig,
    clock: RunClock,
    nodes: Vec<Box<dyn Node>>,
}

/// A running [`Realtime`] executor.
pub struct RealtimeHandle {
    stop: Arc<AtomicBool>,
    threads: Vec<(String, JoinHandle<NodeStats>)>,
    bus: BusConfig,
}

/// How long a node thread sleeps at most before checking for a stop request.
const STOP_POLL: Duration = Duration::from_millis(50);
/// Stack of node threads: messages are plain data and some are large.
const NODE_STACK: usize = 16 << 20;

impl Realtime {
    /// An executor on the run `bus`, with per-node overrides `exec`.
    pub fn new(bus: BusConfig, exec: ExecConfig) -> Self {
        Self { bus, exec, clock: RunClock::wall(), nodes: Vec::new() }
    }

    /// Runs on `clock` instead of the wall clock (a simulator's, followed from `system/clock`).
    pub fn with_clock(mut self, clock: RunClock) -> Self {
        self.clock = clock;
        self
    }

    /// Adds a node.
    pub fn add(&mut self, node: impl Node + 'static) {
        self.nodes.push(Box::new(node));
    }

    /// Adds a boxed node.
    pub fn add_boxed(&mut self, node: Box<dyn Node>) {
        self.nodes.push(node);
    }

    /// Starts a thread per node; returns once every node's setup has succeeded (or the first
    /// failure, after stopping the others).
    pub fn start(self) -> Result<RealtimeHandle, BusError> {
        let stop = Arc::new(AtomicBool::new(false));
        let mut threads = Vec::new();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(String, NodeSpec), BusError>>();
        let go = Arc::new(Go::default());
        for node in self.nodes {
            let name = node.name().to_string();
            let (bus, exec, stop2, ready) = (self.bus.clone(), self.exec.clone(), stop.clone(), ready_tx.clone());
            let (go2, clock) = (go.clone(), self.clock.clone());
            let h = std::thread::Builder::new()
                .name(name.clone())
                .stack_size(NODE_STACK)
                .spawn(move || run_node(node, &bus, &exec, &clock, &stop2, ready, &go2))?;
            threads.push((name, h));
        }
        drop(ready_tx);
        let handle = RealtimeHandle { stop, threads, bus: self.bus.clone() };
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

impl RealtimeHandle {
    /// Asks every node to stop, waits, and returns each node's counters. The run's shared
    /// memory is removed if no other participant is left on its prefix.
    pub fn stop(self) -> Vec<(String, NodeStats)> {
        self.stop.store(true, Ordering::Relaxed);
        let stats = self
            .threads
            .into_iter()
            .map(|(n, h)| {
                let s = h.join().unwrap_or_default();
                (n, s)
            })
            .collect();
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

fn run_node(
    mut node: Box<dyn Node>,
    bus_cfg: &BusConfig,
    exec: &ExecConfig,
    clock: &RunClock,
    stop: &AtomicBool,
    ready: std::sync::mpsc::Sender<Result<(String, NodeSpec), BusError>>,
    go: &Go,
) -> NodeStats {
    let name = node.name().to_string();
    let mut setup = || -> Result<_, BusError> {
        let bus = Bus::new(bus_cfg, &name)?;
        let health_pub = bus.publisher::<topic::Health>(false)?;
        let mut ports = IpcPorts { bus, listeners: Vec::new() };
        let mut port_vec = Vec::new();
        let mut spec = NodeSpec::default();
        node.setup(&mut Setup { backend: Backend::Ipc(&mut ports), ports: &mut port_vec, spec: &mut spec })
            .map_err(|e| BusError::Node { node: name.clone(), what: e.to_string() })?;
        exec.apply(&name, &mut spec);
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| BusError::ipc("waitset", e))?;
        Ok((ports, port_vec, spec, waitset, health_pub))
    };
    let (ports, mut port_vec, spec, waitset, mut health_pub) = match setup() {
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
    let period_wall = spec.period.map(|p| clock.to_wall(p));
    let start = Instant::now();
    let mut next_due = period_wall.map(|p| start + p);
    let mut next_tick: Option<Stamp> = spec.first_tick;
    let mut dropped = 0u64;
    let mut last_ns = 0u64;
    let (mut tick_times, mut ages) = (Window::default(), Window::default());
    let mut last_health = Instant::now();

    while !stop.load(Ordering::Relaxed) {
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
            node: &name,
            ages: &mut ages,
        };
        stats.ticks += 1;
        if let Err(e) = node.tick(&mut ctx) {
            stats.errors += 1;
            tracing::warn!(node = %name, error = %e, "tick failed");
        }
        last_ns = t0.elapsed().as_nanos() as u64;
        tick_times.push(last_ns);
        stats.dropped = dropped;
        if last_health.elapsed() >= Duration::from_secs(1) {
            last_health = Instant::now();
            let h = health(&name, &stats, now, last_ns, &tick_times, &ages);
            if health_pub.send(now, &h).is_err() {
                dropped += 1;
            }
        }
    }
    stats.dropped = dropped;
    let now = clock.now();
    let _ = health_pub.send(now, &health(&name, &stats, now, last_ns, &tick_times, &ages));
    stats
}
