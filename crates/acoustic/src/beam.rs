//! Bearing and elevation by conventional (delay-and-sum) beamforming on a ping's snapshot
//! (paper eqs. 5-8).
//!
//! A plane wave from the unit direction `u(az, el) = (cos el cos az, cos el sin az, -sin el)`
//! (body frame; `el` > 0 below the horizontal) reaches element `m` at `r_m` earlier by
//! `r_m . u / c`. Its snapshot at `f` is then `z_m = A e^{j k r_m . u}` plus noise,
//! `k = 2 pi f / c`. The beam power `P(az, el) = |sum_m conj(a_m) z_m|^2`, with steering
//! vector `a_m = e^{j k r_m . u}`, is the maximum-likelihood criterion for one source in white
//! noise.
//!
//! - The beamformer scans azimuth on a coarse grid, finer than the beam's width, using all the
//!   elements. A line of three only measures the cone angle to its axis, and would see the
//!   mirror image as brightly; the fourth element off the line breaks that tie. At 40 kHz the
//!   1.9 cm spacing is about half a wavelength, so the line's grating lobe is as bright as the
//!   main one near end-fire, and the fourth element breaks that tie too.
//! - It then refines azimuth and elevation by golden-section searches in turn.
//! - With every element in one horizontal plane (our T), elevation only scales the wavenumber
//!   by `cos el`, so it is weakly observed; an element out of that plane (the paper's
//!   vertical arm) measures it directly.
//!
//! The azimuth's standard deviation is the Cramér-Rao bound at the measured SNR:
//! `var(az) = 1 / (2 SNR sum_m (g_m - mean g)^2)`, `g_m = k cos el (-x_m sin az + y_m cos az)`,
//! with `SNR` the matched filter's (`N eta / 2` for `N` samples at per-sample SNR `eta`).
//! Quality combines the SNR with the expected log-likelihood ratio between the main peak of the
//! beam pattern and the best other one, `M SNR (1 - rho^2)`, `rho` their steering vectors'
//! correlation. With our T at 40 kHz that ratio collapses within some 10 deg of the bow and the
//! stern: the stem's phase `k d cos az` is then within 0.06 rad of `pi`, so front and back
//! look the same, and the bearing is flagged (quality 0) rather than guessed.

use crate::detect::{C64, MAX_CHANNELS, Ping, golden_max as golden};
use std::f64::consts::{PI, TAU};

/// One ping's direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Direction {
    /// Azimuth in the body frame, from +x (the bow), counter-clockwise, rad in (-pi, pi].
    pub azimuth: f64,
    /// Elevation below the horizontal, rad.
    pub elevation: f64,
    /// Azimuth's 1-sigma error from the Cramér-Rao bound at the ping's SNR, rad.
    pub sigma: f64,
    /// 0..1.
    pub quality: f64,
    /// The best other peak's power over the main one's, 0..1.
    pub sidelobe: f64,
    /// Expected log-likelihood ratio between the main peak and that other one at this ping's
    /// SNR: near 0, no ping from here can tell them apart.
    pub llr: f64,
}

/// A beamformer for one array.
#[derive(Clone, Debug, PartialEq)]
pub struct Beamformer {
    /// Element positions relative to their centroid, body frame, m.
    elements: Vec<[f64; 3]>,
    sound_speed: f64,
    /// Coarse azimuth grid.
    grid: usize,
    /// Largest elevation searched, rad.
    max_elevation: f64,
    /// All elements within a millimetre of one horizontal plane.
    planar: bool,
}

