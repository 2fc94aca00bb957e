//! Temporal blocking of wide rows: several layers per L2-sized tile of columns.
//!
//! A row of 10⁵ grains or more no longer fits in L2, and the layer-by-layer sweep streams 48 bytes
//! per grain update (two struct-of-arrays rows read and written per layer). A *block* of `t`
//! layers instead cuts the row into tiles of a few thousand columns and takes each tile through
//! all `t` layers while it sits in L2: a tile of layer `n + t` needs a range of layer `n` wider by
//! the rule's reach per layer (a trapezoid), which is recomputed by both neighbouring tiles
//! (overlapped tiling, about `t / tile` extra work). Only the tiles' final layer is written back.
//!
//! **Same bits.** A tile runs the same bulk gather ([`bulk::gather_targets`]) on the same sources
//! in the same order, so every site it keeps is bit-identical to the layer-by-layer sweep, as long
//! as all of that site's sources are bulk grains in every layer (the sweep's *interior* targets):
//! the tiles stay a strip of width `E` away from the row's ends. The two end strips (with the
//! periodic wrap or the walls, whose deposits arrive in the sweep's own order) are stepped layer by
//! layer with the sweep's own code: the bulk gather over the strips' bulk grains, then
//! `Engine::step_edges` for the end grains, then the checks (`Engine::diagnose`).
//!
//! **Checks.** Each tile folds the contacts of its bulk sources in every layer (the fused first
//! pass of the checks: smallest and largest magnitude, finiteness); the folds are exact (min and
//! max), so the merged fold of a layer equals the sweep's. A block is kept only when every layer
//! of it is clean (all contacts finite and compressive); then the sweep's checks would have found
//! nothing but the smallest force and the contact count, which `diagnose` books from the merged
//! fold as usual. If any layer pulls or is not finite, the block is undone (the end strips of its
//! first layer were saved, the interior was never touched) and its layers are run one by one, so
//! the count, the location and the error of a pull or a NaN are the sweep's.
//!
//! **When it applies** (`Engine::block_plan`): a deterministic rule without row forces, one part
//! (slabs: periodic or walled), rows of at least [`BlockSizes::min_width`](super::block_sizes::BlockSizes::min_width) grains of the same
//! length, not a weightless point-load response (light cone), and no layer inside the block that
//! anything needs whole: no loads, no recorded profile (a profile may be the block's last layer),
//! no layer the stress-field observer samples (it may be the block's first layer, which the
//! observer is handed whole before the block starts), not right after a pulling layer. Every other
//! layer runs the sweep.

use super::block_sizes::TileScratch;
#[cfg(test)]
use super::block_sizes::{BlockSizes, FAIL};
use super::boundary::balance_centre;
use super::buffers::Buf;
use super::bulk::{self, contact_extremes, Smallest, Sources};
use super::error::PropagationError;
use super::observer::LayerObserver;
use super::outcome::{Accumulator, Diagnostics, ForceSum};
use super::step::{rows_of, Engine};
use crate::arch::Isa;
use crate::rules::{Force, Kernel};
use crate::scenario::TensionMode;

