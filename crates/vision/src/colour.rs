//! A buoy's colour from the pixels of its window (the paper's section 2.2).
//!
//! The window holds the buoy and some water around it. The background is the median colour of
//! a ring around the window; pixels far from it (L1 distance in RGB over `background_distance`)
//! are the buoy's. Each votes for a class from its HSV (OpenCV's 8-bit convention):
//! saturated ones by hue range (red wraps through 0/180), unsaturated bright ones white, dark
//! ones black. The thresholds of value are relative to the background's, so a darker or
//! brighter exposure moves both together. The class with most votes wins; its share of the
//! votes is the confidence, and too few pixels, or no clear majority, is `Unknown`.

use crate::hsv::{HueMean, rgb_to_hsv};
use crate::window::Window;
use robotx_msgs::Colour;

/// An 8-bit RGB image, row-major, 3 bytes a pixel.
#[derive(Clone, Copy, Debug)]
pub struct RgbImage<'a> {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `3 * width * height` bytes.
    pub data: &'a [u8],
}

impl RgbImage<'_> {
    #[inline]
    fn px(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}

/// Thresholds of the colour classes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourParams {
    /// L1 RGB distance from the background above which a pixel is the object's.
    pub background_distance: u32,
    /// Saturation from which a pixel is chromatic (0..255).
    pub min_saturation: u8,
    /// Value of a chromatic pixel, at least this share of the background's.
    pub min_chromatic_value: f32,
    /// Dark: value under this share of the background's (and not chromatic).
    pub black_value: f32,
    /// White: value over this share of the background's, saturation under `min_saturation`.
    pub white_value: f32,
    /// Hue bounds (OpenCV 0..180) between the classes: red | orange | yellow | green | blue |
    /// red again (magenta counts as red).
    pub hue_bounds: [u8; 5],
    /// Fewest object pixels for a decision.
    pub min_pixels: u32,
    /// Smallest winning share of the votes for a decision.
    pub min_share: f32,
}

impl Default for ColourParams {
    fn default() -> Self {
        Self {
            background_distance: 60,
            min_saturation: 90,
            min_chromatic_value: 0.25,
            black_value: 0.55,
            white_value: 1.2,
            hue_bounds: [3, 18, 40, 90, 140],
            min_pixels: 6,
            min_share: 0.5,
        }
    }
}

/// The classes in vote order.
const CLASSES: [Colour; 7] =
    [Colour::Red, Colour::Orange, Colour::Yellow, Colour::Green, Colour::Blue, Colour::White, Colour::Black];

/// A window's colour, with what it rests on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourVote {
    /// The decision (`Unknown` when unsure).
    pub colour: Colour,
    /// The winner's share of the votes, 0..1.
    pub confidence: f32,
    /// Pixels taken as the object's.
    pub pixels: u32,
    /// Circular mean hue of its chromatic pixels (OpenCV 0..180).
    pub hue: Option<f32>,
    /// The background's median RGB.
    pub background: [u8; 3],
    /// The object pixels' mean RGB.
    pub mean: [u8; 3],
}

/// The class of one object pixel, or `None` (grey, or too dark for a hue).
#[inline]
fn class_of(rgb: [u8; 3], background_v: f32, p: &ColourParams) -> Option<usize> {
    class_of_hsv(rgb_to_hsv(rgb[0], rgb[1], rgb[2]), background_v, p)
}

/// [`class_of`] of a pixel already in HSV.
#[inline]
fn class_of_hsv(hsv: crate::hsv::Hsv, background_v: f32, p: &ColourParams) -> Option<usize> {
    let v = hsv.v as f32;
    if hsv.s >= p.min_saturation && v >= p.min_chromatic_value * background_v {
        let b = &p.hue_bounds;
        let h = hsv.h;
        return Some(if h < b[0] || h >= b[4] {
            0
        } else if h < b[1] {
            1
        } else if h < b[2] {
            2
        } else if h < b[3] {
            3
        } else {
            4
        });
    }
    if v < p.black_value * background_v {
        return Some(6);
    }
    if hsv.s < p.min_saturation && v > p.white_value * background_v {
        return Some(5);
    }
    None
}

/// The median of a 256-bin histogram holding `n` values.
fn median(hist: &[u32; 256], n: u32) -> u8 {
    let mut acc = 0;
    for (i, &c) in hist.iter().enumerate() {
        acc += c;
        if 2 * acc >= n {
            return i as u8;
        }
    }
    255
}

/// The background's median RGB over a ring `gx` px wide beside the window and `gy` px above
/// and below it.
fn background(img: &RgbImage<'_>, window: &Window, gx: u32, gy: u32) -> Option<[u8; 3]> {
    let ring = window.grown(gx, gy, img.width, img.height);
    let mut hist = [[0u32; 256]; 3];
    let mut n = 0;
    for y in ring.y0..ring.y1 {
        for x in ring.x0..ring.x1 {
            if window.contains(x, y) {
                continue;
            }
            let q = img.px(x, y);
            for c in 0..3 {
                hist[c][q[c] as usize] += 1;
            }
            n += 1;
        }
    }
    (n > 0).then(|| [median(&hist[0], n), median(&hist[1], n), median(&hist[2], n)])
}

