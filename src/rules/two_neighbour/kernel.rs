//! Two-neighbour rules: symmetric (Hong 1993; Bouchaud, Cates & Claudin 1995) and asymmetric.

use crate::arch::simd::Simd;
use crate::rules::lanes::{fold_vectors, scalar_rest};
use crate::rules::{Block, Force, Kernel, LatticeShape, BLOCK_CAP};

/// Two-neighbour rule with the left bond at `θL` and the right bond at `θR` from the vertical.
///
/// The incident force plus the own load `F` is decomposed uniquely along the two bond directions
/// `eL = (−sin θL, cos θL)` and `eR = (sin θR, cos θR)`:
/// `fL = (Fz sin θR − Fx cos θR)/sin(θL+θR)`, `fR = (Fz sin θL + Fx cos θL)/sin(θL+θR)`.
/// With `θL = θR = θ` this is the symmetric rule, `(f2 − f1) sin θ = Fx`, `(f1 + f2) cos θ = Fz`.
///
/// ```
/// use forcelattice::rules::{Kernel, TwoNeighbour};
/// let r = TwoNeighbour::new(30f64.to_radians(), 30f64.to_radians());
/// let out = r.split(0, [0.0, 0.0], [0.0, 1.0]);
/// // each bond carries w / (2 cos θ) along its direction: vertical parts add up to the weight
/// assert!((out[0][1] + out[1][1] - 1.0).abs() < 1e-15);
/// assert!((out[0][0] + out[1][0]).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoNeighbour {
    theta_l: f64,
    theta_r: f64,
    // fL = lz*Fz - lx*Fx ; fR = rz*Fz + rx*Fx
    lz: f64,
    lx: f64,
    rz: f64,
    rx: f64,
    el: Force,
    er: Force,
}

impl TwoNeighbour {
    /// Rule with bond angles (radians from the vertical); both must lie in (0, π/2).
    pub fn new(theta_l: f64, theta_r: f64) -> Self {
        let s = (theta_l + theta_r).sin();
        TwoNeighbour {
            theta_l,
            theta_r,
            lz: theta_r.sin() / s,
            lx: theta_r.cos() / s,
            rz: theta_l.sin() / s,
            rx: theta_l.cos() / s,
            el: [-theta_l.sin(), theta_l.cos()],
            er: [theta_r.sin(), theta_r.cos()],
        }
    }

    /// The same rule seen in a mirror (x → −x): the two angles swap.
    pub fn mirrored(&self) -> Self {
        TwoNeighbour::new(self.theta_r, self.theta_l)
    }

    /// Bond magnitudes `(fL, fR)` for a total force `F` on the grain.
    #[inline(always)]
    pub fn magnitudes(&self, f: Force) -> (f64, f64) {
        (
            self.lz * f[1] - self.lx * f[0],
            self.rz * f[1] + self.rx * f[0],
        )
    }

    /// Lattice on which both bonds end on grains: spacing `tan θL + tan θR`, drift `tan θR`.
    pub fn shape(&self) -> LatticeShape {
        let (tl, tr) = (self.theta_l.tan(), self.theta_r.tan());
        LatticeShape {
            spacing: tl + tr,
            drift: tr,
            bond_dx: [-tl, tr, 0.0],
        }
    }
}

impl Kernel for TwoNeighbour {
    const BONDS: usize = 2;
    const OFFSETS: [i64; 3] = [-1, 0, 0];
    const ALONG: [bool; 3] = [true, false, false];

    #[inline(always)]
    fn along(&self, _i: usize, inc: Force, own: Force) -> [f64; 3] {
        let f = [inc[0] + own[0], inc[1] + own[1]];
        [self.lz * f[1] - self.lx * f[0], 0.0, 0.0]
    }

    #[inline(always)]
    fn directions(&self) -> [Force; 3] {
        [self.el, [0.0; 2], [0.0; 2]]
    }

    #[inline(always)]
    fn split(&self, _i: usize, inc: Force, own: Force) -> [Force; 3] {
        let f = [inc[0] + own[0], inc[1] + own[1]];
        let fl = self.lz * f[1] - self.lx * f[0];
        let l = [fl * self.el[0], fl * self.el[1]];
        // The right bond takes the remainder F − l (≈ fR eR): the two bond forces add up to F to
        // rounding. Computing fR from its own rounded coefficients instead would give l + r =
        // F (1 + δ) with a fixed δ ~ 1e-16 that compounds layer after layer (a relative error
        // ~ 1e-11 at 10⁶ layers); see docs/hard-cases.md.
        [l, [f[0] - l[0], f[1] - l[1]], [0.0, 0.0]]
    }

    #[inline(always)]
    fn contact_forces(&self, _i: usize, inc: Force, own: Force) -> [f64; 3] {
        let (fl, fr) = self.magnitudes([inc[0] + own[0], inc[1] + own[1]]);
        [fl, fr, 0.0]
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
        let (o0, o1) = (s.splat(own[0]), s.splat(own[1]));
        let (lz, lx, rz, rx) = (
            s.splat(self.lz),
            s.splat(self.lx),
            s.splat(self.rz),
            s.splat(self.rx),
        );
        let (el0, el1) = (s.splat(self.el[0]), s.splat(self.el[1]));
        let Block { x, z, checks } = &mut *out;
        let ([_, x1, _], [z0, z1, _]) = (x, z);
        // the arithmetic of `split` (stored as `split_block` does) and `contact_forces`
        let outs = [&mut z0[..], &mut x1[..], &mut z1[..]];
        let done =
            fold_vectors::<S, COUNT, _, _>(s, n, from, 2, checks, [fx, fz], outs, |[x, z]| {
                let (f0, f1) = (s.add(x, o0), s.add(z, o1));
                let fl = s.sub(s.mul(lz, f1), s.mul(lx, f0));
                let bonds = [fl, s.sub(f0, s.mul(fl, el0)), s.sub(f1, s.mul(fl, el1))];
                let fr = s.add(s.mul(rz, f1), s.mul(rx, f0));
                (bonds, [fl, fr, fr])
            });
        scalar_rest::<_, COUNT>(self, i0, fx, fz, own, out, done, from);
    }
}
