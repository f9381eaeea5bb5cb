//! The judges' side of RoboCommand, for the simulator's `--serve --robocommand` and the tests:
//! publishes the retained course, answers run declarations, and receives reports, checking
//! each vehicle's sequence and never counting a message of an old run in a new one.

use crate::convert;
use crate::proto::{self, rx_command, rx_report, rx_request};
use crate::session::{Handler, Session, SessionConfig, SessionStats};
use crate::topics;
use prost::Message;
use std::collections::{BTreeSet, HashMap};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant, SystemTime};

/// How the judges connect.
#[derive(Debug, Clone)]
pub struct JudgesConfig {
    /// Broker host.
    pub host: String,
    /// Broker port.
    pub port: u16,
    /// Fixed client id (a persistent session: reports sent while the judges were away wait).
    pub client_id: String,
}

impl JudgesConfig {
    /// The judges on `host:port`.
    pub fn new(host: impl Into<String>, port: u16) -> Self {
        Self { host: host.into(), port, client_id: "robocommand-judges".into() }
    }
}

/// A heartbeat as received.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceivedHeartbeat {
    /// The team.
    pub team: String,
    /// The vehicle.
    pub vehicle: String,
    /// Its seq.
    pub seq: u64,
    /// Its run.
    pub run_id: String,
    /// When the judges received it.
    pub received: Instant,
    /// The heartbeat.
    pub heartbeat: proto::Heartbeat,
}

/// A task report as received.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceivedTaskReport {
    /// The team.
    pub team: String,
    /// The vehicle.
    pub vehicle: String,
    /// Its seq.
    pub seq: u64,
    /// Its run.
    pub run_id: String,
    /// When the judges received it.
    pub received: Instant,
    /// The report.
    pub report: proto::TaskReport,
}

/// The judges' counters.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// Reports accepted (counted for the current run).
    pub accepted: u64,
    /// Reports whose seq was lower than an earlier one of the same vehicle and not seen before:
    /// the sender broke the strictly-increasing rule.
    pub seq_violations: u64,
    /// Reports with a seq already received (a re-send after a reconnection): dropped.
    pub duplicates: u64,
    /// Reports of a run other than the team's current one (or of none once a run started):
    /// never counted.
    pub other_run: u64,
    /// Messages refused: bad bytes, no body, a topic that does not match the ids inside.
    pub malformed: u64,
    /// Run declarations answered.
    pub declarations: u64,
}

/// What the judges have seen.
#[derive(Debug, Default, Clone)]
pub struct JudgesView {
    /// Every accepted heartbeat, in arrival order.
    pub heartbeats: Vec<ReceivedHeartbeat>,
    /// Every accepted task report, in arrival order.
    pub task_reports: Vec<ReceivedTaskReport>,
    /// Every seq received per (team, vehicle), accepted or not (duplicates once).
    pub seqs: HashMap<(String, String), BTreeSet<u64>>,
    /// The current run per team.
    pub current_run: HashMap<String, String>,
    /// Every RunStart sent, per team, in order.
    pub runs: HashMap<String, Vec<proto::RunStart>>,
    /// Counters.
    pub counts: Counts,
}

struct State {
    view: JudgesView,
    /// (team, declaration seq) -> run id: a declaration received again gets the same run.
    answered: HashMap<(String, u64), String>,
    next_run: u64,
    command_seq: u64,
}

fn lock(s: &Mutex<State>) -> MutexGuard<'_, State> {
    s.lock().unwrap_or_else(PoisonError::into_inner)
}

fn wall_now() -> proto::Timestamp {
    let d = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).unwrap_or_default();
    proto::Timestamp { seconds: d.as_secs() as i64, nanos: d.subsec_nanos() as i32 }
}

/// The judges: a running MQTT session. Dropping it disconnects.
pub struct Judges {
    // Declared before `session`'s users: the handler holds it too.
    state: Arc<Mutex<State>>,
    session: Arc<Session>,
}

impl Judges {
    /// Connects (and keeps reconnecting) and listens to every team's reports and requests.
    pub fn connect(cfg: JudgesConfig) -> std::io::Result<Judges> {
        let state = Arc::new(Mutex::new(State {
            view: JudgesView::default(),
            answered: HashMap::new(),
            next_run: 0,
            command_seq: 0,
        }));
        // The handler answers declarations on the session thread; it publishes through a
        // session it does not own yet, so it gets a channel the session's publisher drains.
        let (tx, rx) = crossbeam_channel::unbounded::<(String, Vec<u8>)>();
        let session = Arc::new(Session::start(
            SessionConfig {
                host: cfg.host,
                port: cfg.port,
                client_id: cfg.client_id,
                keep_alive: Duration::from_secs(5),
                reconnect_min: Duration::from_millis(100),
                reconnect_max: Duration::from_secs(2),
                outbox_cap: 100_000,
            },
            vec![topics::ALL_REPORTS.to_string(), topics::ALL_REQUESTS.to_string()],
            JudgesHandler { state: state.clone(), answers: tx },
        )?);
        // Forwards the handler's answers into the session (ends when the handler is dropped
        // with the session thread).
        let s = Arc::downgrade(&session);
        std::thread::Builder::new().name("judges-answers".into()).spawn(move || {
            for (topic, payload) in rx {
                match s.upgrade() {
                    Some(s) => s.publish(topic, payload, false),
                    None => break,
                }
            }
        })?;
        Ok(Judges { state, session })
    }

