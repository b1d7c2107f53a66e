//! # The Appendix B toy OO-POMDP ("line-sense")
//!
//! `n` static objects on a line of `L` cells, an agent whose cell is known, actions `Left`,
//! `Right` and `Sense(t)` for each object `t`. Spec 01 fixes every detail the paper leaves open;
//! in short:
//! - `Sense(t)` observes the bit vector `z_j = [x_j == p]`. The sensed object's bit is exact;
//!   every other bit is its own indicator with probability `1 - rho`, and a copy of `z_t` with
//!   probability `rho` (the ".5 conditional dependency").
//! - The reward of a step into cell `p'` is `r_s[p'] + r_o[p'][count(p')]` plus truncated
//!   Gaussian noise, where `r_o[l][k]` is a random, non-additive function of the object count.
//!
//! A factorisation `C` (a [`Partition`]) gives the factored model `M_C`: factor `i` holds the
//! agent cell and its own objects, earns `r_s / |C| + r_o[p'][count_i(p')]`, and, when the sensed
//! object lies outside it, replaces `z_t` by a fair coin (its maximum-entropy stand-in). With one
//! group, `M_C` is the joint model; [`JointModel`] is an independent, formula-by-formula
//! implementation of the joint model that the tests hold the factor model to.
//!
//! ## References
//! - Appendix B of the seed paper; `shared/spec/01-toy-oo-pomdp.md`.

use crate::error::{check_closed, check_half_open, Error, Result};
use crate::model::partition::Partition;
use crate::model::{
    ActionId, Explicit, Factored, Generative, ObjectFactored, Pomdp, RewardNoise, Step,
};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use statrs::distribution::{Continuous, ContinuousCDF, Normal};
use std::path::Path;
use std::sync::Arc;

/// Most objects a model may hold (an observation is a `u16` bit vector over a factor's objects).
pub const MAX_OBJECTS: usize = 14;
/// Most cells on the line (cells are `u8`; 255 marks an object abstracted away as far).
pub const MAX_LOCATIONS: usize = 254;
/// Marks an object that cannot matter within the remaining horizon (see [`Explicit::abstract_state`]).
pub const FAR: u8 = u8::MAX;

/// Action index of `Left`.
pub const LEFT: ActionId = 0;
/// Action index of `Right`.
pub const RIGHT: ActionId = 1;
/// Action index of `Sense(t)`.
pub const fn sense(t: usize) -> ActionId {
    2 + t
}

/// How the factors of `M_C` share the reward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum RewardScale {
    /// The paper's (spec 01): factor `i` earns `r_s / |C| + r_o[p'][count_i(p')]` plus noise.
    #[default]
    Split,
    /// Ours: factor `i`'s whole reward, noise included, is multiplied by `B / B_i`, where
    /// `B_i` is its one-step range and `B` the unfactored model's. Every factor then has the
    /// same range `B`, so that `R_hat` compares policy classes, not reward scales.
    Equal,
}

impl RewardScale {
    /// The paper's split (the default, left out of JSON so older records read unchanged).
    pub fn is_split(&self) -> bool {
        matches!(self, Self::Split)
    }
}

/// Parameters for generating instances (spec 01's defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenParams {
    /// Number of objects `n`.
    pub objects: usize,
    /// Number of cells `L`.
    pub locations: usize,
    /// Discount.
    pub gamma: f64,
    /// Dependency weight of sense readings.
    pub rho: f64,
    /// Standard deviation of the reward noise.
    pub noise_sd: f64,
    /// Truncation of the reward noise, `|noise| <= noise_trunc`.
    pub noise_trunc: f64,
    /// `r_o[l][k] ~ U[0, bonus_scale * k]`.
    pub bonus_scale: f64,
}

impl Default for GenParams {
    fn default() -> Self {
        Self {
            objects: 4,
            locations: 10,
            gamma: 0.95,
            rho: 0.5,
            noise_sd: 0.1,
            noise_trunc: 0.3,
            bonus_scale: 10.0,
        }
    }
}

impl GenParams {
    /// Check every field against its allowed range.
    pub fn validate(&self) -> Result<()> {
        check_model_fields(
            self.objects,
            self.locations,
            self.gamma,
            self.rho,
            self.noise_sd,
            self.noise_trunc,
        )?;
        check_nonneg("bonus_scale", self.bonus_scale)
    }
}

/// The ranges shared by generation parameters and instances.
fn check_model_fields(
    objects: usize,
    locations: usize,
    gamma: f64,
    rho: f64,
    noise_sd: f64,
    noise_trunc: f64,
) -> Result<()> {
    check_counts(objects, locations)?;
    check_half_open("gamma", gamma, 0.0, 1.0)?;
    check_closed("rho", rho, 0.0, 1.0)?;
    check_nonneg("noise_sd", noise_sd)?;
    check_nonneg("noise_trunc", noise_trunc)
}

fn check_counts(objects: usize, locations: usize) -> Result<()> {
    if objects == 0 || objects > MAX_OBJECTS {
        return Err(Error::range(
            "objects",
            objects,
            format!("1..={MAX_OBJECTS}"),
        ));
    }
    if locations == 0 || locations > MAX_LOCATIONS {
        return Err(Error::range(
            "locations",
            locations,
            format!("1..={MAX_LOCATIONS}"),
        ));
    }
    Ok(())
}

fn check_nonneg(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::range(name, v, "a finite number >= 0"))
    }
}

