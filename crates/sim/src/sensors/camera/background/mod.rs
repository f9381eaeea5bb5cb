//! Sky, water and shoreline: everything a ray meets when it misses the course objects.
//!
//! Per pixel, with `d` the unit world ray and `tan_el = d_z / |d_xy|` its elevation:
//! - Shore first: the wall in the ray's azimuth bin (range `R`, top `H`, camera height `h`) covers
//!   `-h/R <= tan_el <= (H - h)/R`.
//! - Above it, sky: `L = horizon + (zenith - horizon) w`, `w = tan_el / (tan_el + 0.3)`, plus the
//!   sun's halo `sun (0.9 / (1 + 800 (1 - c)) + 0.12 / (1 + 25 (1 - c)))` with `c = d . s`, the
//!   disk (`c > cos 0.27 deg`, far above full scale) and clouds on a plane 800 m up.
//! - Below, water at range `t = h / -d_z`: the wave normal `n` from two scrolling tileable slope
//!   maps (a 6 m tile of ripples and a 40 m tile of chop, turned 37 degrees so their repeats do
//!   not line up), at the mip level of the pixel's footprint `t / (f sqrt(sin dep))`. The colour is
//!   `F L_sky(r) + (1 - F) L_body`, `r` the reflected ray, `F = 0.02 + 0.98 (1 - cos i)^5`
//!   (Schlick, water n = 1.33); `L_sky(r)` is the shore's colour where `r` meets the wall.
//!   Glint is the sun in a Beckmann microfacet lobe about `n`:
//!   `L = pi E F(h) D(h) / (4 n.v)`, `D = exp(-tan^2 th / s^2) / (pi s^2 cos^4 th)`, with
//!   `s^2` the ripples' slope variance plus the variance the mip level averaged away, so distant
//!   water keeps its glitter path instead of aliasing.
//! - Haze: `L = L T + L_haze (1 - T)`, `T = (1 - haze)^(range / 1 km)`.
//!
//! All of it is shaded at every other pixel of every other row and interpolated
//! ([`super::samples::SampleRow`]); tiles of the ray grid that can only show water or only sky
//! skip the per-sample classification ([`TileKind`]); the row passes are written as
//! structure-of-arrays loops without calls so they vectorise, float-to-index conversions go
//! through the float adder ([`index::floor_u22`]) because saturating casts do not vectorise,
//! and the gathers (shore bins, texels) sit in their own loops.
//!
//! One module a concept: [`textures`] (the wave and cloud tiles, built once per camera),
//! [`shore`] (the shoreline per azimuth bin, and its wall's texture), [`sky`], [`water`],
//! [`tiles`] (what each tile of the ray grid can show), [`rows`] (the sample rows and the row
//! pass that interpolates them), [`meter`] (what auto exposure reads of them) and [`index`]
//! (the float-to-index conversion the passes share). The parts' reflections in the water come
//! from [`super::objects`]; the parts never call in here, so the two do not depend on each
//! other both ways: what both need, the frame's light and the sample rows, is in
//! [`super::light`] and [`super::samples`].

mod index;
mod meter;
mod rows;
mod shore;
mod sky;
mod textures;
mod tiles;
mod water;

pub(crate) use meter::meter_row;
pub(crate) use rows::{RowSoa, render_row};
pub(crate) use shore::{ShoreColumns, view_window};
pub(crate) use textures::Background;
pub(crate) use tiles::{TileKind, tile_kinds};
