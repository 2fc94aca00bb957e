//! The rule-facing side: the [`Rule`] trait (what every rule provides to the rest of the crate)
//! and the small types its methods speak in. The engine-facing side is [`super::Kernel`].

use super::{Kernel, LatticeShape, LinearCoefs};
use crate::continuum::{ContinuumError, OslModel, Stress};
use crate::noise::{Param, Sampler, ValidRange};
use thiserror::Error;

/// Valid range of a bond angle, degrees from the vertical (every rule with angles uses it).
pub const ANGLE_RANGE: ValidRange = ValidRange::open(0.0, 90.0);

/// A rule parameter (or combination) outside what the rule accepts.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{key} = {value}: {allowed}")]
pub struct RuleError {
    /// Dotted path of the offending key (`rule.theta_deg`, `load.point_loads[0].fx`, ...).
    pub key: String,
    /// The value found.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

/// A [`RuleError`] from its three parts.
pub fn invalid(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> RuleError {
    RuleError {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// The nominal value of parameter `rule.<key>`: the number itself, or the mean of its law
/// (an error if the law is invalid). The lattice geometry is built from nominal values.
pub fn nominal(key: &str, p: &Param, range: ValidRange) -> Result<f64, RuleError> {
    match p {
        Param::Fixed(v) => Ok(*v),
        _ => p
            .sampler("nominal", range)
            .map(|s| s.mean())
            .map_err(|e| invalid(&format!("rule.{key}"), p, e.to_string())),
    }
}

/// The prepared sampler of parameter `rule.<key>`.
pub fn sampler(key: &str, p: &Param, range: ValidRange) -> Result<Sampler, RuleError> {
    let name = format!("rule.{key}");
    p.sampler(&name, range)
        .map_err(|e| invalid(&name, p, e.to_string()))
}

/// Check every `(key, value, range)` of [`Rule::params`].
pub fn check_params(params: &[(&'static str, &Param, ValidRange)]) -> Result<(), RuleError> {
    for (key, p, range) in params {
        let name = format!("rule.{key}");
        p.validate(&name, *range)
            .map_err(|e| invalid(&name, p, e.to_string()))?;
    }
    Ok(())
}

/// How the lattice a rule runs on is bounded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneKind {
    /// A slab whose rows wrap around.
    PeriodicSlab,
    /// A slab between two rigid side walls.
    WalledSlab,
    /// A wedge whose halves run the same rule.
    SievedWedge,
    /// A wedge whose left half runs the mirror image of the rule.
    PouredWedge,
}

/// A point load, as far as a rule cares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadFacts {
    /// Horizontal force.
    pub fx: f64,
    /// Given as extra weight of its grain (`via = "weight"`), not pushed through its contacts.
    pub via_weight: bool,
}

/// What a rule may ask about the scene it runs in (built by the scenario; rules never see it).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The lattice's kind and bounds.
    pub kind: SceneKind,
    /// Only the right half is simulated (`symmetry = "half"`).
    pub half: bool,
    /// The point loads, in order.
    pub loads: Vec<LoadFacts>,
}

impl Scene {
    /// True for a sieved wedge, whose left half mirrors a rule that is not its own mirror image.
    pub fn sieved(&self) -> bool {
        self.kind == SceneKind::SievedWedge
    }

    /// True for a wedge.
    pub fn is_wedge(&self) -> bool {
        matches!(self.kind, SceneKind::SievedWedge | SceneKind::PouredWedge)
    }
}

/// Something to do with a rule's kernels, generic over the kernel type so that the engine is
/// monomorphised per kernel: [`crate::rules::RuleSpec::with_kernel`] builds the two kernels (right
/// part, left/mirrored part) and calls [`KernelVisitor::visit`] once.
pub trait KernelVisitor {
    /// What the visit returns.
    type Output;
    /// Use the kernels of the right and the left part.
    fn visit<K: Kernel>(self, kernels: [K; 2]) -> Self::Output;
}

/// The exact ensemble-mean recursion of a rule: the mean coefficients of each part and the
/// shape of the linear kernel that runs them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanResponse {
    /// Mean coefficients of the right part and the left (mirrored) part.
    pub coefs: [LinearCoefs; 2],
    /// Bonds of the linear kernel (2 or 3).
    pub bonds: usize,
    /// Whether the linear kernel carries a row push (Trollope).
    pub row: bool,
    /// A scalar rule (the q-model): its response is a single diffusing peak.
    pub scalar: bool,
}

/// A point load seen by [`Rule::point_rays`]: everything the rays depend on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayQuery {
    /// Position of the load (the source of the rays).
    pub x0: f64,
    /// Horizontal force.
    pub fx: f64,
    /// Vertical force.
    pub fz: f64,
    /// Depth below the load at which the rays are evaluated (≥ 0).
    pub depth: f64,
    /// A poured wedge: OSL rays refract at the centreline (theory only; pictures mirror slopes).
    pub poured: bool,
    /// The load is in a wedge (theory asks so; a picture asks for the rays of the open medium,
    /// `false`, and draws the row force's end itself).
    pub in_wedge: bool,
    /// The load is given as weight (else pushed through the contacts).
    pub via_weight: bool,
    /// Horizontal bond reaches per layer of the lattice (right half's own space).
    pub bond_dx: [f64; 3],
}

/// One predicted ray of a point-load response.
#[derive(Clone, Debug, PartialEq)]
pub struct PointRay {
    /// Horizontal position relative to the load, at the depth asked.
    pub x_offset: f64,
    /// Slope `dx/dz` (drift per layer for the q-model's peak).
    pub slope: f64,
    /// Vertical force carried (negative: tensile).
    pub fz: f64,
    /// Horizontal force carried.
    pub fx: f64,
    /// Standard deviation of the ray's force distribution in x (0 for a sharp ray).
    pub width: f64,
    /// What the ray is, for a picture; `{slope}` stands for the (mirrored) slope as drawn.
    pub label: String,
}

/// The horizontal row force of a point load (Trollope).
#[derive(Clone, Debug, PartialEq)]
pub struct RowRay {
    /// Horizontal force sent along the loaded row toward −x.
    pub force: f64,
    /// What a picture appends to the row ray's name; None: the picture draws no row ray.
    pub label: Option<String>,
}

/// A rule's point-load response: its rays and row force.
#[derive(Clone, Debug, PartialEq)]
pub struct PointRays {
    /// The rays, in the rule's order (callers sort them as they need).
    pub rays: Vec<PointRay>,
    /// The row force, for rules that have one.
    pub row: Option<RowRay>,
}

/// Why a rule has no point-load response for a query.
#[derive(Debug, Error)]
pub enum PointRayError {
    /// The continuum model rejects the load or the parameters.
    #[error("continuum model: {0}")]
    Continuum(#[from] ContinuumError),
    /// The rule's parameters are invalid.
    #[error(transparent)]
    Rule(#[from] RuleError),
    /// The rule has no continuum response for this kind of scene.
    #[error("no continuum prediction for {0}")]
    NoModel(&'static str),
}

/// The rays of an OSL medium at `q` (point_response, or its poured variant in a poured wedge
/// when `refract` is set), labelled `labels` (for `λ+`, `λ−`), widths `widths`.
pub fn osl_rays(
    model: &OslModel,
    q: &RayQuery,
    refract: bool,
    labels: [&str; 2],
    widths: &dyn Fn(f64) -> f64,
) -> Result<Vec<PointRay>, ContinuumError> {
    let label = |slope: f64| {
        if slope >= 0.0 {
            labels[0]
        } else {
            labels[1]
        }
    };
    let rays: Vec<crate::continuum::Ray> = if refract && q.poured {
        crate::continuum::point_response_poured(model, q.x0, q.fx, q.fz, q.depth)?
    } else {
        crate::continuum::point_response(model, q.fx, q.fz, q.depth)?.to_vec()
    };
    Ok(rays
        .iter()
        .map(|r| PointRay {
            x_offset: r.x_offset,
            slope: r.slope,
            fz: r.fz,
            fx: r.fx,
            width: widths(r.slope),
            label: format!("{}: dx/dz = {{slope}}", label(r.slope)),
        })
        .collect())
}

/// A wedge solution that is not an OSL model (Trollope's three characteristics).
pub trait WedgeModel {
    /// Stress at `(x, z)` of a wedge of surface slope `chi` loaded by its weight `rho_g`.
    fn stress(&self, chi: f64, rho_g: f64, x: f64, z: f64) -> Result<Stress, ContinuumError>;
    /// The stress on the cut at depth `height`, at each `x` of `xs`.
    fn base_profile(
        &self,
        chi: f64,
        rho_g: f64,
        height: f64,
        xs: &[f64],
    ) -> Result<Vec<Stress>, ContinuumError>;
    /// Name of the independent closed form of σzz ([`WedgeModel::closed_szz`]).
    fn closed_form(&self) -> &'static str;
    /// The closed form of σzz at `x`, depth `h`.
    fn closed_szz(&self, chi: f64, rho_g: f64, x: f64, h: f64) -> Result<f64, ContinuumError>;
    /// How a picture names the closed form.
    fn picture_name(&self) -> &'static str;
    /// σxx / σzz in a uniform periodic slab.
    fn slab_eta(&self) -> f64;
}

/// A rule's continuum limit.
pub enum Continuum {
    /// An OSL model: `σxx = η σzz + μ [sign x] σxz`, wedges solved along its characteristics.
    Osl(OslModel),
    /// Another wedge solution.
    Wedge(Box<dyn WedgeModel>),
    /// No wedge solution.
    NoWedge {
        /// Why there is no stress field (theory notes).
        field: &'static str,
        /// Why there is no stress profile.
        profile: &'static str,
    },
}

/// A mean-field law of a single grain's load relative to the mean: its name and density.
pub type LoadDensity = (String, Box<dyn Fn(f64) -> f64>);

/// One parameter in the catalogue (`forcelattice rules`).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    /// Key in the scenario's `rule` object.
    pub key: &'static str,
    /// Meaning and unit.
    pub meaning: &'static str,
    /// Allowed values.
    pub range: String,
}

/// One rule of the catalogue.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleInfo {
    /// `rule.kind` in a scenario file.
    pub kind: &'static str,
    /// What the rule does to a grain.
    pub summary: &'static str,
    /// Its parameters.
    pub params: Vec<ParamInfo>,
    /// Its continuum limit and characteristic rays.
    pub continuum: &'static str,
    /// Where it can run, and other restrictions.
    pub notes: &'static str,
    /// A complete `rule` object.
    pub example: &'static str,
}

/// How the catalogue describes a parameter that may be random.
pub const NUMBER_OR_LAW: &str = "a number or a law (noise, see below)";

/// Catalogue entry of an angle parameter.
pub fn angle_param(key: &'static str, meaning: &'static str) -> ParamInfo {
    ParamInfo {
        key,
        meaning,
        range: format!("{ANGLE_RANGE} degrees; {NUMBER_OR_LAW}"),
    }
}

/// What every rule provides. A rule is its scenario spec struct (the `rule` object of a
/// scenario file, parameters as numbers or laws); [`super::RuleSpec`] wraps one of them per kind
/// and forwards to this trait.
///
/// Methods that need plain numbers (the nominal rule: each parameter's value or the mean of its
/// law) return a [`RuleError`] when a law is invalid; for the rule of a
/// [`crate::scenario::Valid`] scenario they cannot fail.
pub trait Rule {
    /// `rule.kind` as spelt in scenario files.
    const KIND: &'static str;

