//! The camera driver: a directory of PNG files played onto `sensors/camera` over real iceoryx2
//! (every colour type made RGB8 bit for bit, every bad file counted on `system/health`), the
//! same under LockStep with exact frame times, the real VRX images decoded as PIL decodes them,
//! and a V4L2 device that is missing or not a camera refused with a clear message.

use robotx_bus::{BusConfig, CleanupGuard, ExecConfig, LockStep, Realtime, RunClock};
use robotx_drivers::camera::files::decode_png_rgb8;
use robotx_drivers::camera::{CameraConfig, CameraError, CameraNode};
use robotx_msgs::{CameraFrameMeta, NodeHealth, PixelFormat, topic};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::{Duration, Instant};

/// A frame as the tap saw it.
type Frame = (CameraFrameMeta, Vec<u8>);

const W: u32 = 1280;
const H: u32 = 720;

/// A deterministic pseudo-random byte stream (xorshift).
fn noise(seed: u64, n: usize) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .collect()
}

fn encode(
    w: u32,
    h: u32,
    colour: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
    palette: Option<&[u8]>,
) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, w, h);
        e.set_color(colour);
        e.set_depth(depth);
        if let Some(p) = palette {
            e.set_palette(p.to_vec());
        }
        let mut wr = e.write_header().unwrap();
        wr.write_image_data(data).unwrap();
    }
    out
}

/// The test's sequence: (file name, bytes, the RGB8 frame expected or `None` for a file that
/// must be skipped).
fn sequence() -> Vec<(String, Vec<u8>, Option<Vec<u8>>)> {
    let n = (W * H) as usize;
    let mut v = Vec::new();
    let rgb = noise(1, n * 3);
    v.push(("f00_rgb.png".into(), encode(W, H, png::ColorType::Rgb, png::BitDepth::Eight, &rgb, None), Some(rgb)));
    let rgba = noise(2, n * 4);
    let want: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    v.push(("f01_rgba.png".into(), encode(W, H, png::ColorType::Rgba, png::BitDepth::Eight, &rgba, None), Some(want)));
    let grey = noise(3, n);
    let want: Vec<u8> = grey.iter().flat_map(|&g| [g, g, g]).collect();
    v.push((
        "f02_grey.png".into(),
        encode(W, H, png::ColorType::Grayscale, png::BitDepth::Eight, &grey, None),
        Some(want),
    ));
    // 16-bit samples, big-endian in the file: the high byte is kept.
    let deep = noise(4, n * 6);
    let want: Vec<u8> = deep.chunks_exact(2).map(|s| s[0]).collect();
    v.push((
        "f03_rgb16.png".into(),
        encode(W, H, png::ColorType::Rgb, png::BitDepth::Sixteen, &deep, None),
        Some(want),
    ));
    // A 4-colour palette, one index a pixel.
    let palette = [255u8, 0, 0, 0, 255, 0, 0, 0, 255, 250, 250, 250];
    let idx: Vec<u8> = noise(5, n).iter().map(|b| b % 4).collect();
    let want: Vec<u8> = idx.iter().flat_map(|&i| palette[i as usize * 3..i as usize * 3 + 3].to_vec()).collect();
    v.push((
        "f04_palette.png".into(),
        encode(W, H, png::ColorType::Indexed, png::BitDepth::Eight, &idx, Some(&palette)),
        Some(want),
    ));
    // Not a PNG, a PNG cut in half, and one of another size: each skipped and counted.
    v.push(("f05_garbage.png".into(), noise(6, 10_000), None));
    let whole = encode(W, H, png::ColorType::Rgb, png::BitDepth::Eight, &noise(7, n * 3), None);
    v.push(("f06_truncated.png".into(), whole[..whole.len() / 2].to_vec(), None));
    let small = noise(8, 640 * 480 * 3);
    v.push(("f07_vga.png".into(), encode(640, 480, png::ColorType::Rgb, png::BitDepth::Eight, &small, None), None));
    let last = noise(9, n * 3);
    v.push(("f08_rgb.png".into(), encode(W, H, png::ColorType::Rgb, png::BitDepth::Eight, &last, None), Some(last)));
    v
}

fn write_sequence(dir: &Path) -> Vec<(u64, Vec<u8>)> {
    let mut expected = Vec::new();
    for (i, (name, bytes, want)) in sequence().into_iter().enumerate() {
        std::fs::write(dir.join(name), bytes).unwrap();
        if let Some(w) = want {
            expected.push((i as u64, w));
        }
    }
    // Not a PNG by name: not part of the sequence.
    std::fs::write(dir.join("notes.txt"), "shot on the bench").unwrap();
    expected
}

