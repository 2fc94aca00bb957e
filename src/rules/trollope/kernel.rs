//! Trollope's rule (1968), "clastic discontinua" (seed Appendix B, last figure (d–f); docs/physics.md
//! item 4).
//!
//! # The grain
//! Each grain has two diagonal contacts with the layer above and two with the layer below (the
//! bonds at `±θ` of Trollope's staggered lattice, spacing `2 tan θ`) and a horizontal contact with
//! each row neighbour. The diagonal forces `p` (down-right in own space, the *outward* diagonal of a
//! wedge's right half) and `q` (down-left, inward) are carried straight through the grain; the
//! grain's own load `w` is shared as `p' − p = w/[c(1+k)]`, `q' − q = wk/[c(1+k)]`, and the row force
//! grows by `r' − r = (1−k) w t/(1+k)`. The outgoing forces depend on each incoming one separately,
//! not on their vector sum: that is what gives three characteristics (the two diagonals and the
//! row) and what the seed objects to (see [`super::TrollopeRectified`] for the vector-sum variant).
//! Force balance on the grain holds exactly when `r` is passed toward own −x, i.e. away from the
//! diagonal with the larger share.
//!
//! # Where the row force starts and ends
//! - **Free surface** (the outer end of each half of a wedge): the outermost grain receives no row
//!   force, `r = 0` beyond it. The row force grows grain by grain toward the centreline.
//! - **Rigid side wall**: a slab's row runs from its right wall, where `r` starts at 0 (the wall
//!   exerts no horizontal force on the row's outer end), to its left wall, which takes the row's
//!   whole thrust (`walls.left.fx = −Σ pushes` in result.json). A periodic slab has no row end: it is
//!   refused unless `k = 1` (no row force).
//! - **Centreline of a wedge**: the rows of the two halves meet in the contact between the centre
//!   grain's halves (or between the two innermost grains when no grain sits on x = 0). Action and
//!   reaction make that contact carry one force, the mean `c` of the two rows' thrusts `r_R`,
//!   `r_L`.
//! - **Symmetry wall** (`symmetry = "half"`): the missing half is the mirror image, so its thrust
//!   equals the simulated half's and the row always balances.
//! - **A row that cannot balance** (asymmetric load, `r_R ≠ r_L`: the seed's incompatible load, a
//!   characteristic whose two ends are over-specified): each innermost grain is then pushed
//!   `c − r` off balance horizontally, and sends that force down its two diagonals as an equal and
//!   opposite pair (`δp = −δq = (c − r)/(2 sin θ)`), so every grain and the whole pile balance. The
//!   row is counted in result.json `row_balance` (`unbalanced_rows`, `max_mismatch`,
//!   `first_layer`) and the run summary prints a warning. In Trollope's rule the row pushes depend
//!   on the grains' own loads only, so an off-centre extra weight unbalances exactly its own row, by
//!   its row share `(1−k) t δw/(1+k)`.
//!
//! # Loads
//! A point load given as weight (the default) is shared like weight; its horizontal part `wx`
//! (toward +x) goes into the row: `r' = r + (1−k) w t/(1+k) − wx`. A point load given with
//! `"via": "contacts"` is added to the grain's incident `p` and `q` (with resultant equal to the
//! load) and carried straight on; for `k < 1` the two responses differ (the seed's objection).
//!
//! Per-grain row forces are written to result.json `row_forces` for the layers listed in
//! `output.row_forces`.

use crate::arch::simd::Simd;
use crate::rules::lanes::{fold_vectors, scalar_rest};
use crate::rules::{Block, Force, Kernel, LatticeShape, BLOCK_CAP};

/// Trollope's rule with diagonal angle `θ` and share `0 < k ≤ 1`.
///
/// Each grain has two diagonal contact forces from above, `p` (arriving from the upper-left, pointing
/// down-right) and `q` (from the upper-right, pointing down-left), each carried straight on along its
/// own line, and a horizontal contact force `r` passed along its row toward own −x. With `c = cos θ`,
/// `t = tan θ` and the grain's own vertical load `w`:
/// `p' − p = w/[c(1+k)]`, `q' − q = wk/[c(1+k)]`, `r' = r + (1−k) w t/(1+k)`.
/// `p` is the diagonal pointing away from the direction `r` is passed (the outward one in a wedge's
/// right half, where `r` flows from the free surface toward the centreline). A horizontal own load
/// `wx` (toward +x) enters the row: `r' = r + (1−k) w t/(1+k) − wx`.
///
/// Because all contact forces from above arrive along the two lattice diagonals, `p` and `q` are
/// recovered exactly from the incident vector: `p = (Fz/c + Fx/s)/2`, `q = (Fz/c − Fx/s)/2`.
///
/// ```
/// use forcelattice::rules::{Kernel, Trollope};
/// let r = Trollope::new(30f64.to_radians(), 0.5);
/// let out = r.split(0, [0.0, 0.0], [0.0, 1.0]);
/// let c = 30f64.to_radians().cos();
/// // down-right (outward) diagonal carries w/[c(1+k)], down-left carries wk/[c(1+k)]
/// assert!((out[1][1] / c - 1.0 / (c * 1.5)).abs() < 1e-15);
/// assert!((out[0][1] / c - 0.5 / (c * 1.5)).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trollope {
    theta: f64,
    k: f64,
    sin: f64,
    cos: f64,
    inv_sin: f64,
    inv_cos: f64,
    p_share: f64,
    q_share: f64,
    r_share: f64,
}

