//! Brute-force oracles on tiny cases: every tree enumerated, every `f` computed, the max taken.
//! The exact supremum must equal it for every sign vector, the sampled supremum must never
//! exceed it, and the tree count must match the enumeration.

mod common;

use common::{factored, instance};
use rademacher::domains::line_sense::FactorModel;
use rademacher::model::{Explicit, Factored, Generative, Pomdp};
use rademacher::policy_tree::{
    count_trees, enumerate_trees, Evaluator, Induction, Policy, RootEntry, TreeDistribution,
    TreeSampler,
};
use rademacher::rademacher::exact::exact_sup;
use rademacher::rademacher::massart::class_bound;
use rademacher::rademacher::sampled::{column_max, f_matrix};
use rademacher::rademacher::{draw_training_set, SignDraws, TrainingSet};
use rademacher::rng::{stream, Purpose};

type Ts = TrainingSet<<FactorModel as Pomdp>::State, u16>;

/// Per sign vector, `max over enumerated trees of (1/k) sum_j sigma_j f(x_j)`.
fn brute_sup(m: &FactorModel, ts: &Ts, horizon: usize, signs: &SignDraws) -> Vec<f64> {
    common::max_per_draw(&common::tree_f_values(m, ts, horizon), signs)
}

/// The tiny cases: (objects, cells, factors, horizon, root actions to try).
fn cases() -> Vec<(usize, usize, usize, usize, Vec<usize>)> {
    vec![
        (2, 3, 1, 0, vec![0, 2, 3]),
        (2, 3, 1, 1, vec![0, 1, 2, 3]),
        (2, 3, 1, 2, vec![0, 1]), // sense roots: 520^4 trees, too many to enumerate
        (2, 3, 2, 1, vec![0, 2, 3]),
        (2, 3, 2, 2, vec![0, 1, 2, 3]),
        (2, 6, 2, 2, vec![0, 2, 3]), // long line: the far-object abstraction is exercised
    ]
}