/// One generated instance: the reward tables and the start cell. Exported to and loaded from
/// JSON so a run can be repeated on the very same instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instance {
    /// Number of objects `n`.
    pub objects: usize,
    /// Number of cells `L`.
    pub locations: usize,
    /// Discount.
    pub gamma: f64,
    /// Dependency weight of sense readings.
    pub rho: f64,
    /// Standard deviation of the reward noise (before truncation).
    pub noise_sd: f64,
    /// Truncation of the reward noise.
    pub noise_trunc: f64,
    /// State reward per cell, `L` numbers.
    pub r_s: Vec<f64>,
    /// Bonus per cell and object count, `L` arrays of `n + 1` numbers.
    pub r_o: Vec<Vec<f64>>,
    /// The agent's start cell.
    pub start: usize,
}

impl Instance {
    /// Draw an instance: `r_s[l] ~ U[0,1]`, `r_o[l][k] ~ U[0, scale k]` (`r_o[l][0] = 0`), and a
    /// uniform start cell, in that order.
    pub fn generate<R: Rng + ?Sized>(p: &GenParams, rng: &mut R) -> Result<Self> {
        p.validate()?;
        let r_s = (0..p.locations).map(|_| rng.random::<f64>()).collect();
        let r_o = (0..p.locations)
            .map(|_| {
                (0..=p.objects)
                    .map(|k| rng.random::<f64>() * p.bonus_scale * k as f64)
                    .collect()
            })
            .collect();
        let start = rng.random_range(0..p.locations);
        let inst = Self {
            objects: p.objects,
            locations: p.locations,
            gamma: p.gamma,
            rho: p.rho,
            noise_sd: p.noise_sd,
            noise_trunc: p.noise_trunc,
            r_s,
            r_o,
            start,
        };
        inst.validate()?;
        Ok(inst)
    }

    /// Check ranges and the consistency of the tables with `objects` and `locations`.
    pub fn validate(&self) -> Result<()> {
        check_model_fields(
            self.objects,
            self.locations,
            self.gamma,
            self.rho,
            self.noise_sd,
            self.noise_trunc,
        )?;
        if self.r_s.len() != self.locations {
            return Err(Error::invalid(
                "instance",
                format!(
                    "r_s has {} numbers, but locations = {} (one per cell)",
                    self.r_s.len(),
                    self.locations
                ),
            ));
        }
        if self.r_o.len() != self.locations {
            return Err(Error::invalid(
                "instance",
                format!(
                    "r_o has {} arrays, but locations = {} (one per cell)",
                    self.r_o.len(),
                    self.locations
                ),
            ));
        }
        for (l, row) in self.r_o.iter().enumerate() {
            if row.len() != self.objects + 1 {
                return Err(Error::invalid(
                    "instance",
                    format!(
                        "r_o[{l}] has {} numbers, but objects = {} (counts 0..={})",
                        row.len(),
                        self.objects,
                        self.objects
                    ),
                ));
            }
        }
        if let Some(v) = self
            .r_s
            .iter()
            .chain(self.r_o.iter().flatten())
            .find(|v| !v.is_finite())
        {
            return Err(Error::invalid(
                "instance",
                format!("reward table holds {v}; every entry must be finite"),
            ));
        }
        if self.start >= self.locations {
            return Err(Error::range(
                "start",
                self.start,
                format!("0..={} (a cell)", self.locations - 1),
            ));
        }
        Ok(())
    }

    /// Read and validate an instance file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        let inst: Self = serde_json::from_str(&text).map_err(|source| Error::Json {
            path: path.display().to_string(),
            what: "a line-sense instance".into(),
            source,
        })?;
        inst.validate().map_err(|e| {
            Error::invalid(format!("instance file {}", path.display()), e.to_string())
        })?;
        Ok(inst)
    }

    /// Effective truncation of the noise: zero when there is no noise.
    pub fn noise_bound(&self) -> f64 {
        if self.noise_sd > 0.0 {
            self.noise_trunc
        } else {
            0.0
        }
    }

    /// The variance of one draw of the reward noise: `N(0, sd^2)` truncated to `[-a, a]` has
    /// variance `sd^2 (1 - 2 beta phi(beta) / (2 Phi(beta) - 1))` with `beta = a / sd`.
    pub fn noise_variance(&self) -> f64 {
        let a = self.noise_bound();
        if a == 0.0 {
            return 0.0;
        }
        let std = Normal::standard();
        let beta = a / self.noise_sd;
        let mass = 2.0 * std.cdf(beta) - 1.0;
        self.noise_sd * self.noise_sd * (1.0 - 2.0 * beta * std.pdf(beta) / mass)
    }

    /// The noise of `draws` independent draws added together.
    fn noise(&self, draws: usize) -> RewardNoise {
        RewardNoise {
            bound: draws as f64 * self.noise_bound(),
            variance: draws as f64 * self.noise_variance(),
        }
    }

    /// Range of the realised joint reward, `max - min` over every cell and object count plus
    /// the noise band: the `R_max` of Theorem 1, taken from this instance's tables
    /// (at most `1 + 10 n + 0.6` with the defaults).
    pub fn reward_range(&self) -> f64 {
        let (lo, hi) = table_bounds(self, 1, self.objects);
        hi - lo
    }

    /// The factored model `M_C` for a partition of this instance's objects (the paper's split
    /// of the reward).
    pub fn factored(self: &Arc<Self>, partition: &Partition) -> Result<FactoredLineSense> {
        self.factored_scaled(partition, RewardScale::Split)
    }

    /// The factored model `M_C` with the factor rewards scaled as `scale` says.
    pub fn factored_scaled(
        self: &Arc<Self>,
        partition: &Partition,
        scale: RewardScale,
    ) -> Result<FactoredLineSense> {
        if partition.objects() != self.objects {
            return Err(Error::invalid(
                "partition",
                format!(
                    "{partition} covers {} objects, but the instance has {}",
                    partition.objects(),
                    self.objects
                ),
            ));
        }
        let m = partition.len();
        let factors = partition
            .groups()
            .iter()
            .map(|g| {
                let f = FactorModel::new(self.clone(), g.clone(), m);
                match scale {
                    RewardScale::Split => f,
                    RewardScale::Equal => {
                        let (lo, hi) = table_bounds(self, m, g.len());
                        f.scaled(self.reward_range() / (hi - lo))
                    }
                }
            })
            .collect();
        Ok(FactoredLineSense {
            instance: self.clone(),
            partition: partition.clone(),
            factors,
        })
    }

    fn sample_noise<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let a = self.noise_bound();
        if a == 0.0 {
            return 0.0;
        }
        // Inverse-CDF sampling of N(0, sd^2) truncated to [-a, a]: exact, and one draw per call.
        let std = Normal::standard();
        let hi = std.cdf(a / self.noise_sd);
        let lo = 1.0 - hi;
        let u = lo + (hi - lo) * rng.random::<f64>();
        (self.noise_sd * std.inverse_cdf(u.clamp(lo, hi))).clamp(-a, a)
    }
}

