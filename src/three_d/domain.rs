//! Which sites each layer of a 3D lattice holds: a slab's fixed index cell, a cone's disc.
//!
//! A layer's sites are given as rows: row `j` (from `j0`) holds the sites `lo[j] ≤ i < hi[j]`
//! (`lo = hi`: none). [`Rows`] is also what the engine uses for a layer's active window.

use super::geometry::Geometry;
use crate::scenario::three_d::{Lattice3d, Sides3d};

/// Rows of sites: row `j0 + r` holds `lo[r] ≤ i < hi[r]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rows {
    /// The first row's `j`.
    pub j0: i64,
    /// First `i` of each row.
    pub lo: Vec<i64>,
    /// One past the last `i` of each row.
    pub hi: Vec<i64>,
}

impl Rows {
    /// Empty rows with room for `rows` rows (no allocation while they fit).
    pub fn with_capacity(rows: usize) -> Rows {
        Rows {
            j0: 0,
            lo: Vec::with_capacity(rows),
            hi: Vec::with_capacity(rows),
        }
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.lo.len()
    }
    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.lo.is_empty()
    }
    /// The range of row `j` (empty if outside).
    pub fn range(&self, j: i64) -> (i64, i64) {
        let r = j - self.j0;
        if r < 0 || r >= self.len() as i64 {
            return (0, 0);
        }
        let r = r as usize;
        (self.lo[r], self.hi[r])
    }
    /// Number of sites.
    pub fn sites(&self) -> usize {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(l, h)| (h - l).max(0) as usize)
            .sum()
    }
    /// `[i_min, i_max)` over the non-empty rows (`(0, 0)` if none).
    pub fn i_bounds(&self) -> (i64, i64) {
        let mut b = (i64::MAX, i64::MIN);
        for (l, h) in self.lo.iter().zip(&self.hi) {
            if h > l {
                b = (b.0.min(*l), b.1.max(*h));
            }
        }
        if b.0 > b.1 {
            (0, 0)
        } else {
            b
        }
    }
    /// Empty these rows, keeping their room.
    pub fn clear(&mut self) {
        self.lo.clear();
        self.hi.clear();
    }
    /// Make these rows a copy of `other` (no allocation while it fits).
    pub fn copy_from(&mut self, other: &Rows) {
        self.clear();
        self.j0 = other.j0;
        self.lo.extend_from_slice(&other.lo);
        self.hi.extend_from_slice(&other.hi);
    }
    /// Widen row `j` to hold `[lo, hi)` (rows are added at either end as needed).
    pub fn include(&mut self, j: i64, lo: i64, hi: i64) {
        if hi <= lo {
            return;
        }
        if self.is_empty() {
            self.j0 = j;
            self.lo.push(lo);
            self.hi.push(hi);
            return;
        }
        while j < self.j0 {
            self.lo.insert(0, 0);
            self.hi.insert(0, 0);
            self.j0 -= 1;
        }
        while j >= self.j0 + self.len() as i64 {
            self.lo.push(0);
            self.hi.push(0);
        }
        let r = (j - self.j0) as usize;
        if self.hi[r] <= self.lo[r] {
            self.lo[r] = lo;
            self.hi[r] = hi;
        } else {
            self.lo[r] = self.lo[r].min(lo);
            self.hi[r] = self.hi[r].max(hi);
        }
    }
}

/// The sites of every layer of a 3D lattice.
#[derive(Clone, Debug, PartialEq)]
pub struct Domain3d {
    /// The geometry.
    pub geometry: Geometry,
    /// Number of layers.
    pub layers: usize,
    shape: Shape,
}

#[derive(Clone, Debug, PartialEq)]
enum Shape {
    /// Index cell `[−c, W − c)²` on every layer, `c = W / 2`.
    Slab { width: i64, periodic: bool },
    /// Sites within `χ (n + ½)` of the axis.
    Cone { chi: f64 },
}

