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

use std::fmt;

use rand::distr::Uniform;
use rand_distr::{Beta, Distribution, Exp1, Gamma, Normal};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

use crate::numerics::quadrature::{adaptive_legendre, gauss_jacobi_beta};
use crate::numerics::special::{normal_mass, std_normal_pdf};
use crate::rng::Draws;

/// Smallest probability mass a truncated normal may keep inside its valid
/// range; below it the parameter is refused (rejection would also need more
/// than 1/MIN_ACCEPTANCE draws per sample).
pub const MIN_ACCEPTANCE: f64 = 1e-3;

/// Tolerance on `|Σ q_i − 1|` for explicit q-model fractions.
pub const SUM_TOLERANCE: f64 = 1e-12;

/// Valid range of the q-model fraction q (and of each explicit fraction).
pub const Q_RANGE: ValidRange = ValidRange::closed(0.0, 1.0);

// ---------------------------------------------------------------------------
// Valid ranges
// ---------------------------------------------------------------------------

/// The interval of admissible values of a rule parameter, each end open or
/// closed: θ ∈ (0°, 90°) is [`ValidRange::open(0.0, 90.0)`](ValidRange::open),
/// k ∈ (0, 1] is [`ValidRange::left_open(0.0, 1.0)`](ValidRange::left_open),
/// α ≥ 0 is [`ValidRange::at_least(0.0)`](ValidRange::at_least), q ∈ \[0, 1\]
/// is [`ValidRange::closed(0.0, 1.0)`](ValidRange::closed).
///
/// An infinite end is always open. The constructors panic if `lo < hi` fails
/// (ranges are constants of the code, so that is a programming error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidRange {
    lo: f64,
    hi: f64,
    lo_open: bool,
    hi_open: bool,
}

impl ValidRange {
    /// The range from `lo` to `hi` with the given openness of each end.
    ///
    /// # Panics
    /// If `lo < hi` does not hold (including NaN ends).
    pub const fn new(lo: f64, hi: f64, lo_open: bool, hi_open: bool) -> Self {
        assert!(lo < hi, "ValidRange needs lo < hi");
        ValidRange {
            lo,
            hi,
            lo_open: lo_open || lo == f64::NEG_INFINITY,
            hi_open: hi_open || hi == f64::INFINITY,
        }
    }
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self::new(lo, hi, false, false)
    }
    /// `(lo, hi)`.
    pub const fn open(lo: f64, hi: f64) -> Self {
        Self::new(lo, hi, true, true)
    }
    /// `(lo, hi]`.
    pub const fn left_open(lo: f64, hi: f64) -> Self {
        Self::new(lo, hi, true, false)
    }
    /// `[lo, hi)`.
    pub const fn right_open(lo: f64, hi: f64) -> Self {
        Self::new(lo, hi, false, true)
    }
    /// `[lo, +∞)`.
    pub const fn at_least(lo: f64) -> Self {
        Self::new(lo, f64::INFINITY, false, true)
    }
    /// `(lo, +∞)`.
    pub const fn greater_than(lo: f64) -> Self {
        Self::new(lo, f64::INFINITY, true, true)
    }
    /// The whole real line `(−∞, +∞)`.
    pub const REAL: ValidRange = ValidRange::new(f64::NEG_INFINITY, f64::INFINITY, true, true);

    /// Lower end.
    pub fn lo(&self) -> f64 {
        self.lo
    }
    /// Upper end.
    pub fn hi(&self) -> f64 {
        self.hi
    }
    /// Whether the lower end is excluded.
    pub fn lo_open(&self) -> bool {
        self.lo_open
    }
    /// Whether the upper end is excluded.
    pub fn hi_open(&self) -> bool {
        self.hi_open
    }
    /// Whether `x` is an admissible value (NaN never is).
    pub fn contains(&self, x: f64) -> bool {
        let above = if self.lo_open {
            x > self.lo
        } else {
            x >= self.lo
        };
        let below = if self.hi_open {
            x < self.hi
        } else {
            x <= self.hi
        };
        above && below
    }
    /// Whether a law whose support is the closed interval `[a, b]` (a ≤ b) is
    /// admissible: `[a, b]` lies in the closure of the range, and if `a < b` it
    /// may touch an open end (a probability-zero event the sampler redraws); a
    /// point support must be a valid value itself.
    fn admits_support(&self, a: f64, b: f64) -> bool {
        if a == b {
            return self.contains(a);
        }
        a >= self.lo && b <= self.hi && a.is_finite() && b.is_finite()
    }
    /// Closed floating-point bounds equivalent to the range: `x` is admissible
    /// iff `lo_c <= x <= hi_c`.
    fn closed_bounds(&self) -> (f64, f64) {
        let lo = if self.lo_open {
            next_up(self.lo)
        } else {
            self.lo
        };
        let hi = if self.hi_open {
            next_down(self.hi)
        } else {
            self.hi
        };
        (lo, hi)
    }
}

