//! Horizons 0 and 1 are legitimate inputs (issue 23, item 7): `validate`, `estimate` and
//! `bound --joint` give a record of finite numbers for them on the toy and on Rock Sample.
//! At such horizons the joint deviation can be 0 in every trial, so a ratio to its 95th
//! percentile is undefined: the record leaves it out instead of failing.

mod common;

/// The two domains' flags: the toy (the default) and a small Rock Sample.
const DOMAINS: [&[&str]; 2] = [&[], &["--domain", "rocksample", "--size", "4,4"]];

/// A command's record, written to stdout (`--json -`); `bound` has no progress to quiet.
fn record(args: &[&str]) -> serde_json::Value {
    let quiet = if args[0] == "bound" {
        &[][..]
    } else {
        &["--quiet"][..]
    };
    let args: Vec<&str> = args
        .iter()
        .chain(quiet)
        .chain(&["--json", "-"])
        .copied()
        .collect();
    let out = common::succeeds(&args);
    serde_json::from_slice(&out).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}

/// Every number in a record is finite (serde_json cannot hold anything else, but a record
/// written as a string "NaN" or a null where a number belongs would slip through a parse).
fn all_finite(v: &serde_json::Value, path: &str) {
    match v {
        serde_json::Value::Number(x) => {
            assert!(x.as_f64().is_some_and(f64::is_finite), "{path}: {x}")
        }
        serde_json::Value::String(s) => {
            assert!(!matches!(s.as_str(), "NaN" | "inf" | "-inf"), "{path}: {s}")
        }
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| all_finite(x, &format!("{path}[{i}]"))),
        serde_json::Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| all_finite(x, &format!("{path}.{k}"))),
        _ => {}
    }
}

fn with(domain: &[&'static str], args: &[&'static str]) -> Vec<&'static str> {
    args.iter().chain(domain).copied().collect()
}

#[test]
fn validate_at_horizons_0_and_1() {
    for d in DOMAINS {
        for h in ["0", "1"] {
            let args = with(
                d,
                &[
                    "validate",
                    "--factors",
                    "1",
                    "--n",
                    "20",
                    "--trials",
                    "4",
                    "--sigma-draws",
                    "20",
                    "--horizon",
                    h,
                ],
            );
            let v = record(&args);
            all_finite(&v, "validate");
            for row in v["rows"].as_array().unwrap() {
                let j = &row["joint"];
                let p95 = j["deviation_p95"].as_f64().unwrap();
                for c in j["coverage"].as_array().unwrap() {
                    // The ratio is present exactly when it is defined.
                    assert_eq!(c.get("ratio_to_p95").is_some(), p95 > 0.0, "{args:?}: {c}");
                }
            }
        }
    }
}

#[test]
fn estimate_at_horizons_0_and_1() {
    for d in DOMAINS {
        let args = with(
            d,
            &[
                "estimate",
                "--factors",
                "1",
                "--horizons",
                "0,1",
                "--samples",
                "5",
                "--sigma-draws",
                "20",
                "--trees",
                "20",
            ],
        );
        all_finite(&record(&args), "estimate");
    }
}

#[test]
fn joint_bound_at_horizons_0_and_1() {
    for d in DOMAINS {
        for h in ["0", "1"] {
            let args = with(
                d,
                &[
                    "bound",
                    "--joint",
                    "--factors",
                    "1",
                    "--n",
                    "20",
                    "--sigma-draws",
                    "20",
                    "--horizon",
                    h,
                ],
            );
            all_finite(&record(&args), "bound --joint");
        }
    }
}
