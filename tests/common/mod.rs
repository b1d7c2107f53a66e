//! Helpers shared by the integration tests.
#![allow(dead_code)]

use rademacher::domains::line_sense::{FactoredLineSense, GenParams, LineSense};
use rademacher::model::partition::Partition;
use rademacher::rng::{stream, Purpose};
use std::sync::Arc;

/// A generated instance with `n` objects and `l` cells.
pub fn instance(n: usize, l: usize, seed: u64) -> Arc<LineSense> {
    let p = GenParams {
        objects: n,
        locations: l,
        ..GenParams::default()
    };
    Arc::new(LineSense::generate(&p, &mut stream(seed, Purpose::Instance, &[0])).unwrap())
}

/// The canonical factored model with `m` factors.
pub fn factored(inst: &Arc<LineSense>, m: usize) -> FactoredLineSense {
    inst.factored(&Partition::canonical(inst.objects, m).unwrap())
        .unwrap()
}

/// Runs the CLI with `args` (plus `--json FILE` when `json` is given) and expects a failure with
/// exactly one line on stderr naming every needle, no panic, and no JSON file left behind.
pub fn rejects(args: &[&str], needles: &[&str], json: Option<&std::path::Path>) {
    let mut cmd = assert_cmd::Command::cargo_bin("rademacher").unwrap();
    cmd.args(args);
    if let Some(j) = json {
        cmd.arg("--json").arg(j);
    }
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(
        err.trim().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: '{n}' not in: {err}");
    }
    if let Some(j) = json {
        assert!(!j.exists(), "{args:?} left {j:?} behind");
    }
}

/// `f_pi(x_j)` for every enumerated tree (rows) and every sample of `ts` (columns).
pub fn tree_f_values<M: rademacher::model::Explicit>(
    m: &M,
    ts: &rademacher::rademacher::TrainingSet<M::State, M::Obs>,
    horizon: usize,
) -> Vec<Vec<f64>> {
    let trees = rademacher::policy_tree::enumerate_trees(m, ts.action, horizon, 200_000).unwrap();
    let mut ev = rademacher::policy_tree::Evaluator::new(m, horizon);
    trees
        .iter()
        .map(|t| {
            ts.samples
                .iter()
                .map(|x| ev.f(t, x.reward, x.obs, &x.next))
                .collect()
        })
        .collect()
}

