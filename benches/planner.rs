//! Criterion benches of the planners: one search of 1000 simulations from the initial belief,
//! single-threaded, depth 30, UCB c = 5, gamma = 0.95, on Tiger and RS(11,11); and the same
//! number of bare model steps, to see what share of a search is spent outside the model.

use criterion::{criterion_group, criterion_main, Criterion};
use rademacher::domains::rock_sample::RockSample;
use rademacher::domains::tiger::Tiger;
use rademacher::model::{ActionId, Generative, ObjectFactored, Pomdp, SearchHints, Step};
use rademacher::params::{Checked, ParamGuard};
use rademacher::planner::belief::{ObjectBelief, Particles};
use rademacher::planner::search::{search, Tree};
use rademacher::planner::{Budget, SearchParams};
use rademacher::rng::{stream, Purpose};
use rand::{Rng, RngExt};
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};

/// Counts generative steps.
struct Counting<'a, M>(&'a M, AtomicU64);

impl<M: Pomdp> Pomdp for Counting<'_, M> {
    type State = M::State;
    type Obs = M::Obs;
    fn num_actions(&self) -> usize {
        self.0.num_actions()
    }
    fn discount(&self) -> f64 {
        self.0.discount()
    }
}

impl<M: Generative> Generative for Counting<'_, M> {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> M::State {
        self.0.initial_state(rng)
    }
    fn step<R: Rng + ?Sized>(
        &self,
        s: &M::State,
        a: ActionId,
        rng: &mut R,
    ) -> Step<M::State, M::Obs> {
        self.1.fetch_add(1, Ordering::Relaxed);
        self.0.step(s, a, rng)
    }
    fn is_terminal(&self, s: &M::State) -> bool {
        self.0.is_terminal(s)
    }
    fn legal_actions(&self, s: &M::State, out: &mut Vec<ActionId>) {
        self.0.legal_actions(s, out)
    }
}

impl<M: SearchHints> SearchHints for Counting<'_, M> {
    type Summary = M::Summary;
    fn update_summary(&self, k: &mut M::Summary, a: ActionId, o: &M::Obs, next: &M::State) {
        self.0.update_summary(k, a, o, next)
    }
    fn preferred_actions(
        &self,
        k: &M::Summary,
        s: &M::State,
        legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        self.0.preferred_actions(k, s, legal, out)
    }
}

fn params() -> Checked<SearchParams> {
    let mut p = SearchParams::new(Budget::Sims(1000));
    p.max_depth = Some(30);
    p.ucb = 5.0;
    p.check().expect("valid search parameters")
}

/// The model steps one POMCP search from `parts` makes (counted through a wrapper).
fn model_steps_of_a_search<M: SearchHints>(
    m: &M,
    p: &Checked<SearchParams>,
    parts: &Particles<M::State>,
    knowledge: &M::Summary,
    rng: &mut rademacher::rng::Rng64,
) -> u64
where
    M::State: Clone,
{
    let counting = Counting(m, AtomicU64::new(0));
    let mut tree = Tree::new();
    search(
        &counting,
        &mut tree,
        p,
        true,
        |r| parts.sample(r),
        knowledge,
        rng,
    );
    counting.1.load(Ordering::Relaxed)
}

/// `steps` bare model steps along random walks from initial states.
fn bare_steps<M: Generative>(m: &M, steps: u64, rng: &mut impl Rng) -> f64 {
    let mut legal = Vec::new();
    let mut s = m.initial_state(rng);
    let mut acc = 0.0;
    for i in 0..steps {
        if m.is_terminal(&s) || i % 30 == 0 {
            s = m.initial_state(rng);
        }
        m.legal_actions(&s, &mut legal);
        let a = legal[rng.random_range(0..legal.len())];
        let st = m.step(&s, a, rng);
        acc += st.reward;
        s = st.next;
    }
    acc
}

fn bench_domain<M: ObjectFactored>(c: &mut Criterion, name: &str, m: &M) {
    let mut g = c.benchmark_group("planner");
    g.sample_size(20);
    let p = params();
    let mut rng = stream(1, Purpose::Planner, &[]);
    let fact = ObjectBelief::initial(m, &mut rng);
    let parts = Particles::initial(m, 1000, &mut rng);
    let k = m.initial_summary();
    g.bench_function(format!("{name}: OO-POMCP search, 1000 sims"), |b| {
        b.iter(|| {
            let mut tree = Tree::new();
            black_box(search(
                m,
                &mut tree,
                &p,
                false,
                |r| fact.sample(m, r),
                &k,
                &mut rng,
            ))
        })
    });
    g.bench_function(format!("{name}: POMCP search, 1000 sims"), |b| {
        b.iter(|| {
            let mut tree = Tree::new();
            black_box(search(
                m,
                &mut tree,
                &p,
                true,
                |r| parts.sample(r),
                &k,
                &mut rng,
            ))
        })
    });
    let steps = model_steps_of_a_search(m, &p, &parts, &k, &mut rng);
    eprintln!("{name}: one 1000-simulation search makes {steps} model steps");
    g.bench_function(format!("{name}: {steps} bare model steps"), |b| {
        b.iter(|| black_box(bare_steps(m, steps, &mut rng)))
    });
    g.finish();
}

