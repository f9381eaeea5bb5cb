//! Reading logs back: into memory, onto the bus at the recorded pace, or through nodes under
//! LockStep.

use super::codec::{FixedFormat, SliceFormat};
use super::recorder::RecordSink;
use crate::node::{Context, Node, Setup};
use crate::{Bus, BusError, LockStep, NodeError};
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use robotx_msgs::{SliceTopic, Stamp, Topic, for_each_topic, topic::*};
use std::collections::HashMap;
use std::path::Path;
use std::time::{Duration, Instant};

/// One logged message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMessage {
    /// Topic name.
    pub topic: String,
    /// When it was logged (the run's clock), ns.
    pub log_time: u64,
    /// When it was published (the publisher's clock), ns.
    pub publish_time: u64,
    /// The JSON encoding.
    pub data: Vec<u8>,
}

/// A log read into memory.
#[derive(Debug, Clone, Default)]
pub struct Log {
    /// Messages in file order.
    pub messages: Vec<LogMessage>,
    /// Schema name of each topic.
    pub schemas: HashMap<String, String>,
    /// Set when the file ended early (a recorder that was killed): what the reader hit.
    pub truncated: Option<String>,
}

impl Log {
    /// Reads a log. A file cut short (no summary, a partial chunk) yields every message of its
    /// complete chunks and says so in `truncated`; a file that is not MCAP at all is an error.
    pub fn read(path: &Path) -> Result<Self, BusError> {
        let bytes =
            std::fs::read(path).map_err(|e| BusError::Log { path: path.display().to_string(), what: e.to_string() })?;
        Self::from_bytes(&bytes).map_err(|what| BusError::Log { path: path.display().to_string(), what })
    }

    /// Parses a log from memory.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
            return Err("not an MCAP file (bad magic)".into());
        }
        let mut log = Log::default();
        // The sans-io reader with every chunk's CRC checked before any of its records is read,
        // and a limit on what a length may claim: it allocates what a record's length says, so
        // one flipped bit in a chunk would otherwise abort the process, or give wrong messages.
        let options = LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(MAX_RECORD);
        let mut reader = LinearReader::new_with_options(options);
        let (mut fed, mut schemas, mut channels) = (0usize, HashMap::new(), HashMap::new());
        loop {
            let want = match reader.next_event() {
                None => break,
                Some(Err(e)) => {
                    log.truncated = Some(e.to_string());
                    break;
                }
                Some(Ok(LinearReadEvent::ReadRequest(n))) => n,
                Some(Ok(LinearReadEvent::Record { data, opcode })) => {
                    match mcap::parse_record(opcode, data) {
                        Ok(Record::Schema { header, .. }) => {
                            schemas.insert(header.id, header.name);
                        }
                        Ok(Record::Channel(c)) => {
                            channels.insert(c.id, (c.topic, c.schema_id));
                        }
                        Ok(Record::Message { header, data }) => {
                            let Some((topic, schema)) = channels.get(&header.channel_id) else {
                                log.truncated =
                                    Some(format!("a message on channel {}, never defined", header.channel_id));
                                break;
                            };
                            if let Some(name) = schemas.get(schema) {
                                log.schemas.entry(topic.clone()).or_insert_with(|| name.clone());
                            }
                            log.messages.push(LogMessage {
                                topic: topic.clone(),
                                log_time: header.log_time,
                                publish_time: header.publish_time,
                                data: data.into_owned(),
                            });
                        }
                        // The summary after it repeats what was read.
                        Ok(Record::DataEnd(_)) => break,
                        // The format says to skip a record of a kind it does not know; robotx
                        // writes none, so one here is a damaged opcode, and what follows a
                        // skipped chunk would silently miss its messages.
                        Ok(Record::Unknown { opcode, .. }) => {
                            log.truncated = Some(format!("a record of unknown kind (opcode {opcode:#04x}): damaged"));
                            break;
                        }
                        Ok(_) => {}
                        Err(e) => {
                            log.truncated = Some(e.to_string());
                            break;
                        }
                    }
                    continue;
                }
            };
            let n = want.min(bytes.len() - fed);
            reader.insert(n).copy_from_slice(&bytes[fed..fed + n]);
            reader.notify_read(n);
            fed += n;
        }
        Ok(log)
    }

    /// Messages of one topic.
    pub fn topic<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a LogMessage> + 'a {
        self.messages.iter().filter(move |m| m.topic == name)
    }

    /// Decodes the messages of a fixed-size topic.
    pub fn decode<T: FixedFormat>(&self) -> Result<Vec<(u64, T::Msg)>, BusError> {
        self.topic(T::NAME).map(|m| T::decode(&m.data).map(|v| (m.log_time, v))).collect()
    }

    /// Decodes the samples of a slice topic.
    #[allow(clippy::type_complexity)]
    pub fn decode_slice<T: SliceFormat>(&self) -> Result<Vec<(u64, T::Meta, Vec<T::Elem>)>, BusError> {
        self.topic(T::NAME).map(|m| T::decode(&m.data).map(|(h, d)| (m.log_time, h, d))).collect()
    }
}

