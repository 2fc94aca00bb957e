//! One part of a domain: the extent of its rows, what lies beyond their ends, and where its
//! sites sit (own and real coordinates).

use super::{Row, SITE_EPS};
use crate::rules::LatticeShape;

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
        /// Whether the part starts at the centreline (half domain, or a half of a poured silo).
        from_centre: bool,
        /// A heap on top (silos): sites also satisfy `|x| ≤ χ n + spacing/2`, `χ` given here;
        /// where a row ends inside the box, beyond it lies the heap's free surface.
        cap: Option<f64>,
    },
}

/// One region of a wedge part's rows (a stratum's core or its mantle, `lattice.strata[k].core`):
/// the sites at own x < w(n) (the core) or at own x ≥ w(n) (the mantle), w(n) = `w0` + `slope`·n.
/// A bond of a region's grain that lands beyond the region's edge, inside the pile, is not the
/// region's: the engine hands it to the other region's lattice (docs/strata.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// Half-width at layer 0.
    pub w0: f64,
    /// Growth of the half-width per layer.
    pub slope: f64,
    /// The core (x < w) rather than the mantle (x ≥ w).
    pub core: bool,
}

impl Band {
    /// The half-width at layer `n`.
    pub fn at(&self, n: usize) -> f64 {
        self.w0 + self.slope * n as f64
    }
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
    /// The region of the rows this part holds (a stratum with a core); None: all of them.
    pub band: Option<Band>,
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

    /// The sites of layer `n`: those of the part's extent ([`Part::full_row`]), cut to its
    /// [`Band`] if it has one: the core holds x < w, the mantle x ≥ w, but a core that reaches
    /// the free surface of a wedge (w ≥ χ n) holds the whole layer. A centre grain (x = 0)
    /// belongs to the core unless the core's half-width is 0.
    pub fn row(&self, n: usize) -> Row {
        let r = self.full_row(n);
        let Some(b) = self.band else {
            return r;
        };
        let w = b.at(n);
        // the first site at or beyond x = w
        let eps = SITE_EPS * self.shape.spacing;
        let mut cut = ((w - self.x_own(n, 0)) / self.shape.spacing - SITE_EPS).ceil() as i64;
        let active = b.w0 > 0.0 || b.slope > 0.0; // a core of half-width 0 holds nothing
        if let Extent::Wedge { chi } = self.extent {
            if active && w >= chi * n as f64 - eps {
                // a core that reaches the free surface holds the whole layer (the apex too)
                cut = cut.max(r.hi);
            }
        }
        if b.core {
            let hi = r.hi.min(cut.max(r.lo));
            Row {
                lo: r.lo,
                hi,
                centre: r.centre && hi > r.lo,
            }
        } else if active && cut > r.lo {
            let lo = cut;
            Row {
                lo,
                hi: r.hi.max(lo),
                centre: false,
            }
        } else {
            r
        }
    }

    /// Whether a deposit on site `t` of layer `n`, beyond the row's ends, lands on the other
    /// region of a banded part (inside the pile, across the core's edge) rather than beyond the
    /// part's own ends (centreline, free surface).
    pub fn across_band(&self, n: usize, t: i64) -> bool {
        let Some(b) = self.band else {
            return false;
        };
        let r = self.row(n);
        if b.core {
            t >= r.hi && t < self.full_row(n).hi
        } else {
            t < r.lo && (b.w0 > 0.0 || b.slope > 0.0)
        }
    }

    /// Whether the row of layer `n` ends short of the free surface, cut by a core's edge.
    pub fn cut_high(&self, n: usize) -> bool {
        self.band.is_some_and(|b| b.core) && self.row(n).hi < self.full_row(n).hi
    }

    /// The own-x interval of layer `n` a banded part's region covers (the coarse-grained
    /// field's fill): the core `[0, min(w, e))`, the mantle `[min(w, e), e)`, e the pile's
    /// edge half a spacing beyond the outermost grain of the full row. None without a band.
    pub fn band_cover(&self, n: usize) -> Option<(f64, f64)> {
        let b = self.band?;
        let full = self.full_row(n);
        if full.is_empty() {
            return Some((0.0, 0.0));
        }
        let e = self.x_own(n, full.hi - 1) + 0.5 * self.shape.spacing;
        let w = b.at(n).max(0.0).min(e);
        Some(if b.core { (0.0, w) } else { (w, e) })
    }

    /// The sites of layer `n` of the part's extent (without its band).
    pub fn full_row(&self, n: usize) -> Row {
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
                cap,
            } => {
                let (mut lo, centre) = if from_centre {
                    let lo = (v(0.0) - SITE_EPS).ceil() as i64;
                    (lo, self.x_own(n, lo).abs() <= SITE_EPS * s)
                } else {
                    ((v(xmin) + SITE_EPS).floor() as i64 + 1, false)
                };
                let mut hi = (v(xmax) - SITE_EPS).ceil() as i64;
                if let Some(chi) = cap {
                    let edge = chi * n as f64 + 0.5 * s;
                    hi = hi.min((v(edge) + SITE_EPS).floor() as i64 + 1);
                    if !from_centre {
                        lo = lo.max((v(-edge) - SITE_EPS).ceil() as i64);
                    }
                }
                Row { lo, hi, centre }
            }
        }
    }

    /// Whether site `t` of layer `n`, beyond one end of that layer's row, lies behind a wall
    /// (`high`: the high-x end) rather than beyond a heap's free surface. Always true for a box
    /// without a heap (its rows end at the walls).
    pub fn past_wall(&self, n: usize, t: i64, high: bool) -> bool {
        match self.extent {
            Extent::Box {
                xmin,
                xmax,
                cap: Some(_),
                ..
            } => {
                let x = self.x_own(n, t);
                let eps = SITE_EPS * self.shape.spacing;
                if high {
                    x >= xmax - eps
                } else {
                    x <= xmin + eps
                }
            }
            _ => true,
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