    /// The numeric parameters: (key, value, valid range).
    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)>;

    /// True if some parameter is drawn per grain.
    fn is_noisy(&self) -> bool {
        self.params().iter().any(|(_, p, _)| !p.is_fixed())
    }

    /// True if the rule is its own mirror image (in law, for noisy rules).
    fn is_mirror_symmetric(&self) -> bool;

    /// True if a half slab between walls is the mirror image of the other half (rules with a
    /// row force that runs one way override this).
    fn slab_mirror_symmetric(&self) -> bool {
        self.is_mirror_symmetric()
    }

    /// Check the parameters (ranges, conditioning, and anything the rule demands of the loads).
    /// The default checks [`Rule::params`] against their ranges, then the conditioning.
    fn validate_params(&self, _scene: &Scene) -> Result<(), RuleError> {
        check_params(&self.params())?;
        self.check_conditioning().map(|_| ())
    }

    /// Check what the rule demands of the scene once the general checks passed (noise, lattice).
    fn validate_scene(&self, _scene: &Scene) -> Result<(), RuleError> {
        Ok(())
    }

    /// Check what the rule demands of the lattice (called after the lattice's own checks, before
    /// the bond reach is compared with a wedge's surface slope).
    fn validate_lattice(&self, _scene: &Scene) -> Result<(), RuleError> {
        Ok(())
    }

