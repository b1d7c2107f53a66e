//! `rademacher bound` and `rademacher validate` on the command line.

mod common;

use assert_cmd::Command;

fn bin() -> Command {
    Command::cargo_bin("rademacher").unwrap()
}

const NUMBERS: &[&str] = &[
    "bound",
    "--r-hat",
    "0.5",
    "--r-max",
    "2",
    "--gamma",
    "0.5",
    "--actions",
    "3",
    "--k-states",
    "10",
];

fn rejects(args: &[&str], needles: &[&str]) {
    common::rejects(args, needles, None);
}

#[test]
fn bound_from_numbers_matches_the_hand_computation() {
    // 2*0.5 + 3*2/(1-0.5) * sqrt(ln(1200)/200) = 1 + 2.2593927 (see the unit test).
    let out = bin()
        .args(NUMBERS)
        .args(["--n", "100", "--delta", "0.1", "--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let total = v["rows"][0]["paper"]["total"].as_f64().unwrap();
    assert!((total - 3.2593927).abs() < 1e-6, "{total}");
    for f in ["schema_version", "crate_version", "seed", "params", "rows"] {
        assert!(v.get(f).is_some(), "missing {f}");
    }
}

#[test]
fn bound_from_an_estimate_record() {
    let dir = tempfile::tempdir().unwrap();
    let est = dir.path().join("est.json");
    bin()
        .args([
            "estimate",
            "--instances",
            "2",
            "--horizons",
            "1,2",
            "--trees",
            "30",
            "--sigma-draws",
            "50",
            "--quiet",
            "--json",
        ])
        .arg(&est)
        .assert()
        .success();
    let out = bin()
        .args([
            "bound",
            "--target-error",
            "100",
            "--n",
            "100,1000",
            "--json",
            "-",
            "--from",
        ])
        .arg(&est)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4 * 2 * 2, "4 factorisations x 2 horizons x 2 n");
    for r in rows {
        for variant in ["paper", "paper_finite", "per_factor"] {
            let t = &r[variant];
            let (c, g, total) = (
                t["complexity"].as_f64().unwrap(),
                t["range"].as_f64().unwrap(),
                t["total"].as_f64().unwrap(),
            );
            assert!((c + g - total).abs() < 1e-9 && c >= 0.0 && g > 0.0);
        }
        // The finite-horizon range is never larger than the infinite one.
        assert!(r["paper_finite"]["range"].as_f64() <= r["paper"]["range"].as_f64());
    }
}

#[test]
fn bound_bad_inputs() {
    rejects(&[NUMBERS, &["--n", "0"]].concat(), &["n = 0"]);
    rejects(
        &[NUMBERS, &["--delta", "1.5"]].concat(),
        &["delta = 1.5", "(0, 1)"],
    );
    rejects(&[NUMBERS, &["--delta", "0"]].concat(), &["delta = 0"]);
    rejects(
        &[
            "bound",
            "--r-hat",
            "0.5",
            "--r-max",
            "2",
            "--gamma",
            "1",
            "--actions",
            "3",
            "--k-states",
            "10",
        ],
        &["gamma = 1", "[0, 1)"],
    );
    rejects(
        &[
            "bound",
            "--r-hat",
            "-0.5",
            "--r-max",
            "2",
            "--gamma",
            "0.5",
            "--actions",
            "3",
            "--k-states",
            "10",
        ],
        &["r_hat = -0.5"],
    );
    rejects(
        &[
            "bound",
            "--r-hat",
            "0.5",
            "--r-max",
            "-2",
            "--gamma",
            "0.5",
            "--actions",
            "3",
            "--k-states",
            "10",
        ],
        &["r_max = -2"],
    );
    rejects(
        &["bound", "--r-hat", "0.5"],
        &["--r-max", "--gamma", "--actions"],
    );
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old.json");
    std::fs::write(
        &old,
        r#"{"schema_version": 7, "kind": "estimate", "crate_version": "0", "rng": "x", "seed": 1}"#,
    )
    .unwrap();
    rejects(
        &["bound", "--from", old.to_str().unwrap()],
        &["schema_version", "7", "allowed 1"],
    );
    let other = dir.path().join("other.json");
    std::fs::write(
        &other,
        r#"{"schema_version": 1, "kind": "validate", "crate_version": "0", "rng": "x", "seed": 1}"#,
    )
    .unwrap();
    rejects(
        &["bound", "--from", other.to_str().unwrap()],
        &["'validate'", "expected 'estimate'"],
    );
}

#[test]
fn validate_runs_and_rejects_bad_inputs() {
    let out = bin()
        .args([
            "validate",
            "--n",
            "5,20",
            "--trials",
            "4",
            "--factors",
            "1,4",
            "--sigma-draws",
            "20",
            "--horizon",
            "1",
            "--quiet",
            "--json",
            "-",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for r in rows {
        assert_eq!(r["deviations"].as_array().unwrap().len(), 4);
        for variant in ["paper", "paper_finite", "per_factor"] {
            let e = r["exceedance"][variant].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&e));
        }
        assert!(r["deviation_p95"].as_f64() <= r["deviation_max"].as_f64());
    }
    rejects(&["validate", "--n", "0"], &["n = 0"]);
    rejects(&["validate", "--delta", "1.5"], &["delta = 1.5"]);
    rejects(&["validate", "--trials", "0"], &["trials = 0"]);
    rejects(&["validate", "--factors", "9"], &["factors = 9"]);
}

#[test]
fn plan_runs_and_rejects_bad_inputs() {
    let out = bin()
        .args([
            "plan",
            "--domain",
            "rocksample",
            "--size",
            "5,3",
            "--planner",
            "oo-pomcp",
            "--sims",
            "50",
            "--trials",
            "3",
            "--json",
            "-",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for f in ["schema_version", "params", "summary", "trials"] {
        assert!(v.get(f).is_some(), "missing {f}");
    }
    for f in [
        "discounted_return",
        "steps",
        "seconds_per_step",
        "sims_per_second",
    ] {
        assert!(v["trials"][0].get(f).is_some(), "missing trials[].{f}");
    }
    let base = [
        "plan",
        "--domain",
        "tiger",
        "--planner",
        "pomcp",
        "--trials",
        "2",
        "--sims",
        "10",
    ];
    rejects(
        &["plan", "--domain", "mars", "--planner", "pomcp"],
        &["mars"],
    );
    rejects(&["plan", "--domain", "tiger", "--planner", "dqn"], &["dqn"]);
    rejects(
        &[
            "plan",
            "--domain",
            "rocksample",
            "--size",
            "2,5",
            "--planner",
            "pomcp",
        ],
        &["5", "2x2"],
    );
    rejects(
        &[
            "plan",
            "--domain",
            "rocksample",
            "--size",
            "11",
            "--planner",
            "pomcp",
        ],
        &["'11'", "M,N"],
    );
    rejects(
        &[
            "plan",
            "--domain",
            "tiger",
            "--planner",
            "pomcp",
            "--sims",
            "0",
        ],
        &["'0'", "--sims", "a whole number >= 1"],
    );
    rejects(
        &[
            "plan",
            "--domain",
            "tiger",
            "--planner",
            "pomcp",
            "--trials",
            "0",
        ],
        &["'0'", "--trials", "a whole number >= 1"],
    );
    rejects(
        &[&base[..], &["--gamma", "1.2"]].concat(),
        &["gamma = 1.2", "[0, 1)"],
    );
    rejects(&[&base[..], &["--ucb", "-1"]].concat(), &["ucb = -1"]);
}

/// `bound --joint` writes a record whose rows hold every joint form, each at least its
/// complexity term, and rejects bad input with one line.
#[test]
fn joint_bound_record_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("j.json");
    assert_cmd::Command::cargo_bin("rademacher")
        .unwrap()
        .args([
            "bound",
            "--joint",
            "--factors",
            "1,4",
            "--n",
            "50",
            "--horizon",
            "1",
            "--sigma-draws",
            "20",
        ])
        .arg("--json")
        .arg(&out)
        .assert()
        .success();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["kind"], "bound-joint");
    assert_eq!(v["seed"], 1);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    // Every form in the record is the library's joint_bound of the record's own per-action
    // inputs, maximised over actions, bit for bit, and so is the smallest-of-three (each form
    // at delta/3).
    let rec: rademacher::experiment::bound::JointRecord =
        serde_json::from_value(v.clone()).unwrap();
    use rademacher::bound::joint::joint_bound;
    for r in &rec.rows {
        assert_eq!(r.forms.len(), 3);
        let actions = r.per_action.len();
        for (form, t) in &r.forms {
            let again = r
                .per_action
                .iter()
                .map(|(e, x)| joint_bound(*form, e, x, actions, 0.05).unwrap().total)
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(t.total, again, "{form:?}");
            assert!(t.complexity >= 0.0 && t.total >= t.complexity);
        }
        let again = rademacher::bound::joint::tightest(&r.per_action, 0.05).unwrap();
        assert_eq!(r.tightest, again);
        assert_eq!(r.tightest.delta_each, 0.05 / 3.0);
        // Each form at delta/3 is above the same form at delta, action by action.
        for (e, x) in &r.per_action {
            let at = |d: f64| {
                joint_bound(r.tightest.form, e, x, actions, d)
                    .unwrap()
                    .total
            };
            assert!(at(0.05 / 3.0) > at(0.05));
        }
    }
    // The two rows (|C| = 1 and 4) quoted together: delta split over the rows and the forms,
    // each form at delta/6, every row's statement larger than the row's own smallest form.
    let sim = rec.simultaneous.as_ref().expect("two rows");
    assert_eq!((sim.delta, sim.statements), (0.05, 2));
    assert_eq!(sim.delta_each, 0.05 / 2.0 / 3.0);
    for (r, (p, n, t)) in rec.rows.iter().zip(&sim.rows) {
        assert_eq!((p, *n), (&r.partition, r.n));
        assert_eq!(t.delta_each, sim.delta_each);
        assert!(t.terms.total > r.tightest.terms.total, "{t:?}");
        // Oracle: the smallest form of each action at delta/6, largest over actions.
        let actions = r.per_action.len();
        let again = r
            .per_action
            .iter()
            .map(|(e, x)| {
                rademacher::bound::joint::JointForm::ALL
                    .iter()
                    .map(|&f| joint_bound(f, e, x, actions, 0.05 / 6.0).unwrap().total)
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(t.terms.total, again);
    }
    let bad = dir.path().join("bad.json");
    common::rejects(
        &["bound", "--joint", "--sigma-draws", "1"],
        &["draws = 1"],
        Some(&bad),
    );
    common::rejects(
        &["bound", "--joint", "--factors", "9"],
        &["factors = 9"],
        Some(&bad),
    );
    common::rejects(
        &["bound", "--joint", "--horizon", "7"],
        &["horizon = 7"],
        Some(&bad),
    );
}

/// `bound --joint --target-error`: delta is split over the grid of n searched, and the n
/// reported for each form is the smallest of the grid whose row reaches the target (an oracle
/// scan over the record's rows); the split rows are larger than the same rows at delta.
#[test]
fn joint_inversion_splits_delta_over_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    let (split, whole) = (dir.path().join("inv.json"), dir.path().join("whole.json"));
    let base = [
        "bound",
        "--joint",
        "--factors",
        "1,4",
        "--n",
        "40,160,640,2560",
        "--horizon",
        "1",
        "--sigma-draws",
        "30",
    ];
    bin()
        .args(base)
        .args(["--target-error", "12", "--json"])
        .arg(&split)
        .assert()
        .success();
    bin()
        .args(base)
        .arg("--json")
        .arg(&whole)
        .assert()
        .success();
    let (v, w): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&std::fs::read_to_string(&split).unwrap()).unwrap(),
        serde_json::from_str(&std::fs::read_to_string(&whole).unwrap()).unwrap(),
    );
    assert_eq!(v["params"]["delta"], 0.05);
    assert_eq!(v["params"]["rows_delta"], 0.05 / 4.0);
    let inv = &v["inversion"];
    assert_eq!(inv["delta_each"], 0.05 / 4.0);
    let rows = v["rows"].as_array().unwrap();
    for (r, rw) in rows.iter().zip(w["rows"].as_array().unwrap()) {
        for (f, fw) in r["forms"]
            .as_array()
            .unwrap()
            .iter()
            .zip(rw["forms"].as_array().unwrap())
        {
            // Same samples and signs, a smaller delta: a larger bound.
            assert!(f[1]["total"].as_f64() > fw[1]["total"].as_f64(), "{f} {fw}");
        }
    }
    let mut reached = 0;
    for p in inv["smallest"].as_array().unwrap() {
        for (fi, entry) in p["forms"].as_array().unwrap().iter().enumerate() {
            let oracle = rows
                .iter()
                .filter(|r| r["partition"] == p["partition"])
                .filter(|r| r["forms"][fi][1]["total"].as_f64().unwrap() <= 12.0)
                .map(|r| r["n"].as_u64().unwrap())
                .min();
            assert_eq!(entry[1].as_u64(), oracle, "{entry}");
            reached += usize::from(oracle.is_some());
        }
    }
    assert!(reached > 0, "the target is reached somewhere in the grid");
    // A target error with a samples file, or a target that is no error, is refused.
    let bad = dir.path().join("bad.json");
    common::rejects(
        &[
            "bound",
            "--joint",
            "--samples",
            "x.json",
            "--target-error",
            "5",
        ],
        &["--target-error"],
        Some(&bad),
    );
    common::rejects(
        &["bound", "--joint", "--target-error", "0"],
        &["target-error", "0"],
        Some(&bad),
    );
}
