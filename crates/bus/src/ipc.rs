//! Typed publish/subscribe over iceoryx2 shared memory.
//!
//! Each topic is one iceoryx2 service named `robotx/<topic>` under the run's prefix. Every
//! sample carries an [`Envelope`] in its user header (publisher id, sequence number, publish
//! stamp), which is how a subscriber such as the recorder counts what it missed. Slice topics
//! carry their metadata in the user header too, next to the envelope, and the elements in the
//! loaned slice: a 1 MiB image is written once, into shared memory, and read in place.

use crate::{BusConfig, BusError};
use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use robotx_msgs::{SliceTopic, Stamp, Topic};
use std::sync::atomic::{AtomicU64, Ordering};

/// Per-sample metadata written by every bus publisher.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
pub struct Envelope {
    /// Random id of the publishing port.
    pub publisher: u64,
    /// Samples this publisher sent before this one.
    pub seq: u64,
    /// The publisher's clock when it sent, ns.
    pub stamp: Stamp,
}

/// User header of a slice topic: the envelope plus the topic's metadata.
#[derive(Debug, Default, Clone, Copy)]
#[repr(C)]
pub struct SliceHeader<M> {
    /// Envelope.
    pub envelope: Envelope,
    /// Topic metadata.
    pub meta: M,
    /// Elements of the payload that are the sample, from the front: subscribers see these
    /// only. Less than the payload's length when an open loan is sent part-filled.
    pub len: u64,
}

// SAFETY: repr(C) of two ZeroCopySend fields; no pointers.
unsafe impl<M: ZeroCopySend> ZeroCopySend for SliceHeader<M> {}

// Per service. `system/health` has one publisher per node thread of the stack (about 15) plus
// the other processes' executors; every participant of a two-process run is a node.
const MAX_SUBSCRIBERS: usize = 12;
const MAX_PUBLISHERS: usize = 32;
const MAX_NODES: usize = 64;

fn service_name(topic: &str) -> Result<ServiceName, BusError> {
    ServiceName::new(&format!("robotx/{topic}")).map_err(|e| BusError::ipc(format!("service name {topic}"), e))
}

fn event_name(topic: &str) -> Result<ServiceName, BusError> {
    ServiceName::new(&format!("robotx/{topic}/wake")).map_err(|e| BusError::ipc(format!("event name {topic}"), e))
}

fn new_publisher_id() -> u64 {
    static N: AtomicU64 = AtomicU64::new(1);
    let t =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0);
    // splitmix64 of (pid, counter, time): unique enough to tell publishers apart in a log.
    let mut z = (std::process::id() as u64) << 32 ^ N.fetch_add(1, Ordering::Relaxed) ^ t;
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One participant's connection to the run's bus: an iceoryx2 node. Not `Send` (iceoryx2's
/// `ipc` ports are bound to their thread): make one per thread.
pub struct Bus {
    node: iceoryx2::node::Node<ipc::Service>,
    config: BusConfig,
}

impl core::fmt::Debug for Bus {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Bus").field("prefix", &self.config.prefix).finish()
    }
}

