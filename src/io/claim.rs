//! The exclusive claim on an output directory and the staged replacement of its contents.
//!
//! **Lock.** A run into `PARENT/NAME` first creates the lock file `PARENT/.NAME.lock` holding its
//! process id. The file is made complete beside the lock (`.NAME.lock.PID.tmp`) and hard-linked
//! into place, which fails when the lock exists: of two processes exactly one wins, and a lock is
//! never seen half-written. The loser fails with [`WriteError::Busy`]. A lock whose process is
//! gone (Linux: no `/proc/PID`, or a zombie) is stale: it is renamed aside, checked to be the
//! same stale lock, and taken over. Where liveness cannot be told, the message says how to remove
//! the lock by hand. The lock is removed when the [`OutputClaim`] is dropped.
//!
//! **Staging.** Results are written into `PARENT/.NAME.new.PID` ([`Staging`]) and moved into
//! place by [`Staging::commit`]: on Linux `renameat2(RENAME_EXCHANGE)` swaps the staged directory
//! and the old one in one atomic step (the old set then sits at the staging name and is removed);
//! where the file system cannot exchange, the old directory is renamed to `.NAME.old.PID`, the new
//! one renamed in, and the old one removed. In that fallback's window (between two renames) NAME
//! is missing and the complete old set is `.NAME.old.PID`; the next claim of NAME restores it.
//! So `PARENT/NAME/result.json`, when present, always belongs to one complete set, and a kill at
//! any instant leaves the complete old set or the complete new set.
//!
//! **Recovery.** Holding the lock, a claim removes what dead runs left: `.NAME.new.*` staging
//! directories, `.NAME.old.*` (or restores it when NAME is missing), stale `.NAME.lock.*`
//! temporaries and the hidden `.FILE.tmp.PID` files inside NAME.

use super::{fault, io_err, remove_file, remove_tree, rename, sync_dir, WriteError};
use super::{CHECKPOINT, RESULT, SWEEP_JSON};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a claim is for: which existing contents it may replace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Intent {
    /// `run`: replace existing results only with `overwrite`.
    Run {
        /// `--overwrite`.
        overwrite: bool,
    },
    /// `merge`: replace existing results only with `overwrite`.
    Merge {
        /// `--overwrite`.
        overwrite: bool,
    },
    /// `sweep`: replace existing results only with `overwrite`.
    Sweep {
        /// `--overwrite`.
        overwrite: bool,
    },
    /// `run --resume`: the directory holds the checkpoint being continued; replace it.
    Resume,
}

/// The exclusive claim on an output directory, held while a run computes and writes.
#[derive(Debug)]
pub struct OutputClaim {
    /// The directory as the caller named it (for messages and returned paths).
    dir: PathBuf,
    /// Its absolute location: `parent/name`.
    full: PathBuf,
    parent: PathBuf,
    name: String,
    lock: PathBuf,
}

/// A staging directory beside the claimed one; removed on drop unless committed.
#[derive(Debug)]
pub struct Staging<'a> {
    claim: &'a OutputClaim,
    path: PathBuf,
    committed: bool,
}

/// Is process `pid` alive? `None` where it cannot be told.
fn alive(pid: u32) -> Option<bool> {
    if !Path::new("/proc/self").exists() {
        return None;
    }
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // the state follows the command name in parentheses; Z (zombie) and X (dead) are gone
        Ok(stat) => Some(
            !stat
                .rsplit_once(')')
                .map(|(_, rest)| matches!(rest.trim_start().chars().next(), Some('Z' | 'X')))
                .unwrap_or(false),
        ),
        Err(_) => Some(false),
    }
}

/// The pid in a lock file (`None`: unreadable or not a pid).
fn lock_pid(lock: &Path) -> Option<u32> {
    std::fs::read_to_string(lock).ok()?.trim().parse().ok()
}

/// The pid in a name `PREFIX<pid>...` (digits up to the next non-digit).
fn pid_after(name: &str, prefix: &str) -> Option<u32> {
    let rest = name.strip_prefix(prefix)?;
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    digits.parse().ok()
}

