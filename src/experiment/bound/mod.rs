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
//! The joint-class forms ([`joint_rows`], in `joint.rs`) cannot take an `R_hat` measured elsewhere: the theorem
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

mod joint;
pub use joint::*;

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

impl BoundRecord {
    /// The record of `rows`, computed from `params`; `seed` is the source record's (0 for
    /// numbers given directly). The labels state each variant's validity.
    pub fn new(params: BoundParams, rows: Vec<BoundRow>, seed: u64) -> Self {
        Self {
            header: Header::new("bound", SCHEMA_VERSION, seed),
            params,
            labels: VariantLabels::default(),
            rows,
        }
    }

    /// Refuse a record read back whose rows are not what a run writes: none, or one row
    /// (partition, horizon, n) given twice.
    pub fn check_consistent(&self) -> Result<()> {
        if self.rows.is_empty() {
            return Err(Error::invalid("bound record", "holds no rows"));
        }
        let key = |r: &BoundRow| (r.partition.clone(), r.factors, r.horizon, r.n);
        for (i, r) in self.rows.iter().enumerate() {
            if self.rows[..i].iter().any(|q| key(q) == key(r)) {
                return Err(Error::invalid(
                    "bound record",
                    format!(
                        "row {i} (|C| = {}, H = {}, n = {}) is given twice: allowed each row once",
                        r.factors.map_or("-".into(), |c| c.to_string()),
                        r.horizon.map_or("-".into(), |h| h.to_string()),
                        r.n
                    ),
                ));
            }
        }
        Ok(())
    }
}
