//! Reading input files with a size bound, so that `/dev/zero`, a FIFO that never ends or a
//! mistaken multi-gigabyte file fails fast with a message instead of exhausting memory.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// Largest URDF file read (the largest real arm descriptions are a few hundred kB).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Reads the UTF-8 text file at `path`, refusing one of more than `limit` bytes without
/// reading past `limit + 1` bytes: a [`ErrorKind::FileTooLarge`] error for a file that is too
/// long, [`ErrorKind::InvalidData`] for one that is not UTF-8, each saying so.
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(Error::new(
            ErrorKind::FileTooLarge,
            format!(
                "it is larger than the {} MiB ctopp reads (is it the right file? a device such as /dev/zero never ends)",
                limit >> 20
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::new(
            ErrorKind::InvalidData,
            format!(
                "it is not UTF-8 text (byte {} is not valid): is it the right file?",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}
