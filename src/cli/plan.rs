//! `rademacher plan`: POMCP or OO-POMCP on Tiger, Rock Sample or Joint Rock Sample.

use super::args::{count, number, seed};
use crate::domains::rock_sample::RockSample;
use crate::domains::tiger::Tiger;
use crate::io::{write_json_atomic, Header};
use crate::model::{Explicit, ObjectFactored};
use crate::planner::episode::{run_trials, TrialResult};
use crate::planner::{Budget, PlannerKind, SearchParams};
use crate::stats::mean_se;
use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Duration;

/// Schema version of plan records.
pub const SCHEMA_VERSION: u32 = 1;

/// The domains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DomainArg {
    /// Tiger.
    Tiger,
    /// Rock Sample RS(m, n).
    Rocksample,
    /// Joint Rock Sample: one check reads every rock.
    JointRocksample,
}

/// The planners.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PlannerArg {
    /// Particle beliefs in the tree.
    Pomcp,
    /// A factored exact belief, tracked apart from the search.
    OoPomcp,
}

impl PlannerArg {
    /// The library's planner.
    pub fn kind(self) -> PlannerKind {
        match self {
            PlannerArg::Pomcp => PlannerKind::Pomcp,
            PlannerArg::OoPomcp => PlannerKind::OoPomcp,
        }
    }
}

/// Rollout policies.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RolloutArg {
    /// Uniformly random legal actions.
    Uniform,
    /// The domain's preferred actions (Rock Sample: sample a good rock, else go east).
    Preferred,
}

/// Arguments of `rademacher plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The domain.
    #[arg(long, value_enum)]
    pub domain: DomainArg,
    /// Rock Sample's grid side and rock count, `m,n` [default: 11,11].
    #[arg(long, value_name = "M,N")]
    pub size: Option<String>,
    /// The planner.
    #[arg(long, value_enum)]
    pub planner: PlannerArg,
    /// Simulations per step.
    #[arg(long, value_parser = count, allow_negative_numbers = true, conflicts_with = "time_ms")]
    pub sims: Option<usize>,
    /// Planning time per step in milliseconds (instead of --sims).
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub time_ms: Option<usize>,
    /// Largest simulation depth [default: Tiger 3, Rock Sample 30].
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub max_depth: Option<usize>,
    /// UCB1 exploration constant [default: the domain's reward range].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub ucb: Option<f64>,
    /// Rollout policy: uniform, or the domain's preferred actions.
    #[arg(long, value_enum, default_value = "uniform")]
    pub rollout: RolloutArg,
    /// Discount gamma in [0, 1).
    #[arg(long, default_value_t = 0.95, value_parser = number, allow_negative_numbers = true)]
    pub gamma: f64,
    /// POMCP's initial particles.
    #[arg(long, default_value_t = 1000, value_parser = count, allow_negative_numbers = true)]
    pub particles: usize,
    /// Most real steps per episode [default: Tiger 100, Rock Sample 200].
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub steps: Option<usize>,
    /// Episodes.
    #[arg(long, default_value_t = 100, value_parser = count, allow_negative_numbers = true)]
    pub trials: usize,
    /// Master seed (also the random Rock Sample layout's).
    #[arg(long, default_value_t = 1, value_parser = seed)]
    pub seed: u64,
    /// Write the JSON record to FILE (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

#[derive(Debug, Serialize)]
struct PlanParams {
    domain: DomainArg,
    size: Option<(usize, usize)>,
    planner: PlannerKind,
    search: SearchParams,
    steps: usize,
    trials: usize,
}

#[derive(Debug, Serialize)]
struct PlanSummary {
    discounted_return_mean: f64,
    discounted_return_std_err: f64,
    undiscounted_return_mean: f64,
    steps_mean: f64,
    seconds_per_step_mean: f64,
    sims_per_second_mean: f64,
    deprivations_total: usize,
    fallbacks_total: usize,
}

#[derive(Debug, Serialize)]
struct PlanRecord {
    #[serde(flatten)]
    header: Header,
    params: PlanParams,
    summary: PlanSummary,
    trials: Vec<TrialResult>,
}

fn parse_size(text: &str) -> Result<(usize, usize)> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [m, n] => match (m.parse::<usize>(), n.parse::<usize>()) {
            (Ok(m), Ok(n)) => Ok((m, n)),
            _ => bail!("--size '{text}' is not M,N: allowed two whole numbers, grid side and rocks, like 11,11"),
        },
        _ => bail!("--size '{text}' is not M,N: allowed two whole numbers, grid side and rocks, like 11,11"),
    }
}