/// Is `name` a file a run writes into its output directory (a result set or a checkpoint)?
fn is_result_file(name: &str) -> bool {
    !name.starts_with('.')
        && [".json", ".csv", ".svg", ".npy", ".vti"]
            .iter()
            .any(|ext| name.len() > ext.len() && name.ends_with(ext))
}

/// Is `dir` a sweep's grid-point directory: not hidden, holding only plain result files (and
/// the hidden temporaries of a crash)?
fn is_point_dir(dir: &Path) -> bool {
    let hidden = dir
        .file_name()
        .is_none_or(|n| n.to_string_lossy().starts_with('.'));
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    !hidden
        && entries.flatten().all(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            e.file_type().map(|t| t.is_file()).unwrap_or(false)
                && (is_result_file(&name) || is_temp_file(&name))
        })
}

/// Is `name` a hidden temporary of [`super::write_temp`] (`.FILE.tmp.PID`)?
fn is_temp_file(name: &str) -> bool {
    name.starts_with('.')
        && pid_after(name.rsplit_once(".tmp.").map_or("", |(_, p)| p), "").is_some()
}

impl OutputClaim {
    /// Claim `dir` for `intent`: take its lock, clear what dead runs left, and check that its
    /// present contents may be replaced.
    pub fn acquire(dir: &Path, intent: Intent) -> Result<OutputClaim, WriteError> {
        let bad = || WriteError::BadDir(dir.to_path_buf());
        let full = if dir.exists() {
            std::fs::canonicalize(dir).map_err(io_err(dir))?
        } else {
            let name = dir.file_name().ok_or_else(bad)?;
            let parent = match dir.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            if !parent.exists() {
                super::create_dir(parent)?;
            }
            std::fs::canonicalize(parent)
                .map_err(io_err(parent))?
                .join(name)
        };
        if full.exists() && !full.is_dir() {
            return Err(WriteError::Foreign {
                dir: dir.to_path_buf(),
                entry: "a file of that name (not a directory)".into(),
            });
        }
        let parent = full.parent().ok_or_else(bad)?.to_path_buf();
        let name = full
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(bad)?
            .to_string();
        let lock = parent.join(format!(".{name}.lock"));
        let claim = OutputClaim {
            dir: dir.to_path_buf(),
            full,
            parent,
            name,
            lock,
        };
        claim.take_lock()?;
        // from here on, dropping `claim` removes the lock
        claim.recover()?;
        claim.check_contents(intent)?;
        Ok(claim)
    }

    /// The claimed directory, as the caller named it.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The lock file.
    pub fn lock_path(&self) -> &Path {
        &self.lock
    }

