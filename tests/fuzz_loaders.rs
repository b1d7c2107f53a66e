//! The loaders survive a fuzz corpus: valid files (an instance, a record of every kind, shard
//! records) mutated by truncation, flipped types, dropped or duplicated fields, and huge or
//! non-finite numbers; `.pomdp` files and `--model` tables mutated the same way and by lines and
//! words, planned by POMCP and DESPOT and estimated; DESPOT's flags at hostile values on every kind of model. Every input gets a one-line error or a
//! correct result, never a panic,
//! and no command writes a record holding a non-finite number.
//!
//! The commands run as the built binary; a panic shows as Rust's panic exit code (101) or a
//! "panicked" line on stderr, and fails the test with the arguments.

use proptest::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Runs a command line with the binary; `Err` holds its error text (stderr). A panic fails the
/// test with the arguments.
fn cli(args: &[&str]) -> Result<(), String> {
    let out = assert_cmd::Command::cargo_bin("rademacher")
        .unwrap()
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.code() != Some(101) && !err.contains("panicked"),
        "{args:?} panicked: {err}"
    );
    if out.status.success() {
        Ok(())
    } else {
        Err(err.trim_start_matches("error: ").to_string())
    }
}

/// The valid files the corpus starts from, made once.
struct Seeds {
    _dir: tempfile::TempDir,
    instance: String,
    estimate: String,
    validate: String,
    plan: String,
    planner_error: String,
    shards: [String; 2],
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

fn seeds() -> &'static Seeds {
    static S: OnceLock<Seeds> = OnceLock::new();
    S.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let p = |n: &str| -> PathBuf { dir.path().join(n) };
        let s = |p: &PathBuf| p.to_str().unwrap().to_string();
        cli(&["instance", "--out", &s(&p("inst.json"))]).unwrap();
        let est = [
            "estimate",
            "--factors",
            "1,2",
            "--horizons",
            "0,1",
            "--instances",
            "2",
        ];
        let small = [
            "--samples",
            "4",
            "--sigma-draws",
            "4",
            "--trees",
            "4",
            "--quiet",
        ];
        let mut a: Vec<&str> = est.iter().chain(small.iter()).copied().collect();
        let e = s(&p("est.json"));
        a.extend(["--json", &e]);
        cli(&a).unwrap();
        let shard_paths = [s(&p("s0.json")), s(&p("s1.json"))];
        for (i, sp) in shard_paths.iter().enumerate() {
            let mut a: Vec<&str> = est.iter().chain(small.iter()).copied().collect();
            let shard = format!("{i}/2");
            a.extend(["--shard", &shard, "--json", sp]);
            cli(&a).unwrap();
        }
        let v = s(&p("val.json"));
        cli(&[
            "validate",
            "--n",
            "10",
            "--trials",
            "3",
            "--factors",
            "1,2",
            "--horizon",
            "1",
            "--sigma-draws",
            "4",
            "--quiet",
            "--json",
            &v,
        ])
        .unwrap();
        let pl = s(&p("plan.json"));
        cli(&[
            "plan",
            "--domain",
            "tiger",
            "--planner",
            "pomcp",
            "--sims",
            "20",
            "--trials",
            "2",
            "--quiet",
            "--json",
            &pl,
        ])
        .unwrap();
        let pe = s(&p("pe.json"));
        cli(&[
            "validate",
            "--planner",
            "pomcp",
            "--n",
            "10",
            "--trials",
            "2",
            "--horizon",
            "1",
            "--steps",
            "0",
            "--objects",
            "2",
            "--locations",
            "4",
            "--json",
            &pe,
        ])
        .unwrap();
        Seeds {
            instance: read(&p("inst.json")),
            estimate: read(&p("est.json")),
            validate: read(&p("val.json")),
            plan: read(&p("plan.json")),
            planner_error: read(&p("pe.json")),
            shards: [read(&p("s0.json")), read(&p("s1.json"))],
            _dir: dir,
        }
    })
}

