//! # An agent: one planner's belief and search tree, stepped by real actions and observations
//!
//! [`Agent`] holds what a planner carries between real steps: POMCP's particles or OO-POMCP's
//! factored belief, and the reused search tree. Episodes ([`super::episode`]) and the
//! planner-error check ([`crate::bound::planner_error`]) drive it the same way: `plan`, then
//! `observe` the real `(a, o)`.

use super::belief::{Factored, Particles, TrackInfo};
use super::search::{search, SearchResult, Tree};
use super::{PlannerKind, SearchParams};
use crate::model::{ActionId, ObjectFactored};
use rand::Rng;

/// The planner's belief.
#[derive(Debug, Clone)]
pub enum AgentBelief<S> {
    /// POMCP's particles.
    Particles(Particles<S>),
    /// OO-POMCP's product of per-object distributions.
    Factored(Factored<S>),
}

/// One planner between real steps.
#[derive(Debug, Clone)]
pub struct Agent<S, O> {
    /// The belief it searches from.
    pub belief: AgentBelief<S>,
    /// The search tree, rerooted after every real step.
    pub tree: Tree<S, O>,
}

impl<S: Clone, O: Copy + Eq + std::hash::Hash> Agent<S, O> {
    /// A planner at the model's prior: `params.particles` particles for POMCP, the exact
    /// per-object priors for OO-POMCP.
    pub fn new<M, R>(m: &M, kind: PlannerKind, params: &SearchParams, rng: &mut R) -> Self
    where
        M: ObjectFactored<State = S, Obs = O>,
        R: Rng + ?Sized,
    {
        let belief = match kind {
            PlannerKind::Pomcp => {
                AgentBelief::Particles(Particles::initial(m, params.particles, rng))
            }
            PlannerKind::OoPomcp => AgentBelief::Factored(Factored::initial(m, rng)),
        };
        Self {
            belief,
            tree: Tree::new(),
        }
    }

    /// Search from the current belief with the tree kept from earlier steps.
    pub fn plan<M, R>(&mut self, m: &M, params: &SearchParams, rng: &mut R) -> SearchResult
    where
        M: ObjectFactored<State = S, Obs = O>,
        R: Rng + ?Sized,
    {
        match &self.belief {
            AgentBelief::Particles(p) => {
                search(m, &mut self.tree, params, true, |r| p.sample(r), rng)
            }
            AgentBelief::Factored(f) => {
                search(m, &mut self.tree, params, false, |r| f.sample(m, r), rng)
            }
        }
    }

    /// Take in the real action and observation: update the belief (POMCP from the tree child's
    /// particles), then keep the subtree below `(a, o)`.
    pub fn observe<M, R>(
        &mut self,
        m: &M,
        a: ActionId,
        o: &O,
        params: &SearchParams,
        rng: &mut R,
    ) -> TrackInfo
    where
        M: ObjectFactored<State = S, Obs = O>,
        R: Rng + ?Sized,
    {
        let info = match &mut self.belief {
            AgentBelief::Particles(p) => {
                let child = self.tree.child(a, o).map(|n| n.particles.as_slice());
                p.track(m, a, o, child, params, rng)
            }
            AgentBelief::Factored(f) => f.track(m, a, o),
        };
        self.tree.reroot(a, o);
        info
    }
}
