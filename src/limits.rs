//! Hard cases: when a scenario is refused before it runs, and why.
//!
//! Two checks, both decided up front from the scenario alone:
//!
//! - **Conditioning** ([`condition_number`]): how much a rule's decomposition can amplify a grain's
//!   force into its bond forces. Rounding errors grow by the same factor, so a rule whose condition
//!   number exceeds [`CONDITION_MAX`] is refused by [`crate::scenario::Scenario::validate`] with the
//!   parameter, its value and the admissible interval. The criterion per rule:
//!
//!   | rule | condition number κ | singular when |
//!   |---|---|---|
//!   | symmetric (θL = θR = θ), asymmetric | 1 / sin(θL + θR) | bonds nearly parallel: θL + θR → 0° or 180° |
//!   | three_neighbour | max(1 / sin θ, 1 / (cos θ + α)) | θ → 0° (diagonals vertical, Fx cannot be carried); θ → 90° with α = 0 |
//!   | trollope | max(1 / sin θ, 1 / cos θ) | θ → 0° or θ → 90° |
//!   | q_model | 1 | never (fractions in [0, 1]) |
//!
//!   Distributed parameters are judged at the worst value they can take (the ends of a uniform or
//!   beta support, mean ± 5 std for a normal, clipped to the valid range).
//!
//! - **Cost** ([`estimate`], [`check_cost`]): grains, grain updates, peak memory and output size, in
//!   closed form (no loop over layers). The CLI refuses a run above [`MAX_SECONDS`],
//!   [`MAX_MEMORY_BYTES`] or [`MAX_OUTPUT_BYTES`] unless given `--force`.

use crate::noise::Param;
use crate::scenario::{LatticeSpec, RuleSpec, Scenario, Symmetry, ANGLE_RANGE};
use serde::Serialize;
use thiserror::Error;

/// Largest accepted condition number of a rule's decomposition.
///
/// Measured (README, "Hard cases"): on a walled slab with a horizontal point load the conservation
/// error reaches 1.3e-12 at κ ≈ 950 (Trollope, θ = 89.94°) but stays below 6e-13 for κ ≤ 500.
pub const CONDITION_MAX: f64 = 500.0;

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

/// The worst-case interval of a parameter (see the module documentation).
fn span(p: &Param) -> (f64, f64) {
    match *p {
        Param::Fixed(v) => (v, v),
        Param::Uniform { lo, hi } | Param::Beta { lo, hi, .. } => (lo, hi),
        Param::Normal { mean, std } => (mean - 5.0 * std, mean + 5.0 * std),
    }
}

/// An angle's worst-case interval in degrees, clipped to (0°, 90°).
fn angle_span(p: &Param) -> (f64, f64) {
    let (a, b) = span(p);
    (a.max(ANGLE_RANGE.lo()), b.min(ANGLE_RANGE.hi()))
}

fn inv(x: f64) -> f64 {
    if x > 0.0 {
        1.0 / x
    } else {
        f64::INFINITY
    }
}

/// 1/sin of an angle in degrees, worst over the interval `[a, b]` (1/sin is convex on (0°, 180°),
/// so the worst value is at an end).
fn inv_sin_worst(a: f64, b: f64) -> f64 {
    inv(a.to_radians().sin()).max(inv(b.to_radians().sin()))
}

/// The condition number κ of a rule's decomposition (see the module documentation), at the worst
/// values its parameters can take.
pub fn condition_number(rule: &RuleSpec) -> f64 {
    match rule {
        RuleSpec::Symmetric { theta_deg } => {
            let (a, b) = angle_span(theta_deg);
            inv_sin_worst(2.0 * a, 2.0 * b)
        }
        RuleSpec::Asymmetric {
            theta_left_deg,
            theta_right_deg,
        } => {
            let (la, lb) = angle_span(theta_left_deg);
            let (ra, rb) = angle_span(theta_right_deg);
            inv_sin_worst(la + ra, lb + rb)
        }
        RuleSpec::ThreeNeighbour { theta_deg, alpha } => {
            let (a, b) = angle_span(theta_deg);
            let (alpha_lo, _) = span(alpha);
            inv(a.to_radians().sin()).max(inv(b.to_radians().cos() + alpha_lo.max(0.0)))
        }
        RuleSpec::Trollope { theta_deg, .. } | RuleSpec::TrollopeRectified { theta_deg, .. } => {
            let (a, b) = angle_span(theta_deg);
            inv(a.to_radians().sin()).max(inv(b.to_radians().cos()))
        }
        RuleSpec::QModel { .. } => 1.0,
    }
}

