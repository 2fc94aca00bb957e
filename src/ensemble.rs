//! Monte Carlo ensembles of noisy packings: reproducible, parallel, mergeable, resumable.
//!
//! Realisation `i` of a run with seed `s` draws every random rule parameter from the generator
//! [`crate::rng::block_stream`]`(s, i)`, in a fixed order (layer by layer, the right part before the left,
//! grain by grain), so a realisation is a pure function of `(scenario, i)`.
//!
//! **Exact, order-independent statistics.** Per-site sums of forces and squared forces are kept
//! as 128-bit fixed-point integers (each value rounded once to a multiple of `2^-shift`, the shift
//! chosen from the scenario's total load and sample count so nothing can overflow). Integer addition
//! is associative, so the sums, and hence the means and standard errors, are bit-identical for any
//! thread count, any split into shards (`--shard K/N` + `merge`) and any interruption (`--resume`).
//! The rounding is below 1e-20 of the total load for every realistic run.

use crate::propagation::{propagate_without_field, Domain, Outcome, Profile, PropagationError};
use crate::report::{write_atomic, ReportError};
use crate::rng::block_stream;
use crate::rules::Force;
use crate::rules::{Kernel, KernelVisitor, NoisyPlan};
use crate::scenario::{Construction, LatticeSpec, Scenario, ScenarioError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Errors of ensemble runs.
#[derive(Debug, Error)]
pub enum EnsembleError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A realisation failed.
    #[error("realisation {index}: {source}")]
    Realisation {
        /// Realisation index.
        index: u64,
        /// What went wrong.
        source: PropagationError,
    },
    /// A force exceeded the range of the exact accumulator (a sign of runaway tension).
    #[error("realisation {index}: a site force {value:e} exceeds the exact accumulator's range ±{bound:e} (64 × total load); the packing is wildly tensile")]
    Range {
        /// Realisation index.
        index: u64,
        /// The value.
        value: f64,
        /// The bound.
        bound: f64,
    },
    /// Partial results cannot be combined.
    #[error("cannot merge: {0}")]
    Merge(String),
    /// A checkpoint or partial file is unreadable.
    #[error("cannot read {path}: {reason}")]
    Read {
        /// File.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Writing failed.
    #[error(transparent)]
    Write(#[from] ReportError),
    /// The thread pool could not be built.
    #[error("cannot start {0} threads")]
    Threads(usize),
}

/// A sum of quantised values, exact and order-independent.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Exact(pub Vec<i128>);

impl Serialize for Exact {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v: Vec<String> = self.0.iter().map(|x| x.to_string()).collect();
        v.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Exact {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v: Vec<String> = Vec::deserialize(d)?;
        v.iter()
            .map(|s| s.parse::<i128>().map_err(serde::de::Error::custom))
            .collect::<Result<Vec<_>, _>>()
            .map(Exact)
    }
}

impl Exact {
    fn zeros(n: usize) -> Exact {
        Exact(vec![0; n])
    }
    fn add(&mut self, other: &Exact) {
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            *a += *b;
        }
    }
}

/// Fixed-point scales of the accumulators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Scales {
    /// Values are rounded to multiples of 2^-shift1.
    pub shift1: i32,
    /// Squared values are rounded to multiples of 2^-shift2.
    pub shift2: i32,
    /// Binary exponent of the largest admissible |value|.
    pub bound_exp: i32,
}

impl Scales {
    /// Scales for values bounded by 64 × `total` over at most `samples` realisations.
    pub fn new(total: f64, samples: u64) -> Scales {
        let total = if total > 0.0 { total } else { 1.0 };
        let bound_exp = (64.0 * total).log2().ceil() as i32;
        let n_exp = ((samples + 1) as f64).log2().ceil() as i32;
        Scales {
            shift1: 124 - bound_exp - n_exp,
            shift2: 124 - 2 * bound_exp - n_exp,
            bound_exp,
        }
    }
    fn bound(&self) -> f64 {
        2f64.powi(self.bound_exp)
    }
    #[inline]
    fn q1(&self, v: f64) -> i128 {
        round_to_i128(v * pow2(self.shift1))
    }
    #[inline]
    fn q2(&self, v: f64) -> i128 {
        round_to_i128(v * v * pow2(self.shift2))
    }
    fn mean(&self, s1: i128, n: u64) -> f64 {
        s1 as f64 / 2f64.powi(self.shift1) / n as f64
    }
    fn stderr(&self, s1: i128, s2: i128, n: u64) -> f64 {
        if n < 2 {
            return f64::NAN;
        }
        let nf = n as f64;
        let m = self.mean(s1, n);
        let m2 = s2 as f64 / 2f64.powi(self.shift2) / nf;
        let var = ((m2 - m * m) * nf / (nf - 1.0)).max(0.0);
        (var / nf).sqrt()
    }
}

