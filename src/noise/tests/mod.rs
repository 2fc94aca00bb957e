//! Tests of the noise module, by concept: ranges, parameter JSON, the truncation rule,
//! samplers (exact statistics, mechanics, pinned values) and q-model fractions. Shared
//! helpers are here.

use super::*;
use crate::numerics::{assert_rel, rel_close};
use crate::rng::stream;

mod fractions;
mod param;
mod range;
mod sampler;
mod truncation;

const THETA: ValidRange = ValidRange::open(0.0, 90.0);
const K: ValidRange = ValidRange::left_open(0.0, 1.0);
const ALPHA: ValidRange = ValidRange::at_least(0.0);

fn parse(s: &str) -> Result<Param, String> {
    serde_json::from_str::<Param>(s).map_err(|e| e.to_string())
}

fn parse_q(s: &str) -> Result<QParam, String> {
    serde_json::from_str::<QParam>(s).map_err(|e| e.to_string())
}

fn sampler(p: Param, range: ValidRange) -> Sampler {
    p.sampler("x", range).expect("valid parameter")
}

/// Pins exact bit patterns (for laws computed without transcendental
/// functions, which every platform rounds the same way).
#[track_caller]
fn assert_bits(got: &[f64], want: &[f64]) {
    let g: Vec<u64> = got.iter().map(|x| x.to_bits()).collect();
    let w: Vec<u64> = want.iter().map(|x| x.to_bits()).collect();
    assert_eq!(g, w, "got {got:?}, want {want:?}");
}

/// Pins values of laws whose samplers use ln/exp, within 1e-14 relative:
/// a platform libm may differ in the last ulp, a changed stream gives
/// completely different numbers.
#[track_caller]
fn assert_pinned(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert!(rel_close(*g, *w, 1e-14), "got {got:?}, want {want:?}");
    }
}

fn draws(s: &Sampler, seed: u64, n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    s.fill(&mut stream(seed, 0), &mut out);
    out
}

fn laws() -> Vec<(Param, ValidRange)> {
    vec![
        (Param::Uniform { lo: 0.1, hi: 0.4 }, K),
        (Param::Uniform { lo: 0.0, hi: 90.0 }, THETA),
        (
            Param::Normal {
                mean: 0.5,
                std: 0.2,
            },
            ValidRange::REAL,
        ),
        (
            Param::Normal {
                mean: 0.2,
                std: 0.3,
            },
            ALPHA,
        ),
        (
            Param::Normal {
                mean: 0.9,
                std: 0.3,
            },
            K,
        ),
        (
            Param::Normal {
                mean: -0.2,
                std: 0.1,
            },
            ALPHA,
        ),
        (
            Param::Normal {
                mean: 30.0,
                std: 20.0,
            },
            THETA,
        ),
        (
            Param::Beta {
                a: 2.0,
                b: 5.0,
                lo: 10.0,
                hi: 60.0,
            },
            THETA,
        ),
        (
            Param::Beta {
                a: 0.5,
                b: 0.5,
                lo: 0.0,
                hi: 1.0,
            },
            K,
        ),
        (
            Param::Beta {
                a: 0.3,
                b: 1.7,
                lo: 0.0,
                hi: 2.0,
            },
            ALPHA,
        ),
    ]
}

fn fractions(q: &QParam, n: usize, grains: usize) -> Vec<f64> {
    let mut out = vec![f64::NAN; n * grains];
    q.fill_fractions(n, &mut stream(42, 0), &mut out).unwrap();
    out
}
