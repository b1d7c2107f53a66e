//! The claims of analysis/REPORT.md, checked at reduced scale. Each test names its claim.

use rademacher::domains::line_sense::GenParams;
use rademacher::experiment::bound::{from_estimate, BoundParams};
use rademacher::experiment::estimate::{
    generate_instances, run, EstimateParams, EstimateRecord, RunOptions, SupMode,
};
use rademacher::experiment::validate::{run as run_validate, ValidateParams};
use rademacher::figures::heatmap_data;
use rademacher::model::partition::Partition;
use rademacher::policy_tree::TreeDistribution;
use rademacher::rademacher::SigmaMode;
use std::sync::OnceLock;

const SEED: u64 = 7;

fn estimate(sup: SupMode) -> EstimateRecord {
    let gen = GenParams::default();
    let p = EstimateParams {
        samples: 20,
        sigma: SigmaMode::MonteCarlo { draws: 200 },
        sup,
        horizons: vec![0, 1, 2, 3],
        partitions: (1..=4)
            .map(|m| Partition::canonical(4, m).unwrap())
            .collect(),
        instances: 12,
        generation: Some(gen.clone()),
        instance_file: None,
        reward_scale: Default::default(),
    };
    let inst = generate_instances(&gen, 12, SEED).unwrap();
    run(
        &p,
        &inst,
        SEED,
        &RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap()
}

fn records() -> &'static (EstimateRecord, EstimateRecord) {
    static R: OnceLock<(EstimateRecord, EstimateRecord)> = OnceLock::new();
    R.get_or_init(|| {
        (
            estimate(SupMode::Sampled {
                trees: 200,
                distribution: TreeDistribution::NodeUniform,
            }),
            estimate(SupMode::Exact {
                max_nodes: 10_000_000,
            }),
        )
    })
}

fn row(r: &EstimateRecord, m: usize, h: usize) -> (f64, f64) {
    let s = r
        .summary
        .iter()
        .find(|s| s.factors == m && s.horizon == h)
        .unwrap();
    (s.r_hat_max_mean, s.std_err)
}

/// F1: R_hat increases with the horizon, for every |C| and both suprema.
#[test]
fn f1_rises_with_horizon() {
    let (s, e) = records();
    for r in [s, e] {
        for m in 1..=4 {
            for h in 1..=3 {
                // By more than 3 combined standard errors, not merely in sign.
                let (a, b) = (row(r, m, h), row(r, m, h - 1));
                let se = (a.1 * a.1 + b.1 * b.1).sqrt();
                assert!(a.0 - b.0 > 3.0 * se, "|C|={m} H={h}: {a:?} vs {b:?}");
            }
        }
    }
}

/// F2: at H = 0 the class is one function: every training set's estimate is within z SE of 0,
/// with z Bonferroni-corrected for the number of training sets (family-wise rate 1e-3).
#[test]
fn f2_zero_at_horizon_zero() {
    use statrs::distribution::{ContinuousCDF, Normal};
    let (s, _) = records();
    let sets: Vec<_> = s
        .results
        .iter()
        .filter(|u| u.horizon == 0)
        .flat_map(|u| &u.per_training_set)
        .collect();
    let z = Normal::standard().inverse_cdf(1.0 - 1e-3 / (2.0 * sets.len() as f64));
    for x in &sets {
        assert!(
            x.r_hat.abs() <= z * x.std_err,
            "{} ± {} (z = {z:.2})",
            x.r_hat,
            x.std_err
        );
    }
    // And the z-scores look like a standard normal sample: mean near 0, sd near 1.
    let zs: Vec<f64> = sets.iter().map(|x| x.r_hat / x.std_err).collect();
    let n = zs.len() as f64;
    let mean = zs.iter().sum::<f64>() / n;
    let sd = (zs.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() < 4.0 / n.sqrt(), "mean z {mean}");
    // The sample sd of n normal draws has standard error about 1/sqrt(2n).
    assert!((sd - 1.0).abs() < 6.0 / (2.0 * n).sqrt(), "sd of z {sd}");
}

