//! The sparse belief tree of one DESPOT search: its nodes in two arenas, the trial, the
//! expansion, the bounds of a new node and the backups (the reference's `Trial`, `Expand`,
//! `InitBounds`, `Update`, `Backup`, `ExploitBlockers`, `FindBlocker` and `OptimalAction`).

use super::{DespotLower, DespotParams};
use crate::model::{ActionId, SearchHints};
use crate::params::Checked;
use crate::planner::search::rollout_action;
use crate::planner::{Knowledge, SearchParams};
use crate::rng::{stream, Purpose, Rng64};

/// A scenario's index and its state at a node.
type Particle<S> = (u32, S);

/// A belief node.
#[derive(Debug)]
struct VNode<S, K> {
    /// The scenarios that reach it, with their states.
    parts: Vec<Particle<S>>,
    depth: usize,
    /// The action node above (none at the root).
    parent: Option<usize>,
    lower: f64,
    upper: f64,
    /// The upper bound without the regularisation (AR-DESPOT's blocker test).
    util_upper: f64,
    /// The default policy's first action and its weighted discounted value.
    default: (ActionId, f64),
    /// Its action nodes; empty for a leaf.
    children: Vec<usize>,
    /// The history summary at the node (kept only when the rollout reads it).
    summary: K,
}

/// An action node.
#[derive(Debug)]
struct QNode<O> {
    parent: usize,
    action: ActionId,
    /// `gamma^d` times the weighted mean reward, less `lambda`.
    step_reward: f64,
    lower: f64,
    upper: f64,
    util_upper: f64,
    /// The belief nodes below, by observation (sorted).
    children: Vec<(O, usize)>,
}

/// One search's tree, model and streams.
pub(super) struct Despot<'a, M: SearchHints> {
    m: &'a M,
    params: &'a Checked<SearchParams>,
    dp: &'a DespotParams,
    /// The search's stream key: scenario `i` steps at depth `d` from `stream(key, i, d)`.
    key: u64,
    /// The depth `D`.
    depth: usize,
    /// `1 / K`.
    weight: f64,
    gamma: f64,
    /// The uninformed upper bound's one-step reward, `R_max`.
    r_max: f64,
    /// The trivial lower bound's action (none: the node's first legal action) and per-step
    /// floor ([`DespotLower::Trivial`]).
    trivial: (Option<ActionId>, f64),
    smart: bool,
    v: Vec<VNode<M::State, M::Summary>>,
    q: Vec<QNode<M::Obs>>,
    particles: u64,
    /// Leaves expanded, and the scenarios they held (the reference's `num_expanded_nodes`
    /// and `num_tree_particles`).
    expansions: u64,
    expanded_particles: u64,
    /// The deepest node a trial reached (the reference's `longest_trial_length`).
    longest: usize,
    legal: Vec<ActionId>,
    preferred: Vec<ActionId>,
}

impl<'a, M: SearchHints> Despot<'a, M> {
    /// The tree of a root holding `scenarios`, with its bounds.
    pub(super) fn new(
        m: &'a M,
        params: &'a Checked<SearchParams>,
        dp: &'a DespotParams,
        key: u64,
        summary: M::Summary,
        scenarios: Vec<Particle<M::State>>,
    ) -> Self {
        let gamma = m.discount();
        let mut t = Self {
            m,
            params,
            dp,
            key,
            depth: params.depth_limit(gamma),
            weight: 1.0 / scenarios.len().max(1) as f64,
            gamma,
            r_max: m.reward_range().map_or(f64::NAN, |r| r.1),
            trivial: trivial_policy(m),
            smart: params.uses_knowledge(),
            v: Vec::new(),
            q: Vec::new(),
            particles: 0,
            expansions: 0,
            expanded_particles: 0,
            longest: 0,
            legal: Vec::new(),
            preferred: Vec::new(),
        };
        t.add_vnode(scenarios, 0, None, summary);
        t
    }

    /// The stream of scenario `i` at depth `d` (`tag` 0: its step; 1: the default policy's
    /// choice of action, so that the choice does not shift the step's numbers).
    fn scenario_rng(&self, i: u32, d: usize, tag: u64) -> Rng64 {
        stream(self.key, Purpose::Planner, &[u64::from(i), d as u64, tag])
    }

    fn gap(&self, v: usize) -> f64 {
        self.v[v].upper - self.v[v].lower
    }

    pub(super) fn root_gap(&self) -> f64 {
        self.gap(0)
    }

    pub(super) fn root_bounds(&self) -> (f64, f64) {
        (self.v[0].lower, self.v[0].upper)
    }

    pub(super) fn nodes(&self) -> u64 {
        self.v.len() as u64
    }

    pub(super) fn particles(&self) -> u64 {
        self.particles
    }