/// The longest record a log may claim, uncompressed (the recorder's chunks are 4 MiB plus at
/// most one message: a camera frame is 3.7 MB of JSON).
const MAX_RECORD: usize = 512 << 20;

/// True when `name` is a topic of the stack.
pub fn is_known_topic(name: &str) -> bool {
    robotx_msgs::topic::all_names().contains(&name)
}

/// Taps every topic of a LockStep run into a recorder (log time = simulated time).
pub fn record_lockstep(ls: &mut LockStep, sink: &RecordSink) -> Result<(), BusError> {
    record_lockstep_topics(ls, sink, None)
}

/// Taps the topics named in `only` (every topic when `None`) of a LockStep run into a recorder:
/// a log of the decisions without the camera's 2.7 MB frames, say.
pub fn record_lockstep_topics(ls: &mut LockStep, sink: &RecordSink, only: Option<&[String]>) -> Result<(), BusError> {
    let wanted = |name: &str| only.is_none_or(|o| o.iter().any(|t| t == name));
    macro_rules! tap {
        (fixed $t:ident) => {{
            if wanted(<$t as robotx_msgs::Topic>::NAME) {
                let s = sink.clone();
                ls.tap::<$t>(move |now, m| {
                    s.record::<$t>(now, now, m);
                })?;
            }
        }};
        (slice $t:ident) => {{
            if wanted(<$t as robotx_msgs::SliceTopic>::NAME) {
                let s = sink.clone();
                ls.tap_slice::<$t>(move |now, h, d| {
                    s.record_slice::<$t>(now, now, h, d);
                })?;
            }
        }};
    }
    for_each_topic!(tap);
    Ok(())
}

/// Subscribes to every topic on `bus` and records until `stop` is set; returns messages seen.
/// Log time is the wall clock at reception, publish time the publisher's stamp.
pub fn record_bus(bus: &Bus, sink: &RecordSink, stop: &std::sync::atomic::AtomicBool) -> Result<u64, BusError> {
    type Poll<'a> = Box<dyn FnMut() -> Result<usize, BusError> + 'a>;
    let mut polls: Vec<Poll<'_>> = Vec::new();
    macro_rules! sub {
        (fixed $t:ident) => {{
            let mut sub = bus.subscriber::<$t>()?;
            let s = sink.clone();
            let mut missed = 0;
            polls.push(Box::new(move || {
                let now = crate::wall_clock();
                let n = sub.drain_with_envelope(|e, m| {
                    s.record::<$t>(now, e.stamp, m);
                })?;
                let m = sub.missed();
                s.count_missed(m - missed);
                missed = m;
                Ok(n)
            }));
        }};
        (slice $t:ident) => {{
            let mut sub = bus.slice_subscriber::<$t>()?;
            let s = sink.clone();
            let mut missed = 0;
            polls.push(Box::new(move || {
                let now = crate::wall_clock();
                let n = sub.drain_with_envelope(|e, h, d| {
                    s.record_slice::<$t>(now, e.stamp, h, d);
                })?;
                let m = sub.missed();
                s.count_missed(m - missed);
                missed = m;
                Ok(n)
            }));
        }};
    }
    for_each_topic!(sub);
    tracing::info!(topics = polls.len(), "subscribed");
    let mut total = 0u64;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        let mut n = 0;
        for p in &mut polls {
            match p() {
                Ok(k) => n += k,
                Err(e) => tracing::warn!(error = %e, "recording a topic failed"),
            }
        }
        total += n as u64;
        if n == 0 {
            std::thread::sleep(Duration::from_micros(250));
        }
    }
    Ok(total)
}

/// How fast to replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// Keep the recorded spacing, scaled (1.0 = as recorded, 2.0 = twice as fast).
    Recorded(f64),
    /// As fast as possible.
    Fast,
}

type Publish<'a> = Box<dyn FnMut(Stamp, &[u8]) -> Result<(), BusError> + 'a>;

