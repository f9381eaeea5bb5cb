//! The team's side of RoboCommand: one MQTT session for the operator station, the course and
//! commands in, reports and requests out, per-vehicle sequence numbers and the 2 Hz heartbeat.

use crate::convert::{self, ConvertError};
use crate::pacer::Pacer;
use crate::proto::{self, rx_command, rx_report, rx_request};
use crate::session::{Handler, Session, SessionConfig, SessionStats};
use crate::status::VehicleStatus;
use crate::topics;
use crossbeam_channel::{Receiver, Sender};
use prost::Message;
use robotx_msgs::Briefing;
use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

/// How the team connects.
#[derive(Debug, Clone)]
pub struct LinkConfig {
    /// Broker host.
    pub host: String,
    /// Broker port (1883 on the course).
    pub port: u16,
    /// The team id, the `<team>` of every topic.
    pub team: String,
    /// The MQTT client id, fixed so the broker keeps the session (default `robotx-<team>`).
    pub client_id: String,
    /// Heartbeat period (the judges want 2 Hz: 500 ms).
    pub heartbeat_period: Duration,
    /// MQTT keep-alive.
    pub keep_alive: Duration,
    /// First reconnection delay (doubling after each failure).
    pub reconnect_min: Duration,
    /// Longest reconnection delay.
    pub reconnect_max: Duration,
    /// Most unacknowledged messages kept (an hour of 2 Hz heartbeats for a few vehicles).
    pub outbox_cap: usize,
}

impl LinkConfig {
    /// The defaults for `team` on `host:port`.
    pub fn new(host: impl Into<String>, port: u16, team: impl Into<String>) -> Self {
        let team = team.into();
        Self {
            host: host.into(),
            port,
            client_id: format!("robotx-{team}"),
            team,
            heartbeat_period: Duration::from_millis(500),
            keep_alive: Duration::from_secs(5),
            reconnect_min: Duration::from_millis(100),
            reconnect_max: Duration::from_secs(2),
            outbox_cap: 50_000,
        }
    }
}

/// Why the link could not start.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// A topic level (team or vehicle id) that MQTT cannot carry.
    #[error("{what} {value:?} is not a valid MQTT topic level (empty, or has '/', '+' or '#')")]
    BadId {
        /// Which id.
        what: &'static str,
        /// Its value.
        value: String,
    },
    /// The heartbeat period is zero.
    #[error("heartbeat period must be positive")]
    ZeroPeriod,
    /// A thread could not be started.
    #[error("starting the link's threads: {0}")]
    Spawn(#[from] std::io::Error),
}

/// What the judges sent, for the stack.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkEvent {
    /// The course (on every connection: it is retained), with the briefing it announces.
    Course {
        /// As received.
        course: proto::RxCourse,
        /// Converted.
        briefing: Box<Briefing>,
    },
    /// The judges started the run we declared.
    RunStarted(proto::RunStart),
    /// A task command of the current run.
    TaskCommand(proto::TaskCommand),
}

/// The link's counters.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct LinkStats {
    /// The MQTT session's.
    pub session: SessionStats,
    /// Course messages refused (bad bytes or a course the briefing cannot hold).
    pub malformed_course: u64,
    /// Command messages refused (bad bytes, no body, unknown values).
    pub malformed_command: u64,
    /// Commands of another declaration or run, and repeated RunStarts, ignored.
    pub stale_commands: u64,
    /// Heartbeats made.
    pub heartbeats: u64,
    /// Task reports made.
    pub task_reports: u64,
}

#[derive(Default)]
struct State {
    /// Last seq per vehicle.
    seqs: HashMap<String, u64>,
    /// Last request seq.
    request_seq: u64,
    /// The declaration awaiting (or answered by) a RunStart.
    declaration: Option<u64>,
    /// The current run ("" before any).
    run_id: String,
    /// Vehicles with a status: they get heartbeats.
    vehicles: BTreeMap<String, VehicleStatus>,
    counts: LinkStats,
}

struct Shared {
    team: String,
    state: Mutex<State>,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The wall clock as a protobuf timestamp: the judges compare `sent_at` with their own clocks.
/// (The link is not a node: its clock is the real one.)
fn wall_now() -> proto::Timestamp {
    let d = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).unwrap_or_default();
    proto::Timestamp { seconds: d.as_secs() as i64, nanos: d.subsec_nanos() as i32 }
}

/// A cloneable handle on a running [`Link`]: what the shore-link node and the operator use.
/// Clones share one event queue (each event goes to one of them).
#[derive(Clone)]
pub struct LinkHandle {
    shared: Arc<Shared>,
    session: Arc<Session>,
    events: Receiver<LinkEvent>,
}

