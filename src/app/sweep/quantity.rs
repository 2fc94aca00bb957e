//! `--quantity PATH`: the numbers of result.json a sweep records, by dotted path.
//!
//! A path names a number of a grid point's result.json, e.g. `comparison.base.sigma_zz.l1_rel`,
//! `timing.seconds`, `base_summary.dip` or `scenario.rule.theta_deg`. Before any point runs, each
//! path is checked:
//! - `scenario.PATH` and `resolved.PATH` against the first grid point's normalised scenario and
//!   its resolved shorthands (exactly what its result.json will hold there);
//! - every other path against [`CATALOGUE`], the numbers result.json can hold (`tests/sweep_quantity.rs`
//!   checks it against the result of every shipped scenario).
//!
//! A path that is not there, or names an object, a list or a text, is refused with the nearest
//! valid paths. Parts of result.json that only some runs write (`comparison` needs a continuum
//! prediction, `walls` a walled slab, `ensemble` a noisy rule) are checked on the first point's
//! result: a path its result.json lacks stops the sweep after that one point, with the paths it
//! does hold. At a later point, a missing number is recorded as empty (CSV) or `null` (JSON).

use crate::units::Kind;
use serde_json::Value;

/// What a recorded quantity measures: a kind of [`crate::units`], a rate, or a scenario value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QKind {
    /// A kind of result.json's `units` block.
    Unit(Kind),
    /// Per second (`timing.updates_per_second`).
    Rate,
    /// A scenario value: in the unit the scenario gives it in (docs/scenario-format.md).
    Scenario,
    /// Not a number (a text column of sweep.csv).
    Text,
}

impl QKind {
    /// The key of the sweep's `units` block.
    pub fn name(self) -> &'static str {
        match self {
            QKind::Unit(k) => k.name(),
            QKind::Rate => "rate",
            QKind::Scenario => "scenario",
            QKind::Text => "text",
        }
    }

    /// The unit, for axis titles (`None` for pure numbers and text).
    pub fn unit(self) -> Option<&'static str> {
        match self {
            QKind::Unit(Kind::Dimensionless | Kind::Count | Kind::Index) => None,
            QKind::Unit(k) => Some(k.unit()),
            QKind::Rate => Some("1/second"),
            QKind::Scenario | QKind::Text => None,
        }
    }
}

use Kind::*;