impl Beamformer {
    /// A beamformer for elements at `elements_m` (body frame) in water of `sound_speed_m_s`.
    pub fn new(elements_m: &[[f64; 3]], sound_speed_m_s: f64) -> Result<Self, String> {
        if !(2..=MAX_CHANNELS).contains(&elements_m.len()) {
            return Err(format!("{} elements; 2..={MAX_CHANNELS} are supported", elements_m.len()));
        }
        if elements_m.iter().flatten().any(|v| !v.is_finite()) {
            return Err("an element position is not finite".into());
        }
        if !(sound_speed_m_s.is_finite() && (1300.0..=1700.0).contains(&sound_speed_m_s)) {
            return Err(format!("sound speed {sound_speed_m_s} m/s is outside 1300..=1700"));
        }
        let n = elements_m.len() as f64;
        let c: [f64; 3] = std::array::from_fn(|k| elements_m.iter().map(|e| e[k]).sum::<f64>() / n);
        let elements: Vec<[f64; 3]> = elements_m.iter().map(|e| [e[0] - c[0], e[1] - c[1], e[2] - c[2]]).collect();
        let planar = elements.iter().all(|e| e[2].abs() < 1e-3);
        Ok(Self { elements, sound_speed: sound_speed_m_s, grid: 36, max_elevation: 80f64.to_radians(), planar })
    }

    /// Only the elements `keep` (e.g. the horizontal line alone), for comparison.
    pub fn subset(&self, keep: &[usize]) -> Result<Self, String> {
        let e: Vec<[f64; 3]> = keep.iter().filter_map(|&i| self.elements.get(i).copied()).collect();
        if e.len() != keep.len() {
            return Err(format!("elements {keep:?}: not all exist"));
        }
        Self::new(&e, self.sound_speed)
    }

    /// Beam power at `(az, el)` for `z` at wavenumber `k`.
    fn power(&self, z: &[C64], k: f64, az: f64, el: f64) -> f64 {
        let (sa, ca) = az.sin_cos();
        let (se, ce) = el.sin_cos();
        let u = [ce * ca, ce * sa, -se];
        let mut acc = C64::default();
        for (e, &zm) in self.elements.iter().zip(z) {
            let ph = k * (e[0] * u[0] + e[1] * u[1] + e[2] * u[2]);
            acc = acc.plus(C64::cis(ph).conj_mul(zm));
        }
        acc.norm2()
    }

    /// The steering vector `a_m = e^{j k r_m . u(az, el)}`.
    fn steering(&self, k: f64, az: f64, el: f64) -> [C64; MAX_CHANNELS] {
        let (sa, ca) = az.sin_cos();
        let (se, ce) = el.sin_cos();
        let mut a = [C64::default(); MAX_CHANNELS];
        for (am, e) in a.iter_mut().zip(&self.elements) {
            *am = C64::cis(k * (e[0] * ce * ca + e[1] * ce * sa - e[2] * se));
        }
        a
    }

