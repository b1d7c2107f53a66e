//! The corpus of bad inputs from issue 20 ("nothing a flag can do destroys a file, runs
//! away, or prints a wrong number"): every reproduction there is a case here. Each either gets
//! a one-line error with a non-zero exit, before any work and with no record written, or
//! gives the correct result. None of them takes long: a refusal comes from the size
//! estimates of `src/limits.rs`, before the run starts.

use assert_cmd::Command;
use std::path::Path;
use std::time::Duration;

const MAX: &str = "18446744073709551615";

fn bin() -> Command {
    Command::cargo_bin("rademacher").unwrap()
}

/// Run `args` in `dir` and check the refusal: one line on stderr containing `needle`, exit 1
/// or 2 (never 101, a panic, nor a signal), and no file left in `dir`. The 60 s timeout only
/// guards against a hang; no test asserts a wall-clock time.
fn refused(dir: &Path, args: &[&str], needle: &str) {
    let out = bin()
        .current_dir(dir)
        .args(args)
        .timeout(Duration::from_secs(60))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let code = out.status.code();
    assert!(
        matches!(code, Some(1) | Some(2)),
        "{args:?}: exit {code:?}, stderr {err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    assert!(err.contains(needle), "{args:?}: '{needle}' not in: {err}");
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .filter(|n| n != "analysis" && n != "figures" && n != "keep")
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

#[test]
fn size_parameters_beyond_the_ceilings_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: &[(&str, &str)] = &[
        // Panics today (capacity overflow).
        ("plan --domain tiger --planner pomcp --sims 18446744073709551615 --trials 2 --steps 5 --json p.json", "memory"),
        ("validate --n 18446744073709551615 --trials 2 --factors 1 --horizon 1 --json v.json", "memory"),
        // Memory exhausted today.
        ("estimate --samples 1000000000 --json e.json", "--samples"),
        ("estimate --sigma-draws 4000000000 --json e.json", "--sigma-draws"),
        ("estimate --instances 4000000000 --json e.json", "--instances"),
        ("plan --domain tiger --planner pomcp --trials 1000000000 --json p.json", "--trials"),
        ("plan --domain tiger --planner pomcp --particles 4000000000 --json p.json", "--particles"),
        ("plan --domain rocksample --planner pomcp --particles 200000000 --sims 20 --json p.json", "--particles"),
        ("plan --domain tiger --planner pomcp --transforms 4000000000 --json p.json", "--transforms"),
        ("plan --domain tiger --planner pomcp --time-ms 18446744073709551615 --steps 5 --json p.json", "--time-ms"),
        ("validate --n 1000000000 --json v.json", "memory"),
        ("bound --joint --factors 1 --n 1000000000 --horizon 1 --json b.json", "memory"),
        // Runs that never finished.
        ("estimate --instances 1 --samples 5 --sigma-draws 20 --trees 20 --horizon 32 --json e.json", "days"),
        ("estimate --trees 4000000000 --json e.json", "--trees"),
        ("estimate --sup exact --horizon 8 --max-nodes 18446744073709551615 --json e.json", "--max-hours"),
        ("estimate --sup exact --horizon 12 --json e.json", "extrapolated"),
        ("plan --domain tiger --planner pomcp --steps 18446744073709551615 --json p.json", "--steps"),
        ("plan --domain tiger --planner pomcp --max-depth 18446744073709551615 --json p.json", "--max-depth"),
        // A feasible run (46 s here) refused under a ceiling the user set.
        ("--max-hours 0.0001 estimate --instances 1 --samples 5 --sigma-draws 20 --trees 20 --horizon 16 --json e.json", "--max-hours"),
        // The ceiling flags themselves.
        ("--max-memory 0 instance", "--max-memory"),
        ("--max-hours -1 instance", "--max-hours"),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.split_whitespace().collect();
        refused(d, &args, needle);
    }
    eprintln!("{} size cases", cases.len());
}

#[test]
fn files_are_checked_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("keep")).unwrap();
    let cases: &[(&str, &str)] = &[
        ("plan --domain tiger --planner pomcp --trials 2 --shard 5/7 --json out.json", "--shard"),
        ("estimate --instances 1 --horizons 1 --trees 5 --sigma-draws 10 --json e.json --export-samples keep", "directory"),
        ("estimate --json keep", "directory"),
        ("estimate --json keep/sub/", "directory"),
        ("validate --factors 1,1 --n 10 --trials 2 --horizon 1 --json v.json", "twice"),
        ("estimate --resume missing.json", "os error 2"),
        ("plan --domain tiger", "--planner"),
        ("plan --domain tiger --planner pomcp --rejection-tries 5", "--rejection-tries"),
        ("plan --domain tiger --planner pomcp --on-deprivation maybe", "reference, rescue"),
        // Issue 21: the weighted filter and the time budget.
        ("plan --domain tiger --planner pomcp --filter bootstrap --json p.json", "exact, weighted"),
        ("plan --domain tiger --planner pomcp --filter weighted --ess-threshold 0 --json p.json", "(0, 1]"),
        ("plan --domain tiger --planner pomcp --filter weighted --ess-threshold 1.01 --json p.json", "(0, 1]"),
        ("plan --domain tiger --planner pomcp --filter weighted --ess-threshold nan --json p.json", "ess"),
        ("plan --domain tiger --planner pomcp --ess-threshold 0.5 --json p.json", "--filter weighted"),
        ("plan --domain tiger --planner oo-pomcp --filter weighted --json p.json", "--planner pomcp"),
        ("plan --domain tiger --planner pomcp --time-ms 0 --json p.json", "--time-ms"),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.split_whitespace().collect();
        refused(d, &args, needle);
    }
    // The missing file's error names its cause once.
    let out = bin()
        .current_dir(d)
        .args(["estimate", "--resume", "missing.json"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
}

#[test]
fn the_bound_is_right_at_huge_horizons_and_never_prints_null() {
    let base = [
        "bound",
        "--r-hat",
        "1",
        "--r-max",
        "10",
        "--gamma",
        "0.9",
        "--actions",
        "3",
        "--k-states",
        "10",
        "--json",
        "-",
    ];
    for h in ["4294967297", "2147483647", MAX] {
        let out = bin().args(base).args(["--horizon", h]).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rec: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let row = &rec["rows"][0];
        // (1 - 0.9^(H+1)) / (1 - 0.9) tends to 10 as H grows, so the horizon-H range is the
        // H-free range of Eq. (7) verbatim: 18.7 (h as i32 + 1 had wrapped to 3.556, or -inf).
        for field in ["range", "total"] {
            let finite = row["paper_finite"][field].as_f64();
            let limit = row["paper"][field].as_f64();
            assert!(
                finite.is_some(),
                "H = {h}: {field} is {}",
                row["paper_finite"][field]
            );
            assert!(
                (finite.unwrap() - limit.unwrap()).abs() < 1e-9,
                "H = {h}: {row}"
            );
        }
        assert!((row["paper_finite"]["range"].as_f64().unwrap() - 18.7148).abs() < 1e-3);
    }
}

#[test]
fn a_map_beyond_the_memory_ceiling_is_refused_before_its_table_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("big.txt");
    // 30,000 free cells (the README's largest): a 1.7 GiB distance table.
    let row = "A".repeat(200);
    std::fs::write(&map, format!("{}\n", vec![row; 150].join("\n"))).unwrap();
    let out = bin()
        .args([
            "--max-memory",
            "1",
            "plan",
            "--domain",
            "mos",
            "--planner",
            "pomcp",
            "--map",
        ])
        .arg(&map)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("distance table") && err.contains("1.0 GiB"),
        "{err}"
    );
}

