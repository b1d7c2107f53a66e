//! Criterion benches of the estimator's kernels and of whole units, on the paper's domain
//! (n = 4, L = 10, k = 20, S = 1000, P = 1000).

use criterion::{criterion_group, criterion_main, Criterion};
use rademacher::domains::line_sense::{GenParams, LineSense};
use rademacher::experiment::estimate::{estimate_unit_on, EstimateParams, SupMode};
use rademacher::model::partition::Partition;
use rademacher::model::Factored;
use rademacher::policy_tree::{TreeDistribution, TreeSampler};
use rademacher::rademacher::exact::exact_sup;
use rademacher::rademacher::sampled::{column_max, f_matrix};
use rademacher::rademacher::{draw_training_set, SigmaMode, SignDraws};
use rademacher::rng::{stream, Purpose};
use std::hint::black_box;
use std::sync::Arc;

fn instance() -> Arc<LineSense> {
    Arc::new(
        LineSense::generate(
            &GenParams::default(),
            &mut stream(1, Purpose::Instance, &[0]),
        )
        .unwrap(),
    )
}

fn kernels(c: &mut Criterion) {
    let inst = instance();
    let mut g = c.benchmark_group("training_set");
    g.sample_size(20);
    for m in [1, 4] {
        let model = inst.factored(&Partition::canonical(4, m).unwrap()).unwrap();
        let f = &model.factors()[0];
        let ts = draw_training_set(f, 0, 2, 20, &mut stream(1, Purpose::TrainingSet, &[]));
        let signs = SignDraws::monte_carlo(20, 1000, &mut stream(1, Purpose::Signs, &[])).unwrap();
        for h in [2, 4] {
            let sampler = TreeSampler::new(f, h, TreeDistribution::NodeUniform);
            g.bench_function(format!("f_matrix P=1000 |C|={m} H={h}"), |b| {
                b.iter(|| black_box(f_matrix(f, &ts, h, &sampler, 0..1000u64)))
            });
            let fm = f_matrix(f, &ts, h, &sampler, 0..1000u64);
            g.bench_function(format!("column_max S=1000 |C|={m} H={h}"), |b| {
                b.iter(|| black_box(column_max(&fm, &signs)))
            });
            g.bench_function(format!("exact_sup S=1000 |C|={m} H={h}"), |b| {
                b.iter(|| black_box(exact_sup(f, &ts, h, &signs, u64::MAX).unwrap()))
            });
        }
    }
    g.finish();
}

fn units(c: &mut Criterion) {
    let inst = instance();
    let mut g = c.benchmark_group("unit");
    g.sample_size(10);
    for (name, sup) in [
        (
            "sampled",
            SupMode::Sampled {
                trees: 1000,
                distribution: TreeDistribution::NodeUniform,
            },
        ),
        (
            "exact",
            SupMode::Exact {
                max_nodes: u64::MAX,
            },
        ),
    ] {
        let params = EstimateParams {
            samples: 20,
            sigma: SigmaMode::MonteCarlo { draws: 1000 },
            sup,
            horizons: vec![4],
            partitions: vec![Partition::canonical(4, 1).unwrap()],
            instances: 1,
            generation: Some(GenParams::default()),
            instance_file: None,
            reward_scale: Default::default(),
        }
        .check_for(4)
        .expect("valid estimate parameters");
        g.bench_function(format!("{name} |C|=1 H=4 (6 training sets)"), |b| {
            b.iter(|| {
                black_box(estimate_unit_on(&inst, 0, &params.partitions[0], 4, &params, 1).unwrap())
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    // Criterion's HTML plots need a system font; the numbers are all we use.
    config = Criterion::default().without_plots();
    targets = kernels, units
}
criterion_main!(benches);
