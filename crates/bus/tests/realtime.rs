//! Realtime: the same nodes, each in its own thread on iceoryx2, woken by WaitSets.

mod common;

use common::{Beater, Filter, Source, Watchdog};
use robotx_bus::{Bus, BusConfig, BusError, CleanupGuard, Context, ExecConfig, Node, NodeError, Realtime, Setup};
use robotx_msgs::{NodeHealth, Stamp, topic};
use std::time::Duration;

/// Ticks every 10 ms but works 25 ms: every tick starts late.
struct Slow;
impl Node for Slow {
    fn name(&self) -> &str {
        "slow"
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        s.period(Duration::from_millis(10));
        Ok(())
    }
    fn tick(&mut self, _: &mut Context<'_>) -> Result<(), NodeError> {
        std::thread::sleep(Duration::from_millis(25));
        Ok(())
    }
}

#[test]
fn nodes_run_on_shared_memory_with_wakeups_timeouts_and_health() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let monitor = Bus::new(&cfg, "monitor").unwrap();
    let mut health = monitor.subscriber::<topic::Health>().unwrap();
    let mut estop = monitor.subscriber::<topic::EStop>().unwrap();
    let mut headings = monitor.subscriber::<topic::Heading>().unwrap();

    // The beater stops 0.8 s into the run (wall clock); the watchdog must notice within 0.3 s.
    let stop_beats = Stamp(robotx_bus::wall_clock().0 + 800_000_000);
    let exec = ExecConfig::from_toml("[nodes.source]\nperiod_ms = 20.0\n").unwrap();
    let mut rt = Realtime::new(cfg.clone(), exec);
    rt.add(Source::new(1));
    rt.add(Filter::new());
    rt.add(Beater::new(stop_beats));
    rt.add(Watchdog::new(Duration::from_millis(300)));
    rt.add(Slow);
    let handle = rt.start().unwrap();
    let mut got_heading = 0;
    let mut engaged = None;
    let mut reports: Vec<NodeHealth> = Vec::new();
    let t0 = std::time::Instant::now();
    while t0.elapsed() < Duration::from_millis(2500) {
        got_heading += headings.drain(|_| {}).unwrap();
        // Read while the nodes live: a publisher's samples go with it.
        health.drain(|h| reports.push(*h)).unwrap();
        if let Some(e) = estop.take().unwrap() {
            engaged = Some(e);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let stats = handle.stop();
    let by = |n: &str| stats.iter().find(|(name, _)| name == n).map(|(_, s)| *s).unwrap();

    // Source at 50 Hz (the config's override) for 2.5 s; the filter wakes on each NavState.
    let src = by("source");
    assert!((90..=140).contains(&src.ticks), "source ticks {}", src.ticks);
    let filt = by("filter");
    assert!(
        filt.ticks + 5 >= src.ticks && filt.ticks <= src.ticks + 1,
        "filter {} vs source {}",
        filt.ticks,
        src.ticks
    );
    assert!(got_heading as u64 + 5 >= src.ticks, "monitor saw {got_heading} headings");

    let e = engaged.expect("the watchdog engaged the e-stop");
    assert!(e.engaged);
    let delay = e.stamp.secs_since(stop_beats);
    assert!((0.15..0.8).contains(&delay), "engaged {delay:.3} s after the last beat window");
    assert!(by("watchdog").input_timeouts >= 1);

    let slow = by("slow");
    assert!(slow.deadline_misses >= slow.ticks / 2, "slow node: {slow:?}");

    let names: std::collections::BTreeSet<&str> = reports.iter().map(|h| h.node.as_str()).collect();
    for n in ["source", "filter", "beater", "watchdog", "slow"] {
        assert!(names.contains(n), "no health from {n}: {names:?}");
    }
    let last_slow = reports.iter().rev().find(|h| h.node.as_str() == "slow").unwrap();
    assert!(last_slow.deadline_misses > 0 && last_slow.max_tick_ns >= 25_000_000, "{last_slow:?}");
}

#[test]
fn a_bad_config_value_is_refused_by_name() {
    let e = ExecConfig::from_toml("[nodes.source]\ndeadline_ms = 1e9\n").unwrap_err().to_string();
    assert!(e.contains("nodes.source.deadline_ms"), "{e}");
}

#[test]
fn the_last_participant_out_leaves_no_shared_memory() {
    let cfg = BusConfig::unique();
    let mut rt = Realtime::new(cfg.clone(), ExecConfig::default());
    rt.add(Beater::new(Stamp(i64::MAX)));
    rt.add(Watchdog::new(Duration::from_millis(300)));
    let handle = rt.start().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let during = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&cfg.prefix))
        .count();
    assert!(during > 0, "a live run has shared memory");
    let stats = handle.stop();
    assert!(stats.iter().all(|(_, s)| s.ticks > 0));
    let after: Vec<String> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&cfg.prefix))
        .collect();
    assert!(after.is_empty(), "left behind: {after:?}");
}
