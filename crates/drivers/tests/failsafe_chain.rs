//! The safety chain end to end, every link real but the two devices: a fake OCU on one
//! pseudo-terminal, the OCU link and node, the e-stop chain, the Roboteq node and driver, and
//! the fake Roboteq on another pseudo-terminal. In manual mode the sticks drive the motors; an
//! e-stop press stops them and sends `!EX`; a release sends `!MG` and they drive again; a lost
//! OCU heartbeat stops them within 1 s.

use robotx_bus::LockStep;
use robotx_drivers::estop::{ChainParams, EStopChain};
use robotx_drivers::ocu::{OcuConfig, OcuLink, OcuNode, sentence};
use robotx_drivers::roboteq::{FakeRoboteq, RoboteqConfig, RoboteqDriver, RoboteqNode};
use serialport::SerialPort;
use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// When the fake's motors last went to zero, s after `t0`.
fn last_stop(fake: &FakeRoboteq, t0: Instant) -> f64 {
    let h = fake.history();
    h.iter().rev().find(|h| h.output == [0, 0]).map(|h| h.at.duration_since(t0).as_secs_f64()).unwrap_or(f64::NAN)
}

#[test]
fn an_ocu_press_and_a_lost_ocu_stop_the_motors_in_manual_mode() {
    let dir = tempfile::tempdir().unwrap();
    let fake = FakeRoboteq::start(dir.path().join("roboteq")).unwrap();
    let driver = RoboteqDriver::spawn(RoboteqConfig { port: fake.port_name(), ..RoboteqConfig::default() }).unwrap();
    let (mut ocu, slave) = serialport::TTYPort::pair().unwrap();
    ocu.set_timeout(Duration::from_millis(5)).unwrap();
    let cfg = OcuConfig { port: slave.name().unwrap(), ..OcuConfig::default() };
    let (_link, ch) = OcuLink::start(&cfg).unwrap();

    // The operator: manual, sticks at half; release at 0.5 s; press at 2.0 s; button up and
    // release at 3.0 s; out of range from 4.5 s.
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let t0 = Instant::now();
    let operator = std::thread::spawn(move || {
        let (mut seq, mut released) = (0u32, [false; 2]);
        while !s.load(Ordering::Relaxed) {
            let t = t0.elapsed().as_secs_f64();
            seq += 1;
            let pressed = (2.0..3.0).contains(&t);
            let mut out =
                if t < 4.5 { sentence(&format!("RXOCU,{seq},{},M,500,500", u8::from(pressed))) } else { String::new() };
            for (i, at) in [0.5, 3.0].into_iter().enumerate() {
                if t >= at && !released[i] && t < 4.5 {
                    out.push_str(&sentence(&format!("RXREL,{seq}")));
                    released[i] = true;
                }
            }
            let _ = ocu.write_all(out.as_bytes());
            std::thread::sleep(Duration::from_millis(100));
        }
        drop(ocu);
    });

    let mut ls = LockStep::new();
    ls.add(OcuNode::new(ch, cfg.heartbeat_timeout_s)).unwrap();
    ls.add(EStopChain::new(ChainParams::default())).unwrap();
    ls.add(RoboteqNode::new(driver, Duration::from_millis(500))).unwrap();
    let mut run_to = |secs: f64| {
        while t0.elapsed().as_secs_f64() < secs {
            std::thread::sleep(Duration::from_millis(10));
            ls.run_until(robotx_msgs::Stamp::from_secs_f64(t0.elapsed().as_secs_f64()));
        }
    };
    run_to(0.45);
    assert_eq!(fake.motors(), [0, 0], "not released yet");
    run_to(1.9);
    assert_eq!(fake.motors(), [500, 500], "manual sticks after the release");
    run_to(2.6);
    assert_eq!(fake.motors(), [0, 0], "the press is obeyed in manual mode");
    let st = fake.state();
    assert!(st.estop, "the controller got !EX");
    let stopped = last_stop(&fake, t0);
    assert!((2.0..2.45).contains(&stopped), "stopped {stopped} s after start (pressed at 2.0)");
    run_to(2.95);
    assert_eq!(fake.motors(), [0, 0]);
    run_to(4.3);
    assert!(!fake.state().estop, "released with !MG");
    assert_eq!(fake.motors(), [500, 500]);
    run_to(6.0);
    assert_eq!(fake.motors(), [0, 0], "the OCU lost");
    let lost = last_stop(&fake, t0);
    // The last heartbeat left just before 4.5 s: stopped within 1 s of it (and a tick).
    assert!((4.9..5.6).contains(&lost), "stopped at {lost} s; the OCU fell silent at 4.5 s");
    assert!(fake.state().estop, "!EX on the lost heartbeat too");
    stop.store(true, Ordering::Relaxed);
    operator.join().unwrap();
}
