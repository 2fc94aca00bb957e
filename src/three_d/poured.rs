//! Poured cones (issue 18 item 2): an asymmetric texture oriented by each grain's azimuth, on
//! triangular (ABC) layers of unit in-plane spacing, with the bonds that land between grains
//! shared among the grains around their landing points.
//!
//! **The rule on one grain.** A grain at horizontal position `p ≠ 0` has the local frame
//! `e_r = p/|p|` (outward), `e_φ` (90° anticlockwise from it). Its three bonds reach, per layer,
//! the horizontal vectors (in that frame)
//!
//! `b₀ = (tR, 0)`, `b± = (−tL, ±s)`, `s = √(tL (tL + tR))`, `tR = tan θR`, `tL = tan θL`,
//!
//! one outward in the meridional plane at θR, two inward whose meridional projection is at θL,
//! placed symmetrically about it. A bond carries the force `g_k (b_k, 1)`; the force `F` on the
//! grain (what arrives from above plus its weight) fixes the three `g_k` by a 3 × 3 linear
//! system whose determinant is `2 s (tR + tL) > 0` for every azimuth: the rule is determinate,
//! and its solution is closed-form (`F_r`, `F_φ` the components on `e_r`, `e_φ`):
//!
//! `g₀ = (tL F_z + F_r)/(tR + tL)`, `g± = ½ [(tR F_z − F_r)/(tR + tL) ± F_φ/s]`.
//!
//! **Its continuum.** With `σ ∝ Σ g_k m_k m_kᵀ`, `m_k = (b_k, 1)`, and axisymmetry (`F_φ = 0`,
//! `g₊ = g₋`), the three `g_k` give `σrr = tL tR σzz + (tR − tL) σrz`: exactly the 2D asymmetric
//! rule's OSL closure in the meridional plane (`OslModel::asymmetric(θL, θR)`; for the FPA
//! preset `fpa_closure(φ)`), with characteristics `dr/dz = tR` and `−tL` (the bonds'
//! meridional projections). The hoop stress is `σφφ = s² (tR σzz − σrz)/(tR + tL)`; the choice
//! `s² = tL (tL + tR)` is the one that makes `σφφ = σrr` on the axis (`σrz = 0` there), the
//! condition for a regular axis (docs/cone-theory.md), and gives the hoop closure
//! `σφφ = η σzz − tL σrz` (`Hoop::Linear(−tL)`). Any other `s` is determinate as well but
//! leaves the continuum a singular hoop force on the axis.
//!
//! **The axis.** A grain on the axis (`|p| < 1e−9`: every third layer of the ABC stacking has
//! one) has no outward direction. It takes the mean of the rule in the three frames whose
//! `e_r` are the stacking's bond azimuths `u_k` (−90°, 30°, 150°): nine bonds of a third each,
//! which keeps the lattice's three-fold symmetry about the axis and conserves force and moment.
//!
//! **Landing between grains.** A bond from a grain at `p` of layer `n` lands at `q = p + b_k` in
//! layer `n + 1`, in general not on a site. Its force goes to the three sites of the triangle of
//! layer `n + 1` that holds `q`, with the barycentric weights of `q` (`Σ w = 1`, `Σ w x = q`):
//! force and both first moments are conserved exactly. Where a vertex of that triangle is not a
//! site of the layer (the cone's rim; the first layers, where the inward bonds reach past the
//! small disc), the weights are renormalised over the vertices that are sites (force conserved,
//! its lever arm moved by less than one spacing; the force so moved is booked as
//! [`PouredStats::rim_fz`]), and a bond with no vertex on a site escapes (booked in `lost`).
//! Sharing is a linear interpolation: it adds a numerical spreading, a random-walk width
//! growing as the square root of the depth (measured in docs/cones.md).

use super::domain::{Domain3d, Rows};
use super::engine::{Base3, Loading, Outcome3d};
use super::geometry::Geometry;

/// In-plane grain spacing of a poured cone's layers (layer spacings).
pub const POURED_SPACING: f64 = 1.0;

/// The azimuth-oriented asymmetric rule of a poured cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PouredRule {
    /// `tan θR`: the outward bond's reach per layer.
    pub tr: f64,
    /// `tan θL`: the inward bonds' meridional reach per layer.
    pub tl: f64,
    /// The inward bonds' sideways reach `s = √(tL (tL + tR))`.
    pub s: f64,
}

/// What the sharing of a poured cone's bonds did at the rim.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PouredStats {
    /// Vertical force whose share was moved onto the sites of its landing triangle because a
    /// vertex was not a site (force conserved, first moment not).
    pub rim_fz: f64,
    /// Bonds whose landing triangle had a vertex off the layer's sites.
    pub rim_bonds: u64,
}

