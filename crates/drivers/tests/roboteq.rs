//! The Roboteq driver against the fake controller on a pty: set-up, thrust mapped to the
//! channels with the config's limits, stale commands zeroed then left to the watchdog,
//! telemetry parsed, malformed replies counted and survived, silence, the emergency stop, a
//! controller reset, and unplugging: the driver reconnects and resumes. Then the fake alone,
//! on a raw port, and the `roboteq` node on the bus.

use robotx_bus::LockStep;
use robotx_bus::testing::Script;
use robotx_drivers::estop::{ChainParams, EStopChain};
use robotx_drivers::roboteq::{Command, FakeRoboteq, RoboteqConfig, RoboteqDriver, RoboteqNode};
use robotx_msgs::{MotorTelemetry, Stamp, ThrustCommand, ThrustSource, topic};
use std::cell::RefCell;
use std::io::{Read, Write};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(5);

fn thrust(l: f32, r: f32) -> ThrustCommand {
    ThrustCommand { left: l, right: r, ..ThrustCommand::zero(Stamp::ZERO, ThrustSource::Auto) }
}

fn logs() {
    let _ = tracing_subscriber::fmt().with_test_writer().with_env_filter("robotx_drivers=info").try_init();
}

/// A fake at a link in a fresh directory.
fn fake() -> (tempfile::TempDir, FakeRoboteq) {
    logs();
    let dir = tempfile::tempdir().unwrap();
    let fake = FakeRoboteq::start(dir.path().join("roboteq")).unwrap();
    (dir, fake)
}

/// The autonomy's side: hands `thrust` to the driver every 50 ms until stopped.
struct Commander {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    cmd: Arc<std::sync::Mutex<ThrustCommand>>,
}

impl Commander {
    fn start(driver: &RoboteqDriver, t: ThrustCommand) -> Self {
        let (stop, cmd) = (Arc::new(AtomicBool::new(false)), Arc::new(std::sync::Mutex::new(t)));
        let (h, s, c) = (driver.handle(), stop.clone(), cmd.clone());
        let thread = std::thread::spawn(move || {
            while !s.load(Ordering::Relaxed) {
                h.command(*c.lock().unwrap());
                std::thread::sleep(Duration::from_millis(50));
            }
        });
        Self { stop, thread: Some(thread), cmd }
    }
    fn set(&self, t: ThrustCommand) {
        *self.cmd.lock().unwrap() = t;
    }
    fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap();
    }
}

/// Telemetry sent from now on until one satisfies `pred` (failing after `WAIT`).
fn telemetry_until(driver: &RoboteqDriver, mut pred: impl FnMut(&MotorTelemetry) -> bool) -> MotorTelemetry {
    // From now on: what queued before is not news.
    let mut last = driver.telemetry().try_iter().last();
    let end = Instant::now() + WAIT;
    while Instant::now() < end {
        if let Ok(t) = driver.telemetry().recv_timeout(Duration::from_millis(100)) {
            if pred(&t) {
                return t;
            }
            last = Some(t);
        }
    }
    panic!("no telemetry as wanted within {WAIT:?}; last {last:?}");
}

fn config(fake: &FakeRoboteq) -> RoboteqConfig {
    RoboteqConfig { port: fake.port_name(), ..RoboteqConfig::default() }
}

fn lines_since(fake: &FakeRoboteq, since: Instant) -> Vec<String> {
    fake.received().into_iter().filter(|r| r.at >= since).map(|r| r.line).collect()
}

