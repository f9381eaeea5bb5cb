//! The simulated forward camera: a 1280x720 pinhole with Brown-Conrady distortion whose
//! intrinsics and mount come from the calibration file vision reads too (`data/calib/wamv.toml`),
//! rendering sky, water, shoreline and the course objects into RGB8 frames like the real camera's.
//!
//! What a frame holds, and why (vision is tested on these frames, so they must be hard but honest):
//! - [`background`]: a sky graded by elevation with the sun's disk and halo and a few clouds;
//!   water on the `z = 0` plane as a Fresnel mix of reflected sky (and shoreline) and the dark
//!   body colour, perturbed by a scrolling wave normal map, with sun glint from a microfacet lobe
//!   (bright enough to saturate: the clutter a real lens sees); a tree-and-building shoreline from
//!   the scene's [`crate::sensors::scene::Shore`], hazier with distance.
//! - [`objects`]: every part ray-cast in the screen rectangle its projected corners cover, depth
//!   tested against the water plane and the other parts, shaded Lambert with sun, sky and water
//!   light plus a little gloss; placards carry their symbol (anti-aliased) on their `-x` face; LED
//!   panels emit their lit colour; parts are mirrored in the water with the water's Fresnel weight.
//! - [`post`]: optional motion blur (the image moves `f * omega * exposure` pixels during an
//!   exposure), auto exposure with a slow random walk, vignetting, sRGB encoding and Gaussian-like
//!   sensor noise of `noise_sigma` of full scale.
//! - [`light`] and [`samples`]: what the background and the objects share, the frame's light and
//!   haze and the background's sample rows (the objects mirror themselves into them), so the
//!   objects use nothing of the background; the background calls the objects for reflections.
//!
//! Radiance units: linear RGB scaled so a white Lambertian surface facing the sun reads about 1
//! at the reference exposure [`CameraParams::exposure_s`] and unit gain.
//!
//! Speed: rays are bilinear in a 16-px grid of exactly back-projected pixel rays (the distortion
//! is smooth: the interpolation error is under 0.01 px); each 16 x 16 tile of that grid is
//! classified from its corner rays and the shore's bounds in its azimuth span as all water, all
//! sky or mixed, and only mixed tiles (the skyline and the waterline) classify sample by sample;
//! the background (sky, shore, water) is shaded at every other pixel of every other row and
//! interpolated (the skyline and waterline soften over two pixels, as through a real lens), in
//! display counts when the frame has no motion blur (the samples are exposed and encoded, so
//! the costly sRGB step runs on a quarter of the pixels), and objects are mirrored in the water
//! at those samples; the objects themselves are cast and
//! shaded at every pixel, depth-tested against the water plane along each pixel's own ray, so
//! their outlines and the buoys' waterlines stay sharp; rows are kept as colour planes
//! and rendered, post-processed and encoded while they sit in cache, in structure-of-arrays
//! passes that vectorise (AVX2 and AVX-512 builds of them are picked at run time where the CPU
//! has them, bit-identical to the baseline one); 32-row chunks go to [`CameraParams::threads`]
//! threads as they come free (2 by default: the simulator's budget counts two cores). Only the
//! rectangles the objects cover get ray casts, and a pixel is shaded once, for its nearest part.
//! `cargo bench -p robotx-sim --bench camera` measures a frame (see the crate README).
//! Frames are a pure function of the seed, the scene, the pose and the frame count, whatever the
//! thread count or CPU.
//!
//! A frame's `stamp` is the caller's: pass mid-exposure time. The exposure of a frame is steered
//! by the meter of the one before, so render frames of one camera in order.

/// Defines a row kernel three times, a baseline build, an AVX2 + FMA build and an AVX-512 build,
/// and a dispatcher `name(simd, args..)` that runs the one `simd` names (what the CPU has:
/// [`Simd::detect`]). Kernels take their outputs as separate `&mut` slices, so the compiler knows
/// nothing else aliases them and vectorises the loops; every build gives the same bits (no fused
/// multiply-adds unless asked for).
macro_rules! simd_kernel {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        #[inline(always)]
        $vis fn $name(simd: $crate::sensors::camera::Simd, $($arg: $ty),*) {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            #[allow(clippy::too_many_arguments)]
            fn avx2($($arg: $ty),*) {
                body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx512dq,avx2,fma")]
            #[allow(clippy::too_many_arguments)]
            fn avx512($($arg: $ty),*) {
                body($($arg),*)
            }
            #[inline(never)]
            #[allow(clippy::too_many_arguments)]
            fn base($($arg: $ty),*) {
                body($($arg),*)
            }
            match simd {
                // SAFETY: `Simd::detect` names a build only where the CPU has its features.
                #[cfg(target_arch = "x86_64")]
                $crate::sensors::camera::Simd::Avx2 => unsafe { avx2($($arg),*) },
                // SAFETY: as above.
                #[cfg(target_arch = "x86_64")]
                $crate::sensors::camera::Simd::Avx512 => unsafe { avx512($($arg),*) },
                _ => base($($arg),*),
            }
        }
    };
}
pub(crate) use simd_kernel;

