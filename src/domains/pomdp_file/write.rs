//! Writing an explicit model in the `.pomdp` format.

use super::parse::MAX_COUNT;
use crate::error::{Error, Result};
use crate::model::Explicit;
use std::collections::{BTreeMap, HashMap, VecDeque};

/// The model `m` as `.pomdp` text: the states reachable from its initial distribution (in
/// the order a breadth-first search meets them), every action, the observations any action
/// can give (in their order), and the expected rewards `E[r | s, a]` as `R: a : s : * : *`.
/// Numbers are written in the shortest form that reads back to the same `f64`, so a round trip
/// is exact. A state the model gives no successors (an ended episode) is written to stay
/// where it is. More than 65,536 reachable states is refused.
pub fn write<M: Explicit>(m: &M) -> Result<String> {
    let mut init = Vec::new();
    m.initial_distribution(&mut init);
    let mut index: HashMap<M::State, usize> = HashMap::new();
    let mut states: Vec<M::State> = Vec::new();
    let mut queue = VecDeque::new();
    let mut visit = |s: &M::State, states: &mut Vec<M::State>, queue: &mut VecDeque<usize>| {
        if let Some(&i) = index.get(s) {
            return Ok(i);
        }
        if states.len() == MAX_COUNT {
            return Err(Error::invalid(
                "the model",
                format!("has more than {MAX_COUNT} reachable states: allowed at most {MAX_COUNT} in a .pomdp file"),
            ));
        }
        index.insert(s.clone(), states.len());
        states.push(s.clone());
        queue.push_back(states.len() - 1);
        Ok(states.len() - 1)
    };
    let mut start = Vec::new();
    for (s, p) in &init {
        start.push((visit(s, &mut states, &mut queue)?, *p));
    }
    let na = m.num_actions();
    let mut trans = Vec::new();
    let mut edges: Vec<Vec<Vec<(usize, f64)>>> = Vec::new();
    while let Some(i) = queue.pop_front() {
        let mut rows = Vec::with_capacity(na);
        for a in 0..na {
            m.transitions(&states[i].clone(), a, &mut trans);
            // A next state listed twice is written once, with the probabilities summed.
            let mut row: BTreeMap<usize, f64> = BTreeMap::new();
            for (s2, p) in &trans {
                *row.entry(visit(s2, &mut states, &mut queue)?)
                    .or_insert(0.0) += *p;
            }
            if row.is_empty() {
                row.insert(i, 1.0);
            }
            rows.push(row.into_iter().collect::<Vec<_>>());
        }
        edges.push(rows);
    }
    let mut obs: BTreeMap<M::Obs, usize> = BTreeMap::new();
    for a in 0..na {
        for o in m.observation_space(a) {
            let k = obs.len();
            obs.entry(o).or_insert(k);
        }
    }
    // Observation indices in the observations' own order.
    for (k, v) in obs.values_mut().enumerate() {
        *v = k;
    }
    let mut out = format!(
        "# Written by rademacher {}: {} states, {na} actions, {} observations.\n",
        env!("CARGO_PKG_VERSION"),
        states.len(),
        obs.len()
    );
    out += &format!("discount: {}\nvalues: reward\n", m.discount());
    out += &format!(
        "states: {}\nactions: {na}\nobservations: {}\n",
        states.len(),
        obs.len()
    );
    let mut p0 = vec![0.0; states.len()];
    for (i, p) in start {
        p0[i] += p;
    }
    out += "start:";
    for p in &p0 {
        out += &format!(" {p}");
    }
    out += "\n\n";
    let mut reads = Vec::new();
    for (i, rows) in edges.iter().enumerate() {
        for (a, row) in rows.iter().enumerate() {
            for (j, p) in row {
                out += &format!("T: {a} : {i} : {j} {p}\n");
            }
        }
    }
    for (j, s2) in states.iter().enumerate() {
        for a in 0..na {
            m.observations(a, s2, &mut reads);
            if reads.is_empty() {
                out += &format!("O: {a} : {j} : 0 1\n");
            }
            for (o, p) in &reads {
                let k = obs.get(o).ok_or_else(|| {
                    Error::invalid(
                        "the model",
                        format!("reads {o:?} after action {a}, outside every observation space"),
                    )
                })?;
                out += &format!("O: {a} : {j} : {k} {p}\n");
            }
        }
    }
    for (i, s) in states.iter().enumerate() {
        for a in 0..na {
            let r = m.expected_reward(s, a);
            if r != 0.0 {
                out += &format!("R: {a} : {i} : * : * {r}\n");
            }
        }
    }
    Ok(out)
}
