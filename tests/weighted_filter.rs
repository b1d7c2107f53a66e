//! The weighted particle filter (`--filter weighted`, ours): it converges to the exact Bayes
//! filter as particles grow, and a zero total weight never divides.

use rademacher::domains::rock_sample::{RockSample, EAST};
use rademacher::domains::tiger::{Tiger, LISTEN};
use rademacher::model::{Generative, ObjectFactored};
use rademacher::params::ParamGuard;
use rademacher::planner::belief::{Belief, ObjectBelief};
use rademacher::planner::weighted::Weighted;
use rademacher::planner::{Budget, Deprivation, Filter, SearchParams};
use rademacher::rng::{stream, Purpose};
use rademacher::stats::mean_se;
use rand::RngExt;

/// Seeds per particle count.
const SEEDS: u64 = 120;

fn weighted(particles: usize, rule: Deprivation, transforms: Option<usize>) -> SearchParams {
    let mut p = SearchParams::new(Budget::Sims(particles as u64));
    p.filter = Filter::Weighted {
        ess_threshold: Filter::ESS_THRESHOLD,
    };
    p.on_deprivation = rule;
    p.transforms = transforms;
    p
}

/// The mean over objects of the total variation between the weighted filter's marginals and
/// the exact ones (OO-POMCP's factored belief, which `tests/planners.rs` checks against the
/// joint Bayes update), after 20 random legal steps of RS(5,4) from seed `seed`.
fn marginal_tv(particles: usize, seed: u64) -> f64 {
    let m = RockSample::new(5, 4, false, 9).unwrap().joint_model();
    let size = m.model().domain().size();
    let p = weighted(particles, Deprivation::Reference, None)
        .check()
        .unwrap();
    let mut rng = stream(seed, Purpose::Validation, &[particles as u64]);
    let mut exact = ObjectBelief::initial(&m, &mut rng);
    let mut w = Weighted::initial(&m, particles, &mut rng);
    let mut truth = m.true_initial_state(&mut rng);
    let mut legal = Vec::new();
    let mut steps = 0;
    while steps < 20 {
        m.legal_actions(&truth, &mut legal);
        let a = legal[rng.random_range(0..legal.len())];
        if a == EAST && truth.known().x as usize + 1 == size {
            continue; // keep the episode going
        }
        let step = m.step(&truth, a, &mut rng);
        exact.track(&m, a, &step.obs);
        let info = w.track(&m, a, &step.obs, &p, &mut rng);
        assert!(
            !info.exhausted && !info.fallback,
            "noisy checks never zero the weight"
        );
        let total: f64 = w.weights.iter().sum();
        assert!((total - 1.0).abs() < 1e-9, "weights sum to {total}");
        truth = step.next;
        steps += 1;
    }
    let q = w.object_marginals(&m);
    let tv: f64 = (exact.marginals.iter().zip(&q))
        .map(|(e, q)| 0.5 * e.iter().zip(q).map(|(a, b)| (a - b).abs()).sum::<f64>())
        .sum();
    tv / m.num_objects() as f64
}

/// Oracle: the exact Bayes filter. The marginal TV shrinks as the particles grow, about as
/// `1 / sqrt(N)` (measured over 60 seeds: 0.059, 0.015, 0.0064, 0.0042, 0.0027, 0.0013 at 30
/// to 10,000 particles), so 33 times the particles should cut it about sixfold. Asserted over
/// 120 seeds: the mean TV at 10,000 particles is below half that at 300 by more than three
/// combined standard errors, and below 0.003. Adding the transforms at every resampling
/// (planted once) gave 0.0108 at 10,000 and failed.
#[test]
fn weighted_filter_converges_to_the_exact_bayes_filter() {
    let at = |n: usize| mean_se((0..SEEDS).map(|seed| marginal_tv(n, seed)));
    let (small, small_se) = at(300);
    let (large, large_se) = at(10_000);
    let gap = small / 2.0 - large;
    let se = (small_se * small_se / 4.0 + large_se * large_se).sqrt();
    assert!(
        gap > 3.0 * se,
        "TV {small:.4} ± {small_se:.4} at 300 particles, {large:.4} ± {large_se:.4} at 10000"
    );
    assert!(
        large < 0.003,
        "TV {large:.4} ± {large_se:.4} at 10000 particles"
    );
}

