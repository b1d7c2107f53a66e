//! # Signed backward induction over all policy trees
//!
//! Many quantities here are a supremum over *every* policy tree of an objective that is linear
//! in the tree's values at weighted states:
//!
//! `sup_pi sum_e w_e V_pi(o_e; s_e)`
//!
//! - the exact Rademacher supremum (weights `sigma_j / k`, one weight vector per sign draw);
//! - the exact uniform deviation `sup_pi |Q_pi - Q_hat_pi|` (weights `+1/n` at the samples and
//!   `-b(c) P(o|c',a)` at the true belief, and both signs);
//! - the optimal `Q*` (the belief's non-negative weights).
//!
//! The objective decomposes over nodes because subtrees are chosen independently. At a node `h`
//! holding weighted states `{(w_j, s_j)}`:
//!
//! `G(h) = max_b [ sum_j w_j Rbar(s_j, b) + gamma sum_o G(h b o) ]`,
//!
//! where child `(h, b, o)` holds `{(w_j T(s'|s_j,b) O(o|s',b), s')}`. Weights may be negative.
//!
//! **Batching.** The node structure (which children exist) does not depend on the weights'
//! signs, only on which states are present. Each entry therefore carries a *source* index and a
//! scalar `q`; its weight under draw `d` is `q * mult[source][d]`. One walk computes `G` for all
//! `D` draws at once, as length-`D` vectors.
//!
//! **Compacting.** With many sources (a training set of `n` samples has `n`), a node holds
//! only a few of them, and a product over all sources would be mostly zeros. Above
//! [`COMPACT_ABOVE`] sources, each node gathers the multiplier rows of the sources it holds and
//! multiplies only those. Up to that many sources the dense product is kept (the estimate's
//! `k = 20` runs are unchanged to the bit).
//!
//! **Merging.** Entries with the same (abstracted) state and source are merged. States are
//! abstracted with [`Explicit::abstract_state`] for the steps that remain, so parts of a state
//! that cannot matter before the horizon no longer split nodes.
//!
//! **Collapsing.** When transitions are deterministic and a node holds a single state, that
//! state stays known to the end: the best subtree is the optimal open-loop plan (`Vmax`) for a
//! positive weight and the worst (`Vmin`) for a negative one. Both are memoised per
//! `(state, steps left)`.
//!
//! ## References
//! - Spec 02, "The estimator", and spec 03, "Validation against exact uniform deviation".

use crate::error::{Error, Result};
use crate::kernels::Kernels;
use crate::model::Explicit;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use std::collections::HashMap;

/// A weighted state below the root: root observation `obs`, next state `state`, the weight
/// vector's source row and its scale `weight`.
#[derive(Debug, Clone)]
pub struct RootEntry<S, O> {
    /// The root observation `o_0` (selects the depth-1 node).
    pub obs: O,
    /// The state entering that node.
    pub state: S,
    /// Which multiplier row scales this entry.
    pub source: u32,
    /// The entry's scale `q`.
    pub weight: f64,
}

type Entry<S, O> = (O, S, u32, f64);

/// Above this many sources, nodes multiply only the multiplier rows of the sources they hold.
pub const COMPACT_ABOVE: usize = 64;

#[derive(Debug)]
struct Pool<S, O> {
    best: Vec<f64>,
    /// `draws x actions`, column-major: the value of each action for each draw.
    vals: Vec<f64>,
    child: Vec<f64>,
    /// `sources x actions`, column-major: `sum q Rbar(s, b)` per source and action.
    u: Vec<f64>,
    /// The node's distinct sources (when compacting), and their multiplier rows gathered as a
    /// column-major `draws x local` matrix.
    local: Vec<u32>,
    gathered: Vec<f64>,
    kids: Vec<Entry<S, O>>,
    trans: Vec<(S, f64)>,
    obs: Vec<(O, f64)>,
}

impl<S, O> Pool<S, O> {
    fn new(draws: usize, sources: usize, actions: usize) -> Self {
        Self {
            best: vec![0.0; draws],
            vals: vec![0.0; draws * actions],
            child: vec![0.0; draws],
            u: vec![0.0; sources * actions],
            local: Vec::new(),
            gathered: Vec::new(),
            kids: Vec::new(),
            trans: Vec::new(),
            obs: Vec::new(),
        }
    }
}

/// The induction engine for one model, horizon and set of multiplier rows.
#[derive(Debug)]
pub struct Induction<'m, M: Explicit> {
    m: &'m M,
    horizon: usize,
    gamma: f64,
    draws: usize,
    sources: usize,
    mults: Vec<f64>,
    collapse: bool,
    node_cap: u64,
    nodes: u64,
    known: HashMap<(M::State, usize), (f64, f64)>,
    pools: Vec<Pool<M::State, M::Obs>>,
    kernels: Kernels,
    /// Per source, its column in the current node's compacted product (`u32::MAX` when absent).
    slot: Vec<u32>,
}