/// `2^k` (the value `2f64.powi(k)` has), without a library call in the normal range.
#[inline]
fn pow2(k: i32) -> f64 {
    if (-1022..=1023).contains(&k) {
        f64::from_bits(((k + 1023) as u64) << 52)
    } else {
        2f64.powi(k)
    }
}

/// `x.round() as i128` (round half away from zero, saturating, NaN to 0), with integer
/// operations instead of the `round` and `__fixdfti` library calls that dominated the per-site
/// quantisation of ensemble contributions.
#[inline]
fn round_to_i128(x: f64) -> i128 {
    let bits = x.to_bits();
    let neg = bits >> 63 != 0;
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let sat = if neg { i128::MIN } else { i128::MAX };
    if exp == 0x7ff {
        return if x.is_nan() { 0 } else { sat };
    }
    if exp == 0 {
        return 0; // zero or subnormal: |x| < 0.5
    }
    let m = ((bits & ((1u64 << 52) - 1)) | (1u64 << 52)) as u128;
    let e = exp - 1075; // |x| = m · 2^e
    let mag = if e >= 0 {
        if e >= 75 {
            return sat; // |x| ≥ 2^127
        }
        m << e
    } else if e < -53 {
        0 // |x| < 0.5
    } else {
        let s = (-e) as u32;
        (m + (1u128 << (s - 1))) >> s
    };
    if neg {
        -(mag as i128)
    } else {
        mag as i128
    }
}

/// Exact per-site sums of one profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileSums {
    /// Profile layer.
    pub layer: usize,
    /// Σ force_z, Σ force_z², Σ force_x, Σ force_x² per site.
    pub fz: Exact,
    /// Σ force_z².
    pub fz2: Exact,
    /// Σ force_x.
    pub fx: Exact,
    /// Σ force_x².
    pub fx2: Exact,
}

/// Pooled histogram counts of v = load / mean load.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HistogramCounts {
    /// Counts per bin on [0, max].
    pub counts: Vec<u64>,
    /// Values above max.
    pub overflow: u64,
    /// Negative (tensile) values.
    pub negative: u64,
}

/// Everything accumulated over a range of realisations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnsembleSums {
    /// Fixed-point scales.
    pub scales: Scales,
    /// Realisations accumulated.
    pub count: u64,
    /// Base and requested profiles (base last).
    pub profiles: Vec<ProfileSums>,
    /// Wall forces: left fx, left fz, right fx, right fz (sums and sums of squares).
    pub walls: Exact,
    /// Squared wall forces.
    pub walls2: Exact,
    /// Histogram, if requested.
    pub histogram: Option<HistogramCounts>,
    /// Lobe-moment scales (point-load responses only).
    pub moment_scales: Option<MomentScales>,
    /// Per profile (same order as `profiles`): Σ lobe moments (2 × 3) and Σ products (2 × 6).
    pub moments: Vec<(Exact, Exact)>,
    /// Largest relative conservation residual of any realisation.
    pub max_residual: f64,
    /// Grain updates performed.
    pub grain_updates: u64,
}

/// A partial result: the sums over realisations `start..done` of the range `start..end`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Partial {
    /// forcelattice version that wrote it.
    pub forcelattice_version: String,
    /// The normalised scenario.
    pub scenario: serde_json::Value,
    /// First realisation of the range.
    pub start: u64,
    /// One past the last realisation of the range.
    pub end: u64,
    /// One past the last realisation accumulated (`done == end` when complete).
    pub done: u64,
    /// The sums.
    pub sums: EnsembleSums,
}

/// How to run an ensemble.
#[derive(Clone, Debug, Default)]
pub struct EnsembleOptions {
    /// Worker threads (0: rayon's default).
    pub threads: usize,
    /// Run only the K-th (0-based) of N disjoint realisation ranges.
    pub shard: Option<(u64, u64)>,
    /// Write `checkpoint.json` into this directory at least this often.
    pub checkpoint: Option<(PathBuf, Duration)>,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
}

