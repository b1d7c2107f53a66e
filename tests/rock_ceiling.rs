//! Rock Sample's full-information ceiling against an exhaustive search of the real model.

use rademacher::domains::rock_ceiling::{full_information_ceiling, full_information_values};
use rademacher::domains::rock_sample::RockSample;
use rademacher::model::object::{JointModel, ObjState, ObjectDomain};
use rademacher::model::{Generative, Pomdp};
use rademacher::rng::{stream, Purpose};

/// The best discounted return over every legal action sequence of `h` steps from `s`,
/// stepping the derived joint model itself (Rock Sample is deterministic once the rocks are
/// known, so the best sequence is the best policy).
fn best<D: ObjectDomain>(m: &JointModel<D>, s: &<JointModel<D> as Pomdp>::State, h: usize) -> f64
where
    JointModel<D>: Generative,
{
    if h == 0 || m.is_terminal(s) {
        return 0.0;
    }
    let mut legal = Vec::new();
    m.legal_actions(s, &mut legal);
    let mut rng = stream(0, Purpose::Validation, &[]);
    (legal.iter())
        .map(|&a| {
            let st = m.step(s, a, &mut rng);
            st.reward + m.discount() * best(m, &st.next, h - 1)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn the_induction_equals_exhaustive_search_of_the_model() {
    for (size, rocks, h, joint) in [(3, 2, 7, false), (4, 3, 6, true), (3, 3, 6, false)] {
        let rs = RockSample::new(size, rocks, joint, 5).unwrap();
        let values = full_information_values(&rs, h).unwrap();
        let model = rs.clone().joint_model();
        let start = rs.initial_known();
        for (set, v) in values.iter().enumerate() {
            let q: Vec<_> = (0..rocks).map(|i| (set >> i & 1) as _).collect();
            let exact = best(&model, &ObjState::new(start, &q), h);
            assert!(
                (v - exact).abs() < 1e-9,
                "RS({size},{rocks}) h={h} rocks {set:b}: induction {v}, search {exact}"
            );
        }
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        assert_eq!(full_information_ceiling(&rs, h).unwrap(), mean);
    }
}

#[test]
fn the_ceiling_is_above_every_reference_point() {
    // Silver's POMCP at 16384 simulations (issue 9): RS(7,8) preferred 19.66, RS(11,11)
    // preferred 20.57. No POMDP policy beats the full-information value.
    for ((m, n), reference) in [((7, 8), 19.66), ((11, 11), 20.57)] {
        let c = full_information_ceiling(&RockSample::new(m, n, false, 0).unwrap(), 90).unwrap();
        assert!(c > reference, "RS({m},{n}) ceiling {c} <= {reference}");
        assert!(
            c < 10.0 * (n as f64 + 1.0),
            "RS({m},{n}) ceiling {c} above the reward sum"
        );
    }
}

#[test]
fn an_oversized_table_is_refused() {
    let rs = RockSample::new(64, 16, false, 0).unwrap();
    let e = full_information_ceiling(&rs, 10).unwrap_err().to_string();
    assert!(e.contains("cells x 2^rocks") && e.contains("1..="), "{e}");
}