/// `(min, max)` realised reward of a factor with `group_len` objects among `m` factors.
fn table_bounds(inst: &Instance, m: usize, group_len: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for l in 0..inst.locations {
        for k in 0..=group_len {
            let v = inst.r_s[l] / m as f64 + inst.r_o[l][k];
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    let a = inst.noise_bound();
    (lo - a, hi + a)
}

/// A state of a factor (or of the joint model): the agent cell and the cells of the factor's
/// objects, in group order. Small and `Copy`, so exact computations can hold many.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellState {
    agent: u8,
    len: u8,
    cells: [u8; MAX_OBJECTS],
}

impl CellState {
    /// A state from the agent cell and the objects' cells.
    pub fn new(agent: usize, cells: &[usize]) -> Self {
        let mut c = [0u8; MAX_OBJECTS];
        for (slot, &x) in c.iter_mut().zip(cells) {
            *slot = x as u8;
        }
        Self {
            agent: agent as u8,
            len: cells.len() as u8,
            cells: c,
        }
    }

    /// The agent's cell.
    pub fn agent(&self) -> usize {
        self.agent as usize
    }

    /// The objects' cells in group order (`None` for an object abstracted away as far).
    pub fn objects(&self) -> impl Iterator<Item = Option<usize>> + '_ {
        self.cells[..self.len as usize]
            .iter()
            .map(|&c| (c != FAR).then_some(c as usize))
    }

    /// Bit `j` set when object `j` is in the agent's cell.
    fn here_mask(&self) -> u16 {
        self.cells[..self.len as usize]
            .iter()
            .enumerate()
            .fold(
                0,
                |m, (j, &c)| if c == self.agent { m | (1 << j) } else { m },
            )
    }

    fn count_at(&self, cell: u8) -> usize {
        self.cells[..self.len as usize]
            .iter()
            .filter(|&&c| c == cell)
            .count()
    }
}

impl std::fmt::Debug for CellState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "(p={};", self.agent)?;
        for o in self.objects() {
            match o {
                Some(c) => write!(f, " {c}")?,
                None => write!(f, " far")?,
            }
        }
        write!(f, ")")
    }
}

impl Serialize for CellState {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Repr {
            agent: usize,
            objects: Vec<Option<usize>>,
        }
        Repr {
            agent: self.agent(),
            objects: self.objects().collect(),
        }
        .serialize(ser)
    }
}

fn next_cell(p: u8, a: ActionId, locations: usize) -> u8 {
    match a {
        LEFT => p.saturating_sub(1),
        RIGHT => (p + 1).min(locations as u8 - 1),
        _ => p,
    }
}

fn action_label(a: ActionId) -> String {
    match a {
        LEFT => "Left".into(),
        RIGHT => "Right".into(),
        t => format!("Sense({})", t - 2),
    }
}

/// The model of one factor `G_i` of `M_C`.
#[derive(Debug, Clone)]
pub struct FactorModel {
    inst: Arc<Instance>,
    group: Vec<usize>,
    m: usize,
    /// Multiplies the whole reward, noise included ([`RewardScale`]; 1 for the paper's split).
    scale: f64,
    /// `rho^j` and `(1 - rho)^j` for `j = 0..=MAX_OBJECTS`, for observation probabilities.
    pow_copy: [f64; MAX_OBJECTS + 1],
    pow_own: [f64; MAX_OBJECTS + 1],
}

impl FactorModel {
    fn new(inst: Arc<Instance>, group: Vec<usize>, m: usize) -> Self {
        let mut pow_copy = [1.0; MAX_OBJECTS + 1];
        let mut pow_own = [1.0; MAX_OBJECTS + 1];
        for j in 1..=MAX_OBJECTS {
            pow_copy[j] = pow_copy[j - 1] * inst.rho;
            pow_own[j] = pow_own[j - 1] * (1.0 - inst.rho);
        }
        Self {
            inst,
            group,
            m,
            scale: 1.0,
            pow_copy,
            pow_own,
        }
    }

    fn scaled(mut self, scale: f64) -> Self {
        self.scale = scale;
        self
    }