/// Where in `search` a `w` x `h` box holds most pixels of one colour class: the object,
/// found within the navigation's error of where it should be.
///
/// Every pixel of the search window gets its class (as [`classify`] votes, against the
/// background of a ring around the search window); a summed-area table per class scores every
/// placement by its largest class count, weighted by a Gaussian prior on the offset from the
/// predicted place (`sigma` px), so a buoy beside the target, or a patch of glint, loses to the
/// target where the target is plain to see.
pub fn locate(img: &RgbImage<'_>, search: &Window, w: u32, h: u32, sigma: f64, p: &ColourParams) -> Option<Window> {
    Locator::default().locate(img, search, w, h, sigma, p)
}

/// [`locate`] with its buffers kept from call to call (a node calls it for every feature of
/// every frame).
#[derive(Debug, Default)]
pub struct Locator {
    map: Vec<u8>,
    sat: Vec<Vec<u32>>,
}

impl Locator {
    /// See [`locate`].
    pub fn locate(
        &mut self,
        img: &RgbImage<'_>,
        search: &Window,
        w: u32,
        h: u32,
        sigma: f64,
        p: &ColourParams,
    ) -> Option<Window> {
        let (map, sats) = (&mut self.map, &mut self.sat);
        if search.x1 > img.width || search.y1 > img.height || search.area() == 0 {
            return None;
        }
        let (w, h) = (w.clamp(1, search.width()), h.clamp(1, search.height()));
        // Around the search window, well away from the object: a thin ring serves.
        let bg = background(img, search, 4, 4)?;
        let bg_v = bg[0].max(bg[1]).max(bg[2]).max(8) as f32;
        let (sw, sh) = (search.width() as usize, search.height() as usize);
        let stride = sw + 1;
        // Each pixel's class (NONE: background or no class), and which classes occur.
        const NONE: u8 = u8::MAX;
        map.clear();
        map.resize(sw * sh, NONE);
        let mut present = [false; 7];
        for y in 0..sh {
            for x in 0..sw {
                let q = img.px(search.x0 + x as u32, search.y0 + y as u32);
                let d: u32 = (0..3).map(|c| q[c].abs_diff(bg[c]) as u32).sum();
                if d > p.background_distance
                    && let Some(k) = class_of(q, bg_v, p)
                {
                    map[y * sw + x] = k as u8;
                    present[k] = true;
                }
            }
        }
        // sat[(y + 1) * stride + x + 1]: pixels of one class in rows <= y, columns <= x; one table
        // per class that occurs.
        let mut used = 0;
        for k in (0..7u8).filter(|&k| present[k as usize]) {
            if sats.len() == used {
                sats.push(Vec::new());
            }
            let t = &mut sats[used];
            used += 1;
            t.clear();
            t.resize(stride * (sh + 1), 0);
            for y in 0..sh {
                let mut row = 0;
                for x in 0..sw {
                    row += u32::from(map[y * sw + x] == k);
                    t[(y + 1) * stride + x + 1] = t[y * stride + x + 1] + row;
                }
            }
        }
        let sat = &sats[..used];
        let (w, h) = (w as usize, h as usize);
        let centre = ((sw - w) as f64 / 2.0, (sh - h) as f64 / 2.0);
        let inv = 1.0 / (2.0 * sigma.max(0.5) * sigma.max(0.5));
        // Centre-surround: a buoy is a compact blob, so its class is dense in the box and sparse
        // beside it; a sheet of sky reflected on the water, or a band of glint, is as dense beside
        // the box as in it and scores nothing. (Only beside: below a buoy lies its own reflection,
        // above it the shore.)
        let (gx, gy) = ((w / 2).max(2), 0);
        let mut best: Option<(f64, usize, usize)> = None;
        for y in 0..=sh - h {
            for x in 0..=sw - w {
                let (ox0, oy0, ox1, oy1) =
                    (x.saturating_sub(gx), y.saturating_sub(gy), (x + w + gx).min(sw), (y + h + gy).min(sh));
                let ring_area = ((ox1 - ox0) * (oy1 - oy0) - w * h).max(1) as f64;
                let mut n: f64 = 0.0;
                for t in sat {
                    let sum = |x0: usize, y0: usize, x1: usize, y1: usize| {
                        t[y1 * stride + x1] + t[y0 * stride + x0] - t[y0 * stride + x1] - t[y1 * stride + x0]
                    };
                    let inner = sum(x, y, x + w, y + h) as f64;
                    let ring = sum(ox0, oy0, ox1, oy1) as f64 - inner;
                    n = n.max(inner - ring * (w * h) as f64 / ring_area);
                }
                let off2 = (x as f64 - centre.0).powi(2) + (y as f64 - centre.1).powi(2);
                let score = n * (-off2 * inv).exp();
                if best.is_none_or(|(b, _, _)| score > b) {
                    best = Some((score, x, y));
                }
            }
        }
        let (_, x, y) = best?;
        let (x0, y0) = (search.x0 + x as u32, search.y0 + y as u32);
        Some(Window { x0, y0, x1: x0 + w as u32, y1: y0 + h as u32 })
    }
}

