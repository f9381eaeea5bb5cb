//! `LockStep`: every node in one thread on a simulated clock, with no shared memory.
//!
//! Events (periods, arrivals on waking inputs, input timeouts, requested ticks) are run in time
//! order; at equal times, in the order the nodes were added. Nothing depends on the wall clock
//! or on thread scheduling, so two runs produce the same messages bit for bit, and a run goes as
//! fast as the nodes compute. Queues have the same depths as on iceoryx2, and overflow the same
//! way (the oldest message is dropped and counted), and a second writer of a topic is refused
//! as it is there.

use crate::BusError;
use crate::memory::World;
use crate::node::{Backend, Context, Node, NodeSpec, NodeStats, Setup, TickCause, Writers};
use robotx_msgs::{SliceTopic, Stamp, Topic};
use std::any::Any;
use std::cell::Cell;
use std::rc::Rc;
use std::time::Duration;

struct Watch {
    port: usize,
    timeout: Duration,
    last_rx: Rc<Cell<Option<Stamp>>>,
    armed_at: Stamp,
}

impl Watch {
    fn due(&self) -> Stamp {
        let since = match self.last_rx.get() {
            Some(t) if t > self.armed_at => t,
            _ => self.armed_at,
        };
        since + self.timeout
    }
}

struct Slot {
    node: Box<dyn Node>,
    name: String,
    ports: Vec<Box<dyn Any>>,
    spec: NodeSpec,
    stats: NodeStats,
    ages: crate::latency::Window,
    next_period: Option<Stamp>,
    woken: Option<Stamp>,
    next_tick: Option<Stamp>,
    watches: Vec<Watch>,
}

/// The deterministic single-threaded executor.
pub struct LockStep {
    world: World,
    slots: Vec<Slot>,
    writers: Writers,
    now: Stamp,
}

impl Default for LockStep {
    fn default() -> Self {
        Self::new()
    }
}

impl LockStep {
    /// An executor at time zero with no nodes.
    pub fn new() -> Self {
        Self { world: World::new(), slots: Vec::new(), writers: Writers::default(), now: Stamp::ZERO }
    }

    /// Adds a node and runs its setup. Nodes tick in the order they were added when due together.
    pub fn add(&mut self, node: impl Node + 'static) -> Result<usize, BusError> {
        self.add_boxed(Box::new(node))
    }

    /// Adds a boxed node.
    pub fn add_boxed(&mut self, mut node: Box<dyn Node>) -> Result<usize, BusError> {
        let idx = self.slots.len();
        let mut ports = Vec::new();
        let mut spec = NodeSpec::default();
        let first_watch = self.world.watches.len();
        node.setup(&mut Setup { backend: Backend::LockStep(&mut self.world, idx), ports: &mut ports, spec: &mut spec })
            .map_err(|e| BusError::Node { node: node.name().to_string(), what: e.to_string() })?;
        let watches = self.world.watches[first_watch..]
            .iter()
            .filter(|w| w.node == idx)
            .map(|w| Watch { port: w.port, timeout: w.timeout, last_rx: w.last_rx.clone(), armed_at: self.now })
            .collect();
        let name = node.name().to_string();
        if self.slots.iter().any(|s| s.name == name) {
            return Err(BusError::Config(format!("two nodes are named {name:?}")));
        }
        self.writers.claim(&name, &spec)?;
        let next_period = spec.period.map(|_| self.now);
        let next_tick = spec.first_tick;
        self.slots.push(Slot {
            node,
            name,
            ports,
            spec,
            stats: NodeStats::default(),
            ages: Default::default(),
            next_period,
            woken: None,
            next_tick,
            watches,
        });
        Ok(idx)
    }

    /// Overrides a node's period (as the run's config does).
    pub fn set_period(&mut self, node: &str, period: Duration) -> Result<(), BusError> {
        let now = self.now;
        let s = self
            .slots
            .iter_mut()
            .find(|s| s.name == node)
            .ok_or_else(|| BusError::Config(format!("no node {node:?}")))?;
        s.spec.period = Some(period);
        s.next_period.get_or_insert(now);
        Ok(())
    }

