//! # Bounds against a planner's real error, at the prior and after real steps
//!
//! On any object-factored domain's joint model (the toy's in `figure planner-error`), POMCP (particles) and OO-POMCP (the factored belief) search
//! with `n` simulations and depth `H + 1` (the root action and `H` more) from a belief `b_t`
//! reached after `t` real steps, and each root estimate `Q_hat(b_t, a)` is compared with the
//! exact optimum `Q*(b_t, a)` at the same depth, `E_b[Rbar(s, a)] + gamma sup_pi sum b(c) T O
//! V_pi`: the induction of [`crate::policy_tree::induction`] with the belief's weights.
//!
//! - **The beliefs.** For `t > 0`, trajectory `j` draws a true state from the prior and takes
//!   `t` uniformly random actions in it (a fixed behaviour policy, so that both planners and
//!   every `n` face the same beliefs); its exact belief `b_t` is the Bayes filter
//!   ([`crate::model::at_belief::bayes_update`]) over all `L^n` object configurations. The
//!   beliefs after `t = 2` are the prefixes of those after `t = 5`.
//! - **The planners track their own beliefs.** Each planner searches at every one of the `t`
//!   steps, is told the trajectory's action and observation, and updates as in a real episode
//!   ([`crate::planner::agent::Agent`]): POMCP with 1000 particles at every `n` (not the
//!   reference's particles = simulations, so that `n` changes the search alone), from the tree
//!   child's particles refilled to 500 by rejection (`fill_to`); OO-POMCP by the per-object Bayes update. It then searches from
//!   that belief with the subtree it kept. The record gives how far each planner's per-object
//!   marginals are from the exact ones (total variation).
//! - **The bounds** are computed at each trajectory's own `b_t`
//!   ([`crate::model::at_belief::AtBelief`]): the joint-class forms of [`crate::bound::joint`] (valid
//!   for the class of the model's trees under their assumptions; `n` samples of `b_t`, the
//!   same-sample `R_hat`, computed up to `max_joint_n`) and the paper's forms, with `R_hat` on
//!   `min(n, max_joint_n)` samples. They bound the deviation of an `n`-sample mean over a
//!   fixed tree class. A planner's estimate is not such a mean (its samples follow its own
//!   adaptive choices), so comparing them is a check of scale, not a test of a theorem.

use crate::bound::joint::{class_envelope, joint_forms_at, JointForm};

/// POMCP's particles in the planner-error check, whatever the simulation budget.
const PARTICLES: usize = 1000;
use crate::bound::BoundTerms;
use crate::domains::spec::DomainSpec;
use crate::error::{Error, Result};
use crate::experiment::validate::{bound_forms_on, Variants};
use crate::io::Header;
use crate::model::at_belief::{bayes_update, AtBelief};
use crate::model::object::{JointModel, ObjState, ObjectDomain};
use crate::model::partition::Partition;
use crate::model::{ActionId, Explicit, Generative, ObjectFactored, ObjectHints, Pomdp};
use crate::params::{Checked, ParamGuard};
use crate::planner::agent::Agent;
use crate::planner::belief::Belief;
use crate::planner::fv::{FvBackup, FvParams};
use crate::planner::search::Tree;
use crate::planner::{Budget, PlannerKind, SearchParams, WithBelief};
use crate::policy_tree::{Induction, RootEntry};
use crate::rng::{stream, Purpose, Rng64};
use crate::stats::quantile;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

mod run;
mod trial;

pub use run::*;
pub(crate) use trial::*;

/// Schema version of planner-error records.
pub const SCHEMA_VERSION: u32 = 4;

/// Default largest `n` at which the joint-class forms are computed (the same-sample `R_hat`
/// costs about `n` times the work of one induction).
pub const DEFAULT_MAX_JOINT_N: usize = 1000;

/// `Q*(b, a)` for every action at depth `horizon` after the root action.
pub fn q_star<M: Explicit>(m: &M, horizon: usize) -> Result<Vec<f64>> {
    let mut init = Vec::new();
    m.initial_distribution(&mut init);
    let (mut trans, mut obs) = (Vec::new(), Vec::new());
    (0..m.num_actions())
        .map(|a| {
            let r: f64 = init.iter().map(|(s, p)| p * m.expected_reward(s, a)).sum();
            if horizon == 0 {
                return Ok(r);
            }
            let mut entries = Vec::new();
            for (s, p) in &init {
                m.transitions(s, a, &mut trans);
                for (s2, pt) in &trans {
                    m.observations(a, s2, &mut obs);
                    for &(o, po) in &obs {
                        entries.push(RootEntry {
                            obs: o,
                            state: s2.clone(),
                            source: 0,
                            weight: p * pt * po,
                        });
                    }
                }
            }
            let g = Induction::new(m, horizon, 1, 1, vec![1.0], u64::MAX)?.sup(&entries)?;
            Ok(r + m.discount() * g[0])
        })
        .collect()
}