/// Classifies the object in `window` of `img`.
pub fn classify(img: &RgbImage<'_>, window: &Window, p: &ColourParams) -> ColourVote {
    let unknown =
        ColourVote { colour: Colour::Unknown, confidence: 0.0, pixels: 0, hue: None, background: [0; 3], mean: [0; 3] };
    if window.area() == 0 || window.x1 > img.width || window.y1 > img.height {
        return unknown;
    }
    // Around the object's own window: a ring half its width beside it and a quarter of its
    // height above and below, so its edges and reflection do not make the median.
    let ring = ((window.width() / 2).max(3), (window.height() / 4).max(3));
    let Some(bg) = background(img, window, ring.0, ring.1) else { return unknown };
    let bg_v = bg[0].max(bg[1]).max(bg[2]).max(8) as f32;
    let mut votes = [0u32; 7];
    let mut pixels = 0;
    let mut hue = HueMean::default();
    let mut sum = [0u32; 3];
    for y in window.y0..window.y1 {
        for x in window.x0..window.x1 {
            let q = img.px(x, y);
            let d: u32 = (0..3).map(|c| q[c].abs_diff(bg[c]) as u32).sum();
            if d <= p.background_distance {
                continue;
            }
            pixels += 1;
            for c in 0..3 {
                sum[c] += q[c] as u32;
            }
            let hsv = rgb_to_hsv(q[0], q[1], q[2]);
            if let Some(k) = class_of_hsv(hsv, bg_v, p) {
                votes[k] += 1;
                if k < 5 {
                    hue.add(hsv.h, 1.0);
                }
            }
        }
    }
    let total: u32 = votes.iter().sum();
    let (best, &count) = votes.iter().enumerate().max_by_key(|&(i, &c)| (c, std::cmp::Reverse(i))).unwrap_or((0, &0));
    let share = if total > 0 { count as f32 / total as f32 } else { 0.0 };
    let hue = hue.mean().map(|(h, _)| h);
    let mean = sum.map(|s| (s / pixels.max(1)) as u8);
    if total < p.min_pixels || share < p.min_share {
        return ColourVote { confidence: share, pixels, hue, background: bg, mean, ..unknown };
    }
    ColourVote { colour: CLASSES[best], confidence: share, pixels, hue, background: bg, mean }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 40 x 30 image of water with a `w` x `h` patch of `rgb` in the middle.
    fn patch(rgb: [u8; 3], water: [u8; 3]) -> (Vec<u8>, Window) {
        let (w, h) = (40u32, 30u32);
        let mut data = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let inside = (16..24).contains(&x) && (10..20).contains(&y);
                data.extend_from_slice(if inside { &rgb } else { &water });
            }
        }
        (data, Window { x0: 15, y0: 9, x1: 25, y1: 21 })
    }

    #[test]
    fn patches_of_each_colour_on_water_under_two_exposures() {
        let p = ColourParams::default();
        let cases = [
            ([200, 10, 20], Colour::Red),
            ([230, 60, 5], Colour::Orange),
            ([220, 200, 20], Colour::Yellow),
            ([20, 140, 60], Colour::Green),
            ([20, 40, 200], Colour::Blue),
            ([230, 230, 225], Colour::White),
            ([8, 8, 10], Colour::Black),
        ];
        for (rgb, want) in cases {
            for gain in [1.0f32, 0.6] {
                let s = |c: [u8; 3]| c.map(|v| (v as f32 * gain) as u8);
                let (data, win) = patch(s(rgb), s([60, 90, 110]));
                let img = RgbImage { width: 40, height: 30, data: &data };
                let v = classify(&img, &win, &p);
                assert_eq!(v.colour, want, "{rgb:?} x {gain}: {v:?}");
                assert!(v.confidence > 0.9 && v.pixels == 80, "{v:?}");
            }
        }
        // Found where it is inside a larger search window, then classified.
        let (data, _) = patch([20, 40, 200], [60, 90, 110]);
        let img = RgbImage { width: 40, height: 30, data: &data };
        let search = Window { x0: 4, y0: 3, x1: 36, y1: 27 };
        let at = locate(&img, &search, 8, 10, 8.0, &p).unwrap();
        assert_eq!(at, Window { x0: 16, y0: 10, x1: 24, y1: 20 });
        assert_eq!(classify(&img, &at.grown(1, 1, 40, 30), &p).colour, Colour::Blue);
        // Nothing but water: unknown.
        let (data, win) = patch([60, 90, 110], [60, 90, 110]);
        let v = classify(&RgbImage { width: 40, height: 30, data: &data }, &win, &p);
        assert_eq!((v.colour, v.pixels), (Colour::Unknown, 0));
    }
}
