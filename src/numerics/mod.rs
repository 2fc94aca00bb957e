//! Numerical building blocks with no knowledge of the lattice: special functions of the normal
//! law ([`special`]), quadrature rules ([`quadrature`]) and a symmetric tridiagonal
//! eigen-solver ([`eigen`]). The noise module uses them for the exact statistics of its laws.

pub mod eigen;
pub mod ode;
pub mod quadrature;
pub mod special;

/// Whether `got` is within the relative tolerance `tol` of `want` (the tests' check).
#[cfg(test)]
pub(crate) fn rel_close(got: f64, want: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * want.abs().max(f64::MIN_POSITIVE)
}

/// Asserts [`rel_close`], naming the relative error when it fails.
#[cfg(test)]
#[track_caller]
pub(crate) fn assert_rel(got: f64, want: f64, tol: f64) {
    assert!(
        rel_close(got, want, tol),
        "got {got:e}, want {want:e}, relative error {:e} > {tol:e}",
        ((got - want) / want).abs()
    );
}
