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
//! [`Instance`] states the domain once, as an [`ObjectDomain`]; the factored model `M_C`, its
//! product and the joint model are derived ([`crate::model::object`]). Factor `i` holds the
//! agent cell and its own objects, earns `r_s / |C| + r_o[p'][count_i(p')]` (the shared term
//! `r_s` split evenly), and, when the sensed object lies outside it, replaces `z_t` by a fair
//! coin (its maximum-entropy stand-in). A reading is a bit per object of the group, in group
//! order; placed into the joint reading, bit `k` goes to the group's `k`-th object.
//!
//! ## References
//! - Appendix B of the seed paper; `shared/spec/01-toy-oo-pomdp.md`.

use crate::error::{check_closed, check_half_open, Error, Result};
use crate::model::object::{self, ObjState, ObjectDomain};
use crate::model::partition::Partition;
use crate::model::{ActionId, RewardNoise};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use statrs::distribution::{Continuous, ContinuousCDF, Normal};
use std::path::Path;
use std::sync::Arc;

pub use crate::model::object::RewardScale;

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
        object::Factorisation::new(self.clone(), partition, scale)
    }

    fn draw_noise<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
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
/// objects, in group order ([`FAR`] for an object abstracted away).
pub type CellState = ObjState<u8>;
/// The model of one factor `G_i` of `M_C`.
pub type FactorModel = object::FactorModel<Instance>;
/// The factored model `M_C` of one instance.
pub type FactoredLineSense = object::Factorisation<Instance>;
/// `M_C` assembled as one POMDP (the class of Theorem 1's left side).
pub type ProductModel = object::ProductModel<Instance>;
/// The joint model as an object-factored model, for OO-POMCP. Given the reading `z` of
/// `Sense(t)`, its likelihood `[z_t = e_t] prod_{j != t} ((1 - rho)[z_j = e_j] + rho [z_j =
/// z_t])` is a product over objects, so each object's Bayes update is exact. (A factor whose
/// sensed object lies outside it shares one coin across its bits and is not object-factored.)
pub type ObjectToy = object::ObjectModel<Instance>;

/// A state from the agent cell and the objects' cells.
pub fn cell_state(agent: usize, cells: &[usize]) -> CellState {
    let c: Vec<u8> = cells.iter().map(|&x| x as u8).collect();
    ObjState::new(agent as u8, &c)
}

fn next_cell(p: u8, a: ActionId, locations: usize) -> u8 {
    match a {
        LEFT => p.saturating_sub(1),
        RIGHT => (p + 1).min(locations as u8 - 1),
        _ => p,
    }
}

/// Bit `j` set when object `j` of `cells` is in cell `p`.
fn here_mask(p: u8, cells: &[u8]) -> u16 {
    cells
        .iter()
        .enumerate()
        .fold(0, |m, (j, &c)| if c == p { m | (1 << j) } else { m })
}

/// `rho^j` or `(1 - rho)^j`, by repeated multiplication (as the tables of the first version).
fn power(x: f64, j: usize) -> f64 {
    (0..j).fold(1.0, |acc, _| acc * x)
}

impl ObjectDomain for Instance {
    type Known = u8;
    type Obs = u16;