mod background;
mod light;
mod objects;
mod png;
mod post;
mod samples;

use crate::sensors::geometry::OriginCast;
use crate::sensors::motion::BodyState;
use crate::sensors::noise::FastRng;
use crate::sensors::scene::Scene;
use background::{Background, ShoreColumns};
use objects::ObjectRect;
pub use png::{encode_png, write_png};
use post::Post;
use robotx_calib::CameraCalib;
use robotx_msgs::{CameraFrameMeta, FixedStr, PixelFormat, Stamp};
use serde::Deserialize;

/// Why a camera could not be built or a frame not written.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// A parameter or the calibration is out of range; the message names the field.
    #[error("camera: {0}")]
    Invalid(String),
    /// The pixel buffer does not match the stated size.
    #[error("camera: {len} bytes is not a {width}x{height} RGB8 image")]
    Size {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
        /// Bytes given.
        len: usize,
    },
    /// A PNG could not be encoded.
    #[error("cannot encode the frame as PNG: {0}")]
    Png(#[from] ::png::EncodingError),
    /// A PNG could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// How the camera renders. Every field has a default ([`CameraParams::default`]).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraParams {
    /// Camera name, as in the calibration file (`CameraFrameMeta::camera`).
    pub name: String,
    /// Frame rate, Hz (the node's schedule; the renderer draws whenever asked).
    pub rate_hz: f64,
    /// Sensor noise, standard deviation as a fraction of full scale per channel (VRX: 0.007).
    pub noise_sigma: f32,
    /// Meter each frame and steer the exposure towards a mid-grey mean.
    pub auto_exposure: bool,
    /// Reference exposure, s: the exposure at unit gain where the scene's radiance scale holds.
    pub exposure_s: f32,
    /// Relative size of the exposure's slow random walk (stationary standard deviation of its
    /// log); 0.15 makes frames differ by up to about 15-25 % in brightness.
    pub exposure_jitter: f32,
    /// Blur the image by its motion during the exposure (yaw and pitch rates).
    pub motion_blur: bool,
    /// Strength of the sun's glint on the water (1: physical; 0: none).
    pub glint: f32,
    /// Haze: fraction of the light lost per kilometre of air (0..1); distant shore fades to it.
    pub haze: f32,
    /// RMS slope of the resolved waves of the water's normal map (calm harbour: 0.08).
    pub wave_slope: f32,
    /// RMS slope of the unresolved ripples that spread the glint (Cox-Munk, 3 m/s wind: 0.1).
    pub ripple_slope: f32,
    /// Cloud cover, 0..1.
    pub clouds: f32,
    /// Darkening of the image corners, 0..1 (fraction lost at unit normalised radius).
    pub vignette: f32,
    /// Radiance of a lit LED panel in units of a sunlit white surface (> 1: it saturates).
    pub led_radiance: f32,
    /// Mirror the course objects in the water (costs a second ray cast under each object).
    pub reflections: bool,
    /// Threads rendering a frame (row chunks), 1..=8.
    pub threads: usize,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            name: "front".into(),
            rate_hz: 10.0,
            noise_sigma: 0.007,
            auto_exposure: true,
            exposure_s: 0.004,
            exposure_jitter: 0.15,
            motion_blur: true,
            glint: 1.0,
            haze: 0.35,
            wave_slope: 0.08,
            ripple_slope: 0.1,
            clouds: 0.35,
            vignette: 0.2,
            led_radiance: 2.5,
            reflections: true,
            threads: 2,
        }
    }
}

impl CameraParams {
    /// A noise-free, fixed-exposure camera without blur: for tests that measure geometry.
    pub fn clean() -> Self {
        Self { noise_sigma: 0.0, auto_exposure: false, exposure_jitter: 0.0, motion_blur: false, ..Self::default() }
    }

