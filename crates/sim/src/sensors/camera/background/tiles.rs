//! What each 16 x 16 px tile of the ray grid can show (water only, sky only, or anything), from
//! its corner rays and the shore's bounds: most tiles then skip the per-sample classification.

use super::shore::{BLOCK, SHORE_BINS, ShoreColumns, pseudo_angle};

/// What a 16 x 16 px tile of the ray grid can show, from the grid's rays at its corners: every
/// ray of the tile is a positive blend of them, so its `tan` elevation lies below the largest
/// corner's where they all point down, above the smallest where they all point up, and its
/// azimuth between the corners'; the shore bins of that azimuth span bound the wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TileKind {
    /// Water only (below the waterline of every bin it spans).
    Water,
    /// Sky only (above every top).
    Sky,
    /// Anything: per-pixel classification.
    Mixed,
}

/// The kind of every tile, row-major (`gh - 1` rows of `gw - 1`), into `out`.
pub(crate) fn tile_kinds(grid_world: &[[f32; 3]], gw: usize, shore: &ShoreColumns, out: &mut Vec<TileKind>) {
    out.clear();
    let gh = grid_world.len() / gw;
    // A margin for the rounding of the bilinear blend, and a bin either side.
    const MARGIN: f32 = 1e-3;
    let bins = SHORE_BINS as f32 / 4.0;
    for j in 0..gh.saturating_sub(1) {
        for c in 0..gw.saturating_sub(1) {
            let corners = [(j, c), (j, c + 1), (j + 1, c), (j + 1, c + 1)].map(|(r, k)| grid_world[r * gw + k]);
            let (mut down, mut up) = (true, true);
            let (mut te_max, mut te_min) = (f32::MIN, f32::MAX);
            let mut pa = [0.0f32; 4];
            for (d, p) in corners.iter().zip(pa.iter_mut()) {
                let te = d[2] / (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-20);
                down &= d[2] < 0.0;
                up &= d[2] > 0.0;
                te_max = te_max.max(te);
                te_min = te_min.min(te);
                *p = pseudo_angle(d[0], d[1]);
            }
            let (lo, hi) = pa.iter().fold((f32::MAX, f32::MIN), |(l, h), &p| (l.min(p), h.max(p)));
            // Across the 0/4 wrap: take the short way round.
            let (lo, hi) = if hi - lo > 2.0 {
                pa.iter()
                    .map(|&p| if p < 2.0 { p + 4.0 } else { p })
                    .fold((f32::MAX, f32::MIN), |(l, h), p| (l.min(p), h.max(p)))
            } else {
                (lo, hi)
            };
            let (b0, b1) = ((lo * bins) as i64 - 1, (hi * bins) as i64 + 1);
            let (mut lo_min, mut hi_max) = (f32::INFINITY, 0.0f32);
            let blocks = (SHORE_BINS / BLOCK) as i64;
            let (k0, k1) = (b0.div_euclid(BLOCK as i64), b1.div_euclid(BLOCK as i64));
            for k in k0..=k1.min(k0 + blocks - 1) {
                let [l, h] = shore.block_lohi[k.rem_euclid(blocks) as usize];
                lo_min = lo_min.min(l);
                hi_max = hi_max.max(h);
            }
            out.push(if down && te_max < lo_min - MARGIN {
                TileKind::Water
            } else if up && te_min > hi_max + MARGIN {
                TileKind::Sky
            } else {
                TileKind::Mixed
            });
        }
    }
}
