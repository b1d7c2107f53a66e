//! The estimate driver: the H = 0 null, the shape of Figure 2a at reduced scale, resuming.

use rademacher::domains::line_sense::GenParams;
use rademacher::experiment::estimate::{
    generate_instances, run, EstimateParams, RunOptions, SupMode,
};
use rademacher::model::partition::Partition;
use rademacher::policy_tree::TreeDistribution;
use rademacher::rademacher::SigmaMode;

fn params(instances: usize, horizons: Vec<usize>, ms: &[usize], sup: SupMode) -> EstimateParams {
    EstimateParams {
        samples: 20,
        sigma: SigmaMode::MonteCarlo { draws: 300 },
        sup,
        horizons,
        partitions: ms
            .iter()
            .map(|&m| Partition::canonical(4, m).unwrap())
            .collect(),
        instances,
        generation: Some(GenParams::default()),
        instance_file: None,
        reward_scale: Default::default(),
    }
}

const SAMPLED: SupMode = SupMode::Sampled {
    trees: 300,
    distribution: TreeDistribution::NodeUniform,
};

/// At H = 0 the class holds one function, so every training set's estimate is within 4
/// standard errors of 0.
#[test]
fn horizon_zero_is_null() {
    for sup in [
        SAMPLED,
        SupMode::Exact {
            max_nodes: 1_000_000,
        },
    ] {
        let p = params(3, vec![0], &[1, 2, 3, 4], sup);
        let inst = generate_instances(p.generation.as_ref().unwrap(), 3, 9).unwrap();
        let rec = run(
            &p,
            &inst,
            9,
            &RunOptions {
                quiet: true,
                ..Default::default()
            },
        )
        .unwrap();
        let mut n = 0;
        for u in &rec.results {
            for s in &u.per_training_set {
                assert!(s.std_err > 0.0);
                assert!(
                    s.r_hat.abs() <= 4.0 * s.std_err,
                    "{} ± {}",
                    s.r_hat,
                    s.std_err
                );
                assert_eq!(s.tree_count_log10, 0.0);
                assert_eq!(s.massart_bound, 0.0);
                n += 1;
            }
        }
        assert_eq!(n, 3 * 6 * (1 + 2 + 3 + 4));
    }
}

/// Figure 2a's shape: R_hat rises with H for every |C|, and for H >= 1 the unfactored model
/// exceeds the fully factored one by more than 4 standard errors of the difference.
#[test]
fn figure_2a_shape_at_reduced_scale() {
    for sup in [
        SAMPLED,
        SupMode::Exact {
            max_nodes: 10_000_000,
        },
    ] {
        // The paper's 20 instances; fewer sign draws and trees, and H <= 3, keep it quick.
        let mut p = params(20, vec![0, 1, 2, 3], &[1, 4], sup);
        p.sigma = SigmaMode::MonteCarlo { draws: 200 };
        let inst = generate_instances(p.generation.as_ref().unwrap(), 20, 2019).unwrap();
        let rec = run(
            &p,
            &inst,
            2019,
            &RunOptions {
                quiet: true,
                ..Default::default()
            },
        )
        .unwrap();
        let row = |m: usize, h: usize| {
            rec.summary
                .iter()
                .find(|s| s.factors == m && s.horizon == h)
                .unwrap()
        };
        for m in [1, 4] {
            for h in 1..=3 {
                assert!(
                    row(m, h).r_hat_max_mean > row(m, h - 1).r_hat_max_mean,
                    "{sup:?}: |C|={m} does not rise from H={} to H={h}",
                    h - 1
                );
            }
        }
        for h in 1..=3 {
            let (a, b) = (row(1, h), row(4, h));
            let se = (a.std_err.powi(2) + b.std_err.powi(2)).sqrt();
            assert!(
                a.r_hat_max_mean - b.r_hat_max_mean > 4.0 * se,
                "{sup:?} H={h}: |C|=1 {} vs |C|=4 {} (se {se})",
                a.r_hat_max_mean,
                b.r_hat_max_mean
            );
        }
    }
}

