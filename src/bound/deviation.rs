//! # The exact uniform deviation
//!
//! For a model, its initial belief `b`, a root action `a`, a horizon `H` and a training set of
//! `n` samples, `sup_pi |Q_pi(b, a) - Q_hat_pi(b, a)|` over every tree is one signed backward
//! induction: weights `+1/n` at the samples' `(o_0, c')` and `-b(c) T(c'|c,a) O(o|c',a)` over
//! the true belief, computed for both signs at once, plus the root term `mean(r) - E[r]`.
//! [`DeviationOracle`] walks the belief's part once for many training sets; `validate` uses it
//! as the left side of Theorem 1.

use crate::error::{Error, Result};
use crate::model::{ActionId, Explicit};
use crate::policy_tree::overlay::Overlay;
use crate::rademacher::training::TrainingSet;

/// The exact uniform deviation of one model, root action and horizon, for many training sets:
/// the true belief's part of the signed objective is walked once ([`Overlay`]), and each
/// training set adds its samples.
#[derive(Debug)]
pub struct DeviationOracle<'m, M: Explicit> {
    overlay: Overlay<'m, M>,
    action: ActionId,
    true_reward: f64,
}

impl<'m, M: Explicit> DeviationOracle<'m, M> {
    /// The oracle for root action `a` from the model's initial distribution.
    pub fn new(m: &'m M, a: ActionId, horizon: usize, node_cap: u64) -> Result<Self> {
        let mut init = Vec::new();
        m.initial_distribution(&mut init);
        let true_reward: f64 = init.iter().map(|(c, p)| p * m.expected_reward(c, a)).sum();
        let mut fixed = Vec::new();
        if horizon > 0 {
            let (mut trans, mut obs) = (Vec::new(), Vec::new());
            for (c, pc) in &init {
                m.transitions(c, a, &mut trans);
                for (c2, pt) in &trans {
                    m.observations(a, c2, &mut obs);
                    for &(o, po) in &obs {
                        fixed.push((o, c2.clone(), -pc * pt * po));
                    }
                }
            }
        }
        // Draw 0 takes the weights as they are (Q_hat - Q), draw 1 negated (Q - Q_hat).
        let overlay = Overlay::new(m, horizon, &fixed, vec![1.0, -1.0], node_cap)?;
        Ok(Self {
            overlay,
            action: a,
            true_reward,
        })
    }

    /// `sup_pi |Q_pi(b, a) - Q_hat_pi(b, a)|` over every tree, where `ts` holds samples of the
    /// oracle's action from the initial distribution.
    pub fn deviation(&self, ts: &TrainingSet<M::State, M::Obs>) -> Result<f64> {
        let (up, down) = self.signed(ts)?;
        Ok(up.max(down))
    }

    /// `(sup_pi (Q_hat_pi - Q_pi), sup_pi (Q_pi - Q_hat_pi))`: both one-sided deviations.
    pub fn signed(&self, ts: &TrainingSet<M::State, M::Obs>) -> Result<(f64, f64)> {
        if ts.is_empty() {
            return Err(Error::range("n", 0, "a whole number >= 1 (samples)"));
        }
        if ts.action != self.action {
            return Err(Error::invalid(
                "training set",
                format!(
                    "samples of action {} given to the oracle of action {}",
                    ts.action, self.action
                ),
            ));
        }
        let n = ts.len() as f64;
        let mean_r = ts.samples.iter().map(|x| x.reward).sum::<f64>() / n;
        let c0 = mean_r - self.true_reward;
        let sparse: Vec<(M::Obs, M::State, f64)> = ts
            .samples
            .iter()
            .map(|x| (x.obs, x.next.clone(), 1.0 / n))
            .collect();
        let g = self.overlay.sup(&sparse, &[1.0, -1.0])?;
        let gamma = self.overlay.discount();
        Ok((c0 + gamma * g[0], -c0 + gamma * g[1]))
    }
}

/// `sup_pi |Q_pi(b, a) - Q_hat_pi(b, a)|` over every tree of `horizon`, where `b` is the
/// model's initial distribution and `ts` holds samples of `ts.action` from it. For many
/// training sets of one action, build a [`DeviationOracle`] once instead.
pub fn exact_deviation<M: Explicit>(
    m: &M,
    ts: &TrainingSet<M::State, M::Obs>,
    horizon: usize,
    node_cap: u64,
) -> Result<f64> {
    if ts.is_empty() {
        return Err(Error::range("n", 0, "a whole number >= 1 (samples)"));
    }
    DeviationOracle::new(m, ts.action, horizon, node_cap)?.deviation(ts)
}
