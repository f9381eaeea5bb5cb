//! The MCAP recorder: callers hand it messages, a writer thread encodes and compresses them.
//!
//! Handing a message over never waits on the disk: when the writer falls behind by more than
//! `max_pending_bytes`, new messages are dropped and counted (`Backpressure::Drop`, for live
//! runs), or the caller waits (`Backpressure::Block`, for LockStep runs whose logs must be
//! complete). Chunks are closed at least every `flush_interval`, so a recorder killed with
//! SIGKILL leaves a file readable up to its last complete chunk.

use super::codec::{FixedFormat, SliceFormat};
use crate::BusError;
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};
use robotx_msgs::Stamp;
use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What to do when the writer is behind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backpressure {
    /// Drop the new message and count it (live recording: never slow a publisher).
    Drop,
    /// Wait for the writer (simulation: the log must be complete).
    Block,
}

/// Recorder settings.
#[derive(Debug, Clone)]
pub struct RecorderOptions {
    /// zstd level: 1..=22, or negative for zstd's fast modes (-3 keeps a core's worth of
    /// point clouds flowing at well over 100 MB/s on the boat's computers).
    pub zstd_level: i32,
    /// Uncompressed bytes per chunk.
    pub chunk_size: u64,
    /// Longest time a message waits in an open chunk (`None`: chunks close by size only, so
    /// the file's bytes depend on nothing but its messages).
    pub flush_interval: Option<Duration>,
    /// Encoded-but-unwritten bytes allowed before back-pressure applies.
    pub max_pending_bytes: u64,
    /// Back-pressure policy.
    pub backpressure: Backpressure,
}

impl RecorderOptions {
    /// For LockStep runs: nothing dropped, chunks closed by size only, so two identical runs
    /// write identical files.
    pub fn deterministic() -> Self {
        Self { flush_interval: None, backpressure: Backpressure::Block, ..Self::default() }
    }
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            zstd_level: -3,
            chunk_size: 4 << 20,
            flush_interval: Some(Duration::from_millis(500)),
            max_pending_bytes: 256 << 20,
            backpressure: Backpressure::Drop,
        }
    }
}

/// Counters of a recorder.
#[derive(Debug, Default)]
pub struct RecorderStats {
    /// Messages handed to the recorder.
    pub received: AtomicU64,
    /// Messages dropped (writer behind, or missed by a subscriber).
    pub dropped: AtomicU64,
    /// Messages written.
    pub written: AtomicU64,
    /// Messages that failed to encode.
    pub encode_errors: AtomicU64,
    /// Payload bytes handed over (raw message sizes).
    pub payload_bytes: AtomicU64,
    pending: AtomicU64,
}

/// A snapshot of [`RecorderStats`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecorderSummary {
    /// Messages handed over.
    pub received: u64,
    /// Dropped.
    pub dropped: u64,
    /// Written.
    pub written: u64,
    /// Failed to encode.
    pub encode_errors: u64,
    /// Raw payload bytes handed over.
    pub payload_bytes: u64,
}

impl RecorderStats {
    /// A snapshot.
    pub fn summary(&self) -> RecorderSummary {
        RecorderSummary {
            received: self.received.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
            written: self.written.load(Ordering::Relaxed),
            encode_errors: self.encode_errors.load(Ordering::Relaxed),
            payload_bytes: self.payload_bytes.load(Ordering::Relaxed),
        }
    }
}

trait Encodable: Send {
    fn encode(&self, out: &mut Vec<u8>) -> Result<(), BusError>;
}

struct FixedItem<T: FixedFormat>(T::Msg);
impl<T: FixedFormat> Encodable for FixedItem<T> {
    fn encode(&self, out: &mut Vec<u8>) -> Result<(), BusError> {
        T::encode(&self.0, out)
    }
}

struct SliceItem<T: SliceFormat>(T::Meta, Vec<T::Elem>);
impl<T: SliceFormat> Encodable for SliceItem<T> {
    fn encode(&self, out: &mut Vec<u8>) -> Result<(), BusError> {
        T::encode(&self.0, &self.1, out)
    }
}

