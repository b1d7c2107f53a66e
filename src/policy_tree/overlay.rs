//! # A fixed objective walked once, sparse parts added per call
//!
//! Validation takes `sup_pi sum_e w_e V_pi(o_e; s_e)` for many training sets of one model,
//! root action and horizon. The objective has a **fixed** part, the true belief's weights
//! `-b(c) T(c'|c,a) O(o|c',a)`, identical in every trial and spread over every state the belief
//! reaches, and a **sparse** part, `+1/n` at one trial's samples. The plain induction
//! ([`super::Induction`]) walks the fixed part again in every trial, and that walk is nearly all
//! of its cost.
//!
//! [`Overlay`] walks the fixed part's tree once and keeps, at every node `h` and action `b`:
//! - `U_b(h) = sum_j q_j Rbar(s_j, b)`, the fixed reward sum (before the draw's multiplier);
//! - `K_b(h)[d] = sum_o G(h b o)[d]`, the sum of its children's values for each draw `d`;
//! - `G(h)[d] = max_b [ m_d U_b(h) + gamma K_b(h)[d] ]`.
//!
//! A call with sparse entries visits only the nodes they reach. At such a node the value is
//! `max_b [ m_d U_b + m'_d sum_e q_e Rbar(s_e, b) + gamma (K_b[d] + sum_{o reached} (G'(hbo)[d] -
//! G(hbo)[d])) ]`, where `G'` is the child's value with the sparse entries: children the sparse
//! part does not reach keep their fixed value. Linearity in the weights makes this the same
//! number as the plain induction over the union of both parts; only the order of floating-point
//! additions differs.
//!
//! The cost of a call is the nodes its entries reach (at most `n` times the branching per
//! level), not the belief's support. The fixed tree is held in memory, without the plain
//! induction's single-state collapse, so it suits short horizons (validation uses `H = 2`).
//!
//! ## References
//! - Spec 03, "Validation against exact uniform deviation".

use crate::error::{Error, Result};
use crate::model::Explicit;

/// A node of the fixed tree.
#[derive(Debug)]
struct Node<O> {
    /// `U_b` per action.
    u: Vec<f64>,
    /// Per action, `(o, child)` sorted by observation.
    kids: Vec<Vec<(O, u32)>>,
    /// `K_b[d]`, action-major (`b * draws + d`).
    kid_sum: Vec<f64>,
    /// `G[d]`.
    g: Vec<f64>,
}

/// The fixed part of a signed induction, with its values per draw.
#[derive(Debug)]
pub struct Overlay<'m, M: Explicit> {
    m: &'m M,
    horizon: usize,
    gamma: f64,
    fixed_mult: Vec<f64>,
    nodes: Vec<Node<M::Obs>>,
    /// Depth-1 nodes, `(o_0, node)` sorted by observation.
    roots: Vec<(M::Obs, u32)>,
    /// `sum_{o_0} G(o_0)[d]` of the fixed part alone.
    root_sum: Vec<f64>,
    node_cap: u64,
}

/// Abstract, sort by (observation, state), merge equal keys, drop zero weights.
fn normalise<S: Ord, O: Ord + Copy>(v: &mut Vec<(O, S, f64)>) {
    v.sort_unstable_by(|a, b| (a.0, &a.1).cmp(&(b.0, &b.1)));
    v.dedup_by(|later, kept| {
        if later.0 == kept.0 && later.1 == kept.1 {
            kept.2 += later.2;
            true
        } else {
            false
        }
    });
    v.retain(|e| e.2 != 0.0);
}

/// Ranges of consecutive entries with the same observation.
fn obs_runs<S, O: PartialEq + Copy>(v: &[(O, S, f64)]) -> Vec<(O, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    let mut start = 0;
    while start < v.len() {
        let o = v[start].0;
        let mut end = start + 1;
        while end < v.len() && v[end].0 == o {
            end += 1;
        }
        out.push((o, start..end));
        start = end;
    }
    out
}

