//! `robotx`: the onboard binary. It only wires the workspace's libraries together.

use anyhow::{Context as _, Result, bail};
use clap::{Parser, Subcommand};
use robotx_bus::log::{Log, Pace, Recorder, RecorderOptions, record_bus, replay_to_bus};
use robotx_bus::{Bus, BusConfig};
use robotx_config::Config as _;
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

/// `robotx sim`'s options.
#[derive(clap::Args)]
struct SimArgs {
    /// Course file (TOML); default: the embedded robotx2014 course.
    #[arg(long, conflicts_with = "random_course")]
    course: Option<PathBuf>,
    /// A valid random course from this seed instead.
    #[arg(long)]
    random_course: Option<u64>,
    /// Simulated seconds to run at most; default: the course's run time. The run ends sooner
    /// once the mission is through.
    #[arg(long)]
    duration: Option<f64>,
    /// Run the whole duration even once the mission is through.
    #[arg(long)]
    full_duration: bool,
    /// Mean wind speed, m/s (gusts 30 % of it).
    #[arg(long, default_value_t = 3.0)]
    wind: f64,
    /// Seed of the weather and the sensors' noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the scorecard as JSON here.
    #[arg(long)]
    scorecard: Option<PathBuf>,
    /// Draw the run (course, track by task, detections, gates, pinger, dock) as a PNG here.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Record every topic to this MCAP file (byte-identical for identical runs).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Record only this topic (repeatable; default: every topic).
    #[arg(long = "record-topic", requires = "record")]
    record_topics: Vec<String>,
    /// Physics and judge only: no simulated sensors (and so no stack).
    #[arg(long)]
    no_sensors: bool,
    /// Sensor model parameters (TOML); default: the embedded data/sensors/robotx.toml.
    #[arg(long)]
    sensors: Option<PathBuf>,
    /// Write camera frames as PNG files into this directory.
    #[arg(long)]
    dump_frames: Option<PathBuf>,
    /// Seconds between dumped frames.
    #[arg(long, default_value_t = 1.0, requires = "dump_frames")]
    dump_interval: f64,
    /// The stack's configuration files.
    #[command(flatten)]
    files: StackFiles,
    /// Run the simulator alone at wall-clock pace, for a stack in another process
    /// (`robotx run`) on the same bus prefix: it publishes the drivers' topics and the
    /// course's briefing, and takes `control/thrust`, reports and status from the bus.
    #[arg(long, conflicts_with_all = ["record", "dump_frames", "no_sensors"])]
    serve: bool,
    /// With --serve: simulated seconds per wall second.
    #[arg(long, default_value_t = 1.0, requires = "serve")]
    speed: f64,
    /// With --serve: be the judges on RoboCommand at this MQTT broker (HOST:PORT): announce
    /// the course there and score the task reports received there.
    #[arg(long, requires = "serve", value_name = "HOST:PORT")]
    robocommand: Option<String>,
    /// With --serve: serve the live run over Foxglove's WebSocket protocol on HOST:PORT (e.g.
    /// 127.0.0.1:8765; 0.0.0.0:8765 for other computers): the console's topics, never `sim/*`.
    #[arg(long, requires = "serve", value_name = "HOST:PORT", value_parser = robotx_link::foxglove::parse_addr)]
    foxglove: Option<std::net::SocketAddr>,
}

/// The stack's configuration files, the same for `robotx sim` and `robotx run`.
#[derive(clap::Args)]
struct StackFiles {
    /// The mission file (TOML); default: the embedded data/missions/default.toml.
    #[arg(long)]
    mission: Option<PathBuf>,
    /// Sensor calibration (TOML); default: the embedded data/calib/wamv.toml.
    #[arg(long)]
    calib: Option<PathBuf>,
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
}

