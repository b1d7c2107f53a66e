//! # Object-factored domains, stated once, and the models derived from them
//!
//! A domain ([`ObjectDomain`]) states its dynamics once: a known part (the agent's cell, the
//! robot's position), objects with finite domains, per-object transitions, the reward as a
//! shared term plus what a group of objects earns, and how a group of objects is read. From it
//! the crate derives, for any domain:
//! - [`FactorModel`]: the model `M_i` of one group of objects, as factor `i` of `|C|` factors.
//!   It earns `shared / |C| + group reward` (times an optional scale, [`RewardScale`]) and
//!   reads what [`ObjectDomain::observations`] says the group's objects show; an action aimed
//!   at an object outside the group is read as the domain decides (the toy: one fair coin per
//!   factor; Rock Sample: no reading).
//! - [`ProductModel`]: the product over a partition, one action for all factors, every
//!   factor's reading placed into the joint reading, rewards added. Its policy trees are the
//!   class of Theorem 1's left side for `M_C`.
//! - [`ObjectModel`]: the joint model (one group holding every object) as an
//!   [`ObjectFactored`] model, for OO-POMCP's per-object belief.
//! - [`Factorisation`]: the factor models of a [`Partition`], for the estimators.
//!
//! Rules a domain must keep, which the derived models rely on:
//! - the readings of different groups combine by [`ObjectDomain::merge`] of their
//!   [`ObjectDomain::place`]d values, and for the group of every object this is the joint
//!   reading (so the product's observation space is the joint model's);
//! - a transition, reward or reading depends only on the known part and the group's own objects.
//!
//! `examples/light_bulbs.rs` is a complete domain in about 100 lines. With one of the crate's
//! domains, deriving `M_C` and reading its parts:
//!
//! ```
//! use rademacher::domains::rock_sample::RockSample;
//! use rademacher::model::object::{Factorisation, ProductModel, RewardScale};
//! use rademacher::model::partition::Partition;
//! use rademacher::model::{Explicit, Factored, Pomdp};
//! use std::sync::Arc;
//!
//! let rs = Arc::new(RockSample::new(4, 4, false, 1).unwrap());
//! let partition = Partition::parse("0,1/2,3", 4).unwrap(); // two factors of two rocks each
//! let m_c = Factorisation::new(rs, &partition, RewardScale::Split).unwrap();
//! assert_eq!(m_c.factors().len(), 2);
//! let product = ProductModel::new(&m_c); // one action for all factors, every reading
//! assert_eq!(product.num_actions(), m_c.factors()[0].num_actions());
//! let (lo, hi) = product.reward_bounds();
//! assert!(lo < hi);
//! ```

use super::partition::Partition;
use super::{ActionId, Explicit, Factored, Generative, ObjectFactored, Pomdp, RewardNoise, Step};
use crate::error::{Error, Result};
use rand::{Rng, RngExt};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::hash::Hash;
use std::sync::Arc;

/// Most objects a derived state holds.
pub const MAX_OBJECTS: usize = 16;

/// An object's value: an index into its domain (at most 65,536 values, so that a map cell of
/// a large grid fits).
pub type Value = u16;

/// A state of a derived model: the known part and the values of the model's objects (in group
/// order). Small and `Copy`, so exact computations can hold many.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjState<K> {
    known: K,
    len: u8,
    vals: [Value; MAX_OBJECTS],
}

impl<K: Copy> ObjState<K> {
    /// A state from its known part and object values (at most [`MAX_OBJECTS`]).
    pub fn new(known: K, values: &[Value]) -> Self {
        assert!(values.len() <= MAX_OBJECTS, "at most {MAX_OBJECTS} objects");
        let mut vals = [0; MAX_OBJECTS];
        vals[..values.len()].copy_from_slice(values);
        Self {
            known,
            len: values.len() as u8,
            vals,
        }
    }
    /// The known part.
    pub fn known(&self) -> &K {
        &self.known
    }
    /// The objects' values, in group order.
    pub fn values(&self) -> &[Value] {
        &self.vals[..self.len as usize]
    }
    /// The same objects with another known part.
    pub fn with_known(mut self, known: K) -> Self {
        self.known = known;
        self
    }
    /// Object `j` (a position in the group) set to `v`.
    pub fn with_value(mut self, j: usize, v: Value) -> Self {
        self.vals[j] = v;
        self
    }
    fn values_mut(&mut self) -> &mut [Value] {
        &mut self.vals[..self.len as usize]
    }
}

impl<K: Debug> Debug for ObjState<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({:?};", self.known)?;
        for v in &self.vals[..self.len as usize] {
            write!(f, " {v}")?;
        }
        write!(f, ")")
    }
}

impl<K: Serialize> Serialize for ObjState<K> {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Repr<'a, K> {
            known: &'a K,
            values: &'a [Value],
        }
        Repr {
            known: &self.known,
            values: &self.vals[..self.len as usize],
        }
        .serialize(ser)
    }
}

