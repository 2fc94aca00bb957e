//! Atomic file writing: a temporary file in the destination directory, then a rename, so
//! that readers never see a half-written SVG.

use crate::PlotError;
use std::io::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `contents` to a temporary file next to `path`, then renames it
/// over `path`, so readers never see a partial file.
pub(crate) fn write_atomic(path: &Path, contents: &str) -> Result<(), PlotError> {
    let io_err = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file_name = path.file_name().ok_or_else(|| {
        io_err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "path has no file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp = dir.join(format!(
        ".{}.{}.{}.tmp",
        file_name.to_string_lossy(),
        std::process::id(),
        TMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(contents.as_bytes())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{read_and_remove, tmp_path};

    #[test]
    fn writes_replace_and_leave_no_temporary_file() {
        let path = tmp_path("atomic");
        write_atomic(&path, "one").unwrap();
        write_atomic(&path, "two").unwrap();
        assert_eq!(read_and_remove(&path), "two");
        let stem = path.file_name().unwrap().to_string_lossy().to_string();
        for e in std::fs::read_dir(path.parent().unwrap()).unwrap() {
            let n = e.unwrap().file_name().to_string_lossy().to_string();
            assert!(!(n.starts_with('.') && n.contains(&stem)), "temp left: {n}");
        }
    }

    #[test]
    fn unwritable_paths_are_io_errors() {
        let path = tmp_path("no-such-dir").join("x.svg");
        match write_atomic(&path, "x") {
            Err(PlotError::Io { path: p, .. }) => assert_eq!(p, path),
            other => panic!("unexpected {other:?}"),
        }
        assert!(matches!(
            write_atomic(Path::new("/"), "x"),
            Err(PlotError::Io { .. })
        ));
    }
}
