//! # Paired differences between Figure 4's points
//!
//! Trial `t` of every point of a sweep draws its true start state (Rock Sample's rocks, CDAP's
//! pedestrians, MOS's objects) from the same stream, keyed by `(seed, t)` alone
//! ([`crate::planner::episode`]). Two points that differ in one setting (the planner, or the
//! budget) therefore play the same start states trial by trial, and the difference of their
//! means is best estimated from the per-trial differences: the start state's share of the
//! variance cancels. The standard error is that of the mean of the differences,
//! `sd(d_t) / sqrt(n)` over the trials both points have; it is valid because the trials are
//! independent of one another, whatever the correlation within a pair.
//!
//! Two families of comparisons, both from the points' own trials:
//! - planner: OO-POMCP minus POMCP, at each budget (and pedestrian count), for series that
//!   differ in the planner alone;
//! - budget (sweeps against simulations only): each budget minus the one before, and the
//!   largest minus the smallest, for each series.

use crate::stats::mean_se;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One paired comparison: `b - a` over the trials both points have.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Paired {
    /// What is compared, e.g. `RS(11,11), legal rollout, 16384 sims: OO-POMCP - POMCP`.
    pub what: String,
    /// The subtracted point's record (relative to the results folder).
    pub a: String,
    /// The other point's record.
    pub b: String,
    /// Trials in both.
    pub pairs: usize,
    /// Mean of the per-trial differences of the sweep's score (discounted return on Rock
    /// Sample and CDAP, undiscounted on MOS).
    pub diff: f64,
    /// Its standard error.
    pub se: f64,
    /// `diff / se` (absent when the differences are all equal).
    pub z: Option<f64>,
}

/// A point's identity and its trials' discounted returns, by trial index.
#[derive(Debug)]
pub struct PointTrials {
    /// Its series.
    pub series: usize,
    /// Simulations per step.
    pub sims: u64,
    /// The count on the x axis, if not the budget: CDAP's pedestrians, MOS's objects.
    pub count: Option<usize>,
    /// Its record's name.
    pub record: String,
    /// `(trial, discounted return)`.
    pub returns: Vec<(usize, f64)>,
}

/// `b - a` over the trials both have, or `None` with fewer than two pairs.
pub fn paired(what: String, a: &PointTrials, b: &PointTrials) -> Option<Paired> {
    let of_a: BTreeMap<usize, f64> = a.returns.iter().copied().collect();
    let d: Vec<f64> = (b.returns.iter())
        .filter_map(|&(t, rb)| of_a.get(&t).map(|ra| rb - ra))
        .collect();
    if d.len() < 2 {
        return None;
    }
    let (diff, se) = mean_se(d.iter().copied());
    Some(Paired {
        what,
        a: a.record.clone(),
        b: b.record.clone(),
        pairs: d.len(),
        diff,
        se,
        z: (se > 0.0).then(|| diff / se),
    })
}

/// The markdown table of the comparisons, differences to `decimals` places.
pub fn table(rows: &[Paired], decimals: usize) -> String {
    let mut out = String::from(
        "\nPaired differences (trial t of every point plays the same start state, so each difference is taken trial by trial; SE of the mean difference):\n\n| comparison | pairs | difference | paired z |\n|---|---|---|---|\n",
    );
    for r in rows {
        let z = r.z.map_or("-".into(), |z| format!("{z:+.1}"));
        out += &format!(
            "| {} | {} | {:+.d$} ± {:.d$} | {z} |\n",
            r.what,
            r.pairs,
            r.diff,
            r.se,
            d = decimals
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(returns: &[(usize, f64)]) -> PointTrials {
        PointTrials {
            series: 0,
            sims: 1,
            count: None,
            record: "r".into(),
            returns: returns.to_vec(),
        }
    }

    /// Oracle: the differences by hand; unmatched trials are left out.
    #[test]
    fn paired_takes_the_mean_and_se_of_matched_differences() {
        let a = point(&[(0, 1.0), (1, 5.0), (2, 2.0), (7, 100.0)]);
        let b = point(&[(2, 4.0), (0, 2.0), (1, 8.0), (9, -50.0)]);
        let p = paired("x".into(), &a, &b).unwrap();
        // Differences 1, 3, 2: mean 2, sd 1, se 1/sqrt(3).
        assert_eq!(p.pairs, 3);
        assert!((p.diff - 2.0).abs() < 1e-12);
        assert!((p.se - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        assert!((p.z.unwrap() - 2.0 * 3f64.sqrt()).abs() < 1e-9);
        // A shared offset per trial (the start state's share) cancels entirely.
        let c = point(&[(0, 11.0), (1, 15.0), (2, 12.0)]);
        let q = paired("y".into(), &a, &c).unwrap();
        assert!((q.diff - 10.0).abs() < 1e-12 && q.se == 0.0 && q.z.is_none());
        assert!(paired("z".into(), &a, &point(&[(0, 1.0)])).is_none());
    }
}
