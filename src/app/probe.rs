//! The whole pipeline on untrusted bytes, for the fuzz target and the hostile-input tests:
//! parse (strictly) → `--set` override → validate → [`super::preflight`] → estimate → a tiny run
//! in memory (nothing written). Every outcome is a value; any panic on the way is a bug.

use super::{compute, preflight, ComputeOptions};
use crate::ensemble::EnsembleOptions;
use crate::limits::{estimate_with_threads, PROCESS_BYTES};
use crate::report::ResultDoc;
use crate::scenario::{apply_override, strict, Scenario};

/// Largest run [`probe`] starts: grain updates (the field kernel's taps counted) and memory
/// beyond the process's own.
pub const PROBE_MAX_UPDATES: f64 = 20_000.0;
/// Largest estimated memory, beyond [`PROCESS_BYTES`], of a run [`probe`] starts.
pub const PROBE_MAX_BYTES: f64 = 16.0 * (1u64 << 20) as f64;

/// How far [`probe`] got with an input.
#[derive(Debug)]
pub enum Probe {
    /// Refused with this message (not JSON, a bad override, invalid, refused by `preflight`,
    /// or the tiny run failed cleanly).
    Refused(String),
    /// Valid and admitted, but larger than a probe runs.
    TooLarge,
    /// Ran: the result document.
    Ran(Box<ResultDoc>),
}

/// Run `data` through the pipeline. Its first line, when it contains `=`, is a `--set`
/// override applied to the scenario in the rest.
pub fn probe(data: &[u8]) -> Probe {
    let refused = |e: &dyn std::fmt::Display| Probe::Refused(e.to_string());
    let Ok(text) = std::str::from_utf8(data) else {
        return Probe::Refused("not UTF-8".into());
    };
    let (first, rest) = match text.split_once('\n') {
        Some((f, r)) if f.contains('=') => (Some(f), r),
        _ => (None, text),
    };
    let mut value = match strict::parse(rest) {
        Ok(v) => v,
        Err(e) => return refused(&e),
    };
    if let Some(o) = first {
        if let Err(e) = apply_override(&mut value, o) {
            return refused(&e);
        }
    }
    let sc = match Scenario::from_value(value, "probe").and_then(Scenario::validate) {
        Ok(sc) => sc,
        Err(e) => return refused(&e),
    };
    let pf = match preflight(&sc) {
        Ok(pf) => pf,
        Err(e) => return refused(&e),
    };
    if let Some(r) = pf.refusal {
        return refused(&r);
    }
    let e = estimate_with_threads(&sc, 1);
    if e.seconds * crate::limits::ASSUMED_UPDATES_PER_SECOND > PROBE_MAX_UPDATES
        || e.memory_bytes - PROCESS_BYTES > PROBE_MAX_BYTES
    {
        return Probe::TooLarge;
    }
    let opts = ComputeOptions {
        ensemble: EnsembleOptions {
            threads: 1,
            ..Default::default()
        },
        pictures: false,
        repeats: 1,
    };
    match compute(&sc, &opts, None, &()) {
        Ok(c) => Probe::Ran(Box::new(c.doc)),
        Err(e) => refused(&e),
    }
}
