//! The reproductions of issue 41 ("the first hour with real inputs"), each a case: bad input
//! gets one line, a non-zero exit and no record; valid input the right answer. The timeouts
//! only guard against a hang; no test asserts a wall-clock time.

use assert_cmd::Command;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Duration;

fn bin() -> Command {
    Command::cargo_bin("rademacher").unwrap()
}

fn words(s: &str) -> Vec<String> {
    s.split_whitespace().map(str::to_string).collect()
}

/// Run `args` in `dir`; the output.
fn run(dir: &Path, args: &[String]) -> std::process::Output {
    bin()
        .current_dir(dir)
        .args(args)
        .timeout(Duration::from_secs(120))
        .output()
        .unwrap()
}

/// `args` in `dir` is refused: exit 1 or 2, one line on stderr holding `needle`, no panic,
/// and nothing new left in `dir` but the files in `keep`.
fn refused(dir: &Path, args: &str, needle: &str) {
    let before = listing(dir);
    let out = run(dir, &words(args));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        matches!(out.status.code(), Some(1) | Some(2)),
        "{args}: exit {:?}: {err}",
        out.status.code()
    );
    assert_eq!(err.trim().lines().count(), 1, "{args}: not one line: {err}");
    assert!(err.contains(needle), "{args}: '{needle}' not in: {err}");
    assert_eq!(before, listing(dir), "{args} left a file");
}

fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    v.sort();
    v
}

fn succeeds(dir: &Path, args: &str) -> String {
    let out = run(dir, &words(args));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args}: {err}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn tiger() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/models/tiger.pomdp").to_string()
}

/// A tabular model of `n` two-valued objects and `actions` actions.
fn table(n: usize, actions: usize) -> Value {
    json!({
        "discount": 0.95,
        "shared_reward": vec![-1.0; actions],
        "prior": vec![[0.7, 0.3]; n],
        "transition": vec![vec![[[0.9, 0.1], [0.0, 1.0]]; actions]; n],
        "observation": vec![vec![[[0.8, 0.2], [0.2, 0.8]]; actions]; n],
        "reward": vec![vec![[0.0, 1.0]; actions]; n],
    })
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// 1. From 17 objects every command refused the table in one line (it panicked at 17 to 40).
#[test]
fn seventeen_objects_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = write(d, "m17.json", &table(17, 2).to_string());
    for cmd in [
        "estimate --horizons 1 --instances 1 --json e.json",
        "plan --planner pomcp --trials 1 --json p.json",
        "validate --trials 1 --json v.json",
        "bound --joint --json b.json",
    ] {
        refused(d, &format!("{cmd} --model {m}"), "1 to 16 objects");
    }
    // 16 is the most, and runs.
    let m = write(d, "m16.json", &table(16, 2).to_string());
    succeeds(d, &format!("trees --model {m} --horizons 1"));
}

/// 2. Memory: sign draws from a samples file, a .pomdp's tables, and the process's own limit.
#[test]
fn every_input_counts_against_the_memory_ceiling() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    succeeds(
        d,
        "validate --factors 1 --n 5 --trials 1 --sigma-draws 10 --horizon 1 --quiet --json v.json --export-samples s.json",
    );
    refused(
        d,
        "bound --joint --samples s.json --sigma-draws 4000000000 --json b.json",
        "--sigma-draws",
    );
    let big = "discount: 0.95\nvalues: reward\nstates: 8191\nactions: 1\nobservations: 1\nstart: uniform\nT: * identity\nO: * uniform\n";
    let f = write(d, "big.pomdp", big);
    refused(
        d,
        &format!("--max-memory 0.25 plan --pomdp {f} --planner pomcp --trials 1 --json p.json"),
        "memory",
    );
    refused(
        d,
        &format!("--max-memory 0.25 estimate --pomdp {f} --horizons 1 --json e.json"),
        "memory",
    );
    // Under `ulimit -v`, a DESPOT run above the process's limit is refused, not aborted.
    let out = std::process::Command::new("sh")
        .current_dir(d)
        .arg("-c")
        .arg(format!(
            "ulimit -v 4000000; exec {} plan --domain mos --objects 2 --planner despot --scenarios 4000000 --sims 10 --steps 2 --trials 1 --json p.json",
            assert_cmd::cargo::cargo_bin("rademacher").display()
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("ulimit -v") && err.contains("--scenarios"),
        "{err}"
    );
    assert!(!d.join("p.json").exists());
}

