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
//! half (the two halves of a shared centre grain go to the two sides). A grain within
//! `SITE_EPS` spacings of a bin edge belongs to the bin above the edge (many lattices put grains
//! exactly on edges; rounding must not decide). `σxz` is `Σ f_x ℓ_z / A`, the traction on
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
//! edge, so on a wedge no bin straddles the centreline). Its bonds span the depths
//! `kL … kL + L_k` (`L_k = L`, or fewer layers in the last bin): the reported centre is
//! `((j + ½)w, kL + L_k/2)` and the area `w·L_k`. The **Gaussian** kernel keeps the z bins but
//! spreads each grain's contacts over the x bins with weights `exp(−(x_j − x_g)²/2s²)/(√(2π) s)`
//! (`x_g` the grain, `x_j` the bin centre, `s = sigma_columns × spacing`, cut off at 5s), i.e. it
//! samples a kernel-smoothed field at the bin centres. `fill` is the fraction of the bin's area
//! covered by the grains' cells (1 inside the pile, less in bins cut by the free surface).
//!
//! # Streaming
//! Only the current row of z bins is held: the engine calls `FieldAccumulator::observe` once
//! per layer with that layer's incident forces (before they are overwritten) and the
//! accumulator recomputes each grain's bond forces with the rule's own kernel. A finished row of
//! bins is appended to the output; nothing of the lattice is kept. The hot propagation loop is
//! untouched. With box bins each bin's grains are summed first and booked once; a field run
//! costs 2-5 times a plain run (10⁴-layer poured wedge, 1.4·10⁸ grains: 0.4-0.5 s plain, 1.0 s
//! with 100 × 100 bins, 1.8 s with 100 × 3), a Gaussian kernel about 10 times. A requested
//! field is limited to [`MAX_BINS`] bins (estimated before the run).
//!
//! A **wedge** without `output.field` gets a default field of box bins ([`default_bins`]:
//! [`DEFAULT_ROWS`] rows of about square bins), written to result.json and field.csv like a
//! requested one (marked `default_bins`): every wedge gets its Coulomb verdict
//! ([`coulomb`]). When a slab does not ask for a field, the engine still records a *sampled* field (32
//! single layers spread over the lower three quarters of the pile, about 256 bins across) from
//! which the comparison fits η and μ at negligible cost; it is not written to result.json.

// The observer indexes several parallel arrays at once, like the engine.
#![allow(clippy::needless_range_loop)]

use crate::lattice::wall::Dest;
use crate::lattice::{Domain, Extent, HighEnd, LowEnd, Part, PlacedLoad, Row};
use crate::rules::{Force, Kernel};
use crate::scenario::{FieldKernel, Scenario};
use thiserror::Error;

pub mod coulomb;
mod stress_field;
pub use stress_field::StressField;

/// Largest number of bins a requested field may have (it is held in memory and written out).
pub const MAX_BINS: usize = 10_000_000;

/// Errors of the coarse-graining.
#[derive(Debug, Error)]
pub enum FieldError {
    /// The requested field would be too large to hold and write.
    #[error("output.field would have about {bins} bins (limit {limit}); use larger bin_layers / bin_columns (or, for the Gaussian kernel, a smaller sigma_columns: it spreads each grain over 10 sigma_columns / bin_columns bins)")]
    TooLarge {
        /// Estimated number of bins.
        bins: usize,
        /// The limit, [`MAX_BINS`].
        limit: usize,
    },
}

/// What a requested field costs, from the scenario alone (closed form, in `f64` so that no
/// request overflows): the check before the run ([`FieldSize::check`], by `run` and `validate`
/// alike) and the cost estimate ([`crate::limits::estimate`]) both use it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldSize {
    /// Bins of the whole field (rows of z bins × bins per row, the Gaussian kernel's reach on
    /// both sides included: it books weights up to 5σ beyond the outermost grains).
    pub bins: f64,
    /// Bins of one row (the accumulator holds one row of sums while it fills it).
    pub row_bins: f64,
    /// Gaussian kernel: weights per grain (`2·reach + 1`); 1 for the box kernel.
    pub taps: f64,
    /// Entries of the Gaussian weight table (`bin_columns × taps`); 0 for the box kernel.
    pub table: f64,
}