    /// The direction of `ping` (its snapshot's channels in the order of the elements).
    pub fn direction(&self, ping: &Ping) -> Option<Direction> {
        let m = self.elements.len();
        if ping.channels < m {
            return None;
        }
        let z = &ping.snapshot[..m];
        let k = TAU * ping.frequency_hz / self.sound_speed;
        if !(k.is_finite() && k > 0.0) {
            return None;
        }
        // The coarse scan, horizontal: the pattern and its peaks.
        let step = TAU / self.grid as f64;
        let mut pattern = [0f64; 360];
        let g = self.grid.min(pattern.len());
        for (i, p) in pattern.iter_mut().enumerate().take(g) {
            *p = self.power(z, k, i as f64 * step, 0.0);
        }
        let pattern = &pattern[..g];
        // The two strongest peaks of the coarse pattern, each refined in azimuth (at el 0): the
        // stronger after refinement is the bearing. Two lobes can be within a fraction of a
        // percent of each other (the stem near the bow at 40 kHz), less than the coarse grid's
        // own sampling loss, so the grid alone cannot pick between them.
        let mut peaks: Vec<usize> = (0..g)
            .filter(|&i| {
                let (a, b, c) = (pattern[(i + g - 1) % g], pattern[i], pattern[(i + 1) % g]);
                b > a && b >= c
            })
            .collect();
        peaks.sort_unstable_by(|a, b| pattern[*b].total_cmp(&pattern[*a]));
        let mut refined: Vec<(f64, f64)> = peaks
            .iter()
            .take(2)
            .map(|&i| {
                let a = parabolic_peak(|a| self.power(z, k, a, 0.0), i as f64 * step, step);
                (a, self.power(z, k, a, 0.0))
            })
            .collect();
        refined.sort_unstable_by(|a, b| b.1.total_cmp(&a.1));
        let &(mut az, p0) = refined.first()?;
        if p0 <= 0.0 {
            return None;
        }
        // Then elevation. With the elements in one plane the two are apart (elevation only
        // scales the wavenumber), and letting a weakly observed elevation float would only add
        // noise to the azimuth; out of the plane they are refined in turn.
        let mut el = golden(|e| self.power(z, k, az, e), 0.0, self.max_elevation, 16);
        if !self.planar {
            // Out of the plane the two are coupled (a line measures `cos el sin az`): the
            // azimuth maximises the power with the elevation at its best for it (the profile).
            let best_el = |a: f64| golden(|e| self.power(z, k, a, e), 0.0, self.max_elevation, 24);
            // The horizontal scan's azimuth can be more than a step off: re-centre until it
            // settles.
            for _ in 0..4 {
                let next = parabolic_peak(|a| self.power(z, k, a, best_el(a)), az, step);
                let moved = (next - az).abs();
                az = next;
                if moved < 0.5 * step {
                    break;
                }
            }
            el = best_el(az);
        }
        let peak = self.power(z, k, az, el);
        let second = refined.get(1).map_or(0.0, |&(a2, _)| self.power(z, k, a2, el));
        let sidelobe = (second.max(0.0) / peak).clamp(0.0, 1.0);
        let snr = 10f64.powf(ping.snr_db / 10.0);
        // The Cramér-Rao bound at the measured SNR.
        let (sa, ca) = az.sin_cos();
        let g: Vec<f64> = self.elements.iter().map(|e| k * el.cos() * (-e[0] * sa + e[1] * ca)).collect();
        let mean = g.iter().sum::<f64>() / m as f64;
        let spread: f64 = g.iter().map(|v| (v - mean) * (v - mean)).sum();
        let sigma = (1.0 / (2.0 * snr * spread).max(1e-12)).sqrt();
        // How well this ping can tell its direction from another: the expected log-likelihood
        // ratio between them, `M SNR (1 - rho^2)`, `rho^2 = |a(1)^H a(2)|^2 / M^2` the
        // correlation of their steering vectors. It is the geometry's, not the noise's: a ping
        // whose noise picked the wrong one has the same. Under 4 (odds of about 50 to 1) the
        // quality falls to 0.
        // The other direction is the one, 30 deg or more away, whose steering vector is most
        // like this one's (the mirror, a grating lobe), found on the grid and refined.
        // Both at the estimated elevation and in the horizontal: elevation is weakly observed
        // by a planar array, and a wrong one would make a mirror look resolved.
        let llr_at = |el: f64| {
            let u1 = self.steering(k, az, el);
            let rho2 = |a2: f64| {
                let u2 = self.steering(k, a2, el);
                let dot = u1.iter().zip(&u2).take(m).fold(C64::default(), |acc, (a, b)| acc.plus(a.conj_mul(*b)));
                dot.norm2() / (m * m) as f64
            };
            let far = (0..self.grid.min(360))
                .map(|i| i as f64 * step)
                .filter(|a| ((a - az + PI).rem_euclid(TAU) - PI).abs() >= 30f64.to_radians());
            far.max_by(|a, b| rho2(*a).total_cmp(&rho2(*b))).map_or(f64::INFINITY, |a2| {
                let a2 = parabolic_peak(rho2, a2, step);
                m as f64 * snr * (1.0 - rho2(a2)).max(0.0)
            })
        };
        let llr = if el > 1e-3 { llr_at(el).min(llr_at(0.0)) } else { llr_at(0.0) };
        let q_snr = ((ping.snr_db - 10.0) / 20.0).clamp(0.0, 1.0);
        let q_llr = ((llr - 4.0) / 10.0).clamp(0.0, 1.0);
        let azimuth = (az + PI).rem_euclid(TAU) - PI;
        Some(Direction { azimuth, elevation: el, sigma, quality: q_snr * q_llr, sidelobe, llr })
    }
}

