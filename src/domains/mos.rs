//! # Multi-Object Search (MOS)
//!
//! A robot searches an indoor map for `n <= 16` objects that do not move (Wandzel et al. 2019).
//! - **Maps**: [`super::indoor_map`] (four shipped, each about 500 free cells in 6 to 10 rooms).
//! - **Objects.** Object `j`'s value is `cell * 2 + found`. The agent's prior is uniform over
//!   the free cells, not found. The true world is laid out in clusters ([`Mos::sample_world`]):
//!   three cluster centres drawn uniformly among the free cells, with spreads 1, 2 and 4 cells;
//!   each object joins a cluster uniformly and lies at the centre plus a rounded 2-D Gaussian
//!   offset, redrawn until it is a free cell. The prior does not hold the clusters (a factored
//!   belief cannot), as in the paper.
//! - **Actions.** MOVE one cell north, east, south or west (legal only onto a free cell), LOOK
//!   in each of the four directions, FIND, and MOVE to each room's centre (legal unless the
//!   robot stands on it), over a topological map whose edges are the shortest paths.
//! - **Rewards.** FIND declares found every object not yet found in the robot's cell: +1000
//!   for each, or -1000 when there is none. Every other action costs -10, and a move also
//!   costs 1 per cell of the shortest path travelled. The episode ends when every object is
//!   found; FIND's reading reports which objects are found, so the agent knows the end.
//! - **Sensor.** LOOK sees the fan of free cells within 4 cells (Euclidean) of the robot and
//!   within 45 degrees of the direction, with an unblocked line of sight, the robot's own
//!   cell included. An object in the fan is detected with probability `accuracy`, at a cell
//!   of the fan drawn with weight `exp(-d^2 / (2 sigma^2))` (`d`: distance to its true cell;
//!   `sigma = 0`: its true cell); otherwise, and outside the fan, it reads NULL. A reading is
//!   a code per object: 0 NULL, 1 found (after FIND), `2 + cell` detected.
//! - **Score**: the undiscounted cumulative reward (the paper's); planning uses `gamma = 0.95`.
//!
//! **`M_C`**: a factor holds the robot and its objects; it pays the action costs split evenly
//! and FIND's reward on its own objects (so a wrong FIND costs -1000 in each factor without
//! an object there: the product model is not the joint model on FIND; the planners use the
//! joint model).
//!
//! **Preferred actions** read the history only: the last cell each object was detected at
//! (cleared by a LOOK that covers it and does not see it, or a FIND there that finds nothing)
//! and whether FIND reported it found (the Known baseline is given every cell). FIND when a
//! detected object is in the robot's cell; else the one-cell moves towards the nearest
//! detected object; else LOOKs and room moves.

use super::indoor_map::{Map, DIRS};
use crate::error::{check_closed, check_count, check_nonneg, Result};
use crate::model::object::{JointModel, ObjectDomain, Value, MAX_OBJECTS};
use crate::model::{ActionId, ObjectHints};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The sensor's range, in cells.
pub const RANGE: i32 = 4;
/// FIND's reward per object found (and its penalty when none is).
pub const FIND_REWARD: f64 = 1000.0;
/// The cost of every action but FIND.
pub const STEP_COST: f64 = -10.0;
/// The cost per cell moved.
pub const MOVE_COST: f64 = -1.0;
/// The first LOOK action (LOOK north, east, south, west follow MOVE in the same order).
pub const LOOK: ActionId = 4;
/// FIND.
pub const FIND: ActionId = 8;
/// The first move to a room's centre.
pub const ROOM_MOVES: ActionId = 9;

/// The robot: its cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Robot {
    /// Free-cell index.
    pub cell: u16,
}

/// A reading: a code per object (0 NULL, 1 found, `2 + cell` detected).
pub type MosObs = [u16; MAX_OBJECTS];

/// MOS on a map with `n` objects and a sensor.
#[derive(Debug, Clone)]
pub struct Mos {
    map: Arc<Map>,
    n: usize,
    accuracy: f64,
    sigma: f64,
    gamma: f64,
    /// `fans[cell * 4 + d]`: the cells LOOK `d` sees, sorted, each with its detection weights'
    /// normaliser.
    fans: Vec<Vec<(u16, f64)>>,
}

