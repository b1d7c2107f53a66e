//! DESPOT's bounds on Rock Sample, as the reference's defaults (AdaCompNUS/despot,
//! `base_rock_sample.cpp`): below, the value of going east to the exit
//! (`RockSampleEastScenarioLowerBound`); above, the value of the fully observable MDP, which
//! knows every rock (`RockSampleMDPParticleUpperBound`).
//!
//! The reference finds the MDP's values by value iteration over every state. Here they are
//! exact by dynamic programming over the good rocks left: in the MDP the robot's moves are
//! deterministic and free, so from a cell it either heads for the exit (`10 gamma^(m-1-x)`) or
//! walks the Manhattan distance to a good rock and samples it. The values at the rock cells,
//! `2^n n` numbers, are computed once per discount, smaller sets of rocks first.

use super::*;

/// `values[mask * n + i]`: the MDP's optimal value with the robot on rock `i`'s cell and the
/// good rocks `mask` left; `pow[d]`: `gamma^d` for every distance on the grid.
/// `cells[cell << n | mask]`: the same at every cell, where that table has at most
/// [`CELL_TABLE`] entries (else each value is worked out from `values` when asked, in time
/// linear in the rocks).
#[derive(Debug, Clone, Default)]
pub(super) struct MdpTable {
    values: Vec<f64>,
    pow: Vec<f64>,
    cells: Vec<f64>,
}

/// The most entries of the per-cell table (32 MiB of values): RS(11,11) has 247,808.
const CELL_TABLE: usize = 1 << 22;

impl RockSample {
    /// The value of going east from `r` to the exit: `10 gamma^(m-1-x)` (0 once exited).
    pub fn east_value(&self, r: &Robot) -> f64 {
        if r.exited {
            return 0.0;
        }
        10.0 * self.table().pow[self.size - 1 - r.x as usize]
    }

    fn table(&self) -> &MdpTable {
        self.mdp.get_or_init(|| self.mdp_table())
    }

    /// The fully observable MDP's optimal value at robot `r` with the good rocks `good` (bit
    /// `i` for rock `i`; sampled rocks are bad): an upper bound on every policy's value there.
    pub fn mdp_value(&self, r: &Robot, good: u32) -> f64 {
        if r.exited {
            return 0.0;
        }
        let t = self.table();
        if !t.cells.is_empty() {
            return t.cells[self.cell(r) << self.rocks.len() | good as usize];
        }
        self.value_from((r.x, r.y), good, &t.values, &t.pow)
    }

    /// `V(cell, mask)` from the rock-cell values of the smaller masks.
    fn value_from(&self, (x, y): (u8, u8), mask: u32, table: &[f64], pow: &[f64]) -> f64 {
        let n = self.rocks.len();
        let g = self.gamma;
        let mut best = 10.0 * pow[self.size - 1 - x as usize];
        let mut left = mask;
        while left != 0 {
            let j = left.trailing_zeros() as usize;
            left &= left - 1;
            let (rx, ry) = self.rocks[j];
            let d = x.abs_diff(rx) as usize + y.abs_diff(ry) as usize;
            let rest = mask & !(1 << j);
            let v = pow[d] * (10.0 + g * table[rest as usize * n + j]);
            best = best.max(v);
        }
        best
    }

    fn mdp_table(&self) -> MdpTable {
        let n = self.rocks.len();
        let pow: Vec<f64> = (0..2 * self.size)
            .map(|d| self.gamma.powi(d as i32))
            .collect();
        let mut values = vec![0.0; (1usize << n) * n];
        for mask in 0..(1u32 << n) {
            for i in 0..n {
                values[mask as usize * n + i] = self.value_from(self.rocks[i], mask, &values, &pow);
            }
        }
        let m = self.size;
        let cells = if (m * m) << n <= CELL_TABLE {
            let mut cells = vec![0.0; (m * m) << n];
            for y in 0..m {
                for x in 0..m {
                    for mask in 0..(1u32 << n) {
                        cells[(y * m + x) << n | mask as usize] =
                            self.value_from((x as u8, y as u8), mask, &values, &pow);
                    }
                }
            }
            cells
        } else {
            Vec::new()
        };
        MdpTable { values, pow, cells }
    }

