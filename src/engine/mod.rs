//! The propagation engine: layer by layer, grain by grain, forces travel down to the support.
//!
//! The state is double-buffered (the forces arriving on layer `n` are read while those arriving on
//! layer `n + 1` are written), stored as struct-of-arrays (`fx`, `fz`) per part, and only the rows
//! being updated are held in memory: a base-only run needs O(width) memory whatever the depth.
//! The engine is generic over the rule's [`Kernel`], so each rule is compiled into its own loop; the
//! bulk of each row runs without bounds logic, only the few grains at a row's ends go through the
//! boundary code (walls, centreline, periodic wrap).
//!
//! When grains are weightless and there is no overload (a point-load response), only sites that
//! carry force are visited: the work stays inside the light cone of the loads.
//!
//! Where to look:
//!
//! | file | concept |
//! | --- | --- |
//! | `mod.rs` | the entry points ([`propagate`], [`propagate_with`], ...) and [`PropagationError`] |
//! | `dispatch.rs` | which kernel a scenario's rule runs (the one place naming particular rules) |
//! | `step.rs` | the `Engine`: its state and the layer loop (stepping one part of a layer) |
//! | `buffers.rs` | `Buf`: the double buffers of incident forces, with deferred clearing |
//! | `bulk.rs` | the hot loop: the gather-form bulk of a row, and the vectorised contact folds |
//! | `boundary.rs` | deposits beyond a row's ends: walls, centreline, periodic wrap |
//! | `loads.rs` | point loads and overload placed on grains, a grain's own load |
//! | `rows.rs` | Trollope's horizontal row forces (sweep, ends, recorded layers) |
//! | `checks.rs` | per-layer contact checks: tension, NaN/infinity, [`Diagnostics`] |
//! | `outcome.rs` | what a run produces: [`Outcome`], [`Profile`], [`Walls`], [`RowForces`], sums |
//! | `observer.rs` | `LayerObserver`, the interface the stress-field accumulator implements |
//!
//! The SIMD level of the bulk loop is an [`Isa`] token ([`crate::arch`]).

// Hot loops index several parallel arrays at once; iterator chains would obscure them.
#![allow(clippy::needless_range_loop)]

mod boundary;
mod buffers;
mod bulk;
mod checks;
mod dispatch;
mod loads;
mod observer;
mod outcome;
mod rows;
mod step;

pub use crate::arch::Isa;
pub use crate::lattice::Domain;
pub use bulk::PARALLEL_MIN_WIDTH;
pub use checks::{ContactAt, Diagnostics, TENSION_RTOL};
pub use outcome::{Accumulator, ForceSum, ForceXZ, Outcome, Profile, RowBalance, RowForces, Walls};

use crate::coarse_graining::{FieldAccumulator, FieldError};
use crate::rng::BlockRng;
use crate::rules::Kernel;
use crate::scenario::{Scenario, ScenarioError};
use step::Engine;
use thiserror::Error;

/// Errors raised while propagating forces.
#[derive(Debug, Error)]
pub enum PropagationError {
    /// The scenario failed validation.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A bond pointed out of a pile through its free surface (a geometry the validator should stop).
    #[error("layer {layer}: a force left the pile through its free surface at x = {x:.6}; make lattice.surface_slope larger than the bonds' reach")]
    LeftPile {
        /// Layer of the grain that pushed.
        layer: usize,
        /// Where the bond would have ended.
        x: f64,
    },
    /// The requested stress field cannot be recorded.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A noisy rule was given to the deterministic engine.
    #[error("rule parameters drawn per grain need the ensemble engine (forcelattice::ensemble); propagate() runs fixed rules only")]
    NoisyRule,
    /// A force became NaN or infinite: an overflow or a singular rule, never a result.
    #[error("a force became {what} at layer {layer}, x = {x:.6} ({detail}); stopping: this is an overflow or a degenerate rule, not a result. Check the load magnitudes (forces must stay far below 1e308) and the rule's parameters")]
    NonFinite {
        /// Layer of the grain where it first appeared.
        layer: usize,
        /// Position of that grain.
        x: f64,
        /// "NaN" or "infinite".
        what: &'static str,
        /// Which force.
        detail: String,
    },
    /// `tension = "forbid"` and a contact would pull.
    #[error("tension = \"forbid\": the grain at layer {layer}, x = {x:.6} would pull on its {contact} contact (force {force:.6e}, below -{rtol:e} times the layer's largest contact force); cohesionless grains cannot hold this load with this rule. Remove \"tension\": \"forbid\" to run anyway and count tensile contacts in diagnostics.tensile_contacts")]
    Tension {
        /// Layer of the grain.
        layer: usize,
        /// Position of the grain.
        x: f64,
        /// Which contact (down-left, down-right, vertical, row).
        contact: &'static str,
        /// The contact force magnitude (negative: pulling).
        force: f64,
        /// The relative tolerance ([`TENSION_RTOL`]).
        rtol: f64,
    },
    /// A point load does not fall on the lattice.
    #[error("load.point_loads[{index}]: x = {x} is outside layer {layer}, whose grains span [{min:.6}, {max:.6}]")]
    LoadOutside {
        /// Index in the scenario's list.
        index: usize,
        /// Requested position.
        x: f64,
        /// Requested layer.
        layer: usize,
        /// Leftmost grain.
        min: f64,
        /// Rightmost grain.
        max: f64,
    },
}