/// A reading no particle can have produced: Tiger with a perfect ear, every particle on the
/// left door, the agent hears the right. The total weight is 0, and the filter never divides
/// by it: the transforms (Tiger's: the other door) take over; without transforms the
/// reference rule empties the belief (the agent stops searching) and the rescue keeps the
/// prediction, each reported.
#[test]
fn a_zero_total_weight_is_a_deprivation_never_a_division() {
    let tiger = Tiger {
        accuracy: 1.0,
        ..Tiger::default()
    };
    let heard_right = 1u8;
    let pinned = |m: &Tiger| {
        let mut b = Weighted::initial(m, 50, &mut stream(1, Purpose::Validation, &[]));
        b.pin(m, &0);
        b
    };
    let mut rng = stream(2, Purpose::Validation, &[]);

    let p = weighted(50, Deprivation::Reference, None).check().unwrap();
    let mut b = pinned(&tiger);
    let info = b.track(&tiger, LISTEN, &heard_right, &p, &mut rng);
    assert!(info.deprived && !info.exhausted && !info.fallback);
    assert_eq!(b.states.len(), p.transform_count());
    assert!(
        b.states.iter().all(|&s| s == 1),
        "the transforms move the tiger"
    );
    assert_eq!(b.object_marginals(&tiger)[0], vec![0.0, 1.0]);

    let p = weighted(50, Deprivation::Reference, Some(0))
        .check()
        .unwrap();
    let mut b = pinned(&tiger);
    let info = b.track(&tiger, LISTEN, &heard_right, &p, &mut rng);
    assert!(info.deprived && info.exhausted && b.states.is_empty());

    let p = weighted(50, Deprivation::Rescue, Some(0)).check().unwrap();
    let mut b = pinned(&tiger);
    let info = b.track(&tiger, LISTEN, &heard_right, &p, &mut rng);
    assert!(info.deprived && info.fallback && !info.exhausted);
    assert_eq!(b.states.len(), 50);
    assert!(b
        .weights
        .iter()
        .all(|w| w.is_finite() && (w - 0.02).abs() < 1e-12));
}

/// Resampling returns the set to the particle budget, and a threshold outside (0, 1] is
/// refused in one line naming it.
#[test]
fn resampling_holds_the_budget_and_the_threshold_is_checked() {
    let m = RockSample::new(5, 4, false, 9).unwrap().joint_model();
    let mut p = weighted(200, Deprivation::Reference, None);
    p.filter = Filter::Weighted { ess_threshold: 1.0 };
    let p = p.check().unwrap();
    let mut rng = stream(3, Purpose::Validation, &[]);
    let mut b = Weighted::initial(&m, 200, &mut rng);
    let s = m.true_initial_state(&mut rng);
    let check = rademacher::domains::rock_sample::CHECK;
    let step = m.step(&s, check, &mut rng);
    b.track(&m, check, &step.obs, &p, &mut rng);
    assert_eq!(b.states.len(), 200, "resampled to the budget");
    for bad in [0.0, -0.5, 1.5, f64::NAN] {
        let mut q = weighted(200, Deprivation::Reference, None);
        q.filter = Filter::Weighted { ess_threshold: bad };
        let e = q.check().unwrap_err().to_string();
        assert!(e.contains("ess_threshold") && e.contains("(0, 1]"), "{e}");
    }
}

/// DESPOT's filter, as the reference's `ParticleBelief` keeps it on Rock Sample: it starts
/// from every rock configuration at its prior weight (16 on RS(5,4), copied to 4,096
/// particles), so until it first resamples it *is* the exact Bayes filter; it resamples only
/// when the effective sample size falls below half, so some reading leaves it weighted; and
/// a resampling returns to 4,096. Planted once each: a threshold of 1 (resample at every
/// reading) failed the second check, 4,096 prior draws instead of the support the first.
#[test]
fn despot_filter_is_exact_until_it_resamples_below_half() {
    let m = RockSample::new(5, 4, false, 9).unwrap().joint_model();
    let size = m.model().domain().size();
    let mut p = SearchParams::new(Budget::Sims(100));
    p.despot = Some(rademacher::planner::despot::DespotParams::default());
    let p = p.check().unwrap();
    let (mut exact_steps, mut weighted_steps, mut resamples) = (0, 0, 0);
    for seed in 0..8 {
        let mut rng = stream(seed, Purpose::Validation, &[4]);
        let mut w = Weighted::prior(&m, 1000, &mut rng);
        assert_eq!(w.states.len(), 4096, "16 configurations, split to 4096");
        let mut exact = ObjectBelief::initial(&m, &mut rng);
        let mut truth = m.true_initial_state(&mut rng);
        let (mut legal, mut steps, mut resampled) = (Vec::new(), 0, false);
        while steps < 30 {
            m.legal_actions(&truth, &mut legal);
            let a = legal[rng.random_range(0..legal.len())];
            if a == EAST && truth.known().x as usize + 1 == size {
                continue;
            }
            let step = m.step(&truth, a, &mut rng);
            exact.track(&m, a, &step.obs);
            let info = w.track(&m, a, &step.obs, &p, &mut rng);
            assert!(!info.deprived, "noisy checks never zero the weight");
            if info.resampled {
                resamples += 1;
                resampled = true;
                assert_eq!(w.states.len(), 4096, "resampled to the start's count");
            } else {
                let ess = w.effective_size();
                assert!(ess >= 0.5 * w.states.len() as f64, "ESS {ess} kept");
                if ess < w.states.len() as f64 - 1e-6 {
                    weighted_steps += 1;
                }
            }
            if !resampled {
                exact_steps += 1;
                let q = w.object_marginals(&m);
                for (e, q) in exact.marginals.iter().zip(&q) {
                    for (x, y) in e.iter().zip(q) {
                        assert!((x - y).abs() < 1e-9, "seed {seed}: {x} exact, {y} kept");
                    }
                }
            }
            truth = step.next;
            steps += 1;
        }
    }
    assert!(exact_steps >= 16, "{exact_steps} steps before a resampling");
    assert!(weighted_steps > 0, "no reading was kept weighted");
    assert!(resamples > 0, "no resampling in 8 runs");
}