impl FieldSize {
    /// The size of `f` on a lattice of `layers` layers whose top and bottom rows hold
    /// `top` and `bottom` sites.
    pub fn of(f: &crate::scenario::FieldSpec, layers: usize, top: usize, bottom: usize) -> Self {
        let rows = layers.div_ceil(f.bin_layers.max(1)) as f64;
        let c = f.bin_columns.max(1);
        // rows grow linearly with depth in a wedge, so their mean width is the mean of the top
        // and bottom rows'
        let mean = (top.saturating_add(bottom) / 2 / c) as f64;
        let (taps, table) = match f.kernel {
            FieldKernel::Box => (1.0, 0.0),
            FieldKernel::Gaussian => {
                let sigma = f.sigma_columns.unwrap_or(c as f64);
                // the same reach as the accumulator's (in bins of bin_columns spacings)
                let reach = (5.0 * sigma / c as f64).ceil() + 1.0;
                let taps = 2.0 * reach + 1.0;
                (taps, taps * c as f64)
            }
        };
        let row_bins = (top.max(bottom) / c) as f64 + 6.0 + (taps - 1.0);
        FieldSize {
            bins: rows * (mean + 6.0 + (taps - 1.0)),
            row_bins,
            taps,
            table,
        }
    }

    /// Refuse a field of more than [`MAX_BINS`] bins (or a Gaussian weight table as large).
    pub fn check(&self) -> Result<(), FieldError> {
        let worst = self.bins.max(self.table);
        if worst.is_nan() || worst > MAX_BINS as f64 {
            return Err(FieldError::TooLarge {
                bins: worst as usize,
                limit: MAX_BINS,
            });
        }
        Ok(())
    }
}

/// [`FieldSize::check`] of a scenario's requested field (nothing to check without one).
pub fn check_field(sc: &crate::scenario::Valid) -> Result<(), FieldError> {
    let Some(f) = &sc.output.field else {
        return Ok(());
    };
    let d = Domain::new(sc);
    let sites = |n: usize| {
        d.parts.iter().map(|p| p.row(n).len()).sum::<usize>() * if d.aliased { 2 } else { 1 }
    };
    FieldSize::of(f, d.layers, sites(0), sites(d.layers)).check()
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
    /// Rules whose row force is part of the split sum (`Kernel::ROW_IN_SUM`): the row force each
    /// grain passed to its inner neighbour on this layer, per part (the incident forces `fx`
    /// already include the row terms).
    pub row_r: Option<[&'s [f64]; 2]>,
}

#[derive(Clone, Copy, Debug)]
struct Gauss {
    two_var: f64,
    norm: f64,
    /// Bins either side of a grain's own bin that can get weight.
    reach: i64,
}

/// How the grains of the row being observed are booked: grain `i` (local index) sits at own
/// position `x0 + i·s`.
#[derive(Clone, Copy, Debug, Default)]
struct Book {
    x0: f64,
    s: f64,
    mirrored: bool,
    image: bool,
    periodic: bool,
    /// Own x is clamped at 0 (parts that start at the centreline), so that a centre grain is
    /// booked on its own half's side whatever the rounding of its position.
    clamp: bool,
}

/// Streaming accumulator of a [`StressField`].
#[derive(Clone, Debug)]
pub struct FieldAccumulator {
    bin_layers: usize,
    bin_columns: usize,
    width: f64,
    inv_width: f64,
    /// A grain within `SITE_EPS` spacings of a bin edge belongs to the bin above the edge
    /// (lattices often put grains exactly on edges; rounding must not decide).
    edge_eps: f64,
    layers: usize,
    sample: Option<Vec<usize>>,
    gauss: Option<Gauss>,
    periodic_len: Option<f64>,
    zbin: Option<usize>,
    j0: i64,
    /// Per bin of the current row: Σ fz ℓz, Σ fx ℓx, Σ fx ℓz, covered length × layers.
    sums: Vec<[f64; 4]>,
    push: Vec<f64>,
    book: Book,
    /// Box kernel: the own bin of the grains being summed and their sum.
    run: (i64, [f64; 3]),
    /// Gaussian kernel: for grain `k` of each group of `bin_columns` (local index mod
    /// `bin_columns`), its own bin at `i < bin_columns` and its `2·reach + 1` weights.
    gbase: Vec<i64>,
    gtab: Vec<f64>,
    /// Finished bins, row-major in the order of [`StressField::COLUMNS`] (made into the field's
    /// table once, at the end: appending to an ndarray bin by bin costs more than the binning).
    bins: Vec<f64>,
    out: StressField,
}

/// `(x + l/2).rem_euclid(l) − l/2`, without the library fmod for the usual case y = x + l/2 in
/// [−l, 2l): there `fmod(y, l)` is y, or y − l exactly (Sterbenz), and a negative remainder gets
/// `+ l` as `rem_euclid` does, so the bits are the same.
#[inline]
fn wrap_periodic(x: f64, l: f64) -> f64 {
    let y = x + 0.5 * l;
    let r = if (0.0..l).contains(&y) {
        y
    } else if y >= l && y < 2.0 * l {
        y - l
    } else if y < 0.0 && y >= -l {
        y + l
    } else {
        y.rem_euclid(l)
    };
    r - 0.5 * l
}

/// `v.floor() as i64` without the library call (baseline x86-64 has no rounding instruction);
/// the same for every finite `v` of magnitude below 2⁶³.
#[inline]
fn floor_index(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t - 1
    } else {
        t
    }
}

