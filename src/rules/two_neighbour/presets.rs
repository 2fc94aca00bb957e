//! Presets from the material: two-neighbour rules named by a repose angle φ instead of bond
//! angles. Each preset stands for one explicit rule ([`FpaSpec::explicit`], [`BccSpec::explicit`])
//! and forwards every [`Rule`] method to it, so a run of the preset gives the same bits as a run
//! of the explicit rule (`tests/presets.rs`).
//!
//! - `{"kind": "fpa", "repose_deg": φ}`: FPA at repose (η = 1, μ = −2 tan φ), the asymmetric rule
//!   with the outward bond at θR = 45° − φ/2 and the inward bond at θL = 45° + φ/2, mirrored in
//!   the left half of a poured wedge. A pile poured from a point: a sieved wedge is refused.
//! - `{"kind": "bcc", "repose_deg": φ}`: the symmetric rule whose sieved wedge at surface angle φ
//!   is exactly at incipient (Mohr–Coulomb) failure in its outer sectors:
//!   c0² = tan²θ = cos²φ / (1 + sin²φ) (derivation in docs/rules.md, "Presets").
//!
//! `lattice.surface_slope = "repose"` takes χ = cot φ of the preset ([`cot_deg`]).

use super::{AsymmetricSpec, SymmetricSpec, TwoPlan};
use crate::continuum::OslModel;
use crate::noise::{Param, ValidRange};
use crate::rules::rule::{
    check_params, invalid, Continuum, KernelVisitor, MeanResponse, ParamInfo, PointRayError,
    PointRays, RayQuery, Rule, RuleError, RuleInfo, Scene, SceneKind,
};
use crate::rules::LatticeShape;
use serde::{Deserialize, Serialize};

/// Valid range of a repose angle, degrees from the horizontal.
pub const REPOSE_RANGE: ValidRange = ValidRange::open(0.0, 90.0);

/// FPA at repose φ: the asymmetric rule θL = 45° + φ/2 (inward), θR = 45° − φ/2 (outward).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FpaSpec {
    /// Repose angle φ, degrees from the horizontal (a number).
    pub repose_deg: Param,
}

/// The symmetric rule at incipient failure at repose φ: tan²θ = cos²φ / (1 + sin²φ).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BccSpec {
    /// Repose angle φ, degrees from the horizontal (a number).
    pub repose_deg: Param,
}

/// cot φ for φ in degrees: the surface slope χ of a wedge whose free surface lies at φ.
pub fn cot_deg(phi_deg: f64) -> f64 {
    1.0 / phi_deg.to_radians().tan()
}

/// The bond angle (degrees) of the symmetric rule at incipient failure at repose `phi_deg`:
/// `atan(cos φ / √(1 + sin²φ))`.
pub fn bcc_theta_deg(phi_deg: f64) -> f64 {
    let p = phi_deg.to_radians();
    (p.cos() / (1.0 + p.sin() * p.sin()).sqrt())
        .atan()
        .to_degrees()
}

/// The repose angle of a preset: a fixed number (laws are refused: the preset's two bond angles
/// are tied to one φ, which the explicit rules' independent laws cannot express).
fn repose(p: &Param) -> Result<f64, RuleError> {
    match p {
        Param::Fixed(v) => Ok(*v),
        _ => Err(invalid(
            "rule.repose_deg",
            p,
            "a preset takes a fixed repose angle (a number); for random contact angles write the explicit rule (asymmetric, symmetric) with laws",
        )),
    }
}

/// Check a preset's repose angle: its range, and that it is a number.
fn check_repose(p: &Param) -> Result<f64, RuleError> {
    check_params(&[("repose_deg", p, REPOSE_RANGE)])?;
    repose(p)
}

/// Re-key a conditioning error of the explicit rule to the preset's one parameter.
fn rekey(e: RuleError, p: &Param) -> RuleError {
    invalid("rule.repose_deg", p, e.allowed)
}

fn repose_info() -> ParamInfo {
    ParamInfo {
        key: "repose_deg",
        meaning: "repose angle φ of the material, degrees from the horizontal",
        range: format!("{REPOSE_RANGE} degrees; a number"),
    }
}

impl FpaSpec {
    /// The repose angle φ (degrees); an error for a law.
    pub fn repose(&self) -> Result<f64, RuleError> {
        repose(&self.repose_deg)
    }

