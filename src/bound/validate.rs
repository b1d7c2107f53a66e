//! # Validating Theorem 1 against the exact uniform deviation
//!
//! For a factor model, its prior `b_i`, a root action `a`, a horizon `H` and a training set of
//! `n` samples, the exact deviation `sup_pi |Q_pi(b_i, a) - Q_hat_pi(b_i, a)|` over all trees is
//! one signed backward induction ([`exact_deviation`]): weights `+1/n` at the samples'
//! `(o_0, c')` and `-b_i(c) T(c'|c,a) O(o|c',a)` over the true belief, computed for both signs
//! at once, plus the root term `mean(r) - E[r]`.
//!
//! A trial draws fresh training sets and measures two deviations:
//! - the **per-factor** `D = max_a sum_i sup_pi |Q_i,pi - Q_hat_i,pi|` over each factor's own
//!   trees (what the paper's argument and the per-factor form bound);
//! - the **joint** deviation `max_a sup_pi |Q_pi - Q_hat_pi|` over the trees of `M_C` itself
//!   (the product model): Theorem 1's left side. On the same `n` joint samples it computes the
//!   same-sample `R_hat` of each root action's class (exact supremum, Monte Carlo signs), which
//!   the joint-class forms of [`super::joint`] take, so each of those is evaluated per trial as
//!   the theorem prescribes.
//!
//! Every variant is held to the joint deviation: its exceedance (the share of trials where some
//! action's deviation is above that action's bound), with a Clopper-Pearson 95% interval, and
//! the ratio of its mean value to the 95th percentile of the joint deviation. Only the joint
//! forms are valid for `M_C`'s class; the paper's Eq. (7) and the per-factor form are reported
//! beside them, labelled as not valid for it.
//!
//! The paper-form and per-factor bounds take `R_hat_{i,a}` estimated once per
//! `(factorisation, n)` on an independent training set of size `n` (exact supremum, Monte
//! Carlo signs), as those forms are used in practice.

use super::joint::{
    class_envelope, joint_bound, same_sample_rademacher, ClassEnvelope, JointForm,
    SameSampleRademacher,
};
use super::{paper, paper_finite, per_factor, BoundForm, BoundTerms, PaperInputs, PerFactorInputs};
use crate::error::{Error, Result};
use crate::experiment::runner::{self, check_header, Experiment, Progress, RunOptions, Shard};
use crate::experiment::DomainSpec;
use crate::io::Header;
use crate::model::object::{Factorisation, ObjectDomain, ProductModel, RewardScale};
use crate::model::partition::Partition;
use crate::model::{ActionId, Explicit, Factored, Generative, Pomdp};
use crate::params::Checked;
use crate::policy_tree::overlay::Overlay;
use crate::rademacher::exact::exact_sup;
use crate::rademacher::training::{keyed_training_set, TrainingSet};
use crate::rademacher::SignDraws;
use crate::rng::{stream, Purpose};
use crate::with_domain;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Schema version of validation records.
pub const SCHEMA_VERSION: u32 = 5;

/// Coordinate tag of the streams that estimate a bound's `R_hat` (trials use their index).
pub(crate) const R_HAT_TAG: u64 = u64::MAX;

/// Factor coordinate of the joint (product-model) training sets.
const JOINT_TAG: usize = usize::MAX;

/// The exact uniform deviation of one model, root action and horizon, for many training sets:
/// the true belief's part of the signed objective is walked once ([`Overlay`]), and each
/// training set adds its samples.
pub struct DeviationOracle<'m, M: Explicit> {
    overlay: Overlay<'m, M>,
    action: ActionId,
    true_reward: f64,
}

impl<'m, M: Explicit> DeviationOracle<'m, M> {
    /// The oracle for root action `a` from the model's initial distribution.
    pub fn new(m: &'m M, a: ActionId, horizon: usize, node_cap: u64) -> Result<Self> {
        let mut init = Vec::new();
        m.initial_distribution(&mut init);
        let true_reward: f64 = init.iter().map(|(c, p)| p * m.expected_reward(c, a)).sum();
        let mut fixed = Vec::new();
        if horizon > 0 {
            let (mut trans, mut obs) = (Vec::new(), Vec::new());
            for (c, pc) in &init {
                m.transitions(c, a, &mut trans);
                for (c2, pt) in &trans {
                    m.observations(a, c2, &mut obs);
                    for &(o, po) in &obs {
                        fixed.push((o, c2.clone(), -pc * pt * po));
                    }
                }
            }
        }
        // Draw 0 takes the weights as they are (Q_hat - Q), draw 1 negated (Q - Q_hat).
        let overlay = Overlay::new(m, horizon, &fixed, vec![1.0, -1.0], node_cap)?;
        Ok(Self {
            overlay,
            action: a,
            true_reward,
        })
    }

