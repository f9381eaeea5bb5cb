//! Float-to-index conversion for the row passes' gathers (texels, hash cells, shore bins):
//! through the float adder, because saturating `as` casts do not vectorise.

/// Offset that keeps texel coordinates positive (a multiple of every tile side): coordinates
/// clamped to `+-LIMIT` then lie in `[0, 2^22)`, where [`floor_u22`] works.
pub(super) const POSITIVE: f32 = 2_097_152.0;
/// Texel coordinates are clamped to this (far beyond any tile's repeat).
pub(super) const LIMIT: f32 = 2_000_000.0;

/// `floor(x)` (ties at `.5` may go either way) for `0 <= x < 2^22`, by the float adder:
/// `x - 1/2 + 1.5 2^23` rounds to an integer whose low bits are the result. Unlike `as u32`,
/// which must saturate and catch NaN, it vectorises.
#[inline(always)]
pub(super) fn floor_u22(x: f32) -> u32 {
    (x - 0.5 + 12_582_912.0).to_bits() & 0x3F_FFFF
}