/// The numbers result.json can hold outside `scenario` and `resolved`, with their kinds. Lists
/// (`base.sigma_zz`, `profiles`, ...) are not numbers: [`crate::base_summary`] holds the base's
/// scalars.
pub const CATALOGUE: &[(&str, Kind)] = &[
    ("lattice.column_spacing", Length),
    ("lattice.layer_spacing", Length),
    ("lattice.layers", Count),
    ("lattice.grains", Count),
    ("total_load.fx", Force),
    ("total_load.fz", Force),
    ("base.layer", Index),
    ("base.z", Length),
    ("base_summary.centre_x", Length),
    ("base_summary.centre_sigma_zz", Stress),
    ("base_summary.max_sigma_zz", Stress),
    ("base_summary.max_x", Length),
    ("base_summary.dip", Dimensionless),
    ("base_summary.centre_mean_sigma_zz", Stress),
    ("base_summary.dip_mean", Dimensionless),
    ("walls.left.fx", Force),
    ("walls.left.fz", Force),
    ("walls.right.fx", Force),
    ("walls.right.fz", Force),
    ("row_balance.max_mismatch", Force),
    ("row_balance.unbalanced_rows", Count),
    ("row_balance.first_layer", Index),
    ("conservation.base.fx", Force),
    ("conservation.base.fz", Force),
    ("conservation.residual.fx", Force),
    ("conservation.residual.fz", Force),
    ("conservation.relative", Dimensionless),
    ("walls.wall_friction_tan", Dimensionless),
    ("arrays.values", Count),
    ("arrays.inline_max_values", Count),
    ("arrays.csv_max_rows", Count),
    ("theory.janssen.width", Length),
    ("theory.janssen.fill_level", Length),
    ("theory.janssen.rho_g", BodyForce),
    ("theory.janssen.mu", Dimensionless),
    ("theory.janssen.mu_w", Dimensionless),
    ("theory.janssen.wall_friction_deg", Angle),
    ("theory.janssen.k", Dimensionless),
    ("theory.janssen.length", Length),
    ("theory.janssen.saturation", Stress),
    ("theory.janssen.round_trip_depth", Length),
    ("theory.janssen.deep.mean", Stress),
    ("theory.janssen.deep.centre", Stress),
    ("theory.janssen.deep.edge", Stress),
    ("theory.janssen.deep.sigma_xx", Stress),
    ("comparison.janssen.tolerance", Dimensionless),
    ("comparison.janssen.k_measured", Dimensionless),
    ("comparison.janssen.decay_length", Length),
    ("comparison.janssen.saturation_diff", Dimensionless),
    ("comparison.janssen.max_janssen_diff", Dimensionless),
    ("comparison.janssen.max_hyperbolic_diff", Dimensionless),
    ("comparison.janssen.centre", Stress),
    ("comparison.janssen.edge", Stress),
    ("comparison.janssen.deep_centre", Stress),
    ("comparison.janssen.deep_edge", Stress),
    ("comparison.janssen.deep_mean_diff", Dimensionless),
    ("diagnostics.condition_number", Dimensionless),
    ("diagnostics.contacts", Count),
    ("diagnostics.tensile_contacts", Count),
    ("diagnostics.tension_rtol", Dimensionless),
    ("diagnostics.min_force", Force),
    ("diagnostics.first_tensile.force", Force),
    ("diagnostics.first_tensile.layer", Index),
    ("diagnostics.first_tensile.x", Length),
    ("timing.seconds", Time),
    ("timing.grain_updates", Count),
    ("timing.threads", Count),
    ("samples", Count),
    ("seed", Index),
    ("ensemble.start", Index),
    ("ensemble.end", Index),
    ("ensemble.samples_requested", Count),
    ("ensemble.max_conservation_residual", Dimensionless),
    ("force_histogram.layer", Index),
    ("force_histogram.negative", Count),
    ("force_histogram.overflow", Count),
    ("force_histogram.total", Count),
    ("mean_response.min_mean_sigma_zz", Stress),
    ("field.bin_columns", Count),
    ("field.bin_layers", Count),
    ("field.bin_width", Length),
    ("coulomb.bins", Count),
    ("coulomb.counted_bins", Count),
    ("coulomb.fraction_above", Dimensionless),
    ("coulomb.friction_deg", Angle),
    ("coulomb.max_mobilised_deg", Angle),
    ("coulomb.min_fill", Dimensionless),
    ("coulomb.tolerance_deg", Angle),
    ("coulomb.x", Length),
    ("coulomb.z", Length),
    ("theory.column_spacing", Length),
    ("theory.height", Length),
    ("theory.rho_g", BodyForce),
    ("theory.base_profile.closed_form_max_abs_diff", Stress),
    ("theory.base_profile.depth", Length),
    ("theory.osl.eta", Dimensionless),
    ("theory.osl.mu", Dimensionless),
    ("theory.point_response.fx", Force),
    ("theory.point_response.fz", Force),
    ("theory.point_response.layer", Index),
    ("theory.point_response.x_grain", Length),
    ("theory.point_response.x_requested", Length),
    ("theory.mean_response.growth_per_layer", Dimensionless),
    ("theory.mean_response.tolerance", Dimensionless),
    (
        "theory.mean_response.wavenumber_times_spacing",
        Dimensionless,
    ),
    ("theory.q_model.drift_per_layer", Dimensionless),
    ("theory.q_model.variance_per_layer", Length),
    ("theory.three_neighbour.a", Dimensionless),
    ("theory.three_neighbour.c0", Dimensionless),
    ("theory.three_neighbour.ray_speed", Dimensionless),
    ("theory.three_neighbour.ray_speed_columns", Dimensionless),
    ("theory.three_neighbour.variance_rate", Length),
    (
        "theory.three_neighbour.variance_rate_columns2",
        Dimensionless,
    ),
    ("theory.trollope.inward_share", Dimensionless),
    ("theory.trollope.k", Dimensionless),
    ("theory.trollope.outward_share", Dimensionless),
    ("theory.trollope.row_share", Dimensionless),
    ("theory.trollope.tan_theta", Dimensionless),
    ("comparison.base.layer", Index),
    ("comparison.base.centre.x", Length),
    ("comparison.base.centre.lattice", Stress),
    ("comparison.base.centre.theory", Stress),
    ("comparison.base.sigma_zz.l1_rel", Dimensionless),
    ("comparison.base.sigma_zz.l1_rel_binned", Dimensionless),
    ("comparison.base.sigma_zz.max_rel", Dimensionless),
    ("comparison.base.sigma_zz.rms_rel", Dimensionless),
    ("comparison.base.sigma_zz.max_at_x", Length),
    ("comparison.base.sigma_zz.scale", Stress),
    ("comparison.base.sigma_xz.l1_rel", Dimensionless),
    ("comparison.base.sigma_xz.l1_rel_binned", Dimensionless),
    ("comparison.base.sigma_xz.max_rel", Dimensionless),
    ("comparison.base.sigma_xz.rms_rel", Dimensionless),
    ("comparison.base.sigma_xz.max_at_x", Length),
    ("comparison.base.sigma_xz.scale", Stress),
    ("comparison.centreline.half_width", Length),
    ("comparison.centreline.site_max_rel", Dimensionless),
    ("comparison.field.bins", Count),
    ("comparison.field.sigma_zz.l1_rel", Dimensionless),
    ("comparison.field.sigma_zz.max_rel", Dimensionless),
    ("comparison.field.sigma_xx.l1_rel", Dimensionless),
    ("comparison.field.sigma_xx.max_rel", Dimensionless),
    ("comparison.field.sigma_xz.l1_rel", Dimensionless),
    ("comparison.field.sigma_xz.max_rel", Dimensionless),
    ("comparison.osl_fit.bins_used", Count),
    ("comparison.osl_fit.bins_excluded", Count),
    ("comparison.osl_fit.eta", Dimensionless),
    ("comparison.osl_fit.mu", Dimensionless),
    ("comparison.osl_fit.eta_predicted", Dimensionless),
    ("comparison.osl_fit.mu_predicted", Dimensionless),
    ("comparison.osl_fit.residual_rel", Dimensionless),
    ("comparison.rays.max_abs_dx", Length),
    ("comparison.rays.max_abs_fz_rel", Dimensionless),
    ("comparison.rays.rates.from_layer", Index),
    ("comparison.rays.rates.to_layer", Index),
];

