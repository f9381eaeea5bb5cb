//! Scan-to-thrust latency of the real chain on the Realtime executor over iceoryx2, with 50
//! buoys in view: `LidarNode` -> `TrackingNode` -> `HelmNode` -> `EStopChain`, built as
//! `robotx::stack` builds them.
//!
//! The harness (this thread, its own `Bus`) plays the boat: a valid `nav/state` creeping east
//! at 0.1 m/s, a waypoint order beyond the field on `helm/command`, and a VLP-16-like scan on
//! `sensors/lidar` at 10 Hz, ray-cast afresh each time at the boat's position against 50
//! spheres of 0.5 m (5-31 m away, ahead and to the sides) and the water (weak returns, the
//! clutter Algorithm 1 culls). One measured sample is the time from publishing a scan to the
//! `control/thrust` message that carries its stamp (the helm stamps the thrust with its
//! obstacle list's, which is the scan's `stamp_end`). Every sample is kept: p50, p99 and max
//! are printed after criterion's figures, beside the e-stop chain's own ages on
//! `system/health`, and written to `target/criterion/scan_to_thrust/latency.json`.

use criterion::Criterion;
use robotx::onboard::HealthBoard;
use robotx_bus::{Bus, BusConfig, CleanupGuard, ExecConfig, Realtime, RealtimeHandle, Subscriber, wall_clock};
use robotx_msgs::{
    FixedStr, GeoOrigin, HelmCommand, HelmGoal, LidarModel, LidarPoint, LidarScanMeta, Mount, NavState, Pose2,
    ReturnMode, Stamp, Topic, topic,
};
use std::time::{Duration, Instant};

/// Buoys in view.
const BUOYS: usize = 50;
/// Scan period (a VLP-16 at 600 rpm).
const PERIOD: Duration = Duration::from_millis(100);
/// Scans before measuring: Algorithm 1 needs `k_min` + 1 sightings for a feature and the
/// tracker `confirm_hits` (10) for a confirmed track.
const WARM_UP_SCANS: usize = 40;
/// The boat's speed east, m/s ("moving slowly").
const SPEED: f64 = 0.1;
/// A sample that takes longer than this is a failure, not a figure.
const TIMEOUT: Duration = Duration::from_secs(2);

/// VLP-16: 16 beams from -15 to +15 degrees, 0.2 degree columns at 10 Hz.
const BEAMS: usize = 16;
const COLUMNS: usize = 1800;
const RANGE_MAX: f64 = 100.0;
/// Buoy sphere: radius, and its centre's height above the water.
const BUOY_R: f64 = 0.25;
const BUOY_Z: f64 = 0.35;

/// A tiny deterministic generator (the bench needs no statistics quality).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// 50 buoys, ENU m, 3 m apart at least, where a VLP-16 at 1.8 m sees them with at least one
/// beam (a 16-beam lidar's rings are 2 degrees apart, so a 0.5 m buoy falls between rings at
/// some ranges: those bands are left out, as a course designer could not, but a benchmark of
/// 50 obstacles must have 50 seen).
fn buoys(rng: &mut Rng) -> Vec<[f64; 2]> {
    const BANDS: [(f64, f64); 3] = [(5.5, 13.0), (14.8, 18.3), (24.5, 30.5)];
    let mut v: Vec<[f64; 2]> = Vec::new();
    while v.len() < BUOYS {
        let (a, b) = BANDS[(rng.next() * BANDS.len() as f64) as usize % BANDS.len()];
        let r = rng.range(a, b);
        let az = rng.range(-100f64.to_radians(), 100f64.to_radians());
        // From the lidar's position at the start (0.7 m forward of the hull centre).
        let p = [0.7 + r * az.cos(), r * az.sin()];
        if v.iter().all(|q| (q[0] - p[0]).hypot(q[1] - p[1]) >= 3.0) {
            v.push(p);
        }
    }
    v
}