impl<'de, K: Copy + Deserialize<'de>> Deserialize<'de> for ObjState<K> {
    fn deserialize<De: serde::Deserializer<'de>>(de: De) -> std::result::Result<Self, De::Error> {
        #[derive(Deserialize)]
        struct Repr<K> {
            known: K,
            values: Vec<Value>,
        }
        let r = Repr::<K>::deserialize(de)?;
        if r.values.len() > MAX_OBJECTS {
            return Err(serde::de::Error::custom(format!(
                "a state of {} objects: allowed at most {MAX_OBJECTS}",
                r.values.len()
            )));
        }
        Ok(Self::new(r.known, &r.values))
    }
}

/// A bit-vector reading of a group (bit `k` for the group's `k`-th object) moved to the
/// objects' own bits, for [`ObjectDomain::place`].
pub fn scatter_bits(group: &[usize], z: u64) -> u64 {
    group
        .iter()
        .enumerate()
        .fold(0, |acc, (k, &o)| acc | (((z >> k) & 1) << o))
}

/// How the factors of `M_C` share the reward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum RewardScale {
    /// The paper's: factor `i` earns `shared / |C| + group reward` plus noise.
    #[default]
    Split,
    /// Ours: factor `i`'s whole reward, noise included, is multiplied by `B / B_i`, where
    /// `B_i` is its one-step range and `B` the unfactored model's. Every factor then has the
    /// same range `B`, so that `R_hat` compares policy classes, not reward scales.
    Equal,
}

impl RewardScale {
    /// The paper's split (the default, left out of JSON so older records read unchanged).
    pub fn is_split(&self) -> bool {
        matches!(self, Self::Split)
    }
}

/// An object-factored domain, stated once (module docs). `group` arguments list object
/// indices; `values` are those objects' values in the same order.
pub trait ObjectDomain: Sync + Send {
    /// The known part of a state (serde both ways, so samples can be exported and read back).
    type Known: Copy + Eq + Hash + Ord + Debug + Send + Sync + Serialize + DeserializeOwned;
    /// A reading (of a group, or placed into the joint reading).
    type Obs: Copy + Eq + Hash + Ord + Debug + Send + Sync + Serialize + DeserializeOwned;

    /// Number of objects.
    fn num_objects(&self) -> usize;
    /// Size of object `j`'s domain (at most 65,536).
    fn object_domain(&self, j: usize) -> usize;
    /// Number of actions.
    fn num_actions(&self) -> usize;
    /// Discount in `[0, 1)`.
    fn discount(&self) -> f64;
    /// A readable action name.
    fn action_name(&self, a: ActionId) -> String {
        format!("a{a}")
    }

    /// The known part at the start.
    fn initial_known(&self) -> Self::Known;
    /// The prior of object `j` (independent across objects; sums to 1).
    fn object_prior(&self, j: usize) -> Vec<f64>;
    /// The prior probability of a group's values. Default: the product of the priors.
    fn prior_weight(&self, group: &[usize], values: &[Value]) -> f64 {
        group
            .iter()
            .zip(values)
            .map(|(&j, &v)| self.object_prior(j)[v as usize])
            .product()
    }
    /// Draw object `j` from its prior. Default: inverse CDF with one uniform.
    fn sample_object<R: Rng + ?Sized>(&self, j: usize, rng: &mut R) -> Value {
        let prior = self.object_prior(j);
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for (v, p) in prior.iter().enumerate() {
            acc += p;
            if u < acc {
                return v as Value;
            }
        }
        (prior.len() - 1) as Value
    }

    /// The known part after `a`.
    fn known_step(&self, k: &Self::Known, a: ActionId) -> Self::Known;
    /// `T_j(v' | v, a)` given the known part before the step, into `out` (cleared).
    /// Default: objects do not move.
    fn object_transition(
        &self,
        _k: &Self::Known,
        _a: ActionId,
        _j: usize,
        v: Value,
        out: &mut Vec<(Value, f64)>,
    ) {
        out.clear();
        out.push((v, 1.0));
    }
    /// Draws every object's next value of `group` in place, `values` holding their values
    /// before `a` (in group order). Default: one draw from [`Self::object_transition`] per
    /// object, a uniform only where a transition branches. A domain whose objects rarely move
    /// overrides it to skip the per-object calls (the generative hot path).
    fn sample_objects<R: Rng + ?Sized>(
        &self,
        k: &Self::Known,
        a: ActionId,
        group: &[usize],
        values: &mut [Value],
        rng: &mut R,
    ) {
        let mut t = Vec::new();
        for (v, &j) in values.iter_mut().zip(group) {
            self.object_transition(k, a, j, *v, &mut t);
            *v = if t.len() == 1 {
                t[0].0
            } else {
                let u: f64 = rng.random();
                let mut acc = 0.0;
                t.iter()
                    .find(|(_, p)| {
                        acc += p;
                        u < acc
                    })
                    .unwrap_or(&t[t.len() - 1])
                    .0
            };
        }
    }
    /// True when the known step and every object transition are deterministic.
    fn deterministic(&self) -> bool {
        false
    }

