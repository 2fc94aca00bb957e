//! forcelattice: discrete force-transfer lattice models of granular matter.
#![deny(missing_docs)]

pub mod continuum;
pub mod lattice;
pub mod limits;
pub mod noise;
pub mod pictures;
pub mod plot;
pub mod propagation;
pub mod report;
pub mod rng;
pub mod rules;
pub mod scenario;
