//! # The fully observable relaxation of a table model
//!
//! A model whose states can be listed has an MDP beside it: the same transitions and rewards,
//! the state seen. Its optimal value `V*_MDP(s)` is at least the value from `s` of any policy
//! of the POMDP, which sees less, so it is an upper bound (DESPOT's `MDPUpperBound`, the
//! reference's default for POMDPX models, and QMDP's value). [`upper_values`] computes it by
//! value iteration from above: started at `R_max / (1 - gamma)`, every iterate of the monotone
//! Bellman operator stays at least `V*`, so stopping early still gives a valid upper bound.
//!
//! ## References
//! - Littman, Cassandra, Kaelbling (1995), "Learning policies for partially observable
//!   environments: scaling up" (QMDP).
//! - Ye, Somani, Hsu, Lee (2017), "DESPOT: online POMDP planning with regularization", JAIR,
//!   and AdaCompNUS/despot `src/core/builtin_upper_bounds.cpp` (`MDPUpperBound`).

use super::object::Value;
use super::ActionId;

/// Sweeps at most; each shrinks the distance to `V*` by `gamma`.
const MAX_SWEEPS: usize = 100_000;

/// `V*_MDP(s)` from above for the MDP of `states` states and `actions` actions, with
/// `next(a, s)` the sparse row `(s', p)` and `reward(a, s)` the expected reward, at discount
/// `gamma < 1`. It stops when a sweep changes no value by more than `tol` or after
/// [`MAX_SWEEPS`]; each value is then at least the true one. `None` for `gamma >= 1`, where the
/// relaxation has no finite value to start from.
pub fn upper_values<'a>(
    states: usize,
    actions: usize,
    next: impl Fn(ActionId, usize) -> &'a [(Value, f64)],
    reward: impl Fn(ActionId, usize) -> f64,
    gamma: f64,
    tol: f64,
) -> Option<Vec<f64>> {
    if !(0.0..1.0).contains(&gamma) || states == 0 || actions == 0 {
        return None;
    }
    let r_max = (0..actions)
        .flat_map(|a| (0..states).map(move |s| (a, s)))
        .map(|(a, s)| reward(a, s))
        .fold(f64::NEG_INFINITY, f64::max);
    let mut v = vec![r_max / (1.0 - gamma); states];
    let mut out = v.clone();
    for _ in 0..MAX_SWEEPS {
        let mut change: f64 = 0.0;
        for (s, o) in out.iter_mut().enumerate() {
            let best = (0..actions)
                .map(|a| {
                    let future: f64 = next(a, s).iter().map(|&(s2, p)| p * v[s2 as usize]).sum();
                    reward(a, s) + gamma * future
                })
                .fold(f64::NEG_INFINITY, f64::max);
            // From above the iterates only fall; the min keeps rounding from lifting one.
            *o = best.min(v[s]);
            change = change.max(v[s] - *o);
        }
        std::mem::swap(&mut v, &mut out);
        if change <= tol {
            break;
        }
    }
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two states: `stay` keeps the state and pays 1 in state 1, 0 in state 0; `jump` moves to
    /// state 1 and pays 0. `V*(1) = 1 / (1 - gamma)`, `V*(0) = gamma / (1 - gamma)`.
    #[test]
    fn value_iteration_from_above_reaches_the_optimum_and_stays_above_it() {
        let rows: Vec<Vec<(Value, f64)>> = vec![vec![(0, 1.0)], vec![(1, 1.0)], vec![(1, 1.0)]];
        let next = |a: ActionId, s: usize| -> &[(Value, f64)] {
            if a == 0 {
                &rows[s]
            } else {
                &rows[2]
            }
        };
        let reward = |a: ActionId, s: usize| if a == 0 && s == 1 { 1.0 } else { 0.0 };
        let g = 0.9;
        let v = upper_values(2, 2, next, reward, g, 1e-12).unwrap();
        assert!((v[1] - 1.0 / (1.0 - g)).abs() < 1e-9, "{v:?}");
        assert!((v[0] - g / (1.0 - g)).abs() < 1e-9, "{v:?}");
        // Stopped early, it is still above.
        let early = upper_values(2, 2, next, reward, g, 1.0).unwrap();
        assert!(
            early[0] >= v[0] - 1e-12 && early[1] >= v[1] - 1e-12,
            "{early:?}"
        );
        assert!(upper_values(2, 2, next, reward, 1.0, 1e-12).is_none());
    }
}