    /// The reward term that the factors split evenly (expected; given the state before `a`).
    fn shared_reward(&self, k: &Self::Known, a: ActionId) -> f64;
    /// What a group's objects earn for `a` (expected; given the state before `a`).
    fn group_reward(&self, k: &Self::Known, a: ActionId, group: &[usize], values: &[Value]) -> f64;
    /// The range `(min, max)` of a realised reward of a group's factor among `factors`
    /// factors (`shared / factors + group reward + noise`).
    fn reward_bounds(&self, group: &[usize], factors: usize) -> (f64, f64);
    /// The additive reward noise of one factor, if any ([`Explicit::reward_noise`]).
    fn reward_noise(&self) -> Option<RewardNoise> {
        None
    }
    /// One draw of that noise (0 without noise).
    fn sample_noise<R: Rng + ?Sized>(&self, _rng: &mut R) -> f64 {
        0.0
    }

    /// The readings of a group after `a`, given the next known part and the group's next
    /// values, with their probabilities, into `out` (cleared), each reading once.
    fn observations(
        &self,
        next: &Self::Known,
        a: ActionId,
        group: &[usize],
        values: &[Value],
        out: &mut Vec<(Self::Obs, f64)>,
    );
    /// Draw a group's reading. Default: inverse CDF over [`ObjectDomain::observations`].
    fn sample_observation<R: Rng + ?Sized>(
        &self,
        next: &Self::Known,
        a: ActionId,
        group: &[usize],
        values: &[Value],
        rng: &mut R,
    ) -> Self::Obs {
        let mut out = Vec::new();
        self.observations(next, a, group, values, &mut out);
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for &(o, p) in &out {
            acc += p;
            if u < acc {
                return o;
            }
        }
        out.last().expect("at least one reading").0
    }
    /// Every reading a group can give for `a`, in a fixed order.
    fn observation_space(&self, a: ActionId, group: &[usize]) -> Vec<Self::Obs>;
    /// Its size.
    fn observation_count(&self, a: ActionId, group: &[usize]) -> u64 {
        self.observation_space(a, group).len() as u64
    }
    /// A group's reading written into the joint reading. Default: unchanged.
    fn place(&self, _group: &[usize], reading: Self::Obs) -> Self::Obs {
        reading
    }
    /// Two placed readings of disjoint groups combined.
    fn merge(&self, a: Self::Obs, b: Self::Obs) -> Self::Obs;
    /// The reading of no group (the identity of [`ObjectDomain::merge`]).
    fn no_reading(&self) -> Self::Obs;
    /// The factor of the joint reading's likelihood that depends on object `j` with value `v`
    /// (OO-POMCP's per-object update; the joint reading must be a product of these).
    fn object_likelihood(
        &self,
        next: &Self::Known,
        a: ActionId,
        o: &Self::Obs,
        j: usize,
        v: Value,
    ) -> f64;

    /// Whether the episode has ended.
    fn is_terminal(&self, _k: &Self::Known) -> bool {
        false
    }
    /// Whether a group's state is terminal, its objects read too. Default:
    /// [`ObjectDomain::is_terminal`]. A domain may end on hidden values only where its readings
    /// reveal the end to the agent (MOS: FIND reports every object found).
    fn is_terminal_state(&self, k: &Self::Known, _group: &[usize], _values: &[Value]) -> bool {
        self.is_terminal(k)
    }
    /// The true world an episode starts in, every object's value into `values`, when the
    /// world is not drawn from the agent's prior ([`Generative::true_initial_state`]); `false`
    /// (the default): it is.
    fn sample_world<R: Rng + ?Sized>(&self, _rng: &mut R, _values: &mut [Value]) -> bool {
        false
    }
    /// The actions offered (they may depend on the known part only). Default: all.
    fn legal_actions(&self, _k: &Self::Known, out: &mut Vec<ActionId>) {
        out.clear();
        out.extend(0..self.num_actions());
    }
    /// A uniformly random legal action ([`Generative::random_legal_action`]): one
    /// `random_range(0..count)` over [`ObjectDomain::legal_actions`]' list, in its order.
    /// Default: list them and pick.
    fn random_legal_action<R: Rng + ?Sized>(
        &self,
        k: &Self::Known,
        buf: &mut Vec<ActionId>,
        rng: &mut R,
    ) -> Option<ActionId> {
        self.legal_actions(k, buf);
        (!buf.is_empty()).then(|| buf[rng.random_range(0..buf.len())])
    }
    /// A rollout action that reads the simulated state, hidden objects included
    /// ([`Generative::hidden_state_action`]); `values` holds every object, by index (it is
    /// offered for the joint model only).
    fn hidden_state_action<R: Rng + ?Sized>(
        &self,
        _k: &Self::Known,
        _values: &[Value],
        _legal: &[ActionId],
        _rng: &mut R,
    ) -> Option<ActionId> {
        None
    }
    /// The history summary at the start ([`Generative::initial_knowledge`]). Default: empty.
    fn initial_knowledge(&self, out: &mut Vec<i32>) {
        out.clear();
    }
    /// Update the summary by `(a, o)`, reading the next known part only.
    fn update_knowledge(&self, _k: &mut [i32], _a: ActionId, _o: &Self::Obs, _next: &Self::Known) {}
    /// Write into the summary what a Known baseline is given: every object's value
    /// ([`Generative::given_knowledge`]). Default: nothing.
    fn given_knowledge(&self, _values: &[Value], _k: &mut [i32]) {}
    /// The preferred actions among `legal`, from the summary and the known part only, into
    /// `out` (cleared; empty: none). Offered for the joint model only.
    fn preferred_actions(
        &self,
        _k: &[i32],
        _known: &Self::Known,
        _legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        out.clear();
    }
    /// A small random change of the joint model's objects (POMCP's reinvigoration); `false`
    /// when the domain has none.
    fn perturb<R: Rng + ?Sized>(&self, _values: &mut [Value], _rng: &mut R) -> bool {
        false
    }
    /// Whether [`ObjectDomain::perturb`] has perturbations. Default: no.
    fn can_perturb(&self) -> bool {
        false
    }
    /// Replace values that cannot matter within `remaining` steps by a shared stand-in
    /// ([`Explicit::abstract_state`]). Default: none.
    fn abstract_values(
        &self,
        _k: &Self::Known,
        _group: &[usize],
        _values: &mut [Value],
        _remaining: usize,
    ) {
    }
}

