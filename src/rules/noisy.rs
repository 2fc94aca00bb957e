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

use super::{Force, Kernel, ThreeNeighbour, Trollope, TwoNeighbour};
use crate::noise::{FractionSampler, Sampler};
use crate::rng::LatticeRng;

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

    fn begin_layer(&mut self, rng: &mut LatticeRng, w0: usize, w1: usize) {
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
#[derive(Clone, Debug)]
pub struct NoisyThreeNeighbour {
    theta: Sampler,
    alpha: Sampler,
    t: Vec<f64>,
    a: Vec<f64>,
    coef: Vec<ThreeNeighbour>,
}

impl NoisyThreeNeighbour {
    /// A rule drawing `θ` (degrees) and `α` per grain.
    pub fn new(theta: Sampler, alpha: Sampler) -> Self {
        NoisyThreeNeighbour {
            theta,
            alpha,
            t: Vec::new(),
            a: Vec::new(),
            coef: Vec::new(),
        }
    }
}

impl Kernel for NoisyThreeNeighbour {
    const BONDS: usize = 3;
    const OFFSETS: [i64; 3] = [-1, 0, 1];

    fn begin_layer(&mut self, rng: &mut LatticeRng, w0: usize, w1: usize) {
        ensure(&mut self.t, w1);
        ensure(&mut self.a, w1);
        if self.coef.len() < w1 {
            self.coef.resize(w1, ThreeNeighbour::new(0.5, 0.0));
        }
        self.theta.fill(rng, &mut self.t[w0..w1]);
        self.alpha.fill(rng, &mut self.a[w0..w1]);
        for i in w0..w1 {
            self.coef[i] = ThreeNeighbour::new(self.t[i].to_radians(), self.a[i]);
        }
    }

    #[inline(always)]
    fn split(&self, i: usize, inc: Force, own: Force) -> [Force; 3] {
        self.coef[i].split(0, inc, own)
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

    fn begin_layer(&mut self, rng: &mut LatticeRng, w0: usize, w1: usize) {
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
#[derive(Clone, Debug)]
pub struct NoisyQModel<const N: usize> {
    q: FractionSampler,
    mirrored: bool,
    buf: Vec<f64>,
}

impl<const N: usize> NoisyQModel<N> {
    /// A q-model drawing its fractions from `q` (which must have `N` neighbours). `mirrored`:
    /// the part runs in mirrored coordinates (the fractions apply right to left).
    pub fn new(q: FractionSampler, mirrored: bool) -> Self {
        assert_eq!(q.n(), N, "fraction sampler for {} neighbours", q.n());
        NoisyQModel {
            q,
            mirrored,
            buf: Vec::new(),
        }
    }
}

impl<const N: usize> Kernel for NoisyQModel<N> {
    const BONDS: usize = N;
    const OFFSETS: [i64; 3] = if N == 2 { [-1, 0, 0] } else { [-1, 0, 1] };

    fn begin_layer(&mut self, rng: &mut LatticeRng, w0: usize, w1: usize) {
        ensure(&mut self.buf, w1 * N);
        self.q.fill_fractions(rng, &mut self.buf[w0 * N..w1 * N]);
        if self.mirrored {
            for g in self.buf[w0 * N..w1 * N].chunks_exact_mut(N) {
                g.reverse();
            }
        }
    }

    #[inline(always)]
    fn split(&self, i: usize, inc: Force, own: Force) -> [Force; 3] {
        let fz = inc[1] + own[1];
        let q = &self.buf[i * N..i * N + N];
        let mut out = [[0.0; 2]; 3];
        for j in 0..N {
            out[j][1] = q[j] * fz;
        }
        out
    }
}