impl Mos {
    /// `objects` in `1..=16` (and at most the free cells); `accuracy` in `[0, 1]`, `sigma >= 0`.
    pub fn new(map: Map, objects: usize, accuracy: f64, sigma: f64) -> Result<Self> {
        check_count("objects", objects, 1, MAX_OBJECTS.min(map.free_cells()))?;
        check_closed("sensor accuracy", accuracy, 0.0, 1.0)?;
        check_nonneg("sensor sigma", sigma)?;
        let mut fans = Vec::with_capacity(map.free_cells() * 4);
        for c in 0..map.free_cells() {
            for (dx, dy) in DIRS {
                let fan = map.fan_cells(c, (dx, dy), RANGE);
                let mut with = Vec::with_capacity(fan.len());
                for &t in &fan {
                    let z = fan
                        .iter()
                        .map(|&u| weight(&map, sigma, t as usize, u as usize))
                        .sum();
                    with.push((t, z));
                }
                fans.push(with);
            }
        }
        Ok(Self {
            map: Arc::new(map),
            n: objects,
            accuracy,
            sigma,
            gamma: 0.95,
            fans,
        })
    }

    /// Set the discount, in `[0, 1)`.
    pub fn set_gamma(&mut self, gamma: f64) -> Result<()> {
        crate::error::check_half_open("gamma", gamma, 0.0, 1.0)?;
        self.gamma = gamma;
        Ok(())
    }
    /// The map.
    pub fn map(&self) -> &Map {
        &self.map
    }
    /// The joint model the planners run on.
    pub fn joint_model(self) -> JointModel<Self> {
        JointModel::new(Arc::new(self))
    }
    /// The cells LOOK `d` from `cell` sees, with normalisers.
    pub fn fan(&self, cell: usize, d: usize) -> &[(u16, f64)] {
        &self.fans[cell * 4 + d]
    }
    /// `P(code | object at value v)` after `a`, the robot at `r`.
    fn code_likelihood(&self, r: &Robot, a: ActionId, v: Value, code: u16) -> f64 {
        let (cell, found) = ((v / 2) as usize, v % 2 == 1);
        match a {
            FIND => f64::from(u8::from(code == u16::from(found))),
            _ if (LOOK..FIND).contains(&a) => {
                let fan = self.fan(r.cell as usize, a - LOOK);
                let Ok(k) = fan.binary_search_by_key(&(cell as u16), |e| e.0) else {
                    return f64::from(u8::from(code == 0));
                };
                match code {
                    0 => 1.0 - self.accuracy,
                    1 => 0.0,
                    c if fan.binary_search_by_key(&(c - 2), |e| e.0).is_ok() => {
                        self.accuracy * weight(&self.map, self.sigma, cell, (c - 2) as usize)
                            / fan[k].1
                    }
                    _ => 0.0,
                }
            }
            _ => f64::from(u8::from(code == 0)),
        }
    }
    /// Every code an object at `v` can give after `a`, with its probability.
    fn codes(&self, r: &Robot, a: ActionId, v: Value, out: &mut Vec<(u16, f64)>) {
        out.clear();
        if a == FIND {
            out.push((v % 2, 1.0));
        } else if (LOOK..FIND).contains(&a) {
            for &(t, _) in self.fan(r.cell as usize, a - LOOK) {
                let p = self.code_likelihood(r, a, v, t + 2);
                if p > 0.0 {
                    out.push((t + 2, p));
                }
            }
            let p0 = self.code_likelihood(r, a, v, 0);
            if p0 > 0.0 {
                out.push((0, p0));
            }
        } else {
            out.push((0, 1.0));
        }
    }
    fn target(&self, r: &Robot, a: ActionId) -> usize {
        let c = r.cell as usize;
        match a {
            0..4 => self.map.neighbour(c, a).unwrap_or(c),
            _ if a >= ROOM_MOVES => self.map.rooms[a - ROOM_MOVES].1 as usize,
            _ => c,
        }
    }
}