/// The realisation range of shard `k` of `n` over `samples` realisations.
pub fn shard_range(samples: u64, k: u64, n: u64) -> (u64, u64) {
    let lo = (samples as u128 * k as u128 / n as u128) as u64;
    let hi = (samples as u128 * (k + 1) as u128 / n as u128) as u64;
    (lo, hi)
}

/// One realisation's contribution.
struct Contribution {
    fz: Vec<Vec<i128>>,
    fz2: Vec<Vec<i128>>,
    fx: Vec<Vec<i128>>,
    fx2: Vec<Vec<i128>>,
    walls: [f64; 4],
    hist: Option<HistogramCounts>,
    /// Per profile: lobe moments (2 lobes × 3) and their products (2 lobes × 6).
    moments: Vec<(Vec<i128>, Vec<i128>)>,
    residual: f64,
    updates: u64,
}

/// Products m_i m_j (i ≤ j) of a lobe's moments, in the order 00, 01, 02, 11, 12, 22.
const PAIRS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// Fixed-point shifts for the lobe moments of point-load responses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MomentScales {
    /// Shifts of m0, m1, m2.
    pub m: [i32; 3],
    /// Shifts of the products in `PAIRS` order.
    pub mm: [i32; 6],
    /// Where the response is centred (the point load's x).
    pub centre: f64,
    /// One lobe (q-model) or two (vector rules).
    pub single: bool,
}

fn shift_for(bound: f64, samples: u64) -> i32 {
    let b = bound.max(f64::MIN_POSITIVE).log2().ceil() as i32;
    let n = ((samples + 1) as f64).log2().ceil() as i32;
    124 - b - n
}

impl MomentScales {
    fn new(total: f64, xmax: f64, samples: u64, centre: f64, single: bool) -> MomentScales {
        let t = 64.0 * total.max(f64::MIN_POSITIVE);
        let x = xmax.max(1.0);
        let bound = |k: usize| t * x.powi(k as i32);
        let mut mm = [0; 6];
        for (j, (a, b)) in PAIRS.iter().enumerate() {
            mm[j] = shift_for(bound(*a) * bound(*b), samples);
        }
        MomentScales {
            m: [
                shift_for(bound(0), samples),
                shift_for(bound(1), samples),
                shift_for(bound(2), samples),
            ],
            mm,
            centre,
            single,
        }
    }
}

/// The noisy kernels of a scenario, prepared once per run.
fn noisy_plan(sc: &Scenario) -> Result<NoisyPlan, ScenarioError> {
    let sieved = matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Sieved,
            ..
        }
    );
    Ok(sc.rule.noisy_plan(sieved)?)
}

/// Runs one realisation with the kernels a [`NoisyPlan`] builds.
struct Realise<'a> {
    domain: &'a Domain,
    sc: &'a Scenario,
    rng: &'a mut crate::rng::BlockRng,
}

impl KernelVisitor for Realise<'_> {
    type Output = Result<Outcome, PropagationError>;
    fn visit<K: Kernel>(self, k: [K; 2]) -> Self::Output {
        // the ensemble averages profiles: no realisation needs a stress field
        propagate_without_field(self.domain, self.sc, k, Some(self.rng))
    }
}

/// What the ensemble records per realisation.
struct Recorder {
    layers: Vec<usize>,
    hist: Option<crate::scenario::HistogramSpec>,
    scales: Scales,
    moments: Option<MomentScales>,
}

