//! # Model checker
//!
//! Verifies any model that is both [`Generative`] and [`Explicit`]:
//! - every transition list and observation list is a distribution (non-negative, sums to 1);
//! - the initial distribution sums to 1;
//! - sampled `(s', o)` frequencies agree with `T(s'|s,a) O(o|s',a)`, and the sampled mean
//!   reward agrees with [`Explicit::expected_reward`], each within `z` standard errors;
//! - cells expected fewer than [`MIN_EXPECTED`] times (5, the chi-square convention) are pooled
//!   into one per `(s, a)`, compared by the normal approximation when the pool is large enough,
//!   else by its exact binomial tails (a large observation space has many cells of 1e-6, where
//!   one hit would otherwise read as hundreds of standard errors);
//! - every sampled `(s', o)` has positive stated probability, and every sampled reward lies in
//!   [`Explicit::reward_bounds`].
//!
//! The threshold `z` is not a magic number: it is the two-sided normal quantile for a
//! family-wise false-alarm rate `alpha`, Bonferroni-corrected over the number of comparisons, so
//! a correct model fails with probability at most about `alpha`.
//!
//! ## References
//! - The model checks of POMDPs.jl (`POMDPTools.has_consistent_distributions`).

use super::{Explicit, Generative};
use crate::error::{Error, Result};
use rand::{Rng, RngExt};
use statrs::distribution::{Binomial, ContinuousCDF, DiscreteCDF, Normal};
use std::collections::HashMap;

/// Settings of a model check.
#[derive(Debug, Clone)]
pub struct CheckConfig {
    /// Probe states: drawn from the initial belief, then advanced by random steps.
    pub probe_states: usize,
    /// Longest random walk used to reach a probe state.
    pub max_walk: usize,
    /// Generative samples per `(state, action)` pair.
    pub samples_per_pair: usize,
    /// Family-wise false-alarm rate of the frequency tests.
    pub alpha: f64,
    /// Tolerance on a probability sum.
    pub sum_tol: f64,
}

impl Default for CheckConfig {
    fn default() -> Self {
        Self {
            probe_states: 12,
            max_walk: 4,
            samples_per_pair: 4000,
            alpha: 1e-4,
            sum_tol: 1e-9,
        }
    }
}

/// What a check found.
#[derive(Debug, Clone, Default)]
pub struct CheckReport {
    /// `(state, action)` pairs examined.
    pub pairs: usize,
    /// Frequency and mean comparisons made.
    pub comparisons: usize,
    /// The z threshold used.
    pub z_threshold: f64,
    /// Largest |z| seen over all comparisons.
    pub worst_z: f64,
    /// Largest deviation of any distribution's sum from 1.
    pub worst_sum_error: f64,
    /// Human-readable descriptions of each failure.
    pub failures: Vec<String>,
}

