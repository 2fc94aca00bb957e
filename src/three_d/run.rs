//! A validated 3D scenario through the engine, and everything its result document reports:
//! the base table, the rings of `base_radial`, the three-ray theory and its comparison, the
//! point-response rays, the q-model's load statistics.

use super::domain::{Domain3d, Rows};
use super::engine::{propagate, Load3, Loading, Outcome3d};
use super::kernels::{QFixed, QNoisy, Symmetric3};
use super::osl::{compare as compare_osl, ConeClosure, OslCone};
use super::poured::{propagate_poured, PouredRule, PouredStats, POURED_SPACING};
use super::rays::cone_base;
use super::report::{
    Comparison3d, ForceStats, LatticeDoc, PointRay3d, PouredDoc, Radial, ResultDoc3d, Theory3d,
};
use crate::rng::block_stream;
use crate::scenario::three_d::{fpa_angles, Lattice3d, Rule3d, Stacking, Valid3d};
use std::time::Instant;
use thiserror::Error;

/// Why a 3D run failed.
#[derive(Debug, Error)]
pub enum Run3dError {
    /// A point load is not on a grain of its layer.
    #[error("load.point_loads[{index}] at (x, y) = ({x}, {y}) is outside layer {layer} of the lattice: put it on a grain (a cone's layer n has radius χ(n + ½))")]
    LoadOutside {
        /// Which load.
        index: usize,
        /// Its layer.
        layer: usize,
        /// Its position.
        x: f64,
        /// Its position.
        y: f64,
    },
    /// The rule's fractions could not be prepared (validation should have caught it).
    #[error("rule.q: {0}")]
    Fractions(String),
    /// `--shard` given for a 3D scenario.
    #[error("--shard splits the realisations of an ensemble; a 3D run is one realisation (issue 18: 3D ensembles, shards and resume are not implemented)")]
    NoShards,
    /// The buffers would not fit the limit.
    #[error("a 3D lattice of {rows} × {cols} sites per layer needs {mb} MB of buffers, more than the 3D limit of {limit} MB: use fewer layers or a narrower slab")]
    TooLarge {
        /// Rows of the widest layer.
        rows: usize,
        /// Columns of the widest layer.
        cols: usize,
        /// Megabytes needed.
        mb: usize,
        /// The limit.
        limit: usize,
    },
}

/// Buffer memory a 3D run may take (two buffers of three f64 per site).
pub const MAX_BUFFER_MB: usize = 4096;

/// A finished 3D run: its result document and the engine's outcome.
#[derive(Clone, Debug)]
pub struct Run3d {
    /// result.json.
    pub doc: ResultDoc3d,
    /// The forces.
    pub outcome: Outcome3d,
    /// What the sharing of a poured cone's bonds did at the rim (None for other lattices).
    pub poured: Option<PouredStats>,
}

/// The bond reach per layer of the scenario's rule (`tan θ`; the q-model's unit spacing).
pub fn reach(sc: &Valid3d) -> f64 {
    match &sc.rule {
        Rule3d::Symmetric { theta_deg } => theta_deg.to_radians().tan(),
        Rule3d::QModel { .. } => match sc.lattice.stacking() {
            Stacking::Triangular => 1.0 / 3f64.sqrt(),
            Stacking::Square => 1.0 / 2f64.sqrt(),
        },
        // a poured cone's layers: unit spacing; its bonds land between the sites
        Rule3d::Fpa { .. } | Rule3d::Asymmetric { .. } => POURED_SPACING / 3f64.sqrt(),
    }
}