/// Run a scenario with the given kernels (right part, left/mirrored part) and generator.
///
/// Used by the ensemble (noisy kernels, one generator per realisation) and by the mean-response
/// theory (a linear kernel with averaged coefficients). The scenario must be valid.
pub fn propagate_with<K: Kernel>(
    domain: &Domain,
    sc: &Scenario,
    kernels: [K; 2],
    rng: Option<&mut BlockRng>,
) -> Result<Outcome, PropagationError> {
    let engine =
        Engine::new(domain, sc, kernels)?.observed_by(FieldAccumulator::for_scenario(sc, domain)?);
    finish_field(engine.run(rng)?)
}

/// [`propagate_with`] without the stress-field observer (the `field` of the outcome is `None`):
/// for callers that do not use it, such as the ensembles, which average profiles only. Saves the
/// coarse-graining work (the internal sample costs a few grain updates per grain it visits).
pub fn propagate_without_field<K: Kernel>(
    domain: &Domain,
    sc: &Scenario,
    kernels: [K; 2],
    rng: Option<&mut BlockRng>,
) -> Result<Outcome, PropagationError> {
    let engine = Engine::<K, FieldAccumulator>::new(domain, sc, kernels)?;
    Ok(engine.run(rng)?.0)
}

/// Check that every point load falls on the lattice (what [`propagate`] would refuse), without
/// running anything. Cost: one pass over each loaded layer.
pub fn check_point_loads(sc: &Scenario) -> Result<(), PropagationError> {
    let domain = Domain::new(sc);
    let mut placed = Vec::new();
    for (index, pl) in sc.load.point_loads.iter().enumerate() {
        loads::place_load(
            &domain,
            index,
            pl.layer,
            pl.x,
            [pl.fx, pl.fz],
            false,
            &mut placed,
        )?;
    }
    Ok(())
}

/// Run a validated scenario's deterministic propagation.
pub fn propagate(sc: &Scenario) -> Result<Outcome, PropagationError> {
    propagate_on(sc, Isa::detect())
}

/// [`propagate`] with the bulk loop compiled for the instruction-set level of `isa` (a token of a
/// level this CPU supports: [`Isa::available`] lists them). Every level gives the same bits; this
/// exists for tests and benchmarks.
pub fn propagate_on(sc: &Scenario, isa: Isa) -> Result<Outcome, PropagationError> {
    sc.validate()?;
    if sc.rule.is_noisy() {
        return Err(PropagationError::NoisyRule);
    }
    let domain = Domain::new(sc);
    dispatch::propagate_nominal(&domain, sc, isa)
}

/// The engine's internal force unit, in scenario units: the grain weight when grains have weight.
///
/// Internally every grain then weighs exactly 1, so the weight a column accumulates over the layers
/// is summed without the systematic rounding that adding the same non-dyadic weight (say 0.7) to a
/// large force causes layer after layer (a relative error growing like depth × 1e-16; see "Hard
/// cases" in the README). Loads are divided by the unit on the way in and results multiplied by it
/// on the way out: one rounding each, independent of depth. Falls back to 1 for weightless grains or
/// when a scaled load would not be finite.
pub fn force_unit(sc: &Scenario) -> f64 {
    let w = sc.load.grain_weight;
    if !(w.is_finite() && w > 0.0) {
        return 1.0;
    }
    let ok = |f: f64| (f / w).is_finite();
    let loads_ok = ok(sc.load.overload) && sc.load.point_loads.iter().all(|p| ok(p.fx) && ok(p.fz));
    if loads_ok {
        w
    } else {
        1.0
    }
}

/// The outcome of a run with its stress field, finished from the observer.
fn finish_field(
    (outcome, field): (Outcome, Option<FieldAccumulator>),
) -> Result<Outcome, PropagationError> {
    Ok(Outcome {
        field: field.map(FieldAccumulator::finish),
        ..outcome
    })
}
