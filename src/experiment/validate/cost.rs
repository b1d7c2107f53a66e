//! The validation's memory and time, estimated before any trial (`crate::experiment::estimate`'s cost model).

use super::*;
use crate::experiment::estimate::exact_seconds;
use crate::model::object::ObjectDomain;
use crate::model::object::{Factorisation, RewardScale};
use crate::model::{Factored, Pomdp};
use crate::with_domain;
use std::sync::Arc;

/// [`check_estimate`](crate::experiment::estimate::check_estimate) for a validation on the domain `inst` names.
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
            let (probed, scale) = crate::experiment::estimate::probed_actions(f.num_actions());
            for a in probed {
                let ts = super::training(
                    f,
                    seed,
                    n_max.min(64),
                    &super::coords(p, n_max, R_HAT_TAG, i, a),
                );
                for &n in &params.ns {
                    seconds += scale
                        * params.trials as f64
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
