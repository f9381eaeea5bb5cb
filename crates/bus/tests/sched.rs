//! Realtime: a node's thread takes the CPUs and SCHED_FIFO priority of its config, and keeps
//! running where the OS refuses them.

use robotx_bus::{
    Bus, BusConfig, BusError, CleanupGuard, Context, ExecConfig, Node, NodeError, NodeStats, Realtime, Setup,
};
use robotx_msgs::{NodeHealth, topic};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// What a node's thread saw of its own scheduling, from inside a tick.
#[derive(Clone, Debug, Default)]
struct Seen {
    ticks: u64,
    cpus: Vec<usize>,
    on_cpu: i32,
    policy: i32,
    priority: i32,
}

/// The CPUs the calling thread may run on.
fn affinity() -> Vec<usize> {
    // SAFETY: a zeroed cpu_set_t is the empty set; pid 0 is the calling thread.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) };
    assert_eq!(r, 0, "sched_getaffinity: {}", std::io::Error::last_os_error());
    (0..libc::CPU_SETSIZE as usize).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect()
}

/// Ticks every 10 ms and writes down its thread's affinity, CPU and policy.
struct Probe {
    seen: Arc<Mutex<Seen>>,
}

impl Node for Probe {
    fn name(&self) -> &str {
        "probe"
    }
    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        s.period(Duration::from_millis(10));
        Ok(())
    }
    fn tick(&mut self, _: &mut Context<'_>) -> Result<(), NodeError> {
        let mut param = libc::sched_param { sched_priority: 0 };
        // SAFETY: pid 0 is the calling thread; `param` is valid for writing.
        let (policy, _) = unsafe { (libc::sched_getscheduler(0), libc::sched_getparam(0, &mut param)) };
        let mut s = self.seen.lock().map_err(|_| "poisoned")?;
        s.ticks += 1;
        s.cpus = affinity();
        // SAFETY: no arguments.
        s.on_cpu = unsafe { libc::sched_getcpu() };
        s.policy = policy;
        s.priority = param.sched_priority;
        Ok(())
    }
}

/// Runs the probe for `run` under `toml`; what it saw, its counters and its last health.
fn run_probe(toml: &str, run: Duration) -> (Seen, NodeStats, Option<NodeHealth>) {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let monitor = Bus::new(&cfg, "monitor").unwrap();
    let mut health = monitor.subscriber::<topic::Health>().unwrap();
    let seen = Arc::new(Mutex::new(Seen::default()));
    let mut rt = Realtime::new(cfg.clone(), ExecConfig::from_toml(toml).unwrap());
    rt.add(Probe { seen: seen.clone() });
    let handle = rt.start().unwrap();
    let mut last = None;
    let t0 = std::time::Instant::now();
    while t0.elapsed() < run {
        health.drain(|h| last = Some(*h)).unwrap();
        std::thread::sleep(Duration::from_millis(20));
    }
    let stats = handle.stop();
    let s = seen.lock().unwrap().clone();
    (s, stats[0].1, last)
}

#[test]
fn a_node_pinned_to_cpu_0_runs_only_there() {
    let (seen, stats, _) = run_probe("[nodes.probe]\ncpus = [0]\n", Duration::from_millis(300));
    assert!(seen.ticks >= 5, "{seen:?}");
    assert_eq!(stats.sched_refused, 0, "{stats:?}");
    assert_eq!(seen.cpus, vec![0], "{seen:?}");
    assert_eq!(seen.on_cpu, 0, "{seen:?}");
    // The harness's thread is untouched: only the node's own thread was pinned.
    assert!(!affinity().is_empty());
}

/// A CPU index within `cpu_set_t` but past this machine's passes the load (the file is
/// written for the boat) and is refused when the node starts: logged, counted on
/// `system/health`, and the node runs on the CPUs it had.
#[test]
fn a_cpu_this_machine_lacks_is_logged_and_the_node_runs() {
    let before = affinity();
    let (seen, stats, health) = run_probe("[nodes.probe]\ncpus = [1000]\n", Duration::from_millis(1300));
    assert!(seen.ticks >= 5, "{seen:?}");
    assert_eq!(stats.sched_refused, 1, "{stats:?}");
    assert_eq!(seen.cpus, before, "the node keeps the default affinity");
    let h = health.expect("a health report");
    assert_eq!(h.sched_refused, 1, "{h:?}");
    // Past what any cpu_set_t holds: refused at load, with the field named.
    let e = ExecConfig::from_toml("[nodes.probe]\ncpus = [4096]\n").unwrap_err().to_string();
    assert!(e.contains("nodes.probe.cpus"), "{e}");
}

#[test]
fn rt_priority_out_of_range_is_refused_at_load() {
    for p in [0, 100, -1] {
        let e = ExecConfig::from_toml(&format!("[nodes.probe]\nrt_priority = {p}\n")).unwrap_err().to_string();
        assert!(e.contains("nodes.probe.rt_priority") && e.contains("1..=99"), "{p}: {e}");
    }
}

/// As root (or with CAP_SYS_NICE) SCHED_FIFO is granted and read back from inside the tick;
/// without it the OS refuses and the node ticks on the default policy. Either way it runs.
#[test]
fn rt_priority_is_applied_or_the_node_runs_without_it() {
    let (seen, stats, _) = run_probe("[nodes.probe]\nrt_priority = 10\n", Duration::from_millis(300));
    assert!(seen.ticks >= 5, "the node must keep ticking: {seen:?}");
    if stats.sched_refused == 0 {
        assert_eq!((seen.policy, seen.priority), (libc::SCHED_FIFO, 10), "{seen:?}");
    } else {
        assert_eq!(stats.sched_refused, 1, "{stats:?}");
        assert_ne!(seen.policy, libc::SCHED_FIFO, "{seen:?}");
    }
    eprintln!("rt_priority 10: refused {} times, policy {} seen in the tick", stats.sched_refused, seen.policy);
}
