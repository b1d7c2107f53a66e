//! # Bounds against a planner's real error, at the prior and after real steps
//!
//! On any object-factored domain's joint model (the toy's in `figure planner-error`), POMCP (particles) and OO-POMCP (the factored belief) search
//! with `n` simulations and depth `H + 1` (the root action and `H` more) from a belief `b_t`
//! reached after `t` real steps, and each root estimate `Q_hat(b_t, a)` is compared with the
//! exact optimum `Q*(b_t, a)` at the same depth, `E_b[Rbar(s, a)] + gamma sup_pi sum b(c) T O
//! V_pi`: the induction of [`crate::policy_tree::induction`] with the belief's weights.
//!
//! - **The beliefs.** For `t > 0`, trajectory `j` draws a true state from the prior and takes
//!   `t` uniformly random actions in it (a fixed behaviour policy, so that both planners and
//!   every `n` face the same beliefs); its exact belief `b_t` is the Bayes filter
//!   ([`crate::model::at_belief::bayes_update`]) over all `L^n` object configurations. The
//!   beliefs after `t = 2` are the prefixes of those after `t = 5`.
//! - **The planners track their own beliefs.** Each planner searches at every one of the `t`
//!   steps, is told the trajectory's action and observation, and updates as in a real episode
//!   ([`crate::planner::agent::Agent`]): POMCP with 1000 particles at every `n` (not the
//!   reference's particles = simulations, so that `n` changes the search alone), from the tree
//!   child's particles refilled to 500 by rejection (`fill_to`); OO-POMCP by the per-object Bayes update. It then searches from
//!   that belief with the subtree it kept. The record gives how far each planner's per-object
//!   marginals are from the exact ones (total variation).
//! - **The bounds** are computed at each trajectory's own `b_t`
//!   ([`crate::model::at_belief::AtBelief`]): the joint-class forms of [`crate::bound::joint`] (valid
//!   for the class of the model's trees under their assumptions; `n` samples of `b_t`, the
//!   same-sample `R_hat`, computed up to `max_joint_n`) and the paper's forms, with `R_hat` on
//!   `min(n, max_joint_n)` samples. They bound the deviation of an `n`-sample mean over a
//!   fixed tree class. A planner's estimate is not such a mean (its samples follow its own
//!   adaptive choices), so comparing them is a check of scale, not a test of a theorem.

use crate::bound::joint::{class_envelope, joint_forms_at, JointForm};

/// POMCP's particles in the planner-error check, whatever the simulation budget.
const PARTICLES: usize = 1000;
use crate::bound::BoundTerms;
use crate::error::{Error, Result};
use crate::experiment::validate::{bound_forms_on, Variants};
use crate::experiment::DomainSpec;
use crate::io::Header;
use crate::model::at_belief::{bayes_update, AtBelief};
use crate::model::object::{ObjState, ObjectDomain, ObjectModel};
use crate::model::partition::Partition;
use crate::model::{ActionId, Explicit, Generative, ObjectFactored, Pomdp};
use crate::params::{Checked, ParamGuard};
use crate::planner::agent::Agent;
use crate::planner::belief::Belief;
use crate::planner::search::Tree;
use crate::planner::{Budget, PlannerKind, SearchParams, WithBelief};
use crate::policy_tree::{Induction, RootEntry};
use crate::rng::{stream, Purpose, Rng64};
use crate::stats::quantile;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Schema version of planner-error records.
pub const SCHEMA_VERSION: u32 = 3;

/// Default largest `n` at which the joint-class forms are computed (the same-sample `R_hat`
/// costs about `n` times the work of one induction).
pub const DEFAULT_MAX_JOINT_N: usize = 1000;