    /// `(leaves expanded, scenarios they held, deepest node a trial reached)`.
    pub(super) fn effort(&self) -> (u64, u64, usize) {
        (self.expansions, self.expanded_particles, self.longest)
    }

    /// `(action, 0, lower bound)` of every root action node.
    pub(super) fn root_actions(&self) -> Vec<(ActionId, u64, f64)> {
        (self.v[0].children.iter())
            .map(|&q| (self.q[q].action, 0, self.q[q].lower))
            .collect()
    }

    /// By a walk over the tree: `(nodes with children, the scenarios they hold, the deepest of
    /// them, the deepest node)`.
    #[cfg(test)]
    pub(super) fn recount(&self) -> (u64, u64, usize, usize) {
        let inner = self.v.iter().filter(|n| !n.children.is_empty());
        let (mut n, mut parts, mut deep) = (0, 0, 0);
        for v in inner {
            n += 1;
            parts += v.parts.len() as u64;
            deep = deep.max(v.depth);
        }
        let deepest = self.v.iter().map(|v| v.depth).max().unwrap_or(0);
        (n, parts, deep, deepest)
    }

    /// The weighted excess uncertainty of `v`.
    fn weu(&self, v: usize) -> f64 {
        let w = self.v[v].parts.len() as f64 * self.weight;
        self.gap(v) - self.dp.xi * w * self.gap(0)
    }

    /// A node at `depth` holding `parts`, with its bounds.
    fn add_vnode(
        &mut self,
        parts: Vec<Particle<M::State>>,
        depth: usize,
        parent: Option<usize>,
        summary: M::Summary,
    ) -> usize {
        self.particles += parts.len() as u64;
        let id = self.v.len();
        self.v.push(VNode {
            parts,
            depth,
            parent,
            lower: 0.0,
            upper: 0.0,
            util_upper: 0.0,
            default: (0, 0.0),
            children: Vec::new(),
            summary,
        });
        self.init_bounds(id);
        id
    }

    /// The reference's `InitBounds`: the default policy's value below, the upper bound hook
    /// above (less `lambda`), and the gap closed where the upper is below the lower or at depth
    /// `D - 1`, where no more search can be done.
    fn init_bounds(&mut self, id: usize) {
        let node = &self.v[id];
        let depth = node.depth;
        let disc = self.gamma.powi(depth as i32);
        let steps = self.depth.saturating_sub(depth);
        let mut lower = 0.0;
        let mut action = None;
        let mut upper = 0.0;
        let geometric = if self.gamma < 1.0 {
            (1.0 - self.gamma.powi(steps as i32)) / (1.0 - self.gamma)
        } else {
            steps as f64
        };
        let uninformed = self.r_max * geometric;
        let parts = std::mem::take(&mut self.v[id].parts);
        let summary = std::mem::take(&mut self.v[id].summary);
        for (i, s) in &parts {
            let (a, l) = match (self.m.despot_lower_bound(s), self.dp.lower) {
                (Some(b), _) => (Some(b.0), b.1),
                (None, DespotLower::Rollout) => self.rollout(*i, s.clone(), depth, &summary),
                (None, DespotLower::Trivial) => {
                    let a = self.trivial.0.or_else(|| {
                        self.m.legal_actions(s, &mut self.legal);
                        self.legal.first().copied()
                    });
                    (a, self.trivial.1 * geometric)
                }
            };
            if action.is_none() {
                action = a;
            }
            lower += l;
            upper += self.m.despot_upper_bound(s).unwrap_or(uninformed);
        }
        self.v[id].parts = parts;
        self.v[id].summary = summary;
        let lower = disc * lower * self.weight;
        let util = disc * upper * self.weight;
        let mut upper = util - self.dp.lambda;
        if upper < lower || depth + 1 >= self.depth {
            upper = lower;
        }
        let node = &mut self.v[id];
        node.default = (action.unwrap_or(0), lower);
        node.lower = lower;
        node.upper = upper;
        node.util_upper = util;
    }

    /// The default policy from depth `d` to `D` on scenario `i` from `s`: its first action and
    /// its discounted return, not discounted to the root.
    fn rollout(
        &mut self,
        i: u32,
        mut s: M::State,
        d: usize,
        summary: &M::Summary,
    ) -> (Option<ActionId>, f64) {
        let (m, level) = (self.m, self.params.rollout);
        // The summary is copied only where the rollout updates it.
        let mut own = self.smart.then(|| summary.clone());
        let (mut total, mut disc, mut first) = (0.0, 1.0, None);
        for t in d..self.depth {
            if m.is_terminal(&s) {
                break;
            }
            let mut choose = self.scenario_rng(i, t, 1);
            let Some(a) = rollout_action(
                m,
                level,
                own.as_ref().unwrap_or(summary),
                &s,
                (&mut self.legal, &mut self.preferred),
                &mut choose,
            ) else {
                break;
            };
            first.get_or_insert(a);
            let mut rng = self.scenario_rng(i, t, 0);
            let step = m.step(&s, a, &mut rng);
            if let Some(k) = own.as_mut() {
                m.update_summary(k, a, &step.obs, &step.next);
            }
            total += disc * step.reward;
            disc *= self.gamma;
            s = step.next;
        }
        (first, total)
    }

