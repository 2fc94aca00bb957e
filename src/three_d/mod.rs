//! Three-dimensional lattices (issue 18): slabs, sieved and poured cones of triangular (ABC) or square
//! stacking, the symmetric vector rule and the q-model on them, streamed layer by layer.
//!
//! | file | what |
//! |---|---|
//! | `geometry.rs` | a stacking's sites, bonds and per-layer offsets |
//! | `domain.rs` | which sites each layer holds (slab cell, cone disc), as rows |
//! | `kernels.rs` | the rules, one row of grains at a time: `Symmetric3`, `QFixed`, `QNoisy` |
//! | `engine.rs` | the streaming, double-buffered engine with light-cone windows |
//! | `poured.rs` | poured cones: the azimuth-oriented asymmetric rule, bonds shared by barycentric weights |
//! | `rays.rs` | the exact three-ray continuum limit and the sieved cone's base |
//! | `osl.rs` | the OSL cone theory of a cone run (the rule's closure) and the rings against it |
//! | `run.rs` | a validated scenario through the engine; rings, theory, comparison, statistics |
//! | `report.rs` | result.json of a 3D run and its `.npy` tables |
//! | `pictures.rs` | the base map and the radial profile against theory |
//!
//! The scenario type is [`crate::scenario::three_d`]; `app::run3d` writes a run's files.

pub mod domain;
pub mod engine;
pub mod geometry;
pub mod kernels;
pub mod osl;
pub mod pictures;
pub mod poured;
pub mod rays;
pub mod report;
pub mod run;

pub use run::{compute, Run3d, Run3dError};
