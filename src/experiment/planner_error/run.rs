//! The beliefs, their bounds and the planners' rows: a whole planner-error run.

use super::*;
use crate::rademacher::training::UnitKey;

/// The beliefs after `t` steps: the prior for `t = 0`, else one per trajectory.
pub(crate) fn trajectories<D: ObjectHints>(
    toy: &JointModel<D>,
    t: usize,
    count: usize,
    seed: u64,
) -> Result<Vec<Trajectory<D>>> {
    let m = toy.model();
    let mut prior = Vec::new();
    m.initial_distribution(&mut prior);
    if t == 0 {
        // One copy per trial, so that the empirical optimum and the bounds are measured on as
        // many independent sample sets at the prior as after real steps.
        return Ok(vec![(Vec::new(), prior); count]);
    }
    (0..count as u64)
        .into_par_iter()
        .map(|j| {
            let mut env = stream(seed, Purpose::Planner, &[u64::MAX, j]);
            let mut s = toy.initial_state(&mut env);
            let mut belief = prior.clone();
            let mut history = Vec::with_capacity(t);
            for _ in 0..t {
                let a = env.random_range(0..toy.num_actions());
                let st = toy.step(&s, a, &mut env);
                belief = bayes_update(m, &belief, a, &st.obs)?;
                history.push((a, st.obs));
                s = st.next;
            }
            Ok((history, belief))
        })
        .collect()
}

/// `Q*`, and the bounds at every `n`, at one belief.
pub(crate) fn belief_point<D: ObjectHints>(
    domain: &Arc<D>,
    toy: &JointModel<D>,
    params: &PlannerErrorParams,
    (steps, trajectory): (usize, usize),
    (history, belief): Trajectory<D>,
    seed: u64,
) -> Result<BeliefPoint> {
    let h = params.horizon;
    let at = AtBelief::new(toy.model(), belief)?;
    let q_star = q_star(&at, h)?;
    let envelopes = (0..at.num_actions())
        .into_par_iter()
        .map(|a| class_envelope(&at, a, h, u64::MAX))
        .collect::<Result<Vec<_>>>()?;
    let joint_partition = Partition::canonical(domain.num_objects(), 1)?;
    let (mut paper, mut joint, mut empirical) = (Vec::new(), Vec::new(), Vec::new());
    for &n in &params.ns {
        let k = n.min(params.max_joint_n);
        let (per_action, forms) = joint_forms_at(
            &at,
            &envelopes,
            k,
            h,
            params.sigma_draws,
            params.delta,
            seed,
            UnitKey::new([steps as u64, trajectory as u64, k as u64], u64::MAX - 1, 0),
            u64::MAX,
        )?;
        let r_hat: Vec<f64> = per_action.iter().map(|(_, r)| r.raw).collect();
        let (fp, ff, fr) =
            bound_forms_on(domain, &joint_partition, &[r_hat], h, params.delta, 1.0)?;
        paper.push(Variants {
            paper: fp.at(n as u64)?,
            paper_finite: ff.at(n as u64)?,
            per_factor: fr.at(n as u64)?,
        });
        joint.push((k == n).then_some(forms));
        empirical.push(if k == n {
            let unit = UnitKey::new([steps as u64, trajectory as u64, k as u64], u64::MAX - 1, 0);
            let ones = crate::rademacher::SignDraws::ones(k);
            Some(
                (0..at.num_actions())
                    .map(|a| {
                        // The samples joint_forms_at drew for this action.
                        let c = UnitKey { action: a, ..unit };
                        let ts = crate::rademacher::training::keyed_training_set(
                            &at,
                            seed,
                            Purpose::Validation,
                            k,
                            &c,
                        );
                        Ok(crate::rademacher::exact::exact_sup(&at, &ts, h, &ones, u64::MAX)?.0[0])
                    })
                    .collect::<Result<Vec<f64>>>()?,
            )
        } else {
            None
        });
    }
    Ok(BeliefPoint {
        steps,
        trajectory,
        history: history
            .iter()
            .map(|(a, o)| {
                serde_json::to_value(o)
                    .map(|v| (*a, v))
                    .map_err(|e| Error::invalid("an observation", e.to_string()))
            })
            .collect::<Result<_>>()?,
        support: at.belief().len(),
        q_star,
        paper,
        joint,
        empirical,
    })
}

/// Run the planner-error check.
pub fn run(
    params: &PlannerErrorParams,
    spec: &DomainSpec,
    seed: u64,
) -> Result<PlannerErrorRecord> {
    let params = params.clone().check()?;
    crate::with_domain!(spec, |d| run_on(&params, d, spec, seed))
}

