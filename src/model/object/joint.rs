//! The joint model (one group of every object) as an object-factored model.

use super::*;

/// The joint model as an object-factored model, for OO-POMCP: each object's Bayes update uses
/// [`ObjectDomain::object_likelihood`].
#[derive(Debug)]
pub struct JointModel<D: ObjectDomain> {
    model: FactorModel<D>,
}

impl<D: ObjectDomain> Clone for JointModel<D> {
    fn clone(&self) -> Self {
        Self {
            model: self.model.clone(),
        }
    }
}

impl<D: ObjectDomain> JointModel<D> {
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
    /// The domain.
    pub fn domain(&self) -> &D {
        self.model.domain()
    }
}

impl<D: ObjectDomain> Pomdp for JointModel<D> {
    type State = ObjState<D::Known>;
    type Obs = D::Obs;
    forward!(model: num_actions, discount, action_name);
}

impl<D: ObjectDomain> Generative for JointModel<D> {
    forward!(model: initial_state, step, step_in_place, is_terminal, legal_actions);
    forward!(model: random_legal_action);
    fn true_initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
        let mut vals = vec![0; self.model.group.len()];
        if self.model.domain.sample_world(rng, &mut vals) {
            ObjState::new(self.model.domain.initial_known(), &vals)
        } else {
            self.model.initial_state(rng)
        }
    }
}

impl<D: ObjectDomain> Explicit for JointModel<D> {
    forward!(model: expected_reward, transitions, observations, observation_space);
    forward!(model: observation_count, initial_distribution, reward_bounds, reward_noise);
    forward!(model: deterministic_transitions, abstract_state);
}

impl<D: ObjectHints> ObjectFactored for JointModel<D> {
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

impl<D: ObjectHints> SearchHints for JointModel<D> {
    type Summary = D::Summary;

    fn initial_summary(&self) -> D::Summary {
        self.domain().initial_summary()
    }
    fn update_summary(&self, k: &mut D::Summary, a: ActionId, o: &D::Obs, next: &Self::State) {
        self.domain().update_summary(k, a, o, next.known());
    }
    fn given_summary(&self, s: &Self::State, k: &mut D::Summary) {
        self.domain().given_summary(s.values(), k);
    }
    fn summary_reward(&self, k: &D::Summary, a: ActionId) -> Option<f64> {
        self.domain().summary_reward(k, a)
    }
    fn summary_state<R: Rng + ?Sized>(&self, k: &D::Summary, rng: &mut R) -> Option<Self::State> {
        let (known, values) = self.domain().summary_values(k, rng)?;
        Some(ObjState::new(known, &values))
    }
    fn preferred_actions(
        &self,
        k: &D::Summary,
        s: &Self::State,
        legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        self.domain().preferred_actions(k, s.known(), legal, out);
    }
    fn hidden_state_action<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        legal: &[ActionId],
        rng: &mut R,
    ) -> Option<ActionId> {
        self.domain()
            .hidden_state_action(s.known(), s.values(), legal, rng)
    }
    /// The domain's change, kept only as often as the changed state would give the real last
    /// reading (Silver's local move, which rejects a flip that contradicts the observation):
    /// with probability `prod_j O_j(o | v'_j, a)`, drawn only when that is below 1.
    fn perturb<R: Rng + ?Sized>(
        &self,
        s: &Self::State,
        (a, o): (ActionId, &D::Obs),
        rng: &mut R,
    ) -> Option<Self::State> {
        let d = self.domain();
        let mut t = *s;
        if !d.perturb(t.values_mut(), rng) {
            return None;
        }
        let p: f64 = (0..d.num_objects())
            .map(|j| d.object_likelihood(s.known(), a, o, j, t.values()[j]))
            .product();
        (p >= 1.0 || rng.random::<f64>() < p).then_some(t)
    }
    fn can_perturb(&self) -> bool {
        self.domain().can_perturb()
    }
    fn reward_range(&self) -> Option<(f64, f64)> {
        let d = self.domain();
        let all: Vec<usize> = (0..d.num_objects()).collect();
        Some(d.reward_bounds(&all, 1))
    }
    fn despot_lower_bound(&self, s: &Self::State) -> Option<(ActionId, f64)> {
        self.domain().despot_lower_bound(s.known(), s.values())
    }
    fn despot_upper_bound(&self, s: &Self::State) -> Option<f64> {
        self.domain().despot_upper_bound(s.known(), s.values())
    }
    fn reward_floor(&self, a: ActionId) -> Option<f64> {
        self.domain().reward_floor(a)
    }
    fn factor_reading(&self, a: ActionId, group: &[usize], o: &D::Obs) -> Option<D::Obs> {
        self.domain().group_reading(a, group, o)
    }
    fn factor_reward(
        &self,
        s: &Self::State,
        a: ActionId,
        group: &[usize],
        factors: usize,
    ) -> Option<f64> {
        let d = self.domain();
        let mut vals = [0 as Value; MAX_OBJECTS];
        for (v, &j) in vals.iter_mut().zip(group) {
            *v = s.values()[j];
        }
        let shared = d.shared_reward(s.known(), a) / factors as f64;
        Some(shared + d.group_reward(s.known(), a, group, &vals[..group.len()]))
    }
}