#[cfg(test)]
thread_local! {
    /// Blocks kept on this thread (tests check that the blocked path ran).
    pub(super) static KEPT: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Blocks shorter than this are not worth their end strips: the layers run one by one.
const MIN_LAYERS: usize = 5;

/// Local padding before a tile's first valid site (at least the rule's spread of offsets).
const PAD: usize = 4;

/// The geometry of one source layer of a block.
#[derive(Clone, Copy, Debug)]
struct LayerGeo {
    /// Next-row local index of a source's zero-offset bond minus its own local index.
    shift: i64,
    /// The sweep's bulk source range.
    b0: usize,
    b1: usize,
    /// The end strips valid in this layer: `[0, l)` and `[r, w)`.
    l: usize,
    r: usize,
    /// Row length.
    w: usize,
}

/// The geometry of a block of layers `n .. n + layers()`.
pub(super) struct Geometry {
    /// The longest row of the block.
    wmax: usize,
    /// Per source layer, plus the block's last layer (its `l`, `r`: the strips kept).
    geo: Vec<LayerGeo>,
    /// The tiles cover `[e, w − e)` of the last layer (`w`: its length).
    e: usize,
    /// The sites of the first layer the end strips may overwrite: `[0, touch.0)`,
    /// `[touch.1, wmax)`.
    touch: (usize, usize),
}

impl Geometry {
    /// Layers in the block.
    pub(super) fn layers(&self) -> usize {
        self.geo.len() - 1
    }
}

/// What a block must restore when it falls back.
struct Saved {
    left: [Vec<f64>; 2],
    right: [Vec<f64>; 2],
    walls: Vec<[ForceSum; 2]>,
    total: ForceSum,
    updates: u64,
    diag: Diagnostics,
    tensile: bool,
    meta: [Meta; 2],
}

/// A buffer's bookkeeping: dirty range, stale range, `fx_zero`.
type Meta = ((usize, usize), (usize, usize), bool);

fn meta(b: &Buf) -> Meta {
    (b.dirty, b.stale, b.fx_zero)
}

fn set_meta(b: &mut Buf, m: Meta) {
    (b.dirty, b.stale, b.fx_zero) = m;
}

/// The rule's offsets: smallest and largest.
fn reach<K: Kernel>() -> (i64, i64) {
    let offs = &K::OFFSETS[..K::BONDS];
    (
        offs.iter().copied().min().unwrap_or(0),
        offs.iter().copied().max().unwrap_or(0),
    )
}

impl<K: Kernel, O: LayerObserver> Engine<'_, K, O> {
    /// Use these block sizes (`None`: always layer by layer). For tests and benchmarks; every
    /// choice gives the same bits.
    #[cfg(test)]
    pub(super) fn blocked_by(mut self, sizes: Option<BlockSizes>) -> Self {
        if self.blocking.is_some() {
            self.blocking = sizes;
        }
        self
    }

    /// The block starting at layer `n` (`load_cursor`: the first load not yet applied), if one
    /// applies (see the module docs).
    pub(super) fn block_plan(&self, n: usize, load_cursor: usize) -> Option<Geometry> {
        let sizes = self.blocking?;
        if self.light_cone
            || n < self.block_backoff
            || (self.tension != TensionMode::Unchecked && self.tensile)
        {
            return None;
        }
        let d = self.d;
        let row0 = d.parts[0].row(n);
        if row0.len() < sizes.min_width {
            return None;
        }
        let mut t = sizes.layers.min(d.layers - n);
        if let Some(l) = self.loads.get(load_cursor) {
            t = t.min(l.layer.saturating_sub(n));
        }
        if let Some(&p) = self.profile_layers.iter().find(|&&p| p > n) {
            t = t.min(p - n);
        }
        if let Some(o) = &self.observer {
            // the observer takes the first layer whole, before the block starts
            if let Some(m) = (n + 1..n + t).find(|&m| o.wants(m)) {
                t = m - n;
            }
        }
        if let Some(m) = (n..=n + t).find(|&m| {
            let r = d.parts[0].row(m);
            r.len() < sizes.min_width || r.centre
        }) {
            t = t.min(m.saturating_sub(n + 1));
        }
        // an odd number of layers: the last lands in the buffer the tiles write (`step_block`)
        if t % 2 == 0 {
            t = t.saturating_sub(1);
        }
        if t < MIN_LAYERS {
            return None;
        }
        let (lo_off, hi_off) = reach::<K>();
        let spread = (hi_off - lo_off) as usize;
        let mut geo: Vec<LayerGeo> = (n..n + t)
            .map(|m| {
                let (row, rn) = (d.parts[0].row(m), d.parts[0].row(m + 1));
                let (w, wn) = (row.len(), rn.len());
                let shift = row.lo - rn.lo;
                let b0 = (-(shift + lo_off)).max(0) as usize;
                let b1 = ((wn as i64 - shift - hi_off).max(0) as usize).min(w);
                LayerGeo {
                    shift,
                    b0,
                    b1,
                    l: 0,
                    r: w,
                    w,
                }
            })
            .collect();
        // the strips and the tiles' cones, from the last layer up
        let e = t * (spread + 2) + 8;
        let w = d.parts[0].row(n + t).len();
        let wmax = (n..=n + t)
            .map(|m| d.parts[0].row(m).len())
            .max()
            .unwrap_or(w);
        let (mut l, mut r) = (e as i64, (w - e.min(w)) as i64);
        let (mut lo, mut hi) = (l, r); // the outermost tiles' sources
        let mut last = LayerGeo {
            shift: 0,
            b0: 0,
            b1: w,
            l: e,
            r: w - e.min(w),
            w,
        };
        let mut touch = (0usize, wmax);
        for g in geo.iter_mut().rev() {
            l -= g.shift + lo_off;
            r -= g.shift + hi_off;
            lo -= g.shift + hi_off;
            hi -= g.shift + lo_off;
            // tiles must read bulk grains only; strips must not cross
            if lo < g.b0 as i64 || hi > g.b1 as i64 || l > r || l < g.b0 as i64 || r > g.b1 as i64 {
                return None;
            }
            (g.l, g.r) = (l as usize, r as usize);
            touch.0 = touch.0.max((l + g.shift + hi_off).max(0) as usize);
            touch.1 = touch.1.min((r + g.shift + lo_off).max(0) as usize);
        }
        if touch.0 >= touch.1 {
            return None;
        }
        last.shift = 0;
        geo.push(last);
        Some(Geometry {
            wmax,
            geo,
            e,
            touch: (touch.0.min(wmax), touch.1),
        })
    }

    /// Step the block `geo` starting at layer `n`. Returns false (and leaves the engine as it
    /// was) when a layer of the block pulls or holds a non-finite force: the caller then runs
    /// those layers one by one.
    ///
    /// The block has an odd number of layers, so its last layer lands in the buffer that is
    /// `next` now (`B`; `cur` is `A`). First the end strips are stepped layer by layer (they write
    /// only their own sites of `A` and `B`); then `A`'s strips of the first layer are put back and
    /// the tiles read `A` and write the interior of the last layer into `B`; then each layer's
    /// checks are booked, or the block is undone.
    pub(super) fn step_block(
        &mut self,
        n: usize,
        geo: &Geometry,
    ) -> Result<bool, PropagationError> {
        let t = geo.layers();
        debug_assert!(t % 2 == 1);
        let w = geo.wmax;
        let check = self.tension != TensionMode::Unchecked;
        let own: Force = [0.0, self.weight];
        // the observer sees the first layer now (the layer loop hands it over after stepping,
        // which changes nothing in `cur` for these rules and loads)
        self.observe_layer(n, &rows_of(self.d, n), &[]);
        self.next[0].settle();
        let c = &self.cur[0];
        let saved = Saved {
            left: [c.fx[..geo.touch.0].to_vec(), c.fz[..geo.touch.0].to_vec()],
            right: [c.fx[geo.touch.1..w].to_vec(), c.fz[geo.touch.1..w].to_vec()],
            walls: self.walls.clone(),
            total: self.total,
            updates: self.updates,
            diag: self.diag.clone(),
            tensile: self.tensile,
            meta: [meta(&self.cur[0]), meta(&self.next[0])],
        };
        // the end strips, layer by layer, with each layer's fold of their contacts
        let mut ends = Vec::with_capacity(t);
        let mut failed = false;
        for (k, g) in geo.geo[..t].iter().enumerate() {
            match self.step_strips(n + k, *g, own, check) {
                Ok(f) => ends.push(f),
                Err(_) => {
                    // the sweep finds (and reports) it in its own order
                    failed = true;
                    break;
                }
            }
            std::mem::swap(&mut self.cur, &mut self.next);
        }
        let swaps = ends.len();
        if !failed {
            // `next` is A again: its first layer back, for the tiles
            let a = &mut self.next[0];
            a.fx[..geo.touch.0].copy_from_slice(&saved.left[0]);
            a.fz[..geo.touch.0].copy_from_slice(&saved.left[1]);
            a.fx[geo.touch.1..w].copy_from_slice(&saved.right[0]);
            a.fz[geo.touch.1..w].copy_from_slice(&saved.right[1]);
            let sizes = self.blocking.unwrap_or_default();
            let scratch = self.block_scratch.get_or_insert_with(TileScratch::new);
            let folds = tiles(
                self.isa,
                &self.kernels[0],
                own,
                geo,
                check,
                sizes.tile,
                &self.next[0],
                &mut self.cur[0],
                scratch,
            );
            for (e, f) in ends.iter_mut().zip(folds) {
                *e = e.merge(f);
            }
            failed = check && ends.iter().any(|f| !(f.check.is_finite() && f.mn >= 0.0));
            #[cfg(test)]
            {
                failed |= FAIL.with(|f| f.get());
            }
        }
        if failed {
            if swaps % 2 == 1 {
                std::mem::swap(&mut self.cur, &mut self.next);
            }
            let c = &mut self.cur[0];
            c.fx[..geo.touch.0].copy_from_slice(&saved.left[0]);
            c.fz[..geo.touch.0].copy_from_slice(&saved.left[1]);
            c.fx[geo.touch.1..w].copy_from_slice(&saved.right[0]);
            c.fz[geo.touch.1..w].copy_from_slice(&saved.right[1]);
            set_meta(&mut self.cur[0], saved.meta[0]);
            set_meta(&mut self.next[0], saved.meta[1]);
            let len = self.next[0].fx.len();
            self.next[0].dirty = (0, len);
            self.next[0].stale = (0, 0);
            self.walls = saved.walls;
            self.total = saved.total;
            self.updates = saved.updates;
            self.diag = saved.diag;
            self.tensile = saved.tensile;
            // the layer loop steps layer n again: the observer has seen it
            self.observed = Some(n);
            return Ok(false);
        }
        if check {
            // every layer is clean: the sweep's checks book its fold (they read no forces then)
            for (k, f) in ends.into_iter().enumerate() {
                let rows = rows_of(self.d, n + k);
                self.fused[0] = Some((0, geo.geo[k].w, f));
                self.diagnose(n + k, &rows, &[])?;
            }
        }
        for b in [&mut self.cur[0], &mut self.next[0]] {
            b.dirty = (0, b.fx.len());
            b.stale = (0, 0);
            b.fx_zero = false;
        }
        #[cfg(test)]
        KEPT.with(|c| c.set(c.get() + 1));
        Ok(true)
    }

    /// One layer `m` of the end strips (source geometry `g`), with the sweep's code: the bulk
    /// gather over the strips' bulk grains, the end grains through the boundary. Returns the
    /// fold of the strips' contacts (with `check`).
    fn step_strips(
        &mut self,
        m: usize,
        g: LayerGeo,
        own: Force,
        check: bool,
    ) -> Result<Smallest, PropagationError> {
        let d = self.d;
        let rows = rows_of(d, m);
        let rows_next = rows_of(d, m + 1);
        let w = rows[0].len();
        let wn = rows_next[0].len();
        let (lo_off, hi_off) = reach::<K>();
        if self.weight != 0.0 {
            let grains = d.layer_grains(m);
            self.total.add([0.0, self.weight * grains]);
        }
        self.updates += w as u64;
        // the strips' targets, zeroed (the sweep zeroes every site it does not overwrite)
        let lt = ((g.l as i64 + g.shift + hi_off).max(0) as usize).min(wn);
        let rt = ((g.r as i64 + g.shift + lo_off).max(0) as usize).min(wn);
        {
            let nb = &mut self.next[0];
            nb.zero(0, lt);
            nb.zero(rt, wn);
            nb.fx_zero = false;
            nb.stale = (0, 0);
        }
        let mut folded = Smallest::default();
        let k = &self.kernels[0];
        for (s0, s1) in [(g.b0, g.l), (g.r, g.b1)] {
            if s0 >= s1 {
                continue;
            }
            let c = &self.cur[0];
            let src = Sources {
                cfx: &c.fx[..w],
                cfz: &c.fz[..w],
                shift: g.shift,
                b0: s0,
                b1: s1,
                own,
                fresh: (0, 0),
                fx_zero: false,
                check,
                count: false,
            };
            let (t0, t1) = src.targets::<K>();
            let nb = &mut self.next[0];
            let s = bulk::gather_targets(
                self.isa,
                k,
                &src,
                &mut nb.fx[t0..t1],
                &mut nb.fz[t0..t1],
                t0,
                &mut self.scratch,
            );
            nb.mark(t0, t1);
            folded = folded.merge(s);
        }
        let mut push = Accumulator::default();
        self.step_edges(
            0,
            m,
            rows[0],
            &rows_next,
            (0..g.b0).chain(g.b1..w),
            &mut push,
        )?;
        self.next[0].mark(0, wn);
        if check {
            // the sweep's first pass: the end grains (outside the bulk)
            let c = &self.cur[0];
            let k = &self.kernels[0];
            for (a, b) in [(0, g.b0), (g.b1, w)] {
                if a < b {
                    let e = contact_extremes(
                        self.isa,
                        k,
                        a,
                        &c.fx[a..b],
                        &c.fz[a..b],
                        own,
                        f64::NEG_INFINITY,
                    );
                    folded = folded.merge(e.small);
                }
            }
        }
        balance_centre(d, &mut self.next, &rows_next);
        Ok(folded)
    }
}

