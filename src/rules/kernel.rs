//! The engine-facing side of a rule: the [`Kernel`] trait the propagation engine is generic over,
//! the struct-of-arrays [`Block`] of bond outputs, the per-layer [`Checks`] and the [`LatticeShape`].

// Per-grain loops index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use super::Force;
use crate::arch::simd::Simd;

/// A monomorphised force-transfer rule.
///
/// `i` is the grain's local index in its row: deterministic rules ignore it, noisy rules read the
/// coefficients they drew for that grain in [`Kernel::begin_layer`].
pub trait Kernel: Clone + Send + Sync + 'static {
    /// Number of lower neighbours a grain pushes on (2 or 3).
    const BONDS: usize;
    /// Lattice-index offsets, in the next layer, of the lower neighbours (first `BONDS` used).
    /// Site `a` of layer `n` pushes on sites `a + OFFSETS[b]` of layer `n + 1`.
    const OFFSETS: [i64; 3];
    /// Whether the rule also passes a horizontal force along its row (Trollope).
    const ROW: bool = false;
    /// Whether the row force a grain receives from its outer neighbour is part of the vector sum
    /// it splits (rectified Trollope). The engine then sweeps each row from its outer end (free
    /// surface or right wall), adding `(r_out − r_in, 0)` to each grain's incident force, before
    /// any grain is split; see [`Kernel::row_out`]. Loads are then always added to the incident
    /// force (for such a rule, extra weight and pushes through the contacts are the same).
    const ROW_IN_SUM: bool = false;
    /// Whether [`Kernel::row_push`] is the same for every grain with the same own load (it does
    /// not read `i`). The per-layer checks then take the row forces of a run of grains in closed
    /// form instead of grain by grain (the same bits).
    const UNIFORM_ROW_PUSH: bool = false;
    /// Which bonds can carry a horizontal force component. A bond marked `false` must always
    /// return an `fx` of zero: the bulk loop then neither stores nor adds it.
    const X_BONDS: [bool; 3] = [true; 3];
    /// Whether the per-layer contact checks should go through [`Kernel::contact_block`] (kernels
    /// whose per-grain coefficients sit in arrays: their slice loop vectorises) rather than
    /// calling [`Kernel::contact_forces`] grain by grain inside the check's own loop.
    const CONTACT_BLOCK: bool = false;
    /// Bonds whose force is a per-grain magnitude times a fixed vector: bond `b` pushes
    /// `m · directions()[b]`, with `m = along(..)[b]`, bit for bit. The block kernels then store
    /// only `m` (in `Block::z[b]`) and the bulk multiplies, one store and one load fewer per
    /// grain and bond. The remainder bond of a rule is never one of them.
    const ALONG: [bool; 3] = [false; 3];
    /// Whether [`Kernel::split_block_lanes`] is the kernel's own explicit-SIMD loop (the bulk
    /// then takes it for the fused checks of a layer whose pulls need no counting).
    const LANES: bool = false;

    /// Outgoing force vectors (own space) for a grain with incident force `inc` and own load `own`.
    /// Entries past `BONDS` are zero.
    fn split(&self, i: usize, inc: Force, own: Force) -> [Force; 3];

    /// The magnitudes of the [`Kernel::ALONG`] bonds (the others are ignored) for a grain with
    /// incident force `inc` and own load `own`.
    #[inline(always)]
    fn along(&self, _i: usize, _inc: Force, _own: Force) -> [f64; 3] {
        [0.0; 3]
    }

    /// The fixed vectors of the [`Kernel::ALONG`] bonds.
    #[inline(always)]
    fn directions(&self) -> [Force; 3] {
        [[0.0; 2]; 3]
    }

    /// [`Kernel::split`] for the consecutive grains `i0 .. i0 + fx.len()` of a row with the same own
    /// load, written struct-of-arrays: `out.x[b][j]`, `out.z[b][j]` is bond `b` of grain `i0 + j`
    /// (`x` only for the bonds [`Kernel::X_BONDS`] marks; for an [`Kernel::ALONG`] bond, `out.z[b][j]`
    /// is its magnitude instead). Must give exactly the bits of `split`:
    /// the bulk loop relies on it and `tests/reference_kernels.rs` checks it. The default calls
    /// `split` grain by grain, which the compiler vectorises for the deterministic rules; kernels
    /// override it when that does not vectorise well.
    #[inline(always)]
    fn split_block(&self, i0: usize, fx: &[f64], fz: &[f64], own: Force, out: &mut Block) {
        let n = fx.len().min(BLOCK_CAP);
        let (fx, fz) = (&fx[..n], &fz[..n]);
        for j in 0..n {
            let o = self.split(i0 + j, [fx[j], fz[j]], own);
            let m = self.along(i0 + j, [fx[j], fz[j]], own);
            for b in 0..Self::BONDS {
                if Self::ALONG[b] {
                    out.z[b][j] = m[b];
                    continue;
                }
                if Self::X_BONDS[b] {
                    out.x[b][j] = o[b][0];
                }
                out.z[b][j] = o[b][1];
            }
        }
    }

    /// Signed magnitudes of the contact forces [`Kernel::split`] pushes down each bond (first
    /// `BONDS` used): positive when the bond pushes (compression), negative when it pulls. Used by
    /// the diagnostics; the default derives them from `split` (the sign is that of each bond force's
    /// z component, since every bond points down). Deterministic kernels override it with the
    /// cheaper closed form.
    #[inline(always)]
    fn contact_forces(&self, i: usize, inc: Force, own: Force) -> [f64; 3] {
        let out = self.split(i, inc, own);
        let mut m = [0.0; 3];
        for b in 0..Self::BONDS {
            let v = out[b];
            let n = v[0].hypot(v[1]);
            m[b] = if v[1] < 0.0 { -n } else { n };
        }
        m
    }

    /// [`Kernel::split_block`] that also folds each grain's contact forces
    /// ([`Kernel::contact_forces`]) into the per-position accumulators `out.checks` (position `j`
    /// for grain `i0 + j`, see [`Checks::fold_block`]; with `COUNT` the pulling contacts are counted too,
    /// except those of grains before `from`, which another block folds as well): the first pass of
    /// the per-layer checks, fused into the bulk.
    /// The default computes both in one loop (the compiler shares their common arithmetic); the
    /// bond outputs must be the bits of `split_block`.
    #[inline(always)]
    fn split_block_checked<const COUNT: bool>(
        &self,
        i0: usize,
        fx: &[f64],
        fz: &[f64],
        own: Force,
        out: &mut Block,
        from: usize,
    ) {
        let n = fx.len().min(BLOCK_CAP);
        let (fx, fz) = (&fx[..n], &fz[..n]);
        let Block { x, z, checks, .. } = out;
        checks.fold_block::<COUNT>(n, from, Self::BONDS, |j| {
            let o = self.split(i0 + j, [fx[j], fz[j]], own);
            let m = self.along(i0 + j, [fx[j], fz[j]], own);
            for b in 0..Self::BONDS {
                if Self::ALONG[b] {
                    z[b][j] = m[b];
                    continue;
                }
                if Self::X_BONDS[b] {
                    x[b][j] = o[b][0];
                }
                z[b][j] = o[b][1];
            }
            self.contact_forces(i0 + j, [fx[j], fz[j]], own)
        });
    }

    /// [`Kernel::split_block_checked`] in explicit vector code of the level `s`: the bond
    /// outputs of [`Kernel::split_block`] (the same bits), and the contacts folded into
    /// positions `0 .. LANE_SLOTS` of `out.checks` in registers across the block
    /// ([`crate::rules::lanes`]; with `COUNT` the pulls too, except those of grains before
    /// `from`). Used by the bulk only when [`Kernel::LANES`] is set; the default is the
    /// per-position fold, which uses more positions.
    #[allow(clippy::too_many_arguments)]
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
        let _ = s;
        self.split_block_checked::<COUNT>(i0, fx, fz, own, out, from)
    }

    /// [`Kernel::contact_forces`] for the consecutive grains `i0 .. i0 + fx.len()` with the same
    /// own load, written struct-of-arrays: `out[b][j]` is bond `b` of grain `i0 + j`. Used by the
    /// per-layer diagnostics; must give the bits of `contact_forces`. Kernels whose per-grain
    /// coefficients sit in arrays override it with slice loops, which vectorise.
    #[inline(always)]
    fn contact_block(
        &self,
        i0: usize,
        fx: &[f64],
        fz: &[f64],
        own: Force,
        out: &mut [[f64; BLOCK_CAP]; 3],
    ) {
        let n = fx.len().min(BLOCK_CAP);
        let (fx, fz) = (&fx[..n], &fz[..n]);
        for j in 0..n {
            let c = self.contact_forces(i0 + j, [fx[j], fz[j]], own);
            for b in 0..Self::BONDS {
                out[b][j] = c[b];
            }
        }
    }

    /// Prepare the per-grain coefficients of grains `w0..w1` of a row (noisy rules draw them from
    /// `rng`, in grain order; deterministic rules do nothing and never touch the generator).
    #[inline(always)]
    fn begin_layer(&mut self, _rng: &mut crate::rng::BlockRng, _w0: usize, _w1: usize) {}

    /// Horizontal force this grain adds to the row force it passes toward own −x (Trollope only).
    #[inline(always)]
    fn row_push(&self, _i: usize, _own: Force) -> f64 {
        0.0
    }

    /// Row force passed to the inner neighbour (toward own −x) by a grain whose vector sum of all
    /// forces (incident, own load, and `(−r_in, 0)` from its outer neighbour) is `f` (own space).
    /// Used only when [`Kernel::ROW_IN_SUM`] is set.
    #[inline(always)]
    fn row_out(&self, _i: usize, _f: Force) -> f64 {
        0.0
    }

    /// Forces sent down the grain's bonds that give it a net horizontal force `hx` (own space)
    /// and no vertical force: used to balance a grain whose row force is cut short (Trollope).
    #[inline(always)]
    fn horizontal_correction(&self, _i: usize, _hx: f64) -> [Force; 3] {
        [[0.0; 2]; 3]
    }
}

