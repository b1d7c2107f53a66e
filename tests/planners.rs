//! Planners and their domains: model checks, the factored belief update against the joint Bayes
//! update, reproducibility, deprivation handling, and Tiger against its exact optimum.

use rademacher::domains::rock_sample::{
    Robot, RockEvidence, RockSample, CHECK, EAST, NORTH, SAMPLE, SOUTH,
};
use rademacher::domains::tiger::Tiger;
use rademacher::model::check::{check_model, CheckConfig};
use rademacher::model::object::{JointModel, ObjectDomain};
use rademacher::model::{Explicit, Generative, ObjectFactored, Pomdp, SearchHints};
use rademacher::params::ParamGuard;
use rademacher::planner::belief::ObjectBelief;
use rademacher::planner::episode::run_trials;
use rademacher::planner::{Budget, Filter, PlannerKind, SearchParams};
use rademacher::rng::{stream, Purpose};
use rademacher::stats::mean_se;
use rand::RngExt;

/// The derived joint Rock Sample model.
fn rs(m: usize, n: usize, joint: bool, seed: u64) -> JointModel<RockSample> {
    RockSample::new(m, n, joint, seed).unwrap().joint_model()
}

#[test]
fn domains_pass_the_model_checker() {
    let cfg = CheckConfig {
        probe_states: 8,
        samples_per_pair: 3000,
        ..CheckConfig::default()
    };
    let mut rng = stream(1, Purpose::Validation, &[]);
    let r = check_model(&Tiger::default(), &cfg, &mut rng).unwrap();
    assert!(r.passed(), "tiger: {:?}", r.failures);
    for (m, n, joint) in [(7, 8, false), (5, 3, true), (4, 2, false)] {
        let model = rs(m, n, joint, 3);
        let cfg = CheckConfig {
            probe_states: 6,
            max_walk: 6,
            samples_per_pair: 3000,
            ..CheckConfig::default()
        };
        let r = check_model(&model, &cfg, &mut rng).unwrap();
        assert!(
            r.passed(),
            "RS({m},{n}) joint={joint}: {:?}",
            &r.failures[..r.failures.len().min(3)]
        );
        assert!(r.comparisons > 40, "only {} comparisons", r.comparisons);
    }
}

#[test]
fn fixed_layouts_and_bad_sizes() {
    let rs = RockSample::new(11, 11, false, 0).unwrap();
    assert_eq!(rs.rocks()[0], (0, 3));
    assert_eq!(rs.rocks()[10], (9, 9));
    assert_eq!(rs.num_actions(), 16);
    assert_eq!(RockSample::new(11, 11, true, 0).unwrap().num_actions(), 6);
    assert_eq!(RockSample::new(7, 8, false, 0).unwrap().rocks()[7], (1, 6));
    // A random layout is reproducible from its seed and differs between seeds.
    assert_eq!(
        RockSample::new(6, 5, false, 4).unwrap().rocks(),
        RockSample::new(6, 5, false, 4).unwrap().rocks()
    );
    assert_ne!(
        RockSample::new(6, 5, false, 4).unwrap().rocks(),
        RockSample::new(6, 5, false, 5).unwrap().rocks()
    );
    assert!(
        RockSample::new(2, 4, false, 0).is_err(),
        "4 rocks cannot fit a 2x2 grid besides the start"
    );
    assert!(RockSample::new(5, 0, false, 0).is_err());
}

/// OO-POMCP's per-rock update equals the joint Bayes update `b'(s') ∝ O(o|s',a) sum_s T(s'|s,a)
/// b(s)` over all 2^n rock configurations, along random action-observation sequences, for
/// single and joint checks.
#[test]
fn factored_update_equals_joint_bayes() {
    for joint in [false, true] {
        let m = rs(5, 4, joint, 9);
        let size = m.model().domain().size();
        let mut rng = stream(2, Purpose::Validation, &[joint as u64]);
        let mut init = Vec::new();
        m.initial_distribution(&mut init);
        let mut belief = init.clone();
        let mut fact = ObjectBelief::initial(&m, &mut rng);
        let mut truth = m.initial_state(&mut rng);
        let (mut trans, mut obs) = (Vec::new(), Vec::new());
        let mut legal = Vec::new();
        for _ in 0..25 {
            if m.is_terminal(&truth) {
                break;
            }
            m.legal_actions(&truth, &mut legal);
            let a = legal[rng.random_range(0..legal.len())];
            if a == EAST && truth.known().x as usize + 1 == size {
                continue; // keep the episode going
            }
            let step = m.step(&truth, a, &mut rng);
            // Joint Bayes over the full states.
            let mut next: Vec<(rademacher::domains::rock_sample::RsState, f64)> = Vec::new();
            for (s, p) in &belief {
                m.transitions(s, a, &mut trans);
                for (s2, pt) in &trans {
                    m.observations(a, s2, &mut obs);
                    let po = obs.iter().find(|x| x.0 == step.obs).map_or(0.0, |x| x.1);
                    next.push((*s2, p * pt * po));
                }
            }
            let z: f64 = next.iter().map(|x| x.1).sum();
            belief = next.into_iter().map(|(s, p)| (s, p / z)).collect();
            fact.track(&m, a, &step.obs);
            truth = step.next;
            // Every state's joint probability is the product of the factored marginals.
            for (s, p) in &belief {
                let q: f64 = (0..m.num_objects())
                    .map(|j| fact.marginals[j][m.object_value(s, j)])
                    .product();
                assert!((p - q).abs() < 1e-12, "joint={joint}: {p} vs {q} at {s:?}");
                assert_eq!(s.known(), fact.known.known());
            }
        }
    }
}