/// Parameters of a planner-error run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerErrorParams {
    /// The planners.
    pub planners: Vec<PlannerKind>,
    /// Simulation counts `n`.
    pub ns: Vec<usize>,
    /// Trials per planner, `n` and number of steps (and trajectories per `t > 0`).
    pub trials: usize,
    /// Depth `H` after the root action.
    pub horizon: usize,
    /// UCB constant.
    pub ucb: f64,
    /// Failure probability of the bounds.
    pub delta: f64,
    /// Sign draws for the bounds' `R_hat`.
    pub sigma_draws: usize,
    /// Real steps `t` before the check (0 is the prior).
    pub steps: Vec<usize>,
    /// Largest `n` at which the joint-class forms are computed.
    pub max_joint_n: usize,
    /// FV-POMCP's factor counts `|C|`: one FV-POMCP line per count, over the canonical
    /// partition into `|C|` factors (each its own reward, unit weights, a fresh tree every
    /// step). Empty: no FV-POMCP.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fv_factors: Vec<usize>,
}

impl ParamGuard for PlannerErrorParams {
    fn check_ref(&self) -> Result<()> {
        if self.planners.is_empty() && self.fv_factors.is_empty() {
            return Err(Error::invalid(
                "planners",
                "give at least one planner or FV-POMCP factor count",
            ));
        }
        if self.ns.is_empty() || self.ns.contains(&0) {
            return Err(Error::range("n", 0, "whole numbers >= 1 (simulations)"));
        }
        if self.trials == 0 {
            return Err(Error::range("trials", 0, "at least 1"));
        }
        if self.horizon > 4 {
            return Err(Error::range("horizon", self.horizon, "0..=4"));
        }
        crate::bound::check_delta(self.delta)?;
        if self.sigma_draws < 2 {
            return Err(Error::range("sigma_draws", self.sigma_draws, "at least 2"));
        }
        if self.steps.is_empty() {
            return Err(Error::invalid("steps", "give at least one step count"));
        }
        if let Some(&t) = self.steps.iter().find(|&&t| t > 20) {
            return Err(Error::range("steps", t, "0..=20"));
        }
        if self.max_joint_n == 0 {
            return Err(Error::range("max_joint_n", 0, "at least 1"));
        }
        if self.planners.contains(&PlannerKind::FvPomcp) {
            return Err(Error::invalid(
                "planners",
                "list FV-POMCP by its factor counts (fv_factors), not among the planners",
            ));
        }
        if self.fv_factors.contains(&0) {
            return Err(Error::range("fv_factors", 0, "1..=the number of objects"));
        }
        // One line per factor count: a count given twice would be two identical lines.
        for (i, c) in self.fv_factors.iter().enumerate() {
            if self.fv_factors[..i].contains(c) {
                return Err(Error::invalid(
                    "fv_factors",
                    format!("|C| = {c} is given twice: allowed each at most once"),
                ));
            }
        }
        for (i, p) in self.planners.iter().enumerate() {
            if self.planners[..i].contains(p) {
                return Err(Error::invalid(
                    "planners",
                    format!("{} is given twice: allowed each at most once", p.name()),
                ));
            }
        }
        Ok(())
    }
}

/// One belief the planners are checked at, with its exact values and bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeliefPoint {
    /// Real steps taken to reach it.
    pub steps: usize,
    /// The trajectory (0 at the prior).
    pub trajectory: usize,
    /// The real actions and observations (each observation as the domain serialises it).
    pub history: Vec<(ActionId, serde_json::Value)>,
    /// States with positive probability.
    pub support: usize,
    /// `Q*(b, a)` per action.
    pub q_star: Vec<f64>,
    /// Per `n` (in `ns` order): the paper's forms, `R_hat` on `min(n, max_joint_n)` samples.
    pub paper: Vec<Variants>,
    /// Per `n`: the joint-class forms (max over actions), when `n <= max_joint_n`.
    pub joint: Vec<Option<Vec<(JointForm, BoundTerms)>>>,
    /// Per `n` (where the joint forms are), per action: the empirical optimum
    /// `max_pi Q_hat_pi(b, a)` on the joint forms' own samples.
    #[serde(default)]
    pub empirical: Vec<Option<Vec<f64>>>,
}

/// A joint-class form against the trials' errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointCheck {
    /// The form.
    pub form: JointForm,
    /// Its mean over the trials' beliefs.
    pub bound_mean: f64,
    /// Trials whose `max_a` error is above their own belief's bound.
    pub exceedances: usize,
    /// Trials whose chosen action's error is above it.
    pub chosen_exceedances: usize,
}

