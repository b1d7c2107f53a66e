//! # What a planner may be told beyond the model
//!
//! A model ([`Generative`], [`ObjectDomain`]) says what the world does. A planner may also be
//! given hints that are not part of any POMDP: a history summary and the actions it prefers
//! (Silver and Veness's "smart" knowledge), a rollout policy that peeks at the simulated state,
//! and a small change of a state for reinvigorating a thin particle belief. They live here,
//! apart from the model, so that a domain without hints implements one line, and the analysis
//! (which never reads them) does not see them.
//!
//! - [`SearchHints`]: the hints for a [`Generative`] model, which the planners read.
//! - [`ObjectHints`]: the same hints stated once for an [`ObjectDomain`]; the joint model
//!   ([`super::object::JointModel`]) turns them into [`SearchHints`].
//!
//! The summary is the domain's own type ([`SearchHints::Summary`]), `()` for a domain that
//! keeps none. It is a function of the action-observation history only, never of the hidden
//! state; only the Known baseline is given more ([`SearchHints::given_summary`]).
//!
//! ```
//! use rademacher::model::{Generative, SearchHints};
//! use rademacher::domains::tiger::{Tiger, LISTEN};
//!
//! let t = Tiger::default();
//! let k = t.initial_summary(); // Tiger keeps no summary: `()`
//! let mut preferred = Vec::new();
//! t.preferred_actions(&k, &0, &[0, 1, 2], &mut preferred);
//! assert_eq!(preferred, vec![LISTEN]); // listening is Tiger's preferred action
//! ```

use super::object::{ObjectDomain, Value};
use super::{ActionId, Generative};
use rand::Rng;
use std::fmt::Debug;

/// A planner's hints for a generative model (module docs). Every method has a default that
/// gives no hint, so `impl SearchHints for M { type Summary = (); }` is a complete impl.
pub trait SearchHints: Generative {
    /// The history summary that [`SearchHints::preferred_actions`] reads; `()` for none.
    type Summary: Clone + Debug + Default + Send + Sync;

    /// The summary at the start of an episode. Default: `Summary::default()`.
    fn initial_summary(&self) -> Self::Summary {
        Self::Summary::default()
    }

    /// Update the summary by a step `(a, o)` that led to `next`; only `next`'s known part (what
    /// the agent knows, such as the robot's cell) may be read. Default: nothing.
    fn update_summary(
        &self,
        _k: &mut Self::Summary,
        _a: ActionId,
        _o: &Self::Obs,
        _next: &Self::State,
    ) {
    }

    /// Write into the summary what the Known baseline is given in advance, the true start `s`
    /// (MOS: every object's cell). Only that baseline calls it. Default: nothing.
    fn given_summary(&self, _s: &Self::State, _k: &mut Self::Summary) {}

    /// The preferred actions (smart knowledge) among `legal`, into `out` (cleared), from the
    /// summary `k` and `s`'s known part only; empty when the domain prefers none. Default: none.
    fn preferred_actions(
        &self,
        _k: &Self::Summary,
        _s: &Self::State,
        _legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        out.clear();
    }

    /// A rollout action that reads the simulated state `s`, hidden part included, among
    /// `legal` (`Rollout::HiddenState`). It is not a policy an agent could follow, and no
    /// comparison with the reference uses it. Default: none.
    fn hidden_state_action<R: Rng + ?Sized>(
        &self,
        _s: &Self::State,
        _legal: &[ActionId],
        _rng: &mut R,
    ) -> Option<ActionId> {
        None
    }

    /// A small random change of `s` that keeps what the agent knows (for example, flip one
    /// rock's quality), used by POMCP to reinvigorate a thin particle belief after the real
    /// step `last = (a, o)`; `None` when there is none, or when the change is rejected as
    /// inconsistent with `o`. Default: none.
    fn perturb<R: Rng + ?Sized>(
        &self,
        _s: &Self::State,
        _last: (ActionId, &Self::Obs),
        _rng: &mut R,
    ) -> Option<Self::State> {
        None
    }

    /// Whether [`SearchHints::perturb`] has perturbations at all, so that a `None` from it is
    /// a rejection worth retrying rather than the end of them. Default: no.
    fn can_perturb(&self) -> bool {
        false
    }

    /// The expected one-step reward of `a` under the history summary `k` when the summary is
    /// the exact belief, `sum_s b(s) R(s, a)` (a table model's), so that a search reads it in
    /// place of the sampled state's reward (`SearchParams::exact_belief`, ours). Default:
    /// none, and the search reads the sampled reward.
    fn summary_reward(&self, _k: &Self::Summary, _a: ActionId) -> Option<f64> {
        None
    }

    /// A state drawn from the history summary `k` when the summary is the exact belief, for a
    /// search to start its simulations from (`SearchParams::exact_belief`, ours). Default:
    /// none, and the search draws from its particles.
    fn summary_state<R: Rng + ?Sized>(
        &self,
        _k: &Self::Summary,
        _rng: &mut R,
    ) -> Option<Self::State> {
        None
    }

    /// The range `(min, max)` of a one-step reward, when the model states it: DESPOT's
    /// uninformed upper bound `R_max (1 - gamma^(D - d)) / (1 - gamma)` reads it. Default:
    /// unknown (DESPOT then needs [`SearchHints::despot_upper_bound`]).
    fn reward_range(&self) -> Option<(f64, f64)> {
        None
    }

    /// The least one-step reward of action `a` from any state, when the model states it:
    /// DESPOT's trivial lower bound (the reference's `TrivialParticleLowerBound`) plays the
    /// action whose floor is highest and bounds its value by that floor. Default: unknown
    /// (the bound then takes the least reward of [`SearchHints::reward_range`]).
    fn reward_floor(&self, _a: ActionId) -> Option<f64> {
        None
    }