fn params(sims: u64, depth: usize, ucb: f64) -> SearchParams {
    let mut p = SearchParams::new(Budget::Sims(sims));
    p.max_depth = Some(depth);
    p.ucb = ucb;
    p
}

#[test]
fn trials_do_not_depend_on_the_thread_count() {
    let m = rs(5, 3, false, 1);
    for kind in [PlannerKind::Pomcp, PlannerKind::OoPomcp] {
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    run_trials(&m, kind, &params(200, 20, 20.0).check().unwrap(), 60, 6, 11)
                        .unwrap()
                })
        };
        let (a, b) = (run(1), run(2));
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.discounted_return.to_bits(), y.discounted_return.to_bits());
            assert_eq!(
                (x.steps, x.sims, x.deprivations),
                (y.steps, y.sims, y.deprivations)
            );
        }
    }
}

/// Joint Rock Sample's 2^8 observations starve POMCP's nodes of matching particles; it must
/// count the deprivations and keep going, while OO-POMCP's exact belief is never deprived.
#[test]
fn pomcp_survives_particle_deprivation() {
    let m = rs(7, 8, true, 0);
    let mut p = params(50, 20, 20.0);
    p.particles = Some(50);
    p.fill_to = Some(20);
    p.rejection_tries = 200;
    let pomcp = run_trials(&m, PlannerKind::Pomcp, &p.check().unwrap(), 40, 4, 3).unwrap();
    assert!(pomcp.iter().map(|t| t.deprivations).sum::<usize>() > 0);
    assert!(pomcp.iter().all(|t| t.steps > 0));
    let oo = run_trials(&m, PlannerKind::OoPomcp, &p.check().unwrap(), 40, 4, 3).unwrap();
    assert_eq!(oo.iter().map(|t| t.deprivations).sum::<usize>(), 0);
}

/// Tiger: the exact optimum from the uniform belief is 19.37 (infinite horizon, gamma 0.95). At
/// the default horizon (depth 90 by accuracy 0.01), UCB c = the reward range (110), Listen
/// rollouts and 8000 simulations, both planners' mean discounted return over 60 episodes of 90
/// steps lies within 2 standard errors of it. (At 1000 simulations neither does: see the
/// README.)
#[test]
fn tiger_planners_reach_the_optimum_at_the_default_horizon() {
    use rademacher::planner::Rollout;
    let t = Tiger::default();
    let v = t.optimal_value(None, 1000);
    assert!((v - 19.3714).abs() < 1e-3, "{v}");
    let mut p = SearchParams::new(Budget::Sims(8000));
    p.ucb = 110.0;
    p.rollout = Rollout::Smart;
    let p = p.check().unwrap();
    let steps = p.depth_limit(t.discount());
    assert_eq!(steps, 90);
    for kind in [PlannerKind::Pomcp, PlannerKind::OoPomcp] {
        let trials = run_trials(&t, kind, &p, steps, 60, 5).unwrap();
        let (mean, se) = mean_se(trials.iter().map(|x| x.discounted_return));
        eprintln!("Tiger {kind:?}, 8000 sims: {mean:.2} ± {se:.2} (optimum {v:.2})");
        assert!(
            (mean - v).abs() <= 2.0 * se,
            "{kind:?}: {mean:.2} ± {se:.2} is not within 2 SE of the optimum {v:.2}"
        );
    }
}

#[test]
fn rock_sample_rewards_and_legal_actions() {
    let m = rs(7, 8, false, 0);
    let mut rng = stream(4, Purpose::Validation, &[]);
    let mut s = m.initial_state(&mut rng);
    let mut legal = Vec::new();
    m.legal_actions(&s, &mut legal);
    assert!(!legal.contains(&SAMPLE), "no rock at the start");
    assert!(!legal.contains(&3), "no West at x = 0");
    // Walk to rock 1 at (0, 1): south twice from (0, 3).
    for _ in 0..2 {
        s = m.step(&s, 2, &mut rng).next;
    }
    assert_eq!((s.known().x, s.known().y), (0, 1));
    m.legal_actions(&s, &mut legal);
    assert!(legal.contains(&SAMPLE));
    let good = s.values()[1] == 1;
    let first = m.step(&s, SAMPLE, &mut rng);
    assert_eq!(first.reward, if good { 10.0 } else { -10.0 });
    assert_eq!(
        m.step(&first.next, SAMPLE, &mut rng).reward,
        -100.0,
        "sampling a sampled rock pays the reference's -100"
    );
    m.legal_actions(&first.next, &mut legal);
    assert!(!legal.contains(&SAMPLE), "a sampled rock is not offered");
    // Checks from afar are noisier.
    let near = m.object_likelihood(&s, CHECK + 1, &1, 1, 1);
    let far = m.object_likelihood(&s, CHECK + 3, &1, 3, 1);
    assert!(near > far && far > 0.5);
    // Exiting east pays 10 and ends the episode.
    let e = s.with_known(Robot { x: 6, ..*s.known() });
    let out = m.step(&e, EAST, &mut rng);
    assert_eq!(out.reward, 10.0);
    assert!(m.is_terminal(&out.next));
    // Silver's penalties, met only under pure knowledge: a move off the north, south or west
    // edge stays put and pays -100, as does a Sample on no rock.
    let corner = s.with_known(Robot {
        x: 0,
        y: 0,
        ..*s.known()
    });
    let top = s.with_known(Robot {
        x: 3,
        y: 6,
        ..*s.known()
    });
    for (state, a) in [
        (&corner, SOUTH),
        (&corner, 3),
        (&top, NORTH),
        (&top, SAMPLE),
    ] {
        let out = m.step(state, a, &mut rng);
        assert_eq!(out.reward, -100.0, "action {a} at {:?}", state.known());
        assert_eq!(
            out.next.known(),
            state.known(),
            "action {a} moved the robot"
        );
    }
    // The range covers them; legal moves off the edges are never offered.
    assert_eq!(m.reward_bounds(), (-100.0, 10.0));
    m.legal_actions(&corner, &mut legal);
    assert!(!legal.contains(&SOUTH) && !legal.contains(&3) && !legal.contains(&SAMPLE));
}