/// 3. Reading is linear, and work past the ceilings is refused before it starts.
#[test]
fn parsing_and_estimates_stay_within_their_ceilings() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let head = "discount: 0.95\nvalues: reward\nstates: 1024\nactions: 2\nobservations: 2\nstart: uniform\n";
    // 20,000 wildcard rewards: the last decides, and reading is one pass.
    let mut text = format!("{head}T: * identity\nO: * uniform\n");
    for k in 0..20_000 {
        text += &format!("R: * : * : * : * {}\n", k % 7);
    }
    let f = write(d, "r.pomdp", &text);
    let out = succeeds(
        d,
        &format!(
            "plan --pomdp {f} --planner pomcp --sims 10 --steps 3 --trials 1 --json - --quiet"
        ),
    );
    let rec: Value = serde_json::from_str(&out).unwrap();
    // Every step earns the last entry's 19999 mod 7 = 0... up to rounding: 0.
    assert_eq!(rec["trials"][0]["undiscounted_return"], 0.0);
    // One line of a million numbers reads (it was quadratic in the line's length).
    let n = 1000;
    let row = vec!["0.001"; n * n].join(" ");
    let line = format!(
        "discount: 0.95\nvalues: reward\nstates: {n}\nactions: 1\nobservations: 1\nstart: uniform\nT: 0 {row}\nO: * uniform\n"
    );
    let f = write(d, "line.pomdp", &line);
    succeeds(
        d,
        &format!("plan --pomdp {f} --planner pomcp --sims 5 --steps 2 --trials 1 --quiet"),
    );
    // 20,000 actions under the exact supremum: refused from the cost probe.
    let m = write(d, "acts.json", &table(1, 20_000).to_string());
    refused(
        d,
        &format!("--max-hours 0.0003 estimate --model {m} --sup exact --horizons 2 --instances 1 --json e.json"),
        "--max-hours",
    );
    // DESPOT's estimate counts its scenarios.
    refused(
        d,
        "plan --domain mos --objects 2 --planner despot --scenarios 100000 --sims 100000 --max-depth 90 --steps 90 --trials 1 --json p.json",
        "--scenarios",
    );
}

/// 4. DESPOT on a `.pomdp` file: the reference's table defaults, in seconds, and a good Tiger.
#[test]
fn despot_plans_the_tiger_file_well() {
    let dir = tempfile::tempdir().unwrap();
    let out = succeeds(
        dir.path(),
        &format!(
            "plan --pomdp {} --planner despot --sims 100 --trials 10 --json - --quiet",
            tiger()
        ),
    );
    let rec: Value = serde_json::from_str(&out).unwrap();
    let mean = rec["summary"]["discounted_return_mean"].as_f64().unwrap();
    assert!(mean > 0.0, "{mean}");
    assert!(rec["params"]["search"]["despot"].get("lower").is_some());
}

/// Item 13: POMCP at its defaults on Tiger's `.pomdp` file comes within 2 SE of the optimum at
/// the start belief, 19.37 (pomdp-solve 19.3714; SARSOP's bounds 19.3711 to 19.3721); 100
/// episodes put the SE near 3. Checked once to fail (13.2 +- 1.7 at this seed) under the reference's settings for a
/// domain, `--ucb 110 --exact-belief off`.
#[test]
fn pomcp_defaults_on_the_tiger_file_reach_the_optimum() {
    let dir = tempfile::tempdir().unwrap();
    let out = succeeds(
        dir.path(),
        &format!(
            "plan --pomdp {} --planner pomcp --trials 100 --seed 7 --json - --quiet",
            tiger()
        ),
    );
    let rec: Value = serde_json::from_str(&out).unwrap();
    let s = &rec["summary"];
    let (mean, se) = (
        s["discounted_return_mean"].as_f64().unwrap(),
        s["discounted_return_std_err"].as_f64().unwrap(),
    );
    assert!((mean - 19.37).abs() <= 2.0 * se, "{mean} +- {se}");
    // The defaults it ran are in the record: 1000 simulations, QMDP's spread as c, the exact
    // belief, the QMDP rollout.
    let q = &rec["params"]["search"];
    assert_eq!(q["budget"]["sims"], 1000);
    assert_eq!(q["exact_belief"], true);
    assert_eq!(q["rollout"], "smart");
    assert!(
        (q["ucb"].as_f64().unwrap() - 44.0).abs() < 0.01,
        "{}",
        q["ucb"]
    );
}