/// The exact supremum is never below the sampled one on the same training sets and signs.
#[test]
fn exact_dominates_sampled() {
    let inst = generate_instances(&GenParams::default(), 2, 4).unwrap();
    let a = run(
        &params(2, vec![1, 2, 3], &[1, 2, 3, 4], SAMPLED),
        &inst,
        4,
        &RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    let b = run(
        &params(
            2,
            vec![1, 2, 3],
            &[1, 2, 3, 4],
            SupMode::Exact {
                max_nodes: 10_000_000,
            },
        ),
        &inst,
        4,
        &RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    for (x, y) in a.results.iter().zip(&b.results) {
        for (s, e) in x.per_training_set.iter().zip(&y.per_training_set) {
            assert!(
                s.r_hat <= e.r_hat + 1e-9,
                "sampled {} > exact {}",
                s.r_hat,
                e.r_hat
            );
        }
    }
}

/// A run resumed from a partial record gives exactly the record of an uninterrupted run.
#[test]
fn resume_reproduces_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("est.json");
    let p = params(2, vec![0, 1, 2], &[1, 4], SAMPLED);
    let inst = generate_instances(p.generation.as_ref().unwrap(), 2, 3).unwrap();
    let full = run(
        &p,
        &inst,
        3,
        &RunOptions {
            json: Some(&path),
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    let on_disk = std::fs::read_to_string(&path).unwrap();
    let mut partial = full.clone();
    partial
        .results
        .retain(|u| u.instance == 0 && u.horizon != 1);
    partial.complete = false;
    let resumed = run(
        &p,
        &inst,
        3,
        &RunOptions {
            json: Some(&path),
            resume: Some(&partial),
            shard: None,
            quiet: true,
        },
    )
    .unwrap();
    assert_eq!(resumed, full);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), on_disk);
    assert!(full.complete && full.units_done == full.units_total);
    // A record from another seed is refused.
    let err = run(
        &p,
        &inst,
        4,
        &RunOptions {
            resume: Some(&full),
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("seed 3"), "{err}");
}

/// The equal-range option multiplies factor `i`'s whole reward by `B / B_i`, and `f_pi` is
/// linear in the rewards, so every training set's estimate is the split one times `B / B_i`
/// (same samples, signs and trees), and the factor ranges all become `B`.
#[test]
fn equal_reward_scale_is_the_split_estimate_times_b_over_b_i() {
    use rademacher::domains::line_sense::RewardScale;
    use rademacher::experiment::normalise::{normalisation_table, normalised_max};
    for sup in [
        SAMPLED,
        SupMode::Exact {
            max_nodes: 1_000_000,
        },
    ] {
        let split = params(2, vec![1, 2], &[1, 2, 4], sup);
        let equal = EstimateParams {
            reward_scale: RewardScale::Equal,
            ..split.clone()
        };
        let inst = generate_instances(split.generation.as_ref().unwrap(), 2, 5).unwrap();
        let opts = RunOptions {
            quiet: true,
            ..Default::default()
        };
        let a = run(&split, &inst, 5, &opts).unwrap();
        let b = run(&equal, &inst, 5, &opts).unwrap();
        let mut checked = 0;
        for (ua, ub) in a.results.iter().zip(&b.results) {
            let big_b = ua.reward_range;
            for r in &ub.factor_reward_ranges {
                assert!((r - big_b).abs() <= 1e-12 * big_b, "{r} vs {big_b}");
            }
            for (sa, sb) in ua.per_training_set.iter().zip(&ub.per_training_set) {
                let c = big_b / ua.factor_reward_ranges[sa.factor];
                assert!(
                    (sb.r_hat - c * sa.r_hat).abs() <= 1e-9 * (1.0 + sb.r_hat.abs()),
                    "{} vs {} x {}",
                    sb.r_hat,
                    c,
                    sa.r_hat
                );
                checked += 1;
            }
            if ua.factors == 1 {
                assert_eq!(ua.per_training_set, ub.per_training_set);
            }
        }
        assert!(checked > 30);
        // The normalised panel of the split run is the equal run divided by B, unit by unit.
        for (ua, ub) in a.results.iter().zip(&b.results) {
            let lhs = normalised_max(ua) * ua.reward_range;
            assert!(
                (lhs - ub.r_hat_max).abs() <= 1e-9 * (1.0 + ub.r_hat_max),
                "{lhs} vs {}",
                ub.r_hat_max
            );
        }
        // Both normalisations are scale-free: the split and equal runs give the same table.
        let (ta, tb) = (
            normalisation_table(&a).unwrap(),
            normalisation_table(&b).unwrap(),
        );
        assert_eq!(ta.rows.len(), tb.rows.len());
        for (ra, rb) in ta.rows.iter().zip(&tb.rows) {
            for (x, y) in [
                (ra.range_max.mean, rb.range_max.mean),
                (ra.range_mean.mean, rb.range_mean.mean),
                (ra.sd_max.mean, rb.sd_max.mean),
                (ra.sd_mean.mean, rb.sd_mean.mean),
            ] {
                assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "{x} vs {y}");
            }
        }
    }
}