/// Targets per block of the bulk loop: a block's grains, their outputs and the checks' accumulators
/// stay in L1 cache (256 measured 13 % faster than 512 with the checks on, 3 % slower without).
pub const BLOCK: usize = 256;
/// Sources per block: a block of targets draws on at most two more sources than it has targets.
pub const BLOCK_CAP: usize = BLOCK + 2;

/// Bond outputs of a block of consecutive grains, struct-of-arrays (see [`Kernel::split_block`]).
#[derive(Clone, Debug)]
pub struct Block {
    /// `x[b][j]`: horizontal force grain `j` of the block pushes down bond `b`.
    pub x: [[f64; BLOCK_CAP]; 3],
    /// `z[b][j]`: vertical force grain `j` of the block pushes down bond `b`.
    pub z: [[f64; BLOCK_CAP]; 3],
    /// The checks' per-position accumulators.
    pub checks: Checks,
}

impl Block {
    /// A zeroed block.
    pub fn new() -> Block {
        Block {
            x: [[0.0; BLOCK_CAP]; 3],
            z: [[0.0; BLOCK_CAP]; 3],
            checks: Checks::new(),
        }
    }
}

/// Per-position accumulators of the per-layer contact checks: position `j` folds the contacts of
/// the grains at offset `j` of successive blocks. Every update is element-wise, so loops over `j`
/// vectorise; the engine reduces the positions once per layer.
#[derive(Clone, Debug)]
pub struct Checks {
    /// Smallest signed contact magnitude.
    pub mn: [f64; BLOCK_CAP],
    /// Largest signed contact magnitude (at least 0): the largest absolute one is the larger of
    /// it and `−mn`, which the reduction takes.
    pub mx: [f64; BLOCK_CAP],
    /// Sum of the contacts: finite exactly when every contact is (unless it overflows).
    pub chk: [f64; BLOCK_CAP],
    /// Number of pulling contacts (magnitude < 0).
    pub neg: [f64; BLOCK_CAP],
    /// Largest pulling contact (the one closest to zero), −∞ if none.
    pub nmax: [f64; BLOCK_CAP],
}