/// One rotation seen from the sensor at `sensor` (ENU, level, facing east), into `out`.
fn cast(sensor: [f64; 3], buoys: &[[f64; 2]], rng: &mut Rng, out: &mut Vec<LidarPoint>) {
    out.clear();
    let dt_col = PERIOD.as_secs_f64() / COLUMNS as f64;
    // Each buoy's centre relative to the sensor, its azimuth and angular half-width.
    let rel: Vec<([f64; 3], f64, f64)> = buoys
        .iter()
        .map(|b| {
            let c = [b[0] - sensor[0], b[1] - sensor[1], BUOY_Z - sensor[2]];
            let d = c[0].hypot(c[1]);
            (c, c[1].atan2(c[0]), (BUOY_R / d).asin() + 0.01)
        })
        .collect();
    for k in 0..COLUMNS {
        let az = -(k as f64) * std::f64::consts::TAU / COLUMNS as f64;
        let (sa, ca) = az.sin_cos();
        for ring in 0..BEAMS {
            let el = (-15.0 + 2.0 * ring as f64).to_radians();
            let (se, ce) = el.sin_cos();
            let d = [ce * ca, ce * sa, se];
            let mut best: Option<(f64, f32)> = None;
            for (c, centre_az, half) in &rel {
                let daz =
                    (az - centre_az + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
                if daz.abs() > *half {
                    continue;
                }
                // Ray-sphere: |t d - c|^2 = R^2.
                let b = d[0] * c[0] + d[1] * c[1] + d[2] * c[2];
                let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - BUOY_R * BUOY_R;
                let disc = b * b - cc;
                if disc < 0.0 {
                    continue;
                }
                let t = b - disc.sqrt();
                // The part above the water only.
                if t > 0.0 && sensor[2] + t * d[2] > 0.0 && best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, rng.range(40.0, 90.0) as f32));
                }
            }
            // The water: weak returns from some of the downward beams.
            if best.is_none() && se < 0.0 {
                let t = sensor[2] / -se;
                if t <= RANGE_MAX && rng.next() < 0.3 {
                    best = Some((t, rng.range(1.0, 9.0).round() as f32));
                }
            }
            let Some((t, intensity)) = best else { continue };
            let r = t + 0.02 * (rng.next() - 0.5);
            let wave = if intensity < 10.0 { 0.05 * (rng.next() - 0.5) } else { 0.0 };
            out.push(LidarPoint {
                x: (r * d[0]) as f32,
                y: (r * d[1]) as f32,
                z: (r * d[2] + wave) as f32,
                intensity,
                time: (k as f64 * dt_col) as f32,
                ring: ring as u16,
                return_index: 0,
                flags: 0,
            });
        }
    }
}

struct Harness {
    handle: Option<RealtimeHandle>,
    bus: Bus,
    nav: robotx_bus::Publisher<topic::NavState>,
    command: robotx_bus::Publisher<topic::HelmCommand>,
    scan: robotx_bus::SlicePublisher<topic::LidarScan>,
    thrust: Subscriber<topic::Thrust>,
    thrust_wake: iceoryx2::port::listener::Listener<iceoryx2::prelude::ipc::Service>,
    obstacles: Subscriber<topic::Obstacles>,
    features: Subscriber<topic::LidarFeatures>,
    auto: Subscriber<topic::ThrustAuto>,
    health: Subscriber<topic::Health>,
    board: HealthBoard,
    mount: Mount,
    buoys: Vec<[f64; 2]>,
    rng: Rng,
    points: Vec<LidarPoint>,
    seq: u64,
    t0: Instant,
    next_scan: Instant,
    samples: Vec<u64>,
    record: bool,
    obstacles_seen: usize,
}

impl Harness {
    fn new(bus_cfg: BusConfig) -> anyhow::Result<Self> {
        let cfg = robotx::stack::StackConfig::embedded()?;
        let mut lidar = cfg.lidar.clone();
        // A big square round the scene (the stack takes the judges' boundary).
        lidar.boundary_enu_m = vec![[-500.0, -500.0], [500.0, -500.0], [500.0, 500.0], [-500.0, 500.0]];
        let mut rt = Realtime::new(bus_cfg.clone(), ExecConfig::default());
        rt.add(robotx_lidar::LidarNode::new(lidar)?);
        rt.add(robotx_tracking::TrackingNode::new(Default::default(), Default::default(), Default::default()));
        rt.add(robotx_helm::HelmNode::new(cfg.helm, Duration::from_millis(100))?);
        rt.add(robotx_drivers::estop::EStopChain::new(Default::default()));
        let bus = Bus::new(&bus_cfg, "scan_to_thrust_bench")?;
        let thrust = bus.subscriber::<topic::Thrust>()?;
        let thrust_wake = bus.listener(<topic::Thrust as Topic>::NAME)?;
        let obstacles = bus.subscriber::<topic::Obstacles>()?;
        let features = bus.subscriber::<topic::LidarFeatures>()?;
        let auto = bus.subscriber::<topic::ThrustAuto>()?;
        let health = bus.subscriber::<topic::Health>()?;
        let nav = bus.publisher::<topic::NavState>(true)?;
        let command = bus.publisher::<topic::HelmCommand>(true)?;
        let scan = bus.slice_publisher::<topic::LidarScan>(true)?;
        let handle = rt.start()?;
        let mut rng = Rng(0x5eed_cafe_f00d_1234);
        let buoys = buoys(&mut rng);
        Ok(Self {
            handle: Some(handle),
            bus,
            nav,
            command,
            scan,
            thrust,
            thrust_wake,
            obstacles,
            features,
            auto,
            health,
            board: HealthBoard::default(),
            mount: cfg.calib.lidar("top")?.mount.to_msg(),
            buoys,
            rng,
            points: Vec::with_capacity(32_768),
            seq: 0,
            t0: Instant::now(),
            next_scan: Instant::now(),
            samples: Vec::new(),
            record: false,
            obstacles_seen: 0,
        })
    }

