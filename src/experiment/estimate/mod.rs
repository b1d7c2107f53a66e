//! # The estimate driver behind `rademacher estimate`
//!
//! A *unit* is one instance x one factorisation x one horizon. Each unit builds a training set
//! per factor `i` and action `a`, estimates `R_hat_{i,a}`, and reports the maximum over `(i, a)`
//! (Theorem 1's `max_{c_i, a}`, and the paper's "maximum measurement over all the training set
//! samples"), the mean, and every entry with its standard error.
//!
//! Every random stream is keyed by `(seed, instance, partition, horizon, factor, action)` and a
//! purpose (training set, signs, trees), so units run in parallel with results independent of
//! the thread count, and a resumed run gives the same JSON as an uninterrupted one.

use crate::domains::line_sense::{GenParams, LineSense};
use crate::domains::spec::DomainSpec;
use crate::error::{Error, Result};
use crate::experiment::runner::{self, check_header, Experiment, Progress, Shard};
use crate::io::Header;
use crate::model::object::{Factorisation, ObjectDomain, RewardScale};
use crate::model::partition::Partition;
use crate::model::{ActionId, Explicit, Factored, Pomdp};
use crate::params::Checked;
pub use crate::rademacher::estimator::training_set_for;
use crate::rademacher::signs::{SigmaMode, MAX_EXACT_K};
use crate::rademacher::training::UnitKey;
use crate::with_domain;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// Schema version of estimate records.
pub const SCHEMA_VERSION: u32 = 1;

/// Default cap on the nodes one exact induction may visit.
pub const DEFAULT_MAX_NODES: u64 = 50_000_000;

pub use crate::rademacher::estimator::SupMode;

/// Everything that defines an estimate run (besides the seed and the instances).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimateParams {
    /// `k`, samples per training set.
    pub samples: usize,
    /// The expectation over signs.
    pub sigma: SigmaMode,
    /// The supremum over trees.
    pub sup: SupMode,
    /// Horizons `H`.
    pub horizons: Vec<usize>,
    /// Factorisations.
    pub partitions: Vec<Partition>,
    /// Number of instances.
    pub instances: usize,
    /// How instances were generated (absent when read from a file).
    pub generation: Option<GenParams>,
    /// The instance file, when one was given.
    pub instance_file: Option<String>,
    /// How the factors share the reward (absent from JSON for the paper's split).
    #[serde(default, skip_serializing_if = "RewardScale::is_split")]
    pub reward_scale: RewardScale,
}

impl EstimateParams {
    /// What the estimator of one class needs of these parameters.
    pub fn estimator(&self) -> crate::rademacher::Estimator {
        crate::rademacher::Estimator {
            samples: self.samples,
            sigma: self.sigma,
            sup: self.sup,
        }
    }

    /// The checked set, for a domain of `objects` objects.
    pub fn check_for(&self, objects: usize) -> Result<Checked<Self>> {
        self.check_ranges(objects)?;
        Ok(Checked::new(self.clone()))
    }

    fn check_ranges(&self, objects: usize) -> Result<()> {
        if self.samples == 0 {
            return Err(Error::range("samples", 0, "at least 1"));
        }
        if let SigmaMode::Exact = self.sigma {
            if self.samples > MAX_EXACT_K {
                return Err(Error::range(
                    "samples with sigma exact",
                    self.samples,
                    format!("1..={MAX_EXACT_K} (2^k sign vectors); use Monte Carlo signs (sigma mc) for larger k"),
                ));
            }
        }
        if let SigmaMode::MonteCarlo { draws } = self.sigma {
            if draws < 2 {
                return Err(Error::range("sigma_draws", draws, "at least 2"));
            }
        }
        match self.sup {
            SupMode::Sampled { trees: 0, .. } => {
                return Err(Error::range("trees", 0, "at least 1"))
            }
            SupMode::Exact { max_nodes: 0 } => {
                return Err(Error::range("max_nodes", 0, "at least 1"))
            }
            _ => {}
        }
        if self.horizons.is_empty() {
            return Err(Error::invalid("horizons", "give at least one horizon"));
        }
        if let Some(&h) = self.horizons.iter().find(|&&h| h > 32) {
            return Err(Error::range("horizon", h, "0..=32"));
        }
        if self.partitions.is_empty() {
            return Err(Error::invalid("factors", "give at least one factorisation"));
        }
        crate::model::partition::check_distinct(&self.partitions, "factors")?;
        for p in &self.partitions {
            if p.objects() != objects {
                return Err(Error::invalid(
                    "partitions",
                    format!(
                        "{p} covers {} objects, but the instance has {objects} (objects 0..={}, each exactly once)",
                        p.objects(),
                        objects - 1
                    ),
                ));
            }
        }
        if self.instances == 0 {
            return Err(Error::range("instances", 0, "at least 1"));
        }
        Ok(())
    }
}

