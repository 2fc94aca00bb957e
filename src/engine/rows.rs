//! Trollope's horizontal row forces: a row's force runs grain by grain from its outer end (free
//! surface or right wall) to its inner end, where a wall takes it or the two halves of a wedge
//! meet and balance. Rules with `K::ROW` push it along beside the bonds (summed in `row_push`
//! while the layer is stepped); `K::ROW_IN_SUM` rules fold it into the incident forces first
//! ([`Engine::sweep_row`]). Also the row forces recorded for `output.row_forces`.

use super::boundary::Sink;
use super::error::PropagationError;
use super::observer::LayerObserver;
use super::outcome::{Accumulator, RowForces};
use super::step::Engine;
use crate::lattice::{Extent, LowEnd, PlacedLoad, Row};
use crate::rules::Kernel;

impl<K: Kernel, O: LayerObserver> Engine<'_, K, O> {
    /// Rules whose row force joins the incident force (`ROW_IN_SUM`): sweep part `p`'s row from
    /// its outer end (r = 0 there: nothing lies beyond `w1`) to its inner end, folding
    /// (r_out − r_in, 0) into each grain's incident force. The row force reaches every grain
    /// inward of the window (the window starts at 0 for such rules). Adds the row's thrust at
    /// its inner end to `row_push`; records each grain's row force on a recorded layer.
    pub(super) fn sweep_row(&mut self, p: usize, row: Row, w1: usize, row_push: &mut Accumulator) {
        let k = &self.kernels[p.min(1)];
        let own = [0.0, self.weight];
        let centre_own = [0.0, 0.5 * self.weight];
        let rec = self.store_r;
        let cur = &mut self.cur[p];
        let rr = &mut self.row_r[p];
        let mut r_in = 0.0;
        for i in (0..w1).rev() {
            let o = if row.centre && i == 0 {
                centre_own
            } else {
                own
            };
            let f = [cur.fx[i] - r_in + o[0], cur.fz[i] + o[1]];
            let r_out = k.row_out(i, f);
            cur.fx[i] += r_out - r_in;
            if rec {
                rr[i] = r_out;
            }
            r_in = r_out;
        }
        cur.mark(0, w1);
        row_push.add(r_in);
    }

    /// End Trollope's row forces of layer `n`: on a wall, or where the two halves meet.
    pub(super) fn finish_rows(
        &mut self,
        n: usize,
        rows: &[Row],
        rows_next: &[Row],
        push: &[Accumulator],
    ) -> Result<(), PropagationError> {
        let d = self.d;
        let np = d.parts.len();
        let r: Vec<f64> = push.iter().map(|a| a.value()).collect();
        let mut sink = Sink {
            d,
            rows: rows_next,
            layer: n + 1,
            next: &mut self.next,
            walls: &mut self.walls,
            held: &mut self.held,
            spill: &mut self.spill,
        };
        let mut mismatch: f64 = 0.0;
        let mut scale: f64 = 0.0;
        self.centre_hx = [0.0; 2];
        for p in 0..np {
            let part = d.parts[p];
            if rows[p].is_empty() || matches!(part.extent, Extent::Periodic { .. }) {
                continue;
            }
            match part.low {
                LowEnd::Wall => sink.walls[p][0].add(part.to_real([-r[p], 0.0])),
                LowEnd::Centre => {
                    let q = d.partner[p];
                    let c = 0.5 * (r[p] + r[q]);
                    let hx = c - r[p];
                    self.centre_hx[p] = hx;
                    mismatch = mismatch.max((r[p] - r[q]).abs());
                    scale = scale.max(r[p].abs()).max(r[q].abs());
                    if hx != 0.0 {
                        let out = self.kernels[p.min(1)].horizontal_correction(0, hx);
                        for b in 0..K::BONDS {
                            sink.deposit(p, rows[p].lo + K::OFFSETS[b], out[b])?;
                        }
                    }
                }
            }
        }
        if mismatch > 1e-12 * scale.max(f64::MIN_POSITIVE) && mismatch > 0.0 {
            let rb = &mut self.row_balance;
            rb.unbalanced_rows += 1;
            rb.max_mismatch = rb.max_mismatch.max(mismatch);
            rb.first_layer.get_or_insert(n);
        }
        Ok(())
    }

    /// layers of `output.row_forces`, so it may allocate).
    pub(super) fn row_forces(
        &self,
        n: usize,
        rows: &[Row],
        loads: &[PlacedLoad],
        push: &[Accumulator],
    ) -> RowForces {
        let d = self.d;
        let np = d.parts.len();
        let mut per_part: Vec<Vec<f64>> = Vec::with_capacity(np);
        for p in 0..np {
            let row = rows[p];
            let len = row.len();
            let k = &self.kernels[p.min(1)];
            let mut r = vec![0.0; len];
            if K::ROW_IN_SUM {
                r.copy_from_slice(&self.row_r[p][..len]);
            } else {
                // Kernel::ROW: r at a grain = sum of the pushes of the grains from the outer end to it.
                let mut pushes = vec![0.0; len];
                // Weightless grains push nothing (row_push is linear in the own load). Skipping
                // them matters: a noisy kernel holds coefficients only for the grains of the
                // window drawn this layer, which for weightless grains (a point response) ends at
                // the lit part of the row, not at its end.
                if self.weight != 0.0 {
                    for (i, v) in pushes.iter_mut().enumerate() {
                        let half = row.centre && i == 0;
                        let w = if half { 0.5 * self.weight } else { self.weight };
                        *v = k.row_push(i, [0.0, w]);
                    }
                }
                for l in loads.iter().filter(|l| l.part == p && !l.contacts) {
                    let li = (l.site - row.lo) as usize;
                    if let Some(v) = pushes.get_mut(li) {
                        *v += k.row_push(li, l.force);
                    }
                }
                let mut acc = 0.0;
                for i in (0..len).rev() {
                    acc += pushes[i];
                    r[i] = acc;
                }
            }
            let part = d.parts[p];
            if len > 0 && part.low == LowEnd::Centre {
                // the two halves' rows meet in this contact: it carries their mean thrust
                r[0] = 0.5 * (push[p].value() + push[d.partner[p]].value());
            }
            per_part.push(r);
        }
        let mut xs = Vec::new();
        let mut rs = Vec::new();
        if d.parts.len() == 2 || d.aliased {
            let (p0, p1) = (0, d.partner[0]);
            let (r0, r1) = (rows[p0], rows[p1]);
            for i in (usize::from(r1.centre)..r1.len()).rev() {
                xs.push(-d.parts[p1].x_own(n, r1.lo + i as i64));
                rs.push(per_part[p1][i]);
            }
            for i in 0..r0.len() {
                xs.push(d.parts[p0].x_own(n, r0.lo + i as i64));
                rs.push(per_part[p0][i]);
            }
        } else {
            let part = d.parts[0];
            let row = rows[0];
            let mut v: Vec<(f64, f64)> = (0..row.len())
                .map(|i| (part.x_real(n, row.lo + i as i64), per_part[0][i]))
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (x, r) in v {
                xs.push(x);
                rs.push(r);
            }
        }
        RowForces {
            layer: n,
            z: n as f64,
            x: xs,
            r: rs,
        }
    }
}
