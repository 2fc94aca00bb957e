//! Three-dimensional scenarios (issue 18): `slab3d` and `cone` lattices, the rules that run on
//! them, and their validation into [`Valid3d`].
//!
//! A 3D scenario is its own type: its lattice kinds (`slab3d`, `cone`) are not the 2D
//! [`super::LatticeSpec`]'s, and the 2D pipeline never sees one. [`is_three_d`] tells the two
//! apart from the JSON alone, so a front end can route a file before parsing it.
//!
//! ```
//! use forcelattice::scenario::three_d::Scenario3d;
//! let sc = Scenario3d::from_json_str(r#"{
//!   "lattice": {"kind": "cone", "layers": 40, "surface_slope": 1.7320508075688772,
//!               "stacking": "triangular"},
//!   "rule": {"kind": "symmetric", "theta_deg": 30}
//! }"#).unwrap().validate().unwrap();
//! assert_eq!(sc.lattice.layers(), 40);
//! ```

use super::{apply_override, invalid, ScenarioError, MIN_FORCE};
use crate::noise::QParam;
use crate::rules::registry::{split_kind, variant};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::ops::Deref;

/// The lattice kinds of a 3D scenario.
pub const KINDS_3D: &[&str] = &["slab3d", "cone"];

/// Whether a scenario document names a 3D lattice (`lattice.kind` is `slab3d` or `cone`).
pub fn is_three_d(doc: &Value) -> bool {
    doc.get("lattice")
        .and_then(|l| l.get("kind"))
        .and_then(Value::as_str)
        .is_some_and(|k| KINDS_3D.contains(&k))
}

/// Read a scenario file (2D or 3D) as a JSON document, `--set` overrides applied in order: what
/// [`is_three_d`] looks at to route a file.
pub fn read_document(path: &std::path::Path, overrides: &[String]) -> Result<Value, ScenarioError> {
    let origin = path.display().to_string();
    let text =
        crate::input::read_capped(path, crate::input::MAX_SCENARIO_BYTES).map_err(|e| match e {
            crate::input::InputError::Read { source, .. } => ScenarioError::Io {
                path: origin.clone(),
                source,
            },
            other => ScenarioError::Read {
                path: origin.clone(),
                reason: other.to_string(),
            },
        })?;
    let mut value: Value = super::strict::parse(&text).map_err(|e| ScenarioError::Parse {
        origin: origin.clone(),
        message: e.to_string(),
    })?;
    for o in overrides {
        apply_override(&mut value, o)?;
    }
    Ok(value)
}

/// How the layers of a 3D lattice stack.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Stacking {
    /// Layers of a triangular lattice, ABC-stacked: each grain rests in the hollow of three
    /// grains below (bonds 120° apart in azimuth).
    #[default]
    Triangular,
    /// Layers of a square lattice, each shifted by half a diagonal: four grains below.
    Square,
}

impl Stacking {
    /// Number of lower neighbours (bonds per grain).
    pub fn bonds(self) -> usize {
        match self {
            Stacking::Triangular => 3,
            Stacking::Square => 4,
        }
    }
    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Stacking::Triangular => "triangular",
            Stacking::Square => "square",
        }
    }
}

/// Side boundaries of a 3D slab.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Sides3d {
    /// The rhombic (triangular) or square cell wraps around in both directions.
    #[default]
    Periodic,
    /// Rigid walls around the cell take every force sent out of it.
    Walls,
}

/// How a cone was built.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Construction3d {
    /// The rule as given everywhere (rained, sieved).
    #[default]
    Sieved,
    /// Poured from a point: the texture oriented by each grain's azimuth (the `fpa` and
    /// `asymmetric` rules, triangular stacking; `three_d::poured`).
    Poured,
}

