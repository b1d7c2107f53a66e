//! # Exact evaluation of a policy tree
//!
//! `V_pi(h; s)` is the exact expected discounted reward of following the subtree at node `h`
//! from state `s` through depth `H`:
//! `V(h; s) = Rbar(s, b) + gamma * sum_{s'} T(s'|s,b) sum_o O(o|s',b) V(h o; s')` with `b = pi(h)`,
//! and `V(h; s) = Rbar(s, b)` at depth `H`. A sample `x = (c, r, o_0, c')` then has
//! `f_pi(x) = r + gamma V_pi(o_0; c')`, and `f_pi(x) = r` at `H = 0`.

use super::Policy;
use crate::model::Explicit;

/// Evaluates trees on one model and horizon, reusing its buffers between calls.
#[derive(Debug)]
pub struct Evaluator<'m, M: Explicit> {
    m: &'m M,
    horizon: usize,
    gamma: f64,
    trans: Vec<Vec<(M::State, f64)>>,
    obs: Vec<Vec<(M::Obs, f64)>>,
}

impl<'m, M: Explicit> Evaluator<'m, M> {
    /// An evaluator for trees of `horizon` on `m`.
    pub fn new(m: &'m M, horizon: usize) -> Self {
        Self {
            m,
            horizon,
            gamma: m.discount(),
            trans: (0..=horizon).map(|_| Vec::new()).collect(),
            obs: (0..=horizon).map(|_| Vec::new()).collect(),
        }
    }

    /// `f_pi(x) = r + gamma V_pi(o_0; c')`.
    pub fn f<P: Policy<M::Obs>>(
        &mut self,
        pi: &P,
        reward: f64,
        o0: M::Obs,
        next: &M::State,
    ) -> f64 {
        if self.horizon == 0 {
            return reward;
        }
        reward + self.gamma * self.rec(pi, pi.first(o0), 1, next)
    }

    /// `V_pi(o_0; s)` at the depth-1 node of root observation `o0` (needs `H >= 1`).
    pub fn value_first<P: Policy<M::Obs>>(&mut self, pi: &P, o0: M::Obs, s: &M::State) -> f64 {
        assert!(self.horizon >= 1, "a horizon-0 tree has no nodes");
        self.rec(pi, pi.first(o0), 1, s)
    }

    /// `V_pi(h; s)` at the node `h = path` (depth `path.len()`, in `1..=H`).
    pub fn value_at<P: Policy<M::Obs>>(&mut self, pi: &P, path: &[M::Obs], s: &M::State) -> f64 {
        assert!(
            !path.is_empty() && path.len() <= self.horizon,
            "node depth outside 1..=H"
        );
        let mut node = pi.first(path[0]);
        for &o in &path[1..] {
            node = pi.child(node, o);
        }
        self.rec(pi, node, path.len(), s)
    }

    fn rec<'p, P: Policy<M::Obs>>(
        &mut self,
        pi: &'p P,
        node: P::Node<'p>,
        d: usize,
        s: &M::State,
    ) -> f64 {
        let b = pi.action(node);
        let r = self.m.expected_reward(s, b);
        if d == self.horizon {
            return r;
        }
        let mut trans = std::mem::take(&mut self.trans[d]);
        let mut obs = std::mem::take(&mut self.obs[d]);
        self.m.transitions(s, b, &mut trans);
        let mut acc = 0.0;
        for (s2, pt) in &trans {
            self.m.observations(b, s2, &mut obs);
            for &(o, po) in &obs {
                acc += pt * po * self.rec(pi, pi.child(node, o), d + 1, s2);
            }
        }
        self.trans[d] = trans;
        self.obs[d] = obs;
        r + self.gamma * acc
    }
}

/// Nodes an exact evaluation (`V_pi(o_0; s)`) visits below a depth-1 node at `horizon`, from
/// state `s`, for a tree whose action at each node is uniform (the paper's sampler):
/// `sum_d N_d` with `N_1 = 1` and `N_{d+1} = 1.18 N_d b_d`, where `b_d` is the mean number of
/// `(s', o)` children over the actions and over up to 64 states reached at depth `d` (taken
/// at a fixed stride, so the estimate is deterministic). A cost estimate for the size ceilings
/// (crate::limits), not a statistic.
pub fn evaluation_nodes<M: Explicit>(m: &M, s: &M::State, horizon: usize) -> f64 {
    const FRONTIER: usize = 64;
    let actions = m.num_actions().max(1);
    let (mut trans, mut obs) = (Vec::new(), Vec::new());
    let mut frontier = vec![s.clone()];
    let (mut level, mut total) = (1.0, if horizon == 0 { 0.0 } else { 1.0 });
    for _ in 1..horizon {
        let (mut children, mut sum) = (Vec::new(), 0.0);
        for st in &frontier {
            for a in 0..actions {
                m.transitions(st, a, &mut trans);
                for (s2, _) in &trans {
                    m.observations(a, s2, &mut obs);
                    sum += obs.len() as f64;
                    children.push(s2.clone());
                }
            }
        }
        // The mean branching of a sampled frontier underestimates the growth of the full tree
        // (high-branching states have high-branching children); a factor of 1.18 per level,
        // fitted to the toy's measured run times at H = 4..16, corrects it.
        level *= 1.18 * sum / (frontier.len() * actions) as f64;
        total += level;
        if children.is_empty() {
            break;
        }
        let stride = children.len().div_ceil(FRONTIER);
        frontier = children.into_iter().step_by(stride).collect();
    }
    total
}
