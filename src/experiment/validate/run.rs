//! The trials of a validation run, and the runner adapter.

use super::{
    Calibration, ComplexityOnly, Coverage, Exceedance, JointSummary, ValidateParams,
    ValidateRecord, ValidateRow, Variant, Variants, JOINT_TAG, R_HAT_TAG, SCHEMA_VERSION,
};
use crate::bound::deviation::DeviationOracle;
use crate::bound::joint::{
    class_envelope, joint_bound, same_sample_rademacher, ClassEnvelope, SameSampleRademacher,
};
use crate::bound::{
    paper, paper_finite, per_factor, BoundForm, BoundTerms, PaperInputs, PerFactorInputs,
};
use crate::domains::spec::DomainSpec;
use crate::error::{Error, Result};
use crate::experiment::runner::{self, check_header, Experiment, Progress, RunOptions, Shard};
use crate::io::Header;
use crate::model::object::{Factorisation, ObjectDomain, ProductModel, RewardScale};
use crate::model::partition::Partition;
use crate::model::{ActionId, Explicit, Factored, Generative, Pomdp};
use crate::params::Checked;
use crate::rademacher::exact::exact_sup;
use crate::rademacher::training::{keyed_training_set, TrainingSet, UnitKey};
use crate::rademacher::SignDraws;
use crate::rng::{stream, Purpose};
use crate::stats::quantile;
use crate::with_domain;
use rayon::prelude::*;
use std::sync::Arc;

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
        r_max: crate::domains::spec::reward_range(&**domain),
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
) -> UnitKey {
    UnitKey::new([partition.key(), n as u64, trial], factor as u64, action)
}

pub(crate) fn training<M: Generative>(
    m: &M,
    seed: u64,
    n: usize,
    c: &UnitKey,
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
/// use rademacher::experiment::validate::{validate_row_on, ValidateParams};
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
                &mut stream(seed, Purpose::Signs, &c.coords()),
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
                    &mut stream(seed, Purpose::Signs, &c.coords()),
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
    super::check_validate(&exp.params, inst, seed)?;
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
) -> Result<crate::experiment::samples::JointSamples> {
    let groups: Vec<(Partition, usize)> = params
        .partitions
        .iter()
        .flat_map(|p| params.ns.iter().map(move |&n| (p.clone(), n)))
        .collect();
    crate::with_domain!(instance, |d| crate::experiment::samples::export(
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
