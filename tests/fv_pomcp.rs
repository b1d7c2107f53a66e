//! FV-POMCP: one factor of every object is OO-POMCP draw for draw; each domain's reading
//! splits by factor without losing what it says of any object; records do not depend on the
//! thread count; bad input is refused in one line.

mod common;

use rademacher::domains::cdap::Cdap;
use rademacher::domains::indoor_map::Map;
use rademacher::domains::line_sense::{generate_instances, GenParams};
use rademacher::domains::mos::Mos;
use rademacher::domains::rock_sample::RockSample;
use rademacher::model::ObjectHints;
use rademacher::rng::{stream, Purpose};

fn plan(args: &[&str], threads: &str) -> serde_json::Value {
    common::plan_record(args, threads)
}

/// With one factor holding every object, FV-POMCP's search is OO-POMCP's without tree reuse:
/// the same actions, readings and returns, trial by trial, under either backup where the
/// reward has no noise (Rock Sample, Joint RS, MOS) and under the global backup on CDAP.
#[test]
fn one_factor_of_every_object_is_oo_pomcp() {
    let cases: [(&[&str], &str); 4] = [
        (
            &[
                "--domain",
                "rocksample",
                "--size",
                "5,5",
                "--rollout",
                "smart",
            ],
            "0,1,2,3,4",
        ),
        (&["--domain", "joint-rocksample", "--size", "5,3"], "0,1,2"),
        (&["--domain", "cdap", "--pedestrians", "2"], "0,1"),
        (
            &["--domain", "mos", "--objects", "2", "--steps", "30"],
            "0,1",
        ),
    ];
    for (domain, all) in cases {
        let base: Vec<&str> = domain
            .iter()
            .copied()
            .chain(["--sims", "300", "--trials", "6", "--seed", "4"])
            .collect();
        let oo = plan(
            &[&base[..], &["--planner", "oo-pomcp", "--no-reuse"]].concat(),
            "2",
        );
        let backups: &[&str] = if domain[1] == "cdap" {
            &["global"]
        } else {
            &["global", "factor"]
        };
        for backup in backups {
            let args = [
                &base[..],
                &[
                    "--planner",
                    "fv-pomcp",
                    "--partition",
                    all,
                    "--fv-backup",
                    backup,
                ],
            ]
            .concat();
            let fv = plan(&args, "2");
            assert_eq!(fv["trials"], oo["trials"], "{domain:?} {backup}");
            assert_eq!(fv["params"]["search"]["fv"]["backup"], *backup);
        }
    }
}

/// A factored FV-POMCP record is the same with 1 and 2 threads.
#[test]
fn fv_records_do_not_depend_on_the_thread_count() {
    let args = [
        "--domain",
        "rocksample",
        "--size",
        "5,5",
        "--planner",
        "fv-pomcp",
        "--partition",
        "0,1/2/3,4",
        "--fv-weights",
        "1,0.5,2",
        "--sims",
        "200",
        "--trials",
        "4",
    ];
    let (a, b) = (plan(&args, "1"), plan(&args, "2"));
    assert_eq!(a, b);
    assert_eq!(
        a["params"]["search"]["fv"]["partition"],
        serde_json::json!([[0, 1], [2], [3, 4]])
    );
    assert!(a["summary"]["discounted_return_mean"]
        .as_f64()
        .unwrap()
        .is_finite());
}

