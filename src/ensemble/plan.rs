//! The noisy kernels of a scenario ([`NoisyPlan`], prepared once per run) and one realisation
//! propagated with them.

use crate::engine::{propagate_without_field, Outcome, PropagationError};
use crate::lattice::Domain;
use crate::noise::{QParam, Sampler};
use crate::rng::block_stream;
use crate::rules::{
    Kernel, NoisyAlphaThreeNeighbour, NoisyQModel, NoisyThreeNeighbour, NoisyTrollope,
    NoisyTwoNeighbour,
};
use crate::scenario::{
    Construction, LatticeSpec, RuleSpec, Scenario, ALPHA_RANGE, ANGLE_RANGE, K_RANGE,
};

/// The noisy kernels of a scenario, prepared once per run.
#[derive(Clone)]
pub(super) enum NoisyPlan {
    Two(Sampler, Sampler, bool, bool),
    Three(Sampler, Sampler),
    Trollope(f64, Sampler),
    Q2(crate::noise::FractionSampler, bool),
    Q3(crate::noise::FractionSampler, bool),
}

fn sampler(key: &str, p: &crate::noise::Param, range: crate::noise::ValidRange) -> Sampler {
    p.sampler(&format!("rule.{key}"), range)
        .expect("validated parameter")
}

impl NoisyPlan {
    pub(super) fn new(sc: &Scenario) -> NoisyPlan {
        let sieved = matches!(
            sc.lattice,
            LatticeSpec::Wedge {
                construction: Construction::Sieved,
                ..
            }
        );
        match &sc.rule {
            RuleSpec::Symmetric { theta_deg } => {
                let s = sampler("theta_deg", theta_deg, ANGLE_RANGE);
                NoisyPlan::Two(s, s, true, false)
            }
            RuleSpec::Asymmetric {
                theta_left_deg,
                theta_right_deg,
            } => NoisyPlan::Two(
                sampler("theta_left_deg", theta_left_deg, ANGLE_RANGE),
                sampler("theta_right_deg", theta_right_deg, ANGLE_RANGE),
                false,
                sieved,
            ),
            RuleSpec::ThreeNeighbour { theta_deg, alpha } => NoisyPlan::Three(
                sampler("theta_deg", theta_deg, ANGLE_RANGE),
                sampler("alpha", alpha, ALPHA_RANGE),
            ),
            RuleSpec::TrollopeRectified { .. } => {
                unreachable!("validation refuses a noisy trollope_rectified rule")
            }
            RuleSpec::Trollope { theta_deg, k } => NoisyPlan::Trollope(
                RuleSpec::nominal(theta_deg, ANGLE_RANGE).to_radians(),
                sampler("k", k, K_RANGE),
            ),
            RuleSpec::QModel { neighbours, q } => {
                let f = q_sampler(q, *neighbours);
                if *neighbours == 2 {
                    NoisyPlan::Q2(f, sieved)
                } else {
                    NoisyPlan::Q3(f, sieved)
                }
            }
        }
    }
}

fn q_sampler(q: &QParam, n: usize) -> crate::noise::FractionSampler {
    q.sampler(n).expect("validated fractions")
}

pub(super) fn realisation(
    sc: &Scenario,
    domain: &Domain,
    plan: &NoisyPlan,
    index: u64,
) -> Result<Outcome, PropagationError> {
    let mut rng = block_stream(sc.seed, index);
    fn go<K: Kernel>(
        d: &Domain,
        sc: &Scenario,
        k: [K; 2],
        rng: &mut crate::rng::BlockRng,
    ) -> Result<Outcome, PropagationError> {
        // the ensemble averages profiles: no realisation needs a stress field
        propagate_without_field(d, sc, k, Some(rng))
    }
    match plan.clone() {
        NoisyPlan::Two(l, r, tied, sieved) => go(
            domain,
            sc,
            [
                NoisyTwoNeighbour::new(l, r, tied, false),
                NoisyTwoNeighbour::new(l, r, tied, sieved),
            ],
            &mut rng,
        ),
        NoisyPlan::Three(t, a) => match NoisyAlphaThreeNeighbour::new(t, a) {
            // a fixed angle: the down-left bond has a fixed direction
            Some(k) => go(domain, sc, [k.clone(), k], &mut rng),
            None => go(
                domain,
                sc,
                [
                    NoisyThreeNeighbour::new(t, a),
                    NoisyThreeNeighbour::new(t, a),
                ],
                &mut rng,
            ),
        },
        NoisyPlan::Trollope(t, k) => go(
            domain,
            sc,
            [NoisyTrollope::new(t, k), NoisyTrollope::new(t, k)],
            &mut rng,
        ),
        NoisyPlan::Q2(q, sieved) => go(
            domain,
            sc,
            [
                NoisyQModel::<2>::new(q.clone(), false),
                NoisyQModel::<2>::new(q, sieved),
            ],
            &mut rng,
        ),
        NoisyPlan::Q3(q, sieved) => go(
            domain,
            sc,
            [
                NoisyQModel::<3>::new(q.clone(), false),
                NoisyQModel::<3>::new(q, sieved),
            ],
            &mut rng,
        ),
    }
}
