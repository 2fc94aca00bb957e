//! Prepared samplers ([`Sampler`]): a [`Param`] validated against its [`ValidRange`] by the
//! truncation rule, drawing a layer of grains at once, and the exact mean, variance and
//! expectations of the law it samples. [`UniformF64`] is the uniform law written out over raw bits.

use rand::Rng as _;
use rand_distr::{Beta, Distribution, Normal};

use super::bounded::{draw_accepted, probe_acceptance, Accept, PROBE_DRAWS, PROBE_MIN_ACCEPTED};
use super::{NoiseError, Param, ValidRange};
use crate::numerics::quadrature::{adaptive_legendre, gauss_jacobi_beta};
use crate::numerics::special::{normal_mass, std_normal_pdf};
use crate::rng::Draws;

/// Smallest probability mass a truncated normal may keep inside its valid
/// range; below it the parameter is refused (rejection would also need more
/// than 1/MIN_ACCEPTANCE draws per sample).
pub const MIN_ACCEPTANCE: f64 = 1e-3;

/// Nodes of the Gauss–Jacobi rule of [`Sampler::expect`] for a beta law.
const BETA_NODES: usize = 96;

impl Param {
    /// Checks the parameter named `name` against its valid range, by the
    /// truncation rule of the [module documentation](crate::noise).
    pub fn validate(&self, name: &str, range: ValidRange) -> Result<(), NoiseError> {
        self.sampler(name, range).map(|_| ())
    }

    /// Validates the parameter (see [`Param::validate`]) and prepares a
    /// sampler for it, to be built once per run.
    pub fn sampler(&self, name: &str, range: ValidRange) -> Result<Sampler, NoiseError> {
        self.check_form()
            .map_err(|reason| malformed(name, reason))?;
        let kind = match *self {
            Param::Fixed(x) => fixed_kind(name, range, x)?,
            Param::Uniform { lo, hi } if lo == hi => fixed_kind(name, range, lo)?,
            Param::Normal { mean, std: 0.0 } => fixed_kind(name, range, mean)?,
            Param::Uniform { lo, hi } => self.uniform_kind(name, range, lo, hi)?,
            Param::Normal { mean, std } => self.normal_kind(name, range, mean, std)?,
            Param::Beta { a, b, lo, hi } => self.beta_kind(name, range, (a, b), lo, hi)?,
        };
        let sampler = Sampler {
            param: *self,
            range,
            kind,
        };
        sampler.probe(name)?;
        Ok(sampler)
    }

    /// The uniform law on `[lo, hi]` (`lo < hi`), refused unless the range admits its support.
    fn uniform_kind(
        &self,
        name: &str,
        range: ValidRange,
        lo: f64,
        hi: f64,
    ) -> Result<Kind, NoiseError> {
        if !range.admits_support(lo, hi) {
            return Err(self.support_error(name, range, lo, hi));
        }
        let dist = UniformF64::new_inclusive(lo, hi).ok_or_else(|| {
            malformed(
                name,
                format!("uniform [{lo}, {hi}]: not a finite, ordered range"),
            )
        })?;
        Ok(Kind::Uniform {
            lo,
            hi,
            dist,
            accept: Accept::new(range, lo, hi),
        })
    }

    /// The normal law (`std > 0`) truncated to the range, refused when the range keeps less than
    /// [`MIN_ACCEPTANCE`] of its mass.
    fn normal_kind(
        &self,
        name: &str,
        range: ValidRange,
        mean: f64,
        std: f64,
    ) -> Result<Kind, NoiseError> {
        let mass = normal_mass((range.lo() - mean) / std, (range.hi() - mean) / std);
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
        let dist = Normal::new(mean, std)
            .map_err(|e| malformed(name, format!("normal(mean = {mean}, std = {std}): {e}")))?;
        Ok(Kind::Normal {
            dist,
            accept: Accept {
                lo: lo_c,
                hi: hi_c,
                needed: range.lo().is_finite() || range.hi().is_finite(),
            },
            mean,
            std,
            mass,
        })
    }

