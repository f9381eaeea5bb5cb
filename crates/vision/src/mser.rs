//! Maximally stable extremal regions (the placard detector's candidates), by Nistér and
//! Stewénius's linear-time flood fill (ECCV 2008).
//!
//! A dark extremal region at level `t` is a connected component of `{p : I(p) <= t}`; the
//! components of all levels nest into a tree. The flood fill builds that tree in one pass that
//! stays local in the image: it always grows the current component from its lowest boundary
//! pixel (boundary pixels wait in 256 stacks, one per level, found through a bit mask), descends
//! whenever it meets a lower pixel (a new component), and when the boundary's lowest level rises
//! it raises the top component or merges it into the one under it. Each (component, level) it
//! leaves becomes a node with its area and bounding box. A region `R` at level `t` is stable
//! when its area hardly grows over `delta` levels:
//! `v(R) = (|R_{t + delta}| - |R|) / |R|`, `R_{t + delta}` its ancestor at most `delta` levels
//! up; the maximally stable ones are those whose `v` is under `max_variation` and no more than
//! their parent's and their children's (ties kept: a region that does not grow at all is as
//! stable as its parent). Bright regions are the dark regions of `255 - I`. Buffers are
//! reused from frame to frame.

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MserParams {
    /// Levels over which the area's growth is measured.
    pub delta: u8,
    /// Smallest region, px.
    pub min_area: u32,
    /// Largest region, px.
    pub max_area: u32,
    /// Largest growth over `delta` levels, relative to the area.
    pub max_variation: f32,
}

impl Default for MserParams {
    fn default() -> Self {
        Self { delta: 5, min_area: 30, max_area: 200_000, max_variation: 0.25 }
    }
}

/// One stable region.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Region {
    /// Its level: the least intensity in it (bright regions) or the most (dark ones).
    pub level: u8,
    /// Pixels.
    pub area: u32,
    /// Bounding box, `x0..=x1` by `y0..=y1`.
    pub bbox: [u16; 4],
    /// Its variation `v`.
    pub variation: f32,
    /// A pixel of it (its representative), `y * width + x`.
    pub seed: u32,
}

const NONE: u32 = u32::MAX;
/// Set on a pixel the flood has reached.
const VISITED: u16 = 0x100;

/// One (component, level) of the tree.
#[derive(Clone, Copy, Debug)]
struct Node {
    level: u8,
    area: u32,
    bbox: [u16; 4],
    parent: u32,
    seed: u32,
}

/// A component being grown: its level now, its node at that level, and its sums so far.
#[derive(Clone, Copy, Debug)]
struct Comp {
    level: u16,
    node: u32,
    area: u32,
    bbox: [u16; 4],
    seed: u32,
}

impl Comp {
    const SENTINEL: Comp = Comp { level: 256, node: NONE, area: 0, bbox: [0; 4], seed: NONE };

    #[inline]
    fn absorb(&mut self, other: &Comp) {
        self.area += other.area;
        let (a, b) = (other.bbox, self.bbox);
        self.bbox = [b[0].min(a[0]), b[1].min(a[1]), b[2].max(a[2]), b[3].max(a[3])];
    }
}

/// The flood fill's buffers, kept from frame to frame.
#[derive(Debug, Default)]
pub struct Mser {
    /// Levels with a one-pixel border, and a pixel's [`VISITED`] bit: one load per neighbour,
    /// and the border, marked visited, needs no bounds test.
    lv: Vec<u16>,
    /// Boundary pixels, `(index << 3) | next edge`, in one segment per level.
    heap: Vec<u32>,
    nodes: Vec<Node>,
    comps: Vec<Comp>,
    var: Vec<f32>,
    child_min: Vec<f32>,
}