    /// One scan at the next 10 Hz slot: the pose and order first, then the scan; waits for
    /// the thrust that carries its stamp and returns the time from publishing to receiving it.
    fn scan_once(&mut self) -> anyhow::Result<Duration> {
        if let Some(wait) = self.next_scan.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        self.next_scan = Instant::now().max(self.next_scan) + PERIOD;
        let x = SPEED * self.t0.elapsed().as_secs_f64();
        let sensor = [x + f64::from(self.mount.x), 0.0, f64::from(self.mount.z)];
        let (buoys, rng, points) = (&self.buoys, &mut self.rng, &mut self.points);
        cast(sensor, buoys, rng, points);

        let now = wall_clock();
        let nav = NavState {
            stamp: now,
            origin: GeoOrigin::default(),
            pose: Pose2 { x, y: 0.0, yaw: 0.0 },
            vx: SPEED,
            vy: 0.0,
            yaw_rate: 0.0,
            valid: true,
            position_age_s: 0.05,
        };
        self.nav.send(now, &nav)?;
        let mut cmd = HelmCommand {
            stamp: now,
            seq: 1,
            goal: HelmGoal::Waypoints,
            speed: 1.5,
            avoid: true,
            ..Default::default()
        };
        cmd.waypoints.push(robotx_msgs::Point2 { x: 300.0, y: 0.0 })?;
        self.command.send(now, &cmd)?;
        // Drop thrusts of earlier scans (the chain republishes at 20 Hz).
        self.thrust.drain(|_| {})?;
        self.features.drain(|_| {})?;
        self.auto.drain(|_| {})?;
        self.seq += 1;
        let stamp_end = wall_clock();
        let meta = LidarScanMeta {
            stamp: Stamp(stamp_end.0 - (PERIOD.as_nanos() as i64)),
            stamp_end,
            seq: self.seq,
            model: LidarModel::Vlp16,
            return_mode: ReturnMode::Strongest,
            beams: BEAMS as u16,
            points: self.points.len() as u32,
            dropped_packets: 0,
            mount: self.mount,
            frame_id: FixedStr::truncated("top"),
        };
        let t_pub = Instant::now();
        self.scan.send(stamp_end, &meta, &self.points)?;
        let latency = loop {
            let mut found = false;
            self.thrust.drain(|t| found |= t.scan_stamp == stamp_end)?;
            if found {
                break t_pub.elapsed();
            }
            let Some(left) = TIMEOUT.checked_sub(t_pub.elapsed()) else {
                // Where the scan stopped: the newest stamp each stage passed on, after it.
                let (mut f, mut o, mut a) = (Stamp::ZERO, Stamp::ZERO, Stamp::ZERO);
                self.features.drain(|m| f = f.max(m.stamp))?;
                self.obstacles.drain(|m| o = o.max(m.stamp))?;
                self.auto.drain(|m| a = a.max(m.scan_stamp))?;
                let rel = |s: Stamp| (s.0 - stamp_end.0) as f64 * 1e-6;
                anyhow::bail!(
                    "no control/thrust carried scan {} within {TIMEOUT:?} (newest stamps relative to it, ms: features {:.1}, obstacles {:.1}, thrust_auto {:.1})",
                    self.seq,
                    rel(f),
                    rel(o),
                    rel(a)
                );
            };
            self.thrust_wake.timed_wait(|_| {}, left).map_err(|e| anyhow::anyhow!("listener: {e:?}"))?;
        };
        let _ = self.obstacles.drain(|o| self.obstacles_seen = o.obstacles.len());
        let _ = self.health.drain(|h| self.board.update(h));
        if self.record {
            self.samples.push(latency.as_nanos() as u64);
        }
        Ok(latency)
    }

    fn stop(&mut self) {
        if let Some(h) = self.handle.take() {
            h.stop();
        }
        let _ = self.health.drain(|h| self.board.update(h));
    }
}