/// Run every tile of the block (on the rayon pool when it has several threads), reading its
/// first layer from `first`: the interior `[e, w − e)` of the last layer into `last`, and per
/// layer the merged fold of the tiles' checks (empty without checks).
#[allow(clippy::too_many_arguments)]
fn tiles<K: Kernel>(
    isa: Isa,
    k: &K,
    own: Force,
    geo: &Geometry,
    check: bool,
    tile: usize,
    first: &Buf,
    last: &mut Buf,
    scratch: &mut TileScratch,
) -> Vec<Smallest> {
    let tile = tile.max(1);
    let t = geo.layers();
    let (e, w) = (geo.e, geo.geo[t].w);
    let w0 = geo.geo[0].w;
    let (cfx, cfz) = (&first.fx[..w0], &first.fz[..w0]);
    let (ofx, ofz) = (&mut last.fx[e..w - e], &mut last.fz[e..w - e]);
    let merge = |acc: &mut Vec<Smallest>, s: Vec<Smallest>| {
        for (a, b) in acc.iter_mut().zip(s) {
            *a = a.merge(b);
        }
    };
    let mut acc = vec![Smallest::default(); t];
    #[cfg(feature = "parallel")]
    {
        if rayon::current_num_threads() > 1 && ofx.len() > tile {
            use rayon::prelude::*;
            let folds: Vec<Vec<Smallest>> = ofx
                .par_chunks_mut(tile)
                .zip(ofz.par_chunks_mut(tile))
                .enumerate()
                .map_init(TileScratch::new, |s, (j, (x, z))| {
                    let lo = e + j * tile;
                    run_tile(isa, k, own, geo, (cfx, cfz), lo, (x, z), check, s)
                })
                .collect();
            for f in folds {
                merge(&mut acc, f);
            }
            return acc;
        }
    }
    for (j, (x, z)) in ofx.chunks_mut(tile).zip(ofz.chunks_mut(tile)).enumerate() {
        let lo = e + j * tile;
        let f = run_tile(isa, k, own, geo, (cfx, cfz), lo, (x, z), check, scratch);
        merge(&mut acc, f);
    }
    acc
}

