//! The peers' synthetic marine scene (`../shared/peers/bench_lidar.py`), ray-cast the same way
//! in Rust so both sides time the same kind of scan: a sensor 1 m above the water, ~20 buoys at
//! 4-45 m, a dock and two boats (boxes), a shoreline at 70-110 m, weak water returns, 2 cm range
//! noise. The dense variant has every downward ray return from the water and the shore
//! unbounded in height, so every ray returns (72,000 points for the HDL-32E pattern).
//! (The random draws differ from numpy's; the geometry and proportions are the peers'.)

use robotx_msgs::LidarPoint;

/// A small deterministic generator (SplitMix64).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos()
    }
}

/// Elevations of the HDL-32E-like pattern of the peers: 32 rings, -30.67..+10.67 deg.
pub fn hdl32_elevations_deg() -> Vec<f64> {
    (0..32).map(|i| -30.67 + (10.67 + 30.67) * i as f64 / 31.0).collect()
}

/// A buoy: centre (sensor frame, m) and radius.
pub struct Buoy {
    pub centre: [f64; 3],
    pub radius: f64,
}

/// The scene's buoys (sensor frame; water at z = -1).
pub fn buoys(rng: &mut Rng) -> Vec<Buoy> {
    (0..20)
        .map(|_| {
            let (r, th, rad) =
                (rng.range(4.0, 45.0), rng.range(-std::f64::consts::PI, std::f64::consts::PI), rng.range(0.15, 0.6));
            Buoy { centre: [r * th.cos(), r * th.sin(), -1.0 + rad * 0.6], radius: rad }
        })
        .collect()
}

const BOXES: [([f64; 3], [f64; 3]); 3] = [
    ([12.0, -20.0, -1.0], [16.0, 10.0, 0.5]), // dock
    ([-25.0, 8.0, -1.0], [-19.0, 10.5, 1.5]), // boat
    ([5.0, 30.0, -1.0], [9.0, 32.0, 1.0]),    // boat
];

/// Ray-casts one turn of `n_az` columns over `elevations_deg`: water returns with probability
/// `water_p`, the shore up to `wall_h` m with probability 0.8 (1 when unbounded).
pub fn scan(elevations_deg: &[f64], n_az: usize, water_p: f64, wall_h: f64, seed: u64) -> (Vec<LidarPoint>, Vec<Buoy>) {
    let mut rng = Rng::new(seed);
    let buoys = buoys(&mut rng);
    let shore_p = if wall_h < 100.0 { 0.8 } else { 1.0 };
    let mut out = Vec::with_capacity(elevations_deg.len() * n_az);
    for (ring, &el) in elevations_deg.iter().enumerate() {
        let el = el.to_radians();
        for k in 0..n_az {
            let az = -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / n_az as f64;
            let d = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
            let (mut t, mut intensity) = (f64::INFINITY, 0.0);
            let tw = -1.0 / d[2];
            if tw > 0.0 && rng.uniform() < water_p {
                (t, intensity) = (tw, 3.0);
            }
            let rs = 70.0 + 40.0 * (0.5 + 0.5 * (3.0 * az).sin());
            let ts = rs / d[0].hypot(d[1]).max(1e-9);
            let zs = ts * d[2];
            if zs > -1.0 && zs < wall_h && ts < t && rng.uniform() < shore_p {
                (t, intensity) = (ts, 20.0);
            }
            for (lo, hi) in BOXES {
                let (mut tmin, mut tmax) = (f64::NEG_INFINITY, f64::INFINITY);
                for a in 0..3 {
                    let (t1, t2) = (lo[a] / d[a], hi[a] / d[a]);
                    tmin = tmin.max(t1.min(t2));
                    tmax = tmax.min(t1.max(t2));
                }
                if tmax >= tmin && tmin > 0.0 && tmin < t {
                    (t, intensity) = (tmin, 40.0);
                }
            }
            for b in &buoys {
                let c = b.centre;
                let bb = d[0] * c[0] + d[1] * c[1] + d[2] * c[2];
                let disc = bb * bb - (c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - b.radius * b.radius);
                if disc > 0.0 {
                    let tt = bb - disc.sqrt();
                    if tt > 0.0 && tt < t {
                        (t, intensity) = (tt, 80.0);
                    }
                }
            }
            if t.is_finite() {
                let r = t + 0.02 * rng.normal();
                out.push(LidarPoint {
                    x: (d[0] * r) as f32,
                    y: (d[1] * r) as f32,
                    z: (d[2] * r) as f32,
                    intensity: (intensity + rng.normal()).max(0.0) as f32,
                    time: (0.1 * k as f64 / n_az as f64) as f32,
                    ring: ring as u16,
                    ..Default::default()
                });
            }
        }
    }
    (out, buoys)
}

/// The dense HDL-32E-like scan: every one of the 72,000 rays returns.
pub fn dense_hdl32(seed: u64) -> (Vec<LidarPoint>, Vec<Buoy>) {
    scan(&hdl32_elevations_deg(), 2250, 1.0, 1e9, seed)
}