/// `robotx run`'s options.
#[derive(clap::Args)]
struct RunArgs {
    /// Per-node executor settings (TOML `[nodes.NAME]`: period_ms, deadline_ms, cpus, rt_priority).
    #[arg(long)]
    exec_config: Option<PathBuf>,
    /// The stack's configuration files.
    #[command(flatten)]
    files: StackFiles,
    /// Seconds to wait for the judges' briefing.
    #[arg(long, default_value_t = 60.0)]
    wait: f64,
    /// Stop after this many seconds (default: until Ctrl-C or SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Seconds between the health summaries printed while running.
    #[arg(long, default_value_t = 60.0)]
    summary_every: f64,
    /// Take the course from the judges' RoboCommand broker (HOST:PORT), declare a run, wait
    /// for its start, then report and send heartbeats there.
    #[arg(long, value_name = "HOST:PORT")]
    robocommand: Option<String>,
    /// The team's id on RoboCommand.
    #[arg(long, default_value = "robotx", requires = "robocommand")]
    team: String,
    /// This vehicle's id on RoboCommand.
    #[arg(long, default_value = "wamv", requires = "robocommand")]
    vehicle: String,
    /// The boat file (TOML, e.g. data/boats/wamv.toml): the devices whose drivers run with the
    /// stack. Default: none (the sensors come from `robotx sim --serve` on the bus).
    #[arg(long, value_name = "BOAT.toml")]
    config: Option<PathBuf>,
    /// The shore console's link (TOML, e.g. data/links/shore.toml): zenoh endpoints, the key
    /// file, the topics that cross. Default: none.
    #[arg(long, value_name = "LINK.toml")]
    shore_link: Option<PathBuf>,
    /// Serve the live run over Foxglove's WebSocket protocol on HOST:PORT (e.g. 0.0.0.0:8765):
    /// the console's topics, as the logs carry them. Default: none.
    #[arg(long, value_name = "HOST:PORT", value_parser = robotx_link::foxglove::parse_addr)]
    foxglove: Option<std::net::SocketAddr>,
    /// With --config: open every device, report what each gives, and exit (no motor moves:
    /// the motor controller gets its set-up and zeros only). Exits non-zero if one fails.
    #[arg(long, requires = "config")]
    check: bool,
    /// With --check: seconds to listen to each device.
    #[arg(long, default_value_t = 3.0, requires = "check")]
    check_wait: f64,
}

/// `HOST:PORT` of a broker.
fn broker(s: &str) -> Result<(String, u16)> {
    let Some((h, p)) = s.rsplit_once(':') else { bail!("--robocommand must be HOST:PORT, got {s:?}") };
    let port: u16 = p.parse().with_context(|| format!("--robocommand {s:?}: the port"))?;
    if h.is_empty() || port == 0 {
        bail!("--robocommand must be HOST:PORT with a host and a port > 0, got {s:?}");
    }
    Ok((h.to_owned(), port))
}

/// `--foxglove`: the server on a thread of its own (a bad or busy address fails here), its URL
/// printed; the console's topics (`sim/*` never: the stack does not see the simulator's truth).
fn start_foxglove(
    bus: &BusConfig,
    addr: Option<std::net::SocketAddr>,
) -> Result<Option<robotx_link::foxglove::FoxgloveThread>> {
    let Some(addr) = addr else { return Ok(None) };
    let topics = robotx_link::bridge::console_topics();
    let f = robotx_link::foxglove::FoxgloveThread::start(bus, addr, &topics)
        .with_context(|| format!("--foxglove {addr}"))?;
    let any = if addr.ip().is_unspecified() { " (or this computer's address)" } else { "" };
    println!("foxglove: open connection {}{any} in Foxglove (Foxglove WebSocket), {} topics", f.url(), topics.len());
    Ok(Some(f))
}

