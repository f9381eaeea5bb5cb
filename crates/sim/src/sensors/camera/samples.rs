//! The background's sample rows: the water shading fills them, and the parts' reflections
//! amend them, so both the background and the objects use this type.

/// What a sample shows: sky, the shore's wall or water.
pub(crate) const SKY: u8 = 0;
pub(crate) const WALL: u8 = 1;
pub(crate) const WATER: u8 = 2;

/// The background (sky, shore and water) shaded at every other pixel of every other row, a
/// quarter of the pixels, and interpolated in between; the objects are drawn over it at every
/// pixel. Sky and water vary smoothly from sample to sample; the skyline and the waterline soften
/// over two pixels, about what the lens does anyway; in the near field one texel of the ripple
/// map spans several pixels. One sample row: `w / 2 + 1` samples at `x = 0, 2, .., w`.
#[derive(Default)]
pub(crate) struct SampleRow {
    /// Image row of the samples.
    pub y: usize,
    /// Linear colour after haze; in display counts once the row is done in a frame without
    /// blur ([`super::FrameCtx::display`]).
    pub rgb: [Vec<f32>; 3],
    /// The linear colour, kept for the meter in such a frame.
    pub lin: [Vec<f32>; 3],
    /// What each sample shows: [`SKY`], [`WALL`] or [`WATER`].
    pub class: Vec<u8>,
    /// Range to the wall where a sample shows it, m.
    pub wall_t: Vec<f32>,
    /// Water: range to the ground point, m.
    pub t: Vec<f32>,
    /// Water: Fresnel weight of the reflection after haze.
    pub fres: Vec<f32>,
    /// Water: ground point, m.
    pub g: [Vec<f32>; 2],
    /// Water: reflected ray.
    pub r: [Vec<f32>; 3],
    /// Water: what the reflection shows.
    pub refl: [Vec<f32>; 3],
}

impl SampleRow {
    pub(crate) fn resize(&mut self, n: usize) {
        let planes = self.rgb.iter_mut().chain(self.lin.iter_mut()).chain(self.g.iter_mut()).chain(self.r.iter_mut());
        for v in planes.chain(self.refl.iter_mut()) {
            v.resize(n, 0.0);
        }
        self.class.resize(n, SKY);
        self.wall_t.resize(n, f32::INFINITY);
        self.t.resize(n, 0.0);
        self.fres.resize(n, 0.0);
    }
}
