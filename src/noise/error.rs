//! Why a noisy parameter or a q-model law was refused ([`NoiseError`]).

use super::ValidRange;

/// Why a noisy parameter was refused. Messages name the parameter, the value
/// or law given, and what would be accepted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NoiseError {
    /// The law itself is ill-formed (bounds reversed, negative std, …).
    #[error("parameter `{name}`: {reason}")]
    Malformed {
        /// Parameter name.
        name: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// A fixed value outside the valid range.
    #[error("parameter `{name}` = {value} is outside its valid range {range}")]
    OutOfRange {
        /// Parameter name.
        name: String,
        /// The value given.
        value: f64,
        /// The admissible values.
        range: ValidRange,
    },
    /// A bounded law whose support leaves the valid range.
    #[error(
        "parameter `{name}`: {law} has support [{lo}, {hi}], which leaves the valid range \
         {range}; choose bounds within {range}"
    )]
    SupportOutsideRange {
        /// Parameter name.
        name: String,
        /// The law given, as JSON.
        law: String,
        /// Lower end of its support.
        lo: f64,
        /// Upper end of its support.
        hi: f64,
        /// The admissible values.
        range: ValidRange,
    },
    /// A normal law that keeps too little mass inside the valid range.
    #[error(
        "parameter `{name}`: {law} truncated to the valid range {range} keeps only a fraction \
         {acceptance:.3e} of its probability (at least {min:e} is required); move the mean \
         inside {range} or reduce the std relative to its distance from the boundary, or use \
         a uniform or beta law"
    )]
    TruncationTooSevere {
        /// Parameter name.
        name: String,
        /// The law given, as JSON.
        law: String,
        /// The admissible values.
        range: ValidRange,
        /// Probability mass of the untruncated normal inside `range`.
        acceptance: f64,
        /// The minimum accepted ([`MIN_ACCEPTANCE`](super::MIN_ACCEPTANCE)).
        min: f64,
    },
    /// A law whose draws fall almost all outside the valid range (or are not finite), so the
    /// sampler could not draw from it: judged by a probe when the sampler is built.
    #[error(
        "parameter `{name}`: {law} gives a valid value in {range} for only {accepted} of {probed} \
         test draws (draws rounding onto an open end of the range, or not finite); the sampler \
         would spend nearly every draw redrawing. Use shape parameters nearer 1, a support \
         away from the open ends of {range}, or a fixed value"
    )]
    RejectedDraws {
        /// Parameter name.
        name: String,
        /// The law given, as JSON.
        law: String,
        /// The admissible values.
        range: ValidRange,
        /// Probe draws accepted.
        accepted: u32,
        /// Probe draws made.
        probed: u32,
    },
    /// The exact expectation of a coefficient under a law could not be computed.
    #[error(
        "the exact mean over the law {law} could not be computed: {reason}; use a law with a \
         narrower support or a fixed value"
    )]
    Expectation {
        /// The law, as JSON.
        law: String,
        /// Why (from the quadrature).
        reason: String,
    },
    /// q-model fractions that are not a valid law for the neighbour count.
    #[error("q-model fractions: {reason}")]
    Fractions {
        /// What is wrong and how to fix it.
        reason: String,
    },
}
