//! The analysis on Rock Sample, through the models derived from its domain statement: the exact
//! supremum and the exact joint deviation against enumeration over all trees (RS(3,2), H <= 2),
//! and the derived factor and product models against the model checker.

mod common;

use rademacher::bound::deviation::exact_deviation;
use rademacher::domains::rock_sample::RockSample;
use rademacher::model::check::{check_model, CheckConfig};
use rademacher::model::object::{Factorisation, ProductModel, RewardScale};
use rademacher::model::partition::Partition;
use rademacher::model::{Explicit, Factored, Pomdp};
use rademacher::rademacher::exact::exact_sup;
use rademacher::rademacher::{draw_training_set, SignDraws};
use rademacher::rng::{stream, Purpose};
use std::sync::Arc;

fn rs(seed: u64) -> Arc<RockSample> {
    Arc::new(RockSample::new(3, 2, false, seed).unwrap())
}

fn factorisation(d: &Arc<RockSample>, m: usize) -> Factorisation<RockSample> {
    Factorisation::new(
        d.clone(),
        &Partition::canonical(2, m).unwrap(),
        RewardScale::Split,
    )
    .unwrap()
}

/// The exact supremum over all trees equals the max over enumerated trees, for every one of
/// the 2^6 sign vectors, on every factor of both factorisations of RS(3,2), H = 0..2.
#[test]
fn exact_supremum_equals_enumeration_on_rock_sample() {
    let mut checked = 0;
    for seed in 0..2u64 {
        let d = rs(seed);
        for m in [1, 2] {
            let fm = factorisation(&d, m);
            for (i, f) in fm.factors().iter().enumerate() {
                for h in 0..=2 {
                    for a in 0..f.num_actions() {
                        let mut rng = stream(
                            seed,
                            Purpose::TrainingSet,
                            &[m as u64, i as u64, a as u64, h as u64],
                        );
                        let ts = draw_training_set(f, i, a, 6, &mut rng);
                        let signs = SignDraws::exhaustive(6).unwrap();
                        let brute = common::max_per_draw(&common::tree_f_values(f, &ts, h), &signs);
                        let (exact, _) = exact_sup(f, &ts, h, &signs, u64::MAX).unwrap();
                        for (b, e) in brute.iter().zip(&exact) {
                            assert!(
                                (b - e).abs() <= 1e-9 * (1.0 + b.abs()),
                                "seed {seed} |C|={m} factor {i} H={h} a={a}: brute {b} exact {e}"
                            );
                        }
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked >= 100, "{checked}");
}

/// The exact joint deviation `max over trees |Q_hat - Q|` of the product model equals the
/// enumeration, for both factorisations, H = 0..2 and n = 1, 4.
#[test]
fn exact_deviation_equals_enumeration_on_rock_sample() {
    let mut checked = 0;
    for seed in 0..2u64 {
        let d = rs(seed);
        for m in [1, 2] {
            let p = ProductModel::new(&factorisation(&d, m));
            for h in 0..=2 {
                for a in 0..p.num_actions() {
                    for n in [1, 4] {
                        let ts = draw_training_set(
                            &p,
                            0,
                            a,
                            n,
                            &mut stream(
                                seed,
                                Purpose::Validation,
                                &[m as u64, a as u64, n as u64, h as u64],
                            ),
                        );
                        let exact = exact_deviation(&p, &ts, h, u64::MAX).unwrap();
                        let b = common::brute_deviation(&p, &ts, h);
                        assert!(
                            (exact - b).abs() <= 1e-9 * (1.0 + b),
                            "seed {seed} |C|={m} H={h} a={a} n={n}: {exact} vs {b}"
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked >= 100, "{checked}");
}

/// Every derived Rock Sample model (factors of every factorisation of RS(4,3), and their
/// products) agrees with its own sampler.
#[test]
fn derived_rock_sample_models_pass_the_checker() {
    let d = Arc::new(RockSample::new(4, 3, false, 2).unwrap());
    let cfg = CheckConfig {
        probe_states: 6,
        max_walk: 5,
        samples_per_pair: 3000,
        ..CheckConfig::default()
    };
    for m in 1..=3 {
        let fm = Factorisation::new(
            d.clone(),
            &Partition::canonical(3, m).unwrap(),
            RewardScale::Split,
        )
        .unwrap();
        for (i, f) in fm.factors().iter().enumerate() {
            let r = check_model(
                f,
                &cfg,
                &mut stream(4, Purpose::Validation, &[m as u64, i as u64]),
            )
            .unwrap();
            assert!(
                r.passed(),
                "|C|={m} factor {i}: {:?}",
                &r.failures[..r.failures.len().min(3)]
            );
        }
        let p = ProductModel::new(&fm);
        let r = check_model(&p, &cfg, &mut stream(5, Purpose::Validation, &[m as u64])).unwrap();
        assert!(
            r.passed(),
            "|C|={m} product: {:?}",
            &r.failures[..r.failures.len().min(3)]
        );
        // Rewards: the factors' expected rewards add up to the joint model's, state by state.
        let joint = Factorisation::new(
            d.clone(),
            &Partition::canonical(3, 1).unwrap(),
            RewardScale::Split,
        )
        .unwrap();
        let mut init = Vec::new();
        joint.factors()[0].initial_distribution(&mut init);
        let cells = (0..4u8).flat_map(|x| (0..4u8).map(move |y| (x, y)));
        let states: Vec<_> = cells
            .flat_map(|(x, y)| {
                init.iter().map(move |(s, _)| {
                    s.with_known(rademacher::domains::rock_sample::Robot {
                        x,
                        y,
                        exited: false,
                        collected: 0,
                    })
                })
            })
            .collect();
        for s in &states {
            for a in 0..p.num_actions() {
                let (x, y) = (
                    p.expected_reward(s, a),
                    joint.factors()[0].expected_reward(s, a),
                );
                assert!((x - y).abs() < 1e-12, "|C|={m} a={a}: {x} vs {y}");
            }
        }
    }
}
