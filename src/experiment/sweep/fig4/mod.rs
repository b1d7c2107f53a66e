//! # Figure 4's planner sweeps: Rock Sample against simulations, CDAP against pedestrians
//!
//! `analysis/NAME.json` (`fig4-rocksample`, `fig4-cdap`) defines a grid: every *series*
//! (domain and size, planner, tree and rollout knowledge, tree reuse) at every simulation
//! budget, and for CDAP at every pedestrian count, is a *point*: one `rademacher plan` run of
//! `trials` episodes, written to `results/NAME/<point>.json` after every finished trial
//! (resumable, shardable). Points run cheapest first (budget, then pedestrians), so an
//! interrupted sweep has its small points done.
//!
//! After every finished point the summary record `results/NAME.json`, the markdown table
//! `results/NAME.md` and the figure are rewritten from the point records. Rock Sample's figure
//! has a panel per domain and size with simulations on x; CDAP's a panel per budget with
//! pedestrians on x. A point's reference (Silver's POMCP, mean ± SE over its runs, from
//! the definition) is matched by domain, size, rollout and budget, and compared with the
//! combined standard error `sqrt(SE1^2 + SE2^2)`.

use super::paired::{self, Paired, PointTrials};
use super::{check_name, Context, LineSearch};
use crate::domains::rock_ceiling::full_information_ceiling;
use crate::domains::rock_sample::RockSample;
use crate::domains::spec::{CdapSpec, DomainName, PlanDomain};
use crate::error::{Error, Result};
use crate::experiment::plan::{self, PlanParams, PlanRecord};
use crate::experiment::runner::RunOptions;
use crate::io::{read_json, write_json_atomic, Header};
use crate::planner::{Budget, Deprivation, Filter, Knowledge, PlannerKind, Rollout, SearchParams};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

mod run;
mod series;
mod summary;

pub use run::*;
pub use series::*;
pub use summary::*;

/// The Rock Sample sweep's name, its definition's stem and its results' stem.
pub const NAME: &str = "fig4-rocksample";
/// The CDAP sweep's name.
pub const CDAP: &str = "fig4-cdap";
/// The scaling study's name: CDAP against pedestrians, drawn as times and memory.
pub const SCALING: &str = "scaling";
/// CDAP at equal decision time per step (`"budget": "ms"`).
pub const CDAP_TIME: &str = "fig4-cdap-time";
/// Rock Sample at equal decision time per step (`"budget": "ms"`): the DESPOT planners beside
/// POMCP's, whose simulation counts do not compare with DESPOT's trials.
pub const RS_TIME: &str = "fig4-rocksample-time";
/// The sweeps.
pub const SWEEPS: [&str; 5] = [NAME, CDAP, SCALING, CDAP_TIME, RS_TIME];

/// Whether a sweep's x axis is the number of pedestrians.
pub fn on_pedestrians(name: &str) -> bool {
    name == CDAP || name == SCALING || name == CDAP_TIME
}

/// Schema version of the summary record.
pub const SCHEMA_VERSION: u32 = 1;

/// A reference point: Silver's POMCP, as published in the issue that asked for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Domain.
    pub domain: DomainName,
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

/// What a definition's `sims` count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BudgetUnit {
    /// Simulations per step (the default).
    #[default]
    Sims,
    /// Milliseconds of decision time per step: `plan --time-ms`, the belief update charged
    /// to it ([`Budget::Time`]). POMCP then holds [`crate::planner::TIMED_PARTICLES`]
    /// particles.
    Ms,
}

impl BudgetUnit {
    fn is_sims(&self) -> bool {
        *self == BudgetUnit::Sims
    }

    /// `1000 sims` or `50 ms`.
    pub fn show(&self, x: u64) -> String {
        match self {
            BudgetUnit::Sims => format!("{x} sims"),
            BudgetUnit::Ms => format!("{x} ms"),
        }
    }

    /// The long form, for panel titles: `1000 simulations` or `50 ms per step`.
    pub fn long(&self, x: u64) -> String {
        match self {
            BudgetUnit::Sims => format!("{x} simulations"),
            BudgetUnit::Ms => format!("{x} ms per step"),
        }
    }
}

/// The reduced scale for `--quick`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig4Quick {
    /// Trials per point.
    pub trials: usize,
    /// Budgets.
    pub sims: Vec<u64>,
    /// CDAP: pedestrian counts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pedestrians: Vec<usize>,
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
    /// Budgets, in simulations per step, or under `"budget": "ms"` in milliseconds.
    pub sims: Vec<u64>,
    /// What `sims` counts (default: simulations).
    #[serde(default, skip_serializing_if = "BudgetUnit::is_sims")]
    pub budget: BudgetUnit,
    /// CDAP: pedestrian counts (x axis); empty for Rock Sample.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pedestrians: Vec<usize>,
    /// CDAP: sensor noise `(base, slope)` (default the standard 0.5, 0.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<(f64, f64)>,
    /// Discount.
    pub gamma: f64,
    /// UCB1 constant (the reference's: the reward range, 20).
    pub ucb: f64,
    /// Horizon accuracy (the depth and the episode length are `ceil(ln acc / ln gamma)`).
    pub accuracy: f64,
    /// The lines.
    pub series: Vec<Series>,
    /// The reference points.
    #[serde(default)]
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
    /// CDAP: pedestrians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pedestrians: Option<usize>,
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
    /// Mean belief-update time per real step (a measurement).
    #[serde(default)]
    pub update_seconds_per_step: f64,
    /// Mean planning time per real step (a measurement).
    #[serde(default)]
    pub seconds_per_step: f64,
    /// Mean of the belief's largest memory, in bytes.
    #[serde(default)]
    pub belief_bytes: f64,
    /// The matching reference, if any: `(mean - reference) / combined SE`.
    pub z_vs_reference: Option<f64>,
}

impl Fig4Point {
    /// The mean decision time per real step: planning plus the belief update.
    pub fn decision_seconds(&self) -> f64 {
        self.seconds_per_step + self.update_seconds_per_step
    }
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
    /// Rock Sample: each panel's full-information ceiling (exact; no policy beats it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ceilings: Vec<Ceiling>,
    /// Paired differences between points: OO-POMCP against POMCP, and (against simulations)
    /// each budget against the one before and the largest against the smallest.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub paired: Vec<Paired>,
}
