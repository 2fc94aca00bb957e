//! Quadrature: Gauss–Legendre rules, adaptive Gauss–Legendre integration on an interval, and
//! Gauss–Jacobi rules for expectations under Beta laws (integrable endpoint singularities of the
//! density are built into the weights).

use super::eigen::symmetric_tridiagonal_eigen;

/// Nodes and weights `(x_i, w_i)` of the n-point Gauss–Legendre rule on \[−1, 1\], nodes in
/// ascending order, by Newton's method on the Legendre recurrence: Σ w_i p(x_i) = ∫ p exactly
/// for polynomials p of degree < 2n.
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut rule = vec![(0.0, 0.0); n];
    let nf = n as f64;
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = nf * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        rule[i] = (-x, w);
        rule[n - 1 - i] = (x, w);
    }
    rule
}

/// Nodes per panel of [`adaptive_legendre`].
const PANEL_NODES: usize = 16;

/// Most panels [`adaptive_legendre`] evaluates in one call (each costs 16 evaluations of `f`),
/// whatever the integrand: about 5e5 evaluations, a few milliseconds for the rules' coefficient
/// functions.
pub const MAX_PANELS: usize = 1 << 15;

/// Deepest bisection of one starting panel in [`adaptive_legendre`].
pub const MAX_DEPTH: u32 = 40;

/// Why [`adaptive_legendre`] gave no value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum QuadratureError {
    /// The integrand was NaN or infinite at a node.
    #[error("the integrand is not finite at x = {x:e}")]
    NotFinite {
        /// The node.
        x: f64,
    },
    /// The interval is not finite and ordered.
    #[error("the interval [{a:e}, {b:e}] is not finite and ordered")]
    BadInterval {
        /// Lower end.
        a: f64,
        /// Upper end.
        b: f64,
    },
    /// The panels did not agree to the tolerance within the budget.
    #[error(
        "the adaptive quadrature did not converge within {panels} panels (bisection depth \
         {depth}); the integrand varies on a scale far below the interval's width"
    )]
    NotConverged {
        /// Panels evaluated.
        panels: usize,
        /// Deepest bisection reached.
        depth: u32,
    },
}

/// The state of one call of [`adaptive_legendre`]: the rule and the panels left.
struct Adaptive<'a> {
    f: &'a dyn Fn(f64) -> f64,
    rule: Vec<(f64, f64)>,
    tol: f64,
    left: usize,
}

impl Adaptive<'_> {
    /// One panel: (∫_a^b f, ∫_a^b |f|), charged to the budget; an error for a non-finite value.
    fn panel(&mut self, a: f64, b: f64) -> Result<(f64, f64), QuadratureError> {
        if self.left == 0 {
            return Err(QuadratureError::NotConverged {
                panels: MAX_PANELS,
                depth: MAX_DEPTH,
            });
        }
        self.left -= 1;
        let c = 0.5 * (a + b);
        let h = 0.5 * (b - a);
        let (mut s, mut s_abs) = (0.0, 0.0);
        for &(x, w) in &self.rule {
            let xi = c + h * x;
            let v = (self.f)(xi);
            if !v.is_finite() {
                return Err(QuadratureError::NotFinite { x: xi });
            }
            s += w * v;
            s_abs += w * v.abs();
        }
        Ok((h * s, h * s_abs))
    }

    /// ∫_a^b f given its one-panel value `whole`, bisected until the halves agree with it.
    fn refine(&mut self, a: f64, b: f64, whole: f64, depth: u32) -> Result<f64, QuadratureError> {
        let m = 0.5 * (a + b);
        let (l, _) = self.panel(a, m)?;
        let (r, _) = self.panel(m, b)?;
        if (l + r - whole).abs() <= self.tol {
            return Ok(l + r);
        }
        if depth == 0 {
            return Err(QuadratureError::NotConverged {
                panels: MAX_PANELS - self.left,
                depth: MAX_DEPTH,
            });
        }
        Ok(self.refine(a, m, l, depth - 1)? + self.refine(m, b, r, depth - 1)?)
    }
}