    /// The objects of this factor.
    pub fn group(&self) -> &[usize] {
        &self.group
    }

    /// The instance this factor belongs to.
    pub fn instance(&self) -> &Instance {
        &self.inst
    }

    /// `|S_i| = L^{|G_i|}`: the object configurations of this factor.
    pub fn object_configurations(&self) -> f64 {
        (self.inst.locations as f64).powi(self.group.len() as i32)
    }

    /// Position in the group of the sensed object, if it belongs to this factor.
    fn sensed_position(&self, a: ActionId) -> Option<Option<usize>> {
        if a < 2 {
            return None;
        }
        Some(self.group.iter().position(|&o| o == a - 2))
    }
}

/// Replace every object farther than `remaining` cells from the agent by [`FAR`]: such an
/// object can influence neither a reward nor a reading within `remaining` steps.
fn abstract_far(s: &CellState, remaining: usize) -> CellState {
    let mut out = *s;
    let p = s.agent as isize;
    for c in out.cells[..s.len as usize].iter_mut() {
        if *c != FAR && (*c as isize - p).unsigned_abs() > remaining {
            *c = FAR;
        }
    }
    out
}

impl Pomdp for FactorModel {
    type State = CellState;
    type Obs = u16;

    fn num_actions(&self) -> usize {
        2 + self.inst.objects
    }

    fn discount(&self) -> f64 {
        self.inst.gamma
    }

    fn action_name(&self, a: ActionId) -> String {
        action_label(a)
    }
}

impl Explicit for FactorModel {
    fn expected_reward(&self, s: &CellState, a: ActionId) -> f64 {
        let p2 = next_cell(s.agent, a, self.inst.locations);
        let k = s.count_at(p2);
        (self.inst.r_s[p2 as usize] / self.m as f64 + self.inst.r_o[p2 as usize][k]) * self.scale
    }

    fn transitions(&self, s: &CellState, a: ActionId, out: &mut Vec<(CellState, f64)>) {
        out.clear();
        let mut s2 = *s;
        s2.agent = next_cell(s.agent, a, self.inst.locations);
        out.push((s2, 1.0));
    }

    fn observations(&self, a: ActionId, next: &CellState, out: &mut Vec<(u16, f64)>) {
        out.clear();
        let Some(tpos) = self.sensed_position(a) else {
            out.push((0, 1.0));
            return;
        };
        let e = next.here_mask();
        let full: u16 = ((1u32 << self.group.len()) - 1) as u16;
        // Each bit in `free` independently keeps its own indicator (1 - rho) or copies the
        // reference bit `c` (rho); flipping it to `c` is the same as xor-ing it.
        let push_subsets = |free: u16, weight: f64, out: &mut Vec<(u16, f64)>| {
            let nfree = free.count_ones() as usize;
            let mut sub = free;
            loop {
                let k = sub.count_ones() as usize;
                let p = weight * self.pow_copy[k] * self.pow_own[nfree - k];
                if p > 0.0 {
                    out.push((e ^ sub, p));
                }
                if sub == 0 {
                    break;
                }
                sub = (sub - 1) & free;
            }
        };
        match tpos {
            Some(t) => {
                // z_t is exact; bits that disagree with it may be copies of it.
                let et = (e >> t) & 1;
                let reference = if et == 1 { full } else { 0 };
                let free = (e ^ reference) & !(1 << t) & full;
                push_subsets(free, 1.0, out);
            }
            None => {
                // The sensed object is outside: one fair coin stands in for z_t.
                push_subsets(e, 0.5, out); // coin = 0: bits that are 1 may read 0
                push_subsets(!e & full, 0.5, out); // coin = 1: bits that are 0 may read 1
                out.sort_unstable_by_key(|&(z, _)| z);
                out.dedup_by(|later, kept| {
                    if later.0 == kept.0 {
                        kept.1 += later.1;
                        true
                    } else {
                        false
                    }
                });
            }
        }
    }

    fn observation_space(&self, a: ActionId) -> Vec<u16> {
        (0..self.observation_count(a) as u32)
            .map(|z| z as u16)
            .collect()
    }

    fn observation_count(&self, a: ActionId) -> u64 {
        if a < 2 {
            1
        } else {
            1 << self.group.len()
        }
    }

    fn initial_distribution(&self, out: &mut Vec<(CellState, f64)>) {
        out.clear();
        let l = self.inst.locations;
        let g = self.group.len();
        let total = l.pow(g as u32);
        let p = 1.0 / total as f64;
        let mut cells = vec![0usize; g];
        for mut idx in 0..total {
            for c in cells.iter_mut() {
                *c = idx % l;
                idx /= l;
            }
            out.push((CellState::new(self.inst.start, &cells), p));
        }
    }

    fn reward_bounds(&self) -> (f64, f64) {
        let (lo, hi) = table_bounds(&self.inst, self.m, self.group.len());
        (lo * self.scale, hi * self.scale)
    }

    fn reward_noise(&self) -> Option<RewardNoise> {
        let n = self.inst.noise(1);
        Some(RewardNoise {
            bound: n.bound * self.scale,
            variance: n.variance * self.scale * self.scale,
        })
    }

    fn deterministic_transitions(&self) -> bool {
        true
    }

    /// An object farther than `remaining` cells from the agent can influence neither a reward
    /// (which reads the agent's next cell) nor a reading (which reads the agent's cell) within
    /// `remaining` steps, since the agent moves at most one cell a step.
    fn abstract_state(&self, s: &CellState, remaining: usize) -> CellState {
        abstract_far(s, remaining)
    }
}

