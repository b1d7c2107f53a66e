//! A tabular model (`domains::tabular`) given light_bulbs' tables is light_bulbs: the same
//! estimates, bounds, validation rows and planner returns, bit for bit, under one seed. The
//! shipped `models/light_bulbs.json` holds those tables, and the tabular model's derived
//! models pass the model checker with an exact factored update.

#[path = "../examples/light_bulbs.rs"]
#[allow(dead_code)]
mod light_bulbs;

use light_bulbs::Bulbs;
use rademacher::domains::tabular::{Tabular, TabularSpec};
use rademacher::model::at_belief::bayes_update;
use rademacher::model::check::{check_likelihoods, check_model, CheckConfig};
use rademacher::model::{Explicit, Factored, Generative};
use rademacher::planner::belief::ObjectBelief;
use rademacher::prelude::*;
use rademacher::rng::{stream, Purpose};
use std::sync::Arc;

/// light_bulbs' tables: inspect(j) is action j, replace(j) action n + j; reading 0 "looks
/// working", 1 "looks broken".
fn bulbs_spec(n: usize) -> TabularSpec {
    let acts = 2 * n;
    let per = |f: &dyn Fn(usize, usize) -> Vec<Vec<f64>>| -> Vec<Vec<Vec<Vec<f64>>>> {
        (0..n)
            .map(|j| (0..acts).map(|a| f(j, a)).collect())
            .collect()
    };
    TabularSpec {
        discount: 0.95,
        shared_reward: (0..acts).map(|a| if a < n { -1.0 } else { 0.0 }).collect(),
        prior: vec![vec![0.7, 0.3]; n],
        transition: per(&|j, a| {
            if a == n + j {
                vec![vec![1.0, 0.0], vec![1.0, 0.0]]
            } else {
                vec![vec![0.9, 0.1], vec![0.0, 1.0]]
            }
        }),
        observation: per(&|j, a| {
            if a == j {
                vec![vec![0.8, 0.2], vec![0.2, 0.8]]
            } else {
                vec![vec![1.0, 0.0], vec![1.0, 0.0]]
            }
        }),
        reward: (0..n)
            .map(|j| {
                (0..acts)
                    .map(|a| {
                        if a == n + j {
                            vec![-5.0, 10.0]
                        } else {
                            vec![0.0, 0.0]
                        }
                    })
                    .collect()
            })
            .collect(),
        actions: Some(
            (0..n)
                .map(|j| format!("inspect{j}"))
                .chain((0..n).map(|j| format!("replace{j}")))
                .collect(),
        ),
    }
}

fn tab(n: usize) -> Arc<Tabular> {
    Arc::new(Tabular::new(bulbs_spec(n)).unwrap())
}

#[test]
fn the_shipped_light_bulbs_file_holds_the_examples_tables() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/light_bulbs.json");
    let spec: TabularSpec = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(spec, bulbs_spec(4));
}

#[test]
fn estimates_bounds_and_validation_equal_light_bulbs() {
    let (bulbs, t) = (Arc::new(Bulbs { n: 4 }), tab(4));
    let parts = [
        Partition::parse("0,1,2,3", 4).unwrap(),
        Partition::parse("0,1/2,3", 4).unwrap(),
        Partition::parse("0/1/2/3", 4).unwrap(),
    ];
    // The exact supremum only: a sampled tree draws its actions from a hash of the readings
    // it has seen (`policy_tree::sample`), and light_bulbs labels its readings 1 and 2 where
    // the table's labels are digits, so the two draw different trees of one distribution.
    for sup in [SupMode::Exact {
        max_nodes: 10_000_000,
    }] {
        let params = EstimateParams {
            samples: 12,
            sigma: SigmaMode::MonteCarlo { draws: 50 },
            sup,
            horizons: vec![2],
            partitions: parts.to_vec(),
            instances: 1,
            generation: None,
            instance_file: None,
            reward_scale: Default::default(),
        }
        .check_for(4)
        .unwrap();
        for p in &parts {
            let a = estimate_unit_on(&bulbs, 0, p, 2, &params, 7).unwrap();
            let b = estimate_unit_on(&t, 0, p, 2, &params, 7).unwrap();
            assert_eq!(a.r_hat_max.to_bits(), b.r_hat_max.to_bits(), "{p}");
            assert_eq!(a.std_err.to_bits(), b.std_err.to_bits(), "{p}");
        }
    }
    let joint = JointParams {
        ns: vec![50],
        delta: 0.05,
        horizon: 2,
        sigma_draws: 30,
        instance_file: None,
        rows_delta: None,
    };
    let ra = joint_rows_on(&bulbs, &parts, &joint, 3, 10_000_000).unwrap();
    let rb = joint_rows_on(&t, &parts, &joint, 3, 10_000_000).unwrap();
    assert_eq!(
        serde_json::to_string(&ra).unwrap(),
        serde_json::to_string(&rb).unwrap()
    );
    let validate = ValidateParams {
        ns: vec![50],
        trials: 4,
        delta: 0.05,
        horizon: 2,
        partitions: parts.to_vec(),
        sigma_draws: 30,
        count_agent_cell: false,
        max_nodes: 10_000_000,
        instance_file: None,
    }
    .check_for(4)
    .unwrap();
    for p in &parts {
        let a = validate_row_on(&bulbs, 1.0, p, 50, &validate, 5).unwrap();
        let b = validate_row_on(&t, 1.0, p, 50, &validate, 5).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap(),
            "{p}"
        );
    }
}

