//! The fused first pass of the contact checks in vector registers ([`Kernel::split_block_lanes`]):
//! a kernel's explicit-SIMD block loop hands each vector of grains' contact magnitudes to a
//! [`LaneFold`], which keeps the smallest and largest signed contact, the finiteness sum and
//! (with `COUNT`) the number of pulls and the weakest pull in registers across the whole block,
//! and writes them to the first lanes of [`Checks`] once at the end. The per-position
//! accumulators are then neither read nor written per grain (three to five loads and stores per
//! vector of grains fewer than [`Checks::fold_block`]), and only [`LANE_SLOTS`] positions need
//! resetting and reducing per layer.
//!
//! The folds are exact (min, max, counts of at most 2⁵³) or only read for finiteness (the sum),
//! so the order in which lanes meet does not change what the checks report.

use super::{Block, Checks, Force, Kernel};
use crate::arch::simd::Simd;

/// Positions of [`Checks`] a lane fold uses: at most this many lanes, and the few grains of a
/// block done one by one (its head, whose pulls another block counts, and its tail).
pub const LANE_SLOTS: usize = 8;

/// The fold of a block's contacts, one accumulator of each kind per lane.
pub struct LaneFold<S: Simd, const COUNT: bool> {
    s: S,
    mn: S::V,
    mx: S::V,
    chk: S::V,
    neg: S::V,
    nmax: S::V,
}

impl<S: Simd, const COUNT: bool> LaneFold<S, COUNT> {
    /// Empty folds.
    #[inline(always)]
    pub fn new(s: S) -> Self {
        LaneFold {
            s,
            mn: s.splat(f64::INFINITY),
            mx: s.splat(0.0),
            chk: s.splat(0.0),
            neg: s.splat(0.0),
            nmax: s.splat(f64::NEG_INFINITY),
        }
    }

    /// Fold one vector of grains whose contact magnitudes (bond by bond, in bond order) are `c`:
    /// the grain's own extremes and sum first, in the order of [`Checks::fold`], then the
    /// accumulators.
    #[inline(always)]
    pub fn grain(&mut self, c: &[S::V]) {
        let s = self.s;
        let (mut lo, mut hi, mut sum) = (c[0], c[0], c[0]);
        for &v in &c[1..] {
            lo = s.min(v, lo);
            hi = s.max(v, hi);
            sum = s.add(sum, v);
        }
        self.mn = s.min(lo, self.mn);
        self.mx = s.max(hi, self.mx);
        self.chk = s.add(self.chk, sum);
        if COUNT {
            for &v in c {
                let (one, pull) = s.pulls(v);
                self.neg = s.add(self.neg, one);
                self.nmax = s.max(pull, self.nmax);
            }
        }
    }

    /// Merge the lanes into positions `0 .. S::LANES` of `checks`.
    #[inline(always)]
    pub fn finish(self, checks: &mut Checks) {
        let s = self.s;
        let mut t = [[0.0f64; LANE_SLOTS]; 5];
        s.store(&mut t[0], self.mn);
        s.store(&mut t[1], self.mx);
        s.store(&mut t[2], self.chk);
        s.store(&mut t[3], self.neg);
        s.store(&mut t[4], self.nmax);
        // one index addresses the five lane arrays and the five accumulators alike
        #[allow(clippy::needless_range_loop)]
        for l in 0..S::LANES.min(LANE_SLOTS) {
            checks.mn[l] = if t[0][l] < checks.mn[l] {
                t[0][l]
            } else {
                checks.mn[l]
            };
            checks.mx[l] = if t[1][l] > checks.mx[l] {
                t[1][l]
            } else {
                checks.mx[l]
            };
            checks.chk[l] += t[2][l];
            if COUNT {
                checks.neg[l] += t[3][l];
                checks.nmax[l] = if t[4][l] > checks.nmax[l] {
                    t[4][l]
                } else {
                    checks.nmax[l]
                };
            }
        }
    }
}

/// Grains `start .. n` of a block (`start`: the first grain whose pulls this block counts, with
/// `COUNT`; 0 without), whole vectors of `S::LANES` grains: `vector` maps the lanes of the
/// inputs `ins` (incident forces, per-grain coefficients) to the lanes of the outputs `outs` (the
/// bond outputs) and the grains' contacts (first `bonds` used), which are folded in registers
/// into `checks`. Returns the grains done, `start .. end`; the others go through
/// [`scalar_rest`]. Every slice must hold at least `n` values (checked once).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn fold_vectors<S: Simd, const COUNT: bool, const NI: usize, const NO: usize>(
    s: S,
    n: usize,
    start: usize,
    bonds: usize,
    checks: &mut Checks,
    ins: [&[f64]; NI],
    mut outs: [&mut [f64]; NO],
    mut vector: impl FnMut([S::V; NI]) -> ([S::V; NO], [S::V; 3]),
) -> (usize, usize) {
    assert!(ins.iter().all(|x| x.len() >= n) && outs.iter().all(|o| o.len() >= n));
    let start = if COUNT { start.min(n) } else { 0 };
    let end = start + (n - start) / S::LANES * S::LANES;
    let ip = ins.map(|x| x.as_ptr());
    let op = outs.each_mut().map(|o| o.as_mut_ptr());
    let mut f = LaneFold::<S, COUNT>::new(s);
    let mut j = start;
    while j < end {
        // SAFETY: j + S::LANES <= end <= n, and every input holds at least n values (asserted
        // above), so lanes j .. j + S::LANES are in bounds of each.
        let v = ip.map(|p| unsafe { s.load_ptr(p.add(j)) });
        let (o, c) = vector(v);
        for (p, v) in op.iter().zip(o) {
            // SAFETY: as for the inputs, lanes j .. j + S::LANES of each output are in bounds;
            // the outputs are distinct `&mut` slices held by `outs` for the whole loop, so nothing
            // else reads or writes them meanwhile.
            unsafe { s.store_ptr(p.add(j), v) };
        }
        f.grain(&c[..bonds]);
        j += S::LANES;
    }
    f.finish(checks);
    (start, end)
}

/// The grains of a block outside `done` (what [`fold_vectors`] did), one by one as
/// [`Kernel::split_block_checked`]'s default does (the bond outputs of `split` and `along`, the
/// contacts of `contact_forces`), folded into positions below [`LANE_SLOTS`]; with `COUNT`, the
/// pulls of grains before `from` are not counted.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn scalar_rest<K: Kernel, const COUNT: bool>(
    k: &K,
    i0: usize,
    fx: &[f64],
    fz: &[f64],
    own: Force,
    out: &mut Block,
    done: (usize, usize),
    from: usize,
) {
    let n = fx.len().min(fz.len());
    for j in (0..done.0.min(n)).chain(done.1..n) {
        let inc = [fx[j], fz[j]];
        let o = k.split(i0 + j, inc, own);
        let m = k.along(i0 + j, inc, own);
        for b in 0..K::BONDS {
            if K::ALONG[b] {
                out.z[b][j] = m[b];
                continue;
            }
            if K::X_BONDS[b] {
                out.x[b][j] = o[b][0];
            }
            out.z[b][j] = o[b][1];
        }
        let c = k.contact_forces(i0 + j, inc, own);
        out.checks
            .fold::<COUNT>(j % LANE_SLOTS, &c[..K::BONDS], j >= from);
    }
}
