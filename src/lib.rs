//! forcelattice: discrete force-transfer lattice models of granular matter.
#![deny(missing_docs)]

pub mod catalog;
pub mod continuum;
pub mod ensemble;
pub mod lattice;
pub mod mean_response;
pub mod noise;
pub mod pictures;
pub mod plot;
pub mod propagation;
pub mod report;
pub mod rng;
pub mod rules;
pub mod scenario;
