//! The catalogue of rules printed by `forcelattice rules`: every rule's parameters, their valid
//! ranges, and its continuum limit.

pub use crate::rules::rule::{ParamInfo, RuleInfo};

/// How a random parameter is written (any parameter marked "a number or a law").
pub const LAWS: &str = "a law is drawn independently for every grain: {\"uniform\": [a, b]}, {\"normal\": {\"mean\": m, \"std\": s}} (truncated to the valid range), {\"beta\": {\"a\": a, \"b\": b, \"lo\": lo, \"hi\": hi}}; a noisy scenario runs `samples` realisations from `seed`";

/// Every rule the simulator knows, in the registry's order.
pub fn rules() -> Vec<RuleInfo> {
    crate::rules::registry::catalogue()
}

/// The catalogue as plain text, for `forcelattice rules`.
pub fn rules_text() -> String {
    let mut s = String::from(
        "Rules (`rule.kind` in a scenario file). Angles are from the vertical; z points down.\n",
    );
    for r in rules() {
        s += &format!("\n{}\n  {}\n  parameters:\n", r.kind, r.summary);
        for p in &r.params {
            s += &format!("    {:<16} {}: {}\n", p.key, p.meaning, p.range);
        }
        s += &format!("  continuum limit: {}\n", r.continuum);
        s += &format!("  where: {}\n", r.notes);
        s += &format!("  example: \"rule\": {}\n", r.example);
    }
    s += &format!("\nNoise: {LAWS}.\n");
    s += "\nMore in docs/rules.md (every rule, Trollope's included) and docs/scenario-format.md.\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn every_example_is_a_valid_rule() {
        for r in rules() {
            let json = format!(
                r#"{{"lattice": {{"kind": "slab", "width": 20, "layers": 5, "sides": "walls"}}, "rule": {}}}"#,
                r.example
            );
            let sc = Scenario::from_json_str(&json).unwrap_or_else(|e| panic!("{}: {e}", r.kind));
            let sc = sc.validate().unwrap_or_else(|e| panic!("{}: {e}", r.kind));
            assert_eq!(sc.rule.kind(), r.kind);
        }
        let text = rules_text();
        for kind in crate::rules::KINDS {
            assert!(text.contains(&format!("\n{kind}\n")), "{kind} listed");
        }
    }
}