impl Domain3d {
    /// The domain of a 3D lattice with the rule's bond reach.
    pub fn new(lattice: &Lattice3d, reach: f64) -> Domain3d {
        let geometry = Geometry::new(lattice.stacking(), reach);
        let shape = match lattice {
            Lattice3d::Slab3d { width, sides, .. } => Shape::Slab {
                width: *width as i64,
                periodic: *sides == Sides3d::Periodic,
            },
            Lattice3d::Cone { surface_slope, .. } => Shape::Cone {
                chi: *surface_slope,
            },
        };
        Domain3d {
            geometry,
            layers: lattice.layers(),
            shape,
        }
    }

    /// Whether forces leaving the side wrap around (a periodic slab).
    pub fn periodic(&self) -> Option<i64> {
        match self.shape {
            Shape::Slab {
                width,
                periodic: true,
            } => Some(width),
            _ => None,
        }
    }

    /// The cone's χ (None for a slab).
    pub fn cone_slope(&self) -> Option<f64> {
        match self.shape {
            Shape::Cone { chi } => Some(chi),
            Shape::Slab { .. } => None,
        }
    }

    /// The first index of a slab's cell (`−W/2`; 0 for a cone).
    pub fn slab_origin(&self) -> i64 {
        match self.shape {
            Shape::Slab { width, .. } => -(width / 2),
            Shape::Cone { .. } => 0,
        }
    }

    /// The cone's radius at layer `n`, with the tolerance that keeps a site on the surface in.
    fn radius(chi: f64, n: usize) -> f64 {
        let r = chi * (n as f64 + 0.5);
        r * (1.0 + 1e-12) + 1e-12
    }

    /// The sites of layer `n` into `out`.
    pub fn layer(&self, n: usize, out: &mut Rows) {
        out.clear();
        match self.shape {
            Shape::Slab { width, .. } => {
                let c = width / 2;
                out.j0 = -c;
                for _ in 0..width {
                    out.lo.push(-c);
                    out.hi.push(width - c);
                }
            }
            Shape::Cone { chi } => {
                let g = &self.geometry;
                let big_r = Self::radius(chi, n);
                let s = g.offset(n);
                let a2 = g.a2();
                let a = g.spacing;
                let j_lo = ((-big_r - s[1]) / a2[1]).ceil() as i64;
                let j_hi = ((big_r - s[1]) / a2[1]).floor() as i64;
                out.j0 = j_lo;
                for j in j_lo..=j_hi {
                    let y = s[1] + j as f64 * a2[1];
                    let half = (big_r * big_r - y * y).max(0.0).sqrt();
                    let shift = s[0] + j as f64 * a2[0];
                    let mut lo = ((-half - shift) / a).ceil() as i64;
                    let mut hi = ((half - shift) / a).floor() as i64 + 1;
                    // the rounding of the bounds: keep exactly the sites within the radius
                    let inside = |i: i64| {
                        let p = g.position(n, i, j);
                        p[0] * p[0] + p[1] * p[1] <= big_r * big_r
                    };
                    while lo < hi && !inside(lo) {
                        lo += 1;
                    }
                    while hi > lo && !inside(hi - 1) {
                        hi -= 1;
                    }
                    if hi <= lo {
                        lo = 0;
                        hi = 0;
                    }
                    out.lo.push(lo);
                    out.hi.push(hi);
                }
            }
        }
    }

    /// The most rows and the largest bounding box (rows × columns) any layer's sites span.
    pub fn max_extent(&self) -> (usize, usize) {
        let mut rows = Rows::default();
        // a slab's layers are all alike; a cone's grow with depth
        self.layer(self.layers.saturating_sub(1), &mut rows);
        let (lo, hi) = rows.i_bounds();
        (rows.len(), (hi - lo).max(0) as usize)
    }

    /// Total number of grains (sum over layers).
    pub fn grains(&self) -> u64 {
        let mut rows = Rows::default();
        match self.shape {
            Shape::Slab { width, .. } => (width * width) as u64 * self.layers as u64,
            Shape::Cone { .. } => (0..self.layers)
                .map(|n| {
                    self.layer(n, &mut rows);
                    rows.sites() as u64
                })
                .sum(),
        }
    }
}