impl Mser {
    /// The bright stable regions of the `width` x `height` grey image `img`, into `out`;
    /// `dark` takes the dark ones instead.
    pub fn detect(
        &mut self,
        img: &[u8],
        width: usize,
        height: usize,
        dark: bool,
        prm: &MserParams,
        out: &mut Vec<Region>,
    ) {
        out.clear();
        let n = width * height;
        if n == 0 || img.len() < n || width > u16::MAX as usize || height > u16::MAX as usize || n >= 1 << 27 {
            return;
        }
        let stride = width + 2;
        // Pad, and count the pixels at each level (the stacks' segments).
        self.lv.clear();
        self.lv.resize(stride * (height + 2), VISITED);
        let mut count = [0u32; 256];
        let flip = if dark { 0 } else { 255 };
        for (y, row) in img[..n].chunks_exact(width).enumerate() {
            let o = (y + 1) * stride + 1;
            for (d, &v) in self.lv[o..o + width].iter_mut().zip(row) {
                *d = (v ^ flip) as u16;
            }
        }
        for &v in &img[..n] {
            count[(v ^ flip) as usize] += 1;
        }
        let mut top = [0u32; 256];
        let mut acc = 0;
        for l in 0..256 {
            top[l] = acc;
            acc += count[l];
        }
        let base = top;
        self.heap.clear();
        self.heap.resize(n, 0);
        let mut mask = [0u64; 4];
        self.build(width, &mut top, &base, &mut mask);
        self.select(width, dark, prm, out);
    }

    /// The flood fill: every (component, level) into `nodes`.
    fn build(&mut self, width: usize, top: &mut [u32; 256], base: &[u32; 256], mask: &mut [u64; 4]) {
        let stride = width + 2;
        let offsets = [1isize, stride as isize, -1, -(stride as isize)];
        // `y = (i * inv) >> 40`: exact for these sizes, and no division per pixel.
        let inv = (1u64 << 40).div_ceil(stride as u64);
        let xy = |i: usize| {
            let y = ((i as u64 * inv) >> 40) as usize;
            ((i - y * stride - 1) as u16, (y - 1) as u16)
        };
        let Self { lv, heap, nodes, comps, .. } = self;
        nodes.clear();
        comps.clear();
        comps.push(Comp::SENTINEL);
        let mut src = stride + 1;
        lv[src] |= VISITED;
        let mut level = lv[src] as u8;
        let mut edge = 0usize;
        let new_comp = |nodes: &mut Vec<Node>, level: u8, seed: usize| {
            nodes.push(Node { level, area: 0, bbox: [0; 4], parent: NONE, seed: seed as u32 });
            Comp {
                level: level as u16,
                node: (nodes.len() - 1) as u32,
                area: 0,
                bbox: [u16::MAX, u16::MAX, 0, 0],
                seed: seed as u32,
            }
        };
        // The component being grown is kept here, out of the stack: it changes every pixel.
        let mut cur = new_comp(nodes, level, src);
        loop {
            // Explore the current pixel's remaining edges; descend into a lower neighbour.
            while edge < 4 {
                let nb = (src as isize + offsets[edge]) as usize;
                edge += 1;
                let s = lv[nb];
                if s & VISITED != 0 {
                    continue;
                }
                lv[nb] = s | VISITED;
                let l = s as u8;
                if l < level {
                    let t = &mut top[level as usize];
                    heap[*t as usize] = ((src as u32) << 3) | edge as u32;
                    *t += 1;
                    mask[level as usize >> 6] |= 1 << (level & 63);
                    src = nb;
                    edge = 0;
                    level = l;
                    comps.push(cur);
                    cur = new_comp(nodes, level, src);
                } else {
                    let t = &mut top[l as usize];
                    heap[*t as usize] = (nb as u32) << 3;
                    *t += 1;
                    mask[l as usize >> 6] |= 1 << (l & 63);
                }
            }
            // Every edge done: the pixel joins the current component.
            let (x, y) = xy(src);
            cur.area += 1;
            cur.bbox = [cur.bbox[0].min(x), cur.bbox[1].min(y), cur.bbox[2].max(x), cur.bbox[3].max(y)];
            // The lowest boundary pixel is next.
            let Some(w) = mask.iter().position(|&m| m != 0) else { break };
            let l = (w * 64 + mask[w].trailing_zeros() as usize) as u8;
            let t = &mut top[l as usize];
            *t -= 1;
            let e = heap[*t as usize];
            if *t == base[l as usize] {
                mask[w] &= !(1 << (l & 63));
            }
            src = (e >> 3) as usize;
            edge = (e & 7) as usize;
            if l != level {
                level = l;
                raise(nodes, comps, &mut cur, level);
            }
        }
        // The root: the whole image.
        loop {
            finish(nodes, &cur);
            match comps.pop() {
                Some(mut under) if under.node != NONE => {
                    nodes[cur.node as usize].parent = under.node;
                    under.absorb(&cur);
                    cur = under;
                }
                _ => break,
            }
        }
    }