#[test]
fn planner_returns_equal_light_bulbs_trial_for_trial() {
    let (a, b) = (
        JointModel::new(Arc::new(Bulbs { n: 4 })),
        JointModel::new(tab(4)),
    );
    let mut search = SearchParams::new(Budget::Sims(100));
    search.ucb = 15.0;
    let mut despot = search;
    despot.budget = Budget::Sims(5);
    despot.despot = Some(DespotParams {
        scenarios: 20,
        ..DespotParams::default()
    });
    let mut fv = search;
    fv.reuse = false;
    fv.fv =
        Some(FvParams::new(&Partition::canonical(4, 4).unwrap(), None, FvBackup::Factor).unwrap());
    let (search, despot, fv) = (
        search.check().unwrap(),
        despot.check().unwrap(),
        fv.check().unwrap(),
    );
    for kind in [
        PlannerKind::Pomcp,
        PlannerKind::OoPomcp,
        PlannerKind::Despot,
        PlannerKind::OoDespot,
        PlannerKind::FvPomcp,
    ] {
        let p = match kind {
            PlannerKind::FvPomcp => &fv,
            k if k.is_despot() => &despot,
            _ => &search,
        };
        let ta = run_trials(&a, kind, p, 12, 2, 11).unwrap();
        let tb = run_trials(&b, kind, p, 12, 2, 11).unwrap();
        for (x, y) in ta.iter().zip(&tb) {
            assert_eq!(
                x.discounted_return.to_bits(),
                y.discounted_return.to_bits(),
                "{} trial {}",
                kind.name(),
                x.trial
            );
            assert_eq!(x.sims, y.sims, "{}", kind.name());
        }
    }
}

/// A model with several readings per object and moving objects: the derived models pass the
/// checker, and OO-POMCP's factored belief equals the exact Bayes filter.
fn noisy() -> TabularSpec {
    TabularSpec {
        discount: 0.9,
        shared_reward: vec![-0.5, 0.0, 0.25],
        prior: vec![vec![0.6, 0.4], vec![0.2, 0.3, 0.5], vec![0.5, 0.5]],
        transition: vec![
            vec![vec![vec![0.9, 0.1], vec![0.2, 0.8]]; 3],
            vec![
                vec![
                    vec![0.7, 0.2, 0.1],
                    vec![0.1, 0.8, 0.1],
                    vec![0.0, 0.3, 0.7]
                ];
                3
            ],
            vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]; 3],
        ],
        observation: vec![
            vec![vec![vec![0.7, 0.2, 0.1], vec![0.1, 0.3, 0.6]]; 3],
            vec![
                vec![vec![0.5, 0.5], vec![0.5, 0.5], vec![0.5, 0.5]],
                vec![vec![0.9, 0.1], vec![0.4, 0.6], vec![0.1, 0.9]],
                vec![vec![1.0, 0.0]; 3],
            ],
            vec![vec![vec![0.75, 0.25], vec![0.25, 0.75]]; 3],
        ],
        reward: vec![
            vec![vec![1.0, -1.0], vec![0.0, 0.0], vec![0.5, 2.0]],
            vec![vec![0.0, 1.0, 2.0], vec![-1.0, 0.0, 1.0], vec![0.0; 3]],
            vec![vec![0.0, 0.0], vec![3.0, -2.0], vec![0.0, 0.0]],
        ],
        actions: Some(vec!["look".into(), "move".into(), "wait".into()]),
    }
}

