//! Maximally stable extremal regions on a component tree (the placard detector's candidates).
//!
//! A bright extremal region at level `t` is a connected component of `{p : I(p) >= t}`; the
//! components of all levels nest into a tree (the max-tree). It is built in one pass of
//! union-find over the pixels taken brightest first (Berger et al. 2007: each pixel's parent is
//! the pixel of the component it joins, then a canonical pass makes every pixel point at its
//! component's representative), with areas and bounding boxes summed from the leaves up. A
//! region `R` at level `t` is stable when its area hardly grows over `delta` levels:
//! `v(R) = (|R_{t - delta}| - |R|) / |R|`, `R_{t - delta}` its ancestor `delta` levels down;
//! the maximally stable ones are those whose `v` is under `max_variation` and no more than
//! their parent's and their children's (ties kept: a region that does not grow at all is as
//! stable as its parent). Dark regions are the bright regions of the inverted image.
//! Linear in the pixels but for the union-find's near-constant factor; buffers are reused.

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

/// A pixel's union-find entry: its set's parent, and at a root the set's rank and the pixel
/// standing for the component.
#[derive(Clone, Copy, Debug, Default)]
struct Uf {
    zpar: u32,
    repr: u32,
    rank: u32,
}

/// The component tree's buffers, kept from frame to frame.
#[derive(Debug, Default)]
pub struct Mser {
    order: Vec<u32>,
    parent: Vec<u32>,
    uf: Vec<Uf>,
    area: Vec<u32>,
    bbox: Vec<[u16; 4]>,
    var: Vec<f32>,
    child_min: Vec<f32>,
}

impl Mser {
    /// The bright stable regions of the `width` x `height` grey image `img`, into `out`;
    /// `dark` takes the dark ones instead (the bright regions of `255 - I`).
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
        if n == 0 || img.len() < n || width > u16::MAX as usize + 1 || height > u16::MAX as usize + 1 {
            return;
        }
        let level = |i: usize| if dark { 255 - img[i] } else { img[i] };
        // Pixels in increasing order of level (a counting sort).
        let mut count = [0u32; 257];
        for i in 0..n {
            count[level(i) as usize + 1] += 1;
        }
        for l in 0..256 {
            count[l + 1] += count[l];
        }
        self.order.clear();
        self.order.resize(n, 0);
        for i in 0..n {
            let l = level(i) as usize;
            self.order[count[l] as usize] = i as u32;
            count[l] += 1;
        }
        // Union-find, brightest first: a pixel's parent is the pixel whose component it joined.
        // The union-find forest (by rank) is apart from the tree (`parent`); a set's root
        // knows the pixel that stands for the component now. Root, rank and that pixel sit
        // together, one cache line for the lookups that dominate.
        self.parent.clear();
        self.parent.resize(n, NONE);
        self.uf.clear();
        self.uf.resize(n, Uf { zpar: NONE, repr: NONE, rank: 0 });
        for k in (0..n).rev() {
            let p = self.order[k] as usize;
            self.parent[p] = p as u32;
            self.uf[p] = Uf { zpar: p as u32, repr: p as u32, rank: 0 };
            let mut zp = p;
            let (x, y) = (p % width, p / width);
            let neighbours = [
                (x > 0).then(|| p - 1),
                (x + 1 < width).then(|| p + 1),
                (y > 0).then(|| p - width),
                (y + 1 < height).then(|| p + width),
            ];
            for q in neighbours.into_iter().flatten() {
                if self.uf[q].zpar == NONE {
                    continue;
                }
                let zq = find(&mut self.uf, q);
                if zq == zp {
                    continue;
                }
                self.parent[self.uf[zq].repr as usize] = p as u32;
                let (hi, lo) = if self.uf[zp].rank < self.uf[zq].rank { (zq, zp) } else { (zp, zq) };
                self.uf[lo].zpar = hi as u32;
                if self.uf[hi].rank == self.uf[lo].rank {
                    self.uf[hi].rank += 1;
                }
                self.uf[hi].repr = p as u32;
                zp = hi;
            }
        }
        // Canonical: every pixel points at its component's representative, and a
        // representative at its parent component's.
        for k in 0..n {
            let p = self.order[k] as usize;
            let q = self.parent[p] as usize;
            let pq = self.parent[q] as usize;
            if level(pq) == level(q) {
                self.parent[p] = pq as u32;
            }
        }
        // Areas and boxes, leaves first.
        self.area.clear();
        self.area.resize(n, 1);
        self.bbox.clear();
        self.bbox.extend((0..n).map(|i| {
            let (x, y) = ((i % width) as u16, (i / width) as u16);
            [x, y, x, y]
        }));
        for k in (0..n).rev() {
            let p = self.order[k] as usize;
            let q = self.parent[p] as usize;
            if q != p {
                self.area[q] += self.area[p];
                let (a, b) = (self.bbox[p], self.bbox[q]);
                self.bbox[q] = [b[0].min(a[0]), b[1].min(a[1]), b[2].max(a[2]), b[3].max(a[3])];
            }
        }
        // Variations of the representatives: the ancestor `delta` levels down.
        let canonical = |p: usize, parent: &[u32]| {
            let q = parent[p] as usize;
            q == p || level(q) != level(p)
        };
        self.var.clear();
        self.var.resize(n, f32::INFINITY);
        self.child_min.clear();
        self.child_min.resize(n, f32::INFINITY);
        let delta = prm.delta as i32;
        for p in 0..n {
            // Regions under the smallest area are never reported, and a textured frame is
            // mostly such nodes, each with a long walk: their variation stays infinite (they do
            // not suppress a parent).
            if !canonical(p, &self.parent) || self.area[p] < prm.min_area {
                continue;
            }
            let lp = level(p) as i32;
            let mut a = p;
            loop {
                let q = self.parent[a] as usize;
                if q == a || (level(q) as i32) < lp - delta {
                    break;
                }
                a = q;
            }
            self.var[p] = (self.area[a] - self.area[p]) as f32 / self.area[p] as f32;
        }
        for p in 0..n {
            let q = self.parent[p] as usize;
            if q != p && canonical(p, &self.parent) {
                self.child_min[q] = self.child_min[q].min(self.var[p]);
            }
        }
        for p in 0..n {
            if !canonical(p, &self.parent) {
                continue;
            }
            let (v, a) = (self.var[p], self.area[p]);
            let q = self.parent[p] as usize;
            let parent_var = if q == p { f32::INFINITY } else { self.var[q] };
            if v <= prm.max_variation
                && (prm.min_area..=prm.max_area).contains(&a)
                && v <= parent_var
                && v <= self.child_min[p]
            {
                let l = level(p);
                out.push(Region {
                    level: if dark { 255 - l } else { l },
                    area: a,
                    bbox: self.bbox[p],
                    variation: v,
                    seed: p as u32,
                });
            }
        }
    }
}

/// The root of `q` in the union-find forest, compressing the path.
fn find(uf: &mut [Uf], q: usize) -> usize {
    let mut r = q;
    while uf[r].zpar as usize != r {
        r = uf[r].zpar as usize;
    }
    let mut c = q;
    while uf[c].zpar as usize != r {
        let next = uf[c].zpar as usize;
        uf[c].zpar = r as u32;
        c = next;
    }
    r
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
}