/// One mutation of a JSON text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Cut the text at this fraction of its length.
    Truncate(f64),
    /// At the `k`-th node (depth first, modulo the count), apply `op`.
    Node(usize, u8),
    /// Repeat the first field of the `k`-th object.
    Duplicate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..1.0f64).prop_map(Mutation::Truncate),
        (any::<usize>(), 0u8..9).prop_map(|(k, op)| Mutation::Node(k, op)),
        any::<usize>().prop_map(Mutation::Duplicate),
    ]
}

fn count(v: &Value) -> usize {
    1 + match v {
        Value::Array(a) => a.iter().map(count).sum(),
        Value::Object(o) => o.values().map(count).sum(),
        _ => 0,
    }
}

/// Apply `op` to the `k`-th node below `v` (pre-order); `parent_key` removes it from its
/// object for op 0.
fn mutate_node(v: &mut Value, k: &mut usize, op: u8) -> bool {
    if *k == 0 {
        *v = match (op, &*v) {
            (1, _) => Value::String("x".into()),
            (2, _) => serde_json::json!(1e308),
            (3, _) => serde_json::json!(-1e308),
            (4, _) => Value::Null,
            (5, _) => serde_json::json!([]),
            (6, _) => serde_json::json!({}),
            (7, Value::Number(n)) => serde_json::json!(-n.as_f64().unwrap_or(1.0) - 1.0),
            (8, Value::Array(a)) if !a.is_empty() => {
                let mut a = a.clone();
                a.push(a[0].clone());
                Value::Array(a)
            }
            _ => serde_json::json!(true),
        };
        return true;
    }
    *k -= 1;
    match v {
        Value::Array(a) => a.iter_mut().any(|x| mutate_node(x, k, op)),
        Value::Object(o) => {
            let keys: Vec<String> = o.keys().cloned().collect();
            for key in keys {
                if *k == 0 && op == 0 {
                    o.remove(&key);
                    return true;
                }
                if mutate_node(o.get_mut(&key).unwrap(), k, op) {
                    return true;
                }
            }
            false
        }
        _ => false,
    }
}

fn apply(text: &str, m: &Mutation) -> String {
    match m {
        Mutation::Truncate(f) => {
            let cut = ((text.len() as f64) * f) as usize;
            let mut cut = cut.min(text.len());
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_string()
        }
        Mutation::Node(k, op) => {
            let mut v: Value = serde_json::from_str(text).unwrap();
            let mut k = k % count(&v);
            mutate_node(&mut v, &mut k, *op);
            serde_json::to_string_pretty(&v).unwrap()
        }
        Mutation::Duplicate(k) => {
            // The k-th '{' followed by a field: repeat that field right after the brace.
            let opens: Vec<usize> = text.match_indices('{').map(|(i, _)| i).collect();
            let at = opens[k % opens.len()];
            let rest = &text[at + 1..];
            match rest.find(",\n") {
                Some(end) if !rest[..end].contains('{') && !rest[..end].contains('[') => {
                    format!("{}{{{},{}", &text[..at], &rest[..end], rest)
                }
                _ => text.to_string(),
            }
        }
    }
}

/// Reads a written record back as its own type: a non-finite number (written as `null`) fails.
type Loader = fn(&Path) -> Result<(), String>;