/// Issue 9's speed settings: RS(11,11), POMCP, 1024 simulations, depth 90 (accuracy 0.01),
/// c = 20, the reference's particle budget, legal and smart (preferred) rollouts, from the
/// initial belief with a fresh tree; beside the same number of bare model steps, so that the
/// share spent in the model is the ratio of the medians.
fn reference_settings(c: &mut Criterion) {
    use rademacher::planner::Rollout;
    let m = RockSample::new(11, 11, false, 0).unwrap().joint_model();
    let mut g = c.benchmark_group("reference-settings");
    g.sample_size(20);
    for rollout in [Rollout::Legal, Rollout::Smart] {
        let mut p = SearchParams::new(Budget::Sims(1024));
        p.ucb = 20.0;
        p.rollout = rollout;
        let p = p.check().expect("valid search parameters");
        let mut rng = stream(1, Purpose::Planner, &[]);
        let parts = Particles::initial(&m, p.particle_count(), &mut rng);
        let k = m.initial_summary();
        g.bench_function(format!("RS(11,11) POMCP {rollout:?}, 1024 sims"), |b| {
            b.iter(|| {
                let mut tree = Tree::new();
                black_box(search(
                    &m,
                    &mut tree,
                    &p,
                    true,
                    |r| parts.sample(r),
                    &k,
                    &mut rng,
                ))
            })
        });
        let steps = model_steps_of_a_search(&m, &p, &parts, &k, &mut rng);
        eprintln!("RS(11,11) {rollout:?}: one 1024-simulation search makes {steps} model steps");
        g.bench_function(
            format!("RS(11,11) {rollout:?}: {steps} bare model steps"),
            |b| b.iter(|| black_box(bare_steps(&m, steps, &mut rng))),
        );
    }
    g.finish();
}

/// Issue 10's anchor: pomdp_py's own MOS setting (10x10 with 10 obstacles, 3 objects, depth
/// 10, 1000 simulations, c = 1000, gamma = 0.99, uniform legal rollouts), OO-POMCP from the
/// uniform factored belief (pomdp_py's histogram belief), a fresh tree; beside the same number
/// of bare model steps. `bench/pomdp_py_mos.py` times pomdp_py at the same setting.
fn pomdp_py_anchor(c: &mut Criterion) {
    use rademacher::domains::{indoor_map::Map, mos::Mos};
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/bench/mos10x10.txt");
    let mut d = Mos::new(Map::load(path).unwrap(), 3, 1.0, 0.0).unwrap();
    d.set_gamma(0.99).unwrap();
    let m = d.joint_model();
    let mut p = SearchParams::new(Budget::Sims(1000));
    p.max_depth = Some(10);
    p.ucb = 1000.0;
    let p = p.check().expect("valid search parameters");
    let mut rng = stream(1, Purpose::Planner, &[]);
    let fact = ObjectBelief::initial(&m, &mut rng);
    let mut g = c.benchmark_group("pomdp-py-anchor");
    g.sample_size(30);
    g.bench_function(
        "MOS 10x10, 3 objects: OO-POMCP search, 1000 sims, depth 10",
        |b| {
            b.iter(|| {
                let mut tree = Tree::new();
                black_box(search(
                    &m,
                    &mut tree,
                    &p,
                    false,
                    |r| fact.sample(&m, r),
                    &m.initial_summary(),
                    &mut rng,
                ))
            })
        },
    );
    let counting = Counting(&m, AtomicU64::new(0));
    search(
        &counting,
        &mut Tree::new(),
        &p,
        false,
        |r| fact.sample(&m, r),
        &m.initial_summary(),
        &mut rng,
    );
    let steps = counting.1.load(Ordering::Relaxed);
    eprintln!("MOS 10x10: one 1000-simulation search makes {steps} model steps");
    g.bench_function(format!("MOS 10x10: {steps} bare model steps"), |b| {
        b.iter(|| black_box(bare_steps(&m, steps, &mut rng)))
    });
    g.finish();
}

fn planners(c: &mut Criterion) {
    bench_domain(c, "Tiger", &Tiger::default());
    bench_domain(
        c,
        "RS(11,11)",
        &RockSample::new(11, 11, false, 0).unwrap().joint_model(),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = planners, reference_settings, pomdp_py_anchor
}
criterion_main!(benches);