/// Take the tile whose last-layer targets are `[lo, lo + out.0.len())` through every layer of the
/// block, from the first layer's row `(cfx, cfz)`; write its last layer into `out`. Returns the
/// fold of its bulk sources' contacts per layer (with `check`).
#[allow(clippy::too_many_arguments)]
fn run_tile<K: Kernel>(
    isa: Isa,
    k: &K,
    own: Force,
    geo: &Geometry,
    (cfx, cfz): (&[f64], &[f64]),
    lo: usize,
    (ox, oz): (&mut [f64], &mut [f64]),
    check: bool,
    s: &mut TileScratch,
) -> Vec<Smallest> {
    let (lo_off, hi_off) = reach::<K>();
    let t = geo.layers();
    // the tile's valid range per layer, from the last layer up
    let mut ranges = vec![(0i64, 0i64); t + 1];
    let (mut a, mut b) = (lo as i64, (lo + ox.len()) as i64);
    ranges[t] = (a, b);
    for j in (0..t).rev() {
        let sh = geo.geo[j].shift;
        a -= sh + hi_off;
        b -= sh + lo_off;
        ranges[j] = (a, b);
    }
    let widest = (ranges[0].1 - ranges[0].0) as usize + 2 * PAD + 8;
    for v in s.a.iter_mut().chain(s.b.iter_mut()) {
        if v.len() < widest {
            v.resize(widest, 0.0);
        }
    }
    let pad = PAD as i64;
    let mut folds = Vec::with_capacity(if check { t } else { 0 });
    for j in 0..t {
        let (a0, a1) = ranges[j];
        let (n0, n1) = ranges[j + 1];
        // source frame: the row itself in the first layer, the tile's buffer after
        let off_s = if j == 0 { 0 } else { a0 - pad };
        let off_t = n0 - pad;
        let (sfx, sfz): (&[f64], &[f64]) = if j == 0 {
            (cfx, cfz)
        } else {
            (&s.a[0], &s.a[1])
        };
        let src = Sources {
            cfx: sfx,
            cfz: sfz,
            shift: geo.geo[j].shift + off_s - off_t,
            b0: (a0 - off_s) as usize,
            b1: (a1 - off_s) as usize,
            own,
            fresh: (PAD, PAD + (n1 - n0) as usize),
            fx_zero: false,
            check,
            count: false,
        };
        let (t0, t1) = src.targets::<K>();
        let [bx, bz] = &mut s.b;
        // targets with a source outside the tile are read (and are of no use): zero them
        for i in (t0..PAD).chain(PAD + (n1 - n0) as usize..t1) {
            bx[i] = 0.0;
            bz[i] = 0.0;
        }
        let f = bulk::gather_targets(
            isa,
            k,
            &src,
            &mut bx[t0..t1],
            &mut bz[t0..t1],
            t0,
            &mut s.blk,
        );
        if check {
            folds.push(f);
        }
        std::mem::swap(&mut s.a, &mut s.b);
    }
    let m = ox.len();
    ox.copy_from_slice(&s.a[0][PAD..PAD + m]);
    oz.copy_from_slice(&s.a[1][PAD..PAD + m]);
    folds
}

