//! # Rock Sample RS(m, n) and Joint Rock Sample (Smith and Simmons 2004)
//!
//! A robot on an `m x m` grid knows its cell; `n` rocks are good or bad, uniformly and
//! independently. Actions: North, East, South, West, Sample, and `Check(i)` per rock (Joint
//! RS: one `CheckAll` that reads every rock, each with its own accuracy, as a vector).
//! - Moving east off the grid pays +10 and ends the episode. Sampling a good rock pays +10
//!   and turns it bad; a bad rock pays -10.
//! - As in Silver's `rocksample.cpp` (`ROCKSAMPLE::Step`): a move off the north, south or
//!   west edge leaves the robot in place and pays -100; a Sample where there is no rock, or
//!   on a rock already sampled, pays -100. Legal and smart knowledge never offer these
//!   actions (as the reference's `GenerateLegal`), so only pure knowledge meets them.
//! - A check reads correctly with probability `(1 + 2^(-d/20)) / 2` at Euclidean distance `d`.
//! - `gamma = 0.95`; RS(7,8) and RS(11,11) use the standard layouts, other sizes a seeded one.
//! - Smart knowledge ([`crate::model::ObjectHints::preferred_actions`]) reads a per-rock history summary,
//!   [`RockSummary`].
//!
//! Stated once as an [`ObjectDomain`]: the rocks are the objects (0 bad, 1 good); the robot's
//! cell and whether it has exited are the known part ([`RockSample::joint_model`] is the
//! planners' model). **`M_C`**: factor `i` holds the robot and its own rocks; sampling one
//! pays its +10 or -10 to factor `i` alone, the exit's +10 is split evenly, and a check of a
//! rock outside the factor gives no reading there (a joint check reads the factor's rocks).
//!
//! ## References
//! - Smith, Simmons (2004), *Heuristic search value iteration for POMDPs*.
//! - Silver, Veness (2010), *Monte-Carlo planning in large POMDPs* (the rock layouts).

use crate::error::{Error, Result};
use crate::kernels::nth_set_bit;
use crate::model::object::{scatter_bits, JointModel, ObjState, ObjectDomain, Value};
use crate::model::{ActionId, RewardNoise};
use rand::distr::Bernoulli;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

mod bounds;
mod hints;
pub use hints::{RockEvidence, RockSummary};

/// Most rocks (the rock qualities are a `u32` bit set; a joint reading is a `2^n` vector).
pub const MAX_ROCKS: usize = 16;
/// North.
pub const NORTH: ActionId = 0;
/// East.
pub const EAST: ActionId = 1;
/// South.
pub const SOUTH: ActionId = 2;
/// West.
pub const WEST: ActionId = 3;
/// Sample.
pub const SAMPLE: ActionId = 4;
/// The first check action.
pub const CHECK: ActionId = 5;
/// What Silver's Rock Sample pays for a move off the grid (but east) or a Sample on no rock
/// or a sampled one.
pub const PENALTY: f64 = -100.0;

/// The known part: the robot's cell, and whether it has exited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Robot {
    /// Column.
    pub x: u8,
    /// Row.
    pub y: u8,
    /// The robot has left the grid.
    pub exited: bool,
    /// Rock `i` has been sampled (bit `i`).
    pub collected: u16,
}

/// A state of a derived Rock Sample model: the robot and its rocks' qualities (1 good).
pub type RsState = ObjState<Robot>;

/// Marks a joint check's reading; the low bits are the rocks read good.
pub const JOINT_READING: u64 = 1 << 32;

/// Rock Sample, or Joint Rock Sample when `joint`.
#[derive(Debug, Clone)]
pub struct RockSample {
    size: usize,
    rocks: Vec<(u8, u8)>,
    start: (u8, u8),
    joint: bool,
    gamma: f64,
    /// `rock_at[y * size + x]`: the rock on a cell, if any.
    rock_at: Vec<Option<u8>>,
    /// `accuracy[cell][i]`: the probability a check from `cell` reads rock `i` correctly.
    accuracy: Vec<Vec<f64>>,
    /// The same as draws: `reading[cell * rocks + i]` is `Bernoulli(accuracy[cell][i])`, the
    /// distribution `random_bool` builds on every call, built once.
    reading: Vec<Bernoulli>,
    /// The fully observable MDP's values (DESPOT's upper bound), made on first use.
    mdp: std::sync::OnceLock<bounds::MdpTable>,
}

