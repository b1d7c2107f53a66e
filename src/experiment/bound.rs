//! # The bound calculator behind `rademacher bound`
//!
//! Inputs come either from an `estimate` record (one row per factorisation and horizon) or
//! from numbers given directly. Every row holds the three variants at each requested `n`, both
//! terms apart, and, for a target error, the smallest `n` that reaches it.
//!
//! Two things a reader of a row must know:
//! - **Per instance, never averaged.** With several instances a row holds, for each variant,
//!   the largest bound over them (and the largest `n` for the target): a bound that holds for
//!   each instance at `delta`. An average of bounds is not a bound for any one instance.
//! - **Plug-in or not.** Theorem 1 at `n` wants `R_hat` measured on those `n` samples. An
//!   estimate record measures it on `k` samples (its `samples`), so a row at `n != k` is a
//!   *plug-in estimate* of the bound, labelled `plug_in` with `r_hat_samples = k`; only the row
//!   at `n = k` uses the `R_hat` its theorem names. Numbers given directly are plug-in unless
//!   `r_hat_samples` is given and equals `n`. (`rademacher validate` measures `R_hat` at every
//!   `n` it reports.)
//!
//! The joint-class forms ([`joint_rows`]) cannot take an `R_hat` measured elsewhere: the theorem
//! wants it on the same `n` samples whose deviation it bounds. `rademacher bound --joint`
//! therefore draws `n` samples of `M_C` per root action, measures the same-sample `R_hat` and
//! the class envelope, and reports the three forms (the maximum over root actions).

use crate::bound::{
    paper, paper_finite, per_factor, BoundForm, BoundTerms, PaperInputs, PerFactorInputs,
};
use crate::error::{Error, Result};
use crate::experiment::estimate::EstimateRecord;
use crate::io::Header;
use crate::model::partition::Partition;
use serde::{Deserialize, Serialize};

/// Schema version of bound records.
pub const SCHEMA_VERSION: u32 = 2;

/// A variant at one `n`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VariantAt {
    /// The terms.
    #[serde(flatten)]
    pub terms: BoundTerms,
    /// The smallest `n` reaching the target error (`None`: unreachable or no target).
    pub n_for_target: Option<u64>,
}

/// One row: a factorisation (if known), a horizon (if known) and an `n`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundRow {
    /// The factorisation.
    pub partition: Option<Partition>,
    /// `|C|`.
    pub factors: Option<usize>,
    /// Horizon of the trees.
    pub horizon: Option<usize>,
    /// Sample size.
    pub n: u64,
    /// Instances the row is the largest over (1 for numbers).
    pub instances: usize,
    /// The samples `R_hat` was measured on (`None`: not given).
    pub r_hat_samples: Option<usize>,
    /// True unless `R_hat` was measured on this row's `n` samples: the row is then a plug-in
    /// estimate of the bound, not the bound Theorem 1 states at `n`.
    pub plug_in: bool,
    /// `K` used by Eq. (7).
    pub k_states: f64,
    /// `R_hat_max` used by Eq. (7) (the largest over instances).
    pub r_hat_max: f64,
    /// Eq. (7) verbatim.
    pub paper: VariantAt,
    /// Eq. (7) with the finite-horizon range (when the horizon is known).
    pub paper_finite: Option<VariantAt>,
    /// The per-factor form (when the factors are known): the paper's argument, not valid for
    /// `M_C`'s own class.
    pub per_factor: Option<VariantAt>,
}

/// A bound record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundRecord {
    /// Version, kind, crate version, RNG, seed (the source record's, or 0).
    #[serde(flatten)]
    pub header: Header,
    /// What was asked.
    pub params: BoundParams,
    /// What each variant is, as a reader of the JSON should take it.
    #[serde(default)]
    pub labels: VariantLabels,
    /// The rows.
    pub rows: Vec<BoundRow>,
}