    /// Checks every field; `field` prefixes the names in the error.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        if self.name.is_empty() || self.name.len() > 24 {
            return Err(format!("{field}.name: `{}` must be 1 to 24 bytes", self.name));
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 120.0) {
            return Err(format!("{field}.rate_hz: {} is outside (0, 120]", self.rate_hz));
        }
        let ranges: [(&str, f32, f32, f32); 10] = [
            ("noise_sigma", self.noise_sigma, 0.0, 0.2),
            ("exposure_s", self.exposure_s, 1e-5, 0.1),
            ("exposure_jitter", self.exposure_jitter, 0.0, 1.0),
            ("glint", self.glint, 0.0, 10.0),
            ("haze", self.haze, 0.0, 0.99),
            ("wave_slope", self.wave_slope, 0.0, 0.4),
            ("ripple_slope", self.ripple_slope, 0.01, 0.4),
            ("clouds", self.clouds, 0.0, 1.0),
            ("vignette", self.vignette, 0.0, 0.8),
            ("led_radiance", self.led_radiance, 0.0, 100.0),
        ];
        for (name, v, lo, hi) in ranges {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!("{field}.{name}: {v} is outside {lo}..={hi}"));
            }
        }
        if !(1..=8).contains(&self.threads) {
            return Err(format!("{field}.threads: {} is outside 1..=8", self.threads));
        }
        Ok(())
    }
}

/// One chunk to render: its index, its output rows, its meter sums.
type ChunkJob<'a> = (usize, &'a mut [u8], &'a mut (f64, u64));

/// Rows per work item: a chunk is rendered, post-processed and encoded by one thread.
const CHUNK_ROWS: usize = 32;

/// Spacing of the exactly back-projected ray grid, px (rays between are bilinear).
const GRID: usize = 16;

/// The simulated camera: calibration, precomputed rays and textures, exposure state.
pub struct CameraSim {
    calib: CameraCalib,
    params: CameraParams,
    /// Optical-frame rays `(x, y)` at `z = 1` on the grid nodes `(GRID i, GRID j)`, row-major,
    /// `gw x gh` nodes.
    grid: Vec<[f64; 2]>,
    gw: usize,
    gh: usize,
    background: Background,
    shore: ShoreColumns,
    post: Post,
    rng: FastRng,
    seq: u64,
    /// Auto exposure's multiplier of the reference exposure.
    ae: f64,
    /// The random walk of log exposure.
    walk: f64,
    scratch: Vec<Scratch>,
    rects: Vec<ObjectRect>,
    casts: Vec<OriginCast>,
    /// The grid's rays turned into the world, this frame.
    grid_world: Vec<[f32; 3]>,
    tiles: Vec<background::TileKind>,
    row_noise: Vec<u32>,
    /// Multiplier of the sensor noise (a fault's noise burst).
    noise_gain: f32,
    simd: Simd,
}

/// Per-thread row buffers, reused every frame.
#[derive(Default)]
struct Scratch {
    rows: objects::RowBuffers,
    soa: background::RowSoa,
    post: post::PostScratch,
}

/// Everything a thread needs to render rows of one frame (read-only).
pub(crate) struct FrameCtx<'a> {
    pub width: usize,
    pub height: usize,
    /// World directions (unnormalised) at the grid nodes, `gw x gh`.
    pub grid_world: &'a [[f32; 3]],
    pub gw: usize,
    /// Camera centre, world, m.
    pub eye: [f64; 3],
    pub scene: &'a Scene,
    pub sky: light::SkyFrame,
    pub background: &'a Background,
    pub shore: &'a ShoreColumns,
    pub rects: &'a [ObjectRect],
    /// Every part set up for rays from the eye (indexed like `scene.prims`).
    pub casts: &'a [OriginCast],
    /// What each tile of the ray grid can show, `gh - 1` rows of `gw - 1`
    /// ([`background::tile_kinds`]).
    pub tiles: &'a [background::TileKind],
    pub post: &'a Post,
    pub expose: post::ExposeFrame<'a>,
    pub calib: &'a CameraCalib,
    /// Radiance of a lit LED panel.
    pub led_radiance: f32,
    /// The build of the row passes to run.
    pub simd: Simd,
    /// No motion blur this frame, so the background is exposed and encoded at its samples and
    /// interpolated in display counts (a blur must run in linear light: then every pixel is
    /// encoded after it).
    pub display: bool,
}

