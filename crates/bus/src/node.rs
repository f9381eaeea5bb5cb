//! The node abstraction: a struct fed messages and ticks, with a clock it is handed.
//!
//! A node declares its inputs and outputs once in [`Node::setup`], then does its work in
//! [`Node::tick`] through a [`Context`]: read inputs, publish outputs, ask the time. It never
//! touches iceoryx2 or the wall clock, so the same node runs under [`crate::LockStep`]
//! (simulated time, one thread, deterministic) and [`crate::Realtime`] (a thread per node on
//! shared memory).

pub use crate::port::Trigger;
use crate::port::{InPort, OutPort, SliceInPort, SliceOutPort};
use crate::{BusError, NodeError};
use robotx_msgs::{SliceTopic, Stamp, Topic};
use std::any::Any;
use std::marker::PhantomData;
use std::time::Duration;

/// A unit of computation on the bus.
pub trait Node: Send {
    /// Unique name within the run (used in config, health and logs).
    fn name(&self) -> &str;
    /// Declares inputs, outputs and the tick period. Called once, before the first tick.
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError>;
    /// Does one step of work. An error is logged and counted; the node keeps running.
    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError>;
}

/// Why a node is ticking.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickCause {
    /// Its period elapsed.
    Period,
    /// A waking input received a message.
    Input,
    /// A watched input stayed silent past its timeout (the input's port index).
    InputTimeout(usize),
    /// The time it asked for with [`Context::tick_at`] came.
    Scheduled,
}

/// Handle to a fixed-size input, returned by [`Setup::subscribe`].
#[derive(Debug)]
pub struct Input<T> {
    pub(crate) idx: usize,
    _t: PhantomData<fn() -> T>,
}
/// Handle to a fixed-size output.
#[derive(Debug)]
pub struct Output<T> {
    pub(crate) idx: usize,
    _t: PhantomData<fn() -> T>,
}
/// Handle to a slice input.
#[derive(Debug)]
pub struct SliceInput<T> {
    pub(crate) idx: usize,
    _t: PhantomData<fn() -> T>,
}
/// Handle to a slice output.
#[derive(Debug)]
pub struct SliceOutput<T> {
    pub(crate) idx: usize,
    _t: PhantomData<fn() -> T>,
}

macro_rules! handle_impls {
    ($($h:ident),*) => {$(
        impl<T> Clone for $h<T> { fn clone(&self) -> Self { *self } }
        impl<T> Copy for $h<T> {}
        impl<T> $h<T> {
            pub(crate) fn new(idx: usize) -> Self { Self { idx, _t: PhantomData } }
            /// The port index (as [`TickCause::InputTimeout`] reports it).
            pub fn index(&self) -> usize { self.idx }
        }
    )*};
}
handle_impls!(Input, Output, SliceInput, SliceOutput);