/// What the writer needs to open a topic's channel.
struct ChannelInfo {
    topic: &'static str,
    schema_name: fn() -> String,
    schema: fn() -> String,
    /// The table's writer and queue depth, kept as channel metadata.
    writer: &'static str,
    depth: usize,
}

struct Item {
    channel: ChannelInfo,
    log_time: Stamp,
    publish_time: Stamp,
    size: u64,
    payload: Box<dyn Encodable>,
}

/// Hands messages to a recorder; cheap to clone and `Send`.
#[derive(Clone)]
pub struct RecordSink {
    tx: Sender<Item>,
    stats: Arc<RecorderStats>,
    opts: Arc<RecorderOptions>,
}

impl RecordSink {
    fn admit(&self, size: u64) -> bool {
        self.stats.received.fetch_add(1, Ordering::Relaxed);
        let max = self.opts.max_pending_bytes;
        loop {
            let pending = self.stats.pending.load(Ordering::Acquire);
            if pending + size <= max || pending == 0 {
                self.stats.pending.fetch_add(size, Ordering::AcqRel);
                self.stats.payload_bytes.fetch_add(size, Ordering::Relaxed);
                return true;
            }
            match self.opts.backpressure {
                Backpressure::Drop => {
                    self.stats.dropped.fetch_add(1, Ordering::Relaxed);
                    return false;
                }
                Backpressure::Block => std::thread::sleep(Duration::from_micros(200)),
            }
        }
    }

