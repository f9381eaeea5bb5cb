//! Integer grid keys for the voxel grid and the clusterer, and the radix sort that orders them.
//!
//! A point `p` falls in cell `k = floor(p * inv)` per axis. The key packs `k - k_min` of the
//! three axes (x highest, z lowest) into just as many bits as this scan's extent needs, so
//! sorting by key orders cells by x, then y, then z, and a scan of a few hundred metres needs
//! about 30 bits: three passes of an 11-bit LSD radix sort, linear in the points, where a
//! comparison sort of 45k keys costs several times more.

use crate::math::{Point3, Real};

/// Cell indices are clamped to +-2^20 per axis, so a key never needs more than 63 bits.
const AXIS_LIMIT: i32 = 1 << 20;

/// `floor(x)` as an integer, inlined and vectorisable (the libm call was a tenth of a scan's
/// time): the truncation, less one where it rounded up. NaN gives 0; the caller clamps range.
#[inline]
pub fn floor_i32(x: Real) -> i32 {
    let t = x as i32;
    t - i32::from((t as Real) > x)
}

/// An axis-aligned box that holds a set of points (empty: `lo > hi`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Smallest coordinates, m.
    pub lo: Point3,
    /// Largest coordinates, m.
    pub hi: Point3,
}

impl Bounds {
    /// No points.
    pub const EMPTY: Bounds = Bounds { lo: [Real::INFINITY; 3], hi: [Real::NEG_INFINITY; 3] };

    /// The box of `points`.
    pub fn of(points: impl Iterator<Item = Point3>) -> Self {
        let mut b = Self::EMPTY;
        for p in points {
            b.include(p, true);
        }
        b
    }

    /// Grows the box to hold `p` when `keep` (a select, not a branch: a caller culling at
    /// random keeps its loop branch-free). Comparisons, not f32::min/max, so they compile to
    /// minss/maxss.
    #[inline(always)]
    pub fn include(&mut self, p: Point3, keep: bool) {
        for ((lo, hi), x) in self.lo.iter_mut().zip(self.hi.iter_mut()).zip(p) {
            *lo = if keep && x < *lo { x } else { *lo };
            *hi = if keep && x > *hi { x } else { *hi };
        }
    }
}

/// Packs a point's cell into a sortable key sized to a scan's extent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyPacker {
    inv: [Real; 3],
    origin: [i32; 3],
    max: [i32; 3],
    bits: [u32; 3],
}

impl KeyPacker {
    /// A packer for cells of `1 / inv` per axis that covers every point of `points`, with
    /// `pad` spare cells on each side of each axis (so neighbour keys up to `pad` away can be
    /// formed by adding to a key, without a borrow into the next axis).
    pub fn fit(points: impl Iterator<Item = Point3>, inv: [Real; 3], pad: i32) -> Self {
        Self::new(&Bounds::of(points), inv, pad)
    }

    /// [`Self::fit`] for points known to lie in `bounds`.
    pub fn new(bounds: &Bounds, inv: [Real; 3], pad: i32) -> Self {
        // floor is monotone: the extreme cells are the cells of the extreme coordinates.
        let (lo, hi) = (bounds.lo, bounds.hi);
        let mut origin = [0; 3];
        let mut bits = [1; 3];
        for a in 0..3 {
            // No points (or only NaN): the packer's one-bit default fields.
            if lo[a].partial_cmp(&hi[a]).is_none_or(|o| o.is_gt()) {
                continue;
            }
            let (l, h) = (cell(lo[a], inv[a]), cell(hi[a], inv[a]));
            origin[a] = l - pad;
            let span = (h - l + 2 * pad + 1) as u64;
            bits[a] = (64 - span.leading_zeros()).max(1);
        }
        let max = bits.map(|b| (1i32 << b) - 1);
        Self { inv, origin, max, bits }
    }

    /// The cell indices of `p` relative to the origin (each in `0..2^bits`).
    #[inline(always)]
    pub fn coords(&self, p: Point3) -> [u64; 3] {
        let mut c = [0; 3];
        for a in 0..3 {
            c[a] = (cell(p[a], self.inv[a]) - self.origin[a]).clamp(0, self.max[a]) as u64;
        }
        c
    }