/// The Gaussian kernel is cut off at 5 standard deviations: (5σ)² = 12.5 · 2σ².
const CUTOFF2: f64 = 12.5;

/// Layers (at most) and bins of the internal sample used when no field is requested.
const SAMPLED_LAYERS: usize = 32;
const SAMPLED_BINS: usize = 256;

/// Rows of bins of a wedge's default field (fewer for piles under `DEFAULT_ROWS ×
/// MIN_DEFAULT_BIN_LAYERS` layers).
pub const DEFAULT_ROWS: usize = 20;

/// Smallest number of layers of a default bin: smaller bins show grain-scale fluctuations of the
/// mobilised angle (FPA at repose φ = 20°, 400 layers: bins of 5, 10, 20, 40 layers mobilise
/// up to φ + 1.8°, + 0.47°, + 0.03°, − 0.01°).
pub const MIN_DEFAULT_BIN_LAYERS: usize = 20;

/// The default bins of a wedge without `output.field`: `max(⌈layers / DEFAULT_ROWS⌉,
/// MIN_DEFAULT_BIN_LAYERS)` layers (at most `layers`) by the nearest whole number of grain
/// spacings (at least one) to the same length, so that the bins are about square and the pile is
/// [`DEFAULT_ROWS`] bins deep (at most `2χ·DEFAULT_ROWS` bins across its base) whatever its
/// size, fewer for piles under 400 layers.
pub fn default_bins(layers: usize, spacing: f64) -> (usize, usize) {
    let bin_layers = layers
        .div_ceil(DEFAULT_ROWS)
        .max(MIN_DEFAULT_BIN_LAYERS)
        .min(layers)
        .max(1);
    let cols = (bin_layers as f64 / spacing).round();
    let bin_columns = if cols.is_finite() && cols >= 1.0 {
        cols as usize
    } else {
        1
    };
    (bin_layers, bin_columns)
}

