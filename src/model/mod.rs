//! # POMDP model traits
//!
//! Three small roles, after POMDPs.jl:
//! - [`Pomdp`]: the spaces, as associated types, and the discount.
//! - [`Generative`]: sample a start state and a step `(s', o, r)`; all a Monte Carlo planner needs.
//! - [`Explicit`]: expected rewards, enumerable next states and observation lists; what the exact
//!   computations (policy-tree evaluation, the exact supremum, validation) need.
//!
//! Actions are indices `0..num_actions()`, since every algorithm here iterates over them; states
//! and observations are the domain's own types. A factored model ([`Factored`]) is a list of
//! factor models that share the estimators through these same traits.
//!
//! [`check`] verifies any model that implements both roles.
//!
//! ## References
//! - Egorov et al. (2017), *POMDPs.jl: A Framework for Sequential Decision Making under Uncertainty*.
//! - Kaelbling, Littman, Cassandra (1998), *Planning and acting in partially observable stochastic domains*.

pub mod at_belief;
pub mod check;
mod forward;
pub mod hints;
pub mod mdp;
pub mod object;
pub mod partition;

pub use hints::{ObjectHints, SearchHints};

use rand::{Rng, RngExt};
use std::fmt::Debug;
use std::hash::Hash;

/// Index of an action in `0..num_actions()`.
pub type ActionId = usize;

/// One generative step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step<S, O> {
    /// The next state `s'`.
    pub next: S,
    /// The observation `o ~ O(. | s', a)`.
    pub obs: O,
    /// The realised reward (including any noise).
    pub reward: f64,
}

/// The spaces of a POMDP.
/// ```
/// use rademacher::domains::tiger::Tiger;
/// use rademacher::model::Pomdp;
///
/// let t = Tiger::default();
/// assert_eq!(t.num_actions(), 3); // listen, open left, open right
/// assert_eq!(t.action_name(0), "Listen");
/// assert_eq!(t.discount(), 0.95);
/// ```
pub trait Pomdp: Sync {
    /// A state. `Ord` and `Hash` let exact computations merge equal states.
    type State: Clone + Eq + Hash + Ord + Debug + Send + Sync;
    /// An observation. `Hash` names policy-tree nodes; `Ord` groups them.
    type Obs: Copy + Eq + Hash + Ord + Debug + Send + Sync;

    /// Number of actions; actions are `0..num_actions()`.
    fn num_actions(&self) -> usize;

    /// Discount factor in `[0, 1)`.
    fn discount(&self) -> f64;

    /// A short readable name for an action, for tables and figures.
    fn action_name(&self, a: ActionId) -> String {
        format!("a{a}")
    }
}

/// A generative model: what a Monte Carlo planner needs.
/// ```
/// use rademacher::domains::tiger::{Tiger, LISTEN};
/// use rademacher::model::Generative;
/// use rademacher::rng::{stream, Purpose};
///
/// let t = Tiger::default();
/// let mut rng = stream(1, Purpose::Planner, &[0]);
/// let s = t.initial_state(&mut rng);
/// let step = t.step(&s, LISTEN, &mut rng);
/// assert_eq!(step.next, s); // listening leaves the tiger where it is
/// assert_eq!(step.reward, -1.0);
/// ```
pub trait Generative: Pomdp {
    /// Sample a state from the model's initial belief.
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State;

    /// Sample the true state an episode starts in. Default: [`Generative::initial_state`] (the
    /// world is drawn from the agent's prior). A domain whose world is laid out by a process
    /// the agent's prior does not hold (MOS's clustered objects) overrides it.
    fn true_initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        self.initial_state(rng)
    }

    /// Sample `(s', o, r)` for taking `a` in `s`.
    fn step<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        a: ActionId,
        rng: &mut R,
    ) -> Step<Self::State, Self::Obs>;

    /// [`Generative::step`] with `s` replaced by `s'`: the rollout's step, which keeps no
    /// earlier state. It must draw the same `(s', o, r)` from the same stream as `step`.
    /// Default: `step`, then the move. The object models override it to update the state
    /// where it lies, which saves a copy of the whole state per rollout step.
    fn step_in_place<R: Rng + ?Sized>(
        &self,
        s: &mut Self::State,
        a: ActionId,
        rng: &mut R,
    ) -> (Self::Obs, f64) {
        let Step { next, obs, reward } = self.step(s, a, rng);
        *s = next;
        (obs, reward)
    }

    /// Whether `s` is terminal (no further reward). Default: never.
    fn is_terminal(&self, _s: &Self::State) -> bool {
        false
    }

    /// Fill `out` (after clearing it) with the actions offered in `s`. Planners call it at a
    /// node with any of the node's states, so the offer must depend only on what every state
    /// of a belief shares (for example the robot's known cell). Default: every action.
    fn legal_actions(&self, _s: &Self::State, out: &mut Vec<ActionId>) {
        out.clear();
        out.extend(0..self.num_actions());
    }

    /// A uniformly random action among [`Generative::legal_actions`] of `s`, drawn with one
    /// `random_range(0..count)` from `rng`, or `None` when none is offered: the legal
    /// rollout's step. `buf` is scratch space. A domain may override it to draw without
    /// listing, provided it draws the same action from the same stream (the listed order).
    fn random_legal_action<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        buf: &mut Vec<ActionId>,
        rng: &mut R,
    ) -> Option<ActionId> {
        self.legal_actions(s, buf);
        (!buf.is_empty()).then(|| buf[rng.random_range(0..buf.len())])
    }
}

