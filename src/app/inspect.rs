//! `theory`, `validate` and `rules`: look at a scenario (or the rules) without running it.

use super::preflight;
use super::{load_scenario, AppError, ScenarioSource};
use crate::limits::{bytes, check_theory, CostEstimate, LimitsError};
use crate::scenario::Valid;
use crate::theory::{self, Theory};

/// The continuum predictions for a scenario, on the lattice's base sites: what
/// `forcelattice theory` prints as JSON.
pub fn theory(source: ScenarioSource<'_>) -> Result<Theory, AppError> {
    let sc = load_scenario(source)?;
    check_theory(&sc)?;
    let xs = theory::lattice_sites(&sc, sc.lattice.layers());
    Ok(theory::predict(&sc, &xs)?)
}

/// A scenario checked without running it.
#[derive(Debug)]
pub struct ValidateOutput {
    /// The valid scenario.
    pub scenario: Valid,
    /// Its estimated cost.
    pub estimate: CostEstimate,
    /// Why `run` would refuse it without `--force`, if it would.
    pub refusal: Option<LimitsError>,
    /// The report for a terminal.
    pub message: String,
}

/// `forcelattice validate`: parse and validate a scenario and make every check `run` makes
/// before it runs ([`preflight`]: the point loads, the field's size, the cost). A scenario `run`
/// refuses outright is an error here with the same message; one `run` refuses only without
/// `--force` is valid, with `run`'s refusal as a note.
pub fn validate(source: ScenarioSource<'_>) -> Result<ValidateOutput, AppError> {
    let sc = load_scenario(source)?;
    let name = match source {
        ScenarioSource::File { path, .. } => path.display().to_string(),
        ScenarioSource::Recorded { origin, .. } => origin.to_string(),
    };
    let pf = preflight(&sc)?;
    let e = pf.estimate;
    let mut message = format!(
        "{}: valid ({} layers, rule {}{}); estimated {:.3e} grains, {:.3e} grain updates (~{:.1} s), peak memory {}, output {}\n",
        name,
        sc.lattice.layers(),
        serde_json::to_string(&sc.rule)?,
        if sc.rule.is_noisy() {
            format!(", {} realisations", sc.samples)
        } else {
            String::new()
        },
        e.grains,
        e.grain_updates,
        e.seconds,
        bytes(e.memory_bytes),
        bytes(e.output_bytes)
    );
    let refusal = pf.refusal;
    if let Some(r) = &refusal {
        message += &format!("note: `run` would refuse it without --force: {r}\n");
    }
    Ok(ValidateOutput {
        scenario: sc,
        estimate: e,
        refusal,
        message,
    })
}

/// `forcelattice rules`: every rule, its parameters, valid ranges and continuum limit.
pub fn rules() -> String {
    crate::catalog::rules_text()
}

/// `v` to about six significant digits: fixed between 1e-4 and 1e6, else in exponent form.
fn num(v: f64) -> String {
    if v == 0.0 || (1e-4..1e6).contains(&v.abs()) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.into()
        }
    } else {
        format!("{v:.4e}")
    }
}

/// A JSON number, or a list of numbers, the way [`num`] writes them (other values as JSON).
fn value_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), num),
        serde_json::Value::Array(a) => {
            let items: Vec<String> = a.iter().map(value_text).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The numbers of a JSON object, `key = value`, comma-separated.
fn fields_text(v: &serde_json::Value) -> String {
    let Some(m) = v.as_object() else {
        return value_text(v);
    };
    let parts: Vec<String> = m
        .iter()
        .map(|(k, v)| format!("{k} = {}", value_text(v)))
        .collect();
    parts.join(", ")
}

/// `forcelattice theory` without `--json`: what the continuum predicts, in a few lines (the
/// rule, the OSL constants or the rule's own, the predicted base profile's peak, the rays of a
/// point response at its deepest layer, the mean response's stability, the notes).
pub fn theory_summary(t: &Theory) -> Result<String, AppError> {
    let v = serde_json::to_value(t)?;
    let mut s = format!(
        "theory: rule {}{}, height {} layers, column spacing {}, rho_g = {}\n",
        t.rule,
        t.construction
            .map_or(String::new(), |c| format!(" ({c} wedge)")),
        num(t.height),
        num(t.column_spacing),
        num(t.rho_g)
    );
    if let Some(o) = v.get("osl") {
        let hyperbolic = match o["hyperbolic"].as_bool() {
            Some(true) => "hyperbolic",
            Some(false) => "NOT hyperbolic",
            None => "",
        };
        s += &format!(
            "OSL: eta = {}, mu = {} ({}); {hyperbolic}, characteristic slopes dx/dz {} for x > 0\n",
            value_text(&o["eta"]),
            value_text(&o["mu"]),
            o["closure"].as_str().unwrap_or(""),
            value_text(&o["slopes_x_positive"])
        );
    }
    for (k, r) in &t.rule_specific {
        s += &format!("{k}: {}\n", fields_text(r));
    }
    if let Some(b) = &t.base_profile {
        let peak = b
            .sigma_zz
            .iter()
            .zip(&b.x)
            .fold(None::<(f64, f64)>, |m, (&z, &x)| match m {
                Some((mz, _)) if mz >= z => m,
                _ => Some((z, x)),
            });
        if let Some((z, x)) = peak {
            s += &format!(
                "base profile at depth {} ({}, {} sites): max sigma_zz = {} at x = {}\n",
                num(b.depth),
                b.method,
                b.x.len(),
                num(z),
                num(x)
            );
        }
    }
    if let Some(p) = v.get("point_response") {
        if let Some(d) = p["depths"].as_array().and_then(|d| d.last()) {
            let rays: Vec<String> = d["rays"]
                .as_array()
                .map(|r| {
                    r.iter()
                        .map(|r| {
                            format!(
                                "x = {} (fz {}, width {})",
                                value_text(&r["x"]),
                                value_text(&r["fz"]),
                                value_text(&r["width"])
                            )
                        })
                        .collect()
                })
                .unwrap_or_default();
            s += &format!(
                "point load (fx, fz) = ({}, {}) at x = {}: at layer {}, {} ray(s): {}\n",
                value_text(&p["fx"]),
                value_text(&p["fz"]),
                value_text(&p["x_grain"]),
                value_text(&d["layer"]),
                rays.len(),
                rays.join("; ")
            );
        }
    }
    if let Some(m) = &t.mean_rays {
        let rays: Vec<String> = m
            .iter()
            .map(|r| format!("speed {} diffusion {}", num(r.speed), num(r.diffusion)))
            .collect();
        s += &format!("mean rays: {}\n", rays.join("; "));
    }
    if let Some(m) = v.get("mean_response") {
        let stable = match m["stable"].as_bool() {
            Some(true) => "stable",
            Some(false) => "UNSTABLE: the mean response grows without bound",
            None => "stability unknown",
        };
        s += &format!(
            "mean response: growth per layer {} ({stable})\n",
            value_text(&m["growth_per_layer"])
        );
    }
    for n in &t.notes {
        s += &format!("note: {n}\n");
    }
    s += "(--json prints the full document: the predicted profiles and every depth's rays)\n";
    Ok(s)
}