    /// Publishes the course, retained (stamped `sent_at` now when it has none).
    pub fn publish_course(&self, course: &proto::RxCourse) {
        let mut c = course.clone();
        c.sent_at.get_or_insert_with(wall_now);
        self.session.publish(topics::COURSE.to_string(), c.encode_to_vec(), true);
    }

    /// Sends a task command to `team`, tagged with its current run.
    pub fn send_task_command(&self, team: &str, cmd: proto::TaskCommand) {
        let mut st = lock(&self.state);
        st.command_seq += 1;
        let c = proto::RxCommand {
            body: Some(rx_command::Body::TaskCommand(cmd)),
            seq: st.command_seq,
            sent_at: Some(wall_now()),
            run_id: st.view.current_run.get(team).cloned().unwrap_or_default(),
        };
        self.session.publish(topics::command(team), c.encode_to_vec(), false);
    }

    /// A copy of what the judges have seen.
    pub fn view(&self) -> JudgesView {
        lock(&self.state).view.clone()
    }

    /// Waits until `f` holds on the view, or `timeout`; returns whether it held.
    pub fn wait_until(&self, timeout: Duration, mut f: impl FnMut(&JudgesView) -> bool) -> bool {
        let end = Instant::now() + timeout;
        loop {
            if f(&lock(&self.state).view) {
                return true;
            }
            if Instant::now() >= end {
                return false;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The session's counters.
    pub fn session_stats(&self) -> SessionStats {
        self.session.stats()
    }
}

struct JudgesHandler {
    state: Arc<Mutex<State>>,
    answers: crossbeam_channel::Sender<(String, Vec<u8>)>,
}

impl JudgesHandler {
    fn report(&mut self, team: &str, vehicle: &str, payload: &[u8]) -> Result<(), String> {
        let r: proto::RxReport = convert::decode("RxReport", payload).map_err(|e| e.to_string())?;
        if r.team_id != team || r.vehicle_id != vehicle {
            return Err(format!("ids {}/{} inside differ from the topic's {team}/{vehicle}", r.team_id, r.vehicle_id));
        }
        let body = r.body.ok_or("RxReport.body is missing")?;
        let mut st = lock(&self.state);
        let v = &mut st.view;
        let seen = v.seqs.entry((team.to_string(), vehicle.to_string())).or_default();
        if seen.contains(&r.seq) {
            v.counts.duplicates += 1;
            return Ok(());
        }
        if seen.last().is_some_and(|&last| r.seq < last) {
            v.counts.seq_violations += 1;
            tracing::warn!(team, vehicle, seq = r.seq, "sequence number went backwards");
        }
        seen.insert(r.seq);
        let current = v.current_run.get(team).map(String::as_str).unwrap_or("");
        if r.run_id != current {
            v.counts.other_run += 1;
            tracing::info!(team, vehicle, run = r.run_id, current, "report of another run not counted");
            return Ok(());
        }
        v.counts.accepted += 1;
        let received = Instant::now();
        match body {
            rx_report::Body::Heartbeat(heartbeat) => v.heartbeats.push(ReceivedHeartbeat {
                team: team.into(),
                vehicle: vehicle.into(),
                seq: r.seq,
                run_id: r.run_id,
                received,
                heartbeat,
            }),
            rx_report::Body::TaskReport(report) => v.task_reports.push(ReceivedTaskReport {
                team: team.into(),
                vehicle: vehicle.into(),
                seq: r.seq,
                run_id: r.run_id,
                received,
                report,
            }),
        }
        Ok(())
    }

    fn request(&mut self, team: &str, payload: &[u8]) -> Result<(), String> {
        let r: proto::RxRequest = convert::decode("RxRequest", payload).map_err(|e| e.to_string())?;
        let rx_request::Body::RunDeclaration(d) = r.body.ok_or("RxRequest.body is missing")?;
        let mut st = lock(&self.state);
        let key = (team.to_string(), d.declaration_seq);
        let run_id = match st.answered.get(&key) {
            Some(id) => id.clone(),
            None => {
                st.next_run += 1;
                let id = format!("{team}-run-{}", st.next_run);
                st.answered.insert(key, id.clone());
                st.view.current_run.insert(team.to_string(), id.clone());
                st.view.counts.declarations += 1;
                let rs = proto::RunStart { declaration_seq: d.declaration_seq, run_id: id.clone() };
                st.view.runs.entry(team.to_string()).or_default().push(rs);
                tracing::info!(team, run_id = id, declaration = d.declaration_seq, "run declared and started");
                id
            }
        };
        st.command_seq += 1;
        let c = proto::RxCommand {
            body: Some(rx_command::Body::RunStart(proto::RunStart {
                declaration_seq: d.declaration_seq,
                run_id: run_id.clone(),
            })),
            seq: st.command_seq,
            sent_at: Some(wall_now()),
            run_id,
        };
        let _ = self.answers.send((topics::command(team), c.encode_to_vec()));
        Ok(())
    }
}

impl Handler for JudgesHandler {
    fn message(&mut self, topic: &str, payload: &[u8]) {
        let r = if let Some((team, vehicle)) = topics::parse_report(topic) {
            self.report(team, vehicle, payload)
        } else if let Some(team) = topics::parse_request(topic) {
            self.request(team, payload)
        } else {
            Err("not a RoboCommand topic".into())
        };
        if let Err(reason) = r {
            tracing::warn!(topic, reason, "message refused");
            lock(&self.state).view.counts.malformed += 1;
        }
    }
}
