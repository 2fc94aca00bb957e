//! Files on disk: the one atomic writer (temporary file + rename), the output-directory claim
//! and the names of the files a run writes.

use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The run's result document inside an output directory.
pub const RESULT: &str = "result.json";
/// The mergeable sums of an ensemble run (or shard) inside an output directory.
pub const PARTIAL: &str = "partial.json";
/// The checkpoint of an unfinished ensemble run inside an output directory.
pub const CHECKPOINT: &str = "checkpoint.json";
/// The base profile's CSV table.
pub const BASE_CSV: &str = "base.csv";
/// The single-grain load histogram's CSV table.
pub const FORCE_HISTOGRAM_CSV: &str = "force_histogram.csv";
/// The coarse-grained stress field's CSV table.
pub const FIELD_CSV: &str = "field.csv";
/// The sweep table as JSON.
pub const SWEEP_JSON: &str = "sweep.json";
/// The sweep table as CSV.
pub const SWEEP_CSV: &str = "sweep.csv";
/// The sweep's error-against-time plot.
pub const SWEEP_SVG: &str = "sweep.svg";

/// The CSV table of the profile at `layer`: `profile_NNNNNN.csv`.
pub fn profile_csv_name(layer: usize) -> String {
    format!("profile_{layer:06}.csv")
}

/// Errors while writing files.
#[derive(Debug, Error)]
pub enum WriteError {
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The output directory exists and is not ours to clobber.
    #[error("output directory {0} already holds a result.json; pass --overwrite to replace it or choose another --out")]
    Exists(PathBuf),
    /// A document could not be turned into JSON.
    #[error("cannot serialise the document: {0}")]
    Json(#[from] serde_json::Error),
    /// The same as [`WriteError::Exists`], for `merge` (whose `--out` is always given).
    #[error("output directory {0} already holds a result.json; pass --overwrite to replace it")]
    ExistsMerge(PathBuf),
}

/// May results be written into `dir`? Not when it already holds a result.json and `overwrite`
/// is off ([`WriteError::Exists`]).
pub fn claim_output_dir(dir: &Path, overwrite: bool) -> Result<(), WriteError> {
    if dir.join(RESULT).exists() && !overwrite {
        return Err(WriteError::Exists(dir.to_path_buf()));
    }
    Ok(())
}

/// Create `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<(), WriteError> {
    std::fs::create_dir_all(dir).map_err(|e| WriteError::Io {
        path: dir.to_path_buf(),
        source: e,
    })
}

/// Write `bytes` to `path` atomically: a temporary file in the same directory, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let tmp = write_temp(path, bytes)?;
    commit(&tmp, path)
}

/// Write `bytes` to a temporary file beside `path` (synced to disk); [`commit`] renames it.
pub fn write_temp(path: &Path, bytes: &[u8]) -> Result<PathBuf, WriteError> {
    let io = |e| WriteError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
    let mut f = std::fs::File::create(&tmp).map_err(io)?;
    f.write_all(bytes).map_err(io)?;
    f.sync_all().map_err(io)?;
    Ok(tmp)
}

/// Move a temporary file written by [`write_temp`] into place (atomic on one file system).
pub fn commit(tmp: &Path, path: &Path) -> Result<(), WriteError> {
    std::fs::rename(tmp, path).map_err(|e| WriteError::Io {
        path: path.to_path_buf(),
        source: e,
    })
}
