//! # The shared tree search
//!
//! A tree of history nodes in an arena. Each node holds a visit count, its action edges and
//! (for POMCP) the states simulations passed through; each edge holds a visit count, a mean
//! return and its children by observation.

use super::{Budget, Knowledge, Rollout, SearchParams};
use crate::model::{ActionId, SearchHints};
use crate::params::Checked;
use rand::{Rng, RngExt};
use rustc_hash::FxHashMap as HashMap;

/// An action edge.
#[derive(Debug, Clone)]
pub struct Edge<O> {
    /// The action.
    pub action: ActionId,
    /// Visits.
    pub visits: u64,
    /// Mean discounted return.
    pub value: f64,
    children: HashMap<O, usize>,
}

/// A history node.
#[derive(Debug, Clone)]
pub struct Node<S, O> {
    /// Visits.
    pub visits: u64,
    /// Action edges (empty until expanded).
    pub edges: Vec<Edge<O>>,
    /// States that simulations passed through (POMCP).
    pub particles: Vec<S>,
}

impl<S, O> Node<S, O> {
    fn new() -> Self {
        Self {
            visits: 0,
            edges: Vec::new(),
            particles: Vec::new(),
        }
    }
}

/// A search tree; node 0 is the root.
#[derive(Debug, Clone)]
pub struct Tree<S, O> {
    nodes: Vec<Node<S, O>>,
}

impl<S: Clone, O: Copy + Eq + std::hash::Hash> Default for Tree<S, O> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S: Clone, O: Copy + Eq + std::hash::Hash> Tree<S, O> {
    /// A tree holding only an empty root.
    pub fn new() -> Self {
        Self {
            nodes: vec![Node::new()],
        }
    }

    /// The root.
    pub fn root(&self) -> &Node<S, O> {
        &self.nodes[0]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: there is a root.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The root's child for `(a, o)`, if simulated.
    pub fn child(&self, a: ActionId, o: &O) -> Option<&Node<S, O>> {
        let e = self.nodes[0].edges.iter().find(|e| e.action == a)?;
        e.children.get(o).map(|&i| &self.nodes[i])
    }

    /// The visit counts of the root's children under action `a`, one per distinct observation
    /// simulated (empty if `a` was never tried), most visited first.
    pub fn child_visits(&self, a: ActionId) -> Vec<u64> {
        let Some(e) = self.nodes[0].edges.iter().find(|e| e.action == a) else {
            return Vec::new();
        };
        let mut v: Vec<u64> = e.children.values().map(|&i| self.nodes[i].visits).collect();
        v.sort_unstable_by(|a, b| b.cmp(a));
        v
    }

    /// Keep only the subtree below `(a, o)`, as a new tree (or an empty one if it was never
    /// simulated). Copying the reachable nodes keeps memory proportional to what is reused.
    pub fn reroot(&mut self, a: ActionId, o: &O) {
        let start = self.nodes[0]
            .edges
            .iter()
            .find(|e| e.action == a)
            .and_then(|e| e.children.get(o).copied());
        let Some(start) = start else {
            *self = Self::new();
            return;
        };
        let mut old = std::mem::take(&mut self.nodes);
        let mut map: HashMap<usize, usize> = HashMap::default();
        let mut order = vec![start];
        map.insert(start, 0);
        let mut i = 0;
        while i < order.len() {
            let id = order[i];
            for e in &old[id].edges {
                for &c in e.children.values() {
                    map.entry(c).or_insert_with(|| {
                        order.push(c);
                        order.len() - 1
                    });
                }
            }
            i += 1;
        }
        let mut nodes = Vec::with_capacity(order.len());
        for &id in &order {
            let mut n = std::mem::replace(&mut old[id], Node::new());
            for e in &mut n.edges {
                for c in e.children.values_mut() {
                    *c = map[c];
                }
            }
            nodes.push(n);
        }
        self.nodes = nodes;
    }
}

/// The outcome of one search.
#[derive(Debug, Clone)]
pub struct SearchResult {
    /// The action with the best mean return.
    pub action: ActionId,
    /// Simulations run.
    pub sims: u64,
    /// `(action, visits, mean return)` of every root edge (DESPOT: `(action, 0, lower
    /// bound)`).
    pub root: Vec<(ActionId, u64, f64)>,
    /// What a DESPOT search did (`None` for POMCP).
    pub despot: Option<super::DespotStep>,
}

/// Run simulations from the root, each starting from `sample_root()` with the root's history
/// summary `knowledge` ([`SearchHints::initial_summary`], updated by the real steps), until
/// the budget is spent; then pick the root action with the best mean return.
pub fn search<M, R, F>(
    m: &M,
    tree: &mut Tree<M::State, M::Obs>,
    params: &Checked<SearchParams>,
    keep_particles: bool,
    mut sample_root: F,
    knowledge: &M::Summary,
    rng: &mut R,
) -> SearchResult
where
    M: SearchHints,
    R: Rng + ?Sized,
    F: FnMut(&mut R) -> M::State,
{
    let mut sim = Sim {
        m,
        params,
        keep_particles,
        limit: params.depth_limit(m.discount()),
        smart: params.uses_knowledge(),
        legal: Vec::new(),
        preferred: Vec::new(),
        knowledge: knowledge.clone(),
    };
    let budget = SimBudget::new(params, crate::limits::tree_bytes_per_sim(m.num_actions()));
    let sims = budget.run(|| {
        let s = sample_root(rng);
        if sim.smart {
            sim.knowledge.clone_from(knowledge);
        }
        sim.simulate(tree, 0, s, 0, rng);
    });
    let root = &tree.nodes[0];
    let best = root
        .edges
        .iter()
        .filter(|e| e.visits > 0)
        .max_by(|a, b| a.value.total_cmp(&b.value))
        .or_else(|| root.edges.first());
    SearchResult {
        action: best.map_or(0, |e| e.action),
        sims,
        root: root
            .edges
            .iter()
            .map(|e| (e.action, e.visits, e.value))
            .collect(),
        despot: None,
    }
}

/// When a simulation search stops: after `n` simulations, or under a time budget when the
/// clock (the search's [`super::clock::Clock`], from now) passes it (read every 16
/// simulations; a read costs about as much as a step) or the
/// tree reaches the node ceiling that keeps every worker's trees within half the memory limit
/// (`crate::limits`).
pub(crate) struct SimBudget {
    budget: Budget,
    ceiling: u64,
    started: super::clock::Stopwatch,
}

impl SimBudget {
    /// The budget of `params`, for trees of `bytes_per_sim` bytes a simulation, from now.
    pub(crate) fn new(params: &SearchParams, bytes_per_sim: f64) -> Self {
        let ceiling = match params.budget {
            Budget::Sims(_) => u64::MAX,
            Budget::Time(_) => {
                crate::limits::Limits::current().max_tree_sims(bytes_per_sim)
                    / rayon::current_num_threads().max(1) as u64
            }
        };
        Self {
            budget: params.budget,
            ceiling,
            started: super::clock::Stopwatch::start(params.clock),
        }
    }

