//! Continuum limit of the three-neighbour rule: its OSL model (`η = c0²`, `μ = 0`) and the
//! lattice's ray speed and spreading ([`ThreeNeighbourLattice`]).

use crate::continuum::OslModel;
use serde::{Deserialize, Serialize};

impl OslModel {
    /// Three-neighbour rule (`f2 = α (f1 + f3)`, outer bonds at `±theta`):
    /// `η = c0² = tan²θ cosθ/(cosθ + α)`, `μ = 0`. See [`ThreeNeighbourLattice`] for the
    /// discrete-lattice ray speed and width.
    pub fn three_neighbour(theta: f64, alpha: f64) -> Self {
        ThreeNeighbourLattice { theta, alpha }.continuum()
    }
}

/// The three-neighbour rule (Claudin et al. 1998) on its lattice: columns spaced `tanθ`
/// per layer (unit layer spacing), neighbours below-left, below and below-right, vertical
/// force `f2 = α (f1 + f3)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThreeNeighbourLattice {
    /// Angle of the outer bonds from the vertical.
    pub theta: f64,
    /// Ratio α of the vertical bond force to the sum of the outer bond forces.
    pub alpha: f64,
}

impl ThreeNeighbourLattice {
    /// `a = α/(cosθ + α)`: the fraction of the vertical load sent down the vertical bond.
    pub fn a(&self) -> f64 {
        self.alpha / (self.theta.cos() + self.alpha)
    }

    /// Lattice ray speed `√(1 − a)` columns per layer (*derived* in docs/physics.md, "Three-neighbour rule and c0"; confirmed
    /// by this module's tests from the small-k expansion and a direct lattice recursion).
    pub fn ray_speed_columns(&self) -> f64 {
        (1.0 - self.a()).sqrt()
    }

    /// Growth of each ray's variance, `a/2` columns² per layer (deterministic lattice, no
    /// noise; *derived* in docs/physics.md, confirmed by this module's tests).
    pub fn variance_rate_columns2(&self) -> f64 {
        0.5 * self.a()
    }

    /// Predicted mean position (columns from the load column) of the right ray `n` layers
    /// below a point load: `n √(1 − a)` (the left ray is its mirror image). Asymptotic:
    /// exact up to an `n`-independent offset.
    pub fn ray_mean_columns(&self, n: f64) -> f64 {
        n * self.ray_speed_columns()
    }

    /// Predicted variance (columns²) of each ray `n` layers below a point load: `n a/2`,
    /// up to an `n`-independent offset.
    pub fn ray_variance_columns2(&self, n: f64) -> f64 {
        n * self.variance_rate_columns2()
    }

    /// Continuum wave speed `c0 = tanθ √(1 − a)` (`c0² = tan²θ cosθ/(cosθ + α)`).
    pub fn c0(&self) -> f64 {
        self.theta.tan() * self.ray_speed_columns()
    }