impl CheckReport {
    /// True when nothing failed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Check `model`; see the module docs.
pub fn check_model<M, R>(model: &M, cfg: &CheckConfig, rng: &mut R) -> Result<CheckReport>
where
    M: Generative + Explicit,
    R: Rng + ?Sized,
{
    if cfg.samples_per_pair < 10 {
        return Err(Error::range(
            "samples_per_pair",
            cfg.samples_per_pair,
            "at least 10",
        ));
    }
    if !(cfg.alpha > 0.0 && cfg.alpha < 1.0) {
        return Err(Error::range("alpha", cfg.alpha, "(0, 1)"));
    }
    let mut report = CheckReport::default();
    let mut init = Vec::new();
    model.initial_distribution(&mut init);
    let total: f64 = init.iter().map(|(_, p)| p).sum();
    note_sum(&mut report, "initial distribution", total, cfg.sum_tol);

    // Probe states: initial draws advanced by random walks, so that non-initial states are seen.
    let mut probes = Vec::with_capacity(cfg.probe_states);
    for i in 0..cfg.probe_states {
        let mut s = model.initial_state(rng);
        let walk = if cfg.max_walk == 0 {
            0
        } else {
            i % (cfg.max_walk + 1)
        };
        for _ in 0..walk {
            if model.is_terminal(&s) {
                break;
            }
            let a = rng.random_range(0..model.num_actions());
            s = model.step(&s, a, rng).next;
        }
        probes.push(s);
    }

    let n_actions = model.num_actions();
    // Each pair compares at most |support| frequencies plus one mean; bound it for Bonferroni.
    let mut trans = Vec::new();
    let mut obs = Vec::new();
    let mut planned = 0usize;
    for s in &probes {
        for a in 0..n_actions {
            model.transitions(s, a, &mut trans);
            for (s2, _) in &trans {
                model.observations(a, s2, &mut obs);
                planned += obs.len();
            }
            planned += 1;
        }
    }
    let family = planned.max(1) as f64;
    let z = Normal::standard().inverse_cdf(1.0 - cfg.alpha / (2.0 * family));
    report.z_threshold = z;
    let (rmin, rmax) = model.reward_bounds();

    for s in &probes {
        if model.is_terminal(s) {
            continue;
        }
        for a in 0..n_actions {
            report.pairs += 1;
            model.transitions(s, a, &mut trans);
            let tsum: f64 = trans.iter().map(|(_, p)| p).sum();
            note_sum(&mut report, &format!("T(.|{s:?}, {a})"), tsum, cfg.sum_tol);
            let mut joint: HashMap<(M::State, M::Obs), f64> = HashMap::new();
            for (s2, pt) in &trans {
                if *pt < 0.0 {
                    report.failures.push(format!(
                        "negative transition probability {pt} at ({s:?}, {a})"
                    ));
                }
                model.observations(a, s2, &mut obs);
                let osum: f64 = obs.iter().map(|(_, p)| p).sum();
                note_sum(&mut report, &format!("O(.|{s2:?}, {a})"), osum, cfg.sum_tol);
                for (o, po) in &obs {
                    if *po < 0.0 {
                        report.failures.push(format!(
                            "negative observation probability {po} at ({s2:?}, {a})"
                        ));
                    }
                    *joint.entry((s2.clone(), *o)).or_insert(0.0) += pt * po;
                }
            }
            let n = cfg.samples_per_pair;
            let mut counts: HashMap<(M::State, M::Obs), usize> = HashMap::new();
            let (mut sum, mut sum2) = (0.0, 0.0);
            for _ in 0..n {
                let st = model.step(s, a, rng);
                if st.reward < rmin - 1e-9 || st.reward > rmax + 1e-9 {
                    report.failures.push(format!(
                        "reward {} at ({s:?}, {a}) outside reward_bounds [{rmin}, {rmax}]",
                        st.reward
                    ));
                }
                sum += st.reward;
                sum2 += st.reward * st.reward;
                *counts.entry((st.next, st.obs)).or_insert(0) += 1;
            }
            for (key, c) in &counts {
                if !joint.contains_key(key) {
                    report.failures.push(format!(
                        "sampled (s', o) = {key:?} at ({s:?}, {a}) {c} times, but its stated probability is 0"
                    ));
                }
            }
            // Cells expected fewer than MIN_EXPECTED times are pooled (the normal approximation
            // fails there: one hit of a 1e-6 cell is hundreds of "standard errors").
            let (mut rare_p, mut rare_c) = (0.0, 0usize);
            for (key, p) in &joint {
                let c = counts.get(key).copied().unwrap_or(0);
                if p * (n as f64) < MIN_EXPECTED {
                    rare_p += p;
                    rare_c += c;
                    continue;
                }
                let freq = c as f64 / n as f64;
                let se = (p * (1.0 - p) / n as f64).sqrt();
                compare(
                    &mut report,
                    z,
                    freq - p,
                    se,
                    &format!("P({key:?} | {s:?}, {a})"),
                );
            }
            if rare_p > 0.0 {
                let what = format!("P(cells expected < {MIN_EXPECTED} times | {s:?}, {a})");
                compare_pool(
                    &mut report,
                    (z, cfg.alpha / (2.0 * family)),
                    (rare_c, n),
                    rare_p,
                    &what,
                );
            }
            let mean = sum / n as f64;
            let var = (sum2 / n as f64 - mean * mean).max(0.0) * n as f64 / (n as f64 - 1.0);
            let se = (var / n as f64).sqrt();
            let expected = model.expected_reward(s, a);
            compare(
                &mut report,
                z,
                mean - expected,
                se,
                &format!("E[r | {s:?}, {a}]"),
            );
        }
    }
    Ok(report)
}

/// Expected count below which a cell is pooled with the other rare cells of its pair.
pub const MIN_EXPECTED: f64 = 5.0;

/// The pooled rare cells: a normal comparison when the pool itself is expected at least
/// [`MIN_EXPECTED`] times, else the exact binomial tails against the per-comparison level.
fn compare_pool(
    report: &mut CheckReport,
    (z, level): (f64, f64),
    (c, n): (usize, usize),
    p: f64,
    what: &str,
) {
    let p = p.min(1.0);
    if p * n as f64 >= MIN_EXPECTED {
        let se = (p * (1.0 - p) / n as f64).sqrt();
        return compare(report, z, c as f64 / n as f64 - p, se, what);
    }
    report.comparisons += 1;
    let b = Binomial::new(p, n as u64).expect("a probability in [0, 1]");
    let upper = if c == 0 { 1.0 } else { b.sf(c as u64 - 1) };
    let lower = b.cdf(c as u64);
    if upper.min(lower) < level {
        report.failures.push(format!(
            "{what}: {c} of {n} draws against probability {p:.3e} (binomial tail {:.2e} < {level:.2e})",
            upper.min(lower)
        ));
    }
}

fn note_sum(report: &mut CheckReport, what: &str, total: f64, tol: f64) {
    let err = (total - 1.0).abs();
    report.worst_sum_error = report.worst_sum_error.max(err);
    if !err.is_finite() || err > tol {
        report
            .failures
            .push(format!("{what} sums to {total}, not 1 (tolerance {tol})"));
    }
}

fn compare(report: &mut CheckReport, z: f64, diff: f64, se: f64, what: &str) {
    report.comparisons += 1;
    if se <= 0.0 {
        // A degenerate quantity (probability 0 or 1, or a noiseless reward) must match exactly.
        if diff.abs() > 1e-9 {
            report.failures.push(format!(
                "{what}: deviation {diff:e} with zero standard error"
            ));
        }
        return;
    }
    let zz = diff.abs() / se;
    report.worst_z = report.worst_z.max(zz);
    if zz > z {
        report.failures.push(format!(
            "{what}: deviation {diff:.4e} is {zz:.2} standard errors (threshold {z:.2})"
        ));
    }
}

/// The observation model stated once, checked: an [`ObjectFactored`](super::ObjectFactored)
/// model states its readings twice, as the joint list [`Explicit::observations`] and as the
/// per-object factors `object_likelihood` that OO-POMCP's update multiplies. They must agree up
/// to a factor that depends on the reading and the known part only:
/// `O(o | s', a) = c(o, a, known(s')) prod_j O_j(o | v'_j, a)`, which is what makes the
/// per-object update exact. For every action and every next state reachable in one step from
/// the initial belief, grouped by the known part, this checks that the ratio is the same
/// across the group's states (relative tolerance `tol`), and that a reading the list gives
/// probability 0 has a product of 0 wherever the list gives it weight elsewhere in the group.
/// Returns the failures (empty when the model agrees).
pub fn check_likelihoods<M>(model: &M, tol: f64) -> Vec<String>
where
    M: Explicit + super::ObjectFactored,
{
    use std::collections::{BTreeMap, BTreeSet};
    let mut init = Vec::new();
    model.initial_distribution(&mut init);
    let (mut trans, mut obs) = (Vec::new(), Vec::new());
    let mut failures = Vec::new();
    // The known part of a state: every object set to value 0.
    let known =
        |s: &M::State| (0..model.num_objects()).fold(s.clone(), |t, j| model.with_object(&t, j, 0));
    for a in 0..model.num_actions() {
        // The next states one step from the prior, grouped by their known part.
        let mut by_known: BTreeMap<M::State, BTreeSet<M::State>> = BTreeMap::new();
        for (s, _) in &init {
            model.transitions(s, a, &mut trans);
            for (s2, _) in trans.iter().filter(|(_, p)| *p > 0.0) {
                by_known.entry(known(s2)).or_default().insert(s2.clone());
            }
        }
        for (k, states) in &by_known {
            let listed: Vec<BTreeMap<M::Obs, f64>> = states
                .iter()
                .map(|s2| {
                    model.observations(a, s2, &mut obs);
                    obs.iter().copied().collect()
                })
                .collect();
            let readings: BTreeSet<M::Obs> =
                listed.iter().flat_map(|l| l.keys().copied()).collect();
            for o in readings {
                // Every state's (listed probability, product of the object factors).
                let pairs: Vec<(f64, f64)> = states
                    .iter()
                    .zip(&listed)
                    .map(|(s2, l)| {
                        let prod: f64 = (0..model.num_objects())
                            .map(|j| {
                                model.object_likelihood(s2, a, &o, j, model.object_value(s2, j))
                            })
                            .product();
                        (l.get(&o).copied().unwrap_or(0.0), prod)
                    })
                    .collect();
                let mut ratio: Option<f64> = None;
                for &(p, prod) in &pairs {
                    if p > 0.0 && prod <= 0.0 {
                        failures.push(format!(
                            "action {a}, reading {o:?}, known {k:?}: listed with probability {p} but the object factors multiply to {prod}"
                        ));
                    } else if p > 0.0 {
                        let r = p / prod;
                        match ratio {
                            None => ratio = Some(r),
                            Some(r0) if (r - r0).abs() > tol * r0.abs().max(r.abs()) => {
                                failures.push(format!(
                                    "action {a}, reading {o:?}, known {k:?}: O / prod_j O_j is {r0} for one next state and {r} for another"
                                ));
                                break;
                            }
                            _ => {}
                        }
                    } else if prod > 0.0 {
                        // Some state of the group lists `o` (it is one of the readings).
                        failures.push(format!(
                            "action {a}, reading {o:?}, known {k:?}: probability 0 in the list, but the object factors give {prod}"
                        ));
                    }
                }
            }
        }
    }
    failures
}
