//! The dock's known shape: its outline as 2D faces of the dock frame, the footprints that tell a
//! hit on a top from a hit on a face, the bays and the boards.

use super::cells::FaceGrid;
use super::config::ModelConfig;
use super::outline::{Rect, Segment, outline};
use crate::config::ConfigError;
use robotx_config::Config as _;

/// Points are matched to faces at most this far, m: the solver's widest gate.
pub const REACH_M: f64 = 2.5;

/// The dock in its own frame (origin at the middle bay's mouth, +x into the bays, y left).
#[derive(Clone, Debug, PartialEq)]
pub struct DockModel {
    segments: Vec<Segment>,
    grid: FaceGrid,
    parts: Vec<Rect>,
    bays: Vec<[f64; 2]>,
    placards: Vec<[f64; 2]>,
    placard_z_m: f64,
    centre: [f64; 2],
    min: [f64; 2],
    max: [f64; 2],
}

impl Default for DockModel {
    /// The RobotX dock (`data/lidar/dock.toml`).
    fn default() -> Self {
        Self::build(&ModelConfig::default())
    }
}

impl DockModel {
    /// The model of a validated design.
    pub fn from_config(c: &ModelConfig) -> Result<Self, ConfigError> {
        c.validate()?;
        Ok(Self::build(c))
    }

    fn build(c: &ModelConfig) -> Self {
        let mut parts: Vec<Rect> = c
            .boxes
            .iter()
            .map(|b| Rect {
                min: [b.centre_m[0] - 0.5 * b.size_m[0], b.centre_m[1] - 0.5 * b.size_m[1]],
                max: [b.centre_m[0] + 0.5 * b.size_m[0], b.centre_m[1] + 0.5 * b.size_m[1]],
                top: b.height_m,
            })
            .collect();
        parts.extend(c.placards.iter().map(|p| Rect {
            min: [p.centre_m[0] - 0.5 * p.thickness_m, p.centre_m[1] - 0.5 * p.width_m],
            max: [p.centre_m[0] + 0.5 * p.thickness_m, p.centre_m[1] + 0.5 * p.width_m],
            top: p.top_m,
        }));
        let mut segments = Vec::new();
        outline(&parts, &mut segments);
        let mut min = [f64::INFINITY; 2];
        let mut max = [f64::NEG_INFINITY; 2];
        for r in &parts {
            for k in 0..2 {
                min[k] = min[k].min(r.min[k]);
                max[k] = max[k].max(r.max[k]);
            }
        }
        let n = c.placards.len().max(1) as f64;
        Self {
            grid: FaceGrid::new(&segments, min, max, REACH_M),
            segments,
            parts,
            bays: c.bays_m.clone(),
            placards: c.placards.iter().map(|p| p.centre_m).collect(),
            placard_z_m: c.placards.iter().map(|p| 0.5 * (p.bottom_m + p.top_m)).sum::<f64>() / n,
            centre: [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])],
            min,
            max,
        }
    }

    /// The outline's faces, dock frame.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The faces that may be within `REACH_M` (2.5 m, the widest gate) of `p` (dock frame).
    #[inline]
    pub fn faces_near(&self, p: [f64; 2]) -> &[u16] {
        self.grid.near(p)
    }

    /// True when `p` (dock frame) is inside a box's or a board's footprint.
    #[inline]
    pub fn inside(&self, p: [f64; 2]) -> bool {
        self.parts.iter().any(|r| r.contains(p))
    }

    /// True when `p` (dock frame) is within `margin` of the footprints' bounding box.
    #[inline]
    pub fn near(&self, p: [f64; 2], margin: f64) -> bool {
        p[0] >= self.min[0] - margin
            && p[0] <= self.max[0] + margin
            && p[1] >= self.min[1] - margin
            && p[1] <= self.max[1] + margin
    }

    /// The centre of the footprints' bounding box, dock frame, m.
    pub fn centre(&self) -> [f64; 2] {
        self.centre
    }

    /// The bounding box of the footprints, dock frame: lower and upper corners, m.
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        (self.min, self.max)
    }

    /// Bay centres, dock frame, numbered from -y.
    pub fn bays(&self) -> &[[f64; 2]] {
        &self.bays
    }

    /// Board centres (footprint), dock frame.
    pub fn placards(&self) -> &[[f64; 2]] {
        &self.placards
    }

    /// The boards' mean centre height above the water, m.
    pub fn placard_z_m(&self) -> f64 {
        self.placard_z_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_msgs::Pose2;

    #[test]
    fn the_default_outline_is_the_comb_with_its_boards() {
        let m = DockModel::default();
        let total: f64 = m.segments().iter().map(Segment::length).sum();
        // Fingers' sides 8 x 6, the wall's ends 2 x 2, the tips 4 x 2, the wall's back 20, the
        // bays' backs beside the boards 6 x 1, the boards' fronts and backs 2 x 3 x 2.
        let expected = 48.0 + 4.0 + 8.0 + 20.0 + 6.0 + 12.0;
        assert!((total - expected).abs() < 1e-9, "{total} m of outline");
        assert!(DockModel::from_config(&ModelConfig::default()).unwrap() == m);
        assert!(m.inside([3.0, 9.5]) && m.inside([7.5, 0.0]) && !m.inside([3.0, 0.0]));
        assert_eq!(m.centre(), [4.0, 0.0]);
        assert_eq!(m.bays().len(), 3);
        assert!((m.placard_z_m() - 1.5).abs() < 1e-12);
        let pose = Pose2 { x: 10.0, y: -5.0, yaw: 0.7 };
        let w = pose.to_world([3.0, -6.0]);
        let d = pose.to_body(w);
        assert!((d[0] - 3.0).abs() < 1e-12 && (d[1] + 6.0).abs() < 1e-12);
    }
}