/// F3: for H >= 1 the unfactored model exceeds the fully factored one by more than 4 SE, and the
/// means are ordered 1 > {2, 3} > 4 (2 and 3 are not separated).
#[test]
fn f3_ordered_by_factorisation() {
    let (s, e) = records();
    for r in [s, e] {
        for h in 1..=3 {
            let (a, b) = (row(r, 1, h), row(r, 4, h));
            assert!(a.0 - b.0 > 4.0 * (a.1 * a.1 + b.1 * b.1).sqrt(), "H={h}");
            for mid in [2, 3] {
                assert!(
                    row(r, 1, h).0 > row(r, mid, h).0 && row(r, mid, h).0 > row(r, 4, h).0,
                    "H={h} |C|={mid}"
                );
            }
        }
    }
}

/// F4 (Figure 2b/2c): f_pi varies more over trees under the unfactored model.
#[test]
fn f4_more_variation_unfactored() {
    let inst = generate_instances(&GenParams::default(), 8, SEED).unwrap();
    let d: Vec<f64> = inst
        .iter()
        .map(|i| {
            let spread = |p: &str| {
                heatmap_data(i, &Partition::parse(p, 4).unwrap(), 0, 3, 10, 20, SEED)
                    .unwrap()
                    .sd_mean()
            };
            spread("0,1,2,3") - spread("0/1/2/3")
        })
        .collect();
    // Paired over instances, by more than 3 standard errors, and larger on every instance.
    let (mean, se) = rademacher::stats::mean_se(d.iter().copied());
    assert!(mean > 3.0 * se, "unfactored - factored {mean} ± {se}");
    assert!(d.iter().all(|x| *x > 0.0), "{d:?}");
}

/// F5 (ours): the sampled supremum never exceeds the exact one, and understates the unfactored
/// class more than the fully factored one.
#[test]
fn f5_sampled_understates_more_when_unfactored() {
    let (s, e) = records();
    for (x, y) in s.results.iter().zip(&e.results) {
        for (a, b) in x.per_training_set.iter().zip(&y.per_training_set) {
            assert!(a.r_hat <= b.r_hat + 1e-9);
        }
    }
    // Per instance, exact / sampled at H = 3 for |C| = 1 and 4; the paired difference must be
    // above 3 standard errors.
    let ratio = |m: usize, i: usize| {
        let pick = |r: &EstimateRecord| {
            r.results
                .iter()
                .find(|u| u.factors == m && u.horizon == 3 && u.instance == i)
                .unwrap()
                .r_hat_max
        };
        pick(e) / pick(s)
    };
    let d: Vec<f64> = (0..12).map(|i| ratio(1, i) - ratio(4, i)).collect();
    let (mean, se) = rademacher::stats::mean_se(d.iter().copied());
    assert!(
        mean > 3.0 * se,
        "exact/sampled, |C| = 1 minus 4: {mean} ± {se}"
    );
}

fn bound_rows(h: usize, eps: f64) -> Vec<rademacher::experiment::bound::BoundRow> {
    let (_, e) = records();
    let params = BoundParams {
        ns: vec![1000],
        delta: 0.05,
        target_error: Some(eps),
        horizon: Some(h),
        count_agent_cell: false,
        from: None,
        numbers: None,
    };
    from_estimate(e, &params).unwrap()
}

/// T1: K grows exponentially with the objects represented jointly: 10^4 unfactored, 40 fully
/// factored.
#[test]
fn t1_k_states() {
    let rows = bound_rows(2, 20.0);
    let k: Vec<f64> = rows.iter().map(|r| r.k_states).collect();
    assert_eq!(k, vec![10_000.0, 200.0, 120.0, 40.0]);
}

/// T2: under Eq. (7), factoring lowers the samples needed for a target error; under the
/// per-factor form (the paper's argument made explicit, not valid for M_C's class) it does not.
#[test]
fn t2_samples_needed() {
    let rows = bound_rows(2, 20.0);
    let n = |i: usize, pf: bool| {
        let v = if pf {
            rows[i].per_factor.unwrap()
        } else {
            rows[i].paper
        };
        v.n_for_target.unwrap()
    };
    // By a factor, not merely in sign (full scale: 4.9x fewer under Eq. (7) fully factored,
    // 1.56x more under the per-factor form).
    let (a, b) = (n(0, false) as f64, n(3, false) as f64);
    assert!(a > 2.0 * b, "Eq. 7: {a} vs {b}");
    let (a, b) = (n(0, true) as f64, n(3, true) as f64);
    assert!(b > 1.2 * a, "per-factor: {a} vs {b}");
}