    /// The key of `p`'s cell.
    #[inline(always)]
    pub fn key(&self, p: Point3) -> u64 {
        self.pack(self.coords(p))
    }

    /// The key of cell indices `c` (as [`Self::coords`] gives them).
    #[inline]
    pub fn pack(&self, c: [u64; 3]) -> u64 {
        (c[0] << (self.bits[1] + self.bits[2])) | (c[1] << self.bits[2]) | c[2]
    }

    /// Bits in a key.
    pub fn total_bits(&self) -> u32 {
        self.bits.iter().sum()
    }

    /// Bits of the x, y and z fields: `key >> z_bits` is a column key, to which adding 1 steps
    /// y and adding `1 << y_bits` steps x.
    pub fn field_bits(&self) -> [u32; 3] {
        self.bits
    }
}

/// `floor(x * inv)`, clamped to `+-AXIS_LIMIT`, in float and bit operations only, so a loop of
/// them vectorises on any x86-64 (a saturating float-to-int conversion does not): adding
/// `C = 1.5 * 2^23` rounds to an integer held in the low mantissa bits, whose bits are read
/// off; one less where that rounded up. Exact for every `|x * inv| < 2^22`; NaN gives some
/// cell, which the caller's clamp keeps in range.
#[inline(always)]
fn cell(x: Real, inv: Real) -> i32 {
    const LIMIT: Real = AXIS_LIMIT as Real;
    const C: Real = 12_582_912.0;
    let a = (x * inv).clamp(-LIMIT, LIMIT);
    let t = a + C;
    let rounded = t.to_bits() as i32 - C.to_bits() as i32;
    rounded - i32::from(t - C > a)
}

/// Keys of points, sorted, each with the index of its point; buffers reused (no allocation once
/// they have grown).
///
/// Keys of up to 32 bits (a scan of a few hundred metres) go packed with their index in one
/// `u64`, half the memory traffic of a pair, through an 11-bit LSD radix sort whose digit
/// histograms are all counted in one pass; wider keys take a comparison sort. Either way the
/// order is by key, then index.
#[derive(Debug, Default)]
pub struct SortedKeys {
    packed: Vec<u64>,
    tmp: Vec<u64>,
    wide: Vec<(u64, u32)>,
    is_wide: bool,
}

impl SortedKeys {
    /// Replaces the contents with the sorted keys of `points` under `packer`.
    pub fn sort(&mut self, packer: &KeyPacker, points: impl ExactSizeIterator<Item = Point3>) {
        self.wide.clear();
        self.is_wide = packer.total_bits() > 32;
        if self.is_wide {
            self.packed.clear();
            self.wide.extend(points.enumerate().map(|(i, p)| (packer.key(p), i as u32)));
            self.wide.sort_unstable();
        } else {
            // Every element is written below: resize without clearing (no memset per scan).
            self.packed.resize(points.len(), 0);
            for ((i, p), out) in points.enumerate().zip(self.packed.iter_mut()) {
                *out = (packer.key(p) << 32) | i as u64;
            }
            radix_sort(&mut self.packed, &mut self.tmp, packer.total_bits());
        }
    }

