//! DESPOT, AR-DESPOT and OO-DESPOT: the bounds, the determinism of the scenarios, the exact
//! belief of OO-DESPOT, Tiger's optimum, and the refusals.

mod common;

use rademacher::domains::rock_sample::RockSample;
use rademacher::domains::tiger::Tiger;
use rademacher::model::object::JointModel;
use rademacher::model::{Explicit, Generative, Pomdp, SearchHints};
use rademacher::params::{Checked, ParamGuard};
use rademacher::planner::agent::Agent;
use rademacher::planner::belief::{Belief, ObjectBelief, Particles};
use rademacher::planner::despot::{search, DespotParams};
use rademacher::planner::episode::run_trials;
use rademacher::planner::{Budget, PlannerKind, Rollout, SearchParams};
use rademacher::rng::{stream, Purpose};
use rademacher::stats::mean_se;

fn despot_params(trials: u64, k: usize, lambda: f64) -> Checked<SearchParams> {
    let mut p = SearchParams::new(Budget::Sims(trials));
    p.despot = Some(DespotParams {
        scenarios: k,
        lambda,
        ..DespotParams::default()
    });
    p.check().unwrap()
}

fn rs(m: usize, n: usize) -> JointModel<RockSample> {
    RockSample::new(m, n, false, 3).unwrap().joint_model()
}

/// Tiger's bounds hold at the prior against its exact optimum (value iteration on the belief
/// simplex): listening for ever below, the uninformed bound above; and the search's root
/// bounds stay ordered.
#[test]
fn tiger_bounds_hold_at_the_exact_optimum() {
    let t = Tiger::default();
    let v = t.optimal_value(None, 1000);
    let g = t.discount();
    let (a, low) = t.despot_lower_bound(&0).unwrap();
    assert_eq!(a, rademacher::domains::tiger::LISTEN);
    // Listening for ever, evaluated exactly: every step pays -1.
    assert!((low - (-1.0 / (1.0 - g))).abs() < 1e-12);
    let high = t.reward_range().unwrap().1 / (1.0 - g);
    assert!(low <= v && v <= high, "{low} <= {v} <= {high}");
    let p = despot_params(200, 200, 0.0);
    let b = Particles::initial(&t, 1000, &mut stream(1, Purpose::Planner, &[0]));
    let r = search(
        &t,
        &b,
        &p,
        p.despot.as_ref().unwrap(),
        &(),
        &mut stream(1, Purpose::Planner, &[1]),
    );
    let d = r.despot.unwrap();
    assert!(d.root_lower <= d.root_upper, "{d:?}");
    assert!(
        d.root_lower >= low - 1e-9 && d.root_upper <= high + 1e-9,
        "{d:?}"
    );
}

/// The same seed gives the same tree; more trials only ever tighten the root's bounds (the
/// trials of a shorter search are the first trials of a longer one).
#[test]
fn the_scenarios_fix_the_tree_and_trials_only_tighten_it() {
    let m = rs(5, 3);
    let b = ObjectBelief::initial(&m, &mut stream(2, Purpose::Planner, &[0]));
    let k = m.initial_summary();
    let run = |trials: u64, lambda: f64| {
        let p = despot_params(trials, 64, lambda);
        search(
            &m,
            &b,
            &p,
            p.despot.as_ref().unwrap(),
            &k,
            &mut stream(2, Purpose::Planner, &[1]),
        )
    };
    for lambda in [0.0, 0.05] {
        let (a, b2) = (run(40, lambda), run(40, lambda));
        assert_eq!(a.action, b2.action);
        assert_eq!(a.root, b2.root);
        assert_eq!(a.despot, b2.despot);
        let mut last = (f64::NEG_INFINITY, f64::INFINITY);
        for n in [1, 2, 4, 8, 16, 32] {
            let d = run(n, lambda).despot.unwrap();
            assert!(d.root_lower <= d.root_upper + 1e-9, "{n}: {d:?}");
            assert!(
                d.root_lower >= last.0 - 1e-9,
                "{n}: the lower bound fell: {d:?}"
            );
            assert!(
                d.root_upper <= last.1 + 1e-9,
                "{n}: the upper bound rose: {d:?}"
            );
            last = (d.root_lower, d.root_upper);
        }
    }
}

/// OO-DESPOT's belief, stepped by its own plans and the real readings, is the exact joint
/// Bayes filter over every rock configuration.
#[test]
fn oo_despot_belief_equals_the_exact_bayes_filter() {
    use rademacher::model::at_belief::bayes_update;
    use rademacher::model::ObjectFactored;
    let m = rs(4, 3);
    let p = despot_params(20, 50, 0.0);
    let mut rng = stream(3, Purpose::Planner, &[0]);
    let mut env = stream(3, Purpose::Planner, &[1]);
    let mut agent = Agent::new(&m, ObjectBelief::initial(&m, &mut rng));
    let mut exact = Vec::new();
    m.initial_distribution(&mut exact);
    let mut truth = m.true_initial_state(&mut env);
    let mut checks = 0;
    for _ in 0..15 {
        if m.is_terminal(&truth) {
            break;
        }
        let a = agent.plan(&m, &p, &mut rng).action;
        let step = m.step(&truth, a, &mut env);
        if m.is_terminal(&step.next) {
            break;
        }
        exact = bayes_update(&m, &exact, a, &step.obs).unwrap();
        agent.observe(&m, a, &step.obs, &p, &mut rng);
        let marg = agent.belief.object_marginals(&m);
        for (s, pr) in &exact {
            let q: f64 = (0..m.num_objects())
                .map(|j| marg[j][m.object_value(s, j)])
                .product();
            assert!((pr - q).abs() < 1e-12, "{pr} vs {q} at {s:?}");
            checks += 1;
        }
        truth = step.next;
    }
    assert!(checks > 0);
}

