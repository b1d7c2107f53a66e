//! # The plan driver behind `rademacher plan`
//!
//! A *unit* is one trial: an episode of POMCP or OO-POMCP (or a baseline) on Tiger, Rock
//! Sample, Joint Rock Sample, CDAP or MOS, its environment and planner drawing from streams keyed by `(seed, trial)`
//! ([`crate::planner::episode`]). The record keeps every trial and a summary computed from
//! them in trial order, so a sharded run merges into the unsharded record. The wall-clock
//! fields (`planning_seconds`, `seconds_per_step`, `sims_per_second`, `update_seconds`, and
//! their means) are
//! measurements: they differ between any two runs, sharded or not; every other field is
//! bit-identical for a seed.

use crate::domains::spec::{CdapSpec, DomainName, MosSpec, PlanDomain, PlanModel};
use crate::error::{check_half_open, Error, Result};
use crate::experiment::runner::{self, check_header, Experiment, Progress, RunOptions, Shard};
use crate::io::Header;
use crate::model::{Generative, ObjectFactored};
use crate::params::{Checked, ParamGuard};
use crate::planner::episode::{run_trial_with, Baseline, DespotEpisode, TrialResult};
use crate::planner::{Budget, PlannerKind, SearchParams};
use crate::stats::mean_se;
use crate::with_plan_model;
use serde::{Deserialize, Serialize};

/// Schema version of plan records.
pub const SCHEMA_VERSION: u32 = 3;

/// Everything that defines a plan run (besides the seed, which also lays out Rock Sample).
///
/// It serialises in the layout plan records have always had: the domain's name under
/// `domain`, Rock Sample's `size`, CDAP's `cdap` and MOS's `mos` beside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawPlanParams", into = "RawPlanParams")]
pub struct PlanParams {
    /// The domain and its settings.
    pub domain: PlanDomain,
    /// A baseline in place of plain planning (Known: the planner starts from the true world;
    /// Random: uniform legal actions).
    pub baseline: Option<Baseline>,
    /// The domain's discount `gamma`, in `[0, 1)` (the search discounts with the model's).
    pub gamma: f64,
    /// The planner.
    pub planner: PlannerKind,
    /// The search.
    pub search: SearchParams,
    /// Most real steps per episode.
    pub steps: usize,
    /// Episodes.
    pub trials: usize,
}

/// [`PlanParams`] in the record's layout.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlanParams {
    domain: DomainName,
    size: Option<(usize, usize)>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rock_cells: Option<Vec<(u8, u8)>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cdap: Option<CdapSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mos: Option<MosSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pomdp: Option<crate::domains::pomdp_file::PomdpSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tabular: Option<Box<crate::domains::tabular::TabularSpec>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    baseline: Option<Baseline>,
    gamma: f64,
    planner: PlannerKind,
    search: SearchParams,
    steps: usize,
    trials: usize,
}

impl TryFrom<RawPlanParams> for PlanParams {
    type Error = Error;
    fn try_from(r: RawPlanParams) -> Result<Self> {
        let domain = match (r.domain, r.pomdp, r.tabular) {
            (DomainName::Tabular, None, Some(t)) => PlanDomain::Tabular(t),
            (DomainName::Tabular, ..) => {
                return Err(Error::invalid(
                    "tabular",
                    "a tabular record holds its model's arrays (and no pomdp file)",
                ))
            }
            (_, _, Some(_)) => {
                return Err(Error::invalid(
                    "tabular",
                    "applies to the tabular domain only",
                ))
            }
            (DomainName::Pomdp, Some(p), None) => PlanDomain::Pomdp(p),
            (DomainName::Pomdp, None, None) => {
                return Err(Error::invalid("pomdp", "a pomdp record names its file"))
            }
            (_, Some(_), None) => {
                return Err(Error::invalid("pomdp", "applies to the pomdp domain only"))
            }
            (name, None, None) => PlanDomain::from_parts(name, r.size, r.cdap, r.mos)?
                .with_rock_cells(r.rock_cells)?,
        };
        Ok(Self {
            domain,
            baseline: r.baseline,
            gamma: r.gamma,
            planner: r.planner,
            search: r.search,
            steps: r.steps,
            trials: r.trials,
        })
    }
}

