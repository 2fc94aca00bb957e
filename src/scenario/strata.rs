//! Strata: `lattice.strata = [{"layers": n, "rule": {...}, "construction": "..."}, ...]`, top to
//! bottom, replaces the scenario's single `rule` (a pile or silo built in layers of different
//! texture). Each stratum is run as its own scene, the *stage* scenario [`stage`]: the whole
//! lattice with the stratum's rule and construction, whose grains above the stratum are not
//! stepped (the engine starts at the stratum's top layer with the forces the stratum above
//! delivered, moved onto this stratum's lattice by the interface transfer of
//! [`crate::lattice::strata`]). Physics and the interface interpolation: docs/strata.md.
//!
//! In the file the strata live under `lattice`; in memory they are [`super::Scenario::strata`],
//! and the scenario's `rule` is the top stratum's (the nominal rule of the pipeline: cost
//! estimate, conditioning). A stratified scenario has no top-level `rule`; it serialises as it
//! was written.

use super::{invalid, Construction, LatticeSpec, Scenario, ScenarioError, Sides, Symmetry, Valid};
use crate::rules::RuleSpec;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One stratum: `layers` layers of grains with their own rule and construction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StratumSpec {
    /// Number of grain layers of the stratum.
    pub layers: usize,
    /// The stratum's force-transfer rule.
    pub rule: RuleSpec,
    /// How the stratum was built: `"sieved"` (the rule everywhere) or `"poured"` (the rule in
    /// the right half, its mirror image in the left). Wedges and walled slabs; absent: sieved.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub construction: Option<Construction>,
    /// A core of another rule inside the stratum (the "plastic cone": a sieved, locally
    /// symmetric core under a poured mantle): the stratum's own rule applies outside it.
    /// Wedges only. docs/strata.md, "A core inside a stratum".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub core: Option<CoreSpec>,
}

/// The core of a stratum: the grains with |x| < w(n) = `half_width` + `fraction` · χ n (χ the
/// wedge's surface slope, so `fraction` is a share of the local pile half-width, and
/// `fraction = 1` is the whole pile) run `rule` with `construction`; the rest of the stratum (the
/// mantle) runs the stratum's own rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoreSpec {
    /// Half-width at the apex (layer 0), lattice units (the x of the grains); ≥ 0.
    #[serde(default)]
    pub half_width: f64,
    /// Growth of the half-width per layer, as a share of the pile's (χ per layer); ≥ 0.
    #[serde(default)]
    pub fraction: f64,
    /// The core's force-transfer rule.
    pub rule: RuleSpec,
    /// How the core was built (absent: sieved).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub construction: Option<Construction>,
}

impl CoreSpec {
    /// The core's half-width at layer `n` of a wedge of surface slope `chi`.
    pub fn half_width_at(&self, n: usize, chi: f64) -> f64 {
        self.half_width + self.fraction * chi * n as f64
    }
}

impl StratumSpec {
    /// The construction (sieved when absent).
    pub fn construction(&self) -> Construction {
        self.construction.unwrap_or_default()
    }
}

/// The layer range `[top, bottom)` of each stratum.
pub fn ranges(strata: &[StratumSpec]) -> Vec<(usize, usize)> {
    let mut top = 0usize;
    strata
        .iter()
        .map(|s| {
            let r = (top, top.saturating_add(s.layers));
            top = r.1;
            r
        })
        .collect()
}

/// Take `lattice.strata` out of a scenario's JSON value (before the strict parse, which does not
/// know the key): the strata, parsed. A stratified scenario without a top-level `rule` gets the
/// top stratum's (a stratified scenario with one is refused: the strata replace it).
pub(super) fn take(value: &mut Value) -> Result<Vec<StratumSpec>, String> {
    let Some(raw) = value
        .get_mut("lattice")
        .and_then(Value::as_object_mut)
        .and_then(|m| m.remove("strata"))
    else {
        return Ok(Vec::new());
    };
    let strata: Vec<StratumSpec> = serde_path_to_error::deserialize(raw).map_err(|e| {
        let path = e.path().to_string();
        format!("at `lattice.strata{}`: {}", dotted(&path), e.into_inner())
    })?;
    if strata.is_empty() {
        return Err("lattice.strata = []: give at least one stratum, or leave the key out".into());
    }
    let Some(map) = value.as_object_mut() else {
        return Err("a scenario is a JSON object".into());
    };
    if map.contains_key("rule") {
        return Err(
            "a scenario with lattice.strata has no top-level `rule`: each stratum gives its own (lattice.strata[k].rule)"
                .into(),
        );
    }
    let top = serde_json::to_value(&strata[0].rule).map_err(|e| e.to_string())?;
    map.insert("rule".into(), top);
    Ok(strata)
}

