//! `rademacher plan`: POMCP or OO-POMCP (or a baseline) on Tiger, Rock Sample, Joint Rock
//! Sample, CDAP or MOS.

use super::args::{count, number, positive, seed};
use crate::domains::pomdp_file::PomdpSpec;
use crate::domains::spec::{CdapSpec, DomainName, MosSpec, PlanDomain};
use crate::experiment::plan::{load_record, PlanParams, PlanRun};
use crate::model::partition::Partition;
use crate::planner::clock::Clock;
use crate::planner::despot::{DespotLower, DespotParams};
use crate::planner::episode::Baseline;
use crate::planner::fv::{FvBackup, FvParams};
use crate::planner::{Budget, Deprivation, Filter, Knowledge, PlannerKind, Rollout, SearchParams};
use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use std::time::Duration;

/// The planners.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PlannerArg {
    /// Particle beliefs in the tree.
    Pomcp,
    /// A factored exact belief, tracked apart from the search.
    OoPomcp,
    /// DESPOT over a weighted particle filter (AR-DESPOT with --lambda > 0).
    Despot,
    /// DESPOT whose scenarios come from the exact factored belief (ours).
    OoDespot,
    /// FV-POMCP: one tree per object factor (--partition), over the exact factored belief.
    FvPomcp,
}

/// The planners whose root estimates `validate --planner` checks against Q*: the UCT ones
/// (DESPOT's root holds bounds, not estimates; FV-POMCP is `--fv-factors`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CheckedPlannerArg {
    /// Particle beliefs in the tree.
    Pomcp,
    /// A factored exact belief, tracked apart from the search.
    OoPomcp,
}

impl CheckedPlannerArg {
    /// The library's planner.
    pub fn kind(self) -> PlannerKind {
        match self {
            CheckedPlannerArg::Pomcp => PlannerKind::Pomcp,
            CheckedPlannerArg::OoPomcp => PlannerKind::OoPomcp,
        }
    }
}

impl PlannerArg {
    /// The library's planner.
    pub fn kind(self) -> PlannerKind {
        match self {
            PlannerArg::Pomcp => PlannerKind::Pomcp,
            PlannerArg::OoPomcp => PlannerKind::OoPomcp,
            PlannerArg::Despot => PlannerKind::Despot,
            PlannerArg::OoDespot => PlannerKind::OoDespot,
            PlannerArg::FvPomcp => PlannerKind::FvPomcp,
        }
    }
}