/// Run `rademacher plan`.
pub fn run(a: PlanArgs) -> Result<()> {
    let budget = match (a.sims, a.time_ms) {
        (_, Some(t)) => Budget::Time(Duration::from_millis(t as u64)),
        (s, None) => Budget::Sims(s.unwrap_or(1000) as u64),
    };
    let kind = a.planner.kind();
    match a.domain {
        DomainArg::Tiger => {
            if a.size.is_some() {
                bail!("--size applies to rocksample and joint-rocksample, not tiger");
            }
            let m = Tiger {
                gamma: a.gamma,
                ..Tiger::default()
            };
            go(&m, &a, kind, budget, None, (100, 3))
        }
        DomainArg::Rocksample | DomainArg::JointRocksample => {
            let (size, rocks) = parse_size(a.size.as_deref().unwrap_or("11,11"))?;
            let mut m =
                RockSample::new(size, rocks, a.domain == DomainArg::JointRocksample, a.seed)?;
            m.set_gamma(a.gamma)?;
            go(
                &m.joint_model(),
                &a,
                kind,
                budget,
                Some((size, rocks)),
                (200, 30),
            )
        }
    }
}

fn go<M: ObjectFactored + Explicit>(
    m: &M,
    a: &PlanArgs,
    kind: PlannerKind,
    budget: Budget,
    size: Option<(usize, usize)>,
    (default_steps, default_depth): (usize, usize),
) -> Result<()> {
    let (lo, hi) = m.reward_bounds();
    let mut search = SearchParams::new(budget);
    search.ucb = a.ucb.unwrap_or(hi - lo);
    // Tiger's uniform rollouts open a door two times in three (-100 half the time), so deep
    // rollouts drown the tree's estimates; a short horizon is the usual remedy.
    search.max_depth = a.max_depth.unwrap_or(default_depth);
    search.gamma = a.gamma;
    search.particles = a.particles;
    search.rollout = match a.rollout {
        RolloutArg::Uniform => crate::planner::Rollout::Uniform,
        RolloutArg::Preferred => crate::planner::Rollout::Preferred,
    };
    search.validate()?;
    let steps = a.steps.unwrap_or(default_steps);
    if steps == 0 {
        bail!("--steps = 0 is out of range: allowed at least 1");
    }
    let trials = run_trials(m, kind, &search, steps, a.trials, a.seed)?;
    let (ret, se) = mean_se(trials.iter().map(|t| t.discounted_return));
    let n = trials.len() as f64;
    let summary = PlanSummary {
        discounted_return_mean: ret,
        discounted_return_std_err: se,
        undiscounted_return_mean: trials.iter().map(|t| t.undiscounted_return).sum::<f64>() / n,
        steps_mean: trials.iter().map(|t| t.steps as f64).sum::<f64>() / n,
        seconds_per_step_mean: trials.iter().map(|t| t.seconds_per_step).sum::<f64>() / n,
        sims_per_second_mean: trials.iter().map(|t| t.sims_per_second).sum::<f64>() / n,
        deprivations_total: trials.iter().map(|t| t.deprivations).sum(),
        fallbacks_total: trials.iter().map(|t| t.fallbacks).sum(),
    };
    let record = PlanRecord {
        header: Header::new("plan", SCHEMA_VERSION, a.seed),
        params: PlanParams {
            domain: a.domain,
            size,
            planner: kind,
            search,
            steps,
            trials: a.trials,
        },
        summary,
        trials,
    };
    let s = &record.summary;
    match a.json.as_deref() {
        Some(p) if p.as_os_str() == "-" => println!("{}", serde_json::to_string_pretty(&record)?),
        other => {
            println!(
                "{:?} on {:?}{}: discounted return {:.3} ± {:.3} over {} trials",
                kind,
                a.domain,
                size.map_or(String::new(), |(m, n)| format!(" ({m},{n})")),
                s.discounted_return_mean,
                s.discounted_return_std_err,
                a.trials
            );
            println!(
                "steps {:.1}, planning {:.2} ms/step, {:.0} sims/s, deprivation events {} (fallbacks {})",
                s.steps_mean,
                1e3 * s.seconds_per_step_mean,
                s.sims_per_second_mean,
                s.deprivations_total,
                s.fallbacks_total
            );
            if let Some(p) = other {
                write_json_atomic(p, &record)?;
                eprintln!("wrote {}", p.display());
            }
        }
    }
    Ok(())
}
