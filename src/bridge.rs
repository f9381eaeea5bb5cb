//! The simulator's side of a two-process run: a LockStep node that hands the drivers' topics
//! the simulator publishes to iceoryx2, and brings back what the stack in the other process
//! sends the boat and the judges (`control/thrust`, `mission/report`, `mission/status`).
//!
//! iceoryx2's ports are bound to their thread and LockStep nodes must be `Send`, so the shared
//! memory lives on a thread of its own: the node passes samples to it over channels (a copy of
//! each frame, a few MB/s at the simulator's rates) and takes the stack's messages back on each
//! tick. The clock goes out too: `system/clock` every tick, the simulator's stamp and its rate,
//! which the stack's executor follows ([`robotx_bus::RunClock`]).
//!
//! Only the drivers' topics and the judges' announcement cross: no `sim/*` topic leaves the
//! simulator's process, so the stack could not read the truth even if it tried.

use anyhow::{Context as _, Result, anyhow};
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TrySendError};
use robotx_bus::{Bus, BusConfig, BusError, Context, Input, Node, NodeError, Output, Setup, SliceInput, Trigger};
use robotx_msgs::{
    Briefing, CameraFrameMeta, ClockTick, GpsFix, Heading, HydrophoneBlockMeta, LidarPoint, LidarScanMeta, Stamp,
    TaskReport, TaskStatus, ThrustCommand, topic,
};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// A sample on its way to the stack, with the stamp it was published at.
enum Down {
    Fix(Stamp, GpsFix),
    Heading(Stamp, Heading),
    Lidar(Stamp, LidarScanMeta, Vec<LidarPoint>),
    Camera(Stamp, CameraFrameMeta, Vec<u8>),
    Hydrophones(Stamp, HydrophoneBlockMeta, Vec<i16>),
    Briefing(Stamp, Box<Briefing>),
    Clock(ClockTick),
}

/// A message from the stack for the simulator and the judges.
enum Up {
    Thrust(ThrustCommand),
    Report(TaskReport),
    Status(TaskStatus),
}

/// Samples in flight to the bus thread at most: a stalled bus thread costs the newest
/// samples (counted), never the simulator's memory.
const QUEUE: usize = 256;

/// What the bridge counted.
#[derive(Debug, Default)]
pub struct BridgeStats {
    /// Samples handed to iceoryx2.
    pub sent: AtomicU64,
    /// Samples dropped: the queue to the bus thread was full, or iceoryx2 refused them.
    pub dropped: AtomicU64,
    /// Thrust commands received from the stack.
    pub thrust: AtomicU64,
    /// Reports and status messages received from the stack.
    pub mission: AtomicU64,
}

#[derive(Clone, Copy)]
struct Ports {
    fix: Input<topic::Fix>,
    heading: Input<topic::Heading>,
    lidar: SliceInput<topic::LidarScan>,
    camera: SliceInput<topic::CameraFrame>,
    hydrophones: SliceInput<topic::Hydrophones>,
    briefing: Option<Input<topic::Briefing>>,
    thrust: Output<topic::Thrust>,
    report: Output<topic::TaskReport>,
    status: Output<topic::TaskStatus>,
}

/// The LockStep node of the bridge (add it after the simulator, so each tick passes on what the
/// simulator has just published).
pub struct BridgeNode {
    down: Option<Sender<Down>>,
    up: Receiver<Up>,
    thread: Option<JoinHandle<()>>,
    stats: Arc<BridgeStats>,
    ports: Option<Ports>,
    rate: f32,
    forward_briefing: bool,
    period: Duration,
    inject: Sender<Up>,
}

/// Hands the simulator's judge the task reports that reached the judges another way (over
/// RoboCommand), as if they had come on `mission/report`.
#[derive(Clone)]
pub struct ReportInjector(Sender<Up>);

impl ReportInjector {
    /// Queues `r` for the judge's next tick; false when the run is over.
    pub fn report(&self, r: TaskReport) -> bool {
        self.0.send(Up::Report(r)).is_ok()
    }
}

impl BridgeNode {
    /// Joins the run `bus` and starts the bus thread. `rate` is the simulator's pace (simulated
    /// seconds per wall second) announced with the clock. `over_bus` carries the judges' side
    /// on the bus, the simulator's `mission/briefing` out and the stack's `mission/report` in;
    /// off when the judges talk over RoboCommand instead (reports then come through
    /// [`Self::injector`]).
    pub fn new(bus: &BusConfig, rate: f64, over_bus: bool) -> Result<(Self, Arc<BridgeStats>)> {
        let (down_tx, down_rx) = crossbeam_channel::bounded::<Down>(QUEUE);
        let (up_tx, up_rx) = crossbeam_channel::bounded::<Up>(QUEUE);
        let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<(), String>>(1);
        let stats = Arc::new(BridgeStats::default());
        let (cfg, st, inject) = (bus.clone(), stats.clone(), up_tx.clone());
        let thread = std::thread::Builder::new()
            .name("sim_bridge".into())
            .spawn(move || bus_thread(&cfg, &down_rx, &up_tx, &ready_tx, &st, over_bus))
            .context("starting the bridge's bus thread")?;
        match ready_rx.recv_timeout(Duration::from_secs(10)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(anyhow!("the bridge could not join the bus: {e}")),
            Err(_) => return Err(anyhow!("the bridge's bus thread did not start within 10 s")),
        }
        let node = Self {
            down: Some(down_tx),
            up: up_rx,
            thread: Some(thread),
            stats: stats.clone(),
            ports: None,
            rate: rate as f32,
            forward_briefing: over_bus,
            period: Duration::from_millis(10),
            inject,
        };
        Ok((node, stats))
    }

