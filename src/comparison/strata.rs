//! A stratified run measured against what theory says per stratum: each stratum's OSL closure
//! fitted on the coarse-grained bins inside it, and each interface's conservation of force and
//! moment (result.json `strata`). Docs: docs/strata.md.

use crate::coarse_graining::StressField;
use crate::engine::Outcome;
use crate::scenario::{LatticeSpec, Sides, Valid};
use crate::theory::strata::{strata as theory_strata, StratumTheory};
use serde::Serialize;

/// One stratum: its closure as predicted and as fitted on the field bins inside it.
#[derive(Clone, Debug, Serialize)]
pub struct StratumComparison {
    /// The prediction (rule, construction, η, μ, slopes).
    #[serde(flatten)]
    pub theory: StratumTheory,
    /// Field bins wholly inside the stratum, full, away from walls, used by the fit.
    pub bins: usize,
    /// η fitted on them (σxx = η σzz + μ s σxz, s = sign(x) where poured).
    pub fitted_eta: Option<f64>,
    /// μ fitted on them (None when σxz vanishes in every bin).
    pub fitted_mu: Option<f64>,
    /// RMS residual of the fit over RMS σxx.
    pub residual: Option<f64>,
}

/// One interface: where it lies, the lattices it joins, and what the transfer conserved.
#[derive(Clone, Debug, Serialize)]
pub struct InterfaceComparison {
    /// The lower stratum's top layer.
    pub layer: usize,
    /// Strata above and below (indices).
    pub strata: [usize; 2],
    /// Grain spacings of the two lattices.
    pub column_spacing: [f64; 2],
    /// Share of the arriving grains that landed on a grain of the lower lattice unchanged.
    pub coincident_share: f64,
    /// |force after − force before| / |force before|.
    pub force_relative_error: f64,
    /// |moment after − moment before − edge moment| / (|force before| · reach).
    pub moment_relative_error: f64,
    /// The moment moved by forces beyond the lower layer's end grains, over |force| · reach
    /// (0 when every force landed between two grains).
    pub edge_moment_relative: f64,
}

/// result.json `strata`.
#[derive(Clone, Debug, Serialize)]
pub struct StrataComparison {
    /// Each stratum, top to bottom.
    pub strata: Vec<StratumComparison>,
    /// Each interface, top to bottom.
    pub interfaces: Vec<InterfaceComparison>,
    /// The edge of each stratum's core (the plastic cone): the forces that crossed it and
    /// what each layer's transfer conserved. Absent without cores.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cores: Vec<crate::lattice::strata::CoreEdge>,
}

/// The comparison of a stratified run (None for one rule).
pub fn compare(sc: &Valid, out: &Outcome) -> Option<StrataComparison> {
    let run = out.strata.as_ref()?;
    let th = theory_strata(sc);
    let strata = th
        .into_iter()
        .map(|t| {
            let fit = out.field.as_ref().and_then(|f| fit_band(sc, f, &t));
            StratumComparison {
                bins: fit.map(|f| f.3).unwrap_or(0),
                fitted_eta: fit.map(|f| f.0),
                fitted_mu: fit.and_then(|f| f.1),
                residual: fit.map(|f| f.2),
                theory: t,
            }
        })
        .collect::<Vec<_>>();
    let spacing = |k: usize| {
        strata
            .iter()
            .find(|s| s.theory.index == k)
            .map(|s| s.theory.column_spacing)
            .unwrap_or(0.0)
    };
    let interfaces = run
        .interfaces
        .iter()
        .map(|i| {
            let t = &i.transfer;
            let f = t.force_before[0].hypot(t.force_before[1]);
            let df =
                (t.force_after[0] - t.force_before[0]).hypot(t.force_after[1] - t.force_before[1]);
            let dm = |c: usize| t.moment_after[c] - t.moment_before[c] - t.edge_moment[c];
            let scale = f * t.reach.max(f64::MIN_POSITIVE);
            let rel = |v: f64| if scale > 0.0 { v / scale } else { v };
            InterfaceComparison {
                layer: i.layer,
                strata: [i.above, i.below],
                column_spacing: [spacing(i.above), spacing(i.below)],
                coincident_share: if t.grains > 0 {
                    t.coincident as f64 / t.grains as f64
                } else {
                    1.0
                },
                force_relative_error: if f > 0.0 { df / f } else { df },
                moment_relative_error: rel(dm(0).hypot(dm(1))),
                edge_moment_relative: rel(t.edge_moment[0].hypot(t.edge_moment[1])),
            }
        })
        .collect();
    Some(StrataComparison {
        strata,
        interfaces,
        cores: run.cores.clone(),
    })
}