impl Checks {
    /// Empty accumulators.
    pub fn new() -> Checks {
        Checks {
            mn: [f64::INFINITY; BLOCK_CAP],
            mx: [0.0; BLOCK_CAP],
            chk: [0.0; BLOCK_CAP],
            neg: [0.0; BLOCK_CAP],
            nmax: [f64::NEG_INFINITY; BLOCK_CAP],
        }
    }

    /// Empty the first `used` positions.
    pub fn reset(&mut self, used: usize) {
        self.reset_some(used, true);
    }

    /// Empty the first `used` positions; the counting fields (`neg`, `nmax`) only with `count`
    /// (folds without `COUNT` leave them alone, and a reduction that does not count ignores them).
    pub fn reset_some(&mut self, used: usize, count: bool) {
        let u = used.min(BLOCK_CAP);
        self.mn[..u].fill(f64::INFINITY);
        self.mx[..u].fill(0.0);
        self.chk[..u].fill(0.0);
        if count {
            self.neg[..u].fill(0.0);
            self.nmax[..u].fill(f64::NEG_INFINITY);
        }
    }

    /// Fold the contact magnitudes `c` of one grain into position `j`: the extremes (smallest and
    /// largest signed) and the finiteness sum, and with `COUNT` the pulling contacts (`neg`, `nmax`). A grain that is not
    /// `owned` is folded by another block too: that changes neither the extremes nor the
    /// finiteness of the sum, but its pulling contacts are not counted here.
    #[inline(always)]
    pub fn fold<const COUNT: bool>(&mut self, j: usize, c: &[f64], owned: bool) {
        let (lo, hi, sum, neg, nmax) = grain_folds(c);
        self.mn[j] = if lo < self.mn[j] { lo } else { self.mn[j] };
        self.mx[j] = if hi > self.mx[j] { hi } else { self.mx[j] };
        self.chk[j] += sum;
        if COUNT {
            self.neg[j] += if owned { neg } else { 0.0 };
            self.nmax[j] = if nmax > self.nmax[j] {
                nmax
            } else {
                self.nmax[j]
            };
        }
    }
}