    /// Where reports received outside the bus go in.
    pub fn injector(&self) -> ReportInjector {
        ReportInjector(self.inject.clone())
    }

    fn send(&self, d: Down) {
        let Some(tx) = &self.down else { return };
        match tx.try_send(d) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.stats.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}

impl Drop for BridgeNode {
    fn drop(&mut self) {
        // Closing the channel ends the bus thread once it has sent what is queued.
        self.down = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Node for BridgeNode {
    fn name(&self) -> &str {
        "sim_bridge"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            fix: s.subscribe::<topic::Fix>(Trigger::Poll)?,
            heading: s.subscribe::<topic::Heading>(Trigger::Poll)?,
            lidar: s.subscribe_slice::<topic::LidarScan>(Trigger::Poll)?,
            camera: s.subscribe_slice::<topic::CameraFrame>(Trigger::Poll)?,
            hydrophones: s.subscribe_slice::<topic::Hydrophones>(Trigger::Poll)?,
            briefing: if self.forward_briefing { Some(s.subscribe::<topic::Briefing>(Trigger::Poll)?) } else { None },
            thrust: s.publish::<topic::Thrust>()?,
            report: s.publish::<topic::TaskReport>()?,
            status: s.publish::<topic::TaskStatus>()?,
        });
        s.period(self.period);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("bridge not set up".into()) };
        let now = ctx.now();
        let send = |d| self.send(d);
        ctx.read(&p.fix, |m| send(Down::Fix(m.stamp, *m)));
        ctx.read(&p.heading, |m| send(Down::Heading(m.stamp, *m)));
        if let Some(b) = &p.briefing {
            ctx.read(b, |m| send(Down::Briefing(m.stamp, Box::new(*m))));
        }
        ctx.read_slice(&p.lidar, |m, d| send(Down::Lidar(m.stamp, *m, d.to_vec())));
        ctx.read_slice(&p.camera, |m, d| send(Down::Camera(m.stamp, *m, d.to_vec())));
        ctx.read_slice(&p.hydrophones, |m, d| send(Down::Hydrophones(m.stamp, *m, d.to_vec())));
        send(Down::Clock(ClockTick { stamp: now, simulated: true, rate: self.rate }));
        while let Ok(u) = self.up.try_recv() {
            match u {
                Up::Thrust(m) => ctx.publish(&p.thrust, &m),
                Up::Report(m) => ctx.publish(&p.report, &m),
                Up::Status(m) => ctx.publish(&p.status, &m),
            }
        }
        Ok(())
    }
}

/// The bus thread: publishes what comes down, polls what goes up.
fn bus_thread(
    cfg: &BusConfig,
    down: &Receiver<Down>,
    up: &Sender<Up>,
    ready: &Sender<Result<(), String>>,
    stats: &BridgeStats,
    reports_over_bus: bool,
) {
    let ports = (|| -> Result<_, BusError> {
        let bus = Bus::new(cfg, "sim_bridge")?;
        Ok((
            bus.publisher::<topic::Fix>(true)?,
            bus.publisher::<topic::Heading>(true)?,
            bus.slice_publisher::<topic::LidarScan>(true)?,
            bus.slice_publisher::<topic::CameraFrame>(true)?,
            bus.slice_publisher::<topic::Hydrophones>(true)?,
            bus.publisher::<topic::Briefing>(true)?,
            bus.publisher::<topic::Clock>(false)?,
            bus.subscriber::<topic::Thrust>()?,
            if reports_over_bus { Some(bus.subscriber::<topic::TaskReport>()?) } else { None },
            bus.subscriber::<topic::TaskStatus>()?,
            bus,
        ))
    })();
    let (
        mut fix,
        mut heading,
        mut lidar,
        mut camera,
        mut hydro,
        mut brief,
        mut clock,
        mut thrust,
        mut report,
        mut status,
        _bus,
    ) = match ports {
        Ok(p) => {
            let _ = ready.send(Ok(()));
            p
        }
        Err(e) => {
            let _ = ready.send(Err(e.to_string()));
            return;
        }
    };
    let count = |r: Result<(), BusError>| match r {
        Ok(()) => stats.sent.fetch_add(1, Ordering::Relaxed),
        Err(_) => stats.dropped.fetch_add(1, Ordering::Relaxed),
    };
    loop {
        match down.recv_timeout(Duration::from_millis(1)) {
            Ok(d) => {
                count(match d {
                    Down::Fix(t, m) => fix.send(t, &m),
                    Down::Heading(t, m) => heading.send(t, &m),
                    Down::Lidar(t, m, v) => lidar.send(t, &m, &v),
                    Down::Camera(t, m, v) => camera.send(t, &m, &v),
                    Down::Hydrophones(t, m, v) => hydro.send(t, &m, &v),
                    Down::Briefing(t, m) => brief.send(t, &m),
                    Down::Clock(m) => clock.send(m.stamp, &m),
                });
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        let fwd = |u: Up, n: &AtomicU64| {
            n.fetch_add(1, Ordering::Relaxed);
            if up.try_send(u).is_err() {
                stats.dropped.fetch_add(1, Ordering::Relaxed);
            }
        };
        let _ = thrust.drain(|m| fwd(Up::Thrust(*m), &stats.thrust));
        if let Some(report) = report.as_mut() {
            let _ = report.drain(|m| fwd(Up::Report(*m), &stats.mission));
        }
        let _ = status.drain(|m| fwd(Up::Status(*m), &stats.mission));
    }
}
