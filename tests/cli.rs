//! The command line: reproducibility across thread counts, instance files, and a one-line error
//! with a non-zero exit for every bad input.

mod common;

use assert_cmd::Command;

fn bin() -> Command {
    Command::cargo_bin("rademacher").unwrap()
}

const SMALL: &[&str] = &[
    "estimate",
    "--instances",
    "2",
    "--horizons",
    "0,1,2",
    "--trees",
    "50",
    "--sigma-draws",
    "100",
    "--quiet",
    "--seed",
    "5",
];

#[test]
fn same_seed_is_bit_identical_across_thread_counts() {
    for sup in ["sampled", "exact"] {
        let out = |threads: &str| {
            bin()
                .args(SMALL)
                .args(["--sup", sup, "--json", "-"])
                .env("RAYON_NUM_THREADS", threads)
                .output()
                .unwrap()
        };
        let (a, b) = (out("1"), out("2"));
        assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
        assert_eq!(
            a.stdout, b.stdout,
            "{sup}: JSON differs between 1 and 2 threads"
        );
        let v: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
        for field in [
            "schema_version",
            "crate_version",
            "seed",
            "params",
            "results",
            "summary",
        ] {
            assert!(v.get(field).is_some(), "missing {field}");
        }
        let r = &v["results"][0];
        for field in [
            "instance",
            "partition",
            "factors",
            "horizon",
            "r_hat_max",
            "r_hat_mean",
            "std_err",
            "massart_bound",
            "tree_count_log10",
            "per_training_set",
        ] {
            assert!(r.get(field).is_some(), "missing results[].{field}");
        }
        for field in ["factor", "action", "r_hat", "std_err"] {
            assert!(
                r["per_training_set"][0].get(field).is_some(),
                "missing per_training_set[].{field}"
            );
        }
        for field in ["factors", "horizon", "r_hat_max_mean", "std_err"] {
            assert!(
                v["summary"][0].get(field).is_some(),
                "missing summary[].{field}"
            );
        }
    }
}

#[test]
fn instance_file_round_trip_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let inst = dir.path().join("inst.json");
    bin()
        .args(["instance", "--seed", "5", "--index", "1", "--out"])
        .arg(&inst)
        .assert()
        .success();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&inst).unwrap()).unwrap();
    for f in [
        "objects",
        "locations",
        "gamma",
        "rho",
        "noise_sd",
        "noise_trunc",
        "r_s",
        "r_o",
        "start",
    ] {
        assert!(v.get(f).is_some(), "instance misses {f}");
    }
    assert_eq!(v["r_o"][0].as_array().unwrap().len(), 5);
    // The same instance through the file or as instance 1 of seed 5: identical per-unit results.
    let via_file = bin()
        .args([
            "estimate",
            "--horizon",
            "2",
            "--trees",
            "50",
            "--sigma-draws",
            "100",
            "--quiet",
            "--seed",
            "5",
            "--json",
            "-",
            "--instance",
        ])
        .arg(&inst)
        .output()
        .unwrap();
    assert!(
        via_file.status.success(),
        "{}",
        String::from_utf8_lossy(&via_file.stderr)
    );
    let a: serde_json::Value = serde_json::from_slice(&via_file.stdout).unwrap();
    assert_eq!(a["instances"][0], v);
    // Exported samples: every training set, with states, observations and rewards.
    let samples = dir.path().join("samples.json");
    bin()
        .args([
            "estimate",
            "--horizon",
            "1",
            "--instances",
            "1",
            "--trees",
            "20",
            "--sigma-draws",
            "20",
            "--quiet",
            "--export-samples",
        ])
        .arg(&samples)
        .assert()
        .success();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&samples).unwrap()).unwrap();
    let ts = &s["units"][0]["training_sets"][0];
    assert_eq!(ts["samples"].as_array().unwrap().len(), 20);
    for f in ["state", "reward", "obs", "next"] {
        assert!(ts["samples"][0].get(f).is_some(), "sample misses {f}");
    }
}

/// One line, non-zero exit, no panic, and no `--json` file left behind.
fn rejects(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    common::rejects(args, needles, Some(&dir.path().join("out.json")));
}

