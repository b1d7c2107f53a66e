//! The corpus of bad inputs from issue 20 ("nothing a flag can do destroys a file, runs
//! away, or prints a wrong number"): every reproduction there is a case here. Each either gets
//! a one-line error with a non-zero exit, before any work and with no record written, or
//! gives the correct result. None of them takes long: a refusal comes from the size
//! estimates of `src/limits.rs`, before the run starts.

use assert_cmd::Command;
use std::path::Path;
use std::time::{Duration, Instant};

const MAX: &str = "18446744073709551615";

fn bin() -> Command {
    Command::cargo_bin("rademacher").unwrap()
}

/// Run `args` in `dir` and check the refusal: one line on stderr containing `needle`, exit 1
/// or 2 (never 101, a panic, nor a signal), no file left in `dir`, and quickly.
fn refused(dir: &Path, args: &[&str], needle: &str) {
    let t = Instant::now();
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
    assert!(
        t.elapsed() < Duration::from_secs(20),
        "{args:?}: the refusal took {:?}",
        t.elapsed()
    );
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
    let cases: &[(&[&str], &str)] = &[
        // Panics today (capacity overflow).
        (
            &[
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--sims",
                MAX,
                "--trials",
                "2",
                "--steps",
                "5",
                "--json",
                "p.json",
            ],
            "memory",
        ),
        (
            &[
                "validate",
                "--n",
                MAX,
                "--trials",
                "2",
                "--factors",
                "1",
                "--horizon",
                "1",
                "--json",
                "v.json",
            ],
            "memory",
        ),
        // Memory exhausted today.
        (
            &["estimate", "--samples", "1000000000", "--json", "e.json"],
            "--samples",
        ),
        (
            &[
                "estimate",
                "--sigma-draws",
                "4000000000",
                "--json",
                "e.json",
            ],
            "--sigma-draws",
        ),
        (
            &["estimate", "--instances", "4000000000", "--json", "e.json"],
            "--instances",
        ),
        (
            &[
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--trials",
                "1000000000",
                "--json",
                "p.json",
            ],
            "--trials",
        ),
        (
            &[
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--particles",
                "4000000000",
                "--json",
                "p.json",
            ],
            "--particles",
        ),
        (
            &[
                "plan",
                "--domain",
                "rocksample",
                "--planner",
                "pomcp",
                "--particles",
                "200000000",
                "--sims",
                "20",
                "--json",
                "p.json",
            ],
            "--particles",
        ),
        (
            &[
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--transforms",
                "4000000000",
                "--json",
                "p.json",
            ],
            "--transforms",
        ),
        (
            &[
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--time-ms",
                MAX,
                "--steps",
                "5",
                "--json",
                "p.json",
            ],
            "--time-ms",
        ),
        (
            &["validate", "--n", "1000000000", "--json", "v.json"],
            "memory",
        ),
        (
            &[
                "bound",
                "--joint",
                "--factors",
                "1",
                "--n",
                "1000000000",
                "--horizon",
                "1",
                "--json",
                "b.json",
            ],
            "memory",
        ),
        // Runs that never finished.
        (
            &[
                "estimate",
                "--instances",
                "1",
                "--samples",
                "5",
                "--sigma-draws",
                "20",
                "--trees",
                "20",
                "--horizon",
                "32",
                "--json",
                "e.json",
            ],
            "days",
        ),
        (
            &["estimate", "--trees", "4000000000", "--json", "e.json"],
            "--trees",
        ),
        (
            &[
                "estimate",
                "--sup",
                "exact",
                "--horizon",
                "8",
                "--max-nodes",
                MAX,
                "--json",
                "e.json",
            ],
            "--max-hours",
        ),
        (
            &[
                "estimate",
                "--sup",
                "exact",
                "--horizon",
                "12",
                "--json",
                "e.json",
            ],
            "extrapolated",
        ),
        (
            &[
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--steps",
                MAX,
                "--json",
                "p.json",
            ],
            "--steps",
        ),
        (
            &[
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--max-depth",
                MAX,
                "--json",
                "p.json",
            ],
            "--max-depth",
        ),
        // A feasible run (46 s here) refused under a ceiling the user set.
        (
            &[
                "--max-hours",
                "0.0001",
                "estimate",
                "--instances",
                "1",
                "--samples",
                "5",
                "--sigma-draws",
                "20",
                "--trees",
                "20",
                "--horizon",
                "16",
                "--json",
                "e.json",
            ],
            "--max-hours",
        ),
        // The ceiling flags themselves.
        (&["--max-memory", "0", "instance"], "--max-memory"),
        (&["--max-hours", "-1", "instance"], "--max-hours"),
    ];
    for (args, needle) in cases {
        refused(d, args, needle);
    }
    eprintln!("{} size cases", cases.len());
}

#[test]
fn files_are_checked_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("keep")).unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--trials",
                "2",
                "--shard",
                "5/7",
                "--json",
                "out.json",
            ],
            "--shard",
        ),
        (
            &[
                "estimate",
                "--instances",
                "1",
                "--horizons",
                "1",
                "--trees",
                "5",
                "--sigma-draws",
                "10",
                "--json",
                "e.json",
                "--export-samples",
                "keep",
            ],
            "directory",
        ),
        (&["estimate", "--json", "keep"], "directory"),
        (&["estimate", "--json", "keep/sub/"], "directory"),
        (
            &[
                "validate",
                "--factors",
                "1,1",
                "--n",
                "10",
                "--trials",
                "2",
                "--horizon",
                "1",
                "--json",
                "v.json",
            ],
            "twice",
        ),
        (&["estimate", "--resume", "missing.json"], "os error 2"),
        (&["plan", "--domain", "tiger"], "--planner"),
    ];
    for (args, needle) in cases {
        refused(d, args, needle);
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
    let t = Instant::now();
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
    assert!(t.elapsed() < Duration::from_secs(10));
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