impl Bus {
    /// Joins the run named by `config`.
    pub fn new(config: &BusConfig, name: &str) -> Result<Self, BusError> {
        let cfg = config.iceoryx()?;
        let node_name = NodeName::new(name).map_err(|e| BusError::ipc(format!("node name {name}"), e))?;
        let node = NodeBuilder::new()
            .config(&cfg)
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| BusError::ipc("node", e))?;
        Ok(Self { node, config: config.clone() })
    }

    /// The run's config.
    pub fn config(&self) -> &BusConfig {
        &self.config
    }

    /// The iceoryx2 node, for raw use (benchmarks compare against it).
    pub fn iceoryx_node(&self) -> &iceoryx2::node::Node<ipc::Service> {
        &self.node
    }

    fn fixed_service<T: Topic>(&self) -> Result<PortFactory<ipc::Service, T::Msg, Envelope>, BusError> {
        self.node
            .service_builder(&service_name(T::NAME)?)
            .publish_subscribe::<T::Msg>()
            .user_header::<Envelope>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(T::DEPTH)
            .history_size(0)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_publishers(MAX_PUBLISHERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|e| BusError::ipc(format!("service {}", T::NAME), e))
    }

    #[allow(clippy::type_complexity)]
    fn slice_service<T: SliceTopic>(
        &self,
    ) -> Result<PortFactory<ipc::Service, [T::Elem], SliceHeader<T::Meta>>, BusError> {
        self.node
            .service_builder(&service_name(T::NAME)?)
            .publish_subscribe::<[T::Elem]>()
            .user_header::<SliceHeader<T::Meta>>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(T::DEPTH)
            .history_size(0)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_publishers(MAX_PUBLISHERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|e| BusError::ipc(format!("service {}", T::NAME), e))
    }

    fn event_service(
        &self,
        topic: &str,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
        self.node
            .service_builder(&event_name(topic)?)
            .event()
            .max_listeners(MAX_SUBSCRIBERS)
            .max_notifiers(MAX_PUBLISHERS)
            .open_or_create()
            .map_err(|e| BusError::ipc(format!("event {topic}"), e))
    }

    fn stamper(&self, topic: &'static str, notify: bool) -> Result<Stamper, BusError> {
        let notifier = if notify {
            let n = self
                .event_service(topic)?
                .notifier_builder()
                .create()
                .map_err(|e| BusError::ipc(format!("notifier {topic}"), e))?;
            Some(n)
        } else {
            None
        };
        Ok(Stamper { topic, notifier, id: new_publisher_id(), seq: 0 })
    }

    /// A listener woken by every publish on `topic` from a publisher made with `notify(true)`.
    pub fn listener(&self, topic: &str) -> Result<iceoryx2::port::listener::Listener<ipc::Service>, BusError> {
        self.event_service(topic)?
            .listener_builder()
            .create()
            .map_err(|e| BusError::ipc(format!("listener {topic}"), e))
    }

    /// A publisher on a fixed-size topic. With `notify`, every send also wakes listeners.
    pub fn publisher<T: Topic>(&self, notify: bool) -> Result<Publisher<T>, BusError> {
        let port = self
            .fixed_service::<T>()?
            .publisher_builder()
            .create()
            .map_err(|e| BusError::ipc(format!("publisher {}", T::NAME), e))?;
        Ok(Publisher { port, stamper: self.stamper(T::NAME, notify)? })
    }

    /// A subscriber on a fixed-size topic.
    pub fn subscriber<T: Topic>(&self) -> Result<Subscriber<T>, BusError> {
        let port = self
            .fixed_service::<T>()?
            .subscriber_builder()
            .buffer_size(T::DEPTH)
            .create()
            .map_err(|e| BusError::ipc(format!("subscriber {}", T::NAME), e))?;
        Ok(Subscriber { port, gaps: GapCounter::default() })
    }

    /// A publisher on a slice topic.
    pub fn slice_publisher<T: SliceTopic>(&self, notify: bool) -> Result<SlicePublisher<T>, BusError> {
        let port = self
            .slice_service::<T>()?
            .publisher_builder()
            .initial_max_slice_len(T::INITIAL_LEN)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| BusError::ipc(format!("publisher {}", T::NAME), e))?;
        Ok(SlicePublisher { port, stamper: self.stamper(T::NAME, notify)?, open: None })
    }

    /// A subscriber on a slice topic.
    pub fn slice_subscriber<T: SliceTopic>(&self) -> Result<SliceSubscriber<T>, BusError> {
        let port = self
            .slice_service::<T>()?
            .subscriber_builder()
            .buffer_size(T::DEPTH)
            .create()
            .map_err(|e| BusError::ipc(format!("subscriber {}", T::NAME), e))?;
        Ok(SliceSubscriber { port, gaps: GapCounter::default() })
    }
}

/// Counts samples a subscriber never saw, from gaps in each publisher's sequence numbers.
#[derive(Debug, Default)]
pub(crate) struct GapCounter {
    next: Vec<(u64, u64)>,
    missed: u64,
}

