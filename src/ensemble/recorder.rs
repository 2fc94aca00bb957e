//! Recording one realisation into a worker's sums: the recorded layers' forces quantised and
//! added site by site, walls, histogram counts, lobe moments and the conservation residual.

use super::exact::{pow2, round_to_i128, MomentScales, Scales, PAIRS};
use super::sums::{EnsembleSums, HistogramCounts};
use super::EnsembleError;
use crate::engine::{Outcome, Profile};
use crate::scenario::{HistogramSpec, Valid};

/// What the ensemble records per realisation.
pub(super) struct Recorder {
    pub(super) layers: Vec<usize>,
    pub(super) hist: Option<HistogramSpec>,
    pub(super) scales: Scales,
    pub(super) moments: Option<MomentScales>,
}

impl Recorder {
    /// Add realisation `index` (outcome `o`) to `sums` (a worker's, of the layout of the run's):
    /// each recorded layer's forces quantised and added site by site, straight into the integer
    /// sums, with no per-realisation arrays. Checked first: on an error nothing is added.
    pub(super) fn record(
        &self,
        index: u64,
        o: &Outcome,
        sums: &mut EnsembleSums,
    ) -> Result<(), EnsembleError> {
        let bound = self.scales.bound();
        let find = |layer: usize| -> Result<&Profile, EnsembleError> {
            profile_at(o, layer).ok_or_else(|| {
                EnsembleError::Inconsistent(format!(
                    "realisation {index} records no profile at layer {layer}"
                ))
            })
        };
        let profiles = self
            .layers
            .iter()
            .map(|&l| find(l))
            .collect::<Result<Vec<&Profile>, _>>()?;
        for p in &profiles {
            // one pass without branches per value; the offending value is looked up after
            let worst = p.force_z.iter().chain(&p.force_x).fold(0.0f64, |m, v| {
                if v.abs() > m || v.is_nan() {
                    v.abs()
                } else {
                    m
                }
            });
            if worst.is_nan() || worst > bound {
                let value = p
                    .force_z
                    .iter()
                    .chain(&p.force_x)
                    .copied()
                    .find(|v| v.is_nan() || v.abs() > bound)
                    .unwrap_or(worst);
                return Err(EnsembleError::Range {
                    index,
                    value,
                    bound,
                });
            }
        }
        let hist = match &self.hist {
            Some(h) => Some((h, find(h.layer)?)),
            None => None,
        };
        let q = self.scales;
        for (p, s) in profiles.iter().zip(sums.profiles.iter_mut()) {
            for ((v, a), b) in p.force_z.iter().zip(&mut s.fz.0).zip(&mut s.fz2.0) {
                *a += q.q1(*v);
                *b += q.q2(*v);
            }
            for ((v, a), b) in p.force_x.iter().zip(&mut s.fx.0).zip(&mut s.fx2.0) {
                *a += q.q1(*v);
                *b += q.q2(*v);
            }
        }
        if let Some(ms) = &self.moments {
            for (p, (sa, sb)) in profiles.iter().zip(sums.moments.iter_mut()) {
                let m = crate::mean_response::lobe_moments(p, ms.centre, ms.single);
                let (mut a, mut b) = (sa.0.iter_mut(), sb.0.iter_mut());
                for lobe in &m {
                    for (k, v) in lobe.iter().enumerate() {
                        if let Some(a) = a.next() {
                            *a += round_to_i128(v * pow2(ms.m[k]));
                        }
                    }
                    for (j, (x, y)) in PAIRS.iter().enumerate() {
                        if let Some(b) = b.next() {
                            *b += round_to_i128(lobe[*x] * lobe[*y] * pow2(ms.mm[j]));
                        }
                    }
                }
            }
        }
        if let Some(w) = &o.walls {
            let walls = [w.left.fx, w.left.fz, w.right.fx, w.right.fz];
            for ((v, a), b) in walls.iter().zip(&mut sums.walls.0).zip(&mut sums.walls2.0) {
                *a += q.q1(*v);
                *b += q.q2(*v);
            }
        }
        if let (Some((h, p)), Some(counts)) = (hist, sums.histogram.as_mut()) {
            add_histogram(h, p, counts);
        }
        let b = o.base.total();
        let (mut fx, mut fz) = (b[0], b[1]);
        if let Some(w) = &o.walls {
            fx += w.left.fx + w.right.fx;
            fz += w.left.fz + w.right.fz;
        }
        let scale = o
            .total_load
            .fx
            .hypot(o.total_load.fz)
            .max(f64::MIN_POSITIVE);
        let residual = (fx - o.total_load.fx).hypot(fz - o.total_load.fz) / scale;
        sums.max_residual = sums.max_residual.max(residual);
        sums.grain_updates += o.grain_updates;
        sums.count += 1;
        Ok(())
    }
}

/// Count the vertical forces of profile `p`, relative to their mean, into the bins of `h`.
fn add_histogram(h: &HistogramSpec, p: &Profile, counts: &mut HistogramCounts) {
    let total: f64 = p.force_z.iter().sum();
    let mean = total / p.force_z.len() as f64;
    if mean > 0.0 {
        for &f in &p.force_z {
            let v = f / mean;
            if v < 0.0 {
                counts.negative += 1;
            } else if v >= h.max {
                counts.overflow += 1;
            } else if let Some(c) = counts
                .counts
                .get_mut(((v / h.max) * h.bins as f64) as usize)
            {
                *c += 1;
            }
        }
    }
}

/// The profile of `o` at `layer` (the base or a requested profile).
pub(super) fn profile_at(o: &Outcome, layer: usize) -> Option<&Profile> {
    if o.base.layer == layer {
        Some(&o.base)
    } else {
        o.profiles.iter().find(|p| p.layer == layer)
    }
}

/// The scenario an ensemble actually propagates: profiles for the histogram layer added.
pub(super) fn recording_scenario(sc: &Valid) -> Valid {
    sc.with_profiles(sc.output.force_histogram.as_ref().map(|h| h.layer))
}
