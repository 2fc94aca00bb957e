//! The geometry of a 3D stacking: where the sites of layer `n` are, and which sites of layer
//! `n + 1` a grain rests on.
//!
//! Lengths are in layer spacings (the vertical distance between layers is 1). A bond reaches
//! `reach = tan θ` sideways per layer.
//!
//! **Triangular (ABC) stacking.** Layer `n` is the triangular lattice `s_n + i·a₁ + j·a₂`,
//! `a₁ = (a, 0)`, `a₂ = (a/2, a√3/2)`, with `a = √3·reach` (so the three grains below sit at
//! `reach` from the vertical through a grain, at azimuths −90°, 30°, 150°: the unit vectors
//! `u₀ = (0, −1)`, `u₁ = (√3/2, ½)`, `u₂ = (−√3/2, ½)`). Each layer is shifted by `reach·u₀`
//! from the one above: `s_n = (n mod 3)·reach·u₀` (three shifts make a lattice vector,
//! `3·reach·u₀ = a₁ − 2a₂`: the ABC cycle). Grain `(i, j)` of layer `n` rests on
//! `(i, j)`, `(i, j+1)`, `(i−1, j+1)` of layer `n + 1` (bonds `u₀`, `u₁`, `u₂`), shifted by
//! `(1, −2)` when `n mod 3 = 2` (the cycle closing).
//!
//! **Square stacking.** Layer `n` is the square lattice `s_n + (i, j)·a`, `a = √2·reach`,
//! `s_n = (n mod 2)·(a/2, a/2)`: each grain rests on the four of the next layer at `(±a/2, ±a/2)`
//! (diagonal bonds, `u = (±1, ±1)/√2`): `(i, j)`, `(i+1, j)`, `(i, j+1)`, `(i+1, j+1)`, shifted
//! by `(−1, −1)` when `n` is even.

use crate::scenario::three_d::Stacking;

/// Index offsets of a grain's lower neighbours, in bond order (before the layer's shift).
const TRI_STENCIL: [(i64, i64); 3] = [(0, 0), (0, 1), (-1, 1)];
const SQUARE_STENCIL: [(i64, i64); 4] = [(0, 0), (1, 0), (0, 1), (1, 1)];

/// The geometry of a stacking with a given bond reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Triangular or square.
    pub stacking: Stacking,
    /// Horizontal reach of a bond per layer (`tan θ`).
    pub reach: f64,
    /// In-plane grain spacing `a`.
    pub spacing: f64,
}

impl Geometry {
    /// The geometry of `stacking` whose bonds reach `reach` sideways per layer.
    pub fn new(stacking: Stacking, reach: f64) -> Geometry {
        let spacing = match stacking {
            Stacking::Triangular => 3f64.sqrt() * reach,
            Stacking::Square => 2f64.sqrt() * reach,
        };
        Geometry {
            stacking,
            reach,
            spacing,
        }
    }

    /// Number of bonds (lower neighbours) per grain.
    pub fn bonds(&self) -> usize {
        self.stacking.bonds()
    }

    /// The horizontal area per grain of a layer (`σ = F / site_area`).
    pub fn site_area(&self) -> f64 {
        let a = self.spacing;
        match self.stacking {
            Stacking::Triangular => 3f64.sqrt() / 2.0 * a * a,
            Stacking::Square => a * a,
        }
    }

    /// The index offsets of the lower neighbours, bond by bond.
    pub fn stencil(&self) -> &'static [(i64, i64)] {
        match self.stacking {
            Stacking::Triangular => &TRI_STENCIL,
            Stacking::Square => &SQUARE_STENCIL,
        }
    }

    /// The index shift added to every bond from layer `n` to layer `n + 1`.
    pub fn shift(&self, n: usize) -> (i64, i64) {
        match self.stacking {
            Stacking::Triangular if n % 3 == 2 => (1, -2),
            Stacking::Triangular => (0, 0),
            Stacking::Square if n.is_multiple_of(2) => (-1, -1),
            Stacking::Square => (0, 0),
        }
    }

    /// Unit horizontal direction of bond `k`.
    pub fn bond_direction(&self, k: usize) -> [f64; 2] {
        let h = 3f64.sqrt() / 2.0;
        let d = 0.5f64.sqrt();
        match self.stacking {
            Stacking::Triangular => [[0.0, -1.0], [h, 0.5], [-h, 0.5]][k % 3],
            Stacking::Square => [[-d, -d], [d, -d], [-d, d], [d, d]][k % 4],
        }
    }

    /// The second lattice vector `a₂` (the first is `(a, 0)`).
    pub fn a2(&self) -> [f64; 2] {
        let a = self.spacing;
        match self.stacking {
            Stacking::Triangular => [a / 2.0, a * 3f64.sqrt() / 2.0],
            Stacking::Square => [0.0, a],
        }
    }

    /// The offset `s_n` of layer `n`.
    pub fn offset(&self, n: usize) -> [f64; 2] {
        match self.stacking {
            Stacking::Triangular => [0.0, -((n % 3) as f64) * self.reach],
            Stacking::Square => {
                let h = (n % 2) as f64 * self.spacing / 2.0;
                [h, h]
            }
        }
    }

    /// Position of site `(i, j)` of layer `n`.
    pub fn position(&self, n: usize, i: i64, j: i64) -> [f64; 2] {
        let s = self.offset(n);
        let a2 = self.a2();
        let (i, j) = (i as f64, j as f64);
        [s[0] + i * self.spacing + j * a2[0], s[1] + j * a2[1]]
    }

    /// The site of layer `n` nearest to `(x, y)`.
    pub fn nearest(&self, n: usize, x: f64, y: f64) -> (i64, i64) {
        let s = self.offset(n);
        let a2 = self.a2();
        let jf = (y - s[1]) / a2[1];
        let i_f = (x - s[0] - jf * a2[0]) / self.spacing;
        let (i0, j0) = (i_f.floor() as i64, jf.floor() as i64);
        let mut best = (i0, j0);
        let mut best_d = f64::INFINITY;
        for di in -1..=2 {
            for dj in -1..=2 {
                let p = self.position(n, i0 + di, j0 + dj);
                let d = (p[0] - x).powi(2) + (p[1] - y).powi(2);
                if d < best_d {
                    best_d = d;
                    best = (i0 + di, j0 + dj);
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every bond of every layer lands where the geometry says: `reach` sideways along its
    /// direction, for three layers of each stacking (the whole cycle).
    #[test]
    fn bonds_land_at_reach_along_their_directions() {
        for st in [Stacking::Triangular, Stacking::Square] {
            let g = Geometry::new(st, 0.7);
            for n in 0..6 {
                let (di, dj) = g.shift(n);
                for (k, (si, sj)) in g.stencil().iter().enumerate() {
                    let p = g.position(n, 3, -2);
                    let q = g.position(n + 1, 3 + di + si, -2 + dj + sj);
                    let u = g.bond_direction(k);
                    assert!(
                        (q[0] - p[0] - 0.7 * u[0]).abs() < 1e-12,
                        "{st:?} n={n} k={k}"
                    );
                    assert!(
                        (q[1] - p[1] - 0.7 * u[1]).abs() < 1e-12,
                        "{st:?} n={n} k={k}"
                    );
                }
            }
            assert_eq!(
                g.nearest(4, g.position(4, 5, 7)[0], g.position(4, 5, 7)[1]),
                (5, 7)
            );
        }
    }
}
