//! The e-stop chain under LockStep: the autonomy's thrust passes; a manual command overrides
//! it; silence stops the motors within the timeout; an engaged e-stop stops them whatever
//! else comes; a required heartbeat, lost, stops them.

use robotx_bus::LockStep;
use robotx_bus::testing::Script;
use robotx_drivers::estop::{ChainParams, EStopChain};
use robotx_msgs::{EStop, EStopSource, Heartbeat, Stamp, ThrustCommand, ThrustSource, topic};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

fn cmd(l: f32, r: f32) -> ThrustCommand {
    ThrustCommand { stamp: Stamp::ZERO, left: l, right: r, source: ThrustSource::Auto, scan_stamp: Stamp::ZERO }
}

#[test]
fn the_chain_passes_overrides_and_stops() {
    let mut ls = LockStep::new();
    // Autonomy 0.5/0.5 for the first 3 s, then silent; manual -0.2/0.2 from 1 to 2 s; the
    // e-stop engaged from 4 s, while the autonomy speaks again from 4 s (and NaN at 5 s).
    let ms = 100_000_000i64;
    ls.add(Script::<topic::ThrustAuto>::new("auto", Duration::from_millis(100), move |t| {
        let k = t.0 / ms;
        match k {
            0..30 => Some(cmd(0.5, 0.5)),
            40..50 => Some(cmd(0.5, 0.5)),
            50.. => Some(cmd(f32::NAN, 2.0)),
            _ => None,
        }
    }))
    .unwrap();
    ls.add(Script::<topic::ThrustManual>::new("ocu", Duration::from_millis(100), move |t| {
        (10..20).contains(&(t.0 / ms)).then(|| ThrustCommand { source: ThrustSource::Manual, ..cmd(-0.2, 0.2) })
    }))
    .unwrap();
    ls.add(Script::<topic::EStop>::new("button", Duration::from_millis(500), move |t| {
        (t.0 >= 45 * ms).then(|| EStop { engaged: true, source: EStopSource::Onboard, ..Default::default() })
    }))
    .unwrap();
    ls.add(EStopChain::new(ChainParams::default())).unwrap();
    let seen: Rc<RefCell<Vec<(f64, ThrustCommand)>>> = Default::default();
    let s = seen.clone();
    ls.tap::<topic::Thrust>(move |t, m| s.borrow_mut().push((t.secs_f64(), *m))).unwrap();
    ls.run_for(Duration::from_secs(6));
    let seen = seen.borrow();
    let at = |t: f64| seen.iter().rev().find(|(s, _)| *s <= t + 1e-9).map(|(_, c)| *c).unwrap();
    assert!(seen.len() >= 115, "20 Hz: {}", seen.len());
    assert_eq!((at(0.5).left, at(0.5).source), (0.5, ThrustSource::Auto));
    assert_eq!((at(1.5).left, at(1.5).right, at(1.5).source), (-0.2, 0.2, ThrustSource::Manual));
    assert_eq!((at(2.5).left, at(2.5).source), (0.5, ThrustSource::Auto), "the override ended");
    // Silent from 3 s: zero within the 0.5 s timeout (and a tick).
    assert_eq!(at(2.9).left, 0.5);
    assert_eq!((at(3.6).left, at(3.6).right), (0.0, 0.0));
    // The autonomy speaks at 4 s, the e-stop engages at 4.5 s: zero from then on, marked.
    assert_eq!(at(4.2).left, 0.5);
    for t in [4.6, 5.0, 5.5, 5.95] {
        assert_eq!((at(t).left, at(t).right, at(t).source), (0.0, 0.0, ThrustSource::EStop), "{t}");
    }

    // A required heartbeat: present for 1 s, then lost.
    let mut ls = LockStep::new();
    ls.add(Script::<topic::ThrustAuto>::new("auto", Duration::from_millis(100), |_| Some(cmd(f32::NAN, 0.3)))).unwrap();
    ls.add(Script::<topic::Heartbeat>::new("shore", Duration::from_millis(250), move |t| {
        (t.0 < 10 * ms).then(Heartbeat::default)
    }))
    .unwrap();
    ls.add(EStopChain::new(ChainParams { heartbeat_timeout_s: Some(1.0), ..Default::default() })).unwrap();
    let seen: Rc<RefCell<Vec<(f64, ThrustCommand)>>> = Default::default();
    let s = seen.clone();
    ls.tap::<topic::Thrust>(move |t, m| s.borrow_mut().push((t.secs_f64(), *m))).unwrap();
    ls.run_for(Duration::from_secs(3));
    let seen = seen.borrow();
    let at = |t: f64| seen.iter().rev().find(|(s, _)| *s <= t + 1e-9).map(|(_, c)| *c).unwrap();
    // NaN is zero, 0.3 passes.
    assert_eq!((at(0.5).left, at(0.5).right), (0.0, 0.3));
    assert_eq!((at(2.5).right, at(2.5).source), (0.0, ThrustSource::EStop), "heartbeat lost");
}

#[test]
fn the_shore_consoles_thrust_overrides_and_its_estop_stops_whatever_the_ocu_says() {
    // Autonomy 0.5/0.5 throughout; the shore's manual 0.1/-0.1 from 1 to 2 s; the shore's
    // e-stop engaged from 3 s to 4 s; the OCU's e-stop released throughout.
    let ms = 100_000_000i64;
    let mut ls = LockStep::new();
    ls.add(Script::<topic::ThrustAuto>::new("auto", Duration::from_millis(100), move |_| Some(cmd(0.5, 0.5)))).unwrap();
    ls.add(Script::<topic::ShoreThrust>::new("shore_thrust", Duration::from_millis(50), move |t| {
        (10..20).contains(&(t.0 / ms)).then(|| ThrustCommand { source: ThrustSource::Manual, ..cmd(0.1, -0.1) })
    }))
    .unwrap();
    ls.add(Script::<topic::ShoreEStop>::new("shore_estop", Duration::from_millis(100), move |t| {
        let engaged = (30..40).contains(&(t.0 / ms));
        Some(EStop {
            engaged,
            source: if engaged { EStopSource::Shore } else { EStopSource::None },
            ..Default::default()
        })
    }))
    .unwrap();
    ls.add(Script::<topic::EStop>::new("ocu", Duration::from_millis(500), move |_| Some(EStop::default()))).unwrap();
    ls.add(EStopChain::new(ChainParams::default())).unwrap();
    let seen: Rc<RefCell<Vec<(f64, ThrustCommand)>>> = Default::default();
    let s = seen.clone();
    ls.tap::<topic::Thrust>(move |t, m| s.borrow_mut().push((t.secs_f64(), *m))).unwrap();
    ls.run_for(Duration::from_secs(5));
    let seen = seen.borrow();
    let at = |t: f64| seen.iter().rev().find(|(s, _)| *s <= t + 1e-9).map(|(_, c)| *c).unwrap();
    assert_eq!((at(0.5).left, at(0.5).source), (0.5, ThrustSource::Auto));
    assert_eq!((at(1.5).left, at(1.5).right, at(1.5).source), (0.1, -0.1, ThrustSource::Manual));
    assert_eq!((at(2.8).left, at(2.8).source), (0.5, ThrustSource::Auto), "the shore's override ended");
    for t in [3.05, 3.5, 3.95] {
        assert_eq!((at(t).left, at(t).source), (0.0, ThrustSource::EStop), "{t}");
    }
    assert_eq!((at(4.5).left, at(4.5).source), (0.5, ThrustSource::Auto), "released");
}
