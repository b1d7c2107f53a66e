//! The product over a partition: one action for every factor, rewards added.

use super::*;

/// `M_C` assembled as one POMDP: the product of its factors, sharing the known part and the
/// action (module docs). A state holds every object (in object order).
#[derive(Debug)]
pub struct ProductModel<D: ObjectDomain> {
    pub(super) factors: Vec<FactorModel<D>>,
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
    forward!(joint: num_actions, discount, action_name);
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
