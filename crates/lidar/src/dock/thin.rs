//! The points the fit uses: finite, near the docking area, one centroid per square cell, with
//! the least height the cell's points surely have.
//!
//! A board 3 m tall puts a dozen rings on one line in the plane; a 0.4 m face one or two. One
//! centroid per `cell` keeps each face's weight its length, not its height. A point's floor is
//! its height less `margin + r tan(tilt)` at range `r` from the sensor (the boat's roll and
//! pitch are unknown: a degree at 20 m is 0.35 m); a cell's is the highest of its points'.

use robotx_msgs::Region;

/// Cell coordinates are offset by this so that they pack as unsigned 32-bit halves.
const OFFSET: i64 = 1 << 31;

/// How a scan is thinned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thinning {
    /// Points farther than this outside the area are dropped, m.
    pub area_margin: f64,
    /// Cell width, m.
    pub cell: f64,
    /// Most points kept.
    pub max: usize,
    /// The floor's fixed margin below a point's height, m.
    pub height_margin: f64,
    /// `tan` of the tilt allowed for.
    pub tilt: f64,
}

/// Writes into `out` the centroids of `points` (east, north, height) within the margin of
/// `area`, one per cell, each with its floor; at most `max` (strided down when more). `sensor`
/// is where the scan was taken from; `keys` is scratch.
pub fn thin(
    points: &[[f64; 3]],
    sensor: [f64; 2],
    area: &Region,
    t: &Thinning,
    keys: &mut Vec<(u64, u32)>,
    out: &mut Vec<[f64; 3]>,
) {
    let (margin, cell, max) = (t.area_margin, t.cell, t.max);
    keys.clear();
    out.clear();
    let near = |p: [f64; 2]| near_area(area, p, margin);
    for (i, &p) in points.iter().enumerate() {
        let finite = p.iter().all(|v| v.is_finite()) && p[0].abs() < 1e6 && p[1].abs() < 1e6;
        if !finite || !near([p[0], p[1]]) {
            continue;
        }
        let ix = ((p[0] / cell).floor() as i64 + OFFSET) as u64;
        let iy = ((p[1] / cell).floor() as i64 + OFFSET) as u64;
        keys.push((ix << 32 | (iy & 0xFFFF_FFFF), i as u32));
    }
    keys.sort_unstable();
    let mut k = 0;
    while k < keys.len() {
        let key = keys[k].0;
        let (mut sx, mut sy, mut n, mut top) = (0.0, 0.0, 0.0, f64::NEG_INFINITY);
        while k < keys.len() && keys[k].0 == key {
            let p = points[keys[k].1 as usize];
            let floor = p[2] - t.height_margin - t.tilt * (p[0] - sensor[0]).hypot(p[1] - sensor[1]);
            (sx, sy, n, top) = (sx + p[0], sy + p[1], n + 1.0, top.max(floor));
            k += 1;
        }
        out.push([sx / n, sy / n, top]);
    }
    if out.len() > max && max > 0 {
        let stride = out.len().div_ceil(max);
        let kept = out.len().div_ceil(stride);
        for j in 0..kept {
            out[j] = out[j * stride];
        }
        out.truncate(kept);
    }
}

/// True when `p` is within `margin` of `area` (a cheap box test first).
fn near_area(area: &Region, p: [f64; 2], margin: f64) -> bool {
    let c = area.corners.as_slice();
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for q in c {
        (lo[0], lo[1], hi[0], hi[1]) = (lo[0].min(q.x), lo[1].min(q.y), hi[0].max(q.x), hi[1].max(q.y));
    }
    if p[0] < lo[0] - margin || p[0] > hi[0] + margin || p[1] < lo[1] - margin || p[1] > hi[1] + margin {
        return false;
    }
    area.distance(p) <= margin
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stacked_rings_become_one_point_and_far_or_broken_points_go() {
        let area = Region::from_corners(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]);
        let t = Thinning { area_margin: 5.0, cell: 0.1, max: 100, height_margin: 0.1, tilt: 0.05 };
        let mut pts = vec![[5.01, 5.01, 0.3], [5.03, 5.05, 2.5], [5.05, 5.09, 1.0]];
        pts.extend([[12.0, 5.0, 0.3], [30.0, 5.0, 0.3], [f64::NAN, 5.0, 0.3], [5.0, f64::INFINITY, 0.3]]);
        pts.push([5.0, 5.0, f64::NAN]);
        let (mut keys, mut out) = (Vec::new(), Vec::new());
        // From 10.03 m west of the highest point: its floor is 2.5 - 0.1 - 0.05 * 10.03.
        thin(&pts, [-5.0, 5.05], &area, &t, &mut keys, &mut out);
        assert_eq!(out.len(), 2, "{out:?}");
        assert!((out[0][0] - 5.03).abs() < 1e-12 && (out[0][1] - 5.05).abs() < 1e-12);
        assert!((out[0][2] - (2.4 - 0.05 * 10.03)).abs() < 1e-3, "{:?}", out[0]);
        assert_eq!([out[1][0], out[1][1]], [12.0, 5.0]);
        let many: Vec<[f64; 3]> = (0..1000).map(|k| [0.5 * (k % 20) as f64, 0.1 * (k / 20) as f64, 0.0]).collect();
        thin(&many, [0.0, 0.0], &area, &Thinning { area_margin: 0.0, max: 300, ..t }, &mut keys, &mut out);
        assert!(out.len() <= 300 && out.len() > 200, "{}", out.len());
        thin(&pts, [0.0, 0.0], &Region::default(), &t, &mut keys, &mut out);
        assert!(out.is_empty(), "an empty area holds nothing");
    }
}
