//! The bulk loop of a layer in gather form: one pass over the *targets* of the next row.
//!
//! A bulk grain (one whose bonds all end inside the next row) at local index `i` pushes bond `b`
//! onto target `i + shift + OFFSETS[b]`. The engine's rule for the order in which forces arrive at
//! a target is: in increasing source order. The gather keeps it exactly: for each target it adds
//! the contributions of its sources in increasing source order (decreasing bond offset) to the
//! value the target already holds, so the result is bit-identical to the plain scatter loop.
//!
//! Work is done in blocks of [`BLOCK`] targets: the kernel first writes the bond outputs of the
//! block's sources into small struct-of-arrays temporaries ([`Kernel::split_block`], L1-resident),
//! then every target of the block sums its contributions with unit-stride loads. Both loops
//! vectorise. They are compiled three times (portable, AVX2, AVX-512) by
//! [`crate::arch::multiversioned!`], and the widest level the CPU supports is chosen once per
//! process ([`Isa::detect`]). Rust never contracts `a * b + c` into a fused multiply-add, so every
//! version does the same IEEE operations in the same order and gives the same bits.
//!
//! Targets are independent of each other, so the target range can be split across threads
//! (`parallel` feature) without changing a single bit.

use crate::arch::simd::with_simd;
use crate::arch::{multiversioned, Isa};
use crate::rules::lanes::LANE_SLOTS;
use crate::rules::{Block, Checks, Force, Kernel, BLOCK, BLOCK_CAP};

/// The sources of one part's bulk: the incident forces of the row and the bulk range.
pub(super) struct Sources<'a> {
    /// Incident `fx` of the row (local index).
    pub cfx: &'a [f64],
    /// Incident `fz` of the row.
    pub cfz: &'a [f64],
    /// Next-row local index of a source's zero-offset bond minus its own local index.
    pub shift: i64,
    /// Bulk source range `[b0, b1)`.
    pub b0: usize,
    /// End of the bulk source range.
    pub b1: usize,
    /// Own load of every bulk grain.
    pub own: Force,
    /// Targets whose current values are stale (to be overwritten, read as zero); always inside
    /// the interior targets, those all of whose sources are bulk grains.
    pub fresh: (usize, usize),
    /// Every `fx` of the target buffer is +0 (stale ones included): a rule without horizontal
    /// forces then leaves `fx` alone.
    pub fx_zero: bool,
    /// Also fold the contact forces of the bulk sources into a [`Smallest`] (the first pass of
    /// the per-layer checks, fused into the bulk while the sources are in L1).
    pub check: bool,
    /// With `check`: count the pulling contacts too (worth it when the layer above had some).
    pub count: bool,
}

/// What the first pass of the checks found over some grains: the smallest and the largest
/// absolute contact magnitude, a finiteness sum, the number of pulling contacts and the largest
/// of them (closest to zero). When that one is below the layer's tension limit, every pulling
/// contact is, and the counting pass is not needed.
#[derive(Clone, Copy, Debug)]
pub(super) struct Smallest {
    pub mn: f64,
    pub mx: f64,
    pub check: f64,
    pub negatives: u64,
    pub neg_max: f64,
    /// Whether `negatives` and `neg_max` were gathered.
    pub counted: bool,
}

impl Default for Smallest {
    fn default() -> Self {
        Smallest {
            mn: f64::INFINITY,
            mx: 0.0,
            check: 0.0,
            negatives: 0,
            neg_max: f64::NEG_INFINITY,
            counted: true,
        }
    }
}

/// Below this many grains the separate pass folds contacts one by one.
const SHORT_RUN: usize = 32;

impl Smallest {
    /// One contact magnitude `q`.
    #[inline(always)]
    pub fn of(q: f64) -> Smallest {
        Smallest {
            mn: q,
            mx: q.abs(),
            check: q,
            negatives: u64::from(q < 0.0),
            neg_max: if q < 0.0 { q } else { f64::NEG_INFINITY },
            counted: true,
        }
    }

    /// The folds of both.
    pub fn merge(self, o: Smallest) -> Smallest {
        Smallest {
            mn: self.mn.min(o.mn),
            mx: self.mx.max(o.mx),
            check: self.check + o.check,
            negatives: self.negatives + o.negatives,
            neg_max: self.neg_max.max(o.neg_max),
            counted: self.counted && o.counted,
        }
    }
}