/// ∫_a^b f by adaptive 16-point Gauss–Legendre, starting from `panels` equal
/// panels, each bisected until its two halves agree with it to 1e-14 of the
/// crude ∫|f|. Bounded: at most [`MAX_DEPTH`] levels and [`MAX_PANELS`] panels in all; a panel
/// that has not converged by then, a non-finite value of `f`, or an interval that is not finite
/// with `a < b` is an error (never a silently inaccurate value). 0 if `f` vanishes at every
/// first-level node.
pub fn adaptive_legendre(
    f: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    panels: usize,
) -> Result<f64, QuadratureError> {
    if !(a.is_finite() && b.is_finite() && a < b && (b - a).is_finite()) {
        return Err(QuadratureError::BadInterval { a, b });
    }
    let panels = panels.clamp(1, MAX_PANELS / 4);
    let mut q = Adaptive {
        f,
        rule: gauss_legendre(PANEL_NODES),
        tol: 0.0,
        left: MAX_PANELS,
    };
    let h = (b - a) / panels as f64;
    let edges: Vec<(f64, f64)> = (0..panels)
        .map(|i| {
            let lo = a + h * i as f64;
            let hi = if i + 1 == panels { b } else { lo + h };
            (lo, hi)
        })
        .collect();
    let crude = edges
        .iter()
        .map(|&(lo, hi)| q.panel(lo, hi))
        .collect::<Result<Vec<(f64, f64)>, _>>()?;
    let scale: f64 = crude.iter().map(|&(_, abs)| abs).sum();
    if scale == 0.0 {
        return Ok(0.0);
    }
    q.tol = 1e-14 * scale;
    let mut sum = 0.0;
    for (&(lo, hi), &(whole, _)) in edges.iter().zip(&crude) {
        sum += q.refine(lo, hi, whole, MAX_DEPTH)?;
    }
    if sum.is_finite() {
        Ok(sum)
    } else {
        Err(QuadratureError::NotFinite { x: b })
    }
}

