//! Two-neighbour rules with per-grain random bond angles.

use super::TwoNeighbour;
use crate::noise::Sampler;
use crate::rng::BlockRng;
use crate::rules::{ensure, Force, Kernel};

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