impl LinkHandle {
    /// Sends a report body for `vehicle` with the vehicle's next seq. The seq is taken and the
    /// report queued under one lock, so seqs enter the outbox in order whichever thread sends.
    pub fn send_report(&self, vehicle: &str, body: rx_report::Body) -> u64 {
        send_report(&self.shared, &self.session, vehicle, body)
    }

    /// Forwards one of our task reports; refuses one that does not convert.
    pub fn report_task(&self, vehicle: &str, r: &robotx_msgs::TaskReport) -> Result<u64, ConvertError> {
        let body = convert::task_report_to_proto(r)?;
        self.shared.lock().counts.task_reports += 1;
        Ok(self.send_report(vehicle, rx_report::Body::TaskReport(body)))
    }

    /// The state `vehicle`'s heartbeats report from now on (a vehicle gets heartbeats once it
    /// has a status).
    pub fn set_status(&self, vehicle: &str, status: VehicleStatus) {
        self.shared.lock().vehicles.insert(vehicle.to_string(), status);
    }

    /// Declares a run; returns the declaration's seq, which the judges' `RunStart` must carry.
    pub fn declare_run(&self, vehicles: Vec<proto::DeclaredVehicle>, task_tiers: Vec<proto::TaskTier>) -> u64 {
        let mut st = self.shared.lock();
        st.request_seq += 1;
        let seq = st.request_seq;
        st.declaration = Some(seq);
        let req = proto::RxRequest {
            seq,
            body: Some(rx_request::Body::RunDeclaration(proto::RunDeclaration {
                declaration_seq: seq,
                vehicles,
                task_tiers,
            })),
            sent_at: Some(wall_now()),
        };
        self.session.publish(topics::request(&self.shared.team), req.encode_to_vec(), false);
        seq
    }

    /// The current run's id (`None` before a `RunStart`).
    pub fn run_id(&self) -> Option<String> {
        Some(self.shared.lock().run_id.clone()).filter(|r| !r.is_empty())
    }

    /// What the judges sent, in arrival order.
    pub fn events(&self) -> &Receiver<LinkEvent> {
        &self.events
    }

    /// The counters now.
    pub fn stats(&self) -> LinkStats {
        let mut s = self.shared.lock().counts;
        s.session = self.session.stats();
        s
    }
}

fn send_report(shared: &Shared, session: &Session, vehicle: &str, body: rx_report::Body) -> u64 {
    let mut st = shared.lock();
    let seq = st.seqs.entry(vehicle.to_string()).or_insert(0);
    *seq += 1;
    let seq = *seq;
    let r = proto::RxReport {
        team_id: shared.team.clone(),
        vehicle_id: vehicle.to_string(),
        seq,
        sent_at: Some(wall_now()),
        body: Some(body),
        run_id: st.run_id.clone(),
    };
    session.publish(topics::report(&shared.team, vehicle), r.encode_to_vec(), false);
    drop(st);
    seq
}

/// The team's RoboCommand link: a running MQTT session and the heartbeat timer. Dropping it
/// stops both (unacknowledged reports are lost with the process).
pub struct Link {
    handle: LinkHandle,
    stop: Arc<AtomicBool>,
    heartbeat: Option<JoinHandle<()>>,
}

impl Link {
    /// Starts the link: connects (and keeps reconnecting) to `cfg.host:cfg.port`, subscribes
    /// to the course and the team's commands, and sends a heartbeat every `heartbeat_period`
    /// for each vehicle given a status with [`LinkHandle::set_status`].
    pub fn connect(cfg: LinkConfig) -> Result<Link, LinkError> {
        if !topics::valid_level(&cfg.team) {
            return Err(LinkError::BadId { what: "team id", value: cfg.team });
        }
        if cfg.heartbeat_period.is_zero() {
            return Err(LinkError::ZeroPeriod);
        }
        let shared = Arc::new(Shared { team: cfg.team.clone(), state: Mutex::new(State::default()) });
        let (tx, events) = crossbeam_channel::unbounded();
        let handler = LinkHandler { shared: shared.clone(), events: tx, team: cfg.team.clone() };
        let session = Arc::new(Session::start(
            SessionConfig {
                host: cfg.host.clone(),
                port: cfg.port,
                client_id: cfg.client_id.clone(),
                keep_alive: cfg.keep_alive,
                reconnect_min: cfg.reconnect_min,
                reconnect_max: cfg.reconnect_max,
                outbox_cap: cfg.outbox_cap,
            },
            vec![topics::COURSE.to_string(), topics::command(&cfg.team)],
            handler,
        )?);
        let handle = LinkHandle { shared, session, events };
        let stop = Arc::new(AtomicBool::new(false));
        let (h, s) = (handle.clone(), stop.clone());
        let period = cfg.heartbeat_period;
        let heartbeat = std::thread::Builder::new()
            .name("robocommand-heartbeat".into())
            .spawn(move || heartbeat_loop(&h, &s, period))?;
        Ok(Link { handle, stop, heartbeat: Some(heartbeat) })
    }