#[test]
fn thrust_reaches_the_channels_mapped_and_limited_and_stale_commands_stop() {
    let (_dir, fake) = fake();
    let cfg = RoboteqConfig { left_channel: 2, max_command: 800, invert_right: true, deadband: 20, ..config(&fake) };
    let driver = RoboteqDriver::spawn(cfg).unwrap();
    assert!(fake.wait_for(WAIT, |s| !s.echo && s.watchdog_ms == 500), "set-up: {:?}", fake.state());
    // The set-up, in order, then zeros; nothing moved and no `!MG`.
    std::thread::sleep(Duration::from_millis(300));
    let first: Vec<String> = fake.received().into_iter().map(|r| r.line).take(4).collect();
    assert_eq!(first, ["^ECHOF 1", "^RWD 500", "!G 1 0", "!G 2 0"]);
    assert!(fake.history().iter().all(|s| s.output == [0, 0]), "{:?}", fake.history());

    let c = Commander::start(&driver, thrust(0.5, 1.0));
    // Right (channel 1) inverted at 800 full; left (channel 2) 0.5 of 800.
    assert!(fake.wait_for(WAIT, |s| s.output == [-800, 400]), "{:?}", fake.state());
    c.set(thrust(2.0, f32::NAN));
    assert!(fake.wait_for(WAIT, |s| s.output == [0, 800]), "clamped, NaN is 0: {:?}", fake.state());
    c.set(thrust(-0.02, -0.3));
    assert!(fake.wait_for(WAIT, |s| s.output == [240, 0]), "deadband: {:?}", fake.state());
    // Steady writes keep the watchdog from tripping while commands are fresh.
    std::thread::sleep(Duration::from_millis(1200));
    assert!(!fake.state().watchdog_tripped);
    assert!(!fake.received().iter().any(|r| r.command == Some(Command::ReleaseStop)), "never !MG");

    // Stale: the driver writes zero once and stops writing `!`, so the watchdog runs out.
    c.stop();
    let stopped = Instant::now();
    assert!(fake.wait_for(Duration::from_secs(2), |s| s.output == [0, 0] && !s.watchdog_tripped));
    let zeroed = fake.history().last().unwrap().at;
    assert!(zeroed.duration_since(stopped) < Duration::from_millis(900), "{:?}", zeroed.duration_since(stopped));
    assert!(fake.wait_for(Duration::from_secs(2), |s| s.watchdog_tripped), "the controller's watchdog acts too");
    std::thread::sleep(Duration::from_millis(300));
    let bangs: Vec<_> = fake.received().into_iter().filter(|r| r.line.starts_with('!')).collect();
    let last = bangs.last().unwrap();
    assert_eq!(last.line, "!G 2 0");
    assert!(fake.received().last().unwrap().at.duration_since(last.at) > Duration::from_millis(500), "queries go on");
    let t = telemetry_until(&driver, |t| !t.commanding);
    assert_eq!((t.command, t.connected, t.malformed), ([0, 0], true, 0));
}

#[test]
fn telemetry_is_parsed_and_malformed_replies_are_counted_never_fatal() {
    let (_dir, fake) = fake();
    fake.modify(|s| {
        s.battery_dv = 251;
        s.internal_dv = 249;
        s.faults = 1;
    });
    let driver = RoboteqDriver::spawn(config(&fake)).unwrap();
    let c = Commander::start(&driver, thrust(0.5, -0.25));
    let t = telemetry_until(&driver, |t| t.valid && t.amps == [15.0, -7.5]);
    assert_eq!((t.battery_v, t.internal_v, t.fault_flags), (25.1, 24.9, 1));
    assert_eq!((t.connected, t.commanding, t.command, t.malformed, t.rejected), (true, true, [500, -250], 0, 0));
    assert!(t.stamp.0 > 0);

    // An overlong line, bytes outside ASCII and a stray `-`; then garbage in place of 7
    // replies.
    let mut raw = vec![b'x'; 100];
    raw.extend_from_slice(b"\r\xff\xfeA=1:2\r-\r");
    fake.send_raw(&raw);
    let t = telemetry_until(&driver, |t| t.malformed >= 2 && t.rejected >= 1);
    assert_eq!((t.malformed, t.rejected), (2, 1));
    fake.inject_garbage(7);
    let t = telemetry_until(&driver, |t| t.malformed >= 9);
    std::thread::sleep(Duration::from_millis(500));
    let t2 = telemetry_until(&driver, |_| true);
    assert_eq!((t.malformed, t2.malformed, t2.rejected), (9, 9, 1), "each counted once");
    // Still connected, still parsing, the motors still commanded.
    fake.modify(|s| s.battery_dv = 240);
    let t = telemetry_until(&driver, |t| t.battery_v == 24.0);
    assert_eq!((t.connected, t.reconnects), (true, 0));
    assert_eq!(fake.motors(), [500, -250]);

    // Silence: still connected, the reply age grows; the motors obey all the same.
    fake.set_mute(true);
    c.set(thrust(0.1, 0.1));
    let t = telemetry_until(&driver, |t| t.reply_age_s > 1.0);
    assert!(t.connected);
    assert_eq!(fake.motors(), [100, 100]);
    fake.set_mute(false);
    telemetry_until(&driver, |t| t.reply_age_s < 0.3);
    c.stop();
}

