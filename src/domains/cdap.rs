//! # Car Driving Among Pedestrians (CDAP)
//!
//! A car drives left to right along the middle row (row 2) of a 5-by-25 grid, from column 0 to
//! the goal at column 24, while `n <= 15` pedestrians cross the road vertically. Actions: STAY,
//! ONE-STEP and TWO-STEP (columns forward, stopping at the goal).
//! - **Pedestrians** are the objects. Pedestrian `j` walks in its own 3-column strip: its
//!   value is its row (0..5), its column within the strip (0..3, fixed) and its direction (up
//!   or down). It starts uniformly in its 3-by-3 start region (rows 0..3 for even `j`, 2..5
//!   for odd `j`) with a uniform direction. Each step it moves one row in its direction; at
//!   the top or bottom edge it turns and moves one row back (a bounce), so it never leaves.
//!   The strips are spread evenly over columns 2 to 22.
//! - **Collisions.** During a step the car covers every cell of its row from its column before
//!   the step to its column after it (both included: a two-cell move covers three cells, and
//!   STAY covers its own). A pedestrian whose cell after its move is one of them collides.
//!   Any collision costs -100 once per step (in the joint model); the car is not stopped, and
//!   the episode goes on (a collision is not terminal, because the known part cannot depend on
//!   the hidden pedestrians).
//! - **Rewards.** -1 per step, +100 on reaching the goal (terminal), -100 for a collision;
//!   `gamma = 0.95`.
//! - **Observations.** After each step the car reads every pedestrian's row and column (within
//!   its strip), each with Gaussian noise of standard deviation `base + slope * d`, `d` the
//!   column distance to the car after the step, rounded to the nearest cell and clamped to the
//!   grid (the tails go to the edge cells). A reading is a `u64` of 4-bit fields
//!   (`row * 3 + column`), field `j` for pedestrian `j`.
//!
//! **`M_C`**: a factor holds the car and its pedestrians; it pays the step and goal rewards
//! split evenly, and -100 when one of its own pedestrians collides.
//!
//! ## References
//! - Wandzel, Oh, Fishman, Kumar, Wong, Tellex (2019), *Multi-object search using
//!   object-oriented POMDPs*, ICRA (the seed paper's car-driving experiment).

use crate::error::{Error, Result};
use crate::model::object::{JointModel, ObjState, ObjectDomain, Value};
use crate::model::{ActionId, ObjectHints, RewardNoise};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal};
use std::sync::Arc;

/// Rows of the grid.
pub const ROWS: usize = 5;
/// Columns of the grid.
pub const COLS: usize = 25;
/// The car's row.
pub const LANE: usize = 2;
/// The goal column.
pub const GOAL: usize = COLS - 1;
/// Most pedestrians (a reading holds 15 four-bit fields).
pub const MAX_PEDESTRIANS: usize = 15;
/// Stay.
pub const STAY: ActionId = 0;
/// One column forward.
pub const ONE_STEP: ActionId = 1;
/// Two columns forward.
pub const TWO_STEP: ActionId = 2;
/// Values of one pedestrian: 5 rows x 3 columns x 2 directions.
pub const PEDESTRIAN_VALUES: usize = ROWS * 3 * 2;
/// Collision penalty.
pub const COLLISION: f64 = -100.0;
/// Goal reward.
pub const GOAL_REWARD: f64 = 100.0;
/// Step cost.
pub const STEP_COST: f64 = -1.0;

/// The known part: the car's column and whether it has reached the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Car {
    /// Column, 0..25.
    pub col: u8,
    /// The car has reached the goal.
    pub done: bool,
}

/// A state of a derived CDAP model.
pub type CdapState = ObjState<Car>;

/// A pedestrian's value: `(row * 3 + column in strip) * 2 + direction` (1: up, towards row 4).
pub fn pedestrian_value(row: usize, col: usize, up: bool) -> Value {
    ((row * 3 + col) * 2 + usize::from(up)) as Value
}

/// `(row, column in strip, up)` of a pedestrian's value.
pub fn pedestrian_parts(v: Value) -> (usize, usize, bool) {
    let v = v as usize;
    (v / 6, (v / 2) % 3, v % 2 == 1)
}

