//! Theorem 1 for M_C's own class: the same-sample R_hat, the class range and the variance
//! envelope against every enumerated product-model tree, and the bound forms by hand.

mod common;

use common::{factored, instance};
use rademacher::bound::joint::{
    class_envelope, joint_bound, same_sample_rademacher, ClassEnvelope, JointForm,
    SameSampleRademacher,
};
use rademacher::domains::line_sense::ProductModel;
use rademacher::model::{Explicit, Generative, Pomdp};
use rademacher::policy_tree::{enumerate_trees, Evaluator};
use rademacher::rademacher::{draw_training_set, SignDraws};
use rademacher::rng::{stream, Purpose};

/// (cells, factors, horizon, root actions): every tree of these can be enumerated.
fn cases() -> Vec<(usize, usize, usize, Vec<usize>)> {
    vec![
        (3, 1, 1, vec![0, 2, 3]),
        (3, 2, 1, vec![1, 2]),
        (4, 2, 2, vec![0, 1]),
        (3, 1, 0, vec![2]),
    ]
}

#[test]
fn same_sample_r_hat_equals_enumeration() {
    let mut checked = 0;
    for (case, (l, m, h, actions)) in cases().into_iter().enumerate() {
        let inst = instance(2, l, 90 + case as u64);
        let p = ProductModel::new(&factored(&inst, m));
        for &a in &actions {
            let ts = draw_training_set(
                &p,
                0,
                a,
                6,
                &mut stream(2, Purpose::Validation, &[case as u64, a as u64]),
            );
            let signs = SignDraws::exhaustive(6).unwrap();
            let got = same_sample_rademacher(&p, &ts, h, &signs, u64::MAX).unwrap();
            let f = common::tree_f_values(&p, &ts, h);
            let raw_draws = common::max_per_draw(&f, &signs);
            let mut raw: f64 = raw_draws.iter().sum();
            let mut sign_mean = 0.0;
            for d in 0..signs.draws() {
                sign_mean += signs.draw(d).iter().sum::<f64>() / 6.0;
            }
            raw /= signs.draws() as f64;
            sign_mean /= signs.draws() as f64;
            assert!(
                (got.raw - raw).abs() < 1e-9 * (1.0 + raw.abs()),
                "case {case} a {a}: {} vs {raw}",
                got.raw
            );
            assert!(
                sign_mean.abs() < 1e-12 && got.sign_mean.abs() < 1e-12,
                "exhaustive signs are balanced"
            );
            checked += 1;
        }
    }
    assert!(checked >= 8, "{checked}");
}

/// Every `(c, c')` of the support with its probability, and `[Rbar - e, Rbar + e]`.
fn support(
    p: &ProductModel,
    a: usize,
) -> Vec<(f64, f64, rademacher::domains::line_sense::CellState)> {
    let mut init = Vec::new();
    p.initial_distribution(&mut init);
    let mut trans = Vec::new();
    let mut out = Vec::new();
    for (c, pc) in &init {
        p.transitions(c, a, &mut trans);
        for (c2, pt) in &trans {
            out.push((pc * pt, p.expected_reward(c, a), *c2));
        }
    }
    out
}

#[test]
fn class_range_and_variance_envelope_against_enumeration() {
    let mut checked = 0;
    for (case, (l, m, h, actions)) in cases().into_iter().enumerate() {
        let inst = instance(2, l, 90 + case as u64);
        let p = ProductModel::new(&factored(&inst, m));
        let noise = p.reward_noise().unwrap();
        let gamma = p.discount();
        let (mut obs, mut ev) = (Vec::new(), Evaluator::new(&p, h));
        for &a in &actions {
            let env: ClassEnvelope = class_envelope(&p, a, h, u64::MAX).unwrap();
            let sup = support(&p, a);
            let trees = enumerate_trees(&p, a, h, 200_000).unwrap();
            let (mut lo, mut hi, mut var_max) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
            for t in &trees {
                // f_pi(x) = r + gamma V_pi(o; c'): its extremes over the support and its exact
                // variance (observation-averaged V, plus the independent noise).
                let (mut m1, mut m2) = (0.0, 0.0);
                for (w, rbar, c2) in &sup {
                    p.observations(a, c2, &mut obs);
                    for &(o, po) in &obs {
                        let v = if h == 0 {
                            0.0
                        } else {
                            ev.value_first(t, o, c2)
                        };
                        lo = lo.min(rbar - noise.bound + gamma * v);
                        hi = hi.max(rbar + noise.bound + gamma * v);
                        let y = rbar + gamma * v;
                        m1 += w * po * y;
                        m2 += w * po * y * y;
                    }
                }
                var_max = var_max.max(m2 - m1 * m1 + noise.variance);
            }
            assert!(
                (env.lo - lo).abs() < 1e-9 * (1.0 + lo.abs()),
                "case {case} a {a}: lo {} vs {lo}",
                env.lo
            );
            assert!(
                (env.hi - hi).abs() < 1e-9 * (1.0 + hi.abs()),
                "case {case} a {a}: hi {} vs {hi}",
                env.hi
            );
            assert!(
                env.variance >= var_max - 1e-9,
                "case {case} a {a}: envelope {} below sup Var {var_max}",
                env.variance
            );
            assert!(
                env.range() <= env.worst_range() + 1e-9,
                "class range above the worst case"
            );
            checked += 1;
        }
    }
    assert!(checked >= 8, "{checked}");
}

