//! # `R_hat` with the reward scale taken out (REPORT F3)
//!
//! Under the paper's factorisation a factor earns `r_s / |C|` plus its own objects' bonus, so
//! its rewards shrink as the model is factored, and `R_hat` with them. To ask whether the
//! *class* grows or shrinks, each training set's estimate `R_hat_{i,a}` is divided by a scale
//! of factor `i`'s reward:
//! - [`Scale::Range`]: `B_i`, the factor's one-step reward range (the worst case, which rare
//!   events such as four objects in one cell set);
//! - [`Scale::Sd`]: `sd_{i,a}`, the standard deviation of factor `i`'s one-step reward under
//!   action `a` from the prior, [`reward_sd`] (the scale a typical sample sees).
//!
//! Both are scale-free: multiplying a factor's rewards by `c > 0` multiplies `R_hat_{i,a}`,
//! `B_i` and `sd_{i,a}` by `c`, so the split and the equal-range models give the same
//! normalised values (a test holds them to it). Each is reduced over `(i, a)` by its max (as
//! Figure 2a) and by its mean.

use crate::domains::spec::DomainSpec;
use crate::error::{Error, Result};
use crate::experiment::estimate::{EstimateRecord, SupMode, UnitResult};
use crate::io::Header;
use crate::model::object::{Factorisation, RewardScale};
use crate::model::partition::Partition;
use crate::model::{reward_sd, Factored};
use crate::rademacher::signs::MeanSe;
use crate::with_domain;
use serde::{Deserialize, Serialize};
use std::collections::hash_map::{Entry, HashMap};

/// Schema of a [`NormalisationRecord`].
pub const NORMALISATION_SCHEMA: u32 = 1;

/// The scale each training set's estimate is divided by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// The factor's one-step reward range `B_i`.
    Range,
    /// The standard deviation of the factor's one-step reward under the set's action.
    Sd,
}

/// How the normalised estimates of a unit are reduced over `(i, a)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduce {
    /// The largest.
    Max,
    /// Their mean.
    Mean,
}

/// `sd_{i,a}` of every factor `i` and action `a` of `partition` on the domain `spec` names,
/// under `reward_scale`. Each must be above 0 to divide by.
pub fn sd_table(
    spec: &DomainSpec,
    partition: &Partition,
    reward_scale: RewardScale,
) -> Result<Vec<Vec<f64>>> {
    use crate::model::Pomdp;
    with_domain!(spec, |d| {
        let m = Factorisation::new(d, partition, reward_scale)?;
        m.factors()
            .iter()
            .enumerate()
            .map(|(i, f)| {
                (0..f.num_actions())
                    .map(|a| {
                        let sd = reward_sd(f, a);
                        if sd > 0.0 {
                            Ok(sd)
                        } else {
                            Err(Error::range(
                                "the reward's standard deviation",
                                format!("{sd} (factor {i}, action {a})"),
                                "above 0 to normalise by it",
                            ))
                        }
                    })
                    .collect()
            })
            .collect()
    })
}

/// Each training set's scale in one unit, in the order of `u.per_training_set`; `sds` is the
/// unit's [`sd_table`] (used by [`Scale::Sd`] only).
pub fn set_scales(u: &UnitResult, sds: &[Vec<f64>], scale: Scale) -> Result<Vec<f64>> {
    u.per_training_set
        .iter()
        .map(|s| {
            let v = match scale {
                Scale::Range => u.factor_reward_ranges.get(s.factor).copied(),
                Scale::Sd => sds.get(s.factor).and_then(|f| f.get(s.action)).copied(),
            };
            v.ok_or_else(|| {
                Error::range(
                    "training set in the record",
                    format!("factor {}, action {}", s.factor, s.action),
                    "one of the unit's factors and actions",
                )
            })
        })
        .collect()
}

/// `R_hat_{i,a} / scale_{i,a}` reduced over `(i, a)`.
pub fn reduce(u: &UnitResult, scales: &[f64], how: Reduce) -> f64 {
    let v = u
        .per_training_set
        .iter()
        .zip(scales)
        .map(|(s, c)| s.r_hat / c);
    match how {
        Reduce::Max => v.fold(f64::NEG_INFINITY, f64::max),
        Reduce::Mean => v.sum::<f64>() / u.per_training_set.len() as f64,
    }
}

/// `max_{i,a} R_hat_{i,a} / B_i` of one unit (Figure 2a's middle row, per unit).
pub fn normalised_max(u: &UnitResult) -> f64 {
    let ranges: Vec<f64> = u
        .per_training_set
        .iter()
        .map(|s| u.factor_reward_ranges[s.factor])
        .collect();
    reduce(u, &ranges, Reduce::Max)
}

/// A paired comparison over instances: this factorisation minus the unfactored one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairedDiff {
    /// The mean difference and its standard error over instances.
    pub difference: MeanSe,
    /// `difference.mean / difference.std_err`.
    pub z: f64,
    /// Instances on which this factorisation's value is the larger.
    pub larger: usize,
    /// Instances paired.
    pub instances: usize,
}

impl PairedDiff {
    fn of(a: &[f64], b: &[f64]) -> Self {
        let (mean, std_err) = crate::stats::mean_se(a.iter().zip(b).map(|(x, y)| x - y));
        Self {
            difference: MeanSe { mean, std_err },
            z: mean / std_err,
            larger: a.iter().zip(b).filter(|(x, y)| x > y).count(),
            instances: a.len(),
        }
    }
}

