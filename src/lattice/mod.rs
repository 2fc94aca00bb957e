//! Lattice geometry: which grains exist in each layer, where they sit, and what bounds them.
//!
//! The bond directions fix the lattice (Δx/Δz = tan θ per bond): a rule's
//! [`LatticeShape`](crate::rules::LatticeShape) gives the spacing of grains within a layer and the
//! drift from one layer to the next, so that every bond ends on a grain. A domain is made of one
//! or two *parts*:
//!
//! - a periodic slab or a walled slab: one part, in real coordinates;
//! - a wedge: a right part (x ≥ 0, real coordinates) and a left part (x ≤ 0) stored in mirrored
//!   coordinates (x → −x). Sieved: the left part runs the mirror image of the rule (so in real space
//!   it is the same rule and the same lattice). Poured: the left part runs the rule itself in mirrored
//!   coordinates, i.e. the mirror image in real space;
//! - `symmetry = "half"`: only the right part; its partner across x = 0 is itself (a frictionless
//!   symmetry wall).
//!
//! **Centreline.** A site exactly at x = 0 belongs to both parts: each part holds one half of that
//! grain (half its weight, half its load) and applies its own rule to that half, so the centre grain
//! is the average of the two rules and mirror symmetry is exact. After each layer the two halves are
//! re-balanced so each holds half of the grain's total force. A bond that crosses x = 0 ends at a
//! point of the partner part; if no grain of the partner sits there (poured asymmetric wedges, where
//! the two halves' lattices do not coincide) its force is shared between the two grains on either side
//! of that point in proportion to proximity (linear split), which conserves the force and its moment.
//! The footprint of this treatment is the band |x| < spacing, fixed in width, so its share of the pile
//! shrinks as 1/depth, but the sites there do not converge; `lattice.centreline = "centre_grain"`
//! (the engine's `centreline.rs`) hands the force to a virtual grain on x = 0 instead, whose
//! site-wise error shrinks with depth (docs/continuum.md).
//!
//! Files: `part.rs` (a part's extent, ends and positions), `row.rs` (the sites of one layer of a
//! part), `domain.rs` (the parts of a scenario's domain, and loads placed on its grains),
//! `wall.rs` (frictional walls: a wall grain's contact at the wall friction angle), `strata.rs`
//! (the interface between two strata: forces moved from one lattice onto another).

mod domain;
mod part;
mod row;
pub mod strata;
pub mod wall;

pub use domain::Domain;
pub(crate) use domain::PlacedLoad;
pub use part::{Band, Extent, HighEnd, LowEnd, Part};
pub use row::Row;

/// Tolerance, in units of the spacing, for deciding that a position is on a site or a boundary.
pub const SITE_EPS: f64 = 1e-9;

/// Mirror a force vector (x → −x).
#[inline]
pub fn mirror(f: [f64; 2]) -> [f64; 2] {
    [-f[0], f[1]]
}