    /// The beta law of shapes `(a, b)` scaled to `[lo, hi]`, refused unless the range admits its
    /// support and the quadrature of its statistics is finite.
    fn beta_kind(
        &self,
        name: &str,
        range: ValidRange,
        (a, b): (f64, f64),
        lo: f64,
        hi: f64,
    ) -> Result<Kind, NoiseError> {
        if !range.admits_support(lo, hi) {
            return Err(self.support_error(name, range, lo, hi));
        }
        if gauss_jacobi_beta(a, b, BETA_NODES).is_none() {
            return Err(malformed(
                name,
                format!(
                    "beta shape parameters this large (a = {a:e}, b = {b:e}) make the \
                     quadrature of its exact statistics overflow; use smaller shapes (a \
                     beta law this concentrated is practically a fixed value)"
                ),
            ));
        }
        let dist =
            Beta::new(a, b).map_err(|e| malformed(name, format!("beta(a = {a}, b = {b}): {e}")))?;
        Ok(Kind::Beta {
            a,
            b,
            dist,
            lo,
            hi,
            width: hi - lo,
            accept: Accept::new(range, lo, hi),
        })
    }

    /// The error for a law whose support `[lo, hi]` the range does not admit.
    fn support_error(&self, name: &str, range: ValidRange, lo: f64, hi: f64) -> NoiseError {
        NoiseError::SupportOutsideRange {
            name: name.to_string(),
            law: self.to_string(),
            lo,
            hi,
            range,
        }
    }
}

/// The error for a parameter `name` that is not a well-formed law (`reason` says why).
fn malformed(name: &str, reason: String) -> NoiseError {
    NoiseError::Malformed {
        name: name.to_string(),
        reason,
    }
}