#[test]
fn map_errors_count_characters_and_name_the_files_lines() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("m.txt");
    std::fs::write(&map, "####\n\n#AA#\n#ÄÄ#\n").unwrap();
    let out = bin()
        .args(["plan", "--domain", "mos", "--planner", "pomcp", "--map"])
        .arg(&map)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    // 'Ä' is one character (two bytes); it stands on line 4 of the file (line 2 is blank).
    assert!(err.contains("line 4 column 2"), "{err}");
    std::fs::write(&map, "####\n\n#AAA#\n").unwrap();
    let out = bin()
        .args(["plan", "--domain", "mos", "--planner", "pomcp", "--map"])
        .arg(&map)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 3 is 5 characters wide, not 4"), "{err}");
}

#[test]
fn a_failed_figure_leaves_the_old_png_and_svg_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let figs = dir.path().join("figs");
    std::fs::create_dir(&figs).unwrap();
    for ext in ["png", "svg"] {
        std::fs::copy(
            format!("{root}/figures/fig2a.{ext}"),
            figs.join(format!("fig2a.{ext}")),
        )
        .unwrap();
    }
    let before: Vec<Vec<u8>> = ["png", "svg"]
        .iter()
        .map(|e| std::fs::read(figs.join(format!("fig2a.{e}"))).unwrap())
        .collect();
    // Every R_hat of the committed record set to 1e308: finite, but not drawable.
    let text =
        std::fs::read_to_string(format!("{root}/analysis/results/fig2a-sampled.json")).unwrap();
    let mut rec: serde_json::Value = serde_json::from_str(&text).unwrap();
    fn huge(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(o) => {
                for (k, x) in o.iter_mut() {
                    if k.starts_with("r_hat") && x.is_number() {
                        *x = serde_json::json!(1e308);
                    } else {
                        huge(x);
                    }
                }
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(huge),
            _ => {}
        }
    }
    huge(&mut rec);
    let bad = dir.path().join("big.json");
    std::fs::write(&bad, rec.to_string()).unwrap();
    let out = bin()
        .args(["figure", "fig2a", "--from"])
        .arg(&bad)
        .arg("--figures")
        .arg(&figs)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    for (e, b) in ["png", "svg"].iter().zip(&before) {
        assert_eq!(
            &std::fs::read(figs.join(format!("fig2a.{e}"))).unwrap(),
            b,
            "{e} changed"
        );
    }
    assert_eq!(
        std::fs::read_dir(&figs).unwrap().count(),
        2,
        "a temporary was left"
    );
}