impl<'m, M: Explicit> Induction<'m, M> {
    /// An engine for `sources` multiplier rows of length `draws` (`mults` is row-major,
    /// `sources x draws`). With `draws = 0` it only walks and counts nodes.
    pub fn new(
        m: &'m M,
        horizon: usize,
        sources: usize,
        draws: usize,
        mults: Vec<f64>,
        node_cap: u64,
    ) -> Result<Self> {
        if mults.len() != sources * draws {
            return Err(Error::invalid(
                "multipliers",
                format!(
                    "{} numbers given for {sources} sources x {draws} draws",
                    mults.len()
                ),
            ));
        }
        Ok(Self {
            m,
            horizon,
            gamma: m.discount(),
            draws,
            sources,
            mults,
            collapse: m.deterministic_transitions(),
            node_cap,
            nodes: 0,
            known: HashMap::new(),
            pools: (0..=horizon + 1)
                .map(|_| Pool::new(draws, sources, m.num_actions()))
                .collect(),
            kernels: Kernels::default(),
            slot: vec![u32::MAX; if sources > COMPACT_ABOVE { sources } else { 0 }],
        })
    }

    /// Turn the single-state collapse off (for tests that hold it to the plain induction).
    pub fn without_collapse(mut self) -> Self {
        self.collapse = false;
        self
    }

    /// Nodes visited so far.
    pub fn nodes(&self) -> u64 {
        self.nodes
    }

    /// `sum_{o_0} G(o_0)` for each draw: the supremum over all trees of
    /// `sum_e q_e mult[source_e][d] V_pi(o_e; s_e)`. Zero at horizon 0 (no nodes).
    pub fn sup(&mut self, root: &[RootEntry<M::State, M::Obs>]) -> Result<Vec<f64>> {
        let mut total = vec![0.0; self.draws];
        if self.horizon == 0 {
            return Ok(total);
        }
        let mut entries: Vec<Entry<M::State, M::Obs>> = root
            .iter()
            .map(|e| {
                (
                    e.obs,
                    self.m.abstract_state(&e.state, self.horizon),
                    e.source,
                    e.weight,
                )
            })
            .collect();
        sort_merge(&mut entries);
        let mut out = vec![0.0; self.draws];
        for run in runs_by(&entries, |e| e.0) {
            self.node(&entries[run], 1, &mut out)?;
            for (t, o) in total.iter_mut().zip(&out) {
                *t += o;
            }
        }
        Ok(total)
    }

    /// `dst (draws x n) = M^T u`, where `M^T` is the multipliers as a column-major
    /// `draws x sources` matrix and `u` is `sources x n`. A register-blocked product does in
    /// one pass what per-source vector updates would do in `sources x n` passes over memory.
    fn weigh(&self, u: &[f64], n: usize, dst: &mut [f64]) {
        self.weigh_with(&self.mults, self.sources, u, n, dst);
    }

    /// [`Self::weigh`] with a gathered multiplier matrix of `rows` sources.
    fn weigh_with(&self, mults: &[f64], rows: usize, u: &[f64], n: usize, dst: &mut [f64]) {
        if self.draws == 0 {
            return;
        }
        let lhs = MatRef::from_column_major_slice(mults, self.draws, rows);
        let rhs = MatRef::from_column_major_slice(u, rows, n);
        let dst = MatMut::from_column_major_slice_mut(dst, self.draws, n);
        // Sequential: callers run many inductions in parallel, and a fixed order of
        // operations keeps results independent of the thread count.
        matmul(dst, Accum::Replace, lhs, rhs, 1.0, Par::Seq);
    }