/// The validity of each variant of a bound record, stated in the record itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantLabels {
    /// Eq. (7) verbatim.
    pub paper: String,
    /// Eq. (7) with the horizon-H range.
    pub paper_finite: String,
    /// The per-factor form.
    pub per_factor: String,
}

impl Default for VariantLabels {
    fn default() -> Self {
        let not = "not valid for M_C's own trees (docs/src/paper.md, \"Theorem 1\"); at |C| = 1 valid apart from R_hat's unbudgeted Monte Carlo error, and only where R_hat was measured at the row's n (plug_in false)";
        Self {
            paper: format!("Eq. (7) verbatim: {not}"),
            paper_finite: format!("Eq. (7) with the horizon-H range: {not}"),
            per_factor: format!("per-factor form (the paper's argument made explicit): {not}"),
        }
    }
}

/// What was asked of the calculator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundParams {
    /// Sample sizes.
    pub ns: Vec<u64>,
    /// Failure probability.
    pub delta: f64,
    /// Target error to invert for.
    pub target_error: Option<f64>,
    /// Horizon filter (with a record) or the trees' horizon (with numbers).
    pub horizon: Option<usize>,
    /// Whether `K` counts the agent cell.
    pub count_agent_cell: bool,
    /// The estimate record read, if any.
    pub from: Option<String>,
    /// The numbers given, if any.
    pub numbers: Option<Numbers>,
}

/// Bound inputs given as numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Numbers {
    /// `R_hat` (each factor's, for the per-factor form).
    pub r_hat: f64,
    /// `R_max` (each factor's range, for the per-factor form).
    pub r_max: f64,
    /// Discount.
    pub gamma: f64,
    /// `|A|`.
    pub actions: usize,
    /// `K`.
    pub k_states: f64,
    /// The factorisation, when given.
    pub partition: Option<Partition>,
    /// The samples `R_hat` was measured on, when given.
    #[serde(default)]
    pub r_hat_samples: Option<usize>,
}

/// The largest of several instances' bounds at `n`, and the largest `n` any of them needs for
/// the target (`None` when one never reaches it): a statement that holds for each instance.
fn worst_at(forms: &[BoundForm], n: u64, target: Option<f64>) -> Result<VariantAt> {
    let mut worst: Option<VariantAt> = None;
    let mut needed = Some(0u64);
    for f in forms {
        let v = at(f, n, target)?;
        needed = needed.zip(v.n_for_target).map(|(a, b)| a.max(b));
        if worst.is_none_or(|w| v.terms.total > w.terms.total) {
            worst = Some(v);
        }
    }
    let mut w = worst.ok_or_else(|| Error::invalid("bound", "no instance to bound"))?;
    w.n_for_target = if target.is_some() { needed } else { None };
    Ok(w)
}

fn at(form: &BoundForm, n: u64, target: Option<f64>) -> Result<VariantAt> {
    Ok(VariantAt {
        terms: form.at(n)?,
        n_for_target: match target {
            Some(eps) => form.smallest_n(eps)?,
            None => None,
        },
    })
}

