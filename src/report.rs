//! Reports: `result.json`, CSV tables and the human summary, written atomically.
//!
//! `result.json` is the contract other tools read. Fields may be added; none is ever renamed.

use crate::propagation::{Diagnostics, ForceXZ, Outcome, Profile, RowBalance, Walls};
use crate::scenario::Scenario;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors while writing results.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The output directory exists and is not ours to clobber.
    #[error("output directory {0} already holds a result.json; pass --overwrite to replace it or choose another --out")]
    Exists(PathBuf),
}

/// Lattice facts in result.json.
#[derive(Clone, Debug, Serialize)]
pub struct LatticeFacts {
    /// Horizontal distance between neighbouring grains of a layer.
    pub column_spacing: f64,
    /// Vertical distance between layers.
    pub layer_spacing: f64,
    /// Grain layers.
    pub layers: usize,
    /// Grains in the full domain.
    pub grains: f64,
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
    /// Lattice facts.
    pub lattice: LatticeFacts,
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
    /// Conservation check.
    pub conservation: Conservation,
    /// Tension and conditioning diagnostics.
    pub diagnostics: Diagnostics,
    /// Timing.
    pub timing: Timing,
}

impl ResultDoc {
    /// Assemble the document for one run.
    pub fn new(sc: &Scenario, out: &Outcome, seconds: f64, threads: usize) -> ResultDoc {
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
        ResultDoc {
            forcelattice_version: env!("CARGO_PKG_VERSION").to_string(),
            scenario: sc.to_value(),
            lattice: LatticeFacts {
                column_spacing: out.column_spacing,
                layer_spacing: out.layer_spacing,
                layers: out.layers,
                grains: out.grains,
            },
            total_load: out.total_load,
            base: out.base.clone(),
            profiles: out.profiles.clone(),
            walls: out.walls,
            row_balance: out.row_balance,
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
        }
    }

    /// A few lines for the terminal.
    pub fn summary(&self) -> String {
        let name = self.scenario["name"].as_str().unwrap_or("");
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
            "{name}: {} layers, {} grains, {:.3e} grain updates in {:.3} s ({:.3e}/s)\n",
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
        if !b.x.is_empty() {
            s += &format!(
                "base: {} sites; max sigma_zz = {:.6} at x = {:.4}; sigma_zz at centre = {:.6}\n",
                b.x.len(),
                smax,
                b.x[imax],
                centre
            );
        }
        if let Some(w) = &self.walls {
            s += &format!(
                "walls: left (fx, fz) = ({:.6e}, {:.6e}), right = ({:.6e}, {:.6e})\n",
                w.left.fx, w.left.fz, w.right.fx, w.right.fz
            );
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

/// Write `bytes` to `path` atomically: a temporary file in the same directory, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let tmp = write_temp(path, bytes)?;
    commit(&tmp, path)
}

/// Write `bytes` to a temporary file beside `path` (synced to disk); [`commit`] renames it.
fn write_temp(path: &Path, bytes: &[u8]) -> Result<PathBuf, ReportError> {
    let io = |e| ReportError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
    let mut f = std::fs::File::create(&tmp).map_err(io)?;
    f.write_all(bytes).map_err(io)?;
    f.sync_all().map_err(io)?;
    Ok(tmp)
}

/// Move a temporary file written by [`write_temp`] into place (atomic on one file system).
fn commit(tmp: &Path, path: &Path) -> Result<(), ReportError> {
    std::fs::rename(tmp, path).map_err(|e| ReportError::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

/// CSV of a profile: a header row with units, then one row per site.
pub fn profile_csv(p: &Profile) -> String {
    let mut s = String::from(
        "# forcelattice profile: forces pushed onto layer n from above; sigma = force per unit horizontal length (rho*g = grain_weight / (column_spacing * layer_spacing))\n",
    );
    s += &format!("# layer = {}, z = {}\n", p.layer, p.z);
    s += "x,sigma_zz,sigma_xz,force_z,force_x\n";
    for i in 0..p.x.len() {
        s += &format!(
            "{},{},{},{},{}\n",
            p.x[i], p.sigma_zz[i], p.sigma_xz[i], p.force_z[i], p.force_x[i]
        );
    }
    s
}

/// Write result.json and a CSV per profile into `dir` (created if needed).
pub fn write_result(dir: &Path, doc: &ResultDoc, overwrite: bool) -> Result<(), ReportError> {
    let io = |e| ReportError::Io {
        path: dir.to_path_buf(),
        source: e,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let result = dir.join("result.json");
    if result.exists() && !overwrite {
        return Err(ReportError::Exists(dir.to_path_buf()));
    }
    // Every file is written to a temporary first and all are renamed at the end, result.json last:
    // an interrupted run leaves the old files or the new ones (never a truncated file), and the
    // window in which they are mixed is a few renames long. Temporaries of a killed run stay behind
    // as hidden `.NAME.tmp.PID` files.
    let mut staged = vec![(
        write_temp(&dir.join("base.csv"), profile_csv(&doc.base).as_bytes())?,
        dir.join("base.csv"),
    )];
    for p in &doc.profiles {
        let path = dir.join(format!("profile_{:06}.csv", p.layer));
        staged.push((write_temp(&path, profile_csv(p).as_bytes())?, path));
    }
    let json = serde_json::to_vec_pretty(doc).expect("result serialises");
    staged.push((write_temp(&result, &json)?, result));
    for (tmp, path) in &staged {
        commit(tmp, path)?;
    }
    Ok(())
}
