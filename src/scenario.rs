//! Scenario files: what to simulate, as JSON.
//!
//! A scenario names a lattice, a rule, the loads and the outputs. Files are parsed strictly
//! (`deny_unknown_fields` everywhere) so that a misspelt key is an error, not a silent default.
//! Any value can be overridden from the command line by dotted path (`--set rule.k=0.3`).
//!
//! ```
//! use forcelattice::scenario::Scenario;
//! let json = r#"{
//!   "name": "sieved",
//!   "lattice": {"kind": "wedge", "layers": 50, "surface_slope": 1.5},
//!   "rule": {"kind": "symmetric", "theta_deg": 30}
//! }"#;
//! let s = Scenario::from_json_str(json).unwrap();
//! assert_eq!(s.load.grain_weight, 1.0);
//! s.validate().unwrap();
//! ```

use crate::noise::{Param, QParam, ValidRange};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use thiserror::Error;

/// Errors met while reading, overriding or validating a scenario.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// The path given.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The text is not valid JSON, or does not have the scenario's shape.
    #[error("invalid scenario {origin}: {message}")]
    Parse {
        /// Where the text came from.
        origin: String,
        /// What serde said, with line and column.
        message: String,
    },
    /// A `--set` override is malformed or names a path that does not exist.
    #[error("bad override `{spec}`: {reason}")]
    Override {
        /// The override as given.
        spec: String,
        /// Why it cannot be applied.
        reason: String,
    },
    /// A value is outside its allowed range.
    #[error("{key} = {value}: {allowed}")]
    Invalid {
        /// Dotted path of the offending key.
        key: String,
        /// The value found.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

fn invalid(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// A complete scenario.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used in summaries and plot titles.
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The lattice geometry.
    pub lattice: LatticeSpec,
    /// The force-transfer rule.
    pub rule: RuleSpec,
    /// Weights and external loads.
    #[serde(default)]
    pub load: LoadSpec,
    /// What to record besides the base profile.
    #[serde(default)]
    pub output: OutputSpec,
    /// Seed of the random streams (noisy rules).
    #[serde(default)]
    pub seed: u64,
    /// Number of realisations (noisy rules).
    #[serde(default = "one_u64")]
    pub samples: u64,
    /// What to do with tensile (pulling) contact forces: count them (`"allow"`, the default),
    /// stop at the first one (`"forbid"`), or skip the per-layer check (`"unchecked"`).
    #[serde(default)]
    pub tension: TensionMode,
}

/// How a run treats contact forces that would pull (cohesionless grains cannot).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum TensionMode {
    /// Run to the end; count tensile contacts in `diagnostics.tensile_contacts`.
    #[default]
    Allow,
    /// Stop at the first grain whose contact would pull, naming its layer and x.
    Forbid,
    /// Skip the per-layer pass over every contact (about a third to a half of the run time of a
    /// deterministic run): nothing is counted, and a NaN or infinity is caught only where it
    /// reaches the base, walls or total load. For benchmarks and very large lattices whose rule is
    /// known to stay compressive.
    Unchecked,
}

fn one_u64() -> u64 {
    1
}
fn one_f64() -> f64 {
    1.0
}

/// Side boundaries of a slab.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Sides {
    /// The slab wraps around: the last column neighbours the first.
    #[default]
    Periodic,
    /// Rigid side walls take any force sent across them.
    Walls,
}

/// How a wedge was built.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Construction {
    /// The rule as given everywhere (a pile built by sieving).
    #[default]
    Sieved,
    /// The rule for the right half, its mirror image for the left half (poured from a point).
    Poured,
}

/// Whether to simulate the whole scene or use its mirror symmetry.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Symmetry {
    /// Simulate the whole domain.
    #[default]
    Full,
    /// Simulate x ≥ 0 only, against a frictionless symmetry wall at x = 0.
    Half,
}

/// Lattice geometry.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LatticeSpec {
    /// A flat layer of `width` grains, `layers` deep.
    Slab {
        /// Grains per layer.
        width: usize,
        /// Number of grain layers.
        layers: usize,
        /// Periodic sides or rigid walls.
        #[serde(default)]
        sides: Sides,
        /// Full domain or half domain with a symmetry wall.
        #[serde(default)]
        symmetry: Symmetry,
    },
    /// A two-dimensional pile with its apex at the top.
    Wedge {
        /// Number of grain layers (the apex is layer 0).
        layers: usize,
        /// Half-width gained per unit depth (χ = cot of the free-surface angle).
        surface_slope: f64,
        /// Sieved or poured.
        #[serde(default)]
        construction: Construction,
        /// Full domain or half domain with a symmetry wall.
        #[serde(default)]
        symmetry: Symmetry,
    },
}