/// Run a validated 3D scenario.
pub fn compute(sc: &Valid3d) -> Result<Run3d, Run3dError> {
    let t = reach(sc);
    let domain = Domain3d::new(&sc.lattice, t);
    let (rows, cols) = domain.max_extent();
    let mb = (rows + 8) * (cols + 8) * 6 * 8 / (1 << 20);
    if mb > MAX_BUFFER_MB {
        return Err(Run3dError::TooLarge {
            rows,
            cols,
            mb,
            limit: MAX_BUFFER_MB,
        });
    }
    let loading = resolve_loads(sc, &domain)?;
    let g = domain.geometry;
    let t0 = Instant::now();
    let mut poured = None;
    let mut run_poured = |rule: PouredRule| {
        let (o, stats) = propagate_poured(&domain, &rule, &loading);
        poured = Some((rule, stats));
        o
    };
    let outcome = match &sc.rule {
        Rule3d::Symmetric { .. } => {
            let u = [0, 1, 2].map(|k| g.bond_direction(k));
            propagate(&domain, &mut Symmetric3::new(t, u), &loading)
        }
        Rule3d::QModel { neighbours, q } => {
            let sampler = q
                .sampler(*neighbours)
                .map_err(|e| Run3dError::Fractions(e.to_string()))?;
            if sampler.is_fixed() {
                let mut f = vec![0.0; *neighbours];
                sampler.fill_fractions(&mut block_stream(sc.seed, 0), &mut f);
                propagate(&domain, &mut QFixed::new(f), &loading)
            } else {
                let mut k = QNoisy::new(sampler, block_stream(sc.seed, 0), cols + 8);
                propagate(&domain, &mut k, &loading)
            }
        }
        Rule3d::Fpa { repose_deg } => {
            let (l, r) = fpa_angles(*repose_deg);
            run_poured(PouredRule::new(l.to_radians(), r.to_radians()))
        }
        Rule3d::Asymmetric {
            theta_left_deg,
            theta_right_deg,
        } => run_poured(PouredRule::new(
            theta_left_deg.to_radians(),
            theta_right_deg.to_radians(),
        )),
    };
    let seconds = t0.elapsed().as_secs_f64();
    let doc = build_doc(sc, &domain, &loading, &outcome, poured, seconds);
    Ok(Run3d {
        doc,
        outcome,
        poured: poured.map(|p| p.1),
    })
}

fn resolve_loads(sc: &Valid3d, domain: &Domain3d) -> Result<Loading, Run3dError> {
    let g = domain.geometry;
    let mut rows = Rows::default();
    let mut loads = Vec::new();
    for (index, p) in sc.load.point_loads.iter().enumerate() {
        let (mut i, mut j) = g.nearest(p.layer, p.x, p.y);
        if let Some(w) = domain.periodic() {
            let c = -domain.slab_origin();
            i = (i + c).rem_euclid(w) - c;
            j = (j + c).rem_euclid(w) - c;
        }
        domain.layer(p.layer, &mut rows);
        let (lo, hi) = rows.range(j);
        if !(lo..hi).contains(&i) {
            return Err(Run3dError::LoadOutside {
                index,
                layer: p.layer,
                x: p.x,
                y: p.y,
            });
        }
        loads.push(Load3 {
            layer: p.layer,
            i,
            j,
            f: [p.fx, p.fy, p.fz],
        });
    }
    loads.sort_by_key(|l| l.layer);
    Ok(Loading {
        weight: sc.load.grain_weight,
        overload: sc.load.overload,
        loads,
    })
}