/// Rows from an estimate record: per factorisation and horizon (filtered by `params.horizon`).
pub fn from_estimate(rec: &EstimateRecord, params: &BoundParams) -> Result<Vec<BoundRow>> {
    let mut rows = Vec::new();
    for p in &rec.params.partitions {
        for &h in &rec.params.horizons {
            if params.horizon.is_some_and(|want| want != h) {
                continue;
            }
            let units: Vec<_> = rec
                .results
                .iter()
                .filter(|u| &u.partition == p && u.horizon == h)
                .collect();
            if units.is_empty() {
                continue;
            }
            let (mut fp, mut ff, mut fr) = (Vec::new(), Vec::new(), Vec::new());
            let mut k_states = 0.0;
            for u in &units {
                let cells = rec
                    .instances
                    .get(u.instance)
                    .map(|i| i.known_configurations())
                    .ok_or_else(|| {
                        Error::invalid(
                            "estimate record",
                            format!("result names instance {} that the record lacks", u.instance),
                        )
                    })?;
                k_states = u.k_states * if params.count_agent_cell { cells } else { 1.0 };
                let inp = PaperInputs {
                    r_hat_max: u.r_hat_max.max(0.0),
                    r_max: u.reward_range,
                    gamma: u.gamma,
                    actions: u.actions,
                    k_states,
                    delta: params.delta,
                };
                fp.push(paper(&inp)?);
                ff.push(paper_finite(&inp, h)?);
                let r_hat_sum = (0..u.actions)
                    .map(|a| {
                        u.per_training_set
                            .iter()
                            .filter(|s| s.action == a)
                            .map(|s| s.r_hat.max(0.0))
                            .sum::<f64>()
                    })
                    .fold(0.0, f64::max);
                fr.push(per_factor(&PerFactorInputs {
                    r_hat_sum,
                    factor_ranges: u.factor_reward_ranges.clone(),
                    gamma: u.gamma,
                    actions: u.actions,
                    delta: params.delta,
                    horizon: Some(h),
                })?);
            }
            let k = rec.params.samples;
            let r_hat_max = fp.iter().map(|f| f.complexity / 2.0).fold(0.0, f64::max);
            for &n in &params.ns {
                rows.push(BoundRow {
                    partition: Some(p.clone()),
                    factors: Some(p.len()),
                    horizon: Some(h),
                    n,
                    instances: units.len(),
                    r_hat_samples: Some(k),
                    plug_in: n != k as u64,
                    k_states,
                    r_hat_max,
                    paper: worst_at(&fp, n, params.target_error)?,
                    paper_finite: Some(worst_at(&ff, n, params.target_error)?),
                    per_factor: Some(worst_at(&fr, n, params.target_error)?),
                });
            }
        }
    }
    if rows.is_empty() {
        return Err(Error::invalid(
            "--from",
            "the record holds no results for the requested horizon",
        ));
    }
    Ok(rows)
}

/// Rows from numbers: one per `n`.
pub fn from_numbers(x: &Numbers, params: &BoundParams) -> Result<Vec<BoundRow>> {
    let inp = PaperInputs {
        r_hat_max: x.r_hat,
        r_max: x.r_max,
        gamma: x.gamma,
        actions: x.actions,
        k_states: x.k_states,
        delta: params.delta,
    };
    let fp = paper(&inp)?;
    let ff = params.horizon.map(|h| paper_finite(&inp, h)).transpose()?;
    let fr = x
        .partition
        .as_ref()
        .map(|p| {
            per_factor(&PerFactorInputs {
                r_hat_sum: x.r_hat * p.len() as f64,
                factor_ranges: vec![x.r_max; p.len()],
                gamma: x.gamma,
                actions: x.actions,
                delta: params.delta,
                horizon: params.horizon,
            })
        })
        .transpose()?;
    params
        .ns
        .iter()
        .map(|&n| {
            Ok(BoundRow {
                partition: x.partition.clone(),
                factors: x.partition.as_ref().map(|p| p.len()),
                horizon: params.horizon,
                n,
                instances: 1,
                r_hat_samples: x.r_hat_samples,
                plug_in: x.r_hat_samples.is_none_or(|k| k as u64 != n),
                k_states: x.k_states,
                r_hat_max: x.r_hat,
                paper: at(&fp, n, params.target_error)?,
                paper_finite: ff
                    .as_ref()
                    .map(|f| at(f, n, params.target_error))
                    .transpose()?,
                per_factor: fr
                    .as_ref()
                    .map(|f| at(f, n, params.target_error))
                    .transpose()?,
            })
        })
        .collect()
}