    /// The continuum OSL model: `η = c0²`, `μ = 0`.
    pub fn continuum(&self) -> OslModel {
        let t = self.theta.tan();
        OslModel {
            eta: t * t * self.theta.cos() / (self.theta.cos() + self.alpha),
            mu: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuum::test_util::linspace;
    use crate::continuum::{symmetric_wedge_szz, wedge_stress, Construction};
    use approx::{assert_abs_diff_eq, assert_relative_eq};

    const DEG: f64 = std::f64::consts::PI / 180.0;

    #[test]
    fn continuum_constructors() {
        let (th, al) = (35.0 * DEG, 0.4);
        let lat = ThreeNeighbourLattice {
            theta: th,
            alpha: al,
        };
        let m = OslModel::three_neighbour(th, al);
        let t = th.tan();
        assert_relative_eq!(
            m.eta,
            t * t * th.cos() / (th.cos() + al),
            max_relative = 1e-15
        );
        assert_eq!(m.mu, 0.0);
        assert_relative_eq!(lat.a(), al / (th.cos() + al), max_relative = 1e-15);
        assert_relative_eq!(
            m.eta,
            (t * lat.ray_speed_columns()).powi(2),
            max_relative = 1e-14
        );
        assert_relative_eq!(m.slopes().0, lat.c0(), max_relative = 1e-14);
        assert!(lat.c0() < t);
        let f = OslModel::fpa(30.0 * DEG);
        assert_eq!(f.eta, 1.0);
        assert_relative_eq!(f.mu, -2.0 * (30.0 * DEG).tan(), max_relative = 1e-15);
        let s = OslModel::symmetric(30.0 * DEG);
        assert_relative_eq!(s.eta, 1.0 / 3.0, max_relative = 1e-14);
    }

    #[test]
    fn continuum_three_neighbour_lattice_rays() {
        // Direct recursion of the discrete rule on its lattice: grain (n, j) pushes f1 onto
        // (n+1, j−1) along (−sinθ, cosθ), f2 = α(f1+f3) onto (n+1, j) along (0, 1) and f3
        // onto (n+1, j+1) along (sinθ, cosθ), with f1 + f3 = Fz/(cosθ+α), f3 − f1 = Fx/sinθ.
        for (theta, alpha) in [(30.0 * DEG, 0.5), (40.0 * DEG, 0.2), (25.0 * DEG, 1.5)] {
            let lat = ThreeNeighbourLattice { theta, alpha };
            let (s, c) = (theta.sin(), theta.cos());
            let n_max = 1200usize;
            let w = 2 * n_max + 3;
            let mid = n_max + 1;
            let mut fx = vec![0.0; w];
            let mut fz = vec![0.0; w];
            fz[mid] = 1.0;
            let mut moments = Vec::new();
            for n in 1..=n_max {
                let mut nfx = vec![0.0; w];
                let mut nfz = vec![0.0; w];
                for j in 1..w - 1 {
                    let sum = fz[j] / (c + alpha);
                    let diff = fx[j] / s;
                    let (f1, f3) = (0.5 * (sum - diff), 0.5 * (sum + diff));
                    let f2 = alpha * sum;
                    nfx[j - 1] -= f1 * s;
                    nfz[j - 1] += f1 * c;
                    nfz[j] += f2;
                    nfx[j + 1] += f3 * s;
                    nfz[j + 1] += f3 * c;
                }
                fx = nfx;
                fz = nfz;
                if n == n_max / 2 || n == n_max {
                    // Right ray: a window of ±10 predicted standard deviations around its
                    // predicted centre (the load left between the rays, ~1e-5, would
                    // otherwise dominate the variance through its large lever arm).
                    let centre = lat.ray_mean_columns(n as f64);
                    let half_w = 10.0 * lat.ray_variance_columns2(n as f64).sqrt() + 5.0;
                    let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
                    for (j, f) in fz.iter().enumerate().skip(mid + 1) {
                        let col = (j - mid) as f64;
                        if (col - centre).abs() > half_w {
                            continue;
                        }
                        m0 += f;
                        m1 += f * col;
                        m2 += f * col * col;
                    }
                    let mean = m1 / m0;
                    moments.push((n as f64, m0, mean, m2 / m0 - mean * mean));
                }
            }
            let total: f64 = fz.iter().sum();
            assert_relative_eq!(total, 1.0, max_relative = 1e-12);
            let (n1, w1, mean1, var1) = moments[0];
            let (n2, w2, mean2, var2) = moments[1];
            // Each ray carries half the vertical load.
            assert_abs_diff_eq!(w1, 0.5, epsilon = 1e-10);
            assert_abs_diff_eq!(w2, 0.5, epsilon = 1e-10);
            let speed = (mean2 - mean1) / (n2 - n1);
            let var_rate = (var2 - var1) / (n2 - n1);
            assert_relative_eq!(speed, lat.ray_speed_columns(), max_relative = 1e-10);
            assert_relative_eq!(var_rate, lat.variance_rate_columns2(), max_relative = 1e-8);
            // Absolute predictions agree up to an n-independent offset.
            assert!((mean2 - lat.ray_mean_columns(n2)).abs() < 0.5);
            assert!((var2 - lat.ray_variance_columns2(n2)).abs() < 0.5);
        }
    }

    #[test]
    fn continuum_three_neighbour_wedge_is_the_symmetric_closed_form() {
        // The three-neighbour continuum is the symmetric rule with c0 = tanθ √(1 − a).
        let lat = ThreeNeighbourLattice {
            theta: 35.0 * DEG,
            alpha: 0.4,
        };
        let m = lat.continuum();
        for x in linspace(-1.0, 1.0, 101) {
            let s = wedge_stress(&m, Construction::Sieved, 1.0, 1.0, x, 1.0).unwrap();
            let exact = symmetric_wedge_szz(lat.c0(), 1.0, 1.0, x, 1.0).unwrap();
            assert_abs_diff_eq!(s.szz, exact, epsilon = 1e-9);
        }
    }

    #[test]
    fn three_neighbour_lattice_serializes() {
        let v = serde_json::json!({"lattice": ThreeNeighbourLattice { theta: 0.5, alpha: 0.3 }});
        assert!(serde_json::to_string(&v).is_ok());
    }
}
