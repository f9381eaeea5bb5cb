//! Pixel conversions from what a V4L2 camera delivers to the bus's RGB8 (row-major, no padding).
//!
//! YUYV (YUV 4:2:2, `Y0 U Y1 V` per two pixels) is what nearly every UVC camera offers
//! uncompressed. It is converted with BT.601 limited-range integer arithmetic, the ITU-R
//! coefficients scaled by 256 (as libv4lconvert and Microsoft's YUV documentation do):
//!
//! `C = Y - 16, D = U - 128, E = V - 128`
//! `R = (298 C + 409 E + 128) >> 8`
//! `G = (298 C - 100 D - 208 E + 128) >> 8`
//! `B = (298 C + 516 D + 128) >> 8`, each clamped to 0..=255.

/// The V4L2 pixel formats this driver takes, in the order it asks for them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceFormat {
    /// `RGB3`: 8-bit R, G, B; copied row by row.
    Rgb3,
    /// `YUYV`: YUV 4:2:2.
    Yuyv,
    /// `GREY`: 8-bit luminance, written to all three channels.
    Grey,
}

impl SourceFormat {
    /// Every format taken, preferred first (no conversion, then the common one).
    pub const ALL: [SourceFormat; 3] = [SourceFormat::Rgb3, SourceFormat::Yuyv, SourceFormat::Grey];

    /// Its V4L2 four-character code.
    pub fn fourcc(self) -> [u8; 4] {
        match self {
            SourceFormat::Rgb3 => *b"RGB3",
            SourceFormat::Yuyv => *b"YUYV",
            SourceFormat::Grey => *b"GREY",
        }
    }

    /// The format for a four-character code, if taken.
    pub fn from_fourcc(code: [u8; 4]) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.fourcc() == code)
    }

    /// Bytes per pixel in the device's buffer.
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            SourceFormat::Rgb3 => 3,
            SourceFormat::Yuyv => 2,
            SourceFormat::Grey => 1,
        }
    }
}

/// Why a device buffer could not be converted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ConvertError {
    /// The buffer is shorter than `stride * (height - 1) + row bytes`.
    #[error("a {got}-byte buffer is short of the {need} bytes a {width}x{height} frame needs")]
    Short {
        /// Bytes needed.
        need: usize,
        /// Bytes in the buffer.
        got: usize,
        /// Frame width, px.
        width: usize,
        /// Frame height, px.
        height: usize,
    },
    /// The stride is less than a row, or YUYV's width is odd.
    #[error("stride {stride} cannot hold a row of {width} px")]
    Layout {
        /// Bytes per row in the buffer.
        stride: usize,
        /// Width, px.
        width: usize,
    },
}

#[inline]
fn clamp8(v: i32) -> u8 {
    v.clamp(0, 255) as u8
}

/// One YUV sample to RGB (BT.601, limited range).
#[inline]
pub fn yuv_to_rgb(y: u8, u: u8, v: u8) -> [u8; 3] {
    let c = 298 * (i32::from(y) - 16);
    let d = i32::from(u) - 128;
    let e = i32::from(v) - 128;
    [clamp8((c + 409 * e + 128) >> 8), clamp8((c - 100 * d - 208 * e + 128) >> 8), clamp8((c + 516 * d + 128) >> 8)]
}

