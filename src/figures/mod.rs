//! # Experiments behind the figures
//!
//! Each figure has one definition file, `analysis/NAME.json`, holding every parameter and the
//! seed. Running a figure runs its experiment, writes the result JSON under `analysis/results/`
//! and draws `figures/NAME.png` and `figures/NAME.svg` from that JSON alone.
//!
//! - A result that is complete and was made from the same definition is reused; an incomplete
//!   one (an interrupted run) is resumed; anything else is recomputed. `force` recomputes.
//! - `quick` runs the definition's reduced scale into `analysis/results/quick/` and
//!   `figures/quick/`, so a preview never overwrites the full-scale results.

pub mod fig4;
pub mod fig4_mos;
mod heatmap;

pub use heatmap::heatmap_data;

pub use crate::experiment::sweep::{check_name, Context};

use crate::domains::line_sense::{GenParams, RewardScale};
use crate::error::{Error, Result};
use crate::experiment::bound::{
    from_estimate, BoundParams, BoundRecord, SCHEMA_VERSION as BOUND_SCHEMA,
};
use crate::experiment::estimate::{
    self, generate_instances, EstimateParams, EstimateRecord, RunOptions, SupMode,
};
use crate::experiment::planner_error::{self, PlannerErrorParams, PlannerErrorRecord};
use crate::experiment::runner::{self};
use crate::experiment::validate::{self, ValidateParams, ValidateRecord};
use crate::experiment::DomainSpec;
use crate::io::{read_json, write_json_atomic, Header};
use crate::model::partition::Partition;
use crate::planner::PlannerKind;
use crate::plot::{
    render, BoundFigure, Fig2a, Heatmap, HeatmapData, PlannerErrorFigure, ValidateFigure,
};
use crate::policy_tree::TreeDistribution;
use crate::rademacher::SigmaMode;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The figures, in the order `all` makes them.
pub const FIGURES: [&str; 7] = [
    "fig2a",
    "fig2a-equal",
    "fig2b",
    "fig2c",
    "bound",
    "validate",
    "planner-error",
];

/// Figures that take hours and are made only by name, never by `all`.
pub const LONG_FIGURES: [&str; 9] = [
    fig4::NAME,
    fig4::CDAP,
    fig4::CDAP_TIME,
    fig4_mos::TIME,
    fig4::SCALING,
    fig4_mos::NAME,
    fig4_mos::SCALING,
    fig4_mos::UCB_SCAN,
    fig4_mos::UCB_SCAN_POMCP,
];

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

/// Figure 2b's or 2c's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeatmapDef {
    /// `fig2b` or `fig2c`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed.
    pub seed: u64,
    /// The factorisation drawn.
    pub partition: String,
    /// Its factor whose training sets are drawn.
    pub factor: usize,
    /// The sibling figure's factorisation, whose values the colour scales also cover.
    pub scale_with_partition: String,
    /// Horizon.
    pub horizon: usize,
    /// Samples per action.
    pub samples_per_action: usize,
    /// Random trees per sample.
    pub trees: usize,
    /// Which instance of the seed.
    pub instance: usize,
    /// Instance generation.
    pub generation: GenParams,
    /// Horizon for `--quick`.
    pub quick_horizon: usize,
}

/// The bound figure's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundDef {
    /// Always `bound`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The estimate it takes `R_hat` from: Figure 2a's result with this supremum mode.
    pub supremum: String,
    /// Horizon of the rows drawn.
    pub horizon: usize,
    /// Smallest `n`.
    pub n_min: u64,
    /// Largest `n`.
    pub n_max: u64,
    /// Points on the log grid.
    pub points: usize,
    /// Failure probability.
    pub delta: f64,
    /// Target error marked on the curves.
    pub target_error: f64,
    /// Horizon for `--quick` (Figure 2a's quick horizons must include it).
    pub quick_horizon: usize,
}