mod toy {
    use rademacher::domains::line_sense::{GenParams, LineSense, ObjectToy};
    use rademacher::experiment::planner_error::{q_star, run, PlannerErrorParams};
    use rademacher::model::{Explicit, Generative, ObjectFactored, Pomdp};
    use rademacher::planner::belief::ObjectBelief;
    use rademacher::planner::PlannerKind;
    use rademacher::policy_tree::{enumerate_trees, Evaluator};
    use rademacher::rng::{stream, Purpose};
    use std::sync::Arc;

    fn inst(n: usize, l: usize) -> LineSense {
        let g = GenParams {
            objects: n,
            locations: l,
            ..GenParams::default()
        };
        LineSense::generate(&g, &mut stream(3, Purpose::Instance, &[0])).unwrap()
    }

    /// Q*(b, a) from the induction equals the best enumerated tree's exact Q.
    #[test]
    fn q_star_equals_the_best_enumerated_tree() {
        let toy = ObjectToy::new(Arc::new(inst(2, 3)));
        let m = toy.model();
        let mut init = Vec::new();
        m.initial_distribution(&mut init);
        let (mut trans, mut obs) = (Vec::new(), Vec::new());
        for h in [0, 1] {
            let qs = q_star(m, h).unwrap();
            for (a, &q) in qs.iter().enumerate() {
                let mut ev = Evaluator::new(m, h);
                let best = enumerate_trees(m, a, h, 100_000)
                    .unwrap()
                    .iter()
                    .map(|t| {
                        init.iter()
                            .map(|(s, p)| {
                                let mut v = m.expected_reward(s, a);
                                if h > 0 {
                                    m.transitions(s, a, &mut trans);
                                    for (s2, pt) in &trans {
                                        m.observations(a, s2, &mut obs);
                                        for &(o, po) in &obs {
                                            v += m.discount() * pt * po * ev.value_first(t, o, s2);
                                        }
                                    }
                                }
                                p * v
                            })
                            .sum::<f64>()
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!((best - q).abs() < 1e-9, "h={h} a={a}: {best} vs {q}");
            }
        }
    }

    /// The toy's per-object update equals the joint Bayes update (its sense likelihood is a
    /// product over objects given the reading).
    #[test]
    fn toy_factored_update_equals_joint_bayes() {
        let toy = ObjectToy::new(Arc::new(inst(3, 4)));
        let m = toy.model();
        let mut rng = stream(5, Purpose::Validation, &[]);
        let mut belief = Vec::new();
        m.initial_distribution(&mut belief);
        let mut fact = ObjectBelief::initial(&toy, &mut rng);
        let mut truth = toy.initial_state(&mut rng);
        let (mut trans, mut obs) = (Vec::new(), Vec::new());
        for step_i in 0..12 {
            let a = [2, 1, 3, 0, 4, 2][step_i % 6];
            let st = toy.step(&truth, a, &mut rng);
            let mut next = Vec::new();
            for (s, p) in &belief {
                m.transitions(s, a, &mut trans);
                for (s2, pt) in &trans {
                    m.observations(a, s2, &mut obs);
                    let po = obs.iter().find(|x| x.0 == st.obs).map_or(0.0, |x| x.1);
                    next.push((*s2, p * pt * po));
                }
            }
            let z: f64 = next.iter().map(|x| x.1).sum();
            belief = next.into_iter().map(|(s, p)| (s, p / z)).collect();
            fact.track(&toy, a, &st.obs);
            truth = st.next;
            for (s, p) in &belief {
                let q: f64 = (0..3)
                    .map(|j| fact.marginals[j][toy.object_value(s, j)])
                    .product();
                assert!((p - q).abs() < 1e-12, "{p} vs {q}");
            }
        }
    }

    /// Both planners, depth 2, c = 40, the joint forms up to n = 100, after `steps` real steps.
    fn check_params(ns: Vec<usize>, trials: usize, steps: usize) -> PlannerErrorParams {
        PlannerErrorParams {
            planners: vec![PlannerKind::Pomcp, PlannerKind::OoPomcp],
            ns,
            trials,
            horizon: 1,
            ucb: 40.0,
            delta: 0.05,
            sigma_draws: 50,
            steps: vec![steps],
            max_joint_n: 100,
            fv_factors: vec![],
        }
    }

    /// Every bound a planner-error record states is the mean of its beliefs' own bounds (trial
    /// `i` at belief `i mod beliefs`), each exceedance count is the count of trials above their
    /// own belief's bound, each form's total is its two terms, and every joint form shrinks
    /// from the record's smallest n to its largest.
    fn check_bound_values(rec: &rademacher::experiment::planner_error::PlannerErrorRecord) {
        let tol = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
        for r in &rec.rows {
            let ni = rec.params.ns.iter().position(|&n| n == r.n).unwrap();
            let at: Vec<&rademacher::experiment::planner_error::BeliefPoint> =
                rec.beliefs.iter().filter(|b| b.steps == r.steps).collect();
            let of = |i: usize| at[i % at.len()];
            let k = r.errors.len() as f64;
            let paper: f64 = (0..r.errors.len())
                .map(|i| of(i).paper[ni].paper.total)
                .sum::<f64>()
                / k;
            assert!(
                tol(paper, r.bounds.paper.total),
                "{paper} vs {:?}",
                r.bounds.paper
            );
            for t in [
                &r.bounds.paper,
                &r.bounds.paper_finite,
                &r.bounds.per_factor,
            ] {
                assert!(tol(t.total, t.complexity + t.range), "{t:?}");
            }
            let Some(joint) = &r.joint else { continue };
            for (fi, check) in joint.iter().enumerate() {
                let bound = |i: usize| {
                    let (form, terms) = of(i).joint[ni].as_ref().unwrap()[fi];
                    assert_eq!(form, check.form);
                    assert!(
                        tol(terms.total, terms.complexity + terms.range),
                        "{terms:?}"
                    );
                    terms.total
                };
                let mean = (0..r.errors.len()).map(bound).sum::<f64>() / k;
                assert!(
                    tol(mean, check.bound_mean),
                    "{mean} vs {}",
                    check.bound_mean
                );
                let above = (0..r.errors.len())
                    .filter(|&i| r.errors[i] > bound(i))
                    .count();
                assert_eq!(above, check.exceedances, "{:?}", check.form);
                let chosen = (0..r.errors.len())
                    .filter(|&i| r.chosen_errors[i] > bound(i))
                    .count();
                assert_eq!(chosen, check.chosen_exceedances, "{:?}", check.form);
            }
        }
        let joint_ns: Vec<usize> = (0..rec.params.ns.len())
            .filter(|&ni| rec.beliefs[0].joint[ni].is_some())
            .collect();
        if let (Some(&lo), Some(&hi)) = (joint_ns.first(), joint_ns.last()) {
            if lo != hi {
                for b in &rec.beliefs {
                    let (a, z) = (b.joint[lo].as_ref().unwrap(), b.joint[hi].as_ref().unwrap());
                    for ((form, x), (_, y)) in a.iter().zip(z) {
                        assert!(y.total < x.total, "{form:?}: {} then {}", x.total, y.total);
                    }
                }
            }
        }
    }

    /// The planners' root error shrinks with the simulation count, well beyond the trials'
    /// standard errors, and the record's bounds are its beliefs' ([`check_bound_values`]).
    #[test]
    fn planner_error_shrinks_with_n() {
        let p = check_params(vec![30, 3000], 24, 0);
        let rec = run(
            &p,
            &rademacher::domains::spec::DomainSpec::Toy(inst(4, 10)),
            1,
        )
        .unwrap();
        check_bound_values(&rec);
        for kind in [PlannerKind::Pomcp, PlannerKind::OoPomcp] {
            let stat = |n: usize| {
                let r = rec
                    .rows
                    .iter()
                    .find(|r| r.planner == kind && r.n == n)
                    .unwrap();
                rademacher::stats::mean_se(r.errors.iter().copied())
            };
            let ((a, sa), (b, sb)) = (stat(30), stat(3000));
            assert!(
                a - b > 4.0 * (sa * sa + sb * sb).sqrt(),
                "{kind:?}: {a} ± {sa} vs {b} ± {sb}"
            );
        }
    }

    /// The empirical optimum (max over trees of the sample mean, on the joint forms' own
    /// samples) is what the record says, recomputed from its beliefs; no joint form is exceeded
    /// by it (the forms bound its error at delta: 0 of 24 expected, a Clopper-Pearson upper end
    /// below 0.15), and its error shrinks from n = 10 to 100 by more than 3 paired SE.
    #[test]
    fn empirical_optimum_is_covered_and_consistent() {
        let mut p = check_params(vec![10, 100], 24, 0);
        p.planners = vec![PlannerKind::OoPomcp];
        let rec = run(
            &p,
            &rademacher::domains::spec::DomainSpec::Toy(inst(4, 10)),
            3,
        )
        .unwrap();
        check_bound_values(&rec);
        assert_eq!(rec.empirical_optimum.len(), 2);
        for (ni, row) in rec.empirical_optimum.iter().enumerate() {
            assert_eq!(row.errors.len(), 24);
            for (b, e) in rec.beliefs.iter().zip(&row.errors) {
                let emp = b.empirical[ni].as_ref().unwrap();
                let again = emp
                    .iter()
                    .zip(&b.q_star)
                    .map(|(x, q)| (x - q).abs())
                    .fold(0.0, f64::max);
                assert_eq!(*e, again);
            }
            for (form, k, ci) in &row.exceedances {
                assert_eq!(*k, 0, "{form:?} at n = {}", row.n);
                assert!(ci[1] < 0.15, "{ci:?}");
            }
        }
        let d: Vec<f64> = rec.empirical_optimum[0]
            .errors
            .iter()
            .zip(&rec.empirical_optimum[1].errors)
            .map(|(a, b)| a - b)
            .collect();
        let (mean, se) = rademacher::stats::mean_se(d.into_iter());
        assert!(mean > 3.0 * se, "n = 10 minus n = 100: {mean} ± {se}");
    }

    /// FV-POMCP's lines in the planner-error check: one per factor count, beside the planners,
    /// at the same beliefs and bounds; with one factor it is OO-POMCP's search (a fresh tree
    /// from the same exact belief), so at the prior their mean errors agree within 4 combined
    /// SE, and the optimal action's bias and spread are the trials' own.
    #[test]
    fn fv_pomcp_lines_in_the_planner_error_check() {
        let mut p = check_params(vec![10, 300], 40, 0);
        p.planners = vec![PlannerKind::OoPomcp];
        p.fv_factors = vec![1, 4];
        let rec = run(
            &p,
            &rademacher::domains::spec::DomainSpec::Toy(inst(4, 10)),
            5,
        )
        .unwrap();
        check_bound_values(&rec);
        let row = |factors: Option<usize>, n: usize| {
            (rec.rows.iter())
                .find(|r| r.factors == factors && r.n == n)
                .unwrap()
        };
        for n in [10, 300] {
            let (oo, one, four) = (row(None, n), row(Some(1), n), row(Some(4), n));
            assert_eq!(oo.planner, PlannerKind::OoPomcp);
            assert_eq!(
                (one.planner, four.line()),
                (PlannerKind::FvPomcp, "FV-POMCP, |C| = 4".into())
            );
            assert_eq!(oo.bounds, four.bounds);
            for r in [oo, one, four] {
                let (mean, sd, k) = r.optimal_error.unwrap();
                assert!(k <= 40 && sd >= 0.0 && mean.is_finite());
            }
        }
        let stat = |r: &rademacher::experiment::planner_error::PlannerErrorRow| {
            rademacher::stats::mean_se(r.errors.iter().copied())
        };
        let ((a, sa), (b, sb)) = (stat(row(None, 300)), stat(row(Some(1), 300)));
        assert!(
            (a - b).abs() < 4.0 * (sa * sa + sb * sb).sqrt(),
            "OO-POMCP {a} ± {sa} vs FV-POMCP |C| = 1 {b} ± {sb}"
        );
        // A factor count the toy does not have, or FV-POMCP among the planners, is refused.
        p.fv_factors = vec![5];
        let spec = rademacher::domains::spec::DomainSpec::Toy(inst(4, 10));
        let e = run(&p, &spec, 5).unwrap_err().to_string();
        assert!(e.contains("factors = 5") && e.contains("1..=4"), "{e}");
        p.fv_factors = vec![2];
        p.planners = vec![PlannerKind::FvPomcp];
        let e = run(&p, &spec, 5).unwrap_err().to_string();
        assert!(e.contains("fv_factors"), "{e}");
    }

    /// The optimal value of the belief MDP by plain expectimax over exact Bayes updates: an
    /// oracle that shares nothing with the policy-tree induction.
    fn expectimax<M: Explicit>(m: &M, b: &[(M::State, f64)], a: usize, d: usize) -> f64 {
        use rademacher::model::at_belief::bayes_update;
        let r: f64 = b.iter().map(|(s, p)| p * m.expected_reward(s, a)).sum();
        if d == 0 {
            return r;
        }
        let (mut tr, mut ob) = (Vec::new(), Vec::new());
        let mut p_obs = std::collections::BTreeMap::new();
        for (s, p) in b {
            m.transitions(s, a, &mut tr);
            for (s2, pt) in &tr {
                m.observations(a, s2, &mut ob);
                for (o, pz) in &ob {
                    *p_obs.entry(*o).or_insert(0.0) += p * pt * pz;
                }
            }
        }
        let mut cont = 0.0;
        for (o, p) in p_obs {
            let b2 = bayes_update(m, b, a, &o).unwrap();
            cont += p
                * (0..m.num_actions())
                    .map(|a2| expectimax(m, &b2, a2, d - 1))
                    .fold(f64::NEG_INFINITY, f64::max);
        }
        r + m.discount() * cont
    }

    /// Q*(b, a) at a belief reached after real steps (through `AtBelief`) equals the belief
    /// MDP's expectimax value, and the exact filter agrees with OO-POMCP's per-object update.
    #[test]
    fn q_star_at_a_belief_equals_expectimax() {
        use rademacher::model::at_belief::{bayes_update, AtBelief};
        let toy = ObjectToy::new(Arc::new(inst(3, 5)));
        let m = toy.model();
        let mut rng = stream(8, Purpose::Validation, &[]);
        let mut truth = toy.initial_state(&mut rng);
        let mut b = Vec::new();
        m.initial_distribution(&mut b);
        let mut fact = ObjectBelief::initial(&toy, &mut rng);
        for a in [2, 1, 3, 4] {
            let st = toy.step(&truth, a, &mut rng);
            b = bayes_update(m, &b, a, &st.obs).unwrap();
            fact.track(&toy, a, &st.obs);
            truth = st.next;
        }
        assert!(
            b.len() < 125,
            "the readings should have narrowed the belief"
        );
        for (s, p) in &b {
            let q: f64 = (0..3)
                .map(|j| fact.marginals[j][toy.object_value(s, j)])
                .product();
            assert!((p - q).abs() < 1e-12, "{p} vs {q}");
        }
        let at = AtBelief::new(m, b.clone()).unwrap();
        for h in [0, 1, 2] {
            let qs = q_star(&at, h).unwrap();
            for (a, q) in qs.iter().enumerate() {
                let e = expectimax(m, &b, a, h);
                assert!((q - e).abs() < 1e-9, "h={h} a={a}: {q} vs {e}");
            }
        }
    }

    /// `AtBelief` draws its start states with the belief's probabilities (each count within
    /// 4.5 binomial standard errors).
    #[test]
    fn at_belief_samples_the_belief() {
        use rademacher::model::at_belief::AtBelief;
        let toy = ObjectToy::new(Arc::new(inst(2, 3)));
        let m = toy.model();
        let mut b = Vec::new();
        m.initial_distribution(&mut b);
        let w: Vec<f64> = (1..=b.len()).map(|i| i as f64).collect();
        let z: f64 = w.iter().sum();
        let b: Vec<_> = b
            .into_iter()
            .zip(&w)
            .map(|((s, _), x)| (s, x / z))
            .collect();
        let at = AtBelief::new(m, b.clone()).unwrap();
        let draws = 90_000;
        let mut rng = stream(2, Purpose::Validation, &[]);
        let mut counts = std::collections::HashMap::new();
        for _ in 0..draws {
            *counts.entry(at.initial_state(&mut rng)).or_insert(0usize) += 1;
        }
        for (s, p) in &b {
            let c = *counts.get(s).unwrap_or(&0) as f64;
            let se = (draws as f64 * p * (1.0 - p)).sqrt();
            assert!(
                (c - draws as f64 * p).abs() < 4.5 * se,
                "{s:?}: {c} vs {}",
                draws as f64 * p
            );
        }
        assert!(AtBelief::new(m, vec![]).is_err());
        assert!(AtBelief::new(m, vec![(b[0].0, 0.5)]).is_err());
    }

    /// Away from the prior, both planners search from their own tracked beliefs: OO-POMCP's
    /// marginals equal the exact filter's, POMCP's particles differ from them, and the chosen
    /// action's error shrinks with n by more than 4 combined standard errors.
    #[test]
    fn planner_error_away_from_the_prior() {
        let p = check_params(vec![10, 3000], 80, 3);
        let rec = run(
            &p,
            &rademacher::domains::spec::DomainSpec::Toy(inst(4, 10)),
            2,
        )
        .unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| {
                run(
                    &p,
                    &rademacher::domains::spec::DomainSpec::Toy(inst(4, 10)),
                    2,
                )
                .unwrap()
            });
        assert_eq!(
            serde_json::to_string(&one).unwrap(),
            serde_json::to_string(&rec).unwrap(),
            "the record depends on the thread count"
        );
        assert_eq!(rec.beliefs.len(), 80);
        assert!(rec.beliefs.iter().all(|b| b.history.len() == 3));
        check_bound_values(&rec);
        for r in &rec.rows {
            assert_eq!(r.steps, 3);
            match r.planner {
                PlannerKind::OoPomcp => assert!(r.belief_tv_mean < 1e-9, "{}", r.belief_tv_mean),
                PlannerKind::Pomcp => assert!(r.belief_tv_mean > 1e-3, "{}", r.belief_tv_mean),
                other => panic!("planner-error ran {other:?}"),
            }
            // The joint forms exist only up to max_joint_n.
            assert_eq!(r.joint.is_some(), r.n <= 100);
        }
        for kind in [PlannerKind::Pomcp, PlannerKind::OoPomcp] {
            let stat = |n: usize| {
                let r = rec
                    .rows
                    .iter()
                    .find(|r| r.planner == kind && r.n == n)
                    .unwrap();
                rademacher::stats::mean_se(r.chosen_errors.iter().copied())
            };
            let ((a, sa), (b, sb)) = (stat(10), stat(3000));
            assert!(
                a - b > 4.0 * (sa * sa + sb * sb).sqrt(),
                "{kind:?}: {a} ± {sa} vs {b} ± {sb}"
            );
        }
    }
}

/// A model with only `Pomdp + Generative`: Rock Sample seen through a wrapper that hides its
/// object structure (no `ObjectFactored`, no `Explicit`).
struct OnlyGenerative<M>(M);

impl<M: rademacher::model::Pomdp> rademacher::model::Pomdp for OnlyGenerative<M> {
    type State = M::State;
    type Obs = M::Obs;
    fn num_actions(&self) -> usize {
        self.0.num_actions()
    }
    fn discount(&self) -> f64 {
        self.0.discount()
    }
}

impl<M: Generative> Generative for OnlyGenerative<M> {
    fn initial_state<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        self.0.initial_state(rng)
    }
    fn step<R: rand::Rng + ?Sized>(
        &self,
        s: &Self::State,
        a: rademacher::model::ActionId,
        rng: &mut R,
    ) -> rademacher::model::Step<Self::State, Self::Obs> {
        self.0.step(s, a, rng)
    }
    fn is_terminal(&self, s: &Self::State) -> bool {
        self.0.is_terminal(s)
    }
    fn legal_actions(&self, s: &Self::State, out: &mut Vec<rademacher::model::ActionId>) {
        self.0.legal_actions(s, out)
    }
}

