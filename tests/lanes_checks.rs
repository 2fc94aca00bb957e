//! The kernels' explicit-SIMD checked block loops (`Kernel::split_block_lanes`, folding the
//! contacts in registers) against the per-grain kernels, at every instruction-set level this CPU
//! has: the bond outputs are the bits of `split_block`, and the folds reduce to what the
//! per-grain contacts give (smallest and largest contact, finiteness, the number of pulls and the
//! weakest one, pulls of grains before `from` not counted).

use forcelattice::arch::simd::{Simd, V128};
#[cfg(target_arch = "x86_64")]
use forcelattice::arch::simd::{V256, V512};
use forcelattice::arch::{Isa, Level};
use forcelattice::noise::{Param, QParam};
use forcelattice::rng::block_stream;
use forcelattice::rules::lanes::LANE_SLOTS;
use forcelattice::rules::three_neighbour::ALPHA_RANGE;
use forcelattice::rules::{
    Block, Kernel, NoisyAlphaThreeNeighbour, NoisyQModel, QModel, QModel2, QModel3, ThreeNeighbour,
    Trollope, TrollopeRectified, TwoNeighbour, BLOCK_CAP,
};
use forcelattice::scenario::ANGLE_RANGE;

/// `split_block_lanes` at the token `s`.
#[allow(clippy::too_many_arguments)]
fn lanes<K: Kernel, S: Simd>(
    s: S,
    count: bool,
    k: &K,
    i0: usize,
    fx: &[f64],
    fz: &[f64],
    own: [f64; 2],
    out: &mut Block,
    from: usize,
) {
    if count {
        k.split_block_lanes::<S, true>(s, i0, fx, fz, own, out, from);
    } else {
        k.split_block_lanes::<S, false>(s, i0, fx, fz, own, out, from);
    }
}

fn check<K: Kernel>(what: &str, k: &K, i0: usize, fx: &[f64], fz: &[f64]) {
    assert!(K::LANES, "{what}: no lane kernel");
    for own in [[0.0, 1.0], [0.0, 0.0], [-0.25, 1.5]] {
        let mut want = Block::new();
        k.split_block(i0, fx, fz, own, &mut want);
        for from in [0, 1, 2, fx.len() / 3] {
            for count in [false, true] {
                for isa in Isa::available() {
                    let at = format!(
                        "{what}: {} grains, own {own:?}, from {from}, count {count}, {:?}",
                        fx.len(),
                        isa.level()
                    );
                    let mut got = Block::new();
                    match isa.level() {
                        #[cfg(target_arch = "x86_64")]
                        Level::Avx512 => {
                            let s = V512::new(isa).unwrap();
                            lanes(s, count, k, i0, fx, fz, own, &mut got, from)
                        }
                        #[cfg(target_arch = "x86_64")]
                        Level::Avx2 => {
                            let s = V256::new(isa).unwrap();
                            lanes(s, count, k, i0, fx, fz, own, &mut got, from)
                        }
                        _ => lanes(V128::new(isa), count, k, i0, fx, fz, own, &mut got, from),
                    }
                    // the same bits; a NaN only as a NaN (its sign is not kept: `(−q)·s` and
                    // `q·(−s)` are the same number, not the same NaN; a NaN stops the run anyway)
                    let same =
                        |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
                    for j in 0..fx.len() {
                        for b in 0..K::BONDS {
                            if K::X_BONDS[b] && !K::ALONG[b] {
                                let (g, w) = (got.x[b][j], want.x[b][j]);
                                assert!(same(g, w), "{at}: grain {j} bond {b} x: {g:e} vs {w:e}");
                            }
                            let (g, w) = (got.z[b][j], want.z[b][j]);
                            assert!(same(g, w), "{at}: grain {j} bond {b} z: {g:e} vs {w:e}");
                        }
                    }
                    // positions past the lanes are untouched
                    let ck = &got.checks;
                    for j in LANE_SLOTS..BLOCK_CAP {
                        assert!(
                            ck.mn[j] == f64::INFINITY && ck.mx[j] == 0.0,
                            "{at}: pos {j}"
                        );
                        assert!(ck.chk[j] == 0.0 && ck.neg[j] == 0.0, "{at}: pos {j}");
                    }
                    let mn = ck.mn.iter().fold(f64::INFINITY, |a, &v| a.min(v));
                    let mx = ck.mx.iter().fold(0.0f64, |a, &v| a.max(v));
                    let chk: f64 = ck.chk.iter().sum();
                    let neg: f64 = ck.neg.iter().sum();
                    let nmax = ck.nmax.iter().fold(f64::NEG_INFINITY, |a, &v| a.max(v));
                    let c: Vec<(usize, f64)> = (0..fx.len())
                        .flat_map(|j| {
                            let c = k.contact_forces(i0 + j, [fx[j], fz[j]], own);
                            (0..K::BONDS).map(move |b| (j, c[b]))
                        })
                        .collect();
                    let w_mn = c.iter().fold(f64::INFINITY, |a, &(_, v)| a.min(v));
                    let w_mx = c.iter().fold(0.0f64, |a, &(_, v)| a.max(v));
                    let finite = c.iter().all(|&(_, v)| v.is_finite());
                    assert_eq!(mn, w_mn, "{at}: smallest contact");
                    assert_eq!(mx, w_mx, "{at}: largest contact");
                    assert_eq!(chk.is_finite(), finite, "{at}: finiteness");
                    if count {
                        let pulls = c.iter().filter(|&&(j, v)| v < 0.0 && j >= from).count();
                        let w_nmax = c
                            .iter()
                            .filter(|&&(_, v)| v < 0.0)
                            .fold(f64::NEG_INFINITY, |a, &(_, v)| a.max(v));
                        assert_eq!(neg, pulls as f64, "{at}: pulls counted");
                        assert_eq!(nmax, w_nmax, "{at}: weakest pull");
                    } else {
                        assert_eq!(neg, 0.0, "{at}: pulls counted without count");
                    }
                }
            }
        }
    }
}