/// A 3D lattice.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Lattice3d {
    /// A flat slab: `width × width` grains per layer (a rhombus of the triangular lattice, a
    /// square of the square one), `layers` deep.
    Slab3d {
        /// Grains per side.
        width: usize,
        /// Number of layers.
        layers: usize,
        /// Periodic sides or walls.
        sides: Sides3d,
        /// Triangular or square layers.
        stacking: Stacking,
    },
    /// A conical pile, apex at layer 0: layer `n` holds the grains within `χ (n + ½)` of the
    /// axis (lengths in layer spacings).
    Cone {
        /// Number of layers.
        layers: usize,
        /// Radius gained per layer (χ = cot of the free surface's angle).
        surface_slope: f64,
        /// Sieved or poured.
        construction: Construction3d,
        /// Triangular or square layers.
        stacking: Stacking,
    },
}

impl Lattice3d {
    /// Number of layers.
    pub fn layers(&self) -> usize {
        match self {
            Lattice3d::Slab3d { layers, .. } | Lattice3d::Cone { layers, .. } => *layers,
        }
    }
    /// The stacking.
    pub fn stacking(&self) -> Stacking {
        match self {
            Lattice3d::Slab3d { stacking, .. } | Lattice3d::Cone { stacking, .. } => *stacking,
        }
    }
}