/// The model `M_i` of one group of objects, as one of `factors` factors.
#[derive(Debug)]
pub struct FactorModel<D: ObjectDomain> {
    domain: Arc<D>,
    group: Vec<usize>,
    factors: usize,
    scale: f64,
}

impl<D: ObjectDomain> Clone for FactorModel<D> {
    fn clone(&self) -> Self {
        Self {
            domain: self.domain.clone(),
            group: self.group.clone(),
            factors: self.factors,
            scale: self.scale,
        }
    }
}

impl<D: ObjectDomain> FactorModel<D> {
    /// The factor of `group` among `factors` factors, at the paper's reward split.
    pub fn new(domain: Arc<D>, group: Vec<usize>, factors: usize) -> Self {
        Self {
            domain,
            group,
            factors,
            scale: 1.0,
        }
    }
    /// The joint model: one group holding every object.
    pub fn joint(domain: Arc<D>) -> Self {
        let n = domain.num_objects();
        Self::new(domain, (0..n).collect(), 1)
    }
    /// Whether this is the joint model (its group holds every object).
    fn is_joint(&self) -> bool {
        self.group.len() == self.domain.num_objects()
    }

    /// The objects of this factor.
    pub fn group(&self) -> &[usize] {
        &self.group
    }
    /// The domain.
    pub fn domain(&self) -> &D {
        &self.domain
    }
    /// The number of object configurations, `prod_j |domain_j|` over the group.
    pub fn object_configurations(&self) -> f64 {
        self.group
            .iter()
            .map(|&j| self.domain.object_domain(j) as f64)
            .product()
    }
    fn scaled(mut self, scale: f64) -> Self {
        self.scale = scale;
        self
    }
    fn next_states(
        &self,
        s: &ObjState<D::Known>,
        a: ActionId,
        out: &mut Vec<(ObjState<D::Known>, f64)>,
    ) {
        out.clear();
        out.push((s.with_known(self.domain.known_step(s.known(), a)), 1.0));
        let mut t = Vec::new();
        for (pos, &j) in self.group.iter().enumerate() {
            self.domain
                .object_transition(s.known(), a, j, s.values()[pos], &mut t);
            if t.len() == 1 {
                for (x, _) in out.iter_mut() {
                    *x = x.with_value(pos, t[0].0);
                }
                continue;
            }
            let prev = std::mem::take(out);
            for (x, p) in &prev {
                for &(v, q) in &t {
                    out.push((x.with_value(pos, v), p * q));
                }
            }
        }
    }
}

impl<D: ObjectDomain> Pomdp for FactorModel<D> {
    type State = ObjState<D::Known>;
    type Obs = D::Obs;
    fn num_actions(&self) -> usize {
        self.domain.num_actions()
    }
    fn discount(&self) -> f64 {
        self.domain.discount()
    }
    fn action_name(&self, a: ActionId) -> String {
        self.domain.action_name(a)
    }
}