/// Every domain's reading splits by factor: the parts of a partition's groups merge back into
/// the reading, and each object's likelihood reads the same from its group's part as from the
/// whole reading, at every value (so a factor's tree branches on all the reading tells of its
/// objects).
fn check_split<D: ObjectHints>(what: &str, d: &D, groups: &[Vec<usize>], states: usize) {
    let n = d.num_objects();
    let mut rng = stream(9, Purpose::Planner, &[n as u64]);
    let mut next = Vec::new();
    let mut readings = Vec::new();
    for k in 0..states {
        let vals: Vec<_> = (0..n).map(|j| d.sample_object(j, &mut rng)).collect();
        let known = d.initial_known();
        let a = k % d.num_actions();
        let after = d.known_step(&known, a);
        next.clear();
        next.extend(vals.iter().copied());
        d.observations(&after, a, &(0..n).collect::<Vec<_>>(), &next, &mut readings);
        for &(o, _) in &readings {
            let parts: Vec<D::Obs> = groups
                .iter()
                .map(|g| {
                    d.group_reading(a, g, &o)
                        .expect("the domain splits its reading")
                })
                .collect();
            let merged = parts.iter().fold(d.no_reading(), |x, p| d.merge(x, *p));
            assert_eq!(merged, o, "{what}: action {a}");
            for (g, part) in groups.iter().zip(&parts) {
                for &j in g {
                    for v in 0..d.object_domain(j) as u16 {
                        let whole = d.object_likelihood(&after, a, &o, j, v);
                        let mine = d.object_likelihood(&after, a, part, j, v);
                        assert_eq!(whole, mine, "{what}: action {a}, object {j}, value {v}");
                    }
                }
            }
        }
    }
}

#[test]
fn every_domain_splits_its_reading_by_factor() {
    let apart = |n: usize| (0..n).map(|j| vec![j]).collect::<Vec<_>>();
    let rs = RockSample::new(5, 4, false, 1).unwrap();
    check_split("rs", &rs, &apart(4), 60);
    check_split("rs", &rs, &[vec![0, 2], vec![1, 3]], 60);
    let jrs = RockSample::new(5, 4, true, 1).unwrap();
    check_split("jrs", &jrs, &apart(4), 60);
    check_split("jrs", &jrs, &[vec![0, 2], vec![1, 3]], 60);
    let cdap = Cdap::new(3, 0.5, 0.1).unwrap();
    check_split("cdap", &cdap, &apart(3), 20);
    check_split("cdap", &cdap, &[vec![0, 2], vec![1]], 20);
    let mos = Mos::new(Map::load("office").unwrap(), 2, 0.8, 1.0).unwrap();
    check_split("mos", &mos, &apart(2), 30);
    let toy = generate_instances(&GenParams::default(), 1, 1)
        .unwrap()
        .remove(0);
    check_split("toy", &toy, &apart(4), 30);
    check_split("toy", &toy, &[vec![0, 1], vec![2, 3]], 30);
}

/// Bad FV-POMCP input: one line naming the value, a non-zero exit, no record.
#[test]
fn bad_fv_input_is_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    let rs = [
        "plan",
        "--domain",
        "rocksample",
        "--size",
        "5,3",
        "--trials",
        "1",
    ];
    for (extra, needles) in [
        (
            &["--planner", "fv-pomcp", "--partition", "0,1"][..],
            &["'0,1' names 2 objects", "missing [2]"][..],
        ),
        (
            &["--planner", "fv-pomcp", "--partition", "0/1/5"],
            &["names object 5"],
        ),
        (
            &["--planner", "fv-pomcp", "--fv-weights", "1,1"],
            &["2 weights for 3 factors"],
        ),
        (
            &["--planner", "fv-pomcp", "--fv-weights", "1,x,1"],
            &["'x' is not a number"],
        ),
        (
            &["--planner", "fv-pomcp", "--fv-weights", "1,-2,1"],
            &["fv weight = -2"],
        ),
        (
            &["--planner", "fv-pomcp", "--fv-weights", "0,0,0"],
            &["fv weight = 0", "> 0"],
        ),
        (
            &["--planner", "fv-pomcp", "--tree", "smart"],
            &["tree", "FV-POMCP"],
        ),
        (
            &["--planner", "oo-pomcp", "--partition", "0/1/2"],
            &["apply to --planner fv-pomcp"],
        ),
    ] {
        let args: Vec<&str> = rs.iter().chain(extra.iter()).copied().collect();
        common::rejects(&args, needles, Some(&out));
    }
    let tiger = [
        "plan",
        "--domain",
        "tiger",
        "--planner",
        "fv-pomcp",
        "--trials",
        "1",
    ];
    common::rejects(&tiger, &["reading split by factor"], Some(&out));
}