    /// `sup_pi |Q_pi(b, a) - Q_hat_pi(b, a)|` over every tree, where `ts` holds samples of the
    /// oracle's action from the initial distribution.
    pub fn deviation(&self, ts: &TrainingSet<M::State, M::Obs>) -> Result<f64> {
        let (up, down) = self.signed(ts)?;
        Ok(up.max(down))
    }

    /// `(sup_pi (Q_hat_pi - Q_pi), sup_pi (Q_pi - Q_hat_pi))`: both one-sided deviations.
    pub fn signed(&self, ts: &TrainingSet<M::State, M::Obs>) -> Result<(f64, f64)> {
        if ts.is_empty() {
            return Err(Error::range("n", 0, "a whole number >= 1 (samples)"));
        }
        if ts.action != self.action {
            return Err(Error::invalid(
                "training set",
                format!(
                    "samples of action {} given to the oracle of action {}",
                    ts.action, self.action
                ),
            ));
        }
        let n = ts.len() as f64;
        let mean_r = ts.samples.iter().map(|x| x.reward).sum::<f64>() / n;
        let c0 = mean_r - self.true_reward;
        let sparse: Vec<(M::Obs, M::State, f64)> = ts
            .samples
            .iter()
            .map(|x| (x.obs, x.next.clone(), 1.0 / n))
            .collect();
        let g = self.overlay.sup(&sparse, &[1.0, -1.0])?;
        let gamma = self.overlay.discount();
        Ok((c0 + gamma * g[0], -c0 + gamma * g[1]))
    }
}

/// `sup_pi |Q_pi(b, a) - Q_hat_pi(b, a)|` over every tree of `horizon`, where `b` is the
/// model's initial distribution and `ts` holds samples of `ts.action` from it. For many
/// training sets of one action, build a [`DeviationOracle`] once instead.
pub fn exact_deviation<M: Explicit>(
    m: &M,
    ts: &TrainingSet<M::State, M::Obs>,
    horizon: usize,
    node_cap: u64,
) -> Result<f64> {
    if ts.is_empty() {
        return Err(Error::range("n", 0, "a whole number >= 1 (samples)"));
    }
    DeviationOracle::new(m, ts.action, horizon, node_cap)?.deviation(ts)
}

/// Parameters of a validation run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidateParams {
    /// Sample sizes `n`.
    pub ns: Vec<usize>,
    /// Trials per `(factorisation, n)`.
    pub trials: usize,
    /// Failure probability.
    pub delta: f64,
    /// Horizon `H`.
    pub horizon: usize,
    /// Factorisations.
    pub partitions: Vec<Partition>,
    /// Monte Carlo sign draws for each bound's `R_hat`.
    pub sigma_draws: usize,
    /// Count the agent cell in `K` (multiplies each `|S_i|` by `L`).
    pub count_agent_cell: bool,
    /// Cap on the nodes of one induction.
    pub max_nodes: u64,
    /// The instance file, when one was given (else instance 0 of the seed).
    pub instance_file: Option<String>,
}

impl ValidateParams {
    /// The checked set, for a domain of `objects` objects.
    pub fn check_for(&self, objects: usize) -> Result<Checked<Self>> {
        self.check_ranges(objects)?;
        Ok(Checked::new(self.clone()))
    }

