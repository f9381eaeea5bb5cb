//! The executors' per-node settings, from a TOML file:
//!
//! ```toml
//! [nodes.helm]
//! period_ms = 250.0   # tick period, 0.1 ..= 60000 ms
//! deadline_ms = 100.0 # a tick starting this late counts as missed, 0.1 ..= 60000 ms
//! ```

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
}
