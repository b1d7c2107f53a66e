//! # DESPOT, AR-DESPOT and OO-DESPOT
//!
//! DESPOT (Somani, Ye, Hsu, Lee 2013; Ye, Somani, Hsu, Lee 2017, Algorithms 1-6) searches a
//! sparse belief tree over `K` sampled *scenarios*. A scenario is a start state drawn from the
//! belief and a random-number stream; its path through the tree is fixed by the actions taken,
//! since the step at depth `d` always draws from the scenario's stream at `d`. The streams
//! here are the crate's keyed generators ([`crate::rng::stream`], keyed by the search's key,
//! the scenario and the depth), so a tree is a pure function of the seed and the run is
//! bit-identical whatever the thread count.
//!
//! Each *trial* walks down from the root: the action whose upper bound is largest, then the
//! observation branch of largest weighted excess uncertainty
//! `WEU(b) = (U(b) - L(b)) - xi |Phi_b| / K (U(root) - L(root))`, expanding a leaf on the way
//! (every action, the node's scenarios stepped and split by observation), until the depth `D`
//! or no excess uncertainty is left; then the bounds are backed up to the root. The bounds of
//! a new node are hooks of the domain ([`crate::model::SearchHints::despot_lower_bound`],
//! [`crate::model::SearchHints::despot_upper_bound`]); where a domain has none, the
//! reference's trivial bound below ([`DespotLower::Trivial`]: the best worst-case action's
//! floor at every step left, no simulation), or with `--despot-lower rollout` (ours) the
//! rollout policy run on each scenario, and the uninformed
//! `R_max (1 - gamma^(D - d)) / (1 - gamma)` above. A table model (`.pomdp`) has the
//! reference's POMDPX defaults as hooks: the MDP's value above and the trivial bound below.
//!
//! With `lambda > 0` each policy node costs `lambda` (the regularised utility of AR-DESPOT),
//! and a node whose gain cannot pay for its subtree is pruned to its default policy (the
//! reference's `ExploitBlockers`/`FindBlocker`). With `lambda = 0` this is plain DESPOT.
//!
//! The search follows the reference implementation (AdaCompNUS/despot, `src/solver/despot.cpp`)
//! rule by rule: the trial loop and its stops, the gap closed at depth `D - 1`, the backups
//! that only ever tighten, the action of the largest lower bound (or the default move), and
//! the time rule `used (trials + 1) / trials < budget`. Where it differs, it says so:
//! - a node offers the legal actions (the reference expands every action; `--tree pure` here
//!   does too);
//! - the default policy rolls out each scenario on its own (the reference's `DefaultPolicy`
//!   takes one action for all the scenarios of a node);
//! - the uninformed upper bound counts only the `D - d` steps left (the reference's is
//!   `R_max / (1 - gamma)`, which is looser).
//!
//! The belief between real steps is the planner's. DESPOT keeps a weighted particle filter by
//! the observation likelihood ([`super::weighted`]) as the reference's `ParticleBelief` does:
//! - it starts from the prior's whole support at the prior weights where the support is at
//!   most 2^16 states (the reference's Rock Sample and Tiger enumerate theirs), copied until
//!   there are at least 2,500 particles ([`super::weighted::Weighted::prior`]);
//! - it resamples, systematically and back to that count, only when the effective sample
//!   size falls below half the particles;
//! - the `K` scenarios are `K` systematic draws by weight, shuffled (`ParticleBelief::Sample`).
//!
//! OO-DESPOT (ours) keeps the exact factored belief of OO-POMCP, updated by Eq. (1), from
//! which the `K` scenarios are drawn object by object, independently.

mod tree;

use super::belief::Belief;
use super::search::SearchResult;
pub use super::DespotStep;
use super::{Budget, SearchParams};
use crate::error::{num, Error, Result};
use crate::model::SearchHints;
use crate::params::Checked;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use tree::Despot;

/// The lower bound of a new node where the domain has no
/// [`SearchHints::despot_lower_bound`] of its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DespotLower {
    /// The reference's default (`TrivialParticleLowerBound`): the action `a*` of the highest
    /// [`SearchHints::reward_floor`], played throughout, bounded by that floor at every step
    /// left (`floor (1 - gamma^(D - d)) / (1 - gamma)`; the reference's `floor / (1 - gamma)`
    /// counts steps past `D` too). A model without floors gives its least reward and the
    /// node's first legal action. No simulation: O(1) a node.
    Trivial,
    /// Ours, the default of records made before the trivial bound: the rollout policy at the
    /// run's knowledge level, run on each of the node's scenarios to depth `D` (each scenario
    /// its own action sequence), and the first scenario's first action as the default move.
    Rollout,
}

impl DespotLower {
    /// What a record without the field ran: the rollout bound.
    fn legacy() -> Self {
        DespotLower::Rollout
    }
    fn is_legacy(&self) -> bool {
        *self == DespotLower::Rollout
    }
}

