//! The theory of a stratified pile or silo (`lattice.strata`): what can be predicted stratum by
//! stratum, and a note on what cannot.
//!
//! Each stratum's rule has its own continuum closure (the OSL model's η and μ, mirrored at the
//! centreline where the stratum was poured): the coarse-grained field inside a stratum is
//! measured against it (`comparison::strata`). The base profile of the whole is not predicted:
//! the OSL solutions of this crate are for one closure from the free surface down (a wedge's
//! similarity solution, a silo's reflected characteristics), and a stratum boundary is a
//! refraction of the characteristics (new slopes λ±, new η) whose matching is not derived.

use super::Theory;
use crate::scenario::{strata, Construction, LatticeSpec, Valid};
use serde::Serialize;

/// One stratum's continuum closure, as theory predicts it.
#[derive(Clone, Debug, Serialize)]
pub struct StratumTheory {
    /// Index in `lattice.strata`.
    pub index: usize,
    /// Layers `[top, bottom)`.
    pub layers: [usize; 2],
    /// Rule kind.
    pub rule: &'static str,
    /// `sieved` or `poured`.
    pub construction: &'static str,
    /// The OSL closure's η (None: the rule has no OSL limit, e.g. the q-model).
    pub eta: Option<f64>,
    /// The OSL closure's μ (mirrored, μ sign(x), where poured).
    pub mu: Option<f64>,
    /// Characteristic slopes dx/dz (λ+, λ−) for x > 0.
    pub slopes: Option<[f64; 2]>,
    /// Grain spacing of the stratum's lattice.
    pub column_spacing: f64,
    /// Which grains of the stratum follow this closure: `whole` (a stratum without a core),
    /// `core` (|x| < w) or `mantle` (|x| ≥ w) of a stratum with a core.
    pub region: &'static str,
    /// A stratum with a core: the core's half-width w = `[w0, slope]`, w0 + slope · z (z in
    /// layers); None without a core.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_width: Option<[f64; 2]>,
}

/// What theory says about each stratum of `sc` (empty for one rule): one closure per stratum,
/// two for a stratum with a core (its mantle, then its core).
pub fn strata(sc: &Valid) -> Vec<StratumTheory> {
    let (Ok(stages), Ok(cores)) = (strata::stages(sc), strata::core_stages(sc)) else {
        return Vec::new();
    };
    let chi = match sc.lattice {
        LatticeSpec::Wedge { surface_slope, .. } => surface_slope,
        LatticeSpec::Slab { .. } => 0.0,
    };
    let ranges = strata::ranges(&sc.strata);
    let one = |index: usize, st: &Valid, layers: [usize; 2], c: Construction| {
        let osl = st.rule.osl_model().ok().flatten();
        StratumTheory {
            index,
            layers,
            rule: st.rule.kind(),
            construction: match c {
                Construction::Sieved => "sieved",
                Construction::Poured => "poured",
            },
            eta: osl.map(|m| m.eta),
            mu: osl.map(|m| m.mu),
            slopes: osl.map(|m| {
                let (a, b) = m.slopes();
                [a, b]
            }),
            column_spacing: st.shape().spacing,
            region: "whole",
            half_width: None,
        }
    };
    let mut out = Vec::new();
    for (index, (((st, &(t, b)), spec), core)) in stages
        .iter()
        .zip(&ranges)
        .zip(&sc.strata)
        .zip(&cores)
        .enumerate()
    {
        let mut s = one(index, st, [t, b], spec.construction());
        match (core, &spec.core) {
            (Some(cst), Some(c)) => {
                let w = Some([c.half_width, c.fraction * chi]);
                s.region = "mantle";
                s.half_width = w;
                out.push(s);
                let mut k = one(index, cst, [t, b], c.construction.unwrap_or_default());
                k.region = "core";
                k.half_width = w;
                out.push(k);
            }
            _ => out.push(s),
        }
    }
    out
}

/// The theory document of a stratified scenario: each stratum's closure under `strata`, no
/// base profile, and notes saying what is not predicted.
pub(super) fn predict(sc: &Valid, base_x: &[f64]) -> Theory {
    let list = strata(sc);
    let point_response = point_response(sc, base_x);
    let mut notes = vec![
        "strata: the base profile is not predicted (the continuum solutions here hold for one closure from the free surface down; the refraction of the characteristics at a stratum boundary is not derived); each stratum's closure is compared with the coarse-grained field inside it (result.json strata.strata[k])".to_string(),
    ];
    if !sc.load.point_loads.is_empty() {
        notes.push(
            "strata: a point load's rays are those of its stratum's rule down to the stratum's bottom (theory.point_response); below an interface they are not predicted".to_string(),
        );
    }
    if list.iter().any(|s| s.region == "core") {
        notes.push(
            "strata: a core (the plastic cone) keeps its rule's closure inside |x| < w and the mantle its own outside (theory.strata[k].region); the matching of the two along the core's slanted edge is not derived".to_string(),
        );
    }
    if list.iter().any(|s| s.eta.is_none()) {
        notes.push(
            "strata: a stratum without an OSL limit (q-model) has no closure to compare"
                .to_string(),
        );
    }
    let spacing = sc.shape().spacing;
    let mut rule_specific = std::collections::BTreeMap::new();
    rule_specific.insert(
        "strata",
        serde_json::to_value(&list).unwrap_or(serde_json::Value::Null),
    );
    Theory {
        rule: "strata",
        construction: None,
        column_spacing: spacing,
        rho_g: sc.load.grain_weight / spacing,
        height: sc.lattice.layers() as f64,
        osl: None,
        rule_specific,
        base_profile: None,
        radial_shape: None,
        point_response,
        mean_rays: None,
        mean_response: None,
        janssen: None,
        notes,
    }
}

/// A point response whose load lies in stratum k: the rays of stratum k's rule at the recorded
/// profiles down to the stratum's bottom (its stage scenario's prediction, cut there); the
/// walls' share is left out unless the stratum reaches the base.
fn point_response(sc: &Valid, base_x: &[f64]) -> Option<super::PointResponseTheory> {
    if !sc.load.is_point_response() {
        return None;
    }
    let layer = sc.load.point_loads.first()?.layer;
    let ranges = strata::ranges(&sc.strata);
    let k = ranges.iter().position(|&(t, b)| (t..b).contains(&layer))?;
    let (_, bottom) = ranges[k];
    let stage = strata::stages(sc).ok()?.into_iter().nth(k)?;
    let mut pr = super::predict(&stage, base_x).ok()?.point_response?;
    pr.depths.retain(|d| d.layer <= bottom);
    if bottom < sc.lattice.layers() {
        pr.walls = None;
    }
    Some(pr)
}
