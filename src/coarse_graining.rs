//! Coarse-grained stress field from the contact forces, accumulated layer by layer.
//!
//! # Definition
//! Over a bin of area `A`, `σ_ab = (1/A) Σ_contacts f_a ℓ_b`, where `f` is the force a grain
//! exerts on its contact partner and `ℓ` the branch vector from the grain to the partner
//! (compression positive). The contacts of the lattice are:
//!
//! - **bonds** from a grain of layer `n` to a lower neighbour in layer `n + 1`, with
//!   `ℓ = (Δx_b, layer_spacing)` (`Δx_b` the bond's horizontal reach) and `f` the force the
//!   rule's kernel sends down that bond. A bond that ends beyond the centreline of a poured
//!   wedge, where its force is shared linearly between two grains, keeps its nominal `ℓ`: the
//!   linear split conserves moment, so `Σ_j w_j f ⊗ ℓ_j = f ⊗ ℓ` exactly. Bonds that end on
//!   a wall keep their nominal `ℓ` too;
//! - **row contacts** of Trollope's rule: the horizontal force `r` a grain passes to its
//!   neighbour toward own −x, with `ℓ = (spacing, 0)` (so they add `r · spacing / A` to σxx
//!   and nothing to σzz, σxz); the contact of a row's end grain with a wall
//!   (`ℓ` = distance to the wall), the contact between the two halves' end grains across the
//!   centreline (carrying their mean row force, `ℓ` = their distance; zero length on layers
//!   with a shared centre grain; half of it is booked to each end grain) and the diagonal forces
//!   that balance an end grain.
//!
//! A contact belongs to the bin of the grain that pushes through it (the upper grain of a bond,
//! the grain passing a row force on): a grain's contacts are never split between bins, so a
//! relation that holds grain by grain holds bin by bin. Each half of a wedge books its grains
//! in its own coordinates, so the bins on either side of x = 0 only hold contacts of their own
//! half (the two halves of a shared centre grain go to the two sides). `σxz` is `Σ f_x ℓ_z / A`, the traction on
//! horizontal cuts (the same quantity as a profile's `sigma_xz`); for central forces (every rule
//! but the scalar q-model) it equals `Σ f_z ℓ_x / A`. For the q-model, whose forces are vertical
//! on slanted bonds, `σxx = σxz = 0`.
//!
//! Because every bond force of a two-neighbour rule lies along its bond, each bond adds
//! `f_z (Δx², Δx, 1)` to `(σxx, σxz, σzz)`, and `Δx ∈ {−tan θL, tan θR}` are the roots of
//! `λ² − μλ − η = 0`: the OSL relation `σxx = η σzz + μ σxz` holds contact by contact, hence in
//! every bin and for any weighting. For the three-neighbour rule each grain adds
//! `(tan θ sin θ, cos θ + α)(f1 + f3)` to `(σxx, σzz)`, so `σxx = c0² σzz` grain by grain,
//! hence in every box bin (a Gaussian kernel weights one grain's contacts equally, too). In a
//! poured wedge the left half obeys the mirror-image relation (`−μ`): with box bins every bin
//! holds one half only, so `σxx = η σzz + μ sign(x) σxz` holds in every bin, the bins at the
//! centreline and at the free surface included; a Gaussian kernel mixes the halves within 5s
//! of x = 0.
//!
//! # Bins
//! Bin `(k, j)` covers the contacts of the grains of layers `k·L ≤ n < (k+1)·L`
//! (`L = bin_layers`) at `j·w ≤ x < (j+1)·w` (`w = bin_columns × spacing`; x = 0 is a bin
//! edge, so on a wedge no bin straddles the centreline). Its reported centre is `((j + ½)w, kL + L_k/2)`
//! and its area `w·L_k` (`L_k = L`, or fewer layers in the last bin). The **Gaussian** kernel
//! keeps the z bins but spreads each contact over the x bins with weights
//! `exp(−(x_j − x_g)²/2s²)/(√(2π) s)` (`x_g` the grain) (`s = sigma_columns × spacing`, truncated at 5 s), i.e. it
//! samples a kernel-smoothed field at the bin centres. `fill` is the fraction of the bin's area
//! covered by the grains' cells (1 inside the pile, less in bins cut by the free surface).
//!
//! # Streaming
//! Only the current row of z bins is held: the engine calls [`FieldAccumulator::observe`] once
//! per layer with that layer's incident forces (before they are overwritten) and the
//! accumulator recomputes each grain's bond forces with the rule's own kernel. A finished row of
//! bins is appended to the output; nothing of the lattice is kept. The hot propagation loop is
//! untouched; a field run costs about twice a plain run.
//!
//! When a scenario does not ask for a field, the engine still records a *sampled* field (32
//! single layers spread over the lower three quarters of the pile, about 256 bins across) from
//! which the comparison fits η and μ at negligible cost; it is not written to result.json.