impl Sources<'_> {
    /// The target range `[t0, t1)` the bulk pushes on.
    pub fn targets<K: Kernel>(&self) -> (usize, usize) {
        let (lo, hi) = offsets::<K>();
        (
            (self.b0 as i64 + self.shift + lo) as usize,
            (self.b1 as i64 + self.shift + hi) as usize,
        )
    }
}

#[inline(always)]
fn offsets<K: Kernel>() -> (i64, i64) {
    (K::OFFSETS[0], K::OFFSETS[K::BONDS - 1])
}

multiversioned! {
    /// Add the bulk contributions to targets `t0 .. t0 + nfx.len()` (`nfx`, `nfz`: those
    /// targets), using `blk` as scratch; with `src.check`, also the smallest contact of their
    /// sources.
    pub(super) fn gather<K: Kernel>(
        k: &K,
        src: &Sources,
        nfx: &mut [f64],
        nfz: &mut [f64],
        t0: usize,
        blk: &mut Block
    ) -> Smallest = gather_body, with isa
}

multiversioned! {
    /// [`Kernel::begin_layer`] over the window `(w0, w1)` (noisy kernels draw and convert a whole
    /// row of random numbers there; the generator's integers and every float operation are the
    /// same at every level).
    pub(super) fn begin_layer<K: Kernel>(
        k: &mut K,
        rng: &mut crate::rng::BlockRng,
        win: (usize, usize)
    ) -> () = begin_layer_body
}

#[inline(always)]
fn begin_layer_body<K: Kernel>(
    k: &mut K,
    rng: &mut crate::rng::BlockRng,
    (w0, w1): (usize, usize),
) {
    k.begin_layer(rng, w0, w1)
}

/// `n[j] += t_r(j)` for each used run `r`, in the order given (sources in arrival order), where
/// `t_r(j)` is `s_r[j]`, or `s_r[j] * w[r]` for a `scaled` run (a magnitude times its bond's
/// direction, the same product the rule's `split` forms); with `FRESH` the old value of `n[j]` is
/// not read and counts as +0.
#[inline(always)]
fn accumulate<const FRESH: bool>(
    n: &mut [f64],
    s: [&[f64]; 3],
    used: [bool; 3],
    scaled: [bool; 3],
    w: [f64; 3],
) {
    let m = n.len();
    let (a, b, c) = (&s[0][..m], &s[1][..m], &s[2][..m]);
    let t = |v: f64, r: usize| if scaled[r] { v * w[r] } else { v };
    for j in 0..m {
        let mut v = if FRESH { 0.0 } else { n[j] };
        if used[0] {
            v += t(a[j], 0);
        }
        if used[1] {
            v += t(b[j], 1);
        }
        if used[2] {
            v += t(c[j], 2);
        }
        n[j] = v;
    }
}

/// The runs of `m` values of array `arrays[r]` from `q[r]` on, for each arriving bond `r` (a dummy
/// run for missing bonds).
#[inline(always)]
fn pick<K: Kernel>(
    a: &[[f64; crate::rules::BLOCK_CAP]; 3],
    arrays: [usize; 3],
    q: [usize; 3],
    m: usize,
) -> [&[f64]; 3] {
    let run = |r: usize| {
        if r < K::BONDS {
            &a[arrays[r]][q[r]..q[r] + m]
        } else {
            &a[0][..m]
        }
    };
    [run(0), run(1), run(2)]
}

