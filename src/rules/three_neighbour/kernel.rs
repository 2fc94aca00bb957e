//! Three-neighbour rule (Claudin et al. 1998): bonds below-left, directly below, below-right.

use crate::arch::simd::Simd;
use crate::rules::lanes::{fold_vectors, scalar_rest};
use crate::rules::{Block, Force, Kernel, LatticeShape, BLOCK_CAP};

/// Three-neighbour rule: diagonal bonds at `±θ` and a vertical bond carrying `f2 = α (f1 + f3)`.
///
/// Force balance gives `f1 + f3 = Fz/(cos θ + α)` and `f3 − f1 = Fx / sin θ`.
///
/// ```
/// use forcelattice::rules::{Kernel, ThreeNeighbour};
/// let r = ThreeNeighbour::new(45f64.to_radians(), 0.5);
/// let out = r.split(0, [0.0, 0.0], [0.0, 1.0]);
/// let fz: f64 = out.iter().map(|f| f[1]).sum();
/// assert!((fz - 1.0).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThreeNeighbour {
    theta: f64,
    alpha: f64,
    inv_sum: f64,
    inv_sin: f64,
    sin: f64,
    cos: f64,
}

impl ThreeNeighbour {
    /// Rule with diagonal angle `theta` (radians, in (0, π/2)) and vertical share `alpha ≥ 0`.
    pub fn new(theta: f64, alpha: f64) -> Self {
        ThreeNeighbour {
            theta,
            alpha,
            inv_sum: 1.0 / (theta.cos() + alpha),
            inv_sin: 1.0 / theta.sin(),
            sin: theta.sin(),
            cos: theta.cos(),
        }
    }

    /// The rule is mirror-symmetric.
    pub fn mirrored(&self) -> Self {
        *self
    }

    /// Square lattice of spacing `tan θ`, no drift.
    pub fn shape(&self) -> LatticeShape {
        let t = self.theta.tan();
        LatticeShape {
            spacing: t,
            drift: 0.0,
            bond_dx: [-t, 0.0, t],
        }
    }

    /// The vertical share `α`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
}

impl Kernel for ThreeNeighbour {
    const BONDS: usize = 3;
    const OFFSETS: [i64; 3] = [-1, 0, 1];
    const X_BONDS: [bool; 3] = [true, false, true];
    // l = f1 · (−sin θ, cos θ): −f1·sin θ is f1·(−sin θ) exactly
    const ALONG: [bool; 3] = [true, false, false];

    #[inline(always)]
    fn along(&self, _i: usize, inc: Force, own: Force) -> [f64; 3] {
        let sum = (inc[1] + own[1]) * self.inv_sum;
        let diff = (inc[0] + own[0]) * self.inv_sin;
        [0.5 * (sum - diff), 0.0, 0.0]
    }

    #[inline(always)]
    fn directions(&self) -> [Force; 3] {
        [[-self.sin, self.cos], [0.0; 2], [0.0; 2]]
    }

    #[inline(always)]
    fn split(&self, _i: usize, inc: Force, own: Force) -> [Force; 3] {
        let fx = inc[0] + own[0];
        let fz = inc[1] + own[1];
        let sum = fz * self.inv_sum;
        let diff = fx * self.inv_sin;
        let f1 = 0.5 * (sum - diff);
        let l = [-f1 * self.sin, f1 * self.cos];
        let down = self.alpha * sum;
        // The right diagonal takes the remainder F − l − down (≈ f3 along its bond), so the bond
        // forces add up to F to rounding, with no fixed per-layer bias (see TwoNeighbour::split).
        [l, [0.0, down], [fx - l[0], (fz - down) - l[1]]]
    }

    #[inline(always)]
    fn contact_forces(&self, _i: usize, inc: Force, own: Force) -> [f64; 3] {
        let sum = (inc[1] + own[1]) * self.inv_sum;
        let diff = (inc[0] + own[0]) * self.inv_sin;
        [0.5 * (sum - diff), self.alpha * sum, 0.5 * (sum + diff)]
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
        let (o0, o1) = (s.splat(own[0]), s.splat(own[1]));
        let (inv_sum, inv_sin) = (s.splat(self.inv_sum), s.splat(self.inv_sin));
        let (half, alpha) = (s.splat(0.5), s.splat(self.alpha));
        // (−f1)·sin θ is f1·(−sin θ) exactly
        let (msin, cos) = (s.splat(-self.sin), s.splat(self.cos));
        let Block { x, z, checks } = &mut *out;
        let ([_, _, x2], [z0, z1, z2]) = (x, z);
        // the arithmetic of `split` (stored as `split_block` does) and `contact_forces`
        let outs = [&mut z0[..], &mut z1[..], &mut x2[..], &mut z2[..]];
        let done =
            fold_vectors::<S, COUNT, _, _>(s, n, from, 3, checks, [fx, fz], outs, |[x, z]| {
                let (g0, g1) = (s.add(x, o0), s.add(z, o1));
                let sum = s.mul(g1, inv_sum);
                let diff = s.mul(g0, inv_sin);
                let f1 = s.mul(half, s.sub(sum, diff));
                let (lx, lz) = (s.mul(f1, msin), s.mul(f1, cos));
                let down = s.mul(alpha, sum);
                let bonds = [f1, down, s.sub(g0, lx), s.sub(s.sub(g1, down), lz)];
                (bonds, [f1, down, s.mul(half, s.add(sum, diff))])
            });
        scalar_rest::<_, COUNT>(self, i0, fx, fz, own, out, done, from);
    }
}