/// Check a rule's conditioning: `Err((key, value, allowed))` names the parameter to change.
pub fn check_conditioning(rule: &RuleSpec) -> Result<f64, (String, String, String)> {
    let kappa = condition_number(rule);
    if kappa <= CONDITION_MAX {
        return Ok(kappa);
    }
    // Angles at which 1/sin reaches the limit.
    let a_min = (1.0 / CONDITION_MAX).asin().to_degrees();
    let what = format!(
        "the decomposition's condition number is {kappa:.3e}, above the limit {CONDITION_MAX:e} (bond forces, and their rounding errors, would be amplified that much)"
    );
    let fmt = |p: &Param| p.to_string();
    Err(match rule {
        RuleSpec::Symmetric { theta_deg } => (
            "rule.theta_deg".into(),
            fmt(theta_deg),
            format!(
                "{what}: κ = 1/sin(2θ); the two bonds are nearly parallel. Keep θ within [{:.6}°, {:.6}°]",
                a_min / 2.0,
                90.0 - a_min / 2.0
            ),
        ),
        RuleSpec::Asymmetric {
            theta_left_deg,
            theta_right_deg,
        } => (
            "rule.theta_left_deg + rule.theta_right_deg".into(),
            format!("{} + {}", fmt(theta_left_deg), fmt(theta_right_deg)),
            format!(
                "{what}: κ = 1/sin(θL + θR); the two bonds are nearly parallel. Keep θL + θR within [{:.6}°, {:.6}°]",
                a_min,
                180.0 - a_min
            ),
        ),
        RuleSpec::ThreeNeighbour { theta_deg, alpha } => (
            "rule.theta_deg".into(),
            format!("{} (alpha = {})", fmt(theta_deg), fmt(alpha)),
            format!(
                "{what}: κ = max(1/sin θ, 1/(cos θ + α)). Keep θ ≥ {a_min:.6}° (and, with α near 0, θ ≤ {:.6}°)",
                90.0 - a_min
            ),
        ),
        RuleSpec::Trollope { theta_deg, .. } | RuleSpec::TrollopeRectified { theta_deg, .. } => (
            "rule.theta_deg".into(),
            fmt(theta_deg),
            format!(
                "{what}: κ = max(1/sin θ, 1/cos θ). Keep θ within [{a_min:.6}°, {:.6}°]",
                90.0 - a_min
            ),
        ),
        RuleSpec::QModel { .. } => unreachable!("the q-model has κ = 1"),
    })
}

/// Horizontal spacing of grains in a layer, from the nominal rule (closed form, as the lattice).
fn spacing(rule: &RuleSpec) -> f64 {
    let t = |p: &Param| RuleSpec::nominal(p, ANGLE_RANGE).to_radians().tan();
    match rule {
        RuleSpec::Symmetric { theta_deg } => 2.0 * t(theta_deg),
        RuleSpec::Asymmetric {
            theta_left_deg,
            theta_right_deg,
        } => t(theta_left_deg) + t(theta_right_deg),
        RuleSpec::ThreeNeighbour { theta_deg, .. } => t(theta_deg),
        RuleSpec::Trollope { theta_deg, .. } | RuleSpec::TrollopeRectified { theta_deg, .. } => {
            2.0 * t(theta_deg)
        }
        RuleSpec::QModel { .. } => 1.0,
    }
}

/// Estimate a (validated) scenario's cost in closed form.
pub fn estimate(sc: &Scenario) -> CostEstimate {
    let layers = sc.lattice.layers() as f64;
    let s = spacing(&sc.rule);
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
pub fn check_cost(sc: &Scenario) -> Result<CostEstimate, LimitsError> {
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
