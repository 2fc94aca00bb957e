//! Ensemble-mean response of a noisy rule: the exact averaged recursion and its diffusive rays.
//!
//! A noisy rule draws its coefficients independently for every grain and layer, independent of the
//! forces arriving from above; every rule is linear in the forces. So the ensemble mean of the forces
//! obeys the deterministic recursion whose layer operator is the average ⟨T⟩ of the random one
//! (docs/physics.md, "Noise: the mean recursion and diffusive rays"): the same engine run with a [`LinearKernel`] whose coefficients are the exact
//! expectations of the noisy rule's coefficients ([`mean_coefs`], by quadrature over the laws).
//!
//! From the Fourier symbol of ⟨T⟩ for a weightless point load, `T(k) = Σ_b A_b e^{−i k dx_b}`, the small-k
//! expansion of each eigenvalue `λ(k) ≈ exp(−i v k − D k²)` gives each mean ray's speed `v`
//! (horizontal distance per layer) and diffusion constant `D` (its variance grows by `2D` per layer).

use crate::engine::{propagate_with, Outcome, Profile, PropagationError};
use crate::lattice::Domain;
use crate::rules::rule::MeanResponse;
use crate::rules::{LatticeShape, LinearCoefs, LinearKernel, RuleError};
use crate::scenario::{Construction, LatticeSpec, Scenario, Valid};
use serde::Serialize;

/// Exact mean coefficients of the rule of each part (right part, left/mirrored part).
///
/// A rule whose row force enters the incident sum (beyond a [`LinearCoefs`]) has
/// fixed parameters only; it is given its own coefficients, which describe its diagonals only.
pub fn mean_coefs(sc: &Scenario) -> Result<[LinearCoefs; 2], RuleError> {
    Ok(mean_of(sc)?.coefs)
}

/// The rule's exact mean recursion (coefficients and linear-kernel shape).
///
/// An error naming the random parameters if a mean coefficient is not finite (a law whose exact
/// statistics the quadrature cannot give; such laws are refused when the scenario is validated,
/// so for a valid scenario this is a guard, never a panic).
fn mean_of(sc: &Scenario) -> Result<MeanResponse, RuleError> {
    let sieved = matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Sieved,
            ..
        }
    );
    let m = sc.rule.mean_response(sieved)?;
    if m.coefs.iter().flat_map(|c| c.to_vec()).all(f64::is_finite) {
        return Ok(m);
    }
    let params = sc.rule.params();
    let random: Vec<String> = params
        .iter()
        .filter(|(_, p, _)| !p.is_fixed())
        .map(|(k, p, _)| format!("rule.{k} = {p}"))
        .collect();
    Err(crate::rules::rule::invalid(
        random
            .first()
            .map_or("rule", |s| s.split(" = ").next().unwrap_or("rule")),
        random.join(", "),
        "the exact mean of the rule's coefficients over this law is not finite (the quadrature of its statistics failed); use a less extreme law",
    ))
}

/// The exact ensemble-mean outcome: the engine run with the averaged coefficients.
pub fn exact_mean(sc: &Valid) -> Result<Outcome, PropagationError> {
    if !sc.rule.is_noisy() {
        // a fixed rule is its own mean
        return crate::engine::propagate(sc);
    }
    let d = Domain::new(sc);
    let m = mean_of(sc).map_err(crate::scenario::ScenarioError::from)?;
    let [c0, c1] = m.coefs;
    match (m.bonds, m.row) {
        (3, _) => propagate_with(
            &d,
            sc,
            [LinearKernel::<3, false>(c0), LinearKernel::<3, false>(c1)],
            None,
        ),
        (_, true) => propagate_with(
            &d,
            sc,
            [LinearKernel::<2, true>(c0), LinearKernel::<2, true>(c1)],
            None,
        ),
        _ => propagate_with(
            &d,
            sc,
            [LinearKernel::<2, false>(c0), LinearKernel::<2, false>(c1)],
            None,
        ),
    }
}

/// A mean ray predicted by the symbol of the averaged layer operator.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct RayTheory {
    /// Horizontal distance travelled per layer.
    pub speed: f64,
    /// Diffusion constant: the ray's variance grows by `2 D` per layer.
    pub diffusion: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct C(f64, f64);
impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn scale(self, s: f64) -> C {
        C(self.0 * s, self.1 * s)
    }
    fn sqrt(self) -> C {
        let r = self.0.hypot(self.1);
        let re = ((r + self.0) / 2.0).max(0.0).sqrt();
        let im = ((r - self.0) / 2.0).max(0.0).sqrt().copysign(self.1);
        C(re, im)
    }
    fn ln(self) -> C {
        C(self.0.hypot(self.1).ln(), self.1.atan2(self.0))
    }
}

/// The 2×2 complex symbol at wavenumber `k` (incident-force block `A`), row-major.
fn symbol(coefs: &LinearCoefs, bonds: usize, dx: &[f64; 3], k: f64) -> [C; 4] {
    let mut t = [C(0.0, 0.0); 4];
    for (b, d) in dx.iter().enumerate().take(bonds) {
        let ph = C((k * d).cos(), -(k * d).sin());
        for (e, te) in t.iter_mut().enumerate() {
            *te = te.add(ph.scale(coefs.a[b][e]));
        }
    }
    t
}

/// Eigenvalues of the 2×2 complex symbol at wavenumber `k` (incident-force block `A`).
fn symbol_eigs(coefs: &LinearCoefs, bonds: usize, dx: &[f64; 3], k: f64, scalar: bool) -> [C; 2] {
    let t = symbol(coefs, bonds, dx, k);
    if scalar {
        // q-model: only the vertical component is carried
        return [t[3], t[3]];
    }
    let tr = t[0].add(t[3]);
    let det = t[0].mul(t[3]).sub(t[1].mul(t[2]));
    let disc = tr.mul(tr).sub(det.scale(4.0)).sqrt();
    [tr.add(disc).scale(0.5), tr.sub(disc).scale(0.5)]
}

/// Speeds and diffusion constants of the mean rays of a rule with averaged coefficients `coefs` on
/// a lattice of shape `shape`, from the small-k expansion of the symbol's eigenvalues.
pub fn symbol_rays(
    coefs: &LinearCoefs,
    shape: &LatticeShape,
    bonds: usize,
    scalar: bool,
) -> Vec<RayTheory> {
    let k = 1e-3 / shape.spacing.max(1e-300);
    let plus = symbol_eigs(coefs, bonds, &shape.bond_dx, k, scalar);
    let minus = symbol_eigs(coefs, bonds, &shape.bond_dx, -k, scalar);
    let mut rays = Vec::new();
    let n = if scalar { 1 } else { 2 };
    for p in plus.iter().take(n) {
        // pair with the eigenvalue at −k that is its complex conjugate image (λ(−k) = conj λ(k))
        let lp = p.ln();
        let Some(m) = minus.iter().min_by(|a, b| {
            let da = (a.0 - p.0).hypot(a.1 + p.1);
            let db = (b.0 - p.0).hypot(b.1 + p.1);
            da.total_cmp(&db)
        }) else {
            continue;
        };
        let lm = m.ln();
        let speed = -(lp.1 - lm.1) / (2.0 * k);
        let diffusion = -(lp.0 + lm.0) / (2.0 * k * k);
        rays.push(RayTheory { speed, diffusion });
    }
    rays.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    rays
}

/// Mean rays of a scenario's rule (right part's rule, own coordinates = real for x > 0); empty
/// if the mean coefficients cannot be computed (see [`noise_stability`] for the error).
pub fn mean_rays(sc: &Valid) -> Vec<RayTheory> {
    let Ok(m) = mean_of(sc) else {
        return Vec::new();
    };
    let shape = sc.shape();
    symbol_rays(&m.coefs[0], &shape, m.bonds, m.scalar)
}

/// How far above 1 the growth per layer may be and still count as stable (rounding of the
/// symbol's eigenvalues of a rule whose modes all have modulus 1 is ~1e-15).
pub const STABILITY_TOLERANCE: f64 = 1e-9;