impl<'m, M: Explicit> Overlay<'m, M> {
    /// Walk the fixed part: entries `(o_0, s, q)` entering depth 1, weighted by
    /// `fixed_mult[d] * q` under draw `d`.
    pub fn new(
        m: &'m M,
        horizon: usize,
        fixed: &[(M::Obs, M::State, f64)],
        fixed_mult: Vec<f64>,
        node_cap: u64,
    ) -> Result<Self> {
        if fixed_mult.is_empty() {
            return Err(Error::invalid("overlay", "no draws given"));
        }
        let draws = fixed_mult.len();
        let mut ov = Self {
            m,
            horizon,
            gamma: m.discount(),
            fixed_mult,
            nodes: Vec::new(),
            roots: Vec::new(),
            root_sum: vec![0.0; draws],
            node_cap,
        };
        if horizon == 0 {
            return Ok(ov);
        }
        let mut entries: Vec<(M::Obs, M::State, f64)> = fixed
            .iter()
            .map(|(o, s, q)| (*o, m.abstract_state(s, horizon), *q))
            .collect();
        normalise(&mut entries);
        for (o, run) in obs_runs(&entries) {
            let group: Vec<(M::State, f64)> = entries[run]
                .iter()
                .map(|(_, s, q)| (s.clone(), *q))
                .collect();
            let idx = ov.build(&group, 1)?;
            for (t, g) in ov.root_sum.iter_mut().zip(&ov.nodes[idx as usize].g) {
                *t += g;
            }
            ov.roots.push((o, idx));
        }
        Ok(ov)
    }

    /// Number of draws.
    pub fn draws(&self) -> usize {
        self.fixed_mult.len()
    }

    /// The model's discount.
    pub fn discount(&self) -> f64 {
        self.gamma
    }

    /// Nodes of the fixed tree.
    pub fn nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Children `(o, s', q T O)` of `entries` under action `b`, abstracted for the steps left
    /// after the child's depth, sorted and merged.
    fn children(
        &self,
        entries: &[(M::State, f64)],
        b: usize,
        remaining_after: usize,
    ) -> Vec<(M::Obs, M::State, f64)> {
        let (mut trans, mut obs) = (Vec::new(), Vec::new());
        let mut kids = Vec::new();
        for (s, q) in entries {
            self.m.transitions(s, b, &mut trans);
            for (s2, pt) in &trans {
                let s2a = self.m.abstract_state(s2, remaining_after);
                self.m.observations(b, s2, &mut obs);
                for &(o, po) in &obs {
                    kids.push((o, s2a.clone(), q * pt * po));
                }
            }
        }
        normalise(&mut kids);
        kids
    }

