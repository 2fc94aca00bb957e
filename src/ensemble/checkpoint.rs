//! Partial results on disk: the mergeable sums of a realisation range (partial.json), the
//! checkpoint of an unfinished run (checkpoint.json), shard ranges and merging.
//!
//! **Verified.** Every file carries `scenario_sha256`, the SHA-256 of its normalised scenario
//! (compact JSON, keys sorted), and `sums_sha256`, the SHA-256 of that hash followed by the
//! compact JSON of `[start, end, done, ranges, sums]`. [`Partial::to_json`] fills both; resume
//! and merge call [`Partial::verify`] and refuse a file whose scenario or sums were edited.
//! Both hashes are taken over the values as they read back from the file (serialised, parsed,
//! serialised again), so a float that JSON cannot carry to the last bit cannot fail a genuine file.

use super::exact_json::Splicer;
use super::sums::EnsembleSums;
use super::EnsembleError;
use crate::io::write_atomic;
pub use crate::io::{CHECKPOINT, PARTIAL};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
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
    /// The realisation ranges covered, when not all of `start..end` (a `merge --partial` of
    /// shards with gaps); absent for a contiguous range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ranges: Option<Vec<(u64, u64)>>,
    /// SHA-256 of the normalised scenario (hex); filled by [`Partial::to_json`].
    #[serde(default)]
    pub scenario_sha256: String,
    /// SHA-256 of the scenario hash and the range and sums (hex); filled by [`Partial::to_json`].
    #[serde(default)]
    pub sums_sha256: String,
}

/// A [`Partial`] as written, borrowed: the same fields in the same order.
#[derive(Serialize)]
struct Sealed<'a> {
    forcelattice_version: &'a str,
    scenario: &'a serde_json::Value,
    start: u64,
    end: u64,
    done: u64,
    sums: &'a EnsembleSums,
    #[serde(skip_serializing_if = "Option::is_none")]
    ranges: Option<&'a Vec<(u64, u64)>>,
    scenario_sha256: &'a str,
    sums_sha256: &'a str,
}

/// What `sums_sha256` covers: start, end, done, ranges and sums.
type Body<'a> = (u64, u64, u64, &'a Option<Vec<(u64, u64)>>, &'a EnsembleSums);

