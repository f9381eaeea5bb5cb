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
    #[arg(long, value_name = "LINK.toml")]
    link: PathBuf,
    /// The boat's zenoh endpoint, e.g. tcp/192.168.1.10:7447.
    #[arg(long, value_name = "ENDPOINT")]
    connect: String,
}

struct App {
    console: Console<LinkSink>,
    feed: Feed,
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        while let Ok((topic, bytes)) = self.feed.rx.try_recv() {
            self.console.state.apply(&topic, &bytes);
        }
        self.console.ui(ui);
    }
}

fn main() -> Result<()> {
    tracing_subscriber::fmt().with_env_filter(tracing_subscriber::EnvFilter::from_default_env()).init();
    let a = Args::parse();
    let cfg = LinkConfig::from_file(&a.link)?;
    let key = Key::from_file(cfg.key_id, &cfg.key_file)?;
    let session = transport::open(&Endpoints { listen: vec![], connect: vec![a.connect.clone()] })
        .with_context(|| format!("connecting to {}", a.connect))?;
    let feed = Feed::start(&session, &cfg.vehicle).map_err(anyhow::Error::msg)?;
    let link = ShoreLink::start(session, &cfg.vehicle)?;
    // Sequence numbers from the clock's microseconds: a restarted console keeps counting up.
    let first = (robotx_link::boat::utc_ns() / 1_000).max(0) as u64;
    let console = Console::new(LinkSink::new(Signer::new(key, first), link));
    eframe::run_native(
        "robotx-gs",
        eframe::NativeOptions::default(),
        Box::new(move |_cc| Ok(Box::new(App { console, feed }))),
    )
    .map_err(|e| anyhow::anyhow!("the window: {e}"))
}
