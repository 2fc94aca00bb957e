//! From sums to answers: means and standard errors of the profiles, walls and lobe moments of
//! a finished set of realisations.

use super::checkpoint::Partial;
use super::exact::PAIRS;
use super::sums::{HistogramCounts, ProfileSums};
use super::EnsembleError;
use crate::engine::{Outcome, Profile};
use crate::rules::Force;
use crate::scenario::Valid;

/// Mean and standard error of one ensemble run.
#[derive(Clone, Debug)]
pub struct EnsembleOutcome {
    /// Deterministic facts and mean profiles (profile fields `*_mean`, `*_stderr` filled).
    pub outcome: Outcome,
    /// Realisations.
    pub samples: u64,
    /// Histogram counts and settings.
    pub histogram: Option<(crate::scenario::HistogramSpec, HistogramCounts)>,
    /// Largest conservation residual of any realisation.
    pub max_residual: f64,
    /// Mean wall forces' standard errors: left fx, left fz, right fx, right fz.
    pub walls_stderr: Option<[f64; 4]>,
    /// Point-load responses: measured mean-ray statistics per recorded depth.
    pub rays: Option<Vec<crate::mean_response::DepthStats>>,
}

/// Means and standard errors of a finished set of realisations.
pub fn finish(sc: &Valid, p: &Partial) -> Result<EnsembleOutcome, EnsembleError> {
    // The geometry (positions, cell widths, total load) is the same in
    // every realisation, so realisation 0 carries it.
    let super::Setup {
        probe: mut o,
        empty,
        ..
    } = super::setup_of(sc)?;
    p.check_fits(&empty, sc.samples)?;
    let n = p.sums.count;
    if n == 0 {
        return Err(EnsembleError::Inconsistent(format!(
            "the partial result covering {}..{} holds no realisations: there is nothing to average",
            p.start, p.end
        )));
    }
    let sc_ = p.sums.scales;
    let fill = |prof: &mut Profile, s: &ProfileSums| {
        let m = prof.x.len();
        for j in 0..m {
            let fz = sc_.mean(s.fz.0[j], n);
            let fx = sc_.mean(s.fx.0[j], n);
            prof.force_z[j] = fz;
            prof.force_x[j] = fx;
            prof.sigma_zz[j] = fz / prof.cell_width[j];
            prof.sigma_xz[j] = fx / prof.cell_width[j];
        }
        prof.sigma_zz_mean = Some(prof.sigma_zz.clone());
        prof.sigma_xz_mean = Some(prof.sigma_xz.clone());
        if n < 2 {
            // one realisation has no standard error: none is given (never a NaN)
            prof.sigma_zz_stderr = None;
            prof.sigma_xz_stderr = None;
            return;
        }
        prof.sigma_zz_stderr = Some(
            (0..m)
                .map(|j| sc_.stderr(s.fz.0[j], s.fz2.0[j], n) / prof.cell_width[j])
                .collect(),
        );
        prof.sigma_xz_stderr = Some(
            (0..m)
                .map(|j| sc_.stderr(s.fx.0[j], s.fx2.0[j], n) / prof.cell_width[j])
                .collect(),
        );
    };
    for s in &p.sums.profiles {
        if s.layer == o.base.layer {
            fill(&mut o.base, s);
        }
        if let Some(prof) = o.profiles.iter_mut().find(|q| q.layer == s.layer) {
            fill(prof, s);
        }
    }
    // Drop the profile recorded only for the histogram.
    o.profiles.retain(|q| sc.output.profiles.contains(&q.layer));
    let walls_stderr = o.walls.as_mut().and_then(|w| {
        let m: Vec<f64> = (0..4).map(|j| sc_.mean(p.sums.walls.0[j], n)).collect();
        w.left.fx = m[0];
        w.left.fz = m[1];
        w.right.fx = m[2];
        w.right.fz = m[3];
        let e: Vec<f64> = (0..4)
            .map(|j| sc_.stderr(p.sums.walls.0[j], p.sums.walls2.0[j], n))
            .collect();
        (n >= 2).then_some([e[0], e[1], e[2], e[3]])
    });
    o.grain_updates = p.sums.grain_updates;
    let load_layer = sc.load.point_loads.first().map(|l| l.layer).unwrap_or(0);
    // the measured mean rays need standard errors: none with one realisation
    let rays = p.sums.moment_scales.filter(|_| n >= 2).map(|ms| {
        let nlobes = if ms.single { 1 } else { 2 };
        p.sums
            .profiles
            .iter()
            .zip(&p.sums.moments)
            .map(|(prof, (m, mm))| {
                let lobes = (0..nlobes)
                    .map(|lobe| {
                        let mut mean = [0.0; 3];
                        for (k, v) in mean.iter_mut().enumerate() {
                            *v = m.0[3 * lobe + k] as f64 / 2f64.powi(ms.m[k]) / n as f64;
                        }
                        let mut e2 = [[0.0; 3]; 3];
                        for (j, (a, b)) in PAIRS.iter().enumerate() {
                            let v = mm.0[6 * lobe + j] as f64 / 2f64.powi(ms.mm[j]) / n as f64;
                            e2[*a][*b] = v;
                            e2[*b][*a] = v;
                        }
                        let mut cov = [[0.0; 3]; 3];
                        for a in 0..3 {
                            for b in 0..3 {
                                cov[a][b] = (e2[a][b] - mean[a] * mean[b]) * n as f64
                                    / (n as f64 - 1.0).max(1.0);
                            }
                        }
                        crate::mean_response::mc_lobe_stats(&mean, &cov, n)
                    })
                    .collect();
                crate::mean_response::DepthStats {
                    layer: prof.layer,
                    depth: prof.layer as f64 - load_layer as f64,
                    lobes,
                }
            })
            .collect()
    });
    Ok(EnsembleOutcome {
        rays,
        outcome: o,
        samples: n,
        histogram: sc
            .output
            .force_histogram
            .clone()
            .zip(p.sums.histogram.clone()),
        max_residual: p.sums.max_residual,
        walls_stderr,
    })
}

/// The mean force vector at a profile site (for tests and summaries).
pub fn mean_force(p: &Profile, j: usize) -> Force {
    [p.force_x[j], p.force_z[j]]
}
