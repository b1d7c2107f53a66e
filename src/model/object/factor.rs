//! The model `M_i` of one group of objects, and the factor models of a partition.

use super::*;

/// The model `M_i` of one group of objects, as one of `factors` factors.
#[derive(Debug)]
pub struct FactorModel<D: ObjectDomain> {
    pub(super) domain: Arc<D>,
    pub(super) group: Vec<usize>,
    pub(super) factors: usize,
    pub(super) scale: f64,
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
    forward!(domain: num_actions, discount, action_name);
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
pub(crate) fn sample_next<D: ObjectDomain, R: Rng + ?Sized>(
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
}

/// The factor models of `M_C` for one partition.
#[derive(Debug)]
pub struct Factorisation<D: ObjectDomain> {
    /// The domain.
    pub domain: Arc<D>,
    /// The factorisation.
    pub partition: Partition,
    pub(super) factors: Vec<FactorModel<D>>,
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
