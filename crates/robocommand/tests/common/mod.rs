//! Test support: a real Debian `mosquitto` per test on a free loopback port, killed on drop.
#![allow(dead_code)]

use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Where Debian's package puts the broker; `ROBOTX_MOSQUITTO` overrides.
fn mosquitto_bin() -> PathBuf {
    if let Ok(p) = std::env::var("ROBOTX_MOSQUITTO") {
        return p.into();
    }
    for p in ["/usr/sbin/mosquitto", "/usr/bin/mosquitto"] {
        if Path::new(p).exists() {
            return p.into();
        }
    }
    panic!(
        "mosquitto is not installed: these tests need a real broker (Debian: apt-get install mosquitto; or set ROBOTX_MOSQUITTO)"
    );
}

/// A mosquitto on 127.0.0.1, its config and persistence in a temp dir so a restart keeps the
/// sessions. Dropping it kills the broker.
pub struct Broker {
    pub port: u16,
    dir: tempfile::TempDir,
    child: Option<Child>,
}

impl Broker {
    pub fn start() -> Broker {
        let port =
            TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a free port");
        let dir = tempfile::tempdir().expect("temp dir");
        let mut conf = format!(
            "listener {port} 127.0.0.1\nallow_anonymous true\npersistence true\npersistence_location {}/\nlog_dest file {}/mosquitto.log\nmax_queued_messages 100000\n",
            dir.path().display(),
            dir.path().display()
        );
        // Started as root (CI is), mosquitto drops to user `mosquitto`, which cannot write the
        // temp dir: no log and no saved sessions, so a restart would forget the judges'
        // subscription. Stay the user who owns the dir.
        // SAFETY: geteuid(2) has no preconditions and cannot fail.
        if unsafe { libc::geteuid() } == 0 {
            conf.push_str("user root\n");
        }
        std::fs::write(dir.path().join("mosquitto.conf"), conf).expect("writing the config");
        let mut b = Broker { port, dir, child: None };
        b.restart();
        b
    }

    /// (Re)starts the broker on the same port and persistence; waits until it listens.
    pub fn restart(&mut self) {
        assert!(self.child.is_none(), "broker already running");
        let child = Command::new(mosquitto_bin())
            .arg("-c")
            .arg(self.dir.path().join("mosquitto.conf"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("starting mosquitto: {e}"));
        self.child = Some(child);
        let end = Instant::now() + Duration::from_secs(10);
        while TcpStream::connect(("127.0.0.1", self.port)).is_err() {
            assert!(Instant::now() < end, "mosquitto did not listen on {} within 10 s: {}", self.port, self.log());
            std::thread::sleep(Duration::from_millis(20));
        }
        // A broker that cannot write its dir keeps running but saves no session.
        assert!(
            self.dir.path().join("mosquitto.log").exists(),
            "mosquitto cannot write {}: its sessions would not survive a restart",
            self.dir.path().display()
        );
    }

    /// Stops the broker as a restart would (SIGTERM: it saves its sessions) and waits.
    pub fn stop(&mut self) {
        if let Some(mut c) = self.child.take() {
            // SAFETY: kill(2) on the pid of a child we started and have not reaped.
            unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGTERM) };
            let end = Instant::now() + Duration::from_secs(5);
            loop {
                if let Ok(Some(_)) = c.try_wait() {
                    break;
                }
                if Instant::now() > end {
                    let _ = c.kill();
                    let _ = c.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    }

    pub fn log(&self) -> String {
        std::fs::read_to_string(self.dir.path().join("mosquitto.log")).unwrap_or_default()
    }
}

impl Drop for Broker {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Logs to the test's output (`RUST_LOG` filters).
pub fn init_tracing() {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()))
        .with_test_writer()
        .try_init();
}

/// A realistic briefing: the VRX origin, a 12-corner boundary, five tasks.
pub fn briefing() -> robotx_msgs::Briefing {
    use robotx_msgs::*;
    let mut b = Briefing {
        stamp: Stamp(1_700_000_000_123_456_789),
        course: FixedStr::truncated("sydney-2014-course-b"),
        origin: GeoOrigin { lat_deg: -33.724223, lon_deg: 150.679736, alt_m: 1.5 },
        run_time_s: 1800.0,
        gate_left: Colour::Green,
        gate_right: Colour::Red,
        pinger_hz: 37_500.0,
        dock_symbol: Shape::Triangle,
        dock_dwell_s: 5.0,
        entry_colour: Colour::Yellow,
        exit_colour: Colour::Blue,
        entry_area: Region::from_corners(&[[100.0, 10.0], [130.0, 10.0], [130.0, 30.0], [100.0, 30.0]]),
        exit_area: Region::from_corners(&[[160.0, 10.0], [190.0, 10.0], [190.0, 30.0], [175.0, 40.0], [160.0, 30.0]]),
        ..Default::default()
    };
    for k in 0..12 {
        let a = f64::from(k) * std::f64::consts::TAU / 12.0;
        b.boundary.push(Point2 { x: 150.0 + 180.0 * a.cos(), y: 60.0 + 120.0 * a.sin() }).unwrap();
    }
    let tasks = [
        (TaskId::Navigation, [[0.0, 0.0], [40.0, 0.0], [40.0, 30.0], [0.0, 30.0]], 300.0),
        (TaskId::Acoustic, [[50.0, 50.0], [90.0, 50.0], [90.0, 90.0], [50.0, 90.0]], 600.0),
        (TaskId::Docking, [[200.0, 80.0], [240.0, 80.0], [240.0, 110.0], [200.0, 110.0]], 450.5),
        (TaskId::LightBuoy, [[120.0, 120.0], [150.0, 120.0], [150.0, 150.0], [120.0, 150.0]], 240.0),
        (TaskId::Obstacles, [[100.0, 5.0], [190.0, 5.0], [190.0, 45.0], [100.0, 45.0]], 900.0),
    ];
    for (task, c, limit) in tasks {
        b.tasks.push(TaskBrief { task, area: Region::from_corners(&c), time_limit_s: limit }).unwrap();
    }
    b
}

/// Polls `f` until true or `timeout`.
pub fn wait(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while !f() {
        if Instant::now() > end {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    true
}