    /// The good rocks of `values` as a bit set.
    pub(super) fn good_mask(values: &[Value]) -> u32 {
        (values.iter().enumerate()).fold(0, |m, (i, &v)| m | (u32::from(v != 0) << i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Generative, Pomdp, SearchHints};
    use crate::rng::{stream, Purpose};

    /// Value iteration over every state of the fully observable MDP, as the reference does,
    /// on a small layout: the table must agree with it.
    #[test]
    fn the_mdp_table_agrees_with_value_iteration_over_every_state() {
        let mut rs = RockSample::new(4, 3, false, 5).unwrap();
        rs.set_gamma(0.9).unwrap();
        let (m, n) = (rs.size(), rs.rocks().len());
        let idx = |x: usize, y: usize, mask: usize| (y * m + x) * (1 << n) + mask;
        let mut v: Vec<f64> = vec![0.0; m * m * (1 << n)];
        for _ in 0..2000 {
            let mut next = v.clone();
            for y in 0..m {
                for x in 0..m {
                    for mask in 0..1usize << n {
                        let stay = v[idx(x, y, mask)];
                        let mut best: f64 = if x + 1 == m {
                            10.0
                        } else {
                            0.9 * v[idx(x + 1, y, mask)]
                        };
                        if y + 1 < m {
                            best = best.max(0.9 * v[idx(x, y + 1, mask)]);
                        }
                        if y > 0 {
                            best = best.max(0.9 * v[idx(x, y - 1, mask)]);
                        }
                        if x > 0 {
                            best = best.max(0.9 * v[idx(x - 1, y, mask)]);
                        }
                        // A check: nothing changes.
                        best = best.max(0.9 * stay);
                        if let Some(i) = rs.rocks().iter().position(|&c| c == (x as u8, y as u8)) {
                            let r = if mask >> i & 1 == 1 { 10.0 } else { -10.0 };
                            best = best.max(r + 0.9 * v[idx(x, y, mask & !(1 << i))]);
                        }
                        next[idx(x, y, mask)] = best;
                    }
                }
            }
            v = next;
        }
        for y in 0..m {
            for x in 0..m {
                for mask in 0..1u32 << n {
                    let r = Robot {
                        x: x as u8,
                        y: y as u8,
                        exited: false,
                        collected: 0,
                    };
                    let got = rs.mdp_value(&r, mask);
                    let want = v[idx(x, y, mask as usize)];
                    // The per-cell table and the value worked out when asked agree.
                    let t = rs.table();
                    let direct = rs.value_from((x as u8, y as u8), mask, &t.values, &t.pow);
                    assert_eq!(got, direct);
                    assert!(
                        (got - want).abs() < 1e-9,
                        "({x},{y}) {mask:b}: {got} vs {want}"
                    );
                }
            }
        }
    }

    /// The east bound is the return of going east, played on the model; the MDP bound is above
    /// it and above the return of any sequence of actions, checked on random ones.
    #[test]
    fn the_east_value_is_played_and_the_mdp_value_bounds_every_run() {
        let jm = RockSample::new(5, 4, false, 3).unwrap().joint_model();
        let g = jm.discount();
        let mut rng = stream(1, Purpose::Planner, &[7]);
        for _ in 0..200 {
            let s0 = jm.initial_state(&mut rng);
            let (a, low) = jm.despot_lower_bound(&s0).unwrap();
            assert_eq!(a, EAST);
            let high = jm.despot_upper_bound(&s0).unwrap();
            let (mut s, mut ret, mut disc) = (s0, 0.0, 1.0);
            while !jm.is_terminal(&s) {
                let step = jm.step(&s, EAST, &mut rng);
                ret += disc * step.reward;
                disc *= g;
                s = step.next;
            }
            assert!((ret - low).abs() < 1e-12, "east: {ret} vs {low}");
            assert!(high >= low);
            // Random legal runs never beat the MDP's value.
            let mut legal = Vec::new();
            for _ in 0..20 {
                let (mut s, mut ret, mut disc) = (s0, 0.0, 1.0);
                for _ in 0..200 {
                    if jm.is_terminal(&s) {
                        break;
                    }
                    jm.legal_actions(&s, &mut legal);
                    let a = legal[rng.random_range(0..legal.len())];
                    let step = jm.step(&s, a, &mut rng);
                    ret += disc * step.reward;
                    disc *= g;
                    s = step.next;
                }
                assert!(ret <= high + 1e-9, "a run got {ret} above the MDP's {high}");
            }
        }
    }
}
