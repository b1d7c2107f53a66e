//! Criterion benches of belief tracking against the number of objects: OO-POMCP's per-object
//! update (Eq. 1, linear in the objects) and POMCP's particle filter (rejection sampling
//! against the joint reading, whose acceptance falls geometrically with the objects), on CDAP
//! with 1 to 15 pedestrians, one real step from the prior.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rademacher::domains::cdap::{Cdap, ONE_STEP};
use rademacher::model::Generative;
use rademacher::params::{Checked, ParamGuard};
use rademacher::planner::belief::{ObjectBelief, Particles};
use rademacher::planner::{Budget, SearchParams};
use rademacher::rng::{stream, Purpose};
use std::hint::black_box;

fn params() -> Checked<SearchParams> {
    let mut p = SearchParams::new(Budget::Sims(1000));
    p.rejection_tries = 2000;
    p.check().expect("valid search parameters")
}

fn tracking(c: &mut Criterion) {
    let mut g = c.benchmark_group("belief-update");
    g.sample_size(20);
    let p = params();
    for n in [1usize, 2, 4, 8, 15] {
        let m = Cdap::standard(n).unwrap().joint_model();
        let mut rng = stream(1, Purpose::Planner, &[n as u64]);
        let truth = m.initial_state(&mut rng);
        let step = m.step(&truth, ONE_STEP, &mut rng);
        let fact = ObjectBelief::initial(&m, &mut rng);
        g.bench_with_input(BenchmarkId::new("OO-POMCP factored", n), &n, |b, _| {
            b.iter(|| {
                let mut f = fact.clone();
                black_box(f.track(&m, ONE_STEP, &step.obs))
            })
        });
        let parts = Particles::initial(&m, p.particle_count(), &mut rng);
        g.bench_with_input(
            BenchmarkId::new("POMCP particles, deprived (2000 rejection tries)", n),
            &n,
            |b, _| {
                b.iter(|| {
                    let mut q = parts.clone();
                    black_box(q.track(&m, ONE_STEP, &step.obs, None, &p, &mut rng))
                })
            },
        );
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = tracking
}
criterion_main!(benches);