// The observer indexes several parallel arrays at once, like the engine.
#![allow(clippy::needless_range_loop)]

use crate::lattice::{Extent, HighEnd, LowEnd, Part, Row};
use crate::propagation::{Domain, PlacedLoad};
use crate::rules::{Force, Kernel};
use crate::scenario::{FieldKernel, Scenario};
use serde::Serialize;

/// A coarse-grained stress field: one entry per bin, row by row from the top.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StressField {
    /// Layers per bin.
    pub bin_layers: usize,
    /// Grain spacings per bin.
    pub bin_columns: usize,
    /// Contact weighting in x.
    pub kernel: FieldKernel,
    /// Gaussian kernel: standard deviation in x (length units).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// Bin width in x (`bin_columns × column_spacing`).
    pub bin_width: f64,
    /// Only these layers were observed (the comparison's internal sample), if not all.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampled_layers: Option<Vec<usize>>,
    /// Bin centre, x.
    pub x: Vec<f64>,
    /// Bin centre, depth z.
    pub z: Vec<f64>,
    /// σzz.
    pub sigma_zz: Vec<f64>,
    /// σxx.
    pub sigma_xx: Vec<f64>,
    /// σxz.
    pub sigma_xz: Vec<f64>,
    /// Fraction of the bin covered by grain cells.
    pub fill: Vec<f64>,
}

impl StressField {
    /// Number of bins.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True if no bin was recorded.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Whether this is the internal sample rather than a requested field.
    pub fn is_sampled(&self) -> bool {
        self.sampled_layers.is_some()
    }

    /// x interval `[lo, hi)` of bin `i`.
    pub fn x_range(&self, i: usize) -> (f64, f64) {
        let h = 0.5 * self.bin_width;
        (self.x[i] - h, self.x[i] + h)
    }

    /// CSV: a comment header, then `x,z,sigma_zz,sigma_xx,sigma_xz,fill`, one row per bin.
    pub fn csv(&self) -> String {
        let mut s = format!(
            "# forcelattice coarse-grained stress field: sigma_ab = (1/A) sum f_a l_b over the contacts in each bin; bins of {} layers x {} columns (width {}), kernel {:?}\n",
            self.bin_layers, self.bin_columns, self.bin_width, self.kernel
        );
        s += "x,z,sigma_zz,sigma_xx,sigma_xz,fill\n";
        for i in 0..self.len() {
            s += &format!(
                "{},{},{},{},{},{}\n",
                self.x[i],
                self.z[i],
                self.sigma_zz[i],
                self.sigma_xx[i],
                self.sigma_xz[i],
                self.fill[i]
            );
        }
        s
    }
}