impl FieldAccumulator {
    /// The accumulator a scenario asks for, or the internal sample (see the module docs).
    pub(crate) fn for_scenario(sc: &Scenario, d: &Domain) -> Result<FieldAccumulator, FieldError> {
        let spacing = d.parts[0].shape.spacing;
        let sites = |n: usize| {
            d.parts.iter().map(|p| p.row(n).len()).sum::<usize>() * if d.aliased { 2 } else { 1 }
        };
        let widest = |_: &Domain| sites(0).max(sites(d.layers));
        // wedges and silos (slabs with silo keys) get a default field: their Coulomb verdict
        let wedge = match &sc.lattice {
            crate::scenario::LatticeSpec::Wedge { .. } => true,
            crate::scenario::LatticeSpec::Slab { silo, .. } => !silo.is_plain(),
        };
        let silo_width = match &sc.lattice {
            crate::scenario::LatticeSpec::Slab { width, silo, .. } if !silo.is_plain() => {
                Some(*width)
            }
            _ => None,
        };
        Ok(match &sc.output.field {
            None if wedge => {
                let (bin_layers, bin_columns) = match silo_width {
                    // a silo: 8 bins across, about square
                    Some(w) => {
                        let cols = (w / 8).max(1);
                        let rows = ((cols as f64 * spacing).round() as usize).clamp(1, d.layers);
                        (rows, cols)
                    }
                    None => default_bins(d.layers, spacing),
                };
                let mut acc =
                    FieldAccumulator::new(d, bin_layers, bin_columns, FieldKernel::Box, None, None);
                acc.out.default_bins = true;
                acc
            }
            Some(f) => {
                let size = FieldSize::of(f, d.layers, sites(0), sites(d.layers));
                size.check()?;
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
                let cols = widest(d).div_ceil(SAMPLED_BINS).max(4);
                let first = l / 4;
                let last = l.saturating_sub(1);
                // at most one layer in 64 (at least 4): the sample costs a few grain updates per
                // grain it visits, so it stays a few per cent of the run
                let count = SAMPLED_LAYERS.min(l.div_ceil(64)).max(4);
                let mut sample: Vec<usize> = (0..count)
                    .map(|i| {
                        first
                            + ((last - first) as f64 * i as f64 / (count - 1) as f64).round()
                                as usize
                    })
                    .collect();
                sample.dedup();
                FieldAccumulator::new(d, 1, cols, FieldKernel::Box, None, Some(sample))
            }
        })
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
            bin_columns,
            width,
            inv_width: 1.0 / width,
            edge_eps: crate::lattice::SITE_EPS / bin_columns as f64,
            layers: d.layers,
            sample: sample.clone(),
            gauss,
            periodic_len,
            zbin: None,
            j0: 0,
            sums: Vec::new(),
            push: Vec::new(),
            book: Book::default(),
            run: (i64::MIN, [0.0; 3]),
            gbase: Vec::new(),
            gtab: Vec::new(),
            bins: Vec::new(),
            out: StressField::empty(bin_layers, bin_columns, kernel, sigma, width, sample),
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
        self.out.set_bins(std::mem::take(&mut self.bins));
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
            self.bins.extend_from_slice(&[
                (j as f64 + 0.5) * self.width,
                z,
                s[0] / per,
                s[1] / per,
                s[2] / per,
                s[3] / area,
                coulomb::mobilised_deg(s[1] / per, s[0] / per, s[2] / per),
            ]);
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
            Some(l) => wrap_periodic(x, l),
            None => x,
        }
    }

    #[inline]
    fn bin(&self, x: f64) -> i64 {
        floor_index(x * self.inv_width + self.edge_eps)
    }

    /// Add own-space sums `v = (Σ f_z ℓ_z, Σ f_x ℓ_x, Σ f_x ℓ_z)` to own bin `j` of the row's
    /// part (own bin `j` of a mirrored part is real bin `−1 − j`), and its mirror image.
    #[inline]
    fn put(&mut self, j: i64, v: [f64; 3]) {
        let (j, xz) = if self.book.mirrored {
            (-1 - j, -v[2])
        } else {
            (j, v[2])
        };
        let s = &mut self.sums[(j - self.j0) as usize];
        s[0] += v[0];
        s[1] += v[1];
        s[2] += xz;
        if self.book.image {
            let s = &mut self.sums[(-1 - j - self.j0) as usize];
            s[0] += v[0];
            s[1] += v[1];
            s[2] -= xz;
        }
    }

    /// Start booking the grains of a row whose local grain 0 sits at own position `x0`.
    fn begin_row(&mut self, part: &Part, x0: f64, image: bool) {
        let s = part.shape.spacing;
        self.book = Book {
            x0,
            s,
            mirrored: part.mirrored,
            image,
            periodic: self.periodic_len.is_some(),
            clamp: part.low == LowEnd::Centre,
        };
        self.run = (i64::MIN, [0.0; 3]);
        if let (Some(g), false) = (self.gauss, self.book.periodic) {
            // Grain i = q·C + k sits at x0 + k·s + q·w: its own bin and weights are those of
            // grain k shifted by q bins, so one table of C grains serves the whole row.
            let c = self.bin_columns;
            let taps = (2 * g.reach + 1) as usize;
            self.gbase.clear();
            self.gtab.clear();
            for k in 0..c {
                let x = self.own_x(k);
                let jb = self.bin(x);
                self.gbase.push(jb);
                for m in -g.reach..=g.reach {
                    let d = (jb + m) as f64 * self.width + 0.5 * self.width - x;
                    let w = if d * d > CUTOFF2 * g.two_var {
                        0.0
                    } else {
                        g.norm * (-d * d / g.two_var).exp()
                    };
                    self.gtab.push(w);
                }
            }
            debug_assert_eq!(self.gtab.len(), c * taps);
        }
    }

    #[inline]
    fn own_x(&self, i: usize) -> f64 {
        let x = self.book.x0 + i as f64 * self.book.s;
        if self.book.clamp {
            x.max(0.0)
        } else {
            x
        }
    }

    /// Book the own-space contact sums `v` of the row's grain `i`.
    #[inline]
    fn grain(&mut self, i: usize, v: [f64; 3]) {
        match self.gauss {
            None => {
                let x = self.own_x(i);
                let j = self.bin(if self.book.periodic { self.wrap(x) } else { x });
                if j == self.run.0 {
                    let r = &mut self.run.1;
                    r[0] += v[0];
                    r[1] += v[1];
                    r[2] += v[2];
                } else {
                    self.end_run();
                    self.run = (j, v);
                }
            }
            Some(g) if self.book.periodic => {
                let x = self.wrap(self.own_x(i));
                let jc = self.bin(x);
                for j in jc - g.reach..=jc + g.reach {
                    let d = (j as f64 + 0.5) * self.width - x;
                    if d * d > CUTOFF2 * g.two_var {
                        continue;
                    }
                    let w = g.norm * (-d * d / g.two_var).exp();
                    self.put(j, [w * v[0], w * v[1], w * v[2]]);
                }
            }
            Some(g) => {
                let c = self.bin_columns;
                let (q, k) = (i / c, i % c);
                let taps = (2 * g.reach + 1) as usize;
                let base = self.gbase[k] + q as i64 - g.reach;
                for m in 0..taps {
                    let w = self.gtab[k * taps + m];
                    if w != 0.0 {
                        self.put(base + m as i64, [w * v[0], w * v[1], w * v[2]]);
                    }
                }
            }
        }
    }

    /// Book the pending run of grains (box kernel).
    #[inline]
    fn end_run(&mut self) {
        if self.run.0 != i64::MIN {
            let (j, v) = self.run;
            self.put(j, v);
            self.run.0 = i64::MIN;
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

    /// Accumulate the contacts of the grains of layer `st.n`.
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
            // a core's or a mantle's share of the layer (the two regions cover it once)
            if let Some((a, b)) = part.band_cover(n).filter(|(a, b)| a < b) {
                let (ca, cb) = Self::real_interval(part, a, b);
                self.ensure(self.bin(ca), self.bin(cb));
                self.cover(ca, cb);
            }
            if row.is_empty() {
                continue;
            }
            let s = part.shape.spacing;
            let x_lo = part.x_own(n, row.lo);
            let x_hi = part.x_own(n, row.hi - 1);
            let (cell_lo, cell_hi) = match part.extent {
                Extent::Periodic { .. } => {
                    let l = self.periodic_len.expect("periodic");
                    (-0.5 * l, 0.5 * l)
                }
                Extent::Box {
                    xmin, xmax, cap, ..
                } => {
                    let lo = if part.low == LowEnd::Centre {
                        0.0
                    } else {
                        xmin
                    };
                    match cap {
                        // a heap's rows end half a spacing beyond their outermost grains
                        Some(_) if part.low == LowEnd::Centre => (lo, xmax.min(x_hi + 0.5 * s)),
                        Some(_) => (lo.max(x_lo - 0.5 * s), xmax.min(x_hi + 0.5 * s)),
                        None => (lo, xmax),
                    }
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
            // Range of grains whose contacts are booked.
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
                // row forces run to the low end of the row
                a = a.min(x_lo);
            }
            if a <= b {
                let (ra, rb) = if let Some(l) = self.periodic_len {
                    // periodic slabs are never mirrored; wrap unless the window wraps itself
                    let (xa, xb) = (self.wrap(a - s), self.wrap(b + s));
                    if b - a + 2.0 * s >= l || xa > xb {
                        (cell_lo, cell_hi)
                    } else {
                        (xa, xb)
                    }
                } else {
                    Self::real_interval(part, a - s, b + s)
                };
                let (mut jlo, mut jhi) = (self.bin(ra) - margin_bins, self.bin(rb) + margin_bins);
                if image {
                    jlo = jlo.min(self.bin(-rb) - margin_bins);
                    jhi = jhi.max(self.bin(-ra) + margin_bins);
                }
                self.ensure(jlo, jhi);
            }
            let (ca, cb) = Self::real_interval(part, cell_lo, cell_hi);
            if part.band.is_none() {
                self.cover(ca, cb);
            }
            if image {
                self.cover(-cb, -ca);
            }
        }
        // Bond contacts, booked at their upper grain.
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
            self.begin_row(&part, part.x_own(n, row.lo), image);
            let sum = |out: [Force; 3]| {
                let mut v = [0.0; 3];
                for b in 0..K::BONDS {
                    v[0] += out[b][1];
                    v[1] += out[b][0] * dx[b];
                    v[2] += out[b][0];
                }
                v
            };
            // Frictional walls: a wall grain's crossing bond is a wall contact at the friction
            // angle (crate::lattice::wall), booked with its branch to the wall, ℓ = (d_w, 0)
            let friction = d.wall_tan.is_some();
            let rn = part.row(n + 1);
            let (xmin, xmax) = match part.extent {
                Extent::Box { xmin, xmax, .. } => (xmin, xmax),
                _ => (0.0, 0.0),
            };
            let grain_v = |ii: usize, mut out: [Force; 3]| -> [f64; 3] {
                if !friction || (ii >= 2 && ii + 2 < len) {
                    return sum(out);
                }
                let a = row.lo + ii as i64;
                let dest = crate::lattice::wall::resolve_grain(
                    d,
                    p,
                    n + 1,
                    rn,
                    a,
                    &K::OFFSETS[..K::BONDS],
                    &dx[..K::BONDS],
                    &mut out,
                );
                let x = part.x_own(n, a);
                let mut v = [0.0; 3];
                for b in 0..K::BONDS {
                    match dest[b] {
                        Dest::Bond => {
                            v[0] += out[b][1];
                            v[1] += out[b][0] * dx[b];
                            v[2] += out[b][0];
                        }
                        Dest::HighWall => v[1] += out[b][0] * (xmax - x),
                        Dest::LowWall => v[1] += out[b][0] * (xmin - x),
                    }
                }
                v
            };
            let w1 = w1.min(len);
            let own = [0.0, st.weight];
            let mut i = w0;
            if row.centre && i == 0 && i < w1 {
                self.grain(
                    0,
                    grain_v(0, kern.split(0, [fx[0], fz[0]], [0.0, 0.5 * st.weight])),
                );
                i = 1;
            }
            if self.gauss.is_none() && !self.book.periodic {
                // Box bins: sum the grains of each bin, then book the bin once.
                let (x0, inv_s) = (self.book.x0, 1.0 / s);
                while i < w1 {
                    let j = self.bin(self.own_x(i));
                    let edge = ((j + 1) as f64 - self.edge_eps) * self.width;
                    let end = (((edge - x0) * inv_s).ceil().max(0.0) as usize).clamp(i + 1, w1);
                    let mut v = [0.0; 3];
                    for ii in i..end {
                        let g = grain_v(ii, kern.split(ii, [fx[ii], fz[ii]], own));
                        v[0] += g[0];
                        v[1] += g[1];
                        v[2] += g[2];
                    }
                    self.grain(i, v);
                    i = end;
                }
            } else {
                for i in i..w1 {
                    self.grain(i, grain_v(i, kern.split(i, [fx[i], fz[i]], own)));
                }
            }
            // loads through the contacts (every load of a ROW_IN_SUM rule) are in the incident
            // force already, as in the engine
            for l in st
                .loads
                .iter()
                .filter(|l| l.part == p && !(l.contacts || K::ROW_IN_SUM))
            {
                let li = (l.site - row.lo) as usize;
                self.grain(li, grain_v(li, kern.split(li, [0.0, 0.0], l.force)));
            }
            self.end_run();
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
            if let Some(rr) = st.row_r {
                // ROW_IN_SUM: the engine's row sweep gave each grain's row force; the contact
                // from grain i to grain i − 1 carries rr[i]
                let rr = &rr[p][..len.min(rr[p].len())];
                self.begin_row(&part, part.x_own(n, row.lo), image);
                for i in (1..rr.len()).rev() {
                    if rr[i] != 0.0 {
                        self.grain(i, [0.0, rr[i] * s, 0.0]);
                    }
                }
                self.end_run();
                total[p] = rr.first().copied().unwrap_or(0.0);
                continue;
            }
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
            for l in st.loads.iter().filter(|l| l.part == p && !l.contacts) {
                let li = (l.site - row.lo) as usize;
                push[li] += kern.row_push(li, l.force);
            }
            // The contact from grain i to grain i − 1 carries everything pushed from i upward:
            // f = (−r, 0), ℓ = (−s, 0), so it adds r·s to Σ f_x ℓ_x only.
            self.begin_row(&part, part.x_own(n, row.lo), image);
            let mut r = 0.0;
            for i in (1..len).rev() {
                r += push[i];
                if r != 0.0 {
                    self.grain(i, [0.0, r * s, 0.0]);
                }
            }
            self.end_run();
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
            self.begin_row(&part, x_lo, image);
            match (part.low, part.extent) {
                (LowEnd::Wall, Extent::Box { xmin, .. }) => {
                    // the end grain pushes the wall with its row force, branch to the wall
                    let r = total[p];
                    if r != 0.0 {
                        self.grain(0, [0.0, r * (x_lo - xmin), 0.0]);
                    }
                }
                (LowEnd::Centre, _) => {
                    let q = d.partner[p];
                    let c = 0.5 * (total[p] + total[q]);
                    let hx = c - total[p];
                    let mut v = [0.0; 3];
                    if hx != 0.0 {
                        let kern = &kernels[p.min(1)];
                        let s = part.shape.spacing;
                        let out = kern.horizontal_correction(0, hx);
                        for b in 0..K::BONDS {
                            let dx = part.shape.drift + K::OFFSETS[b] as f64 * s;
                            v[0] += out[b][1];
                            v[1] += out[b][0] * dx;
                            v[2] += out[b][0];
                        }
                    }
                    if !row.centre && c != 0.0 {
                        // The contact across the centreline (its own mirror image): half of it
                        // in each end grain's bin, once per part (an aliased part adds its image).
                        let y = d.parts[q].x_own(n, st.rows[q].lo);
                        v[1] += 0.5 * c * (x_lo + y);
                    }
                    if v != [0.0; 3] {
                        self.grain(0, v);
                    }
                }
                _ => {}
            }
            self.end_run();
        }
    }
}

