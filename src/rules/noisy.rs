//! Noisy rules: a rule parameter drawn independently for every grain.
//!
//! Each noisy kernel holds prepared samplers and, for the grains of the current row, the rule
//! instances built from the values drawn in [`Kernel::begin_layer`]. Draws happen once per grain
//! and layer, in grain order, from the realisation's generator, so a realisation is a pure function
//! of `(seed, index)`.
//!
//! **What a random angle means.** The lattice is built from the nominal (mean) angles, so every
//! bond still joins the same two grains. A grain's drawn angle is the direction of its *contact*:
//! the force it pushes onto a lower neighbour points along the drawn direction (−sin θL, cos θL) or
//! (sin θR, cos θR), and the decomposition of the grain's incident force along those directions keeps
//! that grain in exact force balance. The receiving grain takes the force as it comes (as part of its
//! incident vector). Trollope's rule separates its incident contact forces by the lattice diagonals,
//! so only its share `k` may be random.

// Per-grain loops index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use super::{Block, Force, Kernel, Trollope, TwoNeighbour, BLOCK_CAP};
use crate::noise::{FractionSampler, Sampler};
use crate::rng::BlockRng;

fn ensure(v: &mut Vec<f64>, n: usize) {
    if v.len() < n {
        v.resize(n, 0.0);
    }
}

/// Two-neighbour rule with per-grain random bond angles (degrees from the vertical).
#[derive(Clone, Debug)]
pub struct NoisyTwoNeighbour {
    left: Sampler,
    right: Sampler,
    /// One angle per grain for both bonds (the symmetric rule).
    tied: bool,
    /// Own space is the mirror image (swap the roles of the two angles).
    mirrored: bool,
    tl: Vec<f64>,
    tr: Vec<f64>,
    coef: Vec<TwoNeighbour>,
}

impl NoisyTwoNeighbour {
    /// A rule drawing `θL` from `left` and `θR` from `right` (degrees). `tied`: one angle per grain
    /// drawn from `left`, used for both bonds. `mirrored`: the part runs in mirrored coordinates and
    /// applies the mirror image of the real rule.
    pub fn new(left: Sampler, right: Sampler, tied: bool, mirrored: bool) -> Self {
        NoisyTwoNeighbour {
            left,
            right,
            tied,
            mirrored,
            tl: Vec::new(),
            tr: Vec::new(),
            coef: Vec::new(),
        }
    }
}

impl Kernel for NoisyTwoNeighbour {
    const BONDS: usize = 2;
    const OFFSETS: [i64; 3] = [-1, 0, 0];

    fn begin_layer(&mut self, rng: &mut BlockRng, w0: usize, w1: usize) {
        ensure(&mut self.tl, w1);
        ensure(&mut self.tr, w1);
        if self.coef.len() < w1 {
            self.coef.resize(w1, TwoNeighbour::new(0.5, 0.5));
        }
        self.left.fill(rng, &mut self.tl[w0..w1]);
        if self.tied {
            let (a, b) = (&self.tl[w0..w1], &mut self.tr[w0..w1]);
            b.copy_from_slice(a);
        } else {
            self.right.fill(rng, &mut self.tr[w0..w1]);
        }
        for i in w0..w1 {
            let (l, r) = (self.tl[i].to_radians(), self.tr[i].to_radians());
            self.coef[i] = if self.mirrored {
                TwoNeighbour::new(r, l)
            } else {
                TwoNeighbour::new(l, r)
            };
        }
    }

    #[inline(always)]
    fn split(&self, i: usize, inc: Force, own: Force) -> [Force; 3] {
        self.coef[i].split(0, inc, own)
    }
}

