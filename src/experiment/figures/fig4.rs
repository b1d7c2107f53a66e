//! # Figure 4 on Rock Sample: return against simulations, with the reference runs
//!
//! `analysis/fig4-rocksample.json` defines a grid: every *series* (domain and size, planner,
//! tree and rollout knowledge, tree reuse) at every simulation budget is a *point*, one
//! `rademacher plan` run of `trials` episodes, written to
//! `results/fig4-rocksample/<point>.json` after every finished trial (resumable, shardable).
//! Points run cheapest budget first, so an interrupted sweep has its small budgets done.
//!
//! After every finished point the summary record `results/fig4-rocksample.json`, the markdown
//! table `results/fig4-rocksample.md` (the README's planner table) and the figure are rewritten
//! from the point records. A point's reference (Silver's POMCP, mean ± SE over its runs, from
//! the definition) is matched by domain, size, rollout and budget, and compared with the
//! combined standard error `sqrt(SE1^2 + SE2^2)`.

use super::{check_name, Context};
use crate::error::{Error, Result};
use crate::experiment::plan::{self, PlanDomain, PlanParams, PlanRecord};
use crate::experiment::runner::RunOptions;
use crate::io::{read_json, write_json_atomic, Header};
use crate::planner::{Budget, Knowledge, PlannerKind, Rollout, SearchParams};
use crate::plot::{render, Fig4Figure};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The figure's name, its definition's stem and its results' stem.
pub const NAME: &str = "fig4-rocksample";

/// Schema version of the summary record.
pub const SCHEMA_VERSION: u32 = 1;

/// One line of the figure: everything of a plan run but the budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Series {
    /// `rocksample` or `joint-rocksample`.
    pub domain: PlanDomain,
    /// Grid side and rocks.
    pub size: (usize, usize),
    /// The planner.
    pub planner: PlannerKind,
    /// Tree knowledge.
    pub tree: Knowledge,
    /// Rollout knowledge.
    pub rollout: Rollout,
    /// Keep the subtree under the real step (false: the reference's fresh tree every step).
    pub reuse: bool,
}

impl Series {
    /// `rs11-11-pomcp-legal-reuse`, and the like.
    pub fn stem(&self) -> String {
        let d = match self.domain {
            PlanDomain::JointRocksample => "jrs",
            _ => "rs",
        };
        let planner = match self.planner {
            PlannerKind::Pomcp => "pomcp",
            PlannerKind::OoPomcp => "oo-pomcp",
        };
        let k = |t: &str| t.to_string();
        let tree = match self.tree {
            Knowledge::Legal => String::new(),
            Knowledge::Pure => k("-tree-pure"),
            Knowledge::Smart => k("-tree-smart"),
        };
        format!(
            "{d}{}-{}-{planner}-{}{tree}-{}",
            self.size.0,
            self.size.1,
            rollout_name(self.rollout),
            if self.reuse { "reuse" } else { "noreuse" }
        )
    }

    /// A label for legends and tables.
    pub fn label(&self) -> String {
        let d = match self.domain {
            PlanDomain::JointRocksample => "Joint RS",
            _ => "RS",
        };
        let planner = match self.planner {
            PlannerKind::Pomcp => "POMCP",
            PlannerKind::OoPomcp => "OO-POMCP",
        };
        format!(
            "{d}({},{}) {planner}, {} rollout{}",
            self.size.0,
            self.size.1,
            rollout_name(self.rollout),
            if self.reuse { "" } else { ", no reuse" }
        )
    }

    /// The panel the series is drawn in, e.g. `RS(11,11)`.
    pub fn panel(&self) -> String {
        let d = match self.domain {
            PlanDomain::JointRocksample => "Joint RS",
            _ => "RS",
        };
        format!("{d}({},{})", self.size.0, self.size.1)
    }
}

fn rollout_name(r: Rollout) -> &'static str {
    match r {
        Rollout::Pure => "pure",
        Rollout::Legal => "legal",
        Rollout::Smart => "smart",
        Rollout::HiddenState => "hidden-state",
    }
}

/// A reference point: Silver's POMCP, as published in the issue that asked for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Domain.
    pub domain: PlanDomain,
    /// Grid side and rocks.
    pub size: (usize, usize),
    /// Rollout knowledge (`smart` is the reference's preferred actions).
    pub rollout: Rollout,
    /// Simulations per step.
    pub sims: u64,
    /// Mean discounted return.
    pub mean: f64,
    /// Its standard error.
    pub se: f64,
    /// Runs behind it.
    pub runs: usize,
}

/// The reduced scale for `--quick`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig4Quick {
    /// Trials per point.
    pub trials: usize,
    /// Budgets.
    pub sims: Vec<u64>,
}