    /// DESPOT's lower bound at `s`: a fixed policy's first action and the discounted return
    /// it gets from `s` (not discounted to the root), when the domain has it in closed form
    /// (Rock Sample: go east to the exit, the reference's default). It must be the value of a
    /// policy an agent could follow. Default: none, and DESPOT runs the rollout policy.
    fn despot_lower_bound(&self, _s: &Self::State) -> Option<(ActionId, f64)> {
        None
    }

    /// DESPOT's upper bound at `s`: at least the optimal discounted return from `s` of any
    /// policy, even one that sees the hidden state (Rock Sample: the MDP's value, the
    /// reference's default). Default: none, and DESPOT uses the uninformed bound.
    fn despot_upper_bound(&self, _s: &Self::State) -> Option<f64> {
        None
    }

    /// FV-POMCP: the part of the reading `o` after `a` that concerns the objects of `group`,
    /// on which that factor's tree branches (`o_i`); `None` when the reading does not split by
    /// objects. Default: none, and FV-POMCP refuses the model.
    fn factor_reading(&self, _a: ActionId, _group: &[usize], _o: &Self::Obs) -> Option<Self::Obs> {
        None
    }

    /// FV-POMCP: the reward of `(s, a)` that the factor of `group`, one of `factors`, gets
    /// under M_C's split (its share `1/factors` of the shared reward, plus its group's own);
    /// `None` when the model has no objects. Default: none.
    fn factor_reward(
        &self,
        _s: &Self::State,
        _a: ActionId,
        _group: &[usize],
        _factors: usize,
    ) -> Option<f64> {
        None
    }
}

/// [`SearchHints`] stated once for an object-factored domain, in the domain's terms: the known
/// part, and every object's value by index. They reach the planners through the joint model
/// only (a factor of some objects has no use for them). Every method has a no-hint default.
pub trait ObjectHints: ObjectDomain {
    /// The history summary ([`SearchHints::Summary`]); `()` for none.
    type Summary: Clone + Debug + Default + Send + Sync;

    /// The summary at the start ([`SearchHints::initial_summary`]).
    fn initial_summary(&self) -> Self::Summary {
        Self::Summary::default()
    }
    /// Update the summary by `(a, o)`, reading the next known part only.
    fn update_summary(
        &self,
        _k: &mut Self::Summary,
        _a: ActionId,
        _o: &Self::Obs,
        _next: &Self::Known,
    ) {
    }
    /// Write into the summary what a Known baseline is given: every object's value
    /// ([`SearchHints::given_summary`]). Default: nothing.
    fn given_summary(&self, _values: &[Value], _k: &mut Self::Summary) {}
    /// The preferred actions among `legal`, from the summary and the known part only, into
    /// `out` (cleared; empty: none).
    fn preferred_actions(
        &self,
        _k: &Self::Summary,
        _known: &Self::Known,
        _legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        out.clear();
    }
    /// A rollout action that reads the simulated state, hidden objects included
    /// ([`SearchHints::hidden_state_action`]); `values` holds every object, by index.
    fn hidden_state_action<R: Rng + ?Sized>(
        &self,
        _k: &Self::Known,
        _values: &[Value],
        _legal: &[ActionId],
        _rng: &mut R,
    ) -> Option<ActionId> {
        None
    }
    /// A small random change of the objects' values (POMCP's reinvigoration); `false` when
    /// the domain has none. The joint model keeps it only as often as the changed state would
    /// give the real last reading.
    fn perturb<R: Rng + ?Sized>(&self, _values: &mut [Value], _rng: &mut R) -> bool {
        false
    }
    /// Whether [`ObjectHints::perturb`] has perturbations. Default: no.
    fn can_perturb(&self) -> bool {
        false
    }
    /// DESPOT's closed-form lower bound ([`SearchHints::despot_lower_bound`]) at the state of
    /// known part `known` and object values `values`. Default: none.
    fn despot_lower_bound(
        &self,
        _known: &Self::Known,
        _values: &[Value],
    ) -> Option<(ActionId, f64)> {
        None
    }
    /// DESPOT's upper bound ([`SearchHints::despot_upper_bound`]). Default: none.
    fn despot_upper_bound(&self, _known: &Self::Known, _values: &[Value]) -> Option<f64> {
        None
    }
    /// The least one-step reward of action `a` ([`SearchHints::reward_floor`]). Default: none.
    fn reward_floor(&self, _a: ActionId) -> Option<f64> {
        None
    }
    /// The expected reward of `a` under the summary ([`SearchHints::summary_reward`]).
    /// Default: none.
    fn summary_reward(&self, _k: &Self::Summary, _a: ActionId) -> Option<f64> {
        None
    }
    /// Every object's value drawn from the summary, with the known part they go with
    /// ([`SearchHints::summary_state`]). Default: none.
    fn summary_values<R: Rng + ?Sized>(
        &self,
        _k: &Self::Summary,
        _rng: &mut R,
    ) -> Option<(Self::Known, Vec<Value>)> {
        None
    }
    /// The part of the joint reading `o` after `a` that concerns `group`'s objects
    /// ([`SearchHints::factor_reading`]): what [`ObjectDomain::place`] would have written for
    /// the group, so that merging the parts of a partition's groups gives `o` back. Default:
    /// none (the reading does not split).
    fn group_reading(&self, _a: ActionId, _group: &[usize], _o: &Self::Obs) -> Option<Self::Obs> {
        None
    }
}
