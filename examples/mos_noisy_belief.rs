//! Why OO-POMCP with MOS's .90/1.0 sensor never risks a FIND: is its belief never sure enough,
//! or does the search miss a sure FIND?
//!
//! FIND at cell `c` earns +1000 per unfound object there and -1000 when there is none, so it
//! pays in expectation only where `q(c) = P(some unfound object at c)` is above about 1/2.
//! For each sensor this plays OO-POMCP episodes at fig4-mos's settings (office, 2 objects,
//! 1000 simulations, depth 30, c = 50, preferred rollouts, at most 150 steps) and reports, from
//! the exact factored belief before every real step: the share of steps with `max_c q(c) > 1/2`
//! (sure somewhere), the mean of each episode's largest `q`, the steps where the robot's own
//! cell has `q > 1/2` (a FIND worth taking now) and how many of those it took, and the FINDs
//! with their outcomes.
//!
//! A second table asks what repeated looking would give: the robot stands still and LOOKs `k`
//! times at one object in the middle of its fan (the other object out of sight); after each
//! look the exact belief's `q` at the object's cell, averaged over 200 runs.
//!
//! `cargo run --release --example mos_noisy_belief [EPISODES]` (default 10)
use rademacher::domains::mos::{Mos, FIND};
use rademacher::domains::{indoor_map::Map, mos::Robot};
use rademacher::model::object::ObjState;
use rademacher::model::{Generative, ObjectFactored};
use rademacher::params::ParamGuard;
use rademacher::planner::agent::Agent;
use rademacher::planner::belief::ObjectBelief;
use rademacher::planner::{Budget, Rollout, SearchParams};
use rademacher::rng::{stream, Purpose};

/// fig4-mos's sensors, `(accuracy, sigma)`.
const SENSORS: [(f64, f64); 3] = [(1.0, 0.0), (0.95, 0.5), (0.9, 1.0)];

/// The office map with 2 objects and the sensor.
fn office(accuracy: f64, sigma: f64) -> Mos {
    Mos::new(
        Map::load("office").expect("a shipped map"),
        2,
        accuracy,
        sigma,
    )
    .expect("valid MOS settings")
}

/// `q(c)`: the probability that some unfound object is in cell `c` (an object's value is
/// `2 cell + found`).
fn q(b: &ObjectBelief<ObjState<Robot>>, c: usize) -> f64 {
    1.0 - b.marginals.iter().map(|p| 1.0 - p[2 * c]).product::<f64>()
}

fn main() {
    let episodes: u64 = std::env::args()
        .nth(1)
        .map_or(10, |a| a.parse().expect("EPISODES: a count"));
    let mut p = SearchParams::new(Budget::Sims(1000));
    p.ucb = 50.0;
    p.max_depth = Some(30);
    p.rollout = Rollout::Smart;
    let p = p.check().expect("valid search parameters");
    println!("| sensor | steps | max q > 1/2 | mean of each episode's max q | q > 1/2 here (FIND taken) | FINDs right/wrong | mean return |");
    println!("|---|---|---|---|---|---|---|");
    for (accuracy, sigma) in SENSORS {
        let d = office(accuracy, sigma);
        let cells = d.map().free_cells();
        let m = d.joint_model();
        let (mut steps, mut sure_steps, mut peak_sum) = (0usize, 0usize, 0.0);
        let (mut here, mut here_found) = (0usize, 0usize);
        let (mut right, mut wrong, mut total) = (0usize, 0usize, 0.0);
        for e in 0..episodes {
            let mut env = stream(7, Purpose::Validation, &[e, 0]);
            let mut rng = stream(7, Purpose::Validation, &[e, 1]);
            let mut s = m.true_initial_state(&mut env);
            let mut agent = Agent::new(&m, ObjectBelief::initial(&m, &mut rng));
            let mut peak: f64 = 0.0;
            for _ in 0..150 {
                if m.is_terminal(&s) {
                    break;
                }
                let best = (0..cells).map(|c| q(&agent.belief, c)).fold(0.0, f64::max);
                peak = peak.max(best);
                steps += 1;
                sure_steps += usize::from(best > 0.5);
                let sure_here = q(&agent.belief, s.known().cell as usize) > 0.5;
                let a = agent.plan(&m, &p, &mut rng).action;
                here += usize::from(sure_here);
                here_found += usize::from(sure_here && a == FIND);
                let st = m.step(&s, a, &mut env);
                if a == FIND {
                    if st.reward > 0.0 {
                        right += 1;
                    } else {
                        wrong += 1;
                    }
                }
                total += st.reward;
                agent.observe(&m, a, &st.obs, &p, &mut rng);
                s = st.next;
            }
            peak_sum += peak;
        }
        let n = episodes as f64;
        println!(
            "| {accuracy:.2}/{sigma:.1} | {steps} | {:.1}% | {:.3} | {here} ({here_found}) | {right}/{wrong} | {:.0} |",
            100.0 * sure_steps as f64 / steps.max(1) as f64,
            peak_sum / n,
            total / n
        );
    }
    looks_alone();
}

/// The robot LOOKs `k` times at one object; `q` at its cell after each look.
fn looks_alone() {
    const KS: [usize; 6] = [1, 2, 3, 5, 10, 20];
    println!();
    println!("| sensor | q after 1 | 2 | 3 | 5 | 10 | 20 looks |");
    println!("|---|---|---|---|---|---|---|");
    for (accuracy, sigma) in SENSORS {
        let d = office(accuracy, sigma);
        // A cell and direction with a large fan; the object at its middle cell, the other
        // object at a cell out of that fan.
        let (robot, dir) = (0..d.map().free_cells())
            .flat_map(|c| (0..4).map(move |k| (c, k)))
            .max_by_key(|&(c, k)| d.fan(c, k).len())
            .expect("a map with cells");
        let fan: Vec<usize> = d.fan(robot, dir).iter().map(|e| e.0 as usize).collect();
        let target = fan[fan.len() / 2];
        let away = (0..d.map().free_cells())
            .find(|c| !fan.contains(c))
            .expect("a cell out of the fan");
        let m = d.joint_model();
        let s = ObjState::new(
            Robot { cell: robot as u16 },
            &[2 * target as u16, 2 * away as u16],
        );
        let mut sums = [0.0; KS.len()];
        let runs = 200;
        for run in 0..runs {
            let mut env = stream(8, Purpose::Validation, &[run]);
            let mut b = ObjectBelief {
                known: s,
                marginals: (0..2).map(|j| m.object_prior(j)).collect(),
            };
            let look = rademacher::domains::mos::LOOK + dir;
            for k in 1..=KS[KS.len() - 1] {
                let st = m.step(&s, look, &mut env);
                b.track(&m, look, &st.obs);
                if let Some(i) = KS.iter().position(|&x| x == k) {
                    sums[i] += q(&b, target);
                }
            }
        }
        let cols: Vec<String> = sums
            .iter()
            .map(|x| format!("{:.3}", x / runs as f64))
            .collect();
        println!("| {accuracy:.2}/{sigma:.1} | {} |", cols.join(" | "));
    }
}
