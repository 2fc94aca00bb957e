//! Reports: `result.json`, its tables (`.npy`, CSV, `field.vti`: [`tables`]) and the human
//! summary, written atomically.
//!
//! `result.json` is the contract other tools read. Fields may be added; none is ever renamed.

use crate::arrays;
use crate::coarse_graining::coulomb::{coulomb_verdict, CoulombVerdict};
use crate::coarse_graining::StressField;
use crate::comparison::{self, Comparison};
use crate::engine::{Diagnostics, ForceXZ, Outcome, Profile, RowBalance, RowForces, Walls};
use crate::io::{write_file, Intent, OutputClaim, RESPONSE_CSV, RESULT};
use crate::scenario::Valid;
use crate::theory::{self, Theory};
use crate::units::{self, csv_number, Units};
use ndarray::Array1;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub use crate::io::write_atomic;
pub mod tables;
/// Errors while writing results (the crate's one writer lives in [`crate::io`]).
pub use crate::io::WriteError as ReportError;
pub use tables::{ArraysBlock, ResponseTable, TableRef, CSV_MAX_ROWS, INLINE_MAX_VALUES};

/// Lattice facts in result.json.
#[derive(Clone, Debug, Serialize)]
pub struct LatticeFacts {
    /// Horizontal distance between neighbouring grains of a layer.
    pub column_spacing: f64,
    /// Vertical distance between layers.
    pub layer_spacing: f64,
    /// Grain layers.
    pub layers: usize,
    /// Grains in the full domain (an integer in JSON).
    pub grains: u64,
}

/// Timing facts in result.json.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    /// Wall-clock seconds of the propagation.
    pub seconds: f64,
    /// Grains visited by the kernels.
    pub grain_updates: u64,
    /// `grain_updates / seconds`.
    pub updates_per_second: f64,
    /// Threads used.
    pub threads: usize,
}

/// Conservation check: base + walls against the total load.
#[derive(Clone, Debug, Serialize)]
pub struct Conservation {
    /// Total force arriving on the support.
    pub base: ForceXZ,
    /// Base plus walls minus total load.
    pub residual: ForceXZ,
    /// |residual| / |total load|.
    pub relative: f64,
}

/// The whole result.json document.
#[derive(Clone, Debug, Serialize)]
pub struct ResultDoc {
    /// Version of forcelattice that produced the file.
    pub forcelattice_version: String,
    /// The normalised scenario actually run (defaults filled in, overrides applied).
    pub scenario: serde_json::Value,
    /// What the scenario's shorthands stand for (a rule preset's explicit rule, the surface
    /// slope of `"repose"`), if it uses any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resolved: Option<crate::scenario::Resolved>,
    /// Lattice facts.
    pub lattice: LatticeFacts,
    /// The unit of every kind of quantity, and each table file's columns ([`crate::units`]).
    pub units: Units,
    /// Where the tables are (`.npy` files, CSV twins, `field.vti`) and whether this document
    /// holds them inline too ([`tables`]).
    pub arrays: ArraysBlock,
    /// Sum of all applied loads.
    pub total_load: ForceXZ,
    /// Base profile.
    pub base: Profile,
    /// Requested profiles.
    pub profiles: Vec<Profile>,
    /// Side-wall forces (walled slabs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walls: Option<Walls>,
    /// Row-force balance (Trollope).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub row_balance: Option<RowBalance>,
    /// Trollope's row forces at the layers of `output.row_forces`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub row_forces: Vec<RowForces>,
    /// Conservation check.
    pub conservation: Conservation,
    /// Tension and conditioning diagnostics.
    pub diagnostics: Diagnostics,
    /// Timing.
    pub timing: Timing,
    /// Realisations behind the numbers (1 for a deterministic rule).
    pub samples: u64,
    /// Seed of the random streams.
    pub seed: u64,
    /// Ensemble facts (noisy rules).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ensemble: Option<EnsembleFacts>,
    /// Distribution of single-grain loads (when requested).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_histogram: Option<HistogramDoc>,
    /// Noisy point-load responses: mean rays, predicted and measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_response: Option<MeanResponseDoc>,
    /// The coarse-grained stress field `output.field` asked for (or a wedge's default field,
    /// marked `default_bins`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<StressField>,
    /// The Coulomb verdict on the coarse-grained field (every run with a field that is not the
    /// internal sample: wedges always, slabs with `output.field`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coulomb: Option<CoulombVerdict>,
    /// A stratified run (`lattice.strata`): each stratum's closure, predicted and fitted on the
    /// field inside it, and each interface's conservation (docs/strata.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strata: Option<crate::comparison::strata::StrataComparison>,
    /// Continuum predictions for the scenario (base profile on the base's x grid).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theory: Option<Theory>,
    /// How close the lattice came to the continuum.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comparison: Option<Comparison>,
    /// Scalars of the base profile: centre value, maximum and its position, dip depth
    /// ([`crate::base_summary`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_summary: Option<crate::base_summary::BaseSummary>,
    /// Every value of this document that is NaN or infinite (written as `null` by JSON), by path:
    /// flagged here and in the summary, never silent. Empty (and left out) for a sound run.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub non_finite: Vec<String>,
}

