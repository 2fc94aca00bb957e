//! Per-layer contact checks: every contact force of a layer's grains as a signed magnitude,
//! scanned for NaN and infinity (which stop the run) and for tension (counted in the run's
//! `Diagnostics`, defined with the outcome in `outcome.rs`, or an error with
//! `tension = "forbid"`); and the final check of the base.

use super::bulk::{contact_extremes, reduce_checks, Smallest};
use super::error::PropagationError;
use super::loads::own_load;
use super::observer::LayerObserver;
use super::outcome::{ContactAt, TENSION_RTOL};
use super::row_run::uniform_row;
use super::step::Engine;
use crate::lattice::{Extent, PlacedLoad, Row};
use crate::rules::{Force, Kernel};
use crate::scenario::TensionMode;

/// What one diagnostic pass over a row found: the first-pass folds and the count below a limit.
#[derive(Clone, Copy, Debug, Default)]
struct Scan {
    small: Smallest,
    count: u64,
}

impl Scan {
    fn merge(&mut self, o: Scan) {
        self.small = self.small.merge(o.small);
        self.count += o.count;
    }

    /// One contact magnitude `q`, counted against `limit`.
    fn one(q: f64, limit: f64) -> Scan {
        Scan {
            small: Smallest::of(q),
            count: u64::from(q < limit),
        }
    }
}

/// Name of bond `b` of a kernel with `bonds` bonds (`b == bonds` is Trollope's row), in real space.
fn contact_name(bonds: usize, b: usize, mirrored: bool) -> &'static str {
    let (left, right) = if mirrored {
        ("down-right", "down-left")
    } else {
        ("down-left", "down-right")
    };
    match (bonds, b) {
        (_, b) if b == bonds => "row",
        (_, 0) => left,
        (3, 1) => "vertical",
        _ => right,
    }
}

