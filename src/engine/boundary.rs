//! The boundaries of a part's row: what happens to a force deposited beyond the row's ends
//! (a wall takes it, the periodic row wraps it, the centreline hands it to the partner part, the
//! free surface refuses it), the balance of a shared centre grain, and the walls' totals.

use super::buffers::Buf;
use super::centreline::Held;
use super::error::PropagationError;
use super::outcome::{ForceSum, Walls};
use crate::lattice::wall::{self, Dest};
use crate::lattice::{mirror, Domain, Extent, HighEnd, LowEnd, Row, SITE_EPS};
use crate::rules::Force;
use crate::scenario::Centreline;

/// Where the sites of a layer end up when deposits land on them.
pub(super) struct Sink<'a> {
    pub(super) d: &'a Domain,
    pub(super) rows: &'a [Row],
    pub(super) layer: usize,
    pub(super) next: &'a mut [Buf],
    pub(super) walls: &'a mut [[ForceSum; 2]],
    /// Forces the centre-grain junction holds for lines not started yet.
    pub(super) held: &'a mut Held,
    /// Deposits across a core's edge (a banded part, [`crate::lattice::Band`]): real x and real
    /// force, handed to the other region's lattice after the layer (`engine/region.rs`).
    pub(super) spill: &'a mut Vec<(f64, Force)>,
}

impl Sink<'_> {
    /// Deposit force `v` (own coordinates of part `p`) on lattice site `t` of the layer.
    pub(super) fn deposit(&mut self, p: usize, t: i64, v: Force) -> Result<(), PropagationError> {
        let part = &self.d.parts[p];
        let row = self.rows[p];
        if let Extent::Periodic { width } = part.extent {
            let i = t.rem_euclid(width as i64) as usize;
            self.next[p].add(i, v);
            return Ok(());
        }
        if t >= row.lo && t < row.hi {
            self.next[p].add((t - row.lo) as usize, v);
            return Ok(());
        }
        if part.band.is_some() && part.across_band(self.layer, t) {
            self.spill
                .push((part.x_real(self.layer, t), part.to_real(v)));
            return Ok(());
        }
        if t >= row.hi {
            return match part.high {
                HighEnd::Wall if part.past_wall(self.layer, t, true) => {
                    self.walls[p][1].add(part.to_real(v));
                    Ok(())
                }
                // a free surface, or a heap's surface short of the wall
                _ => Err(PropagationError::LeftPile {
                    layer: self.layer - 1,
                    x: part.x_real(self.layer, t),
                }),
            };
        }
        match part.low {
            LowEnd::Wall if part.past_wall(self.layer, t, false) => {
                self.walls[p][0].add(part.to_real(v));
                Ok(())
            }
            LowEnd::Wall => Err(PropagationError::LeftPile {
                layer: self.layer - 1,
                x: part.x_real(self.layer, t),
            }),
            LowEnd::Centre => self.cross(p, t, v),
        }
    }

    /// Send bond `b`'s force `v` of the grain at site `a` of part `p`: to the grain its bond
    /// ends on ([`Sink::deposit`]), or, after the frictional-wall resolution
    /// ([`wall::resolve_grain`]), to a wall as a contact force at the wall friction angle.
    #[inline]
    pub(super) fn send(
        &mut self,
        p: usize,
        t: i64,
        v: Force,
        dest: Dest,
    ) -> Result<(), PropagationError> {
        match dest {
            Dest::Bond => self.deposit(p, t, v),
            Dest::LowWall => {
                self.walls[p][0].add(self.d.parts[p].to_real(v));
                Ok(())
            }
            Dest::HighWall => {
                self.walls[p][1].add(self.d.parts[p].to_real(v));
                Ok(())
            }
        }
    }

    /// The frictional-wall resolution of the bond forces `out` of the grain at site `a` of part
    /// `p` (see [`wall::resolve_grain`]); all [`Dest::Bond`] without frictional walls.
    #[inline]
    pub(super) fn resolve<K: crate::rules::Kernel>(
        &self,
        p: usize,
        a: i64,
        out: &mut [Force],
    ) -> [Dest; 3] {
        if self.d.wall_tan.is_none() {
            return [Dest::Bond; 3];
        }
        let part = &self.d.parts[p];
        let dx: [f64; 3] =
            std::array::from_fn(|b| part.shape.drift + K::OFFSETS[b] as f64 * part.shape.spacing);
        wall::resolve_grain(
            self.d,
            p,
            self.layer,
            self.rows[p],
            a,
            &K::OFFSETS[..K::BONDS],
            &dx[..K::BONDS],
            out,
        )
    }

    /// A bond of part `p` ends beyond the centreline, at own position x < 0.
    fn cross(&mut self, p: usize, t: i64, v: Force) -> Result<(), PropagationError> {
        if self.d.centreline == Centreline::CentreGrain && self.cross_centre_grain(p, t, v)? {
            return Ok(());
        }
        let n = self.layer;
        let part = self.d.parts[p];
        let q = self.d.partner[p];
        let qpart = self.d.parts[q];
        let qrow = self.rows[q];
        let y = -part.x_own(n, t); // landing point in the partner's own coordinates (> 0)
        let vq = mirror(v);
        let sq = qpart.shape.spacing;
        let yq0 = qpart.x_own(n, qrow.lo);
        if y >= yq0 - SITE_EPS * sq {
            let u = (y - yq0) / sq;
            let j = (u + SITE_EPS).floor();
            let frac = u - j;
            let j = j as i64 + qrow.lo;
            // Near the apex of a coarse poured lattice the far grain (or, for a bond reaching
            // more than a spacing past the partner's outermost grain, both) may lie beyond the
            // free surface: then the partner's outermost grain takes the whole force.
            if j + 1 >= qrow.hi && qpart.high == HighEnd::FreeSurface && !qpart.cut_high(n) {
                if qrow.is_empty() {
                    return Err(PropagationError::LeftPile {
                        layer: n - 1,
                        x: qpart.x_real(n, j),
                    });
                }
                return self.deposit(q, j.min(qrow.hi - 1), vq);
            }
            if frac <= SITE_EPS {
                return self.deposit(q, j, vq);
            }
            // the second share is the remainder, so the two add up to the force to rounding
            let a = [(1.0 - frac) * vq[0], (1.0 - frac) * vq[1]];
            self.deposit(q, j, a)?;
            return self.deposit(q, j + 1, [vq[0] - a[0], vq[1] - a[1]]);
        }
        // Between our own first site (at −x_own(lo) ≤ 0 in partner coordinates) and the partner's.
        let row = self.rows[p];
        let y_own = -part.x_own(n, row.lo);
        let frac = (y - y_own) / (yq0 - y_own);
        let a = [(1.0 - frac) * v[0], (1.0 - frac) * v[1]];
        self.deposit(p, row.lo, a)?;
        self.deposit(q, qrow.lo, mirror([v[0] - a[0], v[1] - a[1]]))
    }
}

