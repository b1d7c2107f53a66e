//! # A weighted particle filter for POMCP (ours, not the reference's)
//!
//! Silver's POMCP keeps its belief in the search tree: after the real `(a, o)` the belief is
//! the particles that simulations left in the tree child `(a, o)`, an exact-match rejection
//! filter. On joint readings over many objects no particle reproduces the reading, and the
//! belief runs out ([`super::Deprivation`]). [`Weighted`] is the bootstrap / SIR filter a
//! reviewer would ask for today (Gordon et al. 1993; ParticleFilters.jl's `BootstrapFilter`):
//!
//! 1. every particle is propagated through `a` by the model and its weight multiplied by the
//!    reading's likelihood `P(o | s', a)`, the product of the per-object factors
//!    ([`ObjectFactored::object_likelihood`]; a model without them has no weighted filter);
//! 2. if the effective sample size `1 / sum w_i^2` of the normalised weights falls below
//!    `ess_threshold x` the set's size, it is resampled to the particle budget
//!    ([`SearchParams::particle_count`]) by systematic resampling;
//! 3. a zero total weight (no particle can have produced `o`) never divides: it is a
//!    deprivation, and the belief is the reference's [`SearchParams::transform_count`]
//!    transforms alone (previous particles propagated and perturbed, kept only as often as
//!    they reproduce `o`), at equal weights; if there are none, the run's
//!    [`super::Deprivation`] rule decides: `reference` ends the search (the agent plays its
//!    rollout policy), `rescue` keeps the prediction that ignores `o` (a fallback).
//!
//! DESPOT keeps the same filter, with the reference's threshold of one half and its start
//! ([`Weighted::prior`]: the prior's support enumerated where it is small).
//!
//! The transforms are used only there. Added at every resampling at the resampled weight,
//! they bias the filter away from the Bayes posterior, since a perturbation is not a draw
//! from it: on RS(5,4), 20 random legal steps, 24 seeds, the marginal total variation at
//! 10,000 particles was 0.0108 ± 0.0032 with them and 0.0008 ± 0.0002 without
//! (`tests/weighted_filter.rs`). The particle budget is the exact filter's.
//!
//! Where it departs from Silver's tree filter: the tree keeps no particles
//! ([`Belief::keeps_particles`] is false), each simulation draws its root state from the
//! weighted set by weight, and the belief after a step does not depend on which simulations
//! happened to pass through the child.
//!
//! ## References
//! - Gordon, Salmond, Smith (1993), *Novel approach to nonlinear/non-Gaussian Bayesian state
//!   estimation*, IEE Proceedings F.
//! - Kitagawa (1996), *Monte Carlo filter and smoother for non-Gaussian nonlinear state space
//!   models* (systematic resampling).

use super::belief::{add_transforms, weighted_marginals, Belief, TrackInfo};
use super::{Deprivation, SearchParams};
use crate::model::{ActionId, ObjectFactored, SearchHints};
use crate::params::Checked;
use rand::distr::weighted::WeightedIndex;
use rand::distr::Distribution;
use rand::seq::SliceRandom;
use rand::{Rng, RngExt};

/// POMCP's belief under `--filter weighted`: states and their normalised weights.
#[derive(Debug, Clone)]
pub struct Weighted<S> {
    /// The states.
    pub states: Vec<S>,
    /// Their weights, summing to 1 (empty when the belief is).
    pub weights: Vec<f64>,
    /// The draw by weight; `None` while the weights are equal.
    index: Option<WeightedIndex<f64>>,
    /// The count a resampling draws: the particle count it started with.
    budget: usize,
}

/// The largest prior support [`Weighted::prior`] enumerates (`2^16` states).
pub const ENUMERATED_PRIOR: usize = 1 << 16;

/// The particles [`Weighted::prior`] splits an enumerated prior into, at least: the reference
/// doubles its initial particle set while twice its size is below 5,000.
pub const SPLIT_TO: usize = 2500;

impl<S: Clone> Weighted<S> {
    /// `n` equally weighted states from the model's initial belief.
    pub fn initial<M: SearchHints<State = S>, R: Rng + ?Sized>(
        m: &M,
        n: usize,
        rng: &mut R,
    ) -> Self {
        Self::equal((0..n).map(|_| m.initial_state(rng)).collect())
    }