    fn check_ranges(&self, objects: usize) -> Result<()> {
        if self.ns.is_empty() {
            return Err(Error::invalid("n", "give at least one sample size"));
        }
        if self.ns.contains(&0) {
            return Err(Error::range("n", 0, "whole numbers >= 1 (samples)"));
        }
        if self.trials == 0 {
            return Err(Error::range("trials", 0, "at least 1"));
        }
        if !(self.delta > 0.0 && self.delta < 1.0) {
            return Err(Error::range("delta", self.delta, "(0, 1)"));
        }
        if self.sigma_draws < 2 {
            return Err(Error::range("sigma_draws", self.sigma_draws, "at least 2"));
        }
        if self.horizon > 8 {
            return Err(Error::range(
                "horizon",
                self.horizon,
                "0..=8 for validation (the belief's observation tree grows like 16^H)",
            ));
        }
        crate::model::partition::check_distinct(&self.partitions, "factors")?;
        for p in &self.partitions {
            if p.objects() != objects {
                return Err(Error::invalid(
                    "partitions",
                    format!(
                        "{p} covers {} objects, but the instance has {objects}",
                        p.objects()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// How often the deviation exceeded each variant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Exceedance {
    /// Eq. (7) verbatim.
    pub paper: f64,
    /// Eq. (7) with the finite-horizon range.
    pub paper_finite: f64,
    /// The per-factor form (the paper's argument; not valid for `M_C`'s class).
    pub per_factor: f64,
}

/// Exceedance of the complexity terms alone.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComplexityOnly {
    /// `D > 2 max_{i,a} R_hat_{i,a}` (Eq. 7's term).
    pub paper: f64,
    /// `D > 2 max_a sum_i R_hat_{i,a}` (the per-factor form's term).
    pub per_factor: f64,
}

/// The three variants at one `n`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Variants {
    /// Eq. (7) verbatim.
    pub paper: BoundTerms,
    /// Eq. (7) with the finite-horizon range.
    pub paper_finite: BoundTerms,
    /// The per-factor form (the paper's argument; not valid for `M_C`'s class).
    pub per_factor: BoundTerms,
}

/// One `(factorisation, n)` of a validation run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidateRow {
    /// The factorisation.
    pub partition: Partition,
    /// `|C|`.
    pub factors: usize,
    /// Sample size.
    pub n: usize,
    /// `R_hat_{i,a}` at this `n`, factor-major (`[i][a]`).
    pub r_hat: Vec<Vec<f64>>,
    /// `max_{i,a} R_hat_{i,a}` (Eq. 7's).
    pub r_hat_max: f64,
    /// `max_a sum_i R_hat_{i,a}` (the per-factor form's).
    pub r_hat_factor_sum: f64,
    /// The bounds.
    pub bounds: Variants,
    /// Fraction of trials whose deviation exceeded each bound.
    pub exceedance: Exceedance,
    /// Fraction of trials whose deviation exceeded each variant's complexity term alone:
    /// would the bound still hold if its concentration term were negligible?
    pub exceedance_complexity_only: ComplexityOnly,
    /// Mean deviation over trials.
    pub deviation_mean: f64,
    /// 95th percentile of the deviation.
    pub deviation_p95: f64,
    /// Largest deviation.
    pub deviation_max: f64,
    /// Every trial's deviation, in trial order.
    pub deviations: Vec<f64>,
    /// The joint deviation over `M_C`'s own trees, and every variant's coverage of it.
    pub joint: JointSummary,
}

/// A bound variant, as validation reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Eq. (7) verbatim.
    Paper,
    /// Eq. (7) with the horizon-H range.
    PaperFinite,
    /// The per-factor form.
    PerFactor,
    /// A joint-class form.
    Joint(JointForm),
}

impl Variant {
    /// Every variant, in table order.
    pub const ALL: [Variant; 6] = [
        Self::Paper,
        Self::PaperFinite,
        Self::PerFactor,
        Self::Joint(JointForm::WorstRange),
        Self::Joint(JointForm::ClassRange),
        Self::Joint(JointForm::Bernstein),
    ];

    /// A label that says what the variant is and whether it is a proof for `M_C`'s class.
    pub fn label(self) -> String {
        match self {
            Self::Paper => "Eq. (7) verbatim (not valid for M_C)".into(),
            Self::PaperFinite => "Eq. (7), horizon-H range (not valid for M_C)".into(),
            Self::PerFactor => "per-factor (paper's argument; not valid for M_C)".into(),
            Self::Joint(f) => format!("{} (valid)", f.label()),
        }
    }

    /// True when the variant's proof holds for the trees of `M_C` (module docs of
    /// [`super::joint`]): only the joint forms.
    pub fn valid_for_joint_class(self) -> bool {
        matches!(self, Self::Joint(_))
    }
}

/// One variant held to the joint deviation over a row's trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// The variant.
    pub variant: Variant,
    /// Whether its proof holds for `M_C`'s class.
    pub valid_for_joint_class: bool,
    /// Mean over trials of `max_a bound_a` (constant across trials for the paper and
    /// per-factor forms).
    pub bound_mean: f64,
    /// Mean complexity term (of the action with the largest bound).
    pub complexity_mean: f64,
    /// Mean concentration term (likewise).
    pub range_mean: f64,
    /// Trials where some action's joint deviation exceeded that action's bound.
    pub exceeded: usize,
    /// Trials.
    pub trials: usize,
    /// `exceeded / trials` (the theorem: at most delta).
    pub rate: f64,
    /// Clopper-Pearson 95% interval of the exceedance probability.
    pub ci95: [f64; 2],
    /// `bound_mean` over the 95th percentile of the joint deviation; absent when that
    /// percentile is 0 (at horizon 0 or 1 the deviation can be 0 in every trial, and the ratio
    /// is then undefined, not large).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio_to_p95: Option<f64>,
    /// How much room the bound has: the factor `c` it could be scaled by and still cover the
    /// joint deviation at the row's `delta`, and the exceedance of `c x bound` on a grid.
    pub calibration: Calibration,
}

/// A bound's slack against the joint deviation over a row's trials. A trial exceeds `c x
/// bound` when some action's deviation is above `c` times that action's bound, that is when
/// `q_t = max_a J_{t,a} / B_{t,a} > c`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// The smallest `c` whose exceedance rate is at most `delta`: the `(floor(delta T) + 1)`-th
    /// largest `q_t` over the `T` trials (0 when `floor(delta T) >= T`). At most 1 exactly when
    /// the bound itself covers at `delta`; a `c` of 1/5 says the bound could be divided by 5
    /// before it fails on these trials. Absent when no finite `c` covers (a zero bound under a
    /// positive deviation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_min: Option<f64>,
    /// `1 / c_min`, the factor the bound could be divided by (absent when `c_min` is 0 or
    /// absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slack: Option<f64>,
    /// Exceedance of `c x bound` at each `c` of [`CALIBRATION_GRID`]: `(c, trials exceeded,
    /// Clopper-Pearson 95% interval of the rate)`.
    pub grid: Vec<(f64, usize, [f64; 2])>,
}