/// Stops the Foxglove server and prints its counts; then, its bus handle gone, removes the run's
/// files if this process was the last on the bus (the run's own cleanup saw the server alive).
fn stop_foxglove(f: Option<robotx_link::foxglove::FoxgloveThread>, bus: &BusConfig) {
    if let Some(f) = f {
        let s = f.stats.clone();
        drop(f);
        bus.cleanup_if_unused();
        println!(
            "foxglove: {} messages seen, {} sent, {} refused",
            s.seen.load(Ordering::Relaxed),
            s.sent.load(Ordering::Relaxed),
            s.refused.load(Ordering::Relaxed)
        );
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run the simulated course under the deterministic LockStep executor and score it.
    Sim(Box<SimArgs>),
    /// Run the onboard stack under the Realtime executor over iceoryx2 (sensors from the
    /// drivers, or from `robotx sim --serve` in another process).
    Run(Box<RunArgs>),
    /// Validate a mission file, then dry-run it in the simulator and print the scorecard.
    CheckMission {
        /// The mission file (TOML).
        file: PathBuf,
        /// Course file (TOML); default: the embedded robotx2014 course.
        #[arg(long, conflicts_with = "random_course")]
        course: Option<PathBuf>,
        /// A random course from this seed instead.
        #[arg(long)]
        random_course: Option<u64>,
        /// Only validate, against the course's announcement: no dry run.
        #[arg(long)]
        no_run: bool,
    },
    /// Run the whole course on many random courses across the cores; a table per task, and CSV.
    Campaign {
        /// Seeds of the random courses, `A..B` (B excluded).
        #[arg(long, default_value = "0..100")]
        seeds: String,
        /// Courses run at once (default: the machine's cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Write one line per course here.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Mean wind speed, m/s.
        #[arg(long, default_value_t = 3.0)]
        wind: f64,
        /// The mission file; default: the embedded data/missions/default.toml.
        #[arg(long)]
        mission: Option<PathBuf>,
        /// The helm's parameters; default: the embedded data/helm/helm.toml.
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

/// A flag that SIGINT and SIGTERM set, so the recorder closes its file instead of dying.
fn stop_on_signals() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, stop.clone()).context("installing the stop signal handler")?;
    }
    Ok(stop)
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
        // Colour codes only for a person at a terminal: a piped or redirected log stays plain text.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()) && std::env::var_os("NO_COLOR").is_none())
        .init();
    let cli = Cli::parse();
    match cli.command {
        Command::Sim(a) => sim(*a, &cli.prefix),
        Command::Run(a) => run_onboard(*a, &cli.prefix),
        Command::CheckMission { file, course, random_course, no_run } => {
            check_mission(&file, course, random_course, no_run)
        }
        Command::Campaign { seeds, jobs, csv, wind, mission, helm_config } => {
            campaign(&seeds, jobs, csv, wind, mission, helm_config)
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

fn load_course(course: Option<&Path>, random: Option<u64>) -> Result<robotx_sim::Course> {
    use robotx_sim::{Catalogue, Course, WAMV_BEAM_M};
    Ok(match (course, random) {
        (Some(p), _) => Course::from_file(p, &Catalogue::robotx()?, WAMV_BEAM_M)?,
        (None, Some(s)) => Course::random(s),
        (None, None) => Course::robotx2014()?,
    })
}

fn load_plan(mission: Option<&Path>) -> Result<robotx_mission::MissionPlan> {
    Ok(match mission {
        Some(p) => robotx_mission::MissionPlan::from_file(p)?,
        None => robotx_mission::MissionPlan::from_toml_str(robotx_mission::DEFAULT_TOML)?,
    })
}

fn check_wind(wind: f64) -> Result<()> {
    if !(wind.is_finite() && (0.0..=30.0).contains(&wind)) {
        bail!("--wind must be within 0..=30 m/s, got {wind}");
    }
    Ok(())
}

/// The stack's configuration from the embedded defaults and the files given.
fn stack_config(f: &StackFiles) -> Result<robotx::stack::StackConfig> {
    let mut stack = robotx::stack::StackConfig::embedded()?;
    stack.plan = load_plan(f.mission.as_deref())?;
    if let Some(p) = &f.calib {
        stack.calib = robotx_calib::Calibration::from_file(p)?;
    }
    if let Some(p) = &f.lidar_config {
        stack.lidar = robotx_lidar::LidarConfig::from_file(p)?;
    }
    if let Some(p) = &f.acoustic_config {
        stack.acoustic = robotx_acoustic::AcousticConfig::from_file(p)?;
        stack.acoustic_from_file = true;
    }
    if let Some(p) = &f.helm_config {
        stack.helm = robotx_helm::HelmConfig::from_file(p)?;
    }
    Ok(stack)
}

fn run_onboard(a: RunArgs, prefix: &Option<String>) -> Result<()> {
    let boat = match &a.config {
        Some(p) => Some(robotx_drivers::boat::BoatConfig::from_file(p)?),
        None => None,
    };
    if let (true, Some(b)) = (a.check, &boat) {
        if !(a.check_wait.is_finite() && a.check_wait > 0.0 && a.check_wait <= 600.0) {
            bail!("--check-wait must be within 0..=600 s, got {}", a.check_wait);
        }
        println!("boat {}: checking its devices for {:.1} s", b.name, a.check_wait);
        let reports = robotx_drivers::boat::check_devices(b, Duration::from_secs_f64(a.check_wait));
        for r in &reports {
            println!("{r}");
        }
        let failed = reports.iter().filter(|r| !r.ok).count();
        if failed > 0 {
            bail!("{failed} of {} devices failed the check", reports.len());
        }
        println!("all {} devices ok", reports.len());
        return Ok(());
    }
    let stop = stop_on_signals()?;
    let exec = match &a.exec_config {
        Some(p) => robotx_bus::ExecConfig::load(p)?,
        None => robotx_bus::ExecConfig::default(),
    };
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0)
    {
        bail!("--duration must be a positive number of seconds, got {d}");
    }
    if !(a.summary_every.is_finite() && a.summary_every >= 0.0) {
        bail!("--summary-every must be a number of seconds >= 0, got {}", a.summary_every);
    }
    let o = robotx::onboard::OnboardOptions {
        bus: bus_config(prefix)?,
        exec,
        stack: stack_config(&a.files)?,
        wait_s: a.wait,
        duration_s: a.duration,
        summary_every_s: a.summary_every,
        robocommand: match &a.robocommand {
            Some(b) => {
                let (host, port) = broker(b)?;
                Some(robotx::onboard::RoboCommand { host, port, team: a.team.clone(), vehicle: a.vehicle.clone() })
            }
            None => None,
        },
        boat,
        shore_link: match &a.shore_link {
            Some(p) => Some(robotx_link::config::LinkConfig::from_file(p)?),
            None => None,
        },
    };
    let fox = start_foxglove(&o.bus, a.foxglove)?;
    let r = robotx::onboard::run_onboard(&o, &stop, |t, board| {
        println!("[{t:7.1} s] health\n{}", board.table());
    });
    stop_foxglove(fox, &o.bus);
    let r = r?;
    println!(
        "course {}: ran {:.1} s on the {} clock",
        r.course,
        r.run_s,
        if r.simulated_clock { "simulator's" } else { "wall" }
    );
    print!("{}", r.health.table());
    Ok(())
}

fn sim(a: SimArgs, prefix: &Option<String>) -> Result<()> {
    use robotx_sim::sensors::config::SensorConfig;
    check_wind(a.wind)?;
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0 && d <= 86_400.0)
    {
        bail!("--duration must be within 0..=86400 s, got {d}");
    }
    let course = load_course(a.course.as_deref(), a.random_course)?;
    let stack = stack_config(&a.files)?;
    let sensors = match (a.no_sensors, &a.sensors) {
        (true, _) => None,
        (false, Some(p)) => Some(SensorConfig::from_file(p)?),
        (false, None) => Some(SensorConfig::robotx()?),
    };
    for p in stack.plan.check_against(&course.briefing(robotx_sim::JudgeConfig::default().dock_dwell_s)) {
        tracing::warn!("mission plan: {p}");
    }
    let opts = robotx::run::RunOptions {
        course,
        duration_s: a.duration,
        wind_m_s: a.wind,
        seed: a.seed,
        sensors,
        stack,
        faults: Vec::new(),
        stop_when_done: !a.full_duration,
        dump_frames: a.dump_frames.clone().map(|d| (d, a.dump_interval)),
        record: a.record.clone(),
        record_topics: a.record_topics.clone(),
    };
    for t in &opts.record_topics {
        if !robotx_bus::log::is_known_topic(t) {
            bail!("--record-topic {t:?} is not a topic of the stack");
        }
    }
    println!("course {}: {} tasks, run time {:.0} s", opts.course.name, 5, opts.course.announcement.run_time_s);
    let progress = |e: &robotx::run::Event| {
        let word = match e.state {
            robotx_msgs::TaskState::Active => "started".to_owned(),
            s => format!("{s:?}").to_lowercase(),
        };
        let key = robotx_mission::plan::task_key(e.task);
        if e.detail.is_empty() || e.state == robotx_msgs::TaskState::Active {
            println!("[{:7.1} s] {key}: {word}", e.time_s);
        } else {
            println!("[{:7.1} s] {key}: {word}: {}", e.time_s, e.detail);
        }
    };
    let report = if a.serve {
        let stop = stop_on_signals()?;
        let robocommand = a.robocommand.as_deref().map(broker).transpose()?;
        let serve =
            robotx::serve::ServeOptions { run: opts.clone(), speed: a.speed, bus: bus_config(prefix)?, robocommand };
        println!(
            "serving on bus prefix {} at {}x real time; start the stack with `robotx run`",
            serve.bus.prefix, a.speed
        );
        let fox = start_foxglove(&serve.bus, a.foxglove)?;
        let served = robotx::serve::serve(&serve, &stop, progress);
        stop_foxglove(fox, &serve.bus);
        let (report, pacing) = served?;
        println!(
            "pacing: {} thrust commands from the stack, {} samples dropped, at most {:.2} s behind",
            pacing.thrust_received, pacing.dropped, pacing.max_behind_s
        );
        if let Some(c) = pacing.robocommand {
            println!(
                "robocommand: {} heartbeats, {} reports accepted, {} duplicates, {} seq violations, {} of another run, {} malformed",
                pacing.heartbeats, c.accepted, c.duplicates, c.seq_violations, c.other_run, c.malformed
            );
        }
        report
    } else {
        robotx::run::run(&opts, progress)?
    };
    print_summary(&report);
    if let Some(p) = &a.scorecard {
        std::fs::write(p, report.scorecard.to_json()?).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.plot {
        robotx::plot::draw(&opts.course, &report, p)?;
        println!("plot written to {}", p.display());
    }
    Ok(())
}

fn print_summary(r: &robotx::run::RunReport) {
    println!(
        "course {}: {:.0} s simulated in {:.2} s ({:.1}x real time){}",
        r.course,
        r.simulated_s,
        r.wall_s,
        r.simulated_s / r.wall_s.max(1e-9),
        if r.mission_done { ", mission through" } else { "" }
    );
    if let Some(n) = r.recorded {
        println!("recorded {n} messages");
    }
    let c = r.counts;
    if c.feature_lists > 0 {
        println!(
            "lidar: {} feature lists; tracking: {} tracks, {} gates seen",
            c.feature_lists,
            r.tracks.len(),
            r.gates.len()
        );
    }
    if c.colour_votes > 0 || c.placard_reads > 0 {
        println!(
            "vision: {} colour votes, placards read in {} frames, {} light sequences",
            c.colour_votes, c.placard_reads, c.light_sequences
        );
    }
    if let Some(d) = r.dock {
        println!(
            "dock: fitted at ({:.1}, {:.1}) m, yaw {:.1} deg, rms {:.2} m",
            d.pose.x,
            d.pose.y,
            d.pose.yaw.to_degrees(),
            d.rms_m
        );
    }
    match r.pinger {
        Some(p) => println!(
            "acoustics: {} bearings; pinger at ({:.1}, {:.1}) m from {} of them, 95 % ellipse semi-major {:.1} m{}",
            c.bearings,
            p.position.x,
            p.position.y,
            p.bearings,
            robotx_acoustic::fusion::ellipse::semi_major_95(p.covariance),
            if p.converged { ", converged" } else { "" }
        ),
        None if c.bearings > 0 => println!("acoustics: {} bearings, none fused", c.bearings),
        None => {}
    }
    for rep in &r.reports {
        let key = robotx_mission::plan::task_key(rep.task);
        println!("report {key}: {}{}", rep.text.as_str(), if rep.confidence == 0.0 { " (a guess)" } else { "" });
    }
    if !r.contacts.is_empty() {
        for c in &r.contacts {
            println!("contact with {} at {:.1} s", c.kind.as_str(), c.stamp.secs_f64());
        }
    }
    println!("{}", r.scorecard);
}

fn check_mission(file: &Path, course: Option<PathBuf>, random: Option<u64>, no_run: bool) -> Result<()> {
    let plan = load_plan(Some(file))?;
    let course = load_course(course.as_deref(), random)?;
    let brief = course.briefing(robotx_sim::JudgeConfig::default().dock_dwell_s);
    let problems = plan.check_against(&brief);
    println!(
        "{}: valid; order {:?}",
        file.display(),
        plan.order.iter().map(|t| robotx_mission::plan::task_key(*t)).collect::<Vec<_>>()
    );
    for p in &problems {
        println!("problem on course {}: {p}", course.name);
    }
    if !problems.is_empty() {
        bail!("{} problem(s) with {} on course {}", problems.len(), file.display(), course.name);
    }
    if no_run {
        return Ok(());
    }
    let mut stack = robotx::stack::StackConfig::embedded()?;
    stack.plan = plan;
    let opts = robotx::run::RunOptions {
        course,
        duration_s: None,
        wind_m_s: 3.0,
        seed: 1,
        sensors: Some(robotx_sim::sensors::config::SensorConfig::robotx()?),
        stack,
        faults: Vec::new(),
        stop_when_done: true,
        dump_frames: None,
        record: None,
        record_topics: Vec::new(),
    };
    let report = robotx::run::run(&opts, |e| {
        println!("[{:7.1} s] {}: {:?} {}", e.time_s, robotx_mission::plan::task_key(e.task), e.state, e.detail)
    })?;
    print_summary(&report);
    Ok(())
}

fn campaign(
    seeds: &str,
    jobs: Option<usize>,
    csv: Option<PathBuf>,
    wind: f64,
    mission: Option<PathBuf>,
    helm_config: Option<PathBuf>,
) -> Result<()> {
    check_wind(wind)?;
    let Some((a, b)) = seeds.split_once("..") else { bail!("--seeds must be A..B, got {seeds:?}") };
    let (a, b): (u64, u64) = (a.trim().parse().context("--seeds A")?, b.trim().parse().context("--seeds B")?);
    if b <= a {
        bail!("--seeds {a}..{b} is empty");
    }
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let mut stack = robotx::stack::StackConfig::embedded()?;
    stack.plan = load_plan(mission.as_deref())?;
    if let Some(p) = &helm_config {
        stack.helm = robotx_helm::HelmConfig::from_file(p)?;
    }
    let o = robotx::campaign::CampaignOptions {
        seeds: a..b,
        jobs,
        wind_m_s: wind,
        sensors: robotx_sim::sensors::config::SensorConfig::robotx()?,
        stack,
    };
    let bar = indicatif::ProgressBar::new(b - a);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} courses, eta {eta} {msg}")
            .map_err(|e| anyhow::anyhow!("{e}"))?,
    );
    let t0 = std::time::Instant::now();
    let results = robotx::campaign::run_campaign(&o, |_, _, r| {
        bar.inc(1);
        if !r.full() {
            let why = r.error.clone().unwrap_or_else(|| r.notes.join(" | "));
            // Printed whether or not the bar shows (it hides when the output is not a terminal).
            bar.suspend(|| println!("course {}: short of full points: {why}", r.seed));
        }
    });
    bar.finish_and_clear();
    println!("{} random courses (seeds {a}..{b}) in {:.0} s on {jobs} jobs", results.len(), t0.elapsed().as_secs_f64());
    print!("{}", robotx::campaign::table(&results));
    if let Some(p) = &csv {
        robotx::campaign::write_csv(&results, p)?;
        println!("one line per course in {}", p.display());
    }
    Ok(())
}

fn record(cfg: &BusConfig, out: &Path, duration: Option<f64>) -> Result<()> {
    let stop = stop_on_signals()?;
    let bus = Bus::new(cfg, "recorder").context("joining the bus")?;
    let rec = Recorder::create(out, RecorderOptions::default())?;
    let sink = rec.sink();
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be a positive number of seconds, got {d}");
        }
        let stop = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(d));
            stop.store(true, Ordering::Relaxed);
        });
    }
    tracing::info!(file = %out.display(), prefix = %cfg.prefix, "recording");
    let seen = record_bus(&bus, &sink, &stop)?;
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