/// A grid side in 2..=64 and `rocks` that fit, each on its own cell other than the start.
fn check_size(size: usize, rocks: usize) -> Result<()> {
    if !(2..=64).contains(&size) {
        return Err(Error::range("size", size, "2..=64"));
    }
    if rocks == 0 || rocks > MAX_ROCKS || rocks > size * size - 1 {
        return Err(Error::range(
            "rocks",
            rocks,
            format!(
                "1..={} for a {size}x{size} grid (every rock on its own cell, not the start)",
                MAX_ROCKS.min(size * size - 1)
            ),
        ));
    }
    Ok(())
}

impl RockSample {
    /// RS(m, n): the standard layout for (7, 8) and (11, 11), a seeded random one otherwise.
    pub fn new(size: usize, rocks: usize, joint: bool, layout_seed: u64) -> Result<Self> {
        check_size(size, rocks)?;
        let (start, layout) = super::rock_layout::layout(size, rocks, layout_seed);
        Self::laid_out(size, start, layout, joint)
    }

    /// RS(m, n) with its rocks on `cells` (column, row), in rock order: any layout, such as the
    /// one another program drew. The start is `(0, m / 2)`, as for every size, and a rock may
    /// lie on it, as the reference's random layouts allow. Refused in one line when a cell is
    /// off the grid or repeated.
    pub fn with_cells(size: usize, cells: &[(u8, u8)], joint: bool) -> Result<Self> {
        check_size(size, cells.len())?;
        let start = (0u8, (size / 2) as u8);
        for (i, &c) in cells.iter().enumerate() {
            let why = if c.0 as usize >= size || c.1 as usize >= size {
                format!("is off the {size}x{size} grid")
            } else if cells[..i].contains(&c) {
                "holds another rock".into()
            } else {
                continue;
            };
            return Err(Error::invalid(
                "rock cells",
                format!(
                    "rock {i} at ({}, {}) {why}: allowed distinct cells of the grid",
                    c.0, c.1
                ),
            ));
        }
        Self::laid_out(size, start, cells.to_vec(), joint)
    }

    fn laid_out(size: usize, start: (u8, u8), layout: Vec<(u8, u8)>, joint: bool) -> Result<Self> {
        let rock_at = super::rock_layout::rock_index(size, &layout);
        let accuracy = super::rock_layout::check_accuracy(size, &layout);
        let reading = (accuracy.iter().flatten())
            .map(|&p| Bernoulli::new(p).map_err(|_| Error::range("check accuracy", p, "in [0, 1]")))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            reading,
            size,
            rocks: layout,
            start,
            joint,
            gamma: 0.95,
            rock_at,
            accuracy,
            mdp: std::sync::OnceLock::new(),
        })
    }

    /// Set the discount (0.95 by default).
    pub fn set_gamma(&mut self, gamma: f64) -> Result<()> {
        crate::error::check_half_open("gamma", gamma, 0.0, 1.0)?;
        self.gamma = gamma;
        self.mdp = std::sync::OnceLock::new();
        Ok(())
    }

    /// Grid side `m`.
    pub fn size(&self) -> usize {
        self.size
    }

    /// The rock cells.
    pub fn rocks(&self) -> &[(u8, u8)] {
        &self.rocks
    }

    /// Whether this is Joint Rock Sample.
    pub fn is_joint(&self) -> bool {
        self.joint
    }

    /// The derived joint model, for the planners.
    pub fn joint_model(self) -> JointModel<Self> {
        JointModel::new(Arc::new(self))
    }

    fn cell(&self, r: &Robot) -> usize {
        r.y as usize * self.size + r.x as usize
    }

    /// Whether `a` is one of the reference's -100 actions at `r`: a move off the north,
    /// south or west edge, or a Sample on no rock or on one already sampled.
    fn penalised(&self, r: &Robot, a: ActionId) -> bool {
        match a {
            NORTH => (r.y as usize) + 1 >= self.size,
            SOUTH => r.y == 0,
            WEST => r.x == 0,
            SAMPLE => self.rock_here(r).is_none_or(|i| r.collected >> i & 1 == 1),
            _ => false,
        }
    }

    fn rock_here(&self, r: &Robot) -> Option<usize> {
        self.rock_at[self.cell(r)].map(|i| i as usize)
    }

    /// Which rocks action `a` reads: `None` for a non-check.
    fn checked(&self, a: ActionId) -> Option<std::ops::Range<usize>> {
        if a < CHECK || self.joint && a != CHECK {
            return None;
        }
        Some(if self.joint {
            0..self.rocks.len()
        } else {
            a - CHECK..a - CHECK + 1
        })
    }

    /// The group's rocks that `a` reads, as `(position in group, rock)`.
    fn read_by<'a>(
        &self,
        a: ActionId,
        r: &Robot,
        group: &'a [usize],
    ) -> impl Iterator<Item = (usize, usize)> + 'a {
        let range = self.checked(a).filter(|_| !r.exited).unwrap_or(0..0);
        group
            .iter()
            .enumerate()
            .filter(move |(_, j)| range.contains(j))
            .map(|(k, &j)| (k, j))
    }

    /// The reading whose reads-good bits are `bits`, in the order of [`Self::read_by`] (for a
    /// joint check, that is group order).
    fn code(&self, bits: u64) -> u64 {
        if self.joint {
            JOINT_READING | bits
        } else if bits & 1 == 1 {
            1
        } else {
            2
        }
    }
}