/// The catalogue's one rate.
pub const RATES: [&str; 1] = ["timing.updates_per_second"];

/// Human names of common quantities (plot titles and axes); others are named by their path.
const NAMES: [(&str, &str); 21] = [
    (
        "comparison.centreline.site_max_rel",
        "largest relative deviation of a single base site near x = 0 from the continuum",
    ),
    (
        "base_summary.dip",
        "pressure dip under the apex, 1 − σzz(centre site)/max σzz",
    ),
    (
        "base_summary.dip_mean",
        "pressure dip under the apex, 1 − mean σzz(centre)/max σzz",
    ),
    (
        "base_summary.centre_mean_sigma_zz",
        "base σzz averaged over the centre",
    ),
    ("base_summary.centre_sigma_zz", "base σzz at the centre"),
    ("base_summary.max_sigma_zz", "largest base σzz"),
    ("base_summary.max_x", "position of the largest base σzz"),
    (
        "base_summary.centre_x",
        "x of the base site nearest the centre",
    ),
    ("timing.seconds", "wall time"),
    ("timing.grain_updates", "grain updates"),
    ("timing.updates_per_second", "grain updates per second"),
    ("conservation.relative", "relative conservation residual"),
    (
        "coulomb.max_mobilised_deg",
        "largest mobilised friction angle",
    ),
    (
        "coulomb.fraction_above",
        "fraction of bins above the friction angle",
    ),
    ("comparison.osl_fit.eta", "fitted OSL η"),
    ("comparison.osl_fit.mu", "fitted OSL μ"),
    (
        "comparison.base.centre.lattice",
        "lattice σzz at the centre",
    ),
    ("diagnostics.tensile_contacts", "tensile contacts"),
    ("diagnostics.condition_number", "condition number"),
    ("lattice.grains", "grains"),
    (
        "mean_response.min_mean_sigma_zz",
        "most tensile mean base σzz",
    ),
];

/// One quantity a sweep records.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// The dotted path into result.json.
    pub path: String,
    /// Its sweep.csv column: the path with `.` (and anything not `[a-z0-9_]`) as `_`.
    pub column: String,
    /// What it measures.
    pub kind: QKind,
    /// Its human name (plot axes).
    pub name: String,
}

/// A `--quantity` path that is refused (see the module documentation).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--quantity {path}: {why}{}", nearby_text(.nearby))]
pub struct QuantityError {
    /// The path as given.
    pub path: String,
    /// What is wrong with it.
    pub why: String,
    /// Valid paths near it.
    pub nearby: Vec<String>,
}

fn nearby_text(nearby: &[String]) -> String {
    if nearby.is_empty() {
        String::new()
    } else {
        format!("; valid paths near it: {}", nearby.join(", "))
    }
}