/// A model whose state is a known part plus independent objects with finite domains, and whose
/// transitions and observations factor over the objects given the known part: what OO-POMCP's
/// factored belief needs. `b'_j(v') ∝ O_j(o | v', a) sum_v T_j(v' | v, a) b_j(v)` is then the
/// exact Bayes update of each object, and the product of the updated marginals is the joint
/// Bayes update.
/// ```
/// use rademacher::domains::tiger::Tiger;
/// use rademacher::model::ObjectFactored;
///
/// let t = Tiger::default(); // one object: the tiger's side
/// assert_eq!(t.num_objects(), 1);
/// assert_eq!(t.object_prior(0), vec![0.5, 0.5]);
/// ```
pub trait ObjectFactored: SearchHints {
    /// Number of objects.
    fn num_objects(&self) -> usize;
    /// Size of object `j`'s domain.
    fn object_domain(&self, j: usize) -> usize;
    /// Object `j`'s value in `s`.
    fn object_value(&self, s: &Self::State, j: usize) -> usize;
    /// `s` with object `j` set to `v` (the known part and other objects unchanged).
    fn with_object(&self, s: &Self::State, j: usize, v: usize) -> Self::State;
    /// The prior of object `j` (sums to 1).
    fn object_prior(&self, j: usize) -> Vec<f64>;
    /// `T_j(v' | v, a)` given the known part of `s`, as `(v', p)` pairs.
    fn object_transition(
        &self,
        s: &Self::State,
        a: ActionId,
        j: usize,
        v: usize,
    ) -> Vec<(usize, f64)>;
    /// `O_j(o | v', a)`: the factor of the observation likelihood that depends on object `j`,
    /// given the known part of the next state `next`.
    fn object_likelihood(
        &self,
        next: &Self::State,
        a: ActionId,
        o: &Self::Obs,
        j: usize,
        v: usize,
    ) -> f64;
    /// The known part after `a` (deterministic), applied to `s`; object values are untouched.
    fn known_step(&self, s: &Self::State, a: ActionId) -> Self::State;
}

/// Additive reward noise of an explicit model (see [`Explicit::reward_noise`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardNoise {
    /// `|eps| <= bound`.
    pub bound: f64,
    /// `E eps^2`.
    pub variance: f64,
}

/// Explicit distributions: what exact computations need.
/// ```
/// use rademacher::domains::tiger::{Tiger, LISTEN};
/// use rademacher::model::Explicit;
///
/// let t = Tiger::default();
/// let mut b0 = Vec::new();
/// t.initial_distribution(&mut b0);
/// assert_eq!(b0.len(), 2);
/// let mut obs = Vec::new();
/// t.observations(LISTEN, &0, &mut obs); // the tiger on the left
/// let heard_left = obs.iter().find(|(o, _)| *o == 0).unwrap().1;
/// assert_eq!(heard_left, 0.85);
/// assert_eq!(t.expected_reward(&0, LISTEN), -1.0);
/// ```
pub trait Explicit: Pomdp {
    /// `E[r | s, a]`, the expectation over next states and reward noise.
    fn expected_reward(&self, s: &Self::State, a: ActionId) -> f64;

    /// Fill `out` (after clearing it) with the next states of `(s, a)` and their probabilities.
    fn transitions(&self, s: &Self::State, a: ActionId, out: &mut Vec<(Self::State, f64)>);

    /// Fill `out` (after clearing it) with the observations of `(a, s')` with positive
    /// probability, each once.
    fn observations(&self, a: ActionId, next: &Self::State, out: &mut Vec<(Self::Obs, f64)>);