/// The factors `c` at which [`Calibration::grid`] reports the exceedance of `c x bound`.
pub const CALIBRATION_GRID: [f64; 12] = [
    0.005, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.7, 0.85, 1.0,
];

impl Calibration {
    /// From the per-trial ratios `q_t` (module docs of [`Calibration`]) at failure rate `delta`.
    pub fn of(ratios: &[f64], delta: f64) -> Self {
        let t = ratios.len();
        let mut desc = ratios.to_vec();
        desc.sort_by(|a, b| b.total_cmp(a));
        let allowed = (delta * t as f64).floor() as usize;
        let c_min = desc.get(allowed).copied().unwrap_or(0.0).max(0.0);
        let c_min = c_min.is_finite().then_some(c_min);
        let grid = CALIBRATION_GRID
            .iter()
            .map(|&c| {
                let k = ratios.iter().filter(|&&q| q > c).count();
                let (lo, hi) = crate::stats::clopper_pearson(k, t, 0.95);
                (c, k, [lo, hi])
            })
            .collect();
        Self {
            c_min,
            slack: c_min.filter(|&c| c > 0.0).map(|c| 1.0 / c),
            grid,
        }
    }
}

/// The joint deviation of one row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointSummary {
    /// Per trial, `max_a sup_pi |Q_pi - Q_hat_pi|` over `M_C`'s trees.
    pub deviations: Vec<f64>,
    /// Mean joint deviation.
    pub deviation_mean: f64,
    /// 95th percentile of the joint deviation.
    pub deviation_p95: f64,
    /// Largest joint deviation.
    pub deviation_max: f64,
    /// Per root action, the class envelope (exact range, worst-case range, variance).
    pub envelopes: Vec<ClassEnvelope>,
    /// Mean over trials of `max_a R_mc`, the same-sample `R_hat` of `M_C`'s class (centred at
    /// the class range's middle).
    pub r_hat_mean: f64,
    /// Fraction of trials whose joint deviation exceeded `2 R_hat_max` (Eq. 7's complexity term)
    /// and `2 max_a sum_i R_hat_{i,a}` (the per-factor form's).
    pub exceedance_complexity_only: ComplexityOnly,
    /// Every variant's coverage, in [`Variant::ALL`] order.
    pub coverage: Vec<Coverage>,
}

impl JointSummary {
    /// The coverage entry of `v`.
    pub fn coverage_of(&self, v: Variant) -> Option<&Coverage> {
        self.coverage.iter().find(|c| c.variant == v)
    }
}

/// A validation record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidateRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// Parameters.
    pub params: ValidateParams,
    /// False while the run is under way or was interrupted.
    pub complete: bool,
    /// Units `(factorisation, n)` finished.
    pub units_done: usize,
    /// Units in the run (or in the shard).
    pub units_total: usize,
    /// The shard this record holds (absent for a whole run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// The instance (for the toy, its tables; for another domain, its parameters).
    pub instance: DomainSpec,
    /// One row per finished `(factorisation, n)`, in canonical order.
    pub rows: Vec<ValidateRow>,
}

