//! # POMCP and OO-POMCP
//!
//! One tree search ([`search`]), two belief strategies ([`belief`]):
//! - **POMCP** (Silver and Veness 2010): the tree's nodes keep the states that simulations
//!   passed through; after the real step the child `(a, o)` becomes the root and its particles
//!   the belief, reinvigorated with domain perturbations when few, and rebuilt by bounded
//!   rejection sampling when none match (particle deprivation, counted).
//! - **OO-POMCP** (Wandzel et al. 2019; the seed paper): the belief is a product of exact
//!   per-object distributions; each simulation draws its root state object by object; nodes
//!   keep no particles; after the real step every object is updated by Eq. (1) with its own
//!   transition and observation factor, in time linear in the number of objects.
//!
//! Everything else (UCB1 with untried actions first and random tie-breaks, one expansion per
//! simulation, random rollouts, the depth and discount cut-offs, tree reuse, the budget) is the
//! same code for both.
//!
//! ## References
//! - Silver, Veness (2010), *Monte-Carlo planning in large POMDPs*, NeurIPS.
//! - Wandzel, Oh, Fishman, Kumar, Wong, Tellex (2019), *Multi-object search using
//!   object-oriented POMDPs*, ICRA.

pub mod agent;
pub mod belief;
pub mod clock;
pub mod despot;
pub mod episode;
pub mod fv;
pub mod search;
pub mod weighted;

use crate::error::{check_open, num, Error, Result};
use crate::model::{ObjectFactored, SearchHints};
use crate::params::{Checked, ParamGuard};
use crate::rng::Rng64;
use belief::{Belief, ObjectBelief, Particles};
use serde::{Deserialize, Serialize};
use std::time::Duration;
use weighted::Weighted;

/// What one DESPOT search did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DespotStep {
    /// Trials run.
    pub trials: u64,
    /// The root's gap `U - L` at the end.
    pub root_gap: f64,
    /// Belief nodes in the tree.
    pub nodes: u64,
    /// The root's lower bound at the end.
    pub root_lower: f64,
    /// The root's upper bound at the end.
    pub root_upper: f64,
    /// Leaves expanded (the reference's `num_expanded_nodes`).
    pub expansions: u64,
    /// The scenarios those leaves held, summed (the reference's `num_tree_particles`).
    pub expanded_particles: u64,
    /// The depth of the deepest node a trial reached (the reference's
    /// `longest_trial_length`).
    pub longest_trial: usize,
}

/// How much search each real step gets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Budget {
    /// A number of simulations.
    Sims(u64),
    /// Wall-clock decision time per step: the belief update after the previous real step is
    /// charged to it and the search gets the rest, at least 16 simulations
    /// ([`episode`]; a search called on its own gets all of it).
    Time(Duration),
}

/// What the tree offers at a new node (Silver's knowledge levels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Knowledge {
    /// Every action.
    Pure,
    /// The legal actions.
    #[default]
    Legal,
    /// The legal actions, the preferred ones with a prior (`smart_visits`, `smart_value`).
    Smart,
}

/// The rollout policy beyond the tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Rollout {
    /// Uniformly random actions, legal or not.
    Pure,
    /// Uniformly random legal actions.
    #[default]
    Legal,
    /// Uniformly random preferred actions ([`crate::model::SearchHints::preferred_actions`],
    /// from the simulation's history summary), legal ones where the domain prefers none.
    Smart,
    /// A heuristic that reads the simulated hidden state
    /// ([`crate::model::SearchHints::hidden_state_action`]); not a policy an agent could follow.
    HiddenState,
}

/// The planners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlannerKind {
    /// Particle beliefs in the tree.
    Pomcp,
    /// A factored exact belief, tracked apart from the search.
    OoPomcp,
    /// DESPOT (AR-DESPOT with `lambda > 0`) over a weighted particle filter ([`despot`]).
    Despot,
    /// DESPOT whose scenarios are drawn from OO-POMCP's exact factored belief (ours).
    OoDespot,
    /// FV-POMCP: one tree per object factor over OO-POMCP's exact factored belief ([`fv`]).
    FvPomcp,
}