/// 5. A start line with more than a start, and a tampered point summary.
#[test]
fn no_silent_wrong_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = std::fs::read_to_string(tiger()).unwrap();
    for (start, needle) in [
        ("start: tiger-left tiger-right", "'tiger-right'"),
        ("start: 0.5 0.5 0.7", "'0.7'"),
        ("start: uniform this is garbage 42 : : x", "'this'"),
    ] {
        let f = write(d, "s.pomdp", &good.replace("start: uniform", start));
        refused(
            d,
            &format!("plan --pomdp {f} --planner pomcp --trials 1 --json p.json"),
            needle,
        );
        std::fs::remove_file(d.join("s.pomdp")).unwrap();
    }
    // A point record whose summary is not its trials' is refused by a redraw, not shown.
    let a = d.join("analysis");
    std::fs::create_dir_all(&a).unwrap();
    for e in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/analysis"))
        .unwrap()
        .flatten()
    {
        if e.path().extension().is_some_and(|x| x == "json") {
            std::fs::copy(e.path(), a.join(e.file_name())).unwrap();
        }
    }
    succeeds(
        d,
        "figure scaling --quick --quiet --analysis analysis --figures figs",
    );
    let folder = a.join("results/quick/scaling");
    let point = std::fs::read_dir(&folder)
        .unwrap()
        .flatten()
        .next()
        .unwrap()
        .path();
    let mut rec: Value = serde_json::from_str(&std::fs::read_to_string(&point).unwrap()).unwrap();
    rec["summary"]["discounted_return_mean"] = json!(41.13);
    std::fs::write(&point, rec.to_string()).unwrap();
    let out = run(
        d,
        &words("figure scaling --quick --no-run --quiet --analysis analysis --figures figs"),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("summary is not the one its trials give"),
        "{err}"
    );
    std::fs::write(&point, "{\"truncated\": ").unwrap();
    let out = run(
        d,
        &words("figure scaling --quick --no-run --quiet --analysis analysis --figures figs"),
    );
    assert_eq!(out.status.code(), Some(1));
}

/// 6. Valid input refused before: a merge from another folder, and discounts near and at 1.
#[test]
fn valid_inputs_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("run/models")).unwrap();
    std::fs::copy(tiger(), d.join("run/models/tiger.pomdp")).unwrap();
    for i in 0..2 {
        succeeds(
            &d.join("run"),
            &format!("plan --pomdp models/tiger.pomdp --planner pomcp --sims 20 --steps 3 --trials 4 --quiet --shard {i}/2 --json p{i}.json"),
        );
    }
    succeeds(d, "merge run/p0.json run/p1.json --json merged.json");
    let good = std::fs::read_to_string(tiger()).unwrap();
    for g in ["0.99999", "1"] {
        let f = write(
            d,
            &format!("t{g}.pomdp"),
            &good.replace("discount: 0.95", &format!("discount: {g}")),
        );
        let out = succeeds(
            d,
            &format!("plan --pomdp {f} --planner pomcp --sims 50 --trials 2 --json - --quiet"),
        );
        let rec: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(rec["params"]["steps"], 90, "{g}");
        assert_eq!(rec["params"]["search"]["max_depth"], 90, "{g}");
    }
    refused(
        d,
        &format!(
            "plan --pomdp {} --planner pomcp --accuracy 0.01 --trials 1 --json p.json",
            d.join("t1.pomdp").display()
        ),
        "--max-depth",
    );
}

/// 7, 8, 9, 11. Splits that cannot merge, a FIFO, an unwritable figure folder, and
/// planners that validate never checks.
#[test]
fn outputs_and_splits_are_checked_first() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for s in ["7/9", "0/18446744073709551615", "8/9"] {
        refused(
            d,
            &format!("estimate --instances 8 --factors 1 --horizons 1 --samples 5 --sigma-draws 10 --trees 10 --shard {s} --json e.json"),
            "I < N <= 8",
        );
    }
    // A FIFO gets one whole record, once.
    let fifo = d.join("pipe");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    succeeds(
        d,
        &format!(
            "plan --domain tiger --planner pomcp --sims 20 --steps 3 --trials 6 --quiet --json {}",
            fifo.display()
        ),
    );
    let text = reader.join().unwrap();
    let rec: Value = serde_json::from_str(&text).expect("one whole document");
    assert_eq!(rec["units_done"], 6);
    // A figure folder that cannot be made (under a file) is refused before the run.
    write(d, "afile", "x");
    refused(
        d,
        "figure validate --quick --force --figures afile/figs",
        "afile",
    );
    refused(d, "validate --planner despot --json v.json", "despot");
}

