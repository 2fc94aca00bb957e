//! Partial results on disk: the mergeable sums of a realisation range (partial.json), the
//! checkpoint of an unfinished run (checkpoint.json), shard ranges and merging.

use super::sums::EnsembleSums;
use super::EnsembleError;
use crate::io::write_atomic;
pub use crate::io::{CHECKPOINT, PARTIAL};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A partial result: the sums over realisations `start..done` of the range `start..end`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Partial {
    /// forcelattice version that wrote it.
    pub forcelattice_version: String,
    /// The normalised scenario.
    pub scenario: serde_json::Value,
    /// First realisation of the range.
    pub start: u64,
    /// One past the last realisation of the range.
    pub end: u64,
    /// One past the last realisation accumulated (`done == end` when complete).
    pub done: u64,
    /// The sums.
    pub sums: EnsembleSums,
}

impl Partial {
    /// Does this partial result (read from a file, perhaps edited) fit a scenario of `samples`
    /// realisations whose empty sums are `empty`? Checked before it is resumed or finished.
    pub(super) fn check_fits(
        &self,
        empty: &EnsembleSums,
        samples: u64,
    ) -> Result<(), EnsembleError> {
        let bad = |what: String| {
            EnsembleError::Inconsistent(format!(
                "the partial result does not fit its scenario: {what}"
            ))
        };
        if !(self.start <= self.done && self.done <= self.end && self.end <= samples) {
            return Err(bad(format!(
                "realisations {}..{} (done to {}) of {samples}",
                self.start, self.end, self.done
            )));
        }
        if self.sums.count != self.done - self.start {
            return Err(bad(format!(
                "{} realisations accumulated, {} expected",
                self.sums.count,
                self.done - self.start
            )));
        }
        self.sums.check_shape(empty).map_err(bad)
    }
}

/// The realisation range of shard `k` of `n` over `samples` realisations.
pub fn shard_range(samples: u64, k: u64, n: u64) -> (u64, u64) {
    let lo = (samples as u128 * k as u128 / n as u128) as u64;
    let hi = (samples as u128 * (k + 1) as u128 / n as u128) as u64;
    (lo, hi)
}

/// Write `dir/checkpoint.json` atomically.
pub fn write_checkpoint(dir: &Path, p: &Partial) -> Result<(), EnsembleError> {
    crate::io::create_dir(dir)?;
    let json = serde_json::to_vec(p).map_err(crate::io::WriteError::from)?;
    write_atomic(&dir.join(CHECKPOINT), &json)?;
    Ok(())
}

/// Read a partial or checkpoint file.
pub fn read_partial(path: &Path) -> Result<Partial, EnsembleError> {
    let text = std::fs::read_to_string(path).map_err(|e| EnsembleError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| EnsembleError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Combine partial results of disjoint realisation ranges of one scenario.
pub fn merge(parts: &[Partial]) -> Result<Partial, EnsembleError> {
    let Some(first) = parts.first() else {
        return Err(EnsembleError::Merge("no partial results given".into()));
    };
    let mut sorted: Vec<&Partial> = parts.iter().collect();
    sorted.sort_by_key(|p| p.start);
    for p in &sorted {
        if p.scenario != first.scenario {
            return Err(EnsembleError::Merge(
                "the partial results come from different scenarios (compare their `scenario`)"
                    .into(),
            ));
        }
        if p.done != p.end {
            return Err(EnsembleError::Merge(format!(
                "the shard covering {}..{} is incomplete (stopped at {}); resume it first",
                p.start, p.end, p.done
            )));
        }
    }
    let mut out = sorted[0].clone();
    for p in &sorted[1..] {
        if p.start != out.end {
            return Err(EnsembleError::Merge(format!(
                "realisation ranges are not contiguous and disjoint: {}..{} then {}..{}",
                out.start, out.end, p.start, p.end
            )));
        }
        out.sums.merge(&p.sums)?;
        out.end = p.end;
        out.done = p.end;
    }
    Ok(out)
}
