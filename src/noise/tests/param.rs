//! JSON forms of a rule parameter.

use super::*;

#[test]
fn param_json_round_trips_in_the_same_shape() {
    for (input, canonical) in [
        ("0.3", "0.3"),
        ("2", "2.0"),
        (r#"{"uniform":[0.1,0.4]}"#, r#"{"uniform":[0.1,0.4]}"#),
        (
            r#"{"normal":{"mean":0.5,"std":0.1}}"#,
            r#"{"normal":{"mean":0.5,"std":0.1}}"#,
        ),
        (
            r#"{"beta":{"a":2.0,"b":3.0,"lo":10.0,"hi":20.0}}"#,
            r#"{"beta":{"a":2.0,"b":3.0,"lo":10.0,"hi":20.0}}"#,
        ),
        (
            r#"{"beta":{"a":0.5,"b":0.5}}"#,
            r#"{"beta":{"a":0.5,"b":0.5,"lo":0.0,"hi":1.0}}"#,
        ),
    ] {
        let p = parse(input).unwrap();
        let out = serde_json::to_string(&p).unwrap();
        assert_eq!(out, canonical);
        assert_eq!(parse(&out).unwrap(), p);
    }
    assert_eq!(
        parse(r#"{"normal":{"mean":1,"std":2}}"#).unwrap(),
        Param::Normal {
            mean: 1.0,
            std: 2.0
        }
    );
}

#[test]
fn param_json_errors_say_what_is_allowed() {
    for bad in [
        r#""0.3""#,
        "[0.1, 0.2]",
        "true",
        r#"{"unifrom":[0,1]}"#,
        r#"{"uniform":[0,1],"normal":{"mean":0,"std":1}}"#,
        r#"{"normal":{"mean":0,"sd":1}}"#,
        r#"{"normal":{"mean":0,"std":1,"sd":1}}"#,
        r#"{"uniform":[0,1,2]}"#,
    ] {
        let e = parse(bad).unwrap_err();
        assert!(e.contains(r#"{"uniform": [lo, hi]}"#), "{bad}: {e}");
    }
    let e = parse(r#"{"normal":{"mean":0,"std":1,"sd":1}}"#).unwrap_err();
    assert!(e.contains("unknown field `sd`"), "{e}");
    let e = parse(r#"{"unifrom":[0,1]}"#).unwrap_err();
    assert!(e.contains("unifrom"), "{e}");
    // Ill-formed laws are refused at parse time with the reason.
    let e = parse(r#"{"uniform":[0.5,0.1]}"#).unwrap_err();
    assert!(e.contains("lo <= hi"), "{e}");
    let e = parse(r#"{"normal":{"mean":0,"std":-1}}"#).unwrap_err();
    assert!(e.contains("std must be >= 0"), "{e}");
    let e = parse(r#"{"beta":{"a":0,"b":1}}"#).unwrap_err();
    assert!(e.contains("must be > 0"), "{e}");
    let e = parse(r#"{"beta":{"a":1,"b":1,"lo":2,"hi":2}}"#).unwrap_err();
    assert!(e.contains("lo < hi"), "{e}");
}