/// SHA-256 (hex) of `parts`, concatenated.
fn sha256_hex(parts: &[&[u8]]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update(p);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The compact JSON of `v` as a file would carry it back: serialised, parsed, serialised.
fn reread<T: Serialize>(v: &T) -> Result<Vec<u8>, serde_json::Error> {
    let back: serde_json::Value = serde_json::from_slice(&serde_json::to_vec(v)?)?;
    serde_json::to_vec(&back)
}

impl Partial {
    /// The realisation ranges whose sums this holds.
    pub fn covered(&self) -> Vec<(u64, u64)> {
        self.ranges.clone().unwrap_or(vec![(self.start, self.done)])
    }

    /// The two hashes of this partial result, from bytes of its scenario and of its range+sums.
    fn hashes(scenario: &[u8], sums: &[u8]) -> (String, String) {
        let sh = sha256_hex(&[scenario]);
        let uh = sha256_hex(&[sh.as_bytes(), sums]);
        (sh, uh)
    }

    fn body(&self) -> Body<'_> {
        (self.start, self.end, self.done, &self.ranges, &self.sums)
    }

    /// The JSON of partial.json or checkpoint.json, with both hashes filled.
    ///
    /// The sums' arrays are formatted once, straight from the integers, and spliced into the
    /// serialised document (`exact_json.rs`); the bytes are those of [`Partial::to_json_plain`].
    pub fn to_json(&self) -> Result<Vec<u8>, serde_json::Error> {
        match self.to_json_spliced()? {
            Some(json) => Ok(json),
            None => self.to_json_plain(),
        }
    }

    /// [`Partial::to_json`] with the arrays spliced in; `None` if a token could not be placed.
    fn to_json_spliced(&self) -> Result<Option<Vec<u8>>, serde_json::Error> {
        let splicer = Splicer::new();
        let scenario = reread(&self.scenario)?;
        let Some(body) = splicer.splice(&reread(&self.body())?) else {
            return Ok(None);
        };
        let (sh, uh) = Partial::hashes(&scenario, &body);
        let sealed = serde_json::to_vec(&self.sealed(&sh, &uh))?;
        Ok(splicer.splice(&sealed))
    }

    /// [`Partial::to_json`] through serde alone (every array through a `serde_json::Value`).
    fn to_json_plain(&self) -> Result<Vec<u8>, serde_json::Error> {
        let (sh, uh) = Partial::hashes(&reread(&self.scenario)?, &reread(&self.body())?);
        serde_json::to_vec(&self.sealed(&sh, &uh))
    }

    /// This partial result with the hashes `sh`, `uh`, borrowed (the sums are not copied).
    fn sealed<'a>(&'a self, sh: &'a str, uh: &'a str) -> Sealed<'a> {
        Sealed {
            forcelattice_version: &self.forcelattice_version,
            scenario: &self.scenario,
            start: self.start,
            end: self.end,
            done: self.done,
            sums: &self.sums,
            ranges: self.ranges.as_ref(),
            scenario_sha256: sh,
            sums_sha256: uh,
        }
    }

    /// Do the recorded hashes match this (read) partial result's scenario and sums? Refuses a
    /// file whose scenario (even to another valid one), range or sums were edited.
    pub fn verify(&self, origin: &str) -> Result<(), EnsembleError> {
        let bad = |what: &str| {
            EnsembleError::Inconsistent(format!(
                "{origin} does not fit its recorded hashes: {what}; it was edited or damaged, so its sums cannot be trusted (re-run the shard)"
            ))
        };
        if self.scenario_sha256.is_empty() || self.sums_sha256.is_empty() {
            return Err(bad("it carries no scenario_sha256 / sums_sha256"));
        }
        let json = |v: serde_json::Result<Vec<u8>>| v.map_err(|e| bad(&e.to_string()));
        // through a Value, like `reread`: keys sorted, numbers as they were read
        let scenario = json(serde_json::to_vec(&self.scenario))?;
        let body = json(serde_json::to_value(self.body()).and_then(|v| serde_json::to_vec(&v)))?;
        let (sh, uh) = Partial::hashes(&scenario, &body);
        if sh != self.scenario_sha256 {
            return Err(bad("its scenario differs from the one it was computed for"));
        }
        if uh != self.sums_sha256 {
            return Err(bad(
                "its realisation range or sums differ from those written",
            ));
        }
        Ok(())
    }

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
        let expected: u64 = self
            .covered()
            .iter()
            .map(|(a, b)| b.saturating_sub(*a))
            .sum();
        let ranges_ok = self.covered().windows(2).all(|w| w[0].1 <= w[1].0)
            && self
                .covered()
                .iter()
                .all(|(a, b)| a <= b && *a >= self.start && *b <= self.done);
        if !ranges_ok {
            return Err(bad(format!(
                "its ranges {:?} are not ordered within {}..{}",
                self.covered(),
                self.start,
                self.done
            )));
        }
        if self.sums.count != expected {
            return Err(bad(format!(
                "{} realisations accumulated, {expected} expected",
                self.sums.count,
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
    let json = p.to_json().map_err(crate::io::WriteError::from)?;
    write_atomic(&dir.join(CHECKPOINT), &json)?;
    Ok(())
}

/// Read a partial or checkpoint file (its hashes are checked by [`Partial::verify`]).
pub fn read_partial(path: &Path) -> Result<Partial, EnsembleError> {
    let read_err = |reason: String| EnsembleError::Read {
        path: path.to_path_buf(),
        reason,
    };
    // Capped like a scenario file, and parsed strictly (a repeated key is refused, naming it).
    let text = crate::input::read_capped(path, crate::input::MAX_PARTIAL_BYTES)
        .map_err(|e| read_err(e.to_string()))?;
    let value = crate::scenario::strict::parse(&text).map_err(|e| read_err(e.to_string()))?;
    serde_json::from_value(value).map_err(|e| read_err(e.to_string()))
}

/// Combine partial results of contiguous, disjoint realisation ranges of one scenario (a gap or
/// an overlap is refused).
pub fn merge(parts: &[Partial]) -> Result<Partial, EnsembleError> {
    let merged = merge_ranges(parts)?;
    match &merged.ranges {
        Some(r) => Err(EnsembleError::Merge(format!(
            "realisation ranges are not contiguous: they cover {r:?}"
        ))),
        None => Ok(merged),
    }
}

/// Combine partial results of disjoint realisation ranges of one scenario. Overlapping ranges
/// are refused; gaps between them are recorded in [`Partial::ranges`] (the caller decides whether
/// a set that does not cover every realisation may be merged: `merge --partial`).
pub fn merge_ranges(parts: &[Partial]) -> Result<Partial, EnsembleError> {
    let Some(first) = parts.first() else {
        return Err(EnsembleError::Merge("no partial results given".into()));
    };
    let mut sorted: Vec<&Partial> = parts.iter().collect();
    sorted.sort_by_key(|p| (p.start, p.end));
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
        if p.sums.count == 0 {
            return Err(EnsembleError::Merge(format!(
                "the shard covering {}..{} holds no realisations",
                p.start, p.end
            )));
        }
    }
    let mut out = sorted[0].clone();
    let mut ranges = out.covered();
    for p in &sorted[1..] {
        if p.start < out.end {
            return Err(EnsembleError::Merge(format!(
                "realisation ranges overlap: {}..{} and {}..{} (the same shard given twice?)",
                out.start, out.end, p.start, p.end
            )));
        }
        out.sums.merge(&p.sums)?;
        for r in p.covered() {
            match ranges.last_mut() {
                Some(last) if last.1 == r.0 => last.1 = r.1,
                _ => ranges.push(r),
            }
        }
        out.end = p.end;
        out.done = p.end;
    }
    out.ranges = (ranges.len() > 1).then_some(ranges);
    out.scenario_sha256.clear();
    out.sums_sha256.clear();
    Ok(out)
}

#[cfg(test)]
mod tests {
    //! `to_json` (arrays spliced in) against serde alone, byte for byte.
    use super::*;
    use crate::ensemble::{run, EnsembleOptions};
    use crate::scenario::Scenario;
    use serde_json::json;

    /// The JSON of `p` as serde writes it, through a full copy (the code before the splicing).
    fn reference(p: &Partial) -> Vec<u8> {
        let (sh, uh) = Partial::hashes(
            &reread(&p.scenario).expect("scenario"),
            &reread(&p.body()).expect("body"),
        );
        let sealed = Partial {
            scenario_sha256: sh,
            sums_sha256: uh,
            ..p.clone()
        };
        serde_json::to_vec(&sealed).expect("json")
    }

    fn partial(v: serde_json::Value) -> Partial {
        let sc = Scenario::from_value(v, "splice")
            .and_then(Scenario::validate)
            .expect("valid scenario");
        run(&sc, &EnsembleOptions::default(), None).expect("ensemble")
    }

    #[test]
    fn spliced_json_is_serdes() {
        let slab = partial(json!({
            "name": "splice",
            "lattice": {"kind": "slab", "width": 300, "layers": 30, "sides": "walls"},
            "rule": {"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}},
            "load": {"grain_weight": 1.0},
            "output": {"profiles": [10, 20], "force_histogram": {"layer": 30, "bins": 5, "max": 3}},
            "samples": 7,
            "seed": 3
        }));
        let response = partial(json!({
            "name": "splice-response",
            "lattice": {"kind": "slab", "width": 200, "layers": 25, "sides": "periodic"},
            "rule": {"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"},
            "load": {"grain_weight": 0, "point_loads": [{"x": 3, "layer": 2, "fz": 1.7}]},
            "output": {"profiles": [12]},
            "samples": 5,
            "seed": 11
        }));
        assert!(response.sums.moment_scales.is_some());
        let mut gaps = slab.clone();
        gaps.ranges = Some(vec![(0, 3), (5, 7)]);
        gaps.sums.max_residual = 0.1 + 0.2;
        for p in [slab, response, gaps] {
            let json = p.to_json().expect("json");
            assert_eq!(
                String::from_utf8_lossy(&json),
                String::from_utf8_lossy(&reference(&p))
            );
            let back: Partial = serde_json::from_slice(&json).expect("read back");
            back.verify("test").expect("hashes");
            // (a float may come back an ulp off, which is why the hashes are taken on reread)
            assert_eq!(back.sums.profiles, p.sums.profiles);
            assert_eq!(back.sums.moments, p.sums.moments);
            assert_eq!(back.sums.walls, p.sums.walls);
        }
    }

    #[test]
    fn a_scenario_holding_a_token_takes_the_plain_path() {
        let mut p = partial(json!({
            "name": "splice",
            "lattice": {"kind": "slab", "width": 100, "layers": 10, "sides": "periodic"},
            "rule": {"kind": "q_model", "neighbours": 2, "q": {"uniform": [0, 1]}},
            "load": {"grain_weight": 1.0},
            "samples": 3,
            "seed": 1
        }));
        // the token of the first array, as a user might type it into the scenario's name
        let token = {
            let _splicer = Splicer::new();
            serde_json::to_value(&p.sums.profiles[0].fz).expect("token")
        };
        assert!(token.is_string());
        p.scenario["name"] = token;
        assert!(p.to_json_spliced().expect("json").is_none());
        assert_eq!(p.to_json().expect("json"), reference(&p));
    }
}
