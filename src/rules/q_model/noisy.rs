//! Scalar q-model with per-grain random fractions.

// Per-grain loops index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::arch::simd::Simd;
use crate::noise::{fill_simplex3, FractionSampler};
use crate::rng::BlockRng;
use crate::rules::lanes::{fold_vectors, scalar_rest};
use crate::rules::{ensure, Block, Force, Kernel, BLOCK_CAP};

/// Scalar q-model with per-grain random fractions, `N` = 2 or 3 neighbours.
///
/// The fractions of the grains of a row are kept struct-of-arrays (`q[j][i]`: grain `i` to
/// neighbour `j`). A scalar law for two neighbours is drawn straight into `q[0]` (one vectorised
/// fill, the same draws as [`FractionSampler::fill_fractions`]); the second fraction `1 − q` is
/// computed where it is used. Three fractions uniform on the simplex are drawn straight into
/// `q[0]` and `q[2]` ([`fill_simplex3`]); the middle one is the remainder.
#[derive(Clone, Debug)]
pub struct NoisyQModel<const N: usize> {
    q: FractionSampler,
    mirrored: bool,
    /// Two neighbours with a scalar law: only `q` is stored (in `cols[0]`).
    scalar: bool,
    buf: Vec<f64>,
    cols: [Vec<f64>; 3],
}

impl<const N: usize> NoisyQModel<N> {
    /// The shares (vertical bond forces) of grains `i0 .. i0 + fz.len()`, `z[b][j]`: what
    /// [`Kernel::split`] gives, struct-of-arrays.
    #[inline(always)]
    fn shares(&self, i0: usize, fz: &[f64], own: Force, z: &mut [[f64; BLOCK_CAP]; 3]) {
        let n = fz.len().min(BLOCK_CAP);
        let fz = &fz[..n];
        let [z0, z1, z2] = z;
        if self.scalar {
            let q = &self.cols[0][i0..i0 + n];
            let (za, zb) = if self.mirrored { (z1, z0) } else { (z0, z1) };
            for k in 0..n {
                let f = fz[k] + own[1];
                let a = q[k] * f;
                za[k] = a;
                zb[k] = f - a;
            }
            return;
        }
        let q0 = &self.cols[0][i0..i0 + n];
        if N == 2 {
            for k in 0..n {
                let f = fz[k] + own[1];
                let a = q0[k] * f;
                z0[k] = a;
                z1[k] = f - a;
            }
        } else {
            let q2 = &self.cols[2][i0..i0 + n];
            for k in 0..n {
                let f = fz[k] + own[1];
                let (a, c) = (q0[k] * f, q2[k] * f);
                z0[k] = a;
                z1[k] = (f - a) - c;
                z2[k] = c;
            }
        }
    }

    /// A q-model drawing its fractions from `q` (which must have `N` neighbours). `mirrored`:
    /// the part runs in mirrored coordinates (the fractions apply right to left).
    pub fn new(q: FractionSampler, mirrored: bool) -> Self {
        assert_eq!(q.n(), N, "fraction sampler for {} neighbours", q.n());
        NoisyQModel {
            scalar: N == 2 && q.scalar().is_some(),
            q,
            mirrored,
            buf: Vec::new(),
            cols: [Vec::new(), Vec::new(), Vec::new()],
        }
    }
}

impl<const N: usize> Kernel for NoisyQModel<N> {
    const BONDS: usize = N;
    const OFFSETS: [i64; 3] = if N == 2 { [-1, 0, 0] } else { [-1, 0, 1] };
    const X_BONDS: [bool; 3] = [false; 3];
    const CONTACT_BLOCK: bool = true;

    #[inline(always)]
    fn begin_layer(&mut self, rng: &mut BlockRng, w0: usize, w1: usize) {
        for c in self.cols.iter_mut().take(N) {
            ensure(c, w1);
        }
        if let (2, Some(s)) = (N, self.q.scalar()) {
            // q only: the fractions are (q, 1 − q), or (1 − q, q) in a mirrored part
            s.fill(rng, &mut self.cols[0][w0..w1]);
            return;
        }
        ensure(&mut self.buf, w1 * N);
        if N == 3 && self.q.is_simplex3() {
            // uniform on the simplex: the first and last fractions straight into their columns
            // (the middle one is the remainder in `split`), from one vectorised fill
            let [c0, _, c2] = &mut self.cols;
            let (first, last) = if self.mirrored { (c2, c0) } else { (c0, c2) };
            fill_simplex3(
                rng,
                &mut self.buf[2 * w0..2 * w1],
                &mut first[w0..w1],
                &mut last[w0..w1],
            );
            return;
        }
        self.q.fill_fractions(rng, &mut self.buf[w0 * N..w1 * N]);
        for i in w0..w1 {
            for j in 0..N {
                let jj = if self.mirrored { N - 1 - j } else { j };
                self.cols[jj][i] = self.buf[i * N + j];
            }
        }
    }