impl From<PlanParams> for RawPlanParams {
    fn from(p: PlanParams) -> Self {
        let (domain, size, cdap, mos) = p.domain.parts();
        Self {
            domain,
            size,
            rock_cells: p.domain.rock_cells().map(<[_]>::to_vec),
            cdap,
            mos,
            pomdp: p.domain.pomdp().cloned(),
            tabular: p.domain.tabular().cloned().map(Box::new),
            baseline: p.baseline,
            gamma: p.gamma,
            planner: p.planner,
            search: p.search,
            steps: p.steps,
            trials: p.trials,
        }
    }
}

impl PlanParams {
    /// These parameters with `trials` episodes.
    pub fn with_trials(&self, trials: usize) -> PlanParams {
        PlanParams {
            trials,
            ..self.clone()
        }
    }

    /// Whether a record made from these parameters is the start of a run of `new`: the same
    /// parameters but for at most as many trials (a trial's streams are keyed by its index
    /// alone, so its first trials are `new`'s first trials). `plan --resume` grows a record by
    /// this rule.
    pub fn grows_to(&self, new: &PlanParams) -> bool {
        self.trials <= new.trials && self.with_trials(new.trials) == *new
    }
}

/// Means over the trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSummary {
    /// Mean discounted return.
    pub discounted_return_mean: f64,
    /// Its standard error.
    pub discounted_return_std_err: f64,
    /// Mean undiscounted return.
    pub undiscounted_return_mean: f64,
    /// Mean episode length.
    pub steps_mean: f64,
    /// Mean planning time per step (a measurement).
    pub seconds_per_step_mean: f64,
    /// Mean simulations per second (a measurement).
    pub sims_per_second_mean: f64,
    /// Deprivation events over all trials.
    pub deprivations_total: usize,
    /// POMCP's fallbacks over all trials.
    pub fallbacks_total: usize,
    /// Steps played by the rollout policy after the belief ran out of particles (the
    /// reference's rule), over all trials; written only when not 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rollout_steps_total: usize,
    /// Mean belief-update time per real step (a measurement).
    #[serde(default)]
    pub update_seconds_per_step_mean: f64,
    /// Mean over trials of the belief's largest memory, in bytes.
    #[serde(default)]
    pub belief_bytes_mean: f64,
    /// DESPOT's searches, the means over trials of each trial's means (absent for POMCP).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub despot: Option<DespotEpisode>,
}

/// A plan record, as written to JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The parameters.
    pub params: PlanParams,
    /// False while the run is under way or was interrupted.
    pub complete: bool,
    /// Trials finished.
    pub units_done: usize,
    /// Trials in the run (or in the shard).
    pub units_total: usize,
    /// The shard this record holds (absent for a whole run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// Means over the finished trials (absent before the first).
    pub summary: Option<PlanSummary>,
    /// Every finished trial, in trial order.
    pub trials: Vec<TrialResult>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The summary of `trials` (`None` for none).
pub fn summarize(trials: &[TrialResult]) -> Option<PlanSummary> {
    if trials.is_empty() {
        return None;
    }
    let (ret, se) = mean_se(trials.iter().map(|t| t.discounted_return));
    let n = trials.len() as f64;
    let mean = |f: &dyn Fn(&TrialResult) -> f64| trials.iter().map(f).sum::<f64>() / n;
    Some(PlanSummary {
        discounted_return_mean: ret,
        discounted_return_std_err: se,
        undiscounted_return_mean: mean(&|t| t.undiscounted_return),
        steps_mean: mean(&|t| t.steps as f64),
        seconds_per_step_mean: mean(&|t| t.seconds_per_step),
        sims_per_second_mean: mean(&|t| t.sims_per_second),
        deprivations_total: trials.iter().map(|t| t.deprivations).sum(),
        fallbacks_total: trials.iter().map(|t| t.fallbacks).sum(),
        rollout_steps_total: trials.iter().map(|t| t.rollout_steps).sum(),
        update_seconds_per_step_mean: mean(&|t| t.update_seconds / t.steps.max(1) as f64),
        belief_bytes_mean: mean(&|t| t.belief_bytes as f64),
        despot: trials.iter().all(|t| t.despot.is_some()).then(|| {
            let d = |f: &dyn Fn(&DespotEpisode) -> f64| mean(&|t| t.despot.as_ref().map_or(0.0, f));
            DespotEpisode {
                trials_per_step: d(&|e| e.trials_per_step),
                root_gap_mean: d(&|e| e.root_gap_mean),
                nodes_per_step: d(&|e| e.nodes_per_step),
                expansions_per_step: d(&|e| e.expansions_per_step),
                particles_per_expansion: d(&|e| e.particles_per_expansion),
                longest_trial_mean: d(&|e| e.longest_trial_mean),
            }
        }),
    })
}