impl GapCounter {
    pub(crate) fn observe(&mut self, e: &Envelope) {
        match self.next.iter_mut().find(|(p, _)| *p == e.publisher) {
            Some((_, next)) => {
                if e.seq > *next {
                    self.missed += e.seq - *next;
                }
                *next = e.seq + 1;
            }
            None => self.next.push((e.publisher, e.seq + 1)),
        }
    }
}

/// The part every publisher shares: its id, its sequence and its optional wake-up notifier.
struct Stamper {
    topic: &'static str,
    notifier: Option<iceoryx2::port::notifier::Notifier<ipc::Service>>,
    id: u64,
    seq: u64,
}

impl Stamper {
    fn envelope(&self, now: Stamp) -> Envelope {
        Envelope { publisher: self.id, seq: self.seq, stamp: now }
    }

    /// Sends `sample` (iceoryx2's send result), then counts it and wakes listeners.
    fn sent<E: core::fmt::Debug>(&mut self, r: Result<usize, E>) -> Result<(), BusError> {
        r.map_err(|e| BusError::ipc(format!("send {}", self.topic), e))?;
        self.seq += 1;
        if let Some(n) = &self.notifier {
            n.notify().map_err(|e| BusError::ipc(format!("notify {}", self.topic), e))?;
        }
        Ok(())
    }

    fn loan_err(&self, e: impl core::fmt::Debug) -> BusError {
        BusError::ipc(format!("loan {}", self.topic), e)
    }
}

/// Publishes a fixed-size topic.
pub struct Publisher<T: Topic> {
    port: IoxPublisher<ipc::Service, T::Msg, Envelope>,
    stamper: Stamper,
}

impl<T: Topic> Publisher<T> {
    /// Writes `msg` into a loaned shared-memory sample and sends it, stamped `now`.
    pub fn send(&mut self, now: Stamp, msg: &T::Msg) -> Result<(), BusError> {
        let mut sample = self.port.loan_uninit().map_err(|e| self.stamper.loan_err(e))?;
        *sample.user_header_mut() = self.stamper.envelope(now);
        let r = sample.write_payload(*msg).send();
        self.stamper.sent(r)
    }

    /// Loans a default-initialised sample, lets `fill` write it in place, and sends it: for
    /// large messages that should not be built on the stack first.
    pub fn send_with(&mut self, now: Stamp, fill: impl FnOnce(&mut T::Msg)) -> Result<(), BusError> {
        let mut sample = self.port.loan_uninit().map_err(|e| self.stamper.loan_err(e))?;
        *sample.user_header_mut() = self.stamper.envelope(now);
        let mut sample = sample.write_payload(T::Msg::default());
        fill(sample.payload_mut());
        let r = sample.send();
        self.stamper.sent(r)
    }
}

/// Receives a fixed-size topic.
pub struct Subscriber<T: Topic> {
    port: IoxSubscriber<ipc::Service, T::Msg, Envelope>,
    gaps: GapCounter,
}

impl<T: Topic> Subscriber<T> {
    /// Calls `f` on every waiting message, in place in shared memory; returns how many.
    ///
    /// The envelope is not read: it sits on another cache line than a small payload, and
    /// fetching it from the publisher's core costs about as much as the hand-over itself.
    pub fn drain(&mut self, mut f: impl FnMut(&T::Msg)) -> Result<usize, BusError> {
        let mut n = 0;
        while let Some(s) = self.port.receive().map_err(|e| BusError::ipc(format!("receive {}", T::NAME), e))? {
            f(s.payload());
            n += 1;
        }
        Ok(n)
    }

    /// Like [`Self::drain`], with each sample's envelope; counts gaps (see [`Self::missed`]).
    pub fn drain_with_envelope(&mut self, mut f: impl FnMut(&Envelope, &T::Msg)) -> Result<usize, BusError> {
        let mut n = 0;
        while let Some(s) = self.port.receive().map_err(|e| BusError::ipc(format!("receive {}", T::NAME), e))? {
            self.gaps.observe(s.user_header());
            f(s.user_header(), s.payload());
            n += 1;
        }
        Ok(n)
    }