/// Noise stability of a noisy rule (result.json `theory.mean_response`): the largest modulus of
/// the eigenvalues of the exactly averaged layer operator's symbol over all wavenumbers.
///
/// The ensemble mean of any force pattern obeys `⟨G_{n+1}⟩(k) = ⟨T⟩(k) ⟨G_n⟩(k)`, so a mode with
/// `|λ(k)| > 1` grows by that factor per layer: the mean response is unstable, and single
/// realisations (whose fluctuations the mean bounds from below) blow up with it. For the
/// two-neighbour rules with a random contact angle `|λ(k)|² = 1 + (g − 1) sin²(k s/2)` with
/// `g = ⟨tan θ⟩⟨cot θ⟩ ≥ 1` (`s` the column spacing), largest at the alternating mode
/// `k s = π` (docs/ensembles.md, "Noise stability").
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct NoiseStability {
    /// `max_k |λ(k)|`.
    pub growth_per_layer: f64,
    /// The wavenumber of the largest growth, times the column spacing, in `[0, π]` (`π`: the
    /// alternating mode, neighbouring grains of a row in antiphase).
    pub wavenumber_times_spacing: f64,
    /// `growth_per_layer ≤ 1 +` [`STABILITY_TOLERANCE`].
    pub stable: bool,
    /// The tolerance used.
    pub tolerance: f64,
}

/// `|λ|max` of the symbol at `k` (the larger eigenvalue modulus). The eigenvalues are
/// `(t00 + t11)/2 ± √(((t00 − t11)/2)² + t01 t10)`: unlike `tr² − 4 det`, the discriminant keeps
/// its relative accuracy where the two eigenvalues nearly coincide (k → 0, where both tend to 1),
/// so the modulus is accurate to rounding there instead of to its square root.
fn symbol_growth(m: &MeanResponse, dx: &[f64; 3], k: f64) -> f64 {
    let t = symbol(&m.coefs[0], m.bonds, dx, k);
    if m.scalar {
        return t[3].0.hypot(t[3].1);
    }
    let half = t[0].sub(t[3]).scale(0.5);
    let r = half.mul(half).add(t[1].mul(t[2])).sqrt();
    let mid = t[0].add(t[3]).scale(0.5);
    [mid.add(r), mid.sub(r)]
        .iter()
        .map(|l| l.0.hypot(l.1))
        .fold(0.0, f64::max)
}

/// Largest eigenvalue modulus of the averaged symbol over `k s ∈ [0, π]` (the symbol's modulus
/// is periodic in `k` with period `2π/s` and even in `k`): a grid of 2048 intervals, refined by
/// golden-section search around the best grid point. Deterministic rules give 1 (two sharp rays)
/// or less.
pub fn growth_of(m: &MeanResponse, shape: &LatticeShape) -> (f64, f64) {
    let s = shape.spacing;
    let dx = &shape.bond_dx;
    let n = 2048usize;
    let h = std::f64::consts::PI / n as f64;
    let f = |u: f64| symbol_growth(m, dx, u / s);
    let (mut best_u, mut best) = (0.0, f(0.0));
    for i in 1..=n {
        let u = i as f64 * h;
        let g = f(u);
        if g > best {
            (best_u, best) = (u, g);
        }
    }
    // golden section on [best_u − h, best_u + h]: 80 steps shrink it below 1e-16 of π
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (best_u - h, best_u + h);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc > fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    for (u, g) in [(c, fc), (d, fd)] {
        if g > best {
            (best_u, best) = (u, g);
        }
    }
    let u = best_u.abs();
    let u = if u > std::f64::consts::PI {
        2.0 * std::f64::consts::PI - u
    } else {
        u
    };
    (best, u)
}

/// The noise stability of a scenario's noisy rule (see [`NoiseStability`]); an error naming the
/// random parameters if their exact statistics cannot be computed.
pub fn noise_stability(sc: &Valid) -> Result<NoiseStability, RuleError> {
    let m = mean_of(sc)?;
    let (growth, u) = growth_of(&m, &sc.shape());
    Ok(NoiseStability {
        growth_per_layer: growth,
        wavenumber_times_spacing: u,
        stable: growth <= 1.0 + STABILITY_TOLERANCE,
        tolerance: STABILITY_TOLERANCE,
    })
}