impl Trollope {
    /// Rule with diagonal angle `theta` (radians, in (0, π/2)) and `k` in (0, 1].
    pub fn new(theta: f64, k: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Trollope {
            theta,
            k,
            sin: s,
            cos: c,
            inv_sin: 1.0 / s,
            inv_cos: 1.0 / c,
            p_share: 1.0 / (c * (1.0 + k)),
            q_share: k / (c * (1.0 + k)),
            r_share: (1.0 - k) * theta.tan() / (1.0 + k),
        }
    }

    /// The share `k`.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// In its own space the rule of a mirrored part is the same rule.
    pub fn mirrored(&self) -> Self {
        *self
    }

    /// Staggered lattice: spacing `2 tan θ`, drift `tan θ`.
    pub fn shape(&self) -> LatticeShape {
        staggered_shape(self.theta)
    }

    /// Diagonal magnitudes `(p, q)` carried by an incident force that arrived along the diagonals.
    #[inline(always)]
    pub fn diagonals(&self, inc: Force) -> (f64, f64) {
        let a = inc[1] * self.inv_cos;
        let b = inc[0] * self.inv_sin;
        (0.5 * (a + b), 0.5 * (a - b))
    }
}

/// Trollope's staggered lattice for the bond angle `theta` (radians): spacing `2 tan θ`, drift
/// `tan θ`, bonds at `∓tan θ` and the row contact.
pub(super) fn staggered_shape(theta: f64) -> LatticeShape {
    let t = theta.tan();
    LatticeShape {
        spacing: 2.0 * t,
        drift: t,
        bond_dx: [-t, t, 0.0],
    }
}

impl Kernel for Trollope {
    const BONDS: usize = 2;
    const OFFSETS: [i64; 3] = [-1, 0, 0];
    const ROW: bool = true;
    const UNIFORM_ROW_PUSH: bool = true;

    #[inline(always)]
    fn split(&self, _i: usize, inc: Force, own: Force) -> [Force; 3] {
        let (_, q) = self.diagonals(inc);
        let q2 = q + own[1] * self.q_share;
        let l = [-q2 * self.sin, q2 * self.cos];
        // The outward diagonal p' takes the remainder of the grain's balance, (Fx + w·r_share, Fz + w)
        // minus q': the diagonals add up to it to rounding, with no fixed per-layer bias compounding
        // with depth (see TwoNeighbour::split). Mathematically this is p' = p + w/[c(1+k)].
        [
            l,
            [
                (inc[0] + own[1] * self.r_share) - l[0],
                (inc[1] + own[1]) - l[1],
            ],
            [0.0, 0.0],
        ]
    }

    #[inline(always)]
    fn contact_forces(&self, _i: usize, inc: Force, own: Force) -> [f64; 3] {
        let (p, q) = self.diagonals(inc);
        [q + own[1] * self.q_share, p + own[1] * self.p_share, 0.0]
    }

    #[inline(always)]
    fn row_push(&self, _i: usize, own: Force) -> f64 {
        own[1] * self.r_share - own[0]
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
        let (fx, fz) = (&fx[..n], &fz[..n]);
        let half = s.splat(0.5);
        let (inv_cos, inv_sin) = (s.splat(self.inv_cos), s.splat(self.inv_sin));
        // per-grain constants of `split` and `contact_forces` (the own load is uniform)
        let qw = s.splat(own[1] * self.q_share);
        let pw = s.splat(own[1] * self.p_share);
        let rw = s.splat(own[1] * self.r_share);
        let w = s.splat(own[1]);
        // (−q′)·sin θ is q′·(−sin θ) exactly
        let (msin, cos) = (s.splat(-self.sin), s.splat(self.cos));
        let Block { x, z, checks } = &mut *out;
        let ([x0, x1, _], [z0, z1, _]) = (x, z);
        let outs = [&mut x0[..], &mut z0[..], &mut x1[..], &mut z1[..]];
        let done =
            fold_vectors::<S, COUNT, _, _>(s, n, from, 2, checks, [fx, fz], outs, |[i0v, i1v]| {
                // `diagonals`
                let a = s.mul(i1v, inv_cos);
                let b = s.mul(i0v, inv_sin);
                let (p, q) = (s.mul(half, s.add(a, b)), s.mul(half, s.sub(a, b)));
                let q2 = s.add(q, qw);
                let (lx, lz) = (s.mul(q2, msin), s.mul(q2, cos));
                let bonds = [lx, lz, s.sub(s.add(i0v, rw), lx), s.sub(s.add(i1v, w), lz)];
                let p2 = s.add(p, pw);
                (bonds, [q2, p2, p2])
            });
        scalar_rest::<_, COUNT>(self, i0, fx, fz, own, out, done, from);
    }

    #[inline(always)]
    fn horizontal_correction(&self, _i: usize, hx: f64) -> [Force; 3] {
        // δp = hx/(2s) along (s, c), δq = −δp along (−s, c): net (hx, 0).
        let dp = 0.5 * hx * self.inv_sin;
        [
            [dp * self.sin, -dp * self.cos],
            [dp * self.sin, dp * self.cos],
            [0.0, 0.0],
        ]
    }
}
