//! Silver's smart knowledge for Rock Sample: the per-rock evidence and the preferred moves.

use super::*;
use crate::model::ObjectHints;

/// What Silver's smart knowledge keeps of one rock's readings (history only).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RockEvidence {
    /// Good readings minus bad ones.
    pub net: i32,
    /// Readings so far.
    pub readings: i32,
    /// Whether it was read at distance 0, where a check is exact.
    pub certain: bool,
}

/// The history summary of smart knowledge: one [`RockEvidence`] per rock (collected rocks are
/// in the known part).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RockSummary(pub Vec<RockEvidence>);

impl ObjectHints for RockSample {
    type Summary = RockSummary;

    /// A check of one rock concerns the group holding it; a joint check's bits split by rock.
    fn group_reading(&self, a: ActionId, group: &[usize], o: &u64) -> Option<u64> {
        let Some(range) = self.checked(a) else {
            return Some(0);
        };
        Some(if self.joint {
            let mask: u64 = group.iter().map(|&j| 1u64 << j).sum();
            if *o & JOINT_READING == 0 {
                0
            } else {
                JOINT_READING | (*o & mask)
            }
        } else if group.contains(&range.start) {
            *o
        } else {
            0
        })
    }

    /// The reference's default: go east to the exit.
    fn despot_lower_bound(&self, r: &Robot, _values: &[Value]) -> Option<(ActionId, f64)> {
        Some((EAST, self.east_value(r)))
    }
    /// The reference's default: the fully observable MDP's value.
    fn despot_upper_bound(&self, r: &Robot, values: &[Value]) -> Option<f64> {
        Some(self.mdp_value(r, Self::good_mask(values)))
    }

    fn initial_summary(&self) -> RockSummary {
        RockSummary(vec![RockEvidence::default(); self.rocks.len()])
    }
    fn update_summary(&self, k: &mut RockSummary, a: ActionId, o: &u64, next: &Robot) {
        for i in self.checked(a).filter(|_| *o != 0).into_iter().flatten() {
            let good = if self.joint { o >> i & 1 == 1 } else { *o == 1 };
            let e = &mut k.0[i];
            e.net += if good { 1 } else { -1 };
            e.readings += 1;
            e.certain |= self.accuracy[self.cell(next)][i] >= 1.0;
        }
    }
    /// Silver's smart moves, from the history only: sample a rock with more good than bad
    /// readings; go east once every remaining rock looks bad; else move only towards rocks not
    /// known bad, and check uncertain rocks (|net| < 2, under 5 readings, not certain; Joint
    /// RS: its one check while any rock is uncertain).
    fn preferred_actions(
        &self,
        k: &RockSummary,
        r: &Robot,
        legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        out.clear();
        let rock = |i: usize| k.0[i];
        if legal.contains(&SAMPLE) && self.rock_here(r).is_some_and(|i| rock(i).net > 0) {
            return out.push(SAMPLE);
        }
        let open = || (0..self.rocks.len()).filter(|i| r.collected >> i & 1 == 0);
        // Directions towards rocks not known bad; none at all means every rock left looks bad.
        let (mut any, mut n, mut e, mut s, mut w) = (false, false, false, false, false);
        for i in open().filter(|&i| rock(i).net >= 0) {
            let (x, y) = self.rocks[i];
            (any, n, e, s, w) = (true, n || y > r.y, e || x > r.x, s || y < r.y, w || x < r.x);
        }
        if !any {
            return out.push(EAST);
        }
        for (go, a) in [(n, NORTH), (e, EAST), (s, SOUTH), (w, WEST)] {
            if go && legal.contains(&a) {
                out.push(a);
            }
        }
        let uncertain = |i: usize| {
            let e = rock(i);
            e.net.abs() < 2 && e.readings < 5 && !e.certain
        };
        for i in open().filter(|&i| uncertain(i)) {
            if self.joint {
                return out.push(CHECK);
            }
            out.push(CHECK + i);
        }
    }
    fn can_perturb(&self) -> bool {
        true
    }
    /// Flip one rock's quality.
    fn perturb<R: Rng + ?Sized>(&self, values: &mut [Value], rng: &mut R) -> bool {
        values[rng.random_range(0..values.len())] ^= 1;
        true
    }
}
