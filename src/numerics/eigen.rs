//! Eigenvalues of a symmetric tridiagonal matrix, with the first components of the normalised
//! eigenvectors (what the Golub–Welsch construction of Gauss quadrature rules needs).

/// Eigenvalues (left in `d`) of the symmetric tridiagonal matrix with
/// diagonal `d` and off-diagonal `e` (`e[i]` between rows i and i+1), by
/// implicit QL with Wilkinson shifts; returns the first component of each
/// normalised eigenvector, in the order of the eigenvalues in `d` (not sorted; the signs
/// of the components are arbitrary).
///
/// `e` must be as long as `d`; its last entry is not part of the matrix and, like the rest of
/// `e`, is overwritten (used as workspace).
///
/// `None` if `d` is empty, `e` is shorter than `d`, or the iteration does not converge within
/// 100 sweeps for some eigenvalue (in practice: a non-finite entry).
pub fn symmetric_tridiagonal_eigen(d: &mut [f64], e: &mut [f64]) -> Option<Vec<f64>> {
    let n = d.len();
    if n == 0 || e.len() < n {
        return None;
    }
    let mut z = vec![0.0; n];
    z[0] = 1.0;
    for l in 0..n {
        let mut iter = 0;
        loop {
            let mut m = l;
            while m + 1 < n {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() <= f64::EPSILON * dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            iter += 1;
            if iter > 100 {
                return None;
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = g.hypot(1.0);
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut deflated = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = f.hypot(g);
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    deflated = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                let zf = z[i + 1];
                z[i + 1] = s * z[i] + c * zf;
                z[i] = c * z[i] - s * zf;
            }
            if deflated {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    Some(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eigenvalues with their squared first components, sorted by eigenvalue.
    fn solve(d: &[f64], e: &[f64]) -> Vec<(f64, f64)> {
        let (mut d, mut e) = (d.to_vec(), e.to_vec());
        let z = symmetric_tridiagonal_eigen(&mut d, &mut e).expect("converges");
        let mut pairs: Vec<(f64, f64)> = d.iter().zip(&z).map(|(&l, &z)| (l, z * z)).collect();
        pairs.sort_by(|p, q| p.0.total_cmp(&q.0));
        pairs
    }

    #[test]
    fn second_difference_matrix_has_its_known_spectrum() {
        // tridiag(−1, 2, −1) of size n: λ_k = 2 − 2 cos(kπ/(n+1)), eigenvector components
        // √(2/(n+1)) sin(jkπ/(n+1)), so the first one squared is 2/(n+1) sin²(kπ/(n+1)).
        for n in [1usize, 2, 3, 10, 40] {
            let pairs = solve(&vec![2.0; n], &vec![-1.0; n]);
            let h = std::f64::consts::PI / (n + 1) as f64;
            for (k, &(l, z2)) in pairs.iter().enumerate() {
                let t = (k + 1) as f64 * h;
                assert!(
                    (l - (2.0 - 2.0 * t.cos())).abs() < 1e-14,
                    "n = {n}, k = {k}: {l}"
                );
                let want = 2.0 / (n + 1) as f64 * t.sin() * t.sin();
                assert!(
                    (z2 - want).abs() < 1e-14,
                    "n = {n}, k = {k}: {z2} vs {want}"
                );
            }
        }
    }

    #[test]
    fn two_by_two_matches_the_closed_form() {
        // [[1, 2], [2, −2]]: λ = (−1 ± 5)/2 = −3, 2; eigenvectors (1, −2)/√5 and (2, 1)/√5.
        let pairs = solve(&[1.0, -2.0], &[2.0, 0.0]);
        assert!((pairs[0].0 + 3.0).abs() < 1e-15 && (pairs[1].0 - 2.0).abs() < 1e-15);
        assert!((pairs[0].1 - 0.2).abs() < 1e-15 && (pairs[1].1 - 0.8).abs() < 1e-15);
    }

    #[test]
    fn a_diagonal_matrix_is_left_alone() {
        let mut d = vec![3.0, -1.0, 7.0];
        let mut e = vec![0.0; 3];
        let z = symmetric_tridiagonal_eigen(&mut d, &mut e).expect("converges");
        assert_eq!(d, [3.0, -1.0, 7.0]);
        assert_eq!(z, [1.0, 0.0, 0.0]);
    }

    #[test]
    fn trace_and_normalisation_are_preserved() {
        let d: Vec<f64> = (0..30).map(|i| (i as f64 * 0.7).sin() * 3.0).collect();
        let e: Vec<f64> = (0..30).map(|i| 0.5 + (i as f64 * 1.3).cos()).collect();
        let pairs = solve(&d, &e);
        let trace: f64 = d.iter().sum();
        let sum: f64 = pairs.iter().map(|p| p.0).sum();
        assert!((sum - trace).abs() < 1e-12, "{sum} vs {trace}");
        let norm: f64 = pairs.iter().map(|p| p.1).sum();
        assert!((norm - 1.0).abs() < 1e-14, "{norm}");
        // Σ λ_k z_k² is the (0, 0) entry of the matrix.
        let d00: f64 = pairs.iter().map(|p| p.0 * p.1).sum();
        assert!((d00 - d[0]).abs() < 1e-13, "{d00} vs {}", d[0]);
    }

    #[test]
    fn bad_input_gives_none_instead_of_a_panic() {
        assert!(symmetric_tridiagonal_eigen(&mut [], &mut []).is_none());
        assert!(symmetric_tridiagonal_eigen(&mut [1.0, 2.0], &mut [0.5]).is_none());
        let mut d = [1.0, f64::NAN, 2.0];
        assert!(symmetric_tridiagonal_eigen(&mut d, &mut [0.5, 0.5, 0.0]).is_none());
        // entries whose products overflow: the sweeps are bounded, so this ends (None or a
        // result), it never loops or panics
        for big in [1e308, f64::MAX, f64::INFINITY] {
            let mut d = [-big, big, 0.5 * big];
            let mut e = [big, big, 0.0];
            let _ = symmetric_tridiagonal_eigen(&mut d, &mut e);
        }
    }
}
