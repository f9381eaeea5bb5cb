//! The light of one frame, which the background and the parts both shade with: the sun, the
//! sky's and the water's ambient light, and the haze that fades everything with range alike.

use crate::sensors::scene::Scene;

/// The colour haze fades distant things to.
pub(crate) const HAZE: [f32; 3] = [0.58, 0.64, 0.72];
/// Light scattered up out of harbour water (greenish, dark).
const WATER_BODY: [f32; 3] = [0.010, 0.026, 0.030];

/// Extinction per metre of air that loses the share `haze` of the light per km: `d` metres pass
/// `T = exp(-k d)`, which the shading takes as `1 / (1 + x + x^2 / 2)`, `x = k d` (within 2 %
/// for `x < 0.5`, and still monotonic beyond).
pub(crate) fn extinction(haze: f32) -> f32 {
    -(1.0 - haze).ln() / 1000.0
}

/// The sky and light of one frame.
pub(crate) struct SkyFrame {
    /// Unit vector towards the sun.
    pub sun: [f32; 3],
    /// Sun irradiance colour (a white surface facing it reads this).
    pub sun_rgb: [f32; 3],
    /// Sky light on an upward surface.
    pub sky_ambient: [f32; 3],
    /// Light from the water on a downward surface.
    pub water_ambient: [f32; 3],
    /// The haze's extinction per metre ([`extinction`]).
    pub haze_k: f32,
    /// Scene time, s (clouds and waves drift).
    pub time: f32,
    /// Light scattered up out of the water, dimmer with the sun low.
    pub body: [f32; 3],
    /// Glint only with the sun above the horizon.
    pub sun_up: bool,
}

impl SkyFrame {
    /// The light of `scene` through haze of extinction `haze_k` per metre.
    pub(crate) fn new(scene: &Scene, haze_k: f32) -> Self {
        let s = scene.sun.direction;
        let n = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt().max(1e-9);
        let sun = [(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32];
        // Less direct light and a greyer sky with the sun low.
        let el = sun[2].max(0.0);
        let k = (el / 0.5).min(1.0);
        let sun_rgb = scene.sun.rgb.map(|c| c * (0.35 + 0.65 * k));
        Self {
            sun,
            sun_rgb,
            sky_ambient: [0.20, 0.235, 0.29],
            water_ambient: [0.03, 0.04, 0.045],
            haze_k,
            time: scene.time_s as f32,
            body: WATER_BODY.map(|c| c * (0.5 + 0.5 * k)),
            sun_up: sun[2] > 0.0,
        }
    }
}
