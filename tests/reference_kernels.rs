//! The fast engine against a plain reference implementation, bit for bit.
//!
//! The reference below is written independently of the engine: one scalar loop per layer and part
//! over the grains of a row, each grain computing its outgoing forces from the rule's documented
//! formulas (remainder form: the last bond of a grain takes what is left of its balance) and adding
//! them to its lower neighbours (periodic wrap, a wall, or across the centreline of a wedge). It
//! does the same floating-point operations in the same order as the engine promises:
//!
//! - per layer, the parts in order (a wedge's right half, then its mirrored left half);
//! - in a part, first the *bulk* grains (every bond ends inside the next row without wrapping, and
//!   the grain is not a shared centre grain) in increasing order, then the other grains in
//!   increasing order, then the point loads (split by linearity, as extra weight);
//! - after every part: Trollope's row ends (left wall, or the centreline correction), then the
//!   re-balancing of a shared centre grain between its two halves.
//!
//! The engine's restructured loops (gather form, blocks, SIMD levels, threads) must reproduce it
//! exactly: every force comparison here is on the bits, signed zeros included. Only the wall totals
//! (compensated sums, compared to 1e-12 of the total load) and the site positions (1e-9) are
//! compared within a bound.
//!
//! Deterministic rules run at every [`Isa`] level this CPU has. Noisy kernels go through
//! `propagate_with`, which always uses `Isa::detect()` (the widest level, unless
//! `FORCELATTICE_ISA` narrows it), so they are checked at that level only; their draws are
//! reproduced from a second copy of the realisation's `BlockRng` with the public samplers.

#![allow(clippy::needless_range_loop)]

mod common;
mod reference;
use common::*;
use reference::*;
use serde_json::{json, Value};

fn rectified_rule() -> Value {
    json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.4})
}

#[test]
fn periodic_slabs_match_the_reference_bit_for_bit() {
    // Trollope's rules need walls unless k = 1 (no row force)
    let mut rules: Vec<Value> = all_rules()
        .into_iter()
        .filter(|r| r["kind"] != "trollope")
        .collect();
    rules.push(json!({"kind": "trollope", "theta_deg": 30, "k": 1}));
    for rule in rules {
        for width in [5, 37, 700] {
            check(&rule, Geometry::Periodic(width), 60, 1.0);
        }
        check(&rule, Geometry::Periodic(300), 40, 0.0); // weightless: light-cone windows
    }
}

#[test]
fn walled_slabs_match_the_reference_bit_for_bit() {
    let mut rules = all_rules();
    rules.push(rectified_rule());
    for rule in rules {
        for width in [6, 41, 700] {
            check(&rule, Geometry::Walls(width), 60, 1.0);
        }
        check(&rule, Geometry::Walls(300), 40, 0.0);
    }
}

#[test]
fn wedges_match_the_reference_bit_for_bit() {
    // sieved: the left half runs the mirror image (the same rule in real space); poured: the
    // rule itself in mirrored space (its lattice need not meet the right half's at x = 0, so
    // crossing bonds are shared between two grains). Trollope's rules are poured only.
    let mut rules = all_rules();
    rules.push(rectified_rule());
    for rule in rules {
        let row_force = rule["kind"] == "trollope" || rule["kind"] == "trollope_rectified";
        for poured in [true, false] {
            if row_force && !poured {
                continue;
            }
            for (layers, weight) in [(20, 1.0), (300, 1.0), (120, 0.0)] {
                check(&rule, Geometry::Wedge(1.7, poured), layers, weight);
            }
        }
    }
}

#[test]
fn wide_rows_split_across_threads_match_the_reference() {
    // wider than PARALLEL_MIN_WIDTH, so the bulk of each layer is split across the threads
    let width = forcelattice::engine::PARALLEL_MIN_WIDTH * 2 + 77;
    for rule in [
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        json!({"kind": "symmetric", "theta_deg": 30}),
    ] {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| check(&rule, Geometry::Periodic(width), 6, 1.0));
        }
    }
}