/// DESPOT's own parameters (the depth is the search's, [`SearchParams::depth_limit`]).
/// ```
/// use rademacher::planner::despot::{DespotLower, DespotParams};
///
/// let p = DespotParams::default(); // the reference's defaults
/// assert_eq!((p.scenarios, p.xi, p.lambda), (500, 0.95, 0.0));
/// assert_eq!(p.lower, DespotLower::Trivial);
/// assert!(DespotParams { scenarios: 0, ..p }.check().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DespotParams {
    /// Scenarios `K`, at least 1 (the reference's 500).
    pub scenarios: usize,
    /// The target gap ratio `xi`, in `(0, 1]` (the reference's 0.95).
    pub xi: f64,
    /// The regularisation `lambda >= 0` per policy node: 0 is DESPOT, above 0 AR-DESPOT (the
    /// reference's `pruning_constant`, 0 by default).
    pub lambda: f64,
    /// The lower bound where the domain has none of its own. A record without the field ran
    /// [`DespotLower::Rollout`], so that one is not written: every record made before the
    /// field stays byte for byte what the code writes.
    #[serde(
        default = "DespotLower::legacy",
        skip_serializing_if = "DespotLower::is_legacy"
    )]
    pub lower: DespotLower,
}

impl Default for DespotParams {
    fn default() -> Self {
        Self {
            scenarios: 500,
            xi: 0.95,
            lambda: 0.0,
            lower: DespotLower::Trivial,
        }
    }
}

impl DespotParams {
    /// Check the ranges: one line naming the value and what is allowed.
    pub fn check(&self) -> Result<()> {
        if self.scenarios == 0 {
            return Err(Error::range("scenarios", 0, "at least 1"));
        }
        if self.scenarios > u32::MAX as usize {
            return Err(Error::range(
                "scenarios",
                self.scenarios,
                format!("at most {}", u32::MAX),
            ));
        }
        if !(self.xi > 0.0 && self.xi <= 1.0) {
            return Err(Error::range("xi", num(self.xi), "in (0, 1]"));
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(Error::range(
                "lambda",
                num(self.lambda),
                "a finite number >= 0",
            ));
        }
        Ok(())
    }
}

/// Check that `m` gives DESPOT an upper bound: its own hook at a start state, or a reward
/// range for the uninformed one (one line naming the missing hook).
pub fn check_model<M: SearchHints>(m: &M) -> Result<()> {
    let s = m.initial_state(&mut crate::rng::stream(
        0,
        crate::rng::Purpose::Planner,
        &[0],
    ));
    if m.despot_upper_bound(&s).is_none() && m.reward_range().is_none() {
        return Err(Error::invalid(
            "planner",
            "DESPOT needs an upper bound: this model has neither SearchHints::despot_upper_bound \
             nor SearchHints::reward_range",
        ));
    }
    Ok(())
}

/// Build a DESPOT from `K` scenarios drawn from `belief`, run trials until the budget is
/// spent (`Budget::Sims(n)`: `n` trials) or the root's gap closes, and return the action of
/// the largest lower bound. `knowledge` is the real history's summary, which the default
/// policy's preferred actions read.
pub fn search<M, B, R>(
    m: &M,
    belief: &B,
    params: &Checked<SearchParams>,
    dp: &DespotParams,
    knowledge: &M::Summary,
    rng: &mut R,
) -> SearchResult
where
    M: SearchHints,
    B: Belief<M>,
    R: Rng + ?Sized,
{
    // On the cpu clock only trials and backups count, as the reference's (a wall clock does
    // not pause).
    let mut clock = super::clock::Stopwatch::start(params.clock);
    clock.pause();
    let key: u64 = rng.random();
    let scenarios: Vec<(u32, M::State)> = (0u32..)
        .zip(belief.scenarios(m, dp.scenarios, rng))
        .collect();
    let mut tree = Despot::new(m, params, dp, key, knowledge.clone(), scenarios);
    // Under a time budget the tree grows with the clock; it stops at the particle count that
    // keeps every worker's tree within half the memory limit (crate::limits).
    let ceiling = {
        let l = crate::limits::Limits::current();
        let per = (std::mem::size_of::<M::State>() + 8) as f64;
        (l.memory_bytes / 2.0 / per / rayon::current_num_threads().max(1) as f64) as u64
    };
    let mut trials = 0u64;
    loop {
        let done = match params.budget {
            Budget::Sims(n) => trials >= n,
            // The reference's rule: stop when one more trial of the mean length would not fit.
            Budget::Time(d) => {
                let used = clock.elapsed().as_secs_f64();
                trials > 0 && used * (trials as f64 + 1.0) / trials as f64 >= d.as_secs_f64()
            }
        };
        if done || tree.root_gap() <= 1e-6 || tree.particles() >= ceiling {
            break;
        }
        clock.resume();
        let leaf = tree.trial();
        tree.backup(leaf);
        clock.pause();
        trials += 1;
    }
    let action = tree.optimal_action();
    let (lower, upper) = tree.root_bounds();
    let (expansions, expanded_particles, longest_trial) = tree.effort();
    SearchResult {
        action,
        sims: trials,
        root: tree.root_actions(),
        despot: Some(DespotStep {
            trials,
            root_gap: upper - lower,
            nodes: tree.nodes(),
            root_lower: lower,
            root_upper: upper,
            expansions,
            expanded_particles,
            longest_trial,
        }),
    }
}

#[cfg(test)]
mod tests;