/// Code to run with a planner's prior belief, whichever its type: [`PlannerKind::with_prior`]
/// is the one place that maps a planner to its belief.
/// ```
/// use rademacher::domains::tiger::Tiger;
/// use rademacher::planner::belief::Belief;
/// use rademacher::planner::{Budget, PlannerKind, SearchParams, WithBelief};
/// use rademacher::params::ParamGuard;
/// use rademacher::rng::{stream, Purpose, Rng64};
///
/// /// The prior's memory, whichever belief the planner keeps.
/// struct Memory;
/// impl WithBelief<Tiger> for Memory {
///     type Output = usize;
///     fn run<B: Belief<Tiger>>(self, prior: impl FnOnce(&mut Rng64) -> B) -> usize {
///         prior(&mut stream(1, Purpose::Planner, &[0])).memory_bytes()
///     }
/// }
/// let sp = SearchParams::new(Budget::Sims(1000)).check().unwrap();
/// let particles = PlannerKind::Pomcp.with_prior(&Tiger::default(), &sp, Memory);
/// let factored = PlannerKind::OoPomcp.with_prior(&Tiger::default(), &sp, Memory);
/// assert!(particles > factored); // 1000 particles against two probabilities
/// ```
pub trait WithBelief<M: SearchHints> {
    /// What the code returns.
    type Output;
    /// Run, drawing the prior belief with `prior` from a stream of the caller's choice.
    fn run<B: Belief<M>>(self, prior: impl FnOnce(&mut Rng64) -> B) -> Self::Output;
}

impl PlannerKind {
    /// `POMCP`, `OO-POMCP`, `DESPOT`, `OO-DESPOT` or `FV-POMCP`, for tables, legends and
    /// messages.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Pomcp => "POMCP",
            PlannerKind::OoPomcp => "OO-POMCP",
            PlannerKind::Despot => "DESPOT",
            PlannerKind::OoDespot => "OO-DESPOT",
            PlannerKind::FvPomcp => "FV-POMCP",
        }
    }

    /// The name with the parameters of a run: AR-DESPOT (and OO-AR-DESPOT) for DESPOT with
    /// `lambda > 0`, otherwise [`Self::name`].
    pub fn name_with(self, despot: Option<despot::DespotParams>) -> &'static str {
        match (self, despot) {
            (PlannerKind::Despot, Some(d)) if d.lambda > 0.0 => "AR-DESPOT",
            (PlannerKind::OoDespot, Some(d)) if d.lambda > 0.0 => "OO-AR-DESPOT",
            (p, _) => p.name(),
        }
    }

    /// Whether this is DESPOT or OO-DESPOT (the search that [`SearchParams::despot`] sets).
    pub fn is_despot(self) -> bool {
        matches!(self, PlannerKind::Despot | PlannerKind::OoDespot)
    }

    /// Whether the belief is the exact factored one (OO-POMCP, OO-DESPOT).
    pub fn is_object_oriented(self) -> bool {
        matches!(self, PlannerKind::OoPomcp | PlannerKind::OoDespot)
    }

    /// Check that `params` fit this planner: DESPOT's parameters for DESPOT and only for it,
    /// POMCP's own settings (tree priors, a hidden-state rollout) not for DESPOT.
    pub fn check_params(self, params: &SearchParams) -> Result<()> {
        match (self.is_despot(), &params.despot) {
            (true, None) => {
                return Err(Error::invalid(
                    "planner",
                    format!(
                        "{} needs its parameters (scenarios, xi, lambda)",
                        self.name()
                    ),
                ))
            }
            (false, Some(_)) => {
                return Err(Error::invalid(
                    "scenarios",
                    format!(
                        "and xi and lambda apply to the DESPOT planners, not {}",
                        self.name()
                    ),
                ))
            }
            (true, Some(d)) => {
                d.check()?;
                if params.tree == Knowledge::Smart {
                    return Err(Error::invalid(
                        "tree",
                        "smart gives priors to POMCP's tree; DESPOT has none: use pure or legal",
                    ));
                }
                if params.rollout == Rollout::HiddenState {
                    return Err(Error::invalid(
                        "rollout",
                        "hidden-state reads the hidden state, so it is no policy and no lower \
                         bound for DESPOT: use pure, legal or smart",
                    ));
                }
            }
            (false, None) => {}
        }
        match (self == PlannerKind::FvPomcp, &params.fv) {
            (true, None) => {
                return Err(Error::invalid(
                    "planner",
                    "FV-POMCP needs its factors (a partition of the objects)",
                ))
            }
            (false, Some(_)) => {
                return Err(Error::invalid(
                    "partition",
                    format!(
                        "and the FV weights and backup apply to FV-POMCP, not {}",
                        self.name()
                    ),
                ))
            }
            (true, Some(_)) if params.tree == Knowledge::Smart => {
                return Err(Error::invalid(
                    "tree",
                    "smart gives priors to POMCP's tree; FV-POMCP's factor trees take none: use \
                     pure or legal",
                ))
            }
            (true, Some(_)) if params.reuse => {
                return Err(Error::invalid(
                    "reuse",
                    "FV-POMCP builds its factor trees afresh every step: set reuse off \
                     (--no-reuse)",
                ))
            }
            _ => {}
        }
        if !params.filter.is_exact() && self != PlannerKind::Pomcp {
            return Err(Error::invalid(
                "filter",
                format!(
                    "weighted applies to POMCP; {} keeps its own belief",
                    self.name()
                ),
            ));
        }
        Ok(())
    }

    /// Run `f` with this planner's belief at the model's prior: `params.particle_count()` particles
    /// for POMCP, the exact per-object priors for OO-POMCP.
    pub fn with_prior<M: ObjectFactored, F: WithBelief<M>>(
        self,
        m: &M,
        params: &Checked<SearchParams>,
        f: F,
    ) -> F::Output {
        match self {
            PlannerKind::Pomcp => match params.filter {
                Filter::Exact => f.run(|r| Particles::initial(m, params.particle_count(), r)),
                Filter::Weighted { .. } => {
                    f.run(|r| Weighted::initial(m, params.particle_count(), r))
                }
            },
            PlannerKind::OoPomcp | PlannerKind::OoDespot | PlannerKind::FvPomcp => {
                f.run(|r| ObjectBelief::initial(m, r))
            }
            // The reference's `ParticleBelief`: the prior's support enumerated where small
            // (or `--particles` draws), likelihood weights, resampled below half.
            PlannerKind::Despot => match params.particles {
                Some(n) => f.run(|r| Weighted::initial(m, n, r)),
                None => f.run(|r| Weighted::prior(m, params.particle_count(), r)),
            },
        }
    }
}

