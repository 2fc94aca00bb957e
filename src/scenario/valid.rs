//! [`Valid`]: a scenario that has passed validation, and the facts validation established.
//!
//! The only way to make one is [`Scenario::validate`] (or [`Valid::new`]), so code that takes a
//! `&Valid` never re-checks ranges and never meets a rule without nominal values.

use super::{Scenario, ScenarioError};
use crate::rules::LatticeShape;
use serde::{Serialize, Serializer};
use std::ops::Deref;

/// A validated scenario: every value is in its allowed range and the rule's nominal values
/// exist. Read it as a [`Scenario`] (`Deref`, [`Valid::as_scenario`]); it serialises as the plain
/// scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Valid {
    scenario: Scenario,
    shape: LatticeShape,
}

impl Valid {
    /// Validate `scenario` (the same as [`Scenario::validate`]).
    pub fn new(mut scenario: Scenario) -> Result<Valid, ScenarioError> {
        scenario.resolve_slope();
        super::strata::fit(&mut scenario);
        if scenario.strata.is_empty() {
            scenario.check()?;
        } else {
            // every stratum's stage scenario is checked whole (the top-level rule is only the
            // top stratum's)
            super::strata::check(&scenario)?;
        }
        // `check` validated the rule's parameters, so its nominal values exist; an error here
        // would still be reported, never turned into a NaN shape.
        let shape = scenario.rule.shape()?;
        let scenario = wrap_periodic_loads(scenario, shape)?;
        Ok(Valid { scenario, shape })
    }

    /// The scenario.
    pub fn as_scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The scenario, for editing (the result has to be validated again).
    pub fn into_scenario(self) -> Scenario {
        self.scenario
    }

    /// The lattice shape of the rule's nominal values (right part's own space).
    pub fn shape(&self) -> LatticeShape {
        self.shape
    }

    /// A copy of the scenario changed by `edit`, validated again.
    ///
    /// ```
    /// # use forcelattice::scenario::Scenario;
    /// let sc = Scenario::from_json_str(
    ///     r#"{"lattice": {"kind": "slab", "width": 8, "layers": 4}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#,
    /// )?
    /// .validate()?;
    /// let reseeded = sc.edited(|s| s.seed = 7)?;
    /// assert_eq!(reseeded.seed, 7);
    /// assert!(sc.edited(|s| s.samples = 0).is_err());
    /// # Ok::<(), forcelattice::scenario::ScenarioError>(())
    /// ```
    pub fn edited(&self, edit: impl FnOnce(&mut Scenario)) -> Result<Valid, ScenarioError> {
        let mut s = self.scenario.clone();
        edit(&mut s);
        Valid::new(s)
    }

    /// The same scenario also recording the profiles at `layers`, in order. Only layers above
    /// the base (`1 .. lattice.layers`) not already recorded are added; the base is always
    /// recorded. Adding a profile in range keeps the scenario valid: no other check reads
    /// `output.profiles`.
    pub fn with_profiles(&self, layers: impl IntoIterator<Item = usize>) -> Valid {
        let mut v = self.clone();
        let n = v.scenario.lattice.layers();
        for l in layers {
            if (1..n).contains(&l) && !v.scenario.output.profiles.contains(&l) {
                v.scenario.output.profiles.push(l);
            }
        }
        v
    }
}

impl Deref for Valid {
    type Target = Scenario;
    fn deref(&self) -> &Scenario {
        &self.scenario
    }
}

impl AsRef<Scenario> for Valid {
    fn as_ref(&self) -> &Scenario {
        &self.scenario
    }
}

impl Serialize for Valid {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.scenario.serialize(s)
    }
}

/// On a periodic slab a point load's `x` is taken modulo the period `width × spacing` into the
/// slab `[−L/2, L/2)` (a ring has no outside), so the engine, the theory and the pictures all see
/// the grain it lands on; an `x` already inside is left as given. An `x` so large that its rounding
/// exceeds 1 % of the grain spacing names no grain: refused. (Walls and wedges refuse a load
/// outside the lattice when it is placed.)
fn wrap_periodic_loads(
    mut scenario: Scenario,
    shape: LatticeShape,
) -> Result<Scenario, ScenarioError> {
    let super::LatticeSpec::Slab {
        width,
        sides: super::Sides::Periodic,
        ..
    } = scenario.lattice
    else {
        return Ok(scenario);
    };
    let l = width as f64 * shape.spacing;
    for (i, p) in scenario.load.point_loads.iter_mut().enumerate() {
        if p.x.abs() * f64::EPSILON > 0.01 * shape.spacing || p.x.is_nan() {
            return Err(ScenarioError::Invalid {
                key: format!("load.point_loads[{i}].x"),
                value: p.x.to_string(),
                allowed: format!(
                    "on a periodic slab x is taken modulo the period {l}, but this x is too \
                     large to name one grain (its rounding exceeds the grain spacing {}); give x \
                     within the slab [{}, {})",
                    shape.spacing,
                    -0.5 * l,
                    0.5 * l
                ),
            });
        }
        if !(-0.5 * l..0.5 * l).contains(&p.x) && l.is_finite() && l > 0.0 {
            let x = (p.x + 0.5 * l).rem_euclid(l) - 0.5 * l;
            // rounding may land on the excluded end L/2: that is the ring's −L/2 (so validating
            // the wrapped scenario again leaves it unchanged)
            p.x = if x >= 0.5 * l { -0.5 * l } else { x };
        }
    }
    Ok(scenario)
}
