//! The hydrophone DAQ: a framed binary stream over UDP ([`wire`]) put back in sample order
//! with loss and reorder detection ([`assembler`]), published on `sensors/hydrophones` in the
//! simulator's blocks by [`HydrophoneNode`].
//!
//! The socket is read by an IO thread ([`DaqReceiver`]): it decodes, assembles and hands
//! finished blocks to the node through a bounded channel, so the node is fed messages like any
//! other and never blocks its executor. A block the node has not taken when the channel is full
//! is dropped and counted (the node fell behind), never queued without bound.

pub mod assembler;
pub mod wire;

pub use assembler::{AssemblerCounts, AssemblerParams, BlockAssembler, BlockSink};
pub use wire::{Frame, FrameError, FrameHeader};

use crossbeam_channel::{Receiver, Sender, TrySendError};
use robotx_bus::{BusError, Context, Node, NodeError, RunClock, Setup, SliceOutput};
use robotx_msgs::{HydrophoneBlockMeta, topic};
use serde::Deserialize;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// The DAQ's part of the boat file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DaqConfig {
    /// Address the stream is received on.
    pub bind: SocketAddr,
    /// Only datagrams from this address are taken (others are counted as foreign).
    pub source: Option<SocketAddr>,
    /// Samples per channel in a published block.
    pub samples_per_block: usize,
    /// Frames held back waiting for a missing one.
    pub reorder_window: usize,
    /// Pressure at int16 full scale after the front end, Pa.
    pub full_scale_pa: f32,
    /// Silence after which frames held back are flushed and the DAQ is reported silent, ms.
    pub idle_ms: u64,
    /// Socket receive buffer asked for, bytes (the kernel grants up to `net.core.rmem_max`):
    /// 2 MB/s of samples at 250 kS/s on 4 channels.
    pub rcvbuf_bytes: usize,
}

impl Default for DaqConfig {
    /// Port 5600 on every interface; the simulator's 0.1 s blocks at 250 kS/s.
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([0, 0, 0, 0], 5600)),
            source: None,
            samples_per_block: 25_000,
            reorder_window: 16,
            full_scale_pa: 1_000.0,
            idle_ms: 50,
            rcvbuf_bytes: 4 << 20,
        }
    }
}

/// A finished block as the IO thread hands it over.
pub struct Block {
    /// Its header.
    pub meta: HydrophoneBlockMeta,
    /// Interleaved samples.
    pub samples: Vec<i16>,
}

/// The receiver's counters, readable from any thread.
#[derive(Debug, Default)]
pub struct DaqStats {
    /// Datagrams received.
    pub datagrams: AtomicU64,
    /// Datagrams refused by the decoder (bad magic, length, CRC, ...).
    pub refused: AtomicU64,
    /// Datagrams from another address than the configured source.
    pub foreign: AtomicU64,
    /// Blocks the node had not taken when the channel was full.
    pub blocks_dropped: AtomicU64,
    /// The assembler's counters, copied after every datagram.
    pub assembly: Mutex<AssemblerCounts>,
    /// The last refusal, for the operator.
    pub last_refusal: Mutex<Option<FrameError>>,
}

impl DaqStats {
    /// The assembler's counters.
    pub fn assembly(&self) -> AssemblerCounts {
        match self.assembly.lock() {
            Ok(g) => *g,
            Err(p) => *p.into_inner(),
        }
    }
}

/// The IO thread that owns the socket.
pub struct DaqReceiver {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    stats: Arc<DaqStats>,
    local: SocketAddr,
}

/// Blocks the channel holds for the node (0.4 s of the simulator's blocks).
const CHANNEL_BLOCKS: usize = 4;

impl DaqReceiver {
    /// Binds `cfg.bind` and starts the thread; stamps come from `clock`. Returns the receiver
    /// and the channel the node reads.
    pub fn start(cfg: &DaqConfig, clock: RunClock) -> std::io::Result<(Self, Receiver<Block>)> {
        let socket = UdpSocket::bind(cfg.bind)?;
        if let Err(e) = crate::velodyne::driver::set_recv_buffer(&socket, cfg.rcvbuf_bytes) {
            tracing::warn!(error = %e, "SO_RCVBUF not set for the DAQ socket");
        }
        let granted = crate::velodyne::driver::recv_buffer(&socket).unwrap_or(0);
        if granted < cfg.rcvbuf_bytes {
            tracing::info!(
                asked = cfg.rcvbuf_bytes,
                granted,
                "DAQ socket buffer below the request (raise net.core.rmem_max)"
            );
        }
        let idle = Duration::from_millis(cfg.idle_ms.max(1));
        socket.set_read_timeout(Some(idle))?;
        let local = socket.local_addr()?;
        let (tx, rx) = crossbeam_channel::bounded(CHANNEL_BLOCKS);
        let stop = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(DaqStats::default());
        let params = AssemblerParams {
            samples_per_block: cfg.samples_per_block,
            reorder_window: cfg.reorder_window,
            full_scale_pa: cfg.full_scale_pa,
            ..AssemblerParams::default()
        };
        let (s, st, source) = (stop.clone(), stats.clone(), cfg.source);
        let thread = std::thread::Builder::new()
            .name("daq-rx".into())
            .spawn(move || receive(socket, source, params, clock, tx, s, st))?;
        Ok((Self { stop, thread: Some(thread), stats, local }, rx))
    }