    fn take_lock(&self) -> Result<(), WriteError> {
        let me = std::process::id();
        let tmp = self.parent.join(format!(".{}.lock.{me}.tmp", self.name));
        super::write_file(&tmp, format!("{me}\n").as_bytes()).inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })?;
        let result = self.link_lock(&tmp, me);
        let _ = remove_file(&tmp);
        result
    }

    fn link_lock(&self, tmp: &Path, me: u32) -> Result<(), WriteError> {
        for _ in 0..4 {
            fault::op();
            match std::fs::hard_link(tmp, &self.lock) {
                Ok(()) => return Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(_) => {
                    // no hard links here: create the lock exclusively and fill it
                    fault::op();
                    match std::fs::OpenOptions::new()
                        .write(true)
                        .create_new(true)
                        .open(&self.lock)
                    {
                        Ok(mut f) => {
                            fault::op();
                            f.write_all(format!("{me}\n").as_bytes())
                                .map_err(io_err(&self.lock))?;
                            return Ok(());
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                        Err(e) => return Err(io_err(&self.lock)(e)),
                    }
                }
            }
            // the lock exists: alive, or stale?
            let Some(pid) = lock_pid(&self.lock) else {
                // being removed or (without hard links) being written just now: look again
                std::thread::sleep(std::time::Duration::from_millis(20));
                if self.lock.exists() && lock_pid(&self.lock).is_none() {
                    return Err(WriteError::BadLock {
                        dir: self.dir.clone(),
                        lock: self.lock.clone(),
                    });
                }
                continue;
            };
            if pid == me || alive(pid) != Some(false) {
                return Err(self.busy(pid));
            }
            // stale: move it aside under a name of our own, and make sure it is the stale one
            let reap = self.parent.join(format!(".{}.lock.{me}.reap", self.name));
            if rename(&self.lock, &reap).is_err() {
                continue; // someone else moved it first
            }
            if lock_pid(&reap) == Some(pid) {
                let _ = remove_file(&reap);
                continue;
            }
            // we moved a fresh lock of another process: put it back and give way
            let _ = std::fs::hard_link(&reap, &self.lock);
            let _ = remove_file(&reap);
            return Err(self.busy(lock_pid(&self.lock).unwrap_or(0)));
        }
        Err(self.busy(lock_pid(&self.lock).unwrap_or(0)))
    }

    fn busy(&self, pid: u32) -> WriteError {
        WriteError::Busy {
            dir: self.dir.clone(),
            lock: self.lock.clone(),
            pid,
        }
    }

    /// Holding the lock: remove (or restore) what dead runs into this directory left.
    fn recover(&self) -> Result<(), WriteError> {
        let prefix = format!(".{}.", self.name);
        let mut old = Vec::new();
        let mut new = Vec::new();
        for e in std::fs::read_dir(&self.parent)
            .map_err(io_err(&self.parent))?
            .flatten()
        {
            let Some(n) = e.file_name().to_str().map(str::to_string) else {
                continue;
            };
            let is = |kind: &str| {
                n.strip_prefix(&format!("{prefix}{kind}."))
                    .is_some_and(|r| !r.is_empty() && r.chars().all(|c| c.is_ascii_digit()))
            };
            let lock_temp = [".tmp", ".reap"].iter().any(|s| n.ends_with(s));
            if is("new") {
                new.push(e.path());
            } else if is("old") {
                old.push(e.path());
            } else if let Some(pid) = pid_after(&n, &format!("{prefix}lock.")).filter(|_| lock_temp)
            {
                if pid != std::process::id() && alive(pid) == Some(false) {
                    remove_file(&e.path())?;
                }
            }
        }
        for p in new {
            remove_tree(&p)?;
        }
        for p in old {
            if self.full.exists() {
                remove_tree(&p)?;
            } else {
                rename(&p, &self.full)?;
                sync_dir(&self.parent)?;
            }
        }
        if self.full.is_dir() {
            for e in std::fs::read_dir(&self.full)
                .map_err(io_err(&self.full))?
                .flatten()
            {
                if e.file_name().to_str().is_some_and(is_temp_file) {
                    remove_file(&e.path())?;
                }
            }
        }
        Ok(())
    }

    /// May this directory's present contents be replaced for `intent`?
    fn check_contents(&self, intent: Intent) -> Result<(), WriteError> {
        if !self.full.is_dir() {
            return Ok(());
        }
        let mut names = Vec::new();
        for e in std::fs::read_dir(&self.full)
            .map_err(io_err(&self.full))?
            .flatten()
        {
            let name = e.file_name().to_string_lossy().to_string();
            let file = e.file_type().map(|t| t.is_file()).unwrap_or(false);
            let dir = e.file_type().map(|t| t.is_dir()).unwrap_or(false);
            if dir && matches!(intent, Intent::Sweep { .. }) && is_point_dir(&e.path()) {
                // a grid point's results, inside a sweep's directory
                names.push(name);
                continue;
            }
            if !file || !is_result_file(&name) {
                return Err(WriteError::Foreign {
                    dir: self.dir.clone(),
                    entry: if file {
                        name
                    } else {
                        format!("{name} (not a plain file)")
                    },
                });
            }
            names.push(name);
        }
        if names.is_empty() {
            return Ok(());
        }
        let has = |n: &str| names.iter().any(|m| m == n);
        match intent {
            Intent::Resume => Ok(()),
            Intent::Run { overwrite: true }
            | Intent::Merge { overwrite: true }
            | Intent::Sweep { overwrite: true } => Ok(()),
            Intent::Run { .. } if has(CHECKPOINT) && !has(RESULT) => {
                Err(WriteError::Unfinished(self.dir.clone()))
            }
            Intent::Run { .. } => Err(WriteError::Exists(self.dir.clone())),
            Intent::Merge { .. } => Err(WriteError::ExistsMerge(self.dir.clone())),
            Intent::Sweep { .. } if has(SWEEP_JSON) || !has(RESULT) => {
                Err(WriteError::ExistsSweep(self.dir.clone()))
            }
            Intent::Sweep { .. } => Err(WriteError::Exists(self.dir.clone())),
        }
    }

    /// A fresh, empty staging directory beside the claimed one.
    pub fn stage(&self) -> Result<Staging<'_>, WriteError> {
        let path = self
            .parent
            .join(format!(".{}.new.{}", self.name, std::process::id()));
        remove_tree(&path)?;
        fault::op();
        std::fs::create_dir(&path).map_err(io_err(&path))?;
        Ok(Staging {
            claim: self,
            path,
            committed: false,
        })
    }
}