/// Arguments of `rademacher plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The domain (or --pomdp FILE, or --model FILE).
    #[arg(long, value_parser = super::args::named::<DomainName>(super::args::PLAN_DOMAINS), required_unless_present_any = ["pomdp", "model", "model_json"], conflicts_with_all = ["pomdp", "model", "model_json"])]
    pub domain: Option<DomainName>,
    /// A model of your own from arrays, as JSON (`models/light_bulbs.json`; the book, "Bring
    /// your own domain"), in place of --domain.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["pomdp", "model_json"])]
    pub model: Option<std::path::PathBuf>,
    /// The same model as JSON text (the Python package passes its arrays this way).
    #[arg(long, value_name = "JSON", hide = true, conflicts_with = "pomdp")]
    pub model_json: Option<String>,
    /// A model in Cassandra's .pomdp format, in place of --domain: the whole state is one
    /// object. Rewards that depend on the next state or the reading enter as their
    /// expectation given (s, a).
    #[arg(long, value_name = "FILE")]
    pub pomdp: Option<std::path::PathBuf>,
    /// Rock Sample's grid side and rock count, `m,n` [default: 11,11].
    #[arg(long, value_name = "M,N")]
    pub size: Option<String>,
    /// Rock Sample's rock cells, `x,y;x,y;...` (column, row) in rock order, one per rock, in
    /// place of the standard layout (7,8 and 11,11) or the one drawn from the seed.
    #[arg(long, value_name = "X,Y;...")]
    pub rock_cells: Option<String>,
    /// CDAP's pedestrians, 1..=15.
    #[arg(long, default_value_t = 4, value_parser = count, allow_negative_numbers = true)]
    pub pedestrians: usize,
    /// CDAP's sensor noise at the car (standard deviation in cells), > 0.
    #[arg(long, default_value_t = 0.5, value_parser = number, allow_negative_numbers = true)]
    pub noise_base: f64,
    /// CDAP's sensor noise growth per column of distance, >= 0.
    #[arg(long, default_value_t = 0.1, value_parser = number, allow_negative_numbers = true)]
    pub noise_slope: f64,
    /// MOS's map: a shipped map's name (office, hall, apartment, wing) or a map file's path.
    #[arg(long, default_value = "office")]
    pub map: String,
    /// MOS's objects, 1..=16.
    #[arg(long, default_value_t = 3, value_parser = count, allow_negative_numbers = true)]
    pub objects: usize,
    /// MOS's sensor: the probability that an object in the fan is detected, in [0, 1].
    #[arg(long, default_value_t = 1.0, value_parser = number, allow_negative_numbers = true)]
    pub sensor_accuracy: f64,
    /// MOS's sensor: the spread (cells) of a detection's cell around the true one, >= 0.
    #[arg(long, default_value_t = 0.0, value_parser = number, allow_negative_numbers = true)]
    pub sensor_sigma: f64,
    /// The planner.
    #[arg(long, value_enum)]
    pub planner: PlannerArg,
    /// Run a baseline: known (the planner starts from the true world) or random (uniform
    /// legal actions, no search).
    #[arg(long, value_parser = super::args::named::<Baseline>(super::args::BASELINES))]
    pub baseline: Option<Baseline>,
    /// Simulations per step (DESPOT: trials per step) [default: 1000].
    #[arg(long, value_parser = positive, allow_negative_numbers = true, conflicts_with = "time_ms")]
    pub sims: Option<usize>,
    /// DESPOT's scenarios K [default: 500, the reference's].
    #[arg(long, value_parser = positive, allow_negative_numbers = true)]
    pub scenarios: Option<usize>,
    /// DESPOT's target gap ratio xi, in (0, 1] [default: 0.95, the reference's].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub xi: Option<f64>,
    /// DESPOT's regularisation lambda >= 0 per policy node; above 0 it is AR-DESPOT
    /// [default: 0, DESPOT].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub lambda: Option<f64>,
    /// DESPOT's lower bound where the domain has none of its own (Tiger and Rock Sample
    /// have theirs): trivial (the reference's: the best worst-case action's reward floor, no
    /// simulation) or rollout (ours: the rollout policy on every scenario of a new node)
    /// [default: trivial].
    #[arg(long, value_enum)]
    pub despot_lower: Option<DespotLowerArg>,
    /// FV-POMCP's factors, a partition of the objects like `0,1/2/3` [default: every object
    /// apart].
    #[arg(long)]
    pub partition: Option<String>,
    /// FV-POMCP's factor weights w_i, one per factor, `1,1,0.5` [default: 1 each].
    #[arg(long, value_name = "W,...")]
    pub fv_weights: Option<String>,
    /// FV-POMCP's backup: factor (each tree its factor's reward under M_C's split) or global
    /// (every tree the global return).
    #[arg(long, value_enum, default_value_t = FvBackupArg::Factor)]
    pub fv_backup: FvBackupArg,
    /// Planning time per step in milliseconds (instead of --sims).
    #[arg(long, value_parser = positive, allow_negative_numbers = true)]
    pub time_ms: Option<usize>,
    /// What --time-ms counts: wall (ours: wall time from the start of each search, waits for
    /// a core included) or cpu (the search thread's CPU time; DESPOT counts its trials and
    /// backups only, as the AdaCompNUS DESPOT's clock() spans do) [default: wall].
    #[arg(long, value_parser = super::args::named::<Clock>(super::args::CLOCKS))]
    pub clock: Option<Clock>,
    /// The horizon: simulations (tree and rollout) stop at depth ceil(ln(accuracy)/ln(gamma)),
    /// 90 at gamma = 0.95 and the default 0.01. Without this flag and --max-depth the depth is
    /// at most 90, the AdaCompNUS DESPOT's search depth and episode length, so that a discount
    /// near or at 1 (a .pomdp file's) plans to 90 steps; the record states the depth used
    /// [default: 0.01].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub accuracy: Option<f64>,
    /// Largest simulation depth, in place of the horizon by --accuracy.
    #[arg(long, value_parser = positive, allow_negative_numbers = true)]
    pub max_depth: Option<usize>,
    /// Tree knowledge: pure (every action), legal, or smart (legal, preferred actions get a
    /// prior of --smart-visits visits at --smart-value).
    #[arg(long, value_parser = super::args::named::<Knowledge>(super::args::KNOWLEDGE), default_value = "legal")]
    pub tree: Knowledge,
    /// Smart tree knowledge: the prior visits of a preferred action.
    #[arg(long, default_value_t = 10, value_parser = count, allow_negative_numbers = true)]
    pub smart_visits: usize,
    /// Smart tree knowledge: the prior value of a preferred action.
    #[arg(long, default_value_t = 1.0, value_parser = number, allow_negative_numbers = true)]
    pub smart_value: f64,
    /// UCB1 exploration constant [default: the domain's reward range (Silver's rule); Rock
    /// Sample: 20, the reference's, which leaves out the -100 that pure knowledge can meet; on a
    /// .pomdp file of at most 1024 states, ours: the spread max_a Q(b0, a) - min_a Q(b0, a) of
    /// QMDP's action values at the start belief (44 on Tiger, where the reward range, 110,
    /// explores the -100 door so often that every node's mean is far below its value), or the
    /// reward range where that spread is 0].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub ucb: Option<f64>,
    /// Rollout knowledge: pure, legal, smart (preferred actions from the history summary), or
    /// hidden-state (a heuristic that reads the simulated hidden state; not a policy). On a
    /// .pomdp file smart is QMDP's action on the rollout's exact belief, from the file's own
    /// tables, and hidden-state the MDP's action [default: legal; on a .pomdp file of at most
    /// 1024 states, smart (ours: the uniform rollout opens Tiger's doors at random)].
    #[arg(long, value_parser = super::args::named::<Rollout>(super::args::ROLLOUTS))]
    pub rollout: Option<Rollout>,
    /// Discount gamma in [0, 1) [default: 0.95, or a .pomdp file's own discount].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Start every step from a fresh tree, as the reference POMCP does (default: keep the
    /// subtree under the real action and observation).
    #[arg(long)]
    pub no_reuse: bool,
    /// POMCP's particles [default: as many as --sims, the reference's; 1000 with --time-ms].
    #[arg(long, value_parser = positive, allow_negative_numbers = true)]
    pub particles: Option<usize>,
    /// POMCP's transforms (perturbed states added after each real step) [default: particles/16,
    /// at least 1, the reference's].
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub transforms: Option<usize>,
    /// POMCP's tries per wanted transform before giving up [default: 1000, the reference's].
    #[arg(long, value_parser = count, allow_negative_numbers = true, conflicts_with = "fill_to")]
    pub transform_attempts: Option<usize>,
    /// POMCP's rule when no particle matches the real reading: `reference` (Silver's: the
    /// tree child's particles and the transforms only; when none are left the agent stops
    /// searching and plays its rollout policy to the end, counted as `rollout_steps`) or
    /// `rescue` (ours: rejection sampling, then the prediction that ignores the reading).
    #[arg(long, value_enum, default_value = "reference")]
    pub on_deprivation: DeprivationArg,
    /// With --on-deprivation rescue: rejection-sampling tries after a deprivation.
    #[arg(long, value_name = "N", value_parser = count, allow_negative_numbers = true)]
    pub rejection_tries: Option<usize>,
    /// POMCP's belief filter: `exact` (Silver's: the tree child's particles, kept when they
    /// reproduce the reading exactly) or `weighted` (ours: a bootstrap / SIR filter weighted
    /// by the reading's likelihood, resampled when the effective sample size is low).
    #[arg(long, value_enum, default_value = "exact")]
    pub filter: FilterArg,
    /// With --filter weighted: resample when the effective sample size falls below this
    /// fraction of the particles, in (0, 1] [default: 0.5].
    #[arg(long, value_name = "F", value_parser = number, allow_negative_numbers = true)]
    pub ess_threshold: Option<f64>,
    /// POMCP, ours: refill the belief to N particles after each real step by rejection
    /// sampling, then perturbations, in place of the reference's fixed transforms.
    #[arg(long, value_name = "N", value_parser = count, allow_negative_numbers = true, conflicts_with = "transforms")]
    pub fill_to: Option<usize>,
    /// POMCP and OO-POMCP, ours: where the model tracks the exact belief (a .pomdp file's
    /// tables), start every simulation from a state drawn from it, in place of the particles,
    /// and credit each simulated step its expected reward sum_s b(s) R(s, a), in place of the
    /// sampled state's (the same expectation, less noise); `off` is the reference's particles
    /// and sampled rewards [default: on for a .pomdp file of at most 1024 states, else off].
    #[arg(long, value_name = "on|off", value_parser = super::args::on_off())]
    pub exact_belief: Option<bool>,
    /// Most real steps per episode [default: the horizon's depth].
    #[arg(long, value_parser = positive, allow_negative_numbers = true)]
    pub steps: Option<usize>,
    /// Episodes.
    #[arg(long, default_value_t = 100, value_parser = positive, allow_negative_numbers = true)]
    pub trials: usize,
    /// Master seed (also the random Rock Sample layout's).
    #[arg(long, default_value_t = 1, value_parser = seed)]
    pub seed: u64,
    /// Record, resume, progress and shard.
    #[command(flatten)]
    pub run: super::run_args::RunArgs,
}