/// The rings of `base_radial`: the azimuthal average of `values` over the grains at
/// `(x, y)`, in rings of width `dr` about the axis.
pub fn rings(
    x: &[f64],
    y: &[f64],
    values: &[&[f64]],
    dr: f64,
) -> (Vec<f64>, Vec<u64>, Vec<Vec<f64>>) {
    let r_max = x
        .iter()
        .zip(y)
        .map(|(a, b)| (a * a + b * b).sqrt())
        .fold(0.0f64, f64::max);
    let n = (r_max / dr).floor() as usize + 1;
    let mut count = vec![0u64; n];
    let mut sums = vec![vec![0.0; n]; values.len()];
    for g in 0..x.len() {
        let k = (((x[g] * x[g] + y[g] * y[g]).sqrt() / dr) as usize).min(n - 1);
        count[k] += 1;
        for (s, v) in sums.iter_mut().zip(values) {
            s[k] += v[g];
        }
    }
    let mut r = Vec::new();
    let mut kept = Vec::new();
    let mut means = vec![Vec::new(); values.len()];
    for k in 0..n {
        if count[k] == 0 {
            continue;
        }
        r.push((k as f64 + 0.5) * dr);
        kept.push(count[k]);
        for (m, s) in means.iter_mut().zip(&sums) {
            m.push(s[k] / count[k] as f64);
        }
    }
    (r, kept, means)
}

/// The CDF of the Gamma law of shape `n` and mean 1 (the q-model's mean-field load law).
pub fn gamma_cdf(n: usize, v: f64) -> f64 {
    if v <= 0.0 {
        return 0.0;
    }
    let x = n as f64 * v;
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..n {
        term *= x / k as f64;
        sum += term;
    }
    1.0 - (-x).exp() * sum
}

/// Kolmogorov–Smirnov distance of the sample `v` (sorted in place) from Gamma(`n`), mean 1.
pub fn ks_gamma(v: &mut [f64], n: usize) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() as f64;
    v.iter()
        .enumerate()
        .map(|(i, x)| {
            let f = gamma_cdf(n, *x);
            (f - i as f64 / m).abs().max(((i + 1) as f64 / m - f).abs())
        })
        .fold(0.0, f64::max)
}