/// A noisy kernel pair on `g` against the reference, whose per-grain rules `rules_of(n, p, len)`
/// draw from their own copy of the realisation's generator, in the engine's order (per layer, each
/// part's row in grain order: `Kernel::begin_layer` over the whole row when grains have weight).
#[allow(clippy::too_many_arguments)]
fn check_noisy<K: forcelattice::rules::Kernel>(
    what: &str,
    rule: Value,
    nominal: Value,
    g: Geometry,
    layers: usize,
    kernels: [K; 2],
    index: u64,
    rules_of: impl FnMut(&mut forcelattice::rng::BlockRng, usize, usize, usize) -> Vec<Rule>,
) {
    use forcelattice::engine::{propagate_with, Domain as Layout};
    use forcelattice::rng::block_stream;
    const SEED: u64 = 5;
    let mut rules_of = rules_of;
    let sc = valid(lattice_json(g, layers), rule, json!({"grain_weight": 1.0}));
    let mut rng = block_stream(SEED, index);
    let o = propagate_with(&Layout::new(&sc), &sc, kernels, Some(&mut rng)).expect("propagates");
    let (_, _, shape, row) = rule_of(&nominal);
    let d = domain(shape, g, layers, 1.0, row);
    let mut rng = block_stream(SEED, index);
    let r = simulate(&d, |n, p, len| rules_of(&mut rng, n, p, len));
    assert_base(&o, &r, what);
}