/// A ray's speed and diffusion constant measured from the Monte Carlo mean, with standard errors.
#[derive(Clone, Debug, Serialize)]
pub struct RayFit {
    /// Horizontal distance per layer.
    pub speed: f64,
    /// Its standard error.
    pub speed_stderr: f64,
    /// Diffusion constant (variance grows by 2D per layer).
    pub diffusion: f64,
    /// Its standard error.
    pub diffusion_stderr: f64,
}

/// Mean response of a noisy rule: the exact averaged recursion against the Monte Carlo mean.
#[derive(Clone, Debug, Serialize)]
pub struct MeanResponseDoc {
    /// Rays of the averaged layer operator's symbol (small-k expansion), sorted by speed.
    pub theory_rays: Vec<crate::mean_response::RayTheory>,
    /// Lobe centroids and variances of the exact mean recursion at each recorded depth.
    pub exact: Vec<crate::mean_response::DepthStats>,
    /// The same measured from the Monte Carlo mean, with standard errors.
    pub measured: Vec<crate::mean_response::DepthStats>,
    /// Speeds and diffusion constants fitted between the shallowest and deepest recorded depths.
    pub measured_rays: Vec<RayFit>,
    /// The same fit applied to the exact recursion.
    pub exact_rays: Vec<RayFit>,
    /// Most negative (tensile) value of the exact mean base profile's σzz (reported, not clipped).
    pub min_mean_sigma_zz: f64,
}

/// Fit ray speeds and diffusion constants between the first and last depth of `stats`.
pub fn fit_rays(stats: &[crate::mean_response::DepthStats]) -> Vec<RayFit> {
    let (Some(a), Some(b)) = (stats.first(), stats.last()) else {
        return Vec::new();
    };
    let dd = b.depth - a.depth;
    if dd <= 0.0 {
        return Vec::new();
    }
    a.lobes
        .iter()
        .zip(&b.lobes)
        .map(|(la, lb)| RayFit {
            speed: (lb.centroid - la.centroid) / dd,
            speed_stderr: la.centroid_stderr.hypot(lb.centroid_stderr) / dd,
            diffusion: (lb.variance - la.variance) / (2.0 * dd),
            diffusion_stderr: la.variance_stderr.hypot(lb.variance_stderr) / (2.0 * dd),
        })
        .collect()
}

