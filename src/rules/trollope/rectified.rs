//! Rectified Trollope rule: Trollope's grain, but the vector sum of every force on it is split.
//!
//! # Definition
//! The grain, its contacts and its shares are Trollope's ([`super::Trollope`]): two lower
//! diagonal contacts (outward `e_out = (s, c)`, inward `e_in = (−s, c)` in a part's own space, with
//! `s = sin θ`, `c = cos θ`, `t = tan θ`) and a horizontal contact with each row neighbour, the row
//! force `r` being passed toward own −x (toward the centreline of a wedge, the left wall of a slab).
//! *Rectified* means the grain cannot tell through which contact a force arrives: it first forms
//! the vector sum `F` of **all** the forces on it (the diagonal forces from the grains above, its
//! weight and external load, **and** the row force `(−r_in, 0)` from its outer row neighbour),
//! then splits `F` by Trollope's shares. Those shares are defined for a vertical force; a general
//! `F` is resolved into a part along the outward diagonal and a vertical part,
//! `F = f_out e_out + f_v ẑ`, `f_out = Fx/s`, `f_v = Fz − Fx/t`:
//! - the outward-diagonal part is carried straight on, as Trollope carries `p`;
//! - the vertical part is shared as Trollope shares weight: `f_v/[c(1+k)]` more on the outward
//!   diagonal, `k f_v/[c(1+k)]` on the inward one and `r_out = (1−k) t f_v/(1+k)` pushed on the inner
//!   row neighbour.
//!
//! So `r_out = β (Fz − Fx/t)` with `β = (1−k) t/(1+k)`, and the two diagonals carry `(Fx + r_out, Fz)`
//! (the reaction of the pushed neighbour included), decomposed uniquely:
//! `p' = (Fz/c + (Fx + r_out)/s)/2`, `q' = (Fz/c − (Fx + r_out)/s)/2`. Force balances on every grain.
//! For a vertical `F` (extra weight, or two equal pushes from above) this is exactly Trollope's
//! split, so the seed's objection is met: the rule depends on the vector sum only. `k = 1` gives
//! `r ≡ 0` and the symmetric rule.
//!
//! Because `r_in` is part of the sum, a row is solved by one sweep from its outer end (free
//! surface or right wall, where `r = 0`) toward the inner end: `r_out = β(Fz − Fx_above/t) + g r_in`
//! with `g = β/t = (1−k)/(1+k) < 1`, so a row force decays geometrically along the row instead of
//! accumulating as in Trollope's rule. The engine does this sweep ([`Kernel::ROW_IN_SUM`]); where
//! the rows of the two halves of a wedge meet, they are balanced and reported exactly as for
//! Trollope's rule.
//!
//! # Continuum limit: an OSL model, grain by grain
//! With the stress of the contact forces (`σ = (1/A) Σ f ⊗ ℓ`, area `A = 2t` per grain), one grain
//! contributes through its two diagonal bonds (`ℓ = (±t, 1)`, each force along its bond) and its
//! row contact to the inner neighbour (`f = (−r_out, 0)`, `ℓ = (−2t, 0)`). The diagonals carry
//! `D = (Fx + r_out, Fz)`, so `A σzz = Fz`, `A σxz = Dx = Fx + r_out` and
//! `A σxx = t² Fz + 2t r_out`. Eliminating `Fx = Dx − r_out` from `r_out = β (Fz − Fx/t)` gives
//! `r_out (1 − β/t) = β (Fz − Dx/t)`, i.e. `r_out = (1−k) t (Fz − Dx/t)/(2k)` **exactly, for every
//! grain** (whatever `r_in`), hence
//!
//! `σxx = (t²/k) σzz − (t(1−k)/k) σxz`, i.e. **η = tan²θ / k, μ = −tanθ (1−k)/k**
//!
//! contact by contact in every bin that holds whole grains (`coarse_graining` books each row
//! contact with the grain that pushes through it, its force taken from the engine's row sweep);
//! only the contact where a row ends (the shorter junction across a wedge's centreline, a wall)
//! breaks it, so the OSL fit leaves the bins touching a row's end out
//! (`tests/fit_vs_prediction.rs`: fitted η, μ equal the prediction to < 5e-15). No smoothness
//! of the field is needed. This holds
//! for the right half of a wedge (the half whose row runs toward −x; the left half of a poured
//! wedge is its mirror image, `μ → −μ`). The characteristic slopes, roots of `λ² − μλ − η =
//! (λ − t)(λ + t/k) = 0`, are `λ+ = tanθ` (the outward diagonal) and `λ− = −tanθ/k`: the
//! direction of the resultant `(−t, k)/(1+k)` of Trollope's inward-diagonal and row shares. So
//! rectifying merges Trollope's inward diagonal and horizontal characteristics into one; the model
//! is the continuum of the asymmetric two-neighbour rule with `tan θout = tan θ`,
//! `tan θin = tan θ / k`, and a poured wedge has a central dip (`μ < 0`).
//!
//! On the lattice the layer operator factorises (symbolic computation, checked by
//! `tests/trollope.rs`): at every wavenumber `κ` (per column of width `2t`) one eigenvalue is
//! exactly 1 — a force along `e_out` passes every grain unchanged, so an extra weight `δw` sends
//! `δw/[c(1+k)]` down its outward diagonal forever (vertical share `1/(1+k)`, the OSL value) —
//! and the other is `2k e^{iκ}/[(1+k) − (1−k) e^{iκ}]`, a geometric jump law: the inward share
//! `k/(1+k)` travels on a non-negative ray whose centroid moves exactly `−t/k` per layer and
//! whose variance grows by exactly `t²(1−k²)/k²` per layer (so its width ∝ √depth: two rays in
//! the continuum limit, as for the three-neighbour rule).
//!
//! # Why this resolution
//! Trollope's shares fix the split of a vertical force only; the horizontal part of `F` has one free
//! share, `r_out = β Fz + αx Fx`. The OSL coefficients are then `η = t² + 2tβ/(1+αx)`,
//! `μ = 2tαx/(1+αx)`, but on this lattice a force can move right by at most `t` per layer, so
//! the layer operator is stable only if `λ+ ≤ t`, i.e. `αx ≤ −β/t`. The choice here, `αx = −β/t`,
//! is the one member that carries a diagonal force straight on, as Trollope does. Sending the
//! horizontal part down the two diagonals (`αx = 0`) or carrying the inward diagonal straight
//! (`αx = +β/t`) gives `λ+ > t`: the layer operator then has modes that grow (by up to 1.87 and
//! 5.0 per layer at k = 0.2). Leaving `r_in` out of the sum (`r' = r + β Fz`, passed straight
//! through) makes the horizontal force grow without bound with depth. Sending the horizontal part
//! to the row (`αx = −1`) makes the diagonal ratio fixed (1 : k): a scalar q-model, one diffusing
//! ray, not OSL. `tests/trollope.rs` checks the chosen rule's rays against `λ±`.
//!
//! ```
//! use forcelattice::rules::{Kernel, TrollopeRectified, Trollope};
//! let (theta, k) = (30f64.to_radians(), 0.4);
//! let r = TrollopeRectified::new(theta, k);
//! // a vertical force is split exactly as Trollope splits weight
//! let f = [0.0, 1.0];
//! let out = r.split(0, [r.row_out(0, f), 0.0], f);
//! let tro = Trollope::new(theta, k).split(0, [0.0, 0.0], f);
//! assert!((out[0][1] - tro[0][1]).abs() < 1e-15 && (out[1][1] - tro[1][1]).abs() < 1e-15);
//! // a force along the outward diagonal passes straight on and pushes no row force
//! let (s, c) = theta.sin_cos();
//! assert!(r.row_out(0, [s, c]).abs() < 1e-15);
//! ```