    /// The address the socket is bound to (the port when 0 was asked for).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// The counters.
    pub fn stats(&self) -> &Arc<DaqStats> {
        &self.stats
    }
}

impl Drop for DaqReceiver {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct ChannelSink<'a> {
    tx: &'a Sender<Block>,
    stats: &'a DaqStats,
}

impl BlockSink for ChannelSink<'_> {
    fn block(&mut self, meta: &HydrophoneBlockMeta, samples: &[i16]) {
        match self.tx.try_send(Block { meta: *meta, samples: samples.to_vec() }) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                self.stats.blocks_dropped.fetch_add(1, Ordering::Relaxed);
                tracing::warn!(seq = meta.seq, "hydrophone block dropped: the node is behind");
            }
            // The node is gone: the thread stops on its flag.
            Err(TrySendError::Disconnected(_)) => {}
        }
    }
}

fn receive(
    socket: UdpSocket,
    source: Option<SocketAddr>,
    params: AssemblerParams,
    clock: RunClock,
    tx: Sender<Block>,
    stop: Arc<AtomicBool>,
    stats: Arc<DaqStats>,
) {
    let mut asm = BlockAssembler::new(params);
    let mut buf = vec![0u8; wire::MAX_DATAGRAM + 1];
    let mut silent = false;
    while !stop.load(Ordering::Relaxed) {
        let mut sink = ChannelSink { tx: &tx, stats: &stats };
        match socket.recv_from(&mut buf) {
            Ok((len, from)) => {
                let recv = clock.now();
                stats.datagrams.fetch_add(1, Ordering::Relaxed);
                if source.is_some_and(|s| s != from) {
                    stats.foreign.fetch_add(1, Ordering::Relaxed);
                    continue;
                }
                if silent {
                    tracing::info!("hydrophone DAQ stream resumed");
                    silent = false;
                }
                match wire::decode(&buf[..len]) {
                    Ok(f) => asm.push(&f, recv, &mut sink),
                    Err(e) => {
                        let n = stats.refused.fetch_add(1, Ordering::Relaxed);
                        if n < 10 || n.is_power_of_two() {
                            tracing::warn!(error = %e, refused = n + 1, "DAQ datagram refused");
                        }
                        match stats.last_refusal.lock() {
                            Ok(mut g) => *g = Some(e),
                            Err(p) => *p.into_inner() = Some(e),
                        }
                    }
                }
            }
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {
                // Silence: what is held back waits for nothing.
                asm.idle(&mut sink);
                if !silent && asm.counts().frames > 0 {
                    tracing::warn!("hydrophone DAQ stream silent");
                    silent = true;
                }
            }
            Err(e) => {
                tracing::warn!(error = %e, "DAQ socket error");
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        match stats.assembly.lock() {
            Ok(mut g) => *g = asm.counts(),
            Err(p) => *p.into_inner() = asm.counts(),
        }
    }
}

/// `hydrophones`: the writer of `sensors/hydrophones` on the boat.
pub struct HydrophoneNode {
    rx: Receiver<Block>,
    out: Option<SliceOutput<topic::Hydrophones>>,
    period: Duration,
    published: u64,
    /// The receiver, when the node owns it (its thread stops when the node goes).
    receiver: Option<DaqReceiver>,
    /// Losses already added to the node's drops on `system/health`.
    dropped_reported: u64,
}

impl HydrophoneNode {
    /// The node over a receiver's channel; it looks for blocks every `period` (a block is
    /// 0.1 s, so 10 ms adds at most a tenth of a block's latency).
    pub fn new(rx: Receiver<Block>, period: Duration) -> Self {
        Self { rx, out: None, period, published: 0, receiver: None, dropped_reported: 0 }
    }

    /// The node keeping `receiver` alive for as long as it runs.
    pub fn owning(mut self, receiver: DaqReceiver) -> Self {
        self.receiver = Some(receiver);
        self
    }

    /// Blocks published.
    pub fn published(&self) -> u64 {
        self.published
    }
}

impl Node for HydrophoneNode {
    fn name(&self) -> &str {
        "hydrophones"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.out = Some(s.publish_slice::<topic::Hydrophones>()?);
        s.period(self.period);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(out) = self.out else { return Err("hydrophone node not set up".into()) };
        while let Ok(b) = self.rx.try_recv() {
            ctx.publish_slice(&out, &b.meta, &b.samples);
            self.published += 1;
        }
        // The stream's losses go on `system/health` as the node's drops: holes in the sample
        // stream, frames refused or too late to place, blocks the node did not take in time.
        if let Some(r) = &self.receiver {
            let (st, a) = (r.stats(), r.stats().assembly());
            let lost =
                a.holes + a.late + st.refused.load(Ordering::Relaxed) + st.blocks_dropped.load(Ordering::Relaxed);
            ctx.count_dropped(lost.saturating_sub(self.dropped_reported));
            self.dropped_reported = self.dropped_reported.max(lost);
        }
        Ok(())
    }
}