impl fmt::Display for ValidRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let end = |x: f64| {
            if x == f64::INFINITY {
                "+inf".to_string()
            } else if x == f64::NEG_INFINITY {
                "-inf".to_string()
            } else {
                format!("{x}")
            }
        };
        write!(
            f,
            "{}{}, {}{}",
            if self.lo_open { '(' } else { '[' },
            end(self.lo),
            end(self.hi),
            if self.hi_open { ')' } else { ']' }
        )
    }
}

/// The next representable f64 above `x` (for finite or −∞ `x`).
fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let bits = x.to_bits();
    f64::from_bits(if x > 0.0 { bits + 1 } else { bits - 1 })
}

/// The next representable f64 below `x`.
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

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
        /// The minimum accepted ([`MIN_ACCEPTANCE`]).
        min: f64,
    },
    /// q-model fractions that are not a valid law for the neighbour count.
    #[error("q-model fractions: {reason}")]
    Fractions {
        /// What is wrong and how to fix it.
        reason: String,
    },
}

// ---------------------------------------------------------------------------
// Param
// ---------------------------------------------------------------------------

/// A rule parameter: a fixed number, or a law drawn independently per grain.
///
/// JSON forms (serialisation writes the same forms back):
///
/// | form | JSON |
/// | --- | --- |
/// | fixed | `0.3` |
/// | uniform on \[lo, hi\] | `{"uniform": [lo, hi]}` |
/// | normal (truncated to the valid range) | `{"normal": {"mean": m, "std": s}}` |
/// | beta(a, b) scaled to \[lo, hi\] | `{"beta": {"a": a, "b": b, "lo": lo, "hi": hi}}` |
///
/// In the beta form `lo` and `hi` may be omitted (default 0 and 1); they are
/// always written back. Unknown fields are rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Param {
    /// The same value for every grain.
    Fixed(f64),
    /// Uniform on `[lo, hi]`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Normal with the given mean and standard deviation, truncated to the
    /// parameter's valid range.
    Normal {
        /// Mean of the untruncated normal.
        mean: f64,
        /// Standard deviation of the untruncated normal.
        std: f64,
    },
    /// `lo + (hi − lo)·Y` with `Y ~ Beta(a, b)` on \[0, 1\].
    Beta {
        /// First shape parameter (> 0): behaviour at `lo`.
        a: f64,
        /// Second shape parameter (> 0): behaviour at `hi`.
        b: f64,
        /// Lower end of the support.
        lo: f64,
        /// Upper end of the support.
        hi: f64,
    },
}

const PARAM_SHAPES: &str = "a number (e.g. 0.3), {\"uniform\": [lo, hi]}, \
    {\"normal\": {\"mean\": m, \"std\": s}} or \
    {\"beta\": {\"a\": a, \"b\": b, \"lo\": lo, \"hi\": hi}} (lo, hi default to 0, 1)";

/// The object forms of [`Param`], as serde sees them.
#[derive(Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
enum LawRepr {
    Uniform([f64; 2]),
    Normal {
        mean: f64,
        std: f64,
    },
    Beta {
        a: f64,
        b: f64,
        #[serde(default)]
        lo: f64,
        #[serde(default = "one")]
        hi: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl Param {
    /// Whether every grain gets the same value (a fixed number, a uniform law
    /// with `lo == hi`, or a normal with `std == 0`), so callers can skip the
    /// RNG entirely.
    pub fn is_fixed(&self) -> bool {
        match *self {
            Param::Fixed(_) => true,
            Param::Uniform { lo, hi } => lo == hi,
            Param::Normal { std, .. } => std == 0.0,
            Param::Beta { .. } => false,
        }
    }

    /// Checks that the law is well formed, independently of any valid range.
    fn check_form(&self) -> Result<(), String> {
        let finite = |what: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(format!("{what} must be a finite number, got {x}"))
            }
        };
        match *self {
            Param::Fixed(x) => finite("the value", x),
            Param::Uniform { lo, hi } => {
                finite("uniform lo", lo)?;
                finite("uniform hi", hi)?;
                if lo > hi {
                    return Err(format!(
                        "uniform bounds must satisfy lo <= hi, got [{lo}, {hi}]; write \
                         {{\"uniform\": [{hi}, {lo}]}}"
                    ));
                }
                Ok(())
            }
            Param::Normal { mean, std } => {
                finite("normal mean", mean)?;
                finite("normal std", std)?;
                if std < 0.0 {
                    return Err(format!("normal std must be >= 0, got {std}"));
                }
                Ok(())
            }
            Param::Beta { a, b, lo, hi } => {
                for (what, x) in [
                    ("beta a", a),
                    ("beta b", b),
                    ("beta lo", lo),
                    ("beta hi", hi),
                ] {
                    finite(what, x)?;
                }
                if a <= 0.0 || b <= 0.0 {
                    return Err(format!(
                        "beta shape parameters must be > 0, got a = {a}, b = {b}"
                    ));
                }
                if lo >= hi {
                    return Err(format!(
                        "beta support must satisfy lo < hi, got [{lo}, {hi}]"
                    ));
                }
                Ok(())
            }
        }
    }