impl Checks {
    /// Visit grains `0..n` in order through `grain` (which writes grain `j`'s bond outputs and
    /// returns its first `bonds` contact magnitudes) and fold grain `j`'s contacts into position
    /// `j` ([`Checks::fold`]; with `COUNT` the pulls of grains before `from` are not counted).
    /// Every update is element-wise, so the loop vectorises.
    #[inline(always)]
    pub fn fold_block<const COUNT: bool>(
        &mut self,
        n: usize,
        from: usize,
        bonds: usize,
        mut grain: impl FnMut(usize) -> [f64; 3],
    ) {
        for j in 0..n.min(BLOCK_CAP) {
            let c = grain(j);
            self.fold::<COUNT>(j, &c[..bonds], j >= from);
        }
    }
}

/// One grain's folds: its smallest and largest contact, their sum, the number of pulling
/// contacts and the weakest pull (−∞ if none).
#[inline(always)]
fn grain_folds(c: &[f64]) -> (f64, f64, f64, f64, f64) {
    let mut lo = c[0];
    let mut hi = lo;
    let mut sum = lo;
    let mut neg = if lo < 0.0 { 1.0 } else { 0.0 };
    let mut nmax = if lo < 0.0 { lo } else { f64::NEG_INFINITY };
    for &v in &c[1..] {
        lo = if v < lo { v } else { lo };
        hi = if v > hi { v } else { hi };
        sum += v;
        neg += if v < 0.0 { 1.0 } else { 0.0 };
        nmax = if v < 0.0 && v > nmax { v } else { nmax };
    }
    (lo, hi, sum, neg, nmax)
}

impl Default for Checks {
    fn default() -> Self {
        Checks::new()
    }
}

impl Default for Block {
    fn default() -> Self {
        Block::new()
    }
}

/// Geometry a rule imposes on its lattice, in the part's own space (layer spacing h = 1):
/// site `a` of layer `n` sits at `x = x_off + n * drift + a * spacing`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeShape {
    /// Horizontal distance between neighbouring grains of one layer.
    pub spacing: f64,
    /// Horizontal shift of the lattice from one layer to the next.
    pub drift: f64,
    /// Bond displacement `dx` per layer for each bond (first `BONDS` used).
    pub bond_dx: [f64; 3],
}
