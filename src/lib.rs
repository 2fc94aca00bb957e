//! forcelattice: discrete force-transfer lattice models of granular matter.
//!
//! Grain by grain, layer by layer, forces travel down a two-dimensional packing by the local
//! rules of Cates, Wittmer, Bouchaud & Claudin (Phil. Trans. R. Soc. A 356, 1998, Appendix B):
//! the symmetric and asymmetric two-neighbour rules, the three-neighbour rule, Trollope's rule
//! (and its rectified variant) and the scalar q-model. [`continuum`] holds the OSL theory the
//! lattice is compared with; [`pictures`] draws the comparison.
//!
//! # From Rust
//!
//! A scenario is JSON (the same files `forcelattice run` reads). Validating it gives a
//! [`scenario::Valid`], the only kind of scenario the engine, the ensembles and the theory take;
//! [`engine::propagate`] runs a deterministic one, [`ensemble::run`] and [`ensemble::finish`] a
//! noisy one.
//!
//! ```
//! use forcelattice::scenario::Scenario;
//! use forcelattice::{continuum, engine, ensemble, pictures};
//!
//! // A pile poured from a point: the asymmetric rule, mirrored at the centreline.
//! let sc = Scenario::from_json_str(r#"{
//!     "name": "poured",
//!     "lattice": {"kind": "wedge", "layers": 60, "surface_slope": 1.7320508075688772,
//!                 "construction": "poured"},
//!     "rule": {"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}
//! }"#).unwrap().validate().unwrap();
//! let out = engine::propagate(&sc).unwrap();
//! // Every grain's weight reaches the support.
//! let [_, fz] = out.base.total();
//! assert!((fz - out.total_load.fz).abs() < 1e-9 * out.total_load.fz);
//! // The continuum solution has a dip under the apex (μ = tan θR − tan θL < 0).
//! let h = 60.0;
//! let szz = pictures::continuum_wedge_base(&sc, &[0.0, 0.3 * 1.7320508075688772 * h]).unwrap();
//! assert!(szz[0] < szz[1]);
//! # let _ = continuum::OslModel::asymmetric(0.7, 0.2);
//!
//! // A noisy rule: α drawn per grain; 20 realisations of a point-load response.
//! let noisy = Scenario::from_json_str(r#"{
//!     "lattice": {"kind": "slab", "width": 61, "layers": 20},
//!     "rule": {"kind": "three_neighbour", "theta_deg": 45, "alpha": {"uniform": [0, 2]}},
//!     "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
//!     "seed": 1, "samples": 20
//! }"#).unwrap().validate().unwrap();
//! let opts = ensemble::EnsembleOptions { threads: 1, shard: None, checkpoint: None };
//! let partial = ensemble::run(&noisy, &opts, None).unwrap();
//! let e = ensemble::finish(&noisy, &partial).unwrap();
//! assert_eq!(e.samples, 20);
//! let mean = &e.outcome.base.sigma_zz;                 // ensemble mean
//! let err = e.outcome.base.sigma_zz_stderr.as_ref().unwrap(); // its standard error
//! assert_eq!(mean.len(), err.len());
//! ```
//!
//! To write the pictures of a run as the command line does, see [`pictures::write_pictures`].
#![deny(missing_docs)]

pub mod app;
pub mod arch;
mod arrays;
pub mod base_summary;
pub mod catalog;
pub mod coarse_graining;
pub mod comparison;
pub mod continuum;
pub mod engine;
pub mod ensemble;
pub mod export;
pub mod finite;
pub mod input;
pub mod interrupt;
pub mod io;
pub mod lattice;
pub mod limits;
pub mod mean_response;
pub mod noise;
pub mod numerics;
pub mod pictures;
pub mod report;
pub mod rng;
pub mod rules;
pub mod scenario;
pub mod three_d;
/// `forcelattice sweep` (moved to [`mod@app::sweep`]).
pub use app::sweep;
pub mod theory;
pub mod units;
