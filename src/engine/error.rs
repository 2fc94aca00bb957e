//! What can stop a propagation: [`PropagationError`].

use crate::coarse_graining::FieldError;
use crate::scenario::ScenarioError;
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
    /// The front end asked the run to stop ([`crate::interrupt`]: Ctrl-C in Python).
    #[error("interrupted at layer {layer}: the run was stopped before it finished")]
    Interrupted {
        /// The layer about to be stepped.
        layer: usize,
    },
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
        /// The relative tolerance ([`super::TENSION_RTOL`]).
        rtol: f64,
    },
    /// A buffer could not be allocated (a run forced past its estimate on a machine without the
    /// memory).
    #[error("out of memory: cannot allocate {what} ({bytes} bytes); reduce lattice.width or the lattice's depth")]
    OutOfMemory {
        /// Which buffer.
        what: &'static str,
        /// Its size.
        bytes: usize,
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
    /// A point load on a periodic slab so far out that its position no longer names a grain.
    #[error("load.point_loads[{index}]: x = {x:e} is too far from the periodic slab to name one grain (the ring wraps x modulo its period, but the spacing {spacing} is below the rounding of x); give x within the slab")]
    LoadUnresolvable {
        /// Index in the scenario's list.
        index: usize,
        /// Requested position.
        x: f64,
        /// Grain spacing.
        spacing: f64,
    },
}
