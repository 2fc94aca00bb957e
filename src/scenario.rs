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
//! let valid = s.validate().unwrap(); // a `scenario::Valid`: what the engine and theory take
//! assert_eq!(valid.lattice.layers(), 50);
//! ```

use crate::rules::registry::{split_kind, variant};
use crate::rules::rule::{LoadFacts, RuleError, Scene, SceneKind};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use thiserror::Error;

mod overrides;
mod silo;
mod slope;
pub mod strata;
pub mod strict;
pub mod three_d;
mod valid;

pub use overrides::apply_override;
pub use silo::{HeapSpec, SiloSpec};
pub use slope::Resolved;
use slope::{check_surface_reach, ReposeWord, SlopeRepr};
pub use strata::StratumSpec;
pub use valid::Valid;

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
    /// The file is too large, not a file, or not readable (the message names the cap).
    #[error("{reason}")]
    Read {
        /// The path given.
        path: String,
        /// What went wrong (from [`crate::input::read_capped`]).
        reason: String,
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

impl From<RuleError> for ScenarioError {
    fn from(e: RuleError) -> Self {
        ScenarioError::Invalid {
            key: e.key,
            value: e.value,
            allowed: e.allowed,
        }
    }
}

fn invalid(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// Smallest non-zero magnitude of a grain weight, overload or point-load component: far enough
/// above the subnormal range (2.2e-308) that results (forces times 1/spacing, ratios to ρg) keep
/// every digit.
pub const MIN_FORCE: f64 = 1e-290;

/// A complete scenario. Serialised as written (`strata.rs` writes `lattice.strata` back).
#[derive(Clone, Debug, Deserialize, PartialEq)]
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
    /// The granular material (its friction angle), for the Coulomb verdict on the
    /// coarse-grained stress field (docs/physics.md, "Coulomb verdict").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialSpec>,
    /// `lattice.strata`: the strata, top to bottom, each with its own rule and construction
    /// (empty: one rule, `rule`, everywhere). Read from and written under `lattice`; `rule` is
    /// then the top stratum's ([`strata`], docs/strata.md).
    #[serde(skip)]
    pub strata: Vec<StratumSpec>,
}

/// The granular material `material`: what the Coulomb verdict compares the mobilised friction
/// angle with. Validated `0 < friction_deg < 90`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Internal friction angle φ in degrees (cohesionless Mohr–Coulomb material; for a poured
    /// pile, its angle of repose).
    pub friction_deg: f64,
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

/// How a poured wedge's centreline junction hands on a bond that crosses x = 0
/// (`lattice.centreline`; docs/continuum.md, "The centreline of a poured wedge").
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Centreline {
    /// The force is split linearly between the two partner grains either side of its landing
    /// point (force and moment conserved; a notch and a ripple that do not shrink site by site).
    #[default]
    Linear,
    /// A virtual grain on x = 0 splits the force along the two outward bond directions and
    /// hands each share to the outward bond lines of its half by their depth intervals (force
    /// conserved, moment to O(spacing); the site-wise error shrinks with depth). Poured wedges
    /// of two-neighbour rules only.
    CentreGrain,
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

/// Lattice geometry. Serialised as the scenario file spells it (`surface_slope = "repose"` is
/// written back as `"repose"`).
#[derive(Clone, Debug, PartialEq)]
pub enum LatticeSpec {
    /// A flat layer of `width` grains, `layers` deep.
    Slab {
        /// Grains per layer.
        width: usize,
        /// Number of grain layers.
        layers: usize,
        /// Periodic sides or rigid walls.
        sides: Sides,
        /// Full domain or half domain with a symmetry wall.
        symmetry: Symmetry,
        /// Silo keys of a walled slab (wall friction, construction, heap); empty by default.
        silo: SiloSpec,
    },
    /// A two-dimensional pile with its apex at the top.
    Wedge {
        /// Number of grain layers (the apex is layer 0).
        layers: usize,
        /// Half-width gained per unit depth (χ = cot of the free-surface angle). When the file
        /// says `"repose"` (`slope_is_repose`) this is cot φ of the rule preset's
        /// repose angle, set by [`Scenario::resolve_slope`] (NaN until then).
        surface_slope: f64,
        /// Sieved or poured.
        construction: Construction,
        /// Full domain or half domain with a symmetry wall.
        symmetry: Symmetry,
        /// The file gave `surface_slope = "repose"`: χ follows the repose angle.
        slope_is_repose: bool,
        /// The centreline junction of a poured wedge (`lattice.centreline`).
        centreline: Centreline,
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

pub use crate::rules::registry::RuleSpec;
pub use crate::rules::rule::ANGLE_RANGE;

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

impl LoadSpec {
    /// True for a point-load response: weightless grains, no overload, exactly one point load.
    /// The one definition every module uses (theory, pictures, ensemble).
    pub fn is_point_response(&self) -> bool {
        self.grain_weight == 0.0 && self.overload == 0.0 && self.point_loads.len() == 1
    }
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
        let value: Value = strict::parse(text).map_err(|e| ScenarioError::Parse {
            origin: "text".into(),
            message: e.to_string(),
        })?;
        Self::from_value(value, "text")
    }

    /// Build a scenario from a JSON value.
    pub fn from_value(mut value: Value, origin: &str) -> Result<Self, ScenarioError> {
        strict::require_object(&value).map_err(|message| ScenarioError::Parse {
            origin: origin.into(),
            message,
        })?;
        let strata = strata::take(&mut value).map_err(|message| ScenarioError::Parse {
            origin: origin.into(),
            message,
        })?;
        let mut sc: Scenario = serde_path_to_error::deserialize(value).map_err(|e| {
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
        })?;
        sc.strata = strata;
        sc.resolve_slope();
        Ok(sc)
    }

    /// The repose angle φ (degrees) that `lattice.surface_slope = "repose"` stands for: the
    /// rule preset's `repose_deg`, else the material's `friction_deg` (a pile at repose stands at
    /// its friction angle), if either is given.
    pub fn repose_deg(&self) -> Option<f64> {
        self.rule
            .repose_deg()
            .or(self.material.as_ref().map(|m| m.friction_deg))
    }

    /// What this scenario's shorthands stand for (result.json `resolved`), if it uses any: a rule
    /// preset or `surface_slope = "repose"`.
    pub fn resolved(&self) -> Option<Resolved> {
        let rule = self.rule.explicit().ok().flatten();
        let surface_slope = match self.lattice {
            LatticeSpec::Wedge {
                surface_slope,
                slope_is_repose: true,
                ..
            } => Some(surface_slope),
            _ => None,
        };
        (rule.is_some() || surface_slope.is_some()).then(|| Resolved {
            rule,
            repose_deg: self.repose_deg(),
            surface_slope,
        })
    }

    /// Set χ = cot φ where the file says `surface_slope = "repose"` (NaN if no repose angle is
    /// known: validation then says what is missing). Called when a scenario is read and again
    /// when it is validated, so an edited repose angle moves the surface with it.
    pub fn resolve_slope(&mut self) {
        let phi = self.repose_deg();
        if let LatticeSpec::Wedge {
            surface_slope,
            slope_is_repose: true,
            ..
        } = &mut self.lattice
        {
            *surface_slope = phi.map_or(f64::NAN, crate::rules::two_neighbour::cot_deg);
        }
    }

    /// Read a scenario file and apply `--set path=value` overrides.
    pub fn load(path: &std::path::Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        let text = crate::input::read_capped(path, crate::input::MAX_SCENARIO_BYTES).map_err(
            |e| match e {
                crate::input::InputError::Read { source, .. } => ScenarioError::Io {
                    path: path.display().to_string(),
                    source,
                },
                other => ScenarioError::Read {
                    path: path.display().to_string(),
                    reason: other.to_string(),
                },
            },
        )?;
        let mut value: Value = strict::parse(&text).map_err(|e| ScenarioError::Parse {
            origin: path.display().to_string(),
            message: e.to_string(),
        })?;
        strict::require_object(&value).map_err(|message| ScenarioError::Parse {
            origin: path.display().to_string(),
            message,
        })?;
        for o in overrides {
            apply_override(&mut value, o)?;
        }
        Self::from_value(value, &path.display().to_string())
    }

    /// The scenario as a JSON value (defaults filled in).
    pub fn to_value(&self) -> Value {
        // Cannot fail: every field serialises to JSON (no maps with non-string keys, no custom
        // serialiser that errs; a NaN becomes `null`).
        serde_json::to_value(self).expect("scenario serialises")
    }

    /// Check every value against its allowed range: the one way to a [`Valid`] scenario, which
    /// is what the engine, the ensembles, the theory and the pictures take.
    pub fn validate(self) -> Result<Valid, ScenarioError> {
        Valid::new(self)
    }

    /// Every check of [`Scenario::validate`] (used by [`Valid::new`]).
    fn check(&self) -> Result<(), ScenarioError> {
        let layers = self.lattice.layers();
        if layers == 0 {
            return Err(invalid("lattice.layers", layers, "must be at least 1"));
        }
        let scene = self.scene();
        self.rule.validate_params(&scene)?;
        let w = self.load.grain_weight;
        if !(w.is_finite() && w >= 0.0) {
            return Err(invalid(
                "load.grain_weight",
                w,
                "must be a finite number ≥ 0",
            ));
        }
        // Forces are scale-free, but not below the normal range of f64: a subnormal weight or
        // load would come out of the engine with its digits gone (and its conservation with them).
        let tiny = |v: f64| v != 0.0 && v.abs() < MIN_FORCE;
        let tiny_msg = format!(
            "must be 0 or at least {MIN_FORCE:e} in magnitude: smaller forces lose their digits \
             in floating point (subnormal numbers); choose a smaller force unit (forces are \
             scale-free: every result scales with it)"
        );
        if tiny(w) {
            return Err(invalid("load.grain_weight", format!("{w:e}"), tiny_msg));
        }
        if tiny(self.load.overload) {
            return Err(invalid(
                "load.overload",
                format!("{:e}", self.load.overload),
                tiny_msg,
            ));
        }
        for (i, p) in self.load.point_loads.iter().enumerate() {
            for (what, v) in [("fx", p.fx), ("fz", p.fz)] {
                if tiny(v) {
                    return Err(invalid(
                        &format!("load.point_loads[{i}].{what}"),
                        format!("{v:e}"),
                        tiny_msg.clone(),
                    ));
                }
            }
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
        self.rule.validate_scene(&scene)?;
        for &n in &self.output.row_forces {
            if self.rule.row_force_k().is_none() {
                return Err(invalid(
                    "output.row_forces",
                    n,
                    RuleSpec::no_row_force_text(),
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
        if let Some(m) = &self.material {
            if !(m.friction_deg.is_finite() && m.friction_deg > 0.0 && m.friction_deg < 90.0) {
                return Err(invalid(
                    "material.friction_deg",
                    m.friction_deg,
                    "must be a friction angle in degrees, 0 < friction_deg < 90",
                ));
            }
        }
        match &self.lattice {
            LatticeSpec::Slab {
                width, sides, silo, ..
            } => {
                if *width < 2 {
                    return Err(invalid("lattice.width", width, "must be at least 2 grains"));
                }
                self.rule.validate_lattice(&scene)?;
                silo.check(&self.rule, *sides == Sides::Walls, *width, layers)?;
            }
            LatticeSpec::Wedge {
                surface_slope,
                construction,
                slope_is_repose,
                centreline,
                ..
            } => {
                if *slope_is_repose && self.repose_deg().is_none() {
                    return Err(invalid(
                        "lattice.surface_slope",
                        "\"repose\"",
                        "needs a repose angle: use a rule preset with one (\"fpa\" or \"bcc\", rule.repose_deg) or give material.friction_deg",
                    ));
                }
                if !(surface_slope.is_finite() && *surface_slope > 0.0) {
                    return Err(invalid(
                        "lattice.surface_slope",
                        surface_slope,
                        "must be a positive number (half-width gained per unit depth)",
                    ));
                }
                self.rule.validate_lattice(&scene)?;
                check_surface_reach(&self.rule, *construction, *surface_slope)?;
                if *centreline == Centreline::CentreGrain {
                    self.check_centre_grain(*construction)?;
                }
            }
        }
        if self.lattice.symmetry() == Symmetry::Half {
            self.validate_half()?;
        }
        Ok(())
    }

    /// `lattice.centreline = "centre_grain"` needs a poured wedge of a two-neighbour rule (two
    /// bonds, no row force, vector forces): its virtual centre grain splits a crossing force
    /// along the two outward bonds.
    fn check_centre_grain(&self, construction: Construction) -> Result<(), ScenarioError> {
        if construction != Construction::Poured {
            return Err(invalid(
                "lattice.centreline",
                "\"centre_grain\"",
                "applies to poured wedges (construction = \"poured\"): in a sieved wedge both halves share one lattice and every crossing bond ends on a grain",
            ));
        }
        if self.rule.bonds() != 2 || self.rule.row_force_k().is_some() || self.rule.is_scalar() {
            return Err(invalid(
                "lattice.centreline",
                "\"centre_grain\"",
                format!(
                    "needs a two-neighbour rule (symmetric, asymmetric, fpa, bcc), not {:?}: use \"linear\"",
                    self.rule.kind()
                ),
            ));
        }
        Ok(())
    }

    /// Largest horizontal distance a bond travels per layer (an error for an invalid rule).
    pub fn max_bond_reach(&self) -> Result<f64, ScenarioError> {
        Ok(self.rule.max_bond_reach()?)
    }

    /// What the rule may ask about this scenario's scene.
    pub fn scene(&self) -> Scene {
        let kind = match &self.lattice {
            LatticeSpec::Slab {
                sides: Sides::Periodic,
                ..
            } => SceneKind::PeriodicSlab,
            LatticeSpec::Slab { .. } => SceneKind::WalledSlab,
            LatticeSpec::Wedge {
                construction: Construction::Sieved,
                ..
            } => SceneKind::SievedWedge,
            LatticeSpec::Wedge { .. } => SceneKind::PouredWedge,
        };
        Scene {
            kind,
            half: self.lattice.symmetry() == Symmetry::Half,
            loads: self
                .load
                .point_loads
                .iter()
                .map(|p| LoadFacts {
                    fx: p.fx,
                    via_weight: p.via == LoadVia::Weight,
                })
                .collect(),
        }
    }

    /// True for a point-load response: weightless grains, no overload, exactly one point load.
    pub fn is_point_response(&self) -> bool {
        self.load.is_point_response()
    }

    fn validate_half(&self) -> Result<(), ScenarioError> {
        let mirror_ok = match &self.lattice {
            LatticeSpec::Wedge { construction, .. } => {
                *construction == Construction::Poured || self.rule.is_mirror_symmetric()
            }
            LatticeSpec::Slab { sides, silo, .. } => {
                if *sides == Sides::Periodic {
                    return Err(invalid(
                        "lattice.symmetry",
                        "\"half\"",
                        "a half domain needs side walls (sides = \"walls\") or a wedge",
                    ));
                }
                // a poured silo is mirror-symmetric by construction
                silo.construction() == Construction::Poured || self.rule.slab_mirror_symmetric()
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
        #[serde(default)]
        pub wall_friction_deg: Option<f64>,
        #[serde(default)]
        pub construction: Option<Construction>,
        #[serde(default)]
        pub heap: Option<HeapSpec>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Wedge {
        pub layers: usize,
        #[serde(deserialize_with = "slope")]
        pub surface_slope: SlopeRepr,
        #[serde(default)]
        pub construction: Construction,
        #[serde(default)]
        pub symmetry: Symmetry,
        #[serde(default)]
        pub centreline: Centreline,
    }

    /// A number or `"repose"`, with a message naming both.
    fn slope<'de, D: serde::Deserializer<'de>>(d: D) -> Result<SlopeRepr, D::Error> {
        let v = Value::deserialize(d)?;
        serde_json::from_value(v.clone()).map_err(|_| {
            serde::de::Error::custom(format!(
                "surface_slope = {v}: must be a number (χ, half-width gained per layer) or \"repose\" (cot φ of the rule preset's repose angle)"
            ))
        })
    }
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
                    silo: SiloSpec {
                        wall_friction_deg: r.wall_friction_deg,
                        construction: r.construction,
                        heap: r.heap,
                    },
                }
            }
            "wedge" => {
                let r: raw::Wedge = variant(rest, "lattice", &kind)?;
                let (surface_slope, slope_is_repose) = match r.surface_slope {
                    SlopeRepr::Number(x) => (x, false),
                    SlopeRepr::Word(ReposeWord::Repose) => (f64::NAN, true),
                };
                LatticeSpec::Wedge {
                    layers: r.layers,
                    surface_slope,
                    construction: r.construction,
                    symmetry: r.symmetry,
                    slope_is_repose,
                    centreline: r.centreline,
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