/// Three-neighbour rule with per-grain random angle and/or vertical share `α`.
///
/// Each grain applies [`ThreeNeighbour::new`](super::ThreeNeighbour::new)`(θ, α)` with its own draws; the coefficients are
/// kept struct-of-arrays, and with a fixed angle only `1/(cos θ + α)` is computed per grain (the
/// same expression, so the same bits, as building the rule).
#[derive(Clone, Debug)]
pub struct NoisyThreeNeighbour {
    theta: Sampler,
    alpha: Sampler,
    t: Vec<f64>,
    a: Vec<f64>,
    /// Per grain (random angle only): `1/(cos θ + α)` (with a fixed angle it is computed where
    /// it is used).
    inv_sum: Vec<f64>,
    /// Per grain (random angle only): `sin θ`, `cos θ`, `1/sin θ`.
    sin: Vec<f64>,
    cos: Vec<f64>,
    inv_sin: Vec<f64>,
    /// Fixed angle: `(sin θ, cos θ, 1/sin θ)`.
    fixed: Option<(f64, f64, f64)>,
}

impl NoisyThreeNeighbour {
    /// A rule drawing `θ` (degrees) and `α` per grain.
    pub fn new(theta: Sampler, alpha: Sampler) -> Self {
        let fixed = theta.fixed_value().map(|t| {
            let t = t.to_radians();
            (t.sin(), t.cos(), 1.0 / t.sin())
        });
        NoisyThreeNeighbour {
            theta,
            alpha,
            t: Vec::new(),
            a: Vec::new(),
            inv_sum: Vec::new(),
            sin: Vec::new(),
            cos: Vec::new(),
            inv_sin: Vec::new(),
            fixed,
        }
    }

    /// `(sin θ, cos θ, 1/sin θ)` of grain `i`.
    #[inline(always)]
    fn trig(&self, i: usize) -> (f64, f64, f64) {
        match self.fixed {
            Some(f) => f,
            None => (self.sin[i], self.cos[i], self.inv_sin[i]),
        }
    }
}

/// One grain of the three-neighbour rule with incident-plus-own force `g`, in the arithmetic of
/// [`ThreeNeighbour::split`](super::ThreeNeighbour) and `contact_forces`: the bond forces
/// `(lx, lz, down, rx, rz)` (the right diagonal takes the remainder) and the contacts
/// `(f1, down, f3)`.
#[inline(always)]
fn three_grain(
    g: Force,
    inv_sum: f64,
    inv_sin: f64,
    sin: f64,
    cos: f64,
    a: f64,
) -> ([f64; 5], [f64; 3]) {
    let sum = g[1] * inv_sum;
    let diff = g[0] * inv_sin;
    let f1 = 0.5 * (sum - diff);
    let (lx, lz) = (-f1 * sin, f1 * cos);
    let down = a * sum;
    (
        [lx, lz, down, g[0] - lx, (g[1] - down) - lz],
        [f1, down, 0.5 * (sum + diff)],
    )
}

impl NoisyThreeNeighbour {
    /// The block kernels: bond forces struct-of-arrays, and with `CHECK` the contacts folded
    /// into `out.checks` (see [`Kernel::split_block_checked`]).
    #[inline(always)]
    fn blocks<const CHECK: bool, const COUNT: bool>(
        &self,
        i0: usize,
        fx: &[f64],
        fz: &[f64],
        own: Force,
        out: &mut Block,
        from: usize,
    ) {
        let n = fx.len().min(BLOCK_CAP);
        let (fx, fz, a) = (&fx[..n], &fz[..n], &self.a[i0..i0 + n]);
        let Block { x, z, checks, .. } = out;
        let ([x0, _, x2], [z0, z1, z2]) = (x, z);
        let mut put = |j: usize, (o, c): ([f64; 5], [f64; 3])| {
            x0[j] = o[0];
            z0[j] = o[1];
            z1[j] = o[2];
            x2[j] = o[3];
            z2[j] = o[4];
            if CHECK {
                checks.fold::<COUNT>(j, &c, j >= from);
            }
        };
        match self.fixed {
            Some((sin, cos, inv_sin)) => {
                for j in 0..n {
                    let g = [fx[j] + own[0], fz[j] + own[1]];
                    // 1/(cos θ + α) here: the division overlaps the rest of the arithmetic
                    let inv_sum = 1.0 / (cos + a[j]);
                    put(j, three_grain(g, inv_sum, inv_sin, sin, cos, a[j]));
                }
            }
            None => {
                let (sin, cos) = (&self.sin[i0..i0 + n], &self.cos[i0..i0 + n]);
                let (inv_sin, inv_sum) = (&self.inv_sin[i0..i0 + n], &self.inv_sum[i0..i0 + n]);
                for j in 0..n {
                    let g = [fx[j] + own[0], fz[j] + own[1]];
                    put(
                        j,
                        three_grain(g, inv_sum[j], inv_sin[j], sin[j], cos[j], a[j]),
                    );
                }
            }
        }
    }
}