    /// Checks the parameter named `name` against its valid range, by the
    /// truncation rule of the module documentation.
    pub fn validate(&self, name: &str, range: ValidRange) -> Result<(), NoiseError> {
        self.sampler(name, range).map(|_| ())
    }

    /// Validates the parameter (see [`Param::validate`]) and prepares a
    /// sampler for it, to be built once per run.
    pub fn sampler(&self, name: &str, range: ValidRange) -> Result<Sampler, NoiseError> {
        self.check_form().map_err(|reason| NoiseError::Malformed {
            name: name.to_string(),
            reason,
        })?;
        let support_error = |lo: f64, hi: f64| NoiseError::SupportOutsideRange {
            name: name.to_string(),
            law: self.to_string(),
            lo,
            hi,
            range,
        };
        let fixed = |value: f64| {
            if range.contains(value) {
                Ok(Kind::Fixed(value))
            } else {
                Err(NoiseError::OutOfRange {
                    name: name.to_string(),
                    value,
                    range,
                })
            }
        };
        let kind = match *self {
            Param::Fixed(x) => fixed(x)?,
            Param::Uniform { lo, hi } if lo == hi => fixed(lo)?,
            Param::Normal { mean, std: 0.0 } => fixed(mean)?,
            Param::Uniform { lo, hi } => {
                if !range.admits_support(lo, hi) {
                    return Err(support_error(lo, hi));
                }
                Kind::Uniform {
                    dist: UniformF64::new_inclusive(lo, hi).ok_or_else(|| {
                        NoiseError::Malformed {
                            name: name.to_string(),
                            reason: format!("uniform [{lo}, {hi}]: not a finite, ordered range"),
                        }
                    })?,
                    accept: Accept::new(range, lo, hi),
                }
            }
            Param::Normal { mean, std } => {
                let mass = normal_mass((range.lo - mean) / std, (range.hi - mean) / std);
                if mass.is_nan() || mass < MIN_ACCEPTANCE {
                    return Err(NoiseError::TruncationTooSevere {
                        name: name.to_string(),
                        law: self.to_string(),
                        range,
                        acceptance: mass,
                        min: MIN_ACCEPTANCE,
                    });
                }
                let (lo_c, hi_c) = range.closed_bounds();
                Kind::Normal {
                    dist: Normal::new(mean, std).map_err(|e| NoiseError::Malformed {
                        name: name.to_string(),
                        reason: format!("normal(mean = {mean}, std = {std}): {e}"),
                    })?,
                    accept: Accept {
                        lo: lo_c,
                        hi: hi_c,
                        needed: range.lo.is_finite() || range.hi.is_finite(),
                    },
                    mean,
                    std,
                    mass,
                }
            }
            Param::Beta { a, b, lo, hi } => {
                if !range.admits_support(lo, hi) {
                    return Err(support_error(lo, hi));
                }
                Kind::Beta {
                    dist: Beta::new(a, b).map_err(|e| NoiseError::Malformed {
                        name: name.to_string(),
                        reason: format!("beta(a = {a}, b = {b}): {e}"),
                    })?,
                    lo,
                    hi,
                    width: hi - lo,
                    accept: Accept::new(range, lo, hi),
                }
            }
        };
        Ok(Sampler {
            param: *self,
            range,
            kind,
        })
    }

    /// Parses the JSON forms documented on [`Param`].
    fn from_json(v: &Value) -> Result<Param, String> {
        let p = match v {
            Value::Number(n) => Param::Fixed(
                n.as_f64()
                    .ok_or_else(|| format!("number {n} is not representable as f64"))?,
            ),
            Value::Object(map) => {
                if map.len() != 1 {
                    let keys: Vec<&str> = map.keys().map(String::as_str).collect();
                    return Err(format!(
                        "a distribution is an object with exactly one key (uniform, normal or \
                         beta), got keys {keys:?}; expected {PARAM_SHAPES}"
                    ));
                }
                let repr: LawRepr = serde_json::from_value(v.clone())
                    .map_err(|e| format!("{e}; expected {PARAM_SHAPES}"))?;
                match repr {
                    LawRepr::Uniform([lo, hi]) => Param::Uniform { lo, hi },
                    LawRepr::Normal { mean, std } => Param::Normal { mean, std },
                    LawRepr::Beta { a, b, lo, hi } => Param::Beta { a, b, lo, hi },
                }
            }
            other => {
                return Err(format!(
                    "invalid parameter {other}: expected {PARAM_SHAPES}"
                ))
            }
        };
        p.check_form()?;
        Ok(p)
    }
}

