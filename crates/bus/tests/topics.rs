//! The topic table is the one definition of a topic: every topic it lists is recorded, read
//! back, decoded and replayed, with the table's writer and queue depth on its channel; and the
//! executors refuse a second writer of a topic.

use robotx_bus::log::{FixedFormat, Log, Recorder, RecorderOptions, ReplayNode, SliceFormat, record_lockstep};
use robotx_bus::testing::Script;
use robotx_bus::{BusConfig, BusError, CleanupGuard, Context, ExecConfig, LockStep, Node, NodeError, Realtime, Setup};
use robotx_msgs::topic::{self, TABLE};
use robotx_msgs::{SliceTopic, Stamp, ThrustCommand, Topic};
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::rc::Rc;
use std::time::Duration;

type Emit = Box<dyn FnMut(&mut Context<'_>) + Send>;

/// Publishes one default message on every topic of the table, at its first tick.
#[derive(Default)]
struct EveryTopic {
    emit: Vec<Emit>,
    done: bool,
}

impl Node for EveryTopic {
    fn name(&self) -> &str {
        "every_topic"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        macro_rules! out {
            (fixed $t:ident) => {{
                let o = s.publish::<topic::$t>()?;
                self.emit.push(Box::new(move |ctx| ctx.publish(&o, &Default::default())));
            }};
            (slice $t:ident) => {{
                let o = s.publish_slice::<topic::$t>()?;
                let one = [<topic::$t as SliceTopic>::Elem::default()];
                self.emit.push(Box::new(move |ctx| ctx.publish_slice(&o, &Default::default(), &one)));
            }};
        }
        robotx_msgs::for_each_topic!(out);
        s.period(Duration::from_millis(100));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        if !std::mem::replace(&mut self.done, true) {
            for e in &mut self.emit {
                e(ctx);
            }
        }
        Ok(())
    }
}

#[test]
fn every_topic_of_the_table_is_recorded_decoded_and_replayed_with_its_writer_and_depth() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("all.mcap");
    let rec = Recorder::create(&path, RecorderOptions::deterministic()).unwrap();
    let mut ls = LockStep::new();
    ls.add(EveryTopic::default()).unwrap();
    record_lockstep(&mut ls, &rec.sink()).unwrap();
    ls.run_for(Duration::from_millis(250));
    drop(ls);
    rec.finish().unwrap();

    // The channels, read with the mcap crate: one per table entry, with its metadata.
    let bytes = std::fs::read(&path).unwrap();
    let mut channels: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        channels.insert(m.channel.topic.clone(), m.channel.metadata.clone());
    }
    let table: BTreeSet<String> = TABLE.iter().map(|t| t.name.to_string()).collect();
    let logged: BTreeSet<String> = channels.keys().cloned().collect();
    assert_eq!(logged, table, "topics in the table but not in the log, or the other way round");
    for t in TABLE {
        let meta = &channels[t.name];
        assert_eq!(meta.get("writer").map(String::as_str), Some(t.writer), "{}", t.name);
        assert_eq!(meta.get("queue_depth"), Some(&t.depth.to_string()), "{}", t.name);
    }

    // Each decodes, by its codec, to the message sent.
    let log = Log::read(&path).unwrap();
    macro_rules! decodes {
        (fixed $t:ident) => {{
            let v = log.decode::<topic::$t>().unwrap();
            assert_eq!(v.len(), 1, "{}", <topic::$t as Topic>::NAME);
            assert_eq!(v[0].1, Default::default(), "{}", <topic::$t as Topic>::NAME);
            assert!(<topic::$t as FixedFormat>::schema().contains(&<topic::$t as FixedFormat>::schema_name()));
        }};
        (slice $t:ident) => {{
            let v = log.decode_slice::<topic::$t>().unwrap();
            assert_eq!(v.len(), 1, "{}", <topic::$t as SliceTopic>::NAME);
            assert_eq!(v[0].2.len(), 1, "{}", <topic::$t as SliceTopic>::NAME);
            assert!(<topic::$t as SliceFormat>::schema().contains(&<topic::$t as SliceFormat>::schema_name()));
        }};
    }
    robotx_msgs::for_each_topic!(decodes);

    // Replayed, every topic arrives once.
    let names = topic::all_names();
    let mut ls = LockStep::new();
    ls.add(ReplayNode::new("replay", &log, &names).unwrap()).unwrap();
    let seen: Rc<RefCell<BTreeMap<&'static str, u32>>> = Rc::default();
    macro_rules! count {
        (fixed $t:ident) => {{
            let s = seen.clone();
            ls.tap::<topic::$t>(move |_, _| *s.borrow_mut().entry(<topic::$t as Topic>::NAME).or_default() += 1)
                .unwrap();
        }};
        (slice $t:ident) => {{
            let s = seen.clone();
            ls.tap_slice::<topic::$t>(move |_, _, _| {
                *s.borrow_mut().entry(<topic::$t as SliceTopic>::NAME).or_default() += 1
            })
            .unwrap();
        }};
    }
    robotx_msgs::for_each_topic!(count);
    ls.run_for(Duration::from_millis(250));
    let seen = seen.borrow();
    for t in TABLE {
        assert_eq!(seen.get(t.name), Some(&1), "{} replayed", t.name);
    }
}

fn thrust_script(name: &'static str) -> Script<topic::Thrust> {
    Script::new(name, Duration::from_millis(100), |t| Some(ThrustCommand { stamp: t, ..Default::default() }))
}

#[test]
fn a_second_writer_of_control_thrust_is_refused_under_both_executors() {
    let mut ls = LockStep::new();
    ls.add(thrust_script("estop_chain")).unwrap();
    match ls.add(thrust_script("helmsman")) {
        Err(BusError::SecondWriter { topic, first, second }) => {
            assert_eq!(
                (topic.as_str(), first.as_str(), second.as_str()),
                ("control/thrust", "estop_chain", "helmsman")
            );
        }
        other => panic!("expected a refusal, got {:?}", other.map(|_| ())),
    }
    // The first writer still runs alone.
    let n: Rc<RefCell<u32>> = Rc::default();
    let n2 = n.clone();
    ls.tap::<topic::Thrust>(move |_, _| *n2.borrow_mut() += 1).unwrap();
    ls.run_for(Duration::from_millis(450));
    assert_eq!(*n.borrow(), 5);
    assert_eq!(Stamp::from_secs_f64(0.45), ls.now());

    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let mut rt = Realtime::new(cfg, ExecConfig::default());
    rt.add(thrust_script("estop_chain"));
    rt.add(thrust_script("helmsman"));
    match rt.start() {
        Err(BusError::SecondWriter { topic, .. }) => assert_eq!(topic, "control/thrust"),
        Err(e) => panic!("expected a refusal, got {e}"),
        Ok(h) => {
            h.stop();
            panic!("two writers of control/thrust started");
        }
    }
}