/// The definition, `analysis/fig4-rocksample.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig4Def {
    /// Always `fig4-rocksample`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed.
    pub seed: u64,
    /// Trials per point.
    pub trials: usize,
    /// Simulation budgets.
    pub sims: Vec<u64>,
    /// Discount.
    pub gamma: f64,
    /// UCB1 constant (the reference's: the reward range, 20).
    pub ucb: f64,
    /// Horizon accuracy (the depth and the episode length are `ceil(ln acc / ln gamma)`).
    pub accuracy: f64,
    /// The lines.
    pub series: Vec<Series>,
    /// The reference points.
    pub reference: Vec<Reference>,
    /// The reduced scale.
    pub quick: Fig4Quick,
}

/// One point of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig4Point {
    /// Its series (an index into the definition's).
    pub series: usize,
    /// Simulations per step.
    pub sims: u64,
    /// The point's plan record, relative to the results folder.
    pub record: String,
    /// Trials finished, of `trials`.
    pub trials_done: usize,
    /// Trials wanted.
    pub trials: usize,
    /// Mean discounted return over the finished trials.
    pub mean: f64,
    /// Its standard error.
    pub se: f64,
    /// Mean episode length.
    pub steps_mean: f64,
    /// Mean simulations per second (a measurement, over both threads' trials).
    pub sims_per_second_mean: f64,
    /// POMCP's deprivation events over all trials.
    pub deprivations_total: usize,
    /// The matching reference, if any: `(mean - reference) / combined SE`.
    pub z_vs_reference: Option<f64>,
}

/// The summary record, `results/fig4-rocksample.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig4Record {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The definition it was made from.
    pub definition: Fig4Def,
    /// Whether every point has all its trials.
    pub complete: bool,
    /// The points run so far (at least one trial), in series then budget order.
    pub points: Vec<Fig4Point>,
}

impl Fig4Record {
    /// The reference matching a point, if the definition has one.
    pub fn reference_of(&self, p: &Fig4Point) -> Option<&Reference> {
        let s = &self.definition.series[p.series];
        self.definition.reference.iter().find(|r| {
            r.domain == s.domain && r.size == s.size && r.rollout == s.rollout && r.sims == p.sims
        })
    }

    /// The markdown table of the points, a row per point.
    pub fn table(&self) -> String {
        let mut out = String::from(
            "| series | sims | trials | discounted return | reference | z (combined SE) | steps | sims/s | deprivations |\n|---|---|---|---|---|---|---|---|---|\n",
        );
        for p in &self.points {
            let s = &self.definition.series[p.series];
            let reference = self
                .reference_of(p)
                .map_or("-".to_string(), |r| format!("{:.2} ± {:.2}", r.mean, r.se));
            let z = p.z_vs_reference.map_or("-".into(), |z| format!("{z:+.1}"));
            out += &format!(
                "| {} | {} | {}{} | {:.2} ± {:.2} | {reference} | {z} | {:.1} | {:.0} | {} |\n",
                s.label(),
                p.sims,
                p.trials_done,
                if p.trials_done < p.trials {
                    format!(" of {}", p.trials)
                } else {
                    String::new()
                },
                p.mean,
                p.se,
                p.steps_mean,
                p.sims_per_second_mean,
                p.deprivations_total
            );
        }
        out
    }
}

/// The plan parameters of one point.
pub fn point_params(def: &Fig4Def, s: &Series, sims: u64, trials: usize) -> PlanParams {
    let mut search = SearchParams::new(Budget::Sims(sims));
    search.ucb = def.ucb;
    search.accuracy = def.accuracy;
    search.tree = s.tree;
    search.rollout = s.rollout;
    search.reuse = s.reuse;
    PlanParams {
        domain: s.domain,
        size: Some(s.size),
        cdap: None,
        gamma: def.gamma,
        planner: s.planner,
        steps: search.depth_limit(def.gamma),
        search,
        trials,
    }
}

fn check_def(def: &Fig4Def) -> Result<()> {
    check_name(NAME, &def.figure)?;
    if def.series.is_empty() || def.sims.is_empty() {
        return Err(Error::invalid(
            format!("analysis/{NAME}.json"),
            "needs at least one series and one budget",
        ));
    }
    if let Some(s) = def.series.iter().find(|s| s.domain == PlanDomain::Tiger) {
        return Err(Error::invalid(
            format!("analysis/{NAME}.json"),
            format!(
                "series '{}' is on tiger: allowed rocksample, joint-rocksample",
                s.stem()
            ),
        ));
    }
    Ok(())
}