/// `Q*(b, a)` for every action at depth `horizon` after the root action.
pub fn q_star<M: Explicit>(m: &M, horizon: usize) -> Result<Vec<f64>> {
    let mut init = Vec::new();
    m.initial_distribution(&mut init);
    let (mut trans, mut obs) = (Vec::new(), Vec::new());
    (0..m.num_actions())
        .map(|a| {
            let r: f64 = init.iter().map(|(s, p)| p * m.expected_reward(s, a)).sum();
            if horizon == 0 {
                return Ok(r);
            }
            let mut entries = Vec::new();
            for (s, p) in &init {
                m.transitions(s, a, &mut trans);
                for (s2, pt) in &trans {
                    m.observations(a, s2, &mut obs);
                    for &(o, po) in &obs {
                        entries.push(RootEntry {
                            obs: o,
                            state: s2.clone(),
                            source: 0,
                            weight: p * pt * po,
                        });
                    }
                }
            }
            let g = Induction::new(m, horizon, 1, 1, vec![1.0], u64::MAX)?.sup(&entries)?;
            Ok(r + m.discount() * g[0])
        })
        .collect()
}

/// Parameters of a planner-error run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerErrorParams {
    /// The planners.
    pub planners: Vec<PlannerKind>,
    /// Simulation counts `n`.
    pub ns: Vec<usize>,
    /// Trials per planner, `n` and number of steps (and trajectories per `t > 0`).
    pub trials: usize,
    /// Depth `H` after the root action.
    pub horizon: usize,
    /// UCB constant.
    pub ucb: f64,
    /// Failure probability of the bounds.
    pub delta: f64,
    /// Sign draws for the bounds' `R_hat`.
    pub sigma_draws: usize,
    /// Real steps `t` before the check (0 is the prior).
    pub steps: Vec<usize>,
    /// Largest `n` at which the joint-class forms are computed.
    pub max_joint_n: usize,
}

impl ParamGuard for PlannerErrorParams {
    fn check_ref(&self) -> Result<()> {
        if self.planners.is_empty() {
            return Err(Error::invalid("planners", "give at least one planner"));
        }
        if self.ns.is_empty() || self.ns.contains(&0) {
            return Err(Error::range("n", 0, "whole numbers >= 1 (simulations)"));
        }
        if self.trials == 0 {
            return Err(Error::range("trials", 0, "at least 1"));
        }
        if self.horizon > 4 {
            return Err(Error::range("horizon", self.horizon, "0..=4"));
        }
        crate::bound::check_delta(self.delta)?;
        if self.sigma_draws < 2 {
            return Err(Error::range("sigma_draws", self.sigma_draws, "at least 2"));
        }
        if self.steps.is_empty() {
            return Err(Error::invalid("steps", "give at least one step count"));
        }
        if let Some(&t) = self.steps.iter().find(|&&t| t > 20) {
            return Err(Error::range("steps", t, "0..=20"));
        }
        if self.max_joint_n == 0 {
            return Err(Error::range("max_joint_n", 0, "at least 1"));
        }
        Ok(())
    }
}

/// One belief the planners are checked at, with its exact values and bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeliefPoint {
    /// Real steps taken to reach it.
    pub steps: usize,
    /// The trajectory (0 at the prior).
    pub trajectory: usize,
    /// The real actions and observations (each observation as the domain serialises it).
    pub history: Vec<(ActionId, serde_json::Value)>,
    /// States with positive probability.
    pub support: usize,
    /// `Q*(b, a)` per action.
    pub q_star: Vec<f64>,
    /// Per `n` (in `ns` order): the paper's forms, `R_hat` on `min(n, max_joint_n)` samples.
    pub paper: Vec<Variants>,
    /// Per `n`: the joint-class forms (max over actions), when `n <= max_joint_n`.
    pub joint: Vec<Option<Vec<(JointForm, BoundTerms)>>>,
    /// Per `n` (where the joint forms are), per action: the empirical optimum
    /// `max_pi Q_hat_pi(b, a)` on the joint forms' own samples.
    #[serde(default)]
    pub empirical: Vec<Option<Vec<f64>>>,
}

/// A joint-class form against the trials' errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointCheck {
    /// The form.
    pub form: JointForm,
    /// Its mean over the trials' beliefs.
    pub bound_mean: f64,
    /// Trials whose `max_a` error is above their own belief's bound.
    pub exceedances: usize,
    /// Trials whose chosen action's error is above it.
    pub chosen_exceedances: usize,
}

