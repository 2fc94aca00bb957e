//! result.json of a 3D run and its tables (`base.npy`, `base_radial.npy`).

use super::engine::Outcome3d;
use super::osl::{OslComparison, OslTheoryDoc};
use crate::export::npy::{self, Columns};
use crate::io::WriteError;
use crate::report::TableRef;
use crate::scenario::three_d::Valid3d;
use serde::Serialize;
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// The lattice a 3D run used.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LatticeDoc {
    /// `slab3d` or `cone`.
    pub kind: &'static str,
    /// `triangular` or `square`.
    pub stacking: &'static str,
    /// Layers.
    pub layers: usize,
    /// Bonds per grain.
    pub bonds: usize,
    /// In-plane grain spacing (layer spacings).
    pub grain_spacing: f64,
    /// Horizontal reach of a bond per layer (tan θ).
    pub bond_reach: f64,
    /// The layer spacing (the length unit).
    pub layer_spacing: f64,
    /// Horizontal area per grain: σ = force / site_area.
    pub site_area: f64,
    /// Grains in the lattice.
    pub grains: u64,
    /// Grains of the base layer.
    pub base_grains: usize,
}

/// `base_radial`: the base's σzz averaged over the azimuth in rings about the axis.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Radial {
    /// Ring centres.
    pub r: Vec<f64>,
    /// Grains per ring.
    pub count: Vec<u64>,
    /// Mean σzz per ring.
    pub sigma_zz: Vec<f64>,
    /// The theory averaged over the same grains (a poured cone's: the OSL profile).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theory_sigma_zz: Option<Vec<f64>>,
    /// A sieved cone's OSL profile (`theory.osl`), averaged over the same grains.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub osl_sigma_zz: Option<Vec<f64>>,
    /// Ring width.
    pub ring_width: f64,
}

/// The continuum limit the run is compared with.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Theory3d {
    /// `three_rays_cone` or `uniform_slab`.
    pub kind: &'static str,
    /// What it says.
    pub formula: &'static str,
    /// Weight per unit volume.
    pub rho_g: f64,
    /// Height of the pile (layers × layer spacing).
    pub height: f64,
    /// What the theory is, which closures it takes, and what was measured against it.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// The OSL cone by characteristics with the rule's closure (cones under their weight).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub osl: Option<OslTheoryDoc>,
}

/// How a poured cone's grains realise the asymmetric rule (`three_d::poured`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PouredDoc {
    /// `tan θR`: the outward bond's horizontal reach per layer.
    pub outward_reach: f64,
    /// `tan θL`: the inward bonds' meridional reach per layer.
    pub inward_reach: f64,
    /// `s`: the inward bonds' sideways reach per layer.
    pub inward_sideways_reach: f64,
    /// ν of the rule's hoop closure `σφφ = η σzz + ν σrz`.
    pub hoop_nu: f64,
    /// In-plane spacing of the layers.
    pub grain_spacing: f64,
    /// Bonds whose landing triangle had a vertex off the next layer's sites.
    pub rim_bonds: u64,
    /// The vertical force those bonds moved onto the sites, over the weight applied.
    pub rim_fz_fraction: f64,
    /// The rule in words.
    pub bonds: &'static str,
}

/// The lattice's base against the theory.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Comparison3d {
    /// `Σ|σ_lattice − σ_theory| / Σ σ_theory` over the base grains.
    pub base_l1_relative: f64,
    /// Largest ring deviation, relative to the theory's centre value (rings within 0.9 R).
    pub radial_max_relative: f64,
    /// The lattice's central ring.
    pub centre_lattice: f64,
    /// The theory's central ring.
    pub centre_theory: f64,
    /// The rings against the OSL cone profile (`theory.osl`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub osl: Option<OslComparison>,
}

/// One ray of a point load's response on the base (symmetric rule).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PointRay3d {
    /// Which point load.
    pub load: usize,
    /// Which bond family.
    pub ray: usize,
    /// Its azimuth, degrees.
    pub azimuth_deg: f64,
    /// Depth × tan θ.
    pub predicted_radius: f64,
    /// Distance from the load to the base grain the ray lands on.
    pub measured_radius: f64,
    /// The share of the vertical load the rule sends down this ray.
    pub predicted_share: f64,
    /// The share found on that base grain.
    pub measured_share: f64,
}