impl<M: SearchHints> SearchHints for OnlyGenerative<M> {
    type Summary = M::Summary;
    fn perturb<R: rand::Rng + ?Sized>(
        &self,
        s: &Self::State,
        last: (rademacher::model::ActionId, &Self::Obs),
        rng: &mut R,
    ) -> Option<Self::State> {
        self.0.perturb(s, last, rng)
    }
    fn can_perturb(&self) -> bool {
        self.0.can_perturb()
    }
}

/// POMCP needs only a generative model and a belief: on a model that is not object-factored
/// it plays exactly the episodes it plays on the object-factored original.
#[test]
fn pomcp_runs_on_a_model_that_is_not_object_factored() {
    use rademacher::planner::episode::{run_pomcp_trial, run_trial};
    let m = rs(5, 3, false, 0);
    let hidden = OnlyGenerative(m.clone());
    let p = params(200, 20, 20.0).check().unwrap();
    for t in 0..4 {
        let a = run_trial(&m, PlannerKind::Pomcp, &p, 40, 9, t);
        let b = run_pomcp_trial(&hidden, &p, 40, 9, t).unwrap();
        assert!(b.steps > 0);
        assert_eq!(
            (a.discounted_return, a.steps, a.sims, a.deprivations),
            (b.discounted_return, b.steps, b.sims, b.deprivations)
        );
    }
    // The weighted filter needs the likelihood that only an object-factored model gives.
    let mut w = params(200, 20, 20.0);
    w.filter = Filter::Weighted { ess_threshold: 0.5 };
    let w = w.check().unwrap();
    let e = run_pomcp_trial(&hidden, &w, 40, 9, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("filter") && e.contains("likelihood"), "{e}");
    assert!(run_trial(&m, PlannerKind::Pomcp, &w, 40, 9, 0).steps > 0);
}

