//! RGB to HSV in OpenCV's 8-bit convention, and circular statistics of hue.
//!
//! `V = max(R, G, B)`, `S = 255 (V - min) / V`, `H` in degrees halved to `0..180`: 0 red, 30
//! yellow, 60 green, 90 cyan, 120 blue, 150 magenta (OpenCV's `COLOR_RGB2HSV`). Hue is an
//! angle: red sits on both sides of 0/180, where an arithmetic mean of a red window's hues
//! gives green-cyan (a window of hues 2 and 178 means 90). The circular mean
//! `atan2(sum sin(2 pi h / 180), sum cos(2 pi h / 180))` gives 0.

/// One pixel in HSV: hue 0..180, saturation and value 0..255.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Hsv {
    /// Hue, half-degrees, 0..180.
    pub h: u8,
    /// Saturation, 0..255.
    pub s: u8,
    /// Value, 0..255.
    pub v: u8,
}

/// Fixed-point shift of OpenCV's 8-bit conversion.
const SHIFT: u32 = 12;

/// `(255 << SHIFT) / v`, rounded (OpenCV's `sdiv_table`).
const SDIV: [i32; 256] = {
    let mut t = [0i32; 256];
    let mut i = 1;
    while i < 256 {
        t[i] = ((255 << SHIFT) as f64 / i as f64 + 0.5) as i32;
        i += 1;
    }
    t
};

/// `(180 << SHIFT) / (6 d)`, rounded (OpenCV's `hdiv_table` for the 0..180 range).
const HDIV: [i32; 256] = {
    let mut t = [0i32; 256];
    let mut i = 1;
    while i < 256 {
        t[i] = ((180 << SHIFT) as f64 / (6.0 * i as f64) + 0.5) as i32;
        i += 1;
    }
    t
};

/// RGB to HSV exactly as OpenCV's 8-bit `cvtColor(RGB2HSV)`: integer arithmetic with its
/// reciprocal tables, so our hues and OpenCV's agree to the unit on every pixel (and a frame
/// converts without a division per pixel).
#[inline]
pub fn rgb_to_hsv(r: u8, g: u8, b: u8) -> Hsv {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    let v = r.max(g).max(b);
    let vmin = r.min(g).min(b);
    let diff = v - vmin;
    let round = 1 << (SHIFT - 1);
    let s = (diff * SDIV[v as usize] + round) >> SHIFT;
    let h = if v == r {
        g - b
    } else if v == g {
        b - r + 2 * diff
    } else {
        r - g + 4 * diff
    };
    let mut h = (h * HDIV[diff as usize] + round) >> SHIFT;
    if h < 0 {
        h += 180;
    }
    if h >= 180 {
        h -= 180;
    }
    Hsv { h: h as u8, s: s as u8, v: v as u8 }
}

/// Sums for a circular mean of hues (unit vectors at `2 pi h / 180`), weighted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HueMean {
    c: f32,
    s: f32,
    w: f32,
}

/// `(cos, sin)` of each 8-bit hue's angle, worked out once (two table reads a pixel instead of
/// two calls to the trigonometry).
fn unit(h: u8) -> (f32, f32) {
    static TABLE: std::sync::OnceLock<[(f32, f32); 256]> = std::sync::OnceLock::new();
    let t = TABLE.get_or_init(|| {
        std::array::from_fn(|i| {
            let a = i as f32 * (std::f32::consts::TAU / 180.0);
            (a.cos(), a.sin())
        })
    });
    t[h as usize]
}

impl HueMean {
    /// Adds hue `h` with weight `w`.
    #[inline]
    pub fn add(&mut self, h: u8, w: f32) {
        let (c, s) = unit(h);
        self.c += w * c;
        self.s += w * s;
        self.w += w;
    }

    /// The mean hue (0..180) and its resultant length `R` in 0..1 (1: all the same hue); `None`
    /// with no weight.
    pub fn mean(&self) -> Option<(f32, f32)> {
        if self.w <= 0.0 {
            return None;
        }
        let mut h = self.s.atan2(self.c) * (180.0 / std::f32::consts::TAU);
        if h < 0.0 {
            h += 180.0;
        }
        Some((h, (self.c.hypot(self.s) / self.w).min(1.0)))
    }
}

/// The circular distance between two hues, 0..90.
pub fn hue_distance(a: f32, b: f32) -> f32 {
    let d = (a - b).rem_euclid(180.0);
    d.min(180.0 - d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_primaries_and_greys_as_opencv_gives_them() {
        assert_eq!(rgb_to_hsv(255, 0, 0), Hsv { h: 0, s: 255, v: 255 });
        assert_eq!(rgb_to_hsv(255, 255, 0), Hsv { h: 30, s: 255, v: 255 });
        assert_eq!(rgb_to_hsv(0, 255, 0), Hsv { h: 60, s: 255, v: 255 });
        assert_eq!(rgb_to_hsv(0, 0, 255), Hsv { h: 120, s: 255, v: 255 });
        assert_eq!(rgb_to_hsv(255, 0, 255), Hsv { h: 150, s: 255, v: 255 });
        assert_eq!(rgb_to_hsv(128, 128, 128), Hsv { h: 0, s: 0, v: 128 });
        assert_eq!(rgb_to_hsv(0, 0, 0), Hsv { h: 0, s: 0, v: 0 });
        // A red towards magenta wraps to the top of the range (OpenCV: 176).
        assert_eq!(rgb_to_hsv(255, 0, 30).h, 176);
        // Orange (the catalogue's 0.992, 0.188, 0 in sRGB) is at ~5.
        let o = rgb_to_hsv(253, 48, 0);
        assert!((5..=6).contains(&o.h) && o.s == 255, "{o:?}");
    }

    #[test]
    fn the_circular_mean_of_red_is_red() {
        let mut m = HueMean::default();
        for h in [2u8, 178, 1, 179, 3] {
            m.add(h, 1.0);
        }
        let (h, r) = m.mean().unwrap();
        assert!(hue_distance(h, 0.0) < 1.0 && r > 0.99, "{h} {r}");
        // (The arithmetic mean of those hues is 72.6: green-yellow.)
        let mut spread = HueMean::default();
        for h in [0u8, 60, 120] {
            spread.add(h, 1.0);
        }
        assert!(spread.mean().unwrap().1 < 0.01, "three hues a third of a circle apart cancel");
        assert_eq!(HueMean::default().mean(), None);
        assert_eq!(hue_distance(175.0, 5.0), 10.0);
    }
}
