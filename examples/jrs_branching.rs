//! Why Joint Rock Sample's return barely moves with the budget: the observation branching
//! under its one check. From the start belief of RS(11,11) and Joint RS(11,11), one POMCP
//! search per budget (smart rollouts, legal tree, depth 90, c = 20, no reuse): the root
//! check edges' visits, how many distinct readings they were spread over, and how many
//! simulations the most visited reading's subtree received.
//!
//! `cargo run --release --example jrs_branching`
use rademacher::domains::rock_sample::{RockSample, CHECK};
use rademacher::model::Pomdp;
use rademacher::params::ParamGuard;
use rademacher::planner::agent::Agent;
use rademacher::planner::belief::Particles;
use rademacher::planner::{Budget, Rollout, SearchParams};
use rademacher::rng::{stream, Purpose};

fn main() {
    for joint in [false, true] {
        let m = RockSample::new(11, 11, joint, 1).unwrap().joint_model();
        let checks = m.num_actions() - CHECK;
        println!(
            "{}",
            if joint {
                "Joint RS(11,11)"
            } else {
                "RS(11,11)"
            }
        );
        for sims in [1024u64, 4096, 16384] {
            let mut p = SearchParams::new(Budget::Sims(sims));
            p.ucb = 20.0;
            p.rollout = Rollout::Smart;
            p.reuse = false;
            let p = p.check().unwrap();
            let mut rng = stream(7, Purpose::Planner, &[sims]);
            let b = Particles::initial(&m, sims as usize, &mut rng);
            let mut agent = Agent::new(&m, b);
            let res = agent.plan(&m, &p, &mut rng);
            let (mut visits, mut readings, mut singles, mut top) = (0, 0, 0, 0);
            for a in CHECK..CHECK + checks {
                let v = agent.tree.child_visits(a);
                visits += v.iter().sum::<u64>();
                readings += v.len();
                singles += v.iter().filter(|&&n| n == 1).count();
                top = top.max(v.first().copied().unwrap_or(0));
            }
            println!(
                "  {sims:>5} sims: chose {:<8} checks got {visits:>5} simulations over {readings:>5} \
                 distinct readings ({singles} seen once); the most visited reading {top}",
                m.action_name(res.action)
            );
        }
    }
}