/// serde_path_to_error's path (`[0].rule.kind`, `.` for the root) as a suffix of `lattice.strata`.
fn dotted(path: &str) -> String {
    if path == "." || path.is_empty() {
        String::new()
    } else if path.starts_with('[') {
        path.to_string()
    } else {
        format!(".{path}")
    }
}

/// The scenario as written: `lattice.strata` back under the lattice, no top-level `rule`.
pub(super) fn write(sc: &Scenario, mut value: Value) -> Value {
    if sc.strata.is_empty() {
        return value;
    }
    if let Some(map) = value.as_object_mut() {
        map.remove("rule");
        let strata = serde_json::to_value(&sc.strata).unwrap_or(Value::Null);
        if let Some(l) = map.get_mut("lattice").and_then(Value::as_object_mut) {
            l.insert("strata".into(), strata);
        }
    }
    value
}

/// The stage scenario of stratum `k` of `sc` (unvalidated): the same lattice, load and outputs
/// with the stratum's rule and construction (the engine steps only the stratum's layers, with
/// the loads on them and the profiles `top < layer ≤ bottom`). A slab keeps its width
/// W = `width` × (top stratum's spacing): stratum k holds round(W / spacing_k) grains a layer
/// ([`check`] refuses a spacing that does not divide W).
pub fn stage(sc: &Scenario, k: usize) -> Option<Scenario> {
    let s = sc.strata.get(k)?;
    let mut st = sc.clone();
    st.strata = Vec::new();
    st.rule = s.rule.clone();
    match &mut st.lattice {
        LatticeSpec::Wedge { construction, .. } => *construction = s.construction(),
        LatticeSpec::Slab { silo, .. } => silo.construction = s.construction,
    }
    if let LatticeSpec::Slab { width, .. } = &mut st.lattice {
        // the walls (or the period) stay where the top stratum puts them: W = width × spacing
        if let (Ok(s0), Ok(sk)) = (sc.rule.shape(), s.rule.shape()) {
            let w = *width as f64 * s0.spacing;
            let n = (w / sk.spacing).round();
            if n.is_finite() && n >= 1.0 {
                *width = n as usize;
            }
        }
    }
    Some(st)
}

/// The stage scenario of the core of stratum `k` (None: no such stratum, or it has no core): the
/// same lattice with the core's rule and construction (a wedge; [`check`] refuses cores
/// elsewhere).
pub fn stage_core(sc: &Scenario, k: usize) -> Option<Scenario> {
    let core = sc.strata.get(k)?.core.as_ref()?;
    let mut st = sc.clone();
    st.strata = Vec::new();
    st.rule = core.rule.clone();
    if let LatticeSpec::Wedge { construction, .. } = &mut st.lattice {
        *construction = core.construction.unwrap_or_default();
    }
    Some(st)
}

/// The validated core stage scenarios of a valid stratified scenario, one per stratum (None
/// where a stratum has no core).
pub fn core_stages(sc: &Valid) -> Result<Vec<Option<Valid>>, ScenarioError> {
    (0..sc.strata.len())
        .map(|k| {
            stage_core(sc, k)
                .map(|st| Valid::new(st).map_err(|e| renamed_core(e, k)))
                .transpose()
        })
        .collect()
}

/// The validated stage scenarios of a valid stratified scenario (empty when it has no strata).
pub fn stages(sc: &Valid) -> Result<Vec<Valid>, ScenarioError> {
    (0..sc.strata.len())
        .map(|k| {
            let st = stage(sc, k).ok_or_else(|| invalid("lattice.strata", k, "no such stratum"))?;
            Valid::new(st).map_err(|e| renamed(e, k))
        })
        .collect()
}

/// An error of stratum `k`'s stage scenario under the stratum's keys.
fn renamed(e: ScenarioError, k: usize) -> ScenarioError {
    match e {
        ScenarioError::Invalid {
            key,
            value,
            allowed,
        } => {
            let key = if let Some(rest) = key.strip_prefix("rule") {
                format!("lattice.strata[{k}].rule{rest}")
            } else if key == "lattice.construction" {
                format!("lattice.strata[{k}].construction")
            } else {
                key
            };
            ScenarioError::Invalid {
                key,
                value,
                allowed: format!("{allowed} (in stratum {k})"),
            }
        }
        other => other,
    }
}