/// The state of one layer handed to the observer by the engine.
pub(crate) struct LayerState<'s> {
    /// Layer index.
    pub n: usize,
    /// Rows of layer `n`, per part.
    pub rows: &'s [Row],
    /// Incident horizontal forces per part (own coordinates, local index).
    pub fx: [&'s [f64]; 2],
    /// Incident vertical forces per part.
    pub fz: [&'s [f64]; 2],
    /// Local index window of grains that may carry force, per part.
    pub windows: [(usize, usize); 2],
    /// Weight of a grain.
    pub weight: f64,
    /// Extra loads on grains of this layer.
    pub loads: &'s [PlacedLoad],
}

#[derive(Clone, Copy, Debug)]
struct Gauss {
    two_var: f64,
    norm: f64,
    reach: i64,
}

/// Streaming accumulator of a [`StressField`].
#[derive(Clone, Debug)]
pub struct FieldAccumulator {
    bin_layers: usize,
    width: f64,
    inv_width: f64,
    layers: usize,
    sample: Option<Vec<usize>>,
    gauss: Option<Gauss>,
    periodic_len: Option<f64>,
    zbin: Option<usize>,
    j0: i64,
    /// Per bin of the current row: Σ fz ℓz, Σ fx ℓx, Σ fx ℓz, covered length × layers.
    sums: Vec<[f64; 4]>,
    push: Vec<f64>,
    out: StressField,
}

/// The Gaussian kernel is cut off at 5 standard deviations: (5σ)² = 12.5 · 2σ².
const CUTOFF2: f64 = 12.5;

/// Layers and bins of the internal sample used when no field is requested.
const SAMPLED_LAYERS: usize = 32;
const SAMPLED_BINS: usize = 256;

impl FieldAccumulator {
    /// The accumulator a scenario asks for, or the internal sample (see the module docs).
    pub(crate) fn for_scenario(sc: &Scenario, d: &Domain) -> FieldAccumulator {
        let spacing = d.parts[0].shape.spacing;
        match &sc.output.field {
            Some(f) => {
                let sigma = match f.kernel {
                    FieldKernel::Box => None,
                    FieldKernel::Gaussian => {
                        Some(f.sigma_columns.unwrap_or(f.bin_columns as f64) * spacing)
                    }
                };
                FieldAccumulator::new(d, f.bin_layers, f.bin_columns, f.kernel, sigma, None)
            }
            None => {
                let l = d.layers;
                let base_sites: usize = d.parts.iter().map(|p| p.row(l).len()).sum::<usize>()
                    * if d.aliased { 2 } else { 1 };
                let cols = base_sites.div_ceil(SAMPLED_BINS).max(4);
                let first = l / 4;
                let last = l.saturating_sub(1);
                let mut sample: Vec<usize> = (0..SAMPLED_LAYERS)
                    .map(|i| {
                        first
                            + ((last - first) as f64 * i as f64 / (SAMPLED_LAYERS - 1) as f64)
                                .round() as usize
                    })
                    .collect();
                sample.dedup();
                FieldAccumulator::new(d, 1, cols, FieldKernel::Box, None, Some(sample))
            }
        }
    }

    fn new(
        d: &Domain,
        bin_layers: usize,
        bin_columns: usize,
        kernel: FieldKernel,
        sigma: Option<f64>,
        sample: Option<Vec<usize>>,
    ) -> FieldAccumulator {
        let part = &d.parts[0];
        let spacing = part.shape.spacing;
        let width = bin_columns as f64 * spacing;
        let gauss = sigma.map(|s| Gauss {
            two_var: 2.0 * s * s,
            norm: 1.0 / ((2.0 * std::f64::consts::PI).sqrt() * s),
            reach: (5.0 * s / width).ceil() as i64 + 1,
        });
        let periodic_len = match part.extent {
            Extent::Periodic { width } => Some(width as f64 * spacing),
            _ => None,
        };
        FieldAccumulator {
            bin_layers,
            width,
            inv_width: 1.0 / width,
            layers: d.layers,
            sample: sample.clone(),
            gauss,
            periodic_len,
            zbin: None,
            j0: 0,
            sums: Vec::new(),
            push: Vec::new(),
            out: StressField {
                bin_layers,
                bin_columns,
                kernel,
                sigma,
                bin_width: width,
                sampled_layers: sample,
                x: Vec::new(),
                z: Vec::new(),
                sigma_zz: Vec::new(),
                sigma_xx: Vec::new(),
                sigma_xz: Vec::new(),
                fill: Vec::new(),
            },
        }
    }

    /// Whether layer `n` is to be observed.
    pub(crate) fn wants(&self, n: usize) -> bool {
        match &self.sample {
            Some(s) => s.binary_search(&n).is_ok(),
            None => true,
        }
    }

    /// The finished field.
    pub(crate) fn finish(mut self) -> StressField {
        self.flush();
        self.out
    }

    /// Close the current row of bins and append it to the output.
    fn flush(&mut self) {
        let Some(k) = self.zbin.take() else {
            return;
        };
        let l = self.bin_layers;
        let lk = l.min(self.layers - k * l) as f64;
        let z = (k * l) as f64 + 0.5 * lk;
        let area = self.width * lk;
        let per = if self.gauss.is_some() { lk } else { area };
        for (i, s) in self.sums.iter().enumerate() {
            let j = self.j0 + i as i64;
            self.out.x.push((j as f64 + 0.5) * self.width);
            self.out.z.push(z);
            self.out.sigma_zz.push(s[0] / per);
            self.out.sigma_xx.push(s[1] / per);
            self.out.sigma_xz.push(s[2] / per);
            self.out.fill.push(s[3] / area);
        }
        self.sums.clear();
    }

    /// Make bins `jlo ..= jhi` of the current row exist.
    fn ensure(&mut self, jlo: i64, jhi: i64) {
        if self.sums.is_empty() {
            self.j0 = jlo;
            self.sums.resize((jhi - jlo + 1).max(0) as usize, [0.0; 4]);
            return;
        }
        if jlo < self.j0 {
            let extra = (self.j0 - jlo) as usize;
            self.sums.splice(0..0, std::iter::repeat_n([0.0; 4], extra));
            self.j0 = jlo;
        }
        let end = self.j0 + self.sums.len() as i64;
        if jhi >= end {
            self.sums
                .resize(self.sums.len() + (jhi - end + 1) as usize, [0.0; 4]);
        }
    }

    #[inline]
    fn wrap(&self, x: f64) -> f64 {
        match self.periodic_len {
            Some(l) => (x + 0.5 * l).rem_euclid(l) - 0.5 * l,
            None => x,
        }
    }

    #[inline]
    fn bin(&self, x: f64) -> i64 {
        (x * self.inv_width).floor() as i64
    }

    /// Add one contact's `(f_z ℓ_z, f_x ℓ_x, f_x ℓ_z)` to bin `jc` (box) or around real
    /// position `xm` (Gaussian).
    #[inline]
    fn add(&mut self, jc: i64, xm: f64, v: [f64; 3]) {
        match self.gauss {
            None => {
                let s = &mut self.sums[(jc - self.j0) as usize];
                s[0] += v[0];
                s[1] += v[1];
                s[2] += v[2];
            }
            Some(g) => {
                for j in jc - g.reach..=jc + g.reach {
                    let d = (j as f64 + 0.5) * self.width - xm;
                    if d * d > CUTOFF2 * g.two_var {
                        continue;
                    }
                    let w = g.norm * (-d * d / g.two_var).exp();
                    let s = &mut self.sums[(j - self.j0) as usize];
                    s[0] += w * v[0];
                    s[1] += w * v[1];
                    s[2] += w * v[2];
                }
            }
        }
    }

    /// A contact through which the grain at own position `xg` of part `part` pushes force `f`
    /// along branch `l` (own space); `image`: also add its mirror image (half domains).
    ///
    /// The bin is the grain's, found in the part's own coordinates: own bin `j` of a mirrored part
    /// is real bin `−1 − j`, so each half of a wedge (and each half of a shared centre grain)
    /// fills the bins on its own side of x = 0.
    #[inline]
    fn contact(&mut self, part: &Part, image: bool, xg: f64, f: Force, l: [f64; 2]) {
        let zz = f[1] * l[1];
        let xx = f[0] * l[0];
        let xz = f[0] * l[1];
        let (x, j, xz) = if part.mirrored {
            (-xg, -1 - self.bin(xg), -xz)
        } else {
            let x = self.wrap(xg);
            (x, self.bin(x), xz)
        };
        self.add(j, x, [zz, xx, xz]);
        if image {
            self.add(-1 - j, -x, [zz, xx, -xz]);
        }
    }

    /// Add covered length `[a, b]` (real coordinates) of one layer to the fill of the bins.
    fn cover(&mut self, a: f64, b: f64) {
        if b <= a {
            return;
        }
        let (ja, jb) = (self.bin(a), self.bin(b));
        let lo = ja.max(self.j0);
        let hi = jb.min(self.j0 + self.sums.len() as i64 - 1);
        for j in lo..=hi {
            let x0 = j as f64 * self.width;
            let ov = b.min(x0 + self.width) - a.max(x0);
            if ov > 0.0 {
                self.sums[(j - self.j0) as usize][3] += ov;
            }
        }
    }

    /// Real x interval `[a, b]` of own interval `[lo, hi]` of part `part`.
    fn real_interval(part: &Part, lo: f64, hi: f64) -> (f64, f64) {
        if part.mirrored {
            (-hi, -lo)
        } else {
            (lo, hi)
        }
    }

    /// Accumulate the contacts leaving layer `st.n`.
    pub(crate) fn observe<K: Kernel>(&mut self, d: &Domain, kernels: &[K; 2], st: &LayerState) {
        let n = st.n;
        let k = n / self.bin_layers;
        if self.zbin != Some(k) {
            self.flush();
            self.zbin = Some(k);
        }
        let np = d.parts.len();
        let image = d.aliased;
        let margin_bins = self.gauss.map(|g| g.reach).unwrap_or(0) + 2;
        // Bins this layer can touch, and the covered lengths.
        for p in 0..np {
            let part = &d.parts[p];
            let row = st.rows[p];
            if row.is_empty() {
                continue;
            }
            let s = part.shape.spacing;
            let reach = part.shape.drift.abs().max((part.shape.drift - s).abs()) + s;
            let x_lo = part.x_own(n, row.lo);
            let x_hi = part.x_own(n, row.hi - 1);
            let (cell_lo, cell_hi) = match part.extent {
                Extent::Periodic { .. } => {
                    let l = self.periodic_len.expect("periodic");
                    (-0.5 * l, 0.5 * l)
                }
                Extent::Box { xmin, xmax, .. } => {
                    let lo = if part.low == LowEnd::Centre {
                        0.0
                    } else {
                        xmin
                    };
                    (lo, xmax)
                }
                Extent::Wedge { .. } => {
                    let hi = if part.high == HighEnd::FreeSurface {
                        x_hi + 0.5 * s
                    } else {
                        x_hi
                    };
                    (0.0, hi)
                }
            };
            // Range of source grains whose contacts are visited.
            let (w0, w1) = st.windows[p];
            let mut a = if w0 < w1 {
                part.x_own(n, row.lo + w0 as i64)
            } else {
                f64::INFINITY
            };
            let mut b = if w0 < w1 {
                part.x_own(n, row.lo + w1 as i64 - 1)
            } else {
                f64::NEG_INFINITY
            };
            for l in st.loads.iter().filter(|l| l.part == p) {
                let x = part.x_own(n, l.site);
                a = a.min(x);
                b = b.max(x);
            }
            if K::ROW && a <= b {
                // row forces run to the low end of the row (and on to a wall)
                a = a.min(cell_lo).min(x_lo);
            }
            if a <= b {
                let (ra, rb) = if let Some(l) = self.periodic_len {
                    // periodic slabs are never mirrored; wrap unless the window wraps itself
                    let (xa, xb) = (self.wrap(a - reach), self.wrap(b + reach));
                    if b - a + 2.0 * reach >= l || xa > xb {
                        (cell_lo, cell_hi)
                    } else {
                        (xa, xb)
                    }
                } else {
                    Self::real_interval(part, a - reach, b + reach)
                };
                let (mut jlo, mut jhi) = (self.bin(ra) - margin_bins, self.bin(rb) + margin_bins);
                if image {
                    jlo = jlo.min(self.bin(-rb) - margin_bins);
                    jhi = jhi.max(self.bin(-ra) + margin_bins);
                }
                self.ensure(jlo, jhi);
            }
            let (ca, cb) = Self::real_interval(part, cell_lo, cell_hi);
            self.cover(ca, cb);
            if image {
                self.cover(-cb, -ca);
            }
        }
        // Bond contacts.
        for p in 0..np {
            let part = d.parts[p];
            let row = st.rows[p];
            let len = row.len();
            if len == 0 {
                continue;
            }
            let kern = &kernels[p.min(1)];
            let s = part.shape.spacing;
            let dx: [f64; 3] = std::array::from_fn(|b| part.shape.drift + K::OFFSETS[b] as f64 * s);
            let (w0, w1) = st.windows[p];
            let (fx, fz) = (st.fx[p], st.fz[p]);
            for i in w0..w1.min(len) {
                let own = if row.centre && i == 0 {
                    [0.0, 0.5 * st.weight]
                } else {
                    [0.0, st.weight]
                };
                let out = kern.split(i, [fx[i], fz[i]], own);
                let x = part.x_own(n, row.lo + i as i64);
                for b in 0..K::BONDS {
                    self.contact(&part, image, x, out[b], [dx[b], 1.0]);
                }
            }
            for l in st.loads.iter().filter(|l| l.part == p) {
                let li = (l.site - row.lo) as usize;
                let out = kern.split(li, [0.0, 0.0], l.force);
                let x = part.x_own(n, l.site);
                for b in 0..K::BONDS {
                    self.contact(&part, image, x, out[b], [dx[b], 1.0]);
                }
            }
        }
        if K::ROW && self.periodic_len.is_none() {
            self.row_contacts(d, kernels, st);
        }
    }

    /// Trollope's horizontal row contacts and the balancing of the rows' end grains.
    fn row_contacts<K: Kernel>(&mut self, d: &Domain, kernels: &[K; 2], st: &LayerState) {
        let n = st.n;
        let np = d.parts.len();
        let image = d.aliased;
        let mut total = [0.0f64; 2];
        for p in 0..np {
            let part = d.parts[p];
            let row = st.rows[p];
            let len = row.len();
            if len == 0 {
                continue;
            }
            let kern = &kernels[p.min(1)];
            let s = part.shape.spacing;
            let mut push = std::mem::take(&mut self.push);
            push.clear();
            push.resize(len, 0.0);
            let (w0, w1) = st.windows[p];
            for i in w0..w1.min(len) {
                let own = if row.centre && i == 0 {
                    [0.0, 0.5 * st.weight]
                } else {
                    [0.0, st.weight]
                };
                push[i] = kern.row_push(i, own);
            }
            for l in st.loads.iter().filter(|l| l.part == p) {
                let li = (l.site - row.lo) as usize;
                push[li] += kern.row_push(li, l.force);
            }
            // The contact between grains i and i − 1 carries everything pushed from i upward.
            let mut r = 0.0;
            for i in (1..len).rev() {
                r += push[i];
                if r != 0.0 {
                    let x = part.x_own(n, row.lo + i as i64);
                    self.contact(&part, image, x, [-r, 0.0], [-s, 0.0]);
                }
            }
            total[p] = r + push[0];
            self.push = push;
        }
        for p in 0..np {
            let part = d.parts[p];
            let row = st.rows[p];
            if row.is_empty() {
                continue;
            }
            let x_lo = part.x_own(n, row.lo);
            match (part.low, part.extent) {
                (LowEnd::Wall, Extent::Box { xmin, .. }) => {
                    let r = total[p];
                    if r != 0.0 {
                        let l = x_lo - xmin;
                        self.contact(&part, image, x_lo, [-r, 0.0], [-l, 0.0]);
                    }
                }
                (LowEnd::Centre, _) => {
                    let q = d.partner[p];
                    let c = 0.5 * (total[p] + total[q]);
                    let hx = c - total[p];
                    if hx != 0.0 {
                        let kern = &kernels[p.min(1)];
                        let s = part.shape.spacing;
                        let out = kern.horizontal_correction(0, hx);
                        for b in 0..K::BONDS {
                            let dx = part.shape.drift + K::OFFSETS[b] as f64 * s;
                            self.contact(&part, image, x_lo, out[b], [dx, 1.0]);
                        }
                    }
                    if !row.centre && c != 0.0 {
                        // The contact across the centreline (its own mirror image): half of it
                        // in each end grain's bin, once per part (an aliased part adds its image).
                        let y = d.parts[q].x_own(n, st.rows[q].lo);
                        let f = [-0.5 * c, 0.0];
                        self.contact(&part, image, x_lo, f, [-(x_lo + y), 0.0]);
                    }
                }
                _ => {}
            }
        }
    }
}