/// Facts about an ensemble run.
#[derive(Clone, Debug, Serialize)]
pub struct EnsembleFacts {
    /// First realisation index included.
    pub start: u64,
    /// One past the last realisation index included.
    pub end: u64,
    /// Realisations the scenario asks for in all.
    pub samples_requested: u64,
    /// Largest relative conservation residual of any single realisation.
    pub max_conservation_residual: f64,
    /// Standard errors of the mean wall forces (left fx, left fz, right fx, right fz).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walls_stderr: Option<[f64; 4]>,
    /// How the statistics were reduced.
    pub reduction: &'static str,
    /// Set only for a `merge --partial` whose shards miss some realisations: the realisation
    /// ranges the means are over (the result is partial).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub partial_ranges: Option<Vec<[u64; 2]>>,
    /// What is left out of the document and why, never written as NaN (one realisation has no
    /// standard errors; mean-ray statistics with an empty lobe have no centroid).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// The pooled distribution P(v) of v = load / mean load over one layer and the ensemble.
///
/// The per-bin arrays are 1-D over the bins (`edges` has one more value); v is dimensionless.
/// result.json writes them as plain lists.
#[derive(Clone, Debug, Serialize)]
pub struct HistogramDoc {
    /// Layer whose received vertical forces were binned.
    pub layer: usize,
    /// Bin edges (bins + 1 values on [0, max]).
    #[serde(serialize_with = "arrays::list")]
    pub edges: Array1<f64>,
    /// Bin centres.
    #[serde(serialize_with = "arrays::list")]
    pub v: Array1<f64>,
    /// Counts per bin.
    #[serde(serialize_with = "arrays::list")]
    pub counts: Array1<u64>,
    /// Normalised density: counts / (total × bin width), total including overflow and negatives.
    #[serde(serialize_with = "arrays::list")]
    pub density: Array1<f64>,
    /// Values above max.
    pub overflow: u64,
    /// Negative (tensile) values.
    pub negative: u64,
    /// All values pooled.
    pub total: u64,
    /// Theory density at the bin centres, where one exists (q-model, q uniform on the simplex).
    #[serde(
        serialize_with = "arrays::option_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub theory: Option<Array1<f64>>,
    /// Which theory.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theory_name: Option<String>,
}

impl ResultDoc {
    /// Assemble the document for one run.
    pub fn new(sc: &Valid, out: &Outcome, seconds: f64, threads: usize) -> ResultDoc {
        let base = out.base.total();
        let mut acc = [base[0], base[1]];
        if let Some(w) = &out.walls {
            acc[0] += w.left.fx + w.right.fx;
            acc[1] += w.left.fz + w.right.fz;
        }
        let res = [acc[0] - out.total_load.fx, acc[1] - out.total_load.fz];
        let norm = out.total_load.fx.hypot(out.total_load.fz);
        let relative = if norm > 0.0 {
            res[0].hypot(res[1]) / norm
        } else {
            res[0].hypot(res[1])
        };
        let theory = theory::predict(sc, &out.base.x).ok();
        let comparison = theory.as_ref().map(|t| comparison::compare(sc, out, t));
        let field = out.field.clone().filter(|f| !f.is_sampled());
        ResultDoc {
            strata: crate::comparison::strata::compare(sc, out),
            coulomb: field
                .as_ref()
                .and_then(|f| coulomb_verdict(f, sc.material.as_ref())),
            field,
            theory,
            comparison,
            forcelattice_version: env!("CARGO_PKG_VERSION").to_string(),
            scenario: sc.to_value(),
            resolved: sc.resolved(),
            lattice: LatticeFacts {
                column_spacing: out.column_spacing,
                layer_spacing: out.layer_spacing,
                layers: out.layers,
                // a count: the engine sums it in f64 (exact below 2^53)
                grains: out.grains.round() as u64,
            },
            units: Units::default(),
            arrays: ArraysBlock::default(),
            total_load: out.total_load,
            base: out.base.clone(),
            profiles: out.profiles.clone(),
            walls: out.walls,
            row_balance: out.row_balance,
            row_forces: out.row_forces.clone(),
            conservation: Conservation {
                base: base.into(),
                residual: res.into(),
                relative,
            },
            diagnostics: out.diagnostics.clone(),
            timing: Timing {
                seconds,
                grain_updates: out.grain_updates,
                updates_per_second: if seconds > 0.0 {
                    out.grain_updates as f64 / seconds
                } else {
                    0.0
                },
                threads,
            },
            samples: 1,
            base_summary: crate::base_summary::BaseSummary::of(&out.base),
            seed: sc.seed,
            ensemble: None,
            force_histogram: None,
            mean_response: None,
            non_finite: Vec::new(),
        }
        .flagged()
    }