#[test]
fn a_definition_that_cannot_be_drawn_writes_no_record_and_no_figure() {
    let root = env!("CARGO_MANIFEST_DIR");
    for (name, field, value) in [
        ("fig2b", "trees", serde_json::json!(0)),
        ("fig2b", "samples_per_action", serde_json::json!(0)),
        ("fig2b", "horizon", serde_json::json!(33)),
        ("fig2b", "instance", serde_json::json!(1e15 as u64)),
        ("bound", "n_max", serde_json::json!(u64::MAX)),
        ("bound", "points", serde_json::json!(1_000_000_000u64)),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let analysis = dir.path().join("analysis");
        std::fs::create_dir(&analysis).unwrap();
        let text = std::fs::read_to_string(format!("{root}/analysis/{name}.json")).unwrap();
        let mut def: serde_json::Value = serde_json::from_str(&text).unwrap();
        def[field] = value;
        std::fs::write(analysis.join(format!("{name}.json")), def.to_string()).unwrap();
        let figs = dir.path().join("figures");
        let out = bin()
            .args(["figure", name, "--quiet", "--analysis"])
            .arg(&analysis)
            .arg("--figures")
            .arg(&figs)
            .timeout(Duration::from_secs(60))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}.{field}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!figs.exists(), "{name}.{field}: drew a figure");
        assert!(
            !analysis.join("results").exists(),
            "{name}.{field}: wrote a record"
        );
    }
}

/// A small estimate shard and its whole run, for the --from checks.
fn estimate(dir: &Path, extra: &[&str], json: &str) {
    bin()
        .current_dir(dir)
        .args([
            "estimate",
            "--instances",
            "2",
            "--horizons",
            "0,1",
            "--trees",
            "5",
            "--sigma-draws",
            "10",
            "--quiet",
            "--json",
            json,
        ])
        .args(extra)
        .assert()
        .success();
}

