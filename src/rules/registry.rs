//! THE one place that names every rule: [`RuleSpec`] (a scenario's `rule` object, tagged by
//! `kind`), the list of kinds, and the dispatch from a [`RuleSpec`] to its rule's [`Rule`] impl.
//!
//! Adding a rule = one line in the `registry!` invocation below (see docs/adding-a-rule.md).

use super::rule::{
    Continuum, KernelVisitor, LoadDensity, MeanResponse, PointRayError, PointRays, RayQuery, Rule,
    RuleError, RuleInfo, Scene,
};
use super::LatticeShape;
use crate::continuum::OslModel;
use crate::noise::{Param, ValidRange};
use serde::{Deserialize, Serialize};
use serde_json::Value;

macro_rules! registry {
    ($d:tt; $($(#[$doc:meta])* $variant:ident($spec:ty),)*) => {
        /// The force-transfer rule of a scenario, spelt as in the seed paper's appendix: one
        /// variant per rule, wrapping that rule's own spec struct (JSON: `{"kind": ..., params}`).
        #[derive(Clone, Debug, Serialize, PartialEq)]
        #[serde(tag = "kind", rename_all = "snake_case")]
        pub enum RuleSpec {
            $($(#[$doc])* $variant($spec),)*
        }

        /// The prepared noisy kernels of a scenario's rule, made once per run
        /// ([`RuleSpec::noisy_plan`]) and turned into kernels per realisation
        /// ([`NoisyPlan::with_kernel`]).
        #[derive(Clone, Debug)]
        pub enum NoisyPlan {
            $($(#[$doc])* $variant(<$spec as Rule>::NoisyPlan),)*
        }

        /// Every rule kind, as spelt in scenario files, in catalogue order.
        pub const KINDS: &[&str] = &[$(<$spec as Rule>::KIND),*];

        /// The catalogue entry of every rule, in [`KINDS`] order.
        pub fn catalogue() -> Vec<RuleInfo> {
            vec![$(<$spec as Rule>::catalogue()),*]
        }

        impl NoisyPlan {
            /// Build the noisy kernels of one realisation and hand them to `v`.
            pub fn with_kernel<V: KernelVisitor>(&self, v: V) -> V::Output {
                match self {
                    $(NoisyPlan::$variant(p) => <$spec as Rule>::with_noisy_kernel(p, v),)*
                }
            }
        }

        impl RuleSpec {
            /// Prepare the noisy kernels (once per run; the left part of a `sieved` wedge
            /// mirrors the rule).
            pub fn noisy_plan(&self, sieved: bool) -> Result<NoisyPlan, RuleError> {
                Ok(match self {
                    $(RuleSpec::$variant(r) => NoisyPlan::$variant(r.noisy_plan(sieved)?),)*
                })
            }
        }

        impl<'de> Deserialize<'de> for RuleSpec {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let (kind, rest) = split_kind(Value::deserialize(d)?, "rule", KINDS)?;
                $(if kind == <$spec as Rule>::KIND {
                    return Ok(RuleSpec::$variant(variant(rest, "rule", &kind)?));
                })*
                Err(serde::de::Error::custom(format!(
                    "rule.kind = \"{kind}\": must be one of {KINDS:?}"
                )))
            }
        }

        /// Forward a [`Rule`] method to the rule a [`RuleSpec`] holds.
        macro_rules! each {
            ($d self_:expr, $d r:ident => $d e:expr) => {
                match $d self_ {
                    $(RuleSpec::$variant($d r) => $d e,)*
                }
            };
        }
    };
}

// The one list of rules: `Variant(path::to::Spec),`, in catalogue order. The variant's
// snake_case name must be the rule's `Rule::KIND` (a test checks it).
registry! { $;
    /// Symmetric two-neighbour rule (BCC): bonds at ±θ.
    Symmetric(super::two_neighbour::SymmetricSpec),
    /// Asymmetric two-neighbour rule: left bond at θL, right bond at θR.
    Asymmetric(super::two_neighbour::AsymmetricSpec),
    /// Three-neighbour rule: diagonals at ±θ and a vertical bond with f2 = α (f1 + f3).
    ThreeNeighbour(super::three_neighbour::ThreeNeighbourSpec),
    /// Trollope's rule.
    Trollope(super::trollope::TrollopeSpec),
    /// Rectified Trollope rule: the vector sum of every force on the grain is split by
    /// Trollope's shares (an OSL model, see `rules::TrollopeRectified`).
    TrollopeRectified(super::trollope::TrollopeRectifiedSpec),
    /// Scalar q-model.
    QModel(super::q_model::QModelSpec),
    /// Preset: FPA at repose φ (the asymmetric rule θL = 45° + φ/2, θR = 45° − φ/2, poured).
    Fpa(super::two_neighbour::FpaSpec),
    /// Preset: the symmetric rule at incipient failure at repose φ.
    Bcc(super::two_neighbour::BccSpec),
}

impl RuleSpec {
    /// The rule's kind as spelt in scenario files.
    pub fn kind(&self) -> &'static str {
        fn k<R: Rule>(_: &R) -> &'static str {
            R::KIND
        }
        each!(self, r => k(r))
    }

    /// The rule's numeric parameters: (key, value, valid range).
    pub fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        each!(self, r => r.params())
    }

    /// True if some parameter is drawn per grain.
    pub fn is_noisy(&self) -> bool {
        each!(self, r => r.is_noisy())
    }

    /// True if the rule is its own mirror image (in law, for noisy rules).
    pub fn is_mirror_symmetric(&self) -> bool {
        each!(self, r => r.is_mirror_symmetric())
    }

    /// See [`Rule::slab_mirror_symmetric`].
    pub fn slab_mirror_symmetric(&self) -> bool {
        each!(self, r => r.slab_mirror_symmetric())
    }

    /// See [`Rule::validate_params`].
    pub fn validate_params(&self, scene: &Scene) -> Result<(), RuleError> {
        each!(self, r => r.validate_params(scene))
    }

    /// See [`Rule::validate_scene`].
    pub fn validate_scene(&self, scene: &Scene) -> Result<(), RuleError> {
        each!(self, r => r.validate_scene(scene))
    }

    /// See [`Rule::validate_lattice`].
    pub fn validate_lattice(&self, scene: &Scene) -> Result<(), RuleError> {
        each!(self, r => r.validate_lattice(scene))
    }

    /// See [`Rule::condition_number`].
    pub fn condition_number(&self) -> f64 {
        each!(self, r => r.condition_number())
    }

    /// See [`Rule::check_conditioning`].
    pub fn check_conditioning(&self) -> Result<f64, RuleError> {
        each!(self, r => r.check_conditioning())
    }

    /// The lattice shape of the nominal rule (right part's own space).
    pub fn shape(&self) -> Result<LatticeShape, RuleError> {
        each!(self, r => r.shape())
    }

    /// Largest horizontal distance a bond travels per layer.
    pub fn max_bond_reach(&self) -> Result<f64, RuleError> {
        each!(self, r => r.max_bond_reach())
    }

    /// Lower neighbours per grain.
    pub fn bonds(&self) -> usize {
        each!(self, r => r.bonds())
    }

    /// A scalar rule (the q-model).
    pub fn is_scalar(&self) -> bool {
        each!(self, r => r.is_scalar())
    }

    /// Trollope's share `k` for the rules with a horizontal row force; None for every other rule.
    pub fn row_force_k(&self) -> Option<&Param> {
        each!(self, r => r.row_force_k())
    }

    /// The error text for row-force output asked of a rule without row forces.
    pub fn no_row_force_text() -> String {
        "row forces exist only for Trollope's rules (trollope, trollope_rectified)".to_string()
    }

    /// Build the deterministic kernels of the nominal rule (the left part of a `sieved` wedge
    /// mirrors it) and hand them to `v`: the engine's one call, monomorphised per kernel.
    ///
    /// The engine's rule match becomes:
    /// ```ignore
    /// struct Run<'a> { domain: &'a Domain, sc: &'a Scenario, isa: Isa }
    /// impl KernelVisitor for Run<'_> {
    ///     type Output = Result<Outcome, PropagationError>;
    ///     fn visit<K: Kernel>(self, k: [K; 2]) -> Self::Output {
    ///         Engine::new(self.domain, self.sc, k)?.on(self.isa).run(None)
    ///     }
    /// }
    /// sc.rule.with_kernel(sieved, Run { domain: &domain, sc, isa }).map_err(ScenarioError::from)?
    /// ```
    pub fn with_kernel<V: KernelVisitor>(
        &self,
        sieved: bool,
        v: V,
    ) -> Result<V::Output, RuleError> {
        each!(self, r => r.with_kernel(sieved, v))
    }

    /// The continuum limit of the nominal rule.
    pub fn continuum(&self) -> Result<Continuum, RuleError> {
        each!(self, r => r.continuum())
    }

    /// The OSL model of the nominal rule, if it has one.
    pub fn osl_model(&self) -> Result<Option<OslModel>, RuleError> {
        each!(self, r => r.osl_model())
    }

    /// The rays of a point load (theory and pictures).
    pub fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError> {
        each!(self, r => r.point_rays(q))
    }

    /// Rule-specific continuum facts for result.json `theory`.
    pub fn theory(&self, bond_dx: &[f64; 3]) -> Result<Option<(&'static str, Value)>, RuleError> {
        each!(self, r => r.theory(bond_dx))
    }

    /// The exact ensemble-mean recursion.
    pub fn mean_response(&self, sieved: bool) -> Result<MeanResponse, RuleError> {
        each!(self, r => r.mean_response(sieved))
    }

    /// The mean-field single-grain load law, if any: its name and density.
    pub fn load_density(&self) -> Option<LoadDensity> {
        each!(self, r => r.load_density())
    }

    /// A preset's repose angle φ (degrees; `lattice.surface_slope = "repose"` is cot φ), None for
    /// an explicit rule or a preset whose angle is not a number (validation refuses it).
    pub fn repose_deg(&self) -> Option<f64> {
        match self {
            RuleSpec::Fpa(p) => p.repose().ok(),
            RuleSpec::Bcc(p) => p.repose().ok(),
            _ => None,
        }
    }

    /// The explicit rule a preset stands for (a run of either gives the same bits); None for an
    /// explicit rule.
    pub fn explicit(&self) -> Result<Option<RuleSpec>, RuleError> {
        Ok(match self {
            RuleSpec::Fpa(p) => Some(RuleSpec::Asymmetric(p.explicit()?)),
            RuleSpec::Bcc(p) => Some(RuleSpec::Symmetric(p.explicit()?)),
            _ => None,
        })
    }

    /// The fixed q-model fractions, leftmost first (None for other rules or random q).
    pub fn q_fractions(&self) -> Option<Vec<f64>> {
        match self {
            RuleSpec::QModel(q) => q.fixed_fractions(),
            _ => None,
        }
    }

    /// The mean q-model fractions (the fixed ones for a deterministic q).
    pub fn q_mean_fractions(&self) -> Option<Vec<f64>> {
        match self {
            RuleSpec::QModel(q) => q.mean_fractions().ok(),
            _ => None,
        }
    }
}

/// Split a tagged object into its `kind` and the remaining fields.
pub(crate) fn split_kind<E: serde::de::Error>(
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
pub(crate) fn variant<T: serde::de::DeserializeOwned, E: serde::de::Error>(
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kind of the registry round-trips through JSON (its catalogue example) and appears
    /// in the catalogue, and the serde tag of each variant is the rule's own kind name.
    #[test]
    fn every_kind_round_trips_and_is_catalogued() {
        let cat = catalogue();
        assert_eq!(cat.len(), KINDS.len());
        for (kind, info) in KINDS.iter().zip(&cat) {
            assert_eq!(info.kind, *kind);
            let spec: RuleSpec = serde_json::from_str(info.example).unwrap();
            assert_eq!(spec.kind(), *kind);
            let v = serde_json::to_value(&spec).unwrap();
            assert_eq!(v["kind"], Value::String(kind.to_string()));
            let back: RuleSpec = serde_json::from_value(v).unwrap();
            assert_eq!(back, spec);
        }
        let text = crate::catalog::rules_text();
        for kind in KINDS {
            assert!(text.contains(&format!("\n{kind}\n")), "{kind} listed");
        }
    }

    #[test]
    fn unknown_kind_names_every_kind() {
        let e = serde_json::from_str::<RuleSpec>(r#"{"kind": "nope"}"#).unwrap_err();
        for kind in KINDS {
            assert!(e.to_string().contains(kind));
        }
    }
}
