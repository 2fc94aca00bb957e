//! Numerical building blocks with no knowledge of the lattice: special functions of the normal
//! law ([`special`]), quadrature rules ([`quadrature`]) and a symmetric tridiagonal
//! eigen-solver ([`eigen`]). The noise module uses them for the exact statistics of its laws.

pub mod eigen;
pub mod quadrature;
pub mod special;