/// `--rock-cells`: `x,y` pairs separated by `;`.
fn parse_cells(text: &str) -> Result<Vec<(u8, u8)>> {
    let cell = |c: &str| {
        let xy: Vec<&str> = c.split(',').map(str::trim).collect();
        match xy.as_slice() {
            [x, y] => x.parse::<u8>().ok().zip(y.parse::<u8>().ok()),
            _ => None,
        }
    };
    (text.split(';').map(str::trim))
        .map(|c| cell(c).ok_or(c))
        .collect::<std::result::Result<_, _>>()
        .map_err(|c| {
            anyhow::anyhow!(
                "--rock-cells '{text}': cell '{c}' is not X,Y: allowed column,row pairs of whole numbers separated by ';', like 2,0;0,1"
            )
        })
}

pub(crate) fn parse_size(text: &str) -> Result<(usize, usize)> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [m, n] => match (m.parse::<usize>(), n.parse::<usize>()) {
            (Ok(m), Ok(n)) => Ok((m, n)),
            _ => bail!("--size '{text}' is not M,N: allowed two whole numbers, grid side and rocks, like 11,11"),
        },
        _ => bail!("--size '{text}' is not M,N: allowed two whole numbers, grid side and rocks, like 11,11"),
    }
}

use super::plan_summary::flag_value;
pub use super::plan_summary::DEFAULT_DEPTH_CAP;