/// The q-model's base loads against its mean-field law.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ForceStats {
    /// N.
    pub neighbours: usize,
    /// Base grains in the sample.
    pub grains: usize,
    /// Their mean force.
    pub mean_force: f64,
    /// Kolmogorov–Smirnov distance from Gamma(N) of mean 1.
    pub ks_gamma: f64,
    /// The law.
    pub law: &'static str,
}

/// The tables of a 3D run.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Arrays3d {
    /// One row per base grain.
    pub base: TableRef,
    /// One row per ring.
    pub base_radial: TableRef,
}

/// result.json of a 3D run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ResultDoc3d {
    /// Scenario name.
    pub name: String,
    /// The scenario as run.
    pub scenario: Valid3d,
    /// The lattice.
    pub lattice: LatticeDoc,
    /// Total force applied (weights, overload, point loads).
    pub applied: [f64; 3],
    /// Total force on the floor.
    pub floor: [f64; 3],
    /// Force lost (walls, free surface).
    pub lost: [f64; 3],
    /// What `lost` is.
    pub lost_meaning: &'static str,
    /// `max_k |floor_k + lost_k − applied_k| / max |applied|`.
    pub conservation_error: f64,
    /// Wall-clock seconds of the propagation.
    pub seconds: f64,
    /// Grains visited (active windows summed over layers).
    pub grains_visited: u64,
    /// Grains per second of the propagation (one thread).
    pub grains_per_second: f64,
    /// The azimuthal average of the base.
    pub base_radial: Radial,
    /// The continuum limit, where there is one.
    pub theory: Option<Theory3d>,
    /// The base against it.
    pub comparison: Option<Comparison3d>,
    /// A poured cone's rule and its sharing at the rim.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poured: Option<PouredDoc>,
    /// What the run could not do, in words.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Point loads' rays (symmetric rule, weightless grains).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub point_rays: Vec<PointRay3d>,
    /// The q-model's load statistics.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_statistics: Option<ForceStats>,
    /// The tables.
    pub arrays: Arrays3d,
}

/// The base table's columns.
pub const BASE_COLUMNS: [&str; 5] = ["x", "y", "sigma_zz", "sigma_xz", "sigma_yz"];

/// Write `base.npy` and `base_radial.npy` into `dir`, and fill `doc.arrays`.
pub fn write_tables(
    dir: &Path,
    doc: &mut ResultDoc3d,
    out: &Outcome3d,
) -> Result<Vec<PathBuf>, WriteError> {
    let a = doc.lattice.site_area;
    let b = &out.base;
    let stress = |v: &[f64]| -> Vec<f64> { v.iter().map(|f| f / a).collect() };
    let base = Columns(vec![
        Cow::Borrowed(&b.x[..]),
        Cow::Borrowed(&b.y[..]),
        Cow::Owned(stress(&b.fz)),
        Cow::Owned(stress(&b.fx)),
        Cow::Owned(stress(&b.fy)),
    ]);
    let r = &doc.base_radial;
    let mut radial_cols = vec![
        Cow::Borrowed(&r.r[..]),
        Cow::Owned(r.count.iter().map(|c| *c as f64).collect()),
        Cow::Borrowed(&r.sigma_zz[..]),
    ];
    let mut radial_names = vec!["r", "count", "sigma_zz"];
    if let Some(t) = &r.theory_sigma_zz {
        radial_cols.push(Cow::Borrowed(&t[..]));
        radial_names.push("theory_sigma_zz");
    }
    if let Some(t) = &r.osl_sigma_zz {
        radial_cols.push(Cow::Borrowed(&t[..]));
        radial_names.push("osl_sigma_zz");
    }
    let radial = Columns(radial_cols);
    let mut files = Vec::new();
    for (name, table) in [("base.npy", &base), ("base_radial.npy", &radial)] {
        let path = dir.join(name);
        let mut bytes = Vec::new();
        npy::write(&mut bytes, table).map_err(|source| WriteError::Io {
            path: path.clone(),
            source,
        })?;
        crate::io::write_file(&path, &bytes)?;
        files.push(path);
    }
    use npy::Rows as _;
    doc.arrays = Arrays3d {
        base: TableRef {
            npy: "base.npy".into(),
            columns: BASE_COLUMNS.to_vec(),
            shape: [base.rows(), base.cols()],
            ..TableRef::default()
        },
        base_radial: TableRef {
            npy: "base_radial.npy".into(),
            columns: radial_names,
            shape: [radial.rows(), radial.cols()],
            ..TableRef::default()
        },
    };
    Ok(files)
}
