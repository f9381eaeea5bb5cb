//! The bench-test source: a directory of PNG images played as a camera, in file-name order
//! (`robotx sim --dump-frames` writes such a directory). Every PNG colour type is taken and
//! made RGB8: grey is copied to the three channels, alpha is dropped, palettes are expanded and
//! 16-bit samples keep their high byte (what PIL's `convert("RGB")` gives).
//!
//! A file that cannot be read, is not a PNG, is cut short, or is not the configured size is
//! counted by reason, logged and skipped: the frame is lost, as a real camera drops one.

use std::fs::File;
use std::io::{self, BufReader};
use std::path::{Path, PathBuf};

/// Why one file gave no frame.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// Opening or reading it failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: io::Error,
    },
    /// The PNG decoder refused it (not a PNG, corrupt, truncated).
    #[error("{path}: not a readable PNG: {reason}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's reason.
        reason: String,
    },
    /// It is not the camera's size.
    #[error("{path}: {got_w}x{got_h} px, the camera is {want_w}x{want_h}")]
    Size {
        /// The file.
        path: PathBuf,
        /// Its width, px.
        got_w: u32,
        /// Its height, px.
        got_h: u32,
        /// The configured width, px.
        want_w: u32,
        /// The configured height, px.
        want_h: u32,
    },
}

/// Files given and skipped, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FileCounts {
    /// Frames decoded.
    pub frames: u64,
    /// Files that could not be opened or read.
    pub unreadable: u64,
    /// Files the decoder refused.
    pub corrupt: u64,
    /// Files of another size.
    pub wrong_size: u64,
}

impl FileCounts {
    /// Files skipped, for any reason.
    pub fn skipped(&self) -> u64 {
        self.unreadable + self.corrupt + self.wrong_size
    }
}

/// Decodes the PNG `reader` into `out` as RGB8 (`width * height * 3` bytes), refusing any
/// other size (or an `out` too short for it) before a pixel is decoded. `scratch` holds the decoder's rows when they are not
/// RGB8 already.
pub fn decode_png_rgb8<R: io::Read>(
    reader: R,
    width: u32,
    height: u32,
    out: &mut [u8],
    scratch: &mut Vec<u8>,
) -> Result<(), PngRefusal> {
    let mut dec = png::Decoder::new(reader);
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    // The frame and one decoded copy, with room for the decoder's rows; a huge header is
    // refused by the size check below first.
    dec.set_limits(png::Limits { bytes: (width as usize * height as usize * 8).max(1 << 20) });
    let mut r = match dec.read_info() {
        Ok(r) => r,
        Err(png::DecodingError::LimitsExceeded) => return Err(PngRefusal::Size(0, 0)),
        Err(e) => return Err(PngRefusal::Decode(e)),
    };
    let (w, h) = (r.info().width, r.info().height);
    if (w, h) != (width, height) {
        return Err(PngRefusal::Size(w, h));
    }
    let n = width as usize * height as usize;
    let Some(out) = out.get_mut(..n * 3) else { return Err(PngRefusal::Size(w, h)) };
    let (colour, _) = r.output_color_type();
    if colour == png::ColorType::Rgb {
        r.next_frame(out).map_err(PngRefusal::Decode)?;
        return Ok(());
    }
    scratch.resize(r.output_buffer_size(), 0);
    let info = r.next_frame(scratch).map_err(PngRefusal::Decode)?;
    let src = &scratch[..info.buffer_size()];
    match colour {
        png::ColorType::Rgba => {
            for (d, s) in out.chunks_exact_mut(3).zip(src.chunks_exact(4)) {
                d.copy_from_slice(&s[..3]);
            }
        }
        png::ColorType::Grayscale => {
            for (d, &g) in out.chunks_exact_mut(3).zip(src) {
                d.copy_from_slice(&[g, g, g]);
            }
        }
        png::ColorType::GrayscaleAlpha => {
            for (d, s) in out.chunks_exact_mut(3).zip(src.chunks_exact(2)) {
                d.copy_from_slice(&[s[0], s[0], s[0]]);
            }
        }
        // EXPAND turns palettes into RGB(A): an indexed output would be a decoder change.
        c @ (png::ColorType::Rgb | png::ColorType::Indexed) => return Err(PngRefusal::Unsupported(c)),
    }
    Ok(())
}

/// Why [`decode_png_rgb8`] gave no frame.
#[derive(Debug)]
pub enum PngRefusal {
    /// The decoder's error.
    Decode(png::DecodingError),
    /// The image is this size (0x0: too large to consider).
    Size(u32, u32),
    /// The decoder's output is of this colour type.
    Unsupported(png::ColorType),
}

/// A directory of PNG files played as frames.
pub struct FileSequence {
    files: Vec<PathBuf>,
    next: usize,
    width: u32,
    height: u32,
    looping: bool,
    scratch: Vec<u8>,
    counts: FileCounts,
}

impl FileSequence {
    /// The `*.png` files of `dir` (not its subdirectories), sorted by name; `looping` starts
    /// again after the last. A directory that cannot be read or holds no PNG is an error.
    pub fn open(dir: &Path, width: u32, height: u32, looping: bool) -> Result<Self, io::Error> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", dir.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && p.extension().is_some_and(|x| x.eq_ignore_ascii_case("png")))
            .collect();
        if files.is_empty() {
            return Err(io::Error::new(io::ErrorKind::NotFound, format!("{}: no .png file in it", dir.display())));
        }
        files.sort();
        Ok(Self { files, next: 0, width, height, looping, scratch: Vec::new(), counts: FileCounts::default() })
    }

    /// The files, in the order they play.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// What was given and skipped so far.
    pub fn counts(&self) -> FileCounts {
        self.counts
    }

    /// True when the last file has been given and the sequence does not loop.
    pub fn finished(&self) -> bool {
        !self.looping && self.next >= self.files.len()
    }

    /// Decodes the next file into `out` (`width * height * 3` bytes) and returns its index in
    /// the sequence (loops continue the count); `None` once finished. A file that gives no
    /// frame is counted and returned as the error; the next call goes on with the next file.
    pub fn next_into(&mut self, out: &mut [u8]) -> Option<Result<u64, FileError>> {
        if self.finished() {
            return None;
        }
        let index = self.next as u64;
        let path = self.files[self.next % self.files.len()].clone();
        self.next += 1;
        let r = File::open(&path).map_err(|source| FileError::Io { path: path.clone(), source }).and_then(|f| {
            decode_png_rgb8(BufReader::new(f), self.width, self.height, out, &mut self.scratch).map_err(|e| match e {
                // A read that ends early is a file cut short: corrupt, like a bad chunk.
                PngRefusal::Decode(e) => FileError::Decode { path: path.clone(), reason: e.to_string() },
                PngRefusal::Unsupported(c) => {
                    FileError::Decode { path: path.clone(), reason: format!("decoded as {c:?}") }
                }
                PngRefusal::Size(got_w, got_h) => {
                    FileError::Size { path: path.clone(), got_w, got_h, want_w: self.width, want_h: self.height }
                }
            })
        });
        match &r {
            Ok(()) => self.counts.frames += 1,
            Err(FileError::Io { .. }) => self.counts.unreadable += 1,
            Err(FileError::Decode { .. }) => self.counts.corrupt += 1,
            Err(FileError::Size { .. }) => self.counts.wrong_size += 1,
        }
        Some(r.map(|()| index))
    }
}