impl fmt::Display for Param {
    /// The JSON form, e.g. `{"uniform":[0.1,0.4]}`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match serde_json::to_string(self) {
            Ok(s) => f.write_str(&s),
            Err(_) => write!(f, "{self:?}"),
        }
    }
}

impl Serialize for Param {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            Param::Fixed(x) => s.serialize_f64(x),
            Param::Uniform { lo, hi } => LawRepr::Uniform([lo, hi]).serialize(s),
            Param::Normal { mean, std } => LawRepr::Normal { mean, std }.serialize(s),
            Param::Beta { a, b, lo, hi } => LawRepr::Beta { a, b, lo, hi }.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Param {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        Param::from_json(&v).map_err(D::Error::custom)
    }
}

// ---------------------------------------------------------------------------
// Sampler
// ---------------------------------------------------------------------------

/// Closed acceptance bounds; `needed` is false when no draw can fall outside.
#[derive(Debug, Clone, Copy)]
struct Accept {
    lo: f64,
    hi: f64,
    needed: bool,
}

impl Accept {
    /// Acceptance for a law with support `[a, b]` inside the closure of
    /// `range`: a check is needed only where the support touches an open end.
    fn new(range: ValidRange, a: f64, b: f64) -> Accept {
        let (lo, hi) = range.closed_bounds();
        Accept {
            lo,
            hi,
            needed: (range.lo_open && a <= range.lo) || (range.hi_open && b >= range.hi),
        }
    }
    #[inline(always)]
    fn ok(&self, x: f64) -> bool {
        x >= self.lo && x <= self.hi
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Fixed(f64),
    Uniform {
        dist: UniformF64,
        accept: Accept,
    },
    Normal {
        dist: Normal<f64>,
        accept: Accept,
        mean: f64,
        std: f64,
        mass: f64,
    },
    Beta {
        dist: Beta<f64>,
        lo: f64,
        hi: f64,
        width: f64,
        accept: Accept,
    },
}

/// Uniform law on `[lo, hi]`, sampled exactly as `rand`'s `Uniform::new_inclusive(lo, hi)`
/// (rand 0.10): 52 random bits make `v ∈ [0, 1)`, the draw is `v · scale + low`, with `scale` the
/// largest value for which the draw never exceeds `hi`. Written out so that a whole layer can be
/// filled from raw 64-bit values in one vectorised loop ([`Draws::fill_map`]); a test checks it
/// against `rand`'s sampler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformF64 {
    low: f64,
    scale: f64,
}

impl UniformF64 {
    /// The law on `[lo, hi]` (`None` unless both are finite, `lo ≤ hi` and `hi − lo` is finite).
    pub fn new_inclusive(lo: f64, hi: f64) -> Option<UniformF64> {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi && (hi - lo).is_finite()) {
            return None;
        }
        let max_rand = 1.0 - f64::EPSILON;
        let mut scale = (hi - lo) / max_rand;
        while scale * max_rand + lo > hi {
            scale = f64::from_bits(scale.to_bits() - 1);
        }
        Some(UniformF64 { low: lo, scale })
    }

    /// The draw made from the 64 random bits `u`.
    #[inline(always)]
    pub fn from_bits(&self, u: u64) -> f64 {
        let v = f64::from_bits((u >> 12) | 0x3FF0_0000_0000_0000) - 1.0;
        v * self.scale + self.low
    }
}

/// A validated [`Param`] prepared for sampling over a whole run, with the
/// exact statistics of the law it samples (the truncated law for a normal).
#[derive(Debug, Clone, Copy)]
pub struct Sampler {
    param: Param,
    range: ValidRange,
    kind: Kind,
}

/// Draws from `draw` until `accept` holds (a no-op loop when not needed).
#[inline(always)]
fn draw_accepted(accept: Accept, mut draw: impl FnMut() -> f64) -> f64 {
    loop {
        let x = draw();
        if accept.ok(x) {
            return x;
        }
    }
}

impl Sampler {
    /// A sampler that always gives `v` (and never touches a generator).
    pub fn fixed(v: f64) -> Sampler {
        Param::Fixed(v)
            .sampler("fixed", ValidRange::REAL)
            .expect("a finite fixed value is valid on the real line")
    }