/// A pedestrian's value after one step (the bounce at the edges).
pub fn pedestrian_step(v: Value) -> Value {
    let (row, col, up) = pedestrian_parts(v);
    match (up, row) {
        (true, r) if r + 1 < ROWS => pedestrian_value(r + 1, col, true),
        (true, r) => pedestrian_value(r - 1, col, false),
        (false, 0) => pedestrian_value(1, col, true),
        (false, r) => pedestrian_value(r - 1, col, false),
    }
}

/// CDAP with `n` pedestrians and its sensor noise.
#[derive(Debug, Clone)]
pub struct Cdap {
    strips: Vec<usize>,
    gamma: f64,
    noise: (f64, f64),
    /// `rows[d][true][read]`: the probability of reading row `read` at column distance `d`.
    rows: Vec<[[f64; ROWS]; ROWS]>,
    /// `cols[d][true][read]`: the same for the column within the strip.
    cols: Vec<[[f64; 3]; 3]>,
}

/// `P(round(x + N(0, sd^2)) = k)` for `k` in `0..n`, the tails folded into the edge cells.
fn binned(x: usize, sd: f64, n: usize) -> Vec<f64> {
    let z = Normal::new(0.0, 1.0).expect("the standard normal");
    let cdf = |t: f64| z.cdf(t / sd);
    (0..n)
        .map(|k| {
            let lo = if k == 0 {
                f64::NEG_INFINITY
            } else {
                k as f64 - 0.5 - x as f64
            };
            let hi = if k + 1 == n {
                f64::INFINITY
            } else {
                k as f64 + 0.5 - x as f64
            };
            cdf(hi) - cdf(lo)
        })
        .collect()
}

impl Cdap {
    /// `pedestrians` in `1..=15`; sensor noise `base + slope * d` with `base > 0`, `slope >= 0`.
    pub fn new(pedestrians: usize, base: f64, slope: f64) -> Result<Self> {
        if !(1..=MAX_PEDESTRIANS).contains(&pedestrians) {
            return Err(Error::range(
                "pedestrians",
                pedestrians,
                format!("1..={MAX_PEDESTRIANS}"),
            ));
        }
        if !(base.is_finite() && base > 0.0) {
            return Err(Error::range(
                "noise base",
                crate::error::num(base),
                "a finite number > 0",
            ));
        }
        if !(slope.is_finite() && slope >= 0.0) {
            return Err(Error::range(
                "noise slope",
                crate::error::num(slope),
                "a finite number >= 0",
            ));
        }
        let span = 18; // strips start at columns 2..=20, so they end by column 22
        let strips = (0..pedestrians)
            .map(|j| 2 + j * span / (pedestrians - 1).max(1))
            .collect();
        let table = |n: usize, d: usize, x: usize| binned(x, base + slope * d as f64, n);
        let rows = (0..COLS)
            .map(|d| std::array::from_fn(|x| table(ROWS, d, x).try_into().expect("5 rows")))
            .collect();
        let cols = (0..COLS)
            .map(|d| std::array::from_fn(|x| table(3, d, x).try_into().expect("3 columns")))
            .collect();
        Ok(Self {
            strips,
            gamma: 0.95,
            noise: (base, slope),
            rows,
            cols,
        })
    }

    /// Set the discount, in `[0, 1)`.
    pub fn set_gamma(&mut self, gamma: f64) -> Result<()> {
        crate::error::check_half_open("gamma", gamma, 0.0, 1.0)?;
        self.gamma = gamma;
        Ok(())
    }

    /// The paper's setting: noise `0.5 + 0.1 d`.
    pub fn standard(pedestrians: usize) -> Result<Self> {
        Self::new(pedestrians, 0.5, 0.1)
    }

    /// The first column of pedestrian `j`'s strip.
    pub fn strip(&self, j: usize) -> usize {
        self.strips[j]
    }

    /// The sensor noise `(base, slope)`.
    pub fn noise(&self) -> (f64, f64) {
        self.noise
    }

    /// The joint model the planners run on.
    pub fn joint_model(self) -> JointModel<Self> {
        JointModel::new(Arc::new(self))
    }