/// One number of steps, planner and `n`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerErrorRow {
    /// Real steps before the check.
    pub steps: usize,
    /// The planner.
    pub planner: PlannerKind,
    /// Simulations.
    pub n: usize,
    /// `max_a |Q_hat - Q*|` per trial.
    pub errors: Vec<f64>,
    /// Their mean.
    pub error_mean: f64,
    /// Their 95th percentile.
    pub error_p95: f64,
    /// `|Q_hat - Q*|` at the action the planner chose (its most valuable), per trial.
    pub chosen_errors: Vec<f64>,
    /// Their mean.
    pub chosen_error_mean: f64,
    /// 95th percentile of the same.
    pub chosen_error_p95: f64,
    /// Mean simple regret `max_a Q*(b, a) - Q*(b, chosen)`.
    pub regret_mean: f64,
    /// The paper's forms at `n` (the unfactored model, the planner's), mean over the trials'
    /// beliefs.
    pub bounds: Variants,
    /// The joint-class forms at `n`, when computed.
    pub joint: Option<Vec<JointCheck>>,
    /// Mean over trials of the mean over objects of the total variation between the
    /// planner's and the exact per-object marginals, at the searched belief.
    pub belief_tv_mean: f64,
    /// Tracking steps where no particle (POMCP) or object prediction matched.
    pub deprivations: usize,
    /// Per root action, the mean over trials of its root visits.
    #[serde(default)]
    pub visits_mean: Vec<f64>,
    /// Per root action, the mean of `Q_hat - Q*` over the trials that visited it (signed: below
    /// 0 when the planner's averages fall short of the optimum; `None` when never visited).
    #[serde(default)]
    pub signed_error_mean: Vec<Option<f64>>,
}

/// The empirical optimum at one `(t, n)`: `max_pi Q_hat_pi(b, a)` on the same `n` samples the
/// joint forms were computed on, against `Q*(b, a)`. Since `Q*(b, a) = max_pi Q_pi(b, a)`,
/// `|max_pi Q_hat_pi - Q*| <= sup_pi |Q_hat_pi - Q_pi|`, so every valid joint form bounds its
/// error at `delta`: here the bound is a theorem about the estimator, unlike the planners'.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmpiricalOptimumRow {
    /// Real steps before the check.
    pub steps: usize,
    /// Samples per root action.
    pub n: usize,
    /// `max_a |max_pi Q_hat_pi(b, a) - Q*(b, a)|` per belief (one sample set each).
    pub errors: Vec<f64>,
    /// Their mean.
    pub error_mean: f64,
    /// Per root action, the mean of the signed error `max_pi Q_hat_pi - Q*` (at least 0 in
    /// expectation: a maximum of unbiased means is biased up).
    pub signed_error_mean: Vec<f64>,
    /// Each joint form held to the errors: `(form, beliefs whose error exceeds its bound there,
    /// Clopper-Pearson 95% interval of the rate)`.
    pub exceedances: Vec<(JointForm, usize, [f64; 2])>,
}

/// A planner-error record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerErrorRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// Parameters.
    pub params: PlannerErrorParams,
    /// The instance.
    pub instance: DomainSpec,
    /// The beliefs, by steps then trajectory.
    pub beliefs: Vec<BeliefPoint>,
    /// One row per number of steps, planner and `n`.
    pub rows: Vec<PlannerErrorRow>,
    /// The empirical optimum per number of steps and `n` (where the joint forms are).
    #[serde(default)]
    pub empirical_optimum: Vec<EmpiricalOptimumRow>,
}

impl PlannerErrorRecord {
    /// `Q*` at the prior, if the record has it.
    pub fn q_star_prior(&self) -> Option<&[f64]> {
        self.beliefs
            .iter()
            .find(|b| b.steps == 0)
            .map(|b| b.q_star.as_slice())
    }
}