/// Run (or resume, or reuse) every point, cheapest budget first, rewriting the summary, the
/// table and the figure after each; returns the figure's files, or under `--shard` the
/// shard records written (and draws nothing).
pub fn make(ctx: &Context) -> Result<Vec<PathBuf>> {
    let def: Fig4Def = ctx.definition(NAME)?;
    check_def(&def)?;
    let (trials, budgets) = if ctx.quick {
        (def.quick.trials, def.quick.sims.clone())
    } else {
        (def.trials, def.sims.clone())
    };
    let dir = ctx.results().join(NAME);
    let mut order: Vec<(usize, u64)> = Vec::new();
    for &sims in &budgets {
        order.extend((0..def.series.len()).map(|i| (i, sims)));
    }
    order.sort_by_key(|&(i, sims)| (sims, i));
    let mut written = Vec::new();
    for &(i, sims) in &order {
        let s = &def.series[i];
        let params = point_params(&def, s, sims, trials);
        let file = match ctx.shard {
            Some(sh) => format!(
                "{}-{sims}.shard-{}-of-{}.json",
                s.stem(),
                sh.index,
                sh.count
            ),
            None => format!("{}-{sims}.json", s.stem()),
        };
        let path = dir.join(file);
        let previous = if !ctx.force && path.exists() {
            plan::load_record(&path)
                .ok()
                .filter(|r| r.params == params && r.header.seed == def.seed && r.shard == ctx.shard)
        } else {
            None
        };
        if previous.as_ref().is_none_or(|r| !r.complete) {
            if !ctx.quiet {
                eprintln!("{NAME}: {} at {sims} simulations", s.label());
            }
            plan::run(
                &params,
                def.seed,
                &RunOptions {
                    json: Some(&path),
                    resume: previous.as_ref(),
                    shard: ctx.shard,
                    quiet: ctx.quiet,
                },
            )?;
        }
        written.push(path);
        if ctx.shard.is_none() {
            redraw(ctx)?;
        }
    }
    if ctx.shard.is_some() {
        return Ok(written);
    }
    let (png, svg) = redraw(ctx)?;
    Ok(vec![png, svg])
}

/// Rewrite the summary, the table and the figure from the point records present (nothing is
/// run). A point's record is used if it was made from the current definition.
pub fn redraw(ctx: &Context) -> Result<(PathBuf, PathBuf)> {
    let def: Fig4Def = ctx.definition(NAME)?;
    check_def(&def)?;
    let (trials, budgets) = if ctx.quick {
        (def.quick.trials, def.quick.sims.clone())
    } else {
        (def.trials, def.sims.clone())
    };
    let dir = ctx.results().join(NAME);
    let mut points = Vec::new();
    let mut complete = true;
    for (i, s) in def.series.iter().enumerate() {
        for &sims in &budgets {
            let file = format!("{}-{sims}.json", s.stem());
            let params = point_params(&def, s, sims, trials);
            let rec: Option<PlanRecord> = dir
                .join(&file)
                .exists()
                .then(|| plan::load_record(&dir.join(&file)).ok())
                .flatten()
                .filter(|r| r.params == params && r.header.seed == def.seed && r.shard.is_none());
            let Some((rec, sum)) = rec.and_then(|r| r.summary.clone().map(|s| (r, s))) else {
                complete = false;
                continue;
            };
            complete &= rec.complete;
            points.push(Fig4Point {
                series: i,
                sims,
                record: format!("{NAME}/{file}"),
                trials_done: rec.units_done,
                trials,
                mean: sum.discounted_return_mean,
                se: sum.discounted_return_std_err,
                steps_mean: sum.steps_mean,
                sims_per_second_mean: sum.sims_per_second_mean,
                deprivations_total: sum.deprivations_total,
                z_vs_reference: None,
            });
        }
    }
    let mut record = Fig4Record {
        header: Header::new(NAME, SCHEMA_VERSION, def.seed),
        definition: def,
        complete,
        points,
    };
    let z: Vec<Option<f64>> = (record.points.iter())
        .map(|p| {
            record.reference_of(p).map(|r| {
                let se = (p.se * p.se + r.se * r.se).sqrt();
                (p.mean - r.mean) / se
            })
        })
        .collect();
    for (p, z) in record.points.iter_mut().zip(z) {
        p.z_vs_reference = z;
    }
    write_json_atomic(&ctx.results().join(format!("{NAME}.json")), &record)?;
    let table = ctx.results().join(format!("{NAME}.md"));
    std::fs::write(&table, record.table()).map_err(|source| Error::Io {
        path: table.display().to_string(),
        source,
    })?;
    render(&Fig4Figure { record: &record }, &ctx.figure_stem(NAME))
}

/// Read a summary record, checking its kind and schema version.
pub fn load_record(path: &std::path::Path) -> Result<Fig4Record> {
    let header = crate::io::read_header(path)?;
    header.expect(path, NAME, SCHEMA_VERSION)?;
    read_json(path, "a fig4-rocksample record")
}