#[test]
fn lane_kernels_give_the_bits_and_folds_of_the_per_grain_kernels() {
    let mut rng = block_stream(7, 0);
    // incident forces in [-3, 3] (so some contacts pull), with zeros of both signs
    let (n, i0) = (BLOCK_CAP, 19);
    let mut draw = |m: usize| -> Vec<f64> {
        (0..m)
            .map(|j| match j % 37 {
                0 => 0.0,
                1 => -0.0,
                _ => ((rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)) * 6.0 - 3.0,
            })
            .collect()
    };
    let (fx, fz) = (draw(n), draw(n));
    let mut fz_nan = fz.clone();
    fz_nan[101] = f64::NAN;
    let rad = |d: f64| d.to_radians();
    macro_rules! blocks {
        ($what:expr, $k:expr) => {{
            let k = $k;
            // a full block, short ones (a scalar tail at every lane width), one grain, a NaN
            check($what, &k, i0, &fx, &fz);
            check($what, &k, i0 + 5, &fx[..77], &fz[..77]);
            check($what, &k, i0 + 2, &fx[..13], &fz[..13]);
            check($what, &k, i0 + 1, &fx[..1], &fz[..1]);
            check($what, &k, i0, &fx, &fz_nan);
        }};
    }
    blocks!("symmetric", TwoNeighbour::new(rad(30.0), rad(30.0)));
    blocks!("asymmetric", TwoNeighbour::new(rad(40.0), rad(20.0)));
    blocks!("three_neighbour", ThreeNeighbour::new(rad(35.0), 0.7));
    blocks!("trollope", Trollope::new(rad(30.0), 0.4));
    blocks!("trollope_rectified", TrollopeRectified::new(rad(30.0), 0.4));
    blocks!("q_model 2", QModel2(QModel::new(&[0.3, 0.7])));
    blocks!("q_model 3", QModel3(QModel::new(&[0.2, 0.5, 0.3])));

    let end = i0 + n;
    let mut rng = block_stream(7, 1);
    macro_rules! noisy {
        ($what:expr, $k:expr) => {{
            let mut k = $k;
            k.begin_layer(&mut rng, 0, end);
            blocks!($what, k);
        }};
    }
    let alpha = Param::Uniform { lo: 0.0, hi: 1.4 }
        .sampler("alpha", ALPHA_RANGE)
        .unwrap();
    let fixed = Param::Fixed(35.0).sampler("theta", ANGLE_RANGE).unwrap();
    noisy!(
        "noisy three-neighbour, random alpha",
        NoisyAlphaThreeNeighbour::new(fixed, alpha).unwrap()
    );
    let q2 = QParam::Scalar(Param::Uniform { lo: 0.0, hi: 1.0 })
        .sampler(2)
        .unwrap();
    noisy!("noisy q-model 2", NoisyQModel::<2>::new(q2.clone(), false));
    noisy!("noisy q-model 2, mirrored", NoisyQModel::<2>::new(q2, true));
    let q3 = QParam::UniformSimplex.sampler(3).unwrap();
    noisy!("noisy q-model 3", NoisyQModel::<3>::new(q3.clone(), false));
    noisy!("noisy q-model 3, mirrored", NoisyQModel::<3>::new(q3, true));
    let q2s = QParam::UniformSimplex.sampler(2).unwrap();
    noisy!("noisy q-model 2 simplex", NoisyQModel::<2>::new(q2s, false));
}