fn build_doc(
    sc: &Valid3d,
    domain: &Domain3d,
    loading: &Loading,
    out: &Outcome3d,
    poured: Option<(PouredRule, PouredStats)>,
    seconds: f64,
) -> ResultDoc3d {
    let g = domain.geometry;
    let area = g.site_area();
    let base = &out.base;
    let szz: Vec<f64> = base.fz.iter().map(|f| f / area).collect();
    let layers = domain.layers;
    let h = layers as f64;
    let rho_g = sc.load.grain_weight / area;
    let symmetric = matches!(sc.rule, Rule3d::Symmetric { .. });
    let dirs = [0, 1, 2].map(|k| g.bond_direction(k));
    // the theory on the base grains, where there is one
    let only_weight = loading.loads.is_empty() && sc.load.overload == 0.0 && rho_g > 0.0;
    let mut warnings = Vec::new();
    // the OSL cone with the rule's own closure (cones under their weight alone)
    let closure = match (&sc.lattice, &sc.rule) {
        (Lattice3d::Cone { .. }, Rule3d::Symmetric { theta_deg }) => {
            Some(ConeClosure::triangular_symmetric(theta_deg.to_radians()))
        }
        (Lattice3d::Cone { .. }, Rule3d::Fpa { repose_deg }) => {
            let (l, r) = fpa_angles(*repose_deg);
            Some(ConeClosure::poured(
                l.to_radians(),
                r.to_radians(),
                Some(*repose_deg),
            ))
        }
        (
            Lattice3d::Cone { .. },
            Rule3d::Asymmetric {
                theta_left_deg,
                theta_right_deg,
            },
        ) => Some(ConeClosure::poured(
            theta_left_deg.to_radians(),
            theta_right_deg.to_radians(),
            None,
        )),
        _ => None,
    };
    let chi = match sc.lattice {
        Lattice3d::Cone { surface_slope, .. } => surface_slope,
        Lattice3d::Slab3d { .. } => f64::NAN,
    };
    let osl: Option<(OslCone, Vec<f64>)> = match closure.filter(|_| only_weight) {
        Some(c) => match OslCone::solve(&c, chi) {
            Ok(o) => {
                let col = base
                    .x
                    .iter()
                    .zip(&base.y)
                    .map(|(x, y)| rho_g * h * o.at(x.hypot(*y) / h))
                    .collect();
                Some((o, col))
            }
            Err(e) => {
                warnings.push(format!("no OSL cone theory: {e}"));
                None
            }
        },
        None => None,
    };
    let theory: Option<(Theory3d, Vec<f64>)> = match (&sc.lattice, symmetric, only_weight) {
        (Lattice3d::Cone { .. }, true, true) => {
            let th = base
                .x
                .iter()
                .zip(&base.y)
                .map(|(x, y)| cone_base([*x, *y], &dirs, g.reach, chi, h, rho_g))
                .collect();
            let mut notes = vec!["exact: the three-ray count is the lattice's own continuum limit (comparison)".to_string()];
            if let Some((o, _)) = &osl {
                notes.push(format!(
                    "also: the OSL cone by characteristics (theory.osl, base_radial.osl_sigma_zz, comparison.osl) with {}; that hoop closure is the OSL model's, an assumption of the continuum, not a property of the three-ray lattice",
                    o.doc.closure
                ));
            }
            Some((
                Theory3d {
                    kind: "three_rays_cone",
                    formula: "sigma_zz(x, y) = (rho g / 3) * sum_k h_k(x, y), h_k the vertical length of ray k's segment inside the cone (docs/cones.md)",
                    rho_g,
                    height: h,
                    notes,
                    osl: osl.as_ref().map(|o| o.0.doc.clone()),
                },
                th,
            ))
        }
        (Lattice3d::Cone { .. }, false, true) if poured.is_some() => osl.as_ref().map(|(o, col)| {
            (
                Theory3d {
                    kind: "osl_cone",
                    formula: "sigma = rho g h S(r/h): the OSL cone by characteristics with the poured rule's own closure (docs/cone-theory.md; theory.osl)",
                    rho_g,
                    height: h,
                    notes: vec![format!(
                        "closure: {}; the OSL continuum is the lattice's own limit, sharing aside (the bonds that land between grains are shared by barycentric weights, a numerical spreading that falls with the height: docs/cones.md)",
                        o.doc.closure
                    )],
                    osl: Some(o.doc.clone()),
                },
                col.clone(),
            )
        }),
        (Lattice3d::Slab3d { .. }, _, true) if domain.periodic().is_some() => Some((
            Theory3d {
                kind: "uniform_slab",
                formula: "sigma_zz = rho g H (every grain's weight reaches the floor; exact for any rule on a periodic slab)",
                rho_g,
                height: h,
                notes: Vec::new(),
                osl: None,
            },
            vec![rho_g * h; szz.len()],
        )),
        _ => None,
    };
    let dr = sc.output.ring_width.unwrap_or(g.spacing);
    let th_col: &[f64] = theory.as_ref().map_or(&[], |t| &t.1[..]);
    // the OSL column of the rings, when it is not the theory itself (the sieved cone)
    let osl_col: Option<&[f64]> = osl.as_ref().filter(|_| symmetric).map(|o| &o.1[..]);
    let mut cols: Vec<&[f64]> = vec![&szz];
    if theory.is_some() {
        cols.push(th_col);
    }
    if let Some(c) = osl_col {
        cols.push(c);
    }
    let (r, count, mut means) = rings(&base.x, &base.y, &cols, dr);
    let osl_rings = osl_col.and_then(|_| means.pop());
    let radial = Radial {
        r,
        count,
        sigma_zz: means.remove(0),
        theory_sigma_zz: means.pop(),
        osl_sigma_zz: osl_rings,
        ring_width: dr,
    };
    let mut comparison = theory.as_ref().map(|(_, th)| {
        let num: f64 = szz.iter().zip(th).map(|(a, b)| (a - b).abs()).sum();
        let den: f64 = th.iter().sum();
        let th_r = radial.theory_sigma_zz.as_deref().unwrap_or(&[]);
        let centre = th_r.first().copied().unwrap_or(f64::NAN);
        let r_base = sc_base_radius(sc, h);
        let max_ring = radial
            .r
            .iter()
            .zip(radial.sigma_zz.iter().zip(th_r))
            .filter(|(r, _)| **r < 0.9 * r_base)
            .map(|(_, (a, b))| (a - b).abs() / centre)
            .fold(0.0, f64::max);
        Comparison3d {
            base_l1_relative: if den > 0.0 { num / den } else { f64::NAN },
            radial_max_relative: max_ring,
            centre_lattice: radial.sigma_zz.first().copied().unwrap_or(f64::NAN),
            centre_theory: centre,
            osl: None,
        }
    });
    let mut theory = theory.map(|t| t.0);
    if let (Some((_, col)), Some(c)) = (&osl, comparison.as_mut()) {
        let rings_osl = radial
            .osl_sigma_zz
            .as_deref()
            .or(radial.theory_sigma_zz.as_deref())
            .unwrap_or(&[]);
        let cmp = compare_osl(
            &szz,
            col,
            &radial.r,
            &radial.sigma_zz,
            rings_osl,
            h,
            rho_g * h,
        );
        if let (Some(t), Some((rule, _))) = (theory.as_mut(), poured.as_ref()) {
            t.notes.push(format!(
                "measured: L1 {:.3} relative over the base, peak ratio lattice/OSL {:.3}; the central ring is {:.3} of the OSL centre: the lattice's axis is starved (no bond lands within s = {:.3} spacings of it), a core that narrows in r/h as 1/sqrt(height) while the profile at fixed r/h > 0 converges (docs/cones.md, Poured cones)",
                cmp.base_l1_relative, cmp.peak_ratio, cmp.centre_ratio, rule.s
            ));
        }
        if let (Some(t), true) = (theory.as_mut(), symmetric) {
            t.notes.push(format!(
                "measured: the lattice (which is the exact three-ray count) and the OSL cone differ by L1 {:.3} relative over the base, centre ratio lattice/OSL {:.3}, peak ratio {:.3}: the averaged closure is not this lattice's continuum",
                cmp.base_l1_relative, cmp.centre_ratio, cmp.peak_ratio
            ));
        }
        c.osl = Some(cmp);
    }
    let poured_doc = poured.map(|(rule, stats)| PouredDoc {
        outward_reach: rule.tr,
        inward_reach: rule.tl,
        inward_sideways_reach: rule.s,
        hoop_nu: rule.hoop_nu(),
        grain_spacing: g.spacing,
        rim_bonds: stats.rim_bonds,
        rim_fz_fraction: stats.rim_fz / out.applied[2].abs().max(1e-300),
        bonds: "per grain, in the frame (e_r outward, e_phi): (tan theta_r, 0) outward, (-tan theta_l, +-s) inward, s = sqrt(tan theta_l (tan theta_l + tan theta_r)); a grain on the axis takes the mean of the three frames e_r = u_k; each bond's force is shared among the three sites of the next layer's triangle around its landing point, by barycentric weights (renormalised over the sites at the rim: rim_fz_fraction)",
    });
    let point_rays = if symmetric && rho_g == 0.0 && sc.load.overload == 0.0 {
        point_rays(domain, loading, out)
    } else {
        Vec::new()
    };
    let force_statistics = match &sc.rule {
        Rule3d::QModel { neighbours, .. } => {
            let mean = base.fz.iter().sum::<f64>() / base.fz.len().max(1) as f64;
            let mut v: Vec<f64> = base.fz.iter().map(|f| f / mean).collect();
            (mean > 0.0).then(|| ForceStats {
                neighbours: *neighbours,
                grains: v.len(),
                mean_force: mean,
                ks_gamma: ks_gamma(&mut v, *neighbours),
                law: "P(v) = N^N v^(N-1) exp(-N v) / (N-1)!, v = force / mean force",
            })
        }
        Rule3d::Symmetric { .. } | Rule3d::Fpa { .. } | Rule3d::Asymmetric { .. } => None,
    };
    let total_in = out.applied;
    let floor: [f64; 3] = [
        base.fx.iter().sum(),
        base.fy.iter().sum(),
        base.fz.iter().sum(),
    ];
    let scale = total_in
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    let conservation_error = (0..3)
        .map(|k| (floor[k] + out.lost[k] - total_in[k]).abs() / scale)
        .fold(0.0, f64::max);
    let cpu = seconds.max(1e-9);
    ResultDoc3d {
        name: sc.name.clone(),
        scenario: (*sc).clone(),
        lattice: LatticeDoc {
            kind: match sc.lattice {
                Lattice3d::Slab3d { .. } => "slab3d",
                Lattice3d::Cone { .. } => "cone",
            },
            stacking: g.stacking.name(),
            layers,
            bonds: g.bonds(),
            grain_spacing: g.spacing,
            bond_reach: g.reach,
            layer_spacing: 1.0,
            site_area: area,
            grains: out.grains,
            base_grains: base.fz.len(),
        },
        applied: total_in,
        floor,
        lost: out.lost,
        lost_meaning: match sc.lattice {
            Lattice3d::Cone { .. } => "escaped through the free surface (0 when χ ≥ tan θ)",
            Lattice3d::Slab3d { .. } if domain.periodic().is_some() => "none (periodic)",
            Lattice3d::Slab3d { .. } => "taken by the walls",
        },
        conservation_error,
        seconds,
        grains_visited: out.visited,
        grains_per_second: out.visited as f64 / cpu,
        base_radial: radial,
        theory,
        comparison,
        poured: poured_doc,
        warnings,
        point_rays,
        force_statistics,
        arrays: Default::default(),
    }
}