impl PouredRule {
    /// The rule with the inward bonds at `theta_l` and the outward bond at `theta_r` (radians).
    pub fn new(theta_l: f64, theta_r: f64) -> PouredRule {
        let (tl, tr) = (theta_l.tan(), theta_r.tan());
        PouredRule {
            tr,
            tl,
            s: (tl * (tl + tr)).sqrt(),
        }
    }

    /// The bonds' horizontal reach vectors in the local frame `(e_r, e_φ)`.
    pub fn local_bonds(&self) -> [[f64; 2]; 3] {
        [[self.tr, 0.0], [-self.tl, self.s], [-self.tl, -self.s]]
    }

    /// The vertical components `g_k` the three bonds carry for the force `(F_r, F_φ, F_z)` in
    /// the local frame.
    #[inline]
    pub fn split_local(&self, fr: f64, fp: f64, fz: f64) -> [f64; 3] {
        let d = self.tr + self.tl;
        let g0 = (self.tl * fz + fr) / d;
        let m = (self.tr * fz - fr) / d;
        let e = fp / self.s;
        [g0, 0.5 * (m + e), 0.5 * (m - e)]
    }

    /// The hoop coefficient ν of the rule's continuum (`σφφ = η σzz + ν σrz`): `−tL`.
    pub fn hoop_nu(&self) -> f64 {
        -self.tl
    }
}

/// One layer's forces: a dense rectangle over the bounding box of its sites.
struct Layer {
    i0: i64,
    j0: i64,
    stride: usize,
    rows: usize,
    f: [Vec<f64>; 3],
}

impl Layer {
    fn new(cap: usize) -> Layer {
        Layer {
            i0: 0,
            j0: 0,
            stride: 0,
            rows: 0,
            f: std::array::from_fn(|_| vec![0.0; cap]),
        }
    }
    fn reset(&mut self, rows: &Rows) {
        let (lo, hi) = rows.i_bounds();
        self.i0 = lo;
        self.j0 = rows.j0;
        self.stride = (hi - lo).max(0) as usize;
        self.rows = rows.len();
        let n = self.stride * self.rows;
        for c in &mut self.f {
            c[..n].fill(0.0);
        }
    }
    #[inline]
    fn at(&self, i: i64, j: i64) -> usize {
        (j - self.j0) as usize * self.stride + (i - self.i0) as usize
    }
    #[inline]
    fn add(&mut self, k: usize, f: [f64; 3], w: f64) {
        self.f[0][k] += w * f[0];
        self.f[1][k] += w * f[1];
        self.f[2][k] += w * f[2];
    }
}

/// Where a horizontal point lands in layer `n`: the three sites of the triangle holding it and
/// its barycentric weights (`Σ w = 1`, `Σ w·position = q`).
pub fn landing(g: &Geometry, n: usize, q: [f64; 2]) -> [(i64, i64, f64); 3] {
    let s = g.offset(n);
    let a2 = g.a2();
    let jf = (q[1] - s[1]) / a2[1];
    let i_f = (q[0] - s[0] - jf * a2[0]) / g.spacing;
    let (i0, j0) = (i_f.floor(), jf.floor());
    let (fi, fj) = (i_f - i0, jf - j0);
    let (i0, j0) = (i0 as i64, j0 as i64);
    if fi + fj <= 1.0 {
        [(i0, j0, 1.0 - fi - fj), (i0 + 1, j0, fi), (i0, j0 + 1, fj)]
    } else {
        [
            (i0 + 1, j0, 1.0 - fj),
            (i0, j0 + 1, 1.0 - fi),
            (i0 + 1, j0 + 1, fi + fj - 1.0),
        ]
    }
}

