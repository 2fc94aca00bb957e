//! The catalogue of rules printed by `forcelattice rules`: every rule's parameters, their valid
//! ranges, and its continuum limit.

use crate::scenario::{ALPHA_RANGE, ANGLE_RANGE, K_RANGE};

/// One rule parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    /// Key in the scenario's `rule` object.
    pub key: &'static str,
    /// Meaning and unit.
    pub meaning: &'static str,
    /// Allowed values.
    pub range: String,
}

/// One rule of the catalogue.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleInfo {
    /// `rule.kind` in a scenario file.
    pub kind: &'static str,
    /// What the rule does to a grain.
    pub summary: &'static str,
    /// Its parameters.
    pub params: Vec<ParamInfo>,
    /// Its continuum limit and characteristic rays.
    pub continuum: &'static str,
    /// Where it can run, and other restrictions.
    pub notes: &'static str,
    /// A complete `rule` object.
    pub example: &'static str,
}

const NUMBER_OR_LAW: &str = "a number or a law (noise, see below)";

/// How a random parameter is written (any parameter marked "a number or a law").
pub const LAWS: &str = "a law is drawn independently for every grain: {\"uniform\": [a, b]}, {\"normal\": {\"mean\": m, \"std\": s}} (truncated to the valid range), {\"beta\": {\"a\": a, \"b\": b, \"lo\": lo, \"hi\": hi}}; a noisy scenario runs `samples` realisations from `seed`";

/// Every rule the simulator knows, in the order of PHYSICS.md.
pub fn rules() -> Vec<RuleInfo> {
    let angle = |key, meaning| ParamInfo {
        key,
        meaning,
        range: format!("{ANGLE_RANGE} degrees; {NUMBER_OR_LAW}"),
    };
    vec![
        RuleInfo {
            kind: "symmetric",
            summary: "two neighbours below at ±θ (BCC): (f2 − f1) sin θ = Fx, (f1 + f2) cos θ = Fz",
            params: vec![angle("theta_deg", "bond angle from the vertical")],
            continuum: "wave equation; OSL with η = tan²θ, μ = 0; a point load travels on exactly two rays x = ±z tan θ",
            notes: "any lattice",
            example: r#"{"kind": "symmetric", "theta_deg": 30}"#,
        },
        RuleInfo {
            kind: "asymmetric",
            summary: "two neighbours below, left bond at θL, right bond at θR (a sheared lattice)",
            params: vec![
                angle("theta_left_deg", "left bond angle from the vertical"),
                angle("theta_right_deg", "right bond angle from the vertical"),
            ],
            continuum: "OSL with η = tan θL tan θR, μ = tan θR − tan θL; rays x = +z tan θR and x = −z tan θL; a poured wedge (rule mirrored in the left half) has a central dip for μ < 0",
            notes: "any lattice; `construction: \"poured\"` mirrors it at the centreline of a wedge",
            example: r#"{"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}"#,
        },
        RuleInfo {
            kind: "three_neighbour",
            summary: "diagonals at ±θ and a vertical bond with f2 = α (f1 + f3)",
            params: vec![
                angle("theta_deg", "diagonal angle from the vertical"),
                ParamInfo {
                    key: "alpha",
                    meaning: "vertical share α (dimensionless)",
                    range: format!("{ALPHA_RANGE}; {NUMBER_OR_LAW}"),
                },
            ],
            continuum: "BCC with c0² = tan²θ cos θ/(cos θ + α): rays x = ±c0 z; with a = α/(cos θ + α) each ray moves √(1−a) columns per layer and its variance grows by a/2 columns² per layer",
            notes: "any lattice; a small alternating pattern between the rays (the k = π mode) is a lattice artefact",
            example: r#"{"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5}"#,
        },
        RuleInfo {
            kind: "trollope",
            summary: "each incoming force passed on separately: p' − p = w/[c(1+k)], q' − q = wk/[c(1+k)], r' = r + (1−k) w tan θ/(1+k)",
            params: vec![
                ParamInfo {
                    key: "theta_deg",
                    meaning: "diagonal angle from the vertical",
                    range: format!("{ANGLE_RANGE} degrees; a number only"),
                },
                ParamInfo {
                    key: "k",
                    meaning: "share of the inward diagonal (dimensionless)",
                    range: format!("{K_RANGE}; {NUMBER_OR_LAW}"),
                },
            ],
            continuum: "three characteristics: the diagonals x = ±z tan θ and the horizontal row; a poured wedge has a V-shaped dip, σzz = [2kχh/(χ+T) + (1−k)|x|/T]/(1+k) for |x| ≤ Th (T = tan θ); k = 1 is the symmetric rule",
            notes: "a slab needs `sides: \"walls\"` for k < 1; a wedge must be poured",
            example: r#"{"kind": "trollope", "theta_deg": 30, "k": 0.4}"#,
        },
        RuleInfo {
            kind: "trollope_rectified",
            summary: "the vector sum of every force on a grain (row force included) split by Trollope's shares",
            params: vec![
                ParamInfo {
                    key: "theta_deg",
                    meaning: "diagonal angle from the vertical",
                    range: format!("{ANGLE_RANGE} degrees; a number only"),
                },
                ParamInfo {
                    key: "k",
                    meaning: "share of the inward diagonal (dimensionless)",
                    range: format!("{K_RANGE}; a number only"),
                },
            ],
            continuum: "OSL with η = tan²θ/k, μ = −tan θ (1−k)/k; rays +tan θ (outward diagonal, sharp) and −tan θ/k (inward, diffusing); poured wedge: a V-shaped dip, shallower than Trollope's",
            notes: "as trollope: walls for a slab, poured for a wedge; deterministic only",
            example: r#"{"kind": "trollope_rectified", "theta_deg": 30, "k": 0.4}"#,
        },
        RuleInfo {
            kind: "q_model",
            summary: "scalar: each grain passes fractions q_j (Σ q_j = 1) of its load + weight to its N lower neighbours",
            params: vec![
                ParamInfo {
                    key: "neighbours",
                    meaning: "number N of lower neighbours",
                    range: "2 or 3".into(),
                },
                ParamInfo {
                    key: "q",
                    meaning: "fractions passed to the neighbours, leftmost first",
                    range: "a number in [0, 1] (N = 2: the share of the left neighbour; or a law for it), a list of N fractions in [0, 1] summing to 1, \"uniform_simplex\", \"singular\" (all to one neighbour chosen at random) or {\"dirichlet\": a}".into(),
                },
            ],
            continuum: "diffusion (parabolic): one peak drifting by Σ q_j dx_j per layer and widening as √depth; for q uniform on the simplex the single-grain load distribution tends to P(v) = N^N v^(N−1) e^(−Nv)/(N−1)!",
            notes: "vertical forces only (point loads need fx = 0)",
            example: r#"{"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}"#,
        },
    ]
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
    s += "\nMore in README.md: \"What it simulates\", \"Trollope's rule\", \"Scenario format\".\n";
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
            sc.validate().unwrap_or_else(|e| panic!("{}: {e}", r.kind));
            assert_eq!(sc.rule.kind(), r.kind);
        }
        let text = rules_text();
        for kind in [
            "symmetric",
            "asymmetric",
            "three_neighbour",
            "trollope",
            "trollope_rectified",
            "q_model",
        ] {
            assert!(text.contains(&format!("\n{kind}\n")), "{kind} listed");
        }
    }
}