    /// The explicit rule this preset stands for: `asymmetric` with
    /// `theta_left_deg = 45 + φ/2`, `theta_right_deg = 45 − φ/2`.
    pub fn explicit(&self) -> Result<AsymmetricSpec, RuleError> {
        let phi = self.repose()?;
        Ok(AsymmetricSpec {
            theta_left_deg: Param::Fixed(45.0 + 0.5 * phi),
            theta_right_deg: Param::Fixed(45.0 - 0.5 * phi),
        })
    }
}

impl BccSpec {
    /// The repose angle φ (degrees); an error for a law.
    pub fn repose(&self) -> Result<f64, RuleError> {
        repose(&self.repose_deg)
    }

    /// The explicit rule this preset stands for: `symmetric` with
    /// `theta_deg = atan(cos φ / √(1 + sin²φ))` ([`bcc_theta_deg`]).
    pub fn explicit(&self) -> Result<SymmetricSpec, RuleError> {
        Ok(SymmetricSpec {
            theta_deg: Param::Fixed(bcc_theta_deg(self.repose()?)),
        })
    }
}

/// The [`Rule`] methods a preset forwards unchanged to its explicit rule.
macro_rules! forward_to_explicit {
    () => {
        fn condition_number(&self) -> f64 {
            self.explicit()
                .map(|r| r.condition_number())
                .unwrap_or(f64::INFINITY)
        }

        fn check_conditioning(&self) -> Result<f64, RuleError> {
            self.explicit()?
                .check_conditioning()
                .map_err(|e| rekey(e, &self.repose_deg))
        }

        fn validate_lattice(&self, scene: &Scene) -> Result<(), RuleError> {
            self.explicit()?.validate_lattice(scene)
        }

        fn shape(&self) -> Result<LatticeShape, RuleError> {
            self.explicit()?.shape()
        }

        fn max_bond_reach(&self) -> Result<f64, RuleError> {
            self.explicit()?.max_bond_reach()
        }

        fn bonds(&self) -> usize {
            2
        }

        fn with_kernel<V: KernelVisitor>(
            &self,
            sieved: bool,
            v: V,
        ) -> Result<V::Output, RuleError> {
            self.explicit()?.with_kernel(sieved, v)
        }

        fn noisy_plan(&self, sieved: bool) -> Result<TwoPlan, RuleError> {
            self.explicit()?.noisy_plan(sieved)
        }

        fn with_noisy_kernel<V: KernelVisitor>(plan: &TwoPlan, v: V) -> V::Output {
            super::with_two(plan, v)
        }

        fn continuum(&self) -> Result<Continuum, RuleError> {
            self.explicit()?.continuum()
        }

        fn osl_model(&self) -> Result<Option<OslModel>, RuleError> {
            self.explicit()?.osl_model()
        }

        fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError> {
            self.explicit().map_err(PointRayError::from)?.point_rays(q)
        }

        fn theory(
            &self,
            bond_dx: &[f64; 3],
        ) -> Result<Option<(&'static str, serde_json::Value)>, RuleError> {
            self.explicit()?.theory(bond_dx)
        }

        fn mean_response(&self, sieved: bool) -> Result<MeanResponse, RuleError> {
            self.explicit()?.mean_response(sieved)
        }
    };
}

impl Rule for FpaSpec {
    const KIND: &'static str = "fpa";
    type NoisyPlan = TwoPlan;

    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        vec![("repose_deg", &self.repose_deg, REPOSE_RANGE)]
    }

    fn is_mirror_symmetric(&self) -> bool {
        false
    }

    fn validate_params(&self, scene: &Scene) -> Result<(), RuleError> {
        check_repose(&self.repose_deg)?;
        self.check_conditioning().map(|_| ())?;
        self.explicit()?.validate_params(scene)
    }

    fn validate_scene(&self, scene: &Scene) -> Result<(), RuleError> {
        if scene.kind == SceneKind::SievedWedge {
            return Err(invalid(
                "lattice.construction",
                "\"sieved\"",
                "the fpa preset is FPA at repose, the rule of a pile poured from a point: use construction = \"poured\" (or the explicit asymmetric rule for a sieved pile)",
            ));
        }
        self.explicit()?.validate_scene(scene)
    }

    forward_to_explicit!();

    fn catalogue() -> RuleInfo {
        RuleInfo {
            kind: Self::KIND,
            summary: "preset: FPA at repose φ, the asymmetric rule with the inward bond at θL = 45° + φ/2 and the outward bond at θR = 45° − φ/2 (poured wedges)",
            params: vec![repose_info()],
            continuum: "OSL with η = 1, μ = −2 tan φ (fixed principal axes); with surface_slope = \"repose\" (χ = cot φ) the outer sectors are at incipient failure",
            notes: "results are bit-identical to the explicit rule (result.json `resolved.rule`); wedges must be poured",
            example: r#"{"kind": "fpa", "repose_deg": 30}"#,
        }
    }
}