/// One number of steps, planner and `n`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerErrorRow {
    /// Real steps before the check.
    pub steps: usize,
    /// The planner.
    pub planner: PlannerKind,
    /// FV-POMCP's number of factors `|C|` (absent for the other planners).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub factors: Option<usize>,
    /// Simulations.
    pub n: usize,
    /// `max_a |Q_hat - Q*|` per trial.
    pub errors: Vec<f64>,
    /// Their mean.
    pub error_mean: f64,
    /// Their 95th percentile.
    pub error_p95: f64,
    /// `|Q_hat - Q*|` at the action the planner chose (its most valuable), per trial.
    pub chosen_errors: Vec<f64>,
    /// Their mean.
    pub chosen_error_mean: f64,
    /// 95th percentile of the same.
    pub chosen_error_p95: f64,
    /// Mean simple regret `max_a Q*(b, a) - Q*(b, chosen)`.
    pub regret_mean: f64,
    /// The paper's forms at `n` (the unfactored model, the planner's), mean over the trials'
    /// beliefs.
    pub bounds: Variants,
    /// The joint-class forms at `n`, when computed.
    pub joint: Option<Vec<JointCheck>>,
    /// Mean over trials of the mean over objects of the total variation between the
    /// planner's and the exact per-object marginals, at the searched belief.
    pub belief_tv_mean: f64,
    /// Tracking steps where no particle (POMCP) or object prediction matched.
    pub deprivations: usize,
    /// Per root action, the mean over trials of its root visits.
    #[serde(default)]
    pub visits_mean: Vec<f64>,
    /// Per root action, the mean of `Q_hat - Q*` over the trials that visited it (signed: below
    /// 0 when the planner's averages fall short of the optimum; `None` when never visited).
    #[serde(default)]
    pub signed_error_mean: Vec<Option<f64>>,
    /// At each trial's optimal action `a* = argmax_a Q*(b, a)`: the bias and the spread of
    /// the root value, `(mean, standard deviation, trials)` of `Q_hat(b, a*) - Q*(b, a*)` over
    /// the trials that visited `a*` (absent when fewer than 2 did). The mean is the error of
    /// the value the search converges to (for FV-POMCP, of factoring the value), apart
    /// from the estimation spread; its standard error is `sd / sqrt(trials)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimal_error: Option<(f64, f64, usize)>,
}

impl PlannerErrorRow {
    /// The row's line name: the planner, and for FV-POMCP its factors (`FV-POMCP, |C| = 2`).
    pub fn line(&self) -> String {
        match self.factors {
            Some(c) => format!("{}, |C| = {c}", self.planner.name()),
            None => self.planner.name().to_string(),
        }
    }
}

/// The empirical optimum at one `(t, n)`: `max_pi Q_hat_pi(b, a)` on the same `n` samples the
/// joint forms were computed on, against `Q*(b, a)`. Since `Q*(b, a) = max_pi Q_pi(b, a)`,
/// `|max_pi Q_hat_pi - Q*| <= sup_pi |Q_hat_pi - Q_pi|`, so every valid joint form bounds its
/// error at `delta`: here the bound is a theorem about the estimator, unlike the planners'.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmpiricalOptimumRow {
    /// Real steps before the check.
    pub steps: usize,
    /// Samples per root action.
    pub n: usize,
    /// `max_a |max_pi Q_hat_pi(b, a) - Q*(b, a)|` per belief (one sample set each).
    pub errors: Vec<f64>,
    /// Their mean.
    pub error_mean: f64,
    /// Per root action, the mean of the signed error `max_pi Q_hat_pi - Q*` (at least 0 in
    /// expectation: a maximum of unbiased means is biased up).
    pub signed_error_mean: Vec<f64>,
    /// Each joint form held to the errors: `(form, beliefs whose error exceeds its bound there,
    /// Clopper-Pearson 95% interval of the rate)`.
    pub exceedances: Vec<(JointForm, usize, [f64; 2])>,
}

/// A planner-error record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerErrorRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// Parameters.
    pub params: PlannerErrorParams,
    /// The instance.
    pub instance: DomainSpec,
    /// The beliefs, by steps then trajectory.
    pub beliefs: Vec<BeliefPoint>,
    /// One row per number of steps, planner and `n`.
    pub rows: Vec<PlannerErrorRow>,
    /// The empirical optimum per number of steps and `n` (where the joint forms are).
    #[serde(default)]
    pub empirical_optimum: Vec<EmpiricalOptimumRow>,
}

impl PlannerErrorRecord {
    /// `Q*` at the prior, if the record has it.
    pub fn q_star_prior(&self) -> Option<&[f64]> {
        self.beliefs
            .iter()
            .find(|b| b.steps == 0)
            .map(|b| b.q_star.as_slice())
    }
}
