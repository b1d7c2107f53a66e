//! # FV-POMCP: one search tree per object factor
//!
//! Factored-Value POMCP (Amato and Oliehoek 2015) for a single agent over the object factors
//! of a partition `C` (the planner form of `M_C`, whose value is a sum over factors). Each
//! factor `i` keeps a tree over its factor-local histories: the actions and factor `i`'s part
//! of each reading ([`SearchHints::factor_reading`]). A simulation
//!
//! - draws a joint state from the belief (the exact factored belief, as OO-POMCP's);
//! - at each step picks the action `argmax_a sum_i w_i [Q_i(h_i, a) + c sqrt(ln N_i(h_i) /
//!   N_i(h_i, a))]`, an action untried by any factor first;
//! - steps the joint simulator and sends each tree down its own `(a, o_i)`;
//! - expands, where any factor's node is new, and values the leaf by one rollout of the run's
//!   rollout policy;
//! - backs up, by [`FvBackup`]: each factor its own reward under `M_C`'s split
//!   ([`SearchHints::factor_reward`], the rollout's rewards split the same way), or every
//!   factor the global return (the original's factored statistics).
//!
//! The final action maximises `sum_i w_i Q_i(root, a)` over the tried actions; that sum is
//! the root value reported (divided by `sum_i w_i` under the global backup, where every tree's
//! root holds the global mean). With one
//! factor of every object the search is OO-POMCP's, draw for draw (`tests/fv_pomcp.rs`). The
//! trees are rebuilt every step (no reuse), as DESPOT's.

use super::search::{rollout_action, SearchResult, SimBudget};
use super::{Checked, Knowledge, SearchParams};
use crate::error::{Error, Result};
use crate::model::object::MAX_OBJECTS;
use crate::model::partition::Partition;
use crate::model::{ActionId, SearchHints};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// What each factor tree backs up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FvBackup {
    /// Its own factor's reward under `M_C`'s split (the default).
    #[default]
    Factor,
    /// The global return, in every tree.
    Global,
}

/// FV-POMCP's parameters: the factors, their weights and the backup rule. Stored inline (at
/// most [`MAX_OBJECTS`] objects), so that [`SearchParams`] stays `Copy`; serialised as
/// `{"partition": [[0, 1], [2]], "weights": [1.0, 1.0], "backup": "factor"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawFv", into = "RawFv")]
pub struct FvParams {
    group_of: [u8; MAX_OBJECTS],
    objects: u8,
    factors: u8,
    weights: [f64; MAX_OBJECTS],
    /// The backup rule.
    pub backup: FvBackup,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFv {
    partition: Vec<Vec<usize>>,
    weights: Vec<f64>,
    backup: FvBackup,
}

impl TryFrom<RawFv> for FvParams {
    type Error = Error;
    fn try_from(r: RawFv) -> Result<Self> {
        let n = r.partition.iter().map(Vec::len).sum();
        FvParams::new(&Partition::new(r.partition, n)?, Some(r.weights), r.backup)
    }
}

impl From<FvParams> for RawFv {
    fn from(p: FvParams) -> Self {
        Self {
            partition: p.groups(),
            weights: p.weights().to_vec(),
            backup: p.backup,
        }
    }
}

impl FvParams {
    /// The factors of `partition`, weighted by `weights` (default 1 each; finite and above 0,
    /// one per factor).
    pub fn new(partition: &Partition, weights: Option<Vec<f64>>, backup: FvBackup) -> Result<Self> {
        let groups = partition.groups();
        if partition.objects() > MAX_OBJECTS {
            return Err(Error::range(
                "partition",
                partition.objects(),
                format!("at most {MAX_OBJECTS} objects"),
            ));
        }
        let weights = weights.unwrap_or_else(|| vec![1.0; groups.len()]);
        if weights.len() != groups.len() {
            return Err(Error::invalid(
                "fv weights",
                format!(
                    "lists {} weights for {} factors: allowed one per factor",
                    weights.len(),
                    groups.len()
                ),
            ));
        }
        if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
            return Err(Error::range("fv weight", w, "a finite number > 0"));
        }
        let mut p = Self {
            group_of: [0; MAX_OBJECTS],
            objects: partition.objects() as u8,
            factors: groups.len() as u8,
            weights: [0.0; MAX_OBJECTS],
            backup,
        };
        for (i, g) in groups.iter().enumerate() {
            for &j in g {
                p.group_of[j] = i as u8;
            }
            p.weights[i] = weights[i];
        }
        Ok(p)
    }