    /// Condition number of the rule's decomposition, at the worst value its parameters can take.
    fn condition_number(&self) -> f64;

    /// [`Rule::condition_number`] if at most [`crate::limits::CONDITION_MAX`], else the error
    /// that says which parameters to change.
    fn check_conditioning(&self) -> Result<f64, RuleError>;

    /// The lattice shape of the nominal rule (right part's own space).
    fn shape(&self) -> Result<LatticeShape, RuleError>;

    /// Largest horizontal distance a bond travels per layer.
    fn max_bond_reach(&self) -> Result<f64, RuleError>;

    /// Lower neighbours per grain (2 or 3).
    fn bonds(&self) -> usize;

    /// A scalar rule (vertical forces only; a point load's response is one diffusing peak).
    fn is_scalar(&self) -> bool {
        false
    }

    /// Trollope's share `k` if the rule passes a horizontal force along its rows.
    fn row_force_k(&self) -> Option<&Param> {
        None
    }

    /// Build the deterministic kernels of the nominal rule (right part, left part; the left part
    /// of a sieved wedge mirrors the rule) and hand them to `v`.
    fn with_kernel<V: KernelVisitor>(&self, sieved: bool, v: V) -> Result<V::Output, RuleError>;

    /// The prepared samplers of a noisy rule (made once per run, see [`Rule::noisy_plan`]).
    type NoisyPlan: Clone + std::fmt::Debug;