impl Drop for OutputClaim {
    fn drop(&mut self) {
        if lock_pid(&self.lock) == Some(std::process::id()) {
            let _ = remove_file(&self.lock);
        }
    }
}

/// Swap two directories atomically (Linux `renameat2(RENAME_EXCHANGE)`); `Ok(false)` when the
/// platform or file system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> Result<bool, WriteError> {
    use rustix::fs::{renameat_with, RenameFlags, CWD};
    use rustix::io::Errno;
    fault::op();
    if fault::no_exchange() {
        return Ok(false);
    }
    match renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE) {
        Ok(()) => Ok(true),
        Err(Errno::INVAL | Errno::NOSYS | Errno::NOTSUP) => Ok(false),
        Err(e) => Err(io_err(b)(e.into())),
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> Result<bool, WriteError> {
    Ok(false)
}

impl Staging<'_> {
    /// The staging directory: write the new set of files here.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Put the staged set in place of the claimed directory's contents (see the module
    /// documentation for the steps and the one window of the fallback).
    pub fn commit(mut self) -> Result<(), WriteError> {
        let c = self.claim;
        sync_dir(&self.path)?;
        if c.full.exists() {
            if exchange(&self.path, &c.full)? {
                // the old set now sits at the staging name
                self.committed = true;
                sync_dir(&c.parent)?;
                remove_tree(&self.path)?;
                return Ok(());
            }
            let old = c
                .parent
                .join(format!(".{}.old.{}", c.name, std::process::id()));
            rename(&c.full, &old)?;
            if let Err(e) = rename(&self.path, &c.full) {
                // put the old set back
                let _ = rename(&old, &c.full);
                return Err(e);
            }
            self.committed = true;
            sync_dir(&c.parent)?;
            remove_tree(&old)?;
        } else {
            rename(&self.path, &c.full)?;
            self.committed = true;
            sync_dir(&c.parent)?;
        }
        Ok(())
    }
}

impl Drop for Staging<'_> {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn result_and_temp_names_are_told_apart() {
        assert!(is_result_file("result.json"));
        assert!(is_result_file("profile_000010.csv"));
        assert!(is_result_file("base.npy"));
        assert!(is_result_file("field.vti"));
        assert!(!is_result_file(".json"));
        assert!(!is_result_file("notes.txt"));
        assert!(is_temp_file(".checkpoint.json.tmp.123"));
        assert!(!is_temp_file("checkpoint.json"));
        assert_eq!(pid_after(".x.lock.42.tmp", ".x.lock."), Some(42));
        assert_eq!(pid_after(".x.lock", ".x.lock."), None);
    }

    #[test]
    fn this_process_is_alive() {
        assert_ne!(alive(std::process::id()), Some(false));
    }
}