    /// How many keys.
    pub fn len(&self) -> usize {
        if self.is_wide { self.wide.len() } else { self.packed.len() }
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `k`-th smallest (key, point index).
    #[inline]
    pub fn get(&self, k: usize) -> (u64, u32) {
        if self.is_wide {
            self.wide[k]
        } else {
            let e = self.packed[k];
            (e >> 32, e as u32)
        }
    }
}

/// Sorts `(key << 32) | index` values by their key's low `bits` (at most 32), stable; `tmp`
/// is scratch. What [`SortedKeys::sort`] uses for keys of up to 32 bits.
pub fn radix_sort(v: &mut Vec<u64>, tmp: &mut Vec<u64>, bits: u32) {
    const DIGIT: u32 = 11;
    const BUCKETS: usize = 1 << DIGIT;
    const PASSES: usize = 3;
    if v.len() < 64 {
        v.sort_unstable();
        return;
    }
    tmp.resize(v.len(), 0);
    let mut count = [[0u32; BUCKETS]; PASSES];
    for &e in v.iter() {
        for (d, c) in count.iter_mut().enumerate() {
            c[((e >> (32 + DIGIT * d as u32)) as usize) & (BUCKETS - 1)] += 1;
        }
    }
    for (d, c) in count.iter_mut().enumerate() {
        // A digit past the key, or the same in every key, moves nothing: skip the pass.
        if DIGIT * d as u32 >= bits || c.iter().any(|&n| n as usize == v.len()) {
            continue;
        }
        let mut sum = 0;
        for n in c.iter_mut() {
            let here = *n;
            *n = sum;
            sum += here;
        }
        let shift = 32 + DIGIT * d as u32;
        for &e in v.iter() {
            let b = ((e >> shift) as usize) & (BUCKETS - 1);
            tmp[c[b] as usize] = e;
            c[b] += 1;
        }
        std::mem::swap(v, tmp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_agrees_with_the_library_floor() {
        for x in [-2.5f32, -2.0, -1.0e-7, -0.0, 0.0, 0.3, 1.0, 1.999, 12345.5, -12345.5] {
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
            assert_eq!(cell(x, 1.0), x.floor() as i32, "{x}");
            assert_eq!(cell(x, 5.0), (x * 5.0).floor() as i32, "{x}");
        }
        // Every float of a wide range, and the clamp.
        for k in 0..400_000 {
            let x = -4.0e5f32 + k as f32 * 2.000_37;
            assert_eq!(cell(x, 3.0), (x * 3.0).floor().clamp(-1048576.0, 1048576.0) as i32, "{x}");
            let y = k as f32 * 1.0e-3 - 200.0;
            assert_eq!(cell(y, 5.0), (y * 5.0).floor() as i32, "{y}");
        }
        assert_eq!(cell(1e30, 1.0), 1 << 20);
        assert_eq!(cell(-1e30, 1.0), -(1 << 20));
        assert_eq!(floor_i32(f32::NAN), 0);
    }

    #[test]
    fn keys_order_cells_by_x_then_y_then_z_and_use_few_bits() {
        let pts = [[-3.0f32, 1.0, 0.1], [40.0, -60.0, 2.0], [0.0, 0.0, 0.0]];
        let k = KeyPacker::fit(pts.iter().copied(), [5.0; 3], 2);
        assert!(k.total_bits() <= 9 + 10 + 4, "{}", k.total_bits());
        let key = |p| k.key(p);
        assert!(key([0.0, 0.0, 0.0]) < key([0.2, -60.0, 0.0]));
        assert!(key([0.0, 0.0, 0.0]) < key([0.0, 0.2, 0.0]));
        assert!(key([0.0, 0.0, 0.0]) < key([0.0, 0.0, 0.2]));
        assert_eq!(key([0.0, 0.0, 0.0]), key([0.19, 0.19, 0.19]));
        // Outside the fitted extent, clamped (never another axis's bits).
        assert_eq!(k.coords([1e6, 0.0, 0.0])[0], (1 << k.field_bits()[0]) - 1);
    }

    #[test]
    fn keys_sort_by_key_then_index_narrow_or_wide() {
        // Many points share a cell (the index order shows), over a few hundred metres.
        let mut s = 12345u64;
        let mut rnd = move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        let pts: Vec<Point3> = (0..5000).map(|_| [rnd() * 300.0 - 150.0, rnd() * 20.0, rnd() * 3.0]).collect();
        for inv in [[1.0; 3], [100.0; 3]] {
            let packer = KeyPacker::fit(pts.iter().copied(), inv, 2);
            let mut want: Vec<(u64, u32)> = pts.iter().enumerate().map(|(i, &p)| (packer.key(p), i as u32)).collect();
            want.sort();
            let mut keys = SortedKeys::default();
            keys.sort(&packer, pts.iter().copied());
            let got: Vec<(u64, u32)> = (0..keys.len()).map(|k| keys.get(k)).collect();
            assert_eq!(got, want, "{} bits", packer.total_bits());
            assert_eq!(packer.total_bits() > 32, inv[0] > 10.0);
        }
    }
}