/// One joint-class row: a factorisation, a horizon and an `n`, each form the maximum over root
/// actions of that action's bound.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointRow {
    /// The factorisation.
    pub partition: Partition,
    /// `|C|`.
    pub factors: usize,
    /// Horizon.
    pub horizon: usize,
    /// Samples per root action.
    pub n: usize,
    /// Per root action: the class envelope and the same-sample `R_hat`.
    pub per_action: Vec<(
        crate::bound::joint::ClassEnvelope,
        crate::bound::joint::SameSampleRademacher,
    )>,
    /// Each form, in [`crate::bound::joint::JointForm::ALL`] order, each at `delta`.
    pub forms: Vec<(crate::bound::joint::JointForm, BoundTerms)>,
    /// The smallest form as one statement at `delta` (each form at `delta / 3`).
    pub tightest: crate::bound::joint::Tightest,
}

/// The joint-class forms of the toy's `M_C` for each partition and `n` (module docs); the
/// samples and signs of `(partition, n, action)` come from keyed streams of `seed`.
pub fn joint_rows(
    spec: &crate::domains::spec::DomainSpec,
    partitions: &[Partition],
    params: &JointParams,
    seed: u64,
    max_nodes: u64,
) -> Result<Vec<JointRow>> {
    crate::with_domain!(spec, |d| joint_rows_on(
        &d, partitions, params, seed, max_nodes
    ))
}

/// [`joint_rows`] on any domain.
pub fn joint_rows_on<D: crate::model::object::ObjectDomain>(
    domain: &std::sync::Arc<D>,
    partitions: &[Partition],
    params: &JointParams,
    seed: u64,
    max_nodes: u64,
) -> Result<Vec<JointRow>> {
    let JointParams {
        ns,
        delta,
        horizon,
        sigma_draws,
        ..
    } = params;
    let (delta, horizon, sigma_draws) = (*delta, *horizon, *sigma_draws);
    use crate::bound::joint::{class_envelope, joint_forms_at};
    use crate::model::object::{Factorisation, ProductModel, RewardScale};
    use crate::model::Pomdp;
    use rayon::prelude::*;
    let mut rows = Vec::new();
    for p in partitions {
        let product =
            ProductModel::new(&Factorisation::new(domain.clone(), p, RewardScale::Split)?);
        let actions = product.num_actions();
        let envelopes = (0..actions)
            .into_par_iter()
            .map(|a| class_envelope(&product, a, horizon, max_nodes))
            .collect::<Result<Vec<_>>>()?;
        for &n in ns.iter() {
            let (per_action, forms) = joint_forms_at(
                &product,
                &envelopes,
                n,
                horizon,
                sigma_draws,
                delta,
                seed,
                [p.key(), n as u64, horizon as u64, u64::MAX],
                max_nodes,
            )?;
            let tightest = crate::bound::joint::tightest(&per_action, delta)?;
            rows.push(JointRow {
                partition: p.clone(),
                factors: p.len(),
                horizon,
                n,
                per_action,
                forms,
                tightest,
            });
        }
    }
    Ok(rows)
}

/// Schema version of joint bound records (kind `bound-joint`).
pub const JOINT_SCHEMA_VERSION: u32 = 3;

/// What `rademacher bound --joint` was asked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointParams {
    /// Samples per root action.
    pub ns: Vec<usize>,
    /// Failure probability.
    pub delta: f64,
    /// Horizon.
    pub horizon: usize,
    /// Sign draws of the same-sample `R_hat`.
    pub sigma_draws: usize,
    /// The instance file, when one was given (else instance 0 of the seed).
    pub instance_file: Option<String>,
    /// The failure probability the rows were computed at, when it is not `delta` (an
    /// inversion splits `delta` over the `n` it searches).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows_delta: Option<f64>,
}

/// The inversion of the joint forms: the smallest `n` of a searched grid at which each form
/// (computed on that `n`'s own samples) is at most a target error. Every `n` of the grid is a
/// separate statement, so the rows are computed at `delta_each = delta / |grid|` (a union
/// bound over the grid): "the form at the `n` reported is at most the target" then holds at
/// `delta` whichever `n` the search returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointInversion {
    /// The target error.
    pub target_error: f64,
    /// The `n` searched.
    pub grid: Vec<usize>,
    /// `delta / |grid|`, what every row was computed at.
    pub delta_each: f64,
    /// Per partition, in the rows' order.
    pub smallest: Vec<InversionRow>,
}

