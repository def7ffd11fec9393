//! Reading input files with a size bound, so that `/dev/zero`, a FIFO that never ends or a
//! mistaken multi-gigabyte file fails fast with a message instead of exhausting memory.

use std::fmt;
use std::io::Read;
use std::path::Path;

/// Largest URDF file read (the largest real arm descriptions are a few hundred kB).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Why a bounded read failed.
#[derive(Debug)]
pub enum ReadError {
    /// Opening or reading failed.
    Io(std::io::Error),
    /// The file holds more than `limit` bytes.
    TooLarge { limit: u64 },
    /// The bytes are not UTF-8 text; `at` is the offset of the first bad byte.
    NotText { at: usize },
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "{e}"),
            ReadError::TooLarge { limit } => write!(
                f,
                "it is larger than the {} MiB ctopp reads (is it the right file? a device such as /dev/zero never ends)",
                limit >> 20
            ),
            ReadError::NotText { at } => write!(
                f,
                "it is not UTF-8 text (byte {at} is not valid): is it the right file?"
            ),
        }
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadError::Io(e) => Some(e),
            _ => None,
        }
    }
}

/// Reads the UTF-8 text file at `path`, refusing one of more than `limit` bytes without
/// reading past `limit + 1` bytes.
pub fn read_text(path: &Path, limit: u64) -> Result<String, ReadError> {
    let file = std::fs::File::open(path).map_err(ReadError::Io)?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge { limit });
    }
    String::from_utf8(bytes).map_err(|e| ReadError::NotText {
        at: e.utf8_error().valid_up_to(),
    })
}
