//! # Beliefs: particles (POMCP) and factored exact distributions (OO-POMCP)
//!
//! The search and the episode loop see a belief only through [`Belief`]: draw a root state for
//! a simulation, and update after a real `(a, o)`. [`Particles`] needs nothing but a generative
//! model, so POMCP runs on any [`crate::model::Generative`] domain; [`ObjectBelief`] needs the object structure
//! ([`ObjectFactored`]).

use super::SearchParams;
use crate::model::{ActionId, ObjectFactored, SearchHints};
use crate::params::Checked;
use rand::{Rng, RngExt};

/// What a tracking step did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TrackInfo {
    /// No particle matched the observation.
    pub deprived: bool,
    /// The fallback (prediction without the observation) had to be used.
    pub fallback: bool,
    /// Under [`Deprivation::Reference`](super::Deprivation::Reference): the belief is empty
    /// (no matching particle and no transform), so the agent stops searching.
    pub exhausted: bool,
    /// A weighted filter resampled (its effective sample size fell below its threshold).
    pub resampled: bool,
}

/// What a planner carries between real steps, as the search and the episode loop see it.
/// ```
/// use rademacher::domains::tiger::{Tiger, LISTEN};
/// use rademacher::planner::belief::{Belief, ObjectBelief};
/// use rademacher::planner::{Budget, SearchParams};
/// use rademacher::params::ParamGuard;
/// use rademacher::rng::{stream, Purpose};
///
/// let t = Tiger::default();
/// let sp = SearchParams::new(Budget::Sims(100)).check().unwrap();
/// let mut rng = stream(1, Purpose::Planner, &[0]);
/// let mut b = ObjectBelief::initial(&t, &mut rng); // OO-POMCP's exact belief
/// b.update(&t, LISTEN, &0, None, &sp, &mut rng); // heard the tiger on the left
/// assert!((b.object_marginals(&t)[0][0] - 0.85).abs() < 1e-12);
/// ```
pub trait Belief<M: SearchHints>: Clone {
    /// Draw the root state of one simulation.
    fn sample<R: Rng + ?Sized>(&self, m: &M, rng: &mut R) -> M::State;
    /// Draw the `k` start states of a DESPOT search: by default `k` independent
    /// [`Belief::sample`]s; a weighted belief draws them systematically, as the reference's
    /// `ParticleBelief::Sample`.
    fn scenarios<R: Rng + ?Sized>(&self, m: &M, k: usize, rng: &mut R) -> Vec<M::State> {
        (0..k).map(|_| self.sample(m, rng)).collect()
    }
    /// Whether the search tree must keep the states its simulations pass through (POMCP's
    /// filtering takes the tree child's particles).
    fn keeps_particles(&self) -> bool;
    /// Take in the real action `a` and observation `o`; `child` holds the tree child's
    /// particles when [`Belief::keeps_particles`].
    fn update<R: Rng + ?Sized>(
        &mut self,
        m: &M,
        a: ActionId,
        o: &M::Obs,
        child: Option<&[M::State]>,
        params: &Checked<SearchParams>,
        rng: &mut R,
    ) -> TrackInfo;
    /// `marginals[j][v]`: the probability the belief gives object `j` having value `v`.
    fn object_marginals(&self, m: &M) -> Vec<Vec<f64>>
    where
        M: ObjectFactored;
    /// A state of the belief, for its known part only (the same in every state of it), or
    /// `None` for an empty belief.
    fn known(&self) -> Option<&M::State>;
    /// The memory the belief holds, in bytes: the particle buffer, or the per-object tables
    /// and one state (heap and inline sizes; allocator overhead not counted).
    fn memory_bytes(&self) -> usize;
    /// Put all the belief on `s` (the Known baseline: the world is given in advance).
    fn pin(&mut self, m: &M, s: &M::State);
}

impl<M: SearchHints> Belief<M> for Particles<M::State>
where
    M::State: Clone,
{
    fn sample<R: Rng + ?Sized>(&self, _m: &M, rng: &mut R) -> M::State {
        Particles::sample(self, rng)
    }
    fn keeps_particles(&self) -> bool {
        true
    }
    fn update<R: Rng + ?Sized>(
        &mut self,
        m: &M,
        a: ActionId,
        o: &M::Obs,
        child: Option<&[M::State]>,
        params: &Checked<SearchParams>,
        rng: &mut R,
    ) -> TrackInfo {
        self.track(m, a, o, child, params, rng)
    }
    fn object_marginals(&self, m: &M) -> Vec<Vec<f64>>
    where
        M: ObjectFactored,
    {
        let w = 1.0 / self.states.len() as f64;
        weighted_marginals(m, self.states.iter().map(|s| (s, w)))
    }
    fn known(&self) -> Option<&M::State> {
        self.states.first()
    }
    fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>() + self.states.capacity() * std::mem::size_of::<M::State>()
    }
    fn pin(&mut self, _m: &M, s: &M::State) {
        let n = self.states.len().max(1);
        self.states = vec![s.clone(); n];
    }
}