    /// The groups, in factor order (each sorted).
    pub fn groups(&self) -> Vec<Vec<usize>> {
        let mut g = vec![Vec::new(); self.factors as usize];
        for j in 0..self.objects as usize {
            g[self.group_of[j] as usize].push(j);
        }
        g
    }

    /// The weights `w_i`.
    pub fn weights(&self) -> &[f64] {
        &self.weights[..self.factors as usize]
    }

    /// The objects the partition covers.
    pub fn objects(&self) -> usize {
        self.objects as usize
    }
}

/// Check that `m` suits FV-POMCP with `fv`: as many objects as the partition covers, and the
/// factor hooks (one line naming what is missing).
pub fn check_model<M: SearchHints>(m: &M, objects: usize, fv: &FvParams) -> Result<()> {
    if objects != fv.objects() {
        return Err(Error::invalid(
            "partition",
            format!(
                "covers {} objects; the model has {objects}: allowed a partition of all {objects}",
                fv.objects()
            ),
        ));
    }
    let s = m.initial_state(&mut crate::rng::stream(
        0,
        crate::rng::Purpose::Planner,
        &[0],
    ));
    let mut rng = crate::rng::stream(0, crate::rng::Purpose::Planner, &[1]);
    let step = m.step(&s, 0, &mut rng);
    let groups = fv.groups();
    if m.factor_reading(0, &groups[0], &step.obs).is_none() {
        return Err(Error::invalid(
            "planner",
            "FV-POMCP needs the reading split by factor: this model has no \
             SearchHints::factor_reading (ObjectHints::group_reading)",
        ));
    }
    if fv.backup == FvBackup::Factor && m.factor_reward(&s, 0, &groups[0], groups.len()).is_none() {
        return Err(Error::invalid(
            "fv backup",
            "factor needs M_C's reward split: this model has no SearchHints::factor_reward; \
             allowed: global",
        ));
    }
    Ok(())
}

/// Per-factor returns (the first `factors` entries).
type Returns = [f64; MAX_OBJECTS];

#[derive(Debug, Clone)]
struct Edge {
    action: ActionId,
    visits: u64,
    value: f64,
}

#[derive(Debug, Clone, Default)]
struct Node {
    visits: u64,
    edges: Vec<Edge>,
}

impl Node {
    /// The edge of `a`, added untried when this node has none (its states offered other
    /// actions when it was expanded).
    fn edge(&mut self, a: ActionId) -> &mut Edge {
        let k = match self.edges.iter().position(|e| e.action == a) {
            Some(k) => k,
            None => {
                self.edges.push(Edge {
                    action: a,
                    visits: 0,
                    value: 0.0,
                });
                self.edges.len() - 1
            }
        };
        &mut self.edges[k]
    }
}

/// One factor's tree over its factor-local histories.
#[derive(Debug)]
struct Tree<O> {
    nodes: Vec<Node>,
    children: HashMap<(u32, ActionId, O), u32>,
}

impl<O: Copy + Eq + std::hash::Hash> Tree<O> {
    fn new() -> Self {
        Self {
            nodes: vec![Node::default()],
            children: HashMap::new(),
        }
    }
    fn child(&mut self, node: u32, a: ActionId, o: O) -> u32 {
        let next = self.nodes.len() as u32;
        let c = *self.children.entry((node, a, o)).or_insert(next);
        if c == next {
            self.nodes.push(Node::default());
        }
        c
    }
}