pub use crate::rademacher::estimator::SetResult;

/// One unit: an instance, a factorisation and a horizon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitResult {
    /// Instance index.
    pub instance: usize,
    /// The factorisation.
    pub partition: Partition,
    /// `|C|`.
    pub factors: usize,
    /// `H`.
    pub horizon: usize,
    /// `max_{i,a} R_hat_{i,a}`.
    pub r_hat_max: f64,
    /// `mean_{i,a} R_hat_{i,a}`.
    pub r_hat_mean: f64,
    /// Standard error of the maximising entry.
    pub std_err: f64,
    /// Massart's bound at the maximising entry.
    pub massart_bound: f64,
    /// log10 tree count, the largest over `(i, a)`.
    pub tree_count_log10: f64,
    /// `(factor, action)` of the maximum.
    pub argmax: (usize, ActionId),
    /// `|A|`.
    pub actions: usize,
    /// `K = sum_i |S_i|` (object configurations; the known agent cell is left out).
    pub k_states: f64,
    /// Range of the instance's joint realised reward (Theorem 1's `R_max`).
    pub reward_range: f64,
    /// Range of each factor's realised reward.
    pub factor_reward_ranges: Vec<f64>,
    /// Discount.
    pub gamma: f64,
    /// Every `(i, a)` entry.
    pub per_training_set: Vec<SetResult>,
}

/// The mean over instances, per factorisation and horizon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// `|C|`.
    pub factors: usize,
    /// The factorisation.
    pub partition: Partition,
    /// `H`.
    pub horizon: usize,
    /// Instances that contributed.
    pub instances: usize,
    /// Mean over instances of `r_hat_max`.
    pub r_hat_max_mean: f64,
    /// Its standard error: the spread over instances, or the Monte Carlo error for one instance.
    pub std_err: f64,
    /// Mean over instances of `r_hat_mean`.
    pub r_hat_mean_mean: f64,
    /// Mean Massart bound.
    pub massart_bound_mean: f64,
    /// log10 tree count.
    pub tree_count_log10: f64,
}

/// A whole estimate record, as written to JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimateRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The parameters.
    pub params: EstimateParams,
    /// False while a run is under way or was interrupted.
    pub complete: bool,
    /// Units finished.
    pub units_done: usize,
    /// Units in the run.
    pub units_total: usize,
    /// The shard this record holds (absent for a whole run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// The instances, so every number can be recomputed (for the toy, each instance's tables;
    /// for another domain, its parameters).
    pub instances: Vec<DomainSpec>,
    /// One entry per finished unit, in canonical order.
    pub results: Vec<UnitResult>,
    /// Means over instances.
    pub summary: Vec<SummaryRow>,
}

/// The seed coordinates of a unit's `(factor, action)` training set.
pub(crate) fn coords(
    instance: usize,
    partition: &Partition,
    horizon: usize,
    factor: usize,
    action: ActionId,
) -> UnitKey {
    UnitKey::new(
        [instance as u64, partition.key(), horizon as u64],
        factor as u64,
        action,
    )
}

/// Means over instances per factorisation and horizon, in the run's order.
pub fn summarize(params: &EstimateParams, results: &[UnitResult]) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for p in &params.partitions {
        for &h in &params.horizons {
            let us: Vec<&UnitResult> = results
                .iter()
                .filter(|u| &u.partition == p && u.horizon == h)
                .collect();
            if us.is_empty() {
                continue;
            }
            let n = us.len() as f64;
            let (mean, spread) = crate::stats::mean_se(us.iter().map(|u| u.r_hat_max));
            let std_err = if us.len() >= 2 { spread } else { us[0].std_err };
            rows.push(SummaryRow {
                factors: p.len(),
                partition: p.clone(),
                horizon: h,
                instances: us.len(),
                r_hat_max_mean: mean,
                std_err,
                r_hat_mean_mean: us.iter().map(|u| u.r_hat_mean).sum::<f64>() / n,
                massart_bound_mean: us.iter().map(|u| u.massart_bound).sum::<f64>() / n,
                tree_count_log10: us.iter().map(|u| u.tree_count_log10).fold(0.0, f64::max),
            });
        }
    }
    rows
}

/// Where and how a run reports (the runner's options).
pub use crate::experiment::runner::RunOptions;

mod cost;
mod export;
mod run;

pub(crate) use cost::*;
pub use export::*;
pub use run::*;

/// Read an estimate record, checking its kind and schema version.
pub fn load_record(path: &Path) -> Result<EstimateRecord> {
    let header = crate::io::read_header(path)?;
    header.expect(path, "estimate", SCHEMA_VERSION)?;
    crate::io::read_json(path, "an estimate record")
}

pub use crate::domains::line_sense::generate_instances;