/// DESPOT at a modest budget (100 trials of 500 scenarios a step) reaches Tiger's optimum
/// within 2 SE over 200 episodes of the default horizon.
#[test]
fn tiger_despot_reaches_the_optimum() {
    let t = Tiger::default();
    let v = t.optimal_value(None, 1000);
    let mut p = SearchParams::new(Budget::Sims(100));
    p.despot = Some(DespotParams::default());
    p.rollout = Rollout::Legal;
    let p = p.check().unwrap();
    let steps = p.depth_limit(t.discount());
    let trials = run_trials(&t, PlannerKind::Despot, &p, steps, 200, 5).unwrap();
    let (mean, se) = mean_se(trials.iter().map(|x| x.discounted_return));
    eprintln!("Tiger DESPOT, 100 trials/step: {mean:.2} ± {se:.2} (optimum {v:.2})");
    assert!(
        (mean - v).abs() <= 2.0 * se,
        "{mean:.2} ± {se:.2} is not within 2 SE of the optimum {v:.2}"
    );
}

/// A plan record of DESPOT is the same with 1 and 2 threads, and records the searches.
#[test]
fn a_despot_record_is_the_same_on_one_and_two_threads() {
    let run = |threads: &str| {
        let args = [
            "--domain",
            "rocksample",
            "--size",
            "5,3",
            "--planner",
            "oo-despot",
            "--sims",
            "20",
            "--scenarios",
            "50",
            "--trials",
            "4",
            "--steps",
            "15",
            "--lambda",
            "0.01",
        ];
        common::plan_record(&args, threads)
    };
    let (a, b) = (run("1"), run("2"));
    assert_eq!(a, b);
    let d = &a["summary"]["despot"];
    assert!(d["trials_per_step"].as_f64().unwrap() > 0.0, "{d}");
    assert_eq!(a["params"]["search"]["despot"]["lambda"], 0.01);
}

/// Bad DESPOT input: one line naming the value, a non-zero exit, no record.
#[test]
fn bad_despot_input_is_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    let base = ["plan", "--domain", "tiger", "--trials", "1"];
    for (extra, name) in [
        (["--planner", "despot", "--scenarios", "0"], "scenarios"),
        (["--planner", "despot", "--xi", "0"], "xi"),
        (["--planner", "despot", "--xi", "1.5"], "xi"),
        (["--planner", "despot", "--lambda", "-1"], "lambda"),
        (["--planner", "despot", "--max-depth", "0"], "--max-depth"),
        (["--planner", "despot", "--tree", "smart"], "tree"),
        (
            ["--planner", "despot", "--rollout", "hidden-state"],
            "rollout",
        ),
        (["--planner", "pomcp", "--scenarios", "10"], "--scenarios"),
    ] {
        let args: Vec<&str> = base.iter().chain(extra.iter()).copied().collect();
        common::rejects(&args, &[name], Some(&out));
    }
    // Rock cells: a bad cell, a wrong count, a domain without rocks.
    let rs = [
        "plan",
        "--domain",
        "rocksample",
        "--size",
        "5,2",
        "--planner",
        "despot",
    ];
    for (cells, needles) in [
        ("1,0;5,1", &["rock 1 at (5, 1)", "off the 5x5 grid"][..]),
        ("1,0;1,0", &["rock 1 at (1, 0)", "holds another rock"]),
        ("1,0", &["1 cells for 2 rocks"]),
        ("1,0;x", &["cell 'x' is not X,Y"]),
    ] {
        let args: Vec<&str> = rs.iter().copied().chain(["--rock-cells", cells]).collect();
        common::rejects(&args, needles, Some(&out));
    }
    let args = [&base[..], &["--planner", "despot", "--rock-cells", "1,0"]].concat();
    common::rejects(&args, &["not tiger"], Some(&out));
}

/// `--clock cpu` is recorded with a time budget and refused without one, in one line and with
/// no record.
#[test]
fn the_cpu_clock_is_recorded_and_needs_a_time_budget() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.json");
    for planner in ["despot", "pomcp"] {
        let run = |extra: &[&str]| {
            assert_cmd::Command::cargo_bin("rademacher")
                .unwrap()
                .args([
                    "plan",
                    "--domain",
                    "rocksample",
                    "--size",
                    "4,4",
                    "--planner",
                    planner,
                ])
                .args(["--trials", "2", "--steps", "3", "--quiet", "--json"])
                .arg(&out)
                .args(extra)
                .output()
                .unwrap()
        };
        let ok = run(&["--clock", "cpu", "--time-ms", "10"]);
        assert!(
            ok.status.success(),
            "{}",
            String::from_utf8_lossy(&ok.stderr)
        );
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(rec["params"]["search"]["clock"], "cpu");
        std::fs::remove_file(&out).unwrap();
        let bad = run(&["--clock", "cpu"]);
        let err = String::from_utf8_lossy(&bad.stderr);
        assert!(
            !bad.status.success() && err.trim().lines().count() == 1,
            "{err}"
        );
        assert!(
            err.contains("--clock cpu") && err.contains("--time-ms"),
            "{err}"
        );
        assert!(!out.exists());
    }
}
