//! `robotx`: the onboard binary. It only wires the workspace's libraries together.

use anyhow::{Context as _, Result, bail};
use clap::{Parser, Subcommand};
use robotx_bus::log::{Log, Pace, Recorder, RecorderOptions, record_bus, replay_to_bus};
use robotx_bus::{Bus, BusConfig};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

#[derive(Parser)]
#[command(name = "robotx", version, about = "Real-time autonomy stack for RobotX-class autonomous surface vehicles")]
struct Cli {
    /// Bus prefix of the run to join (default: $ROBOTX_BUS_PREFIX, else "robotx_").
    #[arg(long, global = true)]
    prefix: Option<String>,
    #[command(subcommand)]
    command: Command,
}

/// Parsed once per process: the size of the `sim` variant's options does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Run the simulated course under the deterministic LockStep executor and score it.
    Sim {
        /// Course file (TOML); default: the embedded robotx2014 course.
        #[arg(long, conflicts_with = "random_course")]
        course: Option<PathBuf>,
        /// A valid random course from this seed instead.
        #[arg(long)]
        random_course: Option<u64>,
        /// Simulated seconds to run.
        #[arg(long, default_value_t = 600.0)]
        duration: f64,
        /// Mean wind speed, m/s (gusts 30 % of it).
        #[arg(long, default_value_t = 3.0)]
        wind: f64,
        /// Seed of the weather.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Write the scorecard as JSON here.
        #[arg(long)]
        scorecard: Option<PathBuf>,
        /// Record every topic to this MCAP file (byte-identical for identical runs).
        #[arg(long)]
        record: Option<PathBuf>,
        /// Physics and judge only: no simulated sensors.
        #[arg(long)]
        no_sensors: bool,
        /// Sensor model parameters (TOML); default: the embedded data/sensors/robotx.toml.
        #[arg(long)]
        sensors: Option<PathBuf>,
        /// Sensor calibration (TOML); default: the embedded data/calib/wamv.toml.
        #[arg(long)]
        calib: Option<PathBuf>,
        /// Write camera frames as PNG files into this directory.
        #[arg(long)]
        dump_frames: Option<PathBuf>,
        /// Seconds between dumped frames.
        #[arg(long, default_value_t = 1.0, requires = "dump_frames")]
        dump_interval: f64,
        /// Algorithm 1's parameters (TOML); default: data/lidar/algorithm1.toml with the
        /// course's boundary.
        #[arg(long)]
        lidar_config: Option<PathBuf>,
        /// The acoustic nodes' parameters (TOML); default: data/acoustic/acoustic.toml with the
        /// course's announced pinger frequency.
        #[arg(long)]
        acoustic_config: Option<PathBuf>,
        /// The helm's parameters (TOML); default: the embedded data/helm/helm.toml.
        #[arg(long)]
        helm_config: Option<PathBuf>,
    },
    /// Record every topic of a running stack to an MCAP file until Ctrl-C (or --duration).
    Record {
        /// Output file.
        #[arg(short, long, default_value = "robotx.mcap")]
        out: PathBuf,
        /// Stop after this many seconds.
        #[arg(long)]
        duration: Option<f64>,
    },
    /// Republish a log onto the bus.
    Replay {
        /// The MCAP file.
        file: PathBuf,
        /// Speed relative to the recording (2 = twice as fast).
        #[arg(long, default_value_t = 1.0)]
        rate: f64,
        /// As fast as possible.
        #[arg(long, conflicts_with = "rate")]
        fast: bool,
        /// Replay only these topics (repeatable).
        #[arg(long = "topic")]
        topics: Vec<String>,
    },
    /// Summarise a log: topics, schemas, counts, time span.
    Info {
        /// The MCAP file.
        file: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

fn install_stop_handler() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

fn bus_config(prefix: &Option<String>) -> Result<BusConfig> {
    Ok(match prefix {
        Some(p) => BusConfig::with_prefix(p)?,
        None => BusConfig::from_env()?,
    })
}

fn main() -> Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    match cli.command {
        Command::Sim {
            course,
            random_course,
            duration,
            wind,
            seed,
            scorecard,
            record,
            no_sensors,
            sensors,
            calib,
            dump_frames,
            dump_interval,
            lidar_config,
            acoustic_config,
            helm_config,
        } => {
            let sensors = match no_sensors {
                true => None,
                false => Some(SensorOptions {
                    config: sensors,
                    calib,
                    dump_frames,
                    dump_interval,
                    lidar_config,
                    acoustic_config,
                }),
            };
            let helm = match &helm_config {
                Some(p) => robotx_helm::HelmConfig::from_file(p)?,
                None => robotx_helm::HelmConfig::from_toml_str(robotx_helm::HELM_TOML)?,
            };
            let run = SimRun { course, random: random_course, duration, wind, seed, scorecard, record, sensors, helm };
            sim(run)
        }
        Command::Record { out, duration } => record(&bus_config(&cli.prefix)?, &out, duration),
        Command::Replay { file, rate, fast, topics } => {
            if !(rate.is_finite() && rate > 0.0) {
                bail!("--rate must be a positive number, got {rate}");
            }
            let pace = if fast { Pace::Fast } else { Pace::Recorded(rate) };
            replay(&bus_config(&cli.prefix)?, &file, pace, &topics)
        }
        Command::Info { file, json } => info(&file, json),
    }
}