/// Gauss–Jacobi rule for the Beta(a, b) law on \[0, 1\]: nodes `y_i` and
/// probability weights `w_i` (Σ w_i = 1) with Σ w_i p(y_i) = E\[p(Y)\] exactly
/// for polynomials p of degree < 2n.
///
/// Golub–Welsch: the nodes are the eigenvalues of the Jacobi matrix of the
/// monic Jacobi polynomials P^(α,β) on \[−1, 1\] (α = b − 1, β = a − 1, weight
/// (1−x)^α (1+x)^β), the weights the squared first components of its
/// normalised eigenvectors; x is mapped to y = (1 + x)/2. Nodes in ascending order.
///
/// `None` if `n == 0` or the eigen-solver fails (see [`symmetric_tridiagonal_eigen`]): for
/// shape parameters so large that the recurrence coefficients overflow.
pub fn gauss_jacobi_beta(a: f64, b: f64, n: usize) -> Option<Vec<(f64, f64)>> {
    if n == 0 {
        return None;
    }
    let (al, be) = (b - 1.0, a - 1.0);
    let ab = al + be;
    let mut diag = vec![0.0; n];
    let mut off = vec![0.0; n]; // off[i] couples i and i + 1; off[n-1] = 0
    diag[0] = (be - al) / (ab + 2.0);
    for k in 1..n {
        let kf = k as f64;
        let s = 2.0 * kf + ab;
        diag[k] = (be * be - al * al) / (s * (s + 2.0));
        let b2 = if k == 1 {
            4.0 * (1.0 + al) * (1.0 + be) / ((2.0 + ab) * (2.0 + ab) * (3.0 + ab))
        } else {
            4.0 * kf * (kf + al) * (kf + be) * (kf + ab) / (s * s * (s + 1.0) * (s - 1.0))
        };
        off[k - 1] = b2.sqrt();
    }
    let first = symmetric_tridiagonal_eigen(&mut diag, &mut off)?;
    let mut rule: Vec<(f64, f64)> = diag
        .iter()
        .zip(&first)
        .map(|(&x, &z)| (0.5 * (1.0 + x), z * z))
        .collect();
    rule.sort_by(|p, q| p.0.total_cmp(&q.0));
    Some(rule)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::assert_rel;

    #[test]
    fn gauss_legendre_is_exact_for_polynomials() {
        let rule = gauss_legendre(16);
        let wsum: f64 = rule.iter().map(|r| r.1).sum();
        assert_rel(wsum, 2.0, 1e-15);
        for k in 0..32 {
            let got: f64 = rule.iter().map(|&(x, w)| w * x.powi(k)).sum();
            let want = if k % 2 == 1 {
                0.0
            } else {
                2.0 / (k as f64 + 1.0)
            };
            assert!((got - want).abs() < 1e-15, "x^{k}: {got} vs {want}");
        }
        // Degree 32 is not integrated exactly by 16 points.
        let got: f64 = rule.iter().map(|&(x, w)| w * x.powi(32)).sum();
        assert!((got - 2.0 / 33.0).abs() > 1e-12);
    }

    #[test]
    fn every_gauss_legendre_rule_is_exact_to_degree_2n_minus_1() {
        for n in 1..=24 {
            let rule = gauss_legendre(n);
            assert_eq!(rule.len(), n);
            for (i, &(x, w)) in rule.iter().enumerate() {
                assert!(x > -1.0 && x < 1.0 && w > 0.0, "n = {n}: {x}, {w}");
                // Ascending and symmetric about 0.
                assert!(i == 0 || rule[i - 1].0 < x, "n = {n}");
                let mirror = rule[n - 1 - i];
                assert!(
                    mirror.0 + x == 0.0 || (mirror.0 + x).abs() < 1e-16,
                    "n = {n}"
                );
                assert_eq!(mirror.1, w, "n = {n}");
            }
            for k in 0..2 * n as i32 {
                let got: f64 = rule.iter().map(|&(x, w)| w * x.powi(k)).sum();
                let want = if k % 2 == 1 {
                    0.0
                } else {
                    2.0 / (k as f64 + 1.0)
                };
                assert!(
                    (got - want).abs() < 1e-14,
                    "n = {n}, x^{k}: {got} vs {want}"
                );
            }
        }
        assert!(gauss_legendre(0).is_empty());
        assert_eq!(gauss_legendre(1), vec![(0.0, 2.0)]);
    }

    #[test]
    fn adaptive_legendre_integrates_known_integrals() {
        let pi = std::f64::consts::PI;
        assert_rel(
            adaptive_legendre(&f64::sin, 0.0, pi, 4).unwrap(),
            2.0,
            1e-14,
        );
        let e = std::f64::consts::E;
        assert_rel(
            adaptive_legendre(&f64::exp, -1.0, 2.0, 1).unwrap(),
            e * e - 1.0 / e,
            1e-14,
        );
        // An infinite derivative at 0 is resolved by bisection.
        assert_rel(
            adaptive_legendre(&f64::sqrt, 0.0, 1.0, 1).unwrap(),
            2.0 / 3.0,
            1e-12,
        );
        // A polynomial of degree 31 is exact on a single panel.
        assert_rel(
            adaptive_legendre(&|x: f64| x.powi(31), 0.0, 2.0, 1).unwrap(),
            2f64.powi(32) / 32.0,
            1e-14,
        );
        assert_eq!(adaptive_legendre(&|_| 0.0, 0.0, 1.0, 3), Ok(0.0));
    }

    #[test]
    fn adaptive_legendre_is_bounded_and_refuses_what_it_cannot_integrate() {
        // NaN anywhere: an error at once, not 2^40 bisections.
        assert!(matches!(
            adaptive_legendre(&|x| if x > 0.3 { f64::NAN } else { x }, 0.0, 1.0, 4),
            Err(QuadratureError::NotFinite { .. })
        ));
        // A jump never agrees to 1e-14 at its panel: the depth bound ends it with an error.
        let step = |x: f64| if x > 1.0 / 3.0 { 1.0 } else { 0.0 };
        assert!(matches!(
            adaptive_legendre(&step, 0.0, 1.0, 1),
            Err(QuadratureError::NotConverged { .. })
        ));
        // A noisy integrand would bisect everywhere: the panel budget ends it.
        let noisy = |x: f64| (x * 1e9).sin();
        assert!(matches!(
            adaptive_legendre(&noisy, 0.0, 1e3, 1),
            Err(QuadratureError::NotConverged { .. })
        ));
        for (a, b) in [
            (1.0, 0.0),
            (0.0, f64::INFINITY),
            (f64::NAN, 1.0),
            (-f64::MAX, f64::MAX),
        ] {
            assert!(matches!(
                adaptive_legendre(&f64::sin, a, b, 4),
                Err(QuadratureError::BadInterval { .. })
            ));
        }
    }

    #[test]
    fn gauss_jacobi_integrates_beta_moments_exactly() {
        for (a, b) in [
            (0.5, 0.5),
            (0.3, 2.7),
            (2.0, 5.0),
            (1.0, 1.0),
            (7.5, 0.2),
            (0.05, 0.05),
        ] {
            let rule = gauss_jacobi_beta(a, b, 96).expect("a rule");
            assert!(rule
                .iter()
                .all(|&(y, w)| (0.0..=1.0).contains(&y) && w >= 0.0));
            let mut want = 1.0;
            for k in 0..40 {
                let got: f64 = rule.iter().map(|&(y, w)| w * y.powi(k)).sum();
                assert_rel(got, want, 1e-13);
                want *= (a + k as f64) / (a + b + k as f64);
            }
        }
    }

    #[test]
    fn gauss_jacobi_for_beta_1_1_is_gauss_legendre_on_the_unit_interval() {
        for n in [1, 2, 5, 16] {
            let jacobi = gauss_jacobi_beta(1.0, 1.0, n).expect("a rule");
            let legendre = gauss_legendre(n);
            assert_eq!(jacobi.len(), n);
            for (&(y, w), &(x, v)) in jacobi.iter().zip(&legendre) {
                assert!((y - 0.5 * (1.0 + x)).abs() < 1e-14, "n = {n}: {y} vs {x}");
                assert!((w - 0.5 * v).abs() < 1e-14, "n = {n}: {w} vs {v}");
            }
        }
    }

    #[test]
    fn gauss_jacobi_refuses_what_it_cannot_build() {
        assert!(gauss_jacobi_beta(2.0, 3.0, 0).is_none());
        // (a − 1)² overflows: the Jacobi matrix is not finite.
        assert!(gauss_jacobi_beta(1e300, 1.0, 96).is_none());
    }
}
