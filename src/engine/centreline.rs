//! The centre-grain junction of a poured wedge (`lattice.centreline = "centre_grain"`): a bond
//! that crosses x = 0 hands its force to a virtual grain on the centreline, which splits it along
//! the two outward bond directions (its two halves' outward bonds, `(±tan θR, 1)`); each share
//! goes to the outward bond lines of its half, spread over them by depth.
//!
//! **Why by depth** (docs/continuum.md, "The centreline of a poured wedge"). In a two-neighbour
//! rule a force along a bond passes each grain unchanged, so each outward bond line of the fan
//! (site index `k` of a half's own lattice, `x = n tan θR + k s`) carries to the base what the
//! junction gave it. Line `k` leaves the centreline at depth `z_k = −k s / tan θR`, one line
//! every `s / tan θR` layers; inward lines arrive every `s / tan θL` layers. The crossing at depth
//! `ζ` (where its bond line meets x = 0) stands for the flux of the depth interval
//! `[ζ − s/(2 tan θL), ζ + s/(2 tan θL))`; line `k` owns `[z_k − s/(2 tan θR), z_k + s/(2 tan θR))`
//! (line 0, from the apex, also everything above). A crossing gives each line the overlap of the
//! two intervals, as a fraction of its own: the fractions sum to one (force conserved exactly,
//! the last share being the remainder), and every line receives the same share of a smooth flux
//! up to O(1/depth), whatever the phases of the two lattices. The moment is conserved only to
//! O(spacing × force) per crossing.
//!
//! A line that has not left the centreline yet (its first grain lies below the layer being
//! filled) has its share *held* ([`Held`]) and delivered to its first grain when it appears; at
//! the base, everything still held goes to the innermost grain of its half (the base cell
//! nearest x = 0 covers those depths). A recorded profile books the held forces on the same
//! grain (they are in flight at the centreline), so every profile carries the whole load above.
//!
//! The virtual grain's split is the continuum junction itself: a force `v` arriving from the
//! partner half (`v = B (tan θL, 1)` in the receiving half's coordinates) gives
//! `T = (v_z + v_x / tan θR)/2` to the receiving half's outward lines and `v_z − T` to the
//! sending half's: the sum of the lattice's reflection series at the centreline
//! (transmission `2 tan θL/s`, reflection `(tan θR − tan θL)/s` per crossing), taken in one
//! step. A half domain (`symmetry = "half"`) gives both shares to its own lines.

use super::boundary::Sink;
use super::buffers::Buf;
use super::error::PropagationError;
use crate::lattice::{mirror, Domain, Row, SITE_EPS};
use crate::rules::Force;

/// Forces given to outward bond lines that have not left the centreline yet: per part, the
/// line's site index and the force in the part's own coordinates.
#[derive(Clone, Debug, Default)]
pub(super) struct Held {
    parts: Vec<Vec<(i64, Force)>>,
}

impl Held {
    /// Nothing held, for a domain of `parts` parts.
    pub(super) fn new(parts: usize) -> Held {
        Held {
            parts: vec![Vec::new(); parts],
        }
    }

    /// Whether anything is held.
    pub(super) fn is_empty(&self) -> bool {
        self.parts.iter().all(Vec::is_empty)
    }

    fn add(&mut self, p: usize, k: i64, f: Force) {
        if let Some(v) = self.parts.get_mut(p) {
            match v.iter_mut().find(|e| e.0 == k) {
                Some(e) => {
                    e.1[0] += f[0];
                    e.1[1] += f[1];
                }
                None => v.push((k, f)),
            }
        }
    }

    /// Deliver to the layer in `next` (rows `rows`) every held force whose line has started
    /// (its site is in the row), or, at the `base`, every held force (a line not started yet
    /// goes to the innermost grain of its half).
    pub(super) fn release(&mut self, next: &mut [Buf], rows: &[Row], base: bool) {
        for (p, held) in self.parts.iter_mut().enumerate() {
            let (Some(row), Some(buf)) = (rows.get(p), next.get_mut(p)) else {
                continue;
            };
            if row.is_empty() {
                continue;
            }
            held.retain(|&(k, f)| {
                if k < row.lo && !base {
                    return true;
                }
                let i = (k.clamp(row.lo, row.hi - 1) - row.lo) as usize;
                buf.add(i, f);
                false
            });
        }
    }

    /// Book every held force on the innermost grain of its half in `cur` (rows `rows`): the
    /// forces in flight at the centreline, for a recorded profile (the engine state is not
    /// changed: `cur` is a copy).
    pub(super) fn book(&self, cur: &mut [Buf], rows: &[Row]) {
        for (p, held) in self.parts.iter().enumerate() {
            let (Some(row), Some(buf)) = (rows.get(p), cur.get_mut(p)) else {
                continue;
            };
            if row.is_empty() {
                continue;
            }
            for &(k, f) in held {
                let i = (k.clamp(row.lo, row.hi - 1) - row.lo) as usize;
                buf.add(i, f);
            }
        }
    }
}

