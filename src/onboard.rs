//! `robotx run`: the onboard stack under the Realtime executor over iceoryx2, its sensors from
//! the drivers or from `robotx sim --serve` in another process.
//!
//! The stack is built from the judges' announcement, so the run first waits for
//! `mission/briefing`. When `system/clock` says the clock is simulated, the executor follows it
//! ([`RunClock`]): a simulator served at a multiple of real time drives the stack at that
//! multiple, and every stamp on the bus is on the simulator's clock. With no simulated clock
//! (the boat), the executor runs on the wall clock.

use crate::stack::{self, StackConfig};
use anyhow::{Context as _, Result, bail};
use robotx_bus::{Bus, BusConfig, ExecConfig, Realtime, RunClock};
use robotx_msgs::{Briefing, ClockTick, NodeHealth, topic};
use robotx_robocommand::proto::VehicleType;
use robotx_robocommand::{Link, LinkConfig, LinkEvent, ShoreLinkNode};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What an onboard run needs.
#[derive(Clone, Debug)]
pub struct OnboardOptions {
    /// The run's bus.
    pub bus: BusConfig,
    /// Per-node executor settings.
    pub exec: ExecConfig,
    /// The stack's configuration.
    pub stack: StackConfig,
    /// Seconds to wait for the judges' briefing.
    pub wait_s: f64,
    /// Stop after this many seconds of the run's clock (`None`: until stopped).
    pub duration_s: Option<f64>,
    /// Seconds between health summaries.
    pub summary_every_s: f64,
    /// The judges' RoboCommand link (`None`: the briefing comes on the bus, as a simulator
    /// serves it).
    pub robocommand: Option<RoboCommand>,
    /// The boat's devices, whose drivers run with the stack (`None`: the sensors come from a
    /// simulator on the bus).
    pub boat: Option<robotx_drivers::boat::BoatConfig>,
    /// The shore console's link (`None`: no console; the OCU and RoboCommand only).
    pub shore_link: Option<robotx_link::config::LinkConfig>,
}

/// Where and who to be on RoboCommand.
#[derive(Clone, Debug)]
pub struct RoboCommand {
    /// The broker's host.
    pub host: String,
    /// Its port.
    pub port: u16,
    /// The team's id.
    pub team: String,
    /// This vehicle's id.
    pub vehicle: String,
}

/// The newest health of every node, as `system/health` carries it.
#[derive(Clone, Debug, Default)]
pub struct HealthBoard {
    /// By node name.
    pub nodes: BTreeMap<String, NodeHealth>,
}

impl HealthBoard {
    /// Takes in one report.
    pub fn update(&mut self, h: &NodeHealth) {
        self.nodes.insert(h.node.as_str().to_owned(), *h);
    }

    /// One line per node: ticks, misses, timeouts, errors, drops, tick times (p50, p99, max);
    /// then the scan-to-thrust age (p50, p99, max) the e-stop chain measures.
    pub fn table(&self) -> String {
        let ms = |ns: u64| ns as f64 * 1e-6;
        let mut s = format!(
            "{:<16} {:>8} {:>7} {:>8} {:>6} {:>7} {:>9} {:>9} {:>9}\n",
            "node", "ticks", "missed", "timeouts", "errors", "dropped", "tick p50", "p99", "max"
        );
        for (n, h) in &self.nodes {
            s += &format!(
                "{n:<16} {:>8} {:>7} {:>8} {:>6} {:>7} {:>7.2}ms {:>7.2}ms {:>7.2}ms\n",
                h.ticks,
                h.deadline_misses,
                h.input_timeouts,
                h.errors,
                h.dropped,
                ms(h.tick_p50_ns),
                ms(h.tick_p99_ns),
                ms(h.max_tick_ns)
            );
        }
        if let Some(h) = self.scan_to_thrust() {
            s += &format!(
                "scan-to-thrust: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms over {} scans\n",
                ms(h.age_p50_ns),
                ms(h.age_p99_ns),
                ms(h.age_max_ns),
                h.ages
            );
        }
        s
    }

    /// The e-stop chain's report, when it has measured scan-to-thrust ages.
    pub fn scan_to_thrust(&self) -> Option<&NodeHealth> {
        self.nodes.get("estop_chain").filter(|h| h.ages > 0)
    }
}

/// How an onboard run ended.
#[derive(Clone, Debug)]
pub struct OnboardReport {
    /// The course the judges announced.
    pub course: String,
    /// True when the executor followed a simulator's clock.
    pub simulated_clock: bool,
    /// Seconds run on the run's clock.
    pub run_s: f64,
    /// Every node's last health.
    pub health: HealthBoard,
}