    /// The car's column after `a`.
    fn drive(&self, c: &Car, a: ActionId) -> usize {
        (c.col as usize + a).min(GOAL)
    }

    /// Whether pedestrian `j` with value `v` before the step is hit during `a`.
    fn hits(&self, c: &Car, a: ActionId, j: usize, v: Value) -> bool {
        let (row, col, _) = pedestrian_parts(pedestrian_step(v));
        let x = self.strips[j] + col;
        row == LANE && (c.col as usize..=self.drive(c, a)).contains(&x)
    }

    fn distance(&self, c: &Car, j: usize, col: usize) -> usize {
        (self.strips[j] + col).abs_diff(c.col as usize)
    }

    /// The probability that pedestrian `j` with value `v` gives reading field `f`.
    fn field_likelihood(&self, c: &Car, j: usize, v: Value, f: u64) -> f64 {
        let (row, col, _) = pedestrian_parts(v);
        let d = self.distance(c, j, col);
        let (r, k) = ((f / 3) as usize, (f % 3) as usize);
        if r >= ROWS {
            return 0.0;
        }
        self.rows[d][row][r] * self.cols[d][col][k]
    }
}

fn draw<R: Rng + ?Sized>(p: &[f64], rng: &mut R) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (k, q) in p.iter().enumerate() {
        acc += q;
        if u < acc {
            return k;
        }
    }
    p.len() - 1
}

impl ObjectDomain for Cdap {
    type Known = Car;
    type Obs = u64;