    #[inline(always)]
    fn split(&self, i: usize, inc: Force, own: Force) -> [Force; 3] {
        // As QModel2/QModel3: one share is the remainder, so the shares add up to the load to
        // rounding; a mirrored part gives the bitwise mirror image.
        let fz = inc[1] + own[1];
        let mut out = [[0.0; 2]; 3];
        if self.scalar {
            let a = self.cols[0][i] * fz;
            let (qa, rest) = if self.mirrored { (1, 0) } else { (0, 1) };
            out[qa][1] = a;
            out[rest][1] = fz - a;
            return out;
        }
        if N == 2 {
            let a = self.cols[0][i] * fz;
            out[0][1] = a;
            out[1][1] = fz - a;
        } else {
            let (a, c) = (self.cols[0][i] * fz, self.cols[2][i] * fz);
            out[0][1] = a;
            out[1][1] = (fz - a) - c;
            out[2][1] = c;
        }
        out
    }

    #[inline(always)]
    fn contact_forces(&self, i: usize, inc: Force, own: Force) -> [f64; 3] {
        let o = self.split(i, inc, own);
        [o[0][1], o[1][1], o[2][1]]
    }

    #[inline(always)]
    fn contact_block(
        &self,
        i0: usize,
        fx: &[f64],
        fz: &[f64],
        own: Force,
        out: &mut [[f64; BLOCK_CAP]; 3],
    ) {
        // the contact magnitudes are the bond forces' z components
        let _ = fx;
        self.shares(i0, fz, own, out);
    }

    #[inline(always)]
    fn split_block(&self, i0: usize, _fx: &[f64], fz: &[f64], own: Force, out: &mut Block) {
        self.shares(i0, fz, own, &mut out.z);
    }

    #[inline(always)]
    fn split_block_checked<const COUNT: bool>(
        &self,
        i0: usize,
        _fx: &[f64],
        fz: &[f64],
        own: Force,
        out: &mut Block,
        from: usize,
    ) {
        // the contact magnitudes are the shares themselves
        self.shares(i0, fz, own, &mut out.z);
        let n = fz.len().min(BLOCK_CAP);
        let Block { z, checks, .. } = out;
        checks.fold_block::<COUNT>(n, from, N, |j| {
            if N > 2 {
                [z[0][j], z[1][j], z[2][j]]
            } else {
                [z[0][j], z[1][j], 0.0]
            }
        });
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
        // the arithmetic of `shares`, whose outputs are the contacts
        let n = fx.len().min(fz.len()).min(BLOCK_CAP);
        let fz = &fz[..n];
        let o1 = s.splat(own[1]);
        let Block { z, checks, .. } = &mut *out;
        let [z0, z1, z2] = z;
        let q0 = &self.cols[0][i0..i0 + n];
        let done = if self.scalar || N == 2 {
            let mirrored = self.scalar && self.mirrored;
            let outs = [&mut z0[..], &mut z1[..]];
            fold_vectors::<S, COUNT, _, _>(s, n, from, 2, checks, [fz, q0], outs, |[z, q]| {
                let f = s.add(z, o1);
                let a = s.mul(q, f);
                let b = s.sub(f, a);
                let (za, zb) = if mirrored { (b, a) } else { (a, b) };
                ([za, zb], [za, zb, zb])
            })
        } else {
            let q2 = &self.cols[2][i0..i0 + n];
            let outs = [&mut z0[..], &mut z1[..], &mut z2[..]];
            fold_vectors::<S, COUNT, _, _>(
                s,
                n,
                from,
                3,
                checks,
                [fz, q0, q2],
                outs,
                |[z, qa, qc]| {
                    let f = s.add(z, o1);
                    let (a, c) = (s.mul(qa, f), s.mul(qc, f));
                    let b = s.sub(s.sub(f, a), c);
                    ([a, b, c], [a, b, c])
                },
            )
        };
        scalar_rest::<_, COUNT>(self, i0, &fx[..n], fz, own, out, done, from);
    }
}
