//! The console's screen under egui_kittest (no window, no GPU): clicking E-STOP sends an e-stop
//! and the mode reads E-STOP; manual mode sends the thrust the operator set, at 20 Hz, and the
//! heartbeat goes at 5 Hz otherwise; the boat's messages build the picture; the keyboard drives.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use robotx_bus::log::FixedFormat;
use robotx_groundstation::{CommandSink, Console};
use robotx_link::{CommandKind, ShoreMode};
use robotx_msgs::{NavState, Pose2, Stamp, topic};
use std::cell::RefCell;
use std::rc::Rc;

type Sent = Rc<RefCell<Vec<(f64, CommandKind, (f32, f32))>>>;

/// Records what the console sends, with the screen's time.
struct Recorder {
    sent: Sent,
    now: Rc<RefCell<f64>>,
}

impl CommandSink for Recorder {
    fn send(&mut self, kind: CommandKind, thrust: (f32, f32)) {
        self.sent.borrow_mut().push((*self.now.borrow(), kind, thrust));
    }
}

fn harness() -> (Harness<'static, Console<Recorder>>, Sent) {
    let sent: Sent = Default::default();
    let now = Rc::new(RefCell::new(0.0));
    let console = Console::new(Recorder { sent: sent.clone(), now: now.clone() });
    let h = Harness::builder().with_size(egui::vec2(1280.0, 800.0)).with_step_dt(0.01).build_ui_state(
        move |ui, c: &mut Console<Recorder>| {
            *now.borrow_mut() = ui.input(|i| i.time);
            c.ui(ui)
        },
        console,
    );
    (h, sent)
}

fn kinds(sent: &Sent, k: CommandKind) -> Vec<(f64, (f32, f32))> {
    sent.borrow().iter().filter(|s| s.1 == k).map(|s| (s.0, s.2)).collect()
}

#[test]
fn clicking_estop_sends_an_estop_and_the_mode_says_so() {
    let (mut h, sent) = harness();
    h.run_steps(5);
    assert!(h.query_by_label("AUTO").is_some(), "the mode is on screen");
    h.get_by_role_and_label(Role::Button, "E-STOP").click();
    h.run_steps(3);
    assert_eq!(kinds(&sent, CommandKind::EStop).len(), 1);
    assert!(h.state().estop_pressed);
    assert_eq!(h.query_all_by_label("E-STOP").count(), 2, "the button and the mode both read E-STOP");
    // Release is an explicit second action.
    h.get_by_role_and_label(Role::Button, "Release").click();
    h.run_steps(3);
    assert_eq!(kinds(&sent, CommandKind::Release).len(), 1);
    assert!(h.query_by_label("AUTO").is_some());
}

#[test]
fn manual_mode_sends_the_thrust_set_at_20_hz_and_auto_a_heartbeat_at_5_hz() {
    let (mut h, sent) = harness();
    // Two seconds in auto: heartbeats at 5 Hz, no thrust.
    h.run_steps(200);
    let beats = kinds(&sent, CommandKind::Heartbeat).len();
    assert!((9..=12).contains(&beats), "{beats} heartbeats in 2 s");
    assert!(kinds(&sent, CommandKind::Thrust).is_empty());
    // Take the boat; W four times and D once: 0.5 / 0.3.
    h.get_by_role_and_label(Role::Button, "Manual").click();
    h.run_steps(2);
    assert_eq!(kinds(&sent, CommandKind::Manual).len(), 1);
    assert_eq!(h.state().mode, ShoreMode::Manual);
    for _ in 0..4 {
        h.key_press(egui::Key::W);
        h.run_steps(1);
    }
    h.key_press(egui::Key::D);
    h.run_steps(1);
    let t0 = kinds(&sent, CommandKind::Thrust).len();
    h.run_steps(100);
    let thrust = kinds(&sent, CommandKind::Thrust);
    let n = thrust.len() - t0;
    assert!((18..=22).contains(&n), "{n} thrust commands in 1 s");
    let (l, r) = thrust.last().unwrap().1;
    assert!((l - 0.5).abs() < 1e-5 && (r - 0.3).abs() < 1e-5, "{l} {r}");
    // Space is E-STOP: no thrust after it, only heartbeats.
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    let after = kinds(&sent, CommandKind::Thrust).len();
    h.run_steps(50);
    assert_eq!(kinds(&sent, CommandKind::Thrust).len(), after, "no thrust while e-stopped");
    assert_eq!(kinds(&sent, CommandKind::EStop).len(), 1);
}

#[test]
fn the_boats_messages_build_the_picture_and_junk_is_counted() {
    let (mut h, _) = harness();
    for k in 0..50 {
        let n = NavState {
            stamp: Stamp(k),
            pose: Pose2 { x: k as f64, y: 2.0 * k as f64, yaw: 0.0 },
            vx: 1.5,
            valid: true,
            ..Default::default()
        };
        let mut b = Vec::new();
        <topic::NavState as FixedFormat>::encode(&n, &mut b).unwrap();
        h.state_mut().state.apply("nav/state", &b);
    }
    h.state_mut().state.apply("nav/state", b"{not json");
    h.state_mut().state.apply("no/such/topic", b"{}");
    h.run_steps(2);
    let s = &h.state().state;
    assert_eq!((s.messages, s.refused, s.trail.len()), (50, 2, 50));
    assert_eq!(s.trail.back(), Some(&[49.0, 98.0]));
    assert!(h.query_by_label_contains("x 49.0 y 98.0 m").is_some(), "the boat's position on screen");
    assert!(h.query_by_label_contains("50 messages, 2 refused").is_some());
}