#[test]
fn derived_models_of_a_noisy_table_pass_the_checker() {
    let d = Arc::new(Tabular::new(noisy()).unwrap());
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
        let r = check_model(
            &ProductModel::new(&fm),
            &cfg,
            &mut stream(2, Purpose::Validation, &[]),
        )
        .unwrap();
        assert!(r.passed(), "{p} product: {:?}", r.failures);
    }
    let bad = check_likelihoods(&JointModel::new(d), 1e-9);
    assert!(bad.is_empty(), "{bad:?}");
}

#[test]
fn factored_update_of_a_noisy_table_is_exact() {
    let om = JointModel::new(Arc::new(Tabular::new(noisy()).unwrap()));
    let joint = om.model();
    let mut exact = Vec::new();
    joint.initial_distribution(&mut exact);
    let mut rng = stream(3, Purpose::Validation, &[]);
    let mut belief = ObjectBelief::initial(&om, &mut rng);
    let mut s = om.initial_state(&mut rng);
    for t in 0..15 {
        let a = t % 3;
        let st = om.step(&s, a, &mut rng);
        exact = bayes_update(joint, &exact, a, &st.obs).unwrap();
        belief.track(&om, a, &st.obs);
        for (j, m) in belief.marginals.iter().enumerate() {
            for (v, &q) in m.iter().enumerate() {
                let p: f64 = (exact.iter())
                    .filter(|(x, _)| x.values()[j] as usize == v)
                    .map(|(_, p)| p)
                    .sum();
                assert!(
                    (p - q).abs() < 1e-12,
                    "step {t}, object {j}, value {v}: {p} vs {q}"
                );
            }
        }
        s = st.next;
    }
}

fn rad() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("rademacher").unwrap()
}

/// `--model FILE` and `--pomdp FILE` run the analysis and the planners from the command line,
/// and a bad table gets one line naming it, a non-zero exit, and no record.
#[test]
fn the_command_line_runs_on_a_model_file_and_refuses_a_bad_one() {
    let dir = tempfile::tempdir().unwrap();
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/models/light_bulbs.json");
    let out = dir.path().join("e.json");
    rad()
        .args([
            "estimate",
            "--model",
            model,
            "--horizons",
            "1",
            "--samples",
            "8",
        ])
        .args(["--sigma-draws", "20", "--trees", "20", "--quiet", "--json"])
        .arg(&out)
        .assert()
        .success();
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(rec["params"]["instance_file"], model);
    let plan = rad()
        .args([
            "plan",
            "--model",
            model,
            "--planner",
            "oo-pomcp",
            "--trials",
            "2",
        ])
        .args(["--steps", "5", "--sims", "50", "--json", "-"])
        .assert()
        .success();
    let rec: serde_json::Value = serde_json::from_slice(&plan.get_output().stdout).unwrap();
    assert_eq!(rec["params"]["domain"], "tabular");
    assert_eq!(
        rec["params"]["tabular"],
        serde_json::to_value(bulbs_spec(4)).unwrap()
    );
    let tiger = concat!(env!("CARGO_MANIFEST_DIR"), "/models/tiger.pomdp");
    rad()
        .args([
            "estimate",
            "--pomdp",
            tiger,
            "--horizons",
            "0,1",
            "--sup",
            "exact",
        ])
        .args(["--quiet", "--sigma-draws", "20"])
        .assert()
        .success();
    let mut bad = bulbs_spec(4);
    bad.transition[2][5][0] = vec![0.5, 0.4];
    let path = dir.path().join("bad.json");
    std::fs::write(&path, serde_json::to_string(&bad).unwrap()).unwrap();
    for cmd in [
        vec!["estimate", "--horizons", "1", "--json"],
        vec!["plan", "--planner", "pomcp", "--trials", "1", "--json"],
    ] {
        let rec = dir.path().join("never.json");
        let r = rad()
            .args(&cmd)
            .arg(&rec)
            .arg("--model")
            .arg(&path)
            .assert()
            .failure();
        let err = String::from_utf8_lossy(&r.get_output().stderr).to_string();
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains("transition[2][5, 0, :]") && err.contains("0.9"),
            "{err}"
        );
        assert!(!rec.exists());
    }
}