fn reuse_default() -> bool {
    true
}

/// POMCP's rule when the belief runs out of particles (particle deprivation: no particle of
/// the tree child reproduced the real observation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Deprivation {
    /// Silver's (the default): the belief is the tree child's particles plus the transforms,
    /// nothing else. When that leaves it empty, the agent stops searching and plays its
    /// rollout policy, at the run's rollout knowledge level, on the fully observable part of
    /// the state, to the end of the episode (`MCTS::Update` returning false, and
    /// `EXPERIMENT::Run`'s `SelectRandom` loop). The record counts those steps.
    #[default]
    Reference,
    /// Ours: rejection-sample up to the particle count (at most `rejection_tries` tries),
    /// and if that finds none, keep the prediction that ignores the observation and plan on.
    Rescue,
}

impl Deprivation {
    /// The rule of every record written before the choice existed.
    pub fn rescue() -> Self {
        Deprivation::Rescue
    }

    /// Whether this is [`Deprivation::Rescue`] (then the field is not written).
    pub fn is_rescue(&self) -> bool {
        *self == Deprivation::Rescue
    }
}

/// POMCP's belief filter between real steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Filter {
    /// Silver's (the default): the tree child's particles, the exact-match rejection filter
    /// ([`Particles::track`]).
    #[default]
    Exact,
    /// Ours: a bootstrap / SIR filter weighted by the observation likelihood, resampled
    /// systematically when the effective sample size falls below `ess_threshold` (in
    /// `(0, 1]`) times the particles ([`weighted`]).
    Weighted {
        /// The resampling threshold, as a fraction of the particles.
        ess_threshold: f64,
    },
}

impl Filter {
    /// The default resampling threshold of the weighted filter.
    pub const ESS_THRESHOLD: f64 = 0.5;

    /// The weighted filter's threshold (`None` for the exact filter).
    pub fn ess_threshold(&self) -> Option<f64> {
        match *self {
            Filter::Exact => None,
            Filter::Weighted { ess_threshold } => Some(ess_threshold),
        }
    }

    /// Whether this is [`Filter::Exact`] (then the field is not written).
    pub fn is_exact(&self) -> bool {
        *self == Filter::Exact
    }
}