    fn num_objects(&self) -> usize {
        self.strips.len()
    }
    fn object_domain(&self, _j: usize) -> usize {
        PEDESTRIAN_VALUES
    }
    fn num_actions(&self) -> usize {
        3
    }
    fn discount(&self) -> f64 {
        self.gamma
    }
    fn action_name(&self, a: ActionId) -> String {
        ["Stay", "OneStep", "TwoStep"][a].into()
    }
    fn initial_known(&self) -> Car {
        Car {
            col: 0,
            done: false,
        }
    }
    /// Uniform over the 3-by-3 start region and both directions.
    fn object_prior(&self, j: usize) -> Vec<f64> {
        let r0 = if j % 2 == 0 { 0 } else { 2 };
        let mut p = vec![0.0; PEDESTRIAN_VALUES];
        for row in r0..r0 + 3 {
            for col in 0..3 {
                for up in [false, true] {
                    p[pedestrian_value(row, col, up) as usize] = 1.0 / 18.0;
                }
            }
        }
        p
    }
    fn known_step(&self, c: &Car, a: ActionId) -> Car {
        if c.done {
            return *c;
        }
        let col = self.drive(c, a);
        Car {
            col: col as u8,
            done: col == GOAL,
        }
    }
    fn object_transition(
        &self,
        c: &Car,
        _a: ActionId,
        _j: usize,
        v: Value,
        out: &mut Vec<(Value, f64)>,
    ) {
        out.clear();
        out.push((if c.done { v } else { pedestrian_step(v) }, 1.0));
    }
    fn sample_objects<R: Rng + ?Sized>(
        &self,
        c: &Car,
        _a: ActionId,
        _group: &[usize],
        values: &mut [Value],
        _rng: &mut R,
    ) {
        if !c.done {
            values.iter_mut().for_each(|v| *v = pedestrian_step(*v));
        }
    }
    fn deterministic(&self) -> bool {
        true
    }
    /// The step cost, and the goal reward on arrival (split evenly over the factors).
    fn shared_reward(&self, c: &Car, a: ActionId) -> f64 {
        match (c.done, self.drive(c, a) == GOAL) {
            (true, _) => 0.0,
            (false, true) => STEP_COST + GOAL_REWARD,
            (false, false) => STEP_COST,
        }
    }
    /// -100 when any of the group's pedestrians is hit.
    fn group_reward(&self, c: &Car, a: ActionId, group: &[usize], values: &[Value]) -> f64 {
        let hit = !c.done
            && group
                .iter()
                .zip(values)
                .any(|(&j, &v)| self.hits(c, a, j, v));
        if hit {
            COLLISION
        } else {
            0.0
        }
    }
    fn reward_noise(&self) -> Option<RewardNoise> {
        Some(RewardNoise {
            bound: 0.0,
            variance: 0.0,
        })
    }
    fn reward_bounds(&self, group: &[usize], factors: usize) -> (f64, f64) {
        let f = factors as f64;
        let lo = STEP_COST / f + if group.is_empty() { 0.0 } else { COLLISION };
        (lo.min(0.0), (STEP_COST + GOAL_REWARD) / f)
    }
    fn observations(
        &self,
        next: &Car,
        _a: ActionId,
        group: &[usize],
        values: &[Value],
        out: &mut Vec<(u64, f64)>,
    ) {
        out.clear();
        out.push((0, 1.0));
        for (pos, (&j, &v)) in group.iter().zip(values).enumerate() {
            let prev = std::mem::take(out);
            for (o, p) in prev {
                for f in 0..15u64 {
                    let q = self.field_likelihood(next, j, v, f);
                    if q > 0.0 {
                        out.push((o | f << (4 * pos), p * q));
                    }
                }
            }
        }
    }
    fn sample_observation<R: Rng + ?Sized>(
        &self,
        next: &Car,
        _a: ActionId,
        group: &[usize],
        values: &[Value],
        rng: &mut R,
    ) -> u64 {
        let mut o = 0u64;
        for (pos, (&j, &v)) in group.iter().zip(values).enumerate() {
            let (row, col, _) = pedestrian_parts(v);
            let d = self.distance(next, j, col);
            let r = draw(&self.rows[d][row], rng) as u64;
            let k = draw(&self.cols[d][col], rng) as u64;
            o |= (r * 3 + k) << (4 * pos);
        }
        o
    }
    fn observation_space(&self, _a: ActionId, group: &[usize]) -> Vec<u64> {
        let mut out = vec![0u64];
        for pos in 0..group.len() {
            out = (out.iter())
                .flat_map(|&o| (0..15u64).map(move |f| o | f << (4 * pos)))
                .collect();
        }
        out
    }
    fn observation_count(&self, _a: ActionId, group: &[usize]) -> u64 {
        15u64.pow(group.len() as u32)
    }
    /// Fields move from group positions to pedestrian indices.
    fn place(&self, group: &[usize], z: u64) -> u64 {
        (group.iter().enumerate())
            .map(|(pos, &j)| (z >> (4 * pos) & 15) << (4 * j))
            .fold(0, |a, b| a | b)
    }
    fn merge(&self, a: u64, b: u64) -> u64 {
        a | b
    }
    fn no_reading(&self) -> u64 {
        0
    }
    fn object_likelihood(&self, next: &Car, _a: ActionId, o: &u64, j: usize, v: Value) -> f64 {
        self.field_likelihood(next, j, v, o >> (4 * j) & 15)
    }
    fn is_terminal(&self, c: &Car) -> bool {
        c.done
    }
    fn legal_actions(&self, c: &Car, out: &mut Vec<ActionId>) {
        out.clear();
        if !c.done {
            out.extend([STAY, ONE_STEP, TWO_STEP]);
        }
    }
}

/// CDAP keeps no history summary; POMCP may reinvigorate by moving one pedestrian.
impl ObjectHints for Cdap {
    type Summary = ();

    /// Each pedestrian's reading is its own four bits.
    fn group_reading(&self, _a: ActionId, group: &[usize], o: &u64) -> Option<u64> {
        Some(
            group
                .iter()
                .map(|&j| o & 15 << (4 * j))
                .fold(0, |a, b| a | b),
        )
    }

    fn can_perturb(&self) -> bool {
        true
    }
    /// One pedestrian moved a row (within the grid) or turned.
    fn perturb<R: Rng + ?Sized>(&self, values: &mut [Value], rng: &mut R) -> bool {
        let j = rng.random_range(0..values.len());
        let (row, col, up) = pedestrian_parts(values[j]);
        values[j] = match rng.random_range(0..3) {
            0 if row + 1 < ROWS => pedestrian_value(row + 1, col, up),
            1 if row > 0 => pedestrian_value(row - 1, col, up),
            _ => pedestrian_value(row, col, !up),
        };
        true
    }
}