impl Recorder {
    fn contribution(&self, index: u64, o: &Outcome) -> Result<Contribution, EnsembleError> {
        let bound = self.scales.bound();
        let find = |layer: usize| -> &Profile {
            if o.base.layer == layer {
                &o.base
            } else {
                o.profiles
                    .iter()
                    .find(|p| p.layer == layer)
                    .expect("recorded profile")
            }
        };
        let mut c = Contribution {
            fz: Vec::new(),
            fz2: Vec::new(),
            fx: Vec::new(),
            fx2: Vec::new(),
            walls: [0.0; 4],
            hist: None,
            moments: Vec::new(),
            residual: 0.0,
            updates: o.grain_updates,
        };
        for &l in &self.layers {
            let p = find(l);
            for v in p.force_z.iter().chain(&p.force_x) {
                if v.is_nan() || v.abs() > bound {
                    return Err(EnsembleError::Range {
                        index,
                        value: *v,
                        bound,
                    });
                }
            }
            c.fz.push(p.force_z.iter().map(|&v| self.scales.q1(v)).collect());
            c.fz2
                .push(p.force_z.iter().map(|&v| self.scales.q2(v)).collect());
            c.fx.push(p.force_x.iter().map(|&v| self.scales.q1(v)).collect());
            c.fx2
                .push(p.force_x.iter().map(|&v| self.scales.q2(v)).collect());
            if let Some(ms) = &self.moments {
                let m = crate::mean_response::lobe_moments(p, ms.centre, ms.single);
                let mut a = Vec::with_capacity(6);
                let mut b = Vec::with_capacity(12);
                for lobe in &m {
                    for (k, v) in lobe.iter().enumerate() {
                        a.push(round_to_i128(v * pow2(ms.m[k])));
                    }
                    for (j, (x, y)) in PAIRS.iter().enumerate() {
                        b.push(round_to_i128(lobe[*x] * lobe[*y] * pow2(ms.mm[j])));
                    }
                }
                c.moments.push((a, b));
            }
        }
        if let Some(w) = &o.walls {
            c.walls = [w.left.fx, w.left.fz, w.right.fx, w.right.fz];
        }
        if let Some(h) = &self.hist {
            let p = find(h.layer);
            let total: f64 = p.force_z.iter().sum();
            let mean = total / p.force_z.len() as f64;
            let mut counts = HistogramCounts {
                counts: vec![0; h.bins],
                overflow: 0,
                negative: 0,
            };
            if mean > 0.0 {
                for &f in &p.force_z {
                    let v = f / mean;
                    if v < 0.0 {
                        counts.negative += 1;
                    } else if v >= h.max {
                        counts.overflow += 1;
                    } else {
                        counts.counts[((v / h.max) * h.bins as f64) as usize] += 1;
                    }
                }
            }
            c.hist = Some(counts);
        }
        let b = o.base.total();
        let (mut fx, mut fz) = (b[0], b[1]);
        if let Some(w) = &o.walls {
            fx += w.left.fx + w.right.fx;
            fz += w.left.fz + w.right.fz;
        }
        let scale = o
            .total_load
            .fx
            .hypot(o.total_load.fz)
            .max(f64::MIN_POSITIVE);
        c.residual = (fx - o.total_load.fx).hypot(fz - o.total_load.fz) / scale;
        Ok(c)
    }
}

fn realisation(
    sc: &Scenario,
    domain: &Domain,
    plan: &NoisyPlan,
    index: u64,
) -> Result<Outcome, PropagationError> {
    let mut rng = block_stream(sc.seed, index);
    plan.with_kernel(Realise {
        domain,
        sc,
        rng: &mut rng,
    })
}

/// The scenario an ensemble actually propagates: profiles for the histogram layer added.
fn recording_scenario(sc: &Scenario) -> Scenario {
    let mut s = sc.clone();
    if let Some(h) = &sc.output.force_histogram {
        if h.layer != sc.lattice.layers() && !s.output.profiles.contains(&h.layer) {
            s.output.profiles.push(h.layer);
        }
    }
    s
}

fn recorded_layers(sc: &Scenario) -> Vec<usize> {
    let mut v = sc.output.profiles.clone();
    v.sort_unstable();
    v.dedup();
    v.retain(|&l| l != sc.lattice.layers());
    v.push(sc.lattice.layers());
    v
}

impl EnsembleSums {
    fn empty(
        sc: &Scenario,
        scales: Scales,
        sites: &[usize],
        moment_scales: Option<MomentScales>,
    ) -> EnsembleSums {
        let layers = recorded_layers(sc);
        EnsembleSums {
            scales,
            count: 0,
            profiles: layers
                .iter()
                .zip(sites)
                .map(|(&layer, &m)| ProfileSums {
                    layer,
                    fz: Exact::zeros(m),
                    fz2: Exact::zeros(m),
                    fx: Exact::zeros(m),
                    fx2: Exact::zeros(m),
                })
                .collect(),
            walls: Exact::zeros(4),
            walls2: Exact::zeros(4),
            histogram: sc.output.force_histogram.as_ref().map(|h| HistogramCounts {
                counts: vec![0; h.bins],
                overflow: 0,
                negative: 0,
            }),
            moments: if moment_scales.is_some() {
                layers
                    .iter()
                    .map(|_| (Exact::zeros(6), Exact::zeros(12)))
                    .collect()
            } else {
                Vec::new()
            },
            moment_scales,
            max_residual: 0.0,
            grain_updates: 0,
        }
    }