impl Rule for BccSpec {
    const KIND: &'static str = "bcc";
    type NoisyPlan = TwoPlan;

    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        vec![("repose_deg", &self.repose_deg, REPOSE_RANGE)]
    }

    fn is_mirror_symmetric(&self) -> bool {
        true
    }

    fn validate_params(&self, scene: &Scene) -> Result<(), RuleError> {
        check_repose(&self.repose_deg)?;
        self.check_conditioning().map(|_| ())?;
        self.explicit()?.validate_params(scene)
    }

    fn validate_scene(&self, scene: &Scene) -> Result<(), RuleError> {
        self.explicit()?.validate_scene(scene)
    }

    forward_to_explicit!();

    fn catalogue() -> RuleInfo {
        RuleInfo {
            kind: Self::KIND,
            summary: "preset: the symmetric rule at incipient failure at repose φ, tan²θ = cos²φ/(1 + sin²φ)",
            params: vec![repose_info()],
            continuum: "OSL with η = c0² = cos²φ/(1 + sin²φ), μ = 0; a sieved wedge at surface_slope = \"repose\" (χ = cot φ) mobilises exactly φ in its outer sectors and less inside",
            notes: "results are bit-identical to the explicit rule (result.json `resolved.rule`); any lattice",
            example: r#"{"kind": "bcc", "repose_deg": 30}"#,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mobilised friction angle (degrees) of a 2D stress state (compression positive).
    fn mobilised(szz: f64, sxx: f64, sxz: f64) -> f64 {
        let r = (0.25 * (sxx - szz).powi(2) + sxz * sxz).sqrt();
        (r / (0.5 * (sxx + szz))).asin().to_degrees()
    }

    /// The outer sector of a sieved symmetric wedge (uniform stress ratios σxx/σzz = c0²,
    /// σxz/σzz = c0²/χ) mobilises exactly φ at the bcc preset's c0, and more at any other c0:
    /// the preset is the one symmetric rule whose wedge at slope φ can stand.
    #[test]
    fn bcc_outer_sector_is_at_incipient_failure_and_no_other_c0_is_below() {
        for phi in [5.0, 15.0, 30.0, 35.0, 40.0, 60.0, 80.0] {
            let chi = cot_deg(phi);
            let c0 = bcc_theta_deg(phi).to_radians().tan();
            let at = |c: f64| mobilised(1.0, c * c, c * c / chi);
            assert!((at(c0) - phi).abs() < 1e-6, "φ = {phi}: {}", at(c0));
            for f in [0.9, 0.99, 1.01, 1.1] {
                assert!(at(c0 * f) > phi, "φ = {phi}, c0 × {f}");
            }
        }
    }

    #[test]
    fn fpa_is_the_asymmetric_rule_at_45_plus_minus_half_phi() {
        let p = FpaSpec {
            repose_deg: Param::Fixed(33.0),
        };
        let e = p.explicit().unwrap();
        assert_eq!(e.theta_left_deg, Param::Fixed(61.5));
        assert_eq!(e.theta_right_deg, Param::Fixed(28.5));
        let m = p.osl_model().unwrap().unwrap();
        assert!((m.eta - 1.0).abs() < 1e-14);
        assert!((m.mu + 2.0 * 33f64.to_radians().tan()).abs() < 1e-14);
    }

    #[test]
    fn presets_refuse_laws_and_out_of_range_angles() {
        let scene = Scene {
            kind: SceneKind::PouredWedge,
            half: false,
            loads: vec![],
        };
        let law = Param::Uniform { lo: 20.0, hi: 30.0 };
        for p in [
            law,
            Param::Fixed(0.0),
            Param::Fixed(90.0),
            Param::Fixed(f64::NAN),
        ] {
            let f = FpaSpec { repose_deg: p };
            let e = f.validate_params(&scene).unwrap_err();
            assert_eq!(e.key, "rule.repose_deg", "{p}");
            let b = BccSpec { repose_deg: p };
            assert_eq!(
                b.validate_params(&scene).unwrap_err().key,
                "rule.repose_deg"
            );
        }
    }
}
