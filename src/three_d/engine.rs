//! The streaming 3D engine: layer by layer, two buffers, struct-of-arrays.
//!
//! Each layer's incident forces live in one buffer (`fx`, `fy`, `fz`, a dense rectangle of the
//! index plane with its own origin and stride); the next layer's are accumulated into the other,
//! then the two swap. A kernel splits one row of grains at a time into its bonds (`g_k` per
//! bond, SoA scratch) and the engine adds each bond's slice into the target row: the inner loops
//! are straight slices, without boundary logic. Forces sent outside the next layer's sites are
//! folded afterwards, along the rows' ends only: wrapped round a periodic slab, or booked as the
//! walls' (a walled slab) or as escaped (a cone's free surface, which validation keeps at zero).
//!
//! With no grain weight and no overload (a point response), each layer visits only its *active
//! window*: the sites the loads above can have reached (the light cone), grown row by row from
//! the previous layer's; a periodic slab switches to whole layers once the window wraps.
//! Every buffer is allocated before the first layer: the layer loop does not allocate.

use super::domain::{Domain3d, Rows};
use super::kernels::{Kernel3, MAX_BONDS};

/// A resolved point load: a force on site `(i, j)` of `layer`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load3 {
    /// Layer.
    pub layer: usize,
    /// Site index.
    pub i: i64,
    /// Site index.
    pub j: i64,
    /// The force `(fx, fy, fz)`.
    pub f: [f64; 3],
}

/// What one grain of the base layer passes to the floor.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Base3 {
    /// Positions.
    pub x: Vec<f64>,
    /// Positions.
    pub y: Vec<f64>,
    /// Force components on the floor (incident force plus the grain's weight and loads).
    pub fx: Vec<f64>,
    /// Force components.
    pub fy: Vec<f64>,
    /// Force components (downward positive).
    pub fz: Vec<f64>,
}

/// The outcome of one 3D propagation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcome3d {
    /// The base layer's forces on the floor, grain by grain (rows in order).
    pub base: Base3,
    /// Force taken by the walls (walled slab) or escaped through the free surface (cone).
    pub lost: [f64; 3],
    /// Everything applied: weights, overload and point loads.
    pub applied: [f64; 3],
    /// Grains visited (the active windows' sizes summed over layers).
    pub visited: u64,
    /// Grains in the lattice.
    pub grains: u64,
}

/// One layer's buffer: a dense rectangle `[i0, i0 + stride) × [j0, …)`.
struct Buffer {
    i0: i64,
    j0: i64,
    stride: usize,
    rows: usize,
    fx: Vec<f64>,
    fy: Vec<f64>,
    fz: Vec<f64>,
}

impl Buffer {
    fn new(cap: usize) -> Buffer {
        Buffer {
            i0: 0,
            j0: 0,
            stride: 0,
            rows: 0,
            fx: vec![0.0; cap],
            fy: vec![0.0; cap],
            fz: vec![0.0; cap],
        }
    }
    /// Make the buffer the rectangle spanning `rows`, zeroed.
    fn reset(&mut self, rows: &Rows) {
        let (lo, hi) = rows.i_bounds();
        self.i0 = lo;
        self.j0 = rows.j0;
        self.stride = (hi - lo).max(0) as usize;
        self.rows = rows.len();
        let n = self.stride * self.rows;
        self.fx[..n].fill(0.0);
        self.fy[..n].fill(0.0);
        self.fz[..n].fill(0.0);
    }
    /// Index of cell `(i, j)` (which must lie in the rectangle).
    #[inline]
    fn at(&self, i: i64, j: i64) -> usize {
        (j - self.j0) as usize * self.stride + (i - self.i0) as usize
    }
    fn contains(&self, i: i64, j: i64) -> bool {
        i >= self.i0
            && i < self.i0 + self.stride as i64
            && j >= self.j0
            && j < self.j0 + self.rows as i64
    }
    fn add(&mut self, i: i64, j: i64, f: [f64; 3]) {
        let k = self.at(i, j);
        self.fx[k] += f[0];
        self.fy[k] += f[1];
        self.fz[k] += f[2];
    }
    fn take(&mut self, i: i64, j: i64) -> [f64; 3] {
        let k = self.at(i, j);
        let f = [self.fx[k], self.fy[k], self.fz[k]];
        self.fx[k] = 0.0;
        self.fy[k] = 0.0;
        self.fz[k] = 0.0;
        f
    }
}