    /// The document with [`ResultDoc::non_finite`], the [`ResultDoc::arrays`] block and the
    /// tables of [`ResultDoc::units`] filled in.
    fn flagged(mut self) -> ResultDoc {
        self.non_finite.clear();
        self.non_finite = crate::finite::non_finite_paths(&self);
        let (block, listing) = tables::block(&self);
        self.arrays = block;
        self.units = listing
            .iter()
            .fold(Units::default(), |u, (file, cols)| u.with_table(file, cols));
        self
    }

    /// The document with the heat map of a point response added to its tables (`arrays.response`
    /// and `units.tables`): call it before writing with [`write_run_files`] and the same `r`.
    pub fn with_response(mut self, r: &ResponseTable<'_>) -> ResultDoc {
        let (t, listing) = tables::response_ref(r);
        if t.csv.is_none() {
            self.arrays.csv_skipped.push(RESPONSE_CSV.to_string());
        }
        for (file, cols) in &listing {
            self.units = std::mem::take(&mut self.units).with_table(file, cols);
        }
        self.arrays.response = Some(t);
        self
    }

    /// Assemble the document for an ensemble run.
    pub fn from_ensemble(
        sc: &Valid,
        e: &crate::ensemble::EnsembleOutcome,
        range: (u64, u64),
        seconds: f64,
        threads: usize,
    ) -> ResultDoc {
        let mut doc = ResultDoc::new(sc, &e.outcome, seconds, threads);
        doc.samples = e.samples;
        doc.conservation.relative = doc.conservation.relative.max(e.max_residual);
        doc.ensemble = Some(EnsembleFacts {
            start: range.0,
            end: range.1,
            samples_requested: sc.samples,
            max_conservation_residual: e.max_residual,
            walls_stderr: e.walls_stderr,
            reduction: "exact 128-bit fixed-point sums: identical for any thread count, shard split or resume",
            partial_ranges: None,
            notes: if e.samples < 2 {
                vec!["standard errors: none, one realisation has no standard error (run samples \
                      >= 2); sigma_zz_stderr, sigma_xz_stderr, walls_stderr and the measured mean \
                      rays are left out"
                    .to_string()]
            } else {
                Vec::new()
            },
        });
        if let (Some(measured), Some(centre)) = (&e.rays, crate::ensemble::response_centre(sc)) {
            if let Ok(exact) = crate::mean_response::exact_mean(sc) {
                let load_layer = sc.load.point_loads[0].layer;
                let single = crate::mean_response::is_scalar(sc);
                let ex =
                    crate::mean_response::exact_depth_stats(&exact, centre, load_layer, single);
                doc.mean_response = Some(MeanResponseDoc {
                    theory_rays: crate::mean_response::mean_rays(sc),
                    exact_rays: fit_rays(&ex),
                    exact: ex,
                    measured_rays: fit_rays(measured),
                    measured: measured.clone(),
                    min_mean_sigma_zz: exact
                        .base
                        .sigma_zz
                        .iter()
                        .fold(f64::INFINITY, |m, v| m.min(*v)),
                });
            }
        }
        if let Some(m) = &doc.mean_response {
            let bad = crate::finite::non_finite_paths(m);
            if !bad.is_empty() {
                // a lobe that carries no force at some depth has no centroid (the response
                // wrapped around a narrow periodic slab, or it left through a wall)
                doc.mean_response = None;
                if let Some(ens) = doc.ensemble.as_mut() {
                    ens.notes.push(format!(
                        "mean_response: left out, its ray statistics are undefined ({}): a lobe \
                         carries no force at a recorded depth (a response wrapped around a narrow \
                         periodic slab, or absorbed by a wall)",
                        bad.join(", ")
                    ));
                }
            }
        }
        doc.force_histogram = e.histogram.as_ref().map(|(spec, c)| {
            let width = spec.max / spec.bins as f64;
            let total = c.counts.iter().sum::<u64>() + c.overflow + c.negative;
            let v = Array1::from_shape_fn(spec.bins, |j| (j as f64 + 0.5) * width);
            let (theory, theory_name) = match sc.rule.load_density() {
                Some((name, density)) => (Some(v.mapv(density)), Some(name)),
                None => (None, None),
            };
            let counts = Array1::from_vec(c.counts.clone());
            HistogramDoc {
                layer: spec.layer,
                edges: Array1::from_shape_fn(spec.bins + 1, |j| j as f64 * width),
                density: counts.mapv(|k| {
                    if total > 0 {
                        k as f64 / (total as f64 * width)
                    } else {
                        0.0
                    }
                }),
                v,
                counts,
                overflow: c.overflow,
                negative: c.negative,
                total,
                theory,
                theory_name,
            }
        });
        doc.flagged()
    }

