//! The interface between two strata: the forces arriving on the first layer of the lower
//! stratum, carried by the upper stratum's lattice, moved onto the lower stratum's lattice.
//!
//! Where the two lattices coincide (same spacing and staggering) every force lands on its own
//! grain, bit for bit. Otherwise each grain's force `F` at `x` is shared between the two grains
//! `a < b` of the lower lattice around `x`, in proportion to proximity:
//! `F_b = F (x − x_a)/(x_b − x_a)`, `F_a = F − F_b`. Both components of the total force and of its
//! first moment `Σ x F` are conserved (`F_a x_a + F_b x_b = F x`): the same linear split the
//! centreline of a poured wedge uses for a bond landing between two grains. Beyond the outermost
//! grain of the lower layer (within a spacing of a wall or of a pile's free surface) there is no
//! grain to share with: the force goes to that end grain whole (force conserved, moment moved by
//! `F (x_end − x)`, reported as [`Transfer::edge_moment`]); on a periodic slab the gap between
//! the last grain and the first one's image is bridged around the ring. Derivation:
//! docs/strata.md.

use super::{Domain, Extent};
use crate::rules::Force;
use serde::Serialize;

/// One grain of a layer of a domain in real space: its position and where its copies live.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grain {
    /// Real-space position.
    pub x: f64,
    /// Part and local index (site − row.lo) of the grain's copy in that part.
    pub at: (usize, usize),
    /// A shared centre grain: its other half is site 0 of the partner part.
    pub centre: Option<usize>,
}

/// The grains of layer `n` of `d`, in ascending real x (centre grains once).
pub fn grains(d: &Domain, n: usize) -> Vec<Grain> {
    let mut g = Vec::new();
    for (p, part) in d.parts.iter().enumerate() {
        let row = part.row(n);
        for i in 0..row.len() {
            let centre = row.centre && i == 0;
            if centre && p != 0 {
                continue; // booked with part 0
            }
            g.push(Grain {
                x: part.x_real(n, row.lo + i as i64),
                at: (p, i),
                centre: centre.then(|| d.partner.first().copied().unwrap_or(0)),
            });
        }
    }
    g.sort_by(|a, b| a.x.total_cmp(&b.x));
    g
}

/// The period of a periodic slab's rows (None for walls and wedges).
pub fn period(d: &Domain) -> Option<f64> {
    match d.parts.first()?.extent {
        Extent::Periodic { width } => Some(width as f64 * d.parts[0].shape.spacing),
        _ => None,
    }
}

/// What a transfer moved, and what it conserved (real space, engine units).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Transfer {
    /// Total force `[fx, fz]` arriving from the upper lattice.
    pub force_before: [f64; 2],
    /// Total force `[fx, fz]` on the lower lattice's grains.
    pub force_after: [f64; 2],
    /// First moment `[Σ x fx, Σ x fz]` arriving.
    pub moment_before: [f64; 2],
    /// First moment on the lower lattice.
    pub moment_after: [f64; 2],
    /// The moment moved by forces beyond the lower layer's end grains, given to them whole
    /// (`[Σ (x_end − x) fx, Σ (x_end − x) fz]`; zero when every force lands between two grains).
    pub edge_moment: [f64; 2],
    /// Grains that received their force unchanged (the two lattices coincide there).
    pub coincident: usize,
    /// Grains of the upper lattice.
    pub grains: usize,
    /// Largest |x| of an arriving force (the scale of the moment).
    pub reach: f64,
}

/// One interface of a stratified run: the transfer onto the top layer of stratum `below`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Interface {
    /// The layer whose incident forces crossed (the lower stratum's top layer).
    pub layer: usize,
    /// The upper stratum (index in `lattice.strata`).
    pub above: usize,
    /// The lower stratum.
    pub below: usize,
    /// What the transfer moved (scenario units).
    pub transfer: Transfer,
}

/// What a stratified run records besides the outcome of one run: its interfaces.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StrataRun {
    /// Each interface, top to bottom.
    pub interfaces: Vec<Interface>,
    /// The edge of each stratum's core (`lattice.strata[k].core`), top to bottom.
    pub cores: Vec<CoreEdge>,
}