/// Republishes a log onto `bus`; returns (published, refused) counts. Unknown topics and
/// messages that do not decode are refused and counted, never fatal. Publishers are opened only
/// for the topics the log holds (and `only` keeps), so a short log starts at once.
pub fn replay_to_bus(bus: &Bus, log: &Log, pace: Pace, only: Option<&[String]>) -> Result<(u64, u64), BusError> {
    let wanted: std::collections::HashSet<&str> = log
        .messages
        .iter()
        .map(|m| m.topic.as_str())
        .filter(|t| only.is_none_or(|o| o.iter().any(|x| x == t)))
        .collect();
    let mut pubs: HashMap<&'static str, Publish<'_>> = HashMap::new();
    macro_rules! publ {
        (fixed $t:ident) => {{
            if wanted.contains(<$t as Topic>::NAME) {
                let mut p = bus.publisher::<$t>(true)?;
                pubs.insert(<$t as Topic>::NAME, Box::new(move |now, b| p.send(now, &<$t as FixedFormat>::decode(b)?)));
            }
        }};
        (slice $t:ident) => {{
            if wanted.contains(<$t as SliceTopic>::NAME) {
                let mut p = bus.slice_publisher::<$t>(true)?;
                let emit: Publish<'_> = Box::new(move |now, b| {
                    let (h, d) = <$t as SliceFormat>::decode(b)?;
                    p.send(now, &h, &d)
                });
                pubs.insert(<$t as SliceTopic>::NAME, emit);
            }
        }};
    }
    for_each_topic!(publ);
    let (mut ok, mut refused) = (0u64, 0u64);
    let t0 = Instant::now();
    let first = log.messages.first().map(|m| m.log_time).unwrap_or(0);
    for m in &log.messages {
        if only.is_some_and(|o| !o.contains(&m.topic)) {
            continue;
        }
        if let Pace::Recorded(rate) = pace {
            let due = Duration::from_secs_f64((m.log_time.saturating_sub(first)) as f64 * 1e-9 / rate.max(1e-6));
            let el = t0.elapsed();
            if due > el {
                std::thread::sleep(due - el);
            }
        }
        match pubs.get_mut(m.topic.as_str()) {
            Some(p) => match p(crate::wall_clock(), &m.data) {
                Ok(()) => ok += 1,
                Err(e) => {
                    refused += 1;
                    tracing::warn!(topic = %m.topic, error = %e, "not replayed");
                }
            },
            None => {
                refused += 1;
                tracing::warn!(topic = %m.topic, "unknown topic, not replayed");
            }
        }
    }
    Ok((ok, refused))
}

type Emit = Box<dyn FnMut(&mut Context<'_>, &[u8]) -> Result<(), BusError> + Send>;

/// A node that publishes a log's messages of chosen topics at their recorded log times, so a
/// LockStep run can feed recorded inputs through a node under test.
pub struct ReplayNode {
    name: String,
    topics: Vec<String>,
    messages: Vec<(Stamp, usize, Vec<u8>)>,
    emit: Vec<Emit>,
    next: usize,
    refused: u64,
}

impl ReplayNode {
    /// Replays the messages of `topics` from `log`.
    pub fn new(name: &str, log: &Log, topics: &[&str]) -> Result<Self, BusError> {
        for t in topics {
            if !is_known_topic(t) {
                return Err(BusError::Config(format!("replay: unknown topic {t:?}")));
            }
        }
        let messages = log
            .messages
            .iter()
            .filter_map(|m| {
                let i = topics.iter().position(|t| *t == m.topic)?;
                Some((Stamp(m.log_time as i64), i, m.data.clone()))
            })
            .collect();
        Ok(Self {
            name: name.to_string(),
            topics: topics.iter().map(|s| s.to_string()).collect(),
            messages,
            emit: Vec::new(),
            next: 0,
            refused: 0,
        })
    }

    /// Messages that failed to decode.
    pub fn refused(&self) -> u64 {
        self.refused
    }
}

impl Node for ReplayNode {
    fn name(&self) -> &str {
        &self.name
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        for name in &self.topics {
            let mut emit: Option<Emit> = None;
            macro_rules! out {
                (fixed $t:ident) => {
                    if name == <$t as Topic>::NAME {
                        let o = s.publish::<$t>()?;
                        emit = Some(Box::new(move |ctx, b| {
                            ctx.publish(&o, &<$t as FixedFormat>::decode(b)?);
                            Ok(())
                        }));
                    }
                };
                (slice $t:ident) => {
                    if name == <$t as SliceTopic>::NAME {
                        let o = s.publish_slice::<$t>()?;
                        emit = Some(Box::new(move |ctx, b| {
                            let (h, d) = <$t as SliceFormat>::decode(b)?;
                            ctx.publish_slice(&o, &h, &d);
                            Ok(())
                        }));
                    }
                };
            }
            for_each_topic!(out);
            self.emit.push(emit.ok_or_else(|| BusError::Config(format!("replay: unknown topic {name:?}")))?);
        }
        if let Some((t, _, _)) = self.messages.first() {
            s.first_tick(*t);
        }
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let now = ctx.now();
        while let Some((t, i, data)) = self.messages.get(self.next) {
            if *t > now {
                ctx.tick_at(*t);
                break;
            }
            if let Err(e) = (self.emit[*i])(ctx, data) {
                self.refused += 1;
                tracing::warn!(error = %e, "replay: message refused");
            }
            self.next += 1;
        }
        Ok(())
    }
}
