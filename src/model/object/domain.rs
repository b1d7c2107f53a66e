//! The domain trait a user implements, and how factors share the reward.

use super::*;

/// How the factors of `M_C` share the reward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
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
/// `examples/light_bulbs.rs` implements it from scratch. Every derived model comes from one
/// implementation:
///
/// ```
/// use rademacher::domains::rock_sample::RockSample;
/// use rademacher::prelude::*;
/// use std::sync::Arc;
///
/// let rs = Arc::new(RockSample::new(4, 3, false, 1).unwrap());
/// assert_eq!(rs.num_objects(), 3); // the rocks
/// let joint = JointModel::new(rs.clone()); // the joint model, for OO-POMCP
/// assert_eq!(joint.num_objects(), 3);
/// let m_c = Factorisation::new(rs, &Partition::canonical(3, 3).unwrap(), RewardScale::Split)
///     .unwrap(); // every rock its own factor
/// let product = ProductModel::new(&m_c); // Theorem 1's class for M_C
/// assert_eq!(product.num_actions(), joint.num_actions());
/// ```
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