/// The validation figure's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidateDef {
    /// Always `validate`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed (the instance is instance 0 of it).
    pub seed: u64,
    /// Sample sizes.
    pub ns: Vec<usize>,
    /// Trials.
    pub trials: usize,
    /// Failure probability.
    pub delta: f64,
    /// Horizon.
    pub horizon: usize,
    /// Factor counts.
    pub factors: Vec<usize>,
    /// Sign draws for the bounds' `R_hat`.
    pub sigma_draws: usize,
    /// Node cap.
    pub max_nodes: u64,
    /// Instance generation.
    pub generation: GenParams,
    /// `ns` for `--quick`.
    pub quick_ns: Vec<usize>,
    /// Trials for `--quick`.
    pub quick_trials: usize,
}

/// The planner-error figure's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerErrorDef {
    /// Always `planner-error`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed (the instance is instance 0 of it).
    pub seed: u64,
    /// The planners.
    pub planners: Vec<PlannerKind>,
    /// Simulation counts.
    pub ns: Vec<usize>,
    /// Trials.
    pub trials: usize,
    /// Depth after the root action.
    pub horizon: usize,
    /// UCB constant.
    pub ucb: f64,
    /// Failure probability of the bounds.
    pub delta: f64,
    /// Sign draws for the bounds' `R_hat`.
    pub sigma_draws: usize,
    /// Real steps before the check (0 is the prior).
    pub steps: Vec<usize>,
    /// Largest `n` at which the joint-class forms are computed.
    pub max_joint_n: usize,
    /// Instance generation.
    pub generation: GenParams,
    /// `ns` for `--quick`.
    pub quick_ns: Vec<usize>,
    /// Trials for `--quick`.
    pub quick_trials: usize,
}