impl<D: ObjectDomain> Explicit for FactorModel<D> {
    fn expected_reward(&self, s: &Self::State, a: ActionId) -> f64 {
        let d = &self.domain;
        // Dividing by 1 and multiplying by 1 are exact, so the joint model's common case skips
        // them (a division's latency is a tenth of a legal rollout step) with the same bits.
        let shared = d.shared_reward(s.known(), a);
        let shared = if self.factors == 1 {
            shared
        } else {
            shared / self.factors as f64
        };
        let r = shared + d.group_reward(s.known(), a, &self.group, s.values());
        if self.scale == 1.0 {
            r
        } else {
            r * self.scale
        }
    }
    fn transitions(&self, s: &Self::State, a: ActionId, out: &mut Vec<(Self::State, f64)>) {
        self.next_states(s, a, out);
    }
    fn observations(&self, a: ActionId, next: &Self::State, out: &mut Vec<(D::Obs, f64)>) {
        self.domain
            .observations(next.known(), a, &self.group, next.values(), out);
    }
    fn observation_space(&self, a: ActionId) -> Vec<D::Obs> {
        self.domain.observation_space(a, &self.group)
    }
    fn observation_count(&self, a: ActionId) -> u64 {
        self.domain.observation_count(a, &self.group)
    }
    fn initial_distribution(&self, out: &mut Vec<(Self::State, f64)>) {
        out.clear();
        let d = &self.domain;
        let sizes: Vec<usize> = self.group.iter().map(|&j| d.object_domain(j)).collect();
        let total: usize = sizes.iter().product();
        let known = d.initial_known();
        let mut vals = vec![0 as Value; sizes.len()];
        for mut idx in 0..total {
            for (v, &size) in vals.iter_mut().zip(&sizes) {
                *v = (idx % size) as Value;
                idx /= size;
            }
            let p = d.prior_weight(&self.group, &vals);
            if p > 0.0 {
                out.push((ObjState::new(known, &vals), p));
            }
        }
    }
    fn reward_bounds(&self) -> (f64, f64) {
        let (lo, hi) = self.domain.reward_bounds(&self.group, self.factors);
        (lo * self.scale, hi * self.scale)
    }
    fn reward_noise(&self) -> Option<RewardNoise> {
        self.domain.reward_noise().map(|n| RewardNoise {
            bound: n.bound * self.scale,
            variance: n.variance * self.scale * self.scale,
        })
    }
    fn deterministic_transitions(&self) -> bool {
        self.domain.deterministic()
    }
    fn abstract_state(&self, s: &Self::State, remaining: usize) -> Self::State {
        let mut t = *s;
        self.domain
            .abstract_values(s.known(), &self.group, t.values_mut(), remaining);
        t
    }
}

/// Draw one next state of `m` for `(s, a)`.
fn sample_next<D: ObjectDomain, R: Rng + ?Sized>(
    m: &FactorModel<D>,
    s: &ObjState<D::Known>,
    a: ActionId,
    rng: &mut R,
) -> ObjState<D::Known> {
    let d = &m.domain;
    let mut next = s.with_known(d.known_step(s.known(), a));
    d.sample_objects(s.known(), a, &m.group, next.values_mut(), rng);
    next
}

impl<D: ObjectDomain> Generative for FactorModel<D> {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        let vals: Vec<Value> = self
            .group
            .iter()
            .map(|&j| self.domain.sample_object(j, rng))
            .collect();
        ObjState::new(self.domain.initial_known(), &vals)
    }
    fn step<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        a: ActionId,
        rng: &mut R,
    ) -> Step<Self::State, D::Obs> {
        let next = sample_next(self, s, a, rng);
        let obs = self
            .domain
            .sample_observation(next.known(), a, &self.group, next.values(), rng);
        let reward = self.expected_reward(s, a) + self.domain.sample_noise(rng) * self.scale;
        Step { next, obs, reward }
    }
    /// `step`'s draws in `step`'s order (objects, reading, noise), on the state where it lies.
    fn step_in_place<R: Rng + ?Sized>(
        &self,
        s: &mut Self::State,
        a: ActionId,
        rng: &mut R,
    ) -> (D::Obs, f64) {
        let d = &self.domain;
        let expected = self.expected_reward(s, a);
        let known = d.known_step(s.known(), a);
        let before = s.known;
        s.known = known;
        d.sample_objects(&before, a, &self.group, s.values_mut(), rng);
        let obs = d.sample_observation(s.known(), a, &self.group, s.values(), rng);
        (obs, expected + d.sample_noise(rng) * self.scale)
    }
    fn is_terminal(&self, s: &Self::State) -> bool {
        self.domain
            .is_terminal_state(s.known(), &self.group, s.values())
    }
    fn legal_actions(&self, s: &Self::State, out: &mut Vec<ActionId>) {
        self.domain.legal_actions(s.known(), out)
    }
    fn random_legal_action<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        buf: &mut Vec<ActionId>,
        rng: &mut R,
    ) -> Option<ActionId> {
        self.domain.random_legal_action(s.known(), buf, rng)
    }
    fn hidden_state_action<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        legal: &[ActionId],
        rng: &mut R,
    ) -> Option<ActionId> {
        // The heuristic reads objects by index, so it is offered for the joint model only.
        self.is_joint()
            .then(|| {
                self.domain
                    .hidden_state_action(s.known(), s.values(), legal, rng)
            })
            .flatten()
    }
    fn initial_knowledge(&self, out: &mut Vec<i32>) {
        if self.is_joint() {
            self.domain.initial_knowledge(out);
        } else {
            out.clear();
        }
    }
    fn update_knowledge(&self, k: &mut [i32], a: ActionId, o: &D::Obs, next: &Self::State) {
        if self.is_joint() {
            self.domain.update_knowledge(k, a, o, next.known());
        }
    }
    fn given_knowledge(&self, s: &Self::State, k: &mut [i32]) {
        if self.is_joint() {
            self.domain.given_knowledge(s.values(), k);
        }
    }
    fn preferred_actions(
        &self,
        k: &[i32],
        s: &Self::State,
        legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        out.clear();
        if self.is_joint() {
            self.domain.preferred_actions(k, s.known(), legal, out);
        }
    }
    /// The domain's change, kept only as often as the changed state would give the real last
    /// reading (Silver's local move, which rejects a flip that contradicts the observation): with
    /// probability `prod_j O_j(o | v'_j, a)`, drawn only when that is below 1.
    fn perturb<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        (a, o): (ActionId, &D::Obs),
        rng: &mut R,
    ) -> Option<Self::State> {
        let mut t = *s;
        if !self.domain.perturb(t.values_mut(), rng) {
            return None;
        }
        let p: f64 = (self.group.iter().enumerate())
            .map(|(k, &j)| {
                self.domain
                    .object_likelihood(s.known(), a, o, j, t.values()[k])
            })
            .product();
        (p >= 1.0 || rng.random::<f64>() < p).then_some(t)
    }
    fn can_perturb(&self) -> bool {
        self.domain.can_perturb()
    }
}

