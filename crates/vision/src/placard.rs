//! Dock placards: a dark symbol (circle, triangle or cross) on a light board.
//!
//! 1. Candidates are the dark stable regions ([`crate::mser`]) of the frame's grey at half
//!    resolution: a symbol 30 m off is still 9 x 12 px there, and the half frame costs a
//!    quarter of the full one.
//! 2. Each is filtered by size and aspect ratio (and nested duplicates dropped: a crisp
//!    symbol is stable at many levels), then checked at full resolution:
//!    - **nesting**: a ring around it, a third of its width out across and of its height up
//!      and down, must be board. The board's grey is the ring's 70th percentile; it must clear
//!      the midpoint between it and the symbol's darkest by `min_contrast`, and `min_ring` of
//!      each side's samples must be near it on three of the four sides (a post or a buoy in
//!      front may take the fourth);
//!    - the symbol is the component of pixels under that midpoint (or just over the region's
//!      own level, if lower: a dark occluder beside it stays out) around the region's darkest
//!      pixel. It must close inside the ring, and fill most of the candidate's box;
//!    - **holes**: it must have none bigger than `max_hole` of its area.
//! 3. Decoding works in the symbol's own affine frame. All three symbols have isotropic second
//!    moments (3- or 4-fold symmetry), so whitening the pixels by their covariance `C`
//!    (`x' = C^{-1/2} (x - mu)`, the symmetric root, which adds no rotation) undoes the
//!    foreshortening of a board seen off-axis. The grey image is sampled on a grid in that
//!    frame, over a few small rotations for the boat's roll, and compared by normalised
//!    cross-correlation with templates drawn at unit covariance: circle, triangle (apex up),
//!    cross, and a square that only ever rejects.
//! 4. Two affine-invariant shape measures must agree with the best template:
//!    `k = A / sqrt(det C)` (circle `4 pi` = 12.6, the most any shape has; triangle
//!    `6 sqrt 3` = 10.4; the 0.99 x 0.33 m cross 10.3), and solidity, the area over the
//!    convex hull's (cross 0.71, the others 1). A circle needs `k` of 12.45: blur makes a
//!    square (12) or a dark dome-shaped buoy at the waterline (12.2-12.4) correlate with the
//!    circle's template, but leaves a circle's `k` where it was.
//!
//! A false placard sends the boat into the wrong bay, so the detector abstains unless the best
//! template correlates at `min_ncc` and beats the other symbols by `min_margin` (and the
//! square by `min_square_margin`).

use crate::colour::RgbImage;
use crate::mser::{Mser, MserParams, Region};
use robotx_msgs::Shape;

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacardParams {
    /// Dark regions of the half-resolution grey.
    pub mser: MserParams,
    /// Smallest symbol, full-resolution px (a 0.99 m cross at 30 m and 45 deg is ~250).
    pub min_area: u32,
    /// Bounding box width over height.
    pub aspect: [f32; 2],
    /// Least grey difference between the board and the symbol's midpoint.
    pub min_contrast: f32,
    /// Least share of a side of the ring that is board, on three sides of four.
    pub min_ring: f32,
    /// Largest hole in the symbol, as a share of its area.
    pub max_hole: f32,
    /// Least correlation with the best template.
    pub min_ncc: f32,
    /// Least lead of the best template's correlation over the other symbols'.
    pub min_margin: f32,
    /// Least lead over the square's (a circle and a square of one covariance correlate at
    /// about 0.93, so this lead is smaller; `k` tells them apart too).
    pub min_square_margin: f32,
    /// The cross's bar width over its length.
    pub cross_bar_ratio: f32,
}

impl Default for PlacardParams {
    fn default() -> Self {
        Self {
            mser: MserParams { delta: 8, min_area: 24, max_area: 20_000, max_variation: 0.3 },
            min_area: 150,
            aspect: [0.4, 1.7],
            min_contrast: 15.0,
            min_ring: 0.8,
            max_hole: 0.03,
            min_ncc: 0.8,
            min_margin: 0.1,
            min_square_margin: 0.0,

            cross_bar_ratio: 0.33 / 0.99,
        }
    }
}

