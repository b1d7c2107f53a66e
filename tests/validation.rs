//! The exact uniform deviation against brute force: every tree's exact `Q` and `Q_hat`.

mod common;

use common::{factored, instance};
use rademacher::bound::deviation::exact_deviation;
use rademacher::model::{Explicit, Factored, Pomdp};
use rademacher::policy_tree::{enumerate_trees, Evaluator};
use rademacher::rademacher::draw_training_set;
use rademacher::rng::{stream, Purpose};
use rademacher::stats::quantile;

#[test]
fn signed_induction_equals_brute_force_deviation() {
    let mut checked = 0;
    // (cells, factors, horizon, root actions)
    let cases: Vec<(usize, usize, usize, Vec<usize>)> = vec![
        (3, 1, 0, vec![0, 2]),
        (3, 1, 1, vec![0, 1, 2, 3]),
        (3, 1, 2, vec![0, 1]),
        (3, 2, 2, vec![0, 2, 3]),
        (5, 2, 2, vec![1, 2]),
    ];
    for (case, (l, m, h, actions)) in cases.into_iter().enumerate() {
        let inst = instance(2, l, 40 + case as u64);
        let model = factored(&inst, m);
        for (i, f) in model.factors().iter().enumerate() {
            let mut init = Vec::new();
            f.initial_distribution(&mut init);
            for &a in &actions {
                for n in [1, 5] {
                    let ts = draw_training_set(
                        f,
                        i,
                        a,
                        n,
                        &mut stream(
                            case as u64,
                            Purpose::Validation,
                            &[i as u64, a as u64, n as u64],
                        ),
                    );
                    let trees = enumerate_trees(f, a, h, 100_000).unwrap();
                    let mut ev = Evaluator::new(f, h);
                    let gamma = f.discount();
                    let mut brute = 0.0f64;
                    let (mut trans, mut obs) = (Vec::new(), Vec::new());
                    for t in &trees {
                        let q_hat = ts
                            .samples
                            .iter()
                            .map(|x| ev.f(t, x.reward, x.obs, &x.next))
                            .sum::<f64>()
                            / n as f64;
                        let mut q = 0.0;
                        for (c, pc) in &init {
                            let mut v = f.expected_reward(c, a);
                            if h > 0 {
                                f.transitions(c, a, &mut trans);
                                for (c2, pt) in &trans {
                                    f.observations(a, c2, &mut obs);
                                    for &(o, po) in &obs {
                                        v += gamma * pt * po * ev.value_first(t, o, c2);
                                    }
                                }
                            }
                            q += pc * v;
                        }
                        brute = brute.max((q_hat - q).abs());
                    }
                    let exact = exact_deviation(f, &ts, h, u64::MAX).unwrap();
                    assert!(
                        (exact - brute).abs() <= 1e-9 * (1.0 + brute),
                        "case {case} factor {i} action {a} n {n}: exact {exact}, brute {brute}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 30, "{checked}");
}

/// The deviation shrinks with n: its mean over trials at n = 400 is below half that at n = 25
/// (the 1/sqrt(n) rate predicts a quarter), with the gap far beyond the trials' standard errors.
#[test]
fn deviation_shrinks_with_n() {
    let inst = instance(4, 10, 1);
    let model = factored(&inst, 2);
    let f = &model.factors()[0];
    let stats = |n: usize| {
        let d: Vec<f64> = (0..40u64)
            .map(|t| {
                let ts = draw_training_set(
                    f,
                    0,
                    2,
                    n,
                    &mut stream(3, Purpose::Validation, &[t, n as u64]),
                );
                exact_deviation(f, &ts, 2, u64::MAX).unwrap()
            })
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let se = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
            / (d.len() as f64 - 1.0)
            / d.len() as f64)
            .sqrt();
        (mean, se)
    };
    let (m25, s25) = stats(25);
    let (m400, s400) = stats(400);
    assert!(m400 < 0.5 * m25, "{m400} vs {m25}");
    assert!(m25 - m400 > 4.0 * (s25 * s25 + s400 * s400).sqrt());
}

#[test]
fn nearest_rank_quantile() {
    let x: Vec<f64> = (1..=20).map(f64::from).collect();
    assert_eq!(quantile(&x, 0.95), 19.0);
    assert_eq!(quantile(&x, 1.0), 20.0);
    assert_eq!(quantile(&x, 0.0), 1.0);
    assert_eq!(quantile(&[3.0], 0.5), 3.0);
}

mod product {
    use super::common::toy_oracle::OracleJoint;
    use super::common::{factored, instance};
    use rademacher::bound::deviation::exact_deviation;
    use rademacher::domains::line_sense::ProductModel;
    use rademacher::model::check::{check_model, CheckConfig};
    use rademacher::model::{Explicit, Factored, Generative, Pomdp};
    use rademacher::rademacher::draw_training_set;
    use rademacher::rng::{stream, Purpose};

    #[test]
    fn one_group_product_is_the_joint_model() {
        let inst = instance(3, 4, 7);
        let p = ProductModel::new(&factored(&inst, 1));
        let j = OracleJoint::new(inst.clone());
        let mut init = Vec::new();
        p.initial_distribution(&mut init);
        let (mut a1, mut a2) = (Vec::new(), Vec::new());
        for (s, _) in init.iter().step_by(3) {
            for a in 0..p.num_actions() {
                assert!((p.expected_reward(s, a) - j.expected_reward(s, a)).abs() < 1e-12);
                p.observations(a, s, &mut a1);
                j.observations(a, s, &mut a2);
                assert_eq!(a1.len(), a2.len());
                for (x, y) in a1.iter().zip(&a2) {
                    assert_eq!(x.0, y.0);
                    assert!((x.1 - y.1).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn product_models_pass_the_checker_and_match_brute_force() {
        let cfg = CheckConfig {
            probe_states: 6,
            samples_per_pair: 3000,
            ..CheckConfig::default()
        };
        for m in [2, 4] {
            let inst = instance(4, 6, m as u64);
            let p = ProductModel::new(&factored(&inst, m));
            let r =
                check_model(&p, &cfg, &mut stream(1, Purpose::Validation, &[m as u64])).unwrap();
            assert!(r.passed(), "|C|={m}: {:?}", r.failures);
            // The joint reward is the sum of the factors' rewards.
            let s = p.initial_state(&mut stream(2, Purpose::Validation, &[]));
            let fm = factored(&inst, m);
            for a in 0..p.num_actions() {
                let sum: f64 = fm
                    .factors()
                    .iter()
                    .map(|f| {
                        let cells: Vec<usize> =
                            f.group().iter().map(|&o| s.values()[o] as usize).collect();
                        f.expected_reward(
                            &rademacher::domains::line_sense::cell_state(
                                *s.known() as usize,
                                &cells,
                            ),
                            a,
                        )
                    })
                    .sum();
                assert!((p.expected_reward(&s, a) - sum).abs() < 1e-12);
            }
        }
        let mut checked = 0;
        for (l, h, actions) in [
            (3, 0, vec![0, 2]),
            (3, 1, vec![0, 2, 3]),
            (4, 1, vec![1, 3]),
        ] {
            let inst = instance(2, l, 20 + l as u64);
            let p = ProductModel::new(&factored(&inst, 2));
            for &a in &actions {
                for n in [1, 4] {
                    let ts = draw_training_set(
                        &p,
                        0,
                        a,
                        n,
                        &mut stream(3, Purpose::Validation, &[a as u64, n as u64, h as u64]),
                    );
                    let exact = exact_deviation(&p, &ts, h, u64::MAX).unwrap();
                    let b = super::common::brute_deviation(&p, &ts, h);
                    assert!(
                        (exact - b).abs() <= 1e-9 * (1.0 + b),
                        "L={l} H={h} a={a} n={n}: {exact} vs {b}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked >= 10);
    }
}
