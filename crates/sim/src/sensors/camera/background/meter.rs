//! What auto exposure reads of a frame without blur: the background's samples are encoded to
//! display counts before they are interpolated, so the meter reads their linear copy.

use super::rows::RowSoa;
use crate::sensors::camera::objects::RowBuffers;

/// The meter's sum over row `y` (even) in a display-space frame: luminance at every fourth
/// pixel in linear light (clipped at 2, as the meter sees saturated pixels), the parts' where
/// they show in `parts`, else the background's sample there (from `a`); and the count.
pub(crate) fn meter_row(
    rows: &RowBuffers,
    a: &RowSoa,
    y: usize,
    parts: std::ops::Range<usize>,
    w: usize,
) -> (f64, u64) {
    let s = if a.samples[0].y == y { &a.samples[0] } else { &a.samples[1] };
    let hit = rows.hit_prim();
    let (mut sum, mut n) = (0.0f64, 0u64);
    for x in (0..w).step_by(4) {
        let c = if parts.contains(&x) && hit[x] != u32::MAX {
            [rows.rgb[0][x], rows.rgb[1][x], rows.rgb[2][x]]
        } else {
            [s.lin[0][x / 2], s.lin[1][x / 2], s.lin[2][x / 2]]
        };
        sum += (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]).min(2.0) as f64;
        n += 1;
    }
    (sum, n)
}