impl Kernel for NoisyThreeNeighbour {
    const BONDS: usize = 3;
    const OFFSETS: [i64; 3] = [-1, 0, 1];
    const X_BONDS: [bool; 3] = [true, false, true];
    const CONTACT_BLOCK: bool = true;

    #[inline(always)]
    fn begin_layer(&mut self, rng: &mut BlockRng, w0: usize, w1: usize) {
        ensure(&mut self.a, w1);
        if self.fixed.is_none() {
            for v in [
                &mut self.t,
                &mut self.inv_sum,
                &mut self.sin,
                &mut self.cos,
                &mut self.inv_sin,
            ] {
                ensure(v, w1);
            }
        }
        if self.fixed.is_none() {
            self.theta.fill(rng, &mut self.t[w0..w1]); // a fixed angle draws nothing
        }
        self.alpha.fill(rng, &mut self.a[w0..w1]);
        if self.fixed.is_some() {
            // 1/(cos θ + α) is computed where it is used (magnitudes), overlapping the division
            // with the rest of the bulk's arithmetic
        } else {
            // the coefficients of ThreeNeighbour::new(θ, α), grain by grain
            for i in w0..w1 {
                let (sin, cos) = self.t[i].to_radians().sin_cos();
                self.sin[i] = sin;
                self.cos[i] = cos;
                self.inv_sin[i] = 1.0 / sin;
                self.inv_sum[i] = 1.0 / (cos + self.a[i]);
            }
        }
    }

    #[inline(always)]
    fn split(&self, i: usize, inc: Force, own: Force) -> [Force; 3] {
        // ThreeNeighbour::split with this grain's coefficients: the right diagonal takes the
        // remainder of the grain's balance
        let (sin, cos, inv_sin) = self.trig(i);
        let fx = inc[0] + own[0];
        let fz = inc[1] + own[1];
        let inv_sum = match self.fixed {
            Some(_) => 1.0 / (cos + self.a[i]),
            None => self.inv_sum[i],
        };
        let sum = fz * inv_sum;
        let diff = fx * inv_sin;
        let f1 = 0.5 * (sum - diff);
        let l = [-f1 * sin, f1 * cos];
        let down = self.a[i] * sum;
        [l, [0.0, down], [fx - l[0], (fz - down) - l[1]]]
    }