    /// Variations, then the maximally stable nodes into `out`.
    fn select(&mut self, width: usize, dark: bool, prm: &MserParams, out: &mut Vec<Region>) {
        let Self { nodes, var, child_min, .. } = self;
        let m = nodes.len();
        var.clear();
        var.resize(m, f32::INFINITY);
        child_min.clear();
        child_min.resize(m, f32::INFINITY);
        let delta = prm.delta as u16;
        for (i, nd) in nodes.iter().enumerate() {
            // Regions under the smallest area are never reported, and a textured frame is
            // mostly such nodes: their variation stays infinite (they suppress no parent).
            if nd.area < prm.min_area {
                continue;
            }
            let lim = nd.level as u16 + delta;
            let mut a = i;
            while let Some(p) = nodes.get(nodes[a].parent as usize) {
                if p.level as u16 > lim {
                    break;
                }
                a = nodes[a].parent as usize;
            }
            var[i] = (nodes[a].area - nd.area) as f32 / nd.area as f32;
        }
        for (i, nd) in nodes.iter().enumerate() {
            if let Some(c) = child_min.get_mut(nd.parent as usize) {
                *c = c.min(var[i]);
            }
        }
        for (i, nd) in nodes.iter().enumerate() {
            let v = var[i];
            let parent_var = var.get(nd.parent as usize).copied().unwrap_or(f32::INFINITY);
            if v <= prm.max_variation
                && (prm.min_area..=prm.max_area).contains(&nd.area)
                && v <= parent_var
                && v <= child_min[i]
            {
                out.push(Region {
                    level: if dark { nd.level } else { 255 - nd.level },
                    area: nd.area,
                    bbox: nd.bbox,
                    variation: v,
                    seed: {
                        // Padded to unpadded.
                        let (x, y) = (nd.seed as usize % (width + 2), nd.seed as usize / (width + 2));
                        ((y - 1) * width + x - 1) as u32
                    },
                });
            }
        }
    }
}

/// Record `c` as its node's final sums.
#[inline]
fn finish(nodes: &mut [Node], c: &Comp) {
    let nd = &mut nodes[c.node as usize];
    nd.area = c.area;
    nd.bbox = c.bbox;
}