/// A trajectory's real actions and observations, and the exact belief they lead to.
type Trajectory<D> = (
    Vec<(ActionId, <D as ObjectDomain>::Obs)>,
    Vec<(ObjState<<D as ObjectDomain>::Known>, f64)>,
);

/// What one trial measured.
struct TrialOutcome {
    root: Vec<(ActionId, u64, f64)>,
    error: f64,
    chosen_error: f64,
    regret: f64,
    tv: f64,
    deprived: usize,
}

/// Per-object marginals of a belief over the toy's states.
fn exact_marginals<D: ObjectDomain>(
    toy: &ObjectModel<D>,
    belief: &[(ObjState<D::Known>, f64)],
) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = (0..toy.num_objects())
        .map(|j| vec![0.0; toy.object_domain(j)])
        .collect();
    for (s, p) in belief {
        for (j, row) in out.iter_mut().enumerate() {
            row[toy.object_value(s, j)] += p;
        }
    }
    out
}

/// Mean over objects of the total variation between marginals `q` and `exact`.
fn marginal_tv(q: &[Vec<f64>], exact: &[Vec<f64>]) -> f64 {
    let per: Vec<f64> = exact
        .iter()
        .zip(q)
        .map(|(e, q)| 0.5 * e.iter().zip(q).map(|(p, q)| (p - q).abs()).sum::<f64>())
        .collect();
    per.iter().sum::<f64>() / per.len() as f64
}

/// One checked trial: track along the trajectory's history, then search from the tracked
/// belief with a fresh tree and compare the root values with `Q*`.
struct CheckedTrial<'a, D: ObjectDomain> {
    toy: &'a ObjectModel<D>,
    sp: &'a Checked<SearchParams>,
    history: &'a [(ActionId, D::Obs)],
    q_star: &'a [f64],
    exact: &'a [Vec<f64>],
    rng: Rng64,
}

impl<D: ObjectDomain> WithBelief<ObjectModel<D>> for CheckedTrial<'_, D> {
    type Output = TrialOutcome;
    fn run<B: Belief<ObjectModel<D>>>(
        mut self,
        prior: impl FnOnce(&mut Rng64) -> B,
    ) -> TrialOutcome {
        let (toy, sp, rng) = (self.toy, self.sp, &mut self.rng);
        let mut agent = Agent::new(toy, prior(rng));
        let mut deprived = 0;
        for &(a, o) in self.history {
            agent.plan(toy, sp, rng);
            deprived += usize::from(agent.observe(toy, a, &o, sp, rng).deprived);
        }
        // The kept subtree's statistics are returns over a shorter depth (its nodes were
        // deeper in the earlier searches), so the checked search starts a fresh tree from the
        // tracked belief.
        agent.tree = Tree::new();
        let res = agent.plan(toy, sp, rng);
        let qs = self.q_star;
        let err = res
            .root
            .iter()
            .filter(|(_, visits, _)| *visits > 0)
            .map(|&(a, _, q)| (q - qs[a]).abs())
            .fold(0.0, f64::max);
        let best = qs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let chosen_q = res
            .root
            .iter()
            .find(|(a, _, _)| *a == res.action)
            .map_or(0.0, |x| x.2);
        TrialOutcome {
            root: res.root.clone(),
            error: err,
            chosen_error: (chosen_q - qs[res.action]).abs(),
            regret: best - qs[res.action],
            tv: marginal_tv(&agent.belief.object_marginals(toy), self.exact),
            deprived,
        }
    }
}

fn mean_terms<'a>(xs: impl Iterator<Item = &'a BoundTerms>) -> BoundTerms {
    let v: Vec<&BoundTerms> = xs.collect();
    let n = v.len() as f64;
    let complexity = v.iter().map(|t| t.complexity).sum::<f64>() / n;
    let range = v.iter().map(|t| t.range).sum::<f64>() / n;
    BoundTerms {
        complexity,
        range,
        total: complexity + range,
    }
}