    /// A handle for the node and the operator.
    pub fn handle(&self) -> LinkHandle {
        self.handle.clone()
    }
}

impl std::ops::Deref for Link {
    type Target = LinkHandle;
    fn deref(&self) -> &LinkHandle {
        &self.handle
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.heartbeat.take() {
            let _ = t.join();
        }
    }
}

/// The real link's heartbeat timer: a [`Pacer`] on an `Instant`.
fn heartbeat_loop(h: &LinkHandle, stop: &AtomicBool, period: Duration) {
    let start = Instant::now();
    let mut pacer = Pacer::new(period);
    while !stop.load(Ordering::Relaxed) {
        let now = start.elapsed();
        if pacer.due(now) {
            let vehicles: Vec<_> = h.shared.lock().vehicles.iter().map(|(v, s)| (v.clone(), *s)).collect();
            for (v, s) in vehicles {
                match s.heartbeat() {
                    Ok(hb) => {
                        h.send_report(&v, rx_report::Body::Heartbeat(hb));
                        h.shared.lock().counts.heartbeats += 1;
                    }
                    Err(e) => {
                        tracing::warn!(vehicle = v, error = %e, "no heartbeat: the vehicle's state does not convert")
                    }
                }
            }
        }
        let next = pacer.next_due().unwrap_or(now + period);
        // Short sleeps so a drop is prompt.
        std::thread::sleep(next.saturating_sub(start.elapsed()).min(Duration::from_millis(50)));
    }
}

struct LinkHandler {
    shared: Arc<Shared>,
    events: Sender<LinkEvent>,
    team: String,
}

impl LinkHandler {
    fn course(&mut self, payload: &[u8]) -> Result<LinkEvent, ConvertError> {
        let course: proto::RxCourse = convert::decode("RxCourse", payload)?;
        let briefing = Box::new(convert::briefing_from_course(&course)?);
        Ok(LinkEvent::Course { course, briefing })
    }

    /// `Ok(None)`: a command for another declaration or run, ignored.
    fn command(&mut self, payload: &[u8]) -> Result<Option<LinkEvent>, ConvertError> {
        let cmd: proto::RxCommand = convert::decode("RxCommand", payload)?;
        let mut st = self.shared.lock();
        match cmd.body.ok_or(ConvertError::Missing { field: "RxCommand.body" })? {
            rx_command::Body::RunStart(rs) => {
                if rs.run_id.is_empty() {
                    return Err(ConvertError::Missing { field: "RunStart.run_id" });
                }
                if st.declaration != Some(rs.declaration_seq) {
                    return Ok(None);
                }
                if st.run_id == rs.run_id {
                    // The same RunStart again (a redelivery after a reconnection).
                    return Ok(None);
                }
                st.run_id = rs.run_id.clone();
                tracing::info!(team = self.team, run_id = rs.run_id, declaration = rs.declaration_seq, "run started");
                Ok(Some(LinkEvent::RunStarted(rs)))
            }
            rx_command::Body::TaskCommand(tc) => {
                convert::task_from_proto("TaskCommand.task", tc.task)?;
                if proto::TaskAction::try_from(tc.action).is_err() {
                    return Err(ConvertError::UnknownEnum {
                        field: "TaskCommand.action".into(),
                        kind: "TaskAction",
                        value: tc.action,
                    });
                }
                if cmd.run_id != st.run_id || st.run_id.is_empty() {
                    return Ok(None);
                }
                Ok(Some(LinkEvent::TaskCommand(tc)))
            }
        }
    }
}

impl Handler for LinkHandler {
    fn message(&mut self, topic: &str, payload: &[u8]) {
        if topic == topics::COURSE {
            match self.course(payload) {
                Ok(ev) => {
                    let _ = self.events.send(ev);
                }
                Err(e) => {
                    tracing::warn!(topic, error = %e, "course message refused");
                    self.shared.lock().counts.malformed_course += 1;
                }
            }
        } else {
            match self.command(payload) {
                Ok(Some(ev)) => {
                    let _ = self.events.send(ev);
                }
                Ok(None) => {
                    tracing::info!(topic, "command of another declaration or run ignored");
                    self.shared.lock().counts.stale_commands += 1;
                }
                Err(e) => {
                    tracing::warn!(topic, error = %e, "command refused");
                    self.shared.lock().counts.malformed_command += 1;
                }
            }
        }
    }
}