/// Search parameters, validated once and shared by both planners.
/// ```
/// use rademacher::params::ParamGuard;
/// use rademacher::planner::{Budget, Rollout, SearchParams};
///
/// let mut sp = SearchParams::new(Budget::Sims(4096)); // the reference's defaults otherwise
/// sp.ucb = 20.0;
/// sp.rollout = Rollout::Legal;
/// let checked = sp.check().unwrap(); // what the planners take
/// assert_eq!(checked.budget, Budget::Sims(4096));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchParams {
    /// The budget per step.
    pub budget: Budget,
    /// UCB1 exploration constant `c >= 0`.
    pub ucb: f64,
    /// Largest depth of a simulation (tree plus rollout); `None`: set by `accuracy`.
    pub max_depth: Option<usize>,
    /// The depth is `ceil(ln(accuracy) / ln(gamma))` unless `max_depth` is given (about 90 at
    /// gamma = 0.95 and the default 0.01).
    pub accuracy: f64,
    /// Tree knowledge.
    pub tree: Knowledge,
    /// The rollout policy.
    pub rollout: Rollout,
    /// Smart tree knowledge: the prior visit count of a preferred action.
    pub smart_visits: u64,
    /// Smart tree knowledge: the prior mean return of a preferred action.
    pub smart_value: f64,
    /// Keep the subtree under the real `(a, o)` as the next step's tree (the reference starts
    /// every step from a fresh tree: `false`).
    #[serde(default = "reuse_default")]
    pub reuse: bool,
    /// POMCP: particles in the initial belief, and the target of rejection sampling after a
    /// deprivation; `None`: the reference's, as many as simulations per step
    /// ([`Self::particle_count`]).
    #[serde(default)]
    pub particles: Option<usize>,
    /// POMCP: perturbed states added to the belief after every real step (Silver's
    /// transforms); `None`: the reference's, a sixteenth of the particles, at least 1
    /// ([`Self::transform_count`]).
    #[serde(default)]
    pub transforms: Option<usize>,
    /// POMCP, ours (not the reference's): after the real step, fill the tree child's particles
    /// up to this many by rejection sampling, then by perturbations, in place of the fixed
    /// transforms. `None`: the reference's rule.
    #[serde(default)]
    pub fill_to: Option<usize>,
    /// POMCP: what happens when no particle of the tree child matches the observation
    /// ([`Deprivation`]). A record without the field ran under [`Deprivation::Rescue`] (every
    /// record written before the choice existed), so the field is written only for the
    /// reference's rule.
    #[serde(
        default = "Deprivation::rescue",
        skip_serializing_if = "Deprivation::is_rescue"
    )]
    pub on_deprivation: Deprivation,
    /// POMCP's belief filter ([`Filter`]); written only when not the reference's exact one.
    #[serde(default, skip_serializing_if = "Filter::is_exact")]
    pub filter: Filter,
    /// POMCP with [`Deprivation::Rescue`]: tries of rejection sampling when no particle
    /// matches the observation.
    pub rejection_tries: usize,
    /// POMCP: tries per wanted transform before giving up; `None`: the reference's
    /// [`TRANSFORM_ATTEMPTS`] ([`Self::transform_attempts`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform_attempts: Option<usize>,
    /// DESPOT's parameters, for the DESPOT planners only ([`despot`]); written only for them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub despot: Option<despot::DespotParams>,
    /// FV-POMCP's factors, weights and backup, for FV-POMCP only ([`fv`]); written only for it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fv: Option<fv::FvParams>,
    /// POMCP, ours (not the reference's): where the model's history summary is the exact
    /// belief (a `.pomdp` table's), every simulation starts from a state drawn from it
    /// ([`crate::model::SearchHints::summary_state`]) in place of the particles, and every
    /// tree and rollout step is credited the belief's expected reward `sum_s b(s) R(s, a)`
    /// ([`crate::model::SearchHints::summary_reward`]) in place of the sampled state's: the
    /// same expectation, without the state's noise (a Rao-Blackwellised return). On Tiger's
    /// file, at c = 44 and 1000 simulations, the rewards alone gave 17.7 +- 1.7 (300
    /// episodes) and the roots drawn from the exact belief as well 19.7 +- 2.1 (200), against
    /// the optimum 19.37. Written only when set.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub exact_belief: bool,
    /// What a time budget counts ([`clock`]): wall time (ours, the default) or the search
    /// thread's CPU time (the reference DESPOT's). Written only when `cpu`.
    #[serde(default, skip_serializing_if = "clock::Clock::is_wall")]
    pub clock: clock::Clock,
}

/// Tries per wanted transform before giving up (the reference's `TransformAttempts`).
pub const TRANSFORM_ATTEMPTS: usize = 1000;

/// Particles when the budget is a time and no count is given.
pub const TIMED_PARTICLES: usize = 1000;

