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

use crate::domains::line_sense::{GenParams, Instance};
use crate::error::{Error, Result};
use crate::experiment::runner::{self, check_header, Experiment, Progress, Shard};
use crate::experiment::DomainSpec;
use crate::io::Header;
use crate::model::object::{Factorisation, ObjectDomain, RewardScale};
use crate::model::partition::Partition;
use crate::model::{ActionId, Explicit, Factored, Generative, Pomdp};
use crate::params::Checked;
use crate::policy_tree::{count_trees, TreeDistribution, TreeSampler};
use crate::rademacher::exact::exact_sup;
use crate::rademacher::massart::{class_bound, finite_bound};
use crate::rademacher::sampled::{column_max, f_matrix};
use crate::rademacher::signs::{SigmaMode, SignDraws, MAX_EXACT_K};
use crate::rademacher::training::{keyed_training_set, TrainingSet};
use crate::rng::{mix64, stream, stream_key, Purpose};
use crate::with_domain;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// Schema version of estimate records.
pub const SCHEMA_VERSION: u32 = 1;

/// Default cap on the nodes one exact induction may visit.
pub const DEFAULT_MAX_NODES: u64 = 50_000_000;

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

/// One training set's estimate.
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
) -> [u64; 5] {
    [
        instance as u64,
        partition.key(),
        horizon as u64,
        factor as u64,
        action as u64,
    ]
}

/// The training set a run uses for these coordinates.
pub fn training_set_for<M: Generative>(
    m: &M,
    seed: u64,
    k: usize,
    c: &[u64; 5],
) -> TrainingSet<M::State, M::Obs> {
    keyed_training_set(m, seed, Purpose::TrainingSet, k, c)
}