    /// DESPOT's belief at the model's prior, as the reference's `ParticleBelief` starts on
    /// Rock Sample and Tiger: every state of the prior's support at its prior weight, when
    /// the support (the product of the objects' supports, the known part being the one
    /// [`crate::model::Pomdp::initial_state`] gives) has at most [`ENUMERATED_PRIOR`] states;
    /// copied, at a share of the weight, until there are at least [`SPLIT_TO`] particles (the
    /// reference's split, so that resampling keeps more of the support). A larger support gets
    /// `n` equally weighted draws, as [`Weighted::initial`].
    /// ```
    /// use rademacher::domains::tiger::Tiger;
    /// use rademacher::planner::weighted::Weighted;
    /// use rademacher::rng::{stream, Purpose};
    ///
    /// let b = Weighted::prior(&Tiger::default(), 1000, &mut stream(1, Purpose::Planner, &[]));
    /// assert_eq!(b.states.len(), 4096); // 2 states, doubled while 2 n < 5000
    /// assert!(b.weights.iter().all(|&w| w == 1.0 / 4096.0));
    /// ```
    pub fn prior<M, R>(m: &M, n: usize, rng: &mut R) -> Self
    where
        M: ObjectFactored<State = S>,
        R: Rng + ?Sized,
    {
        let priors: Vec<Vec<(usize, f64)>> = (0..m.num_objects())
            .map(|j| {
                (m.object_prior(j).into_iter().enumerate())
                    .filter(|x| x.1 > 0.0)
                    .collect()
            })
            .collect();
        let support = (priors.iter()).try_fold(1usize, |acc, p| {
            acc.checked_mul(p.len()).filter(|&x| x <= ENUMERATED_PRIOR)
        });
        if support.is_none_or(|x| x == 0) {
            return Self::initial(m, n, rng);
        }
        let mut states = vec![m.initial_state(rng)];
        let mut weights = vec![1.0];
        for (j, p) in priors.iter().enumerate() {
            let (mut s2, mut w2) = (Vec::new(), Vec::new());
            for (s, w) in states.iter().zip(&weights) {
                for &(v, q) in p {
                    s2.push(m.with_object(s, j, v));
                    w2.push(w * q);
                }
            }
            (states, weights) = (s2, w2);
        }
        let mut copies = 1;
        while 2 * copies * states.len() < 2 * SPLIT_TO {
            copies *= 2;
        }
        let total: f64 = weights.iter().sum();
        let share = 1.0 / (total * copies as f64);
        let states: Vec<S> = (0..copies).flat_map(|_| states.iter().cloned()).collect();
        let weights: Vec<f64> = (0..copies)
            .flat_map(|_| weights.iter().map(|w| w * share))
            .collect();
        let equal = weights.iter().all(|&w| w == weights[0]);
        Self {
            index: if equal {
                None
            } else {
                WeightedIndex::new(&weights).ok()
            },
            budget: states.len(),
            states,
            weights,
        }
    }

    fn equal(states: Vec<S>) -> Self {
        let w = 1.0 / states.len().max(1) as f64;
        Self {
            weights: vec![w; states.len()],
            budget: states.len(),
            states,
            index: None,
        }
    }

    /// [`Self::equal`] that keeps this belief's resampling count.
    fn equal_keeping(&self, states: Vec<S>) -> Self {
        Self {
            budget: self.budget,
            ..Self::equal(states)
        }
    }

    /// The effective sample size `1 / sum w_i^2` (0 for an empty belief).
    pub fn effective_size(&self) -> f64 {
        let s: f64 = self.weights.iter().map(|w| w * w).sum();
        if s > 0.0 {
            1.0 / s
        } else {
            0.0
        }
    }

    /// One update by the real `(a, o)` (module notes, steps 1 to 3).
    pub fn track<M, R>(
        &mut self,
        m: &M,
        a: ActionId,
        o: &M::Obs,
        p: &Checked<SearchParams>,
        rng: &mut R,
    ) -> TrackInfo
    where
        M: ObjectFactored<State = S>,
        R: Rng + ?Sized,
    {
        let mut info = TrackInfo::default();
        let previous = std::mem::take(&mut self.states);
        let mut next = Vec::with_capacity(previous.len());
        let mut weights = Vec::with_capacity(previous.len());
        for (s, &w) in previous.iter().zip(&self.weights) {
            let s2 = m.step(s, a, rng).next;
            weights.push(w * likelihood(m, a, &s2, o));
            next.push(s2);
        }
        let total: f64 = weights.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            info.deprived = true;
            let mut fresh = Vec::new();
            add_transforms(m, &mut fresh, &previous, (a, o), p, rng);
            if fresh.is_empty() {
                match p.on_deprivation {
                    Deprivation::Reference => info.exhausted = true,
                    Deprivation::Rescue => {
                        info.fallback = true;
                        fresh = next;
                    }
                }
            }
            *self = self.equal_keeping(fresh);
            return info;
        }
        weights.iter_mut().for_each(|w| *w /= total);
        self.states = next;
        self.weights = weights;
        // DESPOT's filter (no `--filter` of its own) resamples below half, as the reference's.
        let threshold = (p.filter.ess_threshold()).unwrap_or(super::Filter::ESS_THRESHOLD);
        if self.effective_size() < threshold * self.states.len() as f64 {
            *self = self.equal_keeping(systematic(&self.states, &self.weights, self.budget, rng));
            info.resampled = true;
        } else {
            self.index = WeightedIndex::new(&self.weights).ok();
        }
        info
    }
}

