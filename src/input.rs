//! Input files read with a size cap: scenarios, checkpoint.json and partial.json are read by
//! [`read_capped`], never by an unbounded read (`validate /dev/zero` must end). Imports nothing
//! of the crate, so every layer may use it.

use thiserror::Error;

/// Largest scenario file read (a scenario is a few hundred bytes; a hand-made one with a long
/// list of profiles a few kilobytes).
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;
/// Largest checkpoint.json or partial.json read (exact sums of every recorded site: ~ 500 bytes
/// per site, so this allows about 2·10⁶ recorded sites).
pub const MAX_PARTIAL_BYTES: u64 = 1 << 30;

/// Why an input file was not read.
#[derive(Debug, Error)]
pub enum InputError {
    /// The file is larger than its cap (or not a regular file that ends within it).
    #[error("cannot read {path}: {reason} (input files are read up to {cap})")]
    TooLarge {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
        /// The cap, human readable.
        cap: String,
    },
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// Read a text file of at most `cap` bytes, refusing anything larger, and anything that is not
/// a regular file ending within the cap (`/dev/zero`, a FIFO that never closes is still read
/// only up to the cap): a clean error naming the cap, never an unbounded read.
pub fn read_capped(path: &std::path::Path, cap: u64) -> Result<String, InputError> {
    use std::io::Read;
    let name = || path.display().to_string();
    let too_large = |reason: String| InputError::TooLarge {
        path: name(),
        reason,
        cap: bytes(cap as f64),
    };
    let read_err = |source| InputError::Read {
        path: name(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_err)?;
    let meta = file.metadata().map_err(read_err)?;
    if meta.is_dir() {
        return Err(read_err(std::io::Error::other("it is a directory")));
    }
    if meta.is_file() && meta.len() > cap {
        return Err(too_large(format!("the file has {} bytes", meta.len())));
    }
    let mut buf = Vec::new();
    file.take(cap.saturating_add(1))
        .read_to_end(&mut buf)
        .map_err(read_err)?;
    if buf.len() as u64 > cap {
        return Err(too_large("it holds more than the cap".to_string()));
    }
    String::from_utf8(buf).map_err(|e| {
        read_err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text ({e})"),
        ))
    })
}

/// Human-readable byte count.
pub fn bytes(b: f64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = b;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.1} {}", UNITS[u])
}

#[cfg(test)]
mod tests {
    use super::bytes;

    #[test]
    fn sizes_read_as_people_write_them() {
        assert_eq!(bytes((16u64 << 20) as f64), "16.0 MiB");
        assert_eq!(bytes((1u64 << 30) as f64), "1.0 GiB");
        assert_eq!(bytes(9.0), "9.0 B");
    }
}
