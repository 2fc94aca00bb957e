//! Recording one realisation (its contribution to the sums): the recorded layers' forces
//! quantised, walls, histogram counts, lobe moments and the conservation residual.

use super::exact::{pow2, round_to_i128, MomentScales, Scales, PAIRS};
use super::sums::{Contribution, HistogramCounts};
use super::EnsembleError;
use crate::engine::{Outcome, Profile};
use crate::scenario::Valid;

/// What the ensemble records per realisation.
pub(super) struct Recorder {
    pub(super) layers: Vec<usize>,
    pub(super) hist: Option<crate::scenario::HistogramSpec>,
    pub(super) scales: Scales,
    pub(super) moments: Option<MomentScales>,
}

impl Recorder {
    pub(super) fn contribution(
        &self,
        index: u64,
        o: &Outcome,
    ) -> Result<Contribution, EnsembleError> {
        let bound = self.scales.bound();
        let find = |layer: usize| -> Result<&Profile, EnsembleError> {
            profile_at(o, layer).ok_or_else(|| {
                EnsembleError::Inconsistent(format!(
                    "realisation {index} records no profile at layer {layer}"
                ))
            })
        };
        let mut c = Contribution {
            fz: Vec::new(),
            fz2: Vec::new(),
            fx: Vec::new(),
            fx2: Vec::new(),
            walls: [0.0; 4],
            hist: None,
            moments: Vec::new(),
            residual: 0.0,
            updates: o.grain_updates,
        };
        for &l in &self.layers {
            let p = find(l)?;
            for v in p.force_z.iter().chain(&p.force_x) {
                if v.is_nan() || v.abs() > bound {
                    return Err(EnsembleError::Range {
                        index,
                        value: *v,
                        bound,
                    });
                }
            }
            c.fz.push(p.force_z.iter().map(|&v| self.scales.q1(v)).collect());
            c.fz2
                .push(p.force_z.iter().map(|&v| self.scales.q2(v)).collect());
            c.fx.push(p.force_x.iter().map(|&v| self.scales.q1(v)).collect());
            c.fx2
                .push(p.force_x.iter().map(|&v| self.scales.q2(v)).collect());
            if let Some(ms) = &self.moments {
                let m = crate::mean_response::lobe_moments(p, ms.centre, ms.single);
                let mut a = Vec::with_capacity(6);
                let mut b = Vec::with_capacity(12);
                for lobe in &m {
                    for (k, v) in lobe.iter().enumerate() {
                        a.push(round_to_i128(v * pow2(ms.m[k])));
                    }
                    for (j, (x, y)) in PAIRS.iter().enumerate() {
                        b.push(round_to_i128(lobe[*x] * lobe[*y] * pow2(ms.mm[j])));
                    }
                }
                c.moments.push((a, b));
            }
        }
        if let Some(w) = &o.walls {
            c.walls = [w.left.fx, w.left.fz, w.right.fx, w.right.fz];
        }
        if let Some(h) = &self.hist {
            let p = find(h.layer)?;
            let total: f64 = p.force_z.iter().sum();
            let mean = total / p.force_z.len() as f64;
            let mut counts = HistogramCounts {
                counts: vec![0; h.bins],
                overflow: 0,
                negative: 0,
            };
            if mean > 0.0 {
                for &f in &p.force_z {
                    let v = f / mean;
                    if v < 0.0 {
                        counts.negative += 1;
                    } else if v >= h.max {
                        counts.overflow += 1;
                    } else {
                        counts.counts[((v / h.max) * h.bins as f64) as usize] += 1;
                    }
                }
            }
            c.hist = Some(counts);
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
        c.residual = (fx - o.total_load.fx).hypot(fz - o.total_load.fz) / scale;
        Ok(c)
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
