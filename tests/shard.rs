//! Sharded runs merge into the unsharded run's record, bit for bit, and `merge` refuses shards
//! that do not make up one run.

mod common;

use assert_cmd::Command;
use common::rejects;
use std::path::{Path, PathBuf};

fn bin() -> Command {
    Command::cargo_bin("rademacher").unwrap()
}

fn run(args: &[&str], json: &Path) {
    bin()
        .args(args)
        .arg("--quiet")
        .arg("--json")
        .arg(json)
        .assert()
        .success();
}

/// Runs `args` whole and as `shards` shards, merges the shards (in reverse order), and returns
/// the unsharded and the merged files' texts.
fn whole_and_merged(args: &[&str], shards: usize, dir: &Path) -> (String, String) {
    let whole = dir.join("whole.json");
    run(args, &whole);
    let parts: Vec<PathBuf> = (0..shards)
        .map(|i| {
            let p = dir.join(format!("part{i}.json"));
            let shard = format!("{i}/{shards}");
            let mut a = args.to_vec();
            a.extend(["--shard", &shard]);
            run(&a, &p);
            p
        })
        .collect();
    let merged = dir.join("merged.json");
    bin()
        .arg("merge")
        .args(parts.iter().rev())
        .arg("--json")
        .arg(&merged)
        .assert()
        .success();
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    (read(&whole), read(&merged))
}

const ESTIMATE: &[&str] = &[
    "estimate",
    "--factors",
    "1,2,4",
    "--horizons",
    "0,1,2",
    "--instances",
    "3",
    "--samples",
    "8",
];

#[test]
fn estimate_shards_merge_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (whole, merged) = whole_and_merged(ESTIMATE, 4, dir.path());
    assert_eq!(whole, merged);
    // Rock Sample, exact supremum, too.
    let dir = tempfile::tempdir().unwrap();
    let rs = [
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
    ];
    let (whole, merged) = whole_and_merged(&rs, 2, dir.path());
    assert_eq!(whole, merged);
}

#[test]
fn validate_shards_merge_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "validate",
        "--n",
        "20,50",
        "--trials",
        "8",
        "--factors",
        "1,2",
        "--horizon",
        "1",
    ];
    let (whole, merged) = whole_and_merged(&args, 3, dir.path());
    assert_eq!(whole, merged);
}

/// The wall-clock fields are measurements and differ between any two runs; all else must match.
fn without_timings(text: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    for t in v["trials"].as_array_mut().unwrap() {
        let t = t.as_object_mut().unwrap();
        for k in [
            "planning_seconds",
            "seconds_per_step",
            "sims_per_second",
            "update_seconds",
        ] {
            assert!(t.remove(k).is_some(), "{k} missing");
        }
    }
    let s = v["summary"].as_object_mut().unwrap();
    for k in [
        "seconds_per_step_mean",
        "sims_per_second_mean",
        "update_seconds_per_step_mean",
    ] {
        assert!(s.remove(k).is_some(), "{k} missing");
    }
    v
}

#[test]
fn plan_shards_merge_bit_for_bit_but_for_timings() {
    for planner in ["pomcp", "oo-pomcp"] {
        let dir = tempfile::tempdir().unwrap();
        let args = [
            "plan",
            "--domain",
            "rocksample",
            "--size",
            "5,3",
            "--planner",
            planner,
            "--sims",
            "100",
            "--trials",
            "5",
        ];
        let (whole, merged) = whole_and_merged(&args, 2, dir.path());
        assert_eq!(without_timings(&whole), without_timings(&merged));
        let v: serde_json::Value = serde_json::from_str(&merged).unwrap();
        assert_eq!(v["units_done"], 5);
        assert_eq!(v["complete"], true);
        assert!(v.get("shard").is_none());
    }
}

/// `plan --resume` with a larger `--trials` keeps the record's trials and adds the rest: the
/// result is the run with that many trials from scratch (but for timings). Fewer trials, or
/// another parameter, is refused.
#[test]
fn plan_resume_extends_the_trials() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = |trials: &'static str| -> Vec<&'static str> {
        let mut v: Vec<&str> = "plan --domain tiger --planner pomcp --sims 200 --trials"
            .split(' ')
            .collect();
        v.push(trials);
        v
    };
    let (short, long, grown) = (d.join("3.json"), d.join("6.json"), d.join("grown.json"));
    run(&args("3"), &short);
    run(&args("6"), &long);
    bin()
        .args(args("6"))
        .args(["--quiet", "--resume"])
        .arg(&short)
        .arg("--json")
        .arg(&grown)
        .assert()
        .success();
    let text = |p: &Path| std::fs::read_to_string(p).unwrap();
    assert_eq!(
        without_timings(&text(&grown)),
        without_timings(&text(&long))
    );
    let v: serde_json::Value = serde_json::from_str(&text(&grown)).unwrap();
    let kept: serde_json::Value = serde_json::from_str(&text(&short)).unwrap();
    // The first three trials are the record's own, timings included: they were not rerun.
    assert_eq!(v["trials"][2], kept["trials"][2]);
    let short = short.to_str().unwrap();
    let mut fewer: Vec<&str> = args("2");
    fewer.extend(["--resume", short]);
    rejects(&fewer, &["--trials", "2", "at least the 3 trials"], None);
    let mut other: Vec<&str> = args("6");
    other[6] = "100";
    other.extend(["--resume", short]);
    rejects(&other, &["--resume", "other parameters"], None);
}