    /// The actions a node offers: every action under pure tree knowledge, else the legal ones
    /// of its states' known part.
    fn actions(&mut self, v: usize) -> Vec<ActionId> {
        let mut out = Vec::new();
        match (self.params.tree, self.v[v].parts.first()) {
            (Knowledge::Pure, _) | (_, None) => out.extend(0..self.m.num_actions()),
            (_, Some((_, s))) => self.m.legal_actions(s, &mut out),
        }
        out
    }

    /// The reference's `Expand`: every action node of leaf `v`, each with its belief nodes.
    fn expand(&mut self, v: usize) {
        let depth = self.v[v].depth;
        self.expansions += 1;
        self.expanded_particles += self.v[v].parts.len() as u64;
        let disc = self.gamma.powi(depth as i32);
        let mut stepped: Vec<(M::Obs, u32, M::State)> = Vec::new();
        for a in self.actions(v) {
            let mut reward = 0.0;
            stepped.clear();
            for (i, s) in &self.v[v].parts {
                let mut rng = self.scenario_rng(*i, depth, 0);
                let step = self.m.step(s, a, &mut rng);
                reward += step.reward;
                if !self.m.is_terminal(&step.next) {
                    stepped.push((step.obs, *i, step.next));
                }
            }
            // Split by observation: sorted, so the branches come in observation order and the
            // scenarios in each in their order (a stable sort of the scenario-ordered list).
            stepped.sort_by_key(|x| x.0);
            let step_reward = disc * reward * self.weight - self.dp.lambda;
            let qid = self.q.len();
            self.q.push(QNode {
                parent: v,
                action: a,
                step_reward,
                lower: 0.0,
                upper: 0.0,
                util_upper: 0.0,
                children: Vec::new(),
            });
            self.v[v].children.push(qid);
            let (mut lower, mut upper) = (step_reward, step_reward);
            // Each branch takes its scenarios' states by move, in order.
            let mut rest = stepped.drain(..).peekable();
            while let Some((o, i, s)) = rest.next() {
                let mut parts: Vec<Particle<M::State>> = vec![(i, s)];
                while let Some((_, i, s)) = rest.next_if(|x| x.0 == o) {
                    parts.push((i, s));
                }
                let mut summary = self.v[v].summary.clone();
                if self.smart {
                    self.m.update_summary(&mut summary, a, &o, &parts[0].1);
                }
                let c = self.add_vnode(parts, depth + 1, Some(qid), summary);
                lower += self.v[c].lower;
                upper += self.v[c].upper;
                self.q[qid].children.push((o, c));
            }
            let q = &mut self.q[qid];
            q.lower = lower;
            q.upper = upper;
            q.util_upper = upper + self.dp.lambda;
        }
    }

    /// The reference's `Trial`: down by the best upper bound and the largest WEU, expanding
    /// leaves, while the depth is below `D` and the excess uncertainty positive; the node it
    /// stopped at.
    pub(super) fn trial(&mut self) -> usize {
        let mut cur = 0;
        loop {
            self.longest = self.longest.max(self.v[cur].depth);
            self.exploit_blockers(cur);
            if self.gap(cur) <= 0.0 {
                break;
            }
            if self.v[cur].children.is_empty() {
                self.expand(cur);
            }
            let Some(qstar) = self.best_upper(cur) else {
                break;
            };
            let Some(next) = self.best_weu(qstar) else {
                break;
            };
            cur = next;
            if !(self.v[cur].depth < self.depth && self.weu(cur) > 0.0) {
                break;
            }
        }
        cur
    }