/// The `p`-quantile (0..=1) of `xs` by the nearest-rank method.
pub fn quantile(xs: &[f64], p: f64) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// The three bound forms of any domain's factored model; `cell` multiplies each factor's
/// object configurations in `K` (the known part's configurations, or 1).
pub fn bound_forms_on<D: ObjectDomain>(
    domain: &Arc<D>,
    partition: &Partition,
    r_hat: &[Vec<f64>],
    horizon: usize,
    delta: f64,
    cell: f64,
) -> Result<(BoundForm, BoundForm, BoundForm)> {
    let model = Factorisation::new(domain.clone(), partition, RewardScale::Split)?;
    let factors = model.factors();
    let actions = factors[0].num_actions();
    let k_states: f64 = factors
        .iter()
        .map(|f| f.object_configurations() * cell)
        .sum();
    let r_hat_max = r_hat.iter().flatten().copied().fold(0.0, f64::max);
    let r_hat_sum = (0..actions)
        .map(|a| r_hat.iter().map(|row| row[a]).sum::<f64>())
        .fold(0.0, f64::max);
    let p = PaperInputs {
        r_hat_max,
        r_max: crate::experiment::reward_range(&**domain),
        gamma: domain.discount(),
        actions,
        k_states,
        delta,
    };
    let pf = PerFactorInputs {
        r_hat_sum,
        factor_ranges: factors
            .iter()
            .map(|f| {
                let (lo, hi) = f.reward_bounds();
                hi - lo
            })
            .collect(),
        gamma: domain.discount(),
        actions,
        delta,
        horizon: Some(horizon),
    };
    Ok((paper(&p)?, paper_finite(&p, horizon)?, per_factor(&pf)?))
}

pub(crate) fn coords(
    partition: &Partition,
    n: usize,
    trial: u64,
    factor: usize,
    action: ActionId,
) -> [u64; 5] {
    [
        partition.key(),
        n as u64,
        trial,
        factor as u64,
        action as u64,
    ]
}

pub(crate) fn training<M: Generative>(
    m: &M,
    seed: u64,
    n: usize,
    c: &[u64; 5],
) -> TrainingSet<M::State, M::Obs> {
    keyed_training_set(m, seed, Purpose::Validation, n, c)
}

/// What one trial measures on the joint model: per action, the deviation and each joint
/// form's bound.
struct JointTrial {
    deviation: Vec<f64>,
    r_hat: Vec<SameSampleRademacher>,
}

/// One `(factorisation, n)`, on the domain `spec` names.
pub fn validate_row(
    spec: &DomainSpec,
    partition: &Partition,
    n: usize,
    params: &Checked<ValidateParams>,
    seed: u64,
) -> Result<ValidateRow> {
    let cell = if params.count_agent_cell {
        spec.known_configurations()
    } else {
        1.0
    };
    with_domain!(spec, |d| validate_row_on(
        &d, cell, partition, n, params, seed
    ))
}