impl LatticeSpec {
    /// Number of grain layers.
    pub fn layers(&self) -> usize {
        match self {
            LatticeSpec::Slab { layers, .. } | LatticeSpec::Wedge { layers, .. } => *layers,
        }
    }
    /// Requested symmetry treatment.
    pub fn symmetry(&self) -> Symmetry {
        match self {
            LatticeSpec::Slab { symmetry, .. } | LatticeSpec::Wedge { symmetry, .. } => *symmetry,
        }
    }
}

/// The force-transfer rule, spelt as in the seed paper's appendix.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RuleSpec {
    /// Symmetric two-neighbour rule (BCC): bonds at ±θ.
    Symmetric {
        /// Bond angle from the vertical, degrees (a number or a distribution).
        theta_deg: Param,
    },
    /// Asymmetric two-neighbour rule: left bond at θL, right bond at θR.
    Asymmetric {
        /// Left bond angle from the vertical, degrees.
        theta_left_deg: Param,
        /// Right bond angle from the vertical, degrees.
        theta_right_deg: Param,
    },
    /// Three-neighbour rule: diagonals at ±θ and a vertical bond with f2 = α (f1 + f3).
    ThreeNeighbour {
        /// Diagonal angle from the vertical, degrees.
        theta_deg: Param,
        /// Vertical share α ≥ 0.
        alpha: Param,
    },
    /// Trollope's rule.
    Trollope {
        /// Diagonal angle from the vertical, degrees.
        theta_deg: Param,
        /// Share k in (0, 1].
        k: Param,
    },
    /// Rectified Trollope rule: the vector sum of every force on the grain is split by Trollope's
    /// shares (an OSL model, see `rules::TrollopeRectified`).
    TrollopeRectified {
        /// Diagonal angle from the vertical, degrees.
        theta_deg: Param,
        /// Share k in (0, 1].
        k: Param,
    },
    /// Scalar q-model.
    QModel {
        /// Number of lower neighbours (2 or 3).
        neighbours: usize,
        /// Fractions passed to each neighbour.
        q: QParam,
    },
}

/// A rule with plain numbers: the nominal values of its parameters (the number itself, or the mean
/// of its law), angles in radians. The lattice geometry and deterministic runs use it.
#[derive(Clone, Debug, PartialEq)]
pub enum NominalRule {
    /// Symmetric two-neighbour rule.
    Symmetric {
        /// Bond angle, radians.
        theta: f64,
    },
    /// Asymmetric two-neighbour rule.
    Asymmetric {
        /// Left bond angle, radians.
        theta_l: f64,
        /// Right bond angle, radians.
        theta_r: f64,
    },
    /// Three-neighbour rule.
    ThreeNeighbour {
        /// Diagonal angle, radians.
        theta: f64,
        /// Vertical share.
        alpha: f64,
    },
    /// Trollope's rule.
    Trollope {
        /// Diagonal angle, radians.
        theta: f64,
        /// Share k.
        k: f64,
    },
    /// Rectified Trollope rule.
    TrollopeRectified {
        /// Diagonal angle, radians.
        theta: f64,
        /// Share k.
        k: f64,
    },
    /// Scalar q-model.
    QModel {
        /// Mean fractions, leftmost first.
        q: Vec<f64>,
    },
}

/// Valid range of a bond angle, degrees from the vertical.
pub const ANGLE_RANGE: ValidRange = ValidRange::open(0.0, 90.0);
/// Valid range of the three-neighbour rule's vertical share α.
pub const ALPHA_RANGE: ValidRange = ValidRange::at_least(0.0);
/// Valid range of Trollope's share k.
pub const K_RANGE: ValidRange = ValidRange::left_open(0.0, 1.0);

