//! `rademacher validate`: Theorem 1's bounds against the exact uniform deviation.

use super::args::{count, number, seed, DomainArgs, FactorArgs, ModelArgs};
use crate::experiment::estimate::DEFAULT_MAX_NODES;
use crate::experiment::validate::{
    load_record, run as run_validate, ValidateParams, ValidateRecord,
};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `rademacher validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Sample sizes n.
    #[arg(long = "n", value_parser = count, value_delimiter = ',', default_value = "10,30,100,300,1000", allow_negative_numbers = true)]
    pub ns: Vec<usize>,
    /// Trials per factorisation and n.
    #[arg(long, default_value_t = 200, value_parser = count, allow_negative_numbers = true)]
    pub trials: usize,
    /// Failure probability delta, in (0, 1).
    #[arg(long, default_value_t = 0.05, value_parser = number, allow_negative_numbers = true)]
    pub delta: f64,
    /// Horizon H of the trees.
    #[arg(long, default_value_t = 2, value_parser = count, allow_negative_numbers = true)]
    pub horizon: usize,
    /// Factorisations.
    #[command(flatten)]
    pub factorisations: FactorArgs,
    /// Monte Carlo sign draws for each R_hat (the paper forms' and each trial's same-sample one).
    #[arg(long, default_value_t = 200, value_parser = count, allow_negative_numbers = true)]
    pub sigma_draws: usize,
    /// Count the known agent cell in K.
    #[arg(long)]
    pub count_agent_cell: bool,
    /// Cap on the nodes of one induction.
    #[arg(long, default_value_t = DEFAULT_MAX_NODES)]
    pub max_nodes: u64,
    /// Master seed (the instance is instance 0 of this seed unless --instance is given).
    #[arg(long, default_value_t = 1, value_parser = seed)]
    pub seed: u64,
    /// Also write the samples of M_C that trial 0 of each row drew (a `joint-samples` file,
    /// read back by `bound --joint --samples`).
    #[arg(long, value_name = "FILE")]
    pub export_samples: Option<PathBuf>,
    /// Check a planner's real error instead: max_a |Q_hat - Q*| of its root estimates against
    /// n simulations (repeat or list for several planners). POMCP and OO-POMCP only: DESPOT's
    /// root holds bounds rather than estimates, and FV-POMCP is --fv-factors.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub planner: Vec<super::plan::CheckedPlannerArg>,
    /// Check FV-POMCP's real error too (or alone): a line per factor count |C|
    /// (comma-separated), over the canonical partition into |C| factors (each its own reward,
    /// unit weights). FV-POMCP is listed here, not in --planner.
    #[arg(long, value_parser = count, value_delimiter = ',', allow_negative_numbers = true)]
    pub fv_factors: Vec<usize>,
    /// Real steps before the planner check, comma-separated (0 is the prior); for t > 0, one
    /// trajectory of uniformly random actions per trial.
    #[arg(long, value_parser = count, value_delimiter = ',', default_value = "0", allow_negative_numbers = true)]
    pub steps: Vec<usize>,
    /// UCB constant for --planner [default: the instance's reward range].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub ucb: Option<f64>,
    /// Record, resume, progress and shard.
    #[command(flatten)]
    pub run: super::run_args::RunArgs,
    /// The domain.
    #[command(flatten)]
    pub domain: DomainArgs,
    /// Model parameters (the toy's).
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Run `rademacher validate`.
pub fn run(a: ValidateArgs) -> Result<()> {
    let (instances, _, instance_file) = a.domain.resolve(&a.model, Some(1), 1, a.seed)?;
    let objects = instances[0].num_objects()?;
    let parts = a.factorisations.partitions(objects)?;
    if !a.planner.is_empty() || !a.fv_factors.is_empty() {
        if let Some(p) = &a.run.json {
            crate::io::check_output(p)?;
        }
        return run_planner_check(&a, &instances[0]);
    }
    let params = ValidateParams {
        ns: a.ns,
        trials: a.trials,
        delta: a.delta,
        horizon: a.horizon,
        partitions: parts,
        sigma_draws: a.sigma_draws,
        count_agent_cell: a.count_agent_cell,
        max_nodes: a.max_nodes,
        instance_file,
    };
    let params = params.check_for(objects)?;
    if let Some(p) = &a.export_samples {
        crate::io::check_output(p)?;
    }
    let record = a.run.run(load_record, |opts| {
        run_validate(&params, &instances[0], a.seed, opts)
    })?;
    if let Some(p) = &a.export_samples {
        let file =
            crate::experiment::validate::export_trial_samples(&params, &instances[0], a.seed)?;
        crate::io::write_json_atomic(p, &file)?;
        eprintln!("wrote {}", p.display());
    }
    a.run.finish(&record, |r| Ok(print_table(r)?))?;
    Ok(())
}

fn print_table(r: &ValidateRecord) -> std::io::Result<()> {
    use crate::experiment::validate::Variant;
    out!(
        "Exact joint deviation J = max_a sup_pi |Q - Q_hat| over the trees of M_C (Theorem 1's left side), {} trials, H = {}, delta = {}, seed {}",
        r.params.trials, r.params.horizon, r.params.delta, r.header.seed
    );
    out!("D: the per-factor deviation max_a sum_i sup_pi |Q_i - Q_hat_i|. For each variant: its mean value / p95 of J, the exceedance rate with its 95% Clopper-Pearson interval, and its slack: the factor it could be divided by and still cover J at delta on these trials.");
    out!("Only the joint forms are proofs for M_C's class; Eq. (7) and the per-factor form are not (docs/src/paper.md, \"Theorem 1\").");
    for row in &r.rows {
        let j = &row.joint;
        out!(
            "|C| = {} ({}), n = {}: mean J {:.4}, p95 J {:.4}; mean D {:.4}; same-sample R_hat {:.4}",
            row.factors, row.partition, row.n, j.deviation_mean, j.deviation_p95, row.deviation_mean, j.r_hat_mean
        );
        for v in Variant::ALL {
            if let Some(c) = j.coverage_of(v) {
                out!(
                    "    {:<50} {:>10.3}  {:>8}  exceeded {:>3}/{:<3} [{:.3}, {:.3}]  slack {}",
                    v.label(),
                    c.bound_mean,
                    c.ratio_to_p95
                        .map_or_else(|| "(p95 0)".to_string(), |x| format!("x{x:>7.2}")),
                    c.exceeded,
                    c.trials,
                    c.ci95[0],
                    c.ci95[1],
                    c.calibration
                        .slack
                        .map_or_else(|| "-".to_string(), |x| format!("/{x:.1}"))
                );
            }
        }
    }
    Ok(())
}

fn run_planner_check(a: &ValidateArgs, inst: &crate::domains::spec::DomainSpec) -> Result<()> {
    use crate::experiment::planner_error::{run, PlannerErrorParams, DEFAULT_MAX_JOINT_N};
    let params = PlannerErrorParams {
        planners: a.planner.iter().map(|p| p.kind()).collect(),
        ns: a.ns.clone(),
        trials: a.trials,
        horizon: a.horizon,
        ucb: match a.ucb {
            Some(c) => c,
            None => {
                crate::with_domain!(inst, |d| crate::domains::spec::reward_range(&*d))
            }
        },
        delta: a.delta,
        sigma_draws: a.sigma_draws,
        steps: a.steps.clone(),
        max_joint_n: DEFAULT_MAX_JOINT_N,
        fv_factors: a.fv_factors.clone(),
    };
    let rec = run(&params, inst, a.seed)?;
    match a.run.json.as_deref() {
        Some(p) if p.as_os_str() == "-" => crate::io::print_json(&rec)?,
        other => {
            out!(
                "Planner error max_a |Q_hat - Q*|, depth H + 1 = {}, {} trials per row; bounds are means over the trials' beliefs",
                a.horizon + 1,
                a.trials,
            );
            if let Some(q) = rec.q_star_prior() {
                let q: Vec<f64> = q.iter().map(|q| (q * 1000.0).round() / 1000.0).collect();
                out!("Q* at the prior: {q:?}");
            }
            out!(
                "{:>2} {:<20} {:>6}  {:>8} {:>8} {:>8} {:>7} {:>7}  {:>9} {:>9} {:>9}  {:>11}",
                "t",
                "planner",
                "n",
                "max_a",
                "p95",
                "chosen",
                "regret",
                "TV",
                "Eq.7 (H)",
                "per-fact",
                "joint-B",
                "joint-B exc"
            );
            for r in &rec.rows {
                let bern = r.joint.as_ref().and_then(|j| {
                    j.iter()
                        .find(|c| c.form == crate::bound::joint::JointForm::Bernstein)
                });
                out!(
                    "{:>2} {:<20} {:>6}  {:>8.4} {:>8.4} {:>8.4} {:>7.4} {:>7.4}  {:>9.3} {:>9.3} {:>9}  {:>11}",
                    r.steps,
                    r.line(),
                    r.n,
                    r.error_mean,
                    r.error_p95,
                    r.chosen_error_mean,
                    r.regret_mean,
                    r.belief_tv_mean,
                    r.bounds.paper_finite.total,
                    r.bounds.per_factor.total,
                    bern.map_or("-".into(), |c| format!("{:.3}", c.bound_mean)),
                    bern.map_or("-".into(), |c| format!("{}/{}", c.exceedances, r.errors.len())),
                );
            }
            if let Some(p) = other {
                crate::io::write_json_atomic(p, &rec)?;
                eprintln!("wrote {}", p.display());
            }
        }
    }
    Ok(())
}