/// The truncated normal's variance formula against the model's own noise draws.
#[test]
fn noise_variance_matches_draws() {
    let inst = instance(2, 3, 5);
    let p = ProductModel::new(&factored(&inst, 2));
    let nz = p.reward_noise().unwrap();
    let mut rng = stream(9, Purpose::Validation, &[]);
    let s = p.initial_state(&mut rng);
    let mean = p.expected_reward(&s, 0);
    let n = 40_000;
    let d: Vec<f64> = (0..n)
        .map(|_| p.step(&s, 0, &mut rng).reward - mean)
        .collect();
    let v = d.iter().map(|x| x * x).sum::<f64>() / n as f64;
    let m4 = d.iter().map(|x| x.powi(4)).sum::<f64>() / n as f64;
    let se = ((m4 - v * v) / n as f64).sqrt();
    assert!(
        (v - nz.variance).abs() < 4.0 * se,
        "{v} vs {} (se {se})",
        nz.variance
    );
    assert!(d.iter().all(|x| x.abs() <= nz.bound + 1e-12));
}

/// The three forms by hand at one point.
#[test]
fn joint_forms_by_hand() {
    let env = ClassEnvelope {
        lo: 1.0,
        hi: 11.0,
        worst_lo: 0.0,
        worst_hi: 20.0,
        variance: 4.0,
    };
    let r = SameSampleRademacher {
        raw: 0.9,
        sign_mean: 0.01,
        draws: 100,
        n: 400,
    };
    // t = ln(4*3/0.05) = ln 240 = 5.480639.
    let t = 240f64.ln();
    // Worst range: B = 20, kappa = 10: R_mc = 0.9 - 0.1 = 0.8; + 20 sqrt(t/80000) = 0.165539.
    let w = joint_bound(JointForm::WorstRange, &env, &r, 3, 0.05).unwrap();
    let rt = 0.8 + 20.0 * (t / 80_000.0).sqrt();
    assert!((w.complexity - 2.0 * rt).abs() < 1e-12);
    assert!((w.range - 60.0 * (t / 800.0).sqrt()).abs() < 1e-12);
    // Class range: B = 10, kappa = 6.
    let c = joint_bound(JointForm::ClassRange, &env, &r, 3, 0.05).unwrap();
    let rt = 0.9 - 0.06 + 10.0 * (t / 80_000.0).sqrt();
    assert!((c.complexity - 2.0 * rt).abs() < 1e-12);
    assert!((c.range - 30.0 * (t / 800.0).sqrt()).abs() < 1e-12);
    // Bernstein.
    let b = joint_bound(JointForm::Bernstein, &env, &r, 3, 0.05).unwrap();
    let q = 10.0 * t / 800.0;
    let rbar = rt + q + (q * q + 10.0 * t * rt / 400.0).sqrt();
    assert!((b.complexity - 2.0 * rbar).abs() < 1e-12);
    let range = (2.0 * t * (4.0 + 40.0 * rbar) / 400.0).sqrt() + 10.0 * t / 1200.0;
    assert!((b.range - range).abs() < 1e-12);
    assert!(joint_bound(JointForm::Bernstein, &env, &r, 3, 1.0).is_err());
    assert!(joint_bound(JointForm::Bernstein, &env, &r, 0, 0.05).is_err());
}
