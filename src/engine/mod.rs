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
//! | `mod.rs` | the entry points ([`propagate`], [`propagate_with`], ...) |
//! | `error.rs` | [`PropagationError`] |
//! | `dispatch.rs` | from a scenario to a monomorphised engine: the rule registry hands its kernels to a visitor |
//! | `step.rs` | the `Engine`: its state and the layer loop (stepping one part of a layer) |
//! | `blocked.rs` | temporal blocking of wide rows: tiles of columns taken through several layers in L2 |
//! | `block_sizes.rs` | what the engine holds of the blocked path: block sizes, tile scratch, back-off |
//! | `buffers.rs` | `Buf`: the double buffers of incident forces, with deferred clearing; `EnginePool`: buffers and kernels kept from run to run (ensemble workers) |
//! | `bulk.rs` | the hot loop: the gather-form bulk of a row, and the vectorised contact folds |
//! | `boundary.rs` | deposits beyond a row's ends: walls, centreline (linear split), periodic wrap |
//! | `centreline.rs` | the centre-grain junction of a poured wedge (`lattice.centreline = "centre_grain"`) and the forces it holds for lines not started yet |
//! | `loads.rs` | point loads and overload placed on grains, a grain's own load |
//! | `rows.rs` | Trollope's horizontal row forces (sweep, ends, recorded layers) |
//! | `checks.rs` | per-layer contact checks: tension, NaN/infinity (found: [`Diagnostics`]) |
//! | `outcome.rs` | what a run produces: [`Outcome`], [`Profile`], [`Diagnostics`], sums |
//! | `observer.rs` | `LayerObserver`, the interface the stress-field accumulator implements |
//! | `stage.rs` | strata: one run per stratum, seeded with the forces and sums the stratum above left |
//! | `region.rs` | a stratum with a core (the plastic cone): two engines side by side per layer, the forces crossing the core's edge moved by the linear split |
//!
//! The SIMD level of the bulk loop is an [`Isa`] token ([`crate::arch`]).

// Hot loops index several parallel arrays at once; iterator chains would obscure them.
#![allow(clippy::needless_range_loop)]

mod block_sizes;
mod blocked;
mod boundary;
mod buffers;
mod bulk;
mod centreline;
mod checks;
mod dispatch;
mod error;
mod loads;
mod observer;
mod outcome;
mod region;
mod row_run;
mod rows;
mod stage;
mod step;

pub use crate::arch::Isa;
pub use crate::lattice::Domain;
pub(crate) use buffers::EnginePool;
pub use bulk::PARALLEL_MIN_WIDTH;
pub use error::PropagationError;
pub use loads::force_unit;
pub use outcome::{
    Accumulator, ContactAt, Diagnostics, ForceSum, ForceXZ, Outcome, Profile, RowBalance,
    RowForces, Walls, TENSION_RTOL,
};

use crate::coarse_graining::FieldAccumulator;
use crate::rng::BlockRng;
use crate::rules::Kernel;
use crate::scenario::Valid;
use observer::with_field;
use step::Engine;

/// Run a scenario with the given kernels (right part, left/mirrored part) and generator.
///
/// Used by the ensemble (noisy kernels, one generator per realisation) and by the mean-response
/// theory (a linear kernel with averaged coefficients). `domain` is [`Domain::new`] of `sc`.
pub fn propagate_with<K: Kernel>(
    domain: &Domain,
    sc: &Valid,
    kernels: [K; 2],
    rng: Option<&mut BlockRng>,
) -> Result<Outcome, PropagationError> {
    let engine =
        Engine::new(domain, sc, kernels)?.observed_by(FieldAccumulator::for_scenario(sc, domain)?);
    with_field(engine.run(rng)?)
}

/// [`propagate_with`] without the stress-field observer (the `field` of the outcome is `None`):
/// for callers that do not use it, such as the ensembles, which average profiles only. Saves the
/// coarse-graining work (the internal sample costs a few grain updates per grain it visits).
pub fn propagate_without_field<K: Kernel>(
    domain: &Domain,
    sc: &Valid,
    kernels: [K; 2],
    rng: Option<&mut BlockRng>,
) -> Result<Outcome, PropagationError> {
    let engine = Engine::<K, FieldAccumulator>::new(domain, sc, kernels)?;
    Ok(engine.run(rng)?.0)
}

/// [`propagate_without_field`] with the row buffers and the kernels of the previous run in
/// `pool` (an ensemble worker's: same scenario, same rule), which keeps this run's for the next.
/// Same bits as a run from fresh buffers.
pub(crate) fn propagate_pooled<K: Kernel>(
    domain: &Domain,
    sc: &Valid,
    kernels: [K; 2],
    rng: Option<&mut BlockRng>,
    pool: &mut EnginePool,
) -> Result<Outcome, PropagationError> {
    let kernels = pool.take_kernels::<K>().unwrap_or(kernels);
    let engine = Engine::<K, FieldAccumulator>::new_in(domain, sc, kernels, pool)?;
    Ok(engine.run_in(rng, pool)?.0)
}

/// Check that every point load falls on the lattice (what [`propagate`] would refuse), without
/// running anything. Cost: one pass over each loaded layer.
pub fn check_point_loads(sc: &Valid) -> Result<(), PropagationError> {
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

/// Run a valid scenario's deterministic propagation.
pub fn propagate(sc: &Valid) -> Result<Outcome, PropagationError> {
    propagate_on(sc, Isa::detect())
}

/// [`propagate`] with the bulk loop compiled for the instruction-set level of `isa` (a token of a
/// level this CPU supports: [`Isa::available`] lists them). Every level gives the same bits; this
/// exists for tests and benchmarks.
pub fn propagate_on(sc: &Valid, isa: Isa) -> Result<Outcome, PropagationError> {
    if sc.rule.is_noisy() {
        return Err(PropagationError::NoisyRule);
    }
    if !sc.strata.is_empty() {
        return stage::propagate_strata(sc, isa);
    }
    let domain = Domain::new(sc);
    dispatch::propagate_nominal(&domain, sc, isa)
}