/// The beliefs after `t` steps: the prior for `t = 0`, else one per trajectory.
fn trajectories<D: ObjectDomain>(
    toy: &ObjectModel<D>,
    t: usize,
    count: usize,
    seed: u64,
) -> Result<Vec<Trajectory<D>>> {
    let m = toy.model();
    let mut prior = Vec::new();
    m.initial_distribution(&mut prior);
    if t == 0 {
        // One copy per trial, so that the empirical optimum and the bounds are measured on as
        // many independent sample sets at the prior as after real steps.
        return Ok(vec![(Vec::new(), prior); count]);
    }
    (0..count as u64)
        .into_par_iter()
        .map(|j| {
            let mut env = stream(seed, Purpose::Planner, &[u64::MAX, j]);
            let mut s = toy.initial_state(&mut env);
            let mut belief = prior.clone();
            let mut history = Vec::with_capacity(t);
            for _ in 0..t {
                let a = env.random_range(0..toy.num_actions());
                let st = toy.step(&s, a, &mut env);
                belief = bayes_update(m, &belief, a, &st.obs)?;
                history.push((a, st.obs));
                s = st.next;
            }
            Ok((history, belief))
        })
        .collect()
}

/// `Q*`, and the bounds at every `n`, at one belief.
fn belief_point<D: ObjectDomain>(
    domain: &Arc<D>,
    toy: &ObjectModel<D>,
    params: &PlannerErrorParams,
    (steps, trajectory): (usize, usize),
    (history, belief): Trajectory<D>,
    seed: u64,
) -> Result<BeliefPoint> {
    let h = params.horizon;
    let at = AtBelief::new(toy.model(), belief)?;
    let q_star = q_star(&at, h)?;
    let envelopes = (0..at.num_actions())
        .into_par_iter()
        .map(|a| class_envelope(&at, a, h, u64::MAX))
        .collect::<Result<Vec<_>>>()?;
    let joint_partition = Partition::canonical(domain.num_objects(), 1)?;
    let (mut paper, mut joint, mut empirical) = (Vec::new(), Vec::new(), Vec::new());
    for &n in &params.ns {
        let k = n.min(params.max_joint_n);
        let (per_action, forms) = joint_forms_at(
            &at,
            &envelopes,
            k,
            h,
            params.sigma_draws,
            params.delta,
            seed,
            [steps as u64, trajectory as u64, k as u64, u64::MAX - 1],
            u64::MAX,
        )?;
        let r_hat: Vec<f64> = per_action.iter().map(|(_, r)| r.raw).collect();
        let (fp, ff, fr) =
            bound_forms_on(domain, &joint_partition, &[r_hat], h, params.delta, 1.0)?;
        paper.push(Variants {
            paper: fp.at(n as u64)?,
            paper_finite: ff.at(n as u64)?,
            per_factor: fr.at(n as u64)?,
        });
        joint.push((k == n).then_some(forms));
        empirical.push(if k == n {
            let prefix = [steps as u64, trajectory as u64, k as u64, u64::MAX - 1];
            let ones = crate::rademacher::SignDraws::ones(k);
            Some(
                (0..at.num_actions())
                    .map(|a| {
                        // The samples joint_forms_at drew for this action.
                        let c = [prefix[0], prefix[1], prefix[2], prefix[3], a as u64];
                        let ts = crate::rademacher::training::keyed_training_set(
                            &at,
                            seed,
                            Purpose::Validation,
                            k,
                            &c,
                        );
                        Ok(crate::rademacher::exact::exact_sup(&at, &ts, h, &ones, u64::MAX)?.0[0])
                    })
                    .collect::<Result<Vec<f64>>>()?,
            )
        } else {
            None
        });
    }
    Ok(BeliefPoint {
        steps,
        trajectory,
        history: history
            .iter()
            .map(|(a, o)| {
                serde_json::to_value(o)
                    .map(|v| (*a, v))
                    .map_err(|e| Error::invalid("an observation", e.to_string()))
            })
            .collect::<Result<_>>()?,
        support: at.belief().len(),
        q_star,
        paper,
        joint,
        empirical,
    })
}

