//! The water: range and ground point of each sample, the wave slopes from the textures, then a
//! Fresnel mix of the reflected sky (or shore, or mirrored parts) and the body colour with sun
//! glint and haze, as vector passes over a sample row.

use super::index::floor_u22;
use super::rows::RowSoa;
use super::shore::{SHORE_BINS, pseudo_sel};
use super::sky::{HORIZON, ZENITH};
use super::textures::{LEVELS, TEXELS, slopes, texel_index};
use crate::sensors::camera::FrameCtx;
use crate::sensors::camera::light::HAZE;
use crate::sensors::camera::objects;

/// `exp(-e)` for `0 <= e < 14` as `(1 - e/256)^256` (within 1 % for `e < 3`, monotonic, free of
/// calls so it vectorises), 0 beyond: the glint lobe needs no more, and squaring on towards
/// denormals would cost a hundred cycles a multiply.
#[inline(always)]
fn exp_neg(e: f32) -> f32 {
    let mut x = if e < 14.0 { 1.0 - e * (1.0 / 256.0) } else { 0.0 };
    for _ in 0..8 {
        x *= x;
    }
    x
}

/// Shades row `y`'s samples as water (see the background's module doc) into slot `which`, the
/// rays in `a.wd`.
#[inline(always)]
pub(super) fn water_samples(ctx: &FrameCtx, y: usize, a: &mut RowSoa, which: usize) {
    let n = ctx.width / 2 + 1;
    let bg = ctx.background;
    let sky = &ctx.sky;
    let shore = ctx.shore;
    let eye = [ctx.eye[0] as f32, ctx.eye[1] as f32];
    let ez = shore.eye_z;
    let inv_f = 1.0 / ctx.calib.fx as f32;
    // A sample stands for 2 x 2 pixels: footprint^2 = 4 t^2 / (f^2 sin dep) = 4 t^3 / (f^2 h).
    let fp_k = 4.0 * inv_f * inv_f / ez;
    let bins_per_unit = SHORE_BINS as f32 / 4.0;
    let sun = sky.sun;
    let out = &mut a.samples[which];
    let [dxs, dys, dzs] = &a.wd;
    let (dxs, dys, dzs) = (&dxs[..n], &dys[..n], &dzs[..n]);
    // Geometry: range, ground point, footprint^2 = t^2 / (f^2 sin dep); the shore bin.
    {
        let (ts, wbin) = (&mut out.t[..n], &mut a.wbin[..n]);
        let [gx, gy] = &mut out.g;
        let (gx, gy) = (&mut gx[..n], &mut gy[..n]);
        for k in 0..n {
            let t = ez / (-dzs[k]).max(1e-4);
            ts[k] = t;
            gx[k] = eye[0] + t * dxs[k];
            gy[k] = eye[1] + t * dys[k];
            wbin[k] = floor_u22(pseudo_sel(dxs[k], dys[k]) * bins_per_unit).min(SHORE_BINS as u32 - 1);
        }
    }
    // Wave slopes: texel indices by vector arithmetic, then the loads, then the slopes.
    let t_now = sky.time;
    {
        let (ts, gx, gy) = (&out.t[..n], &out.g[0][..n], &out.g[1][..n]);
        for (fp2, &t) in a.fp2[..n].iter_mut().zip(ts) {
            // Biased towards the footprint along the view (t / (f sin dep)), which is what aliases
            // at grazing angles: t^2 / (f^2 sin^1.5 dep), sin dep = h / t.
            *fp2 = t * t * t * fp_k * (t / ez).sqrt();
        }
        for (tile, (idx, lvl)) in bg.tiles.iter().zip(a.texel.iter_mut().zip(a.level.iter_mut())) {
            texel_index(ctx.simd, tile.xf(), t_now, gx, gy, &a.fp2[..n], &mut idx[..n], &mut lvl[..n]);
        }
        let [sxs, sys, s2s] = &mut a.slope;
        let [wr, wt, _] = &mut a.wshore;
        let [q0, q1] = &mut a.q;
        let [i0, i1] = &a.texel;
        let [l0, l1] = &a.level;
        let [tile0, tile1] = &bg.tiles;
        // As a fixed-size table, so the clamped index needs no bounds check in the gather.
        let reach: &[[f32; 2]; SHORE_BINS] = shore.reach[..].try_into().unwrap_or_else(|_| unreachable!("bins"));
        for ((r, t), &b) in wr[..n].iter_mut().zip(&mut wt[..n]).zip(&a.wbin[..n]) {
            [*r, *t] = reach[(b as usize).min(SHORE_BINS - 1)];
        }
        let (q0, q1, s2s) = (&mut q0[..n], &mut q1[..n], &mut s2s[..n]);
        let (i0, i1, l0, l1) = (&i0[..n], &i1[..n], &l0[..n], &l1[..n]);
        for k in 0..n {
            q0[k] = tile0.texels[i0[k] as usize & (TEXELS - 1)];
            q1[k] = tile1.texels[i1[k] as usize & (TEXELS - 1)];
            s2s[k] = bg.ripple_var
                + tile0.lost_var[(l0[k] as usize).min(LEVELS - 1)]
                + tile1.lost_var[(l1[k] as usize).min(LEVELS - 1)];
        }
        slopes(ctx.simd, tile0.xf(), tile1.xf(), &q0[..n], &q1[..n], &mut sxs[..n], &mut sys[..n]);
    }
    // Shading: Fresnel mix of the reflected sky or shore and the body colour, glint, haze.
    let light = WaterLight {
        sun,
        sun_rgb: sky.sun_rgb,
        body: sky.body,
        glint: if sky.sun_up { bg.glint } else { 0.0 },
        haze_k: bg.haze_k,
    };
    let [sxs, sys, s2s] = &a.slope;
    let [wr, wt, walls] = &mut a.wshore;
    let [w0, w1, w2] = &mut out.rgb;
    let [r0, r1, r2] = &mut out.r;
    let [f0, f1, f2] = &mut out.refl;
    shade_water(
        ctx.simd,
        &light,
        dxs,
        dys,
        dzs,
        &sxs[..n],
        &sys[..n],
        &s2s[..n],
        &out.t[..n],
        &wr[..n],
        &wt[..n],
        &mut walls[..n],
        &mut w0[..n],
        &mut w1[..n],
        &mut w2[..n],
        &mut f0[..n],
        &mut f1[..n],
        &mut f2[..n],
        &mut out.fres[..n],
        &mut r0[..n],
        &mut r1[..n],
        &mut r2[..n],
    );
    // The shore in the reflection where it shows: its mean colour for the sky's. Most blocks
    // of samples show none, which one vector compare per block finds.
    const B: usize = 16;
    for (j, block) in walls[..n].chunks(B).enumerate() {
        if !block.iter().fold(false, |any, &wall| any | (wall != 0.0)) {
            continue;
        }
        for (i, &wall) in block.iter().enumerate() {
            let k = j * B + i;
            if wall != 0.0 {
                let m = shore.mean[(a.wbin[k] as usize).min(SHORE_BINS - 1)];
                for (c, &mc) in m.iter().enumerate() {
                    out.rgb[c][k] += out.fres[k] * (mc - out.refl[c][k]);
                    out.refl[c][k] = mc;
                }
            }
        }
    }
    objects::reflect_samples(ctx, y, out, &mut a.mirror);
}