    /// Run `one` simulation at a time until the budget is spent; the number run.
    pub(crate) fn run(&self, mut one: impl FnMut()) -> u64 {
        let mut sims = 0;
        while !self.spent(sims) {
            one();
            sims += 1;
        }
        sims
    }

    /// Whether a search that has run `sims` simulations stops.
    pub(crate) fn spent(&self, sims: u64) -> bool {
        match self.budget {
            Budget::Sims(n) => sims >= n,
            Budget::Time(d) => {
                sims >= self.ceiling || (sims > 0 && sims % 16 == 0 && self.started.elapsed() >= d)
            }
        }
    }
}

/// One search's model, parameters and scratch buffers.
struct Sim<'a, M: SearchHints> {
    m: &'a M,
    params: &'a Checked<SearchParams>,
    keep_particles: bool,
    limit: usize,
    /// Whether the history summary is kept (smart tree or rollout knowledge).
    smart: bool,
    legal: Vec<ActionId>,
    preferred: Vec<ActionId>,
    /// The simulation's history summary.
    knowledge: M::Summary,
}

impl<M: SearchHints> Sim<'_, M> {
    /// The actions a knowledge level offers in `s`, into `self.legal`.
    fn offered(&mut self, s: &M::State, pure: bool) {
        if pure {
            self.legal.clear();
            self.legal.extend(0..self.m.num_actions());
        } else {
            self.m.legal_actions(s, &mut self.legal);
        }
    }

    /// The reward a step of `a` is credited: the summary's expected reward under
    /// `exact_belief` where the model has one (read before the step is learnt), else the
    /// sampled `reward`.
    fn credited(&self, a: ActionId, reward: f64) -> f64 {
        if self.params.exact_belief {
            self.m.summary_reward(&self.knowledge, a).unwrap_or(reward)
        } else {
            reward
        }
    }

    /// One step's effect on the history summary.
    fn learn(&mut self, a: ActionId, o: &M::Obs, next: &M::State) {
        if self.smart {
            self.m.update_summary(&mut self.knowledge, a, o, next);
        }
    }

    fn simulate<R: Rng + ?Sized>(
        &mut self,
        tree: &mut Tree<M::State, M::Obs>,
        node: usize,
        s: M::State,
        depth: usize,
        rng: &mut R,
    ) -> f64 {
        let (m, params) = (self.m, self.params);
        if depth >= self.limit || m.is_terminal(&s) {
            return 0.0;
        }
        if self.keep_particles && node != 0 {
            tree.nodes[node].particles.push(s.clone());
        }
        if tree.nodes[node].edges.is_empty() {
            // Expand: one new node per simulation, valued by a rollout.
            self.offered(&s, params.tree == Knowledge::Pure);
            if params.tree == Knowledge::Smart {
                m.preferred_actions(&self.knowledge, &s, &self.legal, &mut self.preferred);
            } else {
                self.preferred.clear();
            }
            let prior = |a: &ActionId| self.preferred.contains(a);
            tree.nodes[node].edges = self
                .legal
                .iter()
                .map(|&action| {
                    let smart = prior(&action);
                    Edge {
                        action,
                        visits: if smart { params.smart_visits } else { 0 },
                        value: if smart { params.smart_value } else { 0.0 },
                        children: HashMap::default(),
                    }
                })
                .collect();
            tree.nodes[node].visits += 1;
            return self.rollout(s, depth, rng);
        }
        let e = select(&tree.nodes[node], params.ucb, rng);
        let a = tree.nodes[node].edges[e].action;
        let step = m.step(&s, a, rng);
        let reward = self.credited(a, step.reward);
        self.learn(a, &step.obs, &step.next);
        let child = match tree.nodes[node].edges[e].children.get(&step.obs) {
            Some(&c) => c,
            None => {
                tree.nodes.push(Node::new());
                let c = tree.nodes.len() - 1;
                tree.nodes[node].edges[e].children.insert(step.obs, c);
                c
            }
        };
        let r = reward + m.discount() * self.simulate(tree, child, step.next, depth + 1, rng);
        let n = &mut tree.nodes[node];
        n.visits += 1;
        let edge = &mut n.edges[e];
        edge.visits += 1;
        edge.value += (r - edge.value) / edge.visits as f64;
        r
    }

    /// The rollout policy's actions to the depth limit.
    fn rollout<R: Rng + ?Sized>(&mut self, mut s: M::State, depth: usize, rng: &mut R) -> f64 {
        let (m, params) = (self.m, self.params);
        let (mut total, mut disc, gamma) = (0.0, 1.0, m.discount());
        for _ in depth..self.limit {
            if m.is_terminal(&s) {
                break;
            }
            let Some(a) = rollout_action(
                m,
                params.rollout,
                &self.knowledge,
                &s,
                (&mut self.legal, &mut self.preferred),
                rng,
            ) else {
                break;
            };
            let (obs, reward) = m.step_in_place(&mut s, a, rng);
            let reward = self.credited(a, reward);
            self.learn(a, &obs, &s);
            total += disc * reward;
            disc *= gamma;
        }
        total
    }
}