/// Propagate a poured cone's loads through every layer of `domain` (a cone of unit-spacing
/// triangular layers) with `rule`.
pub fn propagate_poured(
    domain: &Domain3d,
    rule: &PouredRule,
    loading: &Loading,
) -> (Outcome3d, PouredStats) {
    let g = domain.geometry;
    let layers = domain.layers;
    let (max_rows, max_cols) = domain.max_extent();
    let cap = (max_rows + 2) * (max_cols + 2);
    let mut cur = Layer::new(cap);
    let mut next = Layer::new(cap);
    let mut dom = Rows::with_capacity(max_rows + 2);
    let mut dom_next = Rows::with_capacity(max_rows + 2);
    let mut out = Outcome3d {
        grains: domain.grains(),
        ..Outcome3d::default()
    };
    let mut stats = PouredStats::default();
    let loads = &loading.loads;
    let mut next_load = 0;
    let bonds = rule.local_bonds();
    let axis_frames: [[f64; 2]; 3] = std::array::from_fn(|k| g.bond_direction(k));
    domain.layer(0, &mut dom);
    cur.reset(&dom);
    for n in 0..layers {
        while next_load < loads.len() && loads[next_load].layer == n {
            let l = loads[next_load];
            let k = cur.at(l.i, l.j);
            cur.add(k, l.f, 1.0);
            next_load += 1;
        }
        let extra = loading.weight + if n == 0 { loading.overload } else { 0.0 };
        let sites = dom.sites();
        out.visited += sites as u64;
        out.applied[2] += extra * sites as f64;
        if n + 1 == layers {
            record_base(&g, n, &dom, &cur, extra, &mut out.base);
            break;
        }
        domain.layer(n + 1, &mut dom_next);
        next.reset(&dom_next);
        for r in 0..dom.len() {
            let j = dom.j0 + r as i64;
            for i in dom.lo[r]..dom.hi[r] {
                let k = cur.at(i, j);
                let f = [cur.f[0][k], cur.f[1][k], cur.f[2][k] + extra];
                if f == [0.0; 3] {
                    continue;
                }
                let p = g.position(n, i, j);
                let rad = (p[0] * p[0] + p[1] * p[1]).sqrt();
                if rad > 1e-9 {
                    let e = [p[0] / rad, p[1] / rad];
                    deposit_frame(
                        &g, n, p, e, f, rule, &bonds, &dom_next, &mut next, &mut out, &mut stats,
                    );
                } else {
                    let third = f.map(|v| v / 3.0);
                    for e in axis_frames {
                        deposit_frame(
                            &g, n, p, e, third, rule, &bonds, &dom_next, &mut next, &mut out,
                            &mut stats,
                        );
                    }
                }
            }
        }
        std::mem::swap(&mut cur, &mut next);
        std::mem::swap(&mut dom, &mut dom_next);
    }
    for l in loads {
        for (s, f) in out.applied.iter_mut().zip(l.f) {
            *s += f;
        }
    }
    (out, stats)
}

/// Split the force `f` of the grain at `p` (layer `n`) in the frame whose outward direction is
/// `e`, and share each bond's force among the sites around its landing point in layer `n + 1`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn deposit_frame(
    g: &Geometry,
    n: usize,
    p: [f64; 2],
    e: [f64; 2],
    f: [f64; 3],
    rule: &PouredRule,
    bonds: &[[f64; 2]; 3],
    dom_next: &Rows,
    next: &mut Layer,
    out: &mut Outcome3d,
    stats: &mut PouredStats,
) {
    let fr = f[0] * e[0] + f[1] * e[1];
    let fp = -f[0] * e[1] + f[1] * e[0];
    let gk = rule.split_local(fr, fp, f[2]);
    for (b, gv) in bonds.iter().zip(gk) {
        if gv == 0.0 {
            continue;
        }
        let h = [b[0] * e[0] - b[1] * e[1], b[0] * e[1] + b[1] * e[0]];
        let force = [gv * h[0], gv * h[1], gv];
        let q = [p[0] + h[0], p[1] + h[1]];
        let tri = landing(g, n + 1, q);
        let mut present = 0.0;
        let mut all = true;
        for &(ti, tj, w) in &tri {
            let (lo, hi) = dom_next.range(tj);
            if (lo..hi).contains(&ti) {
                present += w;
            } else if w != 0.0 {
                all = false;
            }
        }
        if all {
            for &(ti, tj, w) in &tri {
                if w != 0.0 {
                    let k = next.at(ti, tj);
                    next.add(k, force, w);
                }
            }
            continue;
        }
        stats.rim_bonds += 1;
        if present <= 0.0 {
            for (s, v) in out.lost.iter_mut().zip(force) {
                *s += v;
            }
            continue;
        }
        stats.rim_fz += force[2].abs() * (1.0 - present);
        for &(ti, tj, w) in &tri {
            let (lo, hi) = dom_next.range(tj);
            if w > 0.0 && (lo..hi).contains(&ti) {
                let k = next.at(ti, tj);
                next.add(k, force, w / present);
            }
        }
    }
}