/// What `robotx sim` runs.
struct SimRun {
    course: Option<PathBuf>,
    random: Option<u64>,
    duration: f64,
    wind: f64,
    seed: u64,
    scorecard: Option<PathBuf>,
    record: Option<PathBuf>,
    sensors: Option<SensorOptions>,
    helm: robotx_helm::HelmConfig,
}

/// The simulated sensors of a `robotx sim` run.
struct SensorOptions {
    config: Option<PathBuf>,
    calib: Option<PathBuf>,
    dump_frames: Option<PathBuf>,
    dump_interval: f64,
    lidar_config: Option<PathBuf>,
    acoustic_config: Option<PathBuf>,
}

fn sim(run: SimRun) -> Result<()> {
    use robotx_calib::Calibration;
    use robotx_sim::sensors::config::SensorConfig;
    use robotx_sim::{Catalogue, Course, Environment, SimNode, WAMV_BEAM_M, Wind};
    let SimRun { course, random, duration, wind, seed, scorecard, record, sensors, helm } = run;
    let (course, scorecard, record) = (course.as_deref(), scorecard.as_deref(), record.as_deref());
    if !(duration.is_finite() && duration > 0.0 && duration <= 86_400.0) {
        bail!("--duration must be within 0..=86400 s, got {duration}");
    }
    if !(wind.is_finite() && (0.0..=30.0).contains(&wind)) {
        bail!("--wind must be within 0..=30 m/s, got {wind}");
    }
    let course = match (course, random) {
        (Some(p), _) => Course::from_file(p, &Catalogue::robotx()?, WAMV_BEAM_M)?,
        (None, Some(s)) => Course::random(s),
        (None, None) => Course::robotx2014()?,
    };
    let env = Environment {
        wind: Wind { mean_speed_m_s: wind, toward_rad: 0.6, gust_sigma_m_s: 0.3 * wind, gust_tau_s: 2.0 },
        current_m_s: [0.0, 0.0],
        seed,
    };
    let mut ls = robotx_bus::LockStep::new();
    // Colour votes, and the light sequence last reported.
    let vision: std::rc::Rc<std::cell::RefCell<(u64, Option<robotx_msgs::LightSequence>)>> = Default::default();
    // Tracks, obstacles and gates in the last lists.
    let tracking: std::rc::Rc<std::cell::RefCell<(usize, usize, usize)>> = Default::default();
    // Bearings heard, and the last pinger estimate.
    let acoustic: std::rc::Rc<std::cell::RefCell<(u64, Option<robotx_msgs::PingerEstimate>)>> = Default::default();
    // Placard messages, and the frames each symbol (circle, triangle, cross) was read in.
    let placards: std::rc::Rc<std::cell::RefCell<(u64, [u64; 3])>> = Default::default();
    // Lidar feature lists seen, distinct feature ids, features in the last list.
    let features: std::rc::Rc<std::cell::RefCell<(u64, std::collections::BTreeSet<u32>, usize)>> = Default::default();
    let handle = match &sensors {
        None => {
            let (node, handle) = SimNode::new(&course, env)?;
            ls.add(node)?;
            handle
        }
        Some(o) => {
            let config = match &o.config {
                Some(p) => SensorConfig::from_file(p)?,
                None => SensorConfig::robotx()?,
            };
            let calib = match &o.calib {
                Some(p) => Calibration::from_file(p)?,
                None => Calibration::wamv()?,
            };
            let lidar_on = config.enabled.lidar;
            let camera_on = config.enabled.camera;
            let hydrophones_on = config.enabled.hydrophones;
            let (node, handle) = SimNode::with_sensors(&course, env, config, &calib, seed)?;
            ls.add(node)?;
            if lidar_on {
                let mut lidar = match &o.lidar_config {
                    Some(p) => robotx_lidar::LidarConfig::from_file(p)?,
                    None => robotx_lidar::LidarConfig::default(),
                };
                if lidar.boundary_enu_m.is_empty() {
                    lidar.boundary_enu_m = course.boundary_m.clone();
                }
                ls.add(robotx_lidar::LidarNode::new(lidar, course.origin)?)?;
                ls.add(robotx_tracking::TrackingNode::new(Default::default(), Default::default(), Default::default()))?;
                let seen = tracking.clone();
                ls.tap::<robotx_msgs::topic::Tracks>(move |_, m| seen.borrow_mut().0 = m.features.len())?;
                let seen = tracking.clone();
                ls.tap::<robotx_msgs::topic::Obstacles>(move |_, m| seen.borrow_mut().1 = m.obstacles.len())?;
                let seen = tracking.clone();
                ls.tap::<robotx_msgs::topic::Gates>(move |_, m| seen.borrow_mut().2 = m.gates.len())?;
                let count = features.clone();
                ls.tap::<robotx_msgs::topic::LidarFeatures>(move |_, m| {
                    let mut c = count.borrow_mut();
                    c.0 += 1;
                    c.1.extend(m.features.iter().map(|f| f.id));
                    c.2 = m.features.len();
                })?;
            }
            if camera_on {
                let camera = calib.camera("front")?.clone();
                if lidar_on {
                    ls.add(robotx_vision::ColourNode::new(camera.clone(), course.origin))?;
                    let count = vision.clone();
                    ls.tap::<robotx_msgs::topic::Colours>(move |_, m| count.borrow_mut().0 += m.votes.len() as u64)?;
                }
                ls.add(robotx_vision::PlacardNode::new(camera.clone(), robotx_vision::PlacardParams::default(), 2.0))?;
                let reads = placards.clone();
                ls.tap::<robotx_msgs::topic::Placards>(move |_, m| {
                    let mut r = reads.borrow_mut();
                    r.0 += 1;
                    use robotx_msgs::Shape;
                    for (k, shape) in [Shape::Circle, Shape::Triangle, Shape::Cross].into_iter().enumerate() {
                        r.1[k] += m.detections.iter().any(|d| d.shape == shape) as u64;
                    }
                })?;
                let catalogue = Catalogue::robotx()?;
                let light = &course.tasks.light_buoy;
                if let Some(g) = catalogue.get(&light.buoy.kind).and_then(|k| k.light.as_ref()) {
                    let panel = robotx_vision::PanelGeometry {
                        centre: light.buoy.position_m,
                        z_m: g.panel_z_m,
                        size_m: g.panel_size_m,
                    };
                    ls.add(robotx_vision::LightNode::new(camera, course.origin, panel))?;
                    let last = vision.clone();
                    ls.tap::<robotx_msgs::topic::LightSequence>(move |_, m| last.borrow_mut().1 = Some(*m))?;
                }
            }
            if hydrophones_on {
                let array = calib.hydrophone_array("t_array")?;
                let mut cfg = match &o.acoustic_config {
                    Some(p) => robotx_acoustic::AcousticConfig::from_file(p)?,
                    None => robotx_acoustic::AcousticConfig::default(),
                };
                // The task announces the pinger's frequency, as RobotX's did, unless the file
                // names one; without any the detector searches 25-40 kHz (ten times the cost).
                if cfg.bearing.detector.frequency_hz.is_none() && o.acoustic_config.is_none() {
                    cfg.bearing.detector.frequency_hz = Some(course.tasks.acoustic.pinger.frequency_hz as f64);
                }
                let bearing = robotx_acoustic::BearingNode::new(array, cfg.bearing.clone(), course.origin)
                    .map_err(anyhow::Error::msg)?;
                ls.add(bearing)?;
                ls.add(robotx_acoustic::PingerNode::new(cfg.fusion, &course.boundary_m, cfg.min_quality)?)?;
                let seen = acoustic.clone();
                ls.tap::<robotx_msgs::topic::Bearing>(move |_, _| seen.borrow_mut().0 += 1)?;
                let seen = acoustic.clone();
                ls.tap::<robotx_msgs::topic::Pinger>(move |_, m| seen.borrow_mut().1 = Some(*m))?;
            }
            if let Some(dir) = &o.dump_frames {
                dump_frames(&mut ls, dir, o.dump_interval)?;
            }
            handle
        }
    };
    // The helm and the e-stop chain between it and the motors. Until the mission (which gives
    // the helm its orders) exists, the helm stays idle and says so, and the chain holds the
    // thrusters at zero.
    ls.add(robotx_helm::HelmNode::new(helm, course.origin, Duration::from_millis(100))?)?;
    ls.add(robotx_drivers::estop::EStopChain::new(Default::default()))?;
    let last_decision: std::rc::Rc<std::cell::RefCell<Option<robotx_msgs::HelmDecision>>> = Default::default();
    let seen = last_decision.clone();
    ls.tap::<robotx_msgs::topic::HelmDecision>(move |_, d| *seen.borrow_mut() = Some(*d))?;
    let rec = match record {
        Some(p) => {
            let r = Recorder::create(p, RecorderOptions::deterministic())?;
            robotx_bus::log::record_lockstep(&mut ls, &r.sink())?;
            Some(r)
        }
        None => None,
    };
    let t0 = std::time::Instant::now();
    ls.run_for(Duration::from_secs_f64(duration));
    let wall = t0.elapsed().as_secs_f64();
    drop(ls);
    if let Some(r) = rec {
        let s = r.finish()?;
        eprintln!("recorded {} messages", s.written);
    }
    let card = handle.scorecard();
    println!(
        "course {}: {duration:.0} s simulated in {wall:.2} s ({:.0}x real time)",
        course.name,
        duration / wall.max(1e-9)
    );
    let f = features.borrow();
    if f.0 > 0 {
        println!("lidar: {} feature lists, {} distinct features, {} in the last", f.0, f.1.len(), f.2);
    }
    let t = tracking.borrow();
    if f.0 > 0 {
        println!("tracking: {} tracks, {} obstacles, {} gates in the last lists", t.0, t.1, t.2);
    }
    if let Some(d) = *last_decision.borrow() {
        println!("helm: {:?}, {}", d.mode, d.reason.as_str());
    }
    let v = vision.borrow();
    if v.0 > 0 {
        println!("vision: {} colour votes", v.0);
    }
    let p = placards.borrow();
    if p.0 > 0 {
        println!("placards: in {} frames, circle read in {}, triangle in {}, cross in {}", p.0, p.1[0], p.1[1], p.1[2]);
    }
    let a = acoustic.borrow();
    if a.0 > 0 {
        match a.1 {
            Some(p) => println!(
                "acoustics: {} bearings; pinger at ({:.1}, {:.1}) m from {} of them, 95 % ellipse semi-major {:.1} m{}",
                a.0,
                p.position.x,
                p.position.y,
                p.bearings,
                robotx_acoustic::fusion::ellipse::semi_major_95(p.covariance),
                if p.converged { ", converged" } else { "" }
            ),
            None => println!("acoustics: {} bearings, none fused", a.0),
        }
    }
    if let Some(l) = v.1 {
        println!("light sequence: {:?} (confidence {:.2})", l.colours, l.confidence);
    }
    println!("{card}");
    if let Some(p) = scorecard {
        std::fs::write(p, card.to_json()?).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

/// Writes every `interval` seconds' camera frame to `dir` as `<camera>_<seconds>.png`.
fn dump_frames(ls: &mut robotx_bus::LockStep, dir: &Path, interval: f64) -> Result<()> {
    use robotx_msgs::{PixelFormat, topic};
    if !(interval.is_finite() && interval >= 0.0) {
        bail!("--dump-interval must be a number of seconds >= 0, got {interval}");
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let dir = dir.to_path_buf();
    let mut next = 0.0f64;
    ls.tap_slice::<topic::CameraFrame>(move |_, meta, pixels| {
        let t = meta.stamp.secs_f64();
        if t + 1e-9 < next || meta.format != PixelFormat::Rgb8 {
            return;
        }
        next = t + interval;
        let path = dir.join(format!("{}_{t:08.3}.png", meta.camera.as_str()));
        if let Err(e) = robotx_sim::sensors::camera::write_png(&path, meta.width, meta.height, pixels) {
            tracing::warn!(file = %path.display(), error = %e, "could not write a frame");
        }
    })?;
    Ok(())
}

fn record(cfg: &BusConfig, out: &Path, duration: Option<f64>) -> Result<()> {
    install_stop_handler();
    let bus = Bus::new(cfg, "recorder").context("joining the bus")?;
    let rec = Recorder::create(out, RecorderOptions::default())?;
    let sink = rec.sink();
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be a positive number of seconds, got {d}");
        }
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(d));
            STOP.store(true, Ordering::Relaxed);
        });
    }
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let watcher = std::thread::spawn(move || {
        while !STOP.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(20));
        }
        stop2.store(true, Ordering::Relaxed);
    });
    tracing::info!(file = %out.display(), prefix = %cfg.prefix, "recording");
    let seen = record_bus(&bus, &sink, &stop)?;
    let _ = watcher.join();
    drop(bus);
    cfg.cleanup_if_unused();
    drop(sink);
    let s = rec.finish()?;
    eprintln!(
        "recorded {} of {} messages ({} dropped, {} failed to encode) to {}",
        s.written,
        seen,
        s.dropped,
        s.encode_errors,
        out.display()
    );
    Ok(())
}