/// One `(factorisation, n)` on any domain; `cell` as in [`bound_forms_on`].
///
/// ```
/// use rademacher::bound::validate::{validate_row_on, ValidateParams};
/// use rademacher::domains::rock_sample::RockSample;
/// use rademacher::model::partition::Partition;
/// use std::sync::Arc;
///
/// let rs = Arc::new(RockSample::new(3, 2, false, 1).unwrap());
/// let partition = Partition::parse("0,1", 2).unwrap();
/// let params = ValidateParams {
///     ns: vec![50],
///     trials: 10,
///     delta: 0.05,
///     horizon: 2,
///     partitions: vec![partition.clone()],
///     sigma_draws: 50,
///     count_agent_cell: false,
///     max_nodes: 1_000_000,
///     instance_file: None,
/// }
/// .check_for(2)
/// .unwrap();
/// let row = validate_row_on(&rs, 1.0, &partition, 50, &params, 1).unwrap();
/// for c in row.joint.coverage.iter().filter(|c| c.valid_for_joint_class) {
///     assert_eq!(c.trials, 10); // each valid bound, held to the exact joint deviation
/// }
/// ```
pub fn validate_row_on<D: ObjectDomain>(
    domain: &Arc<D>,
    cell: f64,
    partition: &Partition,
    n: usize,
    params: &Checked<ValidateParams>,
    seed: u64,
) -> Result<ValidateRow> {
    let model = Factorisation::new(domain.clone(), partition, RewardScale::Split)?;
    let factors = model.factors();
    let actions = factors[0].num_actions();
    let h = params.horizon;
    let pairs: Vec<(usize, ActionId)> = (0..factors.len())
        .flat_map(|i| (0..actions).map(move |a| (i, a)))
        .collect();
    let r_flat = pairs
        .par_iter()
        .map(|&(i, a)| -> Result<f64> {
            let c = coords(partition, n, R_HAT_TAG, i, a);
            let ts = training(&factors[i], seed, n, &c);
            let signs = SignDraws::monte_carlo(
                n,
                params.sigma_draws,
                &mut stream(seed, Purpose::Signs, &c),
            )?;
            let (v, _) = exact_sup(&factors[i], &ts, h, &signs, params.max_nodes)?;
            Ok(signs.mean_se(&v).mean)
        })
        .collect::<Result<Vec<f64>>>()?;
    let r_hat: Vec<Vec<f64>> = r_flat.chunks(actions).map(|c| c.to_vec()).collect();
    let (fp, ff, fr) = bound_forms_on(domain, partition, &r_hat, h, params.delta, cell)?;
    let n64 = n as u64;
    let bounds = Variants {
        paper: fp.at(n64)?,
        paper_finite: ff.at(n64)?,
        per_factor: fr.at(n64)?,
    };
    // The true belief's part of each deviation, walked once for all trials.
    let factor_oracles = pairs
        .par_iter()
        .map(|&(i, a)| DeviationOracle::new(&factors[i], a, h, params.max_nodes))
        .collect::<Result<Vec<_>>>()?;
    let product = ProductModel::new(&model);
    let joint_oracles = (0..actions)
        .into_par_iter()
        .map(|a| DeviationOracle::new(&product, a, h, params.max_nodes))
        .collect::<Result<Vec<_>>>()?;
    let envelopes = (0..actions)
        .into_par_iter()
        .map(|a| class_envelope(&product, a, h, params.max_nodes))
        .collect::<Result<Vec<_>>>()?;
    let trials = (0..params.trials as u64)
        .into_par_iter()
        .map(|t| -> Result<(f64, JointTrial)> {
            let mut per_action = vec![0.0; actions];
            for (&(i, a), oracle) in pairs.iter().zip(&factor_oracles) {
                let ts = training(&factors[i], seed, n, &coords(partition, n, t, i, a));
                per_action[a] += oracle.deviation(&ts)?;
            }
            let d = per_action.into_iter().fold(0.0, f64::max);
            let mut joint = JointTrial {
                deviation: Vec::with_capacity(actions),
                r_hat: Vec::with_capacity(actions),
            };
            for (a, oracle) in joint_oracles.iter().enumerate() {
                let c = coords(partition, n, t, JOINT_TAG, a);
                let ts = keyed_training_set(&product, seed, Purpose::Validation, n, &c);
                joint.deviation.push(oracle.deviation(&ts)?);
                let signs = SignDraws::monte_carlo(
                    n,
                    params.sigma_draws,
                    &mut stream(seed, Purpose::Signs, &c),
                )?;
                joint.r_hat.push(same_sample_rademacher(
                    &product,
                    &ts,
                    h,
                    &signs,
                    params.max_nodes,
                )?);
            }
            Ok((d, joint))
        })
        .collect::<Result<Vec<_>>>()?;
    let deviations: Vec<f64> = trials.iter().map(|t| t.0).collect();
    let joint = joint_summary(
        &trials.iter().map(|t| &t.1).collect::<Vec<_>>(),
        &envelopes,
        &bounds,
        params.delta,
    )?;
    let share = |xs: &[f64], b: f64| xs.iter().filter(|&&d| d > b).count() as f64 / xs.len() as f64;
    let frac = |b: f64| share(&deviations, b);
    Ok(ValidateRow {
        partition: partition.clone(),
        factors: partition.len(),
        n,
        r_hat_max: r_hat.iter().flatten().copied().fold(0.0, f64::max),
        r_hat_factor_sum: fr.complexity / 2.0,
        r_hat,
        exceedance: Exceedance {
            paper: frac(bounds.paper.total),
            paper_finite: frac(bounds.paper_finite.total),
            per_factor: frac(bounds.per_factor.total),
        },
        exceedance_complexity_only: ComplexityOnly {
            paper: frac(bounds.paper.complexity),
            per_factor: frac(bounds.per_factor.complexity),
        },
        bounds,
        deviation_mean: deviations.iter().sum::<f64>() / deviations.len() as f64,
        deviation_p95: quantile(&deviations, 0.95),
        deviation_max: deviations.iter().copied().fold(0.0, f64::max),
        deviations,
        joint,
    })
}