#[cfg(test)]
mod wrap_tests {
    use super::{floor_index, wrap_periodic};

    /// The branchy wrap and floor give the bits of `rem_euclid` and `floor`.
    #[test]
    fn wrap_and_floor_match_the_library() {
        let l = 4096.0 * 0.7002075382097097;
        let lib = |x: f64| (x + 0.5 * l).rem_euclid(l) - 0.5 * l;
        let mut x = -2.5 * l;
        let mut k = 0u64;
        let mut n = 0;
        while x < 2.5 * l {
            assert_eq!(wrap_periodic(x, l).to_bits(), lib(x).to_bits(), "x = {x}");
            let v = x * 0.013;
            assert_eq!(floor_index(v), v.floor() as i64, "v = {v}");
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            x += 0.37 + (k >> 40) as f64 * 1e-7;
            n += 1;
        }
        assert!(n > 10000);
        // next to the wrap points, and exact multiples
        for c in [-1.5 * l, -0.5 * l, 0.5 * l, 1.5 * l, 0.0, -0.0, 2.0 * l] {
            for e in -3i64..=3 {
                let z = f64::from_bits(c.to_bits().wrapping_add(e as u64));
                assert_eq!(wrap_periodic(z, l).to_bits(), lib(z).to_bits(), "z = {z}");
                assert_eq!(floor_index(z), z.floor() as i64, "z = {z}");
            }
        }
    }
}