/// Every reading of `out` times every code of the object at `pos`.
fn extend(out: &mut Vec<(MosObs, f64)>, pos: usize, codes: &[(u16, f64)]) {
    let prev = std::mem::take(out);
    for (o, p) in prev {
        for &(c, q) in codes {
            let mut o = o;
            o[pos] = c;
            out.push((o, p * q));
        }
    }
}

fn weight(map: &Map, sigma: f64, a: usize, b: usize) -> f64 {
    let ((x0, y0), (x1, y1)) = (map.cell(a), map.cell(b));
    let d2 = f64::from((x0 - x1).pow(2) + (y0 - y1).pow(2));
    if sigma == 0.0 {
        f64::from(u8::from(d2 == 0.0))
    } else {
        (-d2 / (2.0 * sigma * sigma)).exp()
    }
}

impl ObjectDomain for Mos {
    type Known = Robot;
    type Obs = MosObs;

    fn num_objects(&self) -> usize {
        self.n
    }
    fn object_domain(&self, _j: usize) -> usize {
        2 * self.map.free_cells()
    }
    fn num_actions(&self) -> usize {
        ROOM_MOVES + self.map.rooms.len()
    }
    fn discount(&self) -> f64 {
        self.gamma
    }
    fn action_name(&self, a: ActionId) -> String {
        let dir = ["N", "E", "S", "W"];
        match a {
            0..4 => format!("Move{}", dir[a]),
            LOOK..FIND => format!("Look{}", dir[a - LOOK]),
            FIND => "Find".into(),
            _ => format!("MoveTo{}", self.map.rooms[a - ROOM_MOVES].0),
        }
    }
    /// The robot starts at the centre of the first room.
    fn initial_known(&self) -> Robot {
        Robot {
            cell: self.map.rooms[0].1,
        }
    }
    fn object_prior(&self, _j: usize) -> Vec<f64> {
        let f = self.map.free_cells();
        (0..2 * f)
            .map(|v| if v % 2 == 0 { 1.0 / f as f64 } else { 0.0 })
            .collect()
    }
    fn sample_object<R: Rng + ?Sized>(&self, _j: usize, rng: &mut R) -> Value {
        2 * rng.random_range(0..self.map.free_cells()) as Value
    }
    fn sample_world<R: Rng + ?Sized>(&self, rng: &mut R, values: &mut [Value]) -> bool {
        let f = self.map.free_cells();
        let centres: Vec<usize> = (0..3).map(|_| rng.random_range(0..f)).collect();
        for v in values.iter_mut() {
            let k = rng.random_range(0..3);
            let (sigma, (x, y)) = ([1.0, 2.0, 4.0][k], self.map.cell(centres[k]));
            let mut cell = centres[k];
            for _ in 0..1000 {
                let dx: f64 = StandardNormal.sample(rng);
                let dy: f64 = StandardNormal.sample(rng);
                let at = self.map.at(
                    x + (sigma * dx).round() as i32,
                    y + (sigma * dy).round() as i32,
                );
                if let Some(c) = at {
                    cell = c;
                    break;
                }
            }
            *v = 2 * cell as Value;
        }
        true
    }
    fn known_step(&self, r: &Robot, a: ActionId) -> Robot {
        Robot {
            cell: self.target(r, a) as u16,
        }
    }
    fn object_transition(
        &self,
        r: &Robot,
        a: ActionId,
        _j: usize,
        v: Value,
        out: &mut Vec<(Value, f64)>,
    ) {
        out.clear();
        let hit = a == FIND && v == 2 * r.cell;
        out.push((if hit { v + 1 } else { v }, 1.0));
    }
    fn sample_objects<R: Rng + ?Sized>(
        &self,
        r: &Robot,
        a: ActionId,
        _g: &[usize],
        values: &mut [Value],
        _rng: &mut R,
    ) {
        if a == FIND {
            values
                .iter_mut()
                .filter(|v| **v == 2 * r.cell)
                .for_each(|v| *v += 1);
        }
    }
    fn deterministic(&self) -> bool {
        true
    }
    fn shared_reward(&self, r: &Robot, a: ActionId) -> f64 {
        match a {
            FIND => 0.0,
            _ => {
                STEP_COST + MOVE_COST * self.map.distance(r.cell as usize, self.target(r, a)) as f64
            }
        }
    }
    fn group_reward(&self, r: &Robot, a: ActionId, _group: &[usize], values: &[Value]) -> f64 {
        if a != FIND {
            return 0.0;
        }
        match values.iter().filter(|&&v| v == 2 * r.cell).count() {
            0 => -FIND_REWARD,
            k => FIND_REWARD * k as f64,
        }
    }
    fn reward_bounds(&self, group: &[usize], factors: usize) -> (f64, f64) {
        let far = (0..self.map.free_cells())
            .flat_map(|c| self.map.rooms.iter().map(move |r| (c, r.1 as usize)))
            .map(|(c, r)| self.map.distance(c, r))
            .max()
            .unwrap_or(0);
        let lo = (STEP_COST + MOVE_COST * far as f64) / factors as f64;
        (lo.min(-FIND_REWARD), FIND_REWARD * group.len() as f64)
    }
    fn observations(
        &self,
        next: &Robot,
        a: ActionId,
        group: &[usize],
        values: &[Value],
        out: &mut Vec<(MosObs, f64)>,
    ) {
        out.clear();
        out.push(([0; MAX_OBJECTS], 1.0));
        let mut codes = Vec::new();
        for (pos, &v) in values.iter().enumerate().take(group.len()) {
            self.codes(next, a, v, &mut codes);
            extend(out, pos, &codes);
        }
    }
    fn sample_observation<R: Rng + ?Sized>(
        &self,
        next: &Robot,
        a: ActionId,
        _g: &[usize],
        values: &[Value],
        rng: &mut R,
    ) -> MosObs {
        let mut o = [0; MAX_OBJECTS];
        for (pos, &v) in values.iter().enumerate() {
            o[pos] = match a {
                FIND => v % 2,
                _ if (LOOK..FIND).contains(&a) => {
                    let fan = self.fan(next.cell as usize, a - LOOK);
                    let cell = (v / 2) as usize;
                    let seen = fan.binary_search_by_key(&(cell as u16), |e| e.0).is_ok();
                    if !seen || rng.random::<f64>() >= self.accuracy {
                        0
                    } else if self.sigma == 0.0 {
                        cell as u16 + 2
                    } else {
                        let z = fan
                            .iter()
                            .find(|e| e.0 as usize == cell)
                            .expect("in the fan")
                            .1;
                        let u = rng.random::<f64>() * z;
                        let mut acc = 0.0;
                        let pick = fan.iter().find(|e| {
                            acc += weight(&self.map, self.sigma, cell, e.0 as usize);
                            u < acc
                        });
                        pick.unwrap_or(&fan[fan.len() - 1]).0 + 2
                    }
                }
                _ => 0,
            };
        }
        o
    }
    /// Every code combination (`(free cells + 1)^group` for LOOK: small instances only).
    fn observation_space(&self, a: ActionId, group: &[usize]) -> Vec<MosObs> {
        let codes: Vec<(u16, f64)> = match a {
            FIND => vec![(0, 1.0), (1, 1.0)],
            _ if (LOOK..FIND).contains(&a) => (0..self.map.free_cells() as u16 + 2)
                .filter_map(|c| (c != 1).then_some((c, 1.0)))
                .collect(),
            _ => vec![(0, 1.0)],
        };
        let mut out = vec![([0; MAX_OBJECTS], 1.0)];
        (0..group.len()).for_each(|pos| extend(&mut out, pos, &codes));
        out.into_iter().map(|(o, _)| o).collect()
    }
    fn place(&self, group: &[usize], z: MosObs) -> MosObs {
        let mut o = [0; MAX_OBJECTS];
        for (pos, &j) in group.iter().enumerate() {
            o[j] = z[pos];
        }
        o
    }
    fn merge(&self, a: MosObs, b: MosObs) -> MosObs {
        std::array::from_fn(|k| a[k].max(b[k]))
    }
    fn no_reading(&self) -> MosObs {
        [0; MAX_OBJECTS]
    }
    fn object_likelihood(&self, next: &Robot, a: ActionId, o: &MosObs, j: usize, v: Value) -> f64 {
        self.code_likelihood(next, a, v, o[j])
    }
    fn is_terminal_state(&self, _r: &Robot, _group: &[usize], values: &[Value]) -> bool {
        !values.is_empty() && values.iter().all(|v| v % 2 == 1)
    }
    fn legal_actions(&self, r: &Robot, out: &mut Vec<ActionId>) {
        out.clear();
        let c = r.cell as usize;
        out.extend((0..4).filter(|&d| self.map.neighbour(c, d).is_some()));
        out.extend(LOOK..=FIND);
        out.extend(
            (0..self.map.rooms.len())
                .filter(|&k| self.map.rooms[k].1 as usize != c)
                .map(|k| ROOM_MOVES + k),
        );
    }
}

