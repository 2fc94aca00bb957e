//! The q-model's load fractions: the law of how a grain splits its load among its lower
//! neighbours ([`QParam`]: a scalar q, explicit fractions, uniform on the simplex, singular or
//! Dirichlet) and its prepared sampler ([`FractionSampler`]) with exact first and second moments.

use rand::distr::Uniform;
use rand_distr::{Distribution, Gamma};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

use super::bounded::{probe_acceptance, MAX_DRAWS, PROBE_DRAWS, PROBE_MIN_ACCEPTED};
use super::{NoiseError, Param, Sampler, ValidRange};
use crate::rng::Draws;

/// Tolerance on `|Σ q_i − 1|` for explicit q-model fractions.
pub const SUM_TOLERANCE: f64 = 1e-12;

/// Valid range of the q-model fraction q (and of each explicit fraction).
pub const Q_RANGE: ValidRange = ValidRange::closed(0.0, 1.0);

/// How a grain splits its load among its `n` lower neighbours (q-model).
///
/// JSON forms:
///
/// | form | JSON | law of (q_0, …, q_{n−1}) |
/// | --- | --- | --- |
/// | scalar (n = 2) | `0.3` or any [`Param`] form | q_0 = q (to the lower-left neighbour), q_1 = 1 − q; q drawn per grain, valid range \[0, 1\] |
/// | explicit | `[0.2, 0.5, 0.3]` | the same fractions for every grain (each in \[0, 1\], sum 1 within 1e-12) |
/// | uniform on the simplex | `"uniform_simplex"` | Dirichlet(1, …, 1): the spacings of n − 1 sorted uniforms (n = 2: q ~ U\[0, 1\], the draws of `{"uniform": [0, 1]}`) |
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
            QParam::UniformSimplex => FKind::UniformSimplex(if n == 2 {
                // the same law as q ~ U[0, 1]: the same sampler, so the same draws
                Some(Param::Uniform { lo: 0.0, hi: 1.0 }.sampler("q", Q_RANGE)?)
            } else {
                None
            }),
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
                let gamma = Gamma::new(*a, 1.0).map_err(|e| err(format!("dirichlet({a}): {e}")))?;
                probe_normalisable(&format!("dirichlet concentration {a:e}"), n, |r| {
                    gamma.sample(r)
                })?;
                FKind::Dirichlet(gamma, *a)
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
    /// With the scalar sampler of q ~ U[0, 1] for two neighbours.
    UniformSimplex(Option<Sampler>),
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
/// positive and finite (a redraw is needed only on total underflow), at most [`MAX_DRAWS`] times:
/// a law that passed [`probe_normalisable`] reaches that bound with a probability below 10⁻⁴⁵⁵;
/// should it happen, the grain gets equal fractions (the law's mean).
#[inline(always)]
fn normalised(chunk: &mut [f64], mut draw: impl FnMut() -> f64) {
    for _ in 0..MAX_DRAWS {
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
    let equal = 1.0 / chunk.len() as f64;
    chunk.fill(equal);
}

/// Refuses a simplex law whose `n` draws per grain mostly sum to zero or overflow (a Dirichlet
/// concentration so small that every gamma draw underflows to 0, or so large that their sum
/// overflows), by normalising [`PROBE_DRAWS`] grains drawn from a fixed generator.
fn probe_normalisable(
    law: &str,
    n: usize,
    mut draw: impl FnMut(&mut crate::rng::LatticeRng) -> f64,
) -> Result<(), NoiseError> {
    let mut chunk = vec![0.0; n];
    let accepted = probe_acceptance(
        |r| {
            chunk.iter_mut().for_each(|v| *v = draw(r));
            chunk.iter().sum()
        },
        |sum| sum > 0.0 && sum.is_finite(),
    );
    if accepted >= PROBE_MIN_ACCEPTED {
        return Ok(());
    }
    Err(NoiseError::Fractions {
        reason: format!(
            "{law}: only {accepted} of {PROBE_DRAWS} test grains drew fractions with a positive, \
             finite sum (the per-neighbour draws underflow to 0 or overflow); use a concentration \
             between about 1e-5 and 1e307 (measured: about 2e-6 … 6e307 for three neighbours), \"uniform_simplex\" or \"singular\""
        ),
    })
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
            out.len().is_multiple_of(n),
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
            FKind::UniformSimplex(Some(s)) => {
                for pair in out.chunks_exact_mut(2) {
                    let q = s.sample(rng);
                    pair[0] = q;
                    pair[1] = 1.0 - q;
                }
            }
            FKind::UniformSimplex(None) => {
                for chunk in out.chunks_exact_mut(n) {
                    simplex_spacings(chunk, || unit_interval(rng.next_u64()));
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

    /// Whether the law is uniform on the simplex with three neighbours: the kernel then draws the
    /// fractions with [`fill_simplex3`], struct-of-arrays.
    pub fn is_simplex3(&self) -> bool {
        self.n == 3 && matches!(self.kind, FKind::UniformSimplex(None))
    }

    /// The sampler of `q` when the law is a scalar `q` for two neighbours (fractions `q`, `1 − q`).
    /// Two neighbours uniform on the simplex give the sampler of q ~ U\[0, 1\] (the same law).
    pub fn scalar(&self) -> Option<&Sampler> {
        match &self.kind {
            FKind::Scalar(s) | FKind::UniformSimplex(Some(s)) => Some(s),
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
            FKind::UniformSimplex(_) => symmetric_dirichlet(1.0),
            FKind::Dirichlet(_, a) => symmetric_dirichlet(*a),
            FKind::Singular(_) => (0..n * n)
                .map(|k| if k / n == k % n { 1.0 / nf } else { 0.0 })
                .collect(),
        }
    }
}

/// A uniform draw on \[0, 1) from the 52 high bits of `u`: `k · 2⁻⁵²` for an integer `k`, so
/// the difference of two draws and `1 − draw` are exact.
#[inline(always)]
pub fn unit_interval(u: u64) -> f64 {
    f64::from_bits((u >> 12) | 0x3FF0_0000_0000_0000) - 1.0
}

/// Uniform on the simplex (Dirichlet(1, …, 1)) by spacings: `n − 1` uniforms from `draw`, in
/// draw order, sorted; the fractions are the gaps between 0, the sorted draws and 1. Every draw
/// lies on the grid of 2⁻⁵², so every gap is exact and the fractions sum to 1 exactly.
#[inline(always)]
fn simplex_spacings(chunk: &mut [f64], mut draw: impl FnMut() -> f64) {
    let n = chunk.len();
    if n == 0 {
        return;
    }
    for v in chunk[..n - 1].iter_mut() {
        *v = draw();
    }
    chunk[..n - 1].sort_unstable_by(f64::total_cmp);
    chunk[n - 1] = 1.0 - if n > 1 { chunk[n - 2] } else { 0.0 };
    for j in (1..n - 1).rev() {
        chunk[j] -= chunk[j - 1];
    }
}

/// Three fractions uniform on the simplex for grains `0..q0.len()`, struct-of-arrays: `q0[g]` and
/// `q2[g]` are grain `g`'s first and last fractions, the middle one is `1 − q0 − q2` (exactly).
/// The values of [`FractionSampler::fill_fractions`] (two draws per grain, in grain order), drawn
/// in one vectorised pass into `scratch` (two values per grain).
///
/// # Panics
/// If `q2` is shorter than `q0` or `scratch` holds fewer than two values per grain.
#[inline(always)]
pub fn fill_simplex3<R: Draws>(rng: &mut R, scratch: &mut [f64], q0: &mut [f64], q2: &mut [f64]) {
    let n = q0.len();
    let (scratch, q2) = (&mut scratch[..2 * n], &mut q2[..n]);
    rng.fill_map(scratch, unit_interval);
    for ((pair, first), last) in scratch.chunks_exact(2).zip(q0.iter_mut()).zip(q2) {
        let (a, b) = (pair[0], pair[1]);
        let (lo, hi) = if b < a { (b, a) } else { (a, b) };
        *first = lo;
        *last = 1.0 - hi;
    }
}