/// The history summary never reads the hidden part of the state: along one real history,
/// states that differ only in rock qualities give the same summary and the same preferred
/// actions. It marks a sampled rock collected and counts readings.
#[test]
fn rock_sample_knowledge_reads_the_history_only() {
    use rademacher::model::object::ObjState;
    let m = rs(7, 8, false, 0);
    let mut rng = stream(5, Purpose::Validation, &[]);
    let s0 = m.initial_state(&mut rng);
    let flipped = |s: &ObjState<Robot>| {
        let mut t = *s;
        for j in 0..8 {
            t = t.with_value(j, 1 - s.values()[j]);
        }
        t
    };
    let (mut legal, mut pa, mut pb) = (Vec::new(), Vec::new(), Vec::new());
    let mut k = m.initial_summary();
    assert_eq!(k.0, vec![RockEvidence::default(); 8]);
    let mut s = s0;
    // South twice reaches rock 1 at (0, 1); check it, sample it, check rock 0 from afar.
    for a in [SOUTH, SOUTH, CHECK + 1, SAMPLE, CHECK, CHECK] {
        m.legal_actions(&s, &mut legal);
        assert!(legal.contains(&a), "{a} is legal here");
        let st = m.step(&s, a, &mut rng);
        m.update_summary(&mut k, a, &st.obs, &st.next);
        let (mut ka, mut kb) = (k.clone(), k.clone());
        // The same (a, o) with the hidden qualities flipped leaves the same summary.
        let other = flipped(&st.next);
        m.update_summary(&mut ka, EAST, &0, &st.next);
        m.update_summary(&mut kb, EAST, &0, &other);
        assert_eq!(ka, kb);
        m.legal_actions(&st.next, &mut legal);
        m.preferred_actions(&k, &st.next, &legal, &mut pa);
        m.preferred_actions(&k, &other, &legal, &mut pb);
        assert_eq!(pa, pb, "after {a}: the preferred set read the hidden state");
        assert!(pa.iter().all(|x| legal.contains(x)));
        s = st.next;
    }
    assert_eq!(
        s.known().collected,
        1 << 1,
        "rock 1 is collected after Sample on its cell"
    );
    assert_eq!(k.0[1].readings, 1, "one reading of rock 1");
    assert!(k.0[1].certain, "read at distance 0: certain");
    assert_eq!(k.0[0].readings, 2, "two readings of rock 0");
    m.legal_actions(&s, &mut legal);
    assert!(
        !legal.contains(&(CHECK + 1)),
        "a collected rock's check is not offered"
    );
    assert!(
        !legal.contains(&SAMPLE),
        "a collected rock is not offered for sampling"
    );
    assert!(legal.contains(&CHECK), "rock 0's check still is");
    m.preferred_actions(&k, &s, &legal, &mut pa);
    assert!(pa.iter().all(|a| legal.contains(a)));
}

