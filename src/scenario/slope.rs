//! `lattice.surface_slope`: a number or `"repose"` (cot φ of the rule preset's repose angle),
//! how a wedge's lattice is written back, what the shorthands resolved to (result.json
//! `resolved`), and the check of the free surface against the lattice's bonds.

use super::{invalid, Construction, LatticeSpec, ScenarioError, Sides, Symmetry};
use crate::rules::RuleSpec;
use serde::{Deserialize, Serialize};

/// `lattice.surface_slope` as a scenario file spells it: a number or `"repose"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub(super) enum SlopeRepr {
    /// χ itself.
    Number(f64),
    /// `"repose"`.
    Word(ReposeWord),
}

/// The one word `lattice.surface_slope` accepts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum ReposeWord {
    /// cot φ of the repose angle.
    Repose,
}

impl Serialize for LatticeSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        #[serde(tag = "kind", rename_all = "snake_case")]
        enum Repr {
            Slab {
                width: usize,
                layers: usize,
                sides: Sides,
                symmetry: Symmetry,
                #[serde(flatten)]
                silo: super::SiloSpec,
            },
            Wedge {
                layers: usize,
                surface_slope: SlopeRepr,
                construction: Construction,
                symmetry: Symmetry,
                #[serde(skip_serializing_if = "is_linear")]
                centreline: super::Centreline,
            },
        }
        fn is_linear(c: &super::Centreline) -> bool {
            *c == super::Centreline::Linear
        }
        match *self {
            LatticeSpec::Slab {
                width,
                layers,
                sides,
                symmetry,
                silo,
            } => Repr::Slab {
                width,
                layers,
                sides,
                symmetry,
                silo,
            },
            LatticeSpec::Wedge {
                layers,
                surface_slope,
                construction,
                symmetry,
                slope_is_repose,
                centreline,
            } => Repr::Wedge {
                layers,
                surface_slope: if slope_is_repose {
                    SlopeRepr::Word(ReposeWord::Repose)
                } else {
                    SlopeRepr::Number(surface_slope)
                },
                construction,
                symmetry,
                centreline,
            },
        }
        .serialize(s)
    }
}

/// What a scenario's shorthands stand for: result.json `resolved` (the scenario itself is
/// recorded as given).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Resolved {
    /// The explicit rule a preset (`rule.kind` = `fpa`, `bcc`) stands for: a run of it gives
    /// the same bits.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rule: Option<RuleSpec>,
    /// The repose angle φ (degrees) of the preset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repose_deg: Option<f64>,
    /// χ = cot φ, where the file says `lattice.surface_slope = "repose"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface_slope: Option<f64>,
}

impl Resolved {
    /// One line for the run summary.
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        if let Some(r) = &self.rule {
            let json = serde_json::to_string(r).unwrap_or_default();
            match self.repose_deg {
                Some(phi) => parts.push(format!("preset at repose {phi}° = {json}")),
                None => parts.push(format!("preset = {json}")),
            }
        }
        if let Some(chi) = self.surface_slope {
            parts.push(format!("surface_slope \"repose\" = cot φ = {chi:.9}"));
        }
        format!("rule: {}\n", parts.join("; "))
    }
}

/// The free surface of a wedge against its lattice's bonds (docs/hard-cases.md, "Wedges: the
/// surface slope"). Every bond must end inside the pile. A bond that leaves a half through the
/// centreline lands in the partner half, whose grains take it (linear split), however far it
/// reaches; only a bond that leaves through a free surface is lost. In a half's own coordinates
/// (outward = +x) the outermost grain of layer n sits at x ≤ χn, so its outward bond stays inside
/// for every n exactly when `reach_out ≤ χ`.
///
/// - Poured: both halves run the rule in their own coordinates, so only the rule's outward reach
///   counts; inward bonds all cross the centreline eventually and are taken by the other half.
/// - Sieved: the left half runs the mirror image of the rule, whose outward bond is the rule's
///   inward one: both reaches count.
///
/// `χ = reach` is allowed: the outermost grains then lie on the surface, which is a bond line
/// (the outermost site of layer n is at `n · reach` exactly, bit for bit).
pub(super) fn check_surface_reach(
    rule: &RuleSpec,
    construction: Construction,
    chi: f64,
) -> Result<(), ScenarioError> {
    let shape = rule.shape()?;
    let dx = &shape.bond_dx[..rule.bonds().min(3)];
    let outward = dx.iter().fold(0.0f64, |m, &d| m.max(d));
    let inward = dx.iter().fold(0.0f64, |m, &d| m.max(-d));
    let (reach, why) = match construction {
        Construction::Poured => (
            outward,
            "the outward bond's horizontal reach per layer (the inward bonds cross the centreline into the other half, which takes them)",
        ),
        Construction::Sieved => (
            outward.max(inward),
            "the steepest bond's horizontal reach per layer (in a sieved wedge each bond is the outward bond of one half)",
        ),
    };
    if chi < reach {
        return Err(invalid(
            "lattice.surface_slope",
            chi,
            format!(
                "must be at least {why}, {reach:.6}, or forces would leave the pile through its free surface"
            ),
        ));
    }
    Ok(())
}
