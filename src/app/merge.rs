//! `merge`: combine the partial results of shards (DIR/partial.json each) into one result.
//!
//! Every shard's file is read, its scenario validated and its hashes verified
//! ([`crate::ensemble::Partial::verify`]); the shards must come from one scenario, not overlap,
//! hold at least one realisation each and, unless `--partial`, cover `0..samples` exactly.
//! `--out` may not be one of the shards. The merged result is written as one transaction.

use super::run::{finish, write_claimed, Computed};
use super::{load_scenario, require_noisy, AppError, RunOutput, ScenarioSource};
use crate::ensemble::{self, Partial};
use crate::io::{Intent, OutputClaim, PARTIAL, RESULT};
use crate::scenario::Valid;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `forcelattice merge DIR... --out DIR` does (its flags, as clap parses them).
#[derive(Clone, Debug, clap::Args)]
pub struct MergeOptions {
    /// Shard output directories, each holding a partial.json. Example: out/s0 out/s1
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory of the merged result (not one of the shards). Example: --out out/all
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace an existing result.json in the output directory.
    #[arg(long)]
    pub overwrite: bool,
    /// Do not write SVG plots (result.json and the CSV tables are still written).
    #[arg(long)]
    pub no_plots: bool,
    /// Merge shards that do not cover every realisation (missing shards); the result is marked
    /// partial in result.json (`ensemble.partial_ranges`) and in the summary.
    #[arg(long)]
    pub partial: bool,
}

/// `a..b, c..d` of a list of ranges.
fn ranges_text(r: &[(u64, u64)]) -> String {
    if r.is_empty() {
        return "none".into();
    }
    let v: Vec<String> = r.iter().map(|(a, b)| format!("{a}..{b}")).collect();
    v.join(", ")
}

/// The ranges of `0..samples` that `covered` (sorted, disjoint) leaves out.
fn missing(covered: &[(u64, u64)], samples: u64) -> Vec<(u64, u64)> {
    let mut out = Vec::new();
    let mut at = 0;
    for &(a, b) in covered {
        if a > at {
            out.push((at, a));
        }
        at = at.max(b);
    }
    if at < samples {
        out.push((at, samples));
    }
    out
}

/// The same directory? (Both resolved; a directory that does not exist is no shard.)
fn same_dir(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The propagation seconds a shard's run recorded (`timing.seconds` of its result.json, written
/// beside its partial.json); `None` when that file is missing or holds no timing.
fn shard_seconds(dir: &Path) -> Option<f64> {
    let text = std::fs::read(dir.join(RESULT)).ok()?;
    let v: serde_json::Value = serde_json::from_slice(&text).ok()?;
    v["timing"]["seconds"]
        .as_f64()
        .filter(|s| s.is_finite() && *s >= 0.0)
}

/// A shard's partial result read from `origin`: its scenario valid and noisy, its hashes intact.
pub fn check_shard(part: &Partial, origin: &str) -> Result<(), AppError> {
    let sc = load_scenario(ScenarioSource::Recorded {
        value: &part.scenario,
        origin,
    })?;
    require_noisy(&sc, origin)?;
    part.verify(origin)?;
    Ok(())
}

/// Shards combined in memory: what [`merge_partials`] returns.
#[derive(Clone, Debug)]
pub struct Merged {
    /// The scenario the shards ran.
    pub scenario: Valid,
    /// The merged result (means, standard errors, the document), nothing written yet.
    pub computed: Computed,
    /// `PARTIAL: ...` and a newline when the shards miss realisations (`allow_partial`), else
    /// empty.
    pub note: String,
}

/// Combine shards' partial results (each already checked, see [`check_shard`]) into one result:
/// what `merge` does between reading the shards' files and writing, for front ends that hold
/// the partials in memory (the Python module's `merge`). Shards that do not cover every
/// realisation are refused unless `allow_partial` (then the result is marked partial).
/// `seconds` is the shards' propagation time, summed (the result's `timing.seconds`).
pub fn merge_partials(
    parts: &[Partial],
    allow_partial: bool,
    seconds: f64,
) -> Result<Merged, AppError> {
    let merged = ensemble::merge_ranges(parts)?;
    let origin = "merged partial results";
    let sc = load_scenario(ScenarioSource::Recorded {
        value: &merged.scenario,
        origin,
    })?;
    require_noisy(&sc, origin)?;
    // run's checks; the shards' cost was admitted when they ran, the machine's memory is checked
    super::preflight(&sc)?.admit(true)?;
    let covered = merged.covered();
    let gaps = missing(&covered, sc.samples);
    if !gaps.is_empty() && !allow_partial {
        return Err(AppError::Incomplete {
            covered: ranges_text(&covered),
            missing: ranges_text(&gaps),
            samples: sc.samples,
        });
    }
    let mut c = finish(&sc, merged, seconds, 0)?;
    let note = if gaps.is_empty() {
        String::new()
    } else {
        if let Some(e) = c.doc.ensemble.as_mut() {
            e.partial_ranges = Some(covered.iter().map(|&(a, b)| [a, b]).collect());
        }
        format!(
            "PARTIAL: {} of {} realisations (covered {}, missing {})\n",
            c.doc.samples,
            sc.samples,
            ranges_text(&covered),
            ranges_text(&gaps)
        )
    };
    Ok(Merged {
        scenario: sc,
        computed: c,
        note,
    })
}

/// Read every shard's partial.json, check they fit together and their scenario, and write the
/// merged result (means, standard errors, pictures) into `opts.out`.
pub fn merge(opts: &MergeOptions) -> Result<RunOutput, AppError> {
    let t0 = Instant::now();
    if let Some(d) = opts.dirs.iter().find(|d| same_dir(d, &opts.out)) {
        return Err(AppError::MergeIntoInput(d.clone()));
    }
    let mut parts = Vec::new();
    let (mut shard_secs, mut untimed) = (0.0, 0usize);
    for d in &opts.dirs {
        match shard_seconds(d) {
            Some(s) => shard_secs += s,
            None => untimed += 1,
        }
        let path = d.join(PARTIAL);
        let part = ensemble::read_partial(&path)?;
        check_shard(&part, &path.display().to_string())?;
        parts.push(part);
    }
    // the result's timing is the shards' propagation time, summed (their runs' own records)
    let Merged {
        scenario: sc,
        computed: c,
        note,
    } = merge_partials(&parts, opts.partial, shard_secs)?;
    let claim = OutputClaim::acquire(
        &opts.out,
        Intent::Merge {
            overwrite: opts.overwrite,
        },
    )?;
    let mut out = write_claimed(&sc, &claim, c, !opts.no_plots)?;
    let unknown = if untimed > 0 {
        format!(" ({untimed} without a readable result.json: their time is not counted)")
    } else {
        String::new()
    };
    let timing = format!(
        "merged {} shards in {:.3} s; their propagations took {:.3} s summed{unknown}\n",
        opts.dirs.len(),
        t0.elapsed().as_secs_f64(),
        shard_secs
    );
    out.message = format!("{note}{timing}{}", out.message);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_ranges_are_found_first_middle_and_last() {
        assert_eq!(missing(&[(0, 10)], 10), vec![]);
        assert_eq!(missing(&[(2, 10)], 10), vec![(0, 2)]);
        assert_eq!(missing(&[(0, 3), (5, 10)], 10), vec![(3, 5)]);
        assert_eq!(missing(&[(0, 8)], 10), vec![(8, 10)]);
        assert_eq!(ranges_text(&[(0, 3), (5, 10)]), "0..3, 5..10");
    }
}
