//! # Training sets
//!
//! `T_{i,a}` holds `k` samples of factor `i` under root action `a`: each draws `c ~ b_i` (the
//! factor's prior), then `(c', o_0, r)` from the factor's model. This is the
//! law-of-total-expectation form of the paper's Eq. (8).

use crate::model::{ActionId, Generative};
use crate::rng::{stream, Purpose};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// One sample `x = (c, r, o_0, c')`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample<S, O> {
    /// The state `c ~ b_i`.
    pub state: S,
    /// The realised reward `r`.
    pub reward: f64,
    /// The root observation `o_0`.
    pub obs: O,
    /// The next state `c'`.
    pub next: S,
}

/// The training set of one factor and root action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingSet<S, O> {
    /// Factor index `i`.
    pub factor: usize,
    /// Root action `a`.
    pub action: ActionId,
    /// The `k` samples.
    pub samples: Vec<Sample<S, O>>,
}

impl<S, O> TrainingSet<S, O> {
    /// `k`.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
}

/// Draw `k` samples of factor model `m` under action `a`.
pub fn draw_training_set<M: Generative, R: Rng + ?Sized>(
    m: &M,
    factor: usize,
    action: ActionId,
    k: usize,
    rng: &mut R,
) -> TrainingSet<M::State, M::Obs> {
    let samples = (0..k)
        .map(|_| {
            let state = m.initial_state(rng);
            let step = m.step(&state, action, rng);
            Sample {
                state,
                reward: step.reward,
                obs: step.obs,
                next: step.next,
            }
        })
        .collect();
    TrainingSet {
        factor,
        action,
        samples,
    }
}

/// The coordinates that key every random stream of one training set (its samples, signs and
/// trees): three that name the unit, in the driver's own terms, then the factor and the root
/// action. Runs name a set by its key so that it can be regenerated exactly (for
/// `--export-samples`, resuming, or another tool).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct UnitKey {
    /// The unit: estimate's `(instance, partition key, horizon)`; validate's `(partition key,
    /// n, trial)`; the joint forms' `(partition key, n, horizon)`.
    pub unit: [u64; 3],
    /// The factor `i`, or a tag for the product of every factor (the joint forms use
    /// `u64::MAX`) and for other draws.
    pub factor: u64,
    /// The root action.
    pub action: ActionId,
}

impl UnitKey {
    /// The key of `unit`, factor (or tag) `factor` and root action `action`.
    pub const fn new(unit: [u64; 3], factor: u64, action: ActionId) -> Self {
        Self {
            unit,
            factor,
            action,
        }
    }
    /// The five coordinates the streams are seeded from.
    pub fn coords(&self) -> [u64; 5] {
        let [a, b, c] = self.unit;
        [a, b, c, self.factor, self.action as u64]
    }
    /// The key of five coordinates (as a samples file records them).
    pub fn from_coords(c: [u64; 5]) -> Self {
        Self::new([c[0], c[1], c[2]], c[3], c[4] as ActionId)
    }
}

/// The training set of `key`'s factor and action, drawn from the stream `(seed, purpose, key)`.
pub fn keyed_training_set<M: Generative>(
    m: &M,
    seed: u64,
    purpose: Purpose,
    k: usize,
    key: &UnitKey,
) -> TrainingSet<M::State, M::Obs> {
    draw_training_set(
        m,
        key.factor as usize,
        key.action,
        k,
        &mut stream(seed, purpose, &key.coords()),
    )
}
