//! Trollope's rule with a per-grain random share `k`.

use super::Trollope;
use crate::noise::Sampler;
use crate::rng::BlockRng;
use crate::rules::{ensure, Force, Kernel};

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