#[test]
fn noisy_kernels_match_the_reference_bit_for_bit() {
    use forcelattice::noise::{Param, QParam};
    use forcelattice::rules::{three_neighbour::ALPHA_RANGE, trollope::K_RANGE};
    use forcelattice::rules::{
        NoisyAlphaThreeNeighbour, NoisyQModel, NoisyThreeNeighbour, NoisyTrollope,
        NoisyTwoNeighbour,
    };
    use forcelattice::scenario::ANGLE_RANGE;
    let uniform = |lo: f64, hi: f64, name: &str, range| {
        Param::Uniform { lo, hi }.sampler(name, range).unwrap()
    };
    let (width, layers) = (700, 30);
    let periodic = Geometry::Periodic(width);
    let wedge = Geometry::Wedge(1.7, false);
    let mut v = vec![0.0; 3 * width];
    let mut w = vec![0.0; 3 * width];

    // three-neighbour rule, α ~ U[0, 1.4] per grain, θ = 35°
    let alpha = uniform(0.0, 1.4, "alpha", ALPHA_RANGE);
    let theta = Param::Fixed(35.0).sampler("theta", ANGLE_RANGE).unwrap();
    let k = NoisyThreeNeighbour::new(theta, alpha);
    let t35 = 35f64.to_radians();
    check_noisy(
        "noisy three-neighbour, random alpha",
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        periodic,
        layers,
        [k.clone(), k],
        3,
        |rng, _, _, len| {
            alpha.fill(rng, &mut v[..len]);
            v[..len].iter().map(|&a| three(t35, a)).collect()
        },
    );

    // the same with the fixed-angle kernel the ensembles use (along-bond storage)
    let theta = Param::Fixed(35.0).sampler("theta", ANGLE_RANGE).unwrap();
    let k = NoisyAlphaThreeNeighbour::new(theta, alpha).expect("fixed angle");
    check_noisy(
        "noisy three-neighbour, random alpha, fixed-angle kernel",
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        periodic,
        layers,
        [k.clone(), k],
        3,
        |rng, _, _, len| {
            alpha.fill(rng, &mut v[..len]);
            v[..len].iter().map(|&a| three(t35, a)).collect()
        },
    );

    // three-neighbour rule, θ ~ U[30°, 40°] and α ~ U[0, 1.4] per grain (θ drawn first); the
    // nominal angle fixes the lattice
    let theta = uniform(30.0, 40.0, "theta", ANGLE_RANGE);
    let k = NoisyThreeNeighbour::new(theta, alpha);
    check_noisy(
        "noisy three-neighbour, random angle and alpha",
        json!({"kind": "three_neighbour", "theta_deg": {"uniform": [30, 40]},
               "alpha": {"uniform": [0, 1.4]}}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        periodic,
        layers,
        [k.clone(), k],
        5,
        |rng, _, _, len| {
            theta.fill(rng, &mut v[..len]);
            alpha.fill(rng, &mut w[..len]);
            (0..len).map(|i| three(v[i].to_radians(), w[i])).collect()
        },
    );

    // symmetric two-neighbour rule, θ ~ U[25°, 35°] per grain (one angle for both bonds)
    let th = uniform(25.0, 35.0, "theta", ANGLE_RANGE);
    let k = NoisyTwoNeighbour::new(th, th, true, false);
    check_noisy(
        "noisy symmetric rule, random angle",
        json!({"kind": "symmetric", "theta_deg": {"uniform": [25, 35]}}),
        json!({"kind": "symmetric", "theta_deg": 30}),
        periodic,
        layers,
        [k.clone(), k],
        6,
        |rng, _, _, len| {
            th.fill(rng, &mut v[..len]);
            v[..len]
                .iter()
                .map(|&t| two(t.to_radians(), t.to_radians()))
                .collect()
        },
    );

    // asymmetric rule, θL ~ U[35°, 45°] and θR ~ U[15°, 25°] per grain (θL drawn first), on a
    // sieved wedge: the left half applies the mirror image (angles swapped)
    let (tl, tr) = (
        uniform(35.0, 45.0, "theta_left", ANGLE_RANGE),
        uniform(15.0, 25.0, "theta_right", ANGLE_RANGE),
    );
    check_noisy(
        "noisy asymmetric rule on a sieved wedge",
        json!({"kind": "asymmetric", "theta_left_deg": {"uniform": [35, 45]},
               "theta_right_deg": {"uniform": [15, 25]}}),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        wedge,
        120,
        [
            NoisyTwoNeighbour::new(tl, tr, false, false),
            NoisyTwoNeighbour::new(tl, tr, false, true),
        ],
        8,
        |rng, _, p, len| {
            tl.fill(rng, &mut v[..len]);
            tr.fill(rng, &mut w[..len]);
            (0..len)
                .map(|i| {
                    let (l, r) = (v[i].to_radians(), w[i].to_radians());
                    if p == 1 {
                        two(r, l)
                    } else {
                        two(l, r)
                    }
                })
                .collect()
        },
    );

    // Trollope's rule, k ~ U[0.2, 0.8] per grain, on a walled slab (odd layers one grain fewer)
    let ks = uniform(0.2, 0.8, "k", K_RANGE);
    let t30 = 30f64.to_radians();
    let k = NoisyTrollope::new(t30, ks);
    check_noisy(
        "noisy Trollope rule",
        json!({"kind": "trollope", "theta_deg": 30, "k": {"uniform": [0.2, 0.8]}}),
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.5}),
        Geometry::Walls(width),
        layers,
        [k.clone(), k],
        7,
        |rng, _, _, len| {
            ks.fill(rng, &mut v[..len]);
            v[..len].iter().map(|&k| trollope(t30, k)).collect()
        },
    );

    // two-neighbour q-model, q ~ U[0, 1] per grain (the kernel draws q alone with
    // `Sampler::fill`; the reference takes the fractions (q, 1 − q) of `fill_fractions`)
    let q = QParam::Scalar(Param::Uniform { lo: 0.0, hi: 1.0 })
        .sampler(2)
        .unwrap();
    let k = NoisyQModel::<2>::new(q.clone(), false);
    check_noisy(
        "noisy q-model, scalar q",
        json!({"kind": "q_model", "neighbours": 2, "q": {"uniform": [0, 1]}}),
        json!({"kind": "q_model", "neighbours": 2, "q": 0.5}),
        periodic,
        layers,
        [k.clone(), k],
        4,
        |rng, _, _, len| {
            q.fill_fractions(rng, &mut v[..2 * len]);
            (0..len).map(|i| Rule::Q2 { q0: v[2 * i] }).collect()
        },
    );

    // three-neighbour q-model, fractions uniform on the simplex, on a periodic slab and on a
    // sieved wedge (the left half applies them right to left)
    let q = QParam::UniformSimplex.sampler(3).unwrap();
    let nominal = json!({"kind": "q_model", "neighbours": 3, "q": [0.25, 0.5, 0.25]});
    for (g, idx) in [(periodic, 9), (wedge, 10)] {
        check_noisy(
            &format!("noisy q-model, uniform simplex, {g:?}"),
            json!({"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}),
            nominal.clone(),
            g,
            if idx == 9 { layers } else { 120 },
            [
                NoisyQModel::<3>::new(q.clone(), false),
                NoisyQModel::<3>::new(q.clone(), matches!(g, Geometry::Wedge(..))),
            ],
            idx,
            |rng, _, p, len| {
                q.fill_fractions(rng, &mut v[..3 * len]);
                (0..len)
                    .map(|i| {
                        let (a, c) = (v[3 * i], v[3 * i + 2]);
                        if p == 1 {
                            Rule::Q3 { q0: c, q2: a }
                        } else {
                            Rule::Q3 { q0: a, q2: c }
                        }
                    })
                    .collect()
            },
        );
    }
}

/// `split_block` / `contact_block` of one kernel against `split` / `contact_forces`, grain by
/// grain, on the bits.
fn check_blocks<K: forcelattice::rules::Kernel>(
    what: &str,
    k: &K,
    i0: usize,
    fx: &[f64],
    fz: &[f64],
) {
    use forcelattice::rules::{Block, BLOCK_CAP};
    for own in [[0.0, 1.0], [0.0, 0.0], [0.0, 0.37], [-0.25, 1.5]] {
        let mut blk = Block::new();
        k.split_block(i0, fx, fz, own, &mut blk);
        let mut con = [[0.0; BLOCK_CAP]; 3];
        k.contact_block(i0, fx, fz, own, &mut con);
        for j in 0..fx.len() {
            let s = k.split(i0 + j, [fx[j], fz[j]], own);
            let c = k.contact_forces(i0 + j, [fx[j], fz[j]], own);
            let dirs = k.directions();
            for b in 0..K::BONDS {
                let at = format!("{what}: grain {} bond {b} own {own:?}", i0 + j);
                if !K::X_BONDS[b] {
                    assert_eq!(s[b][0], 0.0, "{at}: a bond without fx returned fx");
                }
                if K::ALONG[b] {
                    // an along bond stores its magnitude; the bulk multiplies by the direction
                    let m = blk.z[b][j];
                    let v = [m * dirs[b][0], m * dirs[b][1]];
                    assert_eq!(v[0].to_bits(), s[b][0].to_bits(), "{at}: along x");
                    assert_eq!(v[1].to_bits(), s[b][1].to_bits(), "{at}: along z");
                    assert_eq!(con[b][j].to_bits(), c[b].to_bits(), "{at}: contact_block");
                    continue;
                }
                if K::X_BONDS[b] {
                    assert_eq!(
                        blk.x[b][j].to_bits(),
                        s[b][0].to_bits(),
                        "{at}: split_block x"
                    );
                }
                assert_eq!(
                    blk.z[b][j].to_bits(),
                    s[b][1].to_bits(),
                    "{at}: split_block z"
                );
                assert_eq!(con[b][j].to_bits(), c[b].to_bits(), "{at}: contact_block");
            }
        }
        // split_block_checked, counting or not: the bits of split_block, and each position's
        // accumulators folded from the per-grain contacts (the starting values stand for an
        // earlier block); grains before `from` do not count their pulling contacts
        let from = fx.len() / 3;
        for count in [false, true] {
            let mut chk = Block::new();
            chk.checks.mn.fill(0.5);
            chk.checks.mx.fill(2.0);
            chk.checks.chk.fill(1.0);
            chk.checks.neg.fill(7.0);
            chk.checks.nmax.fill(-1e-3);
            if count {
                k.split_block_checked::<true>(i0, fx, fz, own, &mut chk, from);
            } else {
                k.split_block_checked::<false>(i0, fx, fz, own, &mut chk, from);
            }
            for j in 0..fx.len() {
                for b in 0..K::BONDS {
                    let at = format!("{what}: grain {} bond {b} own {own:?}", i0 + j);
                    if K::X_BONDS[b] && !K::ALONG[b] {
                        assert_eq!(
                            chk.x[b][j].to_bits(),
                            blk.x[b][j].to_bits(),
                            "{at}: checked x"
                        );
                    }
                    assert_eq!(
                        chk.z[b][j].to_bits(),
                        blk.z[b][j].to_bits(),
                        "{at}: checked z"
                    );
                }
                let c = k.contact_forces(i0 + j, [fx[j], fz[j]], own);
                let c = &c[..K::BONDS];
                let lo = c.iter().fold(0.5f64, |a, &v| if v < a { v } else { a });
                // `Checks::mx` keeps the largest signed contact (the largest magnitude is the larger
                // of it and −mn, taken when the positions are reduced)
                let hi = c.iter().fold(2.0f64, |a, &v| a.max(v));
                let sum: f64 = c.iter().sum();
                let neg = c.iter().filter(|&&v| v < 0.0).count() as f64;
                let nmax = c
                    .iter()
                    .filter(|&&v| v < 0.0)
                    .fold(-1e-3f64, |a, &v| a.max(v));
                let at = format!("{what}: grain {} own {own:?} count {count}", i0 + j);
                let ck = &chk.checks;
                assert_eq!(ck.mn[j].to_bits(), lo.to_bits(), "{at}: smallest contact");
                assert_eq!(ck.mx[j].to_bits(), hi.to_bits(), "{at}: largest contact");
                // the sum only has to be finite exactly when every contact is
                assert_eq!(
                    (1.0 + sum).is_finite(),
                    ck.chk[j].is_finite(),
                    "{at}: finiteness sum {} vs {}",
                    ck.chk[j],
                    1.0 + sum
                );
                let (want_neg, want_nmax) = match (count, j >= from) {
                    (false, _) => (7.0, -1e-3),
                    (true, true) => (7.0 + neg, nmax),
                    (true, false) => (7.0, nmax),
                };
                assert_eq!(ck.neg[j], want_neg, "{at}: pulling contacts");
                assert_eq!(
                    ck.nmax[j].to_bits(),
                    want_nmax.to_bits(),
                    "{at}: weakest pull"
                );
            }
        }
    }
}

#[test]
fn block_kernels_give_the_bits_of_the_per_grain_kernels() {
    use forcelattice::noise::{Param, QParam};
    use forcelattice::rng::block_stream;
    use forcelattice::rules::{three_neighbour::ALPHA_RANGE, trollope::K_RANGE};
    use forcelattice::rules::{
        Kernel, NoisyAlphaThreeNeighbour, NoisyQModel, NoisyThreeNeighbour, NoisyTrollope,
        NoisyTwoNeighbour, QModel, QModel2, QModel3, ThreeNeighbour, Trollope, TrollopeRectified,
        TwoNeighbour, BLOCK_CAP,
    };
    use forcelattice::scenario::ANGLE_RANGE;
    let mut rng = block_stream(11, 0);
    // incident forces: uniform in [-3, 3], with some exact zeros, signed zeros and extremes
    let (n, i0) = (BLOCK_CAP, 37);
    let mut draw = |m: usize| -> Vec<f64> {
        (0..m)
            .map(|j| match j % 41 {
                0 => 0.0,
                1 => -0.0,
                2 => 1e300,
                3 => -1e-300,
                _ => ((rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)) * 6.0 - 3.0,
            })
            .collect()
    };
    let (fx, fz) = (draw(n), draw(n));
    let rad = |d: f64| d.to_radians();
    macro_rules! blocks {
        ($what:expr, $k:expr) => {{
            let k = $k;
            // a full block, a short one, and one grain
            check_blocks($what, &k, i0, &fx, &fz);
            check_blocks($what, &k, i0 + 5, &fx[..77], &fz[..77]);
            check_blocks($what, &k, i0 + 1, &fx[..1], &fz[..1]);
        }};
    }
    blocks!("symmetric", TwoNeighbour::new(rad(30.0), rad(30.0)));
    blocks!("asymmetric", TwoNeighbour::new(rad(40.0), rad(20.0)));
    blocks!("three_neighbour", ThreeNeighbour::new(rad(35.0), 0.7));
    blocks!("trollope", Trollope::new(rad(30.0), 0.4));
    blocks!("trollope_rectified", TrollopeRectified::new(rad(30.0), 0.4));
    blocks!("q_model 2", QModel2(QModel::new(&[0.3, 0.7])));
    blocks!("q_model 3", QModel3(QModel::new(&[0.2, 0.5, 0.3])));

    // noisy kernels, with their coefficients drawn for grains 0 .. i0 + n
    let end = i0 + n;
    let uniform = |lo: f64, hi: f64, name: &str, range| {
        Param::Uniform { lo, hi }.sampler(name, range).unwrap()
    };
    let mut rng = block_stream(11, 1);
    let alpha = uniform(0.0, 1.4, "alpha", ALPHA_RANGE);
    let fixed = Param::Fixed(35.0).sampler("theta", ANGLE_RANGE).unwrap();
    let theta = uniform(30.0, 40.0, "theta", ANGLE_RANGE);
    let (tl, tr) = (
        uniform(35.0, 45.0, "theta_left", ANGLE_RANGE),
        uniform(15.0, 25.0, "theta_right", ANGLE_RANGE),
    );
    let ks = uniform(0.2, 0.8, "k", K_RANGE);
    let q2 = QParam::Scalar(Param::Uniform { lo: 0.0, hi: 1.0 })
        .sampler(2)
        .unwrap();
    let q3 = QParam::UniformSimplex.sampler(3).unwrap();
    macro_rules! noisy {
        ($what:expr, $k:expr) => {{
            let mut k = $k;
            k.begin_layer(&mut rng, 0, end);
            blocks!($what, k);
        }};
    }
    noisy!(
        "noisy three-neighbour, random alpha",
        NoisyThreeNeighbour::new(fixed, alpha)
    );
    noisy!(
        "noisy three-neighbour, random alpha, fixed-angle kernel",
        NoisyAlphaThreeNeighbour::new(fixed, alpha).expect("fixed angle")
    );
    noisy!(
        "noisy three-neighbour, random angle",
        NoisyThreeNeighbour::new(theta, alpha)
    );
    noisy!(
        "noisy symmetric",
        NoisyTwoNeighbour::new(theta, theta, true, false)
    );
    noisy!(
        "noisy asymmetric",
        NoisyTwoNeighbour::new(tl, tr, false, false)
    );
    noisy!(
        "noisy asymmetric, mirrored",
        NoisyTwoNeighbour::new(tl, tr, false, true)
    );
    noisy!("noisy Trollope", NoisyTrollope::new(rad(30.0), ks));
    noisy!(
        "noisy q-model scalar",
        NoisyQModel::<2>::new(q2.clone(), false)
    );
    noisy!(
        "noisy q-model scalar, mirrored",
        NoisyQModel::<2>::new(q2, true)
    );
    noisy!(
        "noisy q-model simplex",
        NoisyQModel::<3>::new(q3.clone(), false)
    );
    noisy!(
        "noisy q-model simplex, mirrored",
        NoisyQModel::<3>::new(q3, true)
    );
}
