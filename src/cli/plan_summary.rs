//! The readable lines `plan` prints after a run: the result, the settings that ran (a small
//! `.pomdp` file's defaults are ours, so the line names them), and the search's counters.

use crate::experiment::plan::PlanRecord;
use crate::planner::despot::DespotLower;
use crate::planner::PlannerKind;
use anyhow::{bail, Result};

/// The most depth (and so episode length) a run gets by default: AdaCompNUS DESPOT's
/// `search_depth` and `sim_len` (`include/despot/config.h`), which the default accuracy
/// gives at gamma = 0.95 too.
pub const DEFAULT_DEPTH_CAP: usize = 90;

/// The readable lines of a plan run: `subject` names the baseline, the model and the shard
/// (`" on tiger"`), and `depth_given` whether the user set the depth.
pub(super) fn print_summary(
    subject: &str,
    depth_given: bool,
    kind: PlannerKind,
    record: &PlanRecord,
) -> Result<()> {
    let Some(s) = &record.summary else {
        bail!("no trial ran");
    };
    out!(
        "{}{subject}: discounted return {:.3} ± {:.3}, undiscounted {:.1}, over {} trials",
        kind.name_with(record.params.search.despot),
        s.discounted_return_mean,
        s.discounted_return_std_err,
        s.undiscounted_return_mean,
        record.units_done
    );
    let (p, sp) = (&record.params, &record.params.search);
    let horizon = format!(
        "gamma {}, depth {}{}, at most {} steps",
        p.gamma,
        sp.depth_limit(p.gamma),
        if !depth_given && sp.max_depth == Some(DEFAULT_DEPTH_CAP) {
            " (the default horizon capped at 90, the AdaCompNUS DESPOT's)"
        } else {
            ""
        },
        p.steps
    );
    if let Some(d) = &sp.despot {
        out!(
            "settings: {horizon}, {} scenarios, lambda {}, lower bound {}{}",
            d.scenarios,
            d.lambda,
            flag_value(&d.lower),
            if d.lower == DespotLower::Rollout {
                format!(" (rollout {})", flag_value(&sp.rollout))
            } else {
                String::new()
            }
        );
    } else {
        out!(
            "settings: {horizon}, rollout {}, tree {}, UCB c {}{}",
            flag_value(&sp.rollout),
            flag_value(&sp.tree),
            (sp.ucb * 1e4).round() / 1e4,
            if sp.exact_belief {
                ", exact belief on (ours)"
            } else {
                ""
            }
        );
    }
    out!(
        "steps {:.1}, planning {:.2} ms/step, {:.0} sims/s, deprivation events {} (fallbacks {})",
        s.steps_mean,
        1e3 * s.seconds_per_step_mean,
        s.sims_per_second_mean,
        s.deprivations_total,
        s.fallbacks_total
    );
    if let Some(d) = &s.despot {
        out!(
            "DESPOT: {:.1} trials/step, root gap {:.3}, {:.0} belief nodes/step, {:.1} expansions/step \
             of {:.1} scenarios each, deepest trial {:.1}",
            d.trials_per_step,
            d.root_gap_mean,
            d.nodes_per_step,
            d.expansions_per_step,
            d.particles_per_expansion,
            d.longest_trial_mean
        );
    }
    if s.rollout_steps_total > 0 {
        out!(
            "out of particles (the reference's rule): {} steps played by the rollout policy",
            s.rollout_steps_total
        );
    }
    Ok(())
}

/// A flag value as it is spelt on the command line (`oo-pomcp`, `joint-rocksample`).
pub(super) fn flag_value<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|x| x.as_str().map(str::to_string))
        .unwrap_or_default()
}
