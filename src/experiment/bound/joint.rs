//! The joint-class forms of `M_C` (`rademacher bound --joint`): the rows, their inversion for
//! a target error, every row as one statement, and the record.

use super::*;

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
                crate::experiment::samples::default_key(p, n, horizon, 0),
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

impl JointRecord {
    /// The record of `rows` on `instance`, computed from `params` (whose `delta` is the user's:
    /// with an inversion the rows were computed at `rows_delta`), with `seed`'s header. With
    /// several rows it also states them as one statement at `delta` ([`Simultaneous`]).
    pub fn new(
        params: JointParams,
        instance: crate::domains::spec::DomainSpec,
        rows: Vec<JointRow>,
        inversion: Option<JointInversion>,
        seed: u64,
    ) -> Result<Self> {
        let simultaneous = match rows.len() {
            0 | 1 => None,
            _ => Some(simultaneous(&rows, params.delta)?),
        };
        Ok(Self {
            header: Header::new("bound-joint", JOINT_SCHEMA_VERSION, seed),
            params,
            instance,
            rows,
            inversion,
            simultaneous,
        })
    }
}

/// `rademacher bound --joint` whole: the rows of every partition at every `n` of `params.ns`
/// at `params.delta`; with a `target_error`, the rows at `delta / |ns|` and the smallest `n`
/// of that grid reaching the target ([`JointInversion`]).
pub fn joint_record(
    instance: &crate::domains::spec::DomainSpec,
    partitions: &[Partition],
    params: JointParams,
    target_error: Option<f64>,
    seed: u64,
    max_nodes: u64,
) -> Result<JointRecord> {
    let rows_delta = target_error.map(|_| params.delta / params.ns.len().max(1) as f64);
    let params = JointParams {
        rows_delta,
        ..params
    };
    let at = JointParams {
        delta: rows_delta.unwrap_or(params.delta),
        ..params.clone()
    };
    let rows = joint_rows(instance, partitions, &at, seed, max_nodes)?;
    let inversion = match (target_error, rows_delta) {
        (Some(eps), Some(d)) => Some(invert_joint(&rows, eps, d)?),
        _ => None,
    };
    JointRecord::new(params, instance.clone(), rows, inversion, seed)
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