fn files_config(dir: &Path, fps: f64, looping: bool) -> CameraConfig {
    CameraConfig { files: Some(dir.to_path_buf()), fps, loop_files: looping, ..Default::default() }
}

#[test]
fn a_png_sequence_reaches_the_bus_bit_for_bit_and_bad_files_are_counted_on_health() {
    let dir = tempfile::tempdir().unwrap();
    let expected = write_sequence(dir.path());
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let monitor = robotx_bus::Bus::new(&cfg, "monitor").unwrap();
    let mut frames = monitor.slice_subscriber::<topic::CameraFrame>().unwrap();
    let mut health = monitor.subscriber::<topic::Health>().unwrap();

    let node = CameraNode::start(&files_config(dir.path(), 10.0, false), RunClock::wall()).unwrap();
    let stats = node.stats();
    let mut rt = Realtime::new(cfg.clone(), ExecConfig::default());
    rt.add(node);
    let handle = rt.start().unwrap();
    let mut seen: Vec<(CameraFrameMeta, bool)> = Vec::new();
    let mut reports: Vec<NodeHealth> = Vec::new();
    let t0 = Instant::now();
    let mut next = 0usize;
    // Nine files at 10 Hz, then the health report once a second.
    while t0.elapsed() < Duration::from_millis(2_600) {
        frames
            .drain(|m, px| {
                let ok = expected.get(next).is_some_and(|(i, want)| *i == m.seq && px == &want[..]);
                next += 1;
                seen.push((*m, ok));
            })
            .unwrap();
        health.drain(|h| reports.push(*h)).unwrap();
        std::thread::sleep(Duration::from_millis(5));
    }
    let stats_exec = handle.stop();
    let seqs: Vec<u64> = seen.iter().map(|(m, _)| m.seq).collect();
    assert_eq!(seqs, vec![0, 1, 2, 3, 4, 8], "the good files, in name order");
    assert!(
        seen.iter().all(|(_, ok)| *ok),
        "every frame bit for bit: {:?}",
        seen.iter().map(|s| s.1).collect::<Vec<_>>()
    );
    assert_eq!(frames.missed(), 0);
    for (m, _) in &seen {
        assert_eq!((m.width, m.height, m.stride, m.format), (W, H, W * 3, PixelFormat::Rgb8));
        assert_eq!(m.camera.as_str(), "front");
    }
    // 100 ms apart on the wall clock (the executor's period), give or take scheduling.
    for w in seen.windows(2) {
        let dt = (w[1].0.stamp.0 - w[0].0.stamp.0) as f64 * 1e-9;
        assert!(dt > 0.05, "frames {dt} s apart");
    }
    assert_eq!(stats.refused.load(std::sync::atomic::Ordering::Relaxed), 3);
    let h = reports.iter().rev().find(|h| h.node.as_str() == "camera").expect("the camera's health");
    assert_eq!(h.dropped, 3, "{h:?}");
    let by = stats_exec.iter().find(|(n, _)| n == "camera").map(|(_, s)| *s).unwrap();
    assert_eq!((by.dropped, by.errors), (3, 0));
}

#[test]
fn under_lockstep_the_sequence_loops_at_exact_frame_times() {
    let dir = tempfile::tempdir().unwrap();
    let n = (W * H) as usize * 3;
    let imgs: Vec<Vec<u8>> = (0..3).map(|k| noise(20 + k, n)).collect();
    for (k, img) in imgs.iter().enumerate() {
        let bytes = encode(W, H, png::ColorType::Rgb, png::BitDepth::Eight, img, None);
        std::fs::write(dir.path().join(format!("{k:03}.png")), bytes).unwrap();
    }
    let run = || {
        let mut ls = LockStep::new();
        ls.add(CameraNode::start(&files_config(dir.path(), 10.0, true), RunClock::wall()).unwrap()).unwrap();
        let seen: Rc<RefCell<Vec<Frame>>> = Default::default();
        let s = seen.clone();
        ls.tap_slice::<topic::CameraFrame>(move |_, m, px| s.borrow_mut().push((*m, px.to_vec()))).unwrap();
        ls.run_for(Duration::from_millis(1_050));
        seen.take()
    };
    let a = run();
    assert_eq!(a.len(), 11, "a frame each 100 ms from t = 0");
    for (k, (m, px)) in a.iter().enumerate() {
        assert_eq!(m.seq, k as u64);
        assert_eq!(m.stamp.0, a[0].0.stamp.0 + k as i64 * 100_000_000);
        assert!(px == &imgs[k % 3], "frame {k} is file {}", k % 3);
    }
    let b = run();
    assert!(a == b, "bit-for-bit the same a second time");
}

