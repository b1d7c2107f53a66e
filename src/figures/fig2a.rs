//! Figure 2a (and its equal-range variant): the definition, the two estimate records and the drawing.

use super::*;
use crate::experiment::normalise::{normalisation_table, NormalisationTable};

/// Figure 2a's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig2aDef {
    /// Always `fig2a`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed.
    pub seed: u64,
    /// `k`.
    pub samples: usize,
    /// `S`.
    pub sigma_draws: usize,
    /// `P` (sampled supremum).
    pub trees: usize,
    /// Instances.
    pub instances: usize,
    /// Horizons.
    pub horizons: Vec<usize>,
    /// Factor counts (canonical partitions).
    pub factors: Vec<usize>,
    /// Node cap of the exact supremum.
    pub max_nodes: u64,
    /// Instance generation.
    pub generation: GenParams,
    /// How the factors share the reward (the paper's split unless given).
    #[serde(default)]
    pub reward_scale: RewardScale,
    /// The reduced scale for `--quick`.
    pub quick: Fig2aQuick,
}

/// Figure 2a's reduced scale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig2aQuick {
    /// Instances.
    pub instances: usize,
    /// `S`.
    pub sigma_draws: usize,
    /// `P`.
    pub trees: usize,
    /// Horizons.
    pub horizons: Vec<usize>,
}

/// The estimate parameters of Figure 2a for one supremum mode.
pub fn fig2a_params(def: &Fig2aDef, sup: SupMode, quick: bool) -> Result<EstimateParams> {
    let (instances, draws, trees, horizons) = if quick {
        (
            def.quick.instances,
            def.quick.sigma_draws,
            def.quick.trees,
            def.quick.horizons.clone(),
        )
    } else {
        (
            def.instances,
            def.sigma_draws,
            def.trees,
            def.horizons.clone(),
        )
    };
    let sup = match sup {
        SupMode::Sampled { distribution, .. } => SupMode::Sampled {
            trees,
            distribution,
        },
        other => other,
    };
    Ok(EstimateParams {
        samples: def.samples,
        sigma: SigmaMode::MonteCarlo { draws },
        sup,
        horizons,
        partitions: def
            .factors
            .iter()
            .map(|&m| Partition::canonical(def.generation.objects, m))
            .collect::<Result<_>>()?,
        instances,
        generation: Some(def.generation.clone()),
        instance_file: None,
        reward_scale: def.reward_scale,
    })
}

/// Run (or reuse, or resume) one estimate record at `path`.
pub(crate) fn estimate_at(
    params: &EstimateParams,
    seed: u64,
    path: &Path,
    ctx: &Context,
) -> Result<EstimateRecord> {
    let prev = if path.exists() {
        estimate::load_record(path).ok()
    } else {
        None
    };
    let same = prev.as_ref().filter(|r| {
        r.params == *params && r.header.seed == seed && crate::io::is_current(path, *r)
    });
    if let Some(r) = same.filter(|r| r.complete && !ctx.force) {
        return Ok(r.clone());
    }
    let gen = params.generation.clone().unwrap_or_default();
    let instances = generate_instances(&gen, params.instances, seed)?;
    let opts = RunOptions {
        json: Some(path),
        resume: same.filter(|_| !ctx.force),
        shard: ctx.shard,
        quiet: ctx.quiet,
    };
    estimate::run(params, &instances, seed, &opts)
}

pub(crate) const SAMPLED: SupMode = SupMode::Sampled {
    trees: 0,
    distribution: TreeDistribution::NodeUniform,
};

/// Figure 2a's two records (sampled, exact), computed or reused.
pub fn fig2a_records(ctx: &Context) -> Result<(EstimateRecord, EstimateRecord)> {
    fig2a_like_records("fig2a", ctx)
}