/// Waits up to `wait` for the judges' briefing on the bus.
fn wait_for_briefing(bus: &Bus, wait: Duration, stop: &AtomicBool) -> Result<Briefing> {
    let mut briefs = bus.subscriber::<topic::Briefing>()?;
    let t0 = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        let mut brief = None;
        briefs.drain(|b| brief = Some(*b))?;
        if let Some(b) = brief {
            return Ok(b);
        }
        if t0.elapsed() > wait {
            bail!(
                "no briefing on {} within {:.0} s: are the judges (or robotx sim --serve) up, on this bus prefix?",
                <topic::Briefing as robotx_msgs::Topic>::NAME,
                wait.as_secs_f64()
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    bail!("stopped while waiting for the briefing")
}

/// The simulator's clock, if one is announced on the bus: a simulator publishes
/// `system/clock` every 10 ms, so half a second without one means the boat's wall clock.
fn wait_for_clock(clocks: &mut robotx_bus::Subscriber<topic::Clock>) -> Result<Option<ClockTick>> {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(500) {
        let mut clock = None;
        clocks.drain(|c| clock = Some(*c))?;
        if let Some(c) = clock {
            return Ok(c.simulated.then_some(c));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(None)
}

/// Joins RoboCommand: the course, then a run declared and started (the boat holds, motors
/// off, until the judges start it).
fn join_robocommand(rc: &RoboCommand, wait: Duration, stop: &AtomicBool) -> Result<(Briefing, Link)> {
    use robotx_robocommand::proto;
    let link = Link::connect(LinkConfig::new(rc.host.clone(), rc.port, rc.team.clone()))
        .with_context(|| format!("connecting to RoboCommand at {}:{}", rc.host, rc.port))?;
    tracing::info!(broker = %format!("{}:{}", rc.host, rc.port), team = rc.team, "waiting for the judges' course");
    let t0 = Instant::now();
    let left = |what: &str| -> Result<Duration> {
        if stop.load(Ordering::Relaxed) {
            bail!("stopped while waiting for {what}");
        }
        wait.checked_sub(t0.elapsed())
            .filter(|d| !d.is_zero())
            .with_context(|| format!("no {what} from RoboCommand within {:.0} s", wait.as_secs_f64()))
    };
    let brief = loop {
        match link.events().recv_timeout(left("course")?.min(Duration::from_millis(100))) {
            Ok(LinkEvent::Course { briefing, .. }) => break *briefing,
            Ok(_) | Err(crossbeam_channel::RecvTimeoutError::Timeout) => {}
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => bail!("the RoboCommand link closed"),
        }
    };
    let vehicle =
        proto::DeclaredVehicle { vehicle_id: rc.vehicle.clone(), vehicle_type: proto::VehicleType::Usv as i32 };
    let tiers = brief
        .tasks
        .iter()
        .map(|t| proto::TaskTier { task: robotx_robocommand::convert::task_to_proto(t.task) as i32, tier: 1 })
        .collect();
    let seq = link.declare_run(vec![vehicle], tiers);
    tracing::info!(
        course = brief.course.as_str(),
        declaration = seq,
        "run declared; holding until the judges start it"
    );
    loop {
        match link.events().recv_timeout(left("run start")?.min(Duration::from_millis(100))) {
            Ok(LinkEvent::RunStarted(r)) if r.declaration_seq == seq => {
                tracing::info!(run = r.run_id, "run started");
                break;
            }
            Ok(_) | Err(crossbeam_channel::RecvTimeoutError::Timeout) => {}
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => bail!("the RoboCommand link closed"),
        }
    }
    Ok((brief, link))
}

/// Keeps `clock` anchored to the simulator's `system/clock` until `stop`.
fn follow_clock(cfg: BusConfig, clock: RunClock, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let sub = Bus::new(&cfg, "clock_follower").and_then(|b| Ok((b.subscriber::<topic::Clock>()?, b)));
        let (mut sub, _bus) = match sub {
            Ok(s) => s,
            Err(e) => {
                tracing::error!(error = %e, "cannot follow the simulator's clock; it free-runs at its rate");
                return;
            }
        };
        while !stop.load(Ordering::Relaxed) {
            let mut last = None;
            if sub.drain(|c| last = Some(c.stamp)).is_ok()
                && let Some(t) = last
            {
                clock.sync(t);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    })
}

/// Runs the stack until `stop` is set or the duration is up; `summary` gets the health board
/// every `summary_every_s`.
pub fn run_onboard(
    o: &OnboardOptions,
    stop: &AtomicBool,
    mut summary: impl FnMut(f64, &HealthBoard),
) -> Result<OnboardReport> {
    if !(o.wait_s.is_finite() && o.wait_s > 0.0) {
        bail!("the wait for the briefing must be a positive number of seconds, got {}", o.wait_s);
    }
    if let Some(cam) = o.boat.as_ref().and_then(|b| b.camera.as_ref()) {
        // Vision back-projects with the calibration: a camera of another size is a wrong file.
        let c = o.stack.calib.camera(&cam.name).with_context(|| format!("the boat's camera {:?}", cam.name))?;
        if (c.width, c.height) != (cam.width, cam.height) {
            bail!(
                "the boat's camera {:?} is {}x{}, its calibration {}x{}",
                cam.name,
                cam.width,
                cam.height,
                c.width,
                c.height
            );
        }
    }
    let bus = Bus::new(&o.bus, "robotx_run").context("joining the bus")?;
    let mut clocks = bus.subscriber::<topic::Clock>()?;
    let wait = Duration::from_secs_f64(o.wait_s);
    let (brief, link) = match &o.robocommand {
        Some(rc) => {
            let (b, l) = join_robocommand(rc, wait, stop)?;
            (b, Some(l))
        }
        None => {
            tracing::info!(prefix = %o.bus.prefix, "waiting for the judges' briefing on the bus");
            (wait_for_briefing(&bus, wait, stop)?, None)
        }
    };
    let sim_clock = wait_for_clock(&mut clocks)?;
    let clock = match sim_clock {
        Some(c) => match RunClock::follow(c.stamp, c.rate as f64) {
            Some(clock) => clock,
            None => bail!("the simulator announces a clock rate of {} (must be within 0.01..=100)", c.rate),
        },
        None => RunClock::wall(),
    };
    tracing::info!(
        course = brief.course.as_str(),
        clock = if clock.is_wall() { "wall".to_owned() } else { format!("simulated, {}x", clock.rate()) },
        "briefing received; starting the stack"
    );
    let follower_stop = Arc::new(AtomicBool::new(false));
    let follower = (!clock.is_wall()).then(|| follow_clock(o.bus.clone(), clock.clone(), follower_stop.clone()));
    let mut rt = Realtime::new(o.bus.clone(), o.exec.clone()).with_clock(clock.clone());
    // Restartable: a node whose tick panics comes back fresh (the supervisor's policy).
    for f in stack::factories(&brief, &o.stack)? {
        rt.add_restartable(f)?;
    }
    if let Some(b) = &o.boat {
        for n in robotx_drivers::boat::nodes(b, &clock)? {
            rt.add_boxed(n);
        }
        tracing::info!(boat = b.name.as_str(), "the boat's drivers started");
    }
    let shore_end = match &o.shore_link {
        Some(c) => {
            let (end, node) = robotx_link::boat::BoatEnd::start(c, &o.bus).context("the shore link")?;
            rt.add(node);
            Some(end)
        }
        None => None,
    };
    if let (Some(l), Some(rc)) = (&link, &o.robocommand) {
        rt.add(ShoreLinkNode::new(l.handle(), rc.vehicle.clone(), VehicleType::Usv).with_briefing(brief));
    }
    let mut health = bus.subscriber::<topic::Health>()?;
    let handle = rt.start()?;
    let start = clock.now();
    let mut board = HealthBoard::default();
    let mut next_summary = o.summary_every_s;
    let elapsed = |c: &RunClock| (c.now().0 - start.0) as f64 * 1e-9;
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
        let _ = health.drain(|h| board.update(h));
        let t = elapsed(&clock);
        if o.summary_every_s > 0.0 && t >= next_summary {
            next_summary += o.summary_every_s;
            summary(t, &board);
        }
        if o.duration_s.is_some_and(|d| t >= d) {
            break;
        }
    }
    let run_s = elapsed(&clock);
    let stats = handle.stop();
    drop(shore_end);
    follower_stop.store(true, Ordering::Relaxed);
    if let Some(f) = follower {
        let _ = f.join();
    }
    let _ = health.drain(|h| board.update(h));
    if let Some(l) = &link {
        let s = l.stats();
        tracing::info!(stats = ?s, "RoboCommand link");
    }
    drop(link);
    for (name, s) in stats {
        tracing::debug!(node = %name, ticks = s.ticks, errors = s.errors, "node stopped");
    }
    Ok(OnboardReport {
        course: brief.course.as_str().to_owned(),
        simulated_clock: !clock.is_wall(),
        run_s,
        health: board,
    })
}