impl Generative for FactorModel {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> CellState {
        let cells: Vec<usize> = (0..self.group.len())
            .map(|_| rng.random_range(0..self.inst.locations))
            .collect();
        CellState::new(self.inst.start, &cells)
    }

    fn step<R: Rng + ?Sized>(
        &self,
        s: &CellState,
        a: ActionId,
        rng: &mut R,
    ) -> Step<CellState, u16> {
        let mut next = *s;
        next.agent = next_cell(s.agent, a, self.inst.locations);
        let obs = match self.sensed_position(a) {
            None => 0,
            Some(tpos) => {
                let e = next.here_mask();
                let reference = match tpos {
                    Some(t) => (e >> t) & 1 == 1,
                    None => rng.random_bool(0.5),
                };
                let mut z = e;
                for j in 0..self.group.len() {
                    if Some(j) != tpos && rng.random_bool(self.inst.rho) {
                        z = (z & !(1 << j)) | (u16::from(reference) << j);
                    }
                }
                z
            }
        };
        let reward = self.expected_reward(s, a) + self.inst.sample_noise(rng) * self.scale;
        Step { next, obs, reward }
    }
}

/// The factored model `M_C` of one instance.
#[derive(Debug, Clone)]
pub struct FactoredLineSense {
    /// The instance.
    pub instance: Arc<Instance>,
    /// The factorisation.
    pub partition: Partition,
    factors: Vec<FactorModel>,
}

impl Factored for FactoredLineSense {
    type Factor = FactorModel;
    fn factors(&self) -> &[FactorModel] {
        &self.factors
    }
}

/// The factored model `M_C` assembled as one POMDP: the product of its factors, sharing the
/// agent cell and the action. A state holds every object's cell (in object order); a reading
/// is every factor's bits placed at its objects' positions; the reward is the sum of the factor
/// rewards. A policy tree over this model chooses one action sequence for all factors from all
/// their readings, so `sup_pi |Q_pi - Q_hat_pi|` on it is exactly the left side of Theorem 1 for
/// `M_C` (with one group it is the joint model itself).
#[derive(Debug, Clone)]
pub struct ProductModel {
    factors: Vec<FactorModel>,
    inst: Arc<Instance>,
}

impl ProductModel {
    /// The product of the factors of `M_C`.
    pub fn new(fm: &FactoredLineSense) -> Self {
        Self {
            factors: fm.factors.clone(),
            inst: fm.instance.clone(),
        }
    }

    fn project(&self, s: &CellState, f: &FactorModel) -> CellState {
        let mut c = [0u8; MAX_OBJECTS];
        for (k, &o) in f.group.iter().enumerate() {
            c[k] = s.cells[o];
        }
        CellState {
            agent: s.agent,
            len: f.group.len() as u8,
            cells: c,
        }
    }

    fn place(f: &FactorModel, z: u16) -> u16 {
        f.group
            .iter()
            .enumerate()
            .fold(0, |acc, (k, &o)| acc | (((z >> k) & 1) << o))
    }
}

impl Pomdp for ProductModel {
    type State = CellState;
    type Obs = u16;
    fn num_actions(&self) -> usize {
        2 + self.inst.objects
    }
    fn discount(&self) -> f64 {
        self.inst.gamma
    }
    fn action_name(&self, a: ActionId) -> String {
        action_label(a)
    }
}

impl Explicit for ProductModel {
    fn expected_reward(&self, s: &CellState, a: ActionId) -> f64 {
        self.factors
            .iter()
            .map(|f| f.expected_reward(&self.project(s, f), a))
            .sum()
    }
    fn transitions(&self, s: &CellState, a: ActionId, out: &mut Vec<(CellState, f64)>) {
        out.clear();
        let mut t = *s;
        t.agent = next_cell(s.agent, a, self.inst.locations);
        out.push((t, 1.0));
    }
    fn observations(&self, a: ActionId, next: &CellState, out: &mut Vec<(u16, f64)>) {
        out.clear();
        out.push((0, 1.0));
        if a < 2 {
            return;
        }
        let mut part = Vec::new();
        for f in &self.factors {
            f.observations(a, &self.project(next, f), &mut part);
            let prev = std::mem::take(out);
            for &(z0, p0) in &prev {
                for &(z, p) in &part {
                    out.push((z0 | Self::place(f, z), p0 * p));
                }
            }
        }
        out.sort_unstable_by_key(|x| x.0);
    }
    fn observation_space(&self, a: ActionId) -> Vec<u16> {
        let count = if a < 2 { 1u32 } else { 1 << self.inst.objects };
        (0..count).map(|z| z as u16).collect()
    }
    fn initial_distribution(&self, out: &mut Vec<(CellState, f64)>) {
        let joint = FactorModel::new(self.inst.clone(), (0..self.inst.objects).collect(), 1);
        joint.initial_distribution(out);
    }
    fn reward_bounds(&self) -> (f64, f64) {
        self.factors.iter().fold((0.0, 0.0), |(lo, hi), f| {
            let (a, b) = f.reward_bounds();
            (lo + a, hi + b)
        })
    }
    /// Each factor draws its own noise, so the product's is their sum.
    fn reward_noise(&self) -> Option<RewardNoise> {
        // Written as (sum of scales) x (one draw's) so that unit scales give `draws x` exactly.
        let one = self.inst.noise(1);
        let s1: f64 = self.factors.iter().map(|f| f.scale).sum();
        let s2: f64 = self.factors.iter().map(|f| f.scale * f.scale).sum();
        Some(RewardNoise {
            bound: s1 * one.bound,
            variance: s2 * one.variance,
        })
    }
    fn deterministic_transitions(&self) -> bool {
        true
    }
    fn abstract_state(&self, s: &CellState, remaining: usize) -> CellState {
        // Every factor's rewards and readings look only at the agent's cells, so the far-object
        // abstraction of the factors applies to their product.
        abstract_far(s, remaining)
    }
}