/// What a node declared in setup.
#[derive(Debug, Default, Clone)]
pub struct NodeSpec {
    /// Tick period (`None`: only woken by inputs, timeouts and [`Context::tick_at`]).
    pub period: Option<Duration>,
    /// A tick starting later than this after it was due counts as a deadline miss
    /// (default: the period).
    pub deadline: Option<Duration>,
    /// Per input port: topic name and trigger.
    pub inputs: Vec<(usize, &'static str, Trigger)>,
    /// Output topic names.
    pub outputs: Vec<(usize, &'static str)>,
    /// A first tick requested in setup.
    pub first_tick: Option<Stamp>,
}

/// Who writes each topic of a run: the executors call [`Writers::claim`] after each node's
/// setup, so a second writer of a topic (a test helmsman beside the e-stop chain on
/// `control/thrust`, say) is refused before anything runs.
#[derive(Debug, Default)]
pub(crate) struct Writers(std::collections::HashMap<&'static str, String>);

impl Writers {
    /// Records `node`'s outputs; refuses a topic another node writes.
    pub(crate) fn claim(&mut self, node: &str, spec: &NodeSpec) -> Result<(), BusError> {
        for &(_, topic) in &spec.outputs {
            if let Some(first) = self.0.get(topic).filter(|w| *w != node) {
                return Err(BusError::SecondWriter { topic: topic.into(), first: first.clone(), second: node.into() });
            }
        }
        for &(_, topic) in &spec.outputs {
            self.0.insert(topic, node.to_string());
        }
        Ok(())
    }
}

/// The executor a node is being set up under.
pub(crate) enum Backend<'a> {
    /// LockStep's in-memory world, and the node's index in it.
    LockStep(&'a mut crate::memory::World, usize),
    /// A Realtime thread's ports on shared memory.
    Ipc(&'a mut crate::shm::IpcPorts),
}

/// Declares a node's ports. Handed to [`Node::setup`] by the executor.
pub struct Setup<'a> {
    pub(crate) backend: Backend<'a>,
    pub(crate) ports: &'a mut Vec<Box<dyn Any>>,
    pub(crate) spec: &'a mut NodeSpec,
}

impl Setup<'_> {
    /// Subscribes to a fixed-size topic.
    pub fn subscribe<T: Topic>(&mut self, trigger: Trigger) -> Result<Input<T>, BusError> {
        let idx = self.ports.len();
        let port = match &mut self.backend {
            Backend::LockStep(w, node) => w.fixed_in::<T>(*node, idx, trigger)?,
            Backend::Ipc(b) => b.fixed_in::<T>(idx, trigger)?,
        };
        self.ports.push(port);
        self.spec.inputs.push((idx, T::NAME, trigger));
        Ok(Input::new(idx))
    }

    /// Publishes a fixed-size topic.
    pub fn publish<T: Topic>(&mut self) -> Result<Output<T>, BusError> {
        let idx = self.ports.len();
        let port = match &mut self.backend {
            Backend::LockStep(w, node) => w.fixed_out::<T>(*node)?,
            Backend::Ipc(b) => b.fixed_out::<T>()?,
        };
        self.ports.push(port);
        self.spec.outputs.push((idx, T::NAME));
        Ok(Output::new(idx))
    }

    /// Subscribes to a slice topic.
    pub fn subscribe_slice<T: SliceTopic>(&mut self, trigger: Trigger) -> Result<SliceInput<T>, BusError> {
        let idx = self.ports.len();
        let port = match &mut self.backend {
            Backend::LockStep(w, node) => w.slice_in::<T>(*node, idx, trigger)?,
            Backend::Ipc(b) => b.slice_in::<T>(idx, trigger)?,
        };
        self.ports.push(port);
        self.spec.inputs.push((idx, T::NAME, trigger));
        Ok(SliceInput::new(idx))
    }

    /// Publishes a slice topic.
    pub fn publish_slice<T: SliceTopic>(&mut self) -> Result<SliceOutput<T>, BusError> {
        let idx = self.ports.len();
        let port = match &mut self.backend {
            Backend::LockStep(w, node) => w.slice_out::<T>(*node)?,
            Backend::Ipc(b) => b.slice_out::<T>()?,
        };
        self.ports.push(port);
        self.spec.outputs.push((idx, T::NAME));
        Ok(SliceOutput::new(idx))
    }

    /// Sets the tick period (the executor's config may override it).
    pub fn period(&mut self, period: Duration) {
        self.spec.period = Some(period);
    }

    /// Asks for a first tick at `at` (for nodes without a period, such as log sources).
    pub fn first_tick(&mut self, at: Stamp) {
        self.spec.first_tick = Some(at);
    }

    /// Sets the deadline: how late a tick may start before it counts as missed.
    pub fn deadline(&mut self, deadline: Duration) {
        self.spec.deadline = Some(deadline);
    }
}

/// Counters an executor keeps per node.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct NodeStats {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks that started more than the deadline late.
    pub deadline_misses: u64,
    /// Input timeouts.
    pub input_timeouts: u64,
    /// Ticks that returned an error.
    pub errors: u64,
    /// Messages that could not be sent or received.
    pub dropped: u64,
    /// Scheduling settings (`cpus`, `rt_priority`) the OS refused (Realtime).
    pub sched_refused: u64,
    /// Restarts after a panic (Realtime's supervisor).
    pub restarts: u64,
    /// Ticks that ran past the stall limit (Realtime's supervisor).
    pub stalls: u64,
}

fn port_of<'p, P: ?Sized + 'static>(ports: &'p mut [Box<dyn Any>], idx: usize, node: &str) -> &'p mut Box<P> {
    // A handle only comes from this node's setup, so the index and type always match; a
    // mismatch is a programming error in the executor.
    match ports.get_mut(idx).and_then(|p| p.downcast_mut::<Box<P>>()) {
        Some(p) => p,
        None => unreachable!("port {idx} of node {node} has another type"),
    }
}

/// A node's view of the bus during one tick.
pub struct Context<'a> {
    pub(crate) now: Stamp,
    pub(crate) cause: TickCause,
    pub(crate) ports: &'a mut [Box<dyn Any>],
    pub(crate) dropped: &'a mut u64,
    pub(crate) next_tick: &'a mut Option<Stamp>,
    pub(crate) node: &'a str,
    pub(crate) ages: &'a mut crate::latency::Window,
}

impl Context<'_> {
    /// The current time on the run's clock.
    pub fn now(&self) -> Stamp {
        self.now
    }

    /// Why this tick happens.
    pub fn cause(&self) -> TickCause {
        self.cause
    }

    /// True when this tick is `input`'s timeout.
    pub fn timed_out<T>(&self, input: &Input<T>) -> bool {
        self.cause == TickCause::InputTimeout(input.idx)
    }

    /// Records how old `stamp` is now: the age of the data this tick acts on (the e-stop chain
    /// reports the scan behind each thrust command it passes on: scan-to-thrust). The executor
    /// publishes the ages' p50, p99 and max on `system/health`. An unset stamp is ignored.
    pub fn observe_age(&mut self, stamp: Stamp) {
        if stamp.0 > 0 {
            self.ages.push((self.now.0 - stamp.0).max(0) as u64);
        }
    }