#[test]
fn a_shard_is_refused_by_from_unless_allowed_and_then_labelled() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    estimate(d, &["--shard", "0/2"], "s0.json");
    for args in [
        vec!["bound", "--from", "s0.json"],
        vec!["figure", "fig2a", "--from", "s0.json", "--figures", "f"],
    ] {
        let out = bin().current_dir(d).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("not a whole finished run") && err.contains("shard 0/2"),
            "{err}"
        );
    }
    assert!(!d.join("f").exists());
    let out = bin()
        .current_dir(d)
        .args([
            "bound",
            "--from",
            "s0.json",
            "--allow-partial",
            "--json",
            "-",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let rec: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let from = rec["params"]["from"].as_str().unwrap();
    assert!(from.contains("partial: 8 of 16 units, shard 0/2"), "{from}");
    bin()
        .current_dir(d)
        .args([
            "figure",
            "fig2a",
            "--from",
            "s0.json",
            "--allow-partial",
            "--figures",
            "f",
        ])
        .assert()
        .success();
    let svg = std::fs::read_to_string(d.join("f/fig2a.svg")).unwrap();
    assert!(svg.contains("partial: 8 of 16 units"));
}

#[test]
fn a_resume_file_with_a_trial_twice_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = [
        "plan",
        "--domain",
        "tiger",
        "--planner",
        "pomcp",
        "--sims",
        "20",
        "--trials",
        "3",
        "--quiet",
    ];
    bin()
        .current_dir(d)
        .args(args)
        .args(["--json", "p.json"])
        .assert()
        .success();
    let text = std::fs::read_to_string(d.join("p.json")).unwrap();
    let mut rec: serde_json::Value = serde_json::from_str(&text).unwrap();
    // Trial 2's episode, labelled 1: two trials 1, and the record claims 2 of 3 done.
    let t = rec["trials"].as_array_mut().unwrap();
    t[2]["trial"] = serde_json::json!(1);
    t.remove(0);
    rec["complete"] = serde_json::json!(false);
    rec["units_done"] = serde_json::json!(2);
    std::fs::write(d.join("p.json"), rec.to_string()).unwrap();
    let out = bin()
        .current_dir(d)
        .args(args)
        .args(["--resume", "p.json"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("trial 1 is repeated"), "{err}");
}

fn json_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            json_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "json") {
            out.push(p);
        }
    }
}

#[test]
fn plan_records_refuse_unknown_fields_and_every_committed_one_loads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis/results");
    let mut files = Vec::new();
    json_files(&root, &mut files);
    let mut plans = 0;
    for f in &files {
        let head = rademacher::io::read_header(f);
        // Records of older plan schemas are kept for history; this build reads schema 3.
        if head.is_ok_and(|h| h.kind == "plan" && h.schema_version == 3) {
            rademacher::experiment::plan::load_record(f)
                .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            plans += 1;
        }
    }
    assert!(plans > 100, "{plans} committed plan records");
    let dir = tempfile::tempdir().unwrap();
    let first = files
        .iter()
        .find(|f| {
            rademacher::io::read_header(f).is_ok_and(|h| h.kind == "plan" && h.schema_version == 3)
        })
        .unwrap();
    let mut rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(first).unwrap()).unwrap();
    rec["trials"][0]["surprise"] = serde_json::json!(1);
    let f = dir.path().join("p.json");
    std::fs::write(&f, rec.to_string()).unwrap();
    let e = rademacher::experiment::plan::load_record(&f)
        .unwrap_err()
        .to_string();
    assert!(e.contains("trials[0].surprise"), "{e}");
}

/// `bench/reference_pomcp.py` refuses a reference source path that is not a folder, that has
/// no POMCP source, or that does not build, in one line with exit 2, before building the
/// crate or running anything.
#[test]
fn the_reference_bench_refuses_a_source_that_does_not_build() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("bench/reference_pomcp.py");
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let broken = dir.path().join("broken");
    std::fs::create_dir_all(broken.join("src")).unwrap();
    std::fs::write(broken.join("src/mcts.cpp"), "this is not C++\n").unwrap();
    let cases = [
        (dir.path().join("missing"), "is not a folder"),
        (empty, "has no src/mcts.cpp"),
        (broken, "does not build"),
    ];
    for (src, needle) in cases {
        let out = std::process::Command::new("python3")
            .arg(&script)
            .arg(&src)
            .output()
            .expect("python3 runs the bench script");
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{src:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{src:?}: one line: {err}");
        assert!(err.contains(needle), "{src:?}: '{needle}' not in: {err}");
    }
}
