//! # Tiger (Kaelbling, Littman, Cassandra 1998)
//!
//! A tiger is behind the left or right door. `Listen` costs 1 and hears the tiger's side with
//! probability 0.85; opening the tiger's door costs 100, the other door pays 10, and either
//! opening resets the tiger uniformly (its observation is then a fair coin). Kept for tests and
//! a micro-benchmark; one object (the tiger's side), no known part.

use crate::model::{ActionId, Explicit, Generative, ObjectFactored, Pomdp, SearchHints, Step};
use rand::{Rng, RngExt};

/// `Listen`.
pub const LISTEN: ActionId = 0;
/// `OpenLeft`.
pub const OPEN_LEFT: ActionId = 1;
/// `OpenRight`.
pub const OPEN_RIGHT: ActionId = 2;

/// The Tiger problem. States and observations are 0 (left) and 1 (right).
#[derive(Debug, Clone)]
pub struct Tiger {
    /// Probability that listening hears the tiger's side.
    pub accuracy: f64,
    /// Discount.
    pub gamma: f64,
}

impl Default for Tiger {
    fn default() -> Self {
        Self {
            accuracy: 0.85,
            gamma: 0.95,
        }
    }
}

impl Pomdp for Tiger {
    type State = u8;
    type Obs = u8;
    fn num_actions(&self) -> usize {
        3
    }
    fn discount(&self) -> f64 {
        self.gamma
    }
    fn action_name(&self, a: ActionId) -> String {
        ["Listen", "OpenLeft", "OpenRight"][a].into()
    }
}

impl Tiger {
    /// The optimal expected discounted return from the uniform belief over `steps` steps (or
    /// the infinite horizon, to convergence), by value iteration on a grid of `grid + 1`
    /// beliefs with linear interpolation. The reference for planners on Tiger.
    pub fn optimal_value(&self, steps: Option<usize>, grid: usize) -> f64 {
        let n = grid.max(2);
        let b: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect(); // P(tiger left)
        let interp = |v: &[f64], x: f64| {
            let t = (x.clamp(0.0, 1.0) * n as f64).min(n as f64 - 1e-12);
            let i = t.floor() as usize;
            let f = t - i as f64;
            v[i] * (1.0 - f) + v[(i + 1).min(n)] * f
        };
        let (acc, g) = (self.accuracy, self.gamma);
        let mut v = vec![0.0; n + 1];
        let max_iter = steps.unwrap_or(100_000);
        for _ in 0..max_iter {
            let reset = interp(&v, 0.5);
            let next: Vec<f64> = b
                .iter()
                .map(|&p| {
                    let hl = p * acc + (1.0 - p) * (1.0 - acc);
                    let hr = 1.0 - hl;
                    let listen = -1.0
                        + g * (hl * interp(&v, p * acc / hl.max(1e-300))
                            + hr * interp(&v, p * (1.0 - acc) / hr.max(1e-300)));
                    let open_left = -100.0 * p + 10.0 * (1.0 - p) + g * reset;
                    let open_right = 10.0 * p - 100.0 * (1.0 - p) + g * reset;
                    listen.max(open_left).max(open_right)
                })
                .collect();
            let delta = next
                .iter()
                .zip(&v)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            v = next;
            if steps.is_none() && delta < 1e-10 {
                break;
            }
        }
        interp(&v, 0.5)
    }

    fn reward(s: u8, a: ActionId) -> f64 {
        match a {
            LISTEN => -1.0,
            OPEN_LEFT if s == 0 => -100.0,
            OPEN_RIGHT if s == 1 => -100.0,
            _ => 10.0,
        }
    }
}

impl Generative for Tiger {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> u8 {
        u8::from(rng.random_bool(0.5))
    }

    fn step<R: Rng + ?Sized>(&self, s: &u8, a: ActionId, rng: &mut R) -> Step<u8, u8> {
        let reward = Self::reward(*s, a);
        if a == LISTEN {
            let hear = if rng.random_bool(self.accuracy) {
                *s
            } else {
                1 - *s
            };
            Step {
                next: *s,
                obs: hear,
                reward,
            }
        } else {
            let next = u8::from(rng.random_bool(0.5));
            Step {
                next,
                obs: u8::from(rng.random_bool(0.5)),
                reward,
            }
        }
    }
}

impl SearchHints for Tiger {
    type Summary = ();

    fn reward_range(&self) -> Option<(f64, f64)> {
        Some(crate::model::Explicit::reward_bounds(self))
    }

    /// DESPOT's lower bound, the reference's default for Tiger (`TrivialParticleLowerBound`):
    /// listen for ever, `-1 / (1 - gamma)`.
    fn despot_lower_bound(&self, _s: &u8) -> Option<(ActionId, f64)> {
        Some((LISTEN, -1.0 / (1.0 - self.gamma)))
    }

    /// Smart knowledge (Silver's): listen.
    fn preferred_actions(&self, _k: &(), _s: &u8, _legal: &[ActionId], out: &mut Vec<ActionId>) {
        out.clear();
        out.push(LISTEN);
    }
    fn can_perturb(&self) -> bool {
        true
    }
    /// Move the tiger to the other door.
    fn perturb<R: Rng + ?Sized>(&self, s: &u8, _last: (ActionId, &u8), _rng: &mut R) -> Option<u8> {
        Some(1 - *s)
    }
}

impl Explicit for Tiger {
    fn expected_reward(&self, s: &u8, a: ActionId) -> f64 {
        Self::reward(*s, a)
    }
    fn transitions(&self, s: &u8, a: ActionId, out: &mut Vec<(u8, f64)>) {
        out.clear();
        if a == LISTEN {
            out.push((*s, 1.0));
        } else {
            out.extend([(0, 0.5), (1, 0.5)]);
        }
    }
    fn observations(&self, a: ActionId, next: &u8, out: &mut Vec<(u8, f64)>) {
        out.clear();
        if a == LISTEN {
            out.push((*next, self.accuracy));
            out.push((1 - *next, 1.0 - self.accuracy));
        } else {
            out.extend([(0, 0.5), (1, 0.5)]);
        }
        out.retain(|x| x.1 > 0.0);
    }
    fn observation_space(&self, _a: ActionId) -> Vec<u8> {
        vec![0, 1]
    }
    fn initial_distribution(&self, out: &mut Vec<(u8, f64)>) {
        out.clear();
        out.extend([(0, 0.5), (1, 0.5)]);
    }
    fn reward_bounds(&self) -> (f64, f64) {
        (-100.0, 10.0)
    }
}

impl ObjectFactored for Tiger {
    fn num_objects(&self) -> usize {
        1
    }
    fn object_domain(&self, _j: usize) -> usize {
        2
    }
    fn object_value(&self, s: &u8, _j: usize) -> usize {
        *s as usize
    }
    fn with_object(&self, _s: &u8, _j: usize, v: usize) -> u8 {
        v as u8
    }
    fn object_prior(&self, _j: usize) -> Vec<f64> {
        vec![0.5, 0.5]
    }
    fn object_transition(&self, _s: &u8, a: ActionId, _j: usize, v: usize) -> Vec<(usize, f64)> {
        if a == LISTEN {
            vec![(v, 1.0)]
        } else {
            vec![(0, 0.5), (1, 0.5)]
        }
    }
    fn object_likelihood(&self, _next: &u8, a: ActionId, o: &u8, _j: usize, v: usize) -> f64 {
        if a != LISTEN {
            0.5
        } else if *o as usize == v {
            self.accuracy
        } else {
            1.0 - self.accuracy
        }
    }
    fn known_step(&self, s: &u8, _a: ActionId) -> u8 {
        *s
    }
}