fn sc_base_radius(sc: &Valid3d, h: f64) -> f64 {
    match sc.lattice {
        Lattice3d::Cone { surface_slope, .. } => surface_slope * h,
        Lattice3d::Slab3d { .. } => f64::INFINITY,
    }
}

/// Each point load's three rays on the base: where the theory puts them, the share each
/// carries there, and the force found off the rays.
fn point_rays(domain: &Domain3d, loading: &Loading, out: &Outcome3d) -> Vec<PointRay3d> {
    let g = domain.geometry;
    let last = domain.layers - 1;
    let base = &out.base;
    let mut rays = Vec::new();
    for (index, l) in loading.loads.iter().enumerate() {
        if l.f[2] == 0.0 {
            continue;
        }
        let p = g.position(l.layer, l.i, l.j);
        let depth = (last - l.layer) as f64;
        for k in 0..3 {
            let u = g.bond_direction(k);
            let predicted_share =
                1.0 / 3.0 + 2.0 / (3.0 * g.reach) * (l.f[0] * u[0] + l.f[1] * u[1]) / l.f[2];
            let q = [p[0] + depth * g.reach * u[0], p[1] + depth * g.reach * u[1]];
            // the base grain nearest the ray's landing point
            let nearest = (0..base.x.len()).min_by(|a, b| {
                let da = (base.x[*a] - q[0]).powi(2) + (base.y[*a] - q[1]).powi(2);
                let db = (base.x[*b] - q[0]).powi(2) + (base.y[*b] - q[1]).powi(2);
                da.total_cmp(&db)
            });
            let Some(s) = nearest else { continue };
            let dx = base.x[s] - p[0];
            let dy = base.y[s] - p[1];
            rays.push(PointRay3d {
                load: index,
                ray: k,
                azimuth_deg: u[1].atan2(u[0]).to_degrees(),
                predicted_radius: depth * g.reach,
                measured_radius: (dx * dx + dy * dy).sqrt(),
                predicted_share,
                measured_share: base.fz[s] / l.f[2],
            });
        }
    }
    rays
}
