//! What OO-POMCP does in the Joint RS(11,11) episodes it never leaves: 1024 simulations,
//! smart rollouts, legal tree, depth 90, c = 20, tree reuse (fig4-rocksample's point). Per
//! episode: steps, whether it exited, the actions by kind, the rocks still uncertain in the
//! exact belief at the end (P(good) in [0.05, 0.95], not collected), and the last 16 actions.
//!
//! `cargo run --release --example jrs_trace [EPISODES]` (default 12)
use rademacher::domains::rock_sample::{RockSample, CHECK, SAMPLE};
use rademacher::model::{Generative, Pomdp};
use rademacher::params::ParamGuard;
use rademacher::planner::agent::Agent;
use rademacher::planner::belief::ObjectBelief;
use rademacher::planner::{Budget, Rollout, SearchParams};
use rademacher::rng::{stream, Purpose};

fn main() {
    let episodes: u64 = match std::env::args().nth(1).map(|a| a.parse::<u64>()) {
        None => 12,
        Some(Ok(n)) => n,
        Some(Err(_)) => {
            eprintln!("error: EPISODES must be a count (a whole number, 0 or more)");
            std::process::exit(2);
        }
    };
    let m = RockSample::new(11, 11, true, 1).unwrap().joint_model();
    let mut p = SearchParams::new(Budget::Sims(1024));
    p.ucb = 20.0;
    p.rollout = Rollout::Smart;
    let p = p.check().unwrap();
    let limit = p.depth_limit(m.discount());
    for e in 0..episodes {
        let mut env = stream(11, Purpose::Validation, &[e, 0]);
        let mut rng = stream(11, Purpose::Validation, &[e, 1]);
        let mut s = m.true_initial_state(&mut env);
        let mut agent = Agent::new(&m, ObjectBelief::initial(&m, &mut rng));
        let (mut moves, mut checks, mut good, mut bad, mut ret) = (0, 0, 0, 0, 0.0);
        let mut names = Vec::new();
        let mut steps = 0;
        while steps < limit && !m.is_terminal(&s) {
            let a = agent.plan(&m, &p, &mut rng).action;
            let st = m.step(&s, a, &mut env);
            match a {
                SAMPLE if st.reward > 0.0 => good += 1,
                SAMPLE => bad += 1,
                a if a >= CHECK => checks += 1,
                _ => moves += 1,
            }
            ret += st.reward;
            names.push(m.action_name(a));
            agent.observe(&m, a, &st.obs, &p, &mut rng);
            s = st.next;
            steps += 1;
        }
        let collected = s.known().collected;
        let uncertain = (agent.belief.marginals.iter().enumerate())
            .filter(|(i, b)| collected >> i & 1 == 0 && (0.05..=0.95).contains(&b[1]))
            .count();
        let tail = names[names.len().saturating_sub(16)..].join(" ");
        println!(
            "episode {e}: {steps} steps, {}, moves {moves}, checks {checks}, samples {good} good / {bad} bad, undiscounted {ret}, uncertain rocks at the end {uncertain}\n  last: {tail}",
            if m.is_terminal(&s) { "exited" } else { "did not exit" }
        );
    }
}