/// The most states of a `.pomdp` file whose default rollout is QMDP's on the exact belief
/// (each rollout step updates a belief over the states).
pub const SMART_FILE_STATES: usize = 1024;

/// DESPOT's default lower bound, as the flag spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DespotLowerArg {
    /// The reference's: the best worst-case action's reward floor at every step left.
    Trivial,
    /// Ours: the rollout policy run on each scenario of a new node.
    Rollout,
}

/// FV-POMCP's backup, as the flag spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FvBackupArg {
    /// Each factor tree backs up its own factor's reward under M_C's split.
    Factor,
    /// Every factor tree backs up the global return.
    Global,
}

/// POMCP's belief filter, as the flag spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FilterArg {
    /// Silver's exact-match rejection filter in the tree.
    Exact,
    /// Ours: likelihood weights, systematic resampling.
    Weighted,
}

/// POMCP's deprivation rule, as the flag spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DeprivationArg {
    /// Silver's: stop searching and play the rollout policy when the belief is empty.
    Reference,
    /// Ours: rejection sampling, then the prediction that ignores the reading.
    Rescue,
}

/// The built-in domain of `--domain` and its flags.
fn domain_of(a: &PlanArgs) -> Result<PlanDomain> {
    let name = a.domain.expect("clap asks for --domain or --pomdp");
    let size = match name {
        DomainName::Rocksample | DomainName::JointRocksample => {
            Some(parse_size(a.size.as_deref().unwrap_or("11,11"))?)
        }
        _ if a.size.is_some() => bail!(
            "--size applies to rocksample and joint-rocksample, not {}",
            name.as_str()
        ),
        _ => None,
    };
    Ok(PlanDomain::from_parts(
        name,
        size,
        (name == DomainName::Cdap).then_some(CdapSpec {
            pedestrians: a.pedestrians,
            noise_base: a.noise_base,
            noise_slope: a.noise_slope,
        }),
        (name == DomainName::Mos).then(|| MosSpec {
            map: a.map.clone(),
            objects: a.objects,
            sensor_accuracy: a.sensor_accuracy,
            sensor_sigma: a.sensor_sigma,
        }),
    )?
    .with_rock_cells(a.rock_cells.as_deref().map(parse_cells).transpose()?)?)
}