impl CameraSim {
    /// A camera of `calib` rendering with `params`; `seed` draws its noise, exposure walk and
    /// textures.
    pub fn new(calib: CameraCalib, params: CameraParams, seed: u64) -> Result<Self, CameraError> {
        params.validate("camera").map_err(CameraError::Invalid)?;
        calib.validate("calib").map_err(CameraError::Invalid)?;
        let (w, h) = (calib.width as usize, calib.height as usize);
        let gw = w.div_ceil(GRID) + 1;
        let gh = h.div_ceil(GRID) + 1;
        let mut grid = Vec::with_capacity(gw * gh);
        for j in 0..gh {
            for i in 0..gw {
                let r = calib.ray_optical((i * GRID) as f64, (j * GRID) as f64);
                grid.push([r[0], r[1]]);
            }
        }
        let background = Background::new(&params, seed);
        let post = Post::new(&calib, &params, seed);
        let scratch = (0..params.threads).map(|_| Scratch::default()).collect();
        Ok(Self {
            calib,
            params,
            grid,
            gw,
            gh,
            background,
            shore: ShoreColumns::default(),
            post,
            rng: FastRng::stream(seed, 0xCA3E),
            seq: 0,
            ae: 1.0,
            walk: 0.0,
            scratch,
            rects: Vec::new(),
            casts: Vec::new(),
            grid_world: Vec::new(),
            tiles: Vec::new(),
            row_noise: Vec::new(),
            noise_gain: 1.0,
            simd: Simd::detect(),
        })
    }

    /// Multiplies the sensor noise from the next frame on (a fault's noise burst; 1 = healthy).
    /// A gain that is not finite or below 0 is refused.
    pub fn set_noise_gain(&mut self, gain: f32) -> Result<(), CameraError> {
        if !(gain.is_finite() && gain >= 0.0) {
            return Err(CameraError::Invalid(format!("noise gain {gain} must be finite and >= 0")));
        }
        self.noise_gain = gain;
        Ok(())
    }

    /// The calibration it renders through.
    pub fn calib(&self) -> &CameraCalib {
        &self.calib
    }

    /// Its parameters.
    pub fn params(&self) -> &CameraParams {
        &self.params
    }