    fn add(&mut self, c: &Contribution) {
        self.count += 1;
        for (k, p) in self.profiles.iter_mut().enumerate() {
            for (a, b) in p.fz.0.iter_mut().zip(&c.fz[k]) {
                *a += *b;
            }
            for (a, b) in p.fz2.0.iter_mut().zip(&c.fz2[k]) {
                *a += *b;
            }
            for (a, b) in p.fx.0.iter_mut().zip(&c.fx[k]) {
                *a += *b;
            }
            for (a, b) in p.fx2.0.iter_mut().zip(&c.fx2[k]) {
                *a += *b;
            }
        }
        for j in 0..4 {
            self.walls.0[j] += self.scales.q1(c.walls[j]);
            self.walls2.0[j] += self.scales.q2(c.walls[j]);
        }
        if let (Some(h), Some(ch)) = (&mut self.histogram, &c.hist) {
            for (a, b) in h.counts.iter_mut().zip(&ch.counts) {
                *a += b;
            }
            h.overflow += ch.overflow;
            h.negative += ch.negative;
        }
        for (acc, (a, b)) in self.moments.iter_mut().zip(&c.moments) {
            for (x, y) in acc.0 .0.iter_mut().zip(a) {
                *x += *y;
            }
            for (x, y) in acc.1 .0.iter_mut().zip(b) {
                *x += *y;
            }
        }
        self.max_residual = self.max_residual.max(c.residual);
        self.grain_updates += c.updates;
    }

    /// Combine the sums of another, disjoint set of realisations.
    pub fn merge(&mut self, o: &EnsembleSums) -> Result<(), EnsembleError> {
        if self.scales != o.scales || self.profiles.len() != o.profiles.len() {
            return Err(EnsembleError::Merge(
                "the partial results come from different scenarios".into(),
            ));
        }
        for (a, b) in self.profiles.iter_mut().zip(&o.profiles) {
            if a.layer != b.layer || a.fz.0.len() != b.fz.0.len() {
                return Err(EnsembleError::Merge(format!(
                    "profile layers differ ({} vs {})",
                    a.layer, b.layer
                )));
            }
            a.fz.add(&b.fz);
            a.fz2.add(&b.fz2);
            a.fx.add(&b.fx);
            a.fx2.add(&b.fx2);
        }
        self.walls.add(&o.walls);
        self.walls2.add(&o.walls2);
        match (&mut self.histogram, &o.histogram) {
            (Some(a), Some(b)) => {
                for (x, y) in a.counts.iter_mut().zip(&b.counts) {
                    *x += y;
                }
                a.overflow += b.overflow;
                a.negative += b.negative;
            }
            (None, None) => {}
            _ => return Err(EnsembleError::Merge("histogram settings differ".into())),
        }
        if self.moment_scales != o.moment_scales || self.moments.len() != o.moments.len() {
            return Err(EnsembleError::Merge("moment settings differ".into()));
        }
        for (a, b) in self.moments.iter_mut().zip(&o.moments) {
            a.0.add(&b.0);
            a.1.add(&b.1);
        }
        self.count += o.count;
        self.max_residual = self.max_residual.max(o.max_residual);
        self.grain_updates += o.grain_updates;
        Ok(())
    }
}

/// Mean and standard error of one ensemble run.
#[derive(Clone, Debug)]
pub struct EnsembleOutcome {
    /// Deterministic facts and mean profiles (profile fields `*_mean`, `*_stderr` filled).
    pub outcome: Outcome,
    /// Realisations.
    pub samples: u64,
    /// Histogram counts and settings.
    pub histogram: Option<(crate::scenario::HistogramSpec, HistogramCounts)>,
    /// Largest conservation residual of any realisation.
    pub max_residual: f64,
    /// Mean wall forces' standard errors: left fx, left fz, right fx, right fz.
    pub walls_stderr: Option<[f64; 4]>,
    /// Point-load responses: measured mean-ray statistics per recorded depth.
    pub rays: Option<Vec<crate::mean_response::DepthStats>>,
}