/// A path as a plain CSV header: lower case, `.` and anything not `[a-z0-9_]` as `_`.
pub fn plain_column(path: &str) -> String {
    path.chars()
        .map(|c| {
            let c = c.to_ascii_lowercase();
            if c.is_ascii_lowercase() || c.is_ascii_digit() {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// σzz, σxz, σxx for `sigma_zz`, ... in a path shown to a person.
fn greek(path: &str) -> String {
    path.replace("sigma_zz", "σzz")
        .replace("sigma_xz", "σxz")
        .replace("sigma_xx", "σxx")
}

/// The human name of a quantity path.
pub fn human_name(path: &str) -> String {
    if let Some((_, n)) = NAMES.iter().find(|(p, _)| *p == path) {
        return n.to_string();
    }
    if let Some(rest) = path.strip_prefix("comparison.base.") {
        if let Some((field, stat)) = rest.split_once('.') {
            let what = match stat {
                "l1_rel" => Some("relative L1 error"),
                "l1_rel_binned" => Some("relative L1 error (100 bins)"),
                "max_rel" => Some("largest relative deviation"),
                "rms_rel" => Some("RMS relative deviation"),
                _ => None,
            };
            if let Some(w) = what {
                return format!("{w} of base {} against the continuum", greek(field));
            }
        }
    }
    greek(path)
}

/// The kind of a `scenario.PATH` value.
fn scenario_kind(path: &str) -> QKind {
    let known: [(&str, Kind); 5] = [
        ("scenario.lattice.layers", Count),
        ("scenario.lattice.column_spacing", Length),
        ("scenario.samples", Count),
        ("scenario.seed", Index),
        ("scenario.load.grain_weight", Force),
    ];
    match known.iter().find(|(p, _)| *p == path) {
        Some((_, k)) => QKind::Unit(*k),
        None if path.ends_with("_deg") => QKind::Unit(Angle),
        None => QKind::Scenario,
    }
}

/// Every numeric leaf of `v` under `prefix` (lists left out), as dotted paths.
pub fn numeric_leaves(v: &Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                numeric_leaves(x, &p, out);
            }
        }
        Value::Number(_) => out.push(prefix.to_string()),
        _ => {}
    }
}

/// The value at a dotted path of `v`.
pub fn lookup<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |v, key| v.get(key))
}

/// Levenshtein distance of two strings (by characters).
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// Up to eight of `valid` nearest `path`: those under the longest prefix of `path` that any
/// valid path shares, then by edit distance.
pub fn nearest(path: &str, valid: &[String]) -> Vec<String> {
    let segs: Vec<&str> = path.split('.').collect();
    let shared = |v: &str| v.split('.').zip(&segs).take_while(|(a, b)| a == *b).count();
    let last = segs.last().copied().unwrap_or("");
    let holds_last = |v: &str| {
        let l = v.rsplit('.').next().unwrap_or(v);
        !last.is_empty() && (l.contains(last) || last.contains(l))
    };
    let mut ranked: Vec<(usize, bool, usize, &String)> = valid
        .iter()
        .map(|v| (usize::MAX - shared(v), !holds_last(v), distance(path, v), v))
        .collect();
    ranked.sort();
    ranked
        .into_iter()
        .take(8)
        .map(|(_, _, _, v)| v.clone())
        .collect()
}

/// The paths a sweep of `scenario` (a grid point's normalised scenario) and `resolved` can
/// record before it runs: the catalogue's, and the numbers of the two.
pub fn known_paths(scenario: &Value, resolved: &Value) -> Vec<String> {
    let mut out: Vec<String> = CATALOGUE.iter().map(|(p, _)| p.to_string()).collect();
    out.extend(RATES.iter().map(|p| p.to_string()));
    numeric_leaves(scenario, "scenario", &mut out);
    numeric_leaves(resolved, "resolved", &mut out);
    out
}

