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

use crate::arch::simd::Simd;
use crate::noise::Sampler;
use crate::rng::BlockRng;
use crate::rules::lanes::{fold_vectors, scalar_rest};
use crate::rules::{ensure, Block, Checks, Force, Kernel, BLOCK_CAP};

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
            c
        };
        match self.fixed {
            Some((sin, cos, inv_sin)) => {
                let grain = |j: usize| {
                    let g = [fx[j] + own[0], fz[j] + own[1]];
                    // 1/(cos θ + α) here: the division overlaps the rest of the arithmetic
                    let inv_sum = 1.0 / (cos + a[j]);
                    put(j, three_grain(g, inv_sum, inv_sin, sin, cos, a[j]))
                };
                run_block::<CHECK, COUNT>(checks, n, from, grain);
            }
            None => {
                let (sin, cos) = (&self.sin[i0..i0 + n], &self.cos[i0..i0 + n]);
                let (inv_sin, inv_sum) = (&self.inv_sin[i0..i0 + n], &self.inv_sum[i0..i0 + n]);
                let grain = |j: usize| {
                    let g = [fx[j] + own[0], fz[j] + own[1]];
                    put(
                        j,
                        three_grain(g, inv_sum[j], inv_sin[j], sin[j], cos[j], a[j]),
                    )
                };
                run_block::<CHECK, COUNT>(checks, n, from, grain);
            }
        }
    }
}

/// Grains `0..n` of a block through `grain`; with `CHECK` their contacts folded into `checks`
/// ([`Checks::fold_block`]).
#[inline(always)]
fn run_block<const CHECK: bool, const COUNT: bool>(
    checks: &mut Checks,
    n: usize,
    from: usize,
    mut grain: impl FnMut(usize) -> [f64; 3],
) {
    if CHECK {
        checks.fold_block::<COUNT>(n, from, 3, grain);
    } else {
        for j in 0..n {
            grain(j);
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
        let grain = |j: usize| {
            let g = [fx[j] + own[0], fz[j] + own[1]];
            // 1/(cos θ + α) here: the division overlaps the rest of the arithmetic
            let (o, c) = three_grain(g, 1.0 / (cos + a[j]), inv_sin, sin, cos, a[j]);
            z0[j] = c[0];
            z1[j] = o[2];
            x2[j] = o[3];
            z2[j] = o[4];
            c
        };
        run_block::<CHECK, COUNT>(checks, n, from, grain);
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
        let (fx, fz, a) = (&fx[..n], &fz[..n], &self.inner.a[i0..i0 + n]);
        let (o0, o1) = (s.splat(own[0]), s.splat(own[1]));
        let (one, half, inv_sin) = (s.splat(1.0), s.splat(0.5), s.splat(self.inv_sin));
        // (−f1)·sin θ is f1·(−sin θ) exactly
        let (msin, cos) = (s.splat(-self.sin), s.splat(self.cos));
        let Block { x, z, checks } = &mut *out;
        let ([_, _, x2], [z0, z1, z2]) = (x, z);
        // the arithmetic of `three_grain` with 1/(cos θ + α), stored as `blocks` does
        let outs = [&mut z0[..], &mut z1[..], &mut x2[..], &mut z2[..]];
        let done = fold_vectors::<S, COUNT, _, _>(
            s,
            n,
            from,
            3,
            checks,
            [fx, fz, a],
            outs,
            |[x, z, aj]| {
                let (g0, g1) = (s.add(x, o0), s.add(z, o1));
                let sum = s.mul(g1, s.div(one, s.add(cos, aj)));
                let diff = s.mul(g0, inv_sin);
                let f1 = s.mul(half, s.sub(sum, diff));
                let (lx, lz) = (s.mul(f1, msin), s.mul(f1, cos));
                let down = s.mul(aj, sum);
                let bonds = [f1, down, s.sub(g0, lx), s.sub(s.sub(g1, down), lz)];
                (bonds, [f1, down, s.mul(half, s.add(sum, diff))])
            },
        );
        scalar_rest::<_, COUNT>(self, i0, fx, fz, own, out, done, from);
    }
}
