//! Files on disk: the names of the files a run writes, the one atomic file writer (a temporary
//! file, then a rename) and, in [`claim`], the exclusive claim on an output directory and the
//! staged, all-or-nothing replacement of its contents. Every file operation goes through this module and
//! first calls [`fault::op`], the test suite's fault-injection hook.

pub mod claim;
pub mod fault;

pub use claim::{Intent, OutputClaim, Staging};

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
/// The base profile's table as a NumPy array.
pub const BASE_NPY: &str = "base.npy";
/// The single-grain load histogram's table as a NumPy array.
pub const FORCE_HISTOGRAM_NPY: &str = "force_histogram.npy";
/// The coarse-grained stress field's table as a NumPy array.
pub const FIELD_NPY: &str = "field.npy";
/// The coarse-grained stress field as VTK XML ImageData (ParaView).
pub const FIELD_VTI: &str = "field.vti";
/// The continuum's predicted base profile as a NumPy array.
pub const THEORY_BASE_NPY: &str = "theory_base_profile.npy";
/// The point-response heat map's table (written with the pictures).
pub const RESPONSE_CSV: &str = "response_sigma_zz.csv";
/// The point-response heat map's table as a NumPy array (written with the pictures).
pub const RESPONSE_NPY: &str = "response_sigma_zz.npy";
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

/// The NumPy table of the profile at `layer`: `profile_NNNNNN.npy`.
pub fn profile_npy_name(layer: usize) -> String {
    format!("profile_{layer:06}.npy")
}

/// The NumPy table of Trollope's row forces at `layer`: `row_forces_NNNNNN.npy`.
pub fn row_forces_npy_name(layer: usize) -> String {
    format!("row_forces_{layer:06}.npy")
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
    /// The same as [`WriteError::Exists`], for `sweep`.
    #[error("output directory {0} already holds a sweep.json; pass --overwrite to replace it or choose another --out")]
    ExistsSweep(PathBuf),
    /// The output directory holds the checkpoint of an unfinished ensemble run.
    #[error("output directory {0} holds the checkpoint.json of an unfinished ensemble run: continue it with `forcelattice run --resume {0}`, or pass --overwrite to discard it")]
    Unfinished(PathBuf),
    /// Another process holds the output directory's lock.
    #[error("output directory {dir} is in use by another forcelattice process (pid {pid}, lock file {lock}); wait for it to finish or choose another --out. If no such process is running, remove {lock}")]
    Busy {
        /// The output directory.
        dir: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// The process recorded in the lock file.
        pid: u32,
    },
    /// The output directory holds something forcelattice did not write.
    #[error("output directory {dir} holds {entry}, which forcelattice did not write: results replace the directory as a whole, so choose a new or empty --out")]
    Foreign {
        /// The output directory.
        dir: PathBuf,
        /// The entry that is not a result file.
        entry: String,
    },
    /// A lock file that names no process (damaged, or written by hand).
    #[error("output directory {dir} has a lock file {lock} that names no process; if no forcelattice run is writing into {dir}, remove {lock}")]
    BadLock {
        /// The output directory.
        dir: PathBuf,
        /// The lock file.
        lock: PathBuf,
    },
    /// The path cannot be an output directory.
    #[error("{0} cannot be an output directory: it must name a directory below an existing or creatable parent")]
    BadDir(PathBuf),
}

/// The [`WriteError::Io`] of `path`.
pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Create `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<(), WriteError> {
    fault::op();
    std::fs::create_dir_all(dir).map_err(io_err(dir))
}

/// Write `bytes` to a new file `path` (created or truncated) and sync it: for files inside a
/// staging directory, which no reader sees until it is committed.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    fault::op();
    let mut f = std::fs::File::create(path).map_err(io_err(path))?;
    fault::op();
    f.write_all(bytes).map_err(io_err(path))?;
    fault::op();
    f.sync_all().map_err(io_err(path))
}

/// Write a new file `path` (created or truncated) through a buffer by `fill`, then sync it:
/// [`write_file`] for files too big to build in memory first (the `.npy` tables).
pub fn write_file_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    fault::op();
    let f = std::fs::File::create(path).map_err(io_err(path))?;
    fault::op();
    let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
    fill(&mut w)
        .and_then(|()| w.flush())
        .map_err(io_err(path))?;
    let f = w.into_inner().map_err(|e| io_err(path)(e.into_error()))?;
    fault::op();
    f.sync_all().map_err(io_err(path))
}

/// Write `bytes` to `path` atomically: a temporary file in the same directory, then a rename.
/// The temporary is removed when anything fails.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let tmp = write_temp(path, bytes)?;
    commit(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// The hidden temporary beside `path`: `.NAME.tmp.PID`.
pub fn temp_name(path: &Path) -> PathBuf {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    dir.join(format!(".{name}.tmp.{}", std::process::id()))
}

/// Write `bytes` to a temporary file beside `path` (synced to disk); [`commit`] renames it.
/// On failure (a full disk, say) the temporary is removed again.
pub fn write_temp(path: &Path, bytes: &[u8]) -> Result<PathBuf, WriteError> {
    let tmp = temp_name(path);
    match write_file(&tmp, bytes) {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(match e {
                WriteError::Io { source, .. } => WriteError::Io {
                    path: path.to_path_buf(),
                    source,
                },
                e => e,
            })
        }
    }
}

/// Move a temporary file written by [`write_temp`] into place (atomic on one file system).
pub fn commit(tmp: &Path, path: &Path) -> Result<(), WriteError> {
    rename(tmp, path)
}

/// Rename `from` to `to` (atomic on one file system; replaces a file `to`).
pub fn rename(from: &Path, to: &Path) -> Result<(), WriteError> {
    fault::op();
    std::fs::rename(from, to).map_err(io_err(to))
}

/// Remove the file `path`; a file already gone is not an error.
pub fn remove_file(path: &Path) -> Result<(), WriteError> {
    fault::op();
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_err(path)(e)),
        _ => Ok(()),
    }
}

/// Remove the directory `dir` and everything in it, one counted operation per entry; a
/// directory already gone is not an error.
pub fn remove_tree(dir: &Path) -> Result<(), WriteError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err(dir)(e)),
    };
    for e in entries {
        let e = e.map_err(io_err(dir))?;
        let p = e.path();
        if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            remove_tree(&p)?;
        } else {
            remove_file(&p)?;
        }
    }
    fault::op();
    match std::fs::remove_dir(dir) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_err(dir)(e)),
        _ => Ok(()),
    }
}

/// Flush the directory entry of `dir` to disk (after renames in it); best effort where the
/// platform cannot open a directory.
pub fn sync_dir(dir: &Path) -> Result<(), WriteError> {
    fault::op();
    if let Ok(f) = std::fs::File::open(dir) {
        let _ = f.sync_all();
    }
    Ok(())
}
