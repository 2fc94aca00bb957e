//! Scalar q-model (Liu et al. 1995; Coppersmith et al. 1996): the parabolic limit.

use crate::arch::simd::Simd;
use crate::rules::lanes::{fold_vectors, scalar_rest};
use crate::rules::{Block, Force, Kernel, LatticeShape, BLOCK_CAP};

/// Scalar q-model: a grain passes fractions `q_j` (summing to 1) of its vertical load plus weight
/// to its `N` lower neighbours. Only vertical forces are carried (`fx ≡ 0`).
///
/// `N = 2` uses a staggered lattice (neighbours at `x ± 1/2` one layer down, spacing 1);
/// `N = 3` a square lattice (neighbours at `x − 1, x, x + 1`).
///
/// ```
/// use forcelattice::rules::{Kernel, QModel, QModel2};
/// let r = QModel2(QModel::new(&[0.25, 0.75]));
/// let out = r.split(0, [0.0, 2.0], [0.0, 1.0]);
/// assert_eq!(out[0][1], 0.75);
/// assert_eq!(out[1][1], 2.25);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QModel {
    q: [f64; 3],
    n: usize,
}

impl QModel {
    /// Model with the given fractions, listed from the leftmost lower neighbour (2 or 3 entries).
    pub fn new(q: &[f64]) -> Self {
        let mut a = [0.0; 3];
        a[..q.len()].copy_from_slice(q);
        QModel { q: a, n: q.len() }
    }

    /// Number of lower neighbours.
    pub fn neighbours(&self) -> usize {
        self.n
    }

    /// The fractions, leftmost first.
    pub fn fractions(&self) -> &[f64] {
        &self.q[..self.n]
    }

    /// Mirror image: the fractions in reverse order.
    pub fn mirrored(&self) -> Self {
        let mut q = self.q;
        q[..self.n].reverse();
        QModel { q, n: self.n }
    }

    /// Staggered (N = 2) or square (N = 3) lattice of unit spacing.
    pub fn shape(&self) -> LatticeShape {
        if self.n == 2 {
            LatticeShape {
                spacing: 1.0,
                drift: 0.5,
                bond_dx: [-0.5, 0.5, 0.0],
            }
        } else {
            LatticeShape {
                spacing: 1.0,
                drift: 0.0,
                bond_dx: [-1.0, 0.0, 1.0],
            }
        }
    }
}

/// Two-neighbour q-model kernel (monomorphised separately from the three-neighbour one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QModel2(pub QModel);
/// Three-neighbour q-model kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QModel3(pub QModel);

impl Kernel for QModel2 {
    const BONDS: usize = 2;
    const OFFSETS: [i64; 3] = [-1, 0, 0];
    const X_BONDS: [bool; 3] = [false; 3];

    #[inline(always)]
    fn split(&self, _i: usize, inc: Force, own: Force) -> [Force; 3] {
        let fz = inc[1] + own[1];
        let a = self.0.q[0] * fz;
        // The last share is the remainder: the shares add up to the load to rounding even though
        // the fractions sum to 1 only within rounding (or SUM_TOLERANCE), so there is no fixed
        // per-layer gain or loss compounding with depth (see TwoNeighbour::split).
        [[0.0, a], [0.0, fz - a], [0.0, 0.0]]
    }

    #[inline(always)]
    fn contact_forces(&self, _i: usize, inc: Force, own: Force) -> [f64; 3] {
        let fz = inc[1] + own[1];
        [self.0.q[0] * fz, self.0.q[1] * fz, 0.0]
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
        let fz = &fz[..n];
        let o1 = s.splat(own[1]);
        let (q0, q1) = (s.splat(self.0.q[0]), s.splat(self.0.q[1]));
        let Block { z, checks, .. } = &mut *out;
        let [z0, z1, _] = z;
        // the arithmetic of `split` and `contact_forces`
        let outs = [&mut z0[..], &mut z1[..]];
        let done = fold_vectors::<S, COUNT, _, _>(s, n, from, 2, checks, [fz], outs, |[z]| {
            let f = s.add(z, o1);
            let a = s.mul(q0, f);
            let b = s.mul(q1, f);
            ([a, s.sub(f, a)], [a, b, b])
        });
        scalar_rest::<_, COUNT>(self, i0, &fx[..n], fz, own, out, done, from);
    }
}

impl Kernel for QModel3 {
    const BONDS: usize = 3;
    const OFFSETS: [i64; 3] = [-1, 0, 1];
    const X_BONDS: [bool; 3] = [false; 3];

    #[inline(always)]
    fn split(&self, _i: usize, inc: Force, own: Force) -> [Force; 3] {
        let fz = inc[1] + own[1];
        let (a, c) = (self.0.q[0] * fz, self.0.q[2] * fz);
        // The middle share is the remainder (see QModel2); mirror images stay bitwise mirrored.
        [[0.0, a], [0.0, (fz - a) - c], [0.0, c]]
    }

    #[inline(always)]
    fn contact_forces(&self, _i: usize, inc: Force, own: Force) -> [f64; 3] {
        let fz = inc[1] + own[1];
        [self.0.q[0] * fz, self.0.q[1] * fz, self.0.q[2] * fz]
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
        let fz = &fz[..n];
        let o1 = s.splat(own[1]);
        let q = self.0.q.map(|v| s.splat(v));
        let Block { z, checks, .. } = &mut *out;
        let [z0, z1, z2] = z;
        // the arithmetic of `split` and `contact_forces`
        let outs = [&mut z0[..], &mut z1[..], &mut z2[..]];
        let done = fold_vectors::<S, COUNT, _, _>(s, n, from, 3, checks, [fz], outs, |[z]| {
            let f = s.add(z, o1);
            let (a, c) = (s.mul(q[0], f), s.mul(q[2], f));
            ([a, s.sub(s.sub(f, a), c), c], [a, s.mul(q[1], f), c])
        });
        scalar_rest::<_, COUNT>(self, i0, &fx[..n], fz, own, out, done, from);
    }
}