    /// The parameter this sampler was built from.
    pub fn param(&self) -> Param {
        self.param
    }
    /// The valid range it was validated against.
    pub fn range(&self) -> ValidRange {
        self.range
    }
    /// Whether every draw gives the same value (no RNG is used then).
    pub fn is_fixed(&self) -> bool {
        matches!(self.kind, Kind::Fixed(_))
    }
    /// The value of a fixed parameter.
    pub fn fixed_value(&self) -> Option<f64> {
        match self.kind {
            Kind::Fixed(x) => Some(x),
            _ => None,
        }
    }
    /// Probability mass of the untruncated law inside the valid range: below 1
    /// only for a truncated normal (expected draws per sample = 1/acceptance).
    pub fn acceptance(&self) -> f64 {
        match self.kind {
            Kind::Normal { mass, .. } => mass,
            _ => 1.0,
        }
    }
    /// The closed interval containing all samples (infinite ends possible for
    /// a normal on an unbounded range).
    pub fn support(&self) -> (f64, f64) {
        match self.kind {
            Kind::Fixed(x) => (x, x),
            Kind::Uniform { .. } => match self.param {
                Param::Uniform { lo, hi } => (lo, hi),
                _ => unreachable!("uniform sampler from a uniform param"),
            },
            Kind::Normal { .. } => (self.range.lo, self.range.hi),
            Kind::Beta { lo, hi, .. } => (lo, hi),
        }
    }

    /// One draw. Consumes no randomness for a fixed parameter.
    #[inline]
    pub fn sample<R: Draws>(&self, rng: &mut R) -> f64 {
        match self.kind {
            Kind::Fixed(x) => x,
            Kind::Uniform { dist, accept } => {
                if accept.needed {
                    draw_accepted(accept, || dist.from_bits(rng.next_u64()))
                } else {
                    dist.from_bits(rng.next_u64())
                }
            }
            Kind::Normal { dist, accept, .. } => {
                if accept.needed {
                    draw_accepted(accept, || dist.sample(rng))
                } else {
                    dist.sample(rng)
                }
            }
            Kind::Beta {
                dist,
                lo,
                hi,
                width,
                accept,
            } => {
                let mut draw = || (lo + width * dist.sample(rng)).clamp(lo, hi);
                if accept.needed {
                    draw_accepted(accept, draw)
                } else {
                    draw()
                }
            }
        }
    }

    /// Fills `out` with independent draws (one per grain of a layer), in
    /// order; the values are exactly those of `out.len()` calls to
    /// [`Sampler::sample`]. The law is dispatched once, outside the loop. (Always inlined, so the
    /// loops are compiled for the caller's instruction set.)
    #[inline(always)]
    pub fn fill<R: Draws>(&self, rng: &mut R, out: &mut [f64]) {
        match self.kind {
            Kind::Fixed(x) => out.fill(x),
            Kind::Uniform { dist, accept } => {
                if accept.needed {
                    for v in out {
                        *v = draw_accepted(accept, || dist.from_bits(rng.next_u64()));
                    }
                } else {
                    rng.fill_map(out, |u| dist.from_bits(u));
                }
            }
            Kind::Normal { dist, accept, .. } => {
                if accept.needed {
                    for v in out {
                        *v = draw_accepted(accept, || dist.sample(rng));
                    }
                } else {
                    for v in out {
                        *v = dist.sample(rng);
                    }
                }
            }
            Kind::Beta {
                dist,
                lo,
                hi,
                width,
                accept,
            } => {
                if accept.needed {
                    for v in out {
                        *v =
                            draw_accepted(accept, || (lo + width * dist.sample(rng)).clamp(lo, hi));
                    }
                } else {
                    for v in out {
                        *v = (lo + width * dist.sample(rng)).clamp(lo, hi);
                    }
                }
            }
        }
    }

    /// Exact mean of the sampled law (closed form; for a truncated normal
    /// `m + s (φ(α) − φ(β)) / Z`).
    pub fn mean(&self) -> f64 {
        match self.kind {
            Kind::Fixed(x) => x,
            Kind::Uniform { .. } => {
                let (lo, hi) = self.support();
                0.5 * (lo + hi)
            }
            Kind::Normal {
                mean, std, mass, ..
            } => {
                let (al, be) = self.std_bounds(mean, std);
                mean + std * (std_normal_pdf(al) - std_normal_pdf(be)) / mass
            }
            Kind::Beta { lo, width, .. } => {
                let (a, b) = self.shapes();
                lo + width * a / (a + b)
            }
        }
    }

    /// Exact variance of the sampled law (closed form; for a truncated normal
    /// `s² [1 + (αφ(α) − βφ(β))/Z − ((φ(α) − φ(β))/Z)²]`).
    pub fn variance(&self) -> f64 {
        match self.kind {
            Kind::Fixed(_) => 0.0,
            Kind::Uniform { .. } => {
                let (lo, hi) = self.support();
                (hi - lo) * (hi - lo) / 12.0
            }
            Kind::Normal {
                mean, std, mass, ..
            } => {
                let (al, be) = self.std_bounds(mean, std);
                let xphi = |x: f64| {
                    if x.is_finite() {
                        x * std_normal_pdf(x)
                    } else {
                        0.0
                    }
                };
                let d = (std_normal_pdf(al) - std_normal_pdf(be)) / mass;
                std * std * (1.0 + (xphi(al) - xphi(be)) / mass - d * d)
            }
            Kind::Beta { width, .. } => {
                let (a, b) = self.shapes();
                width * width * a * b / ((a + b) * (a + b) * (a + b + 1.0))
            }
        }
    }