fn percentile(sorted: &[u64], q: f64) -> u64 {
    sorted[((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1]
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()))
        .with_writer(std::io::stderr)
        .init();
    let bus_cfg = BusConfig::unique();
    // Declared first, dropped last: the files go once every participant has let go.
    let _clean = CleanupGuard(bus_cfg.clone());
    let mut h = Harness::new(bus_cfg)?;
    eprintln!(
        "scan_to_thrust: {} buoys, prefix {}; warming up for {WARM_UP_SCANS} scans",
        h.buoys.len(),
        h.bus.config().prefix
    );
    // The first scans may go unanswered (the pose is not there yet, ports still connecting):
    // not a figure, so not a failure either.
    let mut unanswered = 0;
    for _ in 0..WARM_UP_SCANS {
        if let Err(e) = h.scan_once() {
            unanswered += 1;
            eprintln!("scan_to_thrust: warm-up: {e}");
        }
    }
    if unanswered > WARM_UP_SCANS / 4 {
        h.stop();
        anyhow::bail!("{unanswered} of {WARM_UP_SCANS} warm-up scans went unanswered: the chain is not running");
    }
    eprintln!(
        "scan_to_thrust: {} points a scan, {} obstacles on tracking/obstacles after the warm-up",
        h.points.len(),
        h.obstacles_seen
    );
    if !(BUOYS * 8 / 10..=BUOYS * 12 / 10).contains(&h.obstacles_seen) {
        h.stop();
        anyhow::bail!(
            "the helm sees {} obstacles, not about {BUOYS}: the bench would not measure what it says",
            h.obstacles_seen
        );
    }

    h.record = true;
    let mut unanswered = 0u64;
    let mut c = Criterion::default()
        .configure_from_args()
        .sample_size(10)
        // Criterion plans from wall time, and a sample is one 10 Hz scan: 40 s is ~400 scans,
        // enough for a p99 (the 4th largest) beside criterion's mean.
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(40));
    c.bench_function("scan_to_thrust", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                match h.scan_once() {
                    Ok(d) => total += d,
                    // Counted and reported, left out of the figures.
                    Err(e) => {
                        unanswered += 1;
                        eprintln!("scan_to_thrust: {e}");
                    }
                }
            }
            total
        })
    });
    h.stop();
    c.final_summary();
    let board = h.board.clone();
    let (samples, obstacles, points) = (std::mem::take(&mut h.samples), h.obstacles_seen, h.points.len());
    drop(h);
    if unanswered > 0 {
        println!("scan_to_thrust: {unanswered} scans got no thrust within {TIMEOUT:?} (left out of the figures)");
    }

    let mut v = samples;
    v.sort_unstable();
    let ms = |ns: u64| ns as f64 * 1e-6;
    let (p50, p99, max) = (percentile(&v, 0.5), percentile(&v, 0.99), v[v.len() - 1]);
    println!(
        "scan_to_thrust (publish -> control/thrust, harness): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms over {} scans with {} obstacles",
        ms(p50),
        ms(p99),
        ms(max),
        v.len(),
        obstacles
    );
    let chain = board.scan_to_thrust().copied().unwrap_or_default();
    println!(
        "scan_to_thrust (e-stop chain's system/health, scan stamp_end -> its tick): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms over {} ages",
        ms(chain.age_p50_ns),
        ms(chain.age_p99_ns),
        ms(chain.age_max_ns),
        chain.ages
    );
    println!("{}", board.table());
    let nodes: serde_json::Map<String, serde_json::Value> = board
        .nodes
        .iter()
        .map(|(n, x)| {
            (
                n.clone(),
                serde_json::json!({
                    "ticks": x.ticks, "tick_p50_ns": x.tick_p50_ns, "tick_p99_ns": x.tick_p99_ns,
                    "max_tick_ns": x.max_tick_ns, "deadline_misses": x.deadline_misses, "dropped": x.dropped,
                }),
            )
        })
        .collect();
    let json = serde_json::json!({
        "scans": v.len(),
        "unanswered": unanswered,
        "obstacles": obstacles,
        "points_per_scan": points,
        "p50_ns": p50,
        "p99_ns": p99,
        "max_ns": max,
        "samples_ns": v,
        "estop_chain_age": { "p50_ns": chain.age_p50_ns, "p99_ns": chain.age_p99_ns, "max_ns": chain.age_max_ns, "count": chain.ages },
        "nodes": nodes,
    });
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    let dir = target.join("criterion").join("scan_to_thrust");
    std::fs::create_dir_all(&dir)?;
    std::fs::write(dir.join("latency.json"), serde_json::to_string_pretty(&json)?)?;
    println!("samples written to {}", dir.join("latency.json").display());
    Ok(())
}