#[test]
fn merge_refuses_what_is_not_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let shard = |i: usize, n: usize, seed: &str, name: &str| -> String {
        let p = d.join(name);
        let s = format!("{i}/{n}");
        let mut a = ESTIMATE.to_vec();
        a.extend(["--shard", &s, "--seed", seed]);
        run(&a, &p);
        p.display().to_string()
    };
    let a0 = shard(0, 2, "1", "a0.json");
    let a1 = shard(1, 2, "1", "a1.json");
    let b1 = shard(1, 2, "2", "b1.json");
    let c1 = shard(1, 3, "1", "c1.json");
    let whole = d.join("whole.json");
    run(ESTIMATE, &whole);
    let out = d.join("out.json");
    let out_s = out.display().to_string();
    let merge = |files: &[&str], needles: &[&str]| {
        let mut a = vec!["merge"];
        a.extend(files);
        a.extend(["--json", &out_s]);
        rejects(&a, needles, None);
        assert!(!out.exists(), "a refused merge left {out:?}");
    };
    merge(&[&a0], &["shard 1/2 is missing"]);
    merge(&[&a0, &b1], &["b1.json", "seed 2"]);
    merge(&[&a0, &a1, &a1], &["again"]);
    merge(&[&a0, &c1], &["c1.json", "shards of 2"]);
    merge(&[&a0, whole.to_str().unwrap()], &["not a shard"]);
    // An unfinished shard: the snapshot of a run cut short.
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&a1).unwrap()).unwrap();
    v["complete"] = false.into();
    v["results"].as_array_mut().unwrap().pop();
    let cut = d.join("cut.json");
    std::fs::write(&cut, serde_json::to_string(&v).unwrap()).unwrap();
    merge(&[&a0, cut.to_str().unwrap()], &["unfinished"]);
    // A file that is not a record at all.
    let junk = d.join("junk.json");
    std::fs::write(&junk, "{\"kind\": 3}").unwrap();
    merge(&[junk.to_str().unwrap()], &["junk.json"]);
}

#[test]
fn shard_out_of_range_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.json");
    for (s, needle) in [
        ("4/4", "0 <= I < N = 4"),
        ("0/0", "at least 1"),
        ("1-4", "is not I/N"),
        ("-1/4", "is not I/N"),
    ] {
        for cmd in ["estimate", "validate", "plan", "figure"] {
            let mut a = vec![cmd, "--shard", s];
            match cmd {
                "plan" => a.extend(["--domain", "tiger", "--planner", "pomcp"]),
                "figure" => a.push("fig2a"),
                _ => {}
            }
            rejects(&a, &["--shard", needle], Some(&out));
        }
    }
}

/// A figure's sweep in shards (`figure fig2a --quick --shard I/N`), merged, is the unsharded
/// sweep's result, and `figure` then draws from it without recomputing.
#[test]
fn figure_sweep_shards_merge_into_the_unsharded_result() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for d in [&a, &b] {
        std::fs::create_dir_all(d).unwrap();
        std::fs::copy(format!("{root}/analysis/fig2a.json"), d.join("fig2a.json")).unwrap();
    }
    let figure = |analysis: &Path, extra: &[&str]| {
        bin()
            .args(["figure", "fig2a", "--quick", "--quiet", "--analysis"])
            .arg(analysis)
            .arg("--figures")
            .arg(analysis.join("figs"))
            .args(extra)
            .assert()
            .success();
    };
    figure(&a, &[]);
    for i in 0..3 {
        figure(&b, &["--shard", &format!("{i}/3")]);
    }
    let quick = |d: &Path| d.join("results").join("quick");
    assert!(!b.join("figs").exists(), "a shard drew a figure");
    for k in ["sampled", "exact"] {
        let merged = quick(&b).join(format!("fig2a-{k}.json"));
        bin()
            .arg("merge")
            .args((0..3).map(|i| quick(&b).join(format!("fig2a-{k}.shard-{i}-of-3.json"))))
            .arg("--json")
            .arg(&merged)
            .assert()
            .success();
        let whole = std::fs::read_to_string(quick(&a).join(format!("fig2a-{k}.json"))).unwrap();
        assert_eq!(std::fs::read_to_string(&merged).unwrap(), whole);
    }
    let before = std::fs::metadata(quick(&b).join("fig2a-exact.json"))
        .unwrap()
        .modified()
        .unwrap();
    figure(&b, &[]);
    let after = std::fs::metadata(quick(&b).join("fig2a-exact.json"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after, "figure recomputed a merged result");
    assert!(b.join("figs").join("quick").join("fig2a.png").exists());
}
