//! What POMCP's transforms repair on Rock Sample: impoverishment. RS(11,11), POMCP at 1024
//! simulations (smart rollouts, legal tree, c = 20, tree reuse), 20 episodes with and without
//! the reference's transforms (`--transforms 0`): the particles in the belief, and how many
//! distinct rock configurations they hold, every 5 real steps.
//!
//! `cargo run --release --example particle_diversity`
use rademacher::domains::rock_sample::RockSample;
use rademacher::model::Generative;
use rademacher::params::ParamGuard;
use rademacher::planner::agent::Agent;
use rademacher::planner::belief::Particles;
use rademacher::planner::{Budget, Rollout, SearchParams};
use rademacher::rng::{stream, Purpose};
use std::collections::HashSet;
fn main() {
    let m = RockSample::new(11, 11, false, 1).unwrap().joint_model();
    for transforms in [None, Some(0)] {
        let mut p = SearchParams::new(Budget::Sims(1024));
        p.ucb = 20.0;
        p.rollout = Rollout::Smart;
        p.transforms = transforms;
        let p = p.check().unwrap();
        // Per 5-step mark: particles, distinct rock configurations, episodes still running.
        let mut at = [(0usize, 0usize, 0usize); 6];
        for trial in 0..20u64 {
            let mut env = stream(5, Purpose::Planner, &[trial, 0]);
            let mut rng = stream(5, Purpose::Planner, &[trial, 1]);
            let mut s = m.true_initial_state(&mut env);
            let b = Particles::initial(&m, 1024, &mut rng);
            let mut agent = Agent::new(&m, b);
            for t in 0..30 {
                if m.is_terminal(&s) {
                    break;
                }
                let res = agent.plan(&m, &p, &mut rng);
                let st = m.step(&s, res.action, &mut env);
                agent.observe(&m, res.action, &st.obs, &p, &mut rng);
                s = st.next;
                if t % 5 == 4 {
                    let d: HashSet<_> = agent
                        .belief
                        .states
                        .iter()
                        .map(|x| x.values().to_vec())
                        .collect();
                    let k = t / 5;
                    at[k].0 += agent.belief.states.len();
                    at[k].1 += d.len();
                    at[k].2 += 1;
                }
            }
        }
        println!(
            "transforms: {}",
            transforms.map_or("the reference's (sims/16)".into(), |t| t.to_string())
        );
        for (k, &(n, d, c)) in at.iter().enumerate().filter(|(_, a)| a.2 > 0) {
            let (n, d) = (n as f64 / c as f64, d as f64 / c as f64);
            println!(
                "  after {} steps: {n:.0} particles, {d:.1} distinct rock configurations ({c} episodes)",
                5 * (k + 1)
            );
        }
    }
}