/// A fixed `value`, refused outside the range.
fn fixed_kind(name: &str, range: ValidRange, value: f64) -> Result<Kind, NoiseError> {
    if range.contains(value) {
        Ok(Kind::Fixed(value))
    } else {
        Err(NoiseError::OutOfRange {
            name: name.to_string(),
            value,
            range,
        })
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Fixed(f64),
    Uniform {
        lo: f64,
        hi: f64,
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
        a: f64,
        b: f64,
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

impl Sampler {
    /// Refuses a law whose draws the rejection loop would mostly throw away, or that gives
    /// non-finite draws, judged on [`PROBE_DRAWS`] raw draws from a fixed generator (cheap, and
    /// the same verdict on every run). A normal law's mass was checked exactly before; this also
    /// catches what rounding does to a law (a beta with a tiny shape puts nearly all draws exactly
    /// on an open end of the range) and a sampler that gives NaN.
    fn probe(&self, name: &str) -> Result<(), NoiseError> {
        fn count(accept: Accept, draw: impl FnMut(&mut crate::rng::LatticeRng) -> f64) -> u32 {
            probe_acceptance(draw, |x| x.is_finite() && (!accept.needed || accept.ok(x)))
        }
        let accepted = match self.kind {
            Kind::Fixed(_) => return Ok(()),
            Kind::Uniform { accept, dist, .. } => count(accept, |r| dist.from_bits(r.next_u64())),
            Kind::Normal { accept, dist, .. } => count(accept, |r| dist.sample(r)),
            Kind::Beta {
                accept,
                dist,
                lo,
                hi,
                width,
                ..
            } => count(accept, |r| (lo + width * dist.sample(r)).clamp(lo, hi)),
        };
        if accepted >= PROBE_MIN_ACCEPTED {
            return Ok(());
        }
        Err(NoiseError::RejectedDraws {
            name: name.to_string(),
            law: self.param.to_string(),
            range: self.range,
            accepted,
            probed: PROBE_DRAWS,
        })
    }

    /// A sampler that always gives `v` (and never touches a generator); `v` must be finite.
    ///
    /// Used with constants only (the rules' `Sampler::fixed(0.0)`), never with a value read from
    /// a file, so the `expect` below cannot fire.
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
            Kind::Uniform { lo, hi, .. } => (lo, hi),
            Kind::Normal { .. } => (self.range.lo(), self.range.hi()),
            Kind::Beta { lo, hi, .. } => (lo, hi),
        }
    }

    /// One draw. Consumes no randomness for a fixed parameter.
    #[inline]
    pub fn sample<R: Draws>(&self, rng: &mut R) -> f64 {
        match self.kind {
            Kind::Fixed(x) => x,
            Kind::Uniform { dist, accept, .. } => {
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
                ..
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
            Kind::Uniform { dist, accept, .. } => {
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
                ..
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
            Kind::Beta {
                a, b, lo, width, ..
            } => lo + width * a / (a + b),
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
            Kind::Beta { a, b, width, .. } => {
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
    ///
    /// NaN where [`Sampler::try_expect`] gives an error.
    pub fn expect(&self, g: impl Fn(f64) -> f64) -> f64 {
        self.try_expect(g).unwrap_or(f64::NAN)
    }

    /// [`Sampler::expect`], or an error naming the law when the quadrature fails: `g` is not finite
    /// somewhere on the support, or varies too fast for the bounded adaptive quadrature
    /// ([`crate::numerics::quadrature::MAX_PANELS`]). Always returns quickly.
    pub fn try_expect(&self, g: impl Fn(f64) -> f64) -> Result<f64, NoiseError> {
        let fail = |reason: String| NoiseError::Expectation {
            law: self.param.to_string(),
            reason,
        };
        let value = match self.kind {
            Kind::Fixed(x) => g(x),
            Kind::Uniform { .. } => {
                let (lo, hi) = self.support();
                adaptive_legendre(&|x| g(x), lo, hi, 4).map_err(|e| fail(e.to_string()))?
                    / (hi - lo)
            }
            Kind::Normal { mean, std, .. } => {
                let lo = self.range.lo().max(mean - 40.0 * std);
                let hi = self.range.hi().min(mean + 40.0 * std);
                let quad = |f: &dyn Fn(f64) -> f64, a: f64, b: f64, panels: usize| {
                    adaptive_legendre(f, a, b, panels).map_err(|e| fail(e.to_string()))
                };
                if lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() {
                    let panels = (((hi - lo) / std).ceil() as usize).clamp(4, 100);
                    let density = |x: f64| {
                        let z = (x - mean) / std;
                        (-0.5 * z * z).exp()
                    };
                    quad(&|x| g(x) * density(x), lo, hi, panels)? / quad(&density, lo, hi, panels)?
                } else {
                    // a std so large that mean ± 40 std overflows: in z = (x − mean)/std
                    let (al, be) = self.std_bounds(mean, std);
                    let (z0, z1) = (al.max(-40.0), be.min(40.0));
                    let panels = ((z1 - z0).ceil() as usize).clamp(4, 100);
                    let density = |z: f64| (-0.5 * z * z).exp();
                    quad(&|z| g(mean + std * z) * density(z), z0, z1, panels)?
                        / quad(&density, z0, z1, panels)?
                }
            }
            Kind::Beta {
                a, b, lo, width, ..
            } => match gauss_jacobi_beta(a, b, BETA_NODES) {
                Some(rule) => rule.iter().map(|&(y, w)| w * g(lo + width * y)).sum(),
                None => return Err(fail("no Gauss–Jacobi rule for these shapes".into())),
            },
        };
        if value.is_finite() {
            Ok(value)
        } else {
            Err(fail(format!("the expectation is {value}")))
        }
    }

    fn std_bounds(&self, mean: f64, std: f64) -> (f64, f64) {
        (
            (self.range.lo() - mean) / std,
            (self.range.hi() - mean) / std,
        )
    }
}
