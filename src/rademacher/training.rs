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

/// The training set of factor `c[3]` and action `c[4]` drawn from the stream `(seed, purpose,
/// c)`. Runs name a set by its coordinates so that it can be regenerated exactly (for
/// `--export-samples`, resuming, or another tool).
pub fn keyed_training_set<M: Generative>(
    m: &M,
    seed: u64,
    purpose: Purpose,
    k: usize,
    c: &[u64; 5],
) -> TrainingSet<M::State, M::Obs> {
    draw_training_set(
        m,
        c[3] as usize,
        c[4] as usize,
        k,
        &mut stream(seed, purpose, c),
    )
}