    fn num_objects(&self) -> usize {
        self.objects
    }
    fn object_domain(&self, _j: usize) -> usize {
        self.locations
    }
    fn num_actions(&self) -> usize {
        2 + self.objects
    }
    fn discount(&self) -> f64 {
        self.gamma
    }
    fn action_name(&self, a: ActionId) -> String {
        match a {
            LEFT => "Left".into(),
            RIGHT => "Right".into(),
            t => format!("Sense({})", t - 2),
        }
    }
    fn initial_known(&self) -> u8 {
        self.start as u8
    }
    fn object_prior(&self, _j: usize) -> Vec<f64> {
        vec![1.0 / self.locations as f64; self.locations]
    }
    /// `1 / L^|G|`, in one division.
    fn prior_weight(&self, group: &[usize], _values: &[u8]) -> f64 {
        1.0 / self.locations.pow(group.len() as u32) as f64
    }
    fn sample_object<R: Rng + ?Sized>(&self, _j: usize, rng: &mut R) -> u8 {
        rng.random_range(0..self.locations) as u8
    }
    fn known_step(&self, p: &u8, a: ActionId) -> u8 {
        next_cell(*p, a, self.locations)
    }
    fn deterministic(&self) -> bool {
        true
    }
    fn shared_reward(&self, p: &u8, a: ActionId) -> f64 {
        self.r_s[next_cell(*p, a, self.locations) as usize]
    }
    fn group_reward(&self, p: &u8, a: ActionId, _group: &[usize], values: &[u8]) -> f64 {
        let p2 = next_cell(*p, a, self.locations);
        self.r_o[p2 as usize][values.iter().filter(|&&c| c == p2).count()]
    }
    fn reward_bounds(&self, group: &[usize], factors: usize) -> (f64, f64) {
        table_bounds(self, factors, group.len())
    }
    fn reward_noise(&self) -> Option<RewardNoise> {
        Some(self.noise(1))
    }
    fn sample_noise<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.draw_noise(rng)
    }

    fn observations(
        &self,
        p: &u8,
        a: ActionId,
        group: &[usize],
        cells: &[u8],
        out: &mut Vec<(u16, f64)>,
    ) {
        out.clear();
        if a < 2 {
            out.push((0, 1.0));
            return;
        }
        let tpos = group.iter().position(|&o| o == a - 2);
        let e = here_mask(*p, cells);
        let full: u16 = ((1u32 << group.len()) - 1) as u16;
        // Each bit in `free` independently keeps its own indicator (1 - rho) or copies the
        // reference bit `c` (rho); flipping it to `c` is the same as xor-ing it.
        let push_subsets = |free: u16, weight: f64, out: &mut Vec<(u16, f64)>| {
            let nfree = free.count_ones() as usize;
            let mut sub = free;
            loop {
                let k = sub.count_ones() as usize;
                let p = weight * power(self.rho, k) * power(1.0 - self.rho, nfree - k);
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
                let reference = if (e >> t) & 1 == 1 { full } else { 0 };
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
    fn sample_observation<R: Rng + ?Sized>(
        &self,
        p: &u8,
        a: ActionId,
        group: &[usize],
        cells: &[u8],
        rng: &mut R,
    ) -> u16 {
        if a < 2 {
            return 0;
        }
        let tpos = group.iter().position(|&o| o == a - 2);
        let e = here_mask(*p, cells);
        let reference = match tpos {
            Some(t) => (e >> t) & 1 == 1,
            None => rng.random_bool(0.5),
        };
        let mut z = e;
        for j in 0..group.len() {
            if Some(j) != tpos && rng.random_bool(self.rho) {
                z = (z & !(1 << j)) | (u16::from(reference) << j);
            }
        }
        z
    }
    fn observation_space(&self, a: ActionId, group: &[usize]) -> Vec<u16> {
        (0..self.observation_count(a, group) as u32)
            .map(|z| z as u16)
            .collect()
    }
    fn observation_count(&self, a: ActionId, group: &[usize]) -> u64 {
        if a < 2 {
            1
        } else {
            1 << group.len()
        }
    }
    fn place(&self, group: &[usize], z: u16) -> u16 {
        group
            .iter()
            .enumerate()
            .fold(0, |acc, (k, &o)| acc | (((z >> k) & 1) << o))
    }
    fn merge(&self, a: u16, b: u16) -> u16 {
        a | b
    }
    fn no_reading(&self) -> u16 {
        0
    }
    fn object_likelihood(&self, p: &u8, a: ActionId, o: &u16, j: usize, v: u8) -> f64 {
        if a < 2 {
            return 1.0;
        }
        let t = a - 2;
        let here = u16::from(v == *p);
        let zj = (o >> j) & 1;
        if j == t {
            return if zj == here { 1.0 } else { 0.0 };
        }
        let zt = (o >> t) & 1;
        (if zj == here { 1.0 - self.rho } else { 0.0 }) + if zj == zt { self.rho } else { 0.0 }
    }
    /// An object farther than `remaining` cells from the agent can influence neither a reward
    /// (which reads the agent's next cell) nor a reading (which reads the agent's cell) within
    /// `remaining` steps, since the agent moves at most one cell a step.
    fn abstract_values(&self, p: &u8, _group: &[usize], cells: &mut [u8], remaining: usize) {
        for c in cells.iter_mut() {
            if *c != FAR && (*c as isize - *p as isize).unsigned_abs() > remaining {
                *c = FAR;
            }
        }
    }
}