/// The outward and inward reach per layer of a two-neighbour lattice (`tan θR`, `tan θL`), if
/// both are positive (else the centre grain does not apply and the linear split is used).
fn reaches(d: &Domain, p: usize) -> Option<(f64, f64)> {
    let shape = d.parts.get(p)?.shape;
    let (s, t_r) = (shape.spacing, shape.drift);
    let t_l = s - t_r;
    (t_r > SITE_EPS * s && t_l > SITE_EPS * s).then_some((t_r, t_l))
}

impl Sink<'_> {
    /// A bond of part `p` ends beyond the centreline at site `t` (own position x < 0) with
    /// force `v`: the centre grain's split (see the module docs). Returns `false`, having done
    /// nothing, where the lattice is not one the centre grain applies to.
    pub(super) fn cross_centre_grain(
        &mut self,
        p: usize,
        t: i64,
        v: Force,
    ) -> Result<bool, PropagationError> {
        let q = self.d.partner[p];
        let (Some((_, t_l)), Some((t_rq, _))) = (reaches(self.d, p), reaches(self.d, q)) else {
            return Ok(false);
        };
        let n = self.layer;
        let x_land = self.d.parts[p].x_own(n, t);
        // where the crossing bond's line meets x = 0
        let zeta = n as f64 + x_land / t_l;
        let vq = mirror(v);
        let big_t = 0.5 * (vq[1] + vq[0] / t_rq);
        let to_q = [big_t * t_rq, big_t];
        // the rest, so that the two shares add up to v to rounding
        let back = mirror(to_q);
        let to_p = [v[0] - back[0], v[1] - back[1]];
        let h_in = 0.5 * self.d.parts[p].shape.spacing / t_l;
        self.spread_over_lines(q, zeta, h_in, to_q)?;
        self.spread_over_lines(p, zeta, h_in, to_p)?;
        Ok(true)
    }

    /// Give force `f` (own coordinates of part `r`) to the outward lines of part `r` whose depth
    /// intervals overlap `[zeta − h_in, zeta + h_in)`, by overlap.
    fn spread_over_lines(
        &mut self,
        r: usize,
        zeta: f64,
        h_in: f64,
        f: Force,
    ) -> Result<(), PropagationError> {
        let part = self.d.parts[r];
        let Some((t_r, _)) = reaches(self.d, r) else {
            return self.deposit_line(r, part.row(0).lo, f);
        };
        let s = part.shape.spacing;
        let h_out = 0.5 * s / t_r;
        // line k leaves x = 0 at depth z_k = −(x_off + k s)/tan θR; the apex line is row(0).lo
        let apex = part.row(0).lo;
        let z = |k: i64| -(part.x_off + k as f64 * s) / t_r;
        let line_of = |depth: f64| (((-(depth + h_out) * t_r - part.x_off) / s).ceil()) as i64;
        let (i0, i1) = (zeta - h_in, zeta + h_in);
        let width = i1 - i0;
        let mut k = line_of(i0).min(apex);
        let mut given = [0.0, 0.0];
        loop {
            let lo = if k >= apex {
                f64::NEG_INFINITY
            } else {
                z(k) - h_out
            };
            let hi = z(k) + h_out;
            let last = hi >= i1 || width <= 0.0;
            let share = if last {
                [f[0] - given[0], f[1] - given[1]]
            } else {
                let w = ((hi.min(i1) - lo.max(i0)) / width).max(0.0);
                [w * f[0], w * f[1]]
            };
            if share[0] != 0.0 || share[1] != 0.0 {
                given = [given[0] + share[0], given[1] + share[1]];
                self.deposit_line(r, k, share)?;
            }
            if last {
                return Ok(());
            }
            k -= 1;
        }
    }

    /// Force `f` onto the first grain of outward line `k` of part `r` in the layer being filled,
    /// or held until that line starts; near the apex a line beyond the free surface gives it to
    /// the outermost grain.
    fn deposit_line(&mut self, r: usize, k: i64, f: Force) -> Result<(), PropagationError> {
        let row = self.rows[r];
        if k < row.lo {
            self.held.add(r, k, f);
            return Ok(());
        }
        if row.is_empty() {
            let part = &self.d.parts[r];
            return Err(PropagationError::LeftPile {
                layer: self.layer - 1,
                x: part.x_real(self.layer, k),
            });
        }
        self.next[r].add((k.min(row.hi - 1) - row.lo) as usize, f);
        Ok(())
    }
}
