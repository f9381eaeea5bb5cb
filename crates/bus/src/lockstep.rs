//! `LockStep`: every node in one thread on a simulated clock, with no shared memory.
//!
//! Events (periods, arrivals on waking inputs, input timeouts, requested ticks) are run in time
//! order; at equal times, in the order the nodes were added. Nothing depends on the wall clock
//! or on thread scheduling, so two runs produce the same messages bit for bit, and a run goes as
//! fast as the nodes compute. Queues have the same depths as on iceoryx2, and overflow the same
//! way (the oldest message is dropped and counted).

use crate::BusError;
use crate::ipc::{FIXED_BUFFER, SLICE_BUFFER};
use crate::node::{
    Backend, Context, InPort, Node, NodeSpec, NodeStats, OutPort, Setup, SliceInPort, SliceOutPort, TickCause, Trigger,
};
use robotx_msgs::{SliceTopic, Stamp, Topic};
use std::any::Any;
use std::cell::{Cell, RefCell};
use std::collections::{HashMap, VecDeque};
use std::rc::Rc;
use std::time::Duration;

type Tap<M> = Box<dyn FnMut(Stamp, &M)>;
type SliceTap<H, E> = Box<dyn FnMut(Stamp, &H, &[E])>;

struct Sub<Q> {
    queue: Rc<RefCell<VecDeque<Q>>>,
    overflow: Rc<Cell<u64>>,
    node: usize,
    wake: bool,
    last_rx: Rc<Cell<Option<Stamp>>>,
}

struct FixedTopic<M> {
    subs: Vec<Sub<M>>,
    taps: Vec<Tap<M>>,
}

struct SliceTopicState<H, E> {
    subs: Vec<Sub<(H, Rc<Vec<E>>)>>,
    taps: Vec<SliceTap<H, E>>,
}

struct WatchDecl {
    node: usize,
    port: usize,
    timeout: Duration,
    last_rx: Rc<Cell<Option<Stamp>>>,
}

/// The in-memory topics of a LockStep run.
pub struct World {
    topics: HashMap<&'static str, Box<dyn Any>>,
    wakes: Rc<RefCell<Vec<usize>>>,
    watches: Vec<WatchDecl>,
}

fn push_bounded<Q>(sub: &Sub<Q>, item: Q, depth: usize, now: Stamp, wakes: &RefCell<Vec<usize>>) {
    let mut q = sub.queue.borrow_mut();
    if q.len() >= depth {
        q.pop_front();
        sub.overflow.set(sub.overflow.get() + 1);
    }
    q.push_back(item);
    sub.last_rx.set(Some(now));
    if sub.wake {
        wakes.borrow_mut().push(sub.node);
    }
}

impl World {
    fn new() -> Self {
        Self { topics: HashMap::new(), wakes: Rc::new(RefCell::new(Vec::new())), watches: Vec::new() }
    }

    fn entry<S: Any>(&mut self, name: &'static str, make: impl FnOnce() -> S) -> Result<Rc<RefCell<S>>, BusError> {
        self.topics
            .entry(name)
            .or_insert_with(|| Box::new(Rc::new(RefCell::new(make()))))
            .downcast_ref::<Rc<RefCell<S>>>()
            .cloned()
            .ok_or_else(|| BusError::Config(format!("topic {name} is used with two message types")))
    }

    fn fixed<T: Topic>(&mut self) -> Result<Rc<RefCell<FixedTopic<T::Msg>>>, BusError> {
        self.entry(T::NAME, || FixedTopic::<T::Msg> { subs: Vec::new(), taps: Vec::new() })
    }

    #[allow(clippy::type_complexity)]
    fn slice<T: SliceTopic>(&mut self) -> Result<Rc<RefCell<SliceTopicState<T::Meta, T::Elem>>>, BusError> {
        self.entry(T::NAME, || SliceTopicState::<T::Meta, T::Elem> { subs: Vec::new(), taps: Vec::new() })
    }

    fn sub<Q>(&mut self, node: usize, port: usize, trig: Trigger) -> Sub<Q> {
        let last_rx = Rc::new(Cell::new(None));
        if let Some(timeout) = trig.timeout() {
            self.watches.push(WatchDecl { node, port, timeout, last_rx: last_rx.clone() });
        }
        Sub {
            queue: Rc::new(RefCell::new(VecDeque::new())),
            overflow: Rc::new(Cell::new(0)),
            node,
            wake: trig.wakes(),
            last_rx,
        }
    }

    pub(crate) fn fixed_in<T: Topic>(
        &mut self,
        node: usize,
        port: usize,
        trig: Trigger,
    ) -> Result<Box<dyn Any>, BusError> {
        let topic = self.fixed::<T>()?;
        let sub = self.sub(node, port, trig);
        let p: Box<dyn InPort<T::Msg>> = Box::new(LsIn { queue: sub.queue.clone(), overflow: sub.overflow.clone() });
        topic.borrow_mut().subs.push(sub);
        Ok(Box::new(p))
    }

    pub(crate) fn fixed_out<T: Topic>(&mut self, _node: usize) -> Result<Box<dyn Any>, BusError> {
        let p: Box<dyn OutPort<T::Msg>> = Box::new(LsOut { topic: self.fixed::<T>()?, wakes: self.wakes.clone() });
        Ok(Box::new(p))
    }