/// T3: the joint-class forms cover the joint deviation (exceedance at most delta, up to the
/// binomial interval), and the variance-sensitive one is tight at n = 1000: within 10x of the 95th
/// percentile of the joint deviation (a claim that fails if the bound is loose or the deviation
/// is small). T4: the joint deviation exceeds Eq. (7)'s complexity term alone in most trials
/// once the model is factored, and in a minority of trials unfactored.
#[test]
fn t3_t4_validation() {
    let inst = generate_instances(&GenParams::default(), 1, SEED)
        .unwrap()
        .remove(0);
    let p = ValidateParams {
        ns: vec![20, 1000],
        trials: 30,
        delta: 0.05,
        horizon: 2,
        partitions: vec![
            Partition::canonical(4, 1).unwrap(),
            Partition::canonical(4, 4).unwrap(),
        ],
        sigma_draws: 100,
        count_agent_cell: false,
        max_nodes: 10_000_000,
        instance_file: None,
    };
    let rec = run_validate(
        &p,
        &rademacher::domains::spec::DomainSpec::Toy(inst.clone()),
        SEED,
        &rademacher::experiment::runner::RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    use rademacher::bound::joint::JointForm;
    use rademacher::experiment::validate::Variant;
    for r in &rec.rows {
        // Each valid form covers at delta on these trials (at most floor(delta T) exceeded:
        // c_min <= 1), and at n = 1000 its slack is in a window around the full-scale record's
        // (validate.json: Bernstein 4.2 to 6.3, worst range 11.2 to 15.3 over |C| = 1..4), so a
        // form off by a factor of 2 either way fails here.
        for c in r.joint.coverage.iter().filter(|c| c.valid_for_joint_class) {
            let c_min = c.calibration.c_min.expect("finite bounds");
            assert!(
                c_min <= 1.0,
                "|C|={} n={} {:?}: exceeded {} of {} (c_min {c_min})",
                r.factors,
                r.n,
                c.variant,
                c.exceeded,
                c.trials
            );
            if r.n == 1000 {
                let slack = c.calibration.slack.expect("positive c_min");
                let window = match c.variant {
                    Variant::Joint(JointForm::Bernstein) => 3.0..9.0,
                    _ => 7.0..25.0,
                };
                assert!(
                    window.contains(&slack),
                    "|C|={} {:?}: slack {slack} outside {window:?}",
                    r.factors,
                    c.variant
                );
            }
        }
        let bern = r
            .joint
            .coverage_of(Variant::Joint(JointForm::Bernstein))
            .unwrap();
        if r.n == 1000 {
            let ratio = bern
                .ratio_to_p95
                .expect("the deviation's p95 is positive at n = 1000");
            assert!(ratio < 10.0, "|C|={}: {ratio}", r.factors);
        }
        let above = r.joint.exceedance_complexity_only.paper;
        if r.factors == 4 {
            assert!(above > 0.5, "n={} {above}", r.n);
        } else {
            assert!(above < 0.5, "n={} {above}", r.n);
        }
    }
}

/// F3, revised (equal reward scale, ours): once every factor's reward range is the unfactored
/// model's, factoring does not shrink R_hat; the fully factored model's exceeds the unfactored
/// one's by more than 3 paired standard errors at every H >= 1 (exact supremum).
#[test]
fn f3_equal_scale_factoring_does_not_shrink_r_hat() {
    use rademacher::domains::line_sense::RewardScale;
    let gen = GenParams::default();
    let inst = generate_instances(&gen, 12, SEED).unwrap();
    let p = EstimateParams {
        samples: 20,
        sigma: SigmaMode::MonteCarlo { draws: 200 },
        sup: SupMode::Exact {
            max_nodes: 10_000_000,
        },
        horizons: vec![1, 2, 3],
        partitions: vec![
            Partition::canonical(4, 1).unwrap(),
            Partition::canonical(4, 4).unwrap(),
        ],
        instances: 12,
        generation: Some(gen),
        instance_file: None,
        reward_scale: RewardScale::Equal,
    };
    let opts = RunOptions {
        quiet: true,
        ..Default::default()
    };
    let rec = run(&p, &inst, SEED, &opts).unwrap();
    for h in 1..=3 {
        let at = |m: usize| -> Vec<f64> {
            rec.results
                .iter()
                .filter(|u| u.factors == m && u.horizon == h)
                .map(|u| u.r_hat_max)
                .collect()
        };
        let d: Vec<f64> = at(4).iter().zip(at(1)).map(|(f, u)| f - u).collect();
        let (mean, se) = rademacher::stats::mean_se(d.into_iter());
        assert!(mean > 3.0 * se, "H={h}: {mean} ± {se}");
    }
}

/// F4, revised (ours): divided by each model's own one-step reward range, f_pi does not vary
/// more over trees under the unfactored model. Over 20 instances at H = 4 (the figure's
/// horizon), the fully factored model's normalised spread is larger by more than 2 paired SE
/// with the figure's seed (1), and not smaller by 2 SE with a second seed (7). Run with
/// `--nocapture` for the numbers the REPORT quotes.
#[test]
fn f4_equal_scale_no_more_variation_unfactored() {
    use rademacher::model::{Explicit, Factored};
    use std::sync::Arc;
    for (seed, margin) in [(1u64, 2.0), (7, -2.0)] {
        let inst = generate_instances(&GenParams::default(), 20, seed).unwrap();
        let mut raw = (0.0, 0.0);
        let d: Vec<f64> = inst
            .iter()
            .map(|i| {
                let spread = |p: &str| {
                    let part = Partition::parse(p, 4).unwrap();
                    let m = Arc::new(i.clone()).factored(&part).unwrap();
                    let (lo, hi) = m.factors()[0].reward_bounds();
                    let s = heatmap_data(i, &part, 0, 4, 10, 20, seed)
                        .unwrap()
                        .sd_mean();
                    (s, s / (hi - lo))
                };
                let (u, f) = (spread("0,1,2,3"), spread("0/1/2/3"));
                raw = (raw.0 + u.1 / 20.0, raw.1 + f.1 / 20.0);
                f.1 - u.1
            })
            .collect();
        let wins = d.iter().filter(|x| **x > 0.0).count();
        let (mean, se) = rademacher::stats::mean_se(d.into_iter());
        println!(
            "seed {seed}: normalised spread unfactored {:.4}, factored {:.4}; paired difference {mean:.4} ± {se:.4} (z = {:.1}), factored larger on {wins}/20",
            raw.0,
            raw.1,
            mean / se
        );
        assert!(mean > margin * se, "seed {seed}: {mean} ± {se}");
    }
}

/// F3, normalised by the reward's standard deviation (ours): dividing each `R_hat_{i,a}` by the
/// standard deviation of factor `i`'s one-step reward under `a` does not restore the paper's
/// ordering. The fully factored model minus the unfactored one, paired over instances, is not
/// below -2 paired SE for the max or the mean over `(i, a)` at any H >= 1 (the raw `R_hat`
/// has it below by more than 4 SE, `f3_ordered_by_factorisation`). Run with `--nocapture` for
/// the numbers.
#[test]
fn f3_sd_normalised_factoring_does_not_shrink() {
    use rademacher::experiment::normalise::normalisation_table;
    let (_, exact) = records();
    let t = normalisation_table(exact).unwrap();
    for h in 1..=3 {
        let row = t
            .rows
            .iter()
            .find(|r| r.partition.len() == 4 && r.horizon == h)
            .unwrap();
        for (what, d) in [
            ("max", row.sd_max_vs_unfactored.unwrap()),
            ("mean", row.sd_mean_vs_unfactored.unwrap()),
        ] {
            println!(
                "H={h} {what}: {:.3} ± {:.3} (z {:.1}, larger on {} of {})",
                d.difference.mean, d.difference.std_err, d.z, d.larger, d.instances
            );
            assert!(d.z > -2.0, "H={h} {what}: z = {}", d.z);
        }
    }
}
