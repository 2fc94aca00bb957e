//! The accumulated sums of a range of realisations: per-site profile sums, walls, histogram
//! counts and lobe moments, recorded into per worker (`recorder.rs`) and merged across workers
//! and shards.

use super::exact::{Exact, MomentScales, Scales};
use super::EnsembleError;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};

/// The layers an ensemble records, sorted, the base last.
pub(super) fn recorded_layers(sc: &Scenario) -> Vec<usize> {
    let mut v = sc.output.profiles.clone();
    v.sort_unstable();
    v.dedup();
    v.retain(|&l| l != sc.lattice.layers());
    v.push(sc.lattice.layers());
    v
}

/// Exact per-site sums of one profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileSums {
    /// Profile layer.
    pub layer: usize,
    /// Σ force_z, Σ force_z², Σ force_x, Σ force_x² per site.
    pub fz: Exact,
    /// Σ force_z².
    pub fz2: Exact,
    /// Σ force_x.
    pub fx: Exact,
    /// Σ force_x².
    pub fx2: Exact,
}

/// Pooled histogram counts of v = load / mean load.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HistogramCounts {
    /// Counts per bin on [0, max].
    pub counts: Vec<u64>,
    /// Values above max.
    pub overflow: u64,
    /// Negative (tensile) values.
    pub negative: u64,
}

/// Everything accumulated over a range of realisations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnsembleSums {
    /// Fixed-point scales.
    pub scales: Scales,
    /// Realisations accumulated.
    pub count: u64,
    /// Base and requested profiles (base last).
    pub profiles: Vec<ProfileSums>,
    /// Wall forces: left fx, left fz, right fx, right fz (sums and sums of squares).
    pub walls: Exact,
    /// Squared wall forces.
    pub walls2: Exact,
    /// Histogram, if requested.
    pub histogram: Option<HistogramCounts>,
    /// Lobe-moment scales (point-load responses only).
    pub moment_scales: Option<MomentScales>,
    /// Per profile (same order as `profiles`): Σ lobe moments (2 × 3) and Σ products (2 × 6).
    pub moments: Vec<(Exact, Exact)>,
    /// Largest relative conservation residual of any realisation.
    pub max_residual: f64,
    /// Grain updates performed.
    pub grain_updates: u64,
}

impl EnsembleSums {
    pub(super) fn empty(
        sc: &Scenario,
        scales: Scales,
        sites: &[usize],
        moment_scales: Option<MomentScales>,
    ) -> EnsembleSums {
        let layers = recorded_layers(sc);
        EnsembleSums {
            scales,
            count: 0,
            profiles: layers
                .iter()
                .zip(sites)
                .map(|(&layer, &m)| ProfileSums {
                    layer,
                    fz: Exact::zeros(m),
                    fz2: Exact::zeros(m),
                    fx: Exact::zeros(m),
                    fx2: Exact::zeros(m),
                })
                .collect(),
            walls: Exact::zeros(4),
            walls2: Exact::zeros(4),
            histogram: sc.output.force_histogram.as_ref().map(|h| HistogramCounts {
                counts: vec![0; h.bins],
                overflow: 0,
                negative: 0,
            }),
            moments: if moment_scales.is_some() {
                layers
                    .iter()
                    .map(|_| (Exact::zeros(6), Exact::zeros(12)))
                    .collect()
            } else {
                Vec::new()
            },
            moment_scales,
            max_residual: 0.0,
            grain_updates: 0,
        }
    }

    /// Sums of the same layout holding no realisations (fresh zeroed allocations, which the
    /// system hands out untouched until they are written).
    pub(super) fn zeros_like(&self) -> EnsembleSums {
        EnsembleSums {
            scales: self.scales,
            count: 0,
            profiles: self
                .profiles
                .iter()
                .map(|p| ProfileSums {
                    layer: p.layer,
                    fz: Exact::zeros(p.fz.0.len()),
                    fz2: Exact::zeros(p.fz2.0.len()),
                    fx: Exact::zeros(p.fx.0.len()),
                    fx2: Exact::zeros(p.fx2.0.len()),
                })
                .collect(),
            walls: Exact::zeros(self.walls.0.len()),
            walls2: Exact::zeros(self.walls2.0.len()),
            histogram: self.histogram.as_ref().map(|h| HistogramCounts {
                counts: vec![0; h.counts.len()],
                overflow: 0,
                negative: 0,
            }),
            moment_scales: self.moment_scales,
            moments: self
                .moments
                .iter()
                .map(|(a, b)| (Exact::zeros(a.0.len()), Exact::zeros(b.0.len())))
                .collect(),
            max_residual: 0.0,
            grain_updates: 0,
        }
    }

