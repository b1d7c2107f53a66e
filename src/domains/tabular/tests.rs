use super::*;

/// Two objects of 2 and 3 values, 2 actions, 2 and 1 readings.
fn small() -> TabularSpec {
    TabularSpec {
        discount: 0.9,
        shared_reward: vec![-1.0, 0.0],
        prior: vec![vec![0.5, 0.5], vec![0.2, 0.3, 0.5]],
        transition: vec![
            vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]; 2],
            vec![
                vec![
                    vec![0.0, 1.0, 0.0],
                    vec![0.0, 0.0, 1.0],
                    vec![1.0, 0.0, 0.0]
                ];
                2
            ],
        ],
        observation: vec![
            vec![
                vec![vec![0.8, 0.2], vec![0.3, 0.7]],
                vec![vec![1.0, 0.0]; 2],
            ],
            vec![vec![vec![1.0]; 3]; 2],
        ],
        reward: vec![vec![vec![0.0, 2.0], vec![1.0, -3.0]], vec![vec![0.0; 3]; 2]],
        actions: None,
    }
}

fn err(s: &TabularSpec) -> String {
    Tabular::new(s.clone()).unwrap_err().to_string()
}

#[test]
fn a_row_that_does_not_sum_to_one_is_named_with_its_sum() {
    let mut s = small();
    s.transition[1][0][2] = vec![0.5, 0.4, 0.0];
    let e = err(&s);
    assert!(
        e.contains("transition[1][0, 2, :]") && e.contains("0.9"),
        "{e}"
    );
    let mut s = small();
    s.observation[0][1][1] = vec![0.7, 0.7];
    let e = err(&s);
    assert!(
        e.contains("observation[0][1, 1, :]") && e.contains("1.4"),
        "{e}"
    );
    let mut s = small();
    s.prior[1] = vec![0.2, 0.2, 0.2];
    assert!(err(&s).contains("prior[1][:]"), "{}", err(&s));
}

#[test]
fn bad_entries_and_shapes_are_refused_in_one_line() {
    let mut s = small();
    s.transition[0][1][0] = vec![1.5, -0.5];
    let e = err(&s);
    assert!(
        e.contains("transition[0][1, 0, 0]") && e.contains("[0, 1]"),
        "{e}"
    );
    let mut s = small();
    s.reward[0][1][1] = f64::NAN;
    assert!(err(&s).contains("reward[0][1, 1]"), "{}", err(&s));
    let mut s = small();
    s.shared_reward[0] = f64::INFINITY;
    assert!(err(&s).contains("shared_reward[0]"), "{}", err(&s));
    let mut s = small();
    s.reward[1].pop();
    let e = err(&s);
    assert!(
        e.contains("reward[1]") && e.contains("1 entries") && e.contains("2 expected"),
        "{e}"
    );
    let mut s = small();
    s.observation[0][1][0] = vec![1.0];
    assert!(err(&s).contains("observation[0][1, 0, :]"), "{}", err(&s));
    let mut s = small();
    s.discount = 1.5;
    assert!(err(&s).contains("discount"), "{}", err(&s));
    // Discount 1 is a finite-horizon problem's, and legitimate.
    s.discount = 1.0;
    assert!(Tabular::new(s.clone()).is_ok());
    let mut s = small();
    s.prior.clear();
    assert!(err(&s).contains("prior"), "{}", err(&s));
    for e in [err(&s), err(&small_with_names(1))] {
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

fn small_with_names(k: usize) -> TabularSpec {
    let mut s = small();
    s.actions = Some((0..k).map(|a| format!("act{a}")).collect());
    s
}

#[test]
fn readings_place_merge_and_split_by_object() {
    let t = Tabular::new(small()).unwrap();
    // Action 0: object 0 reads one of 2, object 1 always reading 0.
    let both = t.observation_space(0, &[0, 1]);
    assert_eq!(both.len(), 2);
    assert_eq!(t.observation_count(0, &[0, 1]), 2);
    let zero = t.observation_space(0, &[0]);
    let one = t.observation_space(0, &[1]);
    assert_eq!(one.len(), 1);
    for (&o0, &o) in zero.iter().zip(&both) {
        assert_eq!(t.merge(o0, one[0]), o);
        assert_eq!(t.group_reading(0, &[0], &o), Some(o0));
        assert_eq!(t.group_reading(0, &[1], &o), Some(one[0]));
    }
    // Action 1: object 0's reading is always 0, so one reading.
    assert_eq!(t.observation_space(1, &[0, 1]).len(), 1);
    // The joint list sums to 1 and its likelihoods are the objects' products.
    let mut out = Vec::new();
    t.observations(&(), 0, &[0, 1], &[1, 2], &mut out);
    assert!((out.iter().map(|x| x.1).sum::<f64>() - 1.0).abs() < 1e-12);
    for &(o, p) in &out {
        let l = t.object_likelihood(&(), 0, &o, 0, 1) * t.object_likelihood(&(), 0, &o, 1, 2);
        assert!((l - p).abs() < 1e-12);
    }
    assert_eq!(t.action_name(1), "a1");
    assert_eq!(
        Tabular::new(small_with_names(2)).unwrap().action_name(1),
        "act1"
    );
}

#[test]
fn reward_bounds_are_the_tightest_sum_range() {
    let t = Tabular::new(small()).unwrap();
    // a0: -1/f + {0, 2}; a1: 0 + {1, -3}; object 1 earns 0.
    assert_eq!(t.reward_bounds(&[0, 1], 1), (-3.0, 1.0));
    assert_eq!(t.reward_bounds(&[0], 2), (-3.0, 1.5));
    assert_eq!(t.reward_bounds(&[1], 2), (-0.5, 0.0));
    // Every row of small() is a permutation; one branching row makes it stochastic.
    assert!(t.deterministic());
    let mut s = small();
    s.transition[0][1][0] = vec![0.5, 0.5];
    assert!(!Tabular::new(s).unwrap().deterministic());
}