    /// Prepare the noisy kernels (an error for a rule that has none, or for invalid laws).
    fn noisy_plan(&self, sieved: bool) -> Result<Self::NoisyPlan, RuleError>;

    /// Build the noisy kernels of one realisation from `plan` and hand them to `v`.
    fn with_noisy_kernel<V: KernelVisitor>(plan: &Self::NoisyPlan, v: V) -> V::Output;

    /// The continuum limit of the nominal rule (see [`Continuum`]).
    fn continuum(&self) -> Result<Continuum, RuleError>;

    /// The OSL continuum model of the nominal rule, if it has one.
    fn osl_model(&self) -> Result<Option<OslModel>, RuleError> {
        Ok(match self.continuum()? {
            Continuum::Osl(m) => Some(m),
            _ => None,
        })
    }

    /// The rays of a point load (see [`RayQuery`]); ONE function for theory and pictures.
    fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError>;

    /// Rule-specific continuum facts for result.json `theory` (`(key, value)`), if any.
    fn theory(
        &self,
        _bond_dx: &[f64; 3],
    ) -> Result<Option<(&'static str, serde_json::Value)>, RuleError> {
        Ok(None)
    }

    /// The exact ensemble-mean recursion (see [`MeanResponse`]).
    fn mean_response(&self, sieved: bool) -> Result<MeanResponse, RuleError>;

    /// The mean-field law of a single grain's load relative to the mean, if the rule has one:
    /// its name (result.json) and density.
    fn load_density(&self) -> Option<LoadDensity> {
        None
    }

    /// Its entry in the catalogue.
    fn catalogue() -> RuleInfo;
}