/// One decoded placard symbol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placard {
    /// The symbol.
    pub shape: Shape,
    /// 0..1: how far the correlation and its lead clear their thresholds.
    pub confidence: f32,
    /// The symbol's box, `x0, y0, x1, y1` inclusive, px.
    pub bbox: [u16; 4],
    /// Its centroid, px.
    pub centre: [f32; 2],
    /// Correlation with each template: circle, triangle, cross, square.
    pub ncc: [f32; 4],
    /// `A / sqrt(det C)`.
    pub k: f32,
    /// Area over the convex hull's.
    pub solidity: f32,
}

/// Why a candidate was dropped (counted, for tuning and the tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rejections {
    /// Too small, the wrong aspect, or a duplicate of a region already taken.
    pub shape: u32,
    /// Not inside a light board.
    pub nesting: u32,
    /// With a hole.
    pub holes: u32,
    /// Decoded, but unsure: the measures disagree, or the correlation or its lead is short.
    pub abstained: u32,
}

/// The templates' grid: `GRID` x `GRID` cells over `[-EXTENT, EXTENT]^2` whitened units.
const GRID: usize = 24;
const EXTENT: f32 = 3.2;
/// Rotations tried, rad: the boat's roll and the camera's tilt.
const ROTATIONS: [f32; 5] = [-0.2, -0.1, 0.0, 0.1, 0.2];
const SHAPES: [Shape; 3] = [Shape::Circle, Shape::Triangle, Shape::Cross];

/// The placard detector and its buffers.
#[derive(Debug)]
pub struct PlacardDetector {
    params: PlacardParams,
    mser: Mser,
    grey: Vec<u8>,
    half: Vec<u8>,
    regions: Vec<Region>,
    /// Per crop pixel: 1 symbol, 2 outside reached from the border.
    mask: Vec<u8>,
    stack: Vec<u32>,
    /// Zero-mean, unit-norm templates: circle, triangle, cross, square.
    templates: [[f32; GRID * GRID]; 4],
    rejections: Rejections,
}