impl Generative for ProductModel {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> CellState {
        let cells: Vec<usize> = (0..self.inst.objects)
            .map(|_| rng.random_range(0..self.inst.locations))
            .collect();
        CellState::new(self.inst.start, &cells)
    }
    fn step<R: Rng + ?Sized>(
        &self,
        s: &CellState,
        a: ActionId,
        rng: &mut R,
    ) -> Step<CellState, u16> {
        let mut obs = 0;
        let mut reward = 0.0;
        for f in &self.factors {
            let st = f.step(&self.project(s, f), a, rng);
            obs |= Self::place(f, st.obs);
            reward += st.reward;
        }
        let mut next = *s;
        next.agent = next_cell(s.agent, a, self.inst.locations);
        Step { next, obs, reward }
    }
}

/// The joint model (one group) as an object-factored model, for OO-POMCP. Given the reading
/// `z` of `Sense(t)`, its likelihood `[z_t = e_t] prod_{j != t} ((1 - rho)[z_j = e_j] + rho [z_j
/// = z_t])` is a product over objects, so each object's Bayes update is exact. (A factor whose
/// sensed object lies outside it shares one coin across its bits and is not object-factored,
/// hence this wrapper takes the joint model only.)
#[derive(Debug, Clone)]
pub struct ObjectToy {
    model: FactorModel,
}

impl ObjectToy {
    /// The joint model of an instance.
    pub fn new(inst: Arc<Instance>) -> Self {
        let n = inst.objects;
        Self {
            model: FactorModel::new(inst, (0..n).collect(), 1),
        }
    }

    /// The underlying one-group factor model (for exact computations).
    pub fn model(&self) -> &FactorModel {
        &self.model
    }
}

impl Pomdp for ObjectToy {
    type State = CellState;
    type Obs = u16;
    fn num_actions(&self) -> usize {
        self.model.num_actions()
    }
    fn discount(&self) -> f64 {
        self.model.discount()
    }
    fn action_name(&self, a: ActionId) -> String {
        action_label(a)
    }
}

impl Generative for ObjectToy {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> CellState {
        self.model.initial_state(rng)
    }
    fn step<R: Rng + ?Sized>(
        &self,
        s: &CellState,
        a: ActionId,
        rng: &mut R,
    ) -> Step<CellState, u16> {
        self.model.step(s, a, rng)
    }
}

impl ObjectFactored for ObjectToy {
    fn num_objects(&self) -> usize {
        self.model.group.len()
    }
    fn object_domain(&self, _j: usize) -> usize {
        self.model.inst.locations
    }
    fn object_value(&self, s: &CellState, j: usize) -> usize {
        s.cells[j] as usize
    }
    fn with_object(&self, s: &CellState, j: usize, v: usize) -> CellState {
        let mut t = *s;
        t.cells[j] = v as u8;
        t
    }
    fn object_prior(&self, _j: usize) -> Vec<f64> {
        let l = self.model.inst.locations;
        vec![1.0 / l as f64; l]
    }
    fn object_transition(
        &self,
        _s: &CellState,
        _a: ActionId,
        _j: usize,
        v: usize,
    ) -> Vec<(usize, f64)> {
        vec![(v, 1.0)]
    }
    fn object_likelihood(&self, next: &CellState, a: ActionId, o: &u16, j: usize, v: usize) -> f64 {
        if a < 2 {
            return 1.0;
        }
        let t = a - 2;
        let here = u16::from(v == next.agent as usize);
        let zj = (o >> j) & 1;
        if j == t {
            return if zj == here { 1.0 } else { 0.0 };
        }
        let zt = (o >> t) & 1;
        let rho = self.model.inst.rho;
        (if zj == here { 1.0 - rho } else { 0.0 }) + if zj == zt { rho } else { 0.0 }
    }
    fn known_step(&self, s: &CellState, a: ActionId) -> CellState {
        let mut t = *s;
        t.agent = next_cell(s.agent, a, self.model.inst.locations);
        t
    }
}

/// The joint (ground) model, written directly from spec 01's formulas, state by state and
/// observation by observation. It is slow and exists as an oracle: [`FactorModel`] with one
/// group must agree with it exactly.
#[derive(Debug, Clone)]
pub struct JointModel {
    inst: Arc<Instance>,
}

impl JointModel {
    /// The joint model of an instance.
    pub fn new(inst: Arc<Instance>) -> Self {
        Self { inst }
    }
}

impl Pomdp for JointModel {
    type State = CellState;
    type Obs = u16;
    fn num_actions(&self) -> usize {
        2 + self.inst.objects
    }
    fn discount(&self) -> f64 {
        self.inst.gamma
    }
}

impl Explicit for JointModel {
    fn expected_reward(&self, s: &CellState, a: ActionId) -> f64 {
        let p2 = match a {
            LEFT => s.agent().saturating_sub(1),
            RIGHT => (s.agent() + 1).min(self.inst.locations - 1),
            _ => s.agent(),
        };
        let count = s.objects().filter(|&x| x == Some(p2)).count();
        self.inst.r_s[p2] + self.inst.r_o[p2][count]
    }

