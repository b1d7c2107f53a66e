//! Car Driving Among Pedestrians: the model checker, the factored update against the joint
//! Bayes filter, the edge dynamics, collisions on a two-cell move, bad input, and both planners.

mod common;

use rademacher::domains::cdap::{
    pedestrian_parts, pedestrian_step, pedestrian_value, Car, Cdap, CdapState, LANE, ONE_STEP,
    ROWS, STAY, TWO_STEP,
};
use rademacher::model::check::{check_model, CheckConfig};
use rademacher::model::object::{JointModel, ObjState, ObjectDomain};
use rademacher::model::{Explicit, Generative};
use rademacher::params::ParamGuard;
use rademacher::planner::episode::run_trials;
use rademacher::planner::{Budget, PlannerKind, SearchParams};
use rademacher::rng::{stream, Purpose};
use std::sync::Arc;

fn cdap(n: usize) -> JointModel<Cdap> {
    Cdap::standard(n).unwrap().joint_model()
}

fn cfg() -> CheckConfig {
    CheckConfig {
        probe_states: 6,
        max_walk: 8,
        samples_per_pair: 4000,
        ..CheckConfig::default()
    }
}

#[test]
fn joint_factor_and_product_models_pass_the_model_checker() {
    for n in [1, 2] {
        let r = check_model(
            &cdap(n),
            &cfg(),
            &mut stream(1, Purpose::Validation, &[n as u64]),
        )
        .unwrap();
        assert!(
            r.passed(),
            "{n} pedestrians: {:?}",
            &r.failures[..r.failures.len().min(3)]
        );
        assert!(r.comparisons > 20, "only {} comparisons", r.comparisons);
    }
    common::checks_factor_and_product(Arc::new(Cdap::standard(2).unwrap()), &cfg(), 2);
}

/// OO-POMCP's per-pedestrian update equals the joint Bayes update over all 30^2 pedestrian
/// configurations, along random episodes.
#[test]
fn factored_update_equals_joint_bayes_with_two_pedestrians() {
    common::factored_update_equals_joint_bayes(&cdap(2), 3, 30, 4);
}

/// Pedestrians bounce at the top and bottom edges, keep their column, and never leave the grid.
#[test]
fn pedestrians_bounce_at_the_edges() {
    assert_eq!(
        pedestrian_step(pedestrian_value(4, 1, true)),
        pedestrian_value(3, 1, false)
    );
    assert_eq!(
        pedestrian_step(pedestrian_value(0, 2, false)),
        pedestrian_value(1, 2, true)
    );
    assert_eq!(
        pedestrian_step(pedestrian_value(2, 0, true)),
        pedestrian_value(3, 0, true)
    );
    for v in 0..30u16 {
        let (row, col, _) = pedestrian_parts(v);
        let (row2, col2, _) = pedestrian_parts(pedestrian_step(v));
        assert!(row2 < ROWS && col2 == col && row.abs_diff(row2) == 1, "{v}");
    }
}

/// A step covers every cell from the car's column before to after it: a two-cell move hits a
/// pedestrian arriving in the lane on the skipped cell, at the start or at the end, and not one
/// beyond it or one leaving the lane.
#[test]
fn collisions_on_a_two_cell_move() {
    let d = Cdap::standard(1).unwrap();
    let x0 = d.strip(0); // the strip's first column
    let car = |col: usize| Car {
        col: col as u8,
        done: false,
    };
    // The pedestrian walks up from row 1 into the lane, in the strip's first column.
    let arriving = pedestrian_value(LANE - 1, 0, true);
    let r = |c: usize, a| d.group_reward(&car(c), a, &[0], &[arriving]);
    assert_eq!(r(x0 - 1, TWO_STEP), -100.0, "the skipped cell");
    assert_eq!(r(x0, TWO_STEP), -100.0, "the start cell");
    assert_eq!(r(x0 - 2, TWO_STEP), -100.0, "the end cell");
    assert_eq!(r(x0 - 3, TWO_STEP), 0.0, "one cell short");
    assert_eq!(r(x0 + 1, STAY), 0.0, "behind the car");
    assert_eq!(r(x0, STAY), -100.0, "walking into a car that stays");
    assert_eq!(r(x0 - 1, ONE_STEP), -100.0);
    // A pedestrian in the lane walking out of it is not hit.
    let leaving = pedestrian_value(LANE, 0, true);
    assert_eq!(
        d.group_reward(&car(x0 - 1), TWO_STEP, &[0], &[leaving]),
        0.0
    );
    // The goal ends the episode; the car stops there.
    let k = d.known_step(&car(23), TWO_STEP);
    assert!(k.done && k.col == 24);
    assert_eq!(d.shared_reward(&car(23), TWO_STEP), 99.0);
    assert!(d.is_terminal(&k));
}