/// The closure fitted on the bins of `field` wholly inside stratum `t`: (η, μ, relative RMS
/// residual, bins used).
fn fit_band(
    sc: &Valid,
    field: &StressField,
    t: &StratumTheory,
) -> Option<(f64, Option<f64>, f64, usize)> {
    let (top, bottom) = (t.layers[0] as f64, t.layers[1] as f64);
    let poured = t.construction == "poured";
    let walls = match &sc.lattice {
        LatticeSpec::Slab {
            width,
            sides: Sides::Walls,
            ..
        } => Some(0.5 * *width as f64 * sc.shape().spacing),
        _ => None,
    };
    let tol = t.column_spacing.max(sc.shape().spacing);
    let mut rows: Vec<[f64; 3]> = Vec::new();
    for (i, bin) in field.bins().rows().into_iter().enumerate() {
        let (z0, z1) = field.z_range(i);
        let (x0, x1) = field.x_range(i);
        if z0 < top - 1e-9 || z1 > bottom + 1e-9 || bin[StressField::FILL] < 0.999 {
            continue;
        }
        if walls.is_some_and(|w| x0 <= -w + tol || x1 >= w - tol) {
            continue;
        }
        // a stratum with a core: bins wholly inside the core, or wholly in the mantle
        if let Some([w0, slope]) = t.half_width {
            let inside = x0.abs().max(x1.abs()) <= w0 + slope * z0 - tol;
            let outside =
                (x0 >= 0.0 || x1 <= 0.0) && x0.abs().min(x1.abs()) >= w0 + slope * z1 + tol;
            if (t.region == "core" && !inside) || (t.region == "mantle" && !outside) {
                continue;
            }
        }
        let (zz, xz, xx) = (
            bin[StressField::SIGMA_ZZ],
            bin[StressField::SIGMA_XZ],
            bin[StressField::SIGMA_XX],
        );
        if zz == 0.0 && xz == 0.0 && xx == 0.0 {
            continue;
        }
        let s = if poured {
            bin[StressField::X].signum()
        } else {
            1.0
        };
        rows.push([zz, s * xz, xx]);
    }
    let sum = |f: &dyn Fn(&[f64; 3]) -> f64| rows.iter().map(f).sum::<f64>();
    let (a11, a12, a22) = (
        sum(&|r| r[0] * r[0]),
        sum(&|r| r[0] * r[1]),
        sum(&|r| r[1] * r[1]),
    );
    let (b1, b2, xx2) = (
        sum(&|r| r[0] * r[2]),
        sum(&|r| r[1] * r[2]),
        sum(&|r| r[2] * r[2]),
    );
    if rows.is_empty() || a11 <= 0.0 {
        return None;
    }
    let det = a11 * a22 - a12 * a12;
    let (eta, mu) = if a22 <= 1e-24 * a11 || det <= 1e-12 * a11 * a22 {
        (b1 / a11, None)
    } else {
        (
            (b1 * a22 - b2 * a12) / det,
            Some((a11 * b2 - a12 * b1) / det),
        )
    };
    let m = mu.unwrap_or(0.0);
    let res = sum(&|r| (r[2] - eta * r[0] - m * r[1]).powi(2));
    let rel = if xx2 > 0.0 { (res / xx2).sqrt() } else { 0.0 };
    Some((eta, mu, rel, rows.len()))
}

/// The summary lines of a stratified run: each stratum's closure, predicted and fitted, and the
/// worst interface conservation.
pub fn summary(st: &StrataComparison) -> String {
    let mut s = String::new();
    let num = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.6}"));
    for k in &st.strata {
        let t = &k.theory;
        s += &format!(
            "stratum {}{} (layers {}..{}, {} {}): eta = {} (predicted {}), mu = {} (predicted {}), {} bins\n",
            t.index,
            match t.region {
                "core" => " core",
                "mantle" => " mantle",
                _ => "",
            },
            t.layers[0],
            t.layers[1],
            t.construction,
            t.rule,
            num(k.fitted_eta),
            num(t.eta),
            num(k.fitted_mu),
            num(t.mu),
            k.bins
        );
    }
    for i in &st.interfaces {
        s += &format!(
            "interface at layer {} (strata {} -> {}, spacing {:.4} -> {:.4}): force conserved to {:.1e}, moment to {:.1e}; {:.0} % of the grains coincide{}\n",
            i.layer,
            i.strata[0],
            i.strata[1],
            i.column_spacing[0],
            i.column_spacing[1],
            i.force_relative_error,
            i.moment_relative_error,
            100.0 * i.coincident_share,
            if i.edge_moment_relative > 0.0 {
                format!(
                    "; the end grains took forces beyond them whole (moment moved {:.1e})",
                    i.edge_moment_relative
                )
            } else {
                String::new()
            }
        );
    }
    for c in &st.cores {
        s += &format!(
            "core of stratum {} (layers {}..{}): {} bond forces crossed its edge on {} layers (fz {:.6e} in all), each layer's transfer conserving force to {:.1e} and moment to {:.1e}\n",
            c.stratum,
            c.layers[0],
            c.layers[1],
            c.crossings,
            c.layers_crossed,
            c.crossed_fz,
            c.max_force_relative_error,
            c.max_moment_relative_error,
        );
    }
    s
}
