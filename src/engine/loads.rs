//! Loads on single grains: point loads placed on the grain nearest their position, the overload
//! on a slab's top row or a wedge's surface grains, and how the engine applies them (through a
//! grain's upper contacts, or as extra weight pushed on by linearity).

use super::buffers::Buf;
use super::error::PropagationError;
use crate::lattice::{Domain, Extent, PlacedLoad, Row, SITE_EPS};
use crate::rules::{Force, Kernel};
use crate::scenario::{LoadVia, Scenario};

/// Every load of a run in engine units (`unit`: the engine's force unit; `overload` already
/// divided by it), sorted by layer, part and site.
pub(super) fn place_all(
    d: &Domain,
    sc: &Scenario,
    unit: f64,
    overload: f64,
) -> Result<Vec<PlacedLoad>, PropagationError> {
    let mut loads = Vec::new();
    for (index, pl) in sc.load.point_loads.iter().enumerate() {
        let contacts = pl.via == LoadVia::Contacts;
        let f = [pl.fx / unit, pl.fz / unit];
        place_load(d, index, pl.layer, pl.x, f, contacts, &mut loads)?;
    }
    if overload != 0.0 {
        place_overload(d, overload, &mut loads);
    }
    loads.sort_by_key(|x| (x.layer, x.part, x.site));
    Ok(loads)
}

/// The overload: on every grain of a slab's top row, on the outermost grain of each layer of a
/// wedge (its free surface); a shared centre grain takes half in each part.
fn place_overload(d: &Domain, overload: f64, loads: &mut Vec<PlacedLoad>) {
    for n in 0..d.layers {
        for (p, part) in d.parts.iter().enumerate() {
            let row = part.row(n);
            if row.is_empty() {
                continue;
            }
            let is_slab = !matches!(part.extent, Extent::Wedge { .. });
            if is_slab && n > 0 {
                break;
            }
            let sites: Vec<i64> = if is_slab {
                (row.lo..row.hi).collect()
            } else {
                vec![row.hi - 1]
            };
            for a in sites {
                let half = row.centre && a == row.lo;
                let f = if half { 0.5 * overload } else { overload };
                loads.push(PlacedLoad {
                    layer: n,
                    part: p,
                    site: a,
                    force: [0.0, f],
                    contacts: false,
                });
            }
        }
    }
}

/// Put a point load on the grain nearest `x` in its layer.
///
/// A load equidistant from two grains (within rounding) is shared equally between them, so a load
/// on the centreline of a symmetric lattice stays symmetric. A shared centre grain gets half of the
/// load in each of its two halves. In a half domain the mirror image of each site is a candidate too.
pub(super) fn place_load(
    d: &Domain,
    index: usize,
    layer: usize,
    x: f64,
    f: Force,
    contacts: bool,
    out: &mut Vec<PlacedLoad>,
) -> Result<(), PropagationError> {
    let spacing = d.parts[0].shape.spacing;
    let periodic = matches!(d.parts[0].extent, Extent::Periodic { .. });
    if periodic && (x.abs() * f64::EPSILON > 0.01 * spacing || x.is_nan()) {
        // beyond ~1e13 spacings the position no longer names one grain of the ring
        return Err(PropagationError::LoadUnresolvable { index, x, spacing });
    }
    let (cands, (min, max)) = candidates(d, layer, x, periodic);
    if cands.is_empty() || (!periodic && (x < min - 0.5 * spacing || x > max + 0.5 * spacing)) {
        return Err(PropagationError::LoadOutside {
            index,
            x,
            layer,
            min,
            max,
        });
    }
    let chosen = nearest(d, layer, &cands, SITE_EPS * spacing);
    let share = 1.0 / chosen.len() as f64;
    for c in chosen {
        if c.mirrored {
            // the mirror image of a half-domain site: its share is carried by the implicit twin
            continue;
        }
        let g = [share * f[0], share * f[1]];
        push_on_grain(d, layer, c.part, c.site, g, contacts, out);
    }
    Ok(())
}

/// A grain a point load may go on.
#[derive(Clone, Copy)]
struct Candidate {
    /// Its distance from the load (around the ring in a periodic slab).
    dist: f64,
    /// Its part.
    part: usize,
    /// Its site in the row.
    site: i64,
    /// Whether this is the mirror image of a half domain's site.
    mirrored: bool,
}

/// Every grain of layer `layer` (and in a half domain every mirror image) as a candidate for a
/// load at `x`, and the lowest and highest of their positions.
fn candidates(d: &Domain, layer: usize, x: f64, periodic: bool) -> (Vec<Candidate>, (f64, f64)) {
    let spacing = d.parts[0].shape.spacing;
    let mut cands = Vec::new();
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for (p, part) in d.parts.iter().enumerate() {
        let row = part.row(layer);
        for a in row.lo..row.hi {
            let xr = part.x_real(layer, a);
            let images: &[bool] = if d.aliased { &[false, true] } else { &[false] };
            for &m in images {
                let xi = if m { -xr } else { xr };
                min = min.min(xi);
                max = max.max(xi);
                let mut dist = (xi - x).abs();
                if periodic {
                    // around the ring: x is taken modulo the period (fmod is exact in f64)
                    let l = row.len() as f64 * spacing;
                    let r = (xi - x).rem_euclid(l);
                    dist = r.min(l - r);
                }
                cands.push(Candidate {
                    dist,
                    part: p,
                    site: a,
                    mirrored: m,
                });
            }
        }
    }
    (cands, (min, max))
}