    /// A few lines for the terminal.
    pub fn summary(&self) -> String {
        let name = self.scenario["name"].as_str().unwrap_or("");
        let ens = match &self.ensemble {
            Some(e) => format!(
                "ensemble of {} realisations ({}..{}) of seed {}; ",
                self.samples, e.start, e.end, self.seed
            ),
            None => String::new(),
        };
        let b = &self.base;
        let (imax, smax) =
            b.sigma_zz
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |acc, (i, &v)| if v > acc.1 { (i, v) } else { acc },
                );
        let centre =
            b.x.iter()
                .enumerate()
                .min_by(|a, c| a.1.abs().total_cmp(&c.1.abs()))
                .map(|(i, _)| b.sigma_zz[i])
                .unwrap_or(0.0);
        let mut s = format!(
            "{name}: {ens}{} layers, {} grains, {:.3e} grain updates in {:.3} s ({:.3e}/s)\n",
            self.lattice.layers,
            self.lattice.grains,
            self.timing.grain_updates as f64,
            self.timing.seconds,
            self.timing.updates_per_second
        );
        s += &format!(
            "total load (fx, fz) = ({:.6e}, {:.6e}); base + walls conserve it to {:.1e} relative\n",
            self.total_load.fx, self.total_load.fz, self.conservation.relative
        );
        if let Some(r) = &self.resolved {
            s += &r.summary();
        }
        if !b.x.is_empty() {
            s += &format!(
                "base: {} sites; max sigma_zz = {} at x = {:.4}; sigma_zz at centre = {}\n",
                b.x.len(),
                fixed_or_exp(smax),
                b.x[imax],
                fixed_or_exp(centre)
            );
        }
        if let Some(w) = &self.walls {
            s += &format!(
                "walls: left (fx, fz) = ({:.6e}, {:.6e}), right = ({:.6e}, {:.6e})\n",
                w.left.fx, w.left.fz, w.right.fx, w.right.fz
            );
            if let Some(t) = w.wall_friction_tan {
                s += &format!(
                    "walls: frictional, fz/|fx| = {:.9} and {:.9} (tan phi_w = {t:.9})\n",
                    w.left.fz / w.left.fx.abs(),
                    w.right.fz / w.right.fx.abs()
                );
            }
        }
        if let Some(j) = self.comparison.as_ref().and_then(|c| c.janssen.as_ref()) {
            s += &crate::comparison::janssen::summary(
                j,
                self.theory.as_ref().and_then(|t| t.janssen.as_ref()),
            );
        }
        if let Some(c) = &self.comparison {
            s += &comparison_summary(c);
            // fit-versus-prediction mismatches and noise instability (comparison::checks)
            for w in &c.warnings {
                s += &format!("warning: {w}\n");
            }
        }
        if let Some(st) = &self.strata {
            s += &crate::comparison::strata::summary(st);
        }
        if let Some(c) = &self.coulomb {
            s += &coulomb_summary(c);
        }
        let dg = &self.diagnostics;
        if let Some(t) = &dg.first_tensile {
            s += &format!(
                "warning: {} of {} contacts are tensile (pulling); the first at layer {}, x = {:.4} ({} contact, force {:.6e}); min contact force {:.6e}\n",
                dg.tensile_contacts,
                dg.contacts,
                t.layer,
                t.x,
                t.contact,
                t.force,
                dg.min_force.unwrap_or(0.0)
            );
        }
        if !self.arrays.csv_skipped.is_empty() {
            s += &format!(
                "tables: {} not written (a CSV table has at most {} rows); the .npy files hold \
                 every table\n",
                self.arrays.csv_skipped.join(", "),
                self.arrays.csv_max_rows
            );
        }
        if !self.arrays.inline {
            s += &format!(
                "tables: {} numbers, more than {} to hold inline: result.json names their .npy \
                 files (its arrays block) instead of listing them\n",
                self.arrays.values, self.arrays.inline_max_values
            );
        }
        if !self.non_finite.is_empty() {
            s += &format!(
                "warning: {} values are not finite and are written as null in result.json \
                 (listed under non_finite): {}\n",
                self.non_finite.len(),
                self.non_finite.join(", ")
            );
        }
        if let Some(r) = &self.row_balance {
            if r.unbalanced_rows > 0 {
                s += &format!(
                    "warning: {} rows with unbalanced horizontal forces (incompatible load), max mismatch {:.3e}, first at layer {}\n",
                    r.unbalanced_rows,
                    r.max_mismatch,
                    r.first_layer.unwrap_or(0)
                );
            }
        }
        s
    }
}