impl<K: Kernel, O: LayerObserver> Engine<'_, K, O> {
    /// The contact forces of grain `i` of part `p` in layer `n`'s row, as signed magnitudes (sign
    /// of the bond force's z component, or of Trollope's row force `r`), with the
    /// row force passed on to the next grain. `own` is the grain's own load, `r` the row force it
    /// receives from its higher-index neighbour.
    #[inline(always)]
    fn contacts(&self, p: usize, i: usize, own: Force, r: f64) -> ([f64; 4], f64, bool) {
        let k = &self.kernels[p.min(1)];
        let cur = &self.cur[p];
        let mut out = k.split(i, [cur.fx[i], cur.fz[i]], own);
        let hx = self.centre_hx[p];
        if i == 0 && hx != 0.0 {
            let h = k.horizontal_correction(0, hx);
            for b in 0..K::BONDS {
                out[b] = [out[b][0] + h[b][0], out[b][1] + h[b][1]];
            }
        }
        let mut c = [0.0; 4];
        let mut finite = true;
        for b in 0..K::BONDS {
            let v = out[b];
            finite &= (v[0] + v[1]).is_finite();
            let m = v[0].hypot(v[1]);
            c[b] = if v[1] < 0.0 { -m } else { m };
        }
        let mut r2 = r;
        if K::ROW {
            r2 = r + k.row_push(i, own);
            finite &= r2.is_finite();
            c[K::BONDS] = r2;
        }
        (c, r2, finite)
    }

    /// Visit every grain of part `p`'s diagnosis window, from the high end (where Trollope's row
    /// force starts at zero) to the low end, with its contacts as signed magnitudes.
    fn each_grain(
        &self,
        p: usize,
        row: Row,
        loads: &[PlacedLoad],
        mut f: impl FnMut(usize, &[f64], bool),
    ) {
        let (w0, w1) = self.windows[p];
        let nc = K::BONDS + usize::from(K::ROW);
        let mut r = 0.0;
        for i in (w0..w1).rev() {
            let own = own_load::<K>(self.weight, p, row, loads, i);
            let (cs, r2, finite) = self.contacts(p, i, own, r);
            r = r2;
            f(i, &cs[..nc], finite);
        }
    }

    /// One pass over part `p`'s diagnosis window: the smallest and largest signed contact
    /// magnitude, the number of contacts below `limit`, and a sum that is not finite iff some force
    /// is not. Grains with their own load, the centre grain and a corrected innermost grain go
    /// through `Engine::contacts`; the others through a tight loop with the uniform weight.
    /// Without `full` (the first pass of a layer), the bulk grains' part was folded by the bulk
    /// loop itself (`fused`) and is skipped here.
    fn scan(&self, p: usize, row: Row, loads: &[PlacedLoad], limit: f64, full: bool) -> Scan {
        let (w0, w1) = self.windows[p];
        let mut sc = Scan::default();
        if w0 >= w1 {
            return sc;
        }
        // special grains (local indices, descending): loaded sites, the centre grain, the grain
        // corrected by the centreline balance
        let mut special: Vec<usize> = loads
            .iter()
            .filter(|l| l.part == p)
            .map(|l| (l.site - row.lo) as usize)
            .collect();
        if row.centre || self.centre_hx[p] != 0.0 {
            special.push(0);
        }
        special.retain(|&i| i >= w0 && i < w1);
        special.sort_unstable_by(|a, b| b.cmp(a));
        special.dedup();
        let k = &self.kernels[p.min(1)];
        let cur = &self.cur[p];
        let own = [0.0, self.weight];
        // the bulk already folded its sources (first pass only); special grains among them
        // carry no extra weight (or the bulk would not have folded), so they are not repeated
        // (unless the bulk folded grain 0 before the centreline balance corrected it: then
        // everything is taken here)
        let corrected = |f0: usize, f1: usize| self.centre_hx[p] != 0.0 && f0 == 0 && f1 > 0;
        let fused = match self.fused[p] {
            Some((f0, f1, small)) if !full && !corrected(f0, f1) => {
                sc.merge(Scan { small, count: 0 });
                (f0, f1)
            }
            _ => (0, 0),
        };
        if !K::ROW {
            special.retain(|&i| i < fused.0 || i >= fused.1);
        }
        // bulk grains whose diagonals the bulk folded (row-force kernels: their row forces are
        // still taken here, in order)
        let outside = |a: usize, b: usize| {
            let (f0, f1) = (fused.0.clamp(a, b), fused.1.clamp(a, b));
            [(a, f0), (f1.max(f0), b)]
        };
        let mut r = 0.0;
        let mut hi = w1;
        for seg in special.iter().map(|&i| Some(i)).chain([None]) {
            let lo = seg.map_or(w0, |i| i + 1);
            // bulk grains lo..hi (from the high end for a row-force kernel, whose row force runs that way)
            let (fx, fz) = (&cur.fx[lo..hi.max(lo)], &cur.fz[lo..hi.max(lo)]);
            if K::ROW {
                let m = fx.len();
                let run = if K::UNIFORM_ROW_PUSH && m > 0 {
                    uniform_row(r, k.row_push(lo, own), m)
                } else {
                    None
                };
                match run {
                    // every grain adds the same push: the diagonals in one vectorised pass, the
                    // row forces in closed form (non-decreasing and positive, so their extremes
                    // are the ends and none pulls; the first and the last are finite iff all are)
                    Some(run) if run.first >= limit => {
                        for (a, b) in outside(lo, hi.max(lo)) {
                            if a < b {
                                let (fx, fz) = (&cur.fx[a..b], &cur.fz[a..b]);
                                let e = contact_extremes(self.isa, k, a, fx, fz, own, limit);
                                sc.merge(Scan {
                                    small: e.small,
                                    count: e.count,
                                });
                            }
                        }
                        let ends = Smallest::of(run.first).merge(Smallest::of(run.last));
                        sc.merge(Scan {
                            small: ends,
                            count: 0,
                        });
                        r = run.last;
                    }
                    _ => sc.merge(self.row_grains(p, lo, fx, fz, &mut r, limit, fused)),
                }
            } else {
                // the bulk already folded its sources into `fused` (first pass only)
                let skip = match self.fused[p] {
                    Some((f0, f1, _)) if !full => {
                        (f0.clamp(lo, hi.max(lo)), f1.clamp(lo, hi.max(lo)))
                    }
                    _ => (lo, lo),
                };
                for (a, b) in [(lo, skip.0), (skip.1.max(skip.0), hi.max(lo))] {
                    if a < b {
                        let (fx, fz) = (&cur.fx[a..b], &cur.fz[a..b]);
                        let e = contact_extremes(self.isa, k, a, fx, fz, own, limit);
                        sc.merge(Scan {
                            small: e.small,
                            count: e.count,
                        });
                    }
                }
            }
            if let Some(i) = seg {
                let (cs, r2, _) =
                    self.contacts(p, i, own_load::<K>(self.weight, p, row, loads, i), r);
                r = r2;
                // a grain of the fused bulk (only row-force kernels keep those here) has its
                // diagonals folded already: only its row force is taken
                let from = if i >= fused.0 && i < fused.1 {
                    K::BONDS
                } else {
                    0
                };
                for &q in &cs[from..K::BONDS + usize::from(K::ROW)] {
                    sc.merge(Scan::one(q, limit));
                }
                hi = i;
            }
        }
        sc
    }

    /// The checks of bulk grains `lo .. lo + fx.len()` of part `p` of a row-force kernel, grain by
    /// grain from the high end (the row force `r` runs that way and is passed on); the diagonals
    /// of grains in `fused` were folded by the bulk, so only their row forces are taken.
    #[allow(clippy::too_many_arguments)]
    fn row_grains(
        &self,
        p: usize,
        lo: usize,
        fx: &[f64],
        fz: &[f64],
        r: &mut f64,
        limit: f64,
        fused: (usize, usize),
    ) -> Scan {
        let k = &self.kernels[p.min(1)];
        let own = [0.0, self.weight];
        // the folds go to per-position accumulators, so they do not form one long dependency
        // chain
        let mut acc = crate::rules::Checks::new();
        let mut count = 0u64;
        for j in (0..fx.len()).rev() {
            let m = k.contact_forces(lo + j, [fx[j], fz[j]], own);
            *r += k.row_push(lo + j, own);
            let mut c = [0.0; 4];
            c[..K::BONDS].copy_from_slice(&m[..K::BONDS]);
            c[K::BONDS] = *r;
            let from = if lo + j >= fused.0 && lo + j < fused.1 {
                K::BONDS
            } else {
                0
            };
            let c = &c[from..=K::BONDS];
            acc.fold::<true>(j % crate::rules::BLOCK_CAP, c, true);
            count += c.iter().filter(|&&q| q < limit).count() as u64;
        }
        let used = fx.len().min(crate::rules::BLOCK_CAP);
        Scan {
            small: reduce_checks(&acc, used),
            count,
        }
    }

    /// Per-layer checks on the grains of layer `n` (incident forces in `self.cur`): every contact
    /// force is recomputed in a separate pass (the bulk loop stays as it is); NaN and infinity stop
    /// the run where they first appear; tensile contacts are counted, or stop the run when
    /// `tension = "forbid"`. A counting pass runs only when some contact is negative, and a pass
    /// that locates a contact only for the first tensile one of the run, or a non-finite force.
    pub(super) fn diagnose(
        &mut self,
        n: usize,
        rows: &[Row],
        loads: &[PlacedLoad],
    ) -> Result<(), PropagationError> {
        let total = self.first_pass(rows, loads);
        if !total.small.check.is_finite() {
            if let Some(e) = self.non_finite(n, rows, loads) {
                return Err(e);
            }
        }
        if total.small.mn.is_finite() {
            let m = self.unit * total.small.mn;
            if self.diag.min_force.is_none_or(|v| m < v) {
                self.diag.min_force = Some(m);
            }
        }
        self.tensile = total.small.mn < 0.0;
        if total.small.mn >= 0.0 {
            return Ok(());
        }
        // tensile: contacts below −TENSION_RTOL × the layer's largest magnitude; when even the
        // weakest pulling contact is below that, they all are, and the first pass counted them
        let limit = -TENSION_RTOL * total.small.mx;
        let count = if total.small.counted && total.small.neg_max < limit {
            total.small.negatives
        } else {
            let mut count = 0;
            for p in 0..self.d.parts.len() {
                count += self.scan(p, rows[p], loads, limit, true).count;
            }
            count
        };
        self.diag.tensile_contacts += count;
        if count == 0 || (self.diag.first_tensile.is_some() && self.tension == TensionMode::Allow) {
            return Ok(());
        }
        self.first_tensile(n, rows, loads, limit)
    }

    /// The first pass of the checks: set each part's diagnosis window, count its contacts, and
    /// fold their magnitudes (the bulk folded its own grains already: see `fused`).
    fn first_pass(&mut self, rows: &[Row], loads: &[PlacedLoad]) -> Scan {
        let d = self.d;
        let nc = K::BONDS + usize::from(K::ROW);
        let mut total = Scan::default();
        for p in 0..d.parts.len() {
            let row = rows[p];
            let (mut w0, mut w1) = self.source_window(p, row, loads);
            let periodic = matches!(d.parts[p].extent, Extent::Periodic { .. });
            if w0 < w1 && K::ROW && !periodic {
                // a row force (Kernel::ROW) runs on from the window to the low end of the row
                w0 = 0;
            }
            if self.centre_hx[p] != 0.0 && !row.is_empty() {
                // the innermost grain took a correction from the centreline balance
                w0 = 0;
                w1 = w1.max(1);
            }
            self.windows[p] = (w0, w1);
            self.diag.contacts += ((w1.max(w0) - w0) * nc) as u64;
            total.merge(self.scan(p, row, loads, f64::NEG_INFINITY, false));
        }
        total
    }

    /// The error for the first grain of layer `n` with a non-finite force, if any.
    fn non_finite(&self, n: usize, rows: &[Row], loads: &[PlacedLoad]) -> Option<PropagationError> {
        let d = self.d;
        for p in 0..d.parts.len() {
            let mut bad = None;
            self.each_grain(p, rows[p], loads, |i, _, finite| {
                if !finite {
                    bad = Some(i);
                }
            });
            if let Some(i) = bad {
                let inc = self.scaled([self.cur[p].fx[i], self.cur[p].fz[i]]);
                let own = self.scaled(own_load::<K>(self.weight, p, rows[p], loads, i));
                let what = if inc.iter().chain(&own).any(|v| v.is_nan()) {
                    "NaN"
                } else if inc.iter().chain(&own).any(|v| v.is_infinite()) {
                    "infinite"
                } else {
                    "NaN or infinite"
                };
                return Some(PropagationError::NonFinite {
                    layer: n,
                    x: d.parts[p].x_real(n, rows[p].lo + i as i64),
                    what,
                    detail: format!(
                        "a contact force of this grain is not finite; its incident force (fx, fz) = ({:e}, {:e}), its own load = ({:e}, {:e})",
                        inc[0], inc[1], own[0], own[1]
                    ),
                });
            }
        }
        None
    }

    /// Locate the leftmost contact of layer `n` below `limit`: the run's first tensile contact
    /// (kept in the diagnostics), an error with `tension = "forbid"`.
    fn first_tensile(
        &mut self,
        n: usize,
        rows: &[Row],
        loads: &[PlacedLoad],
        limit: f64,
    ) -> Result<(), PropagationError> {
        let d = self.d;
        let mut first: Option<((usize, usize, usize), f64, f64)> = None; // (where, q, x)
        for p in 0..d.parts.len() {
            let row = rows[p];
            let part = d.parts[p];
            self.each_grain(p, row, loads, |i, cs, _| {
                for (b, &q) in cs.iter().enumerate() {
                    if q < limit {
                        let x = part.x_real(n, row.lo + i as i64);
                        if first.is_none_or(|f| x < f.2) {
                            first = Some(((p, i, b), q, x));
                        }
                    }
                }
            });
        }
        let Some(((p, i, b), q, _)) = first else {
            return Ok(());
        };
        let part = d.parts[p];
        let c = ContactAt {
            layer: n,
            x: part.x_real(n, rows[p].lo + i as i64),
            contact: contact_name(K::BONDS, b, part.mirrored),
            force: self.unit * q,
        };
        self.diag.first_tensile.get_or_insert(c);
        if self.tension == TensionMode::Forbid {
            return Err(PropagationError::Tension {
                layer: c.layer,
                x: c.x,
                contact: c.contact,
                force: c.force,
                rtol: TENSION_RTOL,
            });
        }
        Ok(())
    }

    /// NaN or infinity in the forces arriving on the support, on the walls, or in the total load.
    pub(super) fn check_base(&self, rows: &[Row]) -> Result<(), PropagationError> {
        let d = self.d;
        let n = d.layers;
        let total = self.scaled(self.total.value());
        if !(total[0].is_finite() && total[1].is_finite()) {
            return Err(PropagationError::NonFinite {
                layer: n,
                x: 0.0,
                what: if total.iter().any(|v| v.is_nan()) {
                    "NaN"
                } else {
                    "infinite"
                },
                detail: format!(
                    "the sum of all applied loads (fx, fz) = ({:e}, {:e}) overflowed",
                    total[0], total[1]
                ),
            });
        }
        for p in 0..d.parts.len() {
            let row = rows[p];
            for i in 0..row.len() {
                let f = self.scaled([self.cur[p].fx[i], self.cur[p].fz[i]]);
                if !(f[0].is_finite() && f[1].is_finite()) {
                    return Err(PropagationError::NonFinite {
                        layer: n,
                        x: d.parts[p].x_real(n, row.lo + i as i64),
                        what: if f[0].is_nan() || f[1].is_nan() {
                            "NaN"
                        } else {
                            "infinite"
                        },
                        detail: format!(
                            "force arriving on the support (fx, fz) = ({:e}, {:e})",
                            f[0], f[1]
                        ),
                    });
                }
            }
        }
        for (p, w) in self.walls.iter().enumerate() {
            for (side, s) in ["left", "right"].iter().zip(w) {
                let f = s.value();
                if !(f[0].is_finite() && f[1].is_finite()) {
                    return Err(PropagationError::NonFinite {
                        layer: n,
                        x: if *side == "left" {
                            f64::NEG_INFINITY
                        } else {
                            f64::INFINITY
                        },
                        what: "infinite",
                        detail: format!("total force on the {side} wall of part {p}"),
                    });
                }
            }
        }
        Ok(())
    }
}