/// Estimate `R_hat` for one factor model and root action (any model implementing the traits).
pub fn estimate_set<M: Explicit + Generative>(
    m: &M,
    params: &Checked<EstimateParams>,
    horizon: usize,
    seed: u64,
    c: &[u64; 5],
) -> Result<SetResult> {
    let (factor, action) = (c[3] as usize, c[4] as usize);
    let k = params.samples;
    let ts = training_set_for(m, seed, k, c);
    let signs = SignDraws::new(params.sigma, k, &mut stream(seed, Purpose::Signs, c))?;
    let count = count_trees(m, action, horizon);
    let (per_draw, massart_sampled, distinct, nodes) = match params.sup {
        SupMode::Sampled {
            trees,
            distribution,
        } => {
            let sampler = TreeSampler::new(m, horizon, distribution);
            let base = stream_key(seed, Purpose::Trees, c);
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
    let est = signs.mean_se(&per_draw);
    Ok(SetResult {
        factor,
        action,
        action_name: m.action_name(action),
        r_hat: est.mean,
        std_err: est.std_err,
        massart_bound: class_bound(m, &ts, horizon, count.ln())?,
        massart_bound_sampled: massart_sampled,
        tree_count_log10: count.log10,
        distinct_trees: distinct,
        nodes,
    })
}

/// Estimate one unit, on the domain that `spec` names.
pub fn estimate_unit(
    spec: &DomainSpec,
    instance: usize,
    partition: &Partition,
    horizon: usize,
    params: &Checked<EstimateParams>,
    seed: u64,
) -> Result<UnitResult> {
    with_domain!(spec, |d| estimate_unit_on(
        &d, instance, partition, horizon, params, seed
    ))
}

/// Estimate one unit on any object-factored domain.
///
/// ```
/// use rademacher::domains::rock_sample::RockSample;
/// use rademacher::experiment::estimate::{estimate_unit_on, EstimateParams, SupMode};
/// use rademacher::model::partition::Partition;
/// use rademacher::rademacher::SigmaMode;
/// use std::sync::Arc;
///
/// let rs = Arc::new(RockSample::new(3, 2, false, 1).unwrap());
/// let partition = Partition::parse("0/1", 2).unwrap();
/// let params = EstimateParams {
///     samples: 10,
///     sigma: SigmaMode::MonteCarlo { draws: 200 },
///     sup: SupMode::Exact { max_nodes: 1_000_000 },
///     horizons: vec![2],
///     partitions: vec![partition.clone()],
///     instances: 1,
///     generation: None,
///     instance_file: None,
///     reward_scale: Default::default(),
/// }
/// .check_for(2)
/// .unwrap();
/// let unit = estimate_unit_on(&rs, 0, &partition, 2, &params, 7).unwrap();
/// assert_eq!(unit.factors, 2);
/// assert_eq!(unit.per_training_set.len(), 2 * unit.actions); // one set per (factor, action)
/// assert!(unit.r_hat_max >= unit.r_hat_mean);
/// ```
pub fn estimate_unit_on<D: ObjectDomain>(
    domain: &Arc<D>,
    instance: usize,
    partition: &Partition,
    horizon: usize,
    params: &Checked<EstimateParams>,
    seed: u64,
) -> Result<UnitResult> {
    let model = Factorisation::new(domain.clone(), partition, params.reward_scale)?;
    let factors = model.factors();
    let tasks: Vec<(usize, ActionId)> = (0..factors.len())
        .flat_map(|i| (0..factors[i].num_actions()).map(move |a| (i, a)))
        .collect();
    let sets = tasks
        .par_iter()
        .map(|&(i, a)| {
            estimate_set(
                &factors[i],
                params,
                horizon,
                seed,
                &coords(instance, partition, horizon, i, a),
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let best = sets
        .iter()
        .enumerate()
        .fold(0, |b, (j, s)| if s.r_hat > sets[b].r_hat { j } else { b });
    Ok(UnitResult {
        instance,
        partition: partition.clone(),
        factors: partition.len(),
        horizon,
        r_hat_max: sets[best].r_hat,
        r_hat_mean: sets.iter().map(|s| s.r_hat).sum::<f64>() / sets.len() as f64,
        std_err: sets[best].std_err,
        massart_bound: sets[best].massart_bound,
        tree_count_log10: sets.iter().map(|s| s.tree_count_log10).fold(0.0, f64::max),
        argmax: (sets[best].factor, sets[best].action),
        actions: factors[0].num_actions(),
        k_states: factors.iter().map(|f| f.object_configurations()).sum(),
        reward_range: crate::experiment::reward_range(&**domain),
        factor_reward_ranges: factors
            .iter()
            .map(|f| {
                let (lo, hi) = f.reward_bounds();
                hi - lo
            })
            .collect(),
        gamma: domain.discount(),
        per_training_set: sets,
    })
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

/// Run every unit on toy instances (those not already in `opts.resume`), writing after each one.
pub fn run(
    params: &EstimateParams,
    instances: &[Instance],
    seed: u64,
    opts: &RunOptions<'_, EstimateRecord>,
) -> Result<EstimateRecord> {
    let specs: Vec<DomainSpec> = instances.iter().cloned().map(DomainSpec::Toy).collect();
    run_specs(params, &specs, seed, opts)
}

/// An estimate run as an [`Experiment`]: units are `(instance, factorisation, horizon)`.
#[derive(Debug)]
pub struct EstimateRun {
    params: Checked<EstimateParams>,
    instances: Vec<DomainSpec>,
    seed: u64,
    units: Vec<(usize, usize, usize)>,
}

impl EstimateRun {
    /// The run, with its parameters checked against the instances.
    pub fn new(params: &EstimateParams, instances: &[DomainSpec], seed: u64) -> Result<Self> {
        let objects = instances
            .first()
            .ok_or_else(|| Error::invalid("instances", "no instance given"))?
            .num_objects()?;
        let checked = params.check_for(objects)?;
        if instances.len() != params.instances {
            return Err(Error::invalid(
                "instances",
                format!("{} given, params say {}", instances.len(), params.instances),
            ));
        }
        let units = (0..instances.len())
            .flat_map(|i| {
                (0..params.partitions.len())
                    .flat_map(move |p| params.horizons.iter().map(move |&h| (i, p, h)))
            })
            .collect();
        Ok(Self {
            params: checked,
            instances: instances.to_vec(),
            seed,
            units,
        })
    }

    /// The run a record was written by.
    pub fn of_record(rec: &EstimateRecord) -> Result<Self> {
        Self::new(&rec.params, &rec.instances, rec.header.seed)
    }
}

impl Experiment for EstimateRun {
    type Unit = UnitResult;
    type Record = EstimateRecord;
    const KIND: &'static str = "estimate";
    const SCHEMA: u32 = SCHEMA_VERSION;

    fn seed(&self) -> u64 {
        self.seed
    }
    fn units(&self) -> usize {
        self.units.len()
    }
    fn run_unit(&self, u: usize) -> Result<UnitResult> {
        let (i, p, h) = self.units[u];
        estimate_unit(
            &self.instances[i],
            i,
            &self.params.partitions[p],
            h,
            &self.params,
            self.seed,
        )
    }
    fn position(&self, r: &UnitResult) -> Option<usize> {
        self.units.iter().position(|&(i, p, h)| {
            i == r.instance && self.params.partitions[p] == r.partition && h == r.horizon
        })
    }
    fn record(
        &self,
        header: Header,
        progress: Progress,
        shard: Option<Shard>,
        results: Vec<UnitResult>,
    ) -> EstimateRecord {
        EstimateRecord {
            header,
            params: (*self.params).clone(),
            complete: progress.complete,
            units_done: progress.units_done,
            units_total: progress.units_total,
            shard,
            instances: self.instances.clone(),
            summary: summarize(&self.params, &results),
            results,
        }
    }
    fn open(
        &self,
        rec: &EstimateRecord,
        what: &str,
    ) -> Result<(Option<Shard>, bool, Vec<UnitResult>)> {
        check_header(self, &rec.header, what)?;
        if rec.params != *self.params || rec.instances != self.instances {
            return Err(Error::invalid(
                what,
                "was written with different parameters or instances; rerun with the same flags",
            ));
        }
        Ok((rec.shard, rec.complete, rec.results.clone()))
    }
}

/// Run every unit (of `opts.shard`) on the domains `instances` name, those not already in
/// `opts.resume`, writing after each one.
pub fn run_specs(
    params: &EstimateParams,
    instances: &[DomainSpec],
    seed: u64,
    opts: &RunOptions<'_, EstimateRecord>,
) -> Result<EstimateRecord> {
    let exp = EstimateRun::new(params, instances, seed)?;
    crate::experiment::cost::check_estimate(&exp.params, &instances[0], seed)?;
    runner::run(&exp, opts)
}

/// Read an estimate record, checking its kind and schema version.
pub fn load_record(path: &Path) -> Result<EstimateRecord> {
    let header = crate::io::read_header(path)?;
    header.expect(path, "estimate", SCHEMA_VERSION)?;
    crate::io::read_json(path, "an estimate record")
}

/// Generate the instances of a run: instance `i` from the stream `(seed, instance, i)`.
pub fn generate_instances(gen: &GenParams, count: usize, seed: u64) -> Result<Vec<Instance>> {
    // Checked before any is made: the first instance's size (as JSON, a generous measure of
    // its memory) times the count, against the memory ceiling.
    let first = Instance::generate(gen, &mut stream(seed, Purpose::Instance, &[0]))?;
    let each = serde_json::to_vec(&first).map_or(4096, |v| v.len()) as f64;
    crate::limits::Limits::current().memory(
        "these instances",
        "--instances",
        each * count as f64,
    )?;
    (0..count)
        .map(|i| Instance::generate(gen, &mut stream(seed, Purpose::Instance, &[i as u64])))
        .collect()
}

/// The training sets of every unit, for `--export-samples`: regenerated from the seed, so they
/// are exactly those the estimates used.
#[derive(Debug, Serialize)]
pub struct SampleExport {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The parameters.
    pub params: EstimateParams,
    /// The instances.
    pub instances: Vec<DomainSpec>,
    /// One entry per unit.
    pub units: Vec<ExportUnit>,
}

/// The training sets of one unit.
#[derive(Debug, Serialize)]
pub struct ExportUnit {
    /// Instance index.
    pub instance: usize,
    /// The factorisation.
    pub partition: Partition,
    /// `H`.
    pub horizon: usize,
    /// One per `(factor, action)`; each sample's state lists the factor's objects in group order.
    pub training_sets: Vec<serde_json::Value>,
}

/// Build the sample export of a run.
pub fn export_samples(
    params: &Checked<EstimateParams>,
    instances: &[DomainSpec],
    seed: u64,
) -> Result<SampleExport> {
    let mut units = Vec::new();
    for (i, spec) in instances.iter().enumerate() {
        with_domain!(spec, |d| export_instance(params, &d, i, seed, &mut units))?;
    }
    Ok(SampleExport {
        header: Header::new("samples", SCHEMA_VERSION, seed),
        params: (**params).clone(),
        instances: instances.to_vec(),
        units,
    })
}

fn export_instance<D: ObjectDomain>(
    params: &Checked<EstimateParams>,
    domain: &Arc<D>,
    i: usize,
    seed: u64,
    units: &mut Vec<ExportUnit>,
) -> Result<()> {
    for p in &params.partitions {
        let model = Factorisation::new(domain.clone(), p, params.reward_scale)?;
        for &h in &params.horizons {
            let mut sets = Vec::new();
            for (fi, f) in model.factors().iter().enumerate() {
                for a in 0..f.num_actions() {
                    let ts = training_set_for(f, seed, params.samples, &coords(i, p, h, fi, a));
                    sets.push(serde_json::to_value(&ts).map_err(|e| {
                        Error::invalid(
                            "export_samples",
                            format!("cannot write a training set: {e}"),
                        )
                    })?);
                }
            }
            units.push(ExportUnit {
                instance: i,
                partition: p.clone(),
                horizon: h,
                training_sets: sets,
            });
        }
    }
    Ok(())
}