mod raw {
    use super::*;

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Slab3d {
        pub width: usize,
        pub layers: usize,
        #[serde(default)]
        pub sides: Sides3d,
        #[serde(default)]
        pub stacking: Stacking,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Cone {
        pub layers: usize,
        pub surface_slope: f64,
        #[serde(default)]
        pub construction: Construction3d,
        #[serde(default)]
        pub stacking: Stacking,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Symmetric {
        pub theta_deg: f64,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Fpa {
        pub repose_deg: f64,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Asymmetric {
        pub theta_left_deg: f64,
        pub theta_right_deg: f64,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct QModel {
        #[serde(default)]
        pub neighbours: Option<usize>,
        pub q: QParam,
    }
}

impl<'de> Deserialize<'de> for Lattice3d {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (kind, rest) = split_kind(Value::deserialize(d)?, "lattice", KINDS_3D)?;
        Ok(match kind.as_str() {
            "slab3d" => {
                let r: raw::Slab3d = variant(rest, "lattice", &kind)?;
                Lattice3d::Slab3d {
                    width: r.width,
                    layers: r.layers,
                    sides: r.sides,
                    stacking: r.stacking,
                }
            }
            "cone" => {
                let r: raw::Cone = variant(rest, "lattice", &kind)?;
                Lattice3d::Cone {
                    layers: r.layers,
                    surface_slope: r.surface_slope,
                    construction: r.construction,
                    stacking: r.stacking,
                }
            }
            other => {
                return Err(serde::de::Error::custom(format!(
                    "lattice.kind = \"{other}\": a 3D lattice must be one of {KINDS_3D:?}"
                )))
            }
        })
    }
}

/// The rules that run on a 3D lattice.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Rule3d {
    /// The symmetric vector rule: the bonds at `theta_deg` from the vertical, the force on a
    /// grain decomposed along them (determinate on triangular stacking only).
    Symmetric {
        /// Bond angle from the vertical, degrees.
        theta_deg: f64,
    },
    /// The scalar q-model: each grain passes fractions `q` of its vertical load to its 3
    /// (triangular) or 4 (square) lower neighbours.
    QModel {
        /// The number of neighbours (the stacking's).
        neighbours: usize,
        /// The fractions (fixed or random, as in 2D).
        q: QParam,
    },
    /// FPA at repose φ on a poured cone: the asymmetric rule with the outward bond at
    /// θR = 45° − φ/2 and the inward bonds at θL = 45° + φ/2, oriented by each grain's azimuth.
    Fpa {
        /// Repose angle φ, degrees from the horizontal.
        repose_deg: f64,
    },
    /// The asymmetric rule on a poured cone: outward bond at θR, inward bonds at θL (their
    /// meridional projection), oriented by each grain's azimuth (`three_d::poured`).
    Asymmetric {
        /// θL, degrees from the vertical (the inward bonds).
        theta_left_deg: f64,
        /// θR, degrees from the vertical (the outward bond).
        theta_right_deg: f64,
    },
}

impl<'de> Deserialize<'de> for Rule3d {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        const KINDS: &[&str] = &["symmetric", "q_model", "fpa", "asymmetric"];
        let (kind, rest) = split_kind(Value::deserialize(d)?, "rule", KINDS)?;
        Ok(match kind.as_str() {
            "symmetric" => {
                let r: raw::Symmetric = variant(rest, "rule", &kind)?;
                Rule3d::Symmetric {
                    theta_deg: r.theta_deg,
                }
            }
            "q_model" => {
                let r: raw::QModel = variant(rest, "rule", &kind)?;
                // 0: "take the stacking's" (checked and filled in by validation)
                Rule3d::QModel {
                    neighbours: r.neighbours.unwrap_or(0),
                    q: r.q,
                }
            }
            "fpa" => {
                let r: raw::Fpa = variant(rest, "rule", &kind)?;
                Rule3d::Fpa {
                    repose_deg: r.repose_deg,
                }
            }
            "asymmetric" => {
                let r: raw::Asymmetric = variant(rest, "rule", &kind)?;
                Rule3d::Asymmetric {
                    theta_left_deg: r.theta_left_deg,
                    theta_right_deg: r.theta_right_deg,
                }
            }
            other => {
                return Err(serde::de::Error::custom(format!(
                    "rule.kind = \"{other}\": a 3D lattice runs one of {KINDS:?} (issue 18: the \
                     other rules are 2D only)"
                )))
            }
        })
    }
}

impl Rule3d {
    /// Whether the rule draws random numbers.
    pub fn is_noisy(&self) -> bool {
        match self {
            Rule3d::Symmetric { .. } | Rule3d::Fpa { .. } | Rule3d::Asymmetric { .. } => false,
            Rule3d::QModel { q, .. } => !q.is_fixed(),
        }
    }

    /// The bond angles `(θL, θR)` in degrees of a poured cone's rule (FPA: `45° ± φ/2`); None
    /// for the symmetric rule and the q-model.
    pub fn poured_angles(&self) -> Option<(f64, f64)> {
        match self {
            Rule3d::Fpa { repose_deg } => Some(fpa_angles(*repose_deg)),
            Rule3d::Asymmetric {
                theta_left_deg,
                theta_right_deg,
            } => Some((*theta_left_deg, *theta_right_deg)),
            Rule3d::Symmetric { .. } | Rule3d::QModel { .. } => None,
        }
    }
}

/// The bond angles `(θL, θR)` (degrees from the vertical) of FPA at repose `phi_deg`:
/// `(45° + φ/2, 45° − φ/2)`, as the 2D preset.
pub fn fpa_angles(phi_deg: f64) -> (f64, f64) {
    (45.0 + 0.5 * phi_deg, 45.0 - 0.5 * phi_deg)
}

/// A concentrated force on the grain of layer `layer` nearest to `(x, y)`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PointLoad3d {
    /// Layer (0: the top).
    #[serde(default)]
    pub layer: usize,
    /// Horizontal position (layer spacings; the slab's centre or the cone's axis is 0).
    #[serde(default)]
    pub x: f64,
    /// Horizontal position.
    #[serde(default)]
    pub y: f64,
    /// Horizontal force component.
    #[serde(default)]
    pub fx: f64,
    /// Horizontal force component.
    #[serde(default)]
    pub fy: f64,
    /// Vertical force component (downward positive).
    #[serde(default)]
    pub fz: f64,
}

fn one() -> f64 {
    1.0
}
fn one_u64() -> u64 {
    1
}

/// Weights and external loads of a 3D scenario.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Load3d {
    /// Weight of each grain.
    #[serde(default = "one")]
    pub grain_weight: f64,
    /// A vertical force on every grain of layer 0.
    #[serde(default)]
    pub overload: f64,
    /// Point loads.
    #[serde(default)]
    pub point_loads: Vec<PointLoad3d>,
}

impl Default for Load3d {
    fn default() -> Self {
        Load3d {
            grain_weight: 1.0,
            overload: 0.0,
            point_loads: Vec::new(),
        }
    }
}

/// What a 3D run records besides the base.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Output3d {
    /// Width of the rings of `base_radial` (layer spacings; default: one in-plane grain spacing).
    #[serde(default)]
    pub ring_width: Option<f64>,
}