/// `P(o | s', a)` as the product of the per-object factors (a factor that depends on the
/// known part alone is the same for every particle, so it cancels in the normalisation).
fn likelihood<M: ObjectFactored>(m: &M, a: ActionId, next: &M::State, o: &M::Obs) -> f64 {
    (0..m.num_objects())
        .map(|j| m.object_likelihood(next, a, o, j, m.object_value(next, j)))
        .product()
}

/// `n` draws from `states` by the normalised `weights`, with one uniform offset and the
/// points `(u + k) / n` (systematic resampling: every state with weight `w` is drawn
/// `floor(n w)` or `ceil(n w)` times).
pub fn systematic<S: Clone, R: Rng + ?Sized>(
    states: &[S],
    weights: &[f64],
    n: usize,
    rng: &mut R,
) -> Vec<S> {
    let mut out = Vec::with_capacity(n);
    if states.is_empty() {
        return out;
    }
    let step = 1.0 / n as f64;
    let mut u = rng.random::<f64>() * step;
    let (mut i, mut acc) = (0, weights[0]);
    for _ in 0..n {
        while u >= acc && i + 1 < states.len() {
            i += 1;
            acc += weights[i];
        }
        out.push(states[i].clone());
        u += step;
    }
    out
}

impl<M: ObjectFactored> Belief<M> for Weighted<M::State>
where
    M::State: Clone,
{
    fn sample<R: Rng + ?Sized>(&self, _m: &M, rng: &mut R) -> M::State {
        let i = match &self.index {
            Some(ix) => ix.sample(rng),
            None => rng.random_range(0..self.states.len()),
        };
        self.states[i].clone()
    }
    /// The reference's `ParticleBelief::Sample`: `k` systematic draws by weight, shuffled.
    fn scenarios<R: Rng + ?Sized>(&self, _m: &M, k: usize, rng: &mut R) -> Vec<M::State> {
        let mut out = systematic(&self.states, &self.weights, k, rng);
        out.shuffle(rng);
        out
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
        params: &Checked<SearchParams>,
        rng: &mut R,
    ) -> TrackInfo {
        self.track(m, a, o, params, rng)
    }
    fn object_marginals(&self, m: &M) -> Vec<Vec<f64>> {
        weighted_marginals(m, self.states.iter().zip(self.weights.iter().copied()))
    }
    fn known(&self) -> Option<&M::State> {
        self.states.first()
    }
    fn memory_bytes(&self) -> usize {
        // The draw by weight holds a cumulative copy of the weights.
        std::mem::size_of::<Self>()
            + self.states.capacity() * std::mem::size_of::<M::State>()
            + self.weights.capacity() * 8 * if self.index.is_some() { 2 } else { 1 }
    }
    fn pin(&mut self, _m: &M, s: &M::State) {
        *self = Self::equal(vec![s.clone(); self.states.len().max(1)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Purpose};

    /// Oracle: each state is drawn floor(n w) or ceil(n w) times, and n in all.
    #[test]
    fn systematic_draws_each_state_within_one_of_n_w() {
        let w = [0.05, 0.0, 0.5, 0.125, 0.325];
        let states: Vec<usize> = (0..w.len()).collect();
        let mut rng = stream(7, Purpose::Validation, &[]);
        for n in [1, 3, 8, 40, 1000] {
            for _ in 0..50 {
                let out = systematic(&states, &w, n, &mut rng);
                assert_eq!(out.len(), n);
                for (i, &wi) in w.iter().enumerate() {
                    let c = out.iter().filter(|&&s| s == i).count() as f64;
                    let e = n as f64 * wi;
                    assert!(
                        c >= e.floor() - 1e-9 && c <= e.ceil() + 1e-9,
                        "n {n}: state {i} drawn {c} times, n w = {e}"
                    );
                }
            }
        }
    }
}
