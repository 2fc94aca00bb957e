//! Hard cases: when a scenario is refused before it runs, and why.
//!
//! Two checks, both decided up front from the scenario alone:
//!
//! - **Conditioning** ([`condition_number`]): how much a rule's decomposition can amplify a grain's
//!   force into its bond forces. Rounding errors grow by the same factor, so a rule whose condition
//!   number exceeds [`CONDITION_MAX`] is refused by [`crate::scenario::Scenario::validate`] with the
//!   parameter, its value and the admissible interval. Each rule computes its own κ
//!   (`Rule::condition_number`; the table is in [`crate::rules::conditioning`]).
//!
//!   Distributed parameters are judged at the worst value they can take (the ends of a uniform or
//!   beta support, mean ± 5 std for a normal, clipped to the valid range).
//!
//! - **Cost** ([`estimate`], [`check_cost`]): grains, grain updates, peak memory and output size, in
//!   closed form (no loop over layers). The CLI refuses a run above [`MAX_SECONDS`],
//!   [`MAX_MEMORY_BYTES`] or [`MAX_OUTPUT_BYTES`] unless given `--force`.

pub use crate::rules::conditioning::CONDITION_MAX;
use crate::rules::{RuleError, RuleSpec};
use crate::scenario::{LatticeSpec, Symmetry, Valid};
use serde::Serialize;
use thiserror::Error;

/// Largest estimated run time without `--force`, seconds.
pub const MAX_SECONDS: f64 = 1800.0;
/// Largest estimated peak memory without `--force`.
pub const MAX_MEMORY_BYTES: f64 = 8.0 * (1u64 << 30) as f64;
/// Largest estimated size of the files written without `--force`.
pub const MAX_OUTPUT_BYTES: f64 = 2.0 * (1u64 << 30) as f64;
/// Fixed cost of one layer, in grain updates (row bookkeeping; matters for deep narrow slabs).
pub const LAYER_OVERHEAD: f64 = 40.0;
/// Grain updates per second assumed for the time estimate (one core, diagnostics included).
pub const ASSUMED_UPDATES_PER_SECOND: f64 = 5e7;

/// A run refused for its size.
#[derive(Debug, Error)]
pub enum LimitsError {
    /// The estimate exceeds a limit.
    #[error("run refused: {what} (estimated {grains:.3e} grains, {updates:.3e} grain updates ≈ {seconds:.0} s at {rate:.0e} updates/s, peak memory ≈ {memory}, output ≈ {output}); reduce lattice.layers or lattice.width (or the number of profiles), or pass --force to run it anyway")]
    TooLarge {
        /// Which limit, and by how much.
        what: String,
        /// Estimated grains.
        grains: f64,
        /// Estimated grain updates.
        updates: f64,
        /// Estimated seconds.
        seconds: f64,
        /// Assumed rate.
        rate: f64,
        /// Estimated peak memory, human readable.
        memory: String,
        /// Estimated output size, human readable.
        output: String,
    },
}

/// What a run will cost, estimated from the scenario alone.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct CostEstimate {
    /// Grains in the full domain.
    pub grains: f64,
    /// Grain updates the engine performs (fewer for weightless point-load responses).
    pub grain_updates: f64,
    /// Grains in the widest layer.
    pub widest_row: f64,
    /// Peak memory, bytes.
    pub memory_bytes: f64,
    /// Size of result.json and the CSVs, bytes.
    pub output_bytes: f64,
    /// Seconds at [`ASSUMED_UPDATES_PER_SECOND`], with [`LAYER_OVERHEAD`] per layer.
    pub seconds: f64,
}

/// Condition number of a rule's decomposition (see the module documentation; each rule computes
/// its own, [`crate::rules::Rule::condition_number`]).
pub fn condition_number(rule: &RuleSpec) -> f64 {
    rule.condition_number()
}

/// [`condition_number`] if it is at most [`CONDITION_MAX`], else the error that says which
/// parameters to change and their admissible interval.
pub fn check_conditioning(rule: &RuleSpec) -> Result<f64, RuleError> {
    rule.check_conditioning()
}

/// Estimate a valid scenario's cost in closed form.
pub fn estimate(sc: &Valid) -> CostEstimate {
    let layers = sc.lattice.layers() as f64;
    let s = sc.shape().spacing;
    let half = sc.lattice.symmetry() == Symmetry::Half;
    // grains in layer n, as a function of n
    let row = |n: f64| -> f64 {
        match &sc.lattice {
            LatticeSpec::Slab { width, .. } => *width as f64,
            LatticeSpec::Wedge { surface_slope, .. } => 2.0 * surface_slope * n / s + 1.0,
        }
    };
    let grains = match &sc.lattice {
        LatticeSpec::Slab { width, .. } => *width as f64 * layers,
        LatticeSpec::Wedge { surface_slope, .. } => {
            surface_slope * layers * (layers - 1.0) / s + layers
        }
    };
    let share = if half { 0.5 } else { 1.0 };
    let runs = if sc.rule.is_noisy() {
        sc.samples as f64
    } else {
        1.0
    };
    let grain_updates = grains * share * runs;
    // every layer also costs a fixed overhead of about LAYER_OVERHEAD grain updates
    let work = grain_updates + LAYER_OVERHEAD * layers * runs;
    let widest_row = row(layers);
    // Engine: two buffers of two f64 arrays per part, plus the diagnostics scratch (four per grain).
    let engine = widest_row * share * 8.0 * (4.0 + 4.0);
    // Each profile (and the base) holds five f64 per site, held twice (outcome and document), and is
    // written as pretty JSON (~ 140 bytes per site) and CSV (~ 100 bytes per site).
    let mut sites = row(layers);
    for &p in &sc.output.profiles {
        sites += row(p as f64);
    }
    let output_bytes = sites * 240.0;
    let memory_bytes = engine + sites * 80.0 + output_bytes;
    CostEstimate {
        grains,
        grain_updates,
        widest_row,
        memory_bytes,
        output_bytes,
        seconds: work / ASSUMED_UPDATES_PER_SECOND,
    }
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

/// `x > limit`, or `x` is NaN.
fn exceeds(x: f64, limit: f64) -> bool {
    x.is_nan() || x > limit
}

/// Refuse a run whose estimate exceeds a limit (the CLI skips this with `--force`).
pub fn check_cost(sc: &Valid) -> Result<CostEstimate, LimitsError> {
    let e = estimate(sc);
    let what = if exceeds(e.seconds, MAX_SECONDS) {
        format!(
            "the estimated run time ≈ {:.3e} s exceeds the limit {MAX_SECONDS} s",
            e.seconds
        )
    } else if exceeds(e.memory_bytes, MAX_MEMORY_BYTES) {
        format!(
            "peak memory ≈ {} exceeds the limit {}",
            bytes(e.memory_bytes),
            bytes(MAX_MEMORY_BYTES)
        )
    } else if exceeds(e.output_bytes, MAX_OUTPUT_BYTES) {
        format!(
            "output ≈ {} exceeds the limit {}",
            bytes(e.output_bytes),
            bytes(MAX_OUTPUT_BYTES)
        )
    } else {
        return Ok(e);
    };
    Err(LimitsError::TooLarge {
        what,
        grains: e.grains,
        updates: e.grain_updates,
        seconds: e.seconds,
        rate: ASSUMED_UPDATES_PER_SECOND,
        memory: bytes(e.memory_bytes),
        output: bytes(e.output_bytes),
    })
}
