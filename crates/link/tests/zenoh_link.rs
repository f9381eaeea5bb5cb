//! The shore link end to end over loopback: two zenoh peers (the console's and the boat's), the
//! shore gate and the e-stop chain on real iceoryx2 under the Realtime executor, the autonomy
//! asking for half thrust. A forged command, an old sequence number and a replayed nonce are
//! refused and move nothing; manual thrust reaches the motors; when the console goes quiet in
//! manual mode the thrust is zero within a second; an e-stop sent over the link reaches
//! `control/thrust` within 100 ms.

use robotx_bus::testing::Script;
use robotx_bus::{Bus, BusConfig, CleanupGuard, ExecConfig, Realtime};
use robotx_drivers::estop::EStopChain;
use robotx_link::command::ShoreCommand;
use robotx_link::transport::{self, Endpoints};
use robotx_link::{BoatLink, CommandKind, Key, ShoreGate, ShoreGateNode, ShoreLink, Signer, VerifierParams};
use robotx_msgs::{ThrustCommand, ThrustSource, topic};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

fn utc_ns() -> i64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as i64)
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// The motors' command as the monitor sees it, polled until `until` holds or `limit` passes;
/// returns the time it took.
fn wait_for(
    sub: &mut robotx_bus::Subscriber<topic::Thrust>,
    limit: Duration,
    mut until: impl FnMut(&ThrustCommand) -> bool,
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
fn commands_over_zenoh_are_checked_obeyed_and_their_loss_stops_the_boat() {
    let key = Key::new(1, &[0x42; 32]).unwrap();
    let port = free_port();
    let boat_session =
        transport::open(&Endpoints { listen: vec![format!("tcp/127.0.0.1:{port}")], connect: vec![] }).unwrap();
    let (boat, commands) = BoatLink::start(boat_session, "wamv").unwrap();
    let shore_session =
        transport::open(&Endpoints { listen: vec![], connect: vec![format!("tcp/127.0.0.1:{port}")] }).unwrap();
    let shore = ShoreLink::start(shore_session, "wamv").unwrap();

    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let monitor = Bus::new(&cfg, "monitor").unwrap();
    let mut thrust = monitor.subscriber::<topic::Thrust>().unwrap();
    let mut rt = Realtime::new(cfg.clone(), ExecConfig::default());
    let gate = ShoreGate::new(vec![key.clone()], VerifierParams::default(), 0.75);
    rt.add(ShoreGateNode::new(gate, commands, utc_ns));
    rt.add(EStopChain::new(Default::default()));
    // The autonomy: half ahead at 10 Hz.
    rt.add(Script::<topic::ThrustAuto>::new("helm", Duration::from_millis(100), |now| {
        Some(ThrustCommand { stamp: now, left: 0.5, right: 0.5, ..Default::default() })
    }));
    let handle = rt.start().unwrap();
    let mut console = Signer::new(key.clone(), 1_000);
    let send = |s: &mut Signer, kind, t: (f32, f32)| shore.send(&s.sign(kind, t, utc_ns())).unwrap();

    // The autonomy drives while the console only says it is there.
    let auto = wait_for(&mut thrust, Duration::from_secs(5), |c| c.source == ThrustSource::Auto && c.left == 0.5);
    assert!(auto.is_some(), "the autonomy's thrust reaches the motors");

    // Take the boat, and wait until the peers have found each other (the first commands may
    // be sent before the session is up: they are simply not delivered).
    let t0 = Instant::now();
    loop {
        send(&mut console, CommandKind::Manual, (0.0, 0.0));
        send(&mut console, CommandKind::Thrust, (0.2, -0.2));
        if wait_for(&mut thrust, Duration::from_millis(100), |c| c.source == ThrustSource::Manual).is_some() {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "the link never came up");
    }
    // Forged, old and replayed: refused, and the stick stays where the console put it.
    let mut forger = Signer::new(Key::new(1, &[0x43; 32]).unwrap(), 1 << 40);
    shore.send(&forger.sign(CommandKind::Thrust, (1.0, 1.0), utc_ns())).unwrap();
    let last = console.sign(CommandKind::Thrust, (0.2, -0.2), utc_ns());
    shore.send(&last).unwrap();
    let c = ShoreCommand::parse(&last).unwrap();
    let old =
        ShoreCommand { seq: c.seq - 1, nonce: c.nonce ^ 0xFFFF, left: -1.0, right: -1.0, ..c }.encode(key.bytes());
    shore.send(&old).unwrap();
    shore.send(&last).unwrap();
    let wrong =
        wait_for(&mut thrust, Duration::from_millis(300), |c| c.source == ThrustSource::Manual && c.left != 0.2);
    assert_eq!(wrong, None, "a refused command moved the motors");

    // Sticks at 20 Hz for half a second, then the console goes quiet.
    for _ in 0..10 {
        send(&mut console, CommandKind::Thrust, (0.2, -0.2));
        std::thread::sleep(Duration::from_millis(50));
    }
    let quiet = Instant::now();
    let zero = wait_for(&mut thrust, Duration::from_secs(3), |c| c.left == 0.0 && c.right == 0.0);
    let zero = zero.expect("thrust zeroed after the link was lost");
    assert!(zero <= Duration::from_secs(1), "zero {:.3} s after the link went quiet", zero.as_secs_f64());
    assert!(quiet.elapsed() >= Duration::from_millis(700), "not before the link timeout");
    // Quiet in manual mode: zero, not the autonomy's half thrust.
    assert_eq!(wait_for(&mut thrust, Duration::from_millis(500), |c| c.left == 0.5), None);

    // Back, then an e-stop: at the motors within 100 ms.
    send(&mut console, CommandKind::Heartbeat, (0.0, 0.0));
    send(&mut console, CommandKind::Auto, (0.0, 0.0));
    assert!(wait_for(&mut thrust, Duration::from_secs(2), |c| c.left == 0.5).is_some(), "auto again");
    let sent = Instant::now();
    send(&mut console, CommandKind::EStop, (0.0, 0.0));
    let stop = wait_for(&mut thrust, Duration::from_secs(2), |c| c.source == ThrustSource::EStop);
    let latency = stop.map(|_| sent.elapsed()).expect("the e-stop reached the motors");
    assert!(latency < Duration::from_millis(100), "e-stop to control/thrust {:.1} ms", latency.as_secs_f64() * 1e3);
    eprintln!(
        "link loss to zero thrust {:.3} s; e-stop to control/thrust {:.1} ms",
        zero.as_secs_f64(),
        latency.as_secs_f64() * 1e3
    );

    let stats = handle.stop();
    let gate = stats.iter().find(|(n, _)| n == "shore_gate").map(|(_, s)| *s).unwrap();
    assert_eq!(gate.dropped, 3, "forged, old and replayed commands counted: {gate:?}");
    assert_eq!(boat.dropped(), 0);
}
