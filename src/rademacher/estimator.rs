//! # `R_hat` of one class: a training set, signs, and the supremum over trees
//!
//! [`estimate_set`] is the whole estimator for one factor model and root action: it draws the
//! training set, the sign vectors and (when sampled) the trees from streams keyed by `seed` and
//! `key`, takes the supremum over trees the way [`SupMode`] says, and returns `R_hat` with its
//! standard error and Massart's bounds. The estimate driver
//! ([`crate::experiment::estimate`]) runs it for every factor and action of a unit.

use super::exact::exact_sup;
use super::massart::{class_bound, finite_bound};
use super::sampled::{column_max, f_matrix};
use super::signs::{SigmaMode, SignDraws};
use super::training::{keyed_training_set, TrainingSet, UnitKey};
use crate::error::Result;
use crate::model::{ActionId, Explicit, Generative};
use crate::policy_tree::{count_trees, TreeDistribution, TreeSampler};
use crate::rng::{mix64, stream, stream_key, Purpose};
use serde::{Deserialize, Serialize};

/// How the supremum over trees is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "mode")]
pub enum SupMode {
    /// The max over `trees` random trees (the paper's): a lower bound.
    Sampled {
        /// `P`.
        trees: usize,
        /// How the random trees are drawn.
        distribution: TreeDistribution,
    },
    /// The supremum over every tree, by backward induction.
    Exact {
        /// Cap on the nodes of one induction.
        max_nodes: u64,
    },
}

/// What the estimator of one class needs besides the model: `k`, the signs and the supremum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimator {
    /// Samples `k` in the training set.
    pub samples: usize,
    /// The expectation over signs.
    pub sigma: SigmaMode,
    /// The supremum over trees.
    pub sup: SupMode,
}

/// One class's estimate: one training set's factor and root action, and `R_hat` on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetResult {
    /// Factor index `i`.
    pub factor: usize,
    /// Root action `a`.
    pub action: ActionId,
    /// The action's name.
    pub action_name: String,
    /// `R_hat_{i,a}`.
    pub r_hat: f64,
    /// Its Monte Carlo standard error over sign draws (0 with exact signs).
    pub std_err: f64,
    /// Massart's bound for the whole class.
    pub massart_bound: f64,
    /// Massart's bound for the sampled trees (sampled mode only).
    pub massart_bound_sampled: Option<f64>,
    /// log10 of the number of trees in the class.
    pub tree_count_log10: f64,
    /// Distinct `f` rows among the sampled trees (sampled mode only).
    pub distinct_trees: Option<usize>,
    /// Nodes the exact induction visited (exact mode only).
    pub nodes: Option<u64>,
}

/// The training set of `k` samples that the estimator draws for `key`
/// ([`keyed_training_set`]).
pub fn training_set_for<M: Generative>(
    m: &M,
    seed: u64,
    k: usize,
    key: &UnitKey,
) -> TrainingSet<M::State, M::Obs> {
    keyed_training_set(m, seed, Purpose::TrainingSet, k, key)
}

/// Estimate `R_hat` of the trees of depth `horizon` rooted at `key.action` on model `m` (any
/// model implementing the traits), on the training set of `key` ([`training_set_for`]). Every
/// stream is keyed by `(seed, key)`.
///
/// ```
/// use rademacher::domains::tiger::Tiger;
/// use rademacher::rademacher::estimator::{estimate_set, Estimator, SupMode};
/// use rademacher::rademacher::training::UnitKey;
/// use rademacher::rademacher::SigmaMode;
///
/// let est = Estimator { samples: 8, sigma: SigmaMode::Exact, sup: SupMode::Exact { max_nodes: 1 << 20 } };
/// let e = estimate_set(&Tiger::default(), &est, 1, 7, &UnitKey::new([0, 0, 1], 0, 0)).unwrap();
/// assert!(e.r_hat >= 0.0 && e.std_err == 0.0); // exact signs: no Monte Carlo error
/// assert!(e.r_hat <= e.massart_bound); // Massart's bound holds for the whole class
/// ```
pub fn estimate_set<M: Explicit + Generative>(
    m: &M,
    est: &Estimator,
    horizon: usize,
    seed: u64,
    key: &UnitKey,
) -> Result<SetResult> {
    let (k, action, c) = (est.samples, key.action, key.coords());
    let ts = training_set_for(m, seed, k, key);
    let signs = SignDraws::new(est.sigma, k, &mut stream(seed, Purpose::Signs, &c))?;
    let count = count_trees(m, action, horizon);
    let (per_draw, massart_sampled, distinct, nodes) = match est.sup {
        SupMode::Sampled {
            trees,
            distribution,
        } => {
            let sampler = TreeSampler::new(m, horizon, distribution);
            let base = stream_key(seed, Purpose::Trees, &c);
            let f = f_matrix(
                m,
                &ts,
                horizon,
                &sampler,
                (0..trees as u64).map(|p| mix64(base ^ mix64(p))),
            );
            (
                column_max(&f, &signs),
                Some(finite_bound(&f)),
                Some(f.rows),
                None,
            )
        }
        SupMode::Exact { max_nodes } => {
            let (v, nodes) = exact_sup(m, &ts, horizon, &signs, max_nodes)?;
            (v, None, None, Some(nodes))
        }
    };
    let mean = signs.mean_se(&per_draw);
    Ok(SetResult {
        factor: key.factor as usize,
        action,
        action_name: m.action_name(action),
        r_hat: mean.mean,
        std_err: mean.std_err,
        massart_bound: class_bound(m, &ts, horizon, count.ln())?,
        massart_bound_sampled: massart_sampled,
        tree_count_log10: count.log10,
        distinct_trees: distinct,
        nodes,
    })
}
