//! # Cost estimates for the size ceilings
//!
//! Before a run starts, [`check_estimate`] and [`check_validate`] estimate its memory and time
//! from its parameters and its model, and refuse it (in one line naming the parameter, the
//! estimate and the ceiling) when either is above the [`Limits`](crate::limits::Limits) in
//! force. The plan runs' estimate lives with them (`PlanRun::check_cost`), as their model is
//! built there.
//!
//! ## References
//! - `src/limits.rs` for the ceilings, the speed margin and the measured rates.

use crate::error::{Error, Result};
use crate::experiment::estimate::{self, EstimateParams, SupMode};
use crate::experiment::validate::{self, ValidateParams};
use crate::experiment::DomainSpec;
use crate::model::object::{Factorisation, ObjectDomain, RewardScale};
use crate::model::{Explicit, Factored, Pomdp};
use crate::params::Checked;
use crate::rademacher::exact::count_nodes;
use crate::rademacher::signs::SigmaMode;
use crate::rademacher::training::TrainingSet;
use crate::with_domain;
use std::sync::Arc;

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
            for a in 0..f.num_actions() {
                for &h in &params.horizons {
                    let c = estimate::coords(0, p, h, 0, a);
                    let ts = estimate::training_set_for(f, seed, params.samples.min(64), &c);
                    seconds += params.instances as f64
                        * set_seconds(f, &ts, h, params, &l, what, threads)?;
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

/// The estimated seconds of one training set's estimate (divided by the speed margin), after
/// refusing a set whose memory or exact-supremum size is out of reach.
fn set_seconds<M: Explicit>(
    f: &M,
    ts: &TrainingSet<M::State, M::Obs>,
    h: usize,
    params: &Checked<EstimateParams>,
    l: &crate::limits::Limits,
    what: &str,
    threads: f64,
) -> Result<f64> {
    use crate::limits::SPEED_MARGIN;
    let k = params.samples as f64;
    let signs = match params.sigma {
        SigmaMode::MonteCarlo { draws } => draws as f64,
        SigmaMode::Exact => 2f64.powi(params.samples as i32),
    };
    let Some(first) = ts.samples.first() else {
        return Ok(0.0);
    };
    match params.sup {
        SupMode::Sampled { trees, .. } => {
            let p = trees as f64;
            l.memory(what, "--trees", threads * p * k * 8.0)?;
            // Each tree is evaluated exactly from each distinct (o, c') of the set, then every
            // sign draw takes a max over the trees.
            let nodes = crate::policy_tree::evaluate::evaluation_nodes(f, &first.next, h);
            Ok(
                (p * k * nodes * SECONDS_PER_EVAL_NODE + signs * p * k * SECONDS_PER_SIGN_TERM)
                    / SPEED_MARGIN,
            )
        }
        SupMode::Exact { max_nodes } => exact_seconds(f, ts, h, k, signs, max_nodes),
    }
}

/// The estimated seconds of one exact supremum over a training set of `k` samples with
/// `signs` sign draws at horizon `h` (divided by the speed margin), from `ts`, a probe set of
/// the same model. The induction's nodes are counted at growing horizons while that is cheap
/// and extrapolated, so a set far above `max_nodes` is refused before the count itself (which
/// costs as much as the cap) runs.
fn exact_seconds<M: Explicit>(
    f: &M,
    ts: &TrainingSet<M::State, M::Obs>,
    h: usize,
    k: f64,
    signs: f64,
    max_nodes: u64,
) -> Result<f64> {
    use crate::limits::SPEED_MARGIN;
    let (mut prev, mut from) = (1.0, h);
    for hh in 1..=h {
        match count_nodes(f, ts, hh, EXACT_PROBE_NODES) {
            Ok(n) => prev = (n as f64).max(1.0),
            Err(_) => {
                let n = EXACT_PROBE_NODES as f64;
                prev = n * (n / prev).max(1.0).powf((h - hh) as f64);
                from = hh - 1;
                break;
            }
        }
    }
    // The probe's set is at most as large as the run's, so its count is a floor.
    if prev > max_nodes as f64 {
        let how = if from == h {
            "counted on a probe set".to_string()
        } else {
            format!("extrapolated from H = {from}")
        };
        return Err(Error::TooLarge {
            what: format!("the exact supremum at H = {h}"),
            needed: format!("{prev:.2e} ({how})"),
            unit: "tree nodes for one training set".into(),
            cap: max_nodes.to_string(),
            hint: "use the sampled supremum, a smaller horizon, or a larger --max-nodes".into(),
        });
    }
    let nodes = prev.min(max_nodes as f64);
    Ok(
        nodes * (k / ts.len().max(1) as f64) * (signs + 1.0) * h as f64 * SECONDS_PER_EXACT_TERM
            / SPEED_MARGIN,
    )
}

/// Nodes the exact supremum's extrapolation probe may count per horizon.
const EXACT_PROBE_NODES: u64 = 200_000;

/// Seconds per node of an exact tree evaluation (measured on the toy; see crate::limits).
const SECONDS_PER_EVAL_NODE: f64 = 1.0e-7;

/// Seconds per induction node, sign draw and level of the exact supremum (fitted to the toy's
/// H = 4 and 6 runs on the development machine).
const SECONDS_PER_EXACT_TERM: f64 = 6.0e-9;

/// Seconds per sign-weighted term of the supremum (a multiply-add and its share of a max).
const SECONDS_PER_SIGN_TERM: f64 = 1.0e-9;

/// [`check_estimate`] for a validation on the domain `inst` names.
pub fn check_validate(
    params: &Checked<ValidateParams>,
    inst: &DomainSpec,
    seed: u64,
) -> Result<()> {
    with_domain!(inst, |d| check_validate_on(params, &d, seed))
}

/// Refuse, before any trial, a validation whose estimated memory (the sign draws over the
/// largest n) or time (every trial's exact supremum, per n, factor and action) is above the
/// [`Limits`](crate::limits::Limits) in force.
fn check_validate_on<D: ObjectDomain>(
    params: &Checked<ValidateParams>,
    domain: &Arc<D>,
    seed: u64,
) -> Result<()> {
    let l = crate::limits::Limits::current();
    let threads = rayon::current_num_threads() as f64;
    let what = "this validation";
    let n_max = params.ns.iter().copied().max().unwrap_or(1);
    let s = params.sigma_draws as f64;
    l.memory(
        what,
        "--n x --sigma-draws",
        threads * (s * n_max as f64 * 8.0 + n_max as f64 * 256.0),
    )?;
    // The deviation oracle's belief tree: about 18 KB per sample at H = 2, growing 16x per
    // level (fitted to the toy's peak memory: 36 MB at n = 1000 and 179 MB at n = 10,000 for
    // H = 2, 4.5 GB at n = 1000 for H = 4).
    let levels = params.horizon.saturating_sub(2) as f64;
    l.memory(
        what,
        "--n at --horizon",
        n_max as f64 * 18e3 * 16f64.powf(levels),
    )?;
    let mut seconds = 0.0;
    for p in &params.partitions {
        let model = Factorisation::new(domain.clone(), p, RewardScale::Split)?;
        for (i, f) in model.factors().iter().enumerate() {
            for a in 0..f.num_actions() {
                let ts = validate::training(
                    f,
                    seed,
                    n_max.min(64),
                    &validate::coords(p, n_max, validate::R_HAT_TAG, i, a),
                );
                for &n in &params.ns {
                    seconds += params.trials as f64
                        * exact_seconds(f, &ts, params.horizon, n as f64, s, params.max_nodes)?;
                }
            }
        }
    }
    // The exact suprema's estimate times 4H covers the deviation oracle as well (fitted to the
    // toy: 2.4 s at n = 1000, 10 trials, H = 2; 720 s at n = 1000, 4 trials, H = 4).
    let oracle = 4.0 * params.horizon.max(1) as f64;
    l.time(
        what,
        "--trials x --n, at --horizon",
        oracle * seconds / threads,
    )
}