/// The boundary's lowest level rose to `level`: the current component is raised to it (a new
/// node over its old one) or, where the component under it on the stack is already that low,
/// merged into that one, which becomes current.
#[inline(never)]
fn raise(nodes: &mut Vec<Node>, comps: &mut Vec<Comp>, cur: &mut Comp, level: u8) {
    let l = level as u16;
    loop {
        finish(nodes, cur);
        // The sentinel's level, 256, is above every level.
        let under_level = comps.last().map_or(256, |u| u.level);
        if l < under_level {
            nodes.push(Node { level, area: 0, bbox: [0; 4], parent: NONE, seed: cur.seed });
            let id = (nodes.len() - 1) as u32;
            nodes[cur.node as usize].parent = id;
            cur.node = id;
            cur.level = l;
            return;
        }
        let Some(mut under) = comps.pop() else { return };
        nodes[cur.node as usize].parent = under.node;
        under.absorb(cur);
        *cur = under;
        if l == cur.level {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w` x `h` grey image of `bg` with rectangles `(x0, y0, x1, y1, value)` drawn in order.
    fn image(w: usize, h: usize, bg: u8, rects: &[(usize, usize, usize, usize, u8)]) -> Vec<u8> {
        let mut img = vec![bg; w * h];
        for &(x0, y0, x1, y1, v) in rects {
            for y in y0..y1 {
                for x in x0..x1 {
                    img[y * w + x] = v;
                }
            }
        }
        img
    }

    #[test]
    fn a_white_board_with_a_dark_symbol_gives_a_bright_and_a_dark_region() {
        // Water at 90 with a little texture, a board at 230, a symbol at 20 on it.
        let (w, h) = (120, 90);
        let mut img = image(w, h, 90, &[(30, 20, 90, 70, 230), (50, 35, 70, 55, 20)]);
        for (i, v) in img.iter_mut().enumerate() {
            if *v == 90 {
                *v = 85 + ((i * 7919) % 11) as u8;
            }
        }
        let mut m = Mser::default();
        let p = MserParams::default();
        let mut bright = Vec::new();
        m.detect(&img, w, h, false, &p, &mut bright);
        let board = bright.iter().find(|r| r.bbox == [30, 20, 89, 69]).unwrap_or_else(|| panic!("{bright:?}"));
        // The board's component includes its symbol's hole at levels above 20.
        assert_eq!(board.area, 60 * 50 - 20 * 20, "{board:?}");
        let mut dark = Vec::new();
        m.detect(&img, w, h, true, &p, &mut dark);
        let symbol = dark.iter().find(|r| r.bbox == [50, 35, 69, 54]).unwrap_or_else(|| panic!("{dark:?}"));
        assert_eq!((symbol.area, symbol.level), (400, 20));
        // The textured water is not stable anywhere small.
        assert!(bright.iter().chain(&dark).all(|r| r.area >= 400), "{bright:?} {dark:?}");
    }

    #[test]
    fn a_ramp_has_no_stable_region_and_a_step_has_one() {
        let (w, h) = (64, 64);
        let ramp: Vec<u8> = (0..w * h).map(|i| ((i % w) * 4) as u8).collect();
        let mut m = Mser::default();
        let mut out = Vec::new();
        m.detect(&ramp, w, h, false, &MserParams { max_area: 4000, ..MserParams::default() }, &mut out);
        assert!(out.is_empty(), "{out:?}");
        let step = image(w, h, 40, &[(10, 10, 30, 40, 200)]);
        m.detect(&step, w, h, false, &MserParams { max_area: 4000, ..MserParams::default() }, &mut out);
        assert_eq!(out.len(), 1, "{out:?}");
        assert_eq!((out[0].area, out[0].bbox), (600, [10, 10, 29, 39]));
    }

    /// The definition itself, slowly: the components of `{I <= t}` at every `t`, each pixel
    /// set once with its level (its largest intensity), its parent the least strict superset,
    /// its variation against the component at `level + delta`.
    fn brute_force_dark(img: &[u8], w: usize, h: usize, prm: &MserParams) -> Vec<(u8, u32, [u16; 4])> {
        use std::collections::BTreeMap;
        // Set (sorted pixels) -> level.
        let mut sets: BTreeMap<Vec<u32>, u8> = BTreeMap::new();
        let mut label_at = vec![vec![usize::MAX; w * h]; 256];
        let mut comps_at: Vec<Vec<Vec<u32>>> = vec![Vec::new(); 256];
        for t in 0..256usize {
            let mut lab = vec![usize::MAX; w * h];
            for s in 0..w * h {
                if img[s] as usize > t || lab[s] != usize::MAX {
                    continue;
                }
                let id = comps_at[t].len();
                let mut stack = vec![s];
                lab[s] = id;
                let mut px = Vec::new();
                while let Some(p) = stack.pop() {
                    px.push(p as u32);
                    let (x, y) = (p % w, p / w);
                    let mut nb = Vec::new();
                    if x > 0 {
                        nb.push(p - 1)
                    }
                    if x + 1 < w {
                        nb.push(p + 1)
                    }
                    if y > 0 {
                        nb.push(p - w)
                    }
                    if y + 1 < h {
                        nb.push(p + w)
                    }
                    for q in nb {
                        if img[q] as usize <= t && lab[q] == usize::MAX {
                            lab[q] = id;
                            stack.push(q);
                        }
                    }
                }
                px.sort_unstable();
                let level = px.iter().map(|&p| img[p as usize]).max().unwrap_or(0);
                sets.entry(px.clone()).or_insert(level);
                comps_at[t].push(px);
            }
            label_at[t] = lab;
        }
        let mut out = Vec::new();
        let var = |px: &Vec<u32>, level: u8| {
            let t = (level as usize + prm.delta as usize).min(255);
            let big = &comps_at[t][label_at[t][px[0] as usize]];
            (big.len() - px.len()) as f32 / px.len() as f32
        };
        let parent = |px: &Vec<u32>, level: u8| {
            (level as usize + 1..256).map(|t| &comps_at[t][label_at[t][px[0] as usize]]).find(|c| c.len() > px.len())
        };
        for (px, &level) in &sets {
            let v = if (px.len() as u32) < prm.min_area { f32::INFINITY } else { var(px, level) };
            let pv = parent(px, level).map_or(f32::INFINITY, |pp| {
                if (pp.len() as u32) < prm.min_area { f32::INFINITY } else { var(pp, sets[pp]) }
            });
            let cv = sets
                .iter()
                .filter(|(c, l)| parent(c, **l) == Some(px))
                .map(|(c, l)| if (c.len() as u32) < prm.min_area { f32::INFINITY } else { var(c, *l) })
                .fold(f32::INFINITY, f32::min);
            let area = px.len() as u32;
            if v <= prm.max_variation && (prm.min_area..=prm.max_area).contains(&area) && v <= pv && v <= cv {
                let xs = px.iter().map(|&p| (p as usize % w) as u16);
                let ys = px.iter().map(|&p| (p as usize / w) as u16);
                let bbox = [
                    xs.clone().min().unwrap_or(0),
                    ys.clone().min().unwrap_or(0),
                    xs.max().unwrap_or(0),
                    ys.max().unwrap_or(0),
                ];
                out.push((level, area, bbox));
            }
        }
        out.sort_unstable();
        out
    }

    #[test]
    fn the_flood_fill_gives_exactly_the_definitions_regions() {
        // Blobs at a few levels on a noisy ground, small enough for the slow definition.
        let (w, h) = (28, 22);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as u32
        };
        let mut total = 0;
        for _ in 0..12 {
            let mut img: Vec<u8> = (0..w * h).map(|_| 120 + (rnd() % 9) as u8).collect();
            for _ in 0..5 {
                let (x0, y0) = ((rnd() % w as u32) as usize, (rnd() % h as u32) as usize);
                let (bw, bh, v) = (2 + (rnd() % 9) as usize, 2 + (rnd() % 7) as usize, (rnd() % 250) as u8);
                for y in y0..(y0 + bh).min(h) {
                    for x in x0..(x0 + bw).min(w) {
                        img[y * w + x] = v.saturating_add((rnd() % 4) as u8);
                    }
                }
            }
            let prm = MserParams { delta: 3, min_area: 6, max_area: 400, max_variation: 0.5 };
            let mut m = Mser::default();
            for dark in [true, false] {
                let mut out = Vec::new();
                m.detect(&img, w, h, dark, &prm, &mut out);
                let mut ours: Vec<_> =
                    out.iter().map(|r| (if dark { r.level } else { 255 - r.level }, r.area, r.bbox)).collect();
                ours.sort_unstable();
                let inverted: Vec<u8> = img.iter().map(|v| 255 - v).collect();
                let want = brute_force_dark(if dark { &img } else { &inverted }, w, h, &prm);
                assert_eq!(ours, want, "dark {dark}");
                total += want.len();
                // Each seed lies in its region's box.
                for r in &out {
                    let (x, y) = ((r.seed as usize % w) as u16, (r.seed as usize / w) as u16);
                    assert!(x >= r.bbox[0] && x <= r.bbox[2] && y >= r.bbox[1] && y <= r.bbox[3], "{r:?}");
                }
            }
        }
        assert!(total > 30, "{total} regions: the images must exercise the selection");
    }
}