/// The factor models of `M_C` for one partition.
#[derive(Debug)]
pub struct Factorisation<D: ObjectDomain> {
    /// The domain.
    pub domain: Arc<D>,
    /// The factorisation.
    pub partition: Partition,
    factors: Vec<FactorModel<D>>,
}

impl<D: ObjectDomain> Clone for Factorisation<D> {
    fn clone(&self) -> Self {
        Self {
            domain: self.domain.clone(),
            partition: self.partition.clone(),
            factors: self.factors.clone(),
        }
    }
}

impl<D: ObjectDomain> Factorisation<D> {
    /// `M_C` for `partition`, its rewards shared as `scale` says.
    pub fn new(domain: Arc<D>, partition: &Partition, scale: RewardScale) -> Result<Self> {
        let n = domain.num_objects();
        if partition.objects() != n {
            return Err(Error::invalid(
                "partition",
                format!(
                    "{partition} covers {} objects, but the domain has {n}",
                    partition.objects()
                ),
            ));
        }
        let m = partition.len();
        let (lo, hi) = domain.reward_bounds(&(0..n).collect::<Vec<_>>(), 1);
        let factors = partition
            .groups()
            .iter()
            .map(|g| {
                let f = FactorModel::new(domain.clone(), g.clone(), m);
                match scale {
                    RewardScale::Split => f,
                    RewardScale::Equal => {
                        let (flo, fhi) = domain.reward_bounds(g, m);
                        f.scaled((hi - lo) / (fhi - flo))
                    }
                }
            })
            .collect();
        Ok(Self {
            domain,
            partition: partition.clone(),
            factors,
        })
    }
}

impl<D: ObjectDomain> Factored for Factorisation<D> {
    type Factor = FactorModel<D>;
    fn factors(&self) -> &[FactorModel<D>] {
        &self.factors
    }
}

/// `M_C` assembled as one POMDP: the product of its factors, sharing the known part and the
/// action (module docs). A state holds every object (in object order).
#[derive(Debug)]
pub struct ProductModel<D: ObjectDomain> {
    factors: Vec<FactorModel<D>>,
    joint: FactorModel<D>,
}

impl<D: ObjectDomain> Clone for ProductModel<D> {
    fn clone(&self) -> Self {
        Self {
            factors: self.factors.clone(),
            joint: self.joint.clone(),
        }
    }
}

impl<D: ObjectDomain> ProductModel<D> {
    /// The product of the factors of `M_C`.
    pub fn new(fm: &Factorisation<D>) -> Self {
        Self {
            factors: fm.factors.clone(),
            joint: FactorModel::joint(fm.domain.clone()),
        }
    }
    fn project(s: &ObjState<D::Known>, f: &FactorModel<D>) -> ObjState<D::Known> {
        let mut t = ObjState::new(*s.known(), &[]);
        t.len = f.group.len() as u8;
        for (k, &o) in f.group.iter().enumerate() {
            t.vals[k] = s.vals[o];
        }
        t
    }
}