/// Check `path` before any point runs (see the module documentation): `scenario` and
/// `resolved` as the first grid point's result.json will hold them.
pub fn check(path: &str, scenario: &Value, resolved: &Value) -> Result<Quantity, QuantityError> {
    let known = known_paths(scenario, resolved);
    let refuse = |why: String, nearby: Vec<String>| QuantityError {
        path: path.to_string(),
        why,
        nearby,
    };
    let quantity = |kind| Quantity {
        path: path.to_string(),
        column: plain_column(path),
        kind,
        name: human_name(path),
    };
    if known.iter().any(|k| k == path) {
        let kind = if let Some((_, k)) = CATALOGUE.iter().find(|(p, _)| *p == path) {
            QKind::Unit(*k)
        } else if RATES.contains(&path) {
            QKind::Rate
        } else if path.starts_with("scenario.") {
            scenario_kind(path)
        } else {
            QKind::Scenario
        };
        return Ok(quantity(kind));
    }
    // an object: list its numbers
    let under: Vec<String> = known
        .iter()
        .filter(|k| k.starts_with(&format!("{path}.")))
        .cloned()
        .collect();
    if !under.is_empty() {
        return Err(refuse(
            "is a group of values, not a number".into(),
            under.into_iter().take(8).collect(),
        ));
    }
    let doc = serde_json::json!({"scenario": scenario, "resolved": resolved});
    if let Some(v) = lookup(&doc, path) {
        let what = match v {
            Value::Array(_) => "is a list, not a number",
            Value::String(_) => "is a text, not a number",
            Value::Bool(_) => "is true or false, not a number",
            _ => "is not a number",
        };
        return Err(refuse(what.into(), nearest(path, &known)));
    }
    if crate::units::QUANTITIES.iter().any(|(p, _)| *p == path) {
        return Err(refuse(
            "is a list (one value per site or bin), not a number; base_summary holds the base \
             profile's centre value, maximum and dip"
                .into(),
            nearest(path, &known),
        ));
    }
    Err(refuse(
        "result.json holds no number at this path".into(),
        nearest(path, &known),
    ))
}

/// The number at `q`'s path in a point's result document, as written there (`None`: not there,
/// or not a finite number).
pub fn number_in(doc: &Value, q: &Quantity) -> Option<serde_json::Number> {
    match lookup(doc, &q.path)? {
        Value::Number(n) if n.as_f64().is_some_and(f64::is_finite) => Some(n.clone()),
        _ => None,
    }
}

/// The refusal of a path the first point's result does not hold, with the numbers it does.
pub fn missing_at_first_point(q: &Quantity, doc: &Value, point: &str) -> QuantityError {
    let mut held = Vec::new();
    numeric_leaves(doc, "", &mut held);
    held.retain(|p| !p.starts_with("units."));
    QuantityError {
        path: q.path.clone(),
        why: format!(
            "the result of the first grid point ({point}) holds no number there (that part of \
             result.json is written only by some runs: see docs/results-format.md)"
        ),
        nearby: nearest(&q.path, &held),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn paths_are_checked_against_the_catalogue_and_the_scenario() {
        let sc = json!({"name": "w", "lattice": {"layers": 10, "kind": "wedge"}, "rule": {"theta_deg": 30.0}});
        let r = Value::Null;
        let q = check("comparison.base.sigma_zz.l1_rel", &sc, &r).unwrap();
        assert_eq!(q.column, "comparison_base_sigma_zz_l1_rel");
        assert_eq!(q.kind, QKind::Unit(Dimensionless));
        assert!(
            q.name.contains("L1") && !q.name.contains("l1_rel"),
            "{}",
            q.name
        );
        assert_eq!(
            check("scenario.rule.theta_deg", &sc, &r).unwrap().kind,
            QKind::Unit(Angle)
        );
        assert_eq!(
            check("timing.updates_per_second", &sc, &r).unwrap().kind,
            QKind::Rate
        );
        let e = check("comparison.base.sigma_zz.l1", &sc, &r).unwrap_err();
        assert!(e.nearby[0].starts_with("comparison.base.sigma_zz."), "{e}");
        assert!(
            e.to_string()
                .contains("--quantity comparison.base.sigma_zz.l1:"),
            "{e}"
        );
        let e = check("comparison.base", &sc, &r).unwrap_err();
        assert!(e.why.contains("group"), "{e}");
        assert!(e.nearby.iter().all(|p| p.starts_with("comparison.base.")));
        let e = check("scenario.name", &sc, &r).unwrap_err();
        assert!(e.why.contains("text"), "{e}");
        let e = check("base.sigma_zz", &sc, &r).unwrap_err();
        assert!(
            e.why.contains("list") && e.why.contains("base_summary"),
            "{e}"
        );
        let e = check("timing.secs", &sc, &r).unwrap_err();
        assert_eq!(e.nearby[0], "timing.seconds", "{e}");
    }

    #[test]
    fn columns_are_plain_and_distances_count_edits() {
        assert_eq!(plain_column("comparison.base.l1"), "comparison_base_l1");
        assert_eq!(plain_column("Rule.theta-deg"), "rule_theta_deg");
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(distance("", "ab"), 2);
        for (p, _) in CATALOGUE {
            assert!(plain_column(p)
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_'));
        }
    }
}