/// [`run`] on a built domain; `spec` names it in the record.
pub fn run_on<D: ObjectHints>(
    params: &Checked<PlannerErrorParams>,
    domain: Arc<D>,
    spec: &DomainSpec,
    seed: u64,
) -> Result<PlannerErrorRecord> {
    let toy = JointModel::new(domain.clone());
    let h = params.horizon;
    let mut beliefs: Vec<BeliefPoint> = Vec::new();
    let (mut rows, mut empirical_optimum) = (Vec::new(), Vec::new());
    for &t in &params.steps {
        let trajs = trajectories(&toy, t, params.trials, seed)?;
        let marginals: Vec<Vec<Vec<f64>>> = trajs
            .iter()
            .map(|(_, b)| exact_marginals(&toy, b))
            .collect();
        let histories: Vec<Vec<(ActionId, D::Obs)>> =
            trajs.iter().map(|(hist, _)| hist.clone()).collect();
        let points = trajs
            .into_par_iter()
            .enumerate()
            .map(|(j, tb)| belief_point(&domain, &toy, params, (t, j), tb, seed))
            .collect::<Result<Vec<_>>>()?;
        // The planners, then FV-POMCP at each factor count.
        let lines: Vec<(PlannerKind, Option<usize>)> = (params.planners.iter())
            .map(|&k| (k, None))
            .chain((params.fv_factors.iter()).map(|&c| (PlannerKind::FvPomcp, Some(c))))
            .collect();
        for (ni, &n) in params.ns.iter().enumerate() {
            for &(kind, factors) in &lines {
                let mut sp = SearchParams::new(Budget::Sims(n as u64));
                // The committed record ran under our rescue from deprivation.
                sp.on_deprivation = crate::planner::Deprivation::Rescue;
                sp.max_depth = Some(h + 1);
                sp.ucb = params.ucb;
                // A belief of its own size at every n, refilled after each real step, so that
                // n measures the search alone (not the reference's particles = sims).
                sp.particles = Some(PARTICLES);
                sp.fill_to = Some(PARTICLES / 2);
                if let Some(c) = factors {
                    let partition = Partition::canonical(toy.num_objects(), c)?;
                    sp.fv = Some(FvParams::new(&partition, None, FvBackup::Factor)?);
                    sp.reuse = false;
                    sp.particles = None;
                    sp.fill_to = None;
                }
                kind.check_params(&sp)?;
                let sp = sp.check()?;
                let per_trial: Vec<TrialOutcome> = (0..params.trials)
                    .into_par_iter()
                    .map(|i| {
                        let j = i % points.len();
                        let key: Vec<u64> = match (t, factors) {
                            (0, None) => vec![n as u64, i as u64, kind as u64],
                            (t, None) => vec![n as u64, i as u64, kind as u64, t as u64],
                            (t, Some(c)) => {
                                vec![n as u64, i as u64, kind as u64, t as u64, c as u64]
                            }
                        };
                        let trial = CheckedTrial {
                            toy: &toy,
                            sp: &sp,
                            history: &histories[j],
                            q_star: &points[j].q_star,
                            exact: &marginals[j],
                            rng: stream(seed, Purpose::Planner, &key),
                        };
                        kind.with_prior(&toy, &sp, trial)
                    })
                    .collect();
                let errors: Vec<f64> = per_trial.iter().map(|x| x.error).collect();
                let chosen: Vec<f64> = per_trial.iter().map(|x| x.chosen_error).collect();
                let of_trial = |i: usize| &points[i % points.len()];
                let bounds = Variants {
                    paper: mean_terms((0..params.trials).map(|i| &of_trial(i).paper[ni].paper)),
                    paper_finite: mean_terms(
                        (0..params.trials).map(|i| &of_trial(i).paper[ni].paper_finite),
                    ),
                    per_factor: mean_terms(
                        (0..params.trials).map(|i| &of_trial(i).paper[ni].per_factor),
                    ),
                };
                let joint = points[0].joint[ni].as_ref().map(|forms| {
                    forms
                        .iter()
                        .enumerate()
                        .map(|(fi, &(form, _))| {
                            let bound_of = |i: usize| {
                                of_trial(i).joint[ni].as_ref().expect("computed for this n")[fi]
                                    .1
                                    .total
                            };
                            JointCheck {
                                form,
                                bound_mean: (0..params.trials).map(bound_of).sum::<f64>()
                                    / params.trials as f64,
                                exceedances: (0..params.trials)
                                    .filter(|&i| errors[i] > bound_of(i))
                                    .count(),
                                chosen_exceedances: (0..params.trials)
                                    .filter(|&i| chosen[i] > bound_of(i))
                                    .count(),
                            }
                        })
                        .collect()
                });
                let gaps: Vec<f64> = per_trial.iter().filter_map(|x| x.optimal_gap).collect();
                let optimal_error = (gaps.len() >= 2).then(|| {
                    let (mean, se) = crate::stats::mean_se(gaps.iter().copied());
                    (mean, se * (gaps.len() as f64).sqrt(), gaps.len())
                });
                rows.push(PlannerErrorRow {
                    steps: t,
                    planner: kind,
                    factors,
                    optimal_error,
                    n,
                    error_mean: errors.iter().sum::<f64>() / errors.len() as f64,
                    error_p95: quantile(&errors, 0.95),
                    chosen_error_mean: chosen.iter().sum::<f64>() / chosen.len() as f64,
                    chosen_error_p95: quantile(&chosen, 0.95),
                    chosen_errors: chosen,
                    regret_mean: per_trial.iter().map(|x| x.regret).sum::<f64>()
                        / per_trial.len() as f64,
                    belief_tv_mean: per_trial.iter().map(|x| x.tv).sum::<f64>()
                        / per_trial.len() as f64,
                    deprivations: per_trial.iter().map(|x| x.deprived).sum(),
                    visits_mean: (0..toy.num_actions())
                        .map(|a| {
                            per_trial
                                .iter()
                                .map(|x| x.root.iter().find(|r| r.0 == a).map_or(0, |r| r.1) as f64)
                                .sum::<f64>()
                                / per_trial.len() as f64
                        })
                        .collect(),
                    signed_error_mean: (0..toy.num_actions())
                        .map(|a| {
                            let d: Vec<f64> = per_trial
                                .iter()
                                .enumerate()
                                .filter_map(|(i, x)| {
                                    x.root
                                        .iter()
                                        .find(|r| r.0 == a && r.1 > 0)
                                        .map(|r| r.2 - of_trial(i).q_star[a])
                                })
                                .collect();
                            (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
                        })
                        .collect(),
                    errors,
                    bounds,
                    joint,
                });
            }
        }
        empirical_optimum.extend(empirical_rows(t, &params.ns, &points));
        beliefs.extend(points);
    }
    Ok(PlannerErrorRecord {
        header: Header::new("planner-error", SCHEMA_VERSION, seed),
        params: (**params).clone(),
        instance: spec.clone(),
        beliefs,
        rows,
        empirical_optimum,
    })
}

/// The empirical optimum's rows at `t` steps: per `n` where the joint forms are, its error at
/// every belief against every form's bound there.
pub(crate) fn empirical_rows(
    t: usize,
    ns: &[usize],
    points: &[BeliefPoint],
) -> Vec<EmpiricalOptimumRow> {
    let mut out = Vec::new();
    for (ni, &n) in ns.iter().enumerate() {
        let Some(forms) = points[0].joint[ni].as_ref() else {
            continue;
        };
        let signed: Vec<Vec<f64>> = points
            .iter()
            .map(|p| {
                let e = p.empirical[ni]
                    .as_ref()
                    .expect("computed with the joint forms");
                e.iter().zip(&p.q_star).map(|(e, q)| e - q).collect()
            })
            .collect();
        let errors: Vec<f64> = signed
            .iter()
            .map(|d| d.iter().map(|x| x.abs()).fold(0.0, f64::max))
            .collect();
        let actions = points[0].q_star.len();
        let exceedances = forms
            .iter()
            .enumerate()
            .map(|(fi, &(form, _))| {
                let k = points
                    .iter()
                    .zip(&errors)
                    .filter(|(p, e)| **e > p.joint[ni].as_ref().expect("computed")[fi].1.total)
                    .count();
                let (lo, hi) = crate::stats::clopper_pearson(k, points.len(), 0.95);
                (form, k, [lo, hi])
            })
            .collect();
        out.push(EmpiricalOptimumRow {
            steps: t,
            n,
            error_mean: errors.iter().sum::<f64>() / errors.len() as f64,
            signed_error_mean: (0..actions)
                .map(|a| signed.iter().map(|d| d[a]).sum::<f64>() / signed.len() as f64)
                .collect(),
            errors,
            exceedances,
        });
    }
    out
}
