//! `run` and `validate` of a 3D scenario (`lattice.kind` `slab3d` or `cone`): the 3D engine,
//! then result.json, `base.npy`, `base_radial.npy` and the pictures into the output directory.

use super::{sanitise_name, AppError};
use crate::io::{write_file, Intent, OutputClaim, RESULT};
use crate::scenario::three_d::{is_three_d, read_document, Scenario3d, Valid3d};
use crate::three_d::report::{write_tables, ResultDoc3d};
use crate::three_d::{compute, pictures};
use std::path::{Path, PathBuf};

/// A finished 3D run and what it wrote.
#[derive(Clone, Debug)]
pub struct RunOutput3d {
    /// result.json.
    pub doc: ResultDoc3d,
    /// The output directory.
    pub dir: PathBuf,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The summary for a terminal.
    pub message: String,
}

/// The scenario file as a validated 3D scenario, or None when it is a 2D one.
pub fn load_three_d(path: &Path, overrides: &[String]) -> Result<Option<Valid3d>, AppError> {
    let doc = read_document(path, overrides)?;
    if !is_three_d(&doc) {
        return Ok(None);
    }
    let sc = Scenario3d::from_value(doc, &path.display().to_string())?;
    Ok(Some(sc.validate()?))
}

/// Run a validated 3D scenario and write its files into `dir` (one transaction, as `run`).
pub fn run3d(
    sc: &Valid3d,
    scenario_path: Option<&Path>,
    out: Option<PathBuf>,
    overwrite: bool,
    plots: bool,
) -> Result<RunOutput3d, AppError> {
    let dir = out.unwrap_or_else(|| {
        let stem = scenario_path
            .and_then(|p| p.file_stem())
            .and_then(|s| s.to_str())
            .and_then(sanitise_name);
        let name = sanitise_name(&sc.name)
            .or(stem)
            .unwrap_or_else(|| "run3d".into());
        PathBuf::from("out").join(name)
    });
    let claim = OutputClaim::acquire(&dir, Intent::Run { overwrite })?;
    let run = compute(sc)?;
    let mut doc = run.doc;
    let stage = claim.stage()?;
    let write_err = |source| AppError::WriteResults {
        dir: dir.clone(),
        source,
    };
    let mut names = write_tables(stage.path(), &mut doc, &run.outcome).map_err(write_err)?;
    let json = serde_json::to_vec_pretty(&doc)?;
    let path = stage.path().join(RESULT);
    write_file(&path, &json).map_err(write_err)?;
    names.push(path);
    if plots {
        let drawn =
            pictures::write_pictures(stage.path(), &doc, &run.outcome).map_err(|source| {
                AppError::Plot {
                    dir: dir.clone(),
                    source,
                }
            })?;
        names.extend(drawn);
    }
    stage.commit()?;
    let files: Vec<PathBuf> = names
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| dir.join(n))
        .collect();
    let message = format!("{}wrote {}\n", summary(&doc), dir.join(RESULT).display());
    Ok(RunOutput3d {
        doc,
        dir,
        files,
        message,
    })
}

/// The terminal summary of a 3D run.
pub fn summary(doc: &ResultDoc3d) -> String {
    let l = &doc.lattice;
    let mut s = format!(
        "{}: 3D {} ({} stacking), {} layers, {} grains ({} visited) in {:.3} s ({:.3e} grains/s); conservation error {:.1e}\n",
        doc.name, l.kind, l.stacking, l.layers, l.grains, doc.grains_visited, doc.seconds,
        doc.grains_per_second, doc.conservation_error
    );
    if let (Some(t), Some(c)) = (&doc.theory, &doc.comparison) {
        s += &format!(
            "theory {}: base L1 deviation {:.2e} (relative), rings within {:.2e} of the centre value; centre {:.4} (theory {:.4})\n",
            t.kind, c.base_l1_relative, c.radial_max_relative, c.centre_lattice, c.centre_theory
        );
    }
    if let Some(o) = doc.comparison.as_ref().and_then(|c| c.osl.as_ref()) {
        s += &format!(
            "OSL cone (theory.osl): base L1 deviation {:.2e}; centre lattice/OSL {:.4}, peak lattice/OSL {:.4}; centre/peak lattice {:.4}, OSL {:.4}\n",
            o.base_l1_relative, o.centre_ratio, o.peak_ratio, o.lattice_centre_over_peak, o.theory_centre_over_peak
        );
    }
    if let Some(p) = &doc.poured {
        s += &format!(
            "poured: bonds reach {:.4} outward, ({:.4}, ±{:.4}) inward per layer; {} bonds shared at the rim moved {:.1e} of the weight\n",
            p.outward_reach, p.inward_reach, p.inward_sideways_reach, p.rim_bonds, p.rim_fz_fraction
        );
    }
    for w in &doc.warnings {
        s += &format!("WARNING: {w}\n");
    }
    for r in &doc.point_rays {
        s += &format!(
            "load {} ray {} (azimuth {:.0}°): share {:.6} (predicted {:.6}) at radius {:.4} (predicted {:.4})\n",
            r.load, r.ray, r.azimuth_deg, r.measured_share, r.predicted_share, r.measured_radius, r.predicted_radius
        );
    }
    if let Some(f) = &doc.force_statistics {
        s += &format!(
            "base loads of {} grains: KS distance from Gamma({}) {:.4}\n",
            f.grains, f.neighbours, f.ks_gamma
        );
    }
    s
}

/// `validate` of a 3D scenario: the message.
pub fn validate3d(sc: &Valid3d) -> String {
    let t = crate::three_d::run::reach(sc);
    let d = crate::three_d::domain::Domain3d::new(&sc.lattice, t);
    format!(
        "valid 3D scenario: {} layers, {} stacking, {} grains\n",
        sc.lattice.layers(),
        sc.lattice.stacking().name(),
        d.grains()
    )
}