#[test]
fn bad_inputs_get_one_line_errors() {
    rejects(&["estimate", "--factors", "0"], &["factors = 0", "1..=4"]);
    rejects(&["estimate", "--factors", "5"], &["factors = 5", "1..=4"]);
    rejects(&["estimate", "--factors", "1,7"], &["factors = 7"]);
    rejects(
        &["estimate", "--partition", "0,1/2"],
        &["0,1/2", "missing [3]"],
    );
    rejects(
        &["estimate", "--partition", "0,1/1/2,3"],
        &["object 1 appears twice"],
    );
    rejects(
        &["estimate", "--samples", "abc"],
        &["'abc'", "whole number"],
    );
    rejects(&["estimate", "--samples", "-3"], &["-3", "negative"]);
    rejects(&["estimate", "--instances", "-1"], &["-1", "negative"]);
    rejects(&["estimate", "--samples", "0"], &["samples = 0"]);
    rejects(
        &["estimate", "--sigma", "exact", "--samples", "17"],
        &["17", "1..=16"],
    );
    rejects(
        &[
            "estimate",
            "--sup",
            "exact",
            "--horizon",
            "4",
            "--max-nodes",
            "100",
            "--instances",
            "1",
        ],
        &["above the cap of 100", "sampled supremum"],
    );
    rejects(&["estimate", "--gamma", "1.5"], &["gamma = 1.5", "[0, 1)"]);
    rejects(&["estimate", "--rho", "2"], &["rho = 2"]);
    rejects(
        &["estimate", "--reward-scale", "half"],
        &["'half'", "split", "equal"],
    );
    rejects(
        &["validate", "--planner", "pomcp", "--steps", "30"],
        &["steps = 30", "0..=20"],
    );
    rejects(
        &["validate", "--planner", "pomcp", "--steps", "-1"],
        &["-1", "negative"],
    );
    // Domains.
    rejects(
        &["estimate", "--domain", "mos"],
        &["'mos'", "toy, rocksample"],
    );
    rejects(
        &["estimate", "--domain", "rocksample", "--size", "2,9"],
        &["rocks = 9", "1..=3"],
    );
    rejects(
        &["estimate", "--domain", "rocksample", "--size", "4"],
        &["'4' is not M,N"],
    );
    rejects(
        &["validate", "--domain", "rocksample", "--partition", "0,1/7"],
        &["names object 7", "has 4"],
    );
    rejects(
        &["estimate", "--domain", "rocksample", "--objects", "3"],
        &["--objects", "toy-domain flag"],
    );
    rejects(&["estimate", "--size", "4,4"], &["--size", "Rock Sample's"]);
}

/// `estimate --domain rocksample` runs on the derived Rock Sample models and records the
/// domain's parameters in place of toy instances.
#[test]
fn rock_sample_estimate_records_its_domain() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rs.json");
    bin()
        .args([
            "estimate",
            "--domain",
            "rocksample",
            "--size",
            "3,2",
            "--factors",
            "1,2",
            "--horizons",
            "0,1,2",
            "--sup",
            "exact",
            "--quiet",
            "--json",
        ])
        .arg(&out)
        .assert()
        .success();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["instances"][0]["rock_sample"]["size"], 3);
    assert_eq!(v["instances"][0]["rock_sample"]["rocks"], 2);
    assert_eq!(v["results"].as_array().unwrap().len(), 6);
    assert_eq!(v["complete"], true);
}

#[test]
fn planner_check_runs_on_rock_sample() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pe.json");
    bin()
        .args([
            "validate",
            "--domain",
            "rocksample",
            "--size",
            "3,2",
            "--planner",
            "pomcp",
            "--planner",
            "oo-pomcp",
            "--n",
            "50",
            "--trials",
            "10",
            "--horizon",
            "2",
            "--steps",
            "0,2",
            "--json",
        ])
        .arg(&out)
        .assert()
        .success();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["instance"]["rock_sample"]["rocks"], 2);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    // A belief after two real steps carries its history, observations as Rock Sample writes them.
    let later = v["beliefs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["steps"] == 2)
        .unwrap();
    assert_eq!(later["history"].as_array().unwrap().len(), 2);
}

#[test]
fn bad_instance_files_get_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{ not json").unwrap();
    rejects(
        &["estimate", "--instance", bad.to_str().unwrap()],
        &["bad.json", "not valid JSON"],
    );
    let good = dir.path().join("good.json");
    bin()
        .args(["instance", "--out"])
        .arg(&good)
        .assert()
        .success();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&good).unwrap()).unwrap();
    v["r_o"][3] = serde_json::json!([0.0, 1.0]);
    let incons = dir.path().join("inconsistent.json");
    std::fs::write(&incons, v.to_string()).unwrap();
    rejects(
        &["estimate", "--instance", incons.to_str().unwrap()],
        &["r_o[3]", "objects = 4"],
    );
    v["r_o"][3] = serde_json::json!([0.0, 1.0, 2.0, 3.0, 4.0]);
    v["start"] = serde_json::json!(10);
    std::fs::write(&incons, v.to_string()).unwrap();
    rejects(
        &["estimate", "--instance", incons.to_str().unwrap()],
        &["start = 10", "0..=9"],
    );
    rejects(
        &[
            "estimate",
            "--instance",
            good.to_str().unwrap(),
            "--instances",
            "3",
        ],
        &["--instances = 3"],
    );
    // An entry whose sums would overflow: named, with the allowed range, and no record.
    v["start"] = serde_json::json!(0);
    v["r_s"][0] = serde_json::json!(1e308);
    std::fs::write(&incons, v.to_string()).unwrap();
    rejects(
        &["estimate", "--instance", incons.to_str().unwrap()],
        &["r_s[0] = 1e308", "[-1e9, 1e9]"],
    );
}

#[test]
fn resume_refuses_another_schema() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("old.json");
    std::fs::write(&f, r#"{"schema_version": 99, "kind": "estimate", "crate_version": "0", "rng": "x", "seed": 1}"#).unwrap();
    let out = bin()
        .args(["estimate", "--quiet", "--resume"])
        .arg(&f)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("schema_version") && err.contains("99"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1);
}

/// A reader that closes the pipe before the output is written (`rademacher plan --json - |
/// head -1`) ends the run with exit 0 and no panic: every stdout write returns its error.
#[test]
fn a_closed_stdout_ends_the_run_quietly() {
    use std::process::{Command as Std, Stdio};
    let path = assert_cmd::cargo::cargo_bin("rademacher");
    let args =
        "plan --domain tiger --planner pomcp --sims 20 --trials 200 --seed 1 --json -".split(' ');
    let mut child = Std::new(path)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
}
