//! forcelattice: discrete force-transfer lattice models of granular matter.
#![deny(missing_docs)]

pub mod plot;