#[inline(always)]
fn gather_body<K: Kernel>(
    isa: Isa,
    k: &K,
    src: &Sources,
    nfx: &mut [f64],
    nfz: &mut [f64],
    t0: usize,
    blk: &mut Block,
) -> Smallest {
    // the kernel's own vector loop folds the contacts in registers
    let lanes = K::LANES && src.check;
    // accumulator positions the blocks touch (a block's sources, or the lanes)
    let used = if lanes {
        LANE_SLOTS
    } else {
        BLOCK_CAP.min(nfx.len() + 2)
    };
    if src.check {
        blk.checks.reset_some(used, src.count);
    }
    let len = nfx.len();
    assert_eq!(nfz.len(), len);
    let t1 = t0 + len;
    let (lo_off, hi_off) = offsets::<K>();
    let s = src.shift;
    let (b0, b1) = (src.b0 as i64, src.b1 as i64);
    // Targets all of whose sources are bulk grains.
    let int0 = b0 + s + hi_off;
    let int1 = b1 + s + lo_off;
    // Bonds in arrival order: decreasing offset = increasing source index.
    let mut order = [0usize; 3];
    let mut used_x = [false; 3];
    let mut used_z = [false; 3];
    for r in 0..K::BONDS {
        let b = K::BONDS - 1 - r;
        order[r] = b;
        used_x[r] = K::X_BONDS[b];
        used_z[r] = true;
    }
    let any_x = used_x.iter().any(|&u| u);
    // along-bond runs: magnitudes in `z`, scaled by the bond's direction
    let dirs = k.directions();
    let (mut scaled, mut wx, mut wz, mut xarr) = ([false; 3], [0.0; 3], [0.0; 3], [false; 3]);
    for r in 0..K::BONDS {
        let b = order[r];
        if K::ALONG[b] {
            scaled[r] = true;
            wx[r] = dirs[b][0];
            wz[r] = dirs[b][1];
        } else {
            xarr[r] = true;
        }
    }
    let mut c0 = t0;
    while c0 < t1 {
        let c1 = (c0 + BLOCK).min(t1);
        let s0 = (c0 as i64 - s - hi_off).max(b0);
        let s1 = (c1 as i64 - s - lo_off).min(b1);
        debug_assert!(s0 < s1 && s1 - s0 <= crate::rules::BLOCK_CAP as i64);
        let (su0, su1) = (s0 as usize, s1 as usize);
        let (fx, fz) = (&src.cfx[su0..su1], &src.cfz[su0..su1]);
        // a source counts in the block holding its lowest target (blocks share sources)
        let own0 = (c0 as i64 - s - lo_off).clamp(s0, s1);
        let from = (own0 - s0) as usize;
        if lanes {
            let own = src.own;
            if src.count {
                with_simd!(isa, |v| k
                    .split_block_lanes::<_, true>(v, su0, fx, fz, own, blk, from));
            } else {
                with_simd!(isa, |v| k
                    .split_block_lanes::<_, false>(v, su0, fx, fz, own, blk, from));
            }
        } else if src.check {
            if src.count {
                k.split_block_checked::<true>(su0, fx, fz, src.own, blk, from);
            } else {
                k.split_block_checked::<false>(su0, fx, fz, src.own, blk, from);
            }
        } else {
            k.split_block(su0, fx, fz, src.own, blk);
        }
        let i0 = int0.clamp(c0 as i64, c1 as i64);
        let i1 = int1.clamp(i0, c1 as i64);
        // Border targets: only some of their sources are bulk grains.
        for t in (c0 as i64..i0).chain(i1..c1 as i64) {
            let j = (t - t0 as i64) as usize;
            let (mut vx, mut vz) = (nfx[j], nfz[j]);
            for &b in &order[..K::BONDS] {
                let i = t - s - K::OFFSETS[b];
                if i >= s0 && i < s1 {
                    let q = (i - s0) as usize;
                    if K::ALONG[b] {
                        let m = blk.z[b][q];
                        if K::X_BONDS[b] {
                            vx += m * dirs[b][0];
                        }
                        vz += m * dirs[b][1];
                    } else {
                        if K::X_BONDS[b] {
                            vx += blk.x[b][q];
                        }
                        vz += blk.z[b][q];
                    }
                }
            }
            nfx[j] = vx;
            nfz[j] = vz;
        }
        // Interior targets: unit-stride sums; stale ones are written without being read.
        let f0 = (src.fresh.0 as i64).clamp(i0, i1);
        let f1 = (src.fresh.1 as i64).clamp(f0, i1);
        for (r0, r1, fresh) in [(i0, f0, false), (f0, f1, true), (f1, i1, false)] {
            if r0 >= r1 {
                continue;
            }
            let m = (r1 - r0) as usize;
            let j0 = (r0 - t0 as i64) as usize;
            // start of each arriving bond's run in the block
            let mut q = [0usize; 3];
            for r in 0..K::BONDS {
                q[r] = (r0 - s - K::OFFSETS[order[r]] - s0) as usize;
            }
            let (nz, nx) = (&mut nfz[j0..j0 + m], &mut nfx[j0..j0 + m]);
            let zs = pick::<K>(&blk.z, order, q, m);
            let xs0 = pick::<K>(&blk.x, order, q, m);
            // the x runs of along bonds are their magnitudes (in z)
            let xs = [0, 1, 2].map(|r| if xarr[r] { xs0[r] } else { zs[r] });
            if fresh {
                accumulate::<true>(nz, zs, used_z, scaled, wz);
                if any_x {
                    accumulate::<true>(nx, xs, used_x, scaled, wx);
                } else if !src.fx_zero {
                    nx.fill(0.0);
                }
            } else {
                accumulate::<false>(nz, zs, used_z, scaled, wz);
                if any_x {
                    accumulate::<false>(nx, xs, used_x, scaled, wx);
                }
            }
        }
        c0 = c1;
    }
    if src.check {
        reduce_folds(&blk.checks, used, src.count)
    } else {
        Smallest::default()
    }
}

