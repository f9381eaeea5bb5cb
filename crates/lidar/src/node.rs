//! The bus node: `sensors/lidar` and the navigation state in, `perception/features` out.
//!
//! The pose comes from [`robotx_nav::NavSource`]: `nav/state` when a valid one has arrived,
//! otherwise `nav/fix` and `nav/heading` with the fixes smoothed (their white noise would move
//! every world-frame centroid from scan to scan and break the persistent list's association of
//! buoys 1.5 m apart). Neither source carries roll or pitch, so the node treats the boat as
//! level; [`crate::Detector`] takes them when a source has them. One feature list goes out per
//! tick that received scans (the newest scan's, all scans processed).

use crate::config::{ConfigError, LidarConfig};
use crate::detector::{Detector, ScanStats};
use robotx_bus::{BusError, Context, Node, NodeError, Output, Setup, SliceInput, Trigger};
use robotx_msgs::{FeatureList, topic};
use robotx_nav::{NavPorts, NavSource};

#[derive(Clone, Copy)]
struct Ports {
    scan: SliceInput<topic::LidarScan>,
    nav: NavPorts,
    out: Output<topic::LidarFeatures>,
}

/// Algorithm 1 on the bus.
pub struct LidarNode {
    detector: Detector,
    ports: Option<Ports>,
    nav: NavSource,
    out: Box<FeatureList>,
    last: ScanStats,
    scans: u64,
    skipped: u64,
}

impl LidarNode {
    /// A node running `config`.
    pub fn new(config: LidarConfig) -> Result<Self, ConfigError> {
        Ok(Self {
            detector: Detector::new(config)?,
            ports: None,
            nav: NavSource::new(),
            out: Box::default(),
            last: ScanStats::default(),
            scans: 0,
            skipped: 0,
        })
    }

    /// The algorithm's state (for tests and diagnostics).
    pub fn detector(&self) -> &Detector {
        &self.detector
    }

    /// The newest scan's statistics.
    pub fn last_stats(&self) -> ScanStats {
        self.last
    }

    /// Scans processed, and scans skipped for want of a pose.
    pub fn counts(&self) -> (u64, u64) {
        (self.scans, self.skipped)
    }
}

impl Node for LidarNode {
    fn name(&self) -> &str {
        "lidar"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            scan: s.subscribe_slice::<topic::LidarScan>(Trigger::Wake)?,
            nav: NavPorts::setup(s)?,
            out: s.publish::<topic::LidarFeatures>()?,
        });
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("lidar node not set up".into()) };
        p.nav.read(ctx, &mut self.nav);
        let pose = self.nav.pose();
        let mut newest = None;
        let (detector, last, scans, skipped) = (&mut self.detector, &mut self.last, &mut self.scans, &mut self.skipped);
        ctx.read_slice(&p.scan, |meta, points| {
            let Some(pose) = pose else {
                *skipped += 1;
                return;
            };
            *last = detector.process(meta.stamp, points, &meta.mount, &pose);
            *scans += 1;
            newest = Some(meta.stamp_end);
        });
        match newest {
            Some(stamp) => {
                self.detector.features(stamp, &mut self.out);
                ctx.publish(&p.out, &self.out);
            }
            None if pose.is_none() && self.skipped > 0 => {
                tracing::debug!(skipped = self.skipped, "lidar scans skipped: no navigation state yet");
            }
            None => {}
        }
        Ok(())
    }
}