use super::kernel::staggered_shape;
use crate::arch::simd::Simd;
use crate::rules::lanes::{fold_vectors, scalar_rest};
use crate::rules::{Block, Force, Kernel, LatticeShape, BLOCK_CAP};

/// Rectified Trollope rule with diagonal angle `θ` and share `0 < k ≤ 1` (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrollopeRectified {
    theta: f64,
    k: f64,
    sin: f64,
    cos: f64,
    inv_sin: f64,
    inv_cos: f64,
    /// β = (1−k) t/(1+k): row push per unit of vertical part `f_v`.
    beta: f64,
    /// β / t.
    beta_over_t: f64,
}

impl TrollopeRectified {
    /// Rule with diagonal angle `theta` (radians, in (0, π/2)) and `k` in (0, 1].
    pub fn new(theta: f64, k: f64) -> Self {
        let (s, c) = theta.sin_cos();
        let t = theta.tan();
        let beta = (1.0 - k) * t / (1.0 + k);
        TrollopeRectified {
            theta,
            k,
            sin: s,
            cos: c,
            inv_sin: 1.0 / s,
            inv_cos: 1.0 / c,
            beta,
            beta_over_t: (1.0 - k) / (1.0 + k),
        }
    }

    /// The share `k`.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// In its own space the rule of a mirrored part is the same rule.
    pub fn mirrored(&self) -> Self {
        *self
    }