/// Per sign vector, `max over rows of (1/k) sum_j sigma_j f_j`: the brute-force supremum.
pub fn max_per_draw(f: &[Vec<f64>], signs: &rademacher::rademacher::SignDraws) -> Vec<f64> {
    (0..signs.draws())
        .map(|d| {
            let s = signs.draw(d);
            f.iter()
                .map(|row| row.iter().zip(s).map(|(a, b)| a * b).sum::<f64>() / row.len() as f64)
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect()
}

/// `max over enumerated trees |Q_hat - Q|` on any explicit model.
pub fn brute_deviation<M: rademacher::model::Explicit>(
    m: &M,
    ts: &rademacher::rademacher::TrainingSet<M::State, M::Obs>,
    h: usize,
) -> f64 {
    let a = ts.action;
    let mut init = Vec::new();
    m.initial_distribution(&mut init);
    let mut ev = rademacher::policy_tree::Evaluator::new(m, h);
    let (mut trans, mut obs) = (Vec::new(), Vec::new());
    let n = ts.len() as f64;
    rademacher::policy_tree::enumerate_trees(m, a, h, 200_000)
        .unwrap()
        .iter()
        .map(|t| {
            let q_hat = ts
                .samples
                .iter()
                .map(|x| ev.f(t, x.reward, x.obs, &x.next))
                .sum::<f64>()
                / n;
            let q: f64 = init
                .iter()
                .map(|(c, pc)| {
                    let mut v = m.expected_reward(c, a);
                    if h > 0 {
                        m.transitions(c, a, &mut trans);
                        for (c2, pt) in &trans {
                            m.observations(a, c2, &mut obs);
                            for &(o, po) in &obs {
                                v += m.discount() * pt * po * ev.value_first(t, o, c2);
                            }
                        }
                    }
                    pc * v
                })
                .sum();
            (q_hat - q).abs()
        })
        .fold(0.0, f64::max)
}

pub mod toy_oracle;

/// The model checker passes on a domain's joint model (built by the caller), on each factor of
/// the canonical two-group split of its objects, and on their product.
pub fn checks_factor_and_product<D: rademacher::model::object::ObjectDomain>(
    d: Arc<D>,
    cfg: &rademacher::model::check::CheckConfig,
    seed: u64,
) {
    use rademacher::model::check::check_model;
    use rademacher::model::object::{Factorisation, ProductModel, RewardScale};
    use rademacher::model::Factored as _;
    let n = d.num_objects();
    let fm =
        Factorisation::new(d, &Partition::canonical(n, 2).unwrap(), RewardScale::Split).unwrap();
    for (i, f) in fm.factors().iter().enumerate() {
        let r = check_model(f, cfg, &mut stream(seed, Purpose::Validation, &[i as u64])).unwrap();
        let shown = &r.failures[..r.failures.len().min(3)];
        assert!(r.passed(), "factor {i}: {shown:?}");
    }
    let p = ProductModel::new(&fm);
    let r = check_model(&p, cfg, &mut stream(seed, Purpose::Validation, &[99])).unwrap();
    let shown = &r.failures[..r.failures.len().min(3)];
    assert!(r.passed(), "product: {shown:?}");
}

/// OO-POMCP's per-object update equals the exact joint Bayes update over every state of a
/// small joint model, along `episodes` episodes of at most `steps` uniformly random legal
/// actions from the true start (states that two predecessors reach are merged).
pub fn factored_update_equals_joint_bayes<D: rademacher::model::ObjectHints>(
    m: &rademacher::model::object::JointModel<D>,
    episodes: u64,
    steps: usize,
    seed: u64,
) {
    use rademacher::model::{Explicit, Generative, ObjectFactored};
    use rademacher::planner::belief::ObjectBelief;
    use rand::RngExt;
    let n = m.num_objects();
    for episode in 0..episodes {
        let mut rng = stream(seed, Purpose::Validation, &[episode]);
        let mut belief = Vec::new();
        m.initial_distribution(&mut belief);
        let mut fact = ObjectBelief::initial(m, &mut rng);
        let mut truth = m.true_initial_state(&mut rng);
        let (mut trans, mut obs, mut legal) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..steps {
            if m.is_terminal(&truth) {
                break;
            }
            m.legal_actions(&truth, &mut legal);
            let a = legal[rng.random_range(0..legal.len())];
            let step = m.step(&truth, a, &mut rng);
            let mut next = std::collections::BTreeMap::new();
            for (s, p) in &belief {
                m.transitions(s, a, &mut trans);
                for (s2, pt) in &trans {
                    m.observations(a, s2, &mut obs);
                    let po = obs.iter().find(|x| x.0 == step.obs).map_or(0.0, |x| x.1);
                    *next.entry(*s2).or_insert(0.0) += p * pt * po;
                }
            }
            let z: f64 = next.values().sum();
            assert!(z > 0.0, "the real reading has probability 0");
            belief = next.into_iter().map(|(s, p)| (s, p / z)).collect();
            fact.track(m, a, &step.obs);
            truth = step.next;
            for (s, p) in &belief {
                let q: f64 = (0..n)
                    .map(|j| fact.marginals[j][m.object_value(s, j)])
                    .product();
                assert!((p - q).abs() < 1e-12, "{p} vs {q} at {s:?}");
            }
        }
    }
}

/// Runs the CLI with `args`, expects success, and gives its stdout.
pub fn succeeds(args: &[&str]) -> Vec<u8> {
    succeeds_with_threads(args, None)
}

/// [`succeeds`] with `RAYON_NUM_THREADS` set to `threads` when given.
pub fn succeeds_with_threads(args: &[&str], threads: Option<&str>) -> Vec<u8> {
    let mut cmd = assert_cmd::Command::cargo_bin("rademacher").unwrap();
    cmd.args(args);
    if let Some(t) = threads {
        cmd.env("RAYON_NUM_THREADS", t);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// `rademacher plan ARGS --json - --quiet` on `threads` threads: its record, timings stripped.
#[allow(dead_code)]
pub fn plan_record(args: &[&str], threads: &str) -> serde_json::Value {
    let all: Vec<&str> = ["plan"]
        .into_iter()
        .chain(args.iter().copied())
        .chain(["--json", "-", "--quiet"])
        .collect();
    let mut v: serde_json::Value =
        serde_json::from_slice(&succeeds_with_threads(&all, Some(threads))).unwrap();
    strip_timings(&mut v);
    v
}

/// Remove every wall-clock field (a key holding `second`) from a record, in place: what is
/// left is bit-identical for a seed.
#[allow(dead_code)]
pub fn strip_timings(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !k.contains("second"));
            m.values_mut().for_each(strip_timings);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_timings),
        _ => {}
    }
}