    pub(crate) fn slice_in<T: SliceTopic>(
        &mut self,
        node: usize,
        port: usize,
        trig: Trigger,
    ) -> Result<Box<dyn Any>, BusError> {
        let topic = self.slice::<T>()?;
        let sub = self.sub(node, port, trig);
        let p: Box<dyn SliceInPort<T::Meta, T::Elem>> =
            Box::new(LsSliceIn { queue: sub.queue.clone(), overflow: sub.overflow.clone() });
        topic.borrow_mut().subs.push(sub);
        Ok(Box::new(p))
    }

    pub(crate) fn slice_out<T: SliceTopic>(&mut self, _node: usize) -> Result<Box<dyn Any>, BusError> {
        let p: Box<dyn SliceOutPort<T::Meta, T::Elem>> =
            Box::new(LsSliceOut { topic: self.slice::<T>()?, wakes: self.wakes.clone(), pool: Vec::new() });
        Ok(Box::new(p))
    }
}

struct LsIn<M> {
    queue: Rc<RefCell<VecDeque<M>>>,
    overflow: Rc<Cell<u64>>,
}

impl<M: 'static> InPort<M> for LsIn<M> {
    fn drain(&mut self, f: &mut dyn FnMut(&M)) -> Result<usize, BusError> {
        let mut n = 0;
        // Pop one at a time: `f` may publish to a topic this node also reads.
        loop {
            let Some(m) = self.queue.borrow_mut().pop_front() else { break };
            f(&m);
            n += 1;
        }
        Ok(n)
    }
    fn take_missed(&mut self) -> u64 {
        self.overflow.replace(0)
    }
}

struct LsOut<M> {
    topic: Rc<RefCell<FixedTopic<M>>>,
    wakes: Rc<RefCell<Vec<usize>>>,
}

impl<M: Copy + 'static> OutPort<M> for LsOut<M> {
    fn send(&mut self, now: Stamp, m: &M) -> Result<(), BusError> {
        let mut t = self.topic.borrow_mut();
        for s in &t.subs {
            push_bounded(s, *m, FIXED_BUFFER, now, &self.wakes);
        }
        for tap in &mut t.taps {
            tap(now, m);
        }
        Ok(())
    }
}

type SliceQueue<H, E> = Rc<RefCell<VecDeque<(H, Rc<Vec<E>>)>>>;

struct LsSliceIn<H, E> {
    queue: SliceQueue<H, E>,
    overflow: Rc<Cell<u64>>,
}

impl<H: 'static, E: 'static> SliceInPort<H, E> for LsSliceIn<H, E> {
    fn drain(&mut self, f: &mut dyn FnMut(&H, &[E])) -> Result<usize, BusError> {
        let mut n = 0;
        loop {
            let Some((h, v)) = self.queue.borrow_mut().pop_front() else { break };
            f(&h, &v[..]);
            n += 1;
        }
        Ok(n)
    }
    fn take_missed(&mut self) -> u64 {
        self.overflow.replace(0)
    }
}

/// A slice publisher: one buffer per sample shared by every subscriber (as iceoryx2's loans
/// are), buffers recycled once every subscriber has let go, so a camera frame is filled once
/// and never copied or allocated again after the first few.
struct LsSliceOut<H, E> {
    topic: Rc<RefCell<SliceTopicState<H, E>>>,
    wakes: Rc<RefCell<Vec<usize>>>,
    pool: Vec<Rc<Vec<E>>>,
}

impl<H: Copy + 'static, E: bytemuck::Pod + 'static> SliceOutPort<H, E> for LsSliceOut<H, E> {
    fn send_with(&mut self, now: Stamp, h: &H, len: usize, fill: &mut dyn FnMut(&mut [E])) -> Result<(), BusError> {
        let free = self.pool.iter().position(|b| Rc::strong_count(b) == 1);
        let mut buf = match free {
            Some(i) => self.pool.swap_remove(i),
            None => Rc::new(Vec::new()),
        };
        // Unshared by construction; were it not, make_mut would copy rather than alias.
        let v = Rc::make_mut(&mut buf);
        v.clear();
        v.resize(len, E::zeroed());
        fill(v);
        let mut t = self.topic.borrow_mut();
        for s in &t.subs {
            push_bounded(s, (*h, buf.clone()), SLICE_BUFFER, now, &self.wakes);
        }
        for tap in &mut t.taps {
            tap(now, h, &buf);
        }
        self.pool.push(buf);
        Ok(())
    }
}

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
    next_period: Option<Stamp>,
    woken: Option<Stamp>,
    next_tick: Option<Stamp>,
    watches: Vec<Watch>,
}

/// The deterministic single-threaded executor.
pub struct LockStep {
    world: World,
    slots: Vec<Slot>,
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
        Self { world: World::new(), slots: Vec::new(), now: Stamp::ZERO }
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
        let next_period = spec.period.map(|_| self.now);
        let next_tick = spec.first_tick;
        self.slots.push(Slot {
            node,
            name,
            ports,
            spec,
            stats: NodeStats::default(),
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
