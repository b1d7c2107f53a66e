//! `bound --joint --samples FILE` (issue 22): the joint forms from a file of samples of M_C.
//! On the file `validate --export-samples` writes it reproduces validate's trial-0 bounds bit
//! for bit; a malformed file, or one of another model, gets one line and no record.

mod common;

use serde_json::Value;
use std::path::Path;

fn run(args: &[&str]) {
    common::succeeds(args);
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Validate (one trial, so a form's mean bound is trial 0's bound) and export its samples.
fn validate_and_export(dir: &Path, domain: &[&str]) -> (Value, std::path::PathBuf) {
    let (v, f) = (dir.join("v.json"), dir.join("samples.json"));
    let mut args = vec![
        "validate",
        "--factors",
        "1,2",
        "--n",
        "20",
        "--trials",
        "1",
        "--sigma-draws",
        "30",
        "--horizon",
        "1",
        "--quiet",
        "--json",
        s(&v),
        "--export-samples",
        s(&f),
    ];
    args.extend_from_slice(domain);
    run(&args);
    (read(&v), f)
}

#[test]
fn samples_file_reproduces_validate_exactly() {
    for domain in [&[][..], &["--domain", "rocksample", "--size", "4,4"][..]] {
        let dir = tempfile::tempdir().unwrap();
        let (v, f) = validate_and_export(dir.path(), domain);
        let b = dir.path().join("b.json");
        let mut args = vec![
            "bound",
            "--joint",
            "--samples",
            s(&f),
            "--sigma-draws",
            "30",
        ];
        args.extend_from_slice(domain);
        args.extend_from_slice(&["--json", s(&b)]);
        run(&args);
        let b = read(&b);
        let (vrows, brows) = (v["rows"].as_array().unwrap(), b["rows"].as_array().unwrap());
        assert_eq!(vrows.len(), brows.len());
        for (vr, br) in vrows.iter().zip(brows) {
            assert_eq!(vr["partition"], br["partition"]);
            let mut compared = 0;
            for c in vr["joint"]["coverage"].as_array().unwrap() {
                let Some(form) = c["variant"].get("joint") else {
                    continue;
                };
                let total = br["forms"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|x| &x[0] == form)
                    .map(|x| x[1]["total"].as_f64().unwrap())
                    .unwrap();
                // Bit for bit: the same samples, signs, envelopes and formula.
                assert_eq!(
                    c["bound_mean"].as_f64().unwrap(),
                    total,
                    "{domain:?} {form}"
                );
                compared += 1;
            }
            assert_eq!(compared, 3);
        }
    }
}

#[test]
fn malformed_or_foreign_samples_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, f) = validate_and_export(dir.path(), &[]);
    let good = read(&f);
    let bad = dir.path().join("record.json");
    let write = |name: &str, v: &Value| {
        let p = dir.path().join(name);
        std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
        p
    };
    let refuse = |file: &Path, extra: &[&str], needles: &[&str]| {
        let mut args = vec!["bound", "--joint", "--samples", s(file)];
        args.extend_from_slice(extra);
        common::rejects(&args, needles, Some(&bad));
    };
    // Not JSON at all.
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{ not json").unwrap();
    refuse(&junk, &[], &["junk.json"]);
    // Another kind of record.
    let other = write("other.json", &{
        let mut v = good.clone();
        v["kind"] = "validate".into();
        v
    });
    refuse(&other, &[], &["joint-samples"]);
    // The samples of the toy, asked of Rock Sample.
    refuse(
        &f,
        &["--domain", "rocksample", "--size", "4,4"],
        &["another model"],
    );
    // An object value outside its domain.
    let out_of_range = write("range.json", &{
        let mut v = good.clone();
        v["groups"][0]["sets"][0]["samples"][3]["state"]["values"][0] = 99.into();
        v
    });
    refuse(&out_of_range, &[], &["sample 3", "object 0 is 99"]);
    // A reward the model cannot give.
    let reward = write("reward.json", &{
        let mut v = good.clone();
        let r = &mut v["groups"][0]["sets"][1]["samples"][0]["reward"];
        *r = (r.as_f64().unwrap() + 5.0).into();
        v
    });
    refuse(&reward, &[], &["action 1, sample 0", "(A3)"]);
    // A missing root action.
    let short = write("short.json", &{
        let mut v = good.clone();
        v["groups"][0]["sets"].as_array_mut().unwrap().pop();
        v
    });
    refuse(&short, &[], &["sets of samples"]);
    // Sets of unequal n.
    let ragged = write("ragged.json", &{
        let mut v = good.clone();
        v["groups"][0]["sets"][2]["samples"]
            .as_array_mut()
            .unwrap()
            .pop();
        v
    });
    refuse(&ragged, &[], &["action 2 has 19 samples"]);
    // A sample that is not a sample.
    let shape = write("shape.json", &{
        let mut v = good.clone();
        v["groups"][0]["sets"][0]["samples"][0] = "x".into();
        v
    });
    refuse(&shape, &[], &["not a sample"]);
}