/// One partition's inversion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InversionRow {
    /// The factorisation.
    pub partition: Partition,
    /// Per form, the smallest `n` of the grid reaching the target (`None`: none does).
    pub forms: Vec<(crate::bound::joint::JointForm, Option<usize>)>,
    /// The same for the smallest of the three (each at `delta_each / 3`).
    pub tightest: Option<usize>,
}

/// The inversion of `rows` (computed at `delta / |grid|` over the grid of their `n`).
pub fn invert_joint(
    rows: &[JointRow],
    target_error: f64,
    delta_each: f64,
) -> Result<JointInversion> {
    if !(target_error.is_finite() && target_error > 0.0) {
        return Err(Error::range(
            "--target-error",
            target_error,
            "a finite number > 0",
        ));
    }
    let mut grid: Vec<usize> = rows.iter().map(|r| r.n).collect();
    grid.sort_unstable();
    grid.dedup();
    let mut smallest: Vec<InversionRow> = Vec::new();
    for r in rows {
        let reach = |total: f64| (total <= target_error).then_some(r.n);
        let at = match smallest.iter_mut().find(|x| x.partition == r.partition) {
            Some(x) => x,
            None => {
                smallest.push(InversionRow {
                    partition: r.partition.clone(),
                    forms: r.forms.iter().map(|(f, _)| (*f, None)).collect(),
                    tightest: None,
                });
                smallest.last_mut().expect("just pushed")
            }
        };
        // The smaller of two optional n, either being absent when not reached.
        let min = |a: Option<usize>, b: Option<usize>| a.into_iter().chain(b).min();
        for ((_, best), (_, t)) in at.forms.iter_mut().zip(&r.forms) {
            *best = min(*best, reach(t.total));
        }
        at.tightest = min(at.tightest, reach(r.tightest.terms.total));
    }
    Ok(JointInversion {
        target_error,
        grid,
        delta_each,
        smallest,
    })
}

/// A joint bound record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// Parameters.
    pub params: JointParams,
    /// The instance (for the toy, its tables; for another domain, its parameters).
    pub instance: crate::domains::spec::DomainSpec,
    /// The rows.
    pub rows: Vec<JointRow>,
    /// The inversion, when a target error was given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inversion: Option<JointInversion>,
    /// Every row as one statement, when there are several rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simultaneous: Option<Simultaneous>,
}

/// Every row of a joint record (each `|C|` and `n` it holds) as one statement at `delta`:
/// "for every row, the deviation of its class is at most its smallest form". That is a union
/// bound over the rows and the three forms, so each form of each row is evaluated at
/// `delta / (3 x rows)`. A row alone, or its `tightest`, holds at the larger failure
/// probability the row states; quoting several rows together needs this.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Simultaneous {
    /// The failure probability of the whole statement.
    pub delta: f64,
    /// Rows joined (`|C|` values times `n` values).
    pub statements: usize,
    /// `delta / (3 x statements)`, what every form of every row is evaluated at.
    pub delta_each: f64,
    /// Per row, in the rows' order: its partition, `n` and smallest form.
    pub rows: Vec<(Partition, usize, crate::bound::joint::Tightest)>,
}

/// [`Simultaneous`] of `rows` at `delta`, from each row's own per-action estimates.
pub fn simultaneous(rows: &[JointRow], delta: f64) -> Result<Simultaneous> {
    if rows.is_empty() {
        return Err(Error::range("rows", 0, "at least 1"));
    }
    let per_row = delta / rows.len() as f64;
    let rows_out = rows
        .iter()
        .map(|r| {
            Ok((
                r.partition.clone(),
                r.n,
                crate::bound::joint::tightest(&r.per_action, per_row)?,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Simultaneous {
        delta,
        statements: rows.len(),
        delta_each: per_row / crate::bound::joint::JointForm::ALL.len() as f64,
        rows: rows_out,
    })
}