/// Run the planner-error check.
pub fn run(
    params: &PlannerErrorParams,
    spec: &DomainSpec,
    seed: u64,
) -> Result<PlannerErrorRecord> {
    let params = params.clone().check()?;
    crate::with_domain!(spec, |d| run_on(&params, d, spec, seed))
}

/// [`run`] on a built domain; `spec` names it in the record.
pub fn run_on<D: ObjectDomain>(
    params: &Checked<PlannerErrorParams>,
    domain: Arc<D>,
    spec: &DomainSpec,
    seed: u64,
) -> Result<PlannerErrorRecord> {
    let toy = ObjectModel::new(domain.clone());
    let h = params.horizon;
    let mut beliefs: Vec<BeliefPoint> = Vec::new();
    let (mut rows, mut empirical_optimum) = (Vec::new(), Vec::new());
    for &t in &params.steps {
        let trajs = trajectories(&toy, t, params.trials, seed)?;
        let marginals: Vec<Vec<Vec<f64>>> = trajs
            .iter()
            .map(|(_, b)| exact_marginals(&toy, b))
            .collect();
        let histories: Vec<Vec<(ActionId, D::Obs)>> =
            trajs.iter().map(|(hist, _)| hist.clone()).collect();
        let points = trajs
            .into_par_iter()
            .enumerate()
            .map(|(j, tb)| belief_point(&domain, &toy, params, (t, j), tb, seed))
            .collect::<Result<Vec<_>>>()?;
        for (ni, &n) in params.ns.iter().enumerate() {
            for &kind in &params.planners {
                let mut sp = SearchParams::new(Budget::Sims(n as u64));
                // The committed record ran under our rescue from deprivation.
                sp.on_deprivation = crate::planner::Deprivation::Rescue;
                sp.max_depth = Some(h + 1);
                sp.ucb = params.ucb;
                // A belief of its own size at every n, refilled after each real step, so that
                // n measures the search alone (not the reference's particles = sims).
                sp.particles = Some(PARTICLES);
                sp.fill_to = Some(PARTICLES / 2);
                let sp = sp.check()?;
                let per_trial: Vec<TrialOutcome> = (0..params.trials)
                    .into_par_iter()
                    .map(|i| {
                        let j = i % points.len();
                        let key: Vec<u64> = if t == 0 {
                            vec![n as u64, i as u64, kind as u64]
                        } else {
                            vec![n as u64, i as u64, kind as u64, t as u64]
                        };
                        let trial = CheckedTrial {
                            toy: &toy,
                            sp: &sp,
                            history: &histories[j],
                            q_star: &points[j].q_star,
                            exact: &marginals[j],
                            rng: stream(seed, Purpose::Planner, &key),
                        };
                        kind.with_prior(&toy, &sp, trial)
                    })
                    .collect();
                let errors: Vec<f64> = per_trial.iter().map(|x| x.error).collect();
                let chosen: Vec<f64> = per_trial.iter().map(|x| x.chosen_error).collect();
                let of_trial = |i: usize| &points[i % points.len()];
                let bounds = Variants {
                    paper: mean_terms((0..params.trials).map(|i| &of_trial(i).paper[ni].paper)),
                    paper_finite: mean_terms(
                        (0..params.trials).map(|i| &of_trial(i).paper[ni].paper_finite),
                    ),
                    per_factor: mean_terms(
                        (0..params.trials).map(|i| &of_trial(i).paper[ni].per_factor),
                    ),
                };
                let joint = points[0].joint[ni].as_ref().map(|forms| {
                    forms
                        .iter()
                        .enumerate()
                        .map(|(fi, &(form, _))| {
                            let bound_of = |i: usize| {
                                of_trial(i).joint[ni].as_ref().expect("computed for this n")[fi]
                                    .1
                                    .total
                            };
                            JointCheck {
                                form,
                                bound_mean: (0..params.trials).map(bound_of).sum::<f64>()
                                    / params.trials as f64,
                                exceedances: (0..params.trials)
                                    .filter(|&i| errors[i] > bound_of(i))
                                    .count(),
                                chosen_exceedances: (0..params.trials)
                                    .filter(|&i| chosen[i] > bound_of(i))
                                    .count(),
                            }
                        })
                        .collect()
                });
                rows.push(PlannerErrorRow {
                    steps: t,
                    planner: kind,
                    n,
                    error_mean: errors.iter().sum::<f64>() / errors.len() as f64,
                    error_p95: quantile(&errors, 0.95),
                    chosen_error_mean: chosen.iter().sum::<f64>() / chosen.len() as f64,
                    chosen_error_p95: quantile(&chosen, 0.95),
                    chosen_errors: chosen,
                    regret_mean: per_trial.iter().map(|x| x.regret).sum::<f64>()
                        / per_trial.len() as f64,
                    belief_tv_mean: per_trial.iter().map(|x| x.tv).sum::<f64>()
                        / per_trial.len() as f64,
                    deprivations: per_trial.iter().map(|x| x.deprived).sum(),
                    visits_mean: (0..toy.num_actions())
                        .map(|a| {
                            per_trial
                                .iter()
                                .map(|x| x.root.iter().find(|r| r.0 == a).map_or(0, |r| r.1) as f64)
                                .sum::<f64>()
                                / per_trial.len() as f64
                        })
                        .collect(),
                    signed_error_mean: (0..toy.num_actions())
                        .map(|a| {
                            let d: Vec<f64> = per_trial
                                .iter()
                                .enumerate()
                                .filter_map(|(i, x)| {
                                    x.root
                                        .iter()
                                        .find(|r| r.0 == a && r.1 > 0)
                                        .map(|r| r.2 - of_trial(i).q_star[a])
                                })
                                .collect();
                            (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
                        })
                        .collect(),
                    errors,
                    bounds,
                    joint,
                });
            }
        }
        empirical_optimum.extend(empirical_rows(t, &params.ns, &points));
        beliefs.extend(points);
    }
    Ok(PlannerErrorRecord {
        header: Header::new("planner-error", SCHEMA_VERSION, seed),
        params: (**params).clone(),
        instance: spec.clone(),
        beliefs,
        rows,
        empirical_optimum,
    })
}

/// The empirical optimum's rows at `t` steps: per `n` where the joint forms are, its error at
/// every belief against every form's bound there.
fn empirical_rows(t: usize, ns: &[usize], points: &[BeliefPoint]) -> Vec<EmpiricalOptimumRow> {
    let mut out = Vec::new();
    for (ni, &n) in ns.iter().enumerate() {
        let Some(forms) = points[0].joint[ni].as_ref() else {
            continue;
        };
        let signed: Vec<Vec<f64>> = points
            .iter()
            .map(|p| {
                let e = p.empirical[ni]
                    .as_ref()
                    .expect("computed with the joint forms");
                e.iter().zip(&p.q_star).map(|(e, q)| e - q).collect()
            })
            .collect();
        let errors: Vec<f64> = signed
            .iter()
            .map(|d| d.iter().map(|x| x.abs()).fold(0.0, f64::max))
            .collect();
        let actions = points[0].q_star.len();
        let exceedances = forms
            .iter()
            .enumerate()
            .map(|(fi, &(form, _))| {
                let k = points
                    .iter()
                    .zip(&errors)
                    .filter(|(p, e)| **e > p.joint[ni].as_ref().expect("computed")[fi].1.total)
                    .count();
                let (lo, hi) = crate::stats::clopper_pearson(k, points.len(), 0.95);
                (form, k, [lo, hi])
            })
            .collect();
        out.push(EmpiricalOptimumRow {
            steps: t,
            n,
            error_mean: errors.iter().sum::<f64>() / errors.len() as f64,
            signed_error_mean: (0..actions)
                .map(|a| signed.iter().map(|d| d[a]).sum::<f64>() / signed.len() as f64)
                .collect(),
            errors,
            exceedances,
        });
    }
    out
}