    /// E\[g(X)\] under the sampled law, by quadrature, to about 1e-12
    /// relative for `g` smooth on the support:
    ///
    /// * uniform: adaptive Gauss–Legendre (16-point panels, bisected until two
    ///   levels agree to 1e-14 of ∫|g|·density);
    /// * truncated normal: the same on the truncated support intersected with
    ///   `mean ± 40 std` (the density beyond is below the smallest f64),
    ///   normalised by the same quadrature of the density;
    /// * beta: 96-point Gauss–Jacobi for the weight `y^(a−1) (1−y)^(b−1)`, so
    ///   endpoint singularities of the density are integrated exactly and only
    ///   `g` needs to be smooth.
    pub fn expect(&self, g: impl Fn(f64) -> f64) -> f64 {
        match self.kind {
            Kind::Fixed(x) => g(x),
            Kind::Uniform { .. } => {
                let (lo, hi) = self.support();
                adaptive_legendre(&|x| g(x), lo, hi, 4) / (hi - lo)
            }
            Kind::Normal { mean, std, .. } => {
                let lo = self.range.lo.max(mean - 40.0 * std);
                let hi = self.range.hi.min(mean + 40.0 * std);
                let panels = (((hi - lo) / std).ceil() as usize).clamp(4, 100);
                let density = |x: f64| {
                    let z = (x - mean) / std;
                    (-0.5 * z * z).exp()
                };
                let num = adaptive_legendre(&|x| g(x) * density(x), lo, hi, panels);
                let den = adaptive_legendre(&density, lo, hi, panels);
                num / den
            }
            Kind::Beta { lo, width, .. } => {
                let (a, b) = self.shapes();
                gauss_jacobi_beta(a, b, 96)
                    .iter()
                    .map(|&(y, w)| w * g(lo + width * y))
                    .sum()
            }
        }
    }

    fn shapes(&self) -> (f64, f64) {
        match self.param {
            Param::Beta { a, b, .. } => (a, b),
            _ => unreachable!("beta sampler from a beta param"),
        }
    }

    fn std_bounds(&self, mean: f64, std: f64) -> (f64, f64) {
        ((self.range.lo - mean) / std, (self.range.hi - mean) / std)
    }
}

// ---------------------------------------------------------------------------
// q-model fractions
// ---------------------------------------------------------------------------

/// How a grain splits its load among its `n` lower neighbours (q-model).
///
/// JSON forms:
///
/// | form | JSON | law of (q_0, …, q_{n−1}) |
/// | --- | --- | --- |
/// | scalar (n = 2) | `0.3` or any [`Param`] form | q_0 = q (to the lower-left neighbour), q_1 = 1 − q; q drawn per grain, valid range \[0, 1\] |
/// | explicit | `[0.2, 0.5, 0.3]` | the same fractions for every grain (each in \[0, 1\], sum 1 within 1e-12) |
/// | uniform on the simplex | `"uniform_simplex"` | normalised i.i.d. unit exponentials (= Dirichlet(1, …, 1)) |
/// | singular | `"singular"` | all load to one neighbour chosen uniformly: q ∈ {0, 1} |
/// | symmetric Dirichlet | `{"dirichlet": a}` | normalised i.i.d. Gamma(a, 1), a > 0 |
#[derive(Debug, Clone, PartialEq)]
pub enum QParam {
    /// Two neighbours: q to neighbour 0, 1 − q to neighbour 1.
    Scalar(Param),
    /// The same explicit fractions for every grain.
    Explicit(Vec<f64>),
    /// Uniform on the simplex.
    UniformSimplex,
    /// All load to a uniformly chosen neighbour.
    Singular,
    /// Symmetric Dirichlet with concentration `a` per neighbour.
    Dirichlet(f64),
}

const QPARAM_SHAPES: &str = "a number q (two neighbours), a distribution for q \
    ({\"uniform\": [lo, hi]}, {\"normal\": {...}}, {\"beta\": {...}}), an array of fractions \
    summing to 1, \"uniform_simplex\", \"singular\" or {\"dirichlet\": a}";

fn check_explicit(q: &[f64]) -> Result<(), String> {
    if q.is_empty() {
        return Err("an explicit fraction list must not be empty".into());
    }
    if let Some(x) = q.iter().find(|x| !Q_RANGE.contains(**x)) {
        return Err(format!(
            "each fraction must lie in [0, 1], got {x} in {q:?}"
        ));
    }
    let sum: f64 = q.iter().sum();
    if (sum - 1.0).abs() > SUM_TOLERANCE {
        return Err(format!(
            "fractions {q:?} sum to {sum}, not 1 (tolerance {SUM_TOLERANCE:e})"
        ));
    }
    Ok(())
}

