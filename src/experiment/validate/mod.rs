//! # Validating Theorem 1 against the exact uniform deviation
//!
//! For a factor model, its prior `b_i`, a root action `a`, a horizon `H` and a training set of
//! `n` samples, the exact deviation `sup_pi |Q_pi(b_i, a) - Q_hat_pi(b_i, a)|` over all trees is
//! one signed backward induction ([`exact_deviation`](crate::bound::deviation::exact_deviation)): weights `+1/n` at the samples'
//! `(o_0, c')` and `-b_i(c) T(c'|c,a) O(o|c',a)` over the true belief, computed for both signs
//! at once, plus the root term `mean(r) - E[r]`.
//!
//! A trial draws fresh training sets and measures two deviations:
//! - the **per-factor** `D = max_a sum_i sup_pi |Q_i,pi - Q_hat_i,pi|` over each factor's own
//!   trees (what the paper's argument and the per-factor form bound);
//! - the **joint** deviation `max_a sup_pi |Q_pi - Q_hat_pi|` over the trees of `M_C` itself
//!   (the product model): Theorem 1's left side. On the same `n` joint samples it computes the
//!   same-sample `R_hat` of each root action's class (exact supremum, Monte Carlo signs), which
//!   the joint-class forms of [`crate::bound::joint`] take, so each of those is evaluated per trial as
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

mod cost;
mod run;

pub use cost::*;
pub use run::*;

use crate::bound::joint::{ClassEnvelope, JointForm};
use crate::bound::BoundTerms;
use crate::domains::spec::DomainSpec;
use crate::error::{Error, Result};
use crate::experiment::runner::Shard;
use crate::io::Header;
use crate::model::partition::Partition;
use crate::params::Checked;
use serde::{Deserialize, Serialize};

/// Schema version of validation records.
pub const SCHEMA_VERSION: u32 = 5;

/// Coordinate tag of the streams that estimate a bound's `R_hat` (trials use their index).
pub(crate) const R_HAT_TAG: u64 = u64::MAX;

/// Factor coordinate of the joint (product-model) training sets.
const JOINT_TAG: usize = usize::MAX;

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
    /// Count the agent cell in `K` (multiplies each `|S_i|` by `L`); false when left out.
    #[serde(default)]
    pub count_agent_cell: bool,
    /// Cap on the nodes of one induction.
    pub max_nodes: u64,
    /// The instance file, when one was given (else instance 0 of the seed).
    #[serde(default)]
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
    /// [`crate::bound::joint`]): only the joint forms.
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