    /// Trollope's lattice: spacing `2 tan θ`, drift `tan θ`.
    pub fn shape(&self) -> LatticeShape {
        staggered_shape(self.theta)
    }

    /// OSL coefficients `(η, μ)` of the continuum limit (right half of a wedge, row toward −x):
    /// `η = tan²θ/k`, `μ = −tanθ (1−k)/k`.
    pub fn osl(&self) -> (f64, f64) {
        let t = self.theta.tan();
        (t * t / self.k, -t * (1.0 - self.k) / self.k)
    }
}

impl Kernel for TrollopeRectified {
    const BONDS: usize = 2;
    const OFFSETS: [i64; 3] = [-1, 0, 0];
    const ROW: bool = true;
    const ROW_IN_SUM: bool = true;
    // no row push: the row force is in the incident force
    const UNIFORM_ROW_PUSH: bool = true;

    /// Splits `inc + own` along the two diagonals; the engine has already added the row terms
    /// `(r_out − r_in, 0)` to `inc` (see [`Kernel::ROW_IN_SUM`]).
    #[inline(always)]
    fn split(&self, _i: usize, inc: Force, own: Force) -> [Force; 3] {
        let fx = inc[0] + own[0];
        let fz = inc[1] + own[1];
        let a = fz * self.inv_cos;
        let b = fx * self.inv_sin;
        let p = 0.5 * (a + b);
        let q = 0.5 * (a - b);
        [
            [-q * self.sin, q * self.cos],
            [p * self.sin, p * self.cos],
            [0.0, 0.0],
        ]
    }

    // both diagonals lie along fixed directions: −q·sin θ is q·(−sin θ) exactly
    const ALONG: [bool; 3] = [true, true, false];

    #[inline(always)]
    fn along(&self, _i: usize, inc: Force, own: Force) -> [f64; 3] {
        let a = (inc[1] + own[1]) * self.inv_cos;
        let b = (inc[0] + own[0]) * self.inv_sin;
        [0.5 * (a - b), 0.5 * (a + b), 0.0]
    }

    #[inline(always)]
    fn directions(&self) -> [Force; 3] {
        [[-self.sin, self.cos], [self.sin, self.cos], [0.0; 2]]
    }

    /// The contact magnitudes are the diagonal forces `q` and `p` themselves.
    #[inline(always)]
    fn contact_forces(&self, i: usize, inc: Force, own: Force) -> [f64; 3] {
        self.along(i, inc, own)
    }

    const LANES: bool = true;

    #[inline(always)]
    fn split_block_lanes<S: Simd, const COUNT: bool>(
        &self,
        s: S,
        i0: usize,
        fx: &[f64],
        fz: &[f64],
        own: Force,
        out: &mut Block,
        from: usize,
    ) {
        let n = fx.len().min(fz.len()).min(BLOCK_CAP);
        let (fx, fz) = (&fx[..n], &fz[..n]);
        let (o0, o1, half) = (s.splat(own[0]), s.splat(own[1]), s.splat(0.5));
        let (inv_cos, inv_sin) = (s.splat(self.inv_cos), s.splat(self.inv_sin));
        let Block { z, checks, .. } = &mut *out;
        let [z0, z1, _] = z;
        // `along`: the magnitudes stored for both diagonals are the contacts
        let outs = [&mut z0[..], &mut z1[..]];
        let done =
            fold_vectors::<S, COUNT, _, _>(s, n, from, 2, checks, [fx, fz], outs, |[x, z]| {
                let a = s.mul(s.add(z, o1), inv_cos);
                let b = s.mul(s.add(x, o0), inv_sin);
                let (q, p) = (s.mul(half, s.sub(a, b)), s.mul(half, s.add(a, b)));
                ([q, p], [q, p, p])
            });
        scalar_rest::<_, COUNT>(self, i0, fx, fz, own, out, done, from);
    }

    #[inline(always)]
    fn row_out(&self, _i: usize, f: Force) -> f64 {
        // β (Fz − Fx/t) = β Fz − (β/t) Fx
        self.beta * f[1] - self.beta_over_t * f[0]
    }

    #[inline(always)]
    fn horizontal_correction(&self, _i: usize, hx: f64) -> [Force; 3] {
        // δp = hx/(2s) along (s, c), δq = −δp along (−s, c): net (hx, 0).
        let dp = 0.5 * hx * self.inv_sin;
        [
            [dp * self.sin, -dp * self.cos],
            [dp * self.sin, dp * self.cos],
            [0.0, 0.0],
        ]
    }
}