/// The edge of a stratum's core: the forces that crossed it, layer by layer, moved onto the
/// other region's lattice by [`transfer`], and what each layer's transfer conserved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct CoreEdge {
    /// The stratum (index in `lattice.strata`).
    pub stratum: usize,
    /// Its layers `[top, bottom)`.
    pub layers: [usize; 2],
    /// Layers that received forces across the edge.
    pub layers_crossed: usize,
    /// Bond forces that crossed the edge (all layers).
    pub crossings: usize,
    /// Of them, the ones that ended on a grain of the union of the two regions (taken whole).
    pub coincident: usize,
    /// Sum over the layers of the vertical force that crossed (scenario units).
    pub crossed_fz: f64,
    /// Largest |force after − force before| / |force before| of a layer's transfer.
    pub max_force_relative_error: f64,
    /// Largest |moment after − moment before − edge moment| / (|force| · max(reach, spacing)) of
    /// a layer (reach: the largest |x| of a crossing force; spacing: the larger lattice spacing).
    pub max_moment_relative_error: f64,
    /// Largest moment moved by forces beyond the union's end grains, over |force| · reach (0:
    /// every crossing force landed between two grains).
    pub max_edge_moment_relative: f64,
}

impl CoreEdge {
    /// Book the transfer of the forces that crossed onto a layer (engine units); `spacing`, the
    /// larger of the two lattices' spacings, is the least length of the moment's scale (forces
    /// crossing next to the axis have a reach of almost 0).
    pub fn book(&mut self, t: &Transfer, spacing: f64) {
        let f = t.force_before[0].hypot(t.force_before[1]);
        let df = (t.force_after[0] - t.force_before[0]).hypot(t.force_after[1] - t.force_before[1]);
        let dm = |c: usize| t.moment_after[c] - t.moment_before[c] - t.edge_moment[c];
        let scale = f * t.reach.max(spacing).max(f64::MIN_POSITIVE);
        let rel = |v: f64, s: f64| if s > 0.0 { v / s } else { v };
        self.layers_crossed += 1;
        self.crossings += t.grains;
        self.coincident += t.coincident;
        self.crossed_fz += t.force_before[1];
        self.max_force_relative_error = self.max_force_relative_error.max(rel(df, f));
        self.max_moment_relative_error = self
            .max_moment_relative_error
            .max(rel(dm(0).hypot(dm(1)), scale));
        self.max_edge_moment_relative = self
            .max_edge_moment_relative
            .max(rel(t.edge_moment[0].hypot(t.edge_moment[1]), scale));
    }

    /// The forces in scenario units (`unit`: the engine's force unit).
    pub fn scale(&mut self, unit: f64) {
        self.crossed_fz *= unit;
    }
}

/// Move the forces `from` (real x, real force, any order) onto the grains at positions `to`
/// (ascending): the force each receives (None: no force was given to it), and the record.
/// `period`: a periodic slab's period.
pub fn transfer(
    from: &[(f64, Force)],
    to: &[f64],
    period: Option<f64>,
) -> (Vec<Option<Force>>, Transfer) {
    let mut out: Vec<Option<Force>> = vec![None; to.len()];
    let mut t = Transfer {
        grains: from.len(),
        ..Transfer::default()
    };
    let add = |acc: &mut [f64; 2], f: Force, w: f64| {
        acc[0] += w * f[0];
        acc[1] += w * f[1];
    };
    for &(x, f) in from {
        t.reach = t.reach.max(x.abs());
        add(&mut t.force_before, f, 1.0);
        add(&mut t.moment_before, f, x);
        let Some((&first, &last)) = to.first().zip(to.last()) else {
            continue;
        };
        // index of the first grain at or beyond x
        let b = to.partition_point(|&y| y < x);
        if b < to.len() && to[b] == x {
            put(&mut out[b], f);
            t.coincident += 1;
            continue;
        }
        let (ia, xa, ib, xb) = if b > 0 && b < to.len() {
            (b - 1, to[b - 1], b, to[b])
        } else if let Some(l) = period.filter(|l| *l > 0.0 && to.len() > 1) {
            // between the last grain and the first one's image around the ring
            if b == 0 {
                (to.len() - 1, last - l, 0, first)
            } else {
                (to.len() - 1, last, 0, first + l)
            }
        } else {
            // beyond an end grain: it takes the force whole
            let e = if b == 0 { 0 } else { to.len() - 1 };
            put(&mut out[e], f);
            add(&mut t.edge_moment, f, to[e] - x);
            continue;
        };
        let w = (x - xa) / (xb - xa);
        let fb = [w * f[0], w * f[1]];
        let fa = [f[0] - fb[0], f[1] - fb[1]];
        put(&mut out[ia], fa);
        put(&mut out[ib], fb);
    }
    for (k, f) in out.iter().enumerate() {
        if let Some(f) = f {
            add(&mut t.force_after, *f, 1.0);
            add(&mut t.moment_after, *f, to[k]);
        }
    }
    (out, t)
}