/// One factorisation and horizon, every normalisation: means over instances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NormalisationRow {
    /// The factorisation.
    pub partition: Partition,
    /// `H`.
    pub horizon: usize,
    /// Instances averaged.
    pub instances: usize,
    /// `max_{i,a} R_hat_{i,a} / B_i`.
    pub range_max: MeanSe,
    /// `mean_{i,a} R_hat_{i,a} / B_i`.
    pub range_mean: MeanSe,
    /// `max_{i,a} R_hat_{i,a} / sd_{i,a}`.
    pub sd_max: MeanSe,
    /// `mean_{i,a} R_hat_{i,a} / sd_{i,a}`.
    pub sd_mean: MeanSe,
    /// `sd_max` minus the unfactored model's, paired over instances (absent for the
    /// unfactored row, or when the record has no unfactored run).
    pub sd_max_vs_unfactored: Option<PairedDiff>,
    /// `sd_mean` minus the unfactored model's, likewise.
    pub sd_mean_vs_unfactored: Option<PairedDiff>,
}

/// Every normalisation of one estimate record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NormalisationTable {
    /// `sampled` or `exact`.
    pub supremum: String,
    /// The record's reward scale.
    pub reward_scale: RewardScale,
    /// One row per factorisation and horizon, in the record's summary order.
    pub rows: Vec<NormalisationRow>,
}

/// The normalisations of a figure's records, as written next to them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NormalisationRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The figure whose records these are.
    pub figure: String,
    /// One table per record.
    pub tables: Vec<NormalisationTable>,
}

/// Every normalisation of `rec`, per factorisation and horizon.
pub fn normalisation_table(rec: &EstimateRecord) -> Result<NormalisationTable> {
    let scale = rec.params.reward_scale;
    // sd_table depends on the instance and factorisation only, not on the horizon.
    let mut sds: HashMap<(usize, &Partition), Vec<Vec<f64>>> = HashMap::new();
    // Per unit: (range max, range mean, sd max, sd mean).
    let values = rec
        .results
        .iter()
        .map(|u| {
            let table = match sds.entry((u.instance, &u.partition)) {
                Entry::Occupied(e) => e.into_mut(),
                Entry::Vacant(e) => {
                    let spec = rec.instances.get(u.instance).ok_or_else(|| {
                        Error::range("instance in the record", u.instance, "one of its instances")
                    })?;
                    e.insert(sd_table(spec, &u.partition, scale)?)
                }
            };
            let range = set_scales(u, table, Scale::Range)?;
            let sd = set_scales(u, table, Scale::Sd)?;
            Ok([
                reduce(u, &range, Reduce::Max),
                reduce(u, &range, Reduce::Mean),
                reduce(u, &sd, Reduce::Max),
                reduce(u, &sd, Reduce::Mean),
            ])
        })
        .collect::<Result<Vec<[f64; 4]>>>()?;
    // The values of one (partition, horizon), in instance order.
    let column = |p: &Partition, h: usize, k: usize| -> Vec<(usize, f64)> {
        let mut v: Vec<(usize, f64)> = rec
            .results
            .iter()
            .zip(&values)
            .filter(|(u, _)| &u.partition == p && u.horizon == h)
            .map(|(u, x)| (u.instance, x[k]))
            .collect();
        v.sort_by_key(|x| x.0);
        v
    };
    let stat = |v: &[(usize, f64)]| {
        let (mean, std_err) = crate::stats::mean_se(v.iter().map(|x| x.1));
        MeanSe { mean, std_err }
    };
    let unfactored = rec.params.partitions.iter().find(|p| p.len() == 1);
    let versus = |p: &Partition, h: usize, k: usize| -> Option<PairedDiff> {
        let base = unfactored.filter(|u| *u != p)?;
        let (a, b) = (column(p, h, k), column(base, h, k));
        let a_ids: Vec<usize> = a.iter().map(|x| x.0).collect();
        let b_ids: Vec<usize> = b.iter().map(|x| x.0).collect();
        (a.len() >= 2 && a_ids == b_ids).then(|| {
            let (a, b): (Vec<f64>, Vec<f64>) = (
                a.iter().map(|x| x.1).collect(),
                b.iter().map(|x| x.1).collect(),
            );
            PairedDiff::of(&a, &b)
        })
    };
    let rows = rec
        .summary
        .iter()
        .map(|row| {
            let (p, h) = (&row.partition, row.horizon);
            NormalisationRow {
                partition: p.clone(),
                horizon: h,
                instances: column(p, h, 0).len(),
                range_max: stat(&column(p, h, 0)),
                range_mean: stat(&column(p, h, 1)),
                sd_max: stat(&column(p, h, 2)),
                sd_mean: stat(&column(p, h, 3)),
                sd_max_vs_unfactored: versus(p, h, 2),
                sd_mean_vs_unfactored: versus(p, h, 3),
            }
        })
        .collect();
    Ok(NormalisationTable {
        supremum: match rec.params.sup {
            SupMode::Sampled { .. } => "sampled",
            SupMode::Exact { .. } => "exact",
        }
        .to_string(),
        reward_scale: scale,
        rows,
    })
}

/// The normalisations of a figure's records, from their tables.
pub fn normalisation_record(
    figure: &str,
    seed: u64,
    tables: Vec<NormalisationTable>,
) -> NormalisationRecord {
    NormalisationRecord {
        header: Header::new("normalisation", NORMALISATION_SCHEMA, seed),
        figure: figure.to_string(),
        tables,
    }
}
