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

use super::*;
use crate::model::Explicit;
use crate::rademacher::exact::count_nodes;
use crate::rademacher::training::TrainingSet;

/// The actions a cost estimate probes among `n`: all of them up to [`PROBED_ACTIONS`], else that
/// many spread evenly, with the factor that scales their cost to all `n`. A model with
/// thousands of actions is estimated in the time of a few, before any work.
pub(crate) fn probed_actions(n: usize) -> (Vec<usize>, f64) {
    if n <= PROBED_ACTIONS {
        return ((0..n).collect(), 1.0);
    }
    let picked = (0..PROBED_ACTIONS)
        .map(|k| k * n / PROBED_ACTIONS)
        .collect();
    (picked, n as f64 / PROBED_ACTIONS as f64)
}

/// The most actions a cost estimate probes one by one.
pub(crate) const PROBED_ACTIONS: usize = 16;

/// The estimated seconds of one training set's estimate (divided by the speed margin), after
/// refusing a set whose memory or exact-supremum size is out of reach.
pub(crate) fn set_seconds<M: Explicit>(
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
pub(crate) fn exact_seconds<M: Explicit>(
    f: &M,
    ts: &TrainingSet<M::State, M::Obs>,
    h: usize,
    k: f64,
    signs: f64,
    max_nodes: u64,
) -> Result<f64> {
    use crate::limits::SPEED_MARGIN;
    let (mut prev, mut from) = (1.0, h);
    // A node costs its actions: the probe's cap is in node-actions, so that counting stays
    // cheap whatever the model's action count.
    let cap = (EXACT_PROBE_NODES as f64 * FITTED_ACTIONS / f.num_actions().max(1) as f64)
        .clamp(1000.0, EXACT_PROBE_NODES as f64) as u64;
    for hh in 1..=h {
        match count_nodes(f, ts, hh, cap) {
            Ok(n) => prev = (n as f64).max(1.0),
            Err(_) => {
                let n = cap as f64;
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
    // Each node maximises over the actions: the fitted constant is the toy's, of 6 actions.
    let actions = (f.num_actions() as f64 / FITTED_ACTIONS).max(1.0);
    Ok(nodes
        * actions
        * (k / ts.len().max(1) as f64)
        * (signs + 1.0)
        * h as f64
        * SECONDS_PER_EXACT_TERM
        / SPEED_MARGIN)
}

/// The actions of the toy (4 objects) on which [`SECONDS_PER_EXACT_TERM`] was fitted.
const FITTED_ACTIONS: f64 = 6.0;

/// Nodes the exact supremum's extrapolation probe may count per horizon.
const EXACT_PROBE_NODES: u64 = 200_000;

/// Seconds per node of an exact tree evaluation (measured on the toy; see crate::limits).
const SECONDS_PER_EVAL_NODE: f64 = 1.0e-7;

/// Seconds per induction node, sign draw and level of the exact supremum (fitted to the toy's
/// H = 4 and 6 runs on the development machine).
const SECONDS_PER_EXACT_TERM: f64 = 6.0e-9;

/// Seconds per sign-weighted term of the supremum (a multiply-add and its share of a max).
const SECONDS_PER_SIGN_TERM: f64 = 1.0e-9;