/// A plan run as an [`Experiment`]: one unit per trial.
#[derive(Debug)]
pub struct PlanRun {
    params: PlanParams,
    search: Checked<SearchParams>,
    seed: u64,
    model: PlanModel,
}

impl PlanRun {
    /// The run, with its parameters checked and its domain built.
    pub fn new(params: &PlanParams, seed: u64) -> Result<Self> {
        let model = params.domain.build(params.gamma, seed)?;
        Self::with_model(params, seed, model)
    }

    /// The run on `model`, which [`PlanDomain::build`] made from `params.domain` at
    /// `params.gamma` and `seed` (the CLI builds it first to read its default UCB constant).
    pub fn with_model(params: &PlanParams, seed: u64, model: PlanModel) -> Result<Self> {
        let search = params.search.check()?;
        params.planner.check_params(&search)?;
        if params.planner.is_despot() {
            with_plan_model!(&model, |m| crate::planner::despot::check_model(m))?;
        }
        if let Some(fv) = &search.fv {
            with_plan_model!(&model, |m| {
                let objects = crate::model::ObjectFactored::num_objects(m);
                crate::planner::fv::check_model(m, objects, fv)
            })?;
        }
        if params.gamma == 1.0 && search.max_depth.is_none() {
            return Err(Error::range(
                "gamma",
                1,
                "[0, 1) without a --max-depth (at discount 1 the accuracy gives no finite depth)",
            ));
        }
        if params.gamma != 1.0 {
            check_half_open("gamma", params.gamma, 0.0, 1.0)?;
        }
        if params.steps == 0 {
            return Err(Error::range("steps", 0, "at least 1"));
        }
        if params.trials == 0 {
            return Err(Error::range("trials", 0, "at least 1"));
        }
        let run = Self {
            params: params.clone(),
            search,
            seed,
            model,
        };
        with_plan_model!(&run.model, |m| run.check_cost(m))?;
        Ok(run)
    }

    /// Refuse, before any trial, a run whose estimated memory or time is above the
    /// [`Limits`](crate::limits::Limits) in force (see that module for the models).
    fn check_cost<M: Generative>(&self, m: &M) -> Result<()> {
        use crate::limits::{self, Limits};
        let l = Limits::current();
        let (p, s) = (&self.params, &*self.search);
        let threads = rayon::current_num_threads() as f64;
        let what = "this plan run";
        let trials = p.trials as f64;
        l.memory(what, "--trials", trials * limits::BYTES_PER_RECORD_UNIT)?;
        // The belief: the particles, and the next step's as they are made, per worker.
        let particle = (std::mem::size_of::<M::State>() + 16) as f64;
        // DESPOT's belief is its scenarios unless --particles is given: name the flag.
        let flag = match (s.despot, s.particles) {
            (Some(_), None) => "--scenarios",
            _ => "--particles (default: --sims)",
        };
        let belief = 2.0 * s.particle_count() as f64 * particle * threads;
        l.memory(what, flag, belief)?;
        let tree = limits::tree_bytes_per_sim(m.num_actions());
        let depth = s.depth_limit(m.discount()) as f64;
        if let (Budget::Sims(n), None) = (s.budget, s.despot) {
            l.memory(what, "--sims", n as f64 * tree * threads)?;
        }
        if let Some(d) = s.despot {
            // The scenarios, and the tree's copies of them along a trial's path.
            l.memory(
                what,
                "--scenarios",
                d.scenarios as f64 * particle * threads * (1.0 + depth.min(90.0)),
            )?;
        }
        let (per_step, transforms) = self.step_seconds(m);
        let seconds = trials * p.steps as f64 * (per_step + transforms) / threads
            + limits::snapshot_seconds(trials, limits::BYTES_PER_RECORD_UNIT);
        // Name the factor that puts the run out of reach.
        // One trial (on the pool's share) already past the ceiling: a step's driver is at fault.
        let step_bound = p.steps as f64 * (per_step + transforms) / threads > l.seconds;
        let param = if depth > 100_000.0 {
            "--max-depth"
        } else if p.steps > 100_000 {
            "--steps"
        } else if transforms > per_step {
            "--transforms"
        } else if matches!(s.budget, Budget::Time(_)) && (per_step > 1e4 || step_bound) {
            "--time-ms"
        } else if (per_step > 1e4 || step_bound) && s.despot.is_some() {
            "--sims x --scenarios"
        } else if per_step > 1e4 || step_bound {
            "--sims"
        } else {
            "--trials"
        };
        l.time(what, param, seconds)
    }

