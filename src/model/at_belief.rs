//! # A model restarted at a belief, and the exact Bayes filter
//!
//! [`AtBelief`] is any explicit model whose initial belief is replaced by a given distribution
//! over states. Everything that works from "the prior" (the exact `Q*`, training sets, the
//! same-sample `R_hat`, the class envelope and the joint-class bounds) then works from a belief
//! reached after real steps, unchanged. [`bayes_update`] computes that belief exactly:
//! `b'(s') ∝ O(o | s', a) sum_s T(s' | s, a) b(s)`.

use super::forward::forward;
use super::{ActionId, Explicit, Generative, Pomdp};
use crate::error::{Error, Result};
use rand::{Rng, RngExt};
use std::collections::BTreeMap;

/// The exact posterior after `(a, o)`; an error when `o` has probability 0 under `belief`.
pub fn bayes_update<M: Explicit>(
    m: &M,
    belief: &[(M::State, f64)],
    a: ActionId,
    o: &M::Obs,
) -> Result<Vec<(M::State, f64)>> {
    let (mut trans, mut obs) = (Vec::new(), Vec::new());
    let mut post: BTreeMap<M::State, f64> = BTreeMap::new();
    for (s, p) in belief {
        m.transitions(s, a, &mut trans);
        for (s2, pt) in &trans {
            m.observations(a, s2, &mut obs);
            if let Some(&(_, po)) = obs.iter().find(|(z, _)| z == o) {
                *post.entry(s2.clone()).or_insert(0.0) += p * pt * po;
            }
        }
    }
    let z: f64 = post.values().sum();
    if z.is_nan() || z <= 0.0 {
        return Err(Error::invalid(
            "observation",
            format!(
                "{o:?} after {} has probability 0 under the belief",
                m.action_name(a)
            ),
        ));
    }
    Ok(post
        .into_iter()
        .filter(|(_, p)| *p > 0.0)
        .map(|(s, p)| (s, p / z))
        .collect())
}

/// `m` with its initial belief replaced by `belief` (states with positive weights summing to 1).
#[derive(Debug, Clone)]
pub struct AtBelief<'m, M: Pomdp> {
    model: &'m M,
    belief: Vec<(M::State, f64)>,
    cumulative: Vec<f64>,
}

impl<'m, M: Pomdp> AtBelief<'m, M> {
    /// Restart `model` at `belief`; an error unless the weights are positive and sum to 1.
    pub fn new(model: &'m M, belief: Vec<(M::State, f64)>) -> Result<Self> {
        if let Some((_, p)) = belief.iter().find(|(_, p)| !(p.is_finite() && *p > 0.0)) {
            return Err(Error::range("belief weight", p, "a finite number > 0"));
        }
        let total: f64 = belief.iter().map(|(_, p)| p).sum();
        if (total - 1.0).abs() > 1e-9 {
            return Err(Error::range("belief total", total, "1 (within 1e-9)"));
        }
        let cumulative = belief
            .iter()
            .scan(0.0, |acc, (_, p)| {
                *acc += p;
                Some(*acc)
            })
            .collect();
        Ok(Self {
            model,
            belief,
            cumulative,
        })
    }

    /// The belief.
    pub fn belief(&self) -> &[(M::State, f64)] {
        &self.belief
    }
}

impl<M: Pomdp> Pomdp for AtBelief<'_, M> {
    type State = M::State;
    type Obs = M::Obs;
    forward!(model: num_actions, discount, action_name);
}

impl<M: Explicit> Explicit for AtBelief<'_, M> {
    forward!(model: expected_reward, transitions, observations, observation_space);
    forward!(model: observation_count, reward_bounds, reward_noise);
    forward!(model: deterministic_transitions, abstract_state);
    fn initial_distribution(&self, out: &mut Vec<(M::State, f64)>) {
        out.clear();
        out.extend(self.belief.iter().cloned());
    }
}

impl<M: Generative> Generative for AtBelief<'_, M> {
    /// A state drawn from the belief (one uniform per draw, by inverse CDF).
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> M::State {
        let u = rng.random::<f64>() * self.cumulative[self.cumulative.len() - 1];
        let i = self.cumulative.partition_point(|&c| c <= u);
        self.belief[i.min(self.belief.len() - 1)].0.clone()
    }
    forward!(model: step, is_terminal, legal_actions);
}