    /// Renders `scene` as seen from `body` (camera pose = `world_from_body * body_from_optical`)
    /// into `out` as RGB8, row-major, no padding (resized to `width * height * 3`), and returns
    /// the frame's metadata. The exposure for this frame comes from the meter of the previous
    /// one, as a real camera's does.
    pub fn render(&mut self, scene: &Scene, body: &BodyState, stamp: Stamp, out: &mut Vec<u8>) -> CameraFrameMeta {
        let (w, h) = (self.calib.width as usize, self.calib.height as usize);
        out.resize(w * h * 3, 0);
        let world_from_optical = body.pose.world_from_body().compose(&self.calib.body_from_optical());
        let rot = world_from_optical.rotation;
        let eye = world_from_optical.translation;
        self.grid_world.clear();
        self.grid_world.extend(self.grid.iter().map(|&[x, y]| {
            let d = rot.apply([x, y, 1.0]);
            [d[0] as f32, d[1] as f32, d[2] as f32]
        }));
        let grid_world = &self.grid_world;
        let window = background::view_window(grid_world);
        self.shore.update(&scene.shore, [eye[0], eye[1]], eye[2], &self.background, window);
        background::tile_kinds(grid_world, self.gw, &self.shore, &mut self.tiles);
        objects::object_rects(&self.calib, &world_from_optical, scene, self.params.reflections, &mut self.rects);
        self.casts.clear();
        self.casts.extend(scene.prims.iter().map(|p| OriginCast::new(&p.shape, eye, p.yaw_sc)));

        // Exposure: auto exposure's level times the random walk.
        let rho = 0.9f64;
        let sigma = (1.0 + self.params.exposure_jitter as f64).ln();
        self.walk = rho * self.walk + (1.0 - rho * rho).sqrt() * sigma * self.rng.normal();
        let multiplier = (self.ae * self.walk.exp()).clamp(0.05, 20.0);
        let mut exposure_s = self.params.exposure_s as f64 * multiplier;
        let mut gain = 1.0;
        const MAX_EXPOSURE_S: f64 = 1.0 / 30.0;
        if exposure_s > MAX_EXPOSURE_S {
            gain = exposure_s / MAX_EXPOSURE_S;
            exposure_s = MAX_EXPOSURE_S;
        }
        let blur = if self.params.motion_blur { post::blur_lengths(&self.calib, body, exposure_s) } else { [1, 1] };
        self.row_noise.clear();
        for _ in 0..h {
            self.row_noise.push((self.rng.next_u64() >> 40) as u32);
        }
        let ctx = FrameCtx {
            width: w,
            height: h,
            grid_world,
            gw: self.gw,
            eye,
            scene,
            sky: light::SkyFrame::new(scene, self.background.haze_k()),
            background: &self.background,
            shore: &self.shore,
            rects: &self.rects,
            casts: &self.casts,
            tiles: &self.tiles,
            post: &self.post,
            expose: post::ExposeFrame {
                scale: multiplier as f32,
                blur,
                row_noise: &self.row_noise,
                noise_gain: self.noise_gain,
            },
            calib: &self.calib,
            led_radiance: self.params.led_radiance,
            simd: self.simd,
            display: blur == [1, 1],
        };
        debug_assert_eq!(self.grid.len(), self.gw * self.gh);

        // Chunks of rows, taken by the threads as they come free; meter sums kept per chunk so
        // the total does not depend on the thread count or the order.
        let chunks = h.div_ceil(CHUNK_ROWS);
        let mut meter = vec![(0.0f64, 0u64); chunks];
        let threads = self.params.threads.min(chunks).max(1);
        let row_bytes = w * 3;
        if threads == 1 {
            let s = &mut self.scratch[0];
            for (k, (bytes, m)) in out.chunks_mut(CHUNK_ROWS * row_bytes).zip(meter.iter_mut()).enumerate() {
                *m = render_chunk(&ctx, k * CHUNK_ROWS, bytes, s);
            }
        } else {
            let jobs: Vec<std::sync::Mutex<Option<ChunkJob>>> = out
                .chunks_mut(CHUNK_ROWS * row_bytes)
                .zip(meter.iter_mut())
                .enumerate()
                .map(|(k, (bytes, m))| std::sync::Mutex::new(Some((k, bytes, m))))
                .collect();
            let next = std::sync::atomic::AtomicUsize::new(0);
            let (ctx, jobs, next) = (&ctx, &jobs, &next);
            let work = move |s: &mut Scratch| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    // Each index is taken once, so the lock is never contended.
                    let taken = job.lock().map(|mut j| j.take()).unwrap_or(None);
                    if let Some((k, bytes, m)) = taken {
                        *m = render_chunk(ctx, k * CHUNK_ROWS, bytes, s);
                    }
                }
            };
            // The calling thread is one of the workers.
            let (mine, others) = self.scratch.split_at_mut(1);
            std::thread::scope(|scope| {
                for s in others.iter_mut().take(threads - 1) {
                    scope.spawn(move || work(s));
                }
                work(&mut mine[0]);
            });
        }
        let (sum, n) = meter.iter().fold((0.0, 0u64), |a, m| (a.0 + m.0, a.1 + m.1));
        if self.params.auto_exposure && n > 0 {
            // Steer the mean (at the reference exposure) towards mid grey, a third of the way a
            // frame: the slow response of a real camera's loop.
            const TARGET: f64 = 0.2;
            let mean = (sum / n as f64).max(1e-4);
            let want = (TARGET / mean).clamp(0.05, 20.0);
            self.ae *= (want / self.ae).powf(0.35);
        }
        let seq = self.seq;
        self.seq += 1;
        CameraFrameMeta {
            stamp,
            seq,
            width: w as u32,
            height: h as u32,
            stride: row_bytes as u32,
            format: PixelFormat::Rgb8,
            exposure_s: exposure_s as f32,
            gain: gain as f32,
            camera: FixedStr::truncated(&self.params.name),
        }
    }
}

/// Which build of the row passes runs: they all give the same bits, the wider ones sooner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// The target's baseline (SSE2 on x86-64).
    Base,
    /// AVX2 and FMA (x86-64).
    Avx2,
    /// AVX-512 F/BW/VL/DQ (x86-64).
    Avx512,
}

impl Simd {
    /// The widest build this CPU runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
            let avx512 = std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512bw")
                && std::is_x86_feature_detected!("avx512vl")
                && std::is_x86_feature_detected!("avx512dq");
            if avx2 && avx512 {
                return Simd::Avx512;
            }
            if avx2 {
                return Simd::Avx2;
            }
        }
        Simd::Base
    }

    /// The builds this CPU runs, narrowest first.
    pub fn available() -> Vec<Self> {
        let best = Self::detect();
        [Simd::Base, Simd::Avx2, Simd::Avx512].into_iter().filter(|&s| s as u8 <= best as u8).collect()
    }
}

