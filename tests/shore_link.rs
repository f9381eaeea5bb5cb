//! The shore link in the boat's real run: `robotx sim --serve` and `robotx run --shore-link F`
//! in two processes, and this test as the console on a zenoh peer of its own. The boat's
//! navigation state arrives over zenoh; the console takes the boat in manual mode and its thrust
//! reaches `control/thrust`; silence zeroes it within a second; an e-stop reaches the motors
//! within 100 ms.

use robotx_bus::log::FixedFormat;
use robotx_bus::{Bus, BusConfig, CleanupGuard};
use robotx_link::transport::{self, Endpoints};
use robotx_link::zenoh::Wait;
use robotx_link::{CommandKind, Key, ShoreLink, Signer};
use robotx_msgs::{ThrustSource, topic};
use std::os::unix::fs::PermissionsExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Reap(Child);

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn robotx() -> Command {
    Command::new(env!("CARGO_BIN_EXE_robotx"))
}

fn wait_for(
    sub: &mut robotx_bus::Subscriber<topic::Thrust>,
    limit: Duration,
    mut until: impl FnMut(&robotx_msgs::ThrustCommand) -> bool,
) -> Option<Duration> {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        let mut hit = false;
        sub.drain(|c| hit |= until(c)).unwrap();
        if hit {
            return Some(t0.elapsed());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

#[test]
fn the_console_watches_drives_and_stops_the_boat_over_zenoh() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let dir = tempfile::tempdir().unwrap();
    let key_file = dir.path().join("shore.key");
    std::fs::write(&key_file, "5a".repeat(32)).unwrap();
    std::fs::set_permissions(&key_file, std::fs::Permissions::from_mode(0o600)).unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let link = dir.path().join("link.toml");
    std::fs::write(
        &link,
        format!(
            "vehicle = \"wamv\"\nlisten = [\"tcp/127.0.0.1:{port}\"]\nkey_file = \"{}\"\n\
             out = [{{ topic = \"nav/state\", rate_hz = 5.0 }}]\n",
            key_file.display()
        ),
    )
    .unwrap();
    let _sim = Reap(
        robotx()
            .args(["--prefix", &cfg.prefix, "sim", "--serve", "--duration", "60", "--seed", "4"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let _run = Reap(
        robotx()
            .args(["--prefix", &cfg.prefix, "run", "--wait", "30", "--shore-link"])
            .arg(&link)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );

    // The console's peer; the boat's state over zenoh once the stack is up.
    let session =
        transport::open(&Endpoints { listen: vec![], connect: vec![format!("tcp/127.0.0.1:{port}")] }).unwrap();
    let navs = session.declare_subscriber("robotx/wamv/bus/nav/state").wait().unwrap();
    let t0 = Instant::now();
    let nav = loop {
        if let Ok(Some(s)) = navs.recv_timeout(Duration::from_millis(200)) {
            break <topic::NavState as FixedFormat>::decode(&s.payload().to_bytes()).unwrap();
        }
        assert!(t0.elapsed() < Duration::from_secs(90), "no navigation state over zenoh");
    };
    assert!(nav.valid, "{nav:?}");

    let shore = ShoreLink::start(session.clone(), "wamv").unwrap();
    let mut console = Signer::new(Key::new(1, &[0x5a; 32]).unwrap(), 1);
    let utc = robotx_link::boat::utc_ns;
    let monitor = Bus::new(&cfg, "monitor").unwrap();
    let mut thrust = monitor.subscriber::<topic::Thrust>().unwrap();

    // Manual: the console's 0.3 reaches the motors.
    shore.send(&console.sign(CommandKind::Manual, (0.0, 0.0), utc())).unwrap();
    let mut manual = None;
    for _ in 0..40 {
        shore.send(&console.sign(CommandKind::Thrust, (0.3, 0.3), utc())).unwrap();
        if let Some(d) = wait_for(&mut thrust, Duration::from_millis(50), |c| {
            c.source == ThrustSource::Manual && c.left == 0.3 && c.right == 0.3
        }) {
            manual = Some(d);
            break;
        }
    }
    assert!(manual.is_some(), "the console's thrust never reached control/thrust");
    // Silence: zero within a second, and the autonomy does not take over.
    let zero = wait_for(&mut thrust, Duration::from_secs(3), |c| c.left == 0.0 && c.right == 0.0);
    assert!(zero.is_some_and(|d| d <= Duration::from_secs(1)), "zero after {zero:?}");
    // An e-stop: at the motors within 100 ms.
    let sent = Instant::now();
    shore.send(&console.sign(CommandKind::EStop, (0.0, 0.0), utc())).unwrap();
    let stop = wait_for(&mut thrust, Duration::from_secs(2), |c| c.source == ThrustSource::EStop);
    assert!(stop.is_some(), "the e-stop never reached control/thrust");
    let latency = sent.elapsed();
    assert!(latency < Duration::from_millis(100), "e-stop to control/thrust {latency:?}");
}