impl QParam {
    /// Whether every grain gets the same fractions (no RNG is used then).
    pub fn is_fixed(&self) -> bool {
        match self {
            QParam::Scalar(p) => p.is_fixed(),
            QParam::Explicit(_) => true,
            QParam::UniformSimplex | QParam::Dirichlet(_) | QParam::Singular => false,
        }
    }

    /// Checks the law against a rule with `n` lower neighbours.
    pub fn validate(&self, n: usize) -> Result<(), NoiseError> {
        self.sampler(n).map(|_| ())
    }

    /// Validates against `n` neighbours and prepares a sampler for a run.
    pub fn sampler(&self, n: usize) -> Result<FractionSampler, NoiseError> {
        let err = |reason: String| NoiseError::Fractions { reason };
        if n == 0 {
            return Err(err("a grain needs at least one lower neighbour".into()));
        }
        let kind = match self {
            QParam::Scalar(p) => {
                if n != 2 {
                    return Err(err(format!(
                        "a scalar q ({p}) describes two neighbours, but the rule has {n}; give \
                         an array of {n} fractions, \"uniform_simplex\", \"singular\" or \
                         {{\"dirichlet\": a}}"
                    )));
                }
                FKind::Scalar(p.sampler("q", Q_RANGE)?)
            }
            QParam::Explicit(q) => {
                check_explicit(q).map_err(err)?;
                if q.len() != n {
                    return Err(err(format!(
                        "{} fractions {q:?} given, but the rule has {n} neighbours",
                        q.len()
                    )));
                }
                FKind::Explicit(q.clone())
            }
            QParam::UniformSimplex => FKind::UniformSimplex,
            QParam::Singular => {
                let n32 =
                    u32::try_from(n).map_err(|_| err(format!("{n} neighbours is too many")))?;
                FKind::Singular(
                    Uniform::new(0, n32).map_err(|e| err(format!("singular with n = {n}: {e}")))?,
                )
            }
            QParam::Dirichlet(a) => {
                if !(a.is_finite() && *a > 0.0) {
                    return Err(err(format!(
                        "dirichlet concentration must be a finite number > 0, got {a}"
                    )));
                }
                FKind::Dirichlet(
                    Gamma::new(*a, 1.0).map_err(|e| err(format!("dirichlet({a}): {e}")))?,
                    *a,
                )
            }
        };
        Ok(FractionSampler { n, kind })
    }

    /// Convenience: validates for `n` neighbours and fills `out` (grain-major,
    /// `n` fractions per grain) exactly as [`FractionSampler::fill_fractions`]
    /// would. Prefer preparing a [`FractionSampler`] once per run.
    pub fn fill_fractions(
        &self,
        n: usize,
        rng: &mut impl Draws,
        out: &mut [f64],
    ) -> Result<(), NoiseError> {
        self.sampler(n)?.fill_fractions(rng, out);
        Ok(())
    }

    fn from_json(v: &Value) -> Result<QParam, String> {
        let q = match v {
            Value::Number(_) => QParam::Scalar(Param::from_json(v)?),
            Value::Array(items) => {
                let q = items
                    .iter()
                    .map(|x| {
                        x.as_f64()
                            .ok_or_else(|| format!("fraction {x} is not a number"))
                    })
                    .collect::<Result<Vec<f64>, String>>()?;
                check_explicit(&q)?;
                QParam::Explicit(q)
            }
            Value::String(s) => match s.as_str() {
                "uniform_simplex" => QParam::UniformSimplex,
                "singular" => QParam::Singular,
                other => {
                    return Err(format!(
                        "unknown q-model law \"{other}\"; expected {QPARAM_SHAPES}"
                    ))
                }
            },
            Value::Object(map) if map.len() == 1 && map.contains_key("dirichlet") => {
                match map["dirichlet"].as_f64() {
                    Some(a) if a.is_finite() && a > 0.0 => QParam::Dirichlet(a),
                    _ => {
                        return Err(format!(
                            "dirichlet concentration must be a number > 0, got {}",
                            map["dirichlet"]
                        ))
                    }
                }
            }
            Value::Object(_) => QParam::Scalar(
                Param::from_json(v)
                    .map_err(|e| format!("{e}; a q-model law is {QPARAM_SHAPES}"))?,
            ),
            other => {
                return Err(format!(
                    "invalid q-model law {other}: expected {QPARAM_SHAPES}"
                ))
            }
        };
        Ok(q)
    }
}

impl Serialize for QParam {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            QParam::Scalar(p) => p.serialize(s),
            QParam::Explicit(q) => q.serialize(s),
            QParam::UniformSimplex => s.serialize_str("uniform_simplex"),
            QParam::Singular => s.serialize_str("singular"),
            QParam::Dirichlet(a) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("dirichlet", a)?;
                m.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for QParam {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        QParam::from_json(&v).map_err(D::Error::custom)
    }
}

