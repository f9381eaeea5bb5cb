//! The line between the judges and the boat: in `robotx sim`'s node graph no node but the
//! simulator reads a `sim/*` topic (its ground truth), the stack learns the course only from
//! `mission/briefing`, and the light detector gets its target from the mission. The stack's
//! builder (`robotx::stack::nodes`) takes the announcement, never a course, so nothing in it
//! can be built from an object's position: that part the compiler checks.

use robotx::run::{RunOptions, graph};
use robotx::stack::StackConfig;
use robotx_bus::LockStep;
use robotx_sim::Course;
use robotx_sim::sensors::config::SensorConfig;

/// The default run on robotx2014, every sensor on.
fn options() -> RunOptions {
    RunOptions {
        course: Course::robotx2014().unwrap(),
        duration_s: None,
        wind_m_s: 3.0,
        seed: 1,
        sensors: Some(SensorConfig::robotx().unwrap()),
        stack: StackConfig::embedded().unwrap(),
        faults: Vec::new(),
        stop_when_done: true,
        dump_frames: None,
        record: None,
        record_topics: Vec::new(),
    }
}

#[test]
fn no_node_but_the_simulator_reads_the_simulators_truth() {
    let o = options();
    let mut ls = LockStep::new();
    let (_, names) = graph(&o, &mut ls).unwrap();
    // The whole stack is there.
    for n in [
        "nav",
        "lidar",
        "tracking",
        "mission",
        "helm",
        "vision_light",
        "vision_placards",
        "acoustic_pinger",
        "estop_chain",
    ] {
        assert!(names.iter().any(|m| m == n), "{n} missing from {names:?}");
    }
    let mut readers_of_briefing = Vec::new();
    for n in &names {
        let spec = ls.spec(n).unwrap();
        for (_, topic, _) in &spec.inputs {
            assert!(!topic.starts_with("sim/"), "node {n} reads the simulator's truth on {topic}");
            // One navigation: only the nav node reads the GPS compass; the rest read nav/state.
            assert!(n == "nav" || !matches!(*topic, "nav/fix" | "nav/heading"), "node {n} reads {topic}");
            if *topic == "mission/briefing" {
                readers_of_briefing.push(n.clone());
            }
        }
        for (_, topic) in &spec.outputs {
            assert!(!topic.starts_with("sim/") && *topic != "mission/briefing", "node {n} publishes {topic}");
        }
    }
    assert!(readers_of_briefing.contains(&"mission".to_owned()), "{readers_of_briefing:?}");
    let light = ls.spec("vision_light").unwrap();
    assert!(light.inputs.iter().any(|(_, t, _)| *t == "mission/light_target"), "{light:?}");
    let mission = ls.spec("mission").unwrap();
    assert!(mission.outputs.iter().any(|(_, t)| *t == "mission/light_target"), "{mission:?}");
    // The simulator is the judges' side: it announces the course and publishes its truth.
    let sim = ls.spec("sim").unwrap();
    for t in ["mission/briefing", "sim/truth_nav", "sim/objects", "sim/contacts"] {
        assert!(sim.outputs.iter().any(|(_, o)| *o == t), "sim does not publish {t}");
    }
}

#[test]
fn a_second_writer_of_the_motors_command_beside_the_stack_is_refused() {
    let o = options();
    let mut ls = LockStep::new();
    graph(&o, &mut ls).unwrap();
    // A scripted helmsman on the motors' topic, beside the e-stop chain: refused at set-up.
    let rogue = robotx_bus::testing::Script::<robotx_msgs::topic::Thrust>::new(
        "rogue_helmsman",
        std::time::Duration::from_millis(100),
        |t| Some(robotx_msgs::ThrustCommand { stamp: t, left: 1.0, right: 1.0, ..Default::default() }),
    );
    let e = ls.add(rogue).expect_err("a second writer of control/thrust was accepted");
    assert!(e.to_string().contains("control/thrust") && e.to_string().contains("estop_chain"), "{e}");
    // And the test helmsman, which stands for the helm, beside the helm.
    let e = ls.add(robotx_sim::Helmsman::constant(1.0, 1.0)).expect_err("two writers of control/thrust_auto");
    assert!(e.to_string().contains("control/thrust_auto"), "{e}");
}