    /// Back to no realisations, keeping the layout and the allocations (a worker's sums after
    /// they were merged).
    pub(super) fn clear(&mut self) {
        self.count = 0;
        for p in &mut self.profiles {
            for e in [&mut p.fz, &mut p.fz2, &mut p.fx, &mut p.fx2] {
                e.0.fill(0);
            }
        }
        self.walls.0.fill(0);
        self.walls2.0.fill(0);
        if let Some(h) = &mut self.histogram {
            h.counts.fill(0);
            h.overflow = 0;
            h.negative = 0;
        }
        for (a, b) in &mut self.moments {
            a.0.fill(0);
            b.0.fill(0);
        }
        self.max_residual = 0.0;
        self.grain_updates = 0;
    }

    /// `Ok` when `self` has the layout (scales, layers, sites, histogram bins, moments) of
    /// `expected`; else what differs.
    pub(super) fn check_shape(&self, expected: &EnsembleSums) -> Result<(), String> {
        if self.scales != expected.scales {
            return Err("its fixed-point scales differ".into());
        }
        if self.profiles.len() != expected.profiles.len() {
            return Err("it records other layers".into());
        }
        for (a, b) in self.profiles.iter().zip(&expected.profiles) {
            let m = b.fz.0.len();
            let lens = [a.fz.0.len(), a.fz2.0.len(), a.fx.0.len(), a.fx2.0.len()];
            if a.layer != b.layer || lens.iter().any(|&l| l != m) {
                return Err(format!("its profile at layer {} has other sites", a.layer));
            }
        }
        if self.walls.0.len() != 4 || self.walls2.0.len() != 4 {
            return Err("its wall sums are not 4 values".into());
        }
        let bins = |h: &Option<HistogramCounts>| h.as_ref().map(|h| h.counts.len());
        if bins(&self.histogram) != bins(&expected.histogram) {
            return Err("its histogram settings differ".into());
        }
        let moments_ok = self.moments.len() == expected.moments.len()
            && self
                .moments
                .iter()
                .all(|(a, b)| a.0.len() == 6 && b.0.len() == 12);
        if self.moment_scales != expected.moment_scales || !moments_ok {
            return Err("its lobe-moment settings differ".into());
        }
        Ok(())
    }

    /// Combine the sums of another, disjoint set of realisations.
    pub fn merge(&mut self, o: &EnsembleSums) -> Result<(), EnsembleError> {
        if self.scales != o.scales || self.profiles.len() != o.profiles.len() {
            return Err(EnsembleError::Merge(
                "the partial results come from different scenarios".into(),
            ));
        }
        for (a, b) in self.profiles.iter_mut().zip(&o.profiles) {
            if a.layer != b.layer || a.fz.0.len() != b.fz.0.len() {
                return Err(EnsembleError::Merge(format!(
                    "profile layers differ ({} vs {})",
                    a.layer, b.layer
                )));
            }
            a.fz.add(&b.fz);
            a.fz2.add(&b.fz2);
            a.fx.add(&b.fx);
            a.fx2.add(&b.fx2);
        }
        self.walls.add(&o.walls);
        self.walls2.add(&o.walls2);
        match (&mut self.histogram, &o.histogram) {
            (Some(a), Some(b)) => {
                for (x, y) in a.counts.iter_mut().zip(&b.counts) {
                    *x += y;
                }
                a.overflow += b.overflow;
                a.negative += b.negative;
            }
            (None, None) => {}
            _ => return Err(EnsembleError::Merge("histogram settings differ".into())),
        }
        if self.moment_scales != o.moment_scales || self.moments.len() != o.moments.len() {
            return Err(EnsembleError::Merge("moment settings differ".into()));
        }
        for (a, b) in self.moments.iter_mut().zip(&o.moments) {
            a.0.add(&b.0);
            a.1.add(&b.1);
        }
        self.count += o.count;
        self.max_residual = self.max_residual.max(o.max_residual);
        self.grain_updates += o.grain_updates;
        Ok(())
    }
}