/// What a diagnostic pass found over a run of grains: the first-pass folds ([`Smallest`]) and
/// how many contacts are below a limit.
#[derive(Clone, Copy, Debug)]
pub(super) struct Extremes {
    pub small: Smallest,
    pub count: u64,
}

multiversioned! {
    /// [`Kernel::contact_forces`] of the consecutive grains `i0 .. i0 + fx.len()` (same own load
    /// `own`), folded into [`Extremes`] with `limit` as the counting threshold (no count with
    /// `limit = −∞`); the fold runs into per-position accumulators, so it vectorises (min and max
    /// are exact, and `check` only needs to be finite or not).
    pub(super) fn contact_extremes<K: Kernel>(
        k: &K,
        i0: usize,
        fx: &[f64],
        fz: &[f64],
        own: Force,
        limit: f64
    ) -> Extremes = extremes_body
}

#[inline(always)]
fn extremes_body<K: Kernel>(
    k: &K,
    i0: usize,
    fx: &[f64],
    fz: &[f64],
    own: Force,
    limit: f64,
) -> Extremes {
    // The contacts of each block fold into per-position accumulators ([`Checks::fold_block`]): every update
    // is element-wise (no loop-carried dependency), so the loops vectorise; the accumulators are
    // reduced once at the end.
    let n = fx.len();
    let fz = &fz[..n];
    if n <= SHORT_RUN {
        // the ends of a row: a few grains, folded directly
        let mut small = Smallest::default();
        let mut cnt = 0u64;
        for j in 0..n {
            let c = k.contact_forces(i0 + j, [fx[j], fz[j]], own);
            for &v in &c[..K::BONDS] {
                small = small.merge(Smallest::of(v));
                cnt += u64::from(v < limit);
            }
        }
        return Extremes { small, count: cnt };
    }
    let mut q = [[0.0f64; BLOCK_CAP]; 3];
    let mut acc = Checks::new();
    let mut cnt = 0u64;
    let mut c0 = 0;
    while c0 < n {
        let m = (n - c0).min(BLOCK);
        let (bx, bz) = (&fx[c0..c0 + m], &fz[c0..c0 + m]);
        let counting = limit > f64::NEG_INFINITY;
        if K::CONTACT_BLOCK {
            k.contact_block(i0 + c0, bx, bz, own, &mut q);
            acc.fold_block::<true>(m, 0, K::BONDS, |j| [q[0][j], q[1][j], q[2][j]]);
        } else if counting {
            // closed-form contacts computed in the fold itself, kept for the count
            acc.fold_block::<true>(m, 0, K::BONDS, |j| {
                let c = k.contact_forces(i0 + c0 + j, [bx[j], bz[j]], own);
                for b in 0..K::BONDS {
                    q[b][j] = c[b];
                }
                c
            });
        } else {
            acc.fold_block::<true>(m, 0, K::BONDS, |j| {
                k.contact_forces(i0 + c0 + j, [bx[j], bz[j]], own)
            });
        }
        if counting {
            // the counting pass (only for layers where a pulling contact is near the limit)
            for qb in &q[..K::BONDS] {
                cnt += qb[..m].iter().filter(|&&v| v < limit).count() as u64;
            }
        }
        c0 += m;
    }
    Extremes {
        small: reduce_smallest(&acc, n.min(BLOCK_CAP)),
        count: cnt,
    }
}