/// Run realisations `start..end` (all of them unless sharded), continuing `resume` if given.
pub fn run(
    sc: &Scenario,
    opts: &EnsembleOptions,
    resume: Option<Partial>,
) -> Result<Partial, EnsembleError> {
    sc.validate()?;
    let rec_sc = recording_scenario(sc);
    let domain = Domain::new(&rec_sc);
    let plan = noisy_plan(sc)?;
    // A probe realisation fixes the site grids and the total load (both deterministic).
    let probe =
        realisation(&rec_sc, &domain, &plan, 0).map_err(|e| EnsembleError::Realisation {
            index: 0,
            source: e,
        })?;
    let total = probe.total_load.fx.hypot(probe.total_load.fz);
    let scales = Scales::new(total, sc.samples);
    let layers = recorded_layers(sc);
    let sites: Vec<usize> = layers
        .iter()
        .map(|&l| {
            if l == probe.base.layer {
                probe.base.x.len()
            } else {
                probe
                    .profiles
                    .iter()
                    .find(|p| p.layer == l)
                    .expect("profile")
                    .x
                    .len()
            }
        })
        .collect();
    let moment_scales = response_centre(sc).map(|centre| {
        let xmax = std::iter::once(&probe.base)
            .chain(&probe.profiles)
            .flat_map(|p| p.x.iter())
            .fold(0.0f64, |m, x| m.max((x - centre).abs()));
        MomentScales::new(
            total,
            xmax,
            sc.samples,
            centre,
            crate::mean_response::is_scalar(sc),
        )
    });
    let recorder = Recorder {
        layers,
        hist: sc.output.force_histogram.clone(),
        scales,
        moments: moment_scales,
    };
    let (start, end) = match opts.shard {
        Some((k, n)) => shard_range(sc.samples, k, n),
        None => (0, sc.samples),
    };
    let mut partial = match resume {
        Some(p) => p,
        None => Partial {
            forcelattice_version: env!("CARGO_PKG_VERSION").to_string(),
            scenario: sc.to_value(),
            start,
            end,
            done: start,
            sums: EnsembleSums::empty(sc, scales, &sites, moment_scales),
        },
    };
    let threads = if opts.threads == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        opts.threads
    };
    #[cfg(feature = "parallel")]
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|_| EnsembleError::Threads(threads))?;
    let bar = if opts.progress {
        let pb = indicatif::ProgressBar::new(partial.end - partial.start);
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} realisations, {per_sec}, ETA {eta}",
            )
            .expect("valid template"),
        );
        pb.set_position(partial.done - partial.start);
        Some(pb)
    } else {
        None
    };
    let mut last_checkpoint = Instant::now();
    let batch = (8 * threads).max(8) as u64;
    while partial.done < partial.end {
        let lo = partial.done;
        let hi = (lo + batch).min(partial.end);
        let one = |i: u64| -> Result<Contribution, EnsembleError> {
            if i == 0 {
                // the probe was realisation 0
                return recorder.contribution(0, &probe);
            }
            let o = realisation(&rec_sc, &domain, &plan, i).map_err(|e| {
                EnsembleError::Realisation {
                    index: i,
                    source: e,
                }
            })?;
            recorder.contribution(i, &o)
        };
        #[cfg(feature = "parallel")]
        let contributions: Vec<Result<Contribution, EnsembleError>> = pool.install(|| {
            use rayon::prelude::*;
            (lo..hi).into_par_iter().map(one).collect()
        });
        #[cfg(not(feature = "parallel"))]
        let contributions: Vec<Result<Contribution, EnsembleError>> = (lo..hi).map(one).collect();
        for c in contributions {
            partial.sums.add(&c?);
        }
        partial.done = hi;
        if let Some(pb) = &bar {
            pb.set_position(hi - partial.start);
        }
        if let Some((dir, every)) = &opts.checkpoint {
            if partial.done < partial.end && last_checkpoint.elapsed() >= *every {
                write_checkpoint(dir, &partial)?;
                last_checkpoint = Instant::now();
            }
        }
    }
    if let Some(pb) = bar {
        pb.finish_and_clear();
    }
    let _ = threads;
    Ok(partial)
}