    fn transitions(&self, s: &CellState, a: ActionId, out: &mut Vec<(CellState, f64)>) {
        out.clear();
        let p2 = match a {
            LEFT => s.agent().saturating_sub(1),
            RIGHT => (s.agent() + 1).min(self.inst.locations - 1),
            _ => s.agent(),
        };
        let cells: Vec<usize> = s.objects().map(|x| x.unwrap_or(FAR as usize)).collect();
        out.push((CellState::new(p2, &cells), 1.0));
    }

    fn observations(&self, a: ActionId, next: &CellState, out: &mut Vec<(u16, f64)>) {
        out.clear();
        if a < 2 {
            out.push((0, 1.0));
            return;
        }
        let t = a - 2;
        let n = self.inst.objects;
        let rho = self.inst.rho;
        let e: Vec<bool> = next.objects().map(|x| x == Some(next.agent())).collect();
        for z in 0..(1u32 << n) {
            let bit = |j: usize| (z >> j) & 1 == 1;
            if bit(t) != e[t] {
                continue;
            }
            let mut p = 1.0;
            for j in (0..n).filter(|&j| j != t) {
                let own = if bit(j) == e[j] { 1.0 - rho } else { 0.0 };
                let copy = if bit(j) == bit(t) { rho } else { 0.0 };
                p *= own + copy;
            }
            if p > 0.0 {
                out.push((z as u16, p));
            }
        }
    }

    fn observation_space(&self, a: ActionId) -> Vec<u16> {
        let count = if a < 2 { 1 } else { 1u32 << self.inst.objects };
        (0..count).map(|z| z as u16).collect()
    }

    fn initial_distribution(&self, out: &mut Vec<(CellState, f64)>) {
        let f = FactorModel::new(self.inst.clone(), (0..self.inst.objects).collect(), 1);
        f.initial_distribution(out);
    }