/// The Coulomb verdict's line, and its warning when the pile could not stand.
fn coulomb_summary(c: &CoulombVerdict) -> String {
    let verdict = match (c.friction_deg, c.admissible) {
        (Some(phi), Some(true)) => format!("admissible for friction {phi} deg"),
        (Some(phi), _) => format!("NOT admissible for friction {phi} deg"),
        _ => "no material.friction_deg given".to_string(),
    };
    let mut s = format!(
        "coulomb: max mobilised friction {:.2} deg at x = {:.1}, z = {:.1} ({} of {} bins counted); {verdict}\n",
        c.max_mobilised_deg, c.x, c.z, c.counted_bins, c.bins
    );
    if let Some(w) = &c.warning {
        s += &format!("warning: {w}\n");
    }
    s
}

/// `v` with 6 decimals, or in exponent form when that would print 0.000000 for a non-zero value
/// or hundreds of digits (the summary's numbers stay true for any force unit).
fn fixed_or_exp(v: f64) -> String {
    if v == 0.0 || (1e-4..1e12).contains(&v.abs()) {
        format!("{v:.6}")
    } else {
        format!("{v:.6e}")
    }
}

/// The centreline band of a wedge's base: the raw sites and the binned lattice near x = 0, and
/// the sentence saying what a large site-wise error there means.
fn centreline_summary(z: &crate::comparison::centreline::CentrelineComparison) -> String {
    let bins: Vec<String> = z
        .bins
        .iter()
        .map(|b| format!("{} {:.2}%", b.sites, 100.0 * b.max_rel))
        .collect();
    let innermost = z.bins.first().map_or(0.0, |b| b.innermost_rel);
    let mut s = format!(
        "centreline ({}): |x| < {:.1}, max site error by bin size (sites) {}; innermost site {:+.2}%; fan ripple {:+.2}/{:+.2}%\n",
        match (z.construction, z.junction) {
            (crate::scenario::Construction::Sieved, _) => "sieved: no junction",
            (_, crate::scenario::Centreline::Linear) => "linear",
            (_, crate::scenario::Centreline::CentreGrain) => "centre_grain",
        },
        z.half_width,
        bins.join(", "),
        100.0 * innermost,
        100.0 * z.ripple_rel[0],
        100.0 * z.ripple_rel[1]
    );
    if let Some(n) = &z.note {
        s += &format!("centreline: {n}\n");
    }
    s
}