/// The weights and loads of a run.
#[derive(Clone, Debug, Default)]
pub struct Loading {
    /// Weight of each grain.
    pub weight: f64,
    /// Extra vertical force on every grain of layer 0.
    pub overload: f64,
    /// Point loads, sorted by layer.
    pub loads: Vec<Load3>,
}

/// Propagate through every layer of `domain` with `kernel`.
pub fn propagate<K: Kernel3>(domain: &Domain3d, kernel: &mut K, loading: &Loading) -> Outcome3d {
    let g = domain.geometry;
    let layers = domain.layers;
    let (max_rows, max_cols) = domain.max_extent();
    let row_cap = max_rows + 8;
    let col_cap = max_cols + 8;
    let cap = row_cap * col_cap;
    let mut a = Buffer::new(cap);
    let mut b = Buffer::new(cap);
    let mut dom = Rows::with_capacity(row_cap);
    let mut dom_next = Rows::with_capacity(row_cap);
    let mut act = Rows::with_capacity(row_cap);
    let mut act_next = Rows::with_capacity(row_cap);
    let mut written = Rows::with_capacity(row_cap);
    let mut span = Rows::with_capacity(row_cap);
    let zeros = vec![0.0; col_cap];
    let mut tz = vec![0.0; col_cap];
    let mut gb: [Vec<f64>; MAX_BONDS] = std::array::from_fn(|_| vec![0.0; col_cap]);
    let stencil = g.stencil();
    let bonds = kernel.bonds().min(stencil.len());
    let dirs: [[f64; 2]; MAX_BONDS] = std::array::from_fn(|k| {
        let u = g.bond_direction(k);
        [g.reach * u[0], g.reach * u[1]]
    });
    let w = loading.weight;
    let mut full = w != 0.0 || loading.overload != 0.0;
    let periodic = domain.periodic();
    let c = -domain.slab_origin();
    let wrap = |v: i64, width: i64| (v + c).rem_euclid(width) - c;
    let mut out = Outcome3d {
        grains: domain.grains(),
        ..Outcome3d::default()
    };
    let mut next_load = 0;
    let loads = &loading.loads;

    domain.layer(0, &mut dom);
    if full {
        act.copy_from(&dom);
    } else {
        act.clear();
        for l in loads.iter().filter(|l| l.layer == 0) {
            act.include(l.j, l.i, l.i + 1);
        }
    }
    a.reset(&act);
    while next_load < loads.len() && loads[next_load].layer == 0 {
        let l = loads[next_load];
        a.add(l.i, l.j, l.f);
        next_load += 1;
    }
    for n in 0..layers {
        let extra = w + if n == 0 { loading.overload } else { 0.0 };
        out.visited += act.sites() as u64;
        out.applied[2] += extra * act.sites() as f64;
        if n + 1 == layers {
            record_base(domain, n, &dom, &a, extra, &mut out.base);
            break;
        }
        let (di, dj) = g.shift(n);
        written.clear();
        for r in 0..act.len() {
            let (lo, hi) = (act.lo[r], act.hi[r]);
            let j = act.j0 + r as i64;
            for &(si, sj) in &stencil[..bonds] {
                written.include(j + dj + sj, lo + di + si, hi + di + si);
            }
        }
        domain.layer(n + 1, &mut dom_next);
        if !full && periodic.is_some() && !within(&written, &dom_next) {
            full = true;
        }
        act_next.clear();
        if full {
            act_next.copy_from(&dom_next);
        } else {
            for r in 0..written.len() {
                let j = written.j0 + r as i64;
                let (dlo, dhi) = dom_next.range(j);
                act_next.include(j, written.lo[r].max(dlo), written.hi[r].min(dhi));
            }
        }
        for l in loads[next_load..].iter().take_while(|l| l.layer == n + 1) {
            act_next.include(l.j, l.i, l.i + 1);
        }
        span.copy_from(&written);
        for r in 0..act_next.len() {
            span.include(act_next.j0 + r as i64, act_next.lo[r], act_next.hi[r]);
        }
        b.reset(&span);
        for r in 0..act.len() {
            let (lo, hi) = (act.lo[r], act.hi[r]);
            if hi <= lo {
                continue;
            }
            let j = act.j0 + r as i64;
            let len = (hi - lo) as usize;
            let s0 = a.at(lo, j);
            for (t, f) in tz[..len].iter_mut().zip(&a.fz[s0..s0 + len]) {
                *t = f + extra;
            }
            let (fx, fy) = if K::VECTOR {
                (&a.fx[s0..s0 + len], &a.fy[s0..s0 + len])
            } else {
                (&zeros[..len], &zeros[..len])
            };
            kernel.split(fx, fy, &tz[..len], &mut gb);
            for (k, &(si, sj)) in stencil[..bonds].iter().enumerate() {
                let t0 = b.at(lo + di + si, j + dj + sj);
                let gk = &gb[k][..len];
                for (o, v) in b.fz[t0..t0 + len].iter_mut().zip(gk) {
                    *o += v;
                }
                if K::VECTOR {
                    let [ux, uy] = dirs[k];
                    for (o, v) in b.fx[t0..t0 + len].iter_mut().zip(gk) {
                        *o += ux * v;
                    }
                    for (o, v) in b.fy[t0..t0 + len].iter_mut().zip(gk) {
                        *o += uy * v;
                    }
                }
            }
        }
        // forces sent off the next layer's sites: wrapped, or the walls' / escaped
        for r in 0..written.len() {
            let j = written.j0 + r as i64;
            let (wlo, whi) = (written.lo[r], written.hi[r]);
            let (dlo, dhi) = dom_next.range(j);
            let pieces = if dhi <= dlo {
                [(wlo, whi), (0, 0)]
            } else {
                [(wlo, whi.min(dlo)), (wlo.max(dhi), whi)]
            };
            for (lo, hi) in pieces {
                for i in lo..hi {
                    let f = b.take(i, j);
                    match periodic {
                        Some(width) => {
                            let (ti, tj) = (wrap(i, width), wrap(j, width));
                            if b.contains(ti, tj) {
                                b.add(ti, tj, f);
                            } else {
                                lose(&mut out.lost, f);
                            }
                        }
                        None => lose(&mut out.lost, f),
                    }
                }
            }
        }
        while next_load < loads.len() && loads[next_load].layer == n + 1 {
            let l = loads[next_load];
            b.add(l.i, l.j, l.f);
            next_load += 1;
        }
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut act, &mut act_next);
        std::mem::swap(&mut dom, &mut dom_next);
    }
    for l in loads {
        for (s, f) in out.applied.iter_mut().zip(l.f) {
            *s += f;
        }
    }
    out
}