fn as_estimate(p: &Path) -> Result<(), String> {
    rademacher::experiment::estimate::load_record(p)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn as_bound(p: &Path) -> Result<(), String> {
    rademacher::io::read_json::<rademacher::experiment::bound::BoundRecord>(p, "a bound record")
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn as_plan(p: &Path) -> Result<(), String> {
    rademacher::experiment::plan::load_record(p)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// An error must be one line and leave the record as it was (absent, or a `--resume` file
/// byte for byte); a success must have written a record that reads back as its own type (so it
/// holds no non-finite number).
fn judge(args: &[&str], out: Option<(&Path, Loader)>) {
    let before = out.and_then(|(o, _)| std::fs::read(o).ok());
    match cli(args) {
        Err(e) => {
            assert_eq!(e.trim().lines().count(), 1, "{args:?}: not one line: {e}");
            if let Some((o, _)) = out {
                let after = std::fs::read(o).ok();
                assert!(after == before, "{args:?} failed but changed {o:?}: {e}");
            }
        }
        Ok(()) => {
            if let Some((o, load)) = out {
                assert!(o.exists(), "{args:?} succeeded without writing {o:?}");
                load(o).unwrap_or_else(|e| panic!("{args:?} wrote an unreadable record: {e}"));
            }
        }
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// The corpus's cases: `cases` of them from a fixed seed, so that CI runs the same inputs every
/// time; `PROPTEST_RNG_SEED` (and `PROPTEST_CASES`) explore others.
fn config(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = proptest::test_runner::RngSeed::Fixed(0x5eed_f022);
    }
    c
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn instance_files(m in mutation()) {
        let dir = tempfile::tempdir().unwrap();
        let f = write(dir.path(), "inst.json", &apply(&seeds().instance, &m));
        let out = dir.path().join("out.json");
        judge(&["estimate", "--instance", &f, "--horizons", "0,1", "--samples", "4",
            "--sigma-draws", "4", "--trees", "4", "--quiet", "--json", out.to_str().unwrap()],
            Some((&out, as_estimate)));
    }

    #[test]
    fn estimate_records(m in mutation()) {
        let dir = tempfile::tempdir().unwrap();
        let f = write(dir.path(), "est.json", &apply(&seeds().estimate, &m));
        let out = dir.path().join("out.json");
        judge(&["bound", "--from", &f, "--json", out.to_str().unwrap()], Some((&out, as_bound)));
        let figs = dir.path().join("figs");
        judge(&["figure", "fig2a", "--from", &f, "--figures", figs.to_str().unwrap()], None);
    }

    #[test]
    fn resume_files(m in mutation()) {
        let dir = tempfile::tempdir().unwrap();
        let f = write(dir.path(), "est.json", &apply(&seeds().estimate, &m));
        judge(&["estimate", "--factors", "1,2", "--horizons", "0,1", "--instances", "2",
            "--samples", "4", "--sigma-draws", "4", "--trees", "4", "--quiet", "--resume", &f],
            Some((Path::new(&f), as_estimate)));
    }

    #[test]
    fn validate_plan_and_planner_error_records(m in mutation(), which in 0usize..3) {
        let dir = tempfile::tempdir().unwrap();
        let s = seeds();
        let (text, name) = match which {
            0 => (&s.validate, "validate"),
            1 => (&s.planner_error, "planner-error"),
            _ => (&s.plan, "plan"),
        };
        let f = write(dir.path(), "rec.json", &apply(text, &m));
        let figs = dir.path().join("figs");
        if name == "plan" {
            // A plan record is read by merge (as a would-be shard) and by --resume.
            judge(&["merge", &f, "--json", dir.path().join("m.json").to_str().unwrap()], None);
            judge(&["plan", "--domain", "tiger", "--planner", "pomcp", "--sims", "20",
                "--trials", "2", "--quiet", "--resume", &f], Some((Path::new(&f), as_plan)));
        } else {
            judge(&["figure", name, "--from", &f, "--figures", figs.to_str().unwrap()], None);
        }
    }

    #[test]
    fn merge_inputs(m in mutation(), which in 0usize..2) {
        let dir = tempfile::tempdir().unwrap();
        let s = seeds();
        let mutated = apply(&s.shards[which], &m);
        let a = write(dir.path(), "a.json", if which == 0 { &mutated } else { &s.shards[0] });
        let b = write(dir.path(), "b.json", if which == 1 { &mutated } else { &s.shards[1] });
        let out = dir.path().join("m.json");
        judge(&["merge", &a, &b, "--json", out.to_str().unwrap()], Some((&out, as_estimate)));
    }
}

/// The committed bound and heatmap records, as `figure bound|fig2b --from` reads them.
fn committed(name: &str) -> &'static str {
    static B: OnceLock<String> = OnceLock::new();
    static H: OnceLock<String> = OnceLock::new();
    let root = env!("CARGO_MANIFEST_DIR");
    let load = |f: &str| read(Path::new(&format!("{root}/analysis/results/{f}")));
    match name {
        "bound" => B.get_or_init(|| load("bound.json")),
        _ => H.get_or_init(|| load("fig2b.json")),
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn bound_and_heatmap_records(m in mutation(), which in 0usize..2) {
        let dir = tempfile::tempdir().unwrap();
        let name = ["bound", "fig2b"][which];
        let f = write(dir.path(), "rec.json", &apply(committed(name), &m));
        let figs = dir.path().join("figs");
        judge(&["figure", name, "--from", &f, "--figures", figs.to_str().unwrap()], None);
    }
}

/// Found by the corpus (`Node(23228616415059330, 5)`): a toy instance whose tables no longer fit
/// its sizes panicked when a figure built its factorisation; now every domain a record names is
/// checked when it is built.
#[test]
fn a_record_instance_with_emptied_tables_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for field in ["r_o", "r_s"] {
        let mut v: Value = serde_json::from_str(&seeds().estimate).unwrap();
        v["instances"][0][field] = serde_json::json!([]);
        let f = write(dir.path(), "est.json", &v.to_string());
        let figs = dir.path().join("figs");
        let e = cli(&[
            "figure",
            "fig2a",
            "--from",
            &f,
            "--figures",
            figs.to_str().unwrap(),
        ])
        .unwrap_err();
        assert!(e.contains(field) && e.trim().lines().count() == 1, "{e}");
    }
}

/// The unmutated corpus goes through: shards merge into the whole run.
#[test]
fn the_seed_corpus_is_valid() {
    let s = seeds();
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.json", &s.shards[0]);
    let b = write(dir.path(), "b.json", &s.shards[1]);
    let out = dir.path().join("m.json");
    cli(&["merge", &a, &b, "--json", out.to_str().unwrap()]).unwrap();
    assert_eq!(read(&out), s.estimate);
}

proptest! {
    #![proptest_config(config(64))]

    /// A mutated figure definition gets a one-line error or draws; a refusal writes neither a
    /// record nor a figure (every check comes before any write).
    #[test]
    fn figure_definitions(m in mutation(), which in 0usize..2) {
        let dir = tempfile::tempdir().unwrap();
        let name = ["fig2b", "fig2c"][which];
        let root = env!("CARGO_MANIFEST_DIR");
        let def = read(Path::new(&format!("{root}/analysis/{name}.json")));
        let analysis = dir.path().join("analysis");
        std::fs::create_dir(&analysis).unwrap();
        write(&analysis, &format!("{name}.json"), &apply(&def, &m));
        let figs = dir.path().join("figs");
        let args = ["figure", name, "--quick", "--quiet", "--analysis",
            analysis.to_str().unwrap(), "--figures", figs.to_str().unwrap()];
        if let Err(e) = cli(&args) {
            prop_assert_eq!(e.trim().lines().count(), 1, "not one line: {}", e);
            prop_assert!(!figs.exists() || std::fs::read_dir(&figs).unwrap().count() == 0
                || !figs.join("quick").exists()
                || std::fs::read_dir(figs.join("quick")).unwrap().count() == 0,
                "a refused definition drew a figure: {}", e);
            let results = analysis.join("results");
            prop_assert!(!results.join("quick").join(format!("{name}.json")).exists(),
                "a refused definition left a record: {}", e);
        }
    }

    /// A map of any characters, lines and widths: one-line error or a map, never a panic.
    #[test]
    fn maps(text in proptest::collection::vec(
        prop_oneof![Just('#'), Just('A'), Just('B'), Just('Ä'), Just('\n'), Just(' '), Just('.')],
        0..80,
    )) {
        let text: String = text.into_iter().collect();
        match std::panic::catch_unwind(|| rademacher::domains::indoor_map::Map::parse("m", &text)) {
            Ok(Ok(_)) => {}
            Ok(Err(e)) => prop_assert!(!e.to_string().contains('\n'), "{}", e),
            Err(_) => panic!("Map::parse panicked on {text:?}"),
        }
    }
}

/// One mutation of a `.pomdp` text, by lines and words: Cassandra's format is not JSON.
#[derive(Debug, Clone)]
enum TextMutation {
    /// Cut the text at this fraction of its length.
    Truncate(f64),
    /// Drop line `k` (modulo the count).
    DropLine(usize),
    /// Repeat line `k`.
    RepeatLine(usize),
    /// Replace the `k`-th word with a hostile one.
    Word(usize, u8),
    /// Put a hostile line before line `k`.
    Insert(usize, u8),
}

const WORDS: [&str; 12] = [
    "nan", "inf", "-1", "1e309", "0", "2", "99999999", "*", ":", "reset", "uniform", "identity",
];
const LINES: [&str; 8] = [
    "states: 70000",
    "start: 0.5 0.5 0.7",
    "T: * uniform",
    "O: * : * : * 0.3",
    "R: * : * : * : * nan",
    "discount: 1",
    "T: listen : tiger-left reset",
    "values: rewards",
];

fn text_mutation() -> impl Strategy<Value = TextMutation> {
    prop_oneof![
        (0.0..1.0f64).prop_map(TextMutation::Truncate),
        any::<usize>().prop_map(TextMutation::DropLine),
        any::<usize>().prop_map(TextMutation::RepeatLine),
        (any::<usize>(), 0u8..12).prop_map(|(k, w)| TextMutation::Word(k, w)),
        (any::<usize>(), 0u8..8).prop_map(|(k, l)| TextMutation::Insert(k, l)),
    ]
}

fn apply_text(text: &str, m: &TextMutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let n = lines.len().max(1);
    match m {
        TextMutation::Truncate(f) => return apply(text, &Mutation::Truncate(*f)),
        TextMutation::DropLine(k) => {
            lines.remove(k % n);
        }
        TextMutation::RepeatLine(k) => {
            let l = lines[k % n].clone();
            lines.insert(k % n, l);
        }
        TextMutation::Word(k, w) => {
            let words: Vec<(usize, usize)> = (lines.iter().enumerate())
                .flat_map(|(i, l)| (0..l.split_whitespace().count()).map(move |j| (i, j)))
                .collect();
            if let Some(&(i, j)) = words.get(k % words.len().max(1)) {
                let mut ws: Vec<&str> = lines[i].split_whitespace().collect();
                ws[j] = WORDS[*w as usize];
                lines[i] = ws.join(" ");
            }
        }
        TextMutation::Insert(k, l) => lines.insert(k % n, LINES[*l as usize].to_string()),
    }
    lines.join("\n") + "\n"
}

proptest! {
    #![proptest_config(config(48))]

    /// A mutated `.pomdp` file, as `plan` (POMCP and DESPOT) and `estimate` read it: a one-line
    /// error or a readable record.
    #[test]
    fn pomdp_files(m in text_mutation(), planner in 0usize..2) {
        let dir = tempfile::tempdir().unwrap();
        let root = env!("CARGO_MANIFEST_DIR");
        let text = read(Path::new(&format!("{root}/models/tiger.pomdp")));
        let f = write(dir.path(), "f.pomdp", &apply_text(&text, &m));
        let out = dir.path().join("out.json");
        let o = out.to_str().unwrap();
        let planner = ["pomcp", "despot"][planner];
        judge(&["plan", "--pomdp", &f, "--planner", planner, "--sims", "10", "--trials", "1",
            "--steps", "3", "--max-depth", "5", "--quiet", "--json", o], Some((&out, as_plan)));
        let est = dir.path().join("est.json");
        judge(&["estimate", "--pomdp", &f, "--horizons", "1", "--samples", "4",
            "--sigma-draws", "4", "--quiet", "--json", est.to_str().unwrap()],
            Some((&est, as_estimate)));
    }

    /// A mutated `--model` table (the shipped light bulbs), planned by POMCP and DESPOT and
    /// estimated: a one-line error or a readable record.
    #[test]
    fn model_tables(m in mutation(), planner in 0usize..2) {
        let dir = tempfile::tempdir().unwrap();
        let root = env!("CARGO_MANIFEST_DIR");
        let text = read(Path::new(&format!("{root}/models/light_bulbs.json")));
        let f = write(dir.path(), "m.json", &apply(&text, &m));
        let out = dir.path().join("out.json");
        let planner = ["pomcp", "despot"][planner];
        judge(&["plan", "--model", &f, "--planner", planner, "--sims", "10", "--trials", "1",
            "--steps", "3", "--max-depth", "5", "--quiet", "--json", out.to_str().unwrap()],
            Some((&out, as_plan)));
        let est = dir.path().join("est.json");
        judge(&["estimate", "--model", &f, "--horizons", "1", "--samples", "4",
            "--sigma-draws", "4", "--quiet", "--json", est.to_str().unwrap()],
            Some((&est, as_estimate)));
    }
}

/// DESPOT's flags at hostile values: zero, one, huge, non-finite, negative zero, tiny and
/// non-numeric, on every kind of model DESPOT plans.
const DESPOT_FLAGS: [(&str, &[&str]); 6] = [
    (
        "--scenarios",
        &["0", "1", "2", "100000000", "-1", "1e3", "x", ""],
    ),
    (
        "--xi",
        &["0", "1e-300", "0.5", "1", "1.0000001", "NaN", "inf", "-0"],
    ),
    (
        "--lambda",
        &["0", "0.1", "1e308", "inf", "NaN", "-0", "-1e-300"],
    ),
    ("--despot-lower", &["trivial", "rollout", "bogus", ""]),
    ("--sims", &["1", "3", "0"]),
    ("--particles", &["1", "5", "0"]),
];

proptest! {
    #![proptest_config(config(48))]

    /// DESPOT and OO-DESPOT with a random choice of its flags at hostile values, on Tiger,
    /// Rock Sample, MOS, Tiger's `.pomdp` file and the light bulbs' `--model` table: a one-line
    /// error and no record, or a readable record.
    #[test]
    fn despot_flags(
        picks in proptest::collection::vec((0usize..6, 0usize..8), 0..4),
        model in 0usize..5,
        oo in proptest::bool::ANY,
    ) {
        let dir = tempfile::tempdir().unwrap();
        let root = env!("CARGO_MANIFEST_DIR");
        let out = dir.path().join("out.json");
        let pomdp = format!("{root}/models/tiger.pomdp");
        let table = format!("{root}/models/light_bulbs.json");
        let mut args: Vec<String> = match model {
            0 => vec!["--domain".into(), "tiger".into()],
            1 => vec!["--domain".into(), "rocksample".into(), "--size".into(), "3,2".into()],
            2 => vec!["--domain".into(), "mos".into(), "--objects".into(), "1".into()],
            3 => vec!["--pomdp".into(), pomdp],
            _ => vec!["--model".into(), table],
        };
        args.splice(0..0, ["plan".to_string()]);
        let planner = if oo { "oo-despot" } else { "despot" };
        args.extend(["--planner", planner, "--trials", "1", "--steps", "3", "--max-depth", "5",
            "--quiet"].map(String::from));
        let mut sims = false;
        for (f, v) in picks {
            let (flag, values) = DESPOT_FLAGS[f];
            sims |= flag == "--sims";
            args.extend([flag.to_string(), values[v % values.len()].to_string()]);
        }
        if !sims {
            args.extend(["--sims", "3"].map(String::from));
        }
        args.extend(["--json".to_string(), out.to_str().unwrap().to_string()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        judge(&args, Some((&out, as_plan)));
    }
}