impl<D: ObjectDomain> Pomdp for ProductModel<D> {
    type State = ObjState<D::Known>;
    type Obs = D::Obs;
    fn num_actions(&self) -> usize {
        self.joint.num_actions()
    }
    fn discount(&self) -> f64 {
        self.joint.discount()
    }
    fn action_name(&self, a: ActionId) -> String {
        self.joint.action_name(a)
    }
}

impl<D: ObjectDomain> Explicit for ProductModel<D> {
    fn expected_reward(&self, s: &Self::State, a: ActionId) -> f64 {
        self.factors
            .iter()
            .map(|f| f.expected_reward(&Self::project(s, f), a))
            .sum()
    }
    fn transitions(&self, s: &Self::State, a: ActionId, out: &mut Vec<(Self::State, f64)>) {
        self.joint.transitions(s, a, out)
    }
    fn observations(&self, a: ActionId, next: &Self::State, out: &mut Vec<(D::Obs, f64)>) {
        let d = &self.joint.domain;
        out.clear();
        out.push((d.no_reading(), 1.0));
        let mut part = Vec::new();
        for f in &self.factors {
            f.observations(a, &Self::project(next, f), &mut part);
            let prev = std::mem::take(out);
            for &(z0, p0) in &prev {
                for &(z, p) in &part {
                    out.push((d.merge(z0, d.place(&f.group, z)), p0 * p));
                }
            }
        }
        out.sort_unstable_by_key(|x| x.0);
    }
    fn observation_space(&self, a: ActionId) -> Vec<D::Obs> {
        self.joint.observation_space(a)
    }
    fn observation_count(&self, a: ActionId) -> u64 {
        self.joint.observation_count(a)
    }
    fn initial_distribution(&self, out: &mut Vec<(Self::State, f64)>) {
        self.joint.initial_distribution(out)
    }
    fn reward_bounds(&self) -> (f64, f64) {
        self.factors.iter().fold((0.0, 0.0), |(lo, hi), f| {
            let (a, b) = f.reward_bounds();
            (lo + a, hi + b)
        })
    }
    /// Each factor draws its own noise, so the product's is their sum.
    fn reward_noise(&self) -> Option<RewardNoise> {
        // Written as (sum of scales) x (one draw's) so that unit scales give `|C| x` exactly.
        let one = self.joint.domain.reward_noise()?;
        let s1: f64 = self.factors.iter().map(|f| f.scale).sum();
        let s2: f64 = self.factors.iter().map(|f| f.scale * f.scale).sum();
        Some(RewardNoise {
            bound: s1 * one.bound,
            variance: s2 * one.variance,
        })
    }
    fn deterministic_transitions(&self) -> bool {
        self.joint.deterministic_transitions()
    }
    fn abstract_state(&self, s: &Self::State, remaining: usize) -> Self::State {
        self.joint.abstract_state(s, remaining)
    }
}

impl<D: ObjectDomain> Generative for ProductModel<D> {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        self.joint.initial_state(rng)
    }
    fn step<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        a: ActionId,
        rng: &mut R,
    ) -> Step<Self::State, D::Obs> {
        let d = &self.joint.domain;
        let mut obs = d.no_reading();
        let mut reward = 0.0;
        let mut next = s.with_known(d.known_step(s.known(), a));
        for f in &self.factors {
            let st = f.step(&Self::project(s, f), a, rng);
            obs = d.merge(obs, d.place(&f.group, st.obs));
            reward += st.reward;
            for (k, &o) in f.group.iter().enumerate() {
                next.vals[o] = st.next.vals[k];
            }
        }
        Step { next, obs, reward }
    }
    fn is_terminal(&self, s: &Self::State) -> bool {
        self.joint.is_terminal(s)
    }
    fn legal_actions(&self, s: &Self::State, out: &mut Vec<ActionId>) {
        self.joint.legal_actions(s, out)
    }
}

/// The joint model as an object-factored model, for OO-POMCP: each object's Bayes update uses
/// [`ObjectDomain::object_likelihood`].
#[derive(Debug)]
pub struct ObjectModel<D: ObjectDomain> {
    model: FactorModel<D>,
}

impl<D: ObjectDomain> Clone for ObjectModel<D> {
    fn clone(&self) -> Self {
        Self {
            model: self.model.clone(),
        }
    }
}

impl<D: ObjectDomain> ObjectModel<D> {
    /// The joint model of a domain.
    pub fn new(domain: Arc<D>) -> Self {
        Self {
            model: FactorModel::joint(domain),
        }
    }
    /// The underlying one-group factor model (for exact computations).
    pub fn model(&self) -> &FactorModel<D> {
        &self.model
    }
}

impl<D: ObjectDomain> Pomdp for ObjectModel<D> {
    type State = ObjState<D::Known>;
    type Obs = D::Obs;
    fn num_actions(&self) -> usize {
        self.model.num_actions()
    }
    fn discount(&self) -> f64 {
        self.model.discount()
    }
    fn action_name(&self, a: ActionId) -> String {
        self.model.action_name(a)
    }
}