impl SearchParams {
    /// Defaults around a budget: `c` = 1, depth by accuracy 0.01, legal tree and rollout
    /// knowledge, a smart prior of 10 visits at value 1 (Silver's), the reference's particle
    /// budget (as many particles as simulations, a sixteenth of that in transforms) and its
    /// deprivation rule ([`Deprivation::Reference`]). The
    /// discount is the model's ([`crate::model::Pomdp::discount`]).
    pub fn new(budget: Budget) -> Self {
        Self {
            budget,
            ucb: 1.0,
            max_depth: None,
            accuracy: 0.01,
            tree: Knowledge::Legal,
            rollout: Rollout::Legal,
            smart_visits: 10,
            smart_value: 1.0,
            reuse: true,
            particles: None,
            transforms: None,
            fill_to: None,
            on_deprivation: Deprivation::Reference,
            filter: Filter::Exact,
            rejection_tries: 20_000,
            transform_attempts: None,
            despot: None,
            fv: None,
            exact_belief: false,
            clock: clock::Clock::Wall,
        }
    }

    /// POMCP's particle count: `particles`, else the simulations per step (the reference's
    /// `NumStartStates`), else [`TIMED_PARTICLES`] for a time budget.
    pub fn particle_count(&self) -> usize {
        if let Some(d) = &self.despot {
            // DESPOT's budget counts trials, not simulations.
            return self.particles.unwrap_or(d.scenarios.max(TIMED_PARTICLES));
        }
        self.particles.unwrap_or(match self.budget {
            Budget::Sims(n) => n as usize,
            Budget::Time(_) => TIMED_PARTICLES,
        })
    }

    /// POMCP's transforms per real step: `transforms`, else a sixteenth of the particle count,
    /// at least 1 (the reference's `NumTransforms = 2^(doubles - 4)`).
    pub fn transform_count(&self) -> usize {
        self.transforms
            .unwrap_or_else(|| (self.particle_count() / 16).max(1))
    }

    /// Tries per wanted transform: `transform_attempts`, else [`TRANSFORM_ATTEMPTS`].
    pub fn transform_attempts(&self) -> usize {
        self.transform_attempts.unwrap_or(TRANSFORM_ATTEMPTS)
    }

    /// The depth at which a simulation with discount `gamma` stops (tree and rollout steps
    /// together): `max_depth`, else `ceil(ln(accuracy) / ln(gamma))`, at least 1 (unbounded,
    /// `usize::MAX`, at `gamma >= 1`, which a run refuses without `max_depth`).
    pub fn depth_limit(&self, gamma: f64) -> usize {
        self.max_depth.unwrap_or_else(|| {
            if gamma >= 1.0 {
                usize::MAX
            } else if gamma <= 0.0 {
                1
            } else {
                ((self.accuracy.ln() / gamma.ln()).ceil() as usize).max(1)
            }
        })
    }

    /// Whether the search needs the history summary (smart tree or rollout knowledge).
    pub fn uses_knowledge(&self) -> bool {
        self.tree == Knowledge::Smart || self.rollout == Rollout::Smart || self.exact_belief
    }
}

impl ParamGuard for SearchParams {
    fn check_ref(&self) -> Result<()> {
        match self.budget {
            Budget::Sims(0) => return Err(Error::range("sims", 0, "at least 1")),
            Budget::Time(d) if d.is_zero() => return Err(Error::range("time_ms", 0, "at least 1")),
            _ => {}
        }
        if !(self.ucb.is_finite() && self.ucb >= 0.0) {
            return Err(Error::range("ucb", num(self.ucb), "a finite number >= 0"));
        }
        if self.max_depth == Some(0) {
            return Err(Error::range("max_depth", 0, "at least 1"));
        }
        check_open("accuracy", self.accuracy, 0.0, 1.0)?;
        if !(self.smart_value.is_finite()) {
            return Err(Error::range(
                "smart_value",
                num(self.smart_value),
                "a finite number",
            ));
        }
        if self.particles == Some(0) {
            return Err(Error::range("particles", 0, "at least 1"));
        }
        if self.fill_to == Some(0) {
            return Err(Error::range("fill_to", 0, "at least 1"));
        }
        if let Some(t) = self.filter.ess_threshold() {
            if !(t > 0.0 && t <= 1.0) {
                return Err(Error::range("ess_threshold", num(t), "in (0, 1]"));
            }
            if self.fill_to.is_some() {
                return Err(Error::invalid(
                    "fill_to",
                    "applies to the exact filter, not the weighted one",
                ));
            }
        }
        if self.transform_attempts == Some(0) {
            return Err(Error::range("transform_attempts", 0, "at least 1"));
        }
        if let Some(d) = &self.despot {
            d.check()?;
        }
        Ok(())
    }
}