/// A corridor with one observation: three steps east end the episode. Nothing is rare, so no
/// step may count as deprived (the exit step is not tracked).
struct Corridor;

impl rademacher::model::Pomdp for Corridor {
    type State = u8;
    type Obs = u8;
    fn num_actions(&self) -> usize {
        2
    }
    fn discount(&self) -> f64 {
        0.95
    }
}

impl Generative for Corridor {
    fn initial_state<R: rand::Rng + ?Sized>(&self, _rng: &mut R) -> u8 {
        0
    }
    fn step<R: rand::Rng + ?Sized>(
        &self,
        s: &u8,
        a: rademacher::model::ActionId,
        _rng: &mut R,
    ) -> rademacher::model::Step<u8, u8> {
        let next = if a == 0 { s + 1 } else { *s };
        rademacher::model::Step {
            next,
            obs: 0,
            reward: if next == 3 { 10.0 } else { -1.0 },
        }
    }
    fn is_terminal(&self, s: &u8) -> bool {
        *s >= 3
    }
}

impl SearchHints for Corridor {
    type Summary = ();
}

#[test]
fn an_exit_without_a_rare_observation_counts_no_deprivation() {
    use rademacher::planner::episode::run_pomcp_trial;
    let p = params(200, 10, 10.0).check().unwrap();
    for t in 0..5 {
        let r = run_pomcp_trial(&Corridor, &p, 20, 3, t).unwrap();
        assert_eq!(r.steps, 3, "trial {t} did not head for the exit");
        assert_eq!(r.deprivations, 0, "trial {t}");
    }
}

