//! The boat's run in two processes: `robotx sim --serve` (the world, its sensors and the judge,
//! paced to the wall clock) and `robotx run` (the whole stack under the Realtime executor),
//! talking only over iceoryx2 on one bus prefix, in wall-clock time.

use robotx_bus::{BusConfig, CleanupGuard};
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn robotx() -> Command {
    Command::new(env!("CARGO_BIN_EXE_robotx"))
}

/// Kills a child left running when a test fails.
struct Reap(Option<Child>);

impl Drop for Reap {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Sends SIGTERM (the way an operator or systemd stops the stack) and collects the output.
fn terminate(mut r: Reap) -> (std::process::ExitStatus, String, String) {
    let mut c = r.0.take().expect("a running child");
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = c.try_wait().expect("waiting for robotx run") {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(20) {
            let _ = c.kill();
            break c.wait().expect("waiting for robotx run");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (mut out, mut err) = (String::new(), String::new());
    c.stdout.take().map(|mut s| s.read_to_string(&mut out));
    c.stderr.take().map(|mut s| s.read_to_string(&mut err));
    (status, out, err)
}

/// A broker of our own on a free loopback port, killed on drop.
struct Broker {
    child: Child,
    port: u16,
    _dir: tempfile::TempDir,
}

impl Broker {
    fn start() -> Broker {
        let bin = std::env::var("ROBOTX_MOSQUITTO").unwrap_or_else(|_| "/usr/sbin/mosquitto".into());
        assert!(
            std::path::Path::new(&bin).exists(),
            "mosquitto is not installed at {bin} (Debian: apt-get install mosquitto; CI installs it)"
        );
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let dir = tempfile::tempdir().unwrap();
        let conf = dir.path().join("mosquitto.conf");
        std::fs::write(&conf, format!("listener {port} 127.0.0.1\nallow_anonymous true\n")).unwrap();
        let child = Command::new(bin).arg("-c").arg(&conf).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
        let t0 = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(t0.elapsed() < Duration::from_secs(10), "mosquitto did not listen on {port}");
            std::thread::sleep(Duration::from_millis(50));
        }
        Broker { child, port, _dir: dir }
    }
}

impl Drop for Broker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// What the two processes printed.
struct Served {
    out: String,
    run_out: String,
    context: String,
    card: serde_json::Value,
    wall_s: f64,
}

/// `robotx sim --serve` and `robotx run` on one fresh bus prefix, the navigation task alone,
/// each with `extra` arguments; returns once the simulator is through and the stack stopped.
fn serve_navigation(sim_extra: &[&str], run_extra: &[&str]) -> Served {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let dir = tempfile::tempdir().unwrap();
    let mission = dir.path().join("navigation.toml");
    let default = include_str!("../data/missions/default.toml");
    let only_nav = default.replace(
        r#"order = ["navigation", "obstacles", "light_buoy", "docking", "acoustic"]"#,
        r#"order = ["navigation"]"#,
    );
    assert_ne!(only_nav, default, "the default mission's order line moved");
    std::fs::write(&mission, only_nav).unwrap();
    let card = dir.path().join("card.json");

    let sim = robotx()
        .args(["--prefix", &cfg.prefix, "sim", "--serve", "--duration", "150", "--seed", "3", "--scorecard"])
        .arg(&card)
        .args(sim_extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut sim = Reap(Some(sim));
    let stack = robotx()
        .args(["--prefix", &cfg.prefix, "run", "--wait", "30", "--summary-every", "20", "--mission"])
        .arg(&mission)
        .args(run_extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stack = Reap(Some(stack));

    let sim_child = sim.0.as_mut().unwrap();
    let t0 = Instant::now();
    let sim_status = loop {
        if let Some(s) = sim_child.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(240), "the served run took over 240 s");
        std::thread::sleep(Duration::from_millis(200));
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let (mut out, mut err) = (String::new(), String::new());
    sim_child.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    sim_child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    sim.0 = None;
    let (run_status, run_out, run_err) = terminate(stack);
    let context = format!("sim:\n{out}\n{err}\nrun:\n{run_out}\n{run_err}");
    assert!(sim_status.success(), "{context}");
    assert!(run_status.success(), "robotx run must stop cleanly on SIGTERM: {context}");
    let card: serde_json::Value = serde_json::from_slice(&std::fs::read(&card).unwrap()).unwrap();
    Served { out, run_out, context, card, wall_s }
}

/// The judges' card: the navigation task at its maximum and no contact anywhere; the run in
/// wall-clock time; the stack on the simulator's clock, every node reporting its health.
fn assert_navigation_full_points(s: &Served) {
    let (out, run_out, context) = (&s.out, &s.run_out, &s.context);
    let nav =
        s.card["tasks"].as_array().unwrap().iter().find(|t| t["task"] == "navigation").expect("navigation on the card");
    assert_eq!(nav["score"], nav["max"], "{context}");
    assert_eq!(nav["contacts"], 0, "{context}");
    assert!(!out.contains("contact with"), "{context}");
    assert!(out.contains("navigation: done"), "{context}");
    let simulated: f64 = out
        .lines()
        .find(|l| l.contains(" s simulated in "))
        .and_then(|l| l.split(" s simulated in ").next())
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("no run summary: {context}"));
    assert!(
        simulated > 40.0 && simulated <= s.wall_s + 1.0,
        "simulated {simulated} s in {} s wall: {context}",
        s.wall_s
    );
    assert!(run_out.contains("on the simulator's clock"), "{context}");
    for node in ["nav", "lidar", "tracking", "mission", "helm", "estop_chain"] {
        assert!(run_out.lines().any(|l| l.starts_with(node)), "{node} missing from the health table: {context}");
    }
    // Scan-to-thrust, measured by the e-stop chain on the simulator's clock.
    assert!(run_out.contains("scan-to-thrust: p50"), "{context}");
    // The stack drove the boat: thrust came over the bus.
    assert!(!out.contains("pacing: 0 thrust"), "{context}");
}

#[test]
fn the_navigation_task_at_full_points_with_the_stack_in_another_process() {
    let s = serve_navigation(&[], &[]);
    assert_navigation_full_points(&s);
    assert!(!s.out.contains("robocommand:"), "{}", s.context);
}

#[test]
fn the_same_run_judged_over_robocommand() {
    let broker = Broker::start();
    let at = format!("127.0.0.1:{}", broker.port);
    let s = serve_navigation(&["--robocommand", &at], &["--robocommand", &at, "--team", "mit", "--vehicle", "wamv"]);
    assert_navigation_full_points(&s);
    // The judges' counters: heartbeats at 2 Hz over the run, nothing out of order, malformed
    // or from another run.
    let line = s.out.lines().find(|l| l.starts_with("robocommand:")).unwrap_or_else(|| panic!("{}", s.context));
    let n = |what: &str| -> u64 {
        let i = line.find(what).unwrap_or_else(|| panic!("{what} in {line}"));
        line[..i].trim_end().rsplit([' ', ',']).next().and_then(|x| x.parse().ok()).unwrap_or_else(|| panic!("{line}"))
    };
    let beats = n(" heartbeats");
    assert!(beats as f64 >= 2.0 * 40.0, "{beats} heartbeats: {}", s.context);
    assert_eq!((n(" duplicates"), n(" seq violations"), n(" of another run"), n(" malformed")), (0, 0, 0, 0), "{line}");
    assert!(s.run_out.contains("on the simulator's clock"), "{}", s.context);
}