/// Run FV-POMCP's simulations from fresh trees until the budget is spent, each from
/// `sample_root()` with the root's history summary `knowledge`, and pick the tried root
/// action of the largest `sum_i w_i Q_i`. The result's root values are those sums.
pub fn search<M, R, F>(
    m: &M,
    params: &Checked<SearchParams>,
    fv: &FvParams,
    mut sample_root: F,
    knowledge: &M::Summary,
    rng: &mut R,
) -> SearchResult
where
    M: SearchHints,
    R: Rng + ?Sized,
    F: FnMut(&mut R) -> M::State,
{
    let groups = fv.groups();
    let mut trees: Vec<Tree<M::Obs>> = groups.iter().map(|_| Tree::new()).collect();
    let mut sim = Sim {
        m,
        params,
        fv,
        groups: &groups,
        limit: params.depth_limit(m.discount()),
        smart: params.uses_knowledge(),
        legal: Vec::new(),
        preferred: Vec::new(),
        actions: Vec::new(),
        stats: Vec::new(),
        knowledge: knowledge.clone(),
    };
    let per_sim = crate::limits::tree_bytes_per_sim(m.num_actions()) * groups.len() as f64;
    let sims = SimBudget::new(params, per_sim).run(|| {
        let s = sample_root(rng);
        if sim.smart {
            sim.knowledge.clone_from(knowledge);
        }
        sim.simulate(&mut trees, &[0; MAX_OBJECTS], s, 0, rng);
    });
    // The root value: the weighted factored value `sum_i w_i Q_i` (under the factor backup
    // with unit weights, the global return's mean); under the global backup every root edge
    // holds the same global mean, so the weighted sum is divided by the weights' sum.
    let scale = match fv.backup {
        FvBackup::Factor => 1.0,
        FvBackup::Global => fv.weights().iter().sum::<f64>(),
    };
    let root: Vec<(ActionId, u64, f64)> = (trees[0].nodes[0].edges.iter())
        .map(|e| {
            let v: f64 = (trees.iter().zip(fv.weights()))
                .map(|(t, w)| {
                    let q = t.nodes[0].edges.iter().find(|x| x.action == e.action);
                    w * q.map_or(0.0, |q| q.value)
                })
                .sum();
            (e.action, e.visits, v / scale)
        })
        .collect();
    let best = (root.iter())
        .filter(|r| r.1 > 0)
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .or_else(|| root.first());
    SearchResult {
        action: best.map_or(0, |r| r.0),
        sims,
        root,
        despot: None,
    }
}

/// One search's model, parameters and scratch buffers.
struct Sim<'a, M: SearchHints> {
    m: &'a M,
    params: &'a Checked<SearchParams>,
    fv: &'a FvParams,
    groups: &'a [Vec<usize>],
    limit: usize,
    smart: bool,
    legal: Vec<ActionId>,
    preferred: Vec<ActionId>,
    /// `select`'s scratch: the candidate actions, and per action whether some factor has not
    /// tried it and its summed UCB1.
    actions: Vec<ActionId>,
    stats: Vec<(bool, f64)>,
    knowledge: M::Summary,
}