/// Tiger's smart rollout listens; the knowledge levels reach the search.
#[test]
fn tiger_smart_rollout_listens() {
    let t = Tiger::default();
    let (mut out, legal) = (Vec::new(), vec![0, 1, 2]);
    t.preferred_actions(&(), &0, &legal, &mut out);
    assert_eq!(out, vec![rademacher::domains::tiger::LISTEN]);
}

/// POMCP's reinvigoration keeps only perturbations consistent with the last reading: after a
/// check at distance 0 (exact), a flip of that rock is always rejected; a flip of another rock
/// is kept.
#[test]
fn perturbation_is_consistent_with_the_last_observation() {
    let m = rs(7, 8, false, 0);
    let mut rng = stream(6, Purpose::Validation, &[]);
    let mut s = m.initial_state(&mut rng);
    for a in [SOUTH, SOUTH] {
        s = m.step(&s, a, &mut rng).next;
    }
    // On rock 1's cell: an exact check.
    let st = m.step(&s, CHECK + 1, &mut rng);
    let (mut kept, mut flipped_1) = (0, 0);
    for _ in 0..400 {
        if let Some(t) = m.perturb(&st.next, (CHECK + 1, &st.obs), &mut rng) {
            kept += 1;
            flipped_1 += usize::from(t.values()[1] != st.next.values()[1]);
        }
    }
    assert_eq!(
        flipped_1, 0,
        "a flip contradicting an exact reading was kept"
    );
    // About 7 of 8 flips touch another rock and are kept.
    assert!((300..=400).contains(&kept), "{kept} of 400 kept");
}