    /// The modelled seconds of one real step's search and of its transforms, divided by the
    /// speed margin (`crate::limits`). POMCP: simulations times depth. DESPOT: each trial
    /// expands up to every action of the `K` scenarios, and each new node's lower bound rolls
    /// every scenario out to the depth under `--despot-lower rollout`; under a time budget,
    /// the budget plus the root's bounds.
    fn step_seconds<M: Generative>(&self, m: &M) -> (f64, f64) {
        use crate::limits::SECONDS_PER_SEARCH_STEP as STEP;
        let s = &*self.search;
        let depth = s.depth_limit(m.discount()) as f64;
        let per_step = match (s.budget, s.despot) {
            (Budget::Sims(n), None) => n as f64 * depth * STEP,
            (Budget::Time(d), None) => d.as_secs_f64(),
            (budget, Some(d)) => {
                let k = d.scenarios as f64;
                let bound = match d.lower {
                    crate::planner::despot::DespotLower::Rollout => 1.0 + depth,
                    crate::planner::despot::DespotLower::Trivial => 1.0,
                };
                let root = k * bound * STEP;
                match budget {
                    Budget::Sims(n) => root + n as f64 * m.num_actions() as f64 * k * bound * STEP,
                    Budget::Time(t) => root + t.as_secs_f64(),
                }
            }
        };
        let transforms = s.transform_count() as f64 * s.transform_attempts() as f64 * STEP;
        (per_step, transforms)
    }

    /// The modelled cost of one trial on the reference machine, in seconds: its steps' search
    /// and transforms ([`Self::step_seconds`], times the speed margin).
    pub fn trial_seconds(&self) -> f64 {
        let (per_step, transforms) = with_plan_model!(&self.model, |m| self.step_seconds(m));
        self.params.steps as f64 * (per_step + transforms) * crate::limits::SPEED_MARGIN
    }

    /// The run a record was written by.
    pub fn of_record(rec: &PlanRecord) -> Result<Self> {
        Self::new(&rec.params, rec.header.seed)
    }

    fn trial<M: ObjectFactored>(&self, m: &M, t: usize) -> TrialResult {
        let p = &self.params;
        run_trial_with(
            m,
            p.baseline,
            p.planner,
            &self.search,
            p.steps,
            self.seed,
            t,
        )
    }
}

impl Experiment for PlanRun {
    type Unit = TrialResult;
    type Record = PlanRecord;
    const KIND: &'static str = "plan";
    const SCHEMA: u32 = SCHEMA_VERSION;

    fn seed(&self) -> u64 {
        self.seed
    }
    fn units(&self) -> usize {
        self.params.trials
    }
    fn run_unit(&self, u: usize) -> Result<TrialResult> {
        Ok(with_plan_model!(&self.model, |m| self.trial(m, u)))
    }
    fn position(&self, t: &TrialResult) -> Option<usize> {
        (t.trial < self.params.trials).then_some(t.trial)
    }
    fn record(
        &self,
        header: Header,
        progress: Progress,
        shard: Option<Shard>,
        trials: Vec<TrialResult>,
    ) -> PlanRecord {
        PlanRecord {
            header,
            params: self.params.clone(),
            complete: progress.complete,
            units_done: progress.units_done,
            units_total: progress.units_total,
            shard,
            summary: summarize(&trials),
            trials,
        }
    }
    fn open(
        &self,
        rec: &PlanRecord,
        what: &str,
    ) -> Result<(Option<Shard>, bool, Vec<TrialResult>)> {
        self.same_run(rec, what, &rec.params, "")?;
        Ok((rec.shard, rec.complete, rec.trials.clone()))
    }
    /// A record with fewer trials but otherwise the same parameters is this run's start: its
    /// trials are the first ones of this run (a trial's streams are keyed by its index alone).
    fn open_resume(&self, rec: &PlanRecord) -> Result<(Option<Shard>, bool, Vec<TrialResult>)> {
        let grown = rec.params.with_trials(self.params.trials);
        self.same_run(rec, "--resume", &grown, " (--trials may grow)")?;
        if rec.params.trials > self.params.trials {
            return Err(Error::range(
                "--trials",
                self.params.trials,
                format!(
                    "at least the {} trials of the --resume record",
                    rec.params.trials
                ),
            ));
        }
        rec.check_consistent()
            .map_err(|e| Error::invalid("--resume record", e))?;
        // A kept trial's returns must be ones the model can give in its steps.
        if let Some((lo, hi)) =
            with_plan_model!(&self.model, |m| crate::model::SearchHints::reward_range(m))
        {
            let big = lo.abs().max(hi.abs());
            for t in &rec.trials {
                let most = big * t.steps as f64 * (1.0 + 1e-9);
                if t.undiscounted_return.abs() > most || t.discounted_return.abs() > most {
                    return Err(Error::invalid(
                        "--resume record",
                        format!(
                            "trial {} returns {} ({} discounted) in {} steps: allowed at most {} in size (the rewards lie in [{lo}, {hi}])",
                            t.trial, t.undiscounted_return, t.discounted_return, t.steps, most
                        ),
                    ));
                }
            }
        }
        let complete = rec.complete && rec.params.trials == self.params.trials;
        Ok((rec.shard, complete, rec.trials.clone()))
    }
}