/// Add `f` to a grain's share (the first share is taken as is: bit for bit where lattices
/// coincide).
fn put(slot: &mut Option<Force>, f: Force) {
    *slot = Some(match *slot {
        Some(a) => [a[0] + f[0], a[1] + f[1]],
        None => f,
    });
}

/// The forces `forces` (one per grain of `grains`, real space; None: none given) as each part's
/// copies hold them, in own coordinates: `per_part[p][i]` for local index `i`; a centre grain's
/// force is halved between its two copies.
pub fn scatter(
    d: &Domain,
    grains: &[Grain],
    forces: &[Option<Force>],
    len: &[usize],
) -> Vec<Vec<Option<Force>>> {
    let mut per_part: Vec<Vec<Option<Force>>> = len.iter().map(|&l| vec![None; l]).collect();
    for (g, f) in grains.iter().zip(forces) {
        let Some(f) = f else {
            continue;
        };
        let (p, i) = g.at;
        match g.centre {
            Some(q) if q != p => {
                let half = [0.5 * f[0], 0.5 * f[1]];
                if let Some(s) = per_part.get_mut(p).and_then(|v| v.get_mut(i)) {
                    *s = Some(d.parts[p].to_real(half));
                }
                if let Some(s) = per_part.get_mut(q).and_then(|v| v.get_mut(0)) {
                    *s = Some(d.parts[q].to_real(half));
                }
            }
            _ => {
                if let Some(s) = per_part.get_mut(p).and_then(|v| v.get_mut(i)) {
                    *s = Some(d.parts[p].to_real(*f));
                }
            }
        }
    }
    per_part
}

/// The real-space force of each grain of `grains` from the parts' copies `get(p, i)` (own
/// coordinates): a centre grain's two halves added.
pub fn gather(d: &Domain, grains: &[Grain], get: impl Fn(usize, usize) -> Force) -> Vec<Force> {
    grains
        .iter()
        .map(|g| {
            let (p, i) = g.at;
            let f = d.parts[p].to_real(get(p, i));
            match g.centre {
                Some(q) if q != p => {
                    let h = d.parts[q].to_real(get(q, 0));
                    [f[0] + h[0], f[1] + h[1]]
                }
                _ => f,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linear split conserves the total force and its first moment; coincident grains get
    /// their force unchanged; beyond the ends the moment moved is reported.
    #[test]
    fn transfer_conserves_force_and_moment() {
        let from: Vec<(f64, Force)> = (0..7)
            .map(|i| {
                let x = -1.3 + 0.41 * i as f64;
                (x, [0.1 * i as f64 - 0.2, 1.0 + 0.3 * i as f64])
            })
            .collect();
        let to: Vec<f64> = (0..6).map(|i| -1.5 + 0.577 * i as f64).collect();
        let (out, t) = transfer(&from, &to, None);
        assert_eq!(out.len(), to.len());
        assert!(
            out.iter().all(|f| f.is_some()),
            "every grain of the hull gets a share"
        );
        for c in 0..2 {
            assert!((t.force_after[c] - t.force_before[c]).abs() < 1e-14);
            let m = t.moment_after[c] - t.moment_before[c] - t.edge_moment[c];
            assert!(m.abs() < 1e-13, "{c}: {m}");
        }
        assert_eq!(
            t.edge_moment,
            [0.0, 0.0],
            "every x lies inside [-1.5, 1.385]"
        );
        let (same, t) = transfer(&from, &from.iter().map(|p| p.0).collect::<Vec<_>>(), None);
        assert_eq!(t.coincident, from.len());
        for (a, b) in same.iter().zip(&from) {
            assert_eq!(*a, Some(b.1));
        }
        // beyond the end grain: the force goes to it whole, the moment moved is reported
        let (out, t) = transfer(&[(2.0, [0.0, 1.0])], &[0.0, 1.0], None);
        assert_eq!(out, vec![None, Some([0.0, 1.0])]);
        assert_eq!(t.edge_moment, [0.0, -1.0]);
        // around a ring the gap is bridged: half each at 0.75 between 0.5 and 1.0 (= -1.0 + 2)
        let (out, t) = transfer(&[(0.75, [0.0, 1.0])], &[-1.0, 0.5], Some(2.0));
        assert_eq!(out, vec![Some([0.0, 0.5]), Some([0.0, 0.5])]);
        assert_eq!(t.edge_moment, [0.0, 0.0]);
    }
}