/// Compute (or reuse) the planner-error record.
pub fn planner_error_record(ctx: &Context) -> Result<PlannerErrorRecord> {
    let def: PlannerErrorDef = ctx.definition("planner-error")?;
    check_name("planner-error", &def.figure)?;
    let params = PlannerErrorParams {
        planners: def.planners.clone(),
        ns: if ctx.quick {
            def.quick_ns.clone()
        } else {
            def.ns.clone()
        },
        trials: if ctx.quick {
            def.quick_trials
        } else {
            def.trials
        },
        horizon: def.horizon,
        ucb: def.ucb,
        delta: def.delta,
        sigma_draws: def.sigma_draws,
        steps: def.steps.clone(),
        max_joint_n: def.max_joint_n,
    };
    let inst = DomainSpec::Toy(generate_instances(&def.generation, 1, def.seed)?.remove(0));
    let path = ctx.results().join("planner-error.json");
    if !ctx.force && path.exists() {
        if let Ok(r) = read_json::<PlannerErrorRecord>(&path, "a planner-error record") {
            if r.params == params && r.header.seed == def.seed && r.instance == inst {
                return Ok(r);
            }
        }
    }
    let rec = planner_error::run(&params, &inst, def.seed)?;
    write_json_atomic(&path, &rec)?;
    Ok(rec)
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
fn estimate_at(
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
    let same = prev
        .as_ref()
        .filter(|r| r.params == *params && r.header.seed == seed);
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

const SAMPLED: SupMode = SupMode::Sampled {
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

/// Draw Figure 2a from records.
pub fn draw_fig2a(records: &[EstimateRecord], stem: &Path) -> Result<(PathBuf, PathBuf)> {
    let labelled: Vec<(EstimateRecord, Option<String>)> =
        records.iter().map(|r| (r.clone(), None)).collect();
    draw_fig2a_labelled(&labelled, stem)
}

/// [`draw_fig2a`], each panel's title marked with its record's partial label, if any.
pub fn draw_fig2a_labelled(
    records: &[(EstimateRecord, Option<String>)],
    stem: &Path,
) -> Result<(PathBuf, PathBuf)> {
    use crate::experiment::normalise::{normalisation_table, NormalisationRow};
    use crate::plot::{Fig2aColumn, Fig2aLine as Line};
    let columns = records
        .iter()
        .map(|(r, partial)| {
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
            let table = normalisation_table(r)?;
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

/// A heatmap result: the grid drawn and the sibling's grid for the shared colour scales.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatmapRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The definition it was made from.
    pub definition: HeatmapDef,
    /// Reduced scale.
    pub quick: bool,
    /// The grid drawn.
    pub data: HeatmapData,
    /// The sibling's grid.
    pub scale_with: HeatmapData,
    /// F4's reading over many instances: the spread per unit of reward range.
    #[serde(default)]
    pub scale_summary: Option<ScaleSummary>,
}

/// Instances in [`ScaleSummary`].
pub const SCALE_SUMMARY_INSTANCES: usize = 20;

/// The mean spread of `f_pi(x)` over trees (as drawn) divided by the factor's one-step reward
/// range, for the drawn grid's model and its sibling's, on each of the first
/// [`SCALE_SUMMARY_INSTANCES`] instances of the definition's seed (REPORT F4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaleSummary {
    /// Instances.
    pub instances: usize,
    /// The drawn grid's partition and factor.
    pub partition: Partition,
    /// The sibling's partition (factor 0).
    pub scale_with_partition: Partition,
    /// Per instance: (drawn, sibling) normalised mean spreads.
    pub per_instance: Vec<(f64, f64)>,
    /// Their means.
    pub mean: (f64, f64),
    /// Mean and standard error of the paired difference sibling - drawn.
    pub difference: (f64, f64),
    /// `difference.0 / difference.1`.
    pub z: f64,
    /// Instances where the sibling's is larger.
    pub sibling_larger: usize,
}

fn scale_summary(def: &HeatmapDef, horizon: usize) -> Result<ScaleSummary> {
    use crate::model::{Explicit, Factored};
    let n = def.generation.objects;
    let (part, sib) = (
        Partition::parse(&def.partition, n)?,
        Partition::parse(&def.scale_with_partition, n)?,
    );
    let insts = generate_instances(&def.generation, SCALE_SUMMARY_INSTANCES, def.seed)?;
    let per_instance = insts
        .iter()
        .map(|i| {
            let spread = |p: &Partition, factor: usize| -> Result<f64> {
                let m = std::sync::Arc::new(i.clone()).factored(p)?;
                let (lo, hi) = m.factors()[factor].reward_bounds();
                let d = heatmap_data(
                    i,
                    p,
                    factor,
                    horizon,
                    def.samples_per_action,
                    def.trees,
                    def.seed,
                )?;
                Ok(d.sd_mean() / (hi - lo))
            };
            Ok((spread(&part, def.factor)?, spread(&sib, 0)?))
        })
        .collect::<Result<Vec<(f64, f64)>>>()?;
    let k = per_instance.len() as f64;
    let mean = (
        per_instance.iter().map(|x| x.0).sum::<f64>() / k,
        per_instance.iter().map(|x| x.1).sum::<f64>() / k,
    );
    let difference = crate::stats::mean_se(per_instance.iter().map(|x| x.1 - x.0));
    Ok(ScaleSummary {
        instances: per_instance.len(),
        partition: part,
        scale_with_partition: sib,
        sibling_larger: per_instance.iter().filter(|x| x.1 > x.0).count(),
        z: difference.0 / difference.1,
        mean,
        difference,
        per_instance,
    })
}

/// Compute (or reuse) a heatmap record.
pub fn heatmap_record(name: &str, ctx: &Context) -> Result<HeatmapRecord> {
    let def: HeatmapDef = ctx.definition(name)?;
    check_name(name, &def.figure)?;
    let path = ctx.results().join(format!("{name}.json"));
    if !ctx.force && path.exists() {
        if let Ok(r) = read_json::<HeatmapRecord>(&path, "a heatmap record") {
            if r.definition == def && r.quick == ctx.quick && r.scale_summary.is_some() {
                return Ok(r);
            }
        }
    }
    let horizon = if ctx.quick {
        def.quick_horizon
    } else {
        def.horizon
    };
    let n = def.generation.objects;
    let inst = generate_instances(&def.generation, def.instance + 1, def.seed)?
        .pop()
        .expect("instance + 1 >= 1");
    let grid = |p: &str, factor: usize| -> Result<HeatmapData> {
        heatmap_data(
            &inst,
            &Partition::parse(p, n)?,
            factor,
            horizon,
            def.samples_per_action,
            def.trees,
            def.seed,
        )
    };
    let record = HeatmapRecord {
        header: Header::new("heatmap", 1, def.seed),
        quick: ctx.quick,
        data: grid(&def.partition, def.factor)?,
        scale_with: grid(&def.scale_with_partition, 0)?,
        scale_summary: Some(scale_summary(&def, horizon)?),
        definition: def,
    };
    write_json_atomic(&path, &record)?;
    Ok(record)
}

/// Draw Figure 2b/2c from a heatmap record.
pub fn draw_heatmap(r: &HeatmapRecord, stem: &Path) -> Result<(PathBuf, PathBuf)> {
    let d = &r.data;
    let kind = if d.partition.len() == 1 {
        "unfactored".to_string()
    } else if d.partition.len() == d.partition.objects() {
        "fully factored".to_string()
    } else {
        format!("|C| = {}", d.partition.len())
    };
    let title = format!(
        "f_pi(x) at H = {}, {kind} model ({}), factor {}: {} samples per action, {} random trees",
        d.horizon, d.partition, d.factor, d.samples_per_action, d.trees
    );
    render(
        &Heatmap {
            title,
            data: d,
            scale_with: vec![&r.scale_with],
        },
        stem,
    )
}

/// Compute the bound record from Figure 2a's result.
pub fn bound_record(ctx: &Context) -> Result<BoundRecord> {
    let def: BoundDef = ctx.definition("bound")?;
    check_name("bound", &def.figure)?;

    if def.n_min == 0 || def.n_max <= def.n_min || def.points < 2 {
        return Err(Error::invalid(
            "analysis/bound.json",
            "needs 1 <= n_min < n_max and points >= 2",
        ));
    }
    // n is drawn on a log axis and computed in f64: beyond 2^53 neither is exact.
    if def.n_max > 9_000_000_000_000_000 {
        return Err(Error::range(
            "n_max in analysis/bound.json",
            def.n_max,
            "n_min < n_max <= 9e15 (exact integers in f64)",
        ));
    }
    crate::limits::Limits::current().memory(
        "the bound figure",
        "points in analysis/bound.json",
        def.points as f64 * 4096.0,
    )?;
    let (sampled, exact) = fig2a_records(ctx)?;
    let source = match def.supremum.as_str() {
        "exact" => exact,
        "sampled" => sampled,
        other => {
            return Err(Error::range(
                "supremum in analysis/bound.json",
                other,
                "\"exact\" or \"sampled\"",
            ))
        }
    };
    let (a, b) = ((def.n_min as f64).ln(), (def.n_max as f64).ln());
    let mut ns: Vec<u64> = (0..def.points)
        .map(|i| {
            (a + (b - a) * i as f64 / (def.points - 1) as f64)
                .exp()
                .round() as u64
        })
        .collect();
    ns.dedup();
    let params = BoundParams {
        ns,
        delta: def.delta,
        target_error: Some(def.target_error),
        horizon: Some(if ctx.quick {
            def.quick_horizon
        } else {
            def.horizon
        }),
        count_agent_cell: false,
        from: Some(format!("fig2a-{}.json", def.supremum)),
        numbers: None,
    };
    let rows = from_estimate(&source, &params)?;
    let record = BoundRecord {
        header: Header::new("bound", BOUND_SCHEMA, source.header.seed),
        params,
        labels: Default::default(),
        rows,
    };
    write_json_atomic(&ctx.results().join("bound.json"), &record)?;
    Ok(record)
}

/// Compute (or reuse, or resume) the validation record.
pub fn validate_record(ctx: &Context) -> Result<ValidateRecord> {
    let def: ValidateDef = ctx.definition("validate")?;
    check_name("validate", &def.figure)?;
    let n = def.generation.objects;
    let params = ValidateParams {
        ns: if ctx.quick {
            def.quick_ns.clone()
        } else {
            def.ns.clone()
        },
        trials: if ctx.quick {
            def.quick_trials
        } else {
            def.trials
        },
        delta: def.delta,
        horizon: def.horizon,
        partitions: def
            .factors
            .iter()
            .map(|&m| Partition::canonical(n, m))
            .collect::<Result<_>>()?,
        sigma_draws: def.sigma_draws,
        count_agent_cell: false,
        max_nodes: def.max_nodes,
        instance_file: None,
    };
    let inst = DomainSpec::Toy(generate_instances(&def.generation, 1, def.seed)?.remove(0));
    let path = ctx.sweep_result("validate");
    let prev = if path.exists() {
        validate::load_record(&path).ok()
    } else {
        None
    };
    let same =
        prev.filter(|r| r.params == params && r.header.seed == def.seed && r.instance == inst);
    if let Some(r) = same.as_ref().filter(|r| r.complete && !ctx.force) {
        return Ok(r.clone());
    }
    let resume = same.filter(|_| !ctx.force);
    validate::run(
        &params,
        &inst,
        def.seed,
        &runner::RunOptions {
            json: Some(&path),
            resume: resume.as_ref(),
            shard: ctx.shard,
            quiet: ctx.quiet,
        },
    )
}

/// The figures whose sweeps shard (the others are drawn from these results, or run in
/// seconds).
pub const SHARDED: [&str; 3] = ["fig2a", "fig2a-equal", "validate"];

/// Run one shard (`ctx.shard`) of a figure's sweeps, drawing nothing; returns the result files
/// written, for `rademacher merge`.
pub fn run_shard(name: &str, ctx: &Context) -> Result<Vec<PathBuf>> {
    match name {
        "fig2a" | "fig2a-equal" => {
            fig2a_like_records(name, ctx)?;
            Ok(vec![
                ctx.sweep_result(&format!("{name}-sampled")),
                ctx.sweep_result(&format!("{name}-exact")),
            ])
        }
        "validate" => {
            validate_record(ctx)?;
            Ok(vec![ctx.sweep_result("validate")])
        }
        n if fig4::SWEEPS.contains(&n) => fig4::make(n, ctx),
        n if fig4_mos::SWEEPS.contains(&n) => fig4_mos::make(n, ctx),
        other => Err(Error::invalid(
            "--shard",
            format!(
                "figure {other} has no sweep to shard: allowed {}, {} (merge their shards, then run the rest unsharded)",
                SHARDED.join(", "),
                LONG_FIGURES.join(", ")
            ),
        )),
    }
}

/// Make one figure (its experiment, result and drawing); returns the files drawn.
pub fn make(name: &str, ctx: &Context) -> Result<(PathBuf, PathBuf)> {
    let stem = ctx.figure_stem(name);
    match name {
        "fig2a" | "fig2a-equal" => {
            let (s, e) = fig2a_like_records(name, ctx)?;
            let norm =
                crate::experiment::normalise::normalisation_record(name, &[s.clone(), e.clone()])?;
            write_json_atomic(
                &ctx.results().join(format!("{name}-normalised.json")),
                &norm,
            )?;
            draw_fig2a(&[s, e], &stem)
        }
        "fig2b" | "fig2c" => draw_heatmap(&heatmap_record(name, ctx)?, &stem),
        "bound" => render(
            &BoundFigure {
                record: &bound_record(ctx)?,
            },
            &stem,
        ),
        "validate" => draw_validate(&validate_record(ctx)?, &stem),
        "planner-error" => render(
            &PlannerErrorFigure {
                record: &planner_error_record(ctx)?,
            },
            &stem,
        ),
        n if fig4::SWEEPS.contains(&n) => {
            let files = fig4::make(n, ctx)?;
            Ok((files[0].clone(), files[1].clone()))
        }
        n if fig4_mos::SWEEPS.contains(&n) => {
            let files = fig4_mos::make(n, ctx)?;
            Ok((files[0].clone(), files[1].clone()))
        }
        other => Err(Error::range(
            "figure",
            other,
            format!("one of {}, all", FIGURES.join(", ")),
        )),
    }
}

/// The validation figure at `stem`, and beside it the calibration figure (exceedance of
/// `c x bound` against `c`) at `stem` + `-calibration`.
fn draw_validate(rec: &ValidateRecord, stem: &Path) -> Result<(PathBuf, PathBuf)> {
    let mut cal = stem.as_os_str().to_owned();
    cal.push("-calibration");
    render(
        &crate::plot::CalibrationFigure { record: rec },
        Path::new(&cal),
    )?;
    render(&ValidateFigure { record: rec }, stem)
}

/// Redraw a figure from existing result files, without computing anything.
pub fn redraw(name: &str, from: &[PathBuf], ctx: &Context) -> Result<(PathBuf, PathBuf)> {
    let stem = ctx.figure_stem(name);
    let one = || -> Result<&PathBuf> {
        match from {
            [p] => Ok(p),
            _ => Err(Error::invalid(
                "--from",
                format!("figure {name} takes one result file, {} given", from.len()),
            )),
        }
    };
    match name {
        "fig2a" | "fig2a-equal" => {
            if from.is_empty() || from.len() > 2 {
                return Err(Error::invalid(
                    "--from",
                    format!("{name} takes one or two estimate records (sampled, exact)"),
                ));
            }
            let recs = from
                .iter()
                .map(|p| {
                    let rec = estimate::load_record(p)?;
                    let exp = estimate::EstimateRun::of_record(&rec)?;
                    let what = format!("--from {}", p.display());
                    let cov = runner::check_input(&exp, &rec, &what, ctx.allow_partial)?;
                    Ok((rec, cov.partial_label()))
                })
                .collect::<Result<Vec<_>>>()?;
            draw_fig2a_labelled(&recs, &stem)
        }
        "fig2b" | "fig2c" => {
            let p = one()?;
            let header = crate::io::read_header(p)?;
            header.expect(p, "heatmap", 1)?;
            draw_heatmap(&read_json(p, "a heatmap record")?, &stem)
        }
        "bound" => {
            let p = one()?;
            let header = crate::io::read_header(p)?;
            header.expect(p, "bound", BOUND_SCHEMA)?;
            render(
                &BoundFigure {
                    record: &read_json(p, "a bound record")?,
                },
                &stem,
            )
        }
        "validate" => {
            let p = one()?;
            let rec = validate::load_record(p)?;
            let exp = validate::ValidateRun::of_record(&rec)?;
            runner::check_input(&exp, &rec, &format!("--from {}", p.display()), false)?;
            draw_validate(&rec, &stem)
        }
        "planner-error" => {
            let p = one()?;
            let header = crate::io::read_header(p)?;
            header.expect(p, "planner-error", planner_error::SCHEMA_VERSION)?;
            render(
                &PlannerErrorFigure {
                    record: &read_json(p, "a planner-error record")?,
                },
                &stem,
            )
        }
        other => Err(Error::range(
            "figure",
            other,
            format!("one of {}", FIGURES.join(", ")),
        )),
    }
}