/// Reduce the first `used` per-position accumulators of `c` into a [`Smallest`].
pub(super) fn reduce_checks(c: &Checks, used: usize) -> Smallest {
    reduce_smallest(c, used)
}

/// Reduce the per-position accumulators of [`Kernel::split_block_checked`] (in eight lanes, so
/// it vectorises), the pulls counted too.
fn reduce_smallest(c: &Checks, used: usize) -> Smallest {
    reduce_folds(c, used, true)
}

/// [`reduce_smallest`]; without `count` the counting fields are neither read nor trusted
/// (`counted: false`).
fn reduce_folds(c: &Checks, used: usize, count: bool) -> Smallest {
    const L: usize = 8;
    let used = used.min(BLOCK_CAP);
    let mut lo = [f64::INFINITY; L];
    let mut hi = [0.0f64; L];
    let mut sum = [0.0f64; L];
    let mut neg = [0.0f64; L];
    let mut nmax = [f64::NEG_INFINITY; L];
    let full = used / L * L;
    for b in (0..full).step_by(L) {
        for l in 0..L {
            let j = b + l;
            lo[l] = if c.mn[j] < lo[l] { c.mn[j] } else { lo[l] };
            hi[l] = if c.mx[j] > hi[l] { c.mx[j] } else { hi[l] };
            sum[l] += c.chk[j];
        }
    }
    if count {
        for b in (0..full).step_by(L) {
            for l in 0..L {
                let j = b + l;
                neg[l] += c.neg[j];
                nmax[l] = if c.nmax[j] > nmax[l] {
                    c.nmax[j]
                } else {
                    nmax[l]
                };
            }
        }
    }
    let mut r = Smallest::default();
    let mut negatives = 0.0;
    for j in full..used {
        r.mn = r.mn.min(c.mn[j]);
        r.mx = r.mx.max(c.mx[j]);
        r.check += c.chk[j];
        if count {
            negatives += c.neg[j];
            r.neg_max = r.neg_max.max(c.nmax[j]);
        }
    }
    for l in 0..L {
        r.mn = r.mn.min(lo[l]);
        r.mx = r.mx.max(hi[l]);
        r.check += sum[l];
        negatives += neg[l];
        r.neg_max = r.neg_max.max(nmax[l]);
    }
    // the accumulators keep the largest signed contact: the largest magnitude is the larger of
    // it and minus the smallest (exact; −∞ when nothing was folded gives the 0 it starts from)
    r.mx = r.mx.max(-r.mn);
    // exact: counts are integers far below 2^53
    r.negatives = negatives as u64;
    r.counted = count;
    r
}

/// Bulk rows at least this wide are split across threads inside the layer (`parallel` feature).
pub const PARALLEL_MIN_WIDTH: usize = 1 << 16;

/// Run the bulk gather over targets `t0 .. t0 + nfx.len()`, split across the current rayon pool's
/// threads when the row is wide. Every target is computed independently, so the result does not
/// depend on the split.
pub(super) fn gather_targets<K: Kernel>(
    isa: Isa,
    k: &K,
    src: &Sources,
    nfx: &mut [f64],
    nfz: &mut [f64],
    t0: usize,
    scratch: &mut Block,
) -> Smallest {
    #[cfg(feature = "parallel")]
    {
        let threads = rayon::current_num_threads();
        if threads > 1 && nfx.len() >= PARALLEL_MIN_WIDTH {
            use rayon::prelude::*;
            // a few chunks per thread for load balance, each a whole number of blocks
            let chunk = nfx
                .len()
                .div_ceil(4 * threads)
                .next_multiple_of(crate::rules::BLOCK);
            let parts: Vec<Smallest> = nfx
                .par_chunks_mut(chunk)
                .zip(nfz.par_chunks_mut(chunk))
                .enumerate()
                .map(|(c, (x, z))| {
                    let mut blk = Block::new();
                    gather(isa, k, src, x, z, t0 + c * chunk, &mut blk)
                })
                .collect();
            // in chunk order (the smallest value does not depend on it anyway)
            return parts.into_iter().fold(Smallest::default(), Smallest::merge);
        }
    }
    gather(isa, k, src, nfx, nfz, t0, scratch)
}
