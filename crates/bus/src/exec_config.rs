//! The executors' per-node settings, from a TOML file:
//!
//! ```toml
//! [nodes.helm]
//! period_ms = 250.0   # tick period, 0.1 ..= 60000 ms
//! deadline_ms = 100.0 # a tick starting this late counts as missed, 0.1 ..= 60000 ms
//! cpus = [1]          # CPUs the node's thread may run on (Realtime only), 0 ..= 1023, not empty
//! rt_priority = 50    # SCHED_FIFO priority of the node's thread (Realtime only), 1 ..= 99
//! ```
//!
//! `cpus` and `rt_priority` are checked at load for their range only, not against this
//! machine: a config file is written for the boat and checked anywhere, and the CPUs a process
//! may use (its cgroup, `taskset`, hot-plugging) are known only when the node starts. So the
//! Realtime executor applies them to the node's own thread after its setup and, where the OS
//! refuses (a CPU that is not there or not allowed, no `CAP_SYS_NICE` or `RLIMIT_RTPRIO` for
//! SCHED_FIFO), logs a warning naming the node, the setting and the OS error, counts it in
//! `sched_refused`, and runs the node with the default policy. LockStep ignores both.

use crate::BusError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::time::Duration;

/// Overrides for one node.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeOverride {
    /// Tick period, ms.
    pub period_ms: Option<f64>,
    /// Deadline, ms.
    pub deadline_ms: Option<f64>,
    /// CPUs the node's thread may run on (`sched_setaffinity`).
    pub cpus: Option<Vec<usize>>,
    /// SCHED_FIFO priority of the node's thread (`sched_setscheduler`).
    pub rt_priority: Option<i32>,
}

/// Overrides for every node, by name.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecConfig {
    /// By node name.
    #[serde(default)]
    pub nodes: BTreeMap<String, NodeOverride>,
}

const RANGE_MS: core::ops::RangeInclusive<f64> = 0.1..=60_000.0;
/// SCHED_FIFO's priorities on Linux.
pub const RT_PRIORITY: core::ops::RangeInclusive<i32> = 1..=99;
/// CPU indices a `cpu_set_t` can hold (`CPU_SETSIZE`).
pub const CPU_INDEX: core::ops::RangeInclusive<usize> = 0..=1023;

/// How a node's thread is to be scheduled (Realtime only), as checked at load.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Sched {
    /// CPUs the thread may run on; `None`: inherited.
    pub cpus: Option<Vec<usize>>,
    /// SCHED_FIFO priority; `None`: the default policy.
    pub rt_priority: Option<i32>,
}

fn check_sched(node: &str, o: &NodeOverride) -> Result<(), BusError> {
    if let Some(cpus) = &o.cpus {
        if cpus.is_empty() {
            return Err(BusError::Config(format!("nodes.{node}.cpus = []: name at least one CPU")));
        }
        if let Some(c) = cpus.iter().find(|c| !CPU_INDEX.contains(c)) {
            return Err(BusError::Config(format!(
                "nodes.{node}.cpus: CPU {c} must be within {}..={}",
                CPU_INDEX.start(),
                CPU_INDEX.end()
            )));
        }
    }
    if let Some(p) = o.rt_priority
        && !RT_PRIORITY.contains(&p)
    {
        return Err(BusError::Config(format!(
            "nodes.{node}.rt_priority = {p}: must be within {}..={}",
            RT_PRIORITY.start(),
            RT_PRIORITY.end()
        )));
    }
    Ok(())
}

fn ms(node: &str, field: &str, v: Option<f64>) -> Result<Option<Duration>, BusError> {
    match v {
        None => Ok(None),
        Some(x) if RANGE_MS.contains(&x) => Ok(Some(Duration::from_secs_f64(x / 1000.0))),
        Some(x) => Err(BusError::Config(format!(
            "nodes.{node}.{field} = {x}: must be within {}..={} ms",
            RANGE_MS.start(),
            RANGE_MS.end()
        ))),
    }
}

impl ExecConfig {
    /// Parses and checks a TOML text.
    pub fn from_toml(text: &str) -> Result<Self, BusError> {
        let cfg: ExecConfig = toml::from_str(text).map_err(|e| BusError::Config(e.to_string()))?;
        for (name, o) in &cfg.nodes {
            ms(name, "period_ms", o.period_ms)?;
            ms(name, "deadline_ms", o.deadline_ms)?;
            check_sched(name, o)?;
        }
        Ok(cfg)
    }

    /// Reads and checks a file.
    pub fn load(path: &std::path::Path) -> Result<Self, BusError> {
        let text = std::fs::read_to_string(path).map_err(|e| BusError::Config(format!("{}: {e}", path.display())))?;
        Self::from_toml(&text).map_err(|e| BusError::Config(format!("{}: {e}", path.display())))
    }

    /// The (period, deadline) overrides of `node`.
    pub fn for_node(&self, node: &str) -> (Option<Duration>, Option<Duration>) {
        match self.nodes.get(node) {
            // Checked in `from_toml`.
            Some(o) => (
                ms(node, "period_ms", o.period_ms).unwrap_or(None),
                ms(node, "deadline_ms", o.deadline_ms).unwrap_or(None),
            ),
            None => (None, None),
        }
    }

    /// The scheduling settings of `node` (checked in `from_toml`).
    pub fn sched(&self, node: &str) -> Sched {
        match self.nodes.get(node) {
            Some(o) if check_sched(node, o).is_ok() => Sched { cpus: o.cpus.clone(), rt_priority: o.rt_priority },
            _ => Sched::default(),
        }
    }

    /// Applies the overrides to a node's spec.
    pub fn apply(&self, node: &str, spec: &mut crate::NodeSpec) {
        let (p, d) = self.for_node(node);
        if p.is_some() {
            spec.period = p;
        }
        if d.is_some() {
            spec.deadline = d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses_with_the_field_named() {
        let c = ExecConfig::from_toml("[nodes.helm]\nperiod_ms = 250.0\n").unwrap();
        assert_eq!(c.for_node("helm").0, Some(Duration::from_millis(250)));
        let e = ExecConfig::from_toml("[nodes.helm]\nperiod_ms = 0.0\n").unwrap_err().to_string();
        assert!(e.contains("nodes.helm.period_ms"), "{e}");
        let e = ExecConfig::from_toml("[nodes.helm]\nperiod = 1\n").unwrap_err().to_string();
        assert!(e.contains("period") && e.contains("line 2"), "{e}");
    }

    #[test]
    fn scheduling_settings_are_range_checked_with_the_field_named() {
        let c = ExecConfig::from_toml("[nodes.lidar]\ncpus = [0, 1]\nrt_priority = 99\n").unwrap();
        assert_eq!(c.sched("lidar"), Sched { cpus: Some(vec![0, 1]), rt_priority: Some(99) });
        assert_eq!(c.sched("helm"), Sched::default());
        for (text, field) in [
            ("rt_priority = 0", "nodes.lidar.rt_priority"),
            ("rt_priority = 100", "nodes.lidar.rt_priority"),
            ("cpus = []", "nodes.lidar.cpus"),
            ("cpus = [0, 1024]", "nodes.lidar.cpus"),
        ] {
            let e = ExecConfig::from_toml(&format!("[nodes.lidar]\n{text}\n")).unwrap_err().to_string();
            assert!(e.contains(field), "{text}: {e}");
        }
        let e = ExecConfig::from_toml("[nodes.lidar]\ncpus = [-1]\n").unwrap_err().to_string();
        assert!(e.contains("cpus"), "{e}");
    }
}