/// The sensor is noisier farther from the car.
#[test]
fn readings_are_noisier_with_distance() {
    let d = Cdap::standard(1).unwrap();
    let x0 = d.strip(0);
    let v = pedestrian_value(2, 0, true);
    let correct = |col: usize| {
        let c = Car {
            col: col as u8,
            done: false,
        };
        d.object_likelihood(&c, STAY, &((2 * 3) as u64), 0, v)
    };
    assert!(correct(x0) > correct(x0 - 1), "one column away is noisier");
    assert!(
        correct(x0) > 0.5 && correct(x0) > correct(24) + 0.3,
        "{}",
        correct(x0)
    );
    let s = ObjState::new(d.initial_known(), &[v]);
    let mut obs = Vec::new();
    d.observations(s.known(), STAY, &[0], s.values(), &mut obs);
    assert_eq!(obs.len(), 15);
    assert!((obs.iter().map(|x| x.1).sum::<f64>() - 1.0).abs() < 1e-12);
}

#[test]
fn bad_settings_are_refused() {
    for (n, base, slope, needle) in [
        (0, 0.5, 0.1, "pedestrians = 0"),
        (16, 0.5, 0.1, "1..=15"),
        (3, 0.0, 0.1, "noise base"),
        (3, f64::NAN, 0.1, "noise base"),
        (3, 0.5, -0.1, "noise slope"),
    ] {
        let e = Cdap::new(n, base, slope).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
        assert_eq!(e.lines().count(), 1);
    }
}

/// Both planners drive to the goal on 4 pedestrians; OO-POMCP's exact belief is never deprived.
#[test]
fn both_planners_reach_the_goal() {
    let m = cdap(4);
    let mut p = SearchParams::new(Budget::Sims(200));
    p.ucb = 200.0;
    let p = p.check().unwrap();
    for kind in [PlannerKind::Pomcp, PlannerKind::OoPomcp] {
        let t = run_trials(&m, kind, &p, 90, 6, 2).unwrap();
        assert!(
            t.iter().all(|x| x.steps < 90),
            "{kind:?}: an episode did not reach the goal"
        );
        if kind == PlannerKind::OoPomcp {
            assert_eq!(t.iter().map(|x| x.deprivations).sum::<usize>(), 0);
        }
    }
}

/// A model that states one sensor and samples from another.
struct Mismatch(JointModel<Cdap>, JointModel<Cdap>);

impl rademacher::model::Pomdp for Mismatch {
    type State = CdapState;
    type Obs = u64;
    fn num_actions(&self) -> usize {
        3
    }
    fn discount(&self) -> f64 {
        0.95
    }
}

impl Explicit for Mismatch {
    fn expected_reward(&self, s: &CdapState, a: usize) -> f64 {
        self.0.expected_reward(s, a)
    }
    fn transitions(&self, s: &CdapState, a: usize, out: &mut Vec<(CdapState, f64)>) {
        self.0.transitions(s, a, out)
    }
    fn observations(&self, a: usize, next: &CdapState, out: &mut Vec<(u64, f64)>) {
        self.0.observations(a, next, out)
    }
    fn observation_space(&self, a: usize) -> Vec<u64> {
        self.0.observation_space(a)
    }
    fn initial_distribution(&self, out: &mut Vec<(CdapState, f64)>) {
        self.0.initial_distribution(out)
    }
    fn reward_bounds(&self) -> (f64, f64) {
        self.0.reward_bounds()
    }
}

