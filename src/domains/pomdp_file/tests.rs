use super::*;
use crate::domains::line_sense::{GenParams, LineSense};
use crate::domains::rock_sample::RockSample;
use crate::domains::tiger::Tiger;
use crate::model::object::JointModel;
use crate::model::{Explicit, Pomdp};
use crate::rng::{stream, Purpose};
use std::sync::Arc;

fn tiger_file() -> PomdpTables {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/tiger.pomdp");
    PomdpTables::load(Path::new(path)).unwrap()
}

/// The shipped Tiger file is the crate's Tiger: the same transitions, readings, expected
/// rewards, start and discount, action by action.
#[test]
fn the_shipped_tiger_file_is_the_crates_tiger() {
    let f = tiger_file();
    let t = Tiger::default();
    assert_eq!(f.sizes(), (2, 3, 2));
    assert_eq!(f.discount, t.discount());
    assert_eq!(f.actions, ["listen", "open-left", "open-right"]);
    let (mut tr, mut ob, mut init) = (Vec::new(), Vec::new(), Vec::new());
    t.initial_distribution(&mut init);
    for (s, p) in &init {
        assert_eq!(f.start[*s as usize], *p);
    }
    for a in 0..3 {
        for s in 0..2u8 {
            assert_eq!(f.expected_reward(a, s as usize), t.expected_reward(&s, a));
            t.transitions(&s, a, &mut tr);
            for s2 in 0..2u8 {
                let p: f64 = tr.iter().filter(|x| x.0 == s2).map(|x| x.1).sum();
                assert!((f.transition(a, s as usize, s2 as usize) - p).abs() < 1e-15);
            }
            t.observations(a, &s, &mut ob);
            for o in 0..2u8 {
                let p: f64 = ob.iter().filter(|x| x.0 == o).map(|x| x.1).sum();
                assert!((f.observation(a, s as usize, o as usize) - p).abs() < 1e-15);
            }
        }
    }
}

/// Write a model, read it back, write that again: the same text and the same tables. The
/// toy (2 objects, 3 cells) and RS(4,4), and the first write keeps every expected reward.
#[test]
fn a_round_trip_is_exact() {
    let g = GenParams {
        objects: 2,
        locations: 3,
        ..GenParams::default()
    };
    let toy = LineSense::generate(&g, &mut stream(3, Purpose::Instance, &[0])).unwrap();
    let rs = RockSample::new(4, 4, false, 1).unwrap();
    let texts = [
        write(&JointModel::new(Arc::new(toy))).unwrap(),
        write(&JointModel::new(Arc::new(rs))).unwrap(),
    ];
    for text in texts {
        let once = parse(&text, "first").unwrap();
        let again = write(&JointModel::new(Arc::new(
            FileModel::new(once.clone()).unwrap(),
        )))
        .unwrap();
        let twice = parse(&again, "second").unwrap();
        assert_eq!(once, twice);
        // And the file's model starts as the model did: the same expected first reward.
        let first = |text: &str| {
            let m = JointModel::new(Arc::new(FileModel::new(parse(text, "t").unwrap()).unwrap()));
            let mut init = Vec::new();
            m.initial_distribution(&mut init);
            (0..m.num_actions())
                .map(|a| {
                    init.iter()
                        .map(|(s, p)| p * m.expected_reward(s, a))
                        .sum::<f64>()
                })
                .collect::<Vec<f64>>()
        };
        assert_eq!(first(&text), first(&again));
    }
}

/// Every form of every entry, with wildcards, names and overwriting.
#[test]
fn every_entry_form_reads() {
    let text = "discount: 0.9\nvalues: cost\nstates: a b c\nactions: 2\nobservations: x y\n\
                start include: a c\n\
                T: * uniform\nT: 0 identity\nT: 1 : b\n0 0 1\nT: 1 : c : a 1\nT: 1 : c : b 0\nT: 1 : c : c 0\n\
                O: * : * : x 0.5\nO: * : * : y 0.5\nO: 0 : a 1 0\nO: 1\n1 0\n0 1\n0.25 0.75\n\
                R: * : * : * : * 1\nR: 0 : a : b\n2 3\nR: 1 : c\n1 1\n1 1\n5 7\n";
    let f = parse(text, "t").map_err(|e| e.to_string()).unwrap();
    assert_eq!(f.start, [0.5, 0.0, 0.5]);
    assert_eq!(f.transition(0, 1, 1), 1.0);
    assert_eq!(f.transition(1, 0, 2), 1.0 / 3.0);
    assert_eq!(f.transition(1, 1, 2), 1.0);
    assert_eq!(f.transition(1, 2, 0), 1.0);
    assert_eq!(f.observation(0, 0, 0), 1.0);
    assert_eq!(f.observation(0, 1, 1), 0.5);
    assert_eq!(f.observation(1, 2, 1), 0.75);
    // Costs are negated; a reward that varies with s' or o enters as its expectation. Action
    // 0 from a: T is identity, so s' = a, where O reads x surely, and R(0, a, a, x) = 1.
    assert_eq!(f.expected_reward(0, 0), -1.0);
    // Action 1 from c: s' = a surely, O(x | a) = 1, and R(1, c, a, x) = 1.
    assert_eq!(f.expected_reward(1, 2), -1.0);
    // Action 0 from b: s' = b, O reads x or y at 0.5, R(0, b, b, .) = 1.
    assert_eq!(f.expected_reward(0, 1), -1.0);
    // Action 1 from b: s' = c surely, O(. | c) = (0.25, 0.75), and R(1, b, c, .) = 1.
    assert_eq!(f.expected_reward(1, 1), -1.0);
    let varying = text.replace("R: 1 : c\n1 1\n1 1\n5 7\n", "R: 1 : b\n1 1\n1 1\n5 7\n");
    let g = parse(&varying, "t").map_err(|e| e.to_string()).unwrap();
    assert_eq!(g.expected_reward(1, 1), -(0.25 * 5.0 + 0.75 * 7.0));
    let row = text.replace("R: 0 : a : b\n2 3\n", "R: 0 : b : b\n2 3\n");
    let g = parse(&row, "t").map_err(|e| e.to_string()).unwrap();
    assert_eq!(g.expected_reward(0, 1), -(0.5 * 2.0 + 0.5 * 3.0));
    // A single start state by name, or by number.
    let one = text.replace("start include: a c", "start: b");
    assert_eq!(parse(&one, "t").unwrap().start, [0.0, 1.0, 0.0]);
    let one = text.replace("start include: a c", "start: 2");
    assert_eq!(parse(&one, "t").unwrap().start, [0.0, 0.0, 1.0]);
    let rest = text.replace("start include: a c", "start exclude: a");
    assert_eq!(parse(&rest, "t").unwrap().start, [0.0, 0.5, 0.5]);
}

