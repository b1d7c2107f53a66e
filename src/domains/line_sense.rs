//! # The Appendix B toy OO-POMDP ("line-sense")
//!
//! `n` static objects on `L` cells, a known agent cell, actions `Left`, `Right`, `Sense(t)`
//! per object `t`. Spec 01 fixes what the paper leaves open; in short:
//! - `Sense(t)` observes the bit vector `z_j = [x_j == p]`. The sensed object's bit is exact;
//!   every other bit is its own indicator with probability `1 - rho`, and a copy of `z_t` with
//!   probability `rho` (the ".5 conditional dependency").
//! - The reward of a step into cell `p'` is `r_s[p'] + r_o[p'][count(p')]` plus truncated
//!   Gaussian noise, where `r_o[l][k]` is a random, non-additive function of the object count.
//!
//! [`LineSense`] states the domain once, as an [`ObjectDomain`]; `M_C`, its product and the
//! joint model are derived ([`crate::model::object`]). Factor `i` holds the agent cell and its
//! own objects, earns `r_s / |C| + r_o[p'][count_i(p')]`, and, when the sensed object lies
//! outside it, replaces `z_t` by a fair coin (its maximum-entropy stand-in). A reading has a
//! bit per object of the group, in group order.
//!
//! ## References
//! - Appendix B of the seed paper; `shared/spec/01-toy-oo-pomdp.md`.

use crate::error::{
    check_closed, check_count, check_half_open, check_nonneg, Error, Result, MAX_MAGNITUDE,
};
use crate::model::object::{self, ObjState, ObjectDomain, Value};
use crate::model::partition::Partition;
use crate::model::{ActionId, ObjectHints, RewardNoise};
use crate::rng::{stream, Purpose};
use crate::stats::TruncatedNormal;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

pub use crate::model::object::RewardScale;

/// Most objects a model may hold (an observation is a `u16` bit vector over a factor's objects).
pub const MAX_OBJECTS: usize = 14;
/// Most cells on the line (cells are `u8`; 255 marks an object abstracted away as far).
pub const MAX_LOCATIONS: usize = 254;
/// Marks an object that cannot matter within the remaining horizon (see [`crate::model::Explicit::abstract_state`]).
pub const FAR: Value = u8::MAX as Value;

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
        let g = self;
        check_fields(
            g.objects,
            g.locations,
            g.gamma,
            g.rho,
            g.noise_sd,
            g.noise_trunc,
        )?;
        check_nonneg("bonus_scale", self.bonus_scale)
    }
}

/// The ranges shared by generation parameters and instances.
fn check_fields(n: usize, l: usize, gamma: f64, rho: f64, sd: f64, trunc: f64) -> Result<()> {
    check_count("objects", n, 1, MAX_OBJECTS)?;
    check_count("locations", l, 1, MAX_LOCATIONS)?;
    check_half_open("gamma", gamma, 0.0, 1.0)?;
    check_closed("rho", rho, 0.0, 1.0)?;
    check_nonneg("noise_sd", sd)?;
    check_nonneg("noise_trunc", trunc)
}

/// One generated instance of the toy (the line-sense domain): the reward tables and the start
/// cell. Exported to and loaded from JSON so a run can be repeated on the very same instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineSense {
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

