//! Frictional walls: a grain whose bond would end beyond a side wall touches the wall instead,
//! and that contact carries its force at the wall friction angle (fully mobilised, as Janssen
//! assumes): the grain pushes the wall with `(±N, N tan φw)` (z down). The grain's force along
//! the crossing bond is resolved onto the wall contact and the grain's inward bond (the bond
//! leaning away from that wall), so the grain's total force and every other bond are unchanged.
//!
//! For a two-bond rule this is the unique split of the grain's force onto its inward bond and
//! the wall contact; for the three-neighbour rule the vertical bond keeps its share `a Fz` (the
//! bulk closure `f2 = α (f1 + f3)` is the same as `f2 = a Fz`) and the rest is split between the
//! opposite diagonal and the wall. A crossing bond of vertical force `f` and reach `Δx` per layer
//! (inward bond `Δx_in`, of the opposite sign) gives, at the high-x wall,
//! `N = f (Δx − Δx_in)/(1 − tan φw Δx_in)` and leaves `f (1 − tan φw Δx)/(1 − tan φw Δx_in)` on
//! the inward bond: the reflection coefficient of the continuum's characteristics at a Janssen
//! wall (docs/silos.md). Scenario validation keeps `tan φw Δx ≤ 1`, so compressive bonds give
//! compressive contacts.

use super::{Domain, HighEnd, LowEnd, Row};
use crate::rules::Force;

/// Where a grain's bond goes after the wall resolution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dest {
    /// A bond to a lower grain (or the rigid wall / centreline handling of the engine).
    Bond,
    /// A contact with the low-x wall (own coordinates) carrying the bond's slot force.
    LowWall,
    /// A contact with the high-x wall.
    HighWall,
}

/// Resolve the force `v` (own coordinates) a grain sends toward the wall on side `side`
/// (+1: high x, −1: low x) onto the wall contact `(side, tan_w)` and the grain's inward bond of
/// reach `dx_in` per layer: returns `(inward, wall)` with `inward + wall = v` to rounding.
#[inline]
pub fn resolve(v: Force, side: f64, tan_w: f64, dx_in: f64) -> (Force, Force) {
    // v = a (dx_in, 1) + n (side, tan_w)
    let n = (v[0] - v[1] * dx_in) / (side - tan_w * dx_in);
    let wall = [side * n, tan_w * n];
    let inward = [v[0] - wall[0], v[1] - wall[1]];
    (inward, wall)
}

/// Apply the frictional walls of `d` to the bond forces `out` of the grain at site `a` of part
/// `p` (bond `b` ends at site `a + offs[b]` of the next layer `n_next`, whose row is `rn`; its
/// reach per layer is `dx[b]`). Returns where each bond's slot now goes: a wall contact's slot holds the
/// force the grain pushes the wall with. Rigid walls and grains away from the walls: all
/// [`Dest::Bond`], `out` untouched.
#[allow(clippy::too_many_arguments)]
pub fn resolve_grain(
    d: &Domain,
    p: usize,
    n_next: usize,
    rn: Row,
    a: i64,
    offs: &[i64],
    dx: &[f64],
    out: &mut [Force],
) -> [Dest; 3] {
    let mut dest = [Dest::Bond; 3];
    let Some(tan_w) = d.wall_tan else {
        return dest;
    };
    let part = &d.parts[p];
    let nb = offs.len().min(out.len()).min(dx.len()).min(3);
    if nb == 0 {
        return dest;
    }
    let (mut lo_b, mut hi_b) = (0, 0);
    for b in 0..nb {
        if offs[b] < offs[lo_b] {
            lo_b = b;
        }
        if offs[b] > offs[hi_b] {
            hi_b = b;
        }
    }
    for b in 0..nb {
        let t = a + offs[b];
        let (side, inward, which) =
            if t >= rn.hi && part.high == HighEnd::Wall && part.past_wall(n_next, t, true) {
                (1.0, lo_b, Dest::HighWall)
            } else if t < rn.lo && part.low == LowEnd::Wall && part.past_wall(n_next, t, false) {
                (-1.0, hi_b, Dest::LowWall)
            } else {
                continue;
            };
        let t_in = a + offs[inward];
        if inward == b || t_in < rn.lo || t_in >= rn.hi {
            // no inward bond inside (a row too narrow): the rigid wall takes it
            continue;
        }
        let (inw, wall) = resolve(out[b], side, tan_w, dx[inward]);
        out[inward] = [out[inward][0] + inw[0], out[inward][1] + inw[1]];
        out[b] = wall;
        dest[b] = which;
    }
    dest
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wall contact carries fz = tan φw · |fx| exactly, the two parts add up to the bond's
    /// force, and the inward share is the continuum reflection coefficient.
    #[test]
    fn resolution_is_at_the_friction_angle_and_conserves() {
        for (tw, t_out, t_in) in [(0.0, 0.577, 0.577), (0.4, 0.577, 0.577), (0.7, 0.3, 1.2)] {
            let f = 2.5; // vertical force of the crossing bond
            let v = [f * t_out, f];
            let (inw, wall) = resolve(v, 1.0, tw, -t_in);
            assert!((wall[1] - tw * wall[0]).abs() <= 1e-15 * wall[0].abs());
            assert!(wall[0] > 0.0);
            assert!((inw[0] + wall[0] - v[0]).abs() < 1e-15);
            assert!((inw[1] + wall[1] - v[1]).abs() < 1e-15);
            // the inward part lies along the inward bond: (−t_in, 1) · inw[1]
            assert!((inw[0] + t_in * inw[1]).abs() < 1e-14);
            let r = (1.0 - tw * t_out) / (1.0 + tw * t_in);
            assert!((inw[1] / f - r).abs() < 1e-14, "{} {}", inw[1] / f, r);
            // the low wall mirrors it
            let (inw2, wall2) = resolve([-v[0], v[1]], -1.0, tw, t_in);
            assert!((wall2[0] + wall[0]).abs() < 1e-15 && (wall2[1] - wall[1]).abs() < 1e-15);
            assert!((inw2[1] - inw[1]).abs() < 1e-15);
        }
    }
}