impl PlacardDetector {
    /// A detector with `params`.
    pub fn new(params: PlacardParams) -> Self {
        let templates = std::array::from_fn(|s| template(s, params.cross_bar_ratio));

        Self {
            params,
            mser: Mser::default(),
            grey: Vec::new(),
            half: Vec::new(),
            regions: Vec::new(),
            mask: Vec::new(),
            stack: Vec::new(),
            templates,
            rejections: Rejections::default(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &PlacardParams {
        &self.params
    }

    /// Candidates dropped in the last frame, by reason.
    pub fn rejections(&self) -> Rejections {
        self.rejections
    }

    /// The grey frame of the last call (BT.601 luma, as OpenCV's `RGB2GRAY`).
    pub fn grey(&self) -> &[u8] {
        &self.grey
    }

    /// The placards in `img`, into `out` (cleared; best first). An empty list is an abstention.
    pub fn detect(&mut self, img: &RgbImage<'_>, out: &mut Vec<Placard>) {
        out.clear();
        self.rejections = Rejections::default();
        let (w, h) = (img.width as usize, img.height as usize);
        if w < 4 || h < 4 || img.data.len() < 3 * w * h {
            return;
        }
        luma(img.data, w, h, &mut self.grey);
        let (hw, hh) = (w / 2, h / 2);
        halve(&self.grey, w, hw, hh, &mut self.half);
        let mut regions = std::mem::take(&mut self.regions);
        self.mser.detect(&self.half, hw, hh, true, &self.params.mser, &mut regions);
        // Largest first, so a symbol's nested duplicates (a crisp symbol is stable at many
        // levels) find it taken.
        regions.sort_unstable_by_key(|r| std::cmp::Reverse(r.area));
        let mut taken: Vec<[u16; 4]> = Vec::new();
        for r in &regions {
            let [x0, y0, x1, y1] = r.bbox.map(|v| v as usize * 2);
            let (bw, bh) = ((x1 + 2 - x0) as f32, (y1 + 2 - y0) as f32);
            let aspect = bw / bh;
            if (r.area * 4) < self.params.min_area
                || aspect < self.params.aspect[0]
                || aspect > self.params.aspect[1]
                || taken.iter().any(|t| overlap(t, &r.bbox) > 0.5)
            {
                self.rejections.shape += 1;
                continue;
            }
            let seed = (r.seed as usize % hw * 2, r.seed as usize / hw * 2);
            match self.examine(w, h, seed, r.level, [x0, y0, x1 + 1, y1 + 1]) {
                Ok(p) => {
                    taken.push(r.bbox);
                    out.push(p);
                }
                Err(Reject::Abstained) => {
                    taken.push(r.bbox);
                    self.rejections.abstained += 1;
                }
                Err(Reject::Nesting) => self.rejections.nesting += 1,
                Err(Reject::Holes) => self.rejections.holes += 1,
            }
        }
        self.regions = regions;
        out.sort_unstable_by(|a, b| b.confidence.total_cmp(&a.confidence));
    }

    /// One candidate at full resolution: its seed pixel and box (inclusive).
    fn examine(
        &mut self,
        w: usize,
        h: usize,
        seed: (usize, usize),
        level: u8,
        bbox: [usize; 4],
    ) -> Result<Placard, Reject> {
        let Self { grey: g, mask, stack, templates, params, .. } = self;
        let [x0, y0, x1, y1] = bbox;
        // The ring: the box grown by a third of the symbol's width across and of its height
        // up and down (a board seen off-axis is narrow), clipped to the frame; every second
        // pixel of its four sides.
        let (mx, my) = ((x1 - x0).div_ceil(3) + 1, (y1 - y0).div_ceil(3) + 1);
        let (rx0, ry0, rx1, ry1) =
            (x0.saturating_sub(mx), y0.saturating_sub(my), (x1 + mx).min(w - 1), (y1 + my).min(h - 1));
        // The ring's four sides, every second pixel.
        let mut sides: [Vec<u8>; 4] = Default::default();
        for x in (rx0..=rx1).step_by(2) {
            sides[0].push(g[ry0 * w + x]);
            sides[1].push(g[ry1 * w + x]);
        }
        for y in (ry0..=ry1).step_by(2) {
            sides[2].push(g[y * w + rx0]);
            sides[3].push(g[y * w + rx1]);
        }
        let mut ring: Vec<u8> = sides.concat();
        ring.sort_unstable();
        // The board's grey: the ring's 70th percentile, which is still board with one side
        // hidden (a median would be the background's then).
        let board = ring[ring.len() * 7 / 10] as f32;
        // The symbol's darkest, around the seed (the region's first pixel: its minimum).
        let (sx, sy) = (seed.0.min(w - 2), seed.1.min(h - 2));
        let (mut dark, mut start) = (u8::MAX, (sx, sy));
        for (x, y) in [(sx, sy), (sx + 1, sy), (sx, sy + 1), (sx + 1, sy + 1)] {
            if g[y * w + x] < dark {
                dark = g[y * w + x];
                start = (x, y);
            }
        }
        let mid = 0.5 * (board + dark as f32);
        if board - mid < params.min_contrast {
            return Err(Reject::Nesting);
        }
        // Board: the ring's pixels above three quarters of the way up from the symbol, in all
        // but one side (a post or a buoy in front may take one).
        let bright = |v: &u8| *v as f32 > mid + 0.5 * (board - mid);
        let lit: Vec<f32> =
            sides.iter().map(|sd| sd.iter().filter(|v| bright(v)).count() as f32 / sd.len().max(1) as f32).collect();
        let total = ring.iter().filter(|v| bright(v)).count() as f32 / ring.len() as f32;
        if lit.iter().filter(|&&l| l >= params.min_ring).count() < 3 || total < 0.6 {
            return Err(Reject::Nesting);
        }
        // The flood stops under the region's own level where that is lower than the midpoint:
        // a darker symbol against a dark occluder is still closed.
        let thr = mid.min(level as f32 + 2.0);
        // The symbol: pixels under `thr` joined to the start, inside the ring (exclusive).
        let (cw, ch) = (rx1 - rx0 + 1, ry1 - ry0 + 1);
        mask.clear();
        mask.resize(cw * ch, 0);
        stack.clear();
        let at = |x: usize, y: usize| (y - ry0) * cw + (x - rx0);
        mask[at(start.0, start.1)] = 1;
        stack.push(at(start.0, start.1) as u32);
        let t = thr as u8;
        let mut mom = Moments::default();
        let (mut bx0, mut by0, mut bx1, mut by1) = (cw, ch, 0, 0);
        while let Some(i) = stack.pop() {
            let (cx, cy) = (i as usize % cw, i as usize / cw);
            if cx == 0 || cy == 0 || cx + 1 == cw || cy + 1 == ch {
                return Err(Reject::Nesting);
            }
            mom.add(cx as f64, cy as f64);
            (bx0, by0, bx1, by1) = (bx0.min(cx), by0.min(cy), bx1.max(cx), by1.max(cy));
            for j in [i as usize - 1, i as usize + 1, i as usize - cw, i as usize + cw] {
                if mask[j] == 0 && g[(ry0 + j / cw) * w + rx0 + j % cw] <= t {
                    mask[j] = 1;
                    stack.push(j as u32);
                }
            }
        }
        // The symbol must be the candidate, not a dark speck in a larger dark region whose
        // box the ring was drawn around (its nested regions come next).
        let area = mom.n as u32;
        let fits = |a: usize, b: usize| 4 * (a + 3) >= 3 * b;
        if area < params.min_area || !fits(bx1 - bx0, x1 - x0) || !fits(by1 - by0, y1 - y0) {
            return Err(Reject::Nesting);
        }
        // Holes: what the outside, flooded from the symbol box's rim, does not reach.
        let holes = holes(mask, stack, cw, [bx0, by0, bx1, by1]);
        if holes as f32 > params.max_hole * area as f32 {
            return Err(Reject::Holes);
        }
        let solidity = area as f32 / hull_area(mask, cw, [bx0, by0, bx1, by1]).max(1.0);
        let (mu, c) = mom.mean_cov();
        let det = (c[0] * c[2] - c[1] * c[1]).max(1e-9);
        let k = (area as f64 / det.sqrt()) as f32;
        // Whitened frame: x = mu + C^{1/2} R(theta) u, with C^{1/2} = (C + s I) / t,
        // s = sqrt(det C), t = sqrt(tr C + 2 s).
        let s = det.sqrt();
        let tt = (c[0] + c[2] + 2.0 * s).sqrt();
        let root = [(c[0] + s) / tt, c[1] / tt, (c[2] + s) / tt];
        let centre = [(mu[0] + rx0 as f64) as f32, (mu[1] + ry0 as f64) as f32];
        let mut ncc = [f32::MIN; 4];
        let mut samples = [0f32; GRID * GRID];
        for theta in ROTATIONS {
            let (sn, cs) = theta.sin_cos();
            for (gi, smp) in samples.iter_mut().enumerate() {
                let u = ((gi % GRID) as f32 + 0.5) * (2.0 * EXTENT / GRID as f32) - EXTENT;
                let v = ((gi / GRID) as f32 + 0.5) * (2.0 * EXTENT / GRID as f32) - EXTENT;
                let (ru, rv) = ((cs * u - sn * v) as f64, (sn * u + cs * v) as f64);
                let px = centre[0] as f64 + root[0] * ru + root[1] * rv;
                let py = centre[1] as f64 + root[1] * ru + root[2] * rv;
                *smp = 255.0 - bilinear(g, w, h, px as f32, py as f32);
            }
            let mean = samples.iter().sum::<f32>() / samples.len() as f32;
            let norm = samples.iter().map(|a| (a - mean) * (a - mean)).sum::<f32>().sqrt().max(1e-6);
            for (k, tpl) in templates.iter().enumerate() {
                let dot: f32 = samples.iter().zip(tpl).map(|(a, t)| (a - mean) * t).sum();
                ncc[k] = ncc[k].max(dot / norm);
            }
        }
        let best = (0..3).max_by(|&a, &b| ncc[a].total_cmp(&ncc[b])).unwrap_or(0);

        let next = (0..3).filter(|&i| i != best).map(|i| ncc[i]).fold(f32::MIN, f32::max);
        let lead = ncc[best] - next;
        let shape = SHAPES[best];
        let measures_agree = match shape {
            // Near the circle's 12.57, the most any shape has: blur leaves a circle's `k` where
            // it was (a square's is 12, a dark dome-shaped buoy's 12.2-12.4), but makes a
            // square or a dome correlate with the circle's template.
            Shape::Circle => k >= 12.45 && solidity >= 0.85,
            Shape::Triangle => (9.0..11.6).contains(&k) && solidity >= 0.82,
            Shape::Cross => (8.6..11.6).contains(&k) && (0.55..0.8).contains(&solidity),
            Shape::Unknown => false,
        };
        if !measures_agree
            || ncc[best] < params.min_ncc
            || lead < params.min_margin
            || ncc[best] - ncc[3] < params.min_square_margin
        {
            return Err(Reject::Abstained);
        }
        let confidence = ((ncc[best] - params.min_ncc) / (1.0 - params.min_ncc)).clamp(0.0, 1.0).sqrt()
            * ((lead - params.min_margin) / (0.3 - params.min_margin)).clamp(0.0, 1.0).sqrt();
        let px = |v: usize, o: usize| (v + o).min(u16::MAX as usize) as u16;
        Ok(Placard {
            shape,
            confidence: 0.5 + 0.5 * confidence,
            bbox: [px(bx0, rx0), px(by0, ry0), px(bx1, rx0), px(by1, ry0)],
            centre,
            ncc,
            k,
            solidity,
        })
    }
}

impl Default for PlacardDetector {
    fn default() -> Self {
        Self::new(PlacardParams::default())
    }
}

/// Why [`PlacardDetector::examine`] dropped a candidate.
enum Reject {
    Nesting,
    Holes,
    Abstained,
}

/// Pixel count, sums and sums of squares.
#[derive(Default)]
struct Moments {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
}

impl Moments {
    fn add(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
    }

    /// Centroid and covariance `[xx, xy, yy]`, each pixel a unit square (`+1/12`).
    fn mean_cov(&self) -> ([f64; 2], [f64; 3]) {
        let n = self.n.max(1.0);
        let (mx, my) = (self.sx / n, self.sy / n);
        ([mx, my], [self.sxx / n - mx * mx + 1.0 / 12.0, self.sxy / n - mx * my, self.syy / n - my * my + 1.0 / 12.0])
    }
}

/// Non-symbol pixels inside `bbox` (of a `cw`-wide mask) that the outside cannot reach.
fn holes(mask: &mut [u8], stack: &mut Vec<u32>, cw: usize, bbox: [usize; 4]) -> u32 {
    let [x0, y0, x1, y1] = bbox;
    stack.clear();
    let push = |mask: &mut [u8], stack: &mut Vec<u32>, x: usize, y: usize| {
        let i = y * cw + x;
        if mask[i] == 0 {
            mask[i] = 2;
            stack.push(i as u32);
        }
    };
    for x in x0..=x1 {
        push(mask, stack, x, y0);
        push(mask, stack, x, y1);
    }
    for y in y0..=y1 {
        push(mask, stack, x0, y);
        push(mask, stack, x1, y);
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i as usize % cw, i as usize / cw);
        if x > x0 {
            push(mask, stack, x - 1, y);
        }
        if x < x1 {
            push(mask, stack, x + 1, y);
        }
        if y > y0 {
            push(mask, stack, x, y - 1);
        }
        if y < y1 {
            push(mask, stack, x, y + 1);
        }
    }
    let mut n = 0;
    for y in y0..=y1 {
        n += mask[y * cw + x0..=y * cw + x1].iter().filter(|&&m| m == 0).count() as u32;
    }
    n
}

/// Area of the convex hull of the symbol's pixels (as unit squares): the hull of each row's
/// outer corners, by Andrew's monotone chain.
fn hull_area(mask: &[u8], cw: usize, bbox: [usize; 4]) -> f32 {
    let [x0, y0, x1, y1] = bbox;
    let mut pts: Vec<(f32, f32)> = Vec::with_capacity(4 * (y1 - y0 + 1));
    for y in y0..=y1 {
        let row = &mask[y * cw + x0..=y * cw + x1];
        let (Some(a), Some(b)) = (row.iter().position(|&m| m == 1), row.iter().rposition(|&m| m == 1)) else {
            continue;
        };
        let (l, r, yf) = ((x0 + a) as f32 - 0.5, (x0 + b) as f32 + 0.5, y as f32);
        pts.extend([(l, yf - 0.5), (l, yf + 0.5), (r, yf - 0.5), (r, yf + 0.5)]);
    }
    pts.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return 0.0;
    }
    let cross = |o: (f32, f32), a: (f32, f32), b: (f32, f32)| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let mut hull: Vec<(f32, f32)> = Vec::with_capacity(pts.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f32, f32)>> =
            if pass == 0 { Box::new(pts.iter()) } else { Box::new(pts.iter().rev()) };
        for &p in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    let n = hull.len();
    0.5 * (0..n)
        .map(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f32>()
        .abs()
}

/// Grey at `(x, y)`, bilinear, clamped to the image.
fn bilinear(g: &[u8], w: usize, h: usize, x: f32, y: f32) -> f32 {
    let x = x.clamp(0.0, (w - 1) as f32 - 1e-3);
    let y = y.clamp(0.0, (h - 1) as f32 - 1e-3);
    let (xi, yi) = (x as usize, y as usize);
    let (fx, fy) = (x - xi as f32, y - yi as f32);
    let i = yi * w + xi;
    let (a, b, c, d) = (g[i] as f32, g[i + 1] as f32, g[i + w] as f32, g[i + w + 1] as f32);
    a + (b - a) * fx + (c - a) * fy + (a - b - c + d) * fx * fy
}

/// The share of two boxes' union their intersection is.
fn overlap(a: &[u16; 4], b: &[u16; 4]) -> f32 {
    let area = |r: &[u16; 4]| (r[2] as f32 - r[0] as f32 + 1.0) * (r[3] as f32 - r[1] as f32 + 1.0);
    let iw = (a[2].min(b[2]) as f32 - a[0].max(b[0]) as f32 + 1.0).max(0.0);
    let ih = (a[3].min(b[3]) as f32 - a[1].max(b[1]) as f32 + 1.0).max(0.0);
    let i = iw * ih;
    i / (area(a) + area(b) - i)
}

/// BT.601 luma, `(4899 R + 9617 G + 1868 B + 2^13) >> 14`, as OpenCV's `RGB2GRAY`.
pub fn luma(rgb: &[u8], w: usize, h: usize, out: &mut Vec<u8>) {
    out.clear();
    out.resize(w * h, 0);
    // 16 pixels at a time from 48 bytes: the fixed-size chunks let the compiler vectorise.
    let (whole, rest) = rgb[..3 * w * h].split_at(3 * w * h / 48 * 48);
    let y = |p: &[u8]| ((p[0] as u32 * 4899 + p[1] as u32 * 9617 + p[2] as u32 * 1868 + 8192) >> 14) as u8;
    for (o, c) in out.chunks_exact_mut(16).zip(whole.chunks_exact(48)) {
        let c: &[u8; 48] = c.try_into().unwrap_or(&[0; 48]);
        let r: [u32; 16] = std::array::from_fn(|k| c[3 * k] as u32);
        let g: [u32; 16] = std::array::from_fn(|k| c[3 * k + 1] as u32);
        let b: [u32; 16] = std::array::from_fn(|k| c[3 * k + 2] as u32);
        for k in 0..16 {
            o[k] = ((r[k] * 4899 + g[k] * 9617 + b[k] * 1868 + 8192) >> 14) as u8;
        }
    }
    for (o, p) in out[whole.len() / 3..].iter_mut().zip(rest.chunks_exact(3)) {
        *o = y(p);
    }
}

/// The `hw` x `hh` mean of each 2 x 2 block of the `w`-wide grey `g`.
fn halve(g: &[u8], w: usize, hw: usize, hh: usize, out: &mut Vec<u8>) {
    out.clear();
    out.reserve(hw * hh);
    for y in 0..hh {
        let (r0, r1) = (&g[2 * y * w..2 * y * w + 2 * hw], &g[(2 * y + 1) * w..(2 * y + 1) * w + 2 * hw]);
        out.extend(
            r0.chunks_exact(2)
                .zip(r1.chunks_exact(2))
                .map(|(a, b)| ((a[0] as u16 + a[1] as u16 + b[0] as u16 + b[1] as u16 + 2) >> 2) as u8),
        );
    }
}

/// Whether whitened-frame point `(u, v)` (`v` down, as the image) is inside template `s`:
/// 0 circle, 1 triangle apex up, 2 cross of bar ratio `bar`, 3 square; each scaled to unit
/// variance along both axes.
fn inside(s: usize, u: f32, v: f32, bar: f32) -> bool {
    match s {
        // var = r^2 / 4.
        0 => u * u + v * v <= 4.0,
        1 => {
            // Side a with a^2 / 24 = 1; circumradius a / sqrt 3; centroid at the origin.
            let a = 24f32.sqrt();
            let r = a / 3f32.sqrt();
            v <= 0.5 * r && u.abs() <= (v + r) / (1.5 * r) * 0.5 * a
        }
        2 => {
            // Bars L x bL: var = L^2 (b^3 + b - b^4) / (12 (2b - b^2)), set to 1.
            let var_per_l2 = (bar.powi(3) + bar - bar.powi(4)) / 12.0 / (2.0 * bar - bar * bar);
            let l = 1.0 / var_per_l2.sqrt();
            let (hl, hb) = (0.5 * l, 0.5 * bar * l);
            (u.abs() <= hl && v.abs() <= hb) || (u.abs() <= hb && v.abs() <= hl)
        }
        // var = s^2 / 12.
        _ => u.abs() <= 0.5 * 12f32.sqrt() && v.abs() <= 0.5 * 12f32.sqrt(),
    }
}

/// Template `s` on the grid, 4 x 4 supersampled, then zero mean and unit norm.
fn template(s: usize, bar: f32) -> [f32; GRID * GRID] {
    let cell = 2.0 * EXTENT / GRID as f32;
    let mut t = [0f32; GRID * GRID];
    for (i, c) in t.iter_mut().enumerate() {
        let (gx, gy) = ((i % GRID) as f32, (i / GRID) as f32);
        let mut hits = 0;
        for sy in 0..4 {
            for sx in 0..4 {
                let u = (gx + (sx as f32 + 0.5) / 4.0) * cell - EXTENT;
                let v = (gy + (sy as f32 + 0.5) / 4.0) * cell - EXTENT;
                hits += inside(s, u, v, bar) as u32;
            }
        }
        *c = hits as f32 / 16.0;
    }
    let mean = t.iter().sum::<f32>() / t.len() as f32;
    let norm = t.iter().map(|a| (a - mean) * (a - mean)).sum::<f32>().sqrt().max(1e-6);
    t.map(|a| (a - mean) / norm)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w` x `h` RGB frame of grey `bg`, a board `(x0, y0, x1, y1)` of 235, and a symbol of
    /// 20 drawn by `inside(s, ...)` at centre `c`, scaled by `scale` px per whitened unit and
    /// squeezed across by `squeeze` (a board seen off-axis).
    fn frame(s: usize, c: (f32, f32), scale: f32, squeeze: f32, board: [usize; 4]) -> (Vec<u8>, u32, u32) {
        let (w, h) = (320usize, 240usize);
        let mut g = vec![90u8; w * h];
        for (i, v) in g.iter_mut().enumerate() {
            let (x, y) = (i % w, i / w);
            *v = 80 + ((x * 7 + y * 13) % 17) as u8;
            if (board[0]..board[2]).contains(&x) && (board[1]..board[3]).contains(&y) {
                *v = 235;
                let (u, vv) = ((x as f32 - c.0) / (scale * squeeze), (y as f32 - c.1) / scale);
                if inside(s, u, vv, 1.0 / 3.0) {
                    *v = 20;
                }
            }
        }
        (g.iter().flat_map(|&v| [v, v, v]).collect(), w as u32, h as u32)
    }

    #[test]
    fn each_symbol_is_decoded_head_on_and_squeezed_as_at_45_degrees() {
        let mut det = PlacardDetector::default();
        let mut out = Vec::new();
        for (s, want) in SHAPES.iter().enumerate() {
            for squeeze in [1.0, 0.7] {
                let (rgb, w, h) = frame(s, (160.0, 120.0), 9.0, squeeze, [110, 40, 210, 200]);
                det.detect(&RgbImage { width: w, height: h, data: &rgb }, &mut out);
                assert_eq!(out.len(), 1, "{want:?} squeeze {squeeze}: {out:?} {:?}", det.rejections());
                assert_eq!(out[0].shape, *want, "{:?}", out[0]);
                assert!(out[0].confidence > 0.5, "{:?}", out[0]);
                let c = out[0].centre;
                assert!((c[0] - 160.0).abs() < 1.5 && (c[1] - 120.0).abs() < 1.5, "{:?}", out[0]);
            }
        }
    }

    #[test]
    fn a_square_or_a_symbol_not_inside_a_board_is_not_a_placard() {
        let mut det = PlacardDetector::default();
        let mut out = Vec::new();
        let (rgb, w, h) = frame(3, (160.0, 120.0), 9.0, 1.0, [110, 40, 210, 200]);
        det.detect(&RgbImage { width: w, height: h, data: &rgb }, &mut out);
        assert!(out.is_empty(), "a square: {out:?}");
        assert!(det.rejections().abstained >= 1, "{:?}", det.rejections());
        // The board cut off just beside the circle, as by a post in front: still a placard.
        let (rgb, w, h) = frame(0, (160.0, 120.0), 9.0, 1.0, [110, 40, 182, 200]);
        det.detect(&RgbImage { width: w, height: h, data: &rgb }, &mut out);
        assert_eq!(out.iter().map(|p| p.shape).collect::<Vec<_>>(), [Shape::Circle], "one side hidden");
        // Cut off beside it and under it: two sides of the ring are not board.
        let (rgb, w, h) = frame(0, (160.0, 120.0), 9.0, 1.0, [110, 40, 182, 145]);
        det.detect(&RgbImage { width: w, height: h, data: &rgb }, &mut out);
        assert!(out.is_empty(), "off the board: {out:?}");
        assert!(det.rejections().nesting >= 1, "{:?}", det.rejections());
    }

    #[test]
    fn short_tiny_or_blank_frames_give_nothing_and_do_not_panic() {
        let mut det = PlacardDetector::default();
        let mut out = vec![];
        let (rgb, w, h) = frame(1, (160.0, 120.0), 9.0, 1.0, [110, 40, 210, 200]);
        // Truncated, as a frame cut short in transport.
        det.detect(&RgbImage { width: w, height: h, data: &rgb[..rgb.len() / 2] }, &mut out);
        assert!(out.is_empty());
        for (w, h) in [(0, 0), (1, 1), (3, 100), (5, 5)] {
            det.detect(&RgbImage { width: w, height: h, data: &vec![7; 3 * (w * h) as usize] }, &mut out);
            assert!(out.is_empty());
        }
        // A symbol against the frame's edge, and a black frame with a white dot.
        let (rgb, w, h) = frame(0, (4.0, 4.0), 9.0, 1.0, [0, 0, 60, 60]);
        det.detect(&RgbImage { width: w, height: h, data: &rgb }, &mut out);
        assert!(out.is_empty(), "{out:?}");
        let mut dark = vec![0u8; 3 * 320 * 240];
        dark[3 * (120 * 320 + 160)..3 * (120 * 320 + 161)].fill(255);
        det.detect(&RgbImage { width: 320, height: 240, data: &dark }, &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn the_templates_measures_are_the_formulas() {
        // Whitened templates: k = A / sqrt(det C) with C = I is the area in whitened units.
        let cell = 2.0 * EXTENT / 400.0;
        for (s, k) in [(0usize, 4.0 * std::f32::consts::PI), (1, 6.0 * 3f32.sqrt()), (2, 10.34), (3, 12.0)] {
            let mut m = Moments::default();
            for i in 0..400 * 400 {
                let (u, v) = (((i % 400) as f32 + 0.5) * cell - EXTENT, ((i / 400) as f32 + 0.5) * cell - EXTENT);
                if inside(s, u, v, 0.33 / 0.99) {
                    m.add(u as f64, v as f64);
                }
            }
            let n = m.n;
            let (mu, _) = m.mean_cov();
            let var_u = m.sxx / n - mu[0] * mu[0];
            let var_v = m.syy / n - mu[1] * mu[1];
            let area = n as f32 * cell * cell;
            assert!((var_u - 1.0).abs() < 0.02 && (var_v - 1.0).abs() < 0.02, "{s}: {var_u} {var_v}");
            assert!((area - k).abs() < 0.1, "{s}: area {area}, want {k}");
        }
    }
}