impl<M: ObjectFactored> Belief<M> for ObjectBelief<M::State>
where
    M::State: Clone,
{
    fn sample<R: Rng + ?Sized>(&self, m: &M, rng: &mut R) -> M::State {
        ObjectBelief::sample(self, m, rng)
    }
    fn keeps_particles(&self) -> bool {
        false
    }
    fn update<R: Rng + ?Sized>(
        &mut self,
        m: &M,
        a: ActionId,
        o: &M::Obs,
        _child: Option<&[M::State]>,
        _params: &Checked<SearchParams>,
        _rng: &mut R,
    ) -> TrackInfo {
        self.track(m, a, o)
    }
    fn object_marginals(&self, _m: &M) -> Vec<Vec<f64>> {
        self.marginals.clone()
    }
    fn known(&self) -> Option<&M::State> {
        Some(&self.known)
    }
    fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + (self.marginals.iter())
                .map(|b| std::mem::size_of::<Vec<f64>>() + b.capacity() * 8)
                .sum::<usize>()
    }
    fn pin(&mut self, m: &M, s: &M::State) {
        self.known = s.clone();
        for (j, b) in self.marginals.iter_mut().enumerate() {
            b.iter_mut().for_each(|p| *p = 0.0);
            b[m.object_value(s, j)] = 1.0;
        }
    }
}

/// POMCP's belief: a bag of states.
#[derive(Debug, Clone)]
pub struct Particles<S> {
    /// The states.
    pub states: Vec<S>,
}

impl<S: Clone> Particles<S> {
    /// `n` states from the model's initial belief.
    pub fn initial<M: SearchHints<State = S>, R: Rng + ?Sized>(
        m: &M,
        n: usize,
        rng: &mut R,
    ) -> Self {
        Self {
            states: (0..n).map(|_| m.initial_state(rng)).collect(),
        }
    }

    /// A uniformly drawn particle.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> S {
        self.states[rng.random_range(0..self.states.len())].clone()
    }

    /// After the real `(a, o)`, under [`Deprivation::Reference`](super::Deprivation) (the
    /// default, Silver's): the tree child's particles (POMCP's filtering) plus the transforms
    /// of step 3 below, and nothing else; an empty result is reported as `exhausted`.
    ///
    /// Under [`Deprivation::Rescue`](super::Deprivation) (ours; `fill_to` unset):
    /// 1. take the tree child's particles;
    /// 2. if there are none (particle deprivation), draw up to
    ///    [`SearchParams::particle_count`] posterior samples by bounded rejection: propagate
    ///    previous particles through `a` and keep those that reproduce `o`; if still none, fall
    ///    back to the prediction that ignores `o` (the reference stops planning instead);
    /// 3. add [`SearchParams::transform_count`] transforms: a previous particle propagated
    ///    through `a`, then changed by the domain's perturbation, which keeps a change only as
    ///    often as it reproduces `o` ([`SearchHints::perturb`]); at most
    ///    [`SearchParams::transform_attempts`] tries per transform (the reference's 1000).
    ///
    /// With `fill_to = Some(n)` (ours): the child's particles are filled up to `n` by rejection
    /// sampling, then the fallback if none, then perturbations of the filtered particles up to
    /// `n` (a rejected one retried at most `4 n` times).
    pub fn track<M, R>(
        &mut self,
        m: &M,
        a: ActionId,
        o: &M::Obs,
        child: Option<&[S]>,
        p: &Checked<SearchParams>,
        rng: &mut R,
    ) -> TrackInfo
    where
        M: SearchHints<State = S>,
        R: Rng + ?Sized,
    {
        let mut info = TrackInfo::default();
        let previous = std::mem::take(&mut self.states);
        let mut next: Vec<S> = child.map(|c| c.to_vec()).unwrap_or_default();
        info.deprived = next.is_empty();
        if p.on_deprivation == super::Deprivation::Reference && p.fill_to.is_none() {
            // Silver's rule: the child's particles and the transforms, nothing else.
            add_transforms(m, &mut next, &previous, (a, o), p, rng);
            info.exhausted = next.is_empty();
            self.states = next;
            return info;
        }
        let want = match p.fill_to {
            Some(n) => n,
            None if info.deprived => p.particle_count(),
            None => 0,
        };
        let mut tries = 0;
        while next.len() < want && tries < p.rejection_tries && !previous.is_empty() {
            tries += 1;
            let s = &previous[rng.random_range(0..previous.len())];
            let st = m.step(s, a, rng);
            if st.obs == *o {
                next.push(st.next);
            }
        }
        if next.is_empty() {
            info.fallback = true;
            next = previous
                .iter()
                .take(want.max(1))
                .map(|s| m.step(s, a, rng).next)
                .collect();
            if next.is_empty() {
                next.push(m.initial_state(rng));
            }
        }
        match p.fill_to {
            Some(want) => fill_by_perturbation(m, &mut next, want, (a, o), rng),
            None => add_transforms(m, &mut next, &previous, (a, o), p, rng),
        }
        self.states = next;
        info
    }
}