    fn submit(
        &self,
        channel: ChannelInfo,
        log_time: Stamp,
        publish_time: Stamp,
        size: u64,
        payload: impl FnOnce() -> Box<dyn Encodable>,
    ) -> bool {
        if !self.admit(size) {
            return false;
        }
        let item = Item { channel, log_time, publish_time, size, payload: payload() };
        if self.tx.send(item).is_err() {
            self.stats.pending.fetch_sub(size, Ordering::AcqRel);
            self.stats.dropped.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        true
    }

    /// Records a fixed-size message; false when it was dropped.
    pub fn record<T: FixedFormat>(&self, log_time: Stamp, publish_time: Stamp, m: &T::Msg) -> bool {
        let channel = ChannelInfo {
            topic: T::NAME,
            schema_name: T::schema_name,
            schema: T::schema,
            writer: T::WRITER,
            depth: T::DEPTH,
        };
        let size = core::mem::size_of::<T::Msg>() as u64;
        self.submit(channel, log_time, publish_time, size, || Box::new(FixedItem::<T>(*m)))
    }

    /// Records a slice sample (copied); false when it was dropped.
    pub fn record_slice<T: SliceFormat>(
        &self,
        log_time: Stamp,
        publish_time: Stamp,
        meta: &T::Meta,
        data: &[T::Elem],
    ) -> bool {
        let channel = ChannelInfo {
            topic: T::NAME,
            schema_name: T::schema_name,
            schema: T::schema,
            writer: T::WRITER,
            depth: T::DEPTH,
        };
        let size = (core::mem::size_of::<T::Meta>() + core::mem::size_of_val(data)) as u64;
        self.submit(channel, log_time, publish_time, size, || Box::new(SliceItem::<T>(*meta, data.to_vec())))
    }

    /// Counts messages a subscriber missed before they reached the recorder.
    pub fn count_missed(&self, n: u64) {
        self.stats.dropped.fetch_add(n, Ordering::Relaxed);
    }

    /// The recorder's counters.
    pub fn stats(&self) -> &RecorderStats {
        &self.stats
    }
}

/// An MCAP recorder writing one file.
pub struct Recorder {
    sink: RecordSink,
    thread: JoinHandle<Result<(), BusError>>,
    path: PathBuf,
}

impl Recorder {
    /// Creates `path` and starts the writer thread.
    pub fn create(path: &Path, opts: RecorderOptions) -> Result<Self, BusError> {
        let log_err = |what: String| BusError::Log { path: path.display().to_string(), what };
        let file = File::create(path).map_err(|e| log_err(e.to_string()))?;
        let writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // mcap takes the level as u32 and hands it to zstd `as i32`: the two's complement
            // round trip carries negative (fast) levels through.
            .compression_level(opts.zstd_level as u32)
            .compression_threads(0)
            .chunk_size(Some(opts.chunk_size))
            .profile("")
            .library(concat!("robotx-bus ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|e| log_err(e.to_string()))?;
        let (tx, rx) = crossbeam_channel::unbounded();
        let stats = Arc::new(RecorderStats::default());
        let flush = opts.flush_interval;
        let (stats2, p2) = (stats.clone(), path.display().to_string());
        let thread = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || write_loop(writer, rx, &stats2, flush, &p2))
            .map_err(|e| log_err(e.to_string()))?;
        Ok(Self { sink: RecordSink { tx, stats, opts: Arc::new(opts) }, thread, path: path.to_path_buf() })
    }

    /// A handle to hand messages over.
    pub fn sink(&self) -> RecordSink {
        self.sink.clone()
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Stops accepting messages, writes everything pending and the summary, closes the file.
    /// Other clones of the sink must be dropped first, or their later messages are dropped.
    pub fn finish(self) -> Result<RecorderSummary, BusError> {
        let stats = self.sink.stats.clone();
        drop(self.sink);
        match self.thread.join() {
            Ok(r) => r?,
            Err(_) => {
                return Err(BusError::Log {
                    path: self.path.display().to_string(),
                    what: "writer thread panicked".into(),
                });
            }
        }
        Ok(stats.summary())
    }
}

fn write_loop(
    mut w: mcap::Writer<BufWriter<File>>,
    rx: Receiver<Item>,
    stats: &RecorderStats,
    flush_every: Option<Duration>,
    path: &str,
) -> Result<(), BusError> {
    let err = |e: mcap::McapError| BusError::Log { path: path.to_string(), what: e.to_string() };
    let mut channels: HashMap<&'static str, u16> = HashMap::new();
    let mut seq: HashMap<u16, u32> = HashMap::new();
    let mut buf = Vec::with_capacity(1 << 16);
    let mut last_flush = Instant::now();
    let mut dirty = false;
    loop {
        let next = match flush_every {
            Some(d) => rx.recv_timeout(d),
            None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
        };
        match next {
            Ok(item) => {
                stats.pending.fetch_sub(item.size, Ordering::AcqRel);
                buf.clear();
                if let Err(e) = item.payload.encode(&mut buf) {
                    stats.encode_errors.fetch_add(1, Ordering::Relaxed);
                    tracing::warn!(topic = item.channel.topic, error = %e, "not recorded");
                    continue;
                }
                let c = &item.channel;
                let channel_id = match channels.get(c.topic) {
                    Some(&id) => id,
                    None => {
                        let schema =
                            w.add_schema(&(c.schema_name)(), "jsonschema", (c.schema)().as_bytes()).map_err(err)?;
                        let meta = std::collections::BTreeMap::from([
                            ("writer".to_string(), c.writer.to_string()),
                            ("queue_depth".to_string(), c.depth.to_string()),
                        ]);
                        let id = w.add_channel(schema, c.topic, "json", &meta).map_err(err)?;
                        channels.insert(c.topic, id);
                        id
                    }
                };
                let s = seq.entry(channel_id).or_insert(0);
                let header = mcap::records::MessageHeader {
                    channel_id,
                    sequence: *s,
                    log_time: item.log_time.0.max(0) as u64,
                    publish_time: item.publish_time.0.max(0) as u64,
                };
                *s = s.wrapping_add(1);
                w.write_to_known_channel(&header, &buf).map_err(err)?;
                stats.written.fetch_add(1, Ordering::Relaxed);
                dirty = true;
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if dirty && flush_every.is_some_and(|d| last_flush.elapsed() >= d) {
            w.flush().map_err(err)?;
            last_flush = Instant::now();
            dirty = false;
        }
    }
    w.finish().map_err(err)?;
    Ok(())
}