#[test]
fn the_driver_reconnects_after_an_unplug_and_resumes() {
    let (_dir, mut fake) = fake();
    let driver = RoboteqDriver::spawn(config(&fake)).unwrap();
    let c = Commander::start(&driver, thrust(0.3, 0.3));
    assert!(fake.wait_for(WAIT, |s| s.output == [300, 300]));

    // The device path vanishes (the pty still open): the driver lets go.
    std::fs::remove_file(fake.path()).unwrap();
    telemetry_until(&driver, |t| !t.connected);
    // Unplugged for 1.5 s: the controller's watchdog stops the motors meanwhile.
    fake.unplug();
    assert!(fake.wait_for(Duration::from_secs(2), |s| s.watchdog_tripped && s.output == [0, 0]));
    std::thread::sleep(Duration::from_millis(1000));
    let replug = Instant::now();
    fake.replug().unwrap();
    assert!(fake.wait_for(WAIT, |s| s.output == [300, 300]), "resumed: {:?}", fake.state());
    let resumed = Instant::now();
    assert!(resumed.duration_since(replug) < Duration::from_millis(1500), "{:?}", resumed.duration_since(replug));
    let t = telemetry_until(&driver, |t| t.connected && t.valid);
    assert_eq!(t.reconnects, 1);
    let again = lines_since(&fake, replug);
    assert_eq!(&again[..2], ["^ECHOF 1", "^RWD 500"], "set-up sent again: {again:?}");

    // Pulled outright (read and write errors), and back.
    fake.unplug();
    telemetry_until(&driver, |t| !t.connected);
    fake.replug().unwrap();
    assert!(fake.wait_for(WAIT, |s| !s.watchdog_tripped && s.output == [300, 300]));
    let t = telemetry_until(&driver, |t| t.connected && t.valid);
    assert_eq!((t.reconnects, t.malformed), (2, 0));
    c.stop();
}

#[test]
fn the_emergency_stop_holds_across_commands_and_reconnects_until_released() {
    let (_dir, mut fake) = fake();
    let driver = RoboteqDriver::spawn(config(&fake)).unwrap();
    let c = Commander::start(&driver, thrust(0.4, 0.4));
    assert!(fake.wait_for(WAIT, |s| s.output == [400, 400]));
    assert!(driver.handle().emergency_stop());
    assert!(fake.wait_for(WAIT, |s| s.estop && s.output == [0, 0]));
    let t = telemetry_until(&driver, |t| t.fault_flags & 16 != 0);
    assert!(t.estop_requested);
    // `!G` still goes out and is taken; the motors stay stopped.
    let since = Instant::now();
    std::thread::sleep(Duration::from_millis(400));
    assert!(lines_since(&fake, since).iter().any(|l| l == "!G 1 400"));
    assert_eq!(fake.motors(), [0, 0]);

    // The controller power-cycles while unplugged: the driver stops it again at the open.
    fake.unplug();
    telemetry_until(&driver, |t| !t.connected);
    fake.reset();
    assert!(!fake.state().estop);
    fake.replug().unwrap();
    assert!(fake.wait_for(WAIT, |s| s.estop && !s.echo), "{:?}", fake.state());
    std::thread::sleep(Duration::from_millis(300));
    assert!(fake.history().iter().rev().take_while(|s| s.at > since).all(|s| s.output == [0, 0]));

    assert!(driver.handle().release_emergency_stop());
    assert!(fake.wait_for(WAIT, |s| !s.estop && s.output == [400, 400]));
    telemetry_until(&driver, |t| !t.estop_requested && t.fault_flags & 16 == 0);
    c.stop();
}