/// 10. Records that do not hold together are refused.
#[test]
fn malformed_records_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = "plan --domain tiger --planner pomcp --sims 20 --steps 5 --trials 3 --quiet";
    succeeds(d, &format!("{args} --json p.json"));
    let text = std::fs::read_to_string(d.join("p.json")).unwrap();
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut v: Value = serde_json::from_str(&text).unwrap();
        f(&mut v);
        std::fs::write(d.join("q.json"), v.to_string()).unwrap();
    };
    for (tamper, needle) in [
        (
            &(|v: &mut Value| v["complete"] = json!(false)) as &dyn Fn(&mut Value),
            "complete = false",
        ),
        (
            &|v: &mut Value| v["trials"][0]["steps"] = json!(99),
            "99 steps",
        ),
        (
            &|v: &mut Value| v["summary"]["discounted_return_std_err"] = json!(-1.0),
            "summary",
        ),
    ] {
        edit(tamper);
        refused(d, &format!("{args} --resume q.json --json r.json"), needle);
        std::fs::remove_file(d.join("q.json")).unwrap();
    }
    // A return no five Tiger steps can give, with the summary made to agree.
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["trials"][0]["undiscounted_return"] = json!(12345.0);
    let trials: Vec<rademacher::planner::episode::TrialResult> =
        serde_json::from_value(v["trials"].clone()).unwrap();
    v["summary"] = serde_json::to_value(rademacher::experiment::plan::summarize(&trials)).unwrap();
    std::fs::write(d.join("q.json"), v.to_string()).unwrap();
    refused(d, &format!("{args} --resume q.json --json r.json"), "12345");
    std::fs::remove_file(d.join("q.json")).unwrap();
    // Shards of another crate version.
    for i in 0..2 {
        succeeds(d, &format!("{args} --shard {i}/2 --json s{i}.json"));
    }
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("s1.json")).unwrap()).unwrap();
    v["crate_version"] = json!("0.0.1");
    std::fs::write(d.join("s1.json"), v.to_string()).unwrap();
    refused(d, "merge s0.json s1.json --json m.json", "0.0.1");
    // A joint-samples file with no groups, and an FV factor count given twice.
    succeeds(
        d,
        "validate --factors 1 --n 5 --trials 1 --sigma-draws 10 --horizon 1 --quiet --json v.json --export-samples js.json",
    );
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("js.json")).unwrap()).unwrap();
    v["groups"] = json!([]);
    std::fs::write(d.join("js.json"), v.to_string()).unwrap();
    refused(
        d,
        "bound --joint --samples js.json --json b.json",
        "no groups",
    );
    refused(d, "validate --fv-factors 1,1 --json w.json", "given twice");
}

/// 12. Files that Cassandra's own parser reads: its 1e-5 tolerance, `reset`, discount 1.
#[test]
fn files_the_reference_parsers_accept_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = std::fs::read_to_string(tiger()).unwrap();
    let off = good.replace("0.85 0.15\n0.15 0.85", "0.85 0.149991\n0.15 0.85");
    let reset = good.replace(
        "T: open-left uniform",
        "T: open-left : tiger-left reset\nT: open-left : tiger-right reset",
    );
    for text in [off, reset, good.replace("discount: 0.95", "discount: 1")] {
        let f = write(d, "f.pomdp", &text);
        succeeds(
            d,
            &format!("plan --pomdp {f} --planner pomcp --sims 20 --steps 3 --trials 2 --quiet"),
        );
    }
    let bad = good.replace("0.85 0.15\n0.15 0.85", "0.85 0.1499\n0.15 0.85");
    let f = write(d, "f.pomdp", &bad);
    refused(
        d,
        &format!("plan --pomdp {f} --planner pomcp --trials 1 --json p.json"),
        "within 1e-5",
    );
}