    fn build(&mut self, entries: &[(M::State, f64)], depth: usize) -> Result<u32> {
        if self.nodes.len() as u64 >= self.node_cap {
            return Err(Error::TooLarge {
                what: "the fixed tree of the exact deviation".into(),
                needed: format!("more than {}", self.node_cap),
                unit: "tree nodes".into(),
                cap: self.node_cap.to_string(),
                hint: "use a smaller horizon, or raise --max-nodes".into(),
            });
        }
        let actions = self.m.num_actions();
        let draws = self.draws();
        let u: Vec<f64> = (0..actions)
            .map(|b| {
                entries
                    .iter()
                    .map(|(s, q)| q * self.m.expected_reward(s, b))
                    .sum()
            })
            .collect();
        let mut kids = vec![Vec::new(); actions];
        let mut kid_sum = vec![0.0; actions * draws];
        if depth < self.horizon {
            let remaining = self.horizon - depth + 1;
            for b in 0..actions {
                let list = self.children(entries, b, remaining - 1);
                for (o, run) in obs_runs(&list) {
                    let group: Vec<(M::State, f64)> =
                        list[run].iter().map(|(_, s, q)| (s.clone(), *q)).collect();
                    let idx = self.build(&group, depth + 1)?;
                    let g = &self.nodes[idx as usize].g;
                    for (k, v) in kid_sum[b * draws..(b + 1) * draws].iter_mut().zip(g) {
                        *k += v;
                    }
                    kids[b].push((o, idx));
                }
            }
        }
        let g = (0..draws)
            .map(|d| {
                (0..actions)
                    .map(|b| self.fixed_mult[d] * u[b] + self.gamma * kid_sum[b * draws + d])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        self.nodes.push(Node {
            u,
            kids,
            kid_sum,
            g,
        });
        Ok((self.nodes.len() - 1) as u32)
    }

    /// `sum_{o_0} G(o_0)[d]` for the fixed part plus sparse entries `(o_0, s, q)`, weighted by
    /// `sparse_mult[d] * q` under draw `d`: the supremum over every tree of the whole
    /// objective, for each draw. Zero at horizon 0.
    pub fn sup(&self, sparse: &[(M::Obs, M::State, f64)], sparse_mult: &[f64]) -> Result<Vec<f64>> {
        let draws = self.draws();
        if sparse_mult.len() != draws {
            return Err(Error::invalid(
                "overlay",
                format!("{} sparse multipliers for {draws} draws", sparse_mult.len()),
            ));
        }
        if self.horizon == 0 {
            return Ok(vec![0.0; draws]);
        }
        let mut entries: Vec<(M::Obs, M::State, f64)> = sparse
            .iter()
            .map(|(o, s, q)| (*o, self.m.abstract_state(s, self.horizon), *q))
            .collect();
        normalise(&mut entries);
        let mut total = self.root_sum.clone();
        for (o, run) in obs_runs(&entries) {
            let group: Vec<(M::State, f64)> = entries[run]
                .iter()
                .map(|(_, s, q)| (s.clone(), *q))
                .collect();
            let node = self
                .roots
                .binary_search_by(|x| x.0.cmp(&o))
                .ok()
                .map(|i| self.roots[i].1);
            let new = self.eval(node, &group, 1, sparse_mult);
            for d in 0..draws {
                total[d] += new[d] - node.map_or(0.0, |i| self.nodes[i as usize].g[d]);
            }
        }
        Ok(total)
    }

    /// The value of `node` (or of a node the fixed part never reaches) with sparse `entries`.
    fn eval(
        &self,
        node: Option<u32>,
        entries: &[(M::State, f64)],
        depth: usize,
        mult: &[f64],
    ) -> Vec<f64> {
        let actions = self.m.num_actions();
        let draws = self.draws();
        let fixed = node.map(|i| &self.nodes[i as usize]);
        let mut best = vec![f64::NEG_INFINITY; draws];
        let mut val = vec![0.0; draws];
        for b in 0..actions {
            let us: f64 = entries
                .iter()
                .map(|(s, q)| q * self.m.expected_reward(s, b))
                .sum();
            let uf = fixed.map_or(0.0, |n| n.u[b]);
            for d in 0..draws {
                val[d] = self.fixed_mult[d] * uf + mult[d] * us;
            }
            if depth < self.horizon {
                let mut k: Vec<f64> = match fixed {
                    Some(n) => n.kid_sum[b * draws..(b + 1) * draws].to_vec(),
                    None => vec![0.0; draws],
                };
                let remaining = self.horizon - depth + 1;
                let list = self.children(entries, b, remaining - 1);
                for (o, run) in obs_runs(&list) {
                    let group: Vec<(M::State, f64)> =
                        list[run].iter().map(|(_, s, q)| (s.clone(), *q)).collect();
                    let child = fixed.and_then(|n| {
                        n.kids[b]
                            .binary_search_by(|x| x.0.cmp(&o))
                            .ok()
                            .map(|i| n.kids[b][i].1)
                    });
                    let new = self.eval(child, &group, depth + 1, mult);
                    for d in 0..draws {
                        k[d] += new[d] - child.map_or(0.0, |i| self.nodes[i as usize].g[d]);
                    }
                }
                for d in 0..draws {
                    val[d] += self.gamma * k[d];
                }
            }
            for d in 0..draws {
                best[d] = best[d].max(val[d]);
            }
        }
        best
    }
}
