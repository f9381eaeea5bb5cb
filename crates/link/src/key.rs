//! The pre-shared key: a file of hex digits (at least 32 bytes of key), readable by its owner
//! only, as ssh insists for private keys. `robotx-gs` and the boat read the same file.

use std::path::{Path, PathBuf};

/// Bytes of key at least.
pub const MIN_KEY: usize = 32;

/// Why a key file was refused.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    /// It could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Group or others may read it.
    #[error("{path}: readable by others (mode {mode:o}); `chmod 600` it")]
    Permissions {
        /// The file.
        path: PathBuf,
        /// Its permission bits.
        mode: u32,
    },
    /// Not hex, or an odd number of digits.
    #[error("{path}: not a hex key ({reason})")]
    NotHex {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Too short.
    #[error("{path}: {got} bytes of key, at least {MIN_KEY} wanted (`openssl rand -hex 32`)")]
    Short {
        /// The file.
        path: PathBuf,
        /// Bytes found.
        got: usize,
    },
}

/// A pre-shared key and its id (the id says which key signed a command, so keys can be rolled).
#[derive(Clone, PartialEq, Eq)]
pub struct Key {
    /// The id carried in each command.
    pub id: u32,
    bytes: Vec<u8>,
}

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Key {{ id: {}, {} bytes }}", self.id, self.bytes.len())
    }
}

/// Hex digits (whitespace ignored) to bytes.
pub fn parse_hex(text: &str) -> Result<Vec<u8>, String> {
    let digits: Vec<u8> = text.bytes().filter(|b| !b.is_ascii_whitespace()).collect();
    if !digits.len().is_multiple_of(2) {
        return Err(format!("{} hex digits, an odd number", digits.len()));
    }
    let val = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    digits
        .chunks_exact(2)
        .enumerate()
        .map(|(i, p)| match (val(p[0]), val(p[1])) {
            (Some(h), Some(l)) => Ok(h << 4 | l),
            _ => Err(format!("a non-hex character near digit {}", 2 * i + 1)),
        })
        .collect()
}

impl Key {
    /// A key from bytes (at least [`MIN_KEY`]).
    pub fn new(id: u32, bytes: &[u8]) -> Option<Self> {
        (bytes.len() >= MIN_KEY).then(|| Self { id, bytes: bytes.to_vec() })
    }

    /// Reads the key file at `path` (owner-only permissions, hex).
    pub fn from_file(id: u32, path: &Path) -> Result<Self, KeyError> {
        let p = || path.to_path_buf();
        let meta = std::fs::metadata(path).map_err(|source| KeyError::Io { path: p(), source })?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = meta.permissions().mode() & 0o777;
            if mode & 0o077 != 0 {
                return Err(KeyError::Permissions { path: p(), mode });
            }
        }
        let _ = meta;
        let text = std::fs::read_to_string(path).map_err(|source| KeyError::Io { path: p(), source })?;
        let bytes = parse_hex(&text).map_err(|reason| KeyError::NotHex { path: p(), reason })?;
        Key::new(id, &bytes).ok_or(KeyError::Short { path: p(), got: bytes.len() })
    }

    /// The key's bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }
}
