//! The `.pomdp` format from the CLI: `plan --pomdp` on the shipped Tiger file against the
//! crate's Tiger, `instance --pomdp-out` read back exactly, and bad files refused in one line.

mod common;

use rademacher::domains::pomdp_file::{parse, write, FileModel};
use rademacher::model::object::JointModel;
use std::sync::Arc;

const TIGER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/tiger.pomdp");

fn returns(record: &serde_json::Value) -> (f64, f64) {
    let s = &record["summary"];
    (
        s["discounted_return_mean"].as_f64().unwrap(),
        s["discounted_return_std_err"].as_f64().unwrap(),
    )
}

/// POMCP on the shipped Tiger file gives the crate's Tiger returns: the same seed, settings
/// and trials, the two means within 3 combined SE. The record names the file and its digest.
#[test]
fn pomcp_on_the_tiger_file_gives_tigers_returns() {
    // The same settings on both: a small file's defaults are ours (QMDP's rollout, its spread
    // as c, the exact belief), the built-in Tiger's the reference's.
    let common = [
        "--planner",
        "pomcp",
        "--sims",
        "200",
        "--trials",
        "100",
        "--rollout",
        "legal",
        "--ucb",
        "110",
        "--exact-belief",
        "off",
    ];
    let file: Vec<&str> = ["--pomdp", TIGER].iter().chain(&common).copied().collect();
    let built: Vec<&str> = ["--domain", "tiger"]
        .iter()
        .chain(&common)
        .copied()
        .collect();
    let (a, b) = (
        common::plan_record(&file, "2"),
        common::plan_record(&built, "2"),
    );
    assert_eq!(a["params"]["domain"], "pomdp");
    assert_eq!(a["params"]["pomdp"]["file"], TIGER);
    assert!(a["params"]["pomdp"]["digest"]
        .as_str()
        .unwrap()
        .starts_with("fnv1a64:"));
    assert_eq!(a["params"]["gamma"], 0.95);
    let ((ma, sa), (mb, sb)) = (returns(&a), returns(&b));
    let z = (ma - mb) / (sa * sa + sb * sb).sqrt();
    assert!(
        z.abs() < 3.0,
        "file {ma} ± {sa}, built-in {mb} ± {sb}, z = {z}"
    );
    // The same record whatever the thread count.
    assert_eq!(a, common::plan_record(&file, "1"));
}

/// `instance --pomdp-out` writes the toy and RS(4,4); each reads back, and writing the file's
/// own model again gives the same tables.
#[test]
fn instance_writes_files_that_read_back_exactly() {
    let dir = std::env::temp_dir().join(format!("rademacher-pomdp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, extra) in [
        ("toy.pomdp", &["--objects", "2", "--locations", "3"][..]),
        ("rs.pomdp", &["--rocksample", "4,4"]),
    ] {
        let path = dir.join(name);
        let p = path.to_str().unwrap();
        let args: Vec<&str> = ["instance", "--pomdp-out", p]
            .iter()
            .chain(extra)
            .copied()
            .collect();
        common::succeeds(&args);
        let once = parse(&std::fs::read_to_string(&path).unwrap(), p).unwrap();
        let again = write(&JointModel::new(Arc::new(
            FileModel::new(once.clone()).unwrap(),
        )))
        .unwrap();
        assert_eq!(once, parse(&again, "again").unwrap(), "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A file that does not parse, or whose rows do not sum to 1, or a --gamma other than the
/// file's, gets one line and writes no record.
#[test]
fn bad_files_are_refused_in_one_line() {
    let dir = std::env::temp_dir().join(format!("rademacher-pomdp-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read_to_string(TIGER).unwrap();
    let out = dir.join("out.json");
    for (i, (text, needles)) in [
        (
            good.replace("T: open-left uniform", "T: open-left : 0 : 1"),
            &[
                "bad0.pomdp:16:1:",
                "expected a transition probability",
                "'T'",
            ][..],
        ),
        (
            good.replace("0.85 0.15\n0.15 0.85", "0.85 0.15\n0.15 0.84"),
            &["O: listen : tiger-right", "sums to 0.99"],
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let path = dir.join(format!("bad{i}.pomdp"));
        std::fs::write(&path, text).unwrap();
        let p = path.to_str().unwrap();
        common::rejects(
            &["plan", "--pomdp", p, "--planner", "pomcp", "--trials", "1"],
            needles,
            Some(&out),
        );
    }
    common::rejects(
        &[
            "plan",
            "--pomdp",
            TIGER,
            "--planner",
            "pomcp",
            "--trials",
            "1",
            "--gamma",
            "0.9",
        ],
        &["gamma", "file's discount 0.95"],
        Some(&out),
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The exact belief of a table model, updated on its support alone, against Bayes' rule over
/// every state on dense tables: random sparse tables (zeros in T, O and the start), random
/// actions and readings, possible or not.
#[test]
fn the_table_belief_is_bayes_rule_over_every_state() {
    use rademacher::domains::pomdp_file::PomdpTables;
    use rademacher::model::ObjectHints;
    use rand::{RngExt, SeedableRng};
    let mut rng = rademacher::rng::Rng64::seed_from_u64(11);
    let (ns, na, no) = (7, 3, 4);
    // A row of `n` probabilities, about half of them zero, one at least positive.
    let row = |n: usize, rng: &mut rademacher::rng::Rng64| -> Vec<f64> {
        let mut r: Vec<f64> = (0..n)
            .map(|_| {
                if rng.random::<f64>() < 0.5 {
                    0.0
                } else {
                    rng.random::<f64>()
                }
            })
            .collect();
        r[rng.random_range(0..n)] += 0.5;
        let sum: f64 = r.iter().sum();
        r.iter().map(|x| x / sum).collect()
    };
    for case in 0..20 {
        let names = |n: usize| (0..n).map(|i| i.to_string()).collect::<Vec<_>>();
        let tables = PomdpTables {
            discount: 0.9,
            states: names(ns),
            actions: names(na),
            observations: names(no),
            start: row(ns, &mut rng),
            t: (0..na * ns).flat_map(|_| row(ns, &mut rng)).collect(),
            o: (0..na * ns).flat_map(|_| row(no, &mut rng)).collect(),
            reward: (0..na * ns).map(|_| rng.random::<f64>()).collect(),
        };
        let m = FileModel::new(tables.clone()).unwrap();
        let mut k = m.initial_summary();
        let mut dense = tables.start.clone();
        for step in 0..12 {
            let (a, o) = (rng.random_range(0..na), rng.random_range(0..no));
            let mut next: Vec<f64> = (0..ns)
                .map(|s2| {
                    let pred: f64 = (0..ns)
                        .map(|s| dense[s] * tables.transition(a, s, s2))
                        .sum();
                    pred * tables.observation(a, s2, o)
                })
                .collect();
            let sum: f64 = next.iter().sum();
            if sum > 0.0 {
                next.iter_mut().for_each(|x| *x /= sum);
            }
            dense = next;
            m.update_summary(&mut k, a, &(o as u32), &());
            let got = k.probabilities();
            for s in 0..ns {
                assert!(
                    (got[s] - dense[s]).abs() < 1e-12,
                    "case {case} step {step}: b({s}) = {} where Bayes gives {}",
                    got[s],
                    dense[s]
                );
            }
            if sum == 0.0 {
                // An impossible reading empties the belief; start again from the start.
                k = m.initial_summary();
                dense = tables.start.clone();
            }
        }
    }
}