/// The comparison's headline numbers, one line each.
fn comparison_summary(c: &Comparison) -> String {
    let opt = |v: Option<f64>| v.map_or("-".to_string(), fixed_or_exp);
    let mut s = String::new();
    if let Some(b) = &c.base {
        s += &format!(
            "continuum: base sigma_zz L1 {:.3}% (binned {:.3}%), RMS {:.3}%, max {:.2}% of max at x = {:.4}\n",
            100.0 * b.sigma_zz.l1_rel,
            100.0 * b.sigma_zz.l1_rel_binned,
            100.0 * b.sigma_zz.rms_rel,
            100.0 * b.sigma_zz.max_rel,
            b.sigma_zz.max_at_x
        );
    }
    if let Some(z) = &c.centreline {
        s += &centreline_summary(z);
    }
    if let Some(f) = &c.osl_fit {
        s += &format!(
            "OSL fit ({}, {} bins): eta = {} (predicted {}), mu = {} (predicted {}), residual {:.1e}\n",
            f.source,
            f.bins_used,
            opt(f.eta),
            opt(f.eta_predicted),
            opt(f.mu),
            opt(f.mu_predicted),
            f.residual_rel
        );
    }
    if let Some(r) = &c.rays {
        if let Some(d) = r.depths.last() {
            s += &format!(
                "rays at layer {}: {} found, {} predicted; max |dx| = {:.3e}, max |dfz|/|fz| = {:.3e}\n",
                d.layer,
                d.measured.len(),
                d.predicted.len(),
                r.max_abs_dx,
                r.max_abs_fz_rel
            );
        }
    }
    s
}

/// Header of a profile CSV: plain column names ([`units::PROFILE_COLUMNS`]); their units are
/// in result.json's `units` block.
///
/// Lengths are in layer spacings (h = 1); forces in the units of the scenario's loads (grain
/// weight, point loads); σ is force per unit horizontal length (the receiving site's Voronoi
/// width), so ρg = grain_weight / (column_spacing · layer_spacing).
pub const PROFILE_CSV_HEADER: &str = "layer,z,x,sigma_zz,sigma_xz,force_z,force_x";

/// The columns of `p`'s CSV table: [`units::PROFILE_COLUMNS`], and for an ensemble with standard
/// errors [`units::PROFILE_STDERR_COLUMNS`].
pub fn profile_columns(p: &Profile) -> Vec<units::Column> {
    let mut cols = units::PROFILE_COLUMNS.to_vec();
    if p.sigma_zz_stderr.is_some() && p.sigma_xz_stderr.is_some() {
        cols.extend(units::PROFILE_STDERR_COLUMNS);
    }
    cols
}

/// CSV of a profile: one plain header row (no units, no comment lines, so pandas, gnuplot and
/// spreadsheets read it as it is), then one row per site. Ensembles add the standard errors
/// `sigma_zz_stderr` and `sigma_xz_stderr`. A value that is not finite is an empty field.
pub fn profile_csv(p: &Profile) -> String {
    let mut s = units::header(&profile_columns(p));
    let errors = p.sigma_zz_stderr.as_ref().zip(p.sigma_xz_stderr.as_ref());
    s.push('\n');
    let n = csv_number;
    for i in 0..p.x.len() {
        s += &format!(
            "{},{},{},{},{},{},{}",
            p.layer,
            n(p.z),
            n(p.x[i]),
            n(p.sigma_zz[i]),
            n(p.sigma_xz[i]),
            n(p.force_z[i]),
            n(p.force_x[i])
        );
        if let Some((ez, ex)) = errors {
            s += &format!(",{},{}", n(ez[i]), n(ex[i]));
        }
        s.push('\n');
    }
    s
}

/// CSV of the force histogram: [`units::HISTOGRAM_COLUMNS`], one row per bin; the totals repeat
/// on every row so the file stands alone; `theory_density` is empty without a theory.
pub fn histogram_csv(h: &HistogramDoc) -> String {
    let mut s = units::header(&units::HISTOGRAM_COLUMNS);
    s.push('\n');
    // a missing bin value (no theory) is an empty field, like a non-finite one
    let n = |v: Option<&f64>| csv_number(v.copied().unwrap_or(f64::NAN));
    for j in 0..h.counts.len() {
        s += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            h.layer,
            n(h.edges.get(j)),
            n(h.edges.get(j + 1)),
            h.counts[j],
            n(h.density.get(j)),
            n(h.theory.as_ref().and_then(|t| t.get(j))),
            h.total,
            h.overflow,
            h.negative
        );
    }
    s
}