impl PlanRun {
    /// Check that `rec` has this run's header and that `params` (the record's, or the record's
    /// grown to this run's trials) are this run's; `what` names the record in errors.
    fn same_run(
        &self,
        rec: &PlanRecord,
        what: &str,
        params: &PlanParams,
        hint: &str,
    ) -> Result<()> {
        check_header(self, &rec.header, what)?;
        if *params != self.params {
            return Err(Error::invalid(
                what,
                format!("was written with other parameters; rerun with the same flags{hint}"),
            ));
        }
        Ok(())
    }
}

/// Run every trial (of `opts.shard`), writing the record after each one.
pub fn run(
    params: &PlanParams,
    seed: u64,
    opts: &RunOptions<'_, PlanRecord>,
) -> Result<PlanRecord> {
    runner::run(&PlanRun::new(params, seed)?, opts)
}

/// Read a plan record, checking its kind and schema version, and that it holds together
/// ([`PlanRecord::check_consistent`]).
pub fn load_record(path: &std::path::Path) -> Result<PlanRecord> {
    let header = crate::io::read_header(path)?;
    header.expect(path, "plan", SCHEMA_VERSION)?;
    let rec: PlanRecord = crate::io::read_json_strict(path, "a plan record")?;
    rec.check_consistent()
        .map_err(|e| Error::invalid(format!("plan record {}", path.display()), e))?;
    Ok(rec)
}

impl PlanRecord {
    /// What the runner always writes, checked: the trials are distinct, in order and inside
    /// the run (and its shard), none longer than `steps`; `units_done` counts them,
    /// `complete` says whether they are all the run's, and the summary is the one they give.
    /// A record edited by hand, or cut and patched, fails here with the first thing wrong.
    pub fn check_consistent(&self) -> std::result::Result<(), String> {
        let p = &self.params;
        let mine = (0..p.trials)
            .filter(|&t| self.shard.is_none_or(|s| s.holds(t)))
            .count();
        if self.units_total != mine {
            return Err(format!(
                "units_total = {}: allowed {mine}, the trials of its run{}",
                self.units_total,
                self.shard
                    .map_or(String::new(), |s| format!(" in shard {s}"))
            ));
        }
        if self.units_done != self.trials.len() {
            return Err(format!(
                "units_done = {} but it holds {} trials",
                self.units_done,
                self.trials.len()
            ));
        }
        if self.complete != (self.units_done == self.units_total) {
            return Err(format!(
                "complete = {} with {} of {} trials: allowed complete exactly when every trial is held",
                self.complete, self.units_done, self.units_total
            ));
        }
        for (k, t) in self.trials.iter().enumerate() {
            let ordered = k == 0 || self.trials[k - 1].trial < t.trial;
            let inside = t.trial < p.trials && self.shard.is_none_or(|s| s.holds(t.trial));
            if !ordered || !inside {
                return Err(format!(
                    "trial {} is repeated, out of order or outside its run (trials 0..{}{})",
                    t.trial,
                    p.trials,
                    self.shard.map_or(String::new(), |s| format!(", shard {s}"))
                ));
            }
            if t.steps > p.steps {
                return Err(format!(
                    "trial {} has {} steps: allowed 0..={} (its steps)",
                    t.trial, t.steps, p.steps
                ));
            }
        }
        let want = serde_json::to_value(summarize(&self.trials)).map_err(|e| e.to_string())?;
        let have = serde_json::to_value(&self.summary).map_err(|e| e.to_string())?;
        if want != have {
            return Err("its summary is not the one its trials give".into());
        }
        Ok(())
    }
}
