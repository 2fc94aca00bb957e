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