#[cfg(test)]
mod tests {
    //! The blocked path against the layer-by-layer sweep, bit for bit (small rows, with block
    //! sizes scaled down so that the blocked path runs).
    use super::*;
    use crate::coarse_graining::FieldAccumulator;
    use crate::engine::observer::with_field;
    use crate::lattice::Domain;
    use crate::rules::KernelVisitor;
    use crate::scenario::{Scenario, Valid};
    use serde_json::json;

    const SMALL: BlockSizes = BlockSizes {
        layers: 8,
        tile: 96,
        min_width: 256,
    };

    struct Both<'a> {
        d: &'a Domain,
        sc: &'a Valid,
        sizes: BlockSizes,
    }

    impl KernelVisitor for Both<'_> {
        type Output = (String, String, usize);
        fn visit<K: Kernel>(self, k: [K; 2]) -> Self::Output {
            let run = |s: Option<BlockSizes>| {
                let field = FieldAccumulator::for_scenario(self.sc, self.d).expect("field");
                let e = Engine::new(self.d, self.sc, k.clone())
                    .expect("engine")
                    .observed_by(field)
                    .blocked_by(s);
                format!("{:?}", e.run(None).and_then(with_field))
            };
            let sweep = run(None);
            let before = KEPT.with(|c| c.get());
            let blocked = run(Some(self.sizes));
            (sweep, blocked, KEPT.with(|c| c.get()) - before)
        }
    }

    fn scenario(
        lattice: serde_json::Value,
        rule: serde_json::Value,
        extra: serde_json::Value,
    ) -> Valid {
        let mut v = json!({
            "name": "blocked",
            "lattice": lattice,
            "rule": rule,
            "load": {"grain_weight": 0.7},
        });
        if let (Some(o), Some(e)) = (v.as_object_mut(), extra.as_object()) {
            for (key, val) in e {
                o.insert(key.clone(), val.clone());
            }
        }
        Scenario::from_value(v, "blocked")
            .and_then(Scenario::validate)
            .expect("valid scenario")
    }

    /// Sweep and blocked outcomes (Debug text: every float to the bit) and the blocks kept.
    fn both(sc: &Valid, sizes: BlockSizes) -> (String, String, usize) {
        let d = Domain::new(sc);
        sc.rule
            .with_kernel(false, Both { d: &d, sc, sizes })
            .expect("kernel")
    }

    fn three() -> serde_json::Value {
        json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5})
    }

    fn slab(width: usize, layers: usize, sides: &str) -> serde_json::Value {
        json!({"kind": "slab", "width": width, "layers": layers, "sides": sides})
    }

    #[test]
    fn periodic_slab_checked_and_unchecked_same_bits() {
        for tension in ["allow", "unchecked"] {
            let sc = scenario(
                slab(1003, 61, "periodic"),
                three(),
                json!({"tension": tension, "output": {"profiles": [5, 16, 17, 40]}}),
            );
            let (sweep, blocked, kept) = both(&sc, SMALL);
            assert_eq!(sweep, blocked, "tension {tension}");
            assert!(kept >= 4, "tension {tension}: {kept} blocks kept");
        }
    }

    #[test]
    fn walled_slab_same_bits_every_rule() {
        for rule in [
            three(),
            json!({"kind": "symmetric", "theta_deg": 30}),
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            json!({"kind": "q_model", "neighbours": 2, "q": [0.3, 0.7]}),
            json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
        ] {
            for sides in ["walls", "periodic"] {
                let sc = scenario(slab(777, 45, sides), rule.clone(), json!({}));
                let (sweep, blocked, kept) = both(&sc, SMALL);
                assert_eq!(sweep, blocked, "{rule} {sides}");
                assert!(kept >= 3, "{rule} {sides}: {kept} blocks kept");
            }
        }
    }

    #[test]
    fn several_threads_same_bits() {
        let sc = scenario(slab(2000, 40, "periodic"), three(), json!({}));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("pool");
        let (sweep, blocked, kept) = pool.install(|| both(&sc, SMALL));
        assert_eq!(sweep, blocked);
        assert!(kept >= 4);
    }

    #[test]
    fn pulling_layers_fall_back_to_the_sweep() {
        // a point load pulling up on a grain: tensile contacts below it for a while (counted,
        // located, or an error with "forbid"), where every block falls back
        for tension in ["allow", "forbid"] {
            let sc = scenario(
                slab(900, 60, "walls"),
                three(),
                json!({
                    "tension": tension,
                    "load": {"grain_weight": 1.0, "point_loads": [{"x": 300, "layer": 2, "fz": -400}]},
                }),
            );
            let (sweep, blocked, _) = both(&sc, SMALL);
            assert_eq!(sweep, blocked, "tension {tension}");
            if tension == "allow" {
                assert!(
                    sweep.contains("tensile_contacts: ") && !sweep.contains("tensile_contacts: 0")
                );
            } else {
                assert!(sweep.starts_with("Err("), "{sweep}");
            }
        }
    }

    #[test]
    fn undone_blocks_leave_no_trace() {
        // every block is undone after its tiles ran (as when a layer pulls): the layers then run
        // one by one, and the observer (the default field sample, some of whose layers start a
        // block) sees each layer once
        for sides in ["periodic", "walls"] {
            let sc = scenario(
                slab(1003, 70, sides),
                three(),
                json!({"output": {"profiles": [30]}}),
            );
            FAIL.with(|f| f.set(true));
            let (sweep, blocked, kept) = both(&sc, SMALL);
            FAIL.with(|f| f.set(false));
            assert_eq!(sweep, blocked, "{sides}");
            assert_eq!(kept, 0);
            assert!(sweep.contains("field: Some"), "{sweep}");
        }
    }

    #[test]
    fn narrow_rows_are_not_blocked() {
        let sc = scenario(slab(200, 40, "periodic"), three(), json!({}));
        let (sweep, blocked, kept) = both(&sc, SMALL);
        assert_eq!(sweep, blocked);
        assert_eq!(kept, 0);
    }
}
