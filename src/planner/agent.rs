//! # An agent: one planner's belief and search tree, stepped by real actions and observations
//!
//! [`Agent`] holds what a planner carries between real steps: its [`Belief`] (POMCP's particles
//! or OO-POMCP's factored belief) and the reused search tree. Episodes ([`super::episode`]) and
//! the planner-error check ([`crate::experiment::planner_error`]) drive it the same way: `plan`,
//! then `observe` the real `(a, o)`. It needs only a [`crate::model::Generative`] model and a belief.

use super::belief::{Belief, TrackInfo};
use super::search::{search, SearchResult, Tree};
use super::SearchParams;
use crate::model::{ActionId, SearchHints};
use crate::params::Checked;
use rand::Rng;

/// One planner between real steps.
#[derive(Debug, Clone)]
pub struct Agent<B, S, O, K> {
    /// The belief it searches from.
    pub belief: B,
    /// The search tree, rerooted after every real step.
    pub tree: Tree<S, O>,
    /// The real history's summary, for smart knowledge ([`SearchHints::Summary`]).
    pub knowledge: K,
    /// Seconds spent in belief updates so far (a measurement; the tree's rerooting excluded).
    pub update_seconds: f64,
}

impl<B, S: Clone, O: Copy + Eq + std::hash::Hash, K> Agent<B, S, O, K> {
    /// A planner at `belief`, with an empty tree and the model's initial history summary.
    pub fn new<M>(m: &M, belief: B) -> Self
    where
        M: SearchHints<State = S, Obs = O, Summary = K>,
    {
        Self {
            belief,
            tree: Tree::new(),
            knowledge: m.initial_summary(),
            update_seconds: 0.0,
        }
    }

    /// Search from the current belief with the tree kept from earlier steps.
    pub fn plan<M, R>(&mut self, m: &M, params: &Checked<SearchParams>, rng: &mut R) -> SearchResult
    where
        M: SearchHints<State = S, Obs = O, Summary = K>,
        B: Belief<M>,
        R: Rng + ?Sized,
    {
        let belief = &self.belief;
        if let Some(dp) = &params.despot {
            return super::despot::search(m, belief, params, dp, &self.knowledge, rng);
        }
        if let Some(fv) = &params.fv {
            let root = |r: &mut R| belief.sample(m, r);
            return super::fv::search(m, params, fv, root, &self.knowledge, rng);
        }
        let keep = belief.keeps_particles();
        let knowledge = &self.knowledge;
        // Ours, where the model tracks the exact belief: the simulations start from it.
        let exact = params.exact_belief;
        search(
            m,
            &mut self.tree,
            params,
            keep,
            |r| {
                exact
                    .then(|| m.summary_state(knowledge, r))
                    .flatten()
                    .unwrap_or_else(|| belief.sample(m, r))
            },
            knowledge,
            rng,
        )
    }

    /// Take in the real action and observation: update the belief (POMCP from the tree child's
    /// particles), then keep the subtree below `(a, o)`.
    pub fn observe<M, R>(
        &mut self,
        m: &M,
        a: ActionId,
        o: &O,
        params: &Checked<SearchParams>,
        rng: &mut R,
    ) -> TrackInfo
    where
        M: SearchHints<State = S, Obs = O, Summary = K>,
        B: Belief<M>,
        R: Rng + ?Sized,
    {
        let child = self.tree.child(a, o).map(|n| n.particles.as_slice());
        let t0 = std::time::Instant::now();
        let info = self.belief.update(m, a, o, child, params, rng);
        self.update_seconds += t0.elapsed().as_secs_f64();
        if params.uses_knowledge() {
            if let Some(next) = self.belief.known() {
                m.update_summary(&mut self.knowledge, a, o, next);
            }
        }
        if params.reuse {
            self.tree.reroot(a, o);
        } else {
            self.tree = Tree::new();
        }
        info
    }
}