/// `marginals[j][v]`: the total weight of the states whose object `j` has value `v`.
pub(crate) fn weighted_marginals<'a, M: ObjectFactored>(
    m: &M,
    states: impl Iterator<Item = (&'a M::State, f64)>,
) -> Vec<Vec<f64>>
where
    M::State: 'a,
{
    let mut out: Vec<Vec<f64>> = (0..m.num_objects())
        .map(|j| vec![0.0; m.object_domain(j)])
        .collect();
    for (s, w) in states {
        for (j, row) in out.iter_mut().enumerate() {
            row[m.object_value(s, j)] += w;
        }
    }
    out
}

/// Silver's transforms: [`SearchParams::transform_count`] previous particles propagated through
/// `a` and perturbed, each kept only as often as it reproduces `o`, with at most
/// [`SearchParams::transform_attempts`] tries per transform.
pub(crate) fn add_transforms<M: SearchHints, R: Rng + ?Sized>(
    m: &M,
    next: &mut Vec<M::State>,
    previous: &[M::State],
    (a, o): (ActionId, &M::Obs),
    p: &Checked<SearchParams>,
    rng: &mut R,
) {
    if !m.can_perturb() || previous.is_empty() {
        return;
    }
    let want = p.transform_count();
    let (mut added, mut attempts) = (0, 0);
    while added < want && attempts < p.transform_attempts() * want {
        attempts += 1;
        let s = &previous[rng.random_range(0..previous.len())];
        let moved = m.step(s, a, rng).next;
        if let Some(t) = m.perturb(&moved, (a, o), rng) {
            next.push(t);
            added += 1;
        }
    }
}

/// Perturbations of `next`'s states appended until it holds `want` (ours, `fill_to`); a rejected
/// perturbation (inconsistent with `o`) is retried, up to `4 want` times.
fn fill_by_perturbation<M: SearchHints, R: Rng + ?Sized>(
    m: &M,
    next: &mut Vec<M::State>,
    want: usize,
    (a, o): (ActionId, &M::Obs),
    rng: &mut R,
) {
    let (have, mut rejected) = (next.len(), 0);
    while next.len() < want {
        match m.perturb(&next[rng.random_range(0..have)], (a, o), rng) {
            Some(s) => next.push(s),
            None if m.can_perturb() && rejected < 4 * want => rejected += 1,
            None => break,
        }
    }
}

/// OO-POMCP's belief: the known part of the state and one exact distribution per object.
#[derive(Debug, Clone)]
pub struct ObjectBelief<S> {
    /// A state whose known part is current (its object values are placeholders).
    pub known: S,
    /// `marginals[j][v]`: the probability that object `j` has value `v`.
    pub marginals: Vec<Vec<f64>>,
}

impl<S: Clone> ObjectBelief<S> {
    /// The model's prior, with the known part taken from an initial state.
    pub fn initial<M: ObjectFactored<State = S>, R: Rng + ?Sized>(m: &M, rng: &mut R) -> Self {
        Self {
            known: m.initial_state(rng),
            marginals: (0..m.num_objects()).map(|j| m.object_prior(j)).collect(),
        }
    }

    /// A state drawn object by object.
    pub fn sample<M: ObjectFactored<State = S>, R: Rng + ?Sized>(&self, m: &M, rng: &mut R) -> S {
        let mut s = self.known.clone();
        for (j, b) in self.marginals.iter().enumerate() {
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut v = b.len() - 1;
            for (k, p) in b.iter().enumerate() {
                acc += p;
                if u < acc {
                    v = k;
                    break;
                }
            }
            s = m.with_object(&s, j, v);
        }
        s
    }

    /// Eq. (1) per object: `b'_j(v') ∝ O_j(o | v', a) sum_v T_j(v' | v, a) b_j(v)`. Linear in
    /// the number of objects. An observation impossible under an object's prediction keeps
    /// that prediction and is reported as deprived.
    pub fn track<M: ObjectFactored<State = S>>(
        &mut self,
        m: &M,
        a: ActionId,
        o: &M::Obs,
    ) -> TrackInfo {
        let mut info = TrackInfo::default();
        let next_known = m.known_step(&self.known, a);
        for j in 0..self.marginals.len() {
            let b = &self.marginals[j];
            let mut pred = vec![0.0; b.len()];
            for (v, &p) in b.iter().enumerate() {
                if p > 0.0 {
                    for (v2, t) in m.object_transition(&self.known, a, j, v) {
                        pred[v2] += p * t;
                    }
                }
            }
            let post: Vec<f64> = pred
                .iter()
                .enumerate()
                .map(|(v, p)| p * m.object_likelihood(&next_known, a, o, j, v))
                .collect();
            let z: f64 = post.iter().sum();
            self.marginals[j] = if z > 0.0 {
                post.iter().map(|p| p / z).collect()
            } else {
                info.deprived = true;
                pred
            };
        }
        self.known = next_known;
        info
    }
}