/// The candidates nearest the load (within `tol` of the nearest), sorted by part, site and image,
/// one entry per grain: a centre grain appears in both parts (and as its own mirror image).
fn nearest(d: &Domain, layer: usize, cands: &[Candidate], tol: f64) -> Vec<Candidate> {
    let best = cands.iter().map(|c| c.dist).fold(f64::INFINITY, f64::min);
    let mut chosen: Vec<Candidate> = cands
        .iter()
        .filter(|c| c.dist <= best + tol)
        .copied()
        .collect();
    chosen.sort_by_key(|c| (c.part, c.site, c.mirrored));
    chosen.dedup_by(|a, b| {
        let ca = d.parts[a.part].row(layer);
        let cb = d.parts[b.part].row(layer);
        (ca.centre && a.site == ca.lo) && (cb.centre && b.site == cb.lo)
    });
    chosen
}

/// Puts the share `g` of a load on grain `a` of part `p`'s row `layer`; a shared centre
/// grain takes half in each of its two parts (in a half domain the other half is implicit).
fn push_on_grain(
    d: &Domain,
    layer: usize,
    p: usize,
    a: i64,
    g: Force,
    contacts: bool,
    out: &mut Vec<PlacedLoad>,
) {
    let part = d.parts[p];
    let row = part.row(layer);
    if row.centre && a == row.lo {
        let half = [0.5 * g[0], 0.5 * g[1]];
        out.push(PlacedLoad {
            layer,
            part: p,
            site: a,
            force: part.to_real(half),
            contacts,
        });
        if !d.aliased {
            let q = d.partner[p];
            let qrow = d.parts[q].row(layer);
            out.push(PlacedLoad {
                layer,
                part: q,
                site: qrow.lo,
                force: d.parts[q].to_real(half),
                contacts,
            });
        }
    } else {
        out.push(PlacedLoad {
            layer,
            part: p,
            site: a,
            force: part.to_real(g),
            contacts,
        });
    }
}

/// The own load of grain `i` of part `p`'s row: its weight (half for the centre grain; `weight`:
/// a grain's) plus the point loads on it that are not in its incident force already.
pub(super) fn own_load<K: Kernel>(
    weight: f64,
    p: usize,
    row: Row,
    loads: &[PlacedLoad],
    i: usize,
) -> Force {
    let w = if row.centre && i == 0 {
        0.5 * weight
    } else {
        weight
    };
    let a = row.lo + i as i64;
    let mut own = [0.0, w];
    // loads through the contacts (and every load of a ROW_IN_SUM rule) are in the incident force
    for l in loads
        .iter()
        .filter(|l| l.part == p && l.site == a && !(l.contacts || K::ROW_IN_SUM))
    {
        own[0] += l.force[0];
        own[1] += l.force[1];
    }
    own
}

/// Loads through the upper contacts (and every load of a ROW_IN_SUM rule) join the incident
/// force of their grain (in `cur`, part `p`'s buffer) before the layer is stepped.
pub(super) fn apply_contact_loads<K: Kernel>(
    cur: &mut Buf,
    p: usize,
    row: Row,
    loads: &[PlacedLoad],
) {
    for l in loads.iter().filter(|l| l.part == p) {
        if l.contacts || K::ROW_IN_SUM {
            let i = (l.site - row.lo) as usize;
            cur.add(i, l.force);
        }
    }
}

/// The engine's internal force unit, in scenario units: the grain weight when grains have weight.
///
/// Internally every grain then weighs exactly 1, so the weight a column accumulates over the layers
/// is summed without the systematic rounding that adding the same non-dyadic weight (say 0.7) to a
/// large force causes layer after layer (a relative error growing like depth × 1e-16; see "Hard
/// cases" in docs/hard-cases.md). Loads are divided by the unit on the way in and results multiplied by it
/// on the way out: one rounding each, independent of depth. Falls back to 1 for weightless grains or
/// when a scaled load would not be finite.
pub fn force_unit(sc: &Scenario) -> f64 {
    let w = sc.load.grain_weight;
    if !(w.is_finite() && w > 0.0) {
        return 1.0;
    }
    let ok = |f: f64| (f / w).is_finite();
    let loads_ok = ok(sc.load.overload) && sc.load.point_loads.iter().all(|p| ok(p.fx) && ok(p.fz));
    if loads_ok {
        w
    } else {
        1.0
    }
}
