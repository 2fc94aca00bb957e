//! Force-transfer rules: how one grain splits the force it receives among its lower neighbours.
//!
//! # How a rule is put together
//! Each rule lives in one folder (`two_neighbour/`, `three_neighbour/`, `trollope/`, `q_model/`):
//! its scenario spec struct (the `rule` object of a scenario file) with its [`Rule`] impl
//! (parameters and their ranges, validation, nominal values, lattice shape, mirror symmetry,
//! kernels, continuum limit, point-load rays, mean-response coefficients, conditioning,
//! catalogue entry) in `mod.rs`, the deterministic [`Kernel`] in `kernel.rs`, the noisy kernels in
//! `noisy.rs`, the continuum limit in `continuum.rs`. [`registry`] is the one place that names
//! every rule: [`RuleSpec`] wraps one spec per kind and forwards to its [`Rule`] impl; the engine,
//! theory, ensemble and pictures reach rules only through it. See docs/adding-a-rule.md.
//!
//! # Continuum limits (what `theory` uses)
//! | rule | continuum model used |
//! |---|---|
//! | symmetric, asymmetric | OSL, `η = tanθL tanθR`, `μ = tanθR − tanθL` (wedge by characteristics) |
//! | three_neighbour | OSL with `η = c0²`, `μ = 0`; point response: lattice rays at `±c0` per layer with variance `a/2` columns² per layer |
//! | trollope | three characteristics (two diagonals, the rows) integrated from the free surface |
//! | q_model | uniform slab only; point response: a single peak with the exact drift and variance of its random walk |
//!
//! # Kernels
//! Every kernel is a small `Clone` struct implementing [`Kernel`]. The propagation engine is generic
//! over the kernel, so each rule is monomorphised: the rule is chosen once per run, never per grain
//! ([`RuleSpec::with_kernel`] hands the kernels to a [`KernelVisitor`]).
//!
//! All kernels work in a part's *own space*: the right half of a wedge uses real coordinates, the
//! left half of a poured wedge works in mirrored coordinates (x → −x), so one kernel serves both.
//! A kernel sees the *incident* force on a grain (vector sum of the contact forces pushed onto it by
//! the grains above) and the grain's *own load* (its weight plus any external load on it), and returns
//! the force vectors it pushes onto each lower neighbour.

pub mod conditioning;
mod kernel;
pub mod lanes;
mod linear;
pub mod registry;
pub mod rule;

pub mod q_model;
pub mod three_neighbour;
pub mod trollope;
pub mod two_neighbour;

pub use kernel::{Block, Checks, Kernel, LatticeShape, BLOCK, BLOCK_CAP};
pub use linear::{expect2, LinearCoefs, LinearKernel};
pub use q_model::{NoisyQModel, QModel, QModel2, QModel3, QModelSpec};
pub use registry::{NoisyPlan, RuleSpec, KINDS};
pub use rule::{KernelVisitor, Rule, RuleError, Scene};
pub use three_neighbour::{
    NoisyAlphaThreeNeighbour, NoisyThreeNeighbour, ThreeNeighbour, ThreeNeighbourLattice,
    ThreeNeighbourSpec,
};
pub use trollope::{
    trollope_wedge_base_profile, trollope_wedge_stress, trollope_wedge_szz, NoisyTrollope,
    Trollope, TrollopeModel, TrollopeRectified, TrollopeRectifiedSpec, TrollopeSpec,
    TrollopeStress,
};
pub use two_neighbour::{AsymmetricSpec, NoisyTwoNeighbour, SymmetricSpec, TwoNeighbour};

/// A force vector `[fx, fz]` (z down, compression positive).
pub type Force = [f64; 2];

/// Grow `v` to at least `n` entries (zeros): the noisy kernels' per-row coefficient arrays.
pub(crate) fn ensure(v: &mut Vec<f64>, n: usize) {
    if v.len() < n {
        v.resize(n, 0.0);
    }
}
