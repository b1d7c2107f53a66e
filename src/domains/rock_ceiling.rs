//! # Rock Sample's full-information ceiling
//!
//! The expected discounted return of the best policy that is *told* every rock's quality at
//! the start, over an episode of `horizon` steps, averaged over the uniform prior on the rocks.
//! No policy of the POMDP (which has to find the qualities out) can beat it: an agent that
//! knows the rocks can follow any policy an agent that does not know them can. It holds for
//! Joint Rock Sample too, which differs only in its checks, and checks are worth nothing to
//! an agent that already knows.
//!
//! Computed exactly by backward induction over (cell, good rocks still on the grid): moves,
//! sampling a good rock (+10, it turns bad) and the east exit (+10, the end). Sampling a bad
//! rock (-10) and checks change nothing but the time, and with every continuation value
//! non-negative, spending a step on them never helps; the oracle test in
//! `tests/rock_ceiling.rs` checks this against an exhaustive search over every legal action
//! sequence of the real model on a small grid.

use super::rock_sample::RockSample;
use crate::error::{Error, Result};
use crate::model::object::ObjectDomain;

/// Most (cell, rock-set) pairs the induction tabulates (two `f64` tables of this length).
const MAX_TABLE: usize = 1 << 24;

/// `V_horizon(start, good)`: the best discounted return, in `horizon` steps from the start, of
/// an agent that knows the rocks in the bit set `good` are good (and the others bad).
/// Returns one value per `good` in `0..2^rocks`.
pub fn full_information_values(rs: &RockSample, horizon: usize) -> Result<Vec<f64>> {
    let m = rs.size();
    let n = rs.rocks().len();
    let cells = m * m;
    let sets = 1usize << n;
    if cells.saturating_mul(sets) > MAX_TABLE {
        return Err(Error::range(
            "rock sample ceiling table (cells x 2^rocks)",
            cells.saturating_mul(sets),
            format!("1..={MAX_TABLE}"),
        ));
    }
    let gamma = rs.discount();
    let rock_at = super::rock_layout::rock_index(m, rs.rocks());
    // v[set * cells + cell]: the value with `h` steps to go.
    let mut v = vec![0.0f64; cells * sets];
    let mut next = vec![0.0f64; cells * sets];
    for _ in 0..horizon {
        for set in 0..sets {
            let row = &v[set * cells..(set + 1) * cells];
            for cell in 0..cells {
                let (x, y) = (cell % m, cell / m);
                // East on the last column exits with +10 and ends the episode.
                let mut best = if x + 1 == m {
                    10.0
                } else {
                    gamma * row[cell + 1]
                };
                if y + 1 < m {
                    best = best.max(gamma * row[cell + m]);
                }
                if y > 0 {
                    best = best.max(gamma * row[cell - m]);
                }
                if x > 0 {
                    best = best.max(gamma * row[cell - 1]);
                }
                if let Some(i) = rock_at[cell].filter(|&i| set >> i & 1 == 1) {
                    let after = (set & !(1 << i)) * cells + cell;
                    best = best.max(10.0 + gamma * v[after]);
                }
                next[set * cells + cell] = best;
            }
        }
        std::mem::swap(&mut v, &mut next);
    }
    let start = rs.initial_known();
    let start = start.y as usize * m + start.x as usize;
    Ok((0..sets).map(|set| v[set * cells + start]).collect())
}

/// The ceiling: [`full_information_values`] averaged over the uniform prior on the rocks.
pub fn full_information_ceiling(rs: &RockSample, horizon: usize) -> Result<f64> {
    let v = full_information_values(rs, horizon)?;
    Ok(v.iter().sum::<f64>() / v.len() as f64)
}