/// Zeroth, first and second moments `(Σ f, Σ f x, Σ f x²)` of the vertical force of each lobe of a
/// profile, `x` measured from `centre`: lobe 0 is `x < centre`, lobe 1 is `x > centre`, a site on
/// the centre counts half in each. With `single` the whole profile is one lobe (returned twice).
pub fn lobe_moments(p: &Profile, centre: f64, single: bool) -> [[f64; 3]; 2] {
    let mut m = [[0.0; 3]; 2];
    for (x, f) in p.x.iter().zip(&p.force_z) {
        let u = x - centre;
        let w = [f, &(f * u), &(f * u * u)];
        let shares: [f64; 2] = if single {
            [1.0, 1.0]
        } else if u.abs() < 1e-9 {
            [0.5, 0.5]
        } else if u < 0.0 {
            [1.0, 0.0]
        } else {
            [0.0, 1.0]
        };
        for lobe in 0..2 {
            for k in 0..3 {
                m[lobe][k] += shares[lobe] * w[k];
            }
        }
    }
    m
}

/// Centroid and variance of a lobe from its moments.
pub fn centroid_variance(m: &[f64; 3]) -> (f64, f64) {
    let c = m[1] / m[0];
    (c, m[2] / m[0] - c * c)
}

/// One lobe of a mean response at one depth.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct LobeStats {
    /// Centroid (distance from the load).
    pub centroid: f64,
    /// Standard error of the centroid (Monte Carlo; 0 for the exact recursion).
    pub centroid_stderr: f64,
    /// Variance about the centroid.
    pub variance: f64,
    /// Standard error of the variance.
    pub variance_stderr: f64,
    /// Force carried by the lobe.
    pub weight: f64,
}

/// Lobe statistics of the rays at one depth.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DepthStats {
    /// Profile layer.
    pub layer: usize,
    /// Depth below the load.
    pub depth: f64,
    /// Left lobe, right lobe (a single lobe for the q-model).
    pub lobes: Vec<LobeStats>,
}

/// Exact-recursion lobe statistics of an outcome's profiles.
pub fn exact_depth_stats(
    o: &Outcome,
    centre: f64,
    load_layer: usize,
    single: bool,
) -> Vec<DepthStats> {
    let mut out = Vec::new();
    for p in o.profiles.iter().chain(std::iter::once(&o.base)) {
        let m = lobe_moments(p, centre, single);
        let n = if single { 1 } else { 2 };
        let lobes = m[..n]
            .iter()
            .map(|mm| {
                let (c, v) = centroid_variance(mm);
                LobeStats {
                    centroid: c,
                    centroid_stderr: 0.0,
                    variance: v,
                    variance_stderr: 0.0,
                    weight: mm[0],
                }
            })
            .collect();
        out.push(DepthStats {
            layer: p.layer,
            depth: (p.layer - load_layer) as f64,
            lobes,
        });
    }
    out.dedup_by(|a, b| a.layer == b.layer);
    out
}

/// Monte Carlo lobe statistics from the per-realisation moment sums: the mean moments `M_k`, and
/// their covariance from `Σ m_i m_j`, give centroid `M1/M0` and variance `M2/M0 − (M1/M0)²` with
/// standard errors by the delta method.
pub fn mc_lobe_stats(mean: &[f64; 3], cov: &[[f64; 3]; 3], n: u64) -> LobeStats {
    let (m0, m1, m2) = (mean[0], mean[1], mean[2]);
    let gc = [-m1 / (m0 * m0), 1.0 / m0, 0.0];
    let gv = [
        -m2 / (m0 * m0) + 2.0 * m1 * m1 / (m0 * m0 * m0),
        -2.0 * m1 / (m0 * m0),
        1.0 / m0,
    ];
    let quad = |g: &[f64; 3]| -> f64 {
        let mut s = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                s += g[i] * cov[i][j] * g[j];
            }
        }
        (s / n as f64).max(0.0).sqrt()
    };
    let (c, v) = centroid_variance(mean);
    LobeStats {
        centroid: c,
        centroid_stderr: quad(&gc),
        variance: v,
        variance_stderr: quad(&gv),
        weight: m0,
    }
}

/// Whether a kernel is scalar (the q-model), whose response is a single diffusing peak.
pub fn is_scalar(sc: &Scenario) -> bool {
    sc.rule.is_scalar()
}
