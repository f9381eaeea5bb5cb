//! The link's file (TOML, read and refused like every config: file, line, field), shared by the
//! boat (`robotx run --shore-link F`) and the console: who the vehicle is, where each end
//! listens and connects, the key file, the manual mode's loss limit, and what crosses.

use crate::bridge::{OutTopic, console_topics};
use crate::transport::Endpoints;
use robotx_config::{Checks, Config, Range};
use serde::Deserialize;
use std::path::PathBuf;

/// One topic out in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutEntry {
    /// The bus topic.
    pub topic: String,
    /// Messages a second at most (0: every message).
    pub rate_hz: f64,
}

/// The link's file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkConfig {
    /// The vehicle's name in the keys (`robotx/<vehicle>/...`).
    pub vehicle: String,
    /// Zenoh endpoints the boat listens on.
    pub listen: Vec<String>,
    /// Zenoh endpoints the boat connects to (a router, or the console's).
    pub connect: Vec<String>,
    /// The pre-shared key file (hex, owner-only).
    pub key_file: PathBuf,
    /// The key's id.
    pub key_id: u32,
    /// Manual mode: no accepted command for this long zeroes thrust, s (range [`Self::LINK_TIMEOUT_S`]).
    pub link_timeout_s: f64,
    /// Commands sent this long ago are refused, s (range [`Self::MAX_AGE_S`]).
    pub max_age_s: f64,
    /// Topics from the boat to the shore (left out: [`console_topics`]).
    pub out: Vec<OutEntry>,
    /// Topics from the shore (or another computer) onto the boat's bus.
    pub inbound: Vec<String>,
}

impl Default for LinkConfig {
    /// The WAM-V on port 7447 of every interface; the console's topics.
    fn default() -> Self {
        Self {
            vehicle: "wamv".into(),
            listen: vec!["tcp/0.0.0.0:7447".into()],
            connect: Vec::new(),
            key_file: PathBuf::from("/etc/robotx/shore.key"),
            key_id: 1,
            link_timeout_s: 0.75,
            max_age_s: 1.0,
            out: console_topics().into_iter().map(|o| OutEntry { topic: o.topic, rate_hz: o.rate_hz }).collect(),
            inbound: Vec::new(),
        }
    }
}

impl LinkConfig {
    /// Range of [`Self::link_timeout_s`]: the 1 s at most.
    pub const LINK_TIMEOUT_S: Range = Range::new(0.1, 1.0);
    /// Range of [`Self::max_age_s`].
    pub const MAX_AGE_S: Range = Range::new(0.05, 10.0);

    /// The endpoints.
    pub fn endpoints(&self) -> Endpoints {
        Endpoints { listen: self.listen.clone(), connect: self.connect.clone() }
    }

    /// The topics out.
    pub fn out_topics(&self) -> Vec<OutTopic> {
        self.out.iter().map(|o| OutTopic { topic: o.topic.clone(), rate_hz: o.rate_hz }).collect()
    }
}

impl Config for LinkConfig {
    const NAME: &'static str = "link config";

    fn check(&self, c: &mut Checks) {
        if crate::transport::command_key(&self.vehicle).is_err() {
            c.refuse("vehicle", "letters, digits, '-' and '_' only");
        }
        if self.listen.is_empty() && self.connect.is_empty() {
            c.refuse("listen", "no endpoint to listen on and none to connect to");
        }
        for (k, e) in self.listen.iter().chain(&self.connect).enumerate() {
            if !e.starts_with("tcp/") {
                c.refuse(if k < self.listen.len() { "listen" } else { "connect" }, format!("{e:?}: tcp/HOST:PORT"));
            }
        }
        c.range("link_timeout_s", self.link_timeout_s, Self::LINK_TIMEOUT_S);
        c.range("max_age_s", self.max_age_s, Self::MAX_AGE_S);
        for (i, o) in self.out.iter().enumerate() {
            if robotx_msgs::topic::info(&o.topic).is_none() {
                c.refuse(&format!("out[{i}].topic"), format!("no topic {:?}", o.topic));
            }
            c.range(&format!("out[{i}].rate_hz"), o.rate_hz, Range::new(0.0, 1_000.0));
        }
        for t in &self.inbound {
            if robotx_msgs::topic::info(t).is_none() {
                c.refuse("inbound", format!("no topic {t:?}"));
            }
            if self.out.iter().any(|o| &o.topic == t) {
                c.refuse("inbound", format!("{t:?} goes out too: a topic crosses one way"));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_is_the_default_and_bad_files_are_refused_at_their_line() {
        let shipped = LinkConfig::from_toml_str(include_str!("../../../data/links/shore.toml")).unwrap();
        assert_eq!(shipped, LinkConfig::default());
        let e = LinkConfig::from_toml_str("vehicle = \"wamv\"\nlink_timeout_s = 3.0\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("link_timeout_s"), "{e}");
        let e = LinkConfig::from_toml_str("out = [{ topic = \"nav/stat\", rate_hz = 1.0 }]\n").unwrap_err().to_string();
        assert!(e.contains("out[0].topic") && e.contains("nav/stat"), "{e}");
        let e = LinkConfig::from_toml_str("inbound = [\"nav/state\"]\n").unwrap_err().to_string();
        assert!(e.contains("one way"), "{e}");
        let e = LinkConfig::from_toml_str("listen = [\"udp/0.0.0.0:1\"]\n").unwrap_err().to_string();
        assert!(e.contains("tcp/HOST:PORT"), "{e}");
        let e = LinkConfig::from_toml_str("vehicel = \"x\"\n").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("vehicel"), "{e}");
    }
}
