//! The 3D rules as kernels: how one row of grains splits its forces among its bonds.
//!
//! A kernel turns each grain's total force (what arrives from above, plus its weight and loads)
//! into the vertical component `g_k` each bond `k` carries; a bond's force is then
//! `g_k·(reach·u_k, 1)` (vector rules) or `(0, 0, g_k)` (the scalar q-model). The engine is
//! generic over the kernel (monomorphised: no dispatch per grain).

use crate::noise::FractionSampler;
use crate::rng::BlockRng;

/// The most bonds of any stacking.
pub const MAX_BONDS: usize = 4;

/// One 3D rule, applied a row at a time.
pub trait Kernel3 {
    /// Whether bonds carry horizontal force (`g_k·reach·u_k`).
    const VECTOR: bool;
    /// Number of bonds per grain.
    fn bonds(&self) -> usize;
    /// Split the row's total forces `(fx, fy, fz)` into bond loads: `g[k][i]` for bond `k` of
    /// grain `i` (`g[k]` is as long as `fz`; `fx` and `fy` are zeros for a scalar kernel).
    fn split(&mut self, fx: &[f64], fy: &[f64], fz: &[f64], g: &mut [Vec<f64>; MAX_BONDS]);
}

/// The symmetric vector rule on triangular stacking: three bonds at θ from the vertical, 120°
/// apart. The force `F` on a grain decomposes uniquely along them:
/// `g_k = F_z/3 + (2/3)·(F_h · u_k)/tan θ` (using `Σ u_k = 0`, `Σ u_k u_kᵀ = (3/2)·1`).
/// A force along a bond passes on unchanged: a point load travels down three straight rays.
#[derive(Clone, Debug)]
pub struct Symmetric3 {
    /// `(2/3)·u_k / tan θ`, bond by bond.
    c: [[f64; 2]; 3],
}

impl Symmetric3 {
    /// The rule whose bonds reach `reach = tan θ` sideways, in the directions `u`.
    pub fn new(reach: f64, u: [[f64; 2]; 3]) -> Symmetric3 {
        let f = 2.0 / (3.0 * reach);
        Symmetric3 {
            c: u.map(|d| [f * d[0], f * d[1]]),
        }
    }
}

impl Kernel3 for Symmetric3 {
    const VECTOR: bool = true;
    fn bonds(&self) -> usize {
        3
    }
    #[inline]
    fn split(&mut self, fx: &[f64], fy: &[f64], fz: &[f64], g: &mut [Vec<f64>; MAX_BONDS]) {
        let third = 1.0 / 3.0;
        let n = fz.len();
        let (fx, fy) = (&fx[..n], &fy[..n]);
        for (k, gk) in g.iter_mut().take(3).enumerate() {
            let [cx, cy] = self.c[k];
            let gk = &mut gk[..n];
            for i in 0..n {
                gk[i] = fz[i] * third + cx * fx[i] + cy * fy[i];
            }
        }
    }
}

/// The q-model with the same fractions for every grain.
#[derive(Clone, Debug)]
pub struct QFixed {
    q: Vec<f64>,
}

impl QFixed {
    /// Fractions `q` (one per bond, summing to 1).
    pub fn new(q: Vec<f64>) -> QFixed {
        QFixed { q }
    }
}

impl Kernel3 for QFixed {
    const VECTOR: bool = false;
    fn bonds(&self) -> usize {
        self.q.len()
    }
    #[inline]
    fn split(&mut self, _fx: &[f64], _fy: &[f64], fz: &[f64], g: &mut [Vec<f64>; MAX_BONDS]) {
        let n = fz.len();
        for (gk, q) in g.iter_mut().zip(&self.q) {
            for (o, f) in gk[..n].iter_mut().zip(fz) {
                *o = q * f;
            }
        }
    }
}

/// The q-model with fractions drawn per grain (one realisation: `rng::block_stream(seed, 0)`,
/// the fractions of a row drawn grain by grain, rows in order, layers in order).
pub struct QNoisy {
    sampler: FractionSampler,
    rng: BlockRng,
    /// Room for a row's fractions (grain-major).
    q: Vec<f64>,
}

impl QNoisy {
    /// A noisy q-model; `max_row` is the longest row it will be given.
    pub fn new(sampler: FractionSampler, rng: BlockRng, max_row: usize) -> QNoisy {
        let n = sampler.n();
        QNoisy {
            sampler,
            rng,
            q: vec![0.0; max_row * n],
        }
    }
}

impl Kernel3 for QNoisy {
    const VECTOR: bool = false;
    fn bonds(&self) -> usize {
        self.sampler.n()
    }
    #[inline]
    fn split(&mut self, _fx: &[f64], _fy: &[f64], fz: &[f64], g: &mut [Vec<f64>; MAX_BONDS]) {
        let b = self.sampler.n();
        let n = fz.len();
        let q = &mut self.q[..n * b];
        self.sampler.fill_fractions(&mut self.rng, q);
        for (k, gk) in g.iter_mut().take(b).enumerate() {
            for i in 0..n {
                gk[i] = q[i * b + k] * fz[i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The symmetric split conserves the force: Σ g_k = F_z, Σ g_k·reach·u_k = F_h.
    #[test]
    fn the_symmetric_split_conserves_force_and_passes_a_bond_force_unchanged() {
        let h = 3f64.sqrt() / 2.0;
        let u = [[0.0, -1.0], [h, 0.5], [-h, 0.5]];
        let r = 0.577;
        let mut k = Symmetric3::new(r, u);
        let mut g: [Vec<f64>; MAX_BONDS] = std::array::from_fn(|_| vec![0.0; 2]);
        // grain 0: a general force; grain 1: a force along bond 1
        k.split(
            &[0.3, r * u[1][0]],
            &[-0.2, r * u[1][1]],
            &[1.7, 1.0],
            &mut g,
        );
        let sz: f64 = (0..3).map(|b| g[b][0]).sum();
        let sx: f64 = (0..3).map(|b| g[b][0] * r * u[b][0]).sum();
        let sy: f64 = (0..3).map(|b| g[b][0] * r * u[b][1]).sum();
        assert!((sz - 1.7).abs() < 1e-14 && (sx - 0.3).abs() < 1e-14 && (sy + 0.2).abs() < 1e-14);
        assert!((g[1][1] - 1.0).abs() < 1e-14 && g[0][1].abs() < 1e-14 && g[2][1].abs() < 1e-14);
    }
}
