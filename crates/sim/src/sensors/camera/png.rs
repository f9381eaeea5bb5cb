//! PNG files of the camera's frames (8-bit RGB), through the `png` crate, at the setting that
//! keeps saving every frame of a run cheap: fdeflate's fast deflate (`Compression::Fast`) after
//! the Sub filter on every row. A noisy 1280x720 frame packs to 0.53 of its raw size in 10 ms;
//! adaptive filtering gains 2 % for twice the time, and zlib's level 6 nothing for 60 times it
//! (the crate README has the figures).

use super::CameraError;
use std::path::Path;

/// Writes `rgb` (`width * height * 3` bytes, row-major) as a PNG file.
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), CameraError> {
    let bytes = encode_png(width, height, rgb)?;
    std::fs::write(path, bytes).map_err(|source| CameraError::Io { path: path.display().to_string(), source })
}

/// Encodes `rgb` (`width * height * 3` bytes, row-major) as a PNG.
pub fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, CameraError> {
    let (w, h) = (width as usize, height as usize);
    if w == 0 || h == 0 || w.checked_mul(h).and_then(|n| n.checked_mul(3)) != Some(rgb.len()) {
        return Err(CameraError::Size { width, height, len: rgb.len() });
    }
    let mut out = Vec::with_capacity(rgb.len() / 2);
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::FilterType::Sub);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pixels of a PNG, decoded by the same crate.
    fn decode(png: &[u8]) -> (u32, u32, Vec<u8>) {
        let mut reader = png::Decoder::new(png).read_info().unwrap();
        let mut px = vec![0u8; reader.output_buffer_size()];
        let info = reader.next_frame(&mut px).unwrap();
        assert_eq!((info.color_type, info.bit_depth), (png::ColorType::Rgb, png::BitDepth::Eight));
        px.truncate(info.buffer_size());
        (info.width, info.height, px)
    }

    #[test]
    fn png_round_trips_flat_noisy_and_gradient_images() {
        let (w, h) = (97u32, 61u32);
        let mut rng = crate::sensors::noise::FastRng::new(3);
        let mut img = vec![0u8; (w * h * 3) as usize];
        for (i, p) in img.iter_mut().enumerate() {
            let (x, y) = ((i / 3) % w as usize, (i / 3) / w as usize);
            *p = match y / 20 {
                0 => 200,                                 // flat: long runs
                1 => (x * 2 + i % 3 * 40) as u8,          // gradient: pixel repeats after Sub
                _ => (rng.next_u64() >> 56) as u8 | 0x10, // noise: literals
            };
        }
        let png = encode_png(w, h, &img).unwrap();
        let (dw, dh, px) = decode(&png);
        assert_eq!((dw, dh), (w, h));
        assert!(px == img, "pixels differ after a round trip");
        // The flat and gradient thirds compress; the noisy third cannot.
        assert!(png.len() < img.len() * 3 / 4, "{} bytes for {} raw", png.len(), img.len());
    }

    #[test]
    fn a_buffer_of_the_wrong_size_is_refused() {
        let img = vec![0u8; 4 * 3 * 3];
        assert!(matches!(encode_png(4, 3, &img[1..]), Err(CameraError::Size { .. })));
        assert!(matches!(encode_png(0, 3, &[]), Err(CameraError::Size { .. })));
        assert!(matches!(encode_png(u32::MAX, u32::MAX, &img), Err(CameraError::Size { .. })));
    }

    #[test]
    fn write_png_writes_a_file_and_names_one_it_cannot_write() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame.png");
        let img: Vec<u8> = (0..8 * 5 * 3).map(|i| (i * 7) as u8).collect();
        write_png(&path, 8, 5, &img).unwrap();
        assert_eq!(decode(&std::fs::read(&path).unwrap()).2, img);
        let missing = dir.path().join("no/such/dir/frame.png");
        let err = write_png(&missing, 8, 5, &img).unwrap_err();
        assert!(matches!(&err, CameraError::Io { path, .. } if path.ends_with("frame.png")), "{err}");
    }
}