impl<M: SearchHints> Sim<'_, M> {
    fn learn(&mut self, a: ActionId, o: &M::Obs, next: &M::State) {
        if self.smart {
            self.m.update_summary(&mut self.knowledge, a, o, next);
        }
    }

    /// Each factor's reward of `(s, a)`, or the global `reward` in every factor.
    fn rewards(&self, s: &M::State, a: ActionId, reward: f64) -> Returns {
        let mut r = [0.0; MAX_OBJECTS];
        let f = self.groups.len();
        for (i, g) in self.groups.iter().enumerate() {
            r[i] = match self.fv.backup {
                FvBackup::Global => reward,
                FvBackup::Factor => self.m.factor_reward(s, a, g, f).expect("checked"),
            };
        }
        r
    }

    fn simulate<R: Rng + ?Sized>(
        &mut self,
        trees: &mut [Tree<M::Obs>],
        at: &[u32; MAX_OBJECTS],
        s: M::State,
        depth: usize,
        rng: &mut R,
    ) -> Returns {
        let m = self.m;
        let f = trees.len();
        if depth >= self.limit || m.is_terminal(&s) {
            return [0.0; MAX_OBJECTS];
        }
        // Expand every factor whose node is new; one rollout values them all.
        let mut fresh = false;
        for (t, &n) in trees.iter_mut().zip(at) {
            let node = &mut t.nodes[n as usize];
            if node.edges.is_empty() {
                if self.params.tree == Knowledge::Pure {
                    self.legal.clear();
                    self.legal.extend(0..m.num_actions());
                } else {
                    m.legal_actions(&s, &mut self.legal);
                }
                node.edges = (self.legal.iter())
                    .map(|&action| Edge {
                        action,
                        visits: 0,
                        value: 0.0,
                    })
                    .collect();
                node.visits += 1;
                fresh = true;
            }
        }
        if fresh {
            return self.rollout(s, depth, rng);
        }
        let a = self.select(trees, at, rng);
        let step = m.step(&s, a, rng);
        self.learn(a, &step.obs, &step.next);
        let r = self.rewards(&s, a, step.reward);
        let mut next = [0u32; MAX_OBJECTS];
        for (i, (t, g)) in trees.iter_mut().zip(self.groups).enumerate() {
            let o = m.factor_reading(a, g, &step.obs).expect("checked");
            next[i] = t.child(at[i], a, o);
        }
        let future = self.simulate(trees, &next, step.next, depth + 1, rng);
        let mut out = [0.0; MAX_OBJECTS];
        for i in 0..f {
            out[i] = r[i] + m.discount() * future[i];
            let node = &mut trees[i].nodes[at[i] as usize];
            node.visits += 1;
            let e = node.edge(a);
            e.visits += 1;
            e.value += (out[i] - e.value) / e.visits as f64;
        }
        out
    }

    /// The summed UCB1 of the factors: an action some factor has not tried first (chosen at
    /// random), else the largest `sum_i w_i [Q_i + c sqrt(ln N_i / n_i)]`, ties at random
    /// (reservoir sampling, as POMCP's `select`).
    fn select<R: Rng + ?Sized>(
        &mut self,
        trees: &mut [Tree<M::Obs>],
        at: &[u32; MAX_OBJECTS],
        rng: &mut R,
    ) -> ActionId {
        let c = self.params.ucb;
        let w = self.fv.weights();
        let (actions, stats) = (&mut self.actions, &mut self.stats);
        actions.clear();
        actions.extend(
            trees[0].nodes[at[0] as usize]
                .edges
                .iter()
                .map(|e| e.action),
        );
        stats.clear();
        for &a in actions.iter() {
            let mut untried = false;
            let mut v = 0.0;
            for (i, t) in trees.iter_mut().enumerate() {
                let node = &mut t.nodes[at[i] as usize];
                let ln_n = (node.visits.max(1) as f64).ln();
                let e = node.edge(a);
                if e.visits == 0 {
                    untried = true;
                } else {
                    v += w[i] * (e.value + c * (ln_n / e.visits as f64).sqrt());
                }
            }
            stats.push((untried, v));
        }
        let mut pick = 0;
        let mut seen = 0u32;
        for (k, st) in stats.iter().enumerate() {
            if st.0 {
                seen += 1;
                if rng.random_range(0..seen) == 0 {
                    pick = k;
                }
            }
        }
        if seen > 0 {
            return actions[pick];
        }
        let mut best = f64::NEG_INFINITY;
        for (k, st) in stats.iter().enumerate() {
            if st.1 > best {
                best = st.1;
                pick = k;
                seen = 1;
            } else if st.1 == best {
                seen += 1;
                if rng.random_range(0..seen) == 0 {
                    pick = k;
                }
            }
        }
        actions[pick]
    }

    /// The rollout policy to the depth limit, its rewards split as the backup asks.
    fn rollout<R: Rng + ?Sized>(&mut self, mut s: M::State, depth: usize, rng: &mut R) -> Returns {
        let m = self.m;
        let (mut total, mut disc, gamma) = ([0.0; MAX_OBJECTS], 1.0, m.discount());
        for _ in depth..self.limit {
            if m.is_terminal(&s) {
                break;
            }
            let Some(a) = rollout_action(
                m,
                self.params.rollout,
                &self.knowledge,
                &s,
                (&mut self.legal, &mut self.preferred),
                rng,
            ) else {
                break;
            };
            let split = match self.fv.backup {
                FvBackup::Factor => Some(self.rewards(&s, a, 0.0)),
                FvBackup::Global => None,
            };
            let (obs, reward) = m.step_in_place(&mut s, a, rng);
            self.learn(a, &obs, &s);
            let r = split.unwrap_or([reward; MAX_OBJECTS]);
            for (t, x) in total.iter_mut().zip(r) {
                *t += disc * x;
            }
            disc *= gamma;
        }
        total
    }
}
