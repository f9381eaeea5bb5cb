//! The sky: a gradient by elevation, the sun's halo and disk, and drifting clouds, shaded at the
//! samples of the tiles that can show sky.

use super::index::{LIMIT, POSITIVE, floor_u22};
use super::rows::RowSoa;
use super::textures::TILE;
use crate::sensors::camera::FrameCtx;

/// Sky colours at the reference exposure (linear): a clear, slightly hazy day.
pub(super) const ZENITH: [f32; 3] = [0.10, 0.21, 0.45];
pub(super) const HORIZON: [f32; 3] = [0.56, 0.63, 0.72];
/// Cosine of the sun's angular radius (0.27 degrees).
const SUN_DISK_COS: f32 = 0.999_989;
/// Radiance of the sun's disk: far above full scale, so it saturates like the real one.
const SUN_DISK: f32 = 60.0;
/// Height of the cloud layer, m.
const CLOUD_Z_M: f32 = 800.0;
/// Cloud texel, m (a 256-texel tile is 10 km).
const CLOUD_TEXEL_M: f32 = 40.0;

crate::sensors::camera::simd_kernel! {
    /// Per pixel of a row of unit rays: elevation tangent, and the sky's gradient and halo (see
    /// the background's module doc).
    fn sky_row(
        sun: [f32; 3],
        sun_rgb: [f32; 3],
        dxs: &[f32],
        dys: &[f32],
        dzs: &[f32],
        tan_el: &mut [f32],
        s0: &mut [f32],
        s1: &mut [f32],
        s2: &mut [f32],
    ) {
        let w = dxs.len();
        let (dys, dzs, tan_el) = (&dys[..w], &dzs[..w], &mut tan_el[..w]);
        let (s0, s1, s2) = (&mut s0[..w], &mut s1[..w], &mut s2[..w]);
        for x in 0..w {
            let (dx, dy, dz) = (dxs[x], dys[x], dzs[x]);
            let hl = (dx * dx + dy * dy).max(1e-20).sqrt();
            let te = dz / hl;
            tan_el[x] = te;
            let te = te.max(0.0);
            let wgt = te / (te + 0.3);
            let c = dx * sun[0] + dy * sun[1] + dz * sun[2];
            let u = (1.0 - c).max(0.0);
            let (p1, p2) = (1.0 + 800.0 * u, 1.0 + 25.0 * u);
            let halo = (0.9 * p2 + 0.12 * p1) / (p1 * p2);
            s0[x] = HORIZON[0] + (ZENITH[0] - HORIZON[0]) * wgt + sun_rgb[0] * halo;
            s1[x] = HORIZON[1] + (ZENITH[1] - HORIZON[1]) * wgt + sun_rgb[1] * halo;
            s2[x] = HORIZON[2] + (ZENITH[2] - HORIZON[2]) * wgt + sun_rgb[2] * halo;
        }
    }
}

crate::sensors::camera::simd_kernel! {
    /// Cloud texel of each ray of a row: where it meets the layer [`CLOUD_Z_M`] up, drifting
    /// 5 m/s east (rays at or below the horizon get some texel; their cloud weight is 0).
    fn cloud_texels(dxs: &[f32], dys: &[f32], dzs: &[f32], eye: [f32; 2], drift_m: f32, idx: &mut [u32]) {
        let w = dxs.len();
        let (dys, dzs, idx) = (&dys[..w], &dzs[..w], &mut idx[..w]);
        let inv = 1.0 / CLOUD_TEXEL_M;
        for x in 0..w {
            let k = CLOUD_Z_M / dzs[x].max(1e-3);
            let u = ((eye[0] + dxs[x] * k + drift_m) * inv).clamp(-LIMIT, LIMIT);
            let v = ((eye[1] + dys[x] * k) * inv).clamp(-LIMIT, LIMIT);
            let i = floor_u22(u + POSITIVE) & (TILE as u32 - 1);
            let j = floor_u22(v + POSITIVE) & (TILE as u32 - 1);
            idx[x] = j * TILE as u32 + i;
        }
    }
}

crate::sensors::camera::simd_kernel! {
    /// Lays the clouds of density `dens` over the sky colours and draws the sun's disk: a cloud
    /// thins towards the horizon (where it would alias) and is lit more towards the sun.
    fn cloud_sky(
        sun: [f32; 3],
        sun_rgb: [f32; 3],
        cover: f32,
        dxs: &[f32],
        dys: &[f32],
        dzs: &[f32],
        tan_el: &[f32],
        dens: &[f32],
        s0: &mut [f32],
        s1: &mut [f32],
        s2: &mut [f32],
    ) {
        let w = dxs.len();
        let (dys, dzs, tan_el, dens) = (&dys[..w], &dzs[..w], &tan_el[..w], &dens[..w]);
        let (s0, s1, s2) = (&mut s0[..w], &mut s1[..w], &mut s2[..w]);
        for x in 0..w {
            let te = tan_el[x];
            let dn = dens[x];
            let a = ((dn - (1.0 - cover)) * 5.0).clamp(0.0, 1.0) * (te * 6.0).min(1.0);
            let a = if te > 0.01 && cover > 0.0 { a } else { 0.0 };
            let cs = dxs[x] * sun[0] + dys[x] * sun[1] + dzs[x] * sun[2];
            let mut p = cs.max(0.0);
            p *= p;
            p *= p;
            p *= p;
            let lit = 0.62 + 0.25 * dn + 0.5 * p;
            let disk = cs > SUN_DISK_COS;
            let c0 = s0[x] + (lit * sun_rgb[0] - s0[x]) * a;
            let c1 = s1[x] + (lit * sun_rgb[1] - s1[x]) * a;
            let c2 = s2[x] + (lit * sun_rgb[2] - s2[x]) * a;
            s0[x] = if disk { SUN_DISK } else { c0 };
            s1[x] = if disk { SUN_DISK } else { c1 };
            s2[x] = if disk { SUN_DISK } else { c2 };
        }
    }
}

/// The sky at samples `xs` of the sample rays into `a.sky` (planar): gradient, halo, clouds,
/// sun; `a.tan_el` gets their elevations.
#[inline(always)]
pub(super) fn sky_samples(ctx: &FrameCtx, a: &mut RowSoa, xs: std::ops::Range<usize>) {
    let sky = &ctx.sky;
    let bg = ctx.background;
    let [dxs, dys, dzs] = &a.wd;
    let (dxs, dys, dzs) = (&dxs[xs.clone()], &dys[xs.clone()], &dzs[xs.clone()]);
    let [s0, s1, s2] = &mut a.sky;
    let (s0, s1, s2) = (&mut s0[xs.clone()], &mut s1[xs.clone()], &mut s2[xs.clone()]);
    let tan_el = &mut a.tan_el[xs.clone()];
    sky_row(ctx.simd, sky.sun, sky.sun_rgb, dxs, dys, dzs, tan_el, s0, s1, s2);
    let dens = &mut a.dens[xs.clone()];
    if bg.cover > 0.0 {
        let eye = [ctx.eye[0] as f32, ctx.eye[1] as f32];
        let idx = &mut a.cloud_idx[xs];
        cloud_texels(ctx.simd, dxs, dys, dzs, eye, 5.0 * sky.time, idx);
        for (d, &i) in dens.iter_mut().zip(idx.iter()) {
            *d = bg.clouds[i as usize & (TILE * TILE - 1)];
        }
    } else {
        dens.iter_mut().for_each(|d| *d = 0.0);
    }
    cloud_sky(ctx.simd, sky.sun, sky.sun_rgb, bg.cover, dxs, dys, dzs, tan_el, dens, s0, s1, s2);
}
