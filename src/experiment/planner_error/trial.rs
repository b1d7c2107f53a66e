//! One planner trial at a belief: the planner tracks the trajectory, then searches, against the exact marginals and Q*.

use super::*;

/// A trajectory's real actions and observations, and the exact belief they lead to.
pub(crate) type Trajectory<D> = (
    Vec<(ActionId, <D as ObjectDomain>::Obs)>,
    Vec<(ObjState<<D as ObjectDomain>::Known>, f64)>,
);

/// What one trial measured.
pub(crate) struct TrialOutcome {
    pub(super) root: Vec<(ActionId, u64, f64)>,
    pub(super) error: f64,
    pub(super) chosen_error: f64,
    pub(super) regret: f64,
    pub(super) tv: f64,
    pub(super) deprived: usize,
    /// `Q_hat(b, a*) - Q*(b, a*)` at the optimal action, if the search visited it.
    pub(super) optimal_gap: Option<f64>,
}

/// Per-object marginals of a belief over the toy's states.
pub(crate) fn exact_marginals<D: ObjectHints>(
    toy: &JointModel<D>,
    belief: &[(ObjState<D::Known>, f64)],
) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = (0..toy.num_objects())
        .map(|j| vec![0.0; toy.object_domain(j)])
        .collect();
    for (s, p) in belief {
        for (j, row) in out.iter_mut().enumerate() {
            row[toy.object_value(s, j)] += p;
        }
    }
    out
}

/// Mean over objects of the total variation between marginals `q` and `exact`.
pub(crate) fn marginal_tv(q: &[Vec<f64>], exact: &[Vec<f64>]) -> f64 {
    let per: Vec<f64> = exact
        .iter()
        .zip(q)
        .map(|(e, q)| 0.5 * e.iter().zip(q).map(|(p, q)| (p - q).abs()).sum::<f64>())
        .collect();
    per.iter().sum::<f64>() / per.len() as f64
}

/// One checked trial: track along the trajectory's history, then search from the tracked
/// belief with a fresh tree and compare the root values with `Q*`.
pub(crate) struct CheckedTrial<'a, D: ObjectHints> {
    pub(super) toy: &'a JointModel<D>,
    pub(super) sp: &'a Checked<SearchParams>,
    pub(super) history: &'a [(ActionId, D::Obs)],
    pub(super) q_star: &'a [f64],
    pub(super) exact: &'a [Vec<f64>],
    pub(super) rng: Rng64,
}

impl<D: ObjectHints> WithBelief<JointModel<D>> for CheckedTrial<'_, D> {
    type Output = TrialOutcome;
    fn run<B: Belief<JointModel<D>>>(
        mut self,
        prior: impl FnOnce(&mut Rng64) -> B,
    ) -> TrialOutcome {
        let (toy, sp, rng) = (self.toy, self.sp, &mut self.rng);
        let mut agent = Agent::new(toy, prior(rng));
        let mut deprived = 0;
        for &(a, o) in self.history {
            agent.plan(toy, sp, rng);
            deprived += usize::from(agent.observe(toy, a, &o, sp, rng).deprived);
        }
        // The kept subtree's statistics are returns over a shorter depth (its nodes were
        // deeper in the earlier searches), so the checked search starts a fresh tree from the
        // tracked belief.
        agent.tree = Tree::new();
        let res = agent.plan(toy, sp, rng);
        let qs = self.q_star;
        let err = res
            .root
            .iter()
            .filter(|(_, visits, _)| *visits > 0)
            .map(|&(a, _, q)| (q - qs[a]).abs())
            .fold(0.0, f64::max);
        let best = qs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let optimal = (0..qs.len()).find(|&a| qs[a] == best);
        let optimal_gap = (res.root.iter())
            .find(|r| Some(r.0) == optimal && r.1 > 0)
            .map(|r| r.2 - best);
        let chosen_q = res
            .root
            .iter()
            .find(|(a, _, _)| *a == res.action)
            .map_or(0.0, |x| x.2);
        TrialOutcome {
            root: res.root.clone(),
            error: err,
            chosen_error: (chosen_q - qs[res.action]).abs(),
            regret: best - qs[res.action],
            tv: marginal_tv(&agent.belief.object_marginals(toy), self.exact),
            deprived,
            optimal_gap,
        }
    }
}

pub(crate) fn mean_terms<'a>(xs: impl Iterator<Item = &'a BoundTerms>) -> BoundTerms {
    let v: Vec<&BoundTerms> = xs.collect();
    let n = v.len() as f64;
    let complexity = v.iter().map(|t| t.complexity).sum::<f64>() / n;
    let range = v.iter().map(|t| t.range).sum::<f64>() / n;
    BoundTerms {
        complexity,
        range,
        total: complexity + range,
    }
}