impl RuleSpec {
    /// The rule's numeric parameters: (key, value, valid range).
    pub fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        match self {
            RuleSpec::Symmetric { theta_deg } => vec![("theta_deg", theta_deg, ANGLE_RANGE)],
            RuleSpec::Asymmetric {
                theta_left_deg,
                theta_right_deg,
            } => vec![
                ("theta_left_deg", theta_left_deg, ANGLE_RANGE),
                ("theta_right_deg", theta_right_deg, ANGLE_RANGE),
            ],
            RuleSpec::ThreeNeighbour { theta_deg, alpha } => vec![
                ("theta_deg", theta_deg, ANGLE_RANGE),
                ("alpha", alpha, ALPHA_RANGE),
            ],
            RuleSpec::Trollope { theta_deg, k } | RuleSpec::TrollopeRectified { theta_deg, k } => {
                vec![("theta_deg", theta_deg, ANGLE_RANGE), ("k", k, K_RANGE)]
            }
            RuleSpec::QModel { .. } => vec![],
        }
    }

    /// The nominal rule (plain numbers, radians).
    pub fn nominal_rule(&self) -> NominalRule {
        let a = |p: &Param| RuleSpec::nominal(p, ANGLE_RANGE).to_radians();
        match self {
            RuleSpec::Symmetric { theta_deg } => NominalRule::Symmetric {
                theta: a(theta_deg),
            },
            RuleSpec::Asymmetric {
                theta_left_deg,
                theta_right_deg,
            } => NominalRule::Asymmetric {
                theta_l: a(theta_left_deg),
                theta_r: a(theta_right_deg),
            },
            RuleSpec::ThreeNeighbour { theta_deg, alpha } => NominalRule::ThreeNeighbour {
                theta: a(theta_deg),
                alpha: RuleSpec::nominal(alpha, ALPHA_RANGE),
            },
            RuleSpec::Trollope { theta_deg, k } => NominalRule::Trollope {
                theta: a(theta_deg),
                k: RuleSpec::nominal(k, K_RANGE),
            },
            RuleSpec::TrollopeRectified { theta_deg, k } => NominalRule::TrollopeRectified {
                theta: a(theta_deg),
                k: RuleSpec::nominal(k, K_RANGE),
            },
            RuleSpec::QModel { neighbours, .. } => NominalRule::QModel {
                q: self
                    .q_mean_fractions()
                    .unwrap_or_else(|| vec![1.0 / *neighbours as f64; *neighbours]),
            },
        }
    }

    /// True if some parameter is drawn per grain.
    pub fn is_noisy(&self) -> bool {
        match self {
            RuleSpec::QModel { q, .. } => !q.is_fixed(),
            _ => self.params().iter().any(|(_, p, _)| !p.is_fixed()),
        }
    }

    /// The rule's kind as spelt in scenario files.
    pub fn kind(&self) -> &'static str {
        match self {
            RuleSpec::Symmetric { .. } => "symmetric",
            RuleSpec::Asymmetric { .. } => "asymmetric",
            RuleSpec::ThreeNeighbour { .. } => "three_neighbour",
            RuleSpec::Trollope { .. } => "trollope",
            RuleSpec::TrollopeRectified { .. } => "trollope_rectified",
            RuleSpec::QModel { .. } => "q_model",
        }
    }

    /// The nominal value of a parameter: the number itself, or the mean of its law.
    /// The lattice geometry is built from nominal values.
    pub fn nominal(p: &Param, range: ValidRange) -> f64 {
        match p {
            Param::Fixed(v) => *v,
            _ => p
                .sampler("nominal", range)
                .map(|s| s.mean())
                .unwrap_or(f64::NAN),
        }
    }

    /// True if the rule is its own mirror image (in law, for noisy rules).
    pub fn is_mirror_symmetric(&self) -> bool {
        match self {
            RuleSpec::Symmetric { .. }
            | RuleSpec::ThreeNeighbour { .. }
            | RuleSpec::Trollope { .. }
            | RuleSpec::TrollopeRectified { .. } => true,
            RuleSpec::Asymmetric {
                theta_left_deg,
                theta_right_deg,
            } => theta_left_deg == theta_right_deg,
            RuleSpec::QModel { q, .. } => match q {
                QParam::Scalar(Param::Fixed(v)) => *v == 0.5,
                QParam::Scalar(_) => false,
                QParam::Explicit(v) => v.iter().zip(v.iter().rev()).all(|(a, b)| a == b),
                QParam::UniformSimplex | QParam::Singular | QParam::Dirichlet(_) => true,
            },
        }
    }

    /// The fixed q-model fractions, leftmost first (None for other rules or random q).
    pub fn q_fractions(&self) -> Option<Vec<f64>> {
        match self {
            RuleSpec::QModel { neighbours, q } => match q {
                QParam::Scalar(Param::Fixed(l)) if *neighbours == 2 => Some(vec![*l, 1.0 - *l]),
                QParam::Explicit(v) => Some(v.clone()),
                _ => None,
            },
            _ => None,
        }
    }

    /// Trollope's share `k` for the two rules with a horizontal row force (`trollope`,
    /// `trollope_rectified`); None for every other rule.
    pub fn row_force_k(&self) -> Option<&Param> {
        match self {
            RuleSpec::Trollope { k, .. } | RuleSpec::TrollopeRectified { k, .. } => Some(k),
            _ => None,
        }
    }

    /// The mean q-model fractions (the fixed ones for a deterministic q).
    pub fn q_mean_fractions(&self) -> Option<Vec<f64>> {
        match self {
            RuleSpec::QModel { neighbours, q } => {
                q.sampler(*neighbours).ok().map(|s| s.mean_fractions())
            }
            _ => None,
        }
    }
}