/// The reference's particle budget: as many particles as simulations, a sixteenth of them added
/// as transforms after every real step, each consistent with the real reading.
#[test]
fn reference_particle_budget_and_transforms() {
    use rademacher::planner::belief::Particles;
    let p = SearchParams::new(Budget::Sims(1024)).check().unwrap();
    assert_eq!((p.particle_count(), p.transform_count()), (1024, 64));
    let timed = SearchParams::new(Budget::Time(std::time::Duration::from_millis(5)));
    assert_eq!(
        (timed.particle_count(), timed.transform_count()),
        (1000, 62)
    );
    let mut few = SearchParams::new(Budget::Sims(8));
    assert_eq!(few.transform_count(), 1);
    few.transforms = Some(0);
    assert_eq!(few.transform_count(), 0);

    let m = rs(7, 8, false, 0);
    let mut rng = stream(8, Purpose::Validation, &[]);
    let mut belief = Particles::initial(&m, p.particle_count(), &mut rng);
    // A move reads nothing: the child's 10 particles plus 64 transforms.
    let child: Vec<_> = belief.states[..10]
        .iter()
        .map(|s| m.step(s, SOUTH, &mut rng).next)
        .collect();
    let info = belief.track(&m, SOUTH, &0, Some(&child), &p, &mut rng);
    assert!(!info.deprived);
    assert_eq!(belief.states.len(), 74);
    // On rock 1's cell (0,1) an exact check: every transform agrees with the reading.
    let child: Vec<_> = belief.states[..10]
        .iter()
        .map(|s| m.step(s, SOUTH, &mut rng).next)
        .collect();
    belief.track(&m, SOUTH, &0, Some(&child), &p, &mut rng);
    let good = 1u64;
    let child: Vec<_> = (belief.states.iter())
        .filter(|s| s.values()[1] == 1)
        .cloned()
        .collect();
    assert!(!child.is_empty());
    belief.track(&m, CHECK + 1, &good, Some(&child), &p, &mut rng);
    assert_eq!(belief.states.len(), child.len() + 64);
    assert!(belief.states.iter().all(|s| s.values()[1] == 1));
}

/// Oracle for Rock Sample's list-free legal draw: from the same stream it draws the action
/// that listing the legal actions and picking one with `random_range(0..len)` draws, at every
/// cell, every set of sampled rocks tried, single and joint checks.
#[test]
fn rock_sample_random_legal_action_equals_listing_and_picking() {
    use rademacher::model::object::ObjectDomain;
    for (m, n, joint) in [(7, 8, false), (11, 11, false), (5, 3, true), (4, 1, false)] {
        let d = RockSample::new(m, n, joint, 2).unwrap();
        let mut draw = stream(5, Purpose::Validation, &[m as u64, joint as u64]);
        let mut buf = Vec::new();
        for x in 0..m as u8 {
            for y in 0..m as u8 {
                for _ in 0..6 {
                    let collected = draw.random_range(0..1u32 << n) as u16;
                    let r = Robot {
                        x,
                        y,
                        exited: false,
                        collected,
                    };
                    let seed = draw.random_range(0..u64::MAX);
                    let mut a = stream(seed, Purpose::Validation, &[]);
                    let mut b = a.clone();
                    d.legal_actions(&r, &mut buf);
                    let want = buf[b.random_range(0..buf.len())];
                    assert_eq!(
                        d.random_legal_action(&r, &mut Vec::new(), &mut a),
                        Some(want)
                    );
                    assert_eq!(a.random_range(0..1u64 << 40), b.random_range(0..1u64 << 40));
                }
            }
        }
        let gone = Robot {
            x: 0,
            y: 0,
            exited: true,
            collected: 0,
        };
        assert_eq!(d.random_legal_action(&gone, &mut buf, &mut draw), None);
    }
}