/// An error of stratum `k`'s core stage scenario under the core's keys.
fn renamed_core(e: ScenarioError, k: usize) -> ScenarioError {
    match e {
        ScenarioError::Invalid {
            key,
            value,
            allowed,
        } => {
            let key = if let Some(rest) = key.strip_prefix("rule") {
                format!("lattice.strata[{k}].core.rule{rest}")
            } else if key == "lattice.construction" {
                format!("lattice.strata[{k}].core.construction")
            } else {
                key
            };
            ScenarioError::Invalid {
                key,
                value,
                allowed: format!("{allowed} (in the core of stratum {k})"),
            }
        }
        other => other,
    }
}

/// Check the cores of the strata of `sc` (called by [`check`]): wedges only, a half-width that
/// is a finite non-negative number, loads and junctions the two-region run supports, and a core
/// stage scenario that is valid.
fn check_cores(sc: &Scenario) -> Result<(), ScenarioError> {
    for (k, s) in sc.strata.iter().enumerate() {
        let Some(core) = &s.core else {
            continue;
        };
        let key = format!("lattice.strata[{k}].core");
        let LatticeSpec::Wedge { centreline, .. } = &sc.lattice else {
            return Err(invalid(
                &key,
                "(given)",
                "a core (the plastic cone) applies to wedges only; a core inside a silo is not implemented (issue 17)",
            ));
        };
        if *centreline != super::Centreline::Linear {
            return Err(invalid(
                "lattice.centreline",
                "\"centre_grain\"",
                "a stratum with a core runs the linear centreline junction (the centre-grain junction inside a core is not implemented, issue 17)",
            ));
        }
        for (name, v) in [("half_width", core.half_width), ("fraction", core.fraction)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    &format!("{key}.{name}"),
                    v,
                    "a finite number ≥ 0 (the core is |x| < half_width + fraction · χ n)",
                ));
            }
        }
        if !sc.load.point_loads.is_empty() || sc.load.overload != 0.0 {
            return Err(invalid(
                "load",
                "(point loads or overload)",
                "a stratum with a core runs under the grains' own weight only (point loads and overload across a core are not implemented, issue 17)",
            ));
        }
        if sc.load.grain_weight <= 0.0 {
            return Err(invalid(
                "load.grain_weight",
                sc.load.grain_weight,
                "a stratum with a core needs grain_weight > 0 (weightless light-cone runs across a core are not implemented, issue 17)",
            ));
        }
        if core.rule.is_noisy() {
            return Err(invalid(
                &format!("{key}.rule"),
                core.rule.kind(),
                "a core takes a deterministic rule (an ensemble of stratified piles is not implemented)",
            ));
        }
        if core.rule.row_force_k().is_some() {
            return Err(invalid(
                &format!("{key}.rule"),
                core.rule.kind(),
                "Trollope's rules carry a horizontal row force from a free surface through each row: not supported in a core",
            ));
        }
        if core.rule.is_scalar() != s.rule.is_scalar() {
            return Err(invalid(
                &format!("{key}.rule"),
                core.rule.kind(),
                "the core and its mantle both carry vector forces or both vertical ones (a q-model region beside a vector rule would drop the horizontal forces crossing the core's edge)",
            ));
        }
        if let Some(st) = stage_core(sc, k) {
            st.check().map_err(|e| renamed_core(e, k))?;
        }
    }
    Ok(())
}

/// Cut the stack at `lattice.layers` (called by validation before [`check`]): strata below it
/// are left out and the last one kept is cut to fit, so `--set lattice.layers=N` runs the top
/// N layers of the stack. A stack shallower than the lattice is left for [`check`] to refuse.
pub(super) fn fit(sc: &mut Scenario) {
    if sc.strata.is_empty() {
        return;
    }
    let layers = sc.lattice.layers();
    let total: usize = sc
        .strata
        .iter()
        .fold(0usize, |a, s| a.saturating_add(s.layers));
    if total <= layers {
        return;
    }
    let mut top = 0usize;
    let mut kept = Vec::new();
    for s in &sc.strata {
        if top >= layers {
            break;
        }
        let mut s = s.clone();
        s.layers = s.layers.min(layers - top);
        top += s.layers;
        kept.push(s);
    }
    if !kept.is_empty() {
        sc.strata = kept;
    }
}