/// The two records (sampled, exact) of `fig2a` or of its equal-range variant `fig2a-equal`,
/// written to `<name>-sampled.json` and `<name>-exact.json`.
pub fn fig2a_like_records(name: &str, ctx: &Context) -> Result<(EstimateRecord, EstimateRecord)> {
    let def: Fig2aDef = ctx.definition(name)?;
    check_name(name, &def.figure)?;
    let sampled = estimate_at(
        &fig2a_params(&def, SAMPLED, ctx.quick)?,
        def.seed,
        &ctx.sweep_result(&format!("{name}-sampled")),
        ctx,
    )?;
    let exact = estimate_at(
        &fig2a_params(
            &def,
            SupMode::Exact {
                max_nodes: def.max_nodes,
            },
            ctx.quick,
        )?,
        def.seed,
        &ctx.sweep_result(&format!("{name}-exact")),
        ctx,
    )?;
    Ok((sampled, exact))
}

/// Draw Figure 2a from records and their normalisation tables (in the same order).
pub fn draw_fig2a(
    records: &[EstimateRecord],
    tables: &[NormalisationTable],
    stem: &Path,
) -> Result<(PathBuf, PathBuf)> {
    let columns: Vec<_> = records
        .iter()
        .zip(tables)
        .map(|(r, t)| (r, None, t))
        .collect();
    draw_columns(&columns, stem)
}

/// [`draw_fig2a`], each panel's title marked with its record's partial label, if any, and the
/// tables computed here.
pub fn draw_fig2a_labelled(
    records: &[(EstimateRecord, Option<String>)],
    stem: &Path,
) -> Result<(PathBuf, PathBuf)> {
    let tables = records
        .iter()
        .map(|(r, _)| normalisation_table(r))
        .collect::<Result<Vec<_>>>()?;
    let columns: Vec<_> = records
        .iter()
        .zip(&tables)
        .map(|((r, label), t)| (r, label.as_deref(), t))
        .collect();
    draw_columns(&columns, stem)
}

/// One column per `(record, partial label, its normalisation table)`.
fn draw_columns(
    records: &[(&EstimateRecord, Option<&str>, &NormalisationTable)],
    stem: &Path,
) -> Result<(PathBuf, PathBuf)> {
    use crate::experiment::normalise::NormalisationRow;
    use crate::plot::{Fig2aColumn, Fig2aLine as Line};
    let columns = records
        .iter()
        .map(|&(r, partial, table)| {
            let title = match r.params.sup {
                SupMode::Sampled { trees, .. } => {
                    format!("sampled supremum (max over {trees} random trees)")
                }
                SupMode::Exact { .. } => "exact supremum (all policy trees)".to_string(),
            };
            let title = match partial {
                Some(label) => format!("{title} [{label}]"),
                None => title,
            };
            let lines = |pick: fn(&NormalisationRow) -> (f64, f64)| -> Vec<Line> {
                r.params
                    .partitions
                    .iter()
                    .map(|p| {
                        let pts = table
                            .rows
                            .iter()
                            .filter(|row| &row.partition == p)
                            .map(|row| {
                                let (m, se) = pick(row);
                                (row.horizon, m, se)
                            })
                            .collect();
                        (p.clone(), pts)
                    })
                    .collect()
            };
            let raw = r
                .params
                .partitions
                .iter()
                .map(|p| {
                    let pts = r
                        .summary
                        .iter()
                        .filter(|s| &s.partition == p)
                        .map(|s| (s.horizon, s.r_hat_max_mean, s.std_err))
                        .collect();
                    (p.clone(), pts)
                })
                .collect();
            Ok(Fig2aColumn {
                title,
                h_max: r.params.horizons.iter().copied().max().unwrap_or(0),
                raw,
                by_range: lines(|row| (row.range_max.mean, row.range_max.std_err)),
                by_sd: lines(|row| (row.sd_max.mean, row.sd_max.std_err)),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    render(&Fig2a { columns }, stem)
}

/// The units of `name`'s two sweeps at the scale in use, `[sampled, exact]`: instances x
/// factorisations x horizons each.
pub fn fig2a_units(name: &str, ctx: &Context) -> Result<[usize; 2]> {
    let def: Fig2aDef = ctx.definition(name)?;
    check_name(name, &def.figure)?;
    let units = |p: EstimateParams| p.instances * p.partitions.len() * p.horizons.len();
    let exact = SupMode::Exact {
        max_nodes: def.max_nodes,
    };
    Ok([
        units(fig2a_params(&def, SAMPLED, ctx.quick)?),
        units(fig2a_params(&def, exact, ctx.quick)?),
    ])
}