/// Bad files get one line naming the place and what was wanted.
#[test]
fn bad_files_name_the_place() {
    let good = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/tiger.pomdp"))
        .unwrap();
    for (bad, needles) in [
        (
            good.replace("T: listen identity", "T: listen : tiger-left 0.5 0.4"),
            &["T: listen : tiger-left", "sums to 0.9"][..],
        ),
        (
            good.replace("open-left uniform\nT:", "open-left uniform\nT: listen :"),
            &["expected"],
        ),
        (
            good.replace("R: listen : * : * : * -1", "R: listen : * : * : * nan"),
            &["tiger.pomdp:24:23", "expected a reward", "'nan'"],
        ),
        (
            good.replace("R: listen : * : * : * -1", "R: listen : * : * : * inf"),
            &["'inf'"],
        ),
        (
            good.replace("T: open-left uniform", "T: open-middle uniform"),
            &["expected an action", "'open-middle'"],
        ),
        (
            good.replace("states: tiger-left tiger-right", "states: 99999999999"),
            &["states = 99999999999", "allowed 1..=65536"],
        ),
        (
            good.replace("discount: 0.95", "discount: 1.5"),
            &["discount = 1.5", "[0, 1]"],
        ),
        (good.replace("discount: 0.95", ""), &["no 'discount:'"]),
        (
            good[..good.find("0.15 0.85").unwrap()].to_string(),
            &["the end of the file"],
        ),
    ] {
        let e = parse(&bad, "tiger.pomdp").unwrap_err().to_string();
        assert!(!e.contains('\n'), "{e}");
        for n in needles {
            assert!(e.contains(n), "{e:?} lacks {n:?}");
        }
    }
}

/// The file as a domain: its joint model's values are the tables'.
#[test]
fn the_file_model_is_its_tables() {
    let f = tiger_file();
    let m = JointModel::new(Arc::new(FileModel::new(f.clone()).unwrap()));
    let mut init = Vec::new();
    m.initial_distribution(&mut init);
    assert_eq!(init.len(), 2);
    for (s, _) in &init {
        let v = s.values()[0] as usize;
        for a in 0..3 {
            assert_eq!(m.expected_reward(s, a), f.expected_reward(a, v));
        }
    }
    assert_eq!(m.reward_bounds(), (-100.0, 10.0));
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    fn tiger_text() -> String {
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/tiger.pomdp")).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        /// Truncations, and tokens swapped for wildcards, huge counts, non-finite numbers and
        /// stray separators: the reader returns a model or a one-line error, and never panics.
        #[test]
        fn mangled_files_give_one_line_errors(
            cut in 0usize..2000,
            swaps in proptest::collection::vec((0usize..200, 0usize..12), 0..4),
        ) {
            const BAD: [&str; 12] = [
                "*", "nan", "inf", "1e999", "99999999999", ":", "-1", "uniform", "identity",
                "0.5", "T:", "states: 70000",
            ];
            let text = tiger_text();
            let mut words: Vec<String> = text.split(' ').map(str::to_string).collect();
            for (at, bad) in swaps {
                let n = words.len();
                words[at % n] = BAD[bad].to_string();
            }
            let mut text = words.join(" ");
            text.truncate(cut.min(text.len()));
            while !text.is_char_boundary(text.len()) {
                text.pop();
            }
            if let Err(e) = parse(&text, "fuzz.pomdp") {
                let e = e.to_string();
                prop_assert!(!e.contains('\n') && e.starts_with("invalid fuzz.pomdp"), "{}", e);
            }
        }
    }
}