/// Where rock `i` sits in `group`: at `i` itself in the joint model's `0..n` (checked first),
/// else by search.
fn slot(group: &[usize], i: usize) -> Option<usize> {
    if group.get(i) == Some(&i) {
        Some(i)
    } else {
        group.iter().position(|&j| j == i)
    }
}

impl ObjectDomain for RockSample {
    type Known = Robot;
    type Obs = u64;

    fn num_objects(&self) -> usize {
        self.rocks.len()
    }
    fn object_domain(&self, _j: usize) -> usize {
        2
    }
    fn num_actions(&self) -> usize {
        if self.joint {
            CHECK + 1
        } else {
            CHECK + self.rocks.len()
        }
    }
    fn discount(&self) -> f64 {
        self.gamma
    }
    fn action_name(&self, a: ActionId) -> String {
        match ["North", "East", "South", "West", "Sample"].get(a) {
            Some(name) => name.to_string(),
            None if self.joint => "CheckAll".into(),
            None => format!("Check({})", a - CHECK),
        }
    }
    fn initial_known(&self) -> Robot {
        Robot {
            x: self.start.0,
            y: self.start.1,
            exited: false,
            collected: 0,
        }
    }
    fn object_prior(&self, _j: usize) -> Vec<f64> {
        vec![0.5, 0.5]
    }
    fn sample_object<R: Rng + ?Sized>(&self, _j: usize, rng: &mut R) -> Value {
        Value::from(rng.random_bool(0.5))
    }
    /// Moving east off the grid exits; after that nothing moves.
    #[inline]
    fn known_step(&self, r: &Robot, a: ActionId) -> Robot {
        let mut t = *r;
        if r.exited {
            return t;
        }
        match a {
            NORTH if (r.y as usize) + 1 < self.size => t.y += 1,
            SOUTH if r.y > 0 => t.y -= 1,
            WEST if r.x > 0 => t.x -= 1,
            EAST if (r.x as usize) + 1 == self.size => t.exited = true,
            EAST => t.x += 1,
            SAMPLE => t.collected |= self.rock_here(r).map_or(0, |i| 1 << i),
            _ => {}
        }
        t
    }
    /// Sampling a rock turns it bad.
    fn object_transition(
        &self,
        r: &Robot,
        a: ActionId,
        j: usize,
        v: Value,
        out: &mut Vec<(Value, f64)>,
    ) {
        out.clear();
        let sampled = a == SAMPLE && !r.exited && self.rock_here(r) == Some(j);
        out.push((if sampled { 0 } else { v }, 1.0));
    }
    /// Only a sample moves an object: the rock under the robot turns bad.
    #[inline]
    fn sample_objects<R: Rng + ?Sized>(
        &self,
        r: &Robot,
        a: ActionId,
        group: &[usize],
        values: &mut [Value],
        _rng: &mut R,
    ) {
        if a != SAMPLE || r.exited {
            return;
        }
        if let Some(k) = (self.rock_here(r)).and_then(|i| slot(group, i)) {
            values[k] = 0;
        }
    }
    fn deterministic(&self) -> bool {
        true
    }
    /// The exit's +10 and the reference's -100 for an off-grid move or a Sample on no rock
    /// or a sampled one, split over the factors (all known from the robot's part).
    #[inline]
    fn shared_reward(&self, r: &Robot, a: ActionId) -> f64 {
        if r.exited {
            0.0
        } else if a == EAST && (r.x as usize) + 1 == self.size {
            10.0
        } else if self.penalised(r, a) {
            PENALTY
        } else {
            0.0
        }
    }
    /// Sampling one of the group's rocks not yet sampled: +10 if good, -10 if bad.
    #[inline]
    fn group_reward(&self, r: &Robot, a: ActionId, group: &[usize], values: &[Value]) -> f64 {
        if r.exited || a != SAMPLE {
            return 0.0;
        }
        match self
            .rock_here(r)
            .filter(|&i| r.collected >> i & 1 == 0)
            .and_then(|i| slot(group, i))
        {
            Some(k) if values[k] == 1 => 10.0,
            Some(_) => -10.0,
            None => 0.0,
        }
    }
    /// Rewards are exact: no noise.
    fn reward_noise(&self) -> Option<RewardNoise> {
        Some(RewardNoise {
            bound: 0.0,
            variance: 0.0,
        })
    }
    /// One of exit, penalty and sample happens per step, so the range is their union.
    fn reward_bounds(&self, group: &[usize], factors: usize) -> (f64, f64) {
        let exit = 10.0 / factors as f64;
        let penalty = PENALTY / factors as f64;
        if group.is_empty() {
            (penalty, exit)
        } else {
            (penalty.min(-10.0), exit.max(10.0))
        }
    }
    /// A check reads each of the group's rocks it aims at correctly with probability
    /// `(1 + 2^(-d/20)) / 2`; other rocks give no reading.
    fn observations(
        &self,
        next: &Robot,
        a: ActionId,
        group: &[usize],
        values: &[Value],
        out: &mut Vec<(u64, f64)>,
    ) {
        out.clear();
        let read: Vec<_> = self.read_by(a, next, group).collect();
        if read.is_empty() {
            out.push((0, 1.0));
            return;
        }
        let acc = &self.accuracy[self.cell(next)];
        for bits in 0..(1u64 << read.len()) {
            let mut p = 1.0;
            for (i, &(k, j)) in read.iter().enumerate() {
                let truth = values[k] == 1;
                let good = bits >> i & 1 == 1;
                p *= if good == truth { acc[j] } else { 1.0 - acc[j] };
            }
            if p > 0.0 {
                out.push((self.code(bits), p));
            }
        }
    }
    #[inline]
    fn sample_observation<R: Rng + ?Sized>(
        &self,
        next: &Robot,
        a: ActionId,
        group: &[usize],
        values: &[Value],
        rng: &mut R,
    ) -> u64 {
        if self.checked(a).is_none() || next.exited {
            return 0;
        }
        let n = self.rocks.len();
        let acc = &self.reading[self.cell(next) * n..][..n];
        if !self.joint {
            // One rock read: the same single draw as the loop below, without the scan.
            let i = a - CHECK;
            let Some(k) = slot(group, i) else {
                return 0;
            };
            let truth = values[k] == 1;
            let good = if rng.sample(acc[i]) { truth } else { !truth };
            return self.code(u64::from(good));
        }
        let mut bits = 0u64;
        let mut read = 0;
        for (i, (k, j)) in self.read_by(a, next, group).enumerate() {
            let truth = values[k] == 1;
            let good = if rng.sample(acc[j]) { truth } else { !truth };
            bits |= u64::from(good) << i;
            read += 1;
        }
        if read == 0 {
            return 0;
        }
        self.code(bits)
    }
    fn observation_space(&self, a: ActionId, group: &[usize]) -> Vec<u64> {
        let Some(range) = self.checked(a) else {
            return vec![0];
        };
        let k = group.iter().filter(|j| range.contains(j)).count();
        match (self.joint, k) {
            (_, 0) => vec![0],
            (false, _) => vec![1, 2],
            (true, k) => (0..1u64 << k).map(|b| JOINT_READING | b).collect(),
        }
    }
    /// A joint check's bits move from group positions to rock indices.
    fn place(&self, group: &[usize], z: u64) -> u64 {
        if z & JOINT_READING == 0 {
            return z;
        }
        JOINT_READING | scatter_bits(group, z & !JOINT_READING)
    }
    fn merge(&self, a: u64, b: u64) -> u64 {
        a | b
    }
    fn no_reading(&self) -> u64 {
        0
    }
    fn object_likelihood(&self, next: &Robot, a: ActionId, o: &u64, j: usize, v: Value) -> f64 {
        let Some(range) = self.checked(a).filter(|_| !next.exited) else {
            return 1.0;
        };
        if !range.contains(&j) || *o == 0 {
            return 1.0;
        }
        let read_good = if self.joint { o >> j & 1 == 1 } else { *o == 1 };
        let acc = self.accuracy[self.cell(next)][j];
        if read_good == (v == 1) {
            acc
        } else {
            1.0 - acc
        }
    }
    #[inline]
    fn is_terminal(&self, r: &Robot) -> bool {
        r.exited
    }
    /// The same draw as listing [`ObjectDomain::legal_actions`] and picking one with
    /// `random_range(0..count)`, without the list: count them, draw the index, walk the
    /// list's order (the planners' legal rollout spends most of its time here otherwise).
    #[inline]
    fn random_legal_action<R: Rng + ?Sized>(
        &self,
        r: &Robot,
        _buf: &mut Vec<ActionId>,
        rng: &mut R,
    ) -> Option<ActionId> {
        if r.exited {
            return None;
        }
        // The legal list is sorted by action id (North 0 ... Sample 4, Check(i) 5 + i), so it
        // is a bit set over the ids, and the k-th action listed is its k-th set bit.
        let n = self.rocks.len();
        let open = !u32::from(r.collected) & ((1u32 << n) - 1);
        let bit = |on: bool, a: ActionId| u32::from(on) << a;
        let mut legal = bit((r.y as usize) + 1 < self.size, NORTH)
            | bit(true, EAST)
            | bit(r.y > 0, SOUTH)
            | bit(r.x > 0, WEST)
            | bit(
                self.rock_here(r).is_some_and(|i| open >> i & 1 == 1),
                SAMPLE,
            );
        legal |= if self.joint {
            bit(open != 0, CHECK)
        } else {
            open << CHECK
        };
        let k = rng.random_range(0..legal.count_ones() as usize);
        Some(nth_set_bit(legal, k as u32) as usize)
    }
    /// Moves that stay on the grid (or exit east), Sample on a rock's cell, and the checks.
    fn legal_actions(&self, r: &Robot, out: &mut Vec<ActionId>) {
        out.clear();
        if r.exited {
            return;
        }
        if (r.y as usize) + 1 < self.size {
            out.push(NORTH);
        }
        out.push(EAST);
        if r.y > 0 {
            out.push(SOUTH);
        }
        if r.x > 0 {
            out.push(WEST);
        }
        let open = |i: usize| r.collected >> i & 1 == 0;
        if self.rock_here(r).is_some_and(open) {
            out.push(SAMPLE);
        }
        let n = self.rocks.len();
        if self.joint {
            if (0..n).any(open) {
                out.push(CHECK);
            }
        } else {
            for i in (0..n).filter(|&i| open(i)) {
                out.push(CHECK + i);
            }
        }
    }
}