impl Generative for Mismatch {
    fn initial_state<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> CdapState {
        self.1.initial_state(rng)
    }
    fn step<R: rand::Rng + ?Sized>(
        &self,
        s: &CdapState,
        a: usize,
        rng: &mut R,
    ) -> rademacher::model::Step<CdapState, u64> {
        self.1.step(s, a, rng)
    }
    fn is_terminal(&self, s: &CdapState) -> bool {
        self.1.is_terminal(s)
    }
}

/// The checker, with its pooling of rare cells, still catches a sensor 40% noisier than stated
/// (and passes the stated sensor against itself, with its 225 readings of which most are rare).
#[test]
fn model_checker_catches_a_noisier_sensor() {
    let stated = || Cdap::new(2, 0.5, 0.1).unwrap().joint_model();
    let wrong = Mismatch(stated(), Cdap::new(2, 0.7, 0.14).unwrap().joint_model());
    let r = check_model(&wrong, &cfg(), &mut stream(5, Purpose::Validation, &[])).unwrap();
    assert!(!r.passed(), "a noisier sensor passed");
    let right = Mismatch(stated(), stated());
    let r = check_model(&right, &cfg(), &mut stream(5, Purpose::Validation, &[])).unwrap();
    assert!(r.passed(), "{:?}", &r.failures[..r.failures.len().min(3)]);
}

/// Silver's rule (the default): on CDAP with 8 pedestrians POMCP's belief runs out of
/// particles; the agent then stops searching and plays its rollout policy to the end, and the
/// record counts those steps. Our rescue never strands it.
#[test]
fn the_reference_deprivation_rule_stops_the_search_and_the_rescue_does_not() {
    use rademacher::planner::Deprivation;
    let m = Cdap::new(8, 0.5, 0.1).unwrap().joint_model();
    let sims = 300;
    let mut p = SearchParams::new(Budget::Sims(sims));
    p.ucb = 100.0;
    assert_eq!(
        p.on_deprivation,
        Deprivation::Reference,
        "the default is Silver's"
    );
    let reference = run_trials(&m, PlannerKind::Pomcp, &p.check().unwrap(), 90, 6, 1).unwrap();
    let stranded: Vec<_> = reference.iter().filter(|t| t.rollout_steps > 0).collect();
    assert!(stranded.len() >= 4, "{reference:?}");
    for t in &reference {
        // A search step spends exactly `sims` simulations; a rollout step none.
        assert_eq!(t.sims, (t.steps - t.rollout_steps) as u64 * sims, "{t:?}");
        assert_eq!(t.fallbacks, 0, "the reference's rule has no fallback");
        if t.rollout_steps > 0 {
            assert!(t.deprivations >= 1, "{t:?}");
        }
    }
    p.on_deprivation = Deprivation::Rescue;
    let rescue = run_trials(&m, PlannerKind::Pomcp, &p.check().unwrap(), 90, 6, 1).unwrap();
    assert!(rescue.iter().all(|t| t.rollout_steps == 0));
    assert!(rescue.iter().any(|t| t.fallbacks > 0), "{rescue:?}");
    for t in &rescue {
        assert_eq!(t.sims, t.steps as u64 * sims);
    }
    // OO-POMCP's exact belief is never deprived, whatever the rule.
    p.on_deprivation = Deprivation::Reference;
    let oo = run_trials(&m, PlannerKind::OoPomcp, &p.check().unwrap(), 90, 3, 1).unwrap();
    assert!(oo
        .iter()
        .all(|t| t.rollout_steps == 0 && t.deprivations == 0));
}