/// Run `rademacher plan`.
pub fn run(a: PlanArgs) -> Result<()> {
    let budget = match (a.sims, a.time_ms) {
        (_, Some(t)) => Budget::Time(Duration::from_millis(t as u64)),
        (s, None) => Budget::Sims(s.unwrap_or(1000) as u64),
    };
    if let (Some(c), None) = (a.clock, a.time_ms) {
        let name = if c == Clock::Cpu { "cpu" } else { "wall" };
        bail!("--clock {name}: it applies to a --time-ms budget only (a --sims budget counts simulations)");
    }
    let kind = a.planner.kind();
    let tabular = super::args::read_tabular(a.model.as_deref(), a.model_json.as_deref())?
        .map(|(spec, _)| spec);
    if (a.pomdp.is_some() || tabular.is_some()) && (a.size.is_some() || a.rock_cells.is_some()) {
        bail!("--size and --rock-cells apply to rocksample and joint-rocksample, not a --pomdp or --model file");
    }
    let domain = match (&a.pomdp, tabular) {
        (Some(file), _) => PlanDomain::Pomdp(PomdpSpec::of(file)?),
        (None, Some(t)) => {
            t.check()?;
            PlanDomain::Tabular(Box::new(t))
        }
        (None, None) => domain_of(&a)?,
    };
    let size = domain.size();
    // Built once, here: its reward range is the UCB constant's default, and the run takes it.
    let (model, gamma) = domain.build_at(a.gamma, a.seed)?;
    let mut search = SearchParams::new(budget);

    search.accuracy = a.accuracy.unwrap_or(search.accuracy);
    search.max_depth = match (a.max_depth, a.accuracy) {
        (Some(d), _) => Some(d),
        (None, Some(acc)) if gamma >= 1.0 => {
            bail!("--accuracy = {acc} gives no finite depth at discount {gamma}: give --max-depth")
        }
        (None, Some(_)) => None,
        // The default horizon, capped where a discount near 1 would make it long.
        (None, None) => (gamma >= 1.0 || search.depth_limit(gamma) > DEFAULT_DEPTH_CAP)
            .then_some(DEFAULT_DEPTH_CAP),
    };
    search.tree = a.tree;
    // A .pomdp file small enough for the exact belief gets our defaults for tables.
    let small_file = matches!(&model, crate::domains::spec::PlanModel::Pomdp(m)
        if crate::model::object::ObjectDomain::object_domain(m.domain(), 0) <= SMART_FILE_STATES);
    let spread = match &model {
        crate::domains::spec::PlanModel::Pomdp(m) if small_file => m.domain().qmdp_spread(),
        _ => None,
    };
    search.ucb = a.ucb.or(spread).unwrap_or_else(|| model.default_ucb());
    search.rollout = a.rollout.unwrap_or(if small_file {
        Rollout::Smart
    } else {
        Rollout::Legal
    });
    search.smart_visits = a.smart_visits as u64;
    search.smart_value = a.smart_value;
    search.particles = a.particles;
    search.transforms = a.transforms;
    search.fill_to = a.fill_to;
    // A POMCP search credits rewards; DESPOT and FV-POMCP have their own backups.
    let credits = matches!(kind, PlannerKind::Pomcp | PlannerKind::OoPomcp);
    if a.exact_belief.is_some() && !credits {
        bail!(
            "--exact-belief applies to --planner pomcp and oo-pomcp ({} backs up its own values)",
            kind.name()
        );
    }
    search.exact_belief = a.exact_belief.unwrap_or(small_file && credits);
    search.clock = a.clock.unwrap_or_default();
    search.on_deprivation = match a.on_deprivation {
        DeprivationArg::Reference => Deprivation::Reference,
        DeprivationArg::Rescue => Deprivation::Rescue,
    };
    if let Some(n) = a.rejection_tries {
        if search.on_deprivation != Deprivation::Rescue {
            bail!("--rejection-tries applies to --on-deprivation rescue (the reference's rule samples nothing)");
        }
        search.rejection_tries = n;
    }
    search.filter = match (a.filter, a.ess_threshold) {
        (FilterArg::Exact, None) => Filter::Exact,
        (FilterArg::Exact, Some(_)) => {
            bail!("--ess-threshold applies to --filter weighted (the exact filter has no weights)")
        }
        (FilterArg::Weighted, t) => Filter::Weighted {
            ess_threshold: t.unwrap_or(Filter::ESS_THRESHOLD),
        },
    };
    if !search.filter.is_exact() && kind != PlannerKind::Pomcp {
        bail!(
            "--filter weighted applies to --planner pomcp ({} keeps its own belief)",
            kind.name()
        );
    }
    if kind.is_despot() {
        let d = DespotParams::default();
        search.despot = Some(DespotParams {
            scenarios: a.scenarios.unwrap_or(d.scenarios),
            xi: a.xi.unwrap_or(d.xi),
            lambda: a.lambda.unwrap_or(d.lambda),
            lower: match a.despot_lower {
                None => d.lower,
                Some(DespotLowerArg::Trivial) => DespotLower::Trivial,
                Some(DespotLowerArg::Rollout) => DespotLower::Rollout,
            },
        });
    } else if a.scenarios.is_some()
        || a.xi.is_some()
        || a.lambda.is_some()
        || a.despot_lower.is_some()
    {
        bail!("--scenarios, --xi, --lambda and --despot-lower apply to --planner despot and oo-despot");
    }
    if kind == PlannerKind::FvPomcp {
        let n = crate::with_plan_model!(&model, |m| crate::model::ObjectFactored::num_objects(m));
        let partition = match &a.partition {
            Some(p) => Partition::parse(p, n)?,
            None => Partition::canonical(n, n)?,
        };
        let weights = (a.fv_weights.as_deref())
            .map(|w| {
                (w.split(',').map(str::trim))
                    .map(|x| x.parse::<f64>().map_err(|_| x))
                    .collect::<std::result::Result<Vec<f64>, _>>()
                    .map_err(|x| anyhow::anyhow!("--fv-weights '{w}': '{x}' is not a number: allowed numbers > 0 separated by ',', one per factor"))
            })
            .transpose()?;
        let backup = match a.fv_backup {
            FvBackupArg::Factor => FvBackup::Factor,
            FvBackupArg::Global => FvBackup::Global,
        };
        search.fv = Some(FvParams::new(&partition, weights, backup)?);
    } else if a.partition.is_some() || a.fv_weights.is_some() || a.fv_backup != FvBackupArg::Factor
    {
        bail!("--partition, --fv-weights and --fv-backup apply to --planner fv-pomcp");
    }
    search.transform_attempts = a.transform_attempts;
    // FV-POMCP builds its trees afresh every step: its runs say reuse off, flag or not.
    search.reuse = !a.no_reuse && kind != PlannerKind::FvPomcp;
    // Checked here first: the steps' default is the search's depth.
    crate::params::ParamGuard::check_ref(&search)?;
    let steps = a.steps.unwrap_or_else(|| search.depth_limit(gamma));
    if steps == 0 {
        bail!("--steps = 0 is out of range: allowed at least 1");
    }
    let params = PlanParams {
        domain,
        baseline: a.baseline,
        gamma,
        planner: kind,
        search,
        steps,
        trials: a.trials,
    };
    let record = a.run.run(load_record, |opts| {
        crate::experiment::runner::run(&PlanRun::with_model(&params, a.seed, model)?, opts)
    })?;
    let subject = format!(
        "{} on {}{}{}",
        a.baseline
            .map_or(String::new(), |b| format!(" ({} baseline)", flag_value(&b))),
        a.domain.map_or_else(
            || (a.pomdp.as_ref().or(a.model.as_ref()))
                .map_or("the --model-json model".to_string(), |p| p
                    .display()
                    .to_string()),
            |d| flag_value(&d),
        ),
        size.map_or(String::new(), |(m, n)| format!(" ({m},{n})")),
        a.run
            .shard
            .map_or(String::new(), |s| format!(", shard {s}")),
    );
    a.run.finish(&record, |record| {
        super::plan_summary::print_summary(&subject, a.max_depth.is_some(), kind, record)
    })
}