fn replay(cfg: &BusConfig, file: &Path, pace: Pace, topics: &[String]) -> Result<()> {
    let log = Log::read(file)?;
    if let Some(why) = &log.truncated {
        eprintln!(
            "note: {} ends early ({why}); replaying its {} complete messages",
            file.display(),
            log.messages.len()
        );
    }
    for t in topics {
        if !robotx_bus::log::is_known_topic(t) {
            bail!("--topic {t:?} is not a topic of the stack");
        }
    }
    let bus = Bus::new(cfg, "replay").context("joining the bus")?;
    let only = if topics.is_empty() { None } else { Some(topics) };
    let (ok, refused) = replay_to_bus(&bus, &log, pace, only)?;
    drop(bus);
    cfg.cleanup_if_unused();
    eprintln!("replayed {ok} messages ({refused} refused)");
    Ok(())
}

fn info(file: &Path, json: bool) -> Result<()> {
    let log = Log::read(file)?;
    let mut topics: std::collections::BTreeMap<&str, (u64, u64, u64, u64)> = Default::default();
    for m in &log.messages {
        let e = topics.entry(m.topic.as_str()).or_insert((0, u64::MAX, 0, 0));
        e.0 += 1;
        e.1 = e.1.min(m.log_time);
        e.2 = e.2.max(m.log_time);
        e.3 += m.data.len() as u64;
    }
    if json {
        let v: Vec<serde_json::Value> = topics
            .iter()
            .map(|(t, (n, a, b, bytes))| {
                serde_json::json!({
                    "topic": t, "schema": log.schemas.get(*t), "messages": n,
                    "first_ns": a, "last_ns": b, "json_bytes": bytes,
                })
            })
            .collect();
        let out = serde_json::json!({ "file": file, "messages": log.messages.len(), "truncated": log.truncated, "topics": v });
        println!("{out}");
        return Ok(());
    }
    println!(
        "{}: {} messages{}",
        file.display(),
        log.messages.len(),
        if log.truncated.is_some() { " (ends early)" } else { "" }
    );
    println!("{:<28} {:<24} {:>9} {:>10}", "topic", "schema", "messages", "span s");
    for (t, (n, a, b, _)) in &topics {
        let schema = log.schemas.get(*t).map(String::as_str).unwrap_or("?");
        println!("{t:<28} {schema:<24} {n:>9} {:>10.3}", (*b - *a) as f64 * 1e-9);
    }
    Ok(())
}
