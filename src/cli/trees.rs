//! `rademacher trees`: count the policy trees of each factor of `M_C`, exactly where the count
//! fits in 128 bits and always as log10.

use super::args::{count, seed, DomainArgs, FactorArgs, ModelArgs};
use crate::domains::spec::DomainSpec;
use crate::io::Header;
use crate::model::object::{Factorisation, RewardScale};
use crate::model::Factored;
use crate::policy_tree::count_trees;
use anyhow::Result;
use clap::Args;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Arguments of `rademacher trees`.
#[derive(Debug, Args)]
pub struct TreesArgs {
    /// Factorisations.
    #[command(flatten)]
    pub factorisations: FactorArgs,
    /// Horizons, as a list.
    #[arg(long, value_parser = count, value_delimiter = ',', default_value = "0,1,2,3", allow_negative_numbers = true)]
    pub horizons: Vec<usize>,
    /// Seed of the toy instance (the counts do not depend on its tables) or of a Rock Sample
    /// layout.
    #[arg(long, default_value_t = 1, value_parser = seed)]
    pub seed: u64,
    /// Write the record to FILE (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// The domain.
    #[command(flatten)]
    pub domain: DomainArgs,
    /// Model parameters (the toy's).
    #[command(flatten)]
    pub model: ModelArgs,
}

/// One factor's count at one root action and horizon.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TreeRow {
    /// The partition, as `--partition` spells it.
    pub partition: String,
    /// The factor's index in it.
    pub factor: usize,
    /// Its objects.
    pub objects: Vec<usize>,
    /// The root action.
    pub root_action: usize,
    /// The horizon `H`.
    pub horizon: usize,
    /// log10 of the number of trees.
    pub log10: f64,
    /// The number, when it fits in 128 bits.
    pub exact: Option<u128>,
}

/// The record of `rademacher trees`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TreesRecord {
    /// Kind `trees`, schema 1.
    pub header: Header,
    /// The domain counted.
    pub domain: DomainSpec,
    /// One row per partition, factor, root action and horizon.
    pub rows: Vec<TreeRow>,
}

/// Run `rademacher trees`.
pub fn run(a: TreesArgs) -> Result<()> {
    if let Some(p) = &a.json {
        crate::io::check_output(p)?;
    }
    let (mut specs, ..) = a.domain.resolve(&a.model, None, 1, a.seed)?;
    let spec = specs.remove(0);
    let objects = spec.num_objects()?;
    let parts = a.factorisations.partitions(objects)?;
    let mut rows = Vec::new();
    crate::with_domain!(&spec, |d| {
        for p in &parts {
            let fm = Factorisation::new(d.clone(), p, RewardScale::Split)?;
            for (i, f) in fm.factors().iter().enumerate() {
                for root in 0..crate::model::Pomdp::num_actions(f) {
                    for &h in &a.horizons {
                        let c = count_trees(f, root, h);
                        rows.push(TreeRow {
                            partition: p.to_string(),
                            factor: i,
                            objects: p.groups()[i].clone(),
                            root_action: root,
                            horizon: h,
                            log10: c.log10,
                            exact: c.exact,
                        });
                    }
                }
            }
        }
    });
    let record = TreesRecord {
        header: Header::new("trees", 1, a.seed),
        domain: spec,
        rows,
    };
    match &a.json {
        Some(p) if p.as_os_str() == "-" => crate::io::print_json(&record)?,
        other => {
            out!(
                "{:<10} {:>6} {:>4} {:>2}  {:>12}  exact",
                "partition",
                "factor",
                "root",
                "H",
                "log10 #trees"
            );
            for r in &record.rows {
                out!(
                    "{:<10} {:>6} {:>4} {:>2}  {:>12.3}  {}",
                    r.partition,
                    r.factor,
                    r.root_action,
                    r.horizon,
                    r.log10,
                    r.exact.map_or("-".to_string(), |n| n.to_string())
                );
            }
            if let Some(p) = other {
                crate::io::write_json_atomic(p, &record)?;
                eprintln!("wrote {}", p.display());
            }
        }
    }
    Ok(())
}