#[test]
fn a_controller_reset_is_noticed_by_its_echo_and_the_set_up_sent_again() {
    let (_dir, fake) = fake();
    let driver = RoboteqDriver::spawn(config(&fake)).unwrap();
    let c = Commander::start(&driver, thrust(-0.2, 0.2));
    assert!(fake.wait_for(WAIT, |s| s.output == [-200, 200] && !s.echo));
    std::thread::sleep(Duration::from_millis(1200));
    fake.reset();
    assert!(fake.wait_for(WAIT, |s| !s.echo && s.watchdog_ms == 500 && s.output == [-200, 200]));
    let t = telemetry_until(&driver, |t| t.valid);
    assert_eq!((t.malformed, t.reconnects), (0, 0), "echoes are replies, not garbage");
    c.stop();
}

#[test]
fn dropping_the_driver_zeroes_the_motors() {
    let (_dir, fake) = fake();
    let driver = RoboteqDriver::spawn(config(&fake)).unwrap();
    let c = Commander::start(&driver, thrust(0.7, 0.7));
    assert!(fake.wait_for(WAIT, |s| s.output == [700, 700]));
    c.stop();
    // Still fresh (the stale zero would come 0.5 s after the last command): this zero is
    // the shutdown's.
    let t = Instant::now();
    drop(driver);
    assert!(fake.wait_for(Duration::from_millis(300), |s| s.output == [0, 0]));
    assert!(t.elapsed() < Duration::from_millis(300), "{:?}", t.elapsed());
}

/// Reads from `port` until `want` has come (or 2 s pass).
fn expect(port: &mut serialport::TTYPort, want: &str) {
    let end = Instant::now() + Duration::from_secs(2);
    let mut got = Vec::new();
    let mut buf = [0u8; 256];
    while got.len() < want.len() && Instant::now() < end {
        if let Ok(n) = port.read(&mut buf) {
            got.extend_from_slice(&buf[..n]);
        }
    }
    assert_eq!(String::from_utf8_lossy(&got), want);
}

#[test]
fn the_fake_behaves_like_the_manual_on_a_raw_port() {
    let (_dir, fake) = fake();
    let mut p = serialport::new(fake.port_name(), 115_200).timeout(Duration::from_millis(50)).open_native().unwrap();
    fn say(p: &mut serialport::TTYPort, cmd: &str, want: &str) {
        p.write_all(format!("{cmd}\r").as_bytes()).unwrap();
        expect(p, want);
    }
    // Echo on at power-on.
    say(&mut p, "?A", "?A\rA=0:0\r");
    say(&mut p, "^ECHOF 1", "^ECHOF 1\r+\r");
    say(&mut p, "?V", "V=245:246:4730\r");
    say(&mut p, "!G 1 500", "+\r");
    assert_eq!(fake.motors(), [500, 0]);
    say(&mut p, "?A", "A=150:0\r");
    // The default watchdog, 1000 ms, runs out; the next `!` resumes the commands.
    assert!(fake.wait_for(Duration::from_millis(1500), |s| s.watchdog_tripped && s.output == [0, 0]));
    say(&mut p, "!G 2 -100", "+\r");
    assert_eq!(fake.motors(), [500, -100]);
    // Emergency stop: `!G` taken, the motors stay at 0 until `!MG`.
    say(&mut p, "!EX", "+\r");
    say(&mut p, "!G 1 700", "+\r");
    assert_eq!(fake.motors(), [0, 0]);
    say(&mut p, "?FF", "FF=16\r");
    say(&mut p, "!MG", "+\r");
    assert_eq!(fake.motors(), [700, -100]);
    say(&mut p, "!MS", "+\r");
    assert_eq!(fake.motors(), [0, 0]);
    // Refusals.
    say(&mut p, "!G 3 5", "-\r");
    say(&mut p, "HELLO", "-\r");
    say(&mut p, "^RWD 0", "+\r");
    assert_eq!(fake.state().watchdog_ms, 0);
    let h = fake.history();
    let outputs: Vec<[i16; 2]> = h.iter().map(|s| s.output).collect();
    assert_eq!(outputs, [[0, 0], [500, 0], [0, 0], [500, -100], [0, 0], [700, -100], [0, 0]]);
}