impl LineSense {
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
        let i = self;
        check_fields(
            i.objects,
            i.locations,
            i.gamma,
            i.rho,
            i.noise_sd,
            i.noise_trunc,
        )?;
        let sized = |what: String, got: usize, want: usize, per: &str| {
            if got == want {
                Ok(())
            } else {
                let why = format!("{what} has {got} entries, but {per} needs {want}");
                Err(Error::invalid("instance", why))
            }
        };
        let cells = format!("locations = {}", self.locations);
        sized("r_s".into(), self.r_s.len(), self.locations, &cells)?;
        sized("r_o".into(), self.r_o.len(), self.locations, &cells)?;
        let counts = format!("objects = {} (counts 0..={})", self.objects, self.objects);
        for (l, row) in self.r_o.iter().enumerate() {
            sized(format!("r_o[{l}]"), row.len(), self.objects + 1, &counts)?;
        }
        let m = MAX_MAGNITUDE;
        for (l, v) in self.r_s.iter().enumerate() {
            check_closed(&format!("r_s[{l}]"), *v, -m, m)?;
        }
        for (l, row) in self.r_o.iter().enumerate() {
            for (k, v) in row.iter().enumerate() {
                check_closed(&format!("r_o[{l}][{k}]"), *v, -m, m)?;
            }
        }
        check_count("start", self.start, 0, self.locations - 1)
    }

    /// Read and validate an instance file.
    pub fn load(path: &Path) -> Result<Self> {
        let inst: Self = crate::io::read_json(path, "a line-sense instance")?;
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

    /// The reward noise: `N(0, noise_sd^2)` truncated to `[-noise_trunc, noise_trunc]`.
    fn noise_law(&self) -> TruncatedNormal {
        TruncatedNormal {
            sd: self.noise_sd,
            bound: self.noise_bound(),
        }
    }

    /// The variance of one draw of the reward noise.
    pub fn noise_variance(&self) -> f64 {
        self.noise_law().variance()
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
}

/// Generate the instances of a run: instance `i` from the stream `(seed, instance, i)`,
/// refused when `count` of them would not fit the memory ceiling.
pub fn generate_instances(gen: &GenParams, count: usize, seed: u64) -> Result<Vec<LineSense>> {
    // Checked before any is made: the first instance's size (as JSON, a generous measure of
    // its memory) times the count, against the memory ceiling.
    let first = LineSense::generate(gen, &mut stream(seed, Purpose::Instance, &[0]))?;
    let each = serde_json::to_vec(&first).map_or(4096, |v| v.len()) as f64;
    crate::limits::Limits::current().memory(
        "these instances",
        "--instances",
        each * count as f64,
    )?;
    (0..count)
        .map(|i| LineSense::generate(gen, &mut stream(seed, Purpose::Instance, &[i as u64])))
        .collect()
}

/// `(min, max)` realised reward of a factor with `group_len` objects among `m` factors.
fn table_bounds(inst: &LineSense, m: usize, group_len: usize) -> (f64, f64) {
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
pub type FactorModel = object::FactorModel<LineSense>;
/// The factored model `M_C` of one instance.
pub type FactoredLineSense = object::Factorisation<LineSense>;
/// `M_C` assembled as one POMDP (the class of Theorem 1's left side).
pub type ProductModel = object::ProductModel<LineSense>;
/// The joint model as an object-factored model, for OO-POMCP. Given the reading `z` of
/// `Sense(t)`, its likelihood `[z_t = e_t] prod_{j != t} ((1 - rho)[z_j = e_j] + rho [z_j =
/// z_t])` is a product over objects, so each object's Bayes update is exact. (A factor whose
/// sensed object lies outside it shares one coin across its bits and is not object-factored.)
pub type ObjectToy = object::JointModel<LineSense>;

/// A state from the agent cell and the objects' cells.
pub fn cell_state(agent: usize, cells: &[usize]) -> CellState {
    let c: Vec<Value> = cells.iter().map(|&x| x as Value).collect();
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
fn here_mask(p: u8, cells: &[Value]) -> u16 {
    cells.iter().enumerate().fold(
        0,
        |m, (j, &c)| if c == Value::from(p) { m | (1 << j) } else { m },
    )
}

/// `rho^j` or `(1 - rho)^j`, by repeated multiplication (as the tables of the first version).
fn power(x: f64, j: usize) -> f64 {
    (0..j).fold(1.0, |acc, _| acc * x)
}

impl ObjectDomain for LineSense {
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
    fn prior_weight(&self, group: &[usize], _values: &[Value]) -> f64 {
        1.0 / self.locations.pow(group.len() as u32) as f64
    }
    fn sample_object<R: Rng + ?Sized>(&self, _j: usize, rng: &mut R) -> Value {
        rng.random_range(0..self.locations) as Value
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
    fn group_reward(&self, p: &u8, a: ActionId, _group: &[usize], values: &[Value]) -> f64 {
        let p2 = next_cell(*p, a, self.locations);
        self.r_o[p2 as usize][values.iter().filter(|&&c| c == Value::from(p2)).count()]
    }
    fn reward_bounds(&self, group: &[usize], factors: usize) -> (f64, f64) {
        table_bounds(self, factors, group.len())
    }
    fn reward_noise(&self) -> Option<RewardNoise> {
        Some(RewardNoise {
            bound: self.noise_bound(),
            variance: self.noise_variance(),
        })
    }
    fn sample_noise<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.noise_law().sample(rng)
    }

    fn observations(
        &self,
        p: &u8,
        a: ActionId,
        group: &[usize],
        cells: &[Value],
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
        cells: &[Value],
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
        object::scatter_bits(group, z.into()) as u16
    }
    fn merge(&self, a: u16, b: u16) -> u16 {
        a | b
    }
    fn no_reading(&self) -> u16 {
        0
    }
    fn object_likelihood(&self, p: &u8, a: ActionId, o: &u16, j: usize, v: Value) -> f64 {
        if a < 2 {
            return 1.0;
        }
        let t = a - 2;
        let here = u16::from(v == Value::from(*p));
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
    fn abstract_values(&self, p: &u8, _group: &[usize], cells: &mut [Value], remaining: usize) {
        for c in cells.iter_mut() {
            if *c != FAR && (*c as isize - *p as isize).unsigned_abs() > remaining {
                *c = FAR;
            }
        }
    }
}

/// The toy gives a planner no hints.
impl ObjectHints for LineSense {
    type Summary = ();

    /// Each object's reading is its own bit, read beside the targeted object's bit (which the
    /// others copy with probability rho, so an object's likelihood reads both): a group's
    /// part is its objects' bits and the target's.
    fn group_reading(&self, a: ActionId, group: &[usize], o: &u16) -> Option<u16> {
        if a < 2 {
            return Some(0);
        }
        let mask = group.iter().fold(1u16 << (a - 2), |m, &j| m | 1 << j);
        Some(o & mask)
    }
}