#[allow(clippy::derivable_impls)]
impl Default for Output3d {
    fn default() -> Self {
        Output3d { ring_width: None }
    }
}

/// A 3D scenario file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario3d {
    /// Short name (output directory, titles).
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The lattice.
    pub lattice: Lattice3d,
    /// The rule.
    pub rule: Rule3d,
    /// Weights and loads.
    #[serde(default)]
    pub load: Load3d,
    /// Outputs.
    #[serde(default)]
    pub output: Output3d,
    /// Seed of the random stream (noisy rules).
    #[serde(default)]
    pub seed: u64,
    /// Realisations: 1 (3D ensembles are refused).
    #[serde(default = "one_u64")]
    pub samples: u64,
}

/// A validated 3D scenario (the only kind the 3D engine takes).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Valid3d(Scenario3d);

impl Deref for Valid3d {
    type Target = Scenario3d;
    fn deref(&self) -> &Scenario3d {
        &self.0
    }
}

/// The largest number of layers of a 3D lattice (a cone of this many layers holds about 1e11
/// grains; the cost check refuses far smaller ones).
pub const MAX_LAYERS_3D: usize = 100_000;

impl Scenario3d {
    /// Parse a 3D scenario from JSON text.
    pub fn from_json_str(text: &str) -> Result<Self, ScenarioError> {
        let v: Value = serde_json::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: "(text)".into(),
            message: e.to_string(),
        })?;
        Self::from_value(v, "(text)")
    }

    /// Parse from a JSON value, naming `origin` in errors.
    pub fn from_value(v: Value, origin: &str) -> Result<Self, ScenarioError> {
        serde_path_to_error::deserialize(v).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner().to_string();
            let message = if path == "." || inner.starts_with(path.as_str()) {
                inner
            } else {
                format!("{path}: {inner}")
            };
            ScenarioError::Parse {
                origin: origin.into(),
                message,
            }
        })
    }

    /// Parse a document with `--set` overrides applied in order.
    pub fn from_value_with(
        mut v: Value,
        origin: &str,
        overrides: &[String],
    ) -> Result<Self, ScenarioError> {
        for o in overrides {
            apply_override(&mut v, o)?;
        }
        Self::from_value(v, origin)
    }

    /// Check every value; fill in the q-model's neighbour count.
    pub fn validate(mut self) -> Result<Valid3d, ScenarioError> {
        let layers = self.lattice.layers();
        if !(1..=MAX_LAYERS_3D).contains(&layers) {
            return Err(invalid(
                "lattice.layers",
                layers,
                format!("must be between 1 and {MAX_LAYERS_3D}"),
            ));
        }
        let stacking = self.lattice.stacking();
        let reach = match &mut self.rule {
            Rule3d::Symmetric { theta_deg } => {
                let t = *theta_deg;
                if !(t.is_finite() && t > 0.0 && t < 90.0) {
                    return Err(invalid("rule.theta_deg", t, "must lie in (0, 90) degrees"));
                }
                if stacking == Stacking::Square {
                    return Err(invalid(
                        "rule.kind",
                        "\"symmetric\"",
                        "the vector rule on square stacking is underdetermined (four bonds, \
                         three force components) and needs one more condition, which this \
                         version does not choose (issue 18): use \"stacking\": \"triangular\" \
                         or the scalar \"q_model\"",
                    ));
                }
                t.to_radians().tan()
            }
            Rule3d::QModel { neighbours, q } => {
                let n = stacking.bonds();
                if *neighbours == 0 {
                    *neighbours = n;
                }
                if *neighbours != n {
                    return Err(invalid(
                        "rule.neighbours",
                        *neighbours,
                        format!("{} stacking gives every grain {n} lower neighbours: give {n} or leave it out", stacking.name()),
                    ));
                }
                q.validate(n).map_err(|e| {
                    invalid(
                        "rule.q",
                        serde_json::to_string(&*q).unwrap_or_default(),
                        e.to_string(),
                    )
                })?;
                if let Some(i) = self
                    .load
                    .point_loads
                    .iter()
                    .position(|p| p.fx != 0.0 || p.fy != 0.0)
                {
                    return Err(invalid(
                        &format!("load.point_loads[{i}]"),
                        "fx/fy ≠ 0",
                        "the scalar q-model carries vertical forces only: fx and fy must be 0",
                    ));
                }
                // the q-model's geometry: unit in-plane spacing, unit layer spacing
                match stacking {
                    Stacking::Triangular => 1.0 / 3f64.sqrt(),
                    Stacking::Square => 1.0 / 2f64.sqrt(),
                }
            }
            Rule3d::Fpa { repose_deg } => {
                let p = *repose_deg;
                if !(p.is_finite() && p > 0.0 && p < 90.0) {
                    return Err(invalid("rule.repose_deg", p, "must lie in (0, 90) degrees"));
                }
                (45.0 - 0.5 * p).to_radians().tan()
            }
            Rule3d::Asymmetric {
                theta_left_deg,
                theta_right_deg,
            } => {
                for (k, t) in [
                    ("rule.theta_left_deg", *theta_left_deg),
                    ("rule.theta_right_deg", *theta_right_deg),
                ] {
                    if !(t.is_finite() && t > 0.0 && t < 90.0) {
                        return Err(invalid(k, t, "must lie in (0, 90) degrees"));
                    }
                }
                theta_right_deg.to_radians().tan()
            }
        };
        let poured_rule = self.rule.poured_angles().is_some();
        let poured_cone = matches!(
            self.lattice,
            Lattice3d::Cone {
                construction: Construction3d::Poured,
                ..
            }
        );
        if poured_rule && !(poured_cone && stacking == Stacking::Triangular) {
            return Err(invalid(
                "rule.kind",
                "\"fpa\" / \"asymmetric\"",
                "the asymmetric rules orient each grain's texture by its azimuth about a cone's \
                 axis: they run on {\"kind\": \"cone\", \"construction\": \"poured\", \
                 \"stacking\": \"triangular\"} only (a sieved pile or a slab has one texture \
                 orientation, which the symmetric rule or the q-model describes)",
            ));
        }
        if poured_cone && !poured_rule {
            return Err(invalid(
                "lattice.construction",
                "\"poured\"",
                "a poured cone's texture is oriented by each grain's azimuth, with an outward bond \
                 at theta_right and inward bonds at theta_left: give rule {\"kind\": \"fpa\", \
                 \"repose_deg\": phi} or {\"kind\": \"asymmetric\", \"theta_left_deg\": ..., \
                 \"theta_right_deg\": ...}; the symmetric rule and the q-model have no outward \
                 bond (use \"sieved\")",
            ));
        }
        match &self.lattice {
            Lattice3d::Slab3d { width, .. } => {
                if !(1..=1_000_000).contains(width) {
                    return Err(invalid(
                        "lattice.width",
                        width,
                        "must be between 1 and 1000000",
                    ));
                }
            }
            Lattice3d::Cone { surface_slope, .. } => {
                let chi = *surface_slope;
                if !(chi.is_finite() && chi <= 1e6) {
                    return Err(invalid(
                        "lattice.surface_slope",
                        chi,
                        "must be a finite number (χ, radius gained per layer)",
                    ));
                }
                if chi < reach * (1.0 - 1e-12) {
                    return Err(invalid(
                        "lattice.surface_slope",
                        chi,
                        format!(
                            "must be at least the bonds' horizontal reach per layer, {reach:.6}, \
                             or forces would leave the cone through its free surface"
                        ),
                    ));
                }
            }
        }
        let w = self.load.grain_weight;
        let bad_force = |v: f64| !v.is_finite() || (v != 0.0 && v.abs() < MIN_FORCE);
        if bad_force(w) || w < 0.0 {
            return Err(invalid(
                "load.grain_weight",
                w,
                format!("must be 0 or a finite number ≥ {MIN_FORCE:e}"),
            ));
        }
        if bad_force(self.load.overload) {
            return Err(invalid(
                "load.overload",
                self.load.overload,
                format!("must be 0 or a finite number of magnitude ≥ {MIN_FORCE:e}"),
            ));
        }
        for (i, p) in self.load.point_loads.iter().enumerate() {
            let key = |k: &str| format!("load.point_loads[{i}].{k}");
            if p.layer >= layers {
                return Err(invalid(
                    &key("layer"),
                    p.layer,
                    format!("must be below the lattice's {layers} layers"),
                ));
            }
            for (k, v) in [("x", p.x), ("y", p.y)] {
                if !v.is_finite() {
                    return Err(invalid(&key(k), v, "must be a finite number"));
                }
            }
            for (k, v) in [("fx", p.fx), ("fy", p.fy), ("fz", p.fz)] {
                if bad_force(v) {
                    return Err(invalid(
                        &key(k),
                        v,
                        format!("must be 0 or a finite number of magnitude ≥ {MIN_FORCE:e}"),
                    ));
                }
            }
        }
        if let Some(r) = self.output.ring_width {
            if !(r.is_finite() && r > 0.0) {
                return Err(invalid("output.ring_width", r, "must be a number > 0"));
            }
        }
        if self.samples != 1 {
            return Err(invalid(
                "samples",
                self.samples,
                "3D runs are single realisations (issue 18: 3D ensembles, shards and resume \
                 are not implemented); run samples = 1 with different seeds",
            ));
        }
        Ok(Valid3d(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Valid3d, ScenarioError> {
        Scenario3d::from_json_str(s)?.validate()
    }

    #[test]
    fn poured_mismatches_square_symmetric_and_ensembles_are_refused() {
        let poured = r#"{"lattice": {"kind": "cone", "layers": 4, "surface_slope": 2, "construction": "poured"}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#;
        let e = parse(poured).unwrap_err().to_string();
        assert!(e.contains("fpa") && e.contains("outward"), "{e}");
        let sieved_fpa = r#"{"lattice": {"kind": "cone", "layers": 4, "surface_slope": 2}, "rule": {"kind": "fpa", "repose_deg": 30}}"#;
        let e = parse(sieved_fpa).unwrap_err().to_string();
        assert!(e.contains("poured"), "{e}");
        let ok = r#"{"lattice": {"kind": "cone", "layers": 4, "surface_slope": 2, "construction": "poured"}, "rule": {"kind": "asymmetric", "theta_left_deg": 50, "theta_right_deg": 20}}"#;
        assert_eq!(parse(ok).unwrap().rule.poured_angles(), Some((50.0, 20.0)));
        let square = r#"{"lattice": {"kind": "slab3d", "width": 4, "layers": 4, "stacking": "square"}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#;
        let e = parse(square).unwrap_err().to_string();
        assert!(e.contains("underdetermined"), "{e}");
        let ens = r#"{"lattice": {"kind": "slab3d", "width": 4, "layers": 4}, "rule": {"kind": "q_model", "q": "uniform_simplex"}, "samples": 5}"#;
        let e = parse(ens).unwrap_err().to_string();
        assert!(e.contains("ensembles"), "{e}");
        let steep = r#"{"lattice": {"kind": "cone", "layers": 4, "surface_slope": 0.5}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#;
        let e = parse(steep).unwrap_err().to_string();
        assert!(e.contains("free surface"), "{e}");
        let typo = r#"{"lattice": {"kind": "cone", "layers": 4, "surface_slop": 2}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#;
        let e = parse(typo).unwrap_err().to_string();
        assert!(e.contains("surface_slop"), "{e}");
    }

    #[test]
    fn the_q_model_takes_its_neighbours_from_the_stacking() {
        let s = r#"{"lattice": {"kind": "slab3d", "width": 4, "layers": 4, "stacking": "square"}, "rule": {"kind": "q_model", "q": "uniform_simplex"}}"#;
        let v = parse(s).unwrap();
        assert!(matches!(v.rule, Rule3d::QModel { neighbours: 4, .. }));
        let bad = r#"{"lattice": {"kind": "slab3d", "width": 4, "layers": 4}, "rule": {"kind": "q_model", "neighbours": 4, "q": "uniform_simplex"}}"#;
        assert!(parse(bad).unwrap_err().to_string().contains("3 lower"));
        let doc: Value = serde_json::from_str(s).unwrap();
        assert!(is_three_d(&doc));
    }
}