/// Runs `ls` for `secs` of simulated time at about wall-clock pace (the driver's thread and
/// the fake live on the wall clock).
fn run_paced(ls: &mut LockStep, secs: f64) {
    let step = Duration::from_millis(10);
    let start = Instant::now();
    let mut k = 0u32;
    while f64::from(k) * 0.01 < secs {
        ls.run_for(step);
        k += 1;
        let due = start + step * k;
        if let Some(d) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
}

#[test]
fn the_node_drives_the_motors_from_the_estop_chain_and_publishes_telemetry() {
    let (_dir, fake) = fake();
    let driver = RoboteqDriver::spawn(config(&fake)).unwrap();
    let mut ls = LockStep::new();
    // The autonomy asks 0.6/-0.6 for 2 s, then falls silent.
    ls.add(Script::<topic::ThrustAuto>::new("helm", Duration::from_millis(100), |t| {
        (t.secs_f64() < 2.0).then(|| thrust(0.6, -0.6))
    }))
    .unwrap();
    ls.add(EStopChain::new(ChainParams::default())).unwrap();
    ls.add(RoboteqNode::new(driver, Duration::from_millis(500))).unwrap();
    let seen: Rc<RefCell<Vec<MotorTelemetry>>> = Default::default();
    let s = seen.clone();
    ls.tap::<topic::Motors>(move |_, m| s.borrow_mut().push(*m)).unwrap();
    run_paced(&mut ls, 1.5);
    assert_eq!(fake.motors(), [600, -600]);
    run_paced(&mut ls, 1.5);
    // The chain's own timeout gives zero; the node hands it on, so the watchdog never trips.
    assert_eq!(fake.motors(), [0, 0]);
    assert!(!fake.state().watchdog_tripped);
    let seen = seen.borrow();
    assert!(seen.len() >= 20, "10 Hz telemetry: {}", seen.len());
    let last = seen.last().unwrap();
    assert!(last.connected && last.valid && last.commanding, "{last:?}");
    assert!(last.stamp.secs_f64() > 2.5 && last.stamp.secs_f64() <= 3.0 + 1e-9, "the run's clock: {:?}", last.stamp);
    assert!(seen.iter().any(|t| t.command == [600, -600] && t.amps == [18.0, -18.0]));
}

#[test]
fn the_node_commands_zero_when_control_thrust_falls_silent() {
    let (_dir, fake) = fake();
    let driver = RoboteqDriver::spawn(config(&fake)).unwrap();
    let mut ls = LockStep::new();
    // Standing in for the e-stop chain: 0.5/0.5 for 1 s, then nothing.
    ls.add(Script::<topic::Thrust>::new("chain", Duration::from_millis(50), |t| {
        (t.secs_f64() < 1.0).then(|| thrust(0.5, 0.5))
    }))
    .unwrap();
    let node = RoboteqNode::new(driver, Duration::from_millis(300));
    ls.add(node).unwrap();
    run_paced(&mut ls, 0.9);
    assert_eq!(fake.motors(), [500, 500]);
    let silent_from = Instant::now() + Duration::from_millis(100);
    run_paced(&mut ls, 1.0);
    assert_eq!(fake.motors(), [0, 0]);
    let zeroed = fake.history().last().unwrap().at;
    assert!(zeroed > silent_from && zeroed.duration_since(silent_from) < Duration::from_millis(600));
    // Zero is commanded, not left to the watchdog: `!G 1 0` keeps coming.
    let since = Instant::now();
    run_paced(&mut ls, 0.7);
    assert!(!fake.state().watchdog_tripped);
    assert!(lines_since(&fake, since).iter().filter(|l| *l == "!G 1 0").count() >= 5);
}