/// For a point-load response (weightless grains, no overload, one point load): the load's x.
pub fn response_centre(sc: &Scenario) -> Option<f64> {
    let l = &sc.load;
    (l.grain_weight == 0.0 && l.overload == 0.0 && l.point_loads.len() == 1)
        .then(|| l.point_loads[0].x)
}

/// File name of the checkpoint inside an output directory.
pub const CHECKPOINT: &str = "checkpoint.json";
/// File name of the partial (mergeable) sums inside an output directory.
pub const PARTIAL: &str = "partial.json";

/// Write `dir/checkpoint.json` atomically.
pub fn write_checkpoint(dir: &Path, p: &Partial) -> Result<(), EnsembleError> {
    std::fs::create_dir_all(dir).map_err(|e| ReportError::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let json = serde_json::to_vec(p).expect("partial serialises");
    write_atomic(&dir.join(CHECKPOINT), &json)?;
    Ok(())
}

/// Read a partial or checkpoint file.
pub fn read_partial(path: &Path) -> Result<Partial, EnsembleError> {
    let text = std::fs::read_to_string(path).map_err(|e| EnsembleError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| EnsembleError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Combine partial results of disjoint realisation ranges of one scenario.
pub fn merge(parts: &[Partial]) -> Result<Partial, EnsembleError> {
    let Some(first) = parts.first() else {
        return Err(EnsembleError::Merge("no partial results given".into()));
    };
    let mut sorted: Vec<&Partial> = parts.iter().collect();
    sorted.sort_by_key(|p| p.start);
    for p in &sorted {
        if p.scenario != first.scenario {
            return Err(EnsembleError::Merge(
                "the partial results come from different scenarios (compare their `scenario`)"
                    .into(),
            ));
        }
        if p.done != p.end {
            return Err(EnsembleError::Merge(format!(
                "the shard covering {}..{} is incomplete (stopped at {}); resume it first",
                p.start, p.end, p.done
            )));
        }
    }
    let mut out = sorted[0].clone();
    for p in &sorted[1..] {
        if p.start != out.end {
            return Err(EnsembleError::Merge(format!(
                "realisation ranges are not contiguous and disjoint: {}..{} then {}..{}",
                out.start, out.end, p.start, p.end
            )));
        }
        out.sums.merge(&p.sums)?;
        out.end = p.end;
        out.done = p.end;
    }
    Ok(out)
}

/// Means and standard errors of a finished set of realisations.
pub fn finish(sc: &Scenario, p: &Partial) -> Result<EnsembleOutcome, EnsembleError> {
    let rec_sc = recording_scenario(sc);
    let domain = Domain::new(&rec_sc);
    let plan = noisy_plan(sc)?;
    // The geometry (positions, cell widths, total load) is the same in every realisation.
    let mut o =
        realisation(&rec_sc, &domain, &plan, 0).map_err(|e| EnsembleError::Realisation {
            index: 0,
            source: e,
        })?;
    let n = p.sums.count;
    let sc_ = p.sums.scales;
    let fill = |prof: &mut Profile, s: &ProfileSums| {
        let m = prof.x.len();
        for j in 0..m {
            let fz = sc_.mean(s.fz.0[j], n);
            let fx = sc_.mean(s.fx.0[j], n);
            prof.force_z[j] = fz;
            prof.force_x[j] = fx;
            prof.sigma_zz[j] = fz / prof.cell_width[j];
            prof.sigma_xz[j] = fx / prof.cell_width[j];
        }
        prof.sigma_zz_mean = Some(prof.sigma_zz.clone());
        prof.sigma_xz_mean = Some(prof.sigma_xz.clone());
        prof.sigma_zz_stderr = Some(
            (0..m)
                .map(|j| sc_.stderr(s.fz.0[j], s.fz2.0[j], n) / prof.cell_width[j])
                .collect(),
        );
        prof.sigma_xz_stderr = Some(
            (0..m)
                .map(|j| sc_.stderr(s.fx.0[j], s.fx2.0[j], n) / prof.cell_width[j])
                .collect(),
        );
    };
    for s in &p.sums.profiles {
        if s.layer == o.base.layer {
            fill(&mut o.base, s);
        }
        if let Some(prof) = o.profiles.iter_mut().find(|q| q.layer == s.layer) {
            fill(prof, s);
        }
    }
    // Drop the profile recorded only for the histogram.
    o.profiles.retain(|q| sc.output.profiles.contains(&q.layer));
    let walls_stderr = o.walls.as_mut().map(|w| {
        let m: Vec<f64> = (0..4).map(|j| sc_.mean(p.sums.walls.0[j], n)).collect();
        w.left.fx = m[0];
        w.left.fz = m[1];
        w.right.fx = m[2];
        w.right.fz = m[3];
        let e: Vec<f64> = (0..4)
            .map(|j| sc_.stderr(p.sums.walls.0[j], p.sums.walls2.0[j], n))
            .collect();
        [e[0], e[1], e[2], e[3]]
    });
    o.grain_updates = p.sums.grain_updates;
    let load_layer = sc.load.point_loads.first().map(|l| l.layer).unwrap_or(0);
    let rays = p.sums.moment_scales.map(|ms| {
        let nlobes = if ms.single { 1 } else { 2 };
        p.sums
            .profiles
            .iter()
            .zip(&p.sums.moments)
            .map(|(prof, (m, mm))| {
                let lobes = (0..nlobes)
                    .map(|lobe| {
                        let mut mean = [0.0; 3];
                        for (k, v) in mean.iter_mut().enumerate() {
                            *v = m.0[3 * lobe + k] as f64 / 2f64.powi(ms.m[k]) / n as f64;
                        }
                        let mut e2 = [[0.0; 3]; 3];
                        for (j, (a, b)) in PAIRS.iter().enumerate() {
                            let v = mm.0[6 * lobe + j] as f64 / 2f64.powi(ms.mm[j]) / n as f64;
                            e2[*a][*b] = v;
                            e2[*b][*a] = v;
                        }
                        let mut cov = [[0.0; 3]; 3];
                        for a in 0..3 {
                            for b in 0..3 {
                                cov[a][b] = (e2[a][b] - mean[a] * mean[b]) * n as f64
                                    / (n as f64 - 1.0).max(1.0);
                            }
                        }
                        crate::mean_response::mc_lobe_stats(&mean, &cov, n)
                    })
                    .collect();
                crate::mean_response::DepthStats {
                    layer: prof.layer,
                    depth: prof.layer as f64 - load_layer as f64,
                    lobes,
                }
            })
            .collect()
    });
    Ok(EnsembleOutcome {
        rays,
        outcome: o,
        samples: n,
        histogram: sc
            .output
            .force_histogram
            .clone()
            .zip(p.sums.histogram.clone()),
        max_residual: p.sums.max_residual,
        walls_stderr,
    })
}

/// The q-model's mean-field load distribution for fractions uniform on the simplex
/// (PHYSICS.md item 5): `P(v) = N^N v^(N−1) e^(−Nv) / (N−1)!`.
pub fn q_model_load_density(n: usize, v: f64) -> f64 {
    if v < 0.0 {
        return 0.0;
    }
    let nf = n as f64;
    let fact: f64 = (1..n).map(|k| k as f64).product();
    nf.powi(n as i32) * v.powi(n as i32 - 1) * (-nf * v).exp() / fact
}

/// The mean force vector at a profile site (for tests and summaries).
pub fn mean_force(p: &Profile, j: usize) -> Force {
    [p.force_x[j], p.force_z[j]]
}

#[cfg(test)]
mod quantise_tests {
    use super::{pow2, round_to_i128};

    #[test]
    fn round_to_i128_is_round_then_cast() {
        let mut special = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            4503599627370495.5,
            4503599627370497.0,
            1e30,
            -1e30,
            1.7e38,
            -1.7e38,
            1e39,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        // a deterministic spread over magnitudes and signs
        let mut z = 0x1234_5678_9ABC_DEF0u64;
        for _ in 0..200_000 {
            z = crate::rng::splitmix64(&mut z.clone()) ^ z.rotate_left(17);
            let mant = f64::from_bits((z >> 12) | 0x3FF0_0000_0000_0000);
            let e = (z % 260) as i32 - 130;
            let x = mant * pow2(e) * if z & 1 == 0 { 1.0 } else { -1.0 };
            special.push(x);
            special.push(x.trunc() + 0.5);
        }
        for x in special {
            assert_eq!(round_to_i128(x), x.round() as i128, "{x:e}");
        }
    }

    #[test]
    fn pow2_is_powi() {
        for k in -1100..1100 {
            assert_eq!(pow2(k).to_bits(), 2f64.powi(k).to_bits(), "2^{k}");
        }
    }
}