fn lose(lost: &mut [f64; 3], f: [f64; 3]) {
    for (s, v) in lost.iter_mut().zip(f) {
        *s += v;
    }
}

/// Whether every row of `a` lies within the same row of `b`.
fn within(a: &Rows, b: &Rows) -> bool {
    (0..a.len()).all(|r| {
        let j = a.j0 + r as i64;
        let (lo, hi) = (a.lo[r], a.hi[r]);
        let (blo, bhi) = b.range(j);
        hi <= lo || (lo >= blo && hi <= bhi)
    })
}

/// The base layer `n`'s forces on the floor, site by site.
fn record_base(domain: &Domain3d, n: usize, dom: &Rows, a: &Buffer, extra: f64, base: &mut Base3) {
    let g = &domain.geometry;
    let sites = dom.sites();
    for v in [
        &mut base.x,
        &mut base.y,
        &mut base.fx,
        &mut base.fy,
        &mut base.fz,
    ] {
        v.clear();
        v.reserve(sites);
    }
    for r in 0..dom.len() {
        let j = dom.j0 + r as i64;
        for i in dom.lo[r]..dom.hi[r] {
            let p = g.position(n, i, j);
            let f = if a.contains(i, j) {
                let k = a.at(i, j);
                [a.fx[k], a.fy[k], a.fz[k]]
            } else {
                [0.0; 3]
            };
            base.x.push(p[0]);
            base.y.push(p[1]);
            base.fx.push(f[0]);
            base.fy.push(f[1]);
            base.fz.push(f[2] + extra);
        }
    }
}