impl<D: ObjectDomain> Generative for ObjectModel<D> {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        self.model.initial_state(rng)
    }
    fn true_initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        let mut vals = vec![0; self.model.group.len()];
        if self.model.domain.sample_world(rng, &mut vals) {
            ObjState::new(self.model.domain.initial_known(), &vals)
        } else {
            self.model.initial_state(rng)
        }
    }
    fn step<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        a: ActionId,
        rng: &mut R,
    ) -> Step<Self::State, D::Obs> {
        self.model.step(s, a, rng)
    }
    fn step_in_place<R: Rng + ?Sized>(
        &self,
        s: &mut Self::State,
        a: ActionId,
        rng: &mut R,
    ) -> (D::Obs, f64) {
        self.model.step_in_place(s, a, rng)
    }
    fn is_terminal(&self, s: &Self::State) -> bool {
        self.model.is_terminal(s)
    }
    fn legal_actions(&self, s: &Self::State, out: &mut Vec<ActionId>) {
        self.model.legal_actions(s, out)
    }
    fn random_legal_action<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        buf: &mut Vec<ActionId>,
        rng: &mut R,
    ) -> Option<ActionId> {
        self.model.random_legal_action(s, buf, rng)
    }
    fn hidden_state_action<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        legal: &[ActionId],
        rng: &mut R,
    ) -> Option<ActionId> {
        self.model.hidden_state_action(s, legal, rng)
    }
    fn initial_knowledge(&self, out: &mut Vec<i32>) {
        self.model.initial_knowledge(out);
    }
    fn update_knowledge(&self, k: &mut [i32], a: ActionId, o: &D::Obs, next: &Self::State) {
        self.model.update_knowledge(k, a, o, next);
    }
    fn given_knowledge(&self, s: &Self::State, k: &mut [i32]) {
        self.model.given_knowledge(s, k);
    }
    fn preferred_actions(
        &self,
        k: &[i32],
        s: &Self::State,
        legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        self.model.preferred_actions(k, s, legal, out);
    }
    fn perturb<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        last: (ActionId, &D::Obs),
        rng: &mut R,
    ) -> Option<Self::State> {
        self.model.perturb(s, last, rng)
    }
    fn can_perturb(&self) -> bool {
        self.model.can_perturb()
    }
}

impl<D: ObjectDomain> Explicit for ObjectModel<D> {
    fn expected_reward(&self, s: &Self::State, a: ActionId) -> f64 {
        self.model.expected_reward(s, a)
    }
    fn transitions(&self, s: &Self::State, a: ActionId, out: &mut Vec<(Self::State, f64)>) {
        self.model.transitions(s, a, out)
    }
    fn observations(&self, a: ActionId, next: &Self::State, out: &mut Vec<(D::Obs, f64)>) {
        self.model.observations(a, next, out)
    }
    fn observation_space(&self, a: ActionId) -> Vec<D::Obs> {
        self.model.observation_space(a)
    }
    fn observation_count(&self, a: ActionId) -> u64 {
        self.model.observation_count(a)
    }
    fn initial_distribution(&self, out: &mut Vec<(Self::State, f64)>) {
        self.model.initial_distribution(out)
    }
    fn reward_bounds(&self) -> (f64, f64) {
        self.model.reward_bounds()
    }
    fn reward_noise(&self) -> Option<RewardNoise> {
        self.model.reward_noise()
    }
    fn deterministic_transitions(&self) -> bool {
        self.model.deterministic_transitions()
    }
    fn abstract_state(&self, s: &Self::State, remaining: usize) -> Self::State {
        self.model.abstract_state(s, remaining)
    }
}

impl<D: ObjectDomain> ObjectFactored for ObjectModel<D> {
    fn num_objects(&self) -> usize {
        self.model.group.len()
    }
    fn object_domain(&self, j: usize) -> usize {
        self.model.domain.object_domain(j)
    }
    fn object_value(&self, s: &Self::State, j: usize) -> usize {
        s.vals[j] as usize
    }
    fn with_object(&self, s: &Self::State, j: usize, v: usize) -> Self::State {
        s.with_value(j, v as Value)
    }
    fn object_prior(&self, j: usize) -> Vec<f64> {
        self.model.domain.object_prior(j)
    }
    fn object_transition(
        &self,
        s: &Self::State,
        a: ActionId,
        j: usize,
        v: usize,
    ) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        self.model
            .domain
            .object_transition(s.known(), a, j, v as Value, &mut out);
        out.into_iter().map(|(v, p)| (v as usize, p)).collect()
    }
    fn object_likelihood(
        &self,
        next: &Self::State,
        a: ActionId,
        o: &D::Obs,
        j: usize,
        v: usize,
    ) -> f64 {
        self.model
            .domain
            .object_likelihood(next.known(), a, o, j, v as Value)
    }
    fn known_step(&self, s: &Self::State, a: ActionId) -> Self::State {
        s.with_known(self.model.domain.known_step(s.known(), a))
    }
}