    fn node(
        &mut self,
        entries: &[Entry<M::State, M::Obs>],
        depth: usize,
        out: &mut [f64],
    ) -> Result<()> {
        self.nodes += 1;
        if self.nodes > self.node_cap {
            return Err(Error::TooLarge {
                what: "the exact supremum".into(),
                needed: format!("more than {}", self.node_cap),
                unit: "tree nodes".into(),
                cap: self.node_cap.to_string(),
                hint: "use --sup sampled, a smaller horizon, or raise --max-nodes".into(),
            });
        }
        let remaining = self.horizon - depth + 1;
        let actions = self.m.num_actions();
        let known = if self.collapse && entries.iter().all(|e| e.1 == entries[0].1) {
            Some(self.known_values(&entries[0].1, remaining))
        } else {
            None
        };
        let mut pool = std::mem::replace(&mut self.pools[depth], Pool::new(0, 0, 0));
        // Rows of the product: every source, or (compacting) the node's own, gathered.
        let compact = !self.slot.is_empty();
        let rows = if compact {
            pool.local.clear();
            pool.local.extend(entries.iter().map(|e| e.2));
            pool.local.sort_unstable();
            pool.local.dedup();
            pool.gathered.clear();
            for (k, &src) in pool.local.iter().enumerate() {
                self.slot[src as usize] = k as u32;
                let at = src as usize * self.draws;
                pool.gathered
                    .extend_from_slice(&self.mults[at..at + self.draws]);
            }
            pool.local.len()
        } else {
            self.sources
        };
        let slot = |src: u32| -> usize {
            if compact {
                self.slot[src as usize] as usize
            } else {
                src as usize
            }
        };
        pool.u[..rows * actions].fill(0.0);
        if let Some((vmax, vmin)) = known {
            for e in entries {
                pool.u[slot(e.2)] += e.3;
            }
            if compact {
                self.weigh_with(&pool.gathered, rows, &pool.u[..rows], 1, out);
            } else {
                self.weigh(&pool.u[..self.sources], 1, out);
            }
            self.kernels.signed_envelope(out, vmax, vmin);
            self.pools[depth] = pool;
            return Ok(());
        }
        let state_runs: Vec<std::ops::Range<usize>> = runs_by(entries, |e| e.1.clone()).collect();
        for b in 0..actions {
            for run in &state_runs {
                let rb = self.m.expected_reward(&entries[run.start].1, b);
                for e in &entries[run.clone()] {
                    pool.u[b * rows + slot(e.2)] += e.3 * rb;
                }
            }
        }
        if compact {
            self.weigh_with(
                &pool.gathered,
                rows,
                &pool.u[..rows * actions],
                actions,
                &mut pool.vals,
            );
        } else {
            self.weigh(&pool.u, actions, &mut pool.vals);
        }
        pool.best.fill(f64::NEG_INFINITY);
        for b in 0..actions {
            if depth < self.horizon {
                pool.kids.clear();
                for run in &state_runs {
                    let s = &entries[run.start].1;
                    self.m.transitions(s, b, &mut pool.trans);
                    for (s2, pt) in &pool.trans {
                        let s2a = self.m.abstract_state(s2, remaining - 1);
                        self.m.observations(b, s2, &mut pool.obs);
                        for &(o, po) in &pool.obs {
                            for e in &entries[run.clone()] {
                                pool.kids.push((o, s2a.clone(), e.2, e.3 * pt * po));
                            }
                        }
                    }
                }
                sort_merge(&mut pool.kids);
                let kid_runs: Vec<std::ops::Range<usize>> = runs_by(&pool.kids, |e| e.0).collect();
                let val = &mut pool.vals[b * self.draws..(b + 1) * self.draws];
                for run in kid_runs {
                    self.node(&pool.kids[run], depth + 1, &mut pool.child)?;
                    self.kernels.axpy(val, self.gamma, &pool.child);
                }
            }
            let val = &pool.vals[b * self.draws..(b + 1) * self.draws];
            self.kernels.max_assign(&mut pool.best, val);
        }
        out.copy_from_slice(&pool.best);
        self.pools[depth] = pool;
        Ok(())
    }

    /// `(Vmax, Vmin)` of a known state with `remaining` steps, deterministic transitions.
    fn known_values(&mut self, s: &M::State, remaining: usize) -> (f64, f64) {
        if remaining == 0 {
            return (0.0, 0.0);
        }
        if let Some(&v) = self.known.get(&(s.clone(), remaining)) {
            return v;
        }
        let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut trans = Vec::with_capacity(1);
        for b in 0..self.m.num_actions() {
            let r = self.m.expected_reward(s, b);
            self.m.transitions(s, b, &mut trans);
            let next = self.m.abstract_state(&trans[0].0, remaining - 1);
            let (h2, l2) = self.known_values(&next, remaining - 1);
            hi = hi.max(r + self.gamma * h2);
            lo = lo.min(r + self.gamma * l2);
        }
        self.known.insert((s.clone(), remaining), (hi, lo));
        (hi, lo)
    }
}

impl<M: Explicit> Induction<'_, M> {
    /// Number of multiplier rows.
    pub fn sources(&self) -> usize {
        self.sources
    }
}

/// Sort by (observation, state, source), merge equal keys by summing weights, and drop entries
/// whose weight is exactly zero.
fn sort_merge<S: Ord + Clone, O: Ord + Copy>(v: &mut Vec<Entry<S, O>>) {
    v.sort_unstable_by(|a, b| (a.0, &a.1, a.2).cmp(&(b.0, &b.1, b.2)));
    v.dedup_by(|later, kept| {
        if later.0 == kept.0 && later.2 == kept.2 && later.1 == kept.1 {
            kept.3 += later.3;
            true
        } else {
            false
        }
    });
    v.retain(|e| e.3 != 0.0);
}

/// Ranges of consecutive elements with equal keys.
fn runs_by<'a, T, K: PartialEq>(
    v: &'a [T],
    key: impl Fn(&T) -> K + 'a,
) -> impl Iterator<Item = std::ops::Range<usize>> + 'a {
    let mut start = 0;
    std::iter::from_fn(move || {
        if start >= v.len() {
            return None;
        }
        let k = key(&v[start]);
        let mut end = start + 1;
        while end < v.len() && key(&v[end]) == k {
            end += 1;
        }
        let r = start..end;
        start = end;
        Some(r)
    })
}
