//! FAILSAFE: the autonomy process is killed; the fake Roboteq, honouring `^RWD`, stops the
//! motors within 1 s.
//!
//! The parent test plugs in a fake controller and starts this same test binary again as a
//! child process running only [`failsafe_child`], which runs the real driver against the
//! fake's port and commands thrust. Once the fake's motors turn, the parent SIGKILLs the child
//! (no destructor, no last zero) and checks that the motors stopped within 1 s of the kill,
//! and not before it.

use robotx_drivers::roboteq::{FakeRoboteq, RoboteqConfig, RoboteqDriver};
use robotx_msgs::{Stamp, ThrustCommand, ThrustSource};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The port the child drives; set only in the child's environment.
const CHILD_PORT: &str = "ROBOTX_ROBOTEQ_FAILSAFE_PORT";
/// The child's commanded thrust, mapped with the default config.
const THRUST: (f32, f32) = (0.5, -0.25);
const OUTPUT: [i16; 2] = [500, -250];

/// The autonomy process of [`the_motors_stop_within_a_second_of_the_autonomy_being_killed`].
/// It does nothing, and passes at once, unless `ROBOTX_ROBOTEQ_FAILSAFE_PORT` is set, as only
/// that test sets it when it starts this binary again as its child; then it drives the
/// motors from the real driver until it is killed (or 60 s pass, should its parent be gone).
#[test]
fn failsafe_child() {
    let Ok(port) = std::env::var(CHILD_PORT) else { return };
    let driver = RoboteqDriver::spawn(RoboteqConfig { port, ..RoboteqConfig::default() }).unwrap();
    let t = ThrustCommand { left: THRUST.0, right: THRUST.1, ..ThrustCommand::zero(Stamp::ZERO, ThrustSource::Auto) };
    let end = Instant::now() + Duration::from_secs(60);
    while Instant::now() < end {
        driver.command(t);
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_motors_stop_within_a_second_of_the_autonomy_being_killed() {
    let dir = tempfile::tempdir().unwrap();
    let fake = FakeRoboteq::start(dir.path().join("roboteq")).unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "failsafe_child", "--nocapture", "--test-threads=1"])
        .env(CHILD_PORT, fake.port_name())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let turning = fake.wait_for(Duration::from_secs(20), |s| s.output == OUTPUT);
    if !turning {
        let _ = child.kill();
        panic!("the child never drove the motors: {:?}", fake.state());
    }
    assert_eq!(fake.state().watchdog_ms, 500, "the child set the watchdog");
    // Turning steadily for a while: the child refreshes the watchdog.
    std::thread::sleep(Duration::from_millis(700));
    assert_eq!(fake.motors(), OUTPUT);

    // SIGKILL: `Child::kill` on Unix.
    let killed_at = Instant::now();
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "killed: {status:?}");
    assert!(fake.wait_for(Duration::from_secs(3), |s| s.output == [0, 0]), "never stopped: {:?}", fake.state());
    let h = fake.history();
    let started = h.iter().position(|s| s.output == OUTPUT).unwrap();
    let stop = &h[started + 1];
    assert_eq!(stop.output, [0, 0], "{h:?}");
    assert!(stop.at > killed_at, "stopped before the kill: {h:?}");
    let after = stop.at.duration_since(killed_at);
    assert!(after < Duration::from_secs(1), "stopped {after:?} after the kill");
    assert!(fake.state().watchdog_tripped, "the watchdog stopped them, not a command");
    eprintln!("motors stopped {:.0} ms after the SIGKILL (watchdog 500 ms)", after.as_secs_f64() * 1e3);
}