/// Hold every variant to the joint deviations of `trials`.
fn joint_summary(
    trials: &[&JointTrial],
    envelopes: &[ClassEnvelope],
    fixed: &Variants,
    delta: f64,
) -> Result<JointSummary> {
    let actions = envelopes.len();
    let deviations: Vec<f64> = trials
        .iter()
        .map(|t| t.deviation.iter().copied().fold(0.0, f64::max))
        .collect();
    let p95 = quantile(&deviations, 0.95);
    let nt = trials.len();
    let mut coverage = Vec::new();
    for v in Variant::ALL {
        let (mut exceeded, mut sum, mut sum_c, mut sum_r) = (0, 0.0, 0.0, 0.0);
        let mut ratios = Vec::with_capacity(nt);
        for t in trials {
            let per_action: Vec<BoundTerms> = match v {
                Variant::Paper => vec![fixed.paper; actions],
                Variant::PaperFinite => vec![fixed.paper_finite; actions],
                Variant::PerFactor => vec![fixed.per_factor; actions],
                Variant::Joint(form) => (0..actions)
                    .map(|a| joint_bound(form, &envelopes[a], &t.r_hat[a], actions, delta))
                    .collect::<Result<_>>()?,
            };
            if t.deviation
                .iter()
                .zip(&per_action)
                .any(|(d, b)| *d > b.total)
            {
                exceeded += 1;
            }
            ratios.push(
                t.deviation
                    .iter()
                    .zip(&per_action)
                    .map(|(&d, b)| match (d > 0.0, b.total > 0.0) {
                        (false, _) => 0.0,
                        (true, true) => d / b.total,
                        (true, false) => f64::INFINITY,
                    })
                    .fold(0.0, f64::max),
            );
            let top = per_action
                .iter()
                .copied()
                .max_by(|x, y| x.total.total_cmp(&y.total))
                .expect("at least one action");
            sum += top.total;
            sum_c += top.complexity;
            sum_r += top.range;
        }
        let (lo, hi) = crate::stats::clopper_pearson(exceeded, nt, 0.95);
        let bound_mean = sum / nt as f64;
        coverage.push(Coverage {
            variant: v,
            valid_for_joint_class: v.valid_for_joint_class(),
            bound_mean,
            complexity_mean: sum_c / nt as f64,
            range_mean: sum_r / nt as f64,
            exceeded,
            trials: nt,
            rate: exceeded as f64 / nt as f64,
            ci95: [lo, hi],
            ratio_to_p95: (p95 > 0.0).then(|| bound_mean / p95),
            calibration: Calibration::of(&ratios, delta),
        });
    }
    let r_hat_mean = trials
        .iter()
        .map(|t| {
            t.r_hat
                .iter()
                .zip(envelopes)
                .map(|(r, e)| r.centred((e.lo + e.hi) / 2.0))
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .sum::<f64>()
        / nt as f64;
    let share = |b: f64| deviations.iter().filter(|&&d| d > b).count() as f64 / nt as f64;
    Ok(JointSummary {
        deviation_mean: deviations.iter().sum::<f64>() / nt as f64,
        deviation_p95: p95,
        deviation_max: deviations.iter().copied().fold(0.0, f64::max),
        envelopes: envelopes.to_vec(),
        r_hat_mean,
        exceedance_complexity_only: ComplexityOnly {
            paper: share(fixed.paper.complexity),
            per_factor: share(fixed.per_factor.complexity),
        },
        coverage,
        deviations,
    })
}

/// Run every `(factorisation, n)` on the domain `inst` names, writing the record after each
/// one.
///
/// Rows already in `resume` (a record of the same parameters, seed and instance) are kept, not
/// recomputed.
pub fn run(
    params: &ValidateParams,
    inst: &DomainSpec,
    seed: u64,
    opts: &RunOptions<'_, ValidateRecord>,
) -> Result<ValidateRecord> {
    let exp = ValidateRun::new(params, inst, seed)?;
    crate::experiment::cost::check_validate(&exp.params, inst, seed)?;
    runner::run(&exp, opts)
}

/// A validation as an [`Experiment`]: units are `(factorisation, n)`, run one after another
/// (each is parallel over its trials).
#[derive(Debug)]
pub struct ValidateRun {
    params: Checked<ValidateParams>,
    instance: DomainSpec,
    seed: u64,
    units: Vec<(usize, usize)>,
}

impl ValidateRun {
    /// The run, with its parameters checked against the instance.
    pub fn new(params: &ValidateParams, instance: &DomainSpec, seed: u64) -> Result<Self> {
        let checked = params.check_for(instance.num_objects()?)?;
        let units = (0..params.partitions.len())
            .flat_map(|p| params.ns.iter().map(move |&n| (p, n)))
            .collect();
        Ok(Self {
            params: checked,
            instance: instance.clone(),
            seed,
            units,
        })
    }

    /// The run a record was written by.
    pub fn of_record(rec: &ValidateRecord) -> Result<Self> {
        Self::new(&rec.params, &rec.instance, rec.header.seed)
    }
}

impl Experiment for ValidateRun {
    type Unit = ValidateRow;
    type Record = ValidateRecord;
    const KIND: &'static str = "validate";
    const SCHEMA: u32 = SCHEMA_VERSION;

    fn seed(&self) -> u64 {
        self.seed
    }
    fn units(&self) -> usize {
        self.units.len()
    }
    fn run_unit(&self, u: usize) -> Result<ValidateRow> {
        let (p, n) = self.units[u];
        validate_row(
            &self.instance,
            &self.params.partitions[p],
            n,
            &self.params,
            self.seed,
        )
    }
    fn position(&self, r: &ValidateRow) -> Option<usize> {
        self.units
            .iter()
            .position(|&(p, n)| self.params.partitions[p] == r.partition && n == r.n)
    }
    fn sequential(&self) -> bool {
        true
    }
    fn record(
        &self,
        header: Header,
        progress: Progress,
        shard: Option<Shard>,
        rows: Vec<ValidateRow>,
    ) -> ValidateRecord {
        ValidateRecord {
            header,
            params: (*self.params).clone(),
            complete: progress.complete,
            units_done: progress.units_done,
            units_total: progress.units_total,
            shard,
            instance: self.instance.clone(),
            rows,
        }
    }
    fn open(
        &self,
        rec: &ValidateRecord,
        what: &str,
    ) -> Result<(Option<Shard>, bool, Vec<ValidateRow>)> {
        check_header(self, &rec.header, what)?;
        if rec.params != *self.params || rec.instance != self.instance {
            return Err(Error::invalid(
                what,
                "was written with other parameters or another instance; rerun with the same flags",
            ));
        }
        Ok((rec.shard, rec.complete, rec.rows.clone()))
    }
}

/// Read a validation record, checking its kind and schema version.
/// The samples of `M_C` that trial 0 of every row drew, per root action, with their sign
/// keys: `bound --joint --samples` on this file gives trial 0's joint bounds exactly.
pub fn export_trial_samples(
    params: &Checked<ValidateParams>,
    instance: &DomainSpec,
    seed: u64,
) -> Result<super::samples::JointSamples> {
    let groups: Vec<(Partition, usize)> = params
        .partitions
        .iter()
        .flat_map(|p| params.ns.iter().map(move |&n| (p.clone(), n)))
        .collect();
    crate::with_domain!(instance, |d| super::samples::export(
        &d,
        instance,
        &groups,
        params.horizon,
        seed,
        |p, n, a| coords(p, n, 0, JOINT_TAG, a)
    ))
}

/// Read a validation record (its header first).
pub fn load_record(path: &std::path::Path) -> Result<ValidateRecord> {
    let header = crate::io::read_header(path)?;
    header.expect(path, "validate", SCHEMA_VERSION)?;
    crate::io::read_json(path, "a validation record")
}

#[cfg(test)]
mod tests {
    use super::Calibration;
    use proptest::prelude::*;

    /// Brute force: the smallest candidate `c` (0 or a trial's ratio) whose exceedance count
    /// is at most `floor(delta T)`.
    fn c_min_by_scan(q: &[f64], delta: f64) -> f64 {
        let allowed = (delta * q.len() as f64).floor() as usize;
        std::iter::once(0.0)
            .chain(q.iter().copied())
            .filter(|&c| q.iter().filter(|&&x| x > c).count() <= allowed)
            .fold(f64::INFINITY, f64::min)
    }

    proptest! {
        #[test]
        fn c_min_is_the_smallest_covering_factor(
            q in prop::collection::vec(0.0f64..2.0, 1..60),
            delta in 0.001f64..0.5,
        ) {
            let cal = Calibration::of(&q, delta);
            let c = cal.c_min.unwrap();
            prop_assert_eq!(c, c_min_by_scan(&q, delta));
            // Scaled by c the bound covers at delta; any smaller c that is a ratio does not.
            let allowed = (delta * q.len() as f64).floor() as usize;
            prop_assert!(q.iter().filter(|&&x| x > c).count() <= allowed);
            if c > 0.0 {
                prop_assert!(q.iter().filter(|&&x| x >= c).count() > allowed);
            }
        }
    }

    #[test]
    fn slack_and_grid_on_a_hand_case() {
        // 20 trials, delta 0.05: one trial may exceed. Ratios 0.01..0.20.
        let q: Vec<f64> = (1..=20).map(|i| i as f64 / 100.0).collect();
        let cal = Calibration::of(&q, 0.05);
        assert_eq!(cal.c_min, Some(0.19));
        assert!((cal.slack.unwrap() - 1.0 / 0.19).abs() < 1e-12);
        let at = |c: f64| cal.grid.iter().find(|g| g.0 == c).unwrap().1;
        assert_eq!(at(0.1), 10);
        assert_eq!(at(0.2), 0);
        assert_eq!(at(0.02), 18);
        // No trial: nothing to calibrate against, c = 0 covers.
        assert_eq!(Calibration::of(&[], 0.05).c_min, Some(0.0));
        assert_eq!(Calibration::of(&[f64::INFINITY], 0.05).c_min, None);
    }
}
