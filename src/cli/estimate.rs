//! `rademacher estimate`: the empirical Rademacher complexity table and JSON.

use super::args::{count, seed, DomainArgs, FactorArgs, ModelArgs};
use crate::experiment::estimate::{
    export_samples, load_record, run_specs as run_estimate, EstimateParams, EstimateRecord,
    SupMode, DEFAULT_MAX_NODES,
};
use crate::model::object::RewardScale;
use crate::policy_tree::TreeDistribution;
use crate::rademacher::SigmaMode;
use anyhow::Result;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// How the supremum over trees is taken.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SupArg {
    /// Max over --trees random trees (the paper's; a lower bound).
    Sampled,
    /// Over every tree, by backward induction.
    Exact,
}

/// How the expectation over signs is taken.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SigmaArg {
    /// Monte Carlo over --sigma-draws sign vectors.
    Mc,
    /// Every sign vector (k <= 16).
    Exact,
}

/// Distribution of sampled trees.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum TreeDistArg {
    /// Each node's action uniform (the paper's).
    NodeUniform,
    /// Each tree of the class equally likely.
    Uniform,
}

/// Arguments of `rademacher estimate`.
#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// Factorisations.
    #[command(flatten)]
    pub factorisations: FactorArgs,
    /// A single horizon H.
    #[arg(long, value_parser = count, allow_negative_numbers = true, conflicts_with = "horizons")]
    pub horizon: Option<usize>,
    /// Horizons, as a list.
    #[arg(long, value_parser = count, value_delimiter = ',', default_value = "0,1,2,3,4", allow_negative_numbers = true)]
    pub horizons: Vec<usize>,
    /// Samples k per training set.
    #[arg(long, default_value_t = 20, value_parser = count, allow_negative_numbers = true)]
    pub samples: usize,
    /// Monte Carlo sign draws S.
    #[arg(long, default_value_t = 1000, value_parser = count, allow_negative_numbers = true)]
    pub sigma_draws: usize,
    /// Expectation over signs: Monte Carlo or exact enumeration.
    #[arg(long, value_enum, default_value = "mc")]
    pub sigma: SigmaArg,
    /// Supremum over trees: sampled or exact.
    #[arg(long, value_enum, default_value = "sampled")]
    pub sup: SupArg,
    /// Sampled trees P (with --sup sampled).
    #[arg(long, default_value_t = 1000, value_parser = count, allow_negative_numbers = true)]
    pub trees: usize,
    /// Distribution of sampled trees.
    #[arg(long, value_enum, default_value = "node-uniform")]
    pub tree_dist: TreeDistArg,
    /// Cap on the nodes one exact induction may visit.
    #[arg(long, default_value_t = DEFAULT_MAX_NODES)]
    pub max_nodes: u64,
    /// How the factors share the reward: the paper's split, or (ours) every factor rescaled
    /// to the unfactored model's reward range.
    #[arg(long, value_parser = super::args::named::<RewardScale>(super::args::REWARD_SCALES), default_value = "split")]
    pub reward_scale: RewardScale,
    /// Generated instances [default: 20].
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub instances: Option<usize>,
    /// Master seed.
    #[arg(long, default_value_t = 1, value_parser = seed)]
    pub seed: u64,
    /// Write every training set (states, observations, rewards) to FILE.
    #[arg(long, value_name = "FILE")]
    pub export_samples: Option<PathBuf>,
    /// Record, resume, progress and shard.
    #[command(flatten)]
    pub run: super::run_args::RunArgs,
    /// The domain.
    #[command(flatten)]
    pub domain: DomainArgs,
    /// Model parameters (the toy's).
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Run `rademacher estimate`.
pub fn run(a: EstimateArgs) -> Result<()> {
    let (instances, generation, instance_file) =
        a.domain.resolve(&a.model, a.instances, 20, a.seed)?;
    let objects = instances[0].num_objects()?;
    let parts = a.factorisations.partitions(objects)?;
    let params = EstimateParams {
        samples: a.samples,
        sigma: match a.sigma {
            SigmaArg::Mc => SigmaMode::MonteCarlo {
                draws: a.sigma_draws,
            },
            SigmaArg::Exact => SigmaMode::Exact,
        },
        sup: match a.sup {
            SupArg::Sampled => SupMode::Sampled {
                trees: a.trees,
                distribution: match a.tree_dist {
                    TreeDistArg::NodeUniform => TreeDistribution::NodeUniform,
                    TreeDistArg::Uniform => TreeDistribution::UniformOverTrees,
                },
            },
            SupArg::Exact => SupMode::Exact {
                max_nodes: a.max_nodes,
            },
        },
        horizons: match a.horizon {
            Some(h) => vec![h],
            None => a.horizons.clone(),
        },
        partitions: parts,
        instances: instances.len(),
        generation,
        instance_file,
        reward_scale: a.reward_scale,
    };
    let checked = params.check_for(objects)?;
    // Every output is checked before the run, so a bad path fails at once and writes nothing.
    if let Some(p) = &a.export_samples {
        crate::io::check_output(p)?;
    }
    let record = a.run.run(load_record, |opts| {
        run_estimate(&params, &instances, a.seed, opts)
    })?;
    if let Some(path) = &a.export_samples {
        crate::io::write_export(path, &export_samples(&checked, &instances, a.seed)?)?;
    }
    a.run.finish(&record, |r| Ok(print_table(r)?))?;
    Ok(())
}

/// The readable table: one row per factorisation and horizon.
pub fn print_table(r: &EstimateRecord) -> std::io::Result<()> {
    let sup = match r.params.sup {
        SupMode::Sampled { trees, .. } => format!("sampled, P = {trees}"),
        SupMode::Exact { .. } => "exact".into(),
    };
    let sigma = match r.params.sigma {
        SigmaMode::MonteCarlo { draws } => format!("S = {draws}"),
        SigmaMode::Exact => "all 2^k sign vectors".into(),
    };
    out!(
        "R_hat: max over (factor, action), mean over {} instance(s); k = {}, {sigma}, sup {sup}, seed {}",
        r.params.instances, r.params.samples, r.header.seed
    );
    out!(
        "{:>3}  {:<10} {:>2}  {:>10} {:>9}  {:>10}  {:>11}  {:>14}",
        "|C|",
        "partition",
        "H",
        "R_hat",
        "std_err",
        "mean(i,a)",
        "Massart",
        "log10 #trees"
    );
    for s in &r.summary {
        out!(
            "{:>3}  {:<10} {:>2}  {:>10.4} {:>9.4}  {:>10.4}  {:>11.4e}  {:>14.1}",
            s.factors,
            s.partition.to_string(),
            s.horizon,
            s.r_hat_max_mean,
            s.std_err,
            s.r_hat_mean_mean,
            s.massart_bound_mean,
            s.tree_count_log10
        );
    }
    Ok(())
}