/// Check the strata of `sc` (called by validation): their layers add up to `lattice.layers`,
/// the scene can be stratified, and every stratum's stage scenario is valid.
pub(super) fn check(sc: &Scenario) -> Result<(), ScenarioError> {
    if sc.strata.is_empty() {
        return Ok(());
    }
    let layers = sc.lattice.layers();
    let sum: usize = sc
        .strata
        .iter()
        .fold(0usize, |a, s| a.saturating_add(s.layers));
    for (k, s) in sc.strata.iter().enumerate() {
        if s.layers == 0 {
            return Err(invalid(
                &format!("lattice.strata[{k}].layers"),
                0,
                "a stratum holds at least one layer",
            ));
        }
    }
    if sum != layers {
        return Err(invalid(
            "lattice.strata",
            format!("{} strata of {sum} layers in all", sc.strata.len()),
            format!("the strata's layers must cover lattice.layers = {layers} (a deeper stack is cut there)"),
        ));
    }
    if sc.lattice.symmetry() == Symmetry::Half {
        return Err(invalid(
            "lattice.symmetry",
            "\"half\"",
            "strata run on the full domain: use \"full\" (the interface transfer needs both halves)",
        ));
    }
    if let LatticeSpec::Slab { silo, .. } = &sc.lattice {
        if silo.construction.is_some() {
            return Err(invalid(
                "lattice.construction",
                "(given)",
                "with lattice.strata each stratum gives its construction (lattice.strata[k].construction)",
            ));
        }
    }
    for (k, pair) in sc.strata.windows(2).enumerate() {
        let vector_above =
            !pair[0].rule.is_scalar() || pair[0].core.as_ref().is_some_and(|c| !c.rule.is_scalar());
        if pair[1].rule.is_scalar() && vector_above {
            return Err(invalid(
                &format!("lattice.strata[{}].rule", k + 1),
                pair[1].rule.kind(),
                "the q-model carries vertical loads only: it cannot take the horizontal forces the vector rule of the stratum above delivers (they would be lost); put the q-model above the vector rule, or use a vector rule",
            ));
        }
    }
    for (k, s) in sc.strata.iter().enumerate() {
        let key = format!("lattice.strata[{k}].rule");
        if s.rule.is_noisy() {
            return Err(invalid(
                &key,
                s.rule.kind(),
                "strata take deterministic rules (an ensemble of stratified piles is not implemented)",
            ));
        }
        if s.rule.row_force_k().is_some() {
            return Err(invalid(
                &key,
                s.rule.kind(),
                "Trollope's rules carry a horizontal row force from a free surface or wall through each row: not supported in strata",
            ));
        }
        if s.construction.is_some() {
            if let LatticeSpec::Slab {
                sides: Sides::Periodic,
                ..
            } = sc.lattice
            {
                return Err(invalid(
                    &format!("lattice.strata[{k}].construction"),
                    "(given)",
                    "applies to wedges and walled slabs (a periodic slab has no centre to pour from)",
                ));
            }
        }
    }
    check_cores(sc)?;
    for k in 0..sc.strata.len() {
        if let Some(st) = stage(sc, k) {
            st.check().map_err(|e| renamed(e, k))?;
            if let (LatticeSpec::Slab { width: w0, .. }, LatticeSpec::Slab { width: wk, .. }) =
                (&sc.lattice, &st.lattice)
            {
                let (s0, sk) = (sc.rule.shape()?.spacing, st.rule.shape()?.spacing);
                let (a, b) = (*w0 as f64 * s0, *wk as f64 * sk);
                if (a - b).abs() > 1e-9 * a {
                    return Err(invalid(
                        &format!("lattice.strata[{k}].rule"),
                        st.rule.kind(),
                        format!(
                            "its grain spacing {sk:.6} does not divide the slab's width W = lattice.width × {s0:.6} (top stratum) = {a:.6}: the nearest, {wk} grains, span {b:.6}, so the walls (or the period) would move between strata; choose a width or angles whose spacings fit W"
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

impl Serialize for Scenario {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use super::{LoadSpec, MaterialSpec, OutputSpec, TensionMode};
        // every field, by name (a new field of the scenario is a compile error here)
        let Scenario {
            name,
            description,
            lattice,
            rule,
            load,
            output,
            seed,
            samples,
            tension,
            material,
            strata: _,
        } = self;
        #[derive(Serialize)]
        struct Repr<'a> {
            name: &'a String,
            description: &'a String,
            lattice: &'a LatticeSpec,
            rule: &'a RuleSpec,
            load: &'a LoadSpec,
            output: &'a OutputSpec,
            seed: u64,
            samples: u64,
            tension: TensionMode,
            #[serde(skip_serializing_if = "Option::is_none")]
            material: &'a Option<MaterialSpec>,
        }
        let repr = Repr {
            name,
            description,
            lattice,
            rule,
            load,
            output,
            seed: *seed,
            samples: *samples,
            tension: *tension,
            material,
        };
        if self.strata.is_empty() {
            return repr.serialize(s);
        }
        let value = serde_json::to_value(&repr).map_err(serde::ser::Error::custom)?;
        write(self, value).serialize(s)
    }
}
