//! `robotx-gs`: the shore console. Connects to the boat's link (`robotx run --shore-link F` on
//! the boat, the same file here for the vehicle and the key), draws what it sends and sends the
//! operator's commands.

use anyhow::{Context, Result};
use clap::Parser;
use robotx_config::Config as _;
use robotx_groundstation::Console;
use robotx_groundstation::link::{Feed, LinkSink};
use robotx_link::config::LinkConfig;
use robotx_link::transport::{self, Endpoints};
use robotx_link::{Key, ShoreLink, Signer};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "robotx-gs", version, about = "robotx's shore console")]
struct Args {
    /// The link file the boat runs with (its vehicle and key file are used here).
    #[arg(long, value_name = "LINK.toml", required_unless_present = "replay")]
    link: Option<PathBuf>,
    /// The boat's zenoh endpoint, e.g. tcp/192.168.1.10:7447.
    #[arg(long, value_name = "ENDPOINT", required_unless_present = "replay")]
    connect: Option<String>,
    /// Replay an MCAP log instead (`robotx sim --record F`): a timeline, play/pause, speed;
    /// nothing is sent anywhere.
    #[arg(long, value_name = "LOG.mcap", conflicts_with_all = ["link", "connect"])]
    replay: Option<PathBuf>,
}

/// A replay's sink: a replay sends nothing (the console does not call it in replay mode).
struct Nowhere;

impl robotx_groundstation::CommandSink for Nowhere {
    fn send(&mut self, kind: robotx_link::CommandKind, _thrust: (f32, f32)) {
        tracing::debug!(?kind, "replay: not sent");
    }
}

struct Live {
    console: Console<LinkSink>,
    feed: Feed,
}

impl eframe::App for Live {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        while let Ok(r) = self.feed.rx.try_recv() {
            self.console.state.receive(&r, robotx_link::boat::utc_ns());
        }
        self.console.ui(ui);
    }
}

struct Replayed(Console<Nowhere>);

impl eframe::App for Replayed {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.0.ui(ui);
    }
}

fn window(app: Box<dyn eframe::App>) -> Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("robotx-gs"),
        ..Default::default()
    };
    eframe::run_native("robotx-gs", options, Box::new(move |_cc| Ok(app)))
        .map_err(|e| anyhow::anyhow!("the window: {e}"))
}

fn main() -> Result<()> {
    tracing_subscriber::fmt().with_env_filter(tracing_subscriber::EnvFilter::from_default_env()).init();
    let a = Args::parse();
    if let Some(p) = &a.replay {
        let log = robotx_bus::log::Log::read(p)?;
        let mut console = Console::new(Nowhere);
        console.replay = Some(robotx_groundstation::replay::Replay::new(log));
        return window(Box::new(Replayed(console)));
    }
    let (Some(link), Some(connect)) = (&a.link, &a.connect) else { anyhow::bail!("--link and --connect, or --replay") };
    let cfg = LinkConfig::from_file(link)?;
    let key = Key::from_file(cfg.key_id, &cfg.key_file)?;
    let session = transport::open(&Endpoints { listen: vec![], connect: vec![connect.clone()] })
        .with_context(|| format!("connecting to {connect}"))?;
    let feed = Feed::start(&session, &cfg.vehicle)?;
    let shore = ShoreLink::start(session, &cfg.vehicle)?;
    // Sequence numbers from the clock's microseconds: a restarted console keeps counting up.
    let first = (robotx_link::boat::utc_ns() / 1_000).max(0) as u64;
    let console = Console::new(LinkSink::new(Signer::new(key, first), shore));
    window(Box::new(Live { console, feed }))
}