/// Converts a device buffer of `format` (`stride` bytes per row) to RGB8 in `out`
/// (`width * height * 3` bytes).
pub fn to_rgb8(
    format: SourceFormat,
    src: &[u8],
    stride: usize,
    width: usize,
    height: usize,
    out: &mut [u8],
) -> Result<(), ConvertError> {
    let row = width * format.bytes_per_pixel();
    if stride < row || (format == SourceFormat::Yuyv && !width.is_multiple_of(2)) {
        return Err(ConvertError::Layout { stride, width });
    }
    let need = if height == 0 { 0 } else { stride * (height - 1) + row };
    if src.len() < need || out.len() < width * height * 3 {
        return Err(ConvertError::Short { need, got: src.len(), width, height });
    }
    for (y, dst) in out.chunks_exact_mut(width * 3).take(height).enumerate() {
        let s = &src[y * stride..y * stride + row];
        match format {
            SourceFormat::Rgb3 => dst.copy_from_slice(s),
            SourceFormat::Grey => {
                for (d, &g) in dst.chunks_exact_mut(3).zip(s) {
                    d.copy_from_slice(&[g, g, g]);
                }
            }
            SourceFormat::Yuyv => {
                for (d, q) in dst.chunks_exact_mut(6).zip(s.chunks_exact(4)) {
                    let (y0, u, y1, v) = (q[0], q[1], q[2], q[3]);
                    d[..3].copy_from_slice(&yuv_to_rgb(y0, u, v));
                    d[3..].copy_from_slice(&yuv_to_rgb(y1, u, v));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// BT.601 limited range in floating point, from the standard's coefficients.
    fn reference(y: u8, u: u8, v: u8) -> [f64; 3] {
        let (y, u, v) = ((f64::from(y) - 16.0) * 255.0 / 219.0, f64::from(u) - 128.0, f64::from(v) - 128.0);
        let k = 255.0 / 224.0;
        [y + 1.402 * k * v, y - 0.344_136 * k * u - 0.714_136 * k * v, y + 1.772 * k * u]
    }

    #[test]
    fn the_integer_conversion_is_within_one_level_of_bt601_everywhere() {
        let mut worst = 0.0f64;
        for y in (0..=255u8).step_by(3) {
            for u in (0..=255u8).step_by(5) {
                for v in (0..=255u8).step_by(5) {
                    let got = yuv_to_rgb(y, u, v);
                    let want = reference(y, u, v);
                    for c in 0..3 {
                        let d = (f64::from(got[c]) - want[c].clamp(0.0, 255.0)).abs();
                        worst = worst.max(d);
                    }
                }
            }
        }
        assert!(worst <= 1.0, "worst {worst} levels");
        assert_eq!(yuv_to_rgb(235, 128, 128), [255, 255, 255]);
        assert_eq!(yuv_to_rgb(16, 128, 128), [0, 0, 0]);
        // BT.601's limited-range red, green and blue.
        assert_eq!(yuv_to_rgb(81, 90, 240), [255, 0, 0]);
        assert_eq!(yuv_to_rgb(145, 54, 34), [0, 255, 1]);
        assert_eq!(yuv_to_rgb(41, 240, 110), [0, 0, 255]);
    }

    #[test]
    fn rows_are_taken_at_the_stride_and_padding_is_skipped() {
        // 4x2 YUYV with 4 bytes of padding a row; grey and RGB3 the same way.
        let (w, h, stride) = (4usize, 2usize, 12usize);
        let mut src = vec![0xAAu8; stride * h];
        for r in 0..h {
            src[r * stride..r * stride + 8].copy_from_slice(&[235, 128, 16, 128, 81, 90, 81, 240]);
        }
        let mut out = vec![0u8; w * h * 3];
        to_rgb8(SourceFormat::Yuyv, &src, stride, w, h, &mut out).unwrap();
        for r in 0..h {
            let row = &out[r * 12..r * 12 + 12];
            assert_eq!(&row[..6], &[255, 255, 255, 0, 0, 0]);
            assert_eq!(&row[6..], &[yuv_to_rgb(81, 90, 240), yuv_to_rgb(81, 90, 240)].concat()[..]);
        }
        let grey: Vec<u8> = (0..(w + 2) * h).map(|i| i as u8).collect();
        to_rgb8(SourceFormat::Grey, &grey, w + 2, w, h, &mut out).unwrap();
        assert_eq!(&out[12..15], &[6, 6, 6]);
        let rgb: Vec<u8> = (0..w * 3 * h).map(|i| i as u8).collect();
        to_rgb8(SourceFormat::Rgb3, &rgb, w * 3, w, h, &mut out).unwrap();
        assert_eq!(out, rgb);
    }

    #[test]
    fn short_buffers_and_bad_strides_are_refused() {
        let mut out = vec![0u8; 4 * 2 * 3];
        let e = to_rgb8(SourceFormat::Yuyv, &[0; 15], 8, 4, 2, &mut out).unwrap_err();
        assert_eq!(e, ConvertError::Short { need: 16, got: 15, width: 4, height: 2 });
        assert!(matches!(to_rgb8(SourceFormat::Yuyv, &[0; 64], 6, 4, 2, &mut out), Err(ConvertError::Layout { .. })));
        assert!(matches!(to_rgb8(SourceFormat::Yuyv, &[0; 64], 8, 3, 2, &mut out), Err(ConvertError::Layout { .. })));
        assert_eq!(SourceFormat::from_fourcc(*b"YUYV"), Some(SourceFormat::Yuyv));
        assert_eq!(SourceFormat::from_fourcc(*b"MJPG"), None);
    }
}