    /// Calls `f` on every message published on `T`, after delivery (for tests and recording).
    pub fn tap<T: Topic>(&mut self, f: impl FnMut(Stamp, &T::Msg) + 'static) -> Result<(), BusError> {
        self.world.fixed::<T>()?.borrow_mut().taps.push(Box::new(f));
        Ok(())
    }

    /// Calls `f` on every sample published on slice topic `T`.
    pub fn tap_slice<T: SliceTopic>(
        &mut self,
        f: impl FnMut(Stamp, &T::Meta, &[T::Elem]) + 'static,
    ) -> Result<(), BusError> {
        self.world.slice::<T>()?.borrow_mut().taps.push(Box::new(f));
        Ok(())
    }

    /// The simulated time.
    pub fn now(&self) -> Stamp {
        self.now
    }

    /// A node's counters.
    pub fn stats(&self, node: &str) -> Option<NodeStats> {
        self.slots.iter().find(|s| s.name == node).map(|s| s.stats)
    }

    /// A node's declared spec.
    pub fn spec(&self, node: &str) -> Option<&NodeSpec> {
        self.slots.iter().find(|s| s.name == node).map(|s| &s.spec)
    }

    fn next_event(&self) -> Option<(Stamp, usize)> {
        let mut best: Option<(Stamp, usize)> = None;
        for (i, s) in self.slots.iter().enumerate() {
            let due = [s.woken, s.next_period, s.next_tick]
                .into_iter()
                .flatten()
                .chain(s.watches.iter().map(Watch::due))
                .min();
            if let Some(t) = due
                && best.is_none_or(|(bt, _)| t < bt)
            {
                best = Some((t, i));
            }
        }
        best
    }

    /// Runs the next event, if any is due at or before `until`; returns its time.
    pub fn step(&mut self, until: Stamp) -> Option<Stamp> {
        let (t, i) = self.next_event()?;
        if t > until {
            return None;
        }
        self.now = t;
        let s = &mut self.slots[i];
        // Every cause due now is served by this one tick; the cause reported is the most urgent.
        let mut cause = TickCause::Scheduled;
        if s.next_tick.is_some_and(|x| x <= t) {
            s.next_tick = None;
        }
        if let (Some(p), Some(period)) = (s.next_period, s.spec.period)
            && p <= t
        {
            cause = TickCause::Period;
            let mut next = p + period;
            while next <= t {
                next = next + period;
            }
            s.next_period = Some(next);
        }
        if s.woken.is_some_and(|x| x <= t) {
            s.woken = None;
            cause = TickCause::Input;
        }
        for w in &mut s.watches {
            if w.due() <= t {
                w.armed_at = t;
                s.stats.input_timeouts += 1;
                cause = TickCause::InputTimeout(w.port);
            }
        }
        let mut ctx = Context {
            now: t,
            cause,
            ports: &mut s.ports,
            dropped: &mut s.stats.dropped,
            next_tick: &mut s.next_tick,
            node: &s.name,
            ages: &mut s.ages,
        };
        s.stats.ticks += 1;
        if let Err(e) = s.node.tick(&mut ctx) {
            s.stats.errors += 1;
            tracing::warn!(node = %s.name, error = %e, "tick failed");
        }
        let woken: Vec<usize> = self.world.wakes.borrow_mut().drain(..).collect();
        for j in woken {
            if j != i {
                let w = &mut self.slots[j].woken;
                if w.is_none() {
                    *w = Some(t);
                }
            }
        }
        Some(t)
    }

    /// Runs every event up to and including `until`, then sets the clock to `until`.
    pub fn run_until(&mut self, until: Stamp) {
        while self.step(until).is_some() {}
        if until > self.now {
            self.now = until;
        }
    }

    /// Runs for `d` of simulated time.
    pub fn run_for(&mut self, d: Duration) {
        let until = self.now + d;
        self.run_until(until);
    }
}
