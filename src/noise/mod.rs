//! Per-grain noise: rule parameters drawn independently for every grain.
//!
//! A rule parameter in a scenario file is either a plain number or a
//! distribution ([`Param`]); the q-model's load fractions have their own forms
//! ([`QParam`]). Before a run each parameter is checked against its valid range
//! ([`ValidRange`]) and turned into a prepared [`Sampler`] (or
//! [`FractionSampler`]) that fills a whole layer of grains at once from a
//! generator ([`crate::rng::LatticeRng`], or the ensembles' [`crate::rng::BlockRng`]).
//!
//! The ensemble-mean theory needs the *exact* statistics of the law actually
//! sampled, so every sampler also reports [`Sampler::mean`],
//! [`Sampler::variance`] and [`Sampler::expect`] (E\[g(X)\] by quadrature).
//!
//! The code is split by concept: `range.rs` (valid ranges), `param.rs` (a parameter's law and
//! its JSON), `sampler.rs` (validation by the truncation rule, sampling, exact statistics),
//! `fractions.rs` (q-model fractions) and `error.rs`; the quadrature and special functions
//! come from [`crate::numerics`].
//!
//! # Truncation rule
//!
//! * A fixed number must lie inside the valid range.
//! * `uniform` and `beta` laws have bounded support, which must lie inside the
//!   valid range: a support reaching outside it is an error, never silently
//!   clipped. A support endpoint may *coincide* with an open end of the range
//!   (for example `k ~ uniform[0, 1]` with `k ∈ (0, 1]`): that end has
//!   probability zero under the law, and the sampler redraws the (measure-zero)
//!   event of hitting it exactly, so samples always lie strictly inside.
//! * A `normal` law is **truncated to the valid range**: the sampled law is the
//!   normal density conditioned on the valid range, sampled by rejection (draw
//!   from the untruncated normal, redraw until inside). It is refused when the
//!   retained probability mass is below [`MIN_ACCEPTANCE`] (the mean far outside
//!   the range, or the std tiny next to the distance to it), since the law would
//!   then be a boundary artefact rather than the requested normal. `mean()`,
//!   `variance()` and `expect()` describe the truncated law.

mod bounded;
mod error;
mod fractions;
mod param;
mod range;
mod sampler;

pub use bounded::{MAX_DRAWS, PROBE_DRAWS, PROBE_MIN_ACCEPTED};
pub use error::NoiseError;
pub use fractions::{
    fill_simplex3, unit_interval, FractionSampler, QParam, Q_RANGE, SUM_TOLERANCE,
};
pub use param::Param;
pub use range::ValidRange;
pub use sampler::{Sampler, UniformF64, MIN_ACCEPTANCE};

#[cfg(test)]
mod tests;