    /// The action node of the largest upper bound (the first of equals).
    fn best_upper(&self, v: usize) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for &q in &self.v[v].children {
            if best.is_none_or(|(_, u)| self.q[q].upper > u) {
                best = Some((q, self.q[q].upper));
            }
        }
        best.map(|b| b.0)
    }

    /// The belief node of the largest WEU under `q` (the last of equals, as the reference's
    /// `>=`).
    fn best_weu(&self, q: usize) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for &(_, c) in &self.q[q].children {
            let w = self.weu(c);
            if best.is_none_or(|(_, b)| w >= b) {
                best = Some((c, w));
            }
        }
        best.map(|b| b.0)
    }

    /// The reference's `Update` of a belief node: the best action node's bounds, or the
    /// default policy's, each bound only ever tightened.
    fn update_v(&mut self, v: usize) {
        if self.v[v].children.is_empty() {
            return;
        }
        let d = self.v[v].default.1;
        let (mut lower, mut upper, mut util) = (d, d, f64::NEG_INFINITY);
        for &q in &self.v[v].children {
            let q = &self.q[q];
            lower = lower.max(q.lower);
            upper = upper.max(q.upper);
            util = util.max(q.util_upper);
        }
        let n = &mut self.v[v];
        n.lower = n.lower.max(lower);
        n.upper = n.upper.min(upper);
        n.util_upper = n.util_upper.min(util);
    }

    /// The reference's `Update` of an action node: its step reward plus its children's bounds.
    fn update_q(&mut self, q: usize) {
        let node = &self.q[q];
        let (mut lower, mut upper) = (node.step_reward, node.step_reward);
        let mut util = node.step_reward + self.dp.lambda;
        for &(_, c) in &node.children {
            lower += self.v[c].lower;
            upper += self.v[c].upper;
            util += self.v[c].util_upper;
        }
        let n = &mut self.q[q];
        n.lower = n.lower.max(lower);
        n.upper = n.upper.min(upper);
        n.util_upper = n.util_upper.min(util);
    }

    /// Back the bounds up from `v` to the root.
    pub(super) fn backup(&mut self, mut v: usize) {
        loop {
            self.update_v(v);
            let Some(q) = self.v[v].parent else {
                break;
            };
            self.update_q(q);
            v = self.q[q].parent;
        }
    }

    /// The belief node two levels up.
    fn grandparent(&self, v: usize) -> Option<usize> {
        self.v[v].parent.map(|q| self.q[q].parent)
    }

    /// The reference's `FindBlocker`: the first node on the way up whose unregularised upper
    /// bound, less `lambda` for every policy node down to `v`, is no better than its default.
    fn find_blocker(&self, v: usize) -> Option<usize> {
        let mut cur = Some(v);
        let mut count = 1.0;
        while let Some(c) = cur {
            let n = &self.v[c];
            if n.util_upper - count * self.dp.lambda <= n.default.1 {
                return Some(c);
            }
            count += 1.0;
            cur = self.grandparent(c);
        }
        None
    }

    /// The reference's `ExploitBlockers` (AR-DESPOT only): a blocked node, or the siblings of
    /// one, are closed at their default value, and the bounds backed up.
    fn exploit_blockers(&mut self, v: usize) {
        if self.dp.lambda <= 0.0 {
            return;
        }
        let mut cur = Some(v);
        while let Some(c) = cur {
            let Some(blocker) = self.find_blocker(c) else {
                break;
            };
            let close: Vec<usize> = match self.v[c].parent {
                Some(q) if blocker != c => self.q[q].children.iter().map(|x| x.1).collect(),
                _ => vec![c],
            };
            for n in close {
                let value = self.v[n].default.1;
                let node = &mut self.v[n];
                node.lower = value;
                node.upper = value;
                node.util_upper = value;
            }
            self.backup(c);
            cur = self.grandparent(c);
        }
    }

    /// The reference's `OptimalAction`: the root action of the largest lower bound, or the
    /// default policy's action where that is better.
    pub(super) fn optimal_action(&self) -> ActionId {
        let root = &self.v[0];
        let mut best = (root.default.0, f64::NEG_INFINITY);
        for &q in &root.children {
            if self.q[q].lower > best.1 {
                best = (self.q[q].action, self.q[q].lower);
            }
        }
        if root.default.1 > best.1 {
            best = root.default;
        }
        best.0
    }
}

/// The trivial lower bound's policy ([`DespotLower::Trivial`]): the action of the highest
/// [`SearchHints::reward_floor`] and that floor, where the model gives every action's floor;
/// else no fixed action and the least reward of [`SearchHints::reward_range`] (NaN where the
/// model has neither, which `check_model` refuses before a search).
fn trivial_policy<M: SearchHints>(m: &M) -> (Option<ActionId>, f64) {
    let floors: Option<Vec<f64>> = (0..m.num_actions()).map(|a| m.reward_floor(a)).collect();
    match floors {
        Some(f) if !f.is_empty() => {
            // The first action of the highest floor, as the reference's `GetBestAction`.
            let (a, v) = f
                .iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |(ba, bv), (a, &v)| {
                    if v > bv {
                        (a, v)
                    } else {
                        (ba, bv)
                    }
                });
            (Some(a), v)
        }
        _ => (None, m.reward_range().map_or(f64::NAN, |r| r.0)),
    }
}
