//! The data of Figure 2b/2c: `f_pi(x)` per action and sample on random trees.

use crate::domains::line_sense::LineSense;
use crate::error::Result;
use crate::model::partition::Partition;
use crate::model::{Explicit, Factored, Pomdp};
use crate::plot::HeatmapData;
use crate::policy_tree::{Evaluator, TreeDistribution, TreeSampler};
use crate::rademacher::draw_training_set;
use crate::rng::{mix64, stream, stream_key, Purpose};
use std::sync::Arc;

/// `f_pi(x)` for `samples` samples of every action of factor `factor` of `M_C`, each on `trees`
/// node-uniform random trees of `horizon` (the trees of a row are shared by its samples).
pub fn heatmap_data(
    inst: &LineSense,
    partition: &Partition,
    factor: usize,
    horizon: usize,
    samples: usize,
    trees: usize,
    seed: u64,
) -> Result<HeatmapData> {
    let model = Arc::new(inst.clone()).factored(partition)?;
    let f = model.factors().get(factor).ok_or_else(|| {
        crate::Error::range(
            "factor",
            factor,
            format!("0..={} (a factor of {partition})", partition.len() - 1),
        )
    })?;
    // Every check before any work (and so before any record or figure is written).
    if samples == 0 {
        return Err(crate::Error::range("samples_per_action", 0, "at least 1"));
    }
    if trees == 0 {
        return Err(crate::Error::range("trees", 0, "at least 1"));
    }
    if horizon > 32 {
        return Err(crate::Error::range("horizon", horizon, "0..=32"));
    }
    let l = crate::limits::Limits::current();
    let cells = f.num_actions() as f64 * samples as f64 * trees as f64;
    l.memory("this heatmap", "samples_per_action x trees", 16.0 * cells)?;
    let start = {
        let mut init = Vec::new();
        f.initial_distribution(&mut init);
        init.into_iter().next().map(|(s, _)| s)
    };
    if let Some(s0) = start {
        let nodes = crate::policy_tree::evaluate::evaluation_nodes(f, &s0, horizon);
        l.time(
            "this heatmap",
            "horizon, samples_per_action x trees",
            cells * nodes * 1.0e-7 / crate::limits::SPEED_MARGIN,
        )?;
    }
    let sampler = TreeSampler::new(f, horizon, TreeDistribution::NodeUniform);
    let mut ev = Evaluator::new(f, horizon);
    let mut values = Vec::new();
    let mut actions = Vec::new();
    for a in 0..f.num_actions() {
        let c = [partition.key(), factor as u64, a as u64];
        let ts = draw_training_set(
            f,
            factor,
            a,
            samples,
            &mut stream(seed, Purpose::Figure, &c),
        );
        let base = stream_key(seed, Purpose::Trees, &c);
        let row: Vec<Vec<f64>> = ts
            .samples
            .iter()
            .map(|x| {
                (0..trees as u64)
                    .map(|t| {
                        ev.f(
                            &sampler.tree(mix64(base ^ mix64(t))),
                            x.reward,
                            x.obs,
                            &x.next,
                        )
                    })
                    .collect()
            })
            .collect();
        values.push(row);
        actions.push(f.action_name(a));
    }
    Ok(HeatmapData {
        partition: partition.clone(),
        factor,
        horizon,
        actions,
        samples_per_action: samples,
        trees,
        values,
    })
}