/// What smart knowledge keeps of one object (history only, or the Known baseline's gift).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sighting {
    /// The cell it was last detected at, while no later reading ruled that cell out.
    pub last_seen: Option<u16>,
    /// Whether FIND has found it.
    pub found: bool,
}

/// The history summary of smart knowledge: one [`Sighting`] per object.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MosSummary(pub Vec<Sighting>);

impl ObjectHints for Mos {
    type Summary = MosSummary;

    /// Each object's reading is its own entry.
    fn group_reading(&self, _a: ActionId, group: &[usize], o: &MosObs) -> Option<MosObs> {
        let mut part = [0; MAX_OBJECTS];
        for &j in group {
            part[j] = o[j];
        }
        Some(part)
    }

    fn initial_summary(&self) -> MosSummary {
        MosSummary(vec![Sighting::default(); self.n])
    }
    fn given_summary(&self, values: &[Value], k: &mut MosSummary) {
        for (e, v) in k.0.iter_mut().zip(values) {
            e.last_seen = Some(v / 2);
        }
    }
    fn update_summary(&self, k: &mut MosSummary, a: ActionId, o: &MosObs, next: &Robot) {
        for (j, e) in k.0.iter_mut().enumerate() {
            match (a, o[j]) {
                (FIND, 1) => e.found = true,
                (FIND, _) if e.last_seen == Some(next.cell) => e.last_seen = None,
                (_, c) if c >= 2 => e.last_seen = Some(c - 2),
                (_, 0) if (LOOK..FIND).contains(&a) => {
                    if let Some(seen) = e.last_seen {
                        let fan = self.fan(next.cell as usize, a - LOOK);
                        if fan.binary_search_by_key(&seen, |f| f.0).is_ok() {
                            e.last_seen = None;
                        }
                    }
                }
                _ => {}
            }
        }
    }
    fn preferred_actions(
        &self,
        k: &MosSummary,
        r: &Robot,
        legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        out.clear();
        let c = r.cell as usize;
        let targets = (k.0.iter())
            .filter(|e| !e.found)
            .filter_map(|e| e.last_seen.map(usize::from));
        let near = targets.map(|t| (self.map.distance(c, t), t)).min();
        match near {
            Some((0, _)) => out.push(FIND),
            Some((d, t)) => out.extend(
                legal
                    .iter()
                    .filter(|&&a| a < LOOK && self.map.distance(self.target(r, a), t) < d),
            ),
            None => out.extend(
                legal
                    .iter()
                    .filter(|&&a| (LOOK..FIND).contains(&a) || a >= ROOM_MOVES),
            ),
        }
    }
    fn can_perturb(&self) -> bool {
        true
    }
    /// One object not yet found moved to a free neighbouring cell.
    fn perturb<R: Rng + ?Sized>(&self, values: &mut [Value], rng: &mut R) -> bool {
        let j = rng.random_range(0..values.len());
        if values[j] % 2 == 1 {
            return false;
        }
        match self
            .map
            .neighbour((values[j] / 2) as usize, rng.random_range(0..4))
        {
            Some(e) => values[j] = 2 * e as Value,
            None => return false,
        }
        true
    }
}