/// The light the water shading needs.
struct WaterLight {
    sun: [f32; 3],
    sun_rgb: [f32; 3],
    body: [f32; 3],
    glint: f32,
    haze_k: f32,
}

crate::sensors::camera::simd_kernel! {
    /// Shades water samples: rays, slopes, slope variance, range; the shore in their azimuth
    /// (range, top). Out: colour and reflection with the sky reflected, whether the shore shows
    /// in the reflection instead (1 or 0), Fresnel weight after haze, reflected ray. (Every slice its own argument: the compiler then knows the outputs alias nothing.)
    fn shade_water(
        light: &WaterLight,
        dxs: &[f32],
        dys: &[f32],
        dzs: &[f32],
        sxs: &[f32],
        sys: &[f32],
        s2s: &[f32],
        ts: &[f32],
        wr: &[f32],
        wt: &[f32],
        walls: &mut [f32],
        w0: &mut [f32],
        w1: &mut [f32],
        w2: &mut [f32],
        f0: &mut [f32],
        f1: &mut [f32],
        f2: &mut [f32],
        fress: &mut [f32],
        r0: &mut [f32],
        r1: &mut [f32],
        r2: &mut [f32],
    ) {
        let n = w0.len();
        let (dxs, dys, dzs, sxs, sys, s2s, ts) = (&dxs[..n], &dys[..n], &dzs[..n], &sxs[..n], &sys[..n], &s2s[..n], &ts[..n]);
        let (wr, wt, walls) = (&wr[..n], &wt[..n], &mut walls[..n]);
        let (w1, w2, f0, f1, f2) = (&mut w1[..n], &mut w2[..n], &mut f0[..n], &mut f1[..n], &mut f2[..n]);
        let (fress, r0, r1, r2) = (&mut fress[..n], &mut r0[..n], &mut r1[..n], &mut r2[..n]);
        let WaterLight { sun, sun_rgb, body, glint, haze_k } = *light;
        for k in 0..n {
            let (dx, dy, dz) = (dxs[k], dys[k], dzs[k]);
            let (sx, sy) = (sxs[k], sys[k]);
            let ss = sx * sx + sy * sy;
            let ninv = 1.0 - 0.5 * ss + 0.375 * ss * ss;
            let nv = [-sx * ninv, -sy * ninv, ninv];
            let dn = dx * nv[0] + dy * nv[1] + dz * nv[2];
            let cos_i = (-dn).clamp(0.0, 1.0);
            let r = [dx - 2.0 * dn * nv[0], dy - 2.0 * dn * nv[1], (dz - 2.0 * dn * nv[2]).max(0.002)];
            let m = 1.0 - cos_i;
            let mm = m * m;
            let fres = 0.02 + 0.98 * mm * mm * m;
            // The wall in the reflection: r_z (R - t_xy) < top |r_xy|, squared (both sides >= 0).
            let t = ts[k];
            let txy = t * (dx * dx + dy * dy).sqrt();
            let reach = (wr[k] - txy).max(0.0);
            let lhs = r[2] * reach;
            let top = wt[k];
            let wall = (lhs * lhs < top * top * (r[0] * r[0] + r[1] * r[1])) & (reach > 0.0);
            let wgt = r[2] / (r[2] + 0.29);
            let sky = |c: usize| HORIZON[c] + (ZENITH[c] - HORIZON[c]) * wgt;
            // The wall's colour, where it shows, is put in afterwards ([`water_samples`]).
            let refl = [sky(0), sky(1), sky(2)];
            walls[k] = if wall { 1.0 } else { 0.0 };
            // Glint (Beckmann lobe, see the background's module doc), with q = |h|^2 / (h.n)^2 = 1 / cos^2.
            let h = [sun[0] - dx, sun[1] - dy, sun[2] - dz];
            let hh = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
            let hn = (h[0] * nv[0] + h[1] * nv[1] + h[2] * nv[2]).max(1e-6);
            let q = hh / (hn * hn);
            let sv = s2s[k];
            let e = (q - 1.0) / sv;
            let lobe = glint * fres * exp_neg(e) * q * q / (4.0 * sv * cos_i.max(0.05));
            let hx = haze_k * t;
            let tr = 1.0 / (1.0 + hx + 0.5 * hx * hx);
            let haze = 1.0 - tr;
            w0[k] = (fres * refl[0] + (1.0 - fres) * body[0] + lobe * sun_rgb[0]) * tr + HAZE[0] * haze;
            w1[k] = (fres * refl[1] + (1.0 - fres) * body[1] + lobe * sun_rgb[1]) * tr + HAZE[1] * haze;
            w2[k] = (fres * refl[2] + (1.0 - fres) * body[2] + lobe * sun_rgb[2]) * tr + HAZE[2] * haze;
            f0[k] = refl[0];
            f1[k] = refl[1];
            f2[k] = refl[2];
            fress[k] = fres * tr;
            r0[k] = r[0];
            r1[k] = r[1];
            r2[k] = r[2];
        }
    }
}
