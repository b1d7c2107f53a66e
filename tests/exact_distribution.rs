//! The joint forms against the exact distribution of the joint deviation (issue 22): on a toy
//! tiny enough (2 objects, 2 cells, no reward noise, H = 1) that every n-tuple of samples of
//! M_C can be enumerated with its probability, the deviation J = max_a sup_pi |Q_pi - Q_hat_pi|
//! and each valid form's bound (same-sample R_hat over all 2^n sign vectors) are computed for
//! every tuple. Each form must
//! - cover: the exact probability that some action's deviation exceeds its bound is at most
//!   delta;
//! - be as tight as stated: the expected bound (the max over actions) over the exact (1-delta)
//!   quantile of J is within 25% of the value this test states for it.
//!
//! So a form off by a constant factor of 2 in either direction fails (checked once by planting
//! x0.5 and x2 in `bound::joint::joint_bound`; the plants are not kept).

mod common;

use rademacher::bound::deviation::DeviationOracle;
use rademacher::bound::joint::{class_envelope, joint_bound, same_sample_rademacher, JointForm};
use rademacher::domains::line_sense::{GenParams, LineSense};
use rademacher::model::object::{Factorisation, ProductModel, RewardScale};
use rademacher::model::partition::Partition;
use rademacher::model::{Explicit, Pomdp};
use rademacher::rademacher::{Sample, SignDraws, TrainingSet};
use rademacher::rng::{stream, Purpose};
use std::sync::Arc;

const N: usize = 3;
const H: usize = 1;
const DELTA: f64 = 0.05;

/// One action's per-tuple outcomes: (probability, deviation, bound of each form).
type Outcomes = Vec<(f64, f64, [f64; 3])>;

fn outcomes(m: &ProductModel<LineSense>, a: usize) -> Outcomes {
    let actions = m.num_actions();
    // The atoms of one sample (state, next, reading; the reward is exact without noise).
    let (mut init, mut trans, mut obs) = (Vec::new(), Vec::new(), Vec::new());
    m.initial_distribution(&mut init);
    let mut atoms = Vec::new();
    for (s, p) in &init {
        m.transitions(s, a, &mut trans);
        for (s2, pt) in &trans {
            m.observations(a, s2, &mut obs);
            for &(o, po) in &obs {
                let sample = Sample {
                    state: *s,
                    reward: m.expected_reward(s, a),
                    obs: o,
                    next: *s2,
                };
                atoms.push((sample, p * pt * po));
            }
        }
    }
    let total: f64 = atoms.iter().map(|x| x.1).sum();
    assert!((total - 1.0).abs() < 1e-9, "atoms sum to {total}");
    let oracle = DeviationOracle::new(m, a, H, u64::MAX).unwrap();
    let env = class_envelope(m, a, H, u64::MAX).unwrap();
    let signs = SignDraws::exhaustive(N).unwrap();
    let k = atoms.len();
    let mut out = Vec::new();
    for idx in 0..k.pow(N as u32) {
        let (mut rest, mut p, mut samples) = (idx, 1.0, Vec::with_capacity(N));
        for _ in 0..N {
            let (s, q) = &atoms[rest % k];
            rest /= k;
            p *= q;
            samples.push(s.clone());
        }
        let ts = TrainingSet {
            factor: 0,
            action: a,
            samples,
        };
        let dev = oracle.deviation(&ts).unwrap();
        let r = same_sample_rademacher(m, &ts, H, &signs, u64::MAX).unwrap();
        let b = JointForm::ALL.map(|f| joint_bound(f, &env, &r, actions, DELTA).unwrap().total);
        out.push((p, dev, b));
    }
    out
}

/// `E[max_a X_a]` for independent discrete `X_a` given as (probability, value) lists.
fn expected_max(dists: &[Vec<(f64, f64)>]) -> f64 {
    let mut xs: Vec<f64> = dists.iter().flatten().map(|x| x.1).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let cdf = |x: f64| -> f64 {
        dists
            .iter()
            .map(|d| d.iter().filter(|v| v.1 <= x).map(|v| v.0).sum::<f64>())
            .product()
    };
    let mut prev = 0.0;
    xs.iter()
        .map(|&x| {
            let c = cdf(x);
            let m = x * (c - prev);
            prev = c;
            m
        })
        .sum()
}

#[test]
fn joint_forms_against_the_exact_deviation_distribution() {
    let p = GenParams {
        objects: 2,
        locations: 2,
        noise_sd: 0.0,
        noise_trunc: 0.0,
        ..GenParams::default()
    };
    let inst = Arc::new(LineSense::generate(&p, &mut stream(5, Purpose::Instance, &[0])).unwrap());
    // (partition, the stated ratio E[bound] / q_{1-delta}(J) per form, in JointForm::ALL order)
    let stated: [(usize, [f64; 3]); 2] = [(1, [7.06, 6.93, 22.8]), (2, [7.97, 7.77, 25.6])];
    for (factors, ratio) in stated {
        let part = Partition::canonical(2, factors).unwrap();
        let m = ProductModel::new(
            &Factorisation::new(inst.clone(), &part, RewardScale::Split).unwrap(),
        );
        let per_action: Vec<Outcomes> = (0..m.num_actions()).map(|a| outcomes(&m, a)).collect();
        // The exact (1 - delta) quantile of J = max_a dev_a (independent actions).
        let devs: Vec<Vec<(f64, f64)>> = per_action
            .iter()
            .map(|o| o.iter().map(|x| (x.0, x.1)).collect())
            .collect();
        let mut xs: Vec<f64> = devs.iter().flatten().map(|x| x.1).collect();
        xs.sort_by(f64::total_cmp);
        let cdf = |x: f64| -> f64 {
            devs.iter()
                .map(|d| d.iter().filter(|v| v.1 <= x).map(|v| v.0).sum::<f64>())
                .product()
        };
        let q = *xs.iter().find(|&&x| cdf(x) >= 1.0 - DELTA - 1e-12).unwrap();
        assert!(q > 0.0, "|C| = {factors}: the quantile is {q}");
        for (fi, form) in JointForm::ALL.iter().enumerate() {
            // Coverage, exactly: P(some action exceeds) = 1 - prod_a P(dev_a <= bound_a).
            let exceed = 1.0
                - per_action
                    .iter()
                    .map(|o| {
                        o.iter()
                            .filter(|x| x.1 <= x.2[fi])
                            .map(|x| x.0)
                            .sum::<f64>()
                    })
                    .product::<f64>();
            assert!(
                exceed <= DELTA,
                "|C| = {factors} {form:?}: exceeded with probability {exceed}"
            );
            let bounds: Vec<Vec<(f64, f64)>> = per_action
                .iter()
                .map(|o| o.iter().map(|x| (x.0, x.2[fi])).collect())
                .collect();
            let r = expected_max(&bounds) / q;
            println!("|C| = {factors} {form:?}: E[bound] / q = {r:.4}, exceedance {exceed:.2e}");
            assert!(
                (r / ratio[fi] - 1.0).abs() <= 0.25,
                "|C| = {factors} {form:?}: E[bound] / q_(1-delta)(J) = {r}, stated {}",
                ratio[fi]
            );
        }
    }
}