/// Write result.json and its tables into `dir` as one transaction: `dir` is claimed (a
/// second writer fails, an existing result.json is kept without `overwrite`), the files are
/// staged beside it and replace its contents in one step (see [`crate::io::claim`]).
pub fn write_result(
    dir: &Path,
    doc: &ResultDoc,
    overwrite: bool,
) -> Result<Vec<PathBuf>, ReportError> {
    let claim = OutputClaim::acquire(dir, Intent::Run { overwrite })?;
    let stage = claim.stage()?;
    let names = write_result_files(stage.path(), doc)?;
    stage.commit()?;
    Ok(names
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| dir.join(n))
        .collect())
}

/// The bytes of result.json for `doc`, exactly as [`write_run_files`] writes them (the tables
/// inline only when `doc.arrays.inline`): what a front end (the Python module's
/// `Result.to_json()`) returns.
pub fn result_json(doc: &ResultDoc) -> Result<Vec<u8>, serde_json::Error> {
    if doc.arrays.inline {
        serde_json::to_vec_pretty(doc)
    } else {
        arrays::without_tables(|| serde_json::to_vec_pretty(doc))
    }
}

/// Write result.json and its tables into the (staging) directory `dir`, result.json last,
/// and return their paths there: [`write_run_files`] without a heat map.
pub fn write_result_files(dir: &Path, doc: &ResultDoc) -> Result<Vec<PathBuf>, ReportError> {
    write_run_files(dir, doc, None)
}

/// Write a run's files into the directory `dir` (a staging directory, or any directory a front
/// end chooses): every table `doc.arrays` lists (`.npy` files, the CSV twins it keeps,
/// `field.vti`; the heat map `response` when `doc` was built [`ResultDoc::with_response`] of
/// it), then result.json, with the tables inline only when `doc.arrays.inline`. Returns the
/// paths written. Plain writes: for a transaction use [`write_result`] or `app::run::write`.
pub fn write_run_files(
    dir: &Path,
    doc: &ResultDoc,
    response: Option<&ResponseTable<'_>>,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut written = tables::write_tables(dir, doc, response)?;
    write_file(&dir.join(RESULT), &result_json(doc)?)?;
    written.push(dir.join(RESULT));
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::HistogramDoc;
    use ndarray::array;
    use serde::Serialize;

    /// The layout of `HistogramDoc` before its arrays became `Array1`s.
    #[derive(Serialize)]
    struct OldHistogramDoc {
        layer: usize,
        edges: Vec<f64>,
        v: Vec<f64>,
        counts: Vec<u64>,
        density: Vec<f64>,
        overflow: u64,
        negative: u64,
        total: u64,
        #[serde(skip_serializing_if = "Option::is_none")]
        theory: Option<Vec<f64>>,
        #[serde(skip_serializing_if = "Option::is_none")]
        theory_name: Option<String>,
    }

    /// result.json keeps the histogram's layout (plain lists), with and without a theory; the
    /// arrays are 1-D over the bins, `edges` one longer.
    #[test]
    fn histogram_json_is_the_old_layout() {
        for theory in [None, Some(vec![0.9, 0.4, 0.1])] {
            let new = HistogramDoc {
                layer: 7,
                edges: array![0.0, 0.5, 1.0, 1.5],
                v: array![0.25, 0.75, 1.25],
                counts: array![3, 0, 1],
                density: array![1.2, 0.0, 0.4],
                overflow: 1,
                negative: 0,
                total: 5,
                theory: theory.clone().map(ndarray::Array1::from_vec),
                theory_name: theory.as_ref().map(|_| "q-model".to_string()),
            };
            let old = OldHistogramDoc {
                layer: 7,
                edges: vec![0.0, 0.5, 1.0, 1.5],
                v: vec![0.25, 0.75, 1.25],
                counts: vec![3, 0, 1],
                density: vec![1.2, 0.0, 0.4],
                overflow: 1,
                negative: 0,
                total: 5,
                theory_name: theory.as_ref().map(|_| "q-model".to_string()),
                theory,
            };
            assert_eq!(
                serde_json::to_string_pretty(&new).unwrap(),
                serde_json::to_string_pretty(&old).unwrap()
            );
            assert_eq!(new.edges.len(), new.counts.len() + 1);
            assert_eq!(new.v.dim(), new.density.dim());
        }
    }
}