/// Share the force on a shared centre grain of the next layer (`next`, rows `rows`) equally
/// between its two halves.
pub(super) fn balance_centre(d: &Domain, next: &mut [Buf], rows: &[Row]) {
    if !rows[0].centre {
        return;
    }
    let q = d.partner[0];
    if q == 0 && !d.aliased {
        return;
    }
    let a = [next[0].fx[0], next[0].fz[0]];
    let b = [next[q].fx[0], next[q].fz[0]];
    let total = [a[0] - b[0], a[1] + b[1]]; // real: part 0 is unmirrored, partner mirrored
    let half = [0.5 * total[0], 0.5 * total[1]];
    if d.aliased {
        // The symmetry wall takes the horizontal component.
        next[0].set(0, [0.0, half[1]]);
    } else {
        next[0].set(0, half);
        next[q].set(0, [-half[0], half[1]]);
        next[q].mark(0, 1);
    }
    next[0].mark(0, 1);
}

/// The forces the side walls took (`walls`, per part: low end, high end), in scenario units
/// (`unit`: the engine's force unit); walled slabs only.
pub(super) fn walls_out(d: &Domain, walls: &[[ForceSum; 2]], unit: f64) -> Option<Walls> {
    let scaled = |f: Force| [unit * f[0], unit * f[1]];
    let part = &d.parts[0];
    let friction = |w: Walls| match d.wall_tan {
        Some(t) => Walls {
            wall_friction_tan: Some(t),
            ..w
        },
        None => w,
    };
    let w = match (part.extent, d.aliased, d.parts.len()) {
        (Extent::Box { .. }, false, 1) => Some(Walls {
            left: scaled(walls[0][0].value()).into(),
            right: scaled(walls[0][1].value()).into(),
            wall_friction_tan: None,
        }),
        // a poured silo: the left half is stored mirrored, its high end is the left wall
        (Extent::Box { .. }, false, _) => Some(Walls {
            left: scaled(walls[1][1].value()).into(),
            right: scaled(walls[0][1].value()).into(),
            wall_friction_tan: None,
        }),
        (Extent::Box { .. }, true, _) => {
            let r = scaled(walls[0][1].value());
            Some(Walls {
                left: mirror(r).into(),
                right: r.into(),
                wall_friction_tan: None,
            })
        }
        _ => None,
    };
    w.map(friction)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rules::LatticeShape;
    use crate::scenario::{Construction, LatticeSpec, Symmetry};

    /// A poured wedge whose (hypothetical) inward bond reaches `reach` per layer on a lattice of
    /// spacing 1 and drift 0.37: a crossing force lands several partner columns beyond the
    /// centreline and is shared between the two partner grains around its landing point, force
    /// and moment conserved, or (beyond the partner's outermost grain, near the apex) given to
    /// that grain whole; a landing beyond the partner's free surface is never an error.
    #[test]
    fn crossing_bonds_land_anywhere_in_the_partner_half() {
        let shape = LatticeShape {
            spacing: 1.0,
            drift: 0.37,
            bond_dx: [-3.63, 0.37, 0.0],
        };
        let lattice = LatticeSpec::Wedge {
            layers: 40,
            surface_slope: 1.5,
            construction: Construction::Poured,
            symmetry: Symmetry::Full,
            slope_is_repose: false,
            centreline: crate::scenario::Centreline::Linear,
        };
        let d = Domain::with_shape(&lattice, shape);
        for layer in [1usize, 2, 3, 7, 20] {
            let rows: Vec<Row> = d.parts.iter().map(|p| p.row(layer)).collect();
            let cap = rows.iter().map(|r| r.len()).max().unwrap() + 2;
            // every site of the layer above whose bond crosses
            let above = d.parts[0].row(layer - 1);
            for a in above.lo..above.hi {
                let t = a - 4; // offset of a bond reaching 3.63 = 4 spacings − drift
                let x_land = d.parts[0].x_own(layer, t);
                if x_land >= 0.0 {
                    continue;
                }
                let mut next: Vec<Buf> = (0..2)
                    .map(|_| Buf::new(cap))
                    .collect::<Result<_, _>>()
                    .unwrap();
                let mut walls = vec![[ForceSum::default(); 2]; 2];
                let mut held = Held::new(2);
                let mut spill = Vec::new();
                let v = [-0.8, 1.3];
                let mut sink = Sink {
                    d: &d,
                    rows: &rows,
                    layer,
                    next: &mut next,
                    walls: &mut walls,
                    held: &mut held,
                    spill: &mut spill,
                };
                sink.deposit(0, t, v)
                    .expect("a crossing force stays in the pile");
                // in real coordinates: the force, and where it went
                let (mut f, mut m) = ([0.0, 0.0], 0.0);
                for (p, b) in next.iter().enumerate() {
                    let part = &d.parts[p];
                    for i in 0..rows[p].len() {
                        let g = part.to_real([b.fx[i], b.fz[i]]);
                        f[0] += g[0];
                        f[1] += g[1];
                        m += g[1] * part.x_real(layer, rows[p].lo + i as i64);
                    }
                }
                assert!((f[0] - v[0]).abs() < 1e-15 && (f[1] - v[1]).abs() < 1e-15);
                let partner = &d.parts[1];
                let last = partner.x_real(layer, rows[1].hi - 1);
                if x_land < last {
                    // the apex: the partner's outermost grain takes it whole
                    assert!((m - v[1] * last).abs() < 1e-12, "layer {layer}");
                } else {
                    assert!((m - v[1] * x_land).abs() < 1e-12, "layer {layer}: moment");
                }
            }
        }
    }
}
