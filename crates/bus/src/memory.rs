//! The in-memory topics of a LockStep run: per topic its subscribers' queues (bounded at the
//! topic's depth, the oldest dropped and counted, as on iceoryx2) and its taps; the ports
//! LockStep hands its nodes.

use crate::BusError;
use crate::port::{InPort, OutPort, SliceInPort, SliceOutPort, Trigger};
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
    /// The topic's queue depth.
    depth: usize,
}

pub(crate) struct FixedTopic<M> {
    subs: Vec<Sub<M>>,
    pub(crate) taps: Vec<Tap<M>>,
}

pub(crate) struct SliceTopicState<H, E> {
    subs: Vec<Sub<(H, Rc<Vec<E>>)>>,
    pub(crate) taps: Vec<SliceTap<H, E>>,
}

pub(crate) struct WatchDecl {
    pub(crate) node: usize,
    pub(crate) port: usize,
    pub(crate) timeout: Duration,
    pub(crate) last_rx: Rc<Cell<Option<Stamp>>>,
}

/// The in-memory topics of a LockStep run.
pub struct World {
    topics: HashMap<&'static str, Box<dyn Any>>,
    pub(crate) wakes: Rc<RefCell<Vec<usize>>>,
    pub(crate) watches: Vec<WatchDecl>,
}

fn push_bounded<Q>(sub: &Sub<Q>, item: Q, now: Stamp, wakes: &RefCell<Vec<usize>>) {
    let mut q = sub.queue.borrow_mut();
    if q.len() >= sub.depth {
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
    pub(crate) fn new() -> Self {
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

    pub(crate) fn fixed<T: Topic>(&mut self) -> Result<Rc<RefCell<FixedTopic<T::Msg>>>, BusError> {
        self.entry(T::NAME, || FixedTopic::<T::Msg> { subs: Vec::new(), taps: Vec::new() })
    }

    #[allow(clippy::type_complexity)]
    pub(crate) fn slice<T: SliceTopic>(&mut self) -> Result<Rc<RefCell<SliceTopicState<T::Meta, T::Elem>>>, BusError> {
        self.entry(T::NAME, || SliceTopicState::<T::Meta, T::Elem> { subs: Vec::new(), taps: Vec::new() })
    }

    fn sub<Q>(&mut self, node: usize, port: usize, trig: Trigger, depth: usize) -> Sub<Q> {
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
            depth: depth.max(1),
        }
    }

    pub(crate) fn fixed_in<T: Topic>(
        &mut self,
        node: usize,
        port: usize,
        trig: Trigger,
    ) -> Result<Box<dyn Any>, BusError> {
        let topic = self.fixed::<T>()?;
        let sub = self.sub(node, port, trig, T::DEPTH);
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
        let sub = self.sub(node, port, trig, T::DEPTH);
        let p: Box<dyn SliceInPort<T::Meta, T::Elem>> =
            Box::new(LsSliceIn { queue: sub.queue.clone(), overflow: sub.overflow.clone() });
        topic.borrow_mut().subs.push(sub);
        Ok(Box::new(p))
    }

    pub(crate) fn slice_out<T: SliceTopic>(&mut self, _node: usize) -> Result<Box<dyn Any>, BusError> {
        let p: Box<dyn SliceOutPort<T::Meta, T::Elem>> = Box::new(LsSliceOut {
            topic: self.slice::<T>()?,
            wakes: self.wakes.clone(),
            pool: Vec::new(),
            open: None,
            name: T::NAME,
        });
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
            push_bounded(s, *m, now, &self.wakes);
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
    /// The open loan (`loan`), unshared until sent.
    open: Option<Rc<Vec<E>>>,
    name: &'static str,
}

impl<H: Copy + 'static, E: bytemuck::Pod + 'static> LsSliceOut<H, E> {
    /// A buffer no subscriber holds, `len` zeroed elements.
    fn take_free(&mut self, len: usize) -> Rc<Vec<E>> {
        let free = self.pool.iter().position(|b| Rc::strong_count(b) == 1);
        let mut buf = match free {
            Some(i) => self.pool.swap_remove(i),
            None => Rc::new(Vec::new()),
        };
        // Unshared by construction; were it not, make_mut would copy rather than alias.
        let v = Rc::make_mut(&mut buf);
        v.clear();
        v.resize(len, E::zeroed());
        buf
    }

    fn deliver(&mut self, now: Stamp, h: &H, buf: Rc<Vec<E>>) {
        let mut t = self.topic.borrow_mut();
        for s in &t.subs {
            push_bounded(s, (*h, buf.clone()), now, &self.wakes);
        }
        for tap in &mut t.taps {
            tap(now, h, &buf);
        }
        self.pool.push(buf);
    }
}

impl<H: Copy + 'static, E: bytemuck::Pod + 'static> SliceOutPort<H, E> for LsSliceOut<H, E> {
    fn send_with(&mut self, now: Stamp, h: &H, len: usize, fill: &mut dyn FnMut(&mut [E])) -> Result<(), BusError> {
        let mut buf = self.take_free(len);
        fill(Rc::make_mut(&mut buf).as_mut_slice());
        self.deliver(now, h, buf);
        Ok(())
    }

    fn loan(&mut self, len: usize) -> Result<&mut [E], BusError> {
        let buf = match self.open.take() {
            Some(b) => b,
            None => self.take_free(len),
        };
        Ok(Rc::make_mut(self.open.insert(buf)).as_mut_slice())
    }

    fn send_loan(&mut self, now: Stamp, h: &H, len: usize) -> Result<(), BusError> {
        let Some(mut buf) = self.open.take() else { return Err(BusError::NoOpenLoan(self.name)) };
        let v = Rc::make_mut(&mut buf);
        v.truncate(len);
        self.deliver(now, h, buf);
        Ok(())
    }
}