    fn reward_bounds(&self) -> (f64, f64) {
        table_bounds(&self.inst, 1, self.inst.objects)
    }
    fn reward_noise(&self) -> Option<RewardNoise> {
        Some(self.inst.noise(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::check::{check_model, CheckConfig};
    use crate::rng::{stream, Purpose};

    fn instance(n: usize, l: usize, seed: u64) -> Arc<Instance> {
        let p = GenParams {
            objects: n,
            locations: l,
            ..GenParams::default()
        };
        Arc::new(Instance::generate(&p, &mut stream(seed, Purpose::Instance, &[0])).unwrap())
    }

    fn all_states(model: &impl Explicit<State = CellState>) -> Vec<CellState> {
        let mut init = Vec::new();
        model.initial_distribution(&mut init);
        init.into_iter().map(|(s, _)| s).collect()
    }

    #[test]
    fn one_group_reproduces_the_joint_model() {
        for seed in 0..3 {
            let inst = instance(3, 5, seed);
            let joint = JointModel::new(inst.clone());
            let fm = inst.factored(&Partition::canonical(3, 1).unwrap()).unwrap();
            let factor = &fm.factors()[0];
            let (mut t1, mut t2, mut o1, mut o2) = (vec![], vec![], vec![], vec![]);
            for base in all_states(factor) {
                for p in 0..inst.locations {
                    let cells: Vec<usize> = base.objects().map(|x| x.unwrap()).collect();
                    let s = CellState::new(p, &cells);
                    for a in 0..factor.num_actions() {
                        assert_eq!(factor.expected_reward(&s, a), joint.expected_reward(&s, a));
                        factor.transitions(&s, a, &mut t1);
                        joint.transitions(&s, a, &mut t2);
                        assert_eq!(t1, t2);
                        factor.observations(a, &t1[0].0, &mut o1);
                        joint.observations(a, &t1[0].0, &mut o2);
                        o1.sort_by_key(|x| x.0);
                        assert_eq!(o1.len(), o2.len(), "state {s:?} action {a}");
                        for (x, y) in o1.iter().zip(&o2) {
                            assert_eq!(x.0, y.0);
                            assert!((x.1 - y.1).abs() < 1e-12);
                        }
                    }
                }
            }
            assert_eq!(factor.reward_bounds(), joint.reward_bounds());
        }
    }

    /// Outside-factor sensing against the formula `1/2 sum_c prod_j ((1-rho)[z_j=e_j] + rho[z_j=c])`.
    #[test]
    fn outside_sense_matches_the_coin_formula() {
        let inst = instance(4, 4, 9);
        let fm = inst
            .factored(&Partition::parse("0,1,2/3", 4).unwrap())
            .unwrap();
        let f = &fm.factors()[0];
        let rho = inst.rho;
        let mut out = vec![];
        for s in all_states(f) {
            f.observations(sense(3), &s, &mut out);
            let e: Vec<bool> = s.objects().map(|x| x == Some(s.agent())).collect();
            let total: f64 = out.iter().map(|x| x.1).sum();
            assert!((total - 1.0).abs() < 1e-12);
            for z in 0..8u16 {
                let mut p = 0.0;
                for c in [false, true] {
                    let mut q = 0.5;
                    for (j, &ej) in e.iter().enumerate() {
                        let zj = (z >> j) & 1 == 1;
                        q *= (if zj == ej { 1.0 - rho } else { 0.0 })
                            + (if zj == c { rho } else { 0.0 });
                    }
                    p += q;
                }
                let got = out.iter().find(|x| x.0 == z).map_or(0.0, |x| x.1);
                assert!((got - p).abs() < 1e-12, "z={z} state {s:?}");
            }
        }
    }

    #[test]
    fn every_factorisation_passes_the_model_checker() {
        let inst = instance(4, 6, 3);
        for m in 1..=4 {
            let fm = inst.factored(&Partition::canonical(4, m).unwrap()).unwrap();
            for (i, f) in fm.factors().iter().enumerate() {
                let mut rng = stream(11, Purpose::Validation, &[m as u64, i as u64]);
                let cfg = CheckConfig {
                    probe_states: 6,
                    samples_per_pair: 3000,
                    ..CheckConfig::default()
                };
                let report = check_model(f, &cfg, &mut rng).unwrap();
                assert!(report.passed(), "m={m} factor {i}: {:?}", report.failures);
                assert!(report.comparisons > 50);
            }
        }
    }

    /// The checker must catch a wrong model: here observation probabilities are reported for a
    /// different rho than the one sampled with.
    #[test]
    fn model_checker_catches_a_mismatch() {
        struct Skewed(FactorModel, FactorModel);
        impl Pomdp for Skewed {
            type State = CellState;
            type Obs = u16;
            fn num_actions(&self) -> usize {
                self.0.num_actions()
            }
            fn discount(&self) -> f64 {
                0.9
            }
        }
        impl Explicit for Skewed {
            fn expected_reward(&self, s: &CellState, a: ActionId) -> f64 {
                self.0.expected_reward(s, a)
            }
            fn transitions(&self, s: &CellState, a: ActionId, out: &mut Vec<(CellState, f64)>) {
                self.0.transitions(s, a, out)
            }
            fn observations(&self, a: ActionId, n: &CellState, out: &mut Vec<(u16, f64)>) {
                self.1.observations(a, n, out)
            }
            fn observation_space(&self, a: ActionId) -> Vec<u16> {
                self.0.observation_space(a)
            }
            fn initial_distribution(&self, out: &mut Vec<(CellState, f64)>) {
                self.0.initial_distribution(out)
            }
            fn reward_bounds(&self) -> (f64, f64) {
                self.0.reward_bounds()
            }
        }
        impl Generative for Skewed {
            fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> CellState {
                // Start on top of object 0 so sense readings are informative.
                let s = self.0.initial_state(rng);
                let cells: Vec<usize> = s.objects().map(|x| x.unwrap()).collect();
                CellState::new(cells[0], &cells)
            }
            fn step<R: Rng + ?Sized>(
                &self,
                s: &CellState,
                a: ActionId,
                rng: &mut R,
            ) -> Step<CellState, u16> {
                self.0.step(s, a, rng)
            }
        }
        let inst = instance(2, 3, 1);
        let mut other = (*inst).clone();
        other.rho = 0.2;
        let a = inst.factored(&Partition::canonical(2, 1).unwrap()).unwrap();
        let b = Arc::new(other)
            .factored(&Partition::canonical(2, 1).unwrap())
            .unwrap();
        let skewed = Skewed(a.factors()[0].clone(), b.factors()[0].clone());
        let mut rng = stream(5, Purpose::Validation, &[]);
        let report = check_model(&skewed, &CheckConfig::default(), &mut rng).unwrap();
        assert!(!report.passed());
    }

    #[test]
    fn abstraction_only_hides_far_objects() {
        let inst = instance(3, 10, 2);
        let fm = inst.factored(&Partition::canonical(3, 1).unwrap()).unwrap();
        let f = &fm.factors()[0];
        let s = CellState::new(5, &[5, 7, 1]);
        let a = f.abstract_state(&s, 2);
        let cells: Vec<Option<usize>> = a.objects().collect();
        assert_eq!(cells, vec![Some(5), Some(7), None]);
        assert_eq!(
            f.abstract_state(&a, 1).objects().collect::<Vec<_>>(),
            vec![Some(5), None, None]
        );
    }

    #[test]
    fn instance_validation_names_the_field() {
        let mut inst = (*instance(2, 4, 0)).clone();
        inst.r_o[1].pop();
        let e = inst.validate().unwrap_err().to_string();
        assert!(e.contains("r_o[1]"), "{e}");
        let mut inst = (*instance(2, 4, 0)).clone();
        inst.start = 9;
        assert!(inst
            .validate()
            .unwrap_err()
            .to_string()
            .contains("start = 9"));
        let mut inst = (*instance(2, 4, 0)).clone();
        inst.gamma = 1.0;
        assert!(inst.validate().unwrap_err().to_string().contains("gamma"));
    }

    /// A saved instance loads back bit for bit, so a run on the file repeats the original.
    #[test]
    fn json_round_trip_is_exact() {
        for seed in 0..20 {
            let inst = instance(4, 10, seed);
            let text = serde_json::to_string(&*inst).unwrap();
            let back: Instance = serde_json::from_str(&text).unwrap();
            assert_eq!(&back, &*inst);
        }
    }

    #[test]
    fn reward_range_is_below_the_a_priori_range() {
        let inst = instance(4, 10, 0);
        // By hand from the instance's tables: every cell and count, plus the noise band.
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for l in 0..inst.locations {
            for k in 0..=inst.objects {
                lo = lo.min(inst.r_s[l] + inst.r_o[l][k]);
                hi = hi.max(inst.r_s[l] + inst.r_o[l][k]);
            }
        }
        let expected = hi - lo + 2.0 * inst.noise_trunc;
        assert!(
            (inst.reward_range() - expected).abs() < 1e-12,
            "{} vs {expected}",
            inst.reward_range()
        );
        assert!(expected <= 1.0 + 40.0 + 0.6 + 1e-12, "{expected}");
    }
}