    /// Asks for an extra tick at `at` (for sources that emit at times of their own).
    pub fn tick_at(&mut self, at: Stamp) {
        *self.next_tick = Some(match *self.next_tick {
            Some(t) if t < at => t,
            _ => at,
        });
    }

    fn port<P: ?Sized + 'static>(&mut self, idx: usize) -> &mut Box<P> {
        port_of(self.ports, idx, self.node)
    }

    fn count(&mut self, r: Result<usize, BusError>) -> usize {
        match r {
            Ok(n) => n,
            Err(e) => {
                *self.dropped += 1;
                tracing::warn!(node = self.node, error = %e, "receive failed");
                0
            }
        }
    }

    /// Calls `f` on every message waiting on `input`, oldest first; returns how many.
    pub fn read<T: Topic>(&mut self, input: &Input<T>, mut f: impl FnMut(&T::Msg)) -> usize {
        let port = self.port::<dyn InPort<T::Msg>>(input.idx);
        let r = port.drain(&mut f);
        let missed = port.take_missed();
        *self.dropped += missed;
        self.count(r)
    }

    /// The newest message waiting on `input` (older ones are consumed and skipped).
    pub fn latest<T: Topic>(&mut self, input: &Input<T>) -> Option<T::Msg> {
        let mut last = None;
        self.read(input, |m| last = Some(*m));
        last
    }

    /// Calls `f` on every sample waiting on `input`, reading the slice in place.
    pub fn read_slice<T: SliceTopic>(
        &mut self,
        input: &SliceInput<T>,
        mut f: impl FnMut(&T::Meta, &[T::Elem]),
    ) -> usize {
        let port = self.port::<dyn SliceInPort<T::Meta, T::Elem>>(input.idx);
        let r = port.drain(&mut f);
        let missed = port.take_missed();
        *self.dropped += missed;
        self.count(r)
    }

    /// Publishes `msg`. A failure is logged and counted, never fatal.
    pub fn publish<T: Topic>(&mut self, output: &Output<T>, msg: &T::Msg) {
        let now = self.now;
        let r = self.port::<dyn OutPort<T::Msg>>(output.idx).send(now, msg);
        self.sent(r, T::NAME);
    }

    /// Publishes a slice sample of `len` zeroed elements that `fill` writes in place (in shared
    /// memory under `Realtime`).
    pub fn publish_slice_with<T: SliceTopic>(
        &mut self,
        output: &SliceOutput<T>,
        meta: &T::Meta,
        len: usize,
        mut fill: impl FnMut(&mut [T::Elem]),
    ) {
        let now = self.now;
        let r = self.port::<dyn SliceOutPort<T::Meta, T::Elem>>(output.idx).send_with(now, meta, len, &mut fill);
        self.sent(r, T::NAME);
    }

    /// The open loan of `output`: a sample of `len` zeroed elements (in shared memory under
    /// `Realtime`) that the executor keeps across ticks until [`Self::send_loan`], so a node
    /// can fill it over many ticks (a lidar rotation, packet by packet) and send it without a
    /// copy. An open loan is returned as it is, whatever `len`. `None` when the loan fails
    /// (logged and counted as a drop).
    pub fn loan_slice<T: SliceTopic>(&mut self, output: &SliceOutput<T>, len: usize) -> Option<&mut [T::Elem]> {
        let Context { ports, dropped, node, .. } = self;
        match port_of::<dyn SliceOutPort<T::Meta, T::Elem>>(ports, output.idx, node).loan(len) {
            Ok(s) => Some(s),
            Err(e) => {
                **dropped += 1;
                tracing::warn!(node = *node, topic = T::NAME, error = %e, "loan failed");
                None
            }
        }
    }

    /// Sends the open loan of `output` with `meta`; subscribers see its first `len` elements.
    /// No open loan, or a failed send, is logged and counted.
    pub fn send_loan<T: SliceTopic>(&mut self, output: &SliceOutput<T>, meta: &T::Meta, len: usize) {
        let now = self.now;
        let r = self.port::<dyn SliceOutPort<T::Meta, T::Elem>>(output.idx).send_loan(now, meta, len);
        self.sent(r, T::NAME);
    }

    /// Adds `n` to the node's drop count on `system/health`: losses the node sees itself (a
    /// sensor's lost packets, a rotation it could not send).
    pub fn count_dropped(&mut self, n: u64) {
        *self.dropped += n;
    }

    /// Publishes a copy of `data`.
    pub fn publish_slice<T: SliceTopic>(&mut self, output: &SliceOutput<T>, meta: &T::Meta, data: &[T::Elem]) {
        self.publish_slice_with(output, meta, data.len(), |buf| buf.copy_from_slice(data));
    }

    fn sent(&mut self, r: Result<(), BusError>, topic: &str) {
        if let Err(e) = r {
            *self.dropped += 1;
            tracing::warn!(node = self.node, topic, error = %e, "publish failed");
        }
    }
}