/// The rollout policy's action in `s` at knowledge level `rollout`, given the history summary
/// `knowledge`: a preferred action at random (smart), the hidden-state policy's, or a legal
/// (pure: any) action at random; `None` when no action is offered. `buffers` are scratch
/// space for the legal and preferred actions.
pub fn rollout_action<M: SearchHints, R: Rng + ?Sized>(
    m: &M,
    rollout: Rollout,
    knowledge: &M::Summary,
    s: &M::State,
    (legal, preferred): (&mut Vec<ActionId>, &mut Vec<ActionId>),
    rng: &mut R,
) -> Option<ActionId> {
    match rollout {
        Rollout::Pure => {
            legal.clear();
            legal.extend(0..m.num_actions());
        }
        // One draw among the legal actions, without listing them where the domain can.
        Rollout::Legal => return m.random_legal_action(s, legal, rng),
        _ => m.legal_actions(s, legal),
    }
    if legal.is_empty() {
        return None;
    }
    let chosen = match rollout {
        Rollout::HiddenState => m.hidden_state_action(s, legal, rng),
        Rollout::Smart => {
            m.preferred_actions(knowledge, s, legal, preferred);
            (!preferred.is_empty()).then(|| preferred[rng.random_range(0..preferred.len())])
        }
        Rollout::Pure | Rollout::Legal => None,
    };
    Some(chosen.unwrap_or_else(|| legal[rng.random_range(0..legal.len())]))
}

/// UCB1: an untried action first (chosen at random), else the largest
/// `value + c sqrt(ln N / n_a)`, ties broken at random. Reservoir sampling picks uniformly among
/// the candidates in one pass, without allocating.
fn select<S, O, R: Rng + ?Sized>(node: &Node<S, O>, c: f64, rng: &mut R) -> usize {
    let mut pick = 0;
    let mut seen = 0u32;
    for (i, e) in node.edges.iter().enumerate() {
        if e.visits == 0 {
            seen += 1;
            if rng.random_range(0..seen) == 0 {
                pick = i;
            }
        }
    }
    if seen > 0 {
        return pick;
    }
    let ln_n = (node.visits.max(1) as f64).ln();
    let mut best_v = f64::NEG_INFINITY;
    for (i, e) in node.edges.iter().enumerate() {
        let v = e.value + c * (ln_n / e.visits as f64).sqrt();
        if v > best_v {
            best_v = v;
            pick = i;
            seen = 1;
        } else if v == best_v {
            seen += 1;
            if rng.random_range(0..seen) == 0 {
                pick = i;
            }
        }
    }
    pick
}
