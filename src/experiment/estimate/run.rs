//! The units of an estimate run, and the runner adapter.

use super::*;

/// Estimate one unit, on the domain that `spec` names.
pub fn estimate_unit(
    spec: &DomainSpec,
    instance: usize,
    partition: &Partition,
    horizon: usize,
    params: &Checked<EstimateParams>,
    seed: u64,
) -> Result<UnitResult> {
    with_domain!(spec, |d| estimate_unit_on(
        &d, instance, partition, horizon, params, seed
    ))
}

/// Estimate one unit on any object-factored domain.
///
/// ```
/// use rademacher::domains::rock_sample::RockSample;
/// use rademacher::experiment::estimate::{estimate_unit_on, EstimateParams, SupMode};
/// use rademacher::model::partition::Partition;
/// use rademacher::rademacher::SigmaMode;
/// use std::sync::Arc;
///
/// let rs = Arc::new(RockSample::new(3, 2, false, 1).unwrap());
/// let partition = Partition::parse("0/1", 2).unwrap();
/// let params = EstimateParams {
///     samples: 10,
///     sigma: SigmaMode::MonteCarlo { draws: 200 },
///     sup: SupMode::Exact { max_nodes: 1_000_000 },
///     horizons: vec![2],
///     partitions: vec![partition.clone()],
///     instances: 1,
///     generation: None,
///     instance_file: None,
///     reward_scale: Default::default(),
/// }
/// .check_for(2)
/// .unwrap();
/// let unit = estimate_unit_on(&rs, 0, &partition, 2, &params, 7).unwrap();
/// assert_eq!(unit.factors, 2);
/// assert_eq!(unit.per_training_set.len(), 2 * unit.actions); // one set per (factor, action)
/// assert!(unit.r_hat_max >= unit.r_hat_mean);
/// ```
pub fn estimate_unit_on<D: ObjectDomain>(
    domain: &Arc<D>,
    instance: usize,
    partition: &Partition,
    horizon: usize,
    params: &Checked<EstimateParams>,
    seed: u64,
) -> Result<UnitResult> {
    let model = Factorisation::new(domain.clone(), partition, params.reward_scale)?;
    let factors = model.factors();
    let tasks: Vec<(usize, ActionId)> = (0..factors.len())
        .flat_map(|i| (0..factors[i].num_actions()).map(move |a| (i, a)))
        .collect();
    let sets = tasks
        .par_iter()
        .map(|&(i, a)| {
            crate::rademacher::estimate_set(
                &factors[i],
                &params.estimator(),
                horizon,
                seed,
                &coords(instance, partition, horizon, i, a),
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let best = sets
        .iter()
        .enumerate()
        .fold(0, |b, (j, s)| if s.r_hat > sets[b].r_hat { j } else { b });
    Ok(UnitResult {
        instance,
        partition: partition.clone(),
        factors: partition.len(),
        horizon,
        r_hat_max: sets[best].r_hat,
        r_hat_mean: sets.iter().map(|s| s.r_hat).sum::<f64>() / sets.len() as f64,
        std_err: sets[best].std_err,
        massart_bound: sets[best].massart_bound,
        tree_count_log10: sets.iter().map(|s| s.tree_count_log10).fold(0.0, f64::max),
        argmax: (sets[best].factor, sets[best].action),
        actions: factors[0].num_actions(),
        k_states: factors.iter().map(|f| f.object_configurations()).sum(),
        reward_range: crate::domains::spec::reward_range(&**domain),
        factor_reward_ranges: factors
            .iter()
            .map(|f| {
                let (lo, hi) = f.reward_bounds();
                hi - lo
            })
            .collect(),
        gamma: domain.discount(),
        per_training_set: sets,
    })
}

/// Run every unit on toy instances (those not already in `opts.resume`), writing after each one.
pub fn run(
    params: &EstimateParams,
    instances: &[LineSense],
    seed: u64,
    opts: &RunOptions<'_, EstimateRecord>,
) -> Result<EstimateRecord> {
    let specs: Vec<DomainSpec> = instances.iter().cloned().map(DomainSpec::Toy).collect();
    run_specs(params, &specs, seed, opts)
}

/// An estimate run as an [`Experiment`]: units are `(instance, factorisation, horizon)`.
#[derive(Debug)]
pub struct EstimateRun {
    params: Checked<EstimateParams>,
    instances: Vec<DomainSpec>,
    seed: u64,
    units: Vec<(usize, usize, usize)>,
}

impl EstimateRun {
    /// The run, with its parameters checked against the instances.
    pub fn new(params: &EstimateParams, instances: &[DomainSpec], seed: u64) -> Result<Self> {
        let objects = instances
            .first()
            .ok_or_else(|| Error::invalid("instances", "no instance given"))?
            .num_objects()?;
        let checked = params.check_for(objects)?;
        if instances.len() != params.instances {
            return Err(Error::invalid(
                "instances",
                format!("{} given, params say {}", instances.len(), params.instances),
            ));
        }
        let units = (0..instances.len())
            .flat_map(|i| {
                (0..params.partitions.len())
                    .flat_map(move |p| params.horizons.iter().map(move |&h| (i, p, h)))
            })
            .collect();
        Ok(Self {
            params: checked,
            instances: instances.to_vec(),
            seed,
            units,
        })
    }

    /// The run a record was written by.
    pub fn of_record(rec: &EstimateRecord) -> Result<Self> {
        Self::new(&rec.params, &rec.instances, rec.header.seed)
    }
}

impl Experiment for EstimateRun {
    type Unit = UnitResult;
    type Record = EstimateRecord;
    const KIND: &'static str = "estimate";
    const SCHEMA: u32 = SCHEMA_VERSION;

    fn seed(&self) -> u64 {
        self.seed
    }
    fn units(&self) -> usize {
        self.units.len()
    }
    fn run_unit(&self, u: usize) -> Result<UnitResult> {
        let (i, p, h) = self.units[u];
        estimate_unit(
            &self.instances[i],
            i,
            &self.params.partitions[p],
            h,
            &self.params,
            self.seed,
        )
    }
    fn position(&self, r: &UnitResult) -> Option<usize> {
        self.units.iter().position(|&(i, p, h)| {
            i == r.instance && self.params.partitions[p] == r.partition && h == r.horizon
        })
    }
    fn record(
        &self,
        header: Header,
        progress: Progress,
        shard: Option<Shard>,
        results: Vec<UnitResult>,
    ) -> EstimateRecord {
        EstimateRecord {
            header,
            params: (*self.params).clone(),
            complete: progress.complete,
            units_done: progress.units_done,
            units_total: progress.units_total,
            shard,
            instances: self.instances.clone(),
            summary: summarize(&self.params, &results),
            results,
        }
    }
    fn open(
        &self,
        rec: &EstimateRecord,
        what: &str,
    ) -> Result<(Option<Shard>, bool, Vec<UnitResult>)> {
        check_header(self, &rec.header, what)?;
        if rec.params != *self.params || rec.instances != self.instances {
            return Err(Error::invalid(
                what,
                "was written with different parameters or instances; rerun with the same flags",
            ));
        }
        Ok((rec.shard, rec.complete, rec.results.clone()))
    }
}

/// Run every unit (of `opts.shard`) on the domains `instances` name, those not already in
/// `opts.resume`, writing after each one.
pub fn run_specs(
    params: &EstimateParams,
    instances: &[DomainSpec],
    seed: u64,
    opts: &RunOptions<'_, EstimateRecord>,
) -> Result<EstimateRecord> {
    let exp = EstimateRun::new(params, instances, seed)?;
    check_estimate(&exp.params, &instances[0], seed)?;
    runner::run(&exp, opts)
}

/// Before a run, estimate its memory and time on the first instance (and, for the exact
/// supremum, its induction's size), so that a run out of reach fails at once, naming the
/// parameter, instead of hours later or by exhausting memory (crate::limits).
pub fn check_estimate(
    params: &Checked<EstimateParams>,
    spec: &DomainSpec,
    seed: u64,
) -> Result<()> {
    with_domain!(spec, |d| check_estimate_on(params, &d, seed))
}

fn check_estimate_on<D: ObjectDomain>(
    params: &Checked<EstimateParams>,
    domain: &Arc<D>,
    seed: u64,
) -> Result<()> {
    use crate::limits::{self, Limits};
    let l = Limits::current();
    let threads = rayon::current_num_threads() as f64;
    let k = params.samples as f64;
    let what = "this estimate run";
    let (signs, sign_param) = match params.sigma {
        SigmaMode::MonteCarlo { draws } => (draws as f64, "--sigma-draws"),
        SigmaMode::Exact => (
            2f64.powi(params.samples as i32),
            "--samples with --sigma exact",
        ),
    };
    // Per worker: the sign matrix, its per-draw maxima, the training set.
    l.memory(
        what,
        &format!("{sign_param} x --samples"),
        threads * (signs * k * 8.0 + signs * 8.0),
    )?;
    l.memory(what, "--samples", threads * k * 256.0)?;
    let units =
        params.instances as f64 * params.partitions.len() as f64 * params.horizons.len() as f64;
    l.memory(what, "--instances", units * limits::BYTES_PER_RECORD_UNIT)?;
    let mut seconds = limits::snapshot_seconds(units, limits::BYTES_PER_RECORD_UNIT);
    for p in &params.partitions {
        let model = Factorisation::new(domain.clone(), p, params.reward_scale)?;
        for f in model.factors() {
            let (probed, scale) = super::cost::probed_actions(f.num_actions());
            for a in probed {
                for &h in &params.horizons {
                    let c = coords(0, p, h, 0, a);
                    let ts = training_set_for(f, seed, params.samples.min(64), &c);
                    seconds += scale
                        * params.instances as f64
                        * set_seconds(f, &ts, h, params, &l, what, threads)?;
                    // The sum so far is a floor of the whole: past the ceiling, stop probing.
                    l.time(
                        what,
                        "--trees, --samples, --horizon(s), --instances",
                        seconds / threads,
                    )?;
                }
            }
        }
    }
    l.time(
        what,
        "--trees, --samples, --horizon(s), --instances",
        seconds / threads,
    )
}
