//! The bring-your-own-model example runs (at a small scale), and the models the crate derives
//! from its domain pass the model checker, with factored belief updates equal to the joint
//! Bayes update.

#[path = "../examples/light_bulbs.rs"]
mod light_bulbs;

use light_bulbs::Bulbs;
use rademacher::model::at_belief::bayes_update;
use rademacher::model::check::{check_model, CheckConfig};
use rademacher::model::object::{Factorisation, JointModel, ProductModel, RewardScale};
use rademacher::model::partition::Partition;
use rademacher::model::{Explicit, Factored, Generative};
use rademacher::planner::belief::ObjectBelief as FactoredBelief;
use rademacher::rng::{stream, Purpose};
use std::sync::Arc;

#[test]
fn the_example_runs() {
    light_bulbs::run(true).unwrap();
}

#[test]
fn derived_models_of_the_example_pass_the_checker() {
    let d = Arc::new(Bulbs { n: 3 });
    let cfg = CheckConfig::default();
    for p in ["0,1,2", "0/1,2", "0/1/2"] {
        let fm = Factorisation::new(
            d.clone(),
            &Partition::parse(p, 3).unwrap(),
            RewardScale::Split,
        )
        .unwrap();
        for (i, f) in fm.factors().iter().enumerate() {
            let r = check_model(f, &cfg, &mut stream(1, Purpose::Validation, &[i as u64])).unwrap();
            assert!(r.passed(), "{p} factor {i}: {:?}", r.failures);
        }
        let prod = ProductModel::new(&fm);
        let r = check_model(&prod, &cfg, &mut stream(2, Purpose::Validation, &[])).unwrap();
        assert!(r.passed(), "{p} product: {:?}", r.failures);
    }
    // One observation model: the joint reading list and the per-object likelihoods agree.
    let joint = rademacher::model::object::JointModel::new(d);
    let bad = rademacher::model::check::check_likelihoods(&joint, 1e-9);
    assert!(bad.is_empty(), "{bad:?}");
}

/// OO-POMCP's per-object update equals the exact Bayes filter over all 2^3 configurations,
/// along a random trajectory.
#[test]
fn factored_update_of_the_example_is_exact() {
    let d = Arc::new(Bulbs { n: 3 });
    let om = JointModel::new(d);
    let joint = om.model();
    let mut exact = Vec::new();
    joint.initial_distribution(&mut exact);
    let mut rng = stream(3, Purpose::Validation, &[]);
    let mut belief = FactoredBelief::initial(&om, &mut rng);
    let mut s = om.initial_state(&mut rng);
    for t in 0..12 {
        let a = t % 6;
        let st = om.step(&s, a, &mut rng);
        exact = bayes_update(joint, &exact, a, &st.obs).unwrap();
        belief.track(&om, a, &st.obs);
        for j in 0..3 {
            let p_broken: f64 = exact
                .iter()
                .filter(|(x, _)| x.values()[j] == 1)
                .map(|(_, p)| p)
                .sum();
            assert!(
                (p_broken - belief.marginals[j][1]).abs() < 1e-12,
                "step {t}, bulb {j}: exact {p_broken}, factored {}",
                belief.marginals[j][1]
            );
        }
        s = st.next;
    }
}
