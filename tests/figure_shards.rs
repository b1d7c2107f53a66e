//! Every long sweep (Figure 4's definitions, equal-time panels, scaling studies and UCB scans)
//! run as a job array would run it, at `--quick`: shards I = 0..3, one `merge --figure NAME
//! --shards 4`, then `figure NAME --no-run` drawing from the merged records without running
//! anything. The merged point records equal the unsharded run's, wall-clock fields aside. A
//! point under a time budget (`--time-ms`) searches as far as the clock lets it, so there only
//! what the clock cannot change is compared: the parameters, the seed and the trials held.

use assert_cmd::Command;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn bin() -> Command {
    Command::cargo_bin("rademacher").unwrap()
}

/// `analysis/`'s definitions, without its results, into `dir`.
fn definitions(dir: &Path) -> PathBuf {
    let from = Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis");
    let to = dir.join("analysis");
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(&from).unwrap().flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "json") {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
    to
}

fn figure(analysis: &Path, figures: &Path, args: &[&str]) -> String {
    let out = bin()
        .args(["figure"])
        .args(args)
        .args(["--quick", "--quiet", "--analysis"])
        .arg(analysis)
        .arg("--figures")
        .arg(figures)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "figure {args:?}: {err}");
    err
}

/// Every whole point record of a sweep's folder, by file name.
fn points(dir: &Path) -> BTreeMap<String, Value> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".json") && !name.contains(".shard-") {
            let text = std::fs::read_to_string(e.path()).unwrap();
            out.insert(name, serde_json::from_str(&text).unwrap());
        }
    }
    out
}

/// A record with its measurements of the clock taken out; under a time budget, only the
/// parameters, the header and the trial indices are kept.
fn without_clock(mut v: Value) -> Value {
    let timed = v["params"]["search"]["budget"].get("time").is_some();
    if timed {
        let trials: Vec<Value> = (v["trials"].as_array().unwrap().iter())
            .map(|t| t["trial"].clone())
            .collect();
        v["trials"] = Value::Array(trials);
        v["summary"] = Value::Null;
        return v;
    }
    let clock = [
        "planning_seconds",
        "seconds_per_step",
        "sims_per_second",
        "update_seconds",
    ];
    for t in v["trials"].as_array_mut().unwrap() {
        for k in clock {
            t.as_object_mut().unwrap().remove(k);
        }
    }
    if let Some(s) = v["summary"].as_object_mut() {
        s.retain(|k, _| !(k.contains("seconds") || k.contains("sims_per_second")));
    }
    v
}

#[test]
fn every_sweep_shards_merges_and_draws_as_the_unsharded_run() {
    let names = rademacher::figures::names(|f| f.long());
    assert!(names.len() >= 10, "{names:?}");
    let dir = tempfile::tempdir().unwrap();
    let (whole, sharded) = (dir.path().join("whole"), dir.path().join("sharded"));
    let (a_whole, a_sharded) = (definitions(&whole), definitions(&sharded));
    let (f_whole, f_sharded) = (whole.join("figures"), sharded.join("figures"));
    for name in &names {
        figure(&a_whole, &f_whole, &[name]);
        for i in 0..4 {
            figure(
                &a_sharded,
                &f_sharded,
                &[name, "--shard", &format!("{i}/4")],
            );
        }
        let out = bin()
            .args([
                "merge",
                "--figure",
                name,
                "--shards",
                "4",
                "--quick",
                "--analysis",
            ])
            .arg(&a_sharded)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "merge {name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let folder = |a: &Path| a.join("results").join("quick").join(name);
        let merged = points(&folder(&a_sharded));
        let err = figure(&a_sharded, &f_sharded, &[name, "--no-run"]);
        assert!(f_sharded
            .join("quick")
            .join(format!("{name}.png"))
            .is_file());
        // Drawing ran nothing: the point records are as the merge wrote them.
        assert_eq!(merged, points(&folder(&a_sharded)), "{name}: {err}");
        let unsharded = points(&folder(&a_whole));
        assert_eq!(
            merged.keys().collect::<Vec<_>>(),
            unsharded.keys().collect::<Vec<_>>(),
            "{name}: the same points"
        );
        for (file, rec) in &merged {
            assert_eq!(
                without_clock(rec.clone()),
                without_clock(unsharded[file].clone()),
                "{name}/{file}"
            );
        }
    }
}

/// A merge with a shard missing, or of shards of another N, is refused in one line and
/// writes nothing; a shard's cost is printed before it runs.
#[test]
fn a_sweep_merge_refuses_a_missing_shard_and_a_dry_run_runs_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let a = definitions(dir.path());
    let f = dir.path().join("figures");
    let plan = bin()
        .args([
            "figure",
            "scaling",
            "--quick",
            "--shard",
            "1/3",
            "--dry-run",
            "--analysis",
        ])
        .arg(&a)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&plan.stdout);
    assert!(
        plan.status.success(),
        "{}",
        String::from_utf8_lossy(&plan.stderr)
    );
    assert!(text.starts_with("scaling: shard 1/3: "), "{text}");
    assert!(text.contains("core-hours"), "{text}");
    assert!(!a.join("results").exists(), "a dry run wrote results");
    for i in [0, 2] {
        figure(&a, &f, &["scaling", "--shard", &format!("{i}/3")]);
    }
    let folder = a.join("results").join("quick").join("scaling");
    let before: Vec<_> = std::fs::read_dir(&folder)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    for n in ["3", "4"] {
        let out = bin()
            .args([
                "merge",
                "--figure",
                "scaling",
                "--shards",
                n,
                "--quick",
                "--analysis",
            ])
            .arg(&a)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("is missing"), "{err}");
    }
    let after: Vec<_> = std::fs::read_dir(&folder)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert_eq!(before, after, "a refused merge wrote something");
}