#[test]
fn exact_supremum_equals_brute_force_for_every_sign_vector() {
    let mut checked = 0;
    for (case, (n, l, m, h, actions)) in cases().into_iter().enumerate() {
        for seed in 0..3u64 {
            let inst = instance(n, l, seed + 10 * case as u64);
            let model = factored(&inst, m);
            for (i, f) in model.factors().iter().enumerate() {
                for &a in &actions {
                    let mut rng = stream(
                        seed,
                        Purpose::TrainingSet,
                        &[case as u64, i as u64, a as u64],
                    );
                    let ts = draw_training_set(f, i, a, 6, &mut rng);
                    let signs = SignDraws::exhaustive(6).unwrap();
                    let brute = brute_sup(f, &ts, h, &signs);
                    let (exact, _) = exact_sup(f, &ts, h, &signs, u64::MAX).unwrap();
                    for (d, (b, e)) in brute.iter().zip(&exact).enumerate() {
                        assert!(
                            (b - e).abs() <= 1e-9 * (1.0 + b.abs()),
                            "case {case} seed {seed} factor {i} action {a} draw {d}: brute {b} exact {e}"
                        );
                    }
                    // The sampled supremum is a max over a subset of the same trees.
                    let sampler = TreeSampler::new(f, h, TreeDistribution::NodeUniform);
                    let fm = f_matrix(f, &ts, h, &sampler, 0..40u64);
                    let sampled = column_max(&fm, &signs);
                    for (s, e) in sampled.iter().zip(&exact) {
                        assert!(*s <= e + 1e-9, "sampled {s} > exact {e}");
                    }
                    // The blocked product and its column maxima against an explicit max over
                    // the same sampled trees' f values.
                    for (d, s) in sampled.iter().enumerate() {
                        let sig = signs.draw(d);
                        let explicit = (0..fm.rows)
                            .map(|p| {
                                fm.row(p).iter().zip(sig).map(|(x, y)| x * y).sum::<f64>()
                                    / fm.k as f64
                            })
                            .fold(f64::NEG_INFINITY, f64::max);
                        assert!(
                            (s - explicit).abs() <= 1e-12 * (1.0 + explicit.abs()),
                            "draw {d}: column_max {s}, explicit {explicit}"
                        );
                    }
                    // Massart's class bound holds for the exact R_hat.
                    let r_hat = exact.iter().sum::<f64>() / exact.len() as f64;
                    let bound = class_bound(f, &ts, h, count_trees(f, a, h).ln()).unwrap();
                    assert!(r_hat <= bound + 1e-9, "R_hat {r_hat} above Massart {bound}");
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 50, "only {checked} training sets checked");
}

/// The empirical optimum of the planner-error check, `max_pi (1/k) sum_j f_pi(x_j)`, is the
/// exact supremum under one all-plus sign vector: the largest row mean over every enumerated tree.
#[test]
fn empirical_optimum_is_the_largest_tree_mean() {
    let mut checked = 0;
    for (case, (n, l, m, h, actions)) in cases().into_iter().enumerate() {
        let inst = instance(n, l, 7 + case as u64);
        let model = factored(&inst, m);
        for (i, f) in model.factors().iter().enumerate() {
            for &a in &actions {
                let mut rng = stream(3, Purpose::TrainingSet, &[case as u64, i as u64, a as u64]);
                let ts = draw_training_set(f, i, a, 7, &mut rng);
                let best = common::tree_f_values(f, &ts, h)
                    .iter()
                    .map(|row| row.iter().sum::<f64>() / row.len() as f64)
                    .fold(f64::NEG_INFINITY, f64::max);
                let (v, _) = exact_sup(f, &ts, h, &SignDraws::ones(7), u64::MAX).unwrap();
                assert_eq!(v.len(), 1);
                assert!(
                    (v[0] - best).abs() <= 1e-9 * (1.0 + best.abs()),
                    "case {case} factor {i} action {a}: exact {} brute {best}",
                    v[0]
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 15, "only {checked} sets checked");
}

/// With more than `COMPACT_ABOVE` samples each node multiplies only its own sources' rows; the
/// result must still equal the max over every enumerated tree.
#[test]
fn compacted_supremum_equals_brute_force() {
    use rademacher::policy_tree::induction::COMPACT_ABOVE;
    let k = 3 * COMPACT_ABOVE;
    let mut checked = 0;
    for (case, (n, l, m, h, actions)) in [(2, 3, 1, 1, vec![0, 2]), (2, 4, 2, 2, vec![1, 2])]
        .into_iter()
        .enumerate()
    {
        let inst = instance(n, l, 70 + case as u64);
        let model = factored(&inst, m);
        for (i, f) in model.factors().iter().enumerate() {
            for &a in &actions {
                let mut rng = stream(5, Purpose::TrainingSet, &[case as u64, i as u64, a as u64]);
                let ts = draw_training_set(f, i, a, k, &mut rng);
                let signs = SignDraws::monte_carlo(k, 40, &mut rng).unwrap();
                let brute = brute_sup(f, &ts, h, &signs);
                let (exact, _) = exact_sup(f, &ts, h, &signs, u64::MAX).unwrap();
                for (d, (b, e)) in brute.iter().zip(&exact).enumerate() {
                    assert!(
                        (b - e).abs() <= 1e-9 * (1.0 + b.abs()),
                        "case {case} factor {i} action {a} draw {d}: brute {b} exact {e}"
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 6, "{checked}");
}

#[test]
fn tree_count_matches_enumeration() {
    for (n, l, m, h, _) in cases() {
        let inst = instance(n, l, 1);
        let model = factored(&inst, m);
        let f = &model.factors()[0];
        for a in 0..f.num_actions() {
            let count = count_trees(f, a, h);
            match enumerate_trees(f, a, h, 200_000) {
                Ok(trees) => {
                    assert_eq!(
                        count.exact,
                        Some(trees.len() as u128),
                        "n={n} m={m} h={h} a={a}"
                    );
                    assert!((count.log10 - (trees.len() as f64).log10()).abs() < 1e-9);
                    // Every enumerated tree is distinct.
                    for (x, y) in trees.iter().zip(trees.iter().skip(1)) {
                        assert_ne!(x, y);
                    }
                }
                Err(_) => assert!(count.exact.is_none_or(|c| c > 200_000)),
            }
        }
    }
    // A hand count: 2 objects in one factor, H = 2, root Left: N(2) = 4, N(1) = 2*4 + 2*4^4.
    let inst = instance(2, 3, 1);
    let model = factored(&inst, 1);
    assert_eq!(count_trees(&model.factors()[0], 0, 2).exact, Some(520));
    assert_eq!(
        count_trees(&model.factors()[0], 2, 2).exact,
        Some(520u128.pow(4))
    );
}

#[test]
fn collapse_and_abstraction_do_not_change_the_induction() {
    // The plain induction (no single-state collapse), and the one with neither the collapse nor
    // the far-object abstraction, against the default one, on the paper's domain size (L = 10,
    // H = 3) where both shortcuts fire constantly.
    let inst = instance(4, 10, 3);
    for m in [1, 4] {
        let model = factored(&inst, m);
        let f = &model.factors()[0];
        for a in [0, 2] {
            let ts = draw_training_set(
                f,
                0,
                a,
                8,
                &mut stream(4, Purpose::TrainingSet, &[a as u64]),
            );
            let signs = SignDraws::monte_carlo(8, 16, &mut stream(4, Purpose::Signs, &[])).unwrap();
            let mults = signs.sample_major(1.0 / 8.0);
            let root: Vec<_> = ts
                .samples
                .iter()
                .enumerate()
                .map(|(j, x)| RootEntry {
                    obs: x.obs,
                    state: x.next,
                    source: j as u32,
                    weight: 1.0,
                })
                .collect();
            let fast = Induction::new(f, 3, 8, 16, mults.clone(), u64::MAX)
                .unwrap()
                .sup(&root)
                .unwrap();
            let plain = Induction::new(f, 3, 8, 16, mults, u64::MAX)
                .unwrap()
                .without_collapse()
                .sup(&root)
                .unwrap();
            for (x, y) in fast.iter().zip(&plain) {
                assert!((x - y).abs() < 1e-9 * (1.0 + x.abs()), "{x} vs {y}");
            }
            // Neither shortcut: the same model with the identity abstraction, uncollapsed.
            let bare = Unabstracted(f);
            let none = Induction::new(&bare, 3, 8, 16, signs.sample_major(1.0 / 8.0), u64::MAX)
                .unwrap()
                .without_collapse()
                .sup(&root)
                .unwrap();
            for (x, y) in fast.iter().zip(&none) {
                assert!((x - y).abs() < 1e-9 * (1.0 + x.abs()), "{x} vs {y}");
            }
        }
    }
}

/// A model whose `abstract_state` is the identity (the trait's default), delegating the rest.
struct Unabstracted<'a>(&'a FactorModel);

impl Pomdp for Unabstracted<'_> {
    type State = <FactorModel as Pomdp>::State;
    type Obs = u16;
    fn num_actions(&self) -> usize {
        self.0.num_actions()
    }
    fn discount(&self) -> f64 {
        self.0.discount()
    }
}

impl Explicit for Unabstracted<'_> {
    fn expected_reward(&self, s: &Self::State, a: usize) -> f64 {
        self.0.expected_reward(s, a)
    }
    fn transitions(&self, s: &Self::State, a: usize, out: &mut Vec<(Self::State, f64)>) {
        self.0.transitions(s, a, out)
    }
    fn observations(&self, a: usize, next: &Self::State, out: &mut Vec<(u16, f64)>) {
        self.0.observations(a, next, out)
    }
    fn observation_space(&self, a: usize) -> Vec<u16> {
        self.0.observation_space(a)
    }
    fn initial_distribution(&self, out: &mut Vec<(Self::State, f64)>) {
        self.0.initial_distribution(out)
    }
    fn reward_bounds(&self) -> (f64, f64) {
        self.0.reward_bounds()
    }
    fn deterministic_transitions(&self) -> bool {
        true
    }
}

/// `V_pi` from the evaluator against Monte Carlo rollouts of the same tree, within 4.5
/// standard errors.
#[test]
fn tree_evaluation_matches_rollouts() {
    let inst = instance(3, 5, 7);
    for m in [1, 3] {
        let model = factored(&inst, m);
        let f = &model.factors()[0];
        let h = 3;
        let sampler = TreeSampler::new(f, h, TreeDistribution::NodeUniform);
        let mut rng = stream(8, Purpose::Validation, &[m as u64]);
        for key in 0..4u64 {
            let tree = sampler.tree(key);
            // Start next to an object so readings are informative.
            let mut s0 = f.initial_state(&mut rng);
            let a0 = 2 + f.group()[0];
            let first = f.step(&s0, a0, &mut rng);
            s0 = first.next;
            let o0 = first.obs;
            let exact = Evaluator::new(f, h).value_at(&tree, &[o0], &s0);
            let n = 20_000;
            let (mut sum, mut sum2) = (0.0, 0.0);
            for _ in 0..n {
                let mut s = s0;
                let mut path = vec![o0];
                let (mut ret, mut disc) = (0.0, 1.0);
                for _ in 1..=h {
                    let b = tree.action_at(&path);
                    let st = f.step(&s, b, &mut rng);
                    ret += disc * st.reward;
                    disc *= f.discount();
                    s = st.next;
                    path.push(st.obs);
                }
                sum += ret;
                sum2 += ret * ret;
            }
            let mean = sum / n as f64;
            let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
            assert!(
                (mean - exact).abs() <= 4.5 * se,
                "m={m} tree {key}: rollouts {mean} ± {se}, exact {exact}"
            );
        }
    }
}

/// The uniform-over-trees sampler hits every tree of a small class equally often (within 4.5
/// standard errors per tree), while the node-uniform one does not.
#[test]
fn uniform_sampler_is_uniform_over_trees() {
    let inst = instance(2, 3, 2);
    let model = factored(&inst, 2);
    let f = &model.factors()[0];
    let (a, h) = (0, 2); // root Left: 40 trees, some with a sense node (2 children)
    let trees = enumerate_trees(f, a, h, 1000).unwrap();
    assert_eq!(trees.len(), 40);
    let nodes: Vec<Vec<u16>> = vec![vec![0], vec![0, 0], vec![0, 1]];
    let id = |t: &dyn Fn(&[u16]) -> usize| -> usize {
        trees
            .iter()
            .position(|e| {
                let top = e.action_at(&nodes[0]);
                top == t(&nodes[0])
                    && (f.observation_count(top) == 1 && e.action_at(&nodes[1]) == t(&nodes[1])
                        || f.observation_count(top) == 2
                            && e.action_at(&nodes[1]) == t(&nodes[1])
                            && e.action_at(&nodes[2]) == t(&nodes[2]))
            })
            .unwrap()
    };
    let n = 40_000;
    for (dist, expect_uniform) in [
        (TreeDistribution::UniformOverTrees, true),
        (TreeDistribution::NodeUniform, false),
    ] {
        let sampler = TreeSampler::new(f, h, dist);
        let mut counts = vec![0usize; trees.len()];
        for key in 0..n as u64 {
            let t = sampler.tree(key);
            counts[id(&|p: &[u16]| t.action_at(p))] += 1;
        }
        let p = 1.0 / trees.len() as f64;
        let se = (p * (1.0 - p) / n as f64).sqrt();
        let worst = counts
            .iter()
            .map(|&c| (c as f64 / n as f64 - p).abs() / se)
            .fold(0.0, f64::max);
        if expect_uniform {
            assert!(
                worst < 4.5,
                "uniform sampler off by {worst} standard errors"
            );
        } else {
            assert!(worst > 10.0, "node-uniform sampler looks uniform ({worst})");
        }
    }
}
