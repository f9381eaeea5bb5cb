//! The OCU over a serial radio link, faked on a pseudo-terminal, through the same port, thread,
//! node and e-stop chain as on the boat (LockStep, stepped at the wall's pace): the motors stay
//! off until the operator releases; the sticks drive in manual mode; a press is obeyed in manual
//! mode; a lost heartbeat stops the motors within 1 s and they stay stopped until a release;
//! corrupted lines are counted and never act.

use robotx_bus::LockStep;
use robotx_drivers::estop::{ChainParams, EStopChain};
use robotx_drivers::ocu::{OcuConfig, OcuLink, OcuNode, sentence};
use robotx_msgs::{EStop, EStopSource, ThrustCommand, ThrustSource, topic};
use serialport::SerialPort;
use std::cell::RefCell;
use std::io::{Read, Write};
use std::rc::Rc;
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// What the fake OCU sends each 0.1 s in a phase.
#[derive(Clone, Copy, Debug)]
enum Phase {
    /// Heartbeats: button, manual mode, sticks.
    Beat(bool, bool, i32, i32),
    /// Heartbeats, and a release first.
    Release(bool, i32, i32),
    /// Nothing (the radio out of range).
    Silent,
    /// Only corrupted lines.
    Garbage,
}

#[test]
fn the_ocu_keeps_the_motors_safe() {
    let (mut master, slave) = serialport::TTYPort::pair().expect("a pseudo-terminal pair");
    master.set_timeout(Duration::from_millis(5)).unwrap();
    let path = slave.name().expect("the slave's path");
    let cfg = OcuConfig { port: path, baud: 57_600, heartbeat_timeout_s: 1.0 };
    let (link, ch) = OcuLink::start(&cfg).unwrap();

    // The phases, 0.1 s apart: (from s, what).
    let plan: Vec<(f64, Phase)> = vec![
        (0.0, Phase::Beat(false, true, 500, 500)), // heard, manual, but never released: off
        (1.0, Phase::Release(true, 500, 500)),     // released: the sticks drive
        (2.0, Phase::Beat(true, true, 500, 500)),  // the button pressed in manual mode
        (2.5, Phase::Beat(false, true, 500, 500)), // button up: still off
        (3.0, Phase::Release(true, -300, 300)),    // released again
        (3.5, Phase::Release(false, 0, 0)),        // autonomy mode: no manual command
        (4.5, Phase::Garbage),                     // corrupted lines only: heartbeat lost
        (6.0, Phase::Beat(false, true, 200, 200)), // heard again: still off
        (7.0, Phase::Release(true, 200, 200)),     // released
        (7.5, Phase::Silent),                      // out of range: lost within 1 s
        (9.0, Phase::Beat(false, true, 200, 200)),
    ];
    let end = 9.5;
    let (done_tx, done_rx) = mpsc::channel::<()>();
    let t0 = Instant::now();
    let sender = std::thread::spawn(move || {
        let mut seq = 0u32;
        let mut released_in = None;
        let mut replies = Vec::new();
        let mut buf = [0u8; 256];
        while t0.elapsed().as_secs_f64() < end {
            let t = t0.elapsed().as_secs_f64();
            let (i, phase) =
                plan.iter().enumerate().rev().find(|(_, (from, _))| *from <= t).map(|(i, (_, p))| (i, *p)).unwrap();
            seq += 1;
            let beat = |estop: bool, manual: bool, l: i32, r: i32| {
                sentence(&format!("RXOCU,{seq},{},{},{l},{r}", u8::from(estop), if manual { 'M' } else { 'A' }))
            };
            let out = match phase {
                Phase::Beat(e, m, l, r) => beat(e, m, l, r),
                Phase::Release(m, l, r) => {
                    let mut s = beat(false, m, l, r);
                    if released_in != Some(i) {
                        // The release follows a heartbeat with the button up.
                        s.push_str(&sentence(&format!("RXREL,{seq}")));
                        released_in = Some(i);
                    }
                    s
                }
                Phase::Silent => String::new(),
                Phase::Garbage => {
                    let mut s = beat(false, true, 900, 900).replacen("900", "901", 1);
                    s.push_str("$RXREL,1*00\r\n\x00\x7f noise\r\n");
                    s
                }
            };
            master.write_all(out.as_bytes()).unwrap();
            if let Ok(n) = master.read(&mut buf) {
                replies.extend_from_slice(&buf[..n]);
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let _ = done_rx.recv_timeout(Duration::from_secs(5));
        // The master stays open until the node is done.
        drop(master);
        replies
    });

    let mut ls = LockStep::new();
    ls.add(OcuNode::new(ch, cfg.heartbeat_timeout_s)).unwrap();
    ls.add(EStopChain::new(ChainParams::default())).unwrap();
    let thrust: Rc<RefCell<Vec<(f64, ThrustCommand)>>> = Default::default();
    let estops: Rc<RefCell<Vec<(f64, EStop)>>> = Default::default();
    let (th, es) = (thrust.clone(), estops.clone());
    ls.tap::<topic::Thrust>(move |t, m| th.borrow_mut().push((t.secs_f64(), *m))).unwrap();
    ls.tap::<topic::EStop>(move |t, m| es.borrow_mut().push((t.secs_f64(), *m))).unwrap();
    // The executor's clock follows the wall: it runs to the wall's time every 10 ms.
    while t0.elapsed().as_secs_f64() < end {
        std::thread::sleep(Duration::from_millis(10));
        ls.run_until(robotx_msgs::Stamp::from_secs_f64(t0.elapsed().as_secs_f64()));
    }
    done_tx.send(()).unwrap();
    let replies = String::from_utf8_lossy(&sender.join().unwrap()).into_owned();

    let thrust = thrust.borrow();
    let estops = estops.borrow();
    let at = |t: f64| thrust.iter().rev().find(|(s, _)| *s <= t).map(|(_, c)| *c).unwrap();
    let off = |t: f64| {
        let c = at(t);
        c.left == 0.0 && c.right == 0.0 && c.source == ThrustSource::EStop
    };
    // Never released: off, though heard and in manual mode.
    for t in [0.3, 0.6, 0.95] {
        assert!(off(t), "{t}: {:?}", at(t));
    }
    let drive = |t: f64, l: f32, r: f32| {
        let c = at(t);
        assert_eq!((c.left, c.right, c.source), (l, r, ThrustSource::Manual), "at {t}");
    };
    drive(1.5, 0.5, 0.5);
    // Pressed at 2.0 s in manual mode: off within a heartbeat and two ticks.
    assert!(off(2.25) && off(2.9), "the press is obeyed in manual mode");
    drive(3.3, -0.3, 0.3);
    // Autonomy mode with no autonomy command: zero, but not the e-stop.
    let c = at(4.3);
    assert_eq!((c.left, c.source), (0.0, ThrustSource::Auto));
    // Garbage from 4.5 s: the last good heartbeat was just before; lost 1 s later (a tick).
    let lost = estops.iter().find(|(t, e)| *t > 4.5 && e.engaged).map(|(t, e)| (*t, *e)).unwrap();
    assert_eq!(lost.1.source, EStopSource::Watchdog);
    assert!(lost.0 > 5.3 && lost.0 < 5.7, "heartbeat loss engaged at {}", lost.0);
    assert!(off(5.8) && off(6.5) && off(6.9), "heard again at 6.0 s but not released");
    drive(7.3, 0.2, 0.2);
    // Silent from 7.5 s: stopped within 1 s of the last heartbeat.
    let lost = estops.iter().find(|(t, e)| *t > 7.5 && e.engaged).map(|(t, _)| *t).unwrap();
    assert!(lost > 8.3 && lost < 8.7, "silence engaged at {lost}");
    assert!(off(8.8) && off(9.4));
    // system/estop at 2 Hz at least.
    assert!(estops.len() >= 18, "{} e-stop messages", estops.len());

    let stats = link.stats();
    assert!(
        stats.refused.load(Ordering::Relaxed) >= 30,
        "the garbage lines counted: {}",
        stats.refused.load(Ordering::Relaxed)
    );
    // The OCU's display got the boat's state: killed, then manual.
    assert!(replies.contains(",K,1*") && replies.contains(",M,0*"), "status lines: {replies:.200}");
}