/// A concentrated external force on one grain.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PointLoad {
    /// Horizontal position (x = 0 on the centreline of a wedge or the middle of a slab);
    /// the load goes to the grain nearest `x` in its layer.
    pub x: f64,
    /// Layer index (0 = top).
    pub layer: usize,
    /// Horizontal force component (toward +x).
    #[serde(default)]
    pub fx: f64,
    /// Vertical force component (downward).
    #[serde(default)]
    pub fz: f64,
    /// How the force reaches the grain: as extra weight (the default) or as pushes through its
    /// upper contacts.
    #[serde(default)]
    pub via: LoadVia,
}

/// How a point load acts on its grain.
///
/// For a rule that splits the vector sum of the forces on a grain (every rule but `trollope`)
/// the two are the same by construction. Trollope's rule treats them differently: extra weight is
/// split by its shares (outward diagonal, inward diagonal, row), while pushes through the upper
/// contacts are added to the incident diagonal forces `p` and `q` (with resultant equal to the
/// load) and carried straight on.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum LoadVia {
    /// The load acts like extra weight of the grain.
    #[default]
    Weight,
    /// The load arrives through the grain's upper contacts, like forces from the grains above.
    Contacts,
}

/// Weights and external loads.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Weight of every grain.
    #[serde(default = "one_f64")]
    pub grain_weight: f64,
    /// Concentrated loads, each acting on its grain like extra weight.
    #[serde(default)]
    pub point_loads: Vec<PointLoad>,
    /// Extra vertical load on every top-surface grain.
    #[serde(default)]
    pub overload: f64,
}

impl Default for LoadSpec {
    fn default() -> Self {
        LoadSpec {
            grain_weight: 1.0,
            point_loads: Vec::new(),
            overload: 0.0,
        }
    }
}

/// What to record.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Layers at which to record a profile besides the base: profile `n` is the force crossing
    /// into layer `n` from above (`n = layers` is the base).
    #[serde(default)]
    pub profiles: Vec<usize>,
    /// Grain layers (0 = top) at which to record Trollope's horizontal row force at every grain
    /// (`trollope` and `trollope_rectified` only): result.json `row_forces`.
    #[serde(default)]
    pub row_forces: Vec<usize>,
    /// Distribution of single-grain vertical loads at one layer (ensembles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_histogram: Option<HistogramSpec>,
    /// Coarse-grained stress field to record (see `coarse_graining`); none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldSpec>,
}

/// Histogram of `v = load / mean load` of the grains of one layer, pooled over the ensemble.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HistogramSpec {
    /// Profile layer whose received vertical forces are binned (1 ..= layers).
    pub layer: usize,
    /// Number of bins on [0, max].
    pub bins: usize,
    /// Upper end of the binned range of v (larger values are counted as overflow).
    pub max: f64,
}

/// Weighting of contacts in the x direction when coarse-graining the stress field.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum FieldKernel {
    /// Each contact counts fully in the bin holding its midpoint.
    #[default]
    Box,
    /// Each contact is spread over the bins with Gaussian weights in x (box bins in z).
    Gaussian,
}

/// Request for a coarse-grained stress field `output.field`: bins of `bin_layers` layers by
/// `bin_columns` grain spacings.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FieldSpec {
    /// Layers per bin (z extent, in layer spacings).
    pub bin_layers: usize,
    /// Grain spacings per bin (x extent).
    pub bin_columns: usize,
    /// `box` (default) or `gaussian`.
    #[serde(default)]
    pub kernel: FieldKernel,
    /// Standard deviation of the Gaussian kernel in grain spacings (default `bin_columns`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_columns: Option<f64>,
}