/// The peak of a smooth `f` near `x`: a parabola through `f(x - h), f(x), f(x + h)` moves `x`
/// to its vertex (at most `h`), three times, the stencil an eighth as wide each time. Near a
/// peak the beam pattern is quadratic, so nine evaluations place it to about `h / 500`.
fn parabolic_peak(f: impl Fn(f64) -> f64, mut x: f64, mut h: f64) -> f64 {
    for _ in 0..3 {
        let (a, b, c) = (f(x - h), f(x), f(x + h));
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            x += (0.5 * (a - c) / den * h).clamp(-h, h);
        } else if a > c.max(b) {
            x -= h;
        } else if c > b {
            x += h;
        }
        h /= 8.0;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A noiseless snapshot of a plane wave from `(az, el)` at `f` on `elements`.
    fn ping(elements: &[[f64; 3]], f: f64, az: f64, el: f64, snr_db: f64) -> Ping {
        let k = TAU * f / 1500.0;
        let u = [el.cos() * az.cos(), el.cos() * az.sin(), -el.sin()];
        let mut snapshot = [C64::default(); MAX_CHANNELS];
        for (z, e) in snapshot.iter_mut().zip(elements) {
            *z = C64::cis(k * (e[0] * u[0] + e[1] * u[1] + e[2] * u[2]) + 0.7).scale(100.0);
        }
        Ping {
            time_s: 0.0,
            frequency_hz: f,
            snr_db,
            sample_snr_db: snr_db - 27.0,
            snapshot,
            channels: elements.len(),
            noise_power: 1e4 / 10f64.powf(snr_db / 10.0),
            samples: 1000,
        }
    }

    #[test]
    fn a_clean_snapshot_gives_its_direction_from_every_side() {
        let d = 0.019;
        let t = [[0.0, d, -0.6], [0.0, 0.0, -0.6], [0.0, -d, -0.6], [d, 0.0, -0.6]];
        let b = Beamformer::new(&t, 1500.0).unwrap();
        for i in 0..72 {
            let az = -PI + (i as f64 + 0.3) * TAU / 72.0;
            let got = b.direction(&ping(&t, 30e3, az, 0.0, 30.0)).unwrap();
            assert!(((got.azimuth - az + PI).rem_euclid(TAU) - PI).abs() < 1e-4, "{az}: {got:?}");
            assert!(got.quality > 0.9, "{az}: {got:?}");
        }
    }

    #[test]
    fn a_vertical_arm_measures_elevation_and_a_line_alone_is_flagged() {
        // The paper's T: the line across, the fourth element below the middle one.
        let d = 0.019;
        let paper = [[0.0, d, 0.0], [0.0, 0.0, 0.0], [0.0, -d, 0.0], [0.0, 0.0, -d]];
        let b = Beamformer::new(&paper, 1500.0).unwrap();
        for (az, el) in [(0.4, 0.2), (1.2, 0.5), (2.0, 0.05)] {
            let got = b.direction(&ping(&paper, 30e3, az, el, 30.0)).unwrap();
            assert!((got.elevation - el).abs() < 1e-3, "{az} {el}: {got:?}");
        }
        // Its horizontal line cannot tell front from back: every bearing off the line's axis
        // is flagged, whichever of the two it picks.
        let line = b.subset(&[0, 1, 2]).unwrap();
        for az in [0.3f64, 1.0, 2.5, -2.0] {
            let got = line.direction(&ping(&paper[..3], 30e3, az, 0.0, 30.0)).unwrap();
            let mirror = (PI - az + PI).rem_euclid(TAU) - PI;
            let near = |a: f64| ((got.azimuth - a + PI).rem_euclid(TAU) - PI).abs() < 1e-3;
            assert!(near(az) || near(mirror), "{az}: {got:?}");
            assert!(got.quality < 0.05, "{az}: {got:?}");
        }
    }

    #[test]
    fn bad_arrays_are_refused() {
        assert!(Beamformer::new(&[[0.0; 3]], 1500.0).is_err());
        assert!(Beamformer::new(&[[0.0; 3], [f64::NAN, 0.0, 0.0]], 1500.0).is_err());
        assert!(Beamformer::new(&[[0.0; 3], [0.01, 0.0, 0.0]], 340.0).is_err());
    }
}