    /// The next waiting message, copied out.
    pub fn take(&mut self) -> Result<Option<T::Msg>, BusError> {
        let s = self.port.receive().map_err(|e| BusError::ipc(format!("receive {}", T::NAME), e))?;
        Ok(s.map(|s| *s.payload()))
    }

    /// The next waiting message and its envelope, copied out; counts gaps.
    pub fn take_with_envelope(&mut self) -> Result<Option<(Envelope, T::Msg)>, BusError> {
        let s = self.port.receive().map_err(|e| BusError::ipc(format!("receive {}", T::NAME), e))?;
        Ok(s.map(|s| {
            self.gaps.observe(s.user_header());
            (*s.user_header(), *s.payload())
        }))
    }

    /// Samples this subscriber missed (overwritten while its queue was full), counted from its
    /// first sample of each publisher, over the samples read with their envelope.
    pub fn missed(&self) -> u64 {
        self.gaps.missed
    }
}

/// Publishes a slice topic.
pub struct SlicePublisher<T: SliceTopic> {
    port: IoxPublisher<ipc::Service, [T::Elem], SliceHeader<T::Meta>>,
    stamper: Stamper,
    /// The open loan ([`Self::open_loan`]), kept across calls until sent.
    open: Option<LoanedSlice<T>>,
}

impl<T: SliceTopic> SlicePublisher<T> {
    #[allow(clippy::type_complexity)]
    fn loan(
        &mut self,
        now: Stamp,
        meta: &T::Meta,
        len: usize,
    ) -> Result<
        iceoryx2::sample_mut_uninit::SampleMutUninit<
            ipc::Service,
            [core::mem::MaybeUninit<T::Elem>],
            SliceHeader<T::Meta>,
        >,
        BusError,
    > {
        let mut sample = self.port.loan_slice_uninit(len).map_err(|e| self.stamper.loan_err(e))?;
        *sample.user_header_mut() = SliceHeader { envelope: self.stamper.envelope(now), meta: *meta, len: len as u64 };
        Ok(sample)
    }

    /// Loans `len` elements in shared memory, zeroed, lets `fill` write them, and sends.
    pub fn send_with(
        &mut self,
        now: Stamp,
        meta: &T::Meta,
        len: usize,
        fill: impl FnOnce(&mut [T::Elem]),
    ) -> Result<(), BusError> {
        let mut sample = self.loan(now, meta, len)?.write_from_fn(|_| <T::Elem as bytemuck::Zeroable>::zeroed());
        fill(sample.payload_mut());
        let r = sample.send();
        self.stamper.sent(r)
    }

    /// Loans `len` elements and writes element `i` as `f(i)`, in one pass, then sends.
    pub fn send_from_fn(
        &mut self,
        now: Stamp,
        meta: &T::Meta,
        len: usize,
        f: impl FnMut(usize) -> T::Elem,
    ) -> Result<(), BusError> {
        let r = self.loan(now, meta, len)?.write_from_fn(f).send();
        self.stamper.sent(r)
    }

    /// Loans `len` elements, writes element `i` as `f(i)`, and returns the sample unsent: the
    /// data is in shared memory and [`Self::send_loaned`] hands it over without a copy.
    pub fn loan_from_fn(
        &mut self,
        meta: &T::Meta,
        len: usize,
        f: impl FnMut(usize) -> T::Elem,
    ) -> Result<LoanedSlice<T>, BusError> {
        Ok(LoanedSlice(self.loan(Stamp::ZERO, meta, len)?.write_from_fn(f)))
    }

    /// Sends a sample prepared with [`Self::loan_from_fn`], stamped `now`.
    pub fn send_loaned(&mut self, now: Stamp, mut sample: LoanedSlice<T>) -> Result<(), BusError> {
        sample.0.user_header_mut().envelope = self.stamper.envelope(now);
        let r = sample.0.send();
        self.stamper.sent(r)
    }