impl Scenario {
    /// Parse a scenario from JSON text.
    pub fn from_json_str(text: &str) -> Result<Self, ScenarioError> {
        let value: Value = serde_json::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: "text".into(),
            message: e.to_string(),
        })?;
        Self::from_value(value, "text")
    }

    /// Build a scenario from a JSON value.
    pub fn from_value(value: Value, origin: &str) -> Result<Self, ScenarioError> {
        serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner().to_string();
            ScenarioError::Parse {
                origin: origin.into(),
                message: if path == "." || path.is_empty() || inner.starts_with(&path) {
                    inner
                } else {
                    format!("at `{path}`: {inner}")
                },
            }
        })
    }

    /// Read a scenario file and apply `--set path=value` overrides.
    pub fn load(path: &std::path::Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            source: e,
        })?;
        let mut value: Value = serde_json::from_str(&text).map_err(|e| ScenarioError::Parse {
            origin: path.display().to_string(),
            message: e.to_string(),
        })?;
        for o in overrides {
            apply_override(&mut value, o)?;
        }
        Self::from_value(value, &path.display().to_string())
    }

    /// The scenario as a JSON value (defaults filled in).
    pub fn to_value(&self) -> Value {
        serde_json::to_value(self).expect("scenario serialises")
    }

    /// Check every value against its allowed range.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let layers = self.lattice.layers();
        if layers == 0 {
            return Err(invalid("lattice.layers", layers, "must be at least 1"));
        }
        for (key, p, range) in self.rule.params() {
            p.validate(&format!("rule.{key}"), range)
                .map_err(|e| invalid(&format!("rule.{key}"), p, e.to_string()))?;
        }
        crate::limits::check_conditioning(&self.rule)
            .map_err(|(key, value, allowed)| invalid(&key, value, allowed))?;
        if let RuleSpec::QModel { neighbours, q } = &self.rule {
            if *neighbours != 2 && *neighbours != 3 {
                return Err(invalid("rule.neighbours", neighbours, "must be 2 or 3"));
            }
            q.validate(*neighbours).map_err(|e| {
                invalid(
                    "rule.q",
                    serde_json::to_string(q).unwrap_or_default(),
                    e.to_string(),
                )
            })?;
            for (i, p) in self.load.point_loads.iter().enumerate() {
                if p.fx != 0.0 {
                    return Err(invalid(
                        &format!("load.point_loads[{i}].fx"),
                        p.fx,
                        "the scalar q-model carries vertical forces only: fx must be 0",
                    ));
                }
            }
        }
        let w = self.load.grain_weight;
        if !(w.is_finite() && w >= 0.0) {
            return Err(invalid(
                "load.grain_weight",
                w,
                "must be a finite number ≥ 0",
            ));
        }
        if !self.load.overload.is_finite() {
            return Err(invalid(
                "load.overload",
                self.load.overload,
                "must be finite",
            ));
        }
        for (i, p) in self.load.point_loads.iter().enumerate() {
            if p.layer >= layers {
                return Err(invalid(
                    &format!("load.point_loads[{i}].layer"),
                    p.layer,
                    format!("must be a grain layer, 0 ..= {}", layers - 1),
                ));
            }
            if !(p.x.is_finite() && p.fx.is_finite() && p.fz.is_finite()) {
                return Err(invalid(
                    &format!("load.point_loads[{i}]"),
                    format!("x={}, fx={}, fz={}", p.x, p.fx, p.fz),
                    "x, fx and fz must be finite",
                ));
            }
        }
        for &p in &self.output.profiles {
            if p == 0 || p > layers {
                return Err(invalid(
                    "output.profiles",
                    p,
                    format!("profile layers run from 1 to lattice.layers = {layers}"),
                ));
            }
        }
        if let Some(h) = &self.output.force_histogram {
            if h.layer == 0 || h.layer > layers {
                return Err(invalid(
                    "output.force_histogram.layer",
                    h.layer,
                    format!("must be a profile layer, 1 ..= lattice.layers = {layers}"),
                ));
            }
            if h.bins == 0 || h.bins > 1_000_000 {
                return Err(invalid(
                    "output.force_histogram.bins",
                    h.bins,
                    "must lie in 1 ..= 1000000",
                ));
            }
            if !(h.max.is_finite() && h.max > 0.0) {
                return Err(invalid(
                    "output.force_histogram.max",
                    h.max,
                    "must be a positive number",
                ));
            }
        }
        if self.rule.is_noisy() && self.lattice.symmetry() == Symmetry::Half {
            return Err(invalid(
                "lattice.symmetry",
                "\"half\"",
                "a noisy realisation is not mirror-symmetric (only its ensemble mean is): use \"full\"",
            ));
        }
        if let RuleSpec::TrollopeRectified { .. } = &self.rule {
            if self.rule.is_noisy() {
                return Err(invalid(
                    "rule",
                    self.rule.kind(),
                    "trollope_rectified takes numbers only (its row sweep has no noisy kernel yet); use trollope with a random k",
                ));
            }
        }
        if let RuleSpec::Trollope { theta_deg, .. } = &self.rule {
            if !theta_deg.is_fixed() {
                return Err(invalid(
                    "rule.theta_deg",
                    theta_deg,
                    "Trollope's rule tells its contact forces apart by the lattice diagonals, so its angle must be a number; make k random instead",
                ));
            }
        }
        for &n in &self.output.row_forces {
            if self.rule.row_force_k().is_none() {
                return Err(invalid(
                    "output.row_forces",
                    n,
                    "row forces exist only for Trollope's rules (trollope, trollope_rectified)",
                ));
            }
            if n >= layers {
                return Err(invalid(
                    "output.row_forces",
                    n,
                    format!("must be a grain layer, 0 ..= {}", layers - 1),
                ));
            }
        }
        if let Some(f) = &self.output.field {
            if f.bin_layers == 0 || f.bin_layers > layers {
                return Err(invalid(
                    "output.field.bin_layers",
                    f.bin_layers,
                    format!("must be between 1 and lattice.layers = {layers}"),
                ));
            }
            if f.bin_columns == 0 {
                return Err(invalid(
                    "output.field.bin_columns",
                    0,
                    "must be at least 1 grain spacing",
                ));
            }
            if let Some(s) = f.sigma_columns {
                if f.kernel != FieldKernel::Gaussian {
                    return Err(invalid(
                        "output.field.sigma_columns",
                        s,
                        "only applies to kernel = \"gaussian\"",
                    ));
                }
                if !(s.is_finite() && s > 0.0) {
                    return Err(invalid(
                        "output.field.sigma_columns",
                        s,
                        "must be a positive number of grain spacings",
                    ));
                }
            }
        }
        if self.samples == 0 {
            return Err(invalid("samples", 0, "must be at least 1"));
        }
        match &self.lattice {
            LatticeSpec::Slab { width, sides, .. } => {
                if *width < 2 {
                    return Err(invalid("lattice.width", width, "must be at least 2 grains"));
                }
                if *sides == Sides::Periodic {
                    if let Some(k) = self.rule.row_force_k() {
                        // Trollope's rule puts a horizontal load given as weight on the row.
                        let horizontal = matches!(self.rule, RuleSpec::Trollope { .. })
                            && self
                                .load
                                .point_loads
                                .iter()
                                .any(|p| p.fx != 0.0 && p.via == LoadVia::Weight);
                        if *k != Param::Fixed(1.0) || horizontal {
                            return Err(invalid(
                                "lattice.sides",
                                "\"periodic\"",
                                "Trollope's row force (k < 1, or horizontal point loads) builds up along every row and a periodic row cannot balance it; use \"walls\"",
                            ));
                        }
                    }
                }
            }
            LatticeSpec::Wedge {
                surface_slope,
                construction,
                ..
            } => {
                if !(surface_slope.is_finite() && *surface_slope > 0.0) {
                    return Err(invalid(
                        "lattice.surface_slope",
                        surface_slope,
                        "must be a positive number (half-width gained per unit depth)",
                    ));
                }
                if self.rule.row_force_k().is_some() && *construction == Construction::Sieved {
                    return Err(invalid(
                        "lattice.construction",
                        "\"sieved\"",
                        "Trollope's row force must run from each free surface toward the centreline; use \"poured\"",
                    ));
                }
                let reach = self.max_bond_reach();
                if *surface_slope <= reach * (1.0 + 1e-9) {
                    return Err(invalid(
                        "lattice.surface_slope",
                        surface_slope,
                        format!(
                            "must exceed the steepest bond's horizontal reach per layer ({reach:.6}), or forces would leave the pile through its free surface"
                        ),
                    ));
                }
            }
        }
        if self.lattice.symmetry() == Symmetry::Half {
            self.validate_half()?;
        }
        Ok(())
    }

    /// Largest horizontal distance a bond travels per layer.
    pub fn max_bond_reach(&self) -> f64 {
        let t = |p: &Param| RuleSpec::nominal(p, ANGLE_RANGE).to_radians().tan();
        match &self.rule {
            RuleSpec::Symmetric { theta_deg }
            | RuleSpec::ThreeNeighbour { theta_deg, .. }
            | RuleSpec::Trollope { theta_deg, .. }
            | RuleSpec::TrollopeRectified { theta_deg, .. } => t(theta_deg),
            RuleSpec::Asymmetric {
                theta_left_deg,
                theta_right_deg,
            } => t(theta_left_deg).max(t(theta_right_deg)),
            RuleSpec::QModel { neighbours, .. } => {
                if *neighbours == 2 {
                    0.5
                } else {
                    1.0
                }
            }
        }
    }

    fn validate_half(&self) -> Result<(), ScenarioError> {
        let mirror_ok = match &self.lattice {
            LatticeSpec::Wedge { construction, .. } => {
                *construction == Construction::Poured || self.rule.is_mirror_symmetric()
            }
            LatticeSpec::Slab { sides, .. } => {
                if *sides == Sides::Periodic {
                    return Err(invalid(
                        "lattice.symmetry",
                        "\"half\"",
                        "a half domain needs side walls (sides = \"walls\") or a wedge",
                    ));
                }
                // On a slab Trollope's row force runs one way (toward −x): mirror-symmetric only if k = 1.
                match self.rule.row_force_k() {
                    Some(k) => *k == Param::Fixed(1.0),
                    None => self.rule.is_mirror_symmetric(),
                }
            }
        };
        if !mirror_ok {
            return Err(invalid(
                "lattice.symmetry",
                "\"half\"",
                "the scene is not mirror-symmetric (use a mirror-symmetric rule or a poured wedge)",
            ));
        }
        for (i, p) in self.load.point_loads.iter().enumerate() {
            if p.x != 0.0 || p.fx != 0.0 {
                return Err(invalid(
                    &format!("load.point_loads[{i}]"),
                    format!("x={}, fx={}", p.x, p.fx),
                    "with symmetry = \"half\" point loads must sit on the centreline (x = 0) with fx = 0",
                ));
            }
        }
        Ok(())
    }
}

