//! The silo keys of a walled slab (`lattice.kind = "slab"`, `sides = "walls"`):
//! `wall_friction_deg` (frictional walls, Janssen), `construction` (`"sieved"` or `"poured"`
//! from a point on the centreline) and `heap` (a cap of given surface slope above the flat fill
//! level), and their validation. Physics: docs/silos.md.

use super::{check_surface_reach, invalid, Construction, ScenarioError};
use crate::rules::RuleSpec;
use serde::{Deserialize, Serialize};

/// The heap on top of a silo fill: a cap whose free surface gains `surface_slope` (χ, half-width
/// per layer) from an apex on the centreline until it meets the walls; below, the fill is flat.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeapSpec {
    /// χ = cot of the heap's surface angle.
    pub surface_slope: f64,
}

/// The silo keys of a slab; all absent (the default) is the slab as it always was.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Default)]
pub struct SiloSpec {
    /// Friction angle of the side walls in degrees (0: smooth). Absent: rigid walls that take
    /// whatever force crosses them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_friction_deg: Option<f64>,
    /// How the silo was filled: sieved (the rule everywhere) or poured from a point on the
    /// centreline (the rule in the right half, its mirror image in the left). Absent: sieved.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub construction: Option<Construction>,
    /// A heap on top of the fill.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heap: Option<HeapSpec>,
}

impl SiloSpec {
    /// True when no silo key is given.
    pub fn is_plain(&self) -> bool {
        *self == SiloSpec::default()
    }

    /// The construction (sieved when absent).
    pub fn construction(&self) -> Construction {
        self.construction.unwrap_or_default()
    }

    /// `tan φw` of frictional walls (None: rigid walls).
    pub fn wall_tan(&self) -> Option<f64> {
        self.wall_friction_deg.map(|d| d.to_radians().tan())
    }

    /// Layers of the heap's cap on a slab `width` grains wide (`spacing` apart): the depth at
    /// which the heap's surface meets the walls, `W/(2χ)` rounded up.
    pub fn cap_layers(&self, width: usize, spacing: f64) -> usize {
        match self.heap {
            Some(h) => (0.5 * width as f64 * spacing / h.surface_slope).ceil() as usize,
            None => 0,
        }
    }

    /// Check the silo keys of a slab of `width` grains and `layers` layers with walls
    /// (`walls`) or periodic sides, for `rule`.
    pub(super) fn check(
        &self,
        rule: &RuleSpec,
        walls: bool,
        width: usize,
        layers: usize,
    ) -> Result<(), ScenarioError> {
        if self.is_plain() {
            return Ok(());
        }
        if !walls {
            let key = if self.wall_friction_deg.is_some() {
                "lattice.wall_friction_deg"
            } else if self.construction.is_some() {
                "lattice.construction"
            } else {
                "lattice.heap"
            };
            return Err(invalid(
                key,
                "(given)",
                "applies to a silo: a slab with sides = \"walls\"",
            ));
        }
        let shape = rule.shape()?;
        let dx = &shape.bond_dx[..rule.bonds().min(3)];
        let dx_max = dx.iter().fold(f64::NEG_INFINITY, |m, &d| m.max(d));
        let dx_min = dx.iter().fold(f64::INFINITY, |m, &d| m.min(d));
        if let Some(phi) = self.wall_friction_deg {
            let key = "lattice.wall_friction_deg";
            if !(phi.is_finite() && (0.0..90.0).contains(&phi)) {
                return Err(invalid(
                    key,
                    phi,
                    "must be a wall friction angle in degrees, 0 ≤ wall_friction_deg < 90 (0: smooth walls)",
                ));
            }
            if rule.is_scalar() {
                return Err(invalid(
                    key,
                    phi,
                    "the q-model carries scalar (vertical) loads only: its wall takes the vertical share sent beyond it, with no normal force for friction to act on; use rigid walls (leave wall_friction_deg out) or a vector rule",
                ));
            }
            if rule.row_force_k().is_some() {
                return Err(invalid(
                    key,
                    phi,
                    "Trollope's rules push a horizontal row force into the left wall: at a wall friction angle it can be carried only with a pulling inward bond (docs/silos.md); use rigid walls or a rule without a row force",
                ));
            }
            if rule.is_noisy() {
                return Err(invalid(
                    key,
                    phi,
                    "the wall contact is resolved along the nominal bond directions, which a noisy rule does not keep: use a deterministic rule",
                ));
            }
            if width < 3 {
                return Err(invalid(
                    "lattice.width",
                    width,
                    "a silo with frictional walls needs at least 3 grains per layer (a wall grain's inward bond must land inside)",
                ));
            }
            if !(dx_min < 0.0 && dx_max > 0.0) {
                return Err(invalid(
                    key,
                    phi,
                    "needs a rule with bonds leaning both ways (its inward bond takes what the wall contact does not)",
                ));
            }
            // The wall contact leaves the inward bond a share (1 − tan φw Δx)/(1 − tan φw Δx_in)
            // of a crossing bond's vertical force: compressive only while tan φw Δx ≤ 1.
            let poured = self.construction() == Construction::Poured;
            let reach = if poured { dx_max } else { dx_max.max(-dx_min) };
            let t = phi.to_radians().tan();
            if t * reach > 1.0 + 1e-12 {
                let limit = (1.0 / reach).atan().to_degrees();
                return Err(invalid(
                    key,
                    phi,
                    format!(
                        "must be at most {limit:.4} deg (90 deg minus the angle of the bond that meets the wall): a steeper wall friction takes more than the bond's vertical force and pulls on the grain's inward bond"
                    ),
                ));
            }
        }
        if let Some(h) = self.heap {
            let chi = h.surface_slope;
            if !(chi.is_finite() && chi > 0.0) {
                return Err(invalid(
                    "lattice.heap.surface_slope",
                    chi,
                    "must be a positive number (half-width gained per layer)",
                ));
            }
            if rule.row_force_k().is_some() {
                return Err(invalid(
                    "lattice.heap",
                    "(given)",
                    "Trollope's row force starts at a free surface or the right wall; a heap's rows end on free surfaces at both ends in a sieved fill: not supported",
                ));
            }
            check_surface_reach(rule, self.construction(), chi)
                .map_err(|e| rename(e, "lattice.heap.surface_slope"))?;
            let cap = self.cap_layers(width, shape.spacing);
            if cap >= layers {
                return Err(invalid(
                    "lattice.heap.surface_slope",
                    chi,
                    format!(
                        "the heap's cap needs {cap} layers to reach the walls (W/(2χ)), but lattice.layers = {layers}: make the silo deeper or the heap flatter"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// An error of [`check_surface_reach`] under another key.
fn rename(e: ScenarioError, key: &str) -> ScenarioError {
    match e {
        ScenarioError::Invalid { value, allowed, .. } => ScenarioError::Invalid {
            key: key.to_string(),
            value,
            allowed,
        },
        other => other,
    }
}