    #[inline(always)]
    fn contact_forces(&self, i: usize, inc: Force, own: Force) -> [f64; 3] {
        let (_, cos, inv_sin) = self.trig(i);
        let inv_sum = match self.fixed {
            Some(_) => 1.0 / (cos + self.a[i]),
            None => self.inv_sum[i],
        };
        let sum = (inc[1] + own[1]) * inv_sum;
        let diff = (inc[0] + own[0]) * inv_sin;
        [0.5 * (sum - diff), self.a[i] * sum, 0.5 * (sum + diff)]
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
        let n = fx.len().min(BLOCK_CAP);
        let (fx, fz, a) = (&fx[..n], &fz[..n], &self.a[i0..i0 + n]);
        let [m0, m1, m2] = out;
        match self.fixed {
            Some((_, cos, inv_sin)) => {
                for j in 0..n {
                    let sum = (fz[j] + own[1]) * (1.0 / (cos + a[j]));
                    let diff = (fx[j] + own[0]) * inv_sin;
                    m0[j] = 0.5 * (sum - diff);
                    m1[j] = a[j] * sum;
                    m2[j] = 0.5 * (sum + diff);
                }
            }
            None => {
                let (inv_sin, inv_sum) = (&self.inv_sin[i0..i0 + n], &self.inv_sum[i0..i0 + n]);
                for j in 0..n {
                    let sum = (fz[j] + own[1]) * inv_sum[j];
                    let diff = (fx[j] + own[0]) * inv_sin[j];
                    m0[j] = 0.5 * (sum - diff);
                    m1[j] = a[j] * sum;
                    m2[j] = 0.5 * (sum + diff);
                }
            }
        }
    }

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
        self.blocks::<true, COUNT>(i0, fx, fz, own, out, from)
    }

    #[inline(always)]
    fn split_block(&self, i0: usize, fx: &[f64], fz: &[f64], own: Force, out: &mut Block) {
        self.blocks::<false, false>(i0, fx, fz, own, out, 0)
    }
}

/// [`NoisyThreeNeighbour`] with a fixed angle (only `α` random): the down-left bond's direction
/// `(−sin θ, cos θ)` is then fixed, so it is an [`Kernel::ALONG`] bond and the bulk stores one
/// magnitude for it. The same draws and the same bits as `NoisyThreeNeighbour`.
#[derive(Clone, Debug)]
pub struct NoisyAlphaThreeNeighbour {
    inner: NoisyThreeNeighbour,
    sin: f64,
    cos: f64,
    inv_sin: f64,
}

impl NoisyAlphaThreeNeighbour {
    /// As `NoisyThreeNeighbour`'s block kernels, storing the down-left bond's magnitude `f1`.
    #[inline(always)]
    fn blocks<const CHECK: bool, const COUNT: bool>(
        &self,
        i0: usize,
        fx: &[f64],
        fz: &[f64],
        own: Force,
        out: &mut Block,
        from: usize,
    ) {
        let n = fx.len().min(BLOCK_CAP);
        let (fx, fz, a) = (&fx[..n], &fz[..n], &self.inner.a[i0..i0 + n]);
        let (sin, cos, inv_sin) = (self.sin, self.cos, self.inv_sin);
        let Block { x, z, checks, .. } = out;
        let ([_, _, x2], [z0, z1, z2]) = (x, z);
        for j in 0..n {
            let g = [fx[j] + own[0], fz[j] + own[1]];
            // 1/(cos θ + α) here: the division overlaps the rest of the arithmetic
            let (o, c) = three_grain(g, 1.0 / (cos + a[j]), inv_sin, sin, cos, a[j]);
            z0[j] = c[0];
            z1[j] = o[2];
            x2[j] = o[3];
            z2[j] = o[4];
            if CHECK {
                checks.fold::<COUNT>(j, &c, j >= from);
            }
        }
    }

    /// A rule with a fixed angle (the sampler `theta` must be a fixed value, degrees) drawing `α`
    /// per grain; `None` if the angle is random.
    pub fn new(theta: Sampler, alpha: Sampler) -> Option<Self> {
        let inner = NoisyThreeNeighbour::new(theta, alpha);
        let (sin, cos, inv_sin) = inner.fixed?;
        Some(NoisyAlphaThreeNeighbour {
            inner,
            sin,
            cos,
            inv_sin,
        })
    }
}

impl Kernel for NoisyAlphaThreeNeighbour {
    const BONDS: usize = 3;
    const OFFSETS: [i64; 3] = [-1, 0, 1];
    const X_BONDS: [bool; 3] = [true, false, true];
    const CONTACT_BLOCK: bool = true;
    // l = f1 · (−sin θ, cos θ): −f1·sin θ is f1·(−sin θ) exactly
    const ALONG: [bool; 3] = [true, false, false];