    /// The whole observation space of action `a`, in a fixed order (used to enumerate and
    /// count policy trees).
    fn observation_space(&self, a: ActionId) -> Vec<Self::Obs>;

    /// `|O_a|`, the size of [`Explicit::observation_space`]; override when it is cheap to know.
    fn observation_count(&self, a: ActionId) -> u64 {
        self.observation_space(a).len() as u64
    }

    /// Fill `out` (after clearing it) with the support of the initial belief and its
    /// probabilities.
    fn initial_distribution(&self, out: &mut Vec<(Self::State, f64)>);

    /// The range `(min, max)` of a realised one-step reward.
    fn reward_bounds(&self) -> (f64, f64);

    /// The reward's noise, when it is additive: every realised reward is
    /// `expected_reward(s, a) + eps`, with `eps` independent of the next state, the observation
    /// and everything else, of mean zero, `|eps| <= bound` and `E eps^2 = variance`. Exact bounds
    /// use it to tighten the class range and the variance envelope. Default: unknown (`None`),
    /// and they fall back to [`Explicit::reward_bounds`], which is valid but looser.
    fn reward_noise(&self) -> Option<RewardNoise> {
        None
    }

    /// True when every `(s, a)` has exactly one next state. Exact computations then know that a
    /// single state stays known, and may collapse its subtree to the optimal and pessimal
    /// open-loop values.
    fn deterministic_transitions(&self) -> bool {
        false
    }

    /// A state that behaves exactly like `s` for every policy over the next `remaining` steps
    /// (same expected rewards, same observation probabilities). Exact computations merge states
    /// whose abstractions are equal. The default is `s` itself; a domain whose far-away parts
    /// cannot matter within a short horizon overrides it.
    fn abstract_state(&self, s: &Self::State, _remaining: usize) -> Self::State {
        s.clone()
    }
}

/// A model factored into object-factors `M_C = (M_1, ..., M_m)`, each a POMDP over its own
/// objects (Theorem 1's setting). The estimators handle one factor at a time.
/// ```
/// use rademacher::domains::rock_sample::RockSample;
/// use rademacher::model::object::{Factorisation, RewardScale};
/// use rademacher::model::partition::Partition;
/// use rademacher::model::Factored;
/// use std::sync::Arc;
///
/// let rs = Arc::new(RockSample::new(4, 3, false, 1).unwrap());
/// let m_c = Factorisation::new(rs, &Partition::parse("0,1/2", 3).unwrap(), RewardScale::Split)
///     .unwrap();
/// assert_eq!(m_c.factors().len(), 2);
/// ```
pub trait Factored {
    /// The model of one factor.
    type Factor: Explicit + Generative;

    /// The factor models, in the partition's order.
    fn factors(&self) -> &[Self::Factor];
}

/// The standard deviation of the one-step reward under action `a`, the state drawn from the
/// initial belief: `sqrt(Var_{s ~ b0} E[r | s, a] + E eps^2)`, with the noise of
/// [`Explicit::reward_noise`] (none when it is unknown).
///
/// It is the reward's exact standard deviation when the realised reward is `E[r | s, a]` plus
/// that additive noise, as in the toy and Rock Sample. When the reward also varies with the
/// next state, it leaves out that spread (`E Var(r | s, a)` beyond the noise) and is a lower
/// bound on the standard deviation.
///
/// ```
/// use rademacher::domains::line_sense::GenParams;
/// use rademacher::experiment::estimate::generate_instances;
/// use rademacher::model::{reward_sd, Explicit, Factored};
/// use rademacher::model::partition::Partition;
/// use std::sync::Arc;
///
/// let inst = generate_instances(&GenParams::default(), 1, 3).unwrap().remove(0);
/// let m = Arc::new(inst).factored(&Partition::canonical(4, 4).unwrap()).unwrap();
/// let sd = reward_sd(&m.factors()[0], 0);
/// let (lo, hi) = m.factors()[0].reward_bounds();
/// assert!(sd > 0.0 && sd <= (hi - lo) / 2.0); // no spread exceeds half the range
/// ```
pub fn reward_sd<M: Explicit>(m: &M, a: ActionId) -> f64 {
    let mut b0 = Vec::new();
    m.initial_distribution(&mut b0);
    let r: Vec<f64> = b0.iter().map(|(s, _)| m.expected_reward(s, a)).collect();
    let mean: f64 = b0.iter().zip(&r).map(|((_, p), r)| p * r).sum();
    let var: f64 = b0
        .iter()
        .zip(&r)
        .map(|((_, p), r)| p * (r - mean).powi(2))
        .sum();
    (var + m.reward_noise().map_or(0.0, |n| n.variance)).sqrt()
}