/// The base layer's forces on the floor, site by site.
fn record_base(g: &Geometry, n: usize, dom: &Rows, cur: &Layer, extra: f64, base: &mut Base3) {
    let sites = dom.sites();
    for v in [
        &mut base.x,
        &mut base.y,
        &mut base.fx,
        &mut base.fy,
        &mut base.fz,
    ] {
        v.clear();
        v.reserve(sites);
    }
    for r in 0..dom.len() {
        let j = dom.j0 + r as i64;
        for i in dom.lo[r]..dom.hi[r] {
            let p = g.position(n, i, j);
            let k = cur.at(i, j);
            base.x.push(p[0]);
            base.y.push(p[1]);
            base.fx.push(cur.f[0][k]);
            base.fy.push(cur.f[1][k]);
            base.fz.push(cur.f[2][k] + extra);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::three_d::Stacking;

    /// The split reproduces the force: Σ g_k (b_k, 1) = F, for a general force in the frame;
    /// a force along a bond goes down that bond alone.
    #[test]
    fn the_split_is_the_force_balance_and_passes_a_bond_force_on() {
        let rule = PouredRule::new(60f64.to_radians(), 30f64.to_radians());
        let b = rule.local_bonds();
        for f in [
            [0.3, -0.2, 1.7],
            [rule.tr, 0.0, 1.0],
            [-rule.tl, rule.s, 1.0],
        ] {
            let g = rule.split_local(f[0], f[1], f[2]);
            let back = [
                (0..3).map(|k| g[k] * b[k][0]).sum::<f64>(),
                (0..3).map(|k| g[k] * b[k][1]).sum::<f64>(),
                g.iter().sum::<f64>(),
            ];
            for c in 0..3 {
                assert!((back[c] - f[c]).abs() < 1e-14, "{f:?}: {back:?}");
            }
        }
        let g = rule.split_local(rule.tr, 0.0, 1.0);
        assert!((g[0] - 1.0).abs() < 1e-15 && g[1].abs() < 1e-15 && g[2].abs() < 1e-15);
        let g = rule.split_local(-rule.tl, -rule.s, 1.0);
        assert!((g[2] - 1.0).abs() < 1e-15 && g[0].abs() < 1e-15 && g[1].abs() < 1e-15);
    }

    /// The rule's meridional stress is the 2D asymmetric closure and its hoop stress
    /// `η σzz − tL σrz` (both checked from `Σ g_k m_k m_kᵀ` for axisymmetric forces).
    #[test]
    fn the_continuum_closure_is_the_asymmetric_one_with_a_regular_hoop() {
        let (tl_deg, tr_deg) = (61.5f64, 28.5f64);
        let rule = PouredRule::new(tl_deg.to_radians(), tr_deg.to_radians());
        let b = rule.local_bonds();
        let m = crate::continuum::OslModel::asymmetric(tl_deg.to_radians(), tr_deg.to_radians());
        for (fr, fz) in [(0.0, 1.0), (0.4, 1.0), (-0.3, 2.0)] {
            let g = rule.split_local(fr, 0.0, fz);
            let szz: f64 = g.iter().sum();
            let srz: f64 = (0..3).map(|k| g[k] * b[k][0]).sum();
            let srr: f64 = (0..3).map(|k| g[k] * b[k][0] * b[k][0]).sum();
            let spp: f64 = (0..3).map(|k| g[k] * b[k][1] * b[k][1]).sum();
            assert!((srr - (m.eta * szz + m.mu * srz)).abs() < 1e-13);
            assert!((spp - (m.eta * szz + rule.hoop_nu() * srz)).abs() < 1e-13);
        }
    }

    /// Barycentric weights: non-negative, sum 1, first moment the landing point, vertices a
    /// triangle of the layer.
    #[test]
    fn landing_weights_conserve_force_and_moment() {
        let g = Geometry::new(Stacking::Triangular, POURED_SPACING / 3f64.sqrt());
        for n in 0..3 {
            for q in [[0.0, 0.0], [0.37, -1.91], [-5.5, 2.25], [10.01, 7.3]] {
                let t = landing(&g, n, q);
                let sw: f64 = t.iter().map(|v| v.2).sum();
                assert!((sw - 1.0).abs() < 1e-14);
                let mut m = [0.0, 0.0];
                for &(i, j, w) in &t {
                    assert!(w >= -1e-15, "{w}");
                    let p = g.position(n, i, j);
                    m[0] += w * p[0];
                    m[1] += w * p[1];
                    assert!((p[0] - q[0]).hypot(p[1] - q[1]) <= g.spacing + 1e-12);
                }
                assert!((m[0] - q[0]).abs() < 1e-12 && (m[1] - q[1]).abs() < 1e-12);
            }
        }
    }
}