/// Renders rows `y0..` of one chunk into `bytes` (whole rows); returns the meter's sum of
/// luminance at the reference exposure and its sample count.
fn render_chunk(ctx: &FrameCtx, y0: usize, bytes: &mut [u8], s: &mut Scratch) -> (f64, u64) {
    match ctx.simd {
        // SAFETY: `Simd::detect` names a build only where the CPU has its features.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { render_chunk_avx2(ctx, y0, bytes, s) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { render_chunk_avx512(ctx, y0, bytes, s) },
        _ => render_chunk_impl(ctx, y0, bytes, s),
    }
}

/// [`render_chunk_impl`] compiled for AVX2: the row passes vectorise 8 wide. Results are the
/// same bit for bit as the baseline build's (Rust never fuses a multiply and an add by itself).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn render_chunk_avx2(ctx: &FrameCtx, y0: usize, bytes: &mut [u8], s: &mut Scratch) -> (f64, u64) {
    render_chunk_impl(ctx, y0, bytes, s)
}

/// [`render_chunk_impl`] compiled for AVX-512 (16 wide), same bits again.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx512dq,avx2,fma")]
fn render_chunk_avx512(ctx: &FrameCtx, y0: usize, bytes: &mut [u8], s: &mut Scratch) -> (f64, u64) {
    render_chunk_impl(ctx, y0, bytes, s)
}

#[inline(always)]
fn render_chunk_impl(ctx: &FrameCtx, y0: usize, bytes: &mut [u8], s: &mut Scratch) -> (f64, u64) {
    let w = ctx.width;
    let rows = bytes.len() / (w * 3);
    let [_, vblur] = ctx.expose.blur;
    s.rows.resize(w);
    s.soa.resize(w);
    let mut meter = (0.0, 0u64);
    let mut fresh = [false; 2];
    #[inline(always)]
    fn render_row(
        ctx: &FrameCtx,
        y: usize,
        rows: &mut objects::RowBuffers,
        soa: &mut background::RowSoa,
        meter: &mut (f64, u64),
        fresh: &mut [bool; 2],
    ) {
        background::render_row(ctx, y, rows, soa, fresh);
        let parts = objects::render_row(ctx, y, rows);
        if y.is_multiple_of(4) {
            let m = if ctx.display {
                // Linear light: the background's from its sample row (at `y`: `y` is even), the
                // parts' before they are encoded.
                background::meter_row(rows, soa, y, parts.clone(), ctx.width)
            } else {
                post::meter_row(&rows.rgb, ctx.width)
            };
            meter.0 += m.0;
            meter.1 += m.1;
        }
        if ctx.display {
            let (hits, rgb) = rows.hits_and_rgb();
            ctx.post.encode_hits(ctx, y, parts, hits, rgb);
        }
    }
    if vblur <= 1 {
        for (r, out_row) in bytes.chunks_mut(w * 3).enumerate() {
            let y = y0 + r;
            render_row(ctx, y, &mut s.rows, &mut s.soa, &mut meter, &mut fresh);
            ctx.post.finish_row(ctx, y, &mut s.rows.rgb, &mut s.post, out_row);
        }
        return meter;
    }
    // Vertical box blur of `vblur` rows: a ring of rendered rows and their running sum.
    let n = vblur;
    let a = (n - 1) / 2;
    let b = n - 1 - a;
    s.post.ring_resize(n, w);
    let first = y0.saturating_sub(a);
    let last = (y0 + rows + b).min(ctx.height); // exclusive
    for y in first..last {
        render_row(ctx, y, &mut s.rows, &mut s.soa, &mut meter, &mut fresh);
        s.post.ring_push(y, &s.rows.rgb);
        // Output the row whose window ends here.
        if y >= b && y - b >= y0 && y - b < y0 + rows {
            let yo = y - b;
            s.post.ring_average(yo, a, b, first, last, &mut s.rows.rgb);
            let r = yo - y0;
            ctx.post.finish_row(ctx, yo, &mut s.rows.rgb, &mut s.post, &mut bytes[r * w * 3..(r + 1) * w * 3]);
        }
    }
    // Rows whose window runs past the image bottom.
    let done_to = last.saturating_sub(b).max(y0);
    for yo in done_to..(y0 + rows) {
        s.post.ring_average(yo, a, b, first, last, &mut s.rows.rgb);
        let r = yo - y0;
        ctx.post.finish_row(ctx, yo, &mut s.rows.rgb, &mut s.post, &mut bytes[r * w * 3..(r + 1) * w * 3]);
    }
    meter
}

#[cfg(test)]
mod tests;