#[test]
fn the_vrx_images_decode_as_pil_decodes_them() {
    // The real PNGs in shared/data/vrx: RGB, RGBA and grey, of many sizes.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/vrx");
    let mut files: Vec<PathBuf> = Vec::new();
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "png") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 12, "{} PNGs", files.len());
    let py = robotx_bus::testing::python_with(Path::new(env!("CARGO_TARGET_TMPDIR")), &["pillow"]).expect("Pillow");
    let out = tempfile::tempdir().unwrap();
    let script = "import sys\nfrom PIL import Image\nfor i, p in enumerate(sys.argv[2:]):\n    \
                  im = Image.open(p)\n    open(f'{sys.argv[1]}/{i}.rgb', 'wb').write(im.convert('RGB').tobytes())\n    \
                  print(im.mode, im.size[0], im.size[1])\n";
    let r = std::process::Command::new(py).arg("-c").arg(script).arg(out.path()).args(&files).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let listing = String::from_utf8(r.stdout).unwrap();
    let mut modes = std::collections::BTreeSet::new();
    let mut scratch = Vec::new();
    for (i, (line, path)) in listing.lines().zip(&files).enumerate() {
        let f: Vec<&str> = line.split(' ').collect();
        let (w, h): (u32, u32) = (f[1].parse().unwrap(), f[2].parse().unwrap());
        modes.insert(f[0].to_string());
        let pil = std::fs::read(out.path().join(format!("{i}.rgb"))).unwrap();
        let mut ours = vec![0u8; w as usize * h as usize * 3];
        let file = std::fs::File::open(path).unwrap();
        decode_png_rgb8(std::io::BufReader::new(file), w, h, &mut ours, &mut scratch).unwrap();
        let diff = ours.iter().zip(&pil).filter(|(a, b)| a != b).count();
        assert_eq!((diff, ours.len()), (0, pil.len()), "{}: {diff} bytes differ from PIL", path.display());
    }
    assert_eq!(listing.lines().count(), files.len());
    assert!(["RGB", "RGBA", "L"].iter().all(|m| modes.contains(*m)), "modes {modes:?}");
}

#[cfg(feature = "v4l2")]
#[test]
fn a_missing_device_or_one_that_is_not_a_camera_is_refused_clearly() {
    use robotx_drivers::camera::V4l2Error;
    let cfg = |p: &str| CameraConfig { device: Some(p.into()), ..Default::default() };
    let e = CameraNode::start(&cfg("/dev/v4l/by-id/no-such-camera"), RunClock::wall()).err().unwrap();
    assert!(matches!(e, CameraError::V4l2(V4l2Error::Open { .. })), "{e}");
    let m = e.to_string();
    assert!(m.contains("/dev/v4l/by-id/no-such-camera") && m.contains("cannot open"), "{m}");
    let e = CameraNode::start(&cfg("/dev/null"), RunClock::wall()).err().unwrap();
    assert!(matches!(e, CameraError::V4l2(V4l2Error::NotV4l2 { .. })), "{e}");
    assert!(e.to_string().contains("/dev/null: not a V4L2 device"), "{e}");
}

#[cfg(not(feature = "v4l2"))]
#[test]
fn without_v4l2_a_device_camera_is_refused_with_how_to_build_it() {
    let cfg = CameraConfig { device: Some("/dev/video0".into()), ..Default::default() };
    let e = CameraNode::start(&cfg, RunClock::wall()).err().unwrap();
    assert!(matches!(e, CameraError::NoV4l2(_)), "{e}");
    assert!(e.to_string().contains("/dev/video0: this build has no V4L2 support; build with `--features v4l2`"), "{e}");
}

#[test]
fn a_directory_without_pngs_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let e = CameraNode::start(&files_config(dir.path(), 10.0, false), RunClock::wall()).err().unwrap();
    assert!(e.to_string().contains("no .png file"), "{e}");
    let e = CameraNode::start(&files_config(&dir.path().join("gone"), 10.0, false), RunClock::wall()).err().unwrap();
    assert!(e.to_string().contains("gone"), "{e}");
}