/// Apply one `path=value` override to a scenario JSON value.
///
/// The value uses JSON syntax (`0.3`, `"walls"`, `[1,2]`); text that is not valid JSON is taken as
/// a string, so `--set lattice.sides=walls` works. Every parent on the path must exist; the last key
/// may be new (strict parsing afterwards rejects keys the scenario does not know).
pub fn apply_override(root: &mut Value, spec: &str) -> Result<(), ScenarioError> {
    let err = |reason: String| ScenarioError::Override {
        spec: spec.to_string(),
        reason,
    };
    let (path, raw) = spec
        .split_once('=')
        .ok_or_else(|| err("expected PATH=VALUE, e.g. rule.k=0.3".into()))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(err("empty path".into()));
    }
    let value: Value =
        serde_json::from_str(raw.trim()).unwrap_or_else(|_| Value::String(raw.trim().to_string()));
    let keys: Vec<&str> = path.split('.').collect();
    let mut node = root;
    for (depth, key) in keys.iter().enumerate() {
        let last = depth + 1 == keys.len();
        let here = keys[..depth].join(".");
        match node {
            Value::Object(map) => {
                if last {
                    map.insert(key.to_string(), value);
                    return Ok(());
                }
                node = map.get_mut(*key).ok_or_else(|| {
                    err(format!(
                        "`{}` does not exist in the scenario",
                        keys[..=depth].join(".")
                    ))
                })?;
            }
            Value::Array(items) => {
                let idx: usize = key.parse().map_err(|_| {
                    err(format!(
                        "`{here}` is a list: index it with a number, not `{key}`"
                    ))
                })?;
                let len = items.len();
                let slot = items.get_mut(idx).ok_or_else(|| {
                    err(format!(
                        "`{here}` has {len} entries, index {idx} does not exist"
                    ))
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                node = slot;
            }
            _ => {
                return Err(err(format!(
                    "`{here}` is a value, not an object: cannot set `{key}` inside it"
                )))
            }
        }
    }
    unreachable!("loop returns on the last key")
}

// ---------------------------------------------------------------------------------------------
// Tagged enums are parsed by hand: serde's derived internally tagged enums buffer their content
// and lose the path of a bad key, so `lattice.layers = -3` would only be reported "at lattice".
// Each variant is read from its own strict struct, and errors name the variant's key.

mod raw {
    use super::*;

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Slab {
        pub width: usize,
        pub layers: usize,
        #[serde(default)]
        pub sides: Sides,
        #[serde(default)]
        pub symmetry: Symmetry,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Wedge {
        pub layers: usize,
        pub surface_slope: f64,
        #[serde(default)]
        pub construction: Construction,
        #[serde(default)]
        pub symmetry: Symmetry,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Symmetric {
        pub theta_deg: Param,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Asymmetric {
        pub theta_left_deg: Param,
        pub theta_right_deg: Param,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct ThreeNeighbour {
        pub theta_deg: Param,
        pub alpha: Param,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Trollope {
        pub theta_deg: Param,
        pub k: Param,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct QModel {
        pub neighbours: usize,
        pub q: QParam,
    }
}

/// Split a tagged object into its `kind` and the remaining fields.
fn split_kind<E: serde::de::Error>(
    v: Value,
    what: &str,
    kinds: &[&str],
) -> Result<(String, Value), E> {
    let Value::Object(mut map) = v else {
        return Err(E::custom(format!(
            "{what} must be an object with a \"kind\" key, one of {kinds:?}"
        )));
    };
    let kind = match map.remove("kind") {
        Some(Value::String(k)) => k,
        Some(other) => {
            return Err(E::custom(format!(
                "{what}.kind = {other}: must be one of {kinds:?}"
            )))
        }
        None => {
            return Err(E::custom(format!(
                "{what} needs a \"kind\" key, one of {kinds:?}"
            )))
        }
    };
    Ok((kind, Value::Object(map)))
}

/// Read one variant's fields, naming the offending key on error.
fn variant<T: serde::de::DeserializeOwned, E: serde::de::Error>(
    v: Value,
    what: &str,
    kind: &str,
) -> Result<T, E> {
    serde_path_to_error::deserialize(v).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if path == "." || path.is_empty() {
            E::custom(format!("{what} (kind \"{kind}\"): {inner}"))
        } else {
            E::custom(format!("{what}.{path} (kind \"{kind}\"): {inner}"))
        }
    })
}

impl<'de> Deserialize<'de> for LatticeSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        const KINDS: &[&str] = &["slab", "wedge"];
        let (kind, rest) = split_kind(Value::deserialize(d)?, "lattice", KINDS)?;
        Ok(match kind.as_str() {
            "slab" => {
                let r: raw::Slab = variant(rest, "lattice", &kind)?;
                LatticeSpec::Slab {
                    width: r.width,
                    layers: r.layers,
                    sides: r.sides,
                    symmetry: r.symmetry,
                }
            }
            "wedge" => {
                let r: raw::Wedge = variant(rest, "lattice", &kind)?;
                LatticeSpec::Wedge {
                    layers: r.layers,
                    surface_slope: r.surface_slope,
                    construction: r.construction,
                    symmetry: r.symmetry,
                }
            }
            other => {
                return Err(serde::de::Error::custom(format!(
                    "lattice.kind = \"{other}\": must be one of {KINDS:?}"
                )))
            }
        })
    }
}

impl<'de> Deserialize<'de> for RuleSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        const KINDS: &[&str] = &[
            "symmetric",
            "asymmetric",
            "three_neighbour",
            "trollope",
            "trollope_rectified",
            "q_model",
        ];
        let (kind, rest) = split_kind(Value::deserialize(d)?, "rule", KINDS)?;
        Ok(match kind.as_str() {
            "symmetric" => {
                let r: raw::Symmetric = variant(rest, "rule", &kind)?;
                RuleSpec::Symmetric {
                    theta_deg: r.theta_deg,
                }
            }
            "asymmetric" => {
                let r: raw::Asymmetric = variant(rest, "rule", &kind)?;
                RuleSpec::Asymmetric {
                    theta_left_deg: r.theta_left_deg,
                    theta_right_deg: r.theta_right_deg,
                }
            }
            "three_neighbour" => {
                let r: raw::ThreeNeighbour = variant(rest, "rule", &kind)?;
                RuleSpec::ThreeNeighbour {
                    theta_deg: r.theta_deg,
                    alpha: r.alpha,
                }
            }
            "trollope" => {
                let r: raw::Trollope = variant(rest, "rule", &kind)?;
                RuleSpec::Trollope {
                    theta_deg: r.theta_deg,
                    k: r.k,
                }
            }
            "trollope_rectified" => {
                let r: raw::Trollope = variant(rest, "rule", &kind)?;
                RuleSpec::TrollopeRectified {
                    theta_deg: r.theta_deg,
                    k: r.k,
                }
            }
            "q_model" => {
                let r: raw::QModel = variant(rest, "rule", &kind)?;
                RuleSpec::QModel {
                    neighbours: r.neighbours,
                    q: r.q,
                }
            }
            other => {
                return Err(serde::de::Error::custom(format!(
                    "rule.kind = \"{other}\": must be one of {KINDS:?}"
                )))
            }
        })
    }
}
