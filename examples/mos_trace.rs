//! Trace one OO-POMCP episode on Multi-Object Search: every real action, its reward, object
//! 0's reading, the robot's cell and the history summary the preferred actions read.
//!
//! `cargo run --release --example mos_trace`
use rademacher::domains::{indoor_map::Map, mos::Mos};
use rademacher::model::{Generative, Pomdp};
use rademacher::params::ParamGuard;
use rademacher::planner::agent::Agent;
use rademacher::planner::belief::ObjectBelief;
use rademacher::planner::{Budget, Rollout, SearchParams};
use rademacher::rng::{stream, Purpose};
fn main() {
    let m = Mos::new(Map::load("office").unwrap(), 1, 1.0, 0.0)
        .unwrap()
        .joint_model();
    let mut p = SearchParams::new(Budget::Sims(1000));
    p.ucb = 50.0;
    p.max_depth = Some(30);
    p.rollout = Rollout::Smart;
    let p = p.check().unwrap();
    let mut env = stream(3, Purpose::Planner, &[0]);
    let mut rng = stream(3, Purpose::Planner, &[1]);
    let mut s = m.true_initial_state(&mut env);
    println!("object at {:?}, robot {:?}", s.values(), s.known());
    let b = ObjectBelief::initial(&m, &mut rng);
    let mut agent = Agent::new(&m, b);
    let mut total = 0.0;
    for t in 0..60 {
        if m.is_terminal(&s) {
            break;
        }
        let res = agent.plan(&m, &p, &mut rng);
        let st = m.step(&s, res.action, &mut env);
        total += st.reward;
        let seen: Vec<u16> = st.obs.iter().take(1).copied().collect();
        println!(
            "{t}: {} r={} obs={:?} robot={:?} k={:?}",
            m.action_name(res.action),
            st.reward,
            seen,
            st.next.known(),
            agent.knowledge
        );
        agent.observe(&m, res.action, &st.obs, &p, &mut rng);
        s = st.next;
    }
    println!("total {total}");
}