    #[inline(always)]
    fn begin_layer(&mut self, rng: &mut BlockRng, w0: usize, w1: usize) {
        self.inner.begin_layer(rng, w0, w1);
    }

    #[inline(always)]
    fn split(&self, i: usize, inc: Force, own: Force) -> [Force; 3] {
        self.inner.split(i, inc, own)
    }

    #[inline(always)]
    fn contact_forces(&self, i: usize, inc: Force, own: Force) -> [f64; 3] {
        self.inner.contact_forces(i, inc, own)
    }

    #[inline(always)]
    fn along(&self, i: usize, inc: Force, own: Force) -> [f64; 3] {
        let sum = (inc[1] + own[1]) * (1.0 / (self.cos + self.inner.a[i]));
        let diff = (inc[0] + own[0]) * self.inv_sin;
        [0.5 * (sum - diff), 0.0, 0.0]
    }

    #[inline(always)]
    fn directions(&self) -> [Force; 3] {
        [[-self.sin, self.cos], [0.0; 2], [0.0; 2]]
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
        self.inner.contact_block(i0, fx, fz, own, out)
    }

    #[inline(always)]
    fn split_block(&self, i0: usize, fx: &[f64], fz: &[f64], own: Force, out: &mut Block) {
        self.blocks::<false, false>(i0, fx, fz, own, out, 0)
    }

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
        self.blocks::<true, COUNT>(i0, fx, fz, own, out, from)
    }
}

/// Trollope's rule with a per-grain random share `k` (fixed angle).
#[derive(Clone, Debug)]
pub struct NoisyTrollope {
    theta: f64,
    k: Sampler,
    ks: Vec<f64>,
    coef: Vec<Trollope>,
}

impl NoisyTrollope {
    /// A rule with angle `theta` (radians) drawing `k` per grain.
    pub fn new(theta: f64, k: Sampler) -> Self {
        NoisyTrollope {
            theta,
            k,
            ks: Vec::new(),
            coef: Vec::new(),
        }
    }
}

impl Kernel for NoisyTrollope {
    const BONDS: usize = 2;
    const OFFSETS: [i64; 3] = [-1, 0, 0];
    const ROW: bool = true;

    fn begin_layer(&mut self, rng: &mut BlockRng, w0: usize, w1: usize) {
        ensure(&mut self.ks, w1);
        if self.coef.len() < w1 {
            self.coef.resize(w1, Trollope::new(self.theta, 1.0));
        }
        self.k.fill(rng, &mut self.ks[w0..w1]);
        for i in w0..w1 {
            self.coef[i] = Trollope::new(self.theta, self.ks[i]);
        }
    }

    #[inline(always)]
    fn split(&self, i: usize, inc: Force, own: Force) -> [Force; 3] {
        self.coef[i].split(0, inc, own)
    }

    #[inline(always)]
    fn row_push(&self, i: usize, own: Force) -> f64 {
        self.coef[i].row_push(0, own)
    }

    #[inline(always)]
    fn horizontal_correction(&self, i: usize, hx: f64) -> [Force; 3] {
        self.coef[i].horizontal_correction(0, hx)
    }
}

/// Scalar q-model with per-grain random fractions, `N` = 2 or 3 neighbours.
///
/// The fractions of the grains of a row are kept struct-of-arrays (`q[j][i]`: grain `i` to
/// neighbour `j`). A scalar law for two neighbours is drawn straight into `q[0]` (one vectorised
/// fill, the same draws as [`FractionSampler::fill_fractions`]); the second fraction `1 − q` is
/// computed where it is used.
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
        for j in 0..n {
            if N > 2 {
                checks.fold::<COUNT>(j, &[z[0][j], z[1][j], z[2][j]], j >= from);
            } else {
                checks.fold::<COUNT>(j, &[z[0][j], z[1][j]], j >= from);
            }
        }
    }
}