#[derive(Debug, Clone)]
enum FKind {
    Scalar(Sampler),
    Explicit(Vec<f64>),
    UniformSimplex,
    Singular(Uniform<u32>),
    Dirichlet(Gamma<f64>, f64),
}

/// A validated [`QParam`] for a rule with a fixed number of neighbours,
/// prepared for a run.
#[derive(Debug, Clone)]
pub struct FractionSampler {
    n: usize,
    kind: FKind,
}

/// Normalises `chunk` to sum 1, filling it from `draw` until the sum is
/// positive and finite (a redraw is needed only on total underflow).
#[inline(always)]
fn normalised(chunk: &mut [f64], mut draw: impl FnMut() -> f64) {
    loop {
        let mut sum = 0.0;
        for v in chunk.iter_mut() {
            *v = draw();
            sum += *v;
        }
        if sum > 0.0 && sum.is_finite() {
            let inv = 1.0 / sum;
            for v in chunk.iter_mut() {
                *v *= inv;
            }
            return;
        }
    }
}

impl FractionSampler {
    /// Number of neighbours (fractions per grain).
    pub fn n(&self) -> usize {
        self.n
    }

    /// Whether every grain gets the same fractions (no RNG is used then).
    pub fn is_fixed(&self) -> bool {
        match &self.kind {
            FKind::Scalar(s) => s.is_fixed(),
            FKind::Explicit(_) => true,
            _ => false,
        }
    }

    /// Fills `out` for a layer of `out.len() / n` grains, grain-major:
    /// `out[g·n + j]` is the fraction grain g sends to its neighbour j. Each
    /// grain's fractions are non-negative and sum to 1 (to rounding).
    ///
    /// # Panics
    /// If `out.len()` is not a multiple of `n`.
    pub fn fill_fractions<R: Draws>(&self, rng: &mut R, out: &mut [f64]) {
        let n = self.n;
        assert!(
            out.len() % n == 0,
            "fraction buffer of length {} is not a multiple of n = {n}",
            out.len()
        );
        match &self.kind {
            FKind::Scalar(s) => {
                for pair in out.chunks_exact_mut(2) {
                    let q = s.sample(rng);
                    pair[0] = q;
                    pair[1] = 1.0 - q;
                }
            }
            FKind::Explicit(q) => {
                for chunk in out.chunks_exact_mut(n) {
                    chunk.copy_from_slice(q);
                }
            }
            FKind::UniformSimplex => {
                for chunk in out.chunks_exact_mut(n) {
                    normalised(chunk, || Exp1.sample(rng));
                }
            }
            FKind::Dirichlet(gamma, _) => {
                for chunk in out.chunks_exact_mut(n) {
                    normalised(chunk, || gamma.sample(rng));
                }
            }
            FKind::Singular(pick) => {
                out.fill(0.0);
                for chunk in out.chunks_exact_mut(n) {
                    chunk[pick.sample(rng) as usize] = 1.0;
                }
            }
        }
    }

    /// The sampler of `q` when the law is a scalar `q` for two neighbours (fractions `q`, `1 − q`).
    pub fn scalar(&self) -> Option<&Sampler> {
        match &self.kind {
            FKind::Scalar(s) => Some(s),
            _ => None,
        }
    }

    /// Exact mean fractions E\[q_j\] (what the ensemble-mean recursion uses).
    pub fn mean_fractions(&self) -> Vec<f64> {
        match &self.kind {
            FKind::Scalar(s) => {
                let m = s.mean();
                vec![m, 1.0 - m]
            }
            FKind::Explicit(q) => q.clone(),
            _ => vec![1.0 / self.n as f64; self.n],
        }
    }

    /// Exact second moments E\[q_i q_j\], row-major n × n (for load variances).
    pub fn second_moments(&self) -> Vec<f64> {
        let n = self.n;
        let nf = n as f64;
        let symmetric_dirichlet = |a: f64| {
            let a0 = nf * a;
            let norm = a0 * (a0 + 1.0);
            (0..n * n)
                .map(|k| {
                    let same = if k / n == k % n { 1.0 } else { 0.0 };
                    a * (a + same) / norm
                })
                .collect()
        };
        match &self.kind {
            FKind::Scalar(s) => {
                let m = s.mean();
                let m2 = s.variance() + m * m;
                vec![m2, m - m2, m - m2, 1.0 - 2.0 * m + m2]
            }
            FKind::Explicit(q) => (0..n * n).map(|k| q[k / n] * q[k % n]).collect(),
            FKind::UniformSimplex => symmetric_dirichlet(1.0),
            FKind::Dirichlet(_, a) => symmetric_dirichlet(*a),
            FKind::Singular(_) => (0..n * n)
                .map(|k| if k / n == k % n { 1.0 / nf } else { 0.0 })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests;