    /// The open loan: `len` zeroed elements in shared memory, loaned when none is open (an open
    /// one is returned whatever `len`), kept until [`Self::send_open`]. A sensor writes a
    /// rotation into it packet by packet, over many calls, with no copy.
    pub fn open_loan(&mut self, len: usize) -> Result<&mut [T::Elem], BusError> {
        let sample = match self.open.take() {
            Some(s) => s,
            None => LoanedSlice(
                self.loan(Stamp::ZERO, &T::Meta::default(), len)?
                    .write_from_fn(|_| <T::Elem as bytemuck::Zeroable>::zeroed()),
            ),
        };
        Ok(self.open.insert(sample).data_mut())
    }

    /// Sends the open loan with `meta`, stamped `now`; subscribers see its first `len`
    /// elements.
    pub fn send_open(&mut self, now: Stamp, meta: &T::Meta, len: usize) -> Result<(), BusError> {
        let Some(LoanedSlice(mut sample)) = self.open.take() else { return Err(BusError::NoOpenLoan(T::NAME)) };
        let len = len.min(sample.payload().len()) as u64;
        *sample.user_header_mut() = SliceHeader { envelope: self.stamper.envelope(now), meta: *meta, len };
        let r = sample.send();
        self.stamper.sent(r)
    }

    /// Copies `data` into a loaned slice and sends it.
    pub fn send(&mut self, now: Stamp, meta: &T::Meta, data: &[T::Elem]) -> Result<(), BusError> {
        let r = self.loan(now, meta, data.len())?.write_from_slice(data).send();
        self.stamper.sent(r)
    }
}

/// A slice sample written in shared memory and not yet sent.
pub struct LoanedSlice<T: SliceTopic>(iceoryx2::sample_mut::SampleMut<ipc::Service, [T::Elem], SliceHeader<T::Meta>>);

impl<T: SliceTopic> LoanedSlice<T> {
    /// The elements, in shared memory.
    pub fn data_mut(&mut self) -> &mut [T::Elem] {
        self.0.payload_mut()
    }
}

/// The part of a payload that is the sample (see [`SliceHeader::len`]).
fn visible<'a, M, E>(h: &SliceHeader<M>, payload: &'a [E]) -> &'a [E] {
    &payload[..usize::try_from(h.len).unwrap_or(usize::MAX).min(payload.len())]
}

/// Receives a slice topic.
pub struct SliceSubscriber<T: SliceTopic> {
    port: IoxSubscriber<ipc::Service, [T::Elem], SliceHeader<T::Meta>>,
    gaps: GapCounter,
}

impl<T: SliceTopic> SliceSubscriber<T> {
    /// Calls `f` on every waiting sample's metadata and slice, in place; returns how many.
    pub fn drain(&mut self, mut f: impl FnMut(&T::Meta, &[T::Elem])) -> Result<usize, BusError> {
        let mut n = 0;
        while let Some(s) = self.port.receive().map_err(|e| BusError::ipc(format!("receive {}", T::NAME), e))? {
            f(&s.user_header().meta, visible(s.user_header(), s.payload()));
            n += 1;
        }
        Ok(n)
    }

    /// Like [`Self::drain`], with each sample's envelope; counts gaps.
    pub fn drain_with_envelope(
        &mut self,
        mut f: impl FnMut(&Envelope, &T::Meta, &[T::Elem]),
    ) -> Result<usize, BusError> {
        let mut n = 0;
        while let Some(s) = self.port.receive().map_err(|e| BusError::ipc(format!("receive {}", T::NAME), e))? {
            let h = s.user_header();
            self.gaps.observe(&h.envelope);
            f(&h.envelope, &h.meta, visible(h, s.payload()));
            n += 1;
        }
        Ok(n)
    }

    /// Samples this subscriber missed, over the samples read with their envelope.
    pub fn missed(&self) -> u64 {
        self.gaps.missed
    }
}
