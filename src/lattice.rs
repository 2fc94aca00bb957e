//! Lattice geometry: which grains exist in each layer, where they sit, and what bounds them.
//!
//! The bond directions fix the lattice (Δx/Δz = tan θ per bond): a rule's [`LatticeShape`] gives the
//! spacing of grains within a layer and the drift from one layer to the next, so that every bond
//! ends on a grain. A domain is made of one or two *parts*:
//!
//! - a periodic slab or a walled slab: one part, in real coordinates;
//! - a wedge: a right part (x ≥ 0, real coordinates) and a left part (x ≤ 0) stored in mirrored
//!   coordinates (x → −x). Sieved: the left part runs the mirror image of the rule (so in real space
//!   it is the same rule and the same lattice). Poured: the left part runs the rule itself in mirrored
//!   coordinates, i.e. the mirror image in real space;
//! - `symmetry = "half"`: only the right part; its partner across x = 0 is itself (a frictionless
//!   symmetry wall).
//!
//! **Centreline.** A site exactly at x = 0 belongs to both parts: each part holds one half of that
//! grain (half its weight, half its load) and applies its own rule to that half, so the centre grain
//! is the average of the two rules and mirror symmetry is exact. After each layer the two halves are
//! re-balanced so each holds half of the grain's total force. A bond that crosses x = 0 ends at a
//! point of the partner part; if no grain of the partner sits there (poured asymmetric wedges, where
//! the two halves' lattices do not coincide) its force is shared between the two grains on either side
//! of that point in proportion to proximity (linear split), which conserves the force and its moment.
//! The footprint of this treatment is the band |x| < spacing, fixed in width, so its share of the pile
//! shrinks as 1/depth.

use crate::rules::LatticeShape;

/// Tolerance, in units of the spacing, for deciding that a position is on a site or a boundary.
pub const SITE_EPS: f64 = 1e-9;

/// What lies beyond the low-index end of a part's row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LowEnd {
    /// The centreline x = 0; beyond it is the partner part.
    Centre,
    /// A rigid wall.
    Wall,
}

/// What lies beyond the high-index end of a part's row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HighEnd {
    /// A rigid wall.
    Wall,
    /// The free surface of a pile (nothing may cross it).
    FreeSurface,
}

/// Extent of a part's rows in its own coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Extent {
    /// Every layer holds `width` sites, indices wrap around.
    Periodic {
        /// Sites per layer.
        width: usize,
    },
    /// Sites with `lo ≤ x ≤ chi · n` (wedge half; `lo` is 0).
    Wedge {
        /// Half-width gained per layer.
        chi: f64,
    },
    /// Sites strictly inside `(xmin, xmax)`, or `[0, xmax)` when `from_centre`.
    Box {
        /// Left wall.
        xmin: f64,
        /// Right wall.
        xmax: f64,
        /// Whether the part starts at the centreline (half domain).
        from_centre: bool,
    },
}

/// One part of a domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Part {
    /// Rule geometry in the part's own coordinates.
    pub shape: LatticeShape,
    /// Offset: site `a` of layer `n` is at own `x = x_off + n·drift + a·spacing`.
    pub x_off: f64,
    /// Whether own coordinates are mirrored (x_real = −x_own).
    pub mirrored: bool,
    /// Row extent.
    pub extent: Extent,
    /// Beyond the low end.
    pub low: LowEnd,
    /// Beyond the high end.
    pub high: HighEnd,
}

/// Index range `[lo, hi)` of a part's sites in one layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Row {
    /// First lattice index.
    pub lo: i64,
    /// One past the last lattice index.
    pub hi: i64,
    /// Whether site `lo` sits exactly on the centreline (a shared centre grain).
    pub centre: bool,
}

impl Row {
    /// Number of sites.
    pub fn len(&self) -> usize {
        (self.hi - self.lo).max(0) as usize
    }
    /// True when the row has no site.
    pub fn is_empty(&self) -> bool {
        self.hi <= self.lo
    }
}

impl Part {
    /// Own-space position of lattice site `a` in layer `n`.
    #[inline]
    pub fn x_own(&self, n: usize, a: i64) -> f64 {
        self.x_off + n as f64 * self.shape.drift + a as f64 * self.shape.spacing
    }

    /// Real-space position of lattice site `a` in layer `n` (periodic slabs wrap into the box).
    pub fn x_real(&self, n: usize, a: i64) -> f64 {
        let x = self.x_own(n, a);
        let x = match self.extent {
            Extent::Periodic { width } => {
                let l = width as f64 * self.shape.spacing;
                (x + 0.5 * l).rem_euclid(l) - 0.5 * l
            }
            _ => x,
        };
        if self.mirrored {
            -x
        } else {
            x
        }
    }

    /// The sites of layer `n`.
    pub fn row(&self, n: usize) -> Row {
        let s = self.shape.spacing;
        let base = self.x_off + n as f64 * self.shape.drift;
        let v = |x: f64| (x - base) / s;
        match self.extent {
            Extent::Periodic { width } => Row {
                lo: 0,
                hi: width as i64,
                centre: false,
            },
            Extent::Wedge { chi } => {
                let lo = (v(0.0) - SITE_EPS).ceil() as i64;
                let hi = (v(chi * n as f64) + SITE_EPS).floor() as i64 + 1;
                let centre = (self.x_own(n, lo)).abs() <= SITE_EPS * s;
                Row { lo, hi, centre }
            }
            Extent::Box {
                xmin,
                xmax,
                from_centre,
            } => {
                let (lo, centre) = if from_centre {
                    let lo = (v(0.0) - SITE_EPS).ceil() as i64;
                    (lo, self.x_own(n, lo).abs() <= SITE_EPS * s)
                } else {
                    ((v(xmin) + SITE_EPS).floor() as i64 + 1, false)
                };
                let hi = (v(xmax) - SITE_EPS).ceil() as i64;
                Row { lo, hi, centre }
            }
        }
    }

    /// Convert a force from own to real coordinates (or back: the map is its own inverse).
    #[inline]
    pub fn to_real(&self, f: [f64; 2]) -> [f64; 2] {
        if self.mirrored {
            [-f[0], f[1]]
        } else {
            f
        }
    }
}

/// Mirror a force vector (x → −x).
#[inline]
pub fn mirror(f: [f64; 2]) -> [f64; 2] {
    [-f[0], f[1]]
}
