//! Special functions of the normal law: the density φ, the complementary error function erfc,
//! and normal tail probabilities and interval masses that keep their relative accuracy far out
//! in the tails (used for truncated normal laws).

/// 1/√(2π), the peak of the standard normal density.
pub const FRAC_1_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

/// Standard normal density φ(z) (0 at ±∞).
pub fn std_normal_pdf(z: f64) -> f64 {
    FRAC_1_SQRT_2PI * (-0.5 * z * z).exp()
}

/// Complementary error function, to a few ulp relative (a few 1e-15 for
/// large x, from the rounding of x² in e^(−x²)).
///
/// |x| < 1.5: erf by the everywhere-positive series
/// `erf x = 2/√π e^(−x²) Σ 2ⁿ x^(2n+1) / (1·3···(2n+1))`; x ≥ 1.5: the
/// continued fraction `erfc x = e^(−x²)/√π · 1/(x + ½/(x + 1/(x + 3/2/(x + …))))`
/// by the modified Lentz method.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 1.5 {
        let x2 = 2.0 * x * x;
        let mut term = x;
        let mut sum = x;
        let mut k = 0.0;
        // bounded: at most 200 terms (x < 1.5 needs fewer than 60)
        while term > 1e-17 * sum && k < 200.0 {
            k += 1.0;
            term *= x2 / (2.0 * k + 1.0);
            sum += term;
        }
        return 1.0 - std::f64::consts::FRAC_2_SQRT_PI * (-x * x).exp() * sum;
    }
    if x > 27.3 {
        return 0.0; // below the smallest subnormal
    }
    const TINY: f64 = 1e-300;
    let mut f = x;
    let mut c = x;
    let mut d = 0.0;
    for k in 1..10_000 {
        let a = 0.5 * k as f64;
        d = x + a * d;
        if d == 0.0 {
            d = TINY;
        }
        d = 1.0 / d;
        c = x + a / c;
        if c == 0.0 {
            c = TINY;
        }
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-x * x).exp() / (f * std::f64::consts::PI.sqrt())
}

/// Upper tail of the standard normal, P(Z > z).
pub fn normal_upper_tail(z: f64) -> f64 {
    0.5 * erfc(z * std::f64::consts::FRAC_1_SQRT_2)
}

/// P(α < Z < β) for a standard normal Z, computed from the tails so that
/// small masses keep their relative accuracy.
pub fn normal_mass(alpha: f64, beta: f64) -> f64 {
    if alpha >= 0.0 {
        normal_upper_tail(alpha) - normal_upper_tail(beta)
    } else if beta <= 0.0 {
        normal_upper_tail(-beta) - normal_upper_tail(-alpha)
    } else {
        1.0 - normal_upper_tail(-alpha) - normal_upper_tail(beta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::assert_rel;

    #[test]
    fn erfc_matches_reference_values() {
        // Reference: CPython math.erfc (correctly rounded to ~1 ulp).
        for (x, want) in [
            (0.0, 1.0),
            (0.1, 0.8875370839817152),
            (0.5, 0.4795001221869535),
            (1.0, 0.15729920705028513),
            (1.4999, 0.03390674833770473),
            (1.5, 0.033894853524689274),
            (2.0, 0.004677734981047265),
            (3.0, 2.2090496998585438e-05),
            (5.0, 1.5374597944280351e-12),
            (10.0, 2.088487583762545e-45),
            (26.0, 5.663192408856143e-296),
            (-1.0, 1.842700792949715),
            (-3.0, 1.9999779095030015),
        ] {
            let tol = if x > 4.0 { 1e-14 } else { 2e-15 };
            assert_rel(erfc(x), want, tol);
        }
        assert_eq!(erfc(f64::INFINITY), 0.0);
        assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
        assert_rel(normal_mass(-1.0, 1.0), 0.6826894921370859, 1e-15);
        assert_rel(normal_mass(f64::NEG_INFINITY, f64::INFINITY), 1.0, 1e-16);
    }

    #[test]
    fn erfc_more_reference_values_and_edges() {
        // Reference: CPython math.erfc.
        assert_rel(erfc(0.3), 0.6713732405408726, 2e-15);
        assert_rel(erfc(4.0), 1.541725790028002e-08, 1e-14);
        assert_rel(erfc(20.0), 5.3958656116079005e-176, 1e-14);
        // Beyond 27.3 the value is below the smallest subnormal.
        assert_eq!(erfc(30.0), 0.0);
        assert!(erfc(f64::NAN).is_nan());
        // erfc(−x) = 2 − erfc(x).
        for x in [0.2, 1.2, 1.7, 6.0] {
            assert_eq!(erfc(-x), 2.0 - erfc(x));
        }
    }

    #[test]
    fn normal_density_and_tails_match_reference_values() {
        assert_eq!(std_normal_pdf(0.0), FRAC_1_SQRT_2PI);
        assert_rel(std_normal_pdf(1.0), 0.24197072451914337, 1e-15);
        assert_eq!(std_normal_pdf(f64::INFINITY), 0.0);
        assert_eq!(std_normal_pdf(f64::NEG_INFINITY), 0.0);
        // Reference: 0.5·erfc(z/√2) in CPython.
        assert_eq!(normal_upper_tail(0.0), 0.5);
        assert_rel(normal_upper_tail(1.96), 0.024997895148220435, 1e-14);
        assert_rel(normal_upper_tail(-2.0), 0.9772498680518208, 1e-15);
        assert_rel(normal_upper_tail(10.0), 7.619853024160593e-24, 1e-13);
        assert_eq!(normal_upper_tail(f64::INFINITY), 0.0);
    }

    #[test]
    fn small_normal_masses_keep_their_relative_accuracy() {
        // P(8 < Z < 9) is 6.2e-16: a difference of CDF values near 1 would lose it entirely.
        let want = 6.219831985865866e-16;
        assert_rel(normal_mass(8.0, 9.0), want, 1e-13);
        assert_rel(normal_mass(-9.0, -8.0), want, 1e-13);
        assert_eq!(normal_mass(2.0, 2.0), 0.0);
        assert_rel(normal_mass(0.0, f64::INFINITY), 0.5, 1e-16);
        assert_rel(normal_mass(f64::NEG_INFINITY, 0.0), 0.5, 1e-16);
    }
}
