//! A `.pomdp` file as an object-factored domain of one object: the whole state.

use super::PomdpTables;
use crate::model::object::{ObjectDomain, Value};
use crate::model::{ActionId, ObjectHints};
use rand::{Rng, RngExt};

/// Inverse-CDF draw from `row` with `u`, the last entry when rounding leaves `u` above the sum
/// (the trait's default samplers' rule).
fn pick<T: Copy>(row: &[(T, f64)], u: f64) -> T {
    let mut acc = 0.0;
    row.iter()
        .find(|(_, p)| {
            acc += p;
            u < acc
        })
        .unwrap_or(&row[row.len() - 1])
        .0
}

/// The fully observable relaxation of a file's model.
#[derive(Debug, Clone)]
struct Mdp {
    values: Vec<f64>,
    greedy: Vec<ActionId>,
    q: Vec<f64>,
}

/// The exact belief over a file's states after the history, the table model's history summary:
/// the QMDP rollout (`--rollout smart`, the default on a file) acts on it. Empty before the
/// first [`ObjectHints::initial_summary`].
#[derive(Debug, Clone, Default)]
pub struct FileBelief {
    p: Vec<f64>,
    scratch: Vec<f64>,
    /// The states of `p > 0`, ascending: the sums over the belief visit these alone (the
    /// same terms in the same order as over every state, so the same numbers).
    support: Vec<Value>,
    /// The states the next prediction reaches (a buffer).
    touched: Vec<Value>,
}

/// The states of `p > 0`, ascending, into `out`.
fn support_of(p: &[f64], out: &mut Vec<Value>) {
    out.clear();
    out.extend((0..p.len()).filter(|&s| p[s] > 0.0).map(|s| s as Value));
}

/// The reading of no group (the one object reads everything).
const NONE: u32 = u32::MAX;

/// A parsed file as a domain: one object whose value is the state, no known part, the
/// observation the object's reading, the expected reward `E[R | s, a]` its group reward
/// (module docs). Sparse rows are kept for the samplers.
#[derive(Debug, Clone)]
pub struct FileModel {
    tables: PomdpTables,
    /// `(s', p)` with `p > 0`, per `(a, s)`.
    next: Vec<Vec<(Value, f64)>>,
    /// `(o, p)` with `p > 0`, per `(a, s')`.
    reads: Vec<Vec<(u32, f64)>>,
    /// `E[R | s, a]` per `(a, s)`.
    reward: Vec<f64>,
    bounds: (f64, f64),
    /// The MDP's values, a greedy action per state and `Q_MDP` at `a * S + s`, computed at
    /// the first call that needs them ([`crate::model::mdp`]).
    mdp: std::sync::OnceLock<Option<Mdp>>,
}

impl FileModel {
    /// The domain of checked tables (as [`super::parse`] returns them), refused when its sparse
    /// rows would not fit the memory ceiling beside the tables.
    pub fn new(tables: PomdpTables) -> crate::Result<Self> {
        let (ns, na, no) = tables.sizes();
        let nonzero = |x: &[f64]| x.iter().filter(|&&p| p > 0.0).count() as f64;
        // 16 bytes an entry of a sparse row, 24 a row's header, twice (T and O).
        let bytes = 16.0 * (nonzero(&tables.t) + nonzero(&tables.o)) + 48.0 * (na * ns) as f64;
        crate::limits::Limits::current().memory(
            "the .pomdp file's sparse rows",
            "its states, actions and observations",
            bytes,
        )?;
        let mut next = Vec::with_capacity(na * ns);
        let mut reads = Vec::with_capacity(na * ns);
        let mut reward = Vec::with_capacity(na * ns);
        for a in 0..na {
            for s in 0..ns {
                next.push(
                    (0..ns)
                        .filter(|&s2| tables.transition(a, s, s2) > 0.0)
                        .map(|s2| (s2 as Value, tables.transition(a, s, s2)))
                        .collect(),
                );
                reads.push(
                    (0..no)
                        .filter(|&o| tables.observation(a, s, o) > 0.0)
                        .map(|o| (o as u32, tables.observation(a, s, o)))
                        .collect(),
                );
                reward.push(tables.expected_reward(a, s));
            }
        }
        let bounds = reward
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
                (lo.min(r), hi.max(r))
            });
        Ok(Self {
            tables,
            next,
            reads,
            reward,
            bounds,
            mdp: std::sync::OnceLock::new(),
        })
    }

    /// `V*_MDP(s)` per state, from above, an action greedy for it, and `Q_MDP` (none at
    /// discount 1).
    fn mdp(&self) -> Option<&Mdp> {
        let (ns, na, _) = self.tables.sizes();
        let (lo, hi) = self.bounds;
        let gamma = self.tables.discount;
        self.mdp
            .get_or_init(|| {
                let next = |a: ActionId, s: usize| self.next[a * ns + s].as_slice();
                let v = crate::model::mdp::upper_values(
                    ns,
                    na,
                    next,
                    |a, s| self.reward[a * ns + s],
                    gamma,
                    1e-9 * (hi - lo).abs().max(1.0),
                )?;
                let q = |a: ActionId, s: usize| {
                    let future: f64 = next(a, s).iter().map(|&(t, p)| p * v[t as usize]).sum();
                    self.reward[a * ns + s] + gamma * future
                };
                let q: Vec<f64> = (0..na * ns).map(|k| q(k / ns, k % ns)).collect();
                let greedy = (0..ns)
                    .map(|s| {
                        (0..na).fold(0, |b, a| if q[a * ns + s] > q[b * ns + s] { a } else { b })
                    })
                    .collect();
                Some(Mdp {
                    values: v,
                    greedy,
                    q,
                })
            })
            .as_ref()
    }

    /// The spread `max_a Q(b0, a) - min_a Q(b0, a)` of QMDP's action values at the start
    /// belief `b0`, `Q(b0, a) = sum_s b0(s) Q_MDP(s, a)`: the scale on which the actions'
    /// values differ at the start, the UCB constant `plan` gives a small file by default (ours;
    /// `None` at discount 1, or where every action has the same value).
    pub fn qmdp_spread(&self) -> Option<f64> {
        let m = self.mdp()?;
        let b0 = self.initial_summary();
        let values = (0..self.tables.actions.len()).map(|a| b0.expect(&m.q, a));
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        // A spread within rounding of the values is none.
        let spread = hi - lo;
        (spread.is_finite() && spread > 1e-9 * hi.abs().max(lo.abs()).max(1.0)).then_some(spread)
    }

    /// The tables it was made from.
    pub fn tables(&self) -> &PomdpTables {
        &self.tables
    }

    fn at(&self, a: ActionId, s: Value) -> usize {
        a * self.tables.states.len() + s as usize
    }
}

impl FileBelief {
    /// The probability of each state (empty before the belief is tracked).
    pub fn probabilities(&self) -> &[f64] {
        &self.p
    }

    /// `sum_s b(s) table[a][s]`, the expectation of action `a`'s row of an action-major table
    /// (QMDP's action value for `Q`, the expected step reward for `R`), over the support alone.
    fn expect(&self, table: &[f64], a: ActionId) -> f64 {
        let row = &table[a * self.p.len()..];
        (self.support.iter())
            .map(|&s| self.p[s as usize] * row[s as usize])
            .sum()
    }
}

impl ObjectDomain for FileModel {
    type Known = ();
    type Obs = u32;

    fn num_objects(&self) -> usize {
        1
    }
    fn object_domain(&self, _j: usize) -> usize {
        self.tables.states.len()
    }
    fn num_actions(&self) -> usize {
        self.tables.actions.len()
    }
    fn discount(&self) -> f64 {
        self.tables.discount
    }
    fn action_name(&self, a: ActionId) -> String {
        self.tables.actions[a].clone()
    }
    fn initial_known(&self) {}
    fn object_prior(&self, _j: usize) -> Vec<f64> {
        self.tables.start.clone()
    }
    fn known_step(&self, _k: &(), _a: ActionId) {}
    fn object_transition(
        &self,
        _k: &(),
        a: ActionId,
        _j: usize,
        v: Value,
        out: &mut Vec<(Value, f64)>,
    ) {
        out.clone_from(&self.next[self.at(a, v)]);
    }
    /// The default's draws (one uniform only where the row branches), without its per-call
    /// buffer.
    fn sample_objects<R: Rng + ?Sized>(
        &self,
        _k: &(),
        a: ActionId,
        _group: &[usize],
        values: &mut [Value],
        rng: &mut R,
    ) {
        for v in values.iter_mut() {
            let row = &self.next[self.at(a, *v)];
            *v = if row.len() == 1 {
                row[0].0
            } else {
                pick(row, rng.random())
            };
        }
    }
    fn shared_reward(&self, _k: &(), _a: ActionId) -> f64 {
        0.0
    }
    fn group_reward(&self, _k: &(), a: ActionId, group: &[usize], values: &[Value]) -> f64 {
        match group {
            [] => 0.0,
            _ => self.reward[self.at(a, values[0])],
        }
    }
    fn reward_bounds(&self, group: &[usize], _factors: usize) -> (f64, f64) {
        match group {
            [] => (0.0, 0.0),
            _ => self.bounds,
        }
    }
    fn observations(
        &self,
        _next: &(),
        a: ActionId,
        group: &[usize],
        values: &[Value],
        out: &mut Vec<(u32, f64)>,
    ) {
        match group {
            [] => {
                out.clear();
                out.push((NONE, 1.0));
            }
            _ => out.clone_from(&self.reads[self.at(a, values[0])]),
        }
    }
    /// The default's draw (one uniform, inverse CDF), without its per-call buffer.
    fn sample_observation<R: Rng + ?Sized>(
        &self,
        _next: &(),
        a: ActionId,
        group: &[usize],
        values: &[Value],
        rng: &mut R,
    ) -> u32 {
        let u: f64 = rng.random();
        match group {
            [] => NONE,
            _ => pick(&self.reads[self.at(a, values[0])], u),
        }
    }
    fn observation_space(&self, _a: ActionId, group: &[usize]) -> Vec<u32> {
        match group {
            [] => vec![NONE],
            _ => (0..self.tables.observations.len() as u32).collect(),
        }
    }
    fn merge(&self, a: u32, b: u32) -> u32 {
        if a == NONE {
            b
        } else {
            a
        }
    }
    fn no_reading(&self) -> u32 {
        NONE
    }
    fn object_likelihood(&self, _next: &(), a: ActionId, o: &u32, _j: usize, v: Value) -> f64 {
        if *o == NONE {
            return 1.0;
        }
        self.tables.observation(a, v as usize, *o as usize)
    }
}

/// The reference's defaults for a table model (AdaCompNUS/despot, `POMDPX`): the MDP's value
/// as DESPOT's upper bound, and each action's least expected reward as the floor of the
/// trivial lower bound.
impl ObjectHints for FileModel {
    type Summary = FileBelief;
    fn initial_summary(&self) -> FileBelief {
        let mut support = Vec::new();
        support_of(&self.tables.start, &mut support);
        FileBelief {
            p: self.tables.start.clone(),
            scratch: vec![0.0; self.tables.start.len()],
            support,
            touched: Vec::new(),
        }
    }
    /// Bayes' rule on the tables: `b'(s') ~ O(o | s', a) sum_s T(s' | s, a) b(s)`. A reading
    /// the belief cannot give leaves the prediction (it does not arise in a simulation,
    /// whose state lies in the belief's support).
    fn update_summary(&self, k: &mut FileBelief, a: ActionId, o: &u32, _next: &()) {
        if k.p.is_empty() || self.mdp().is_none() {
            return;
        }
        let FileBelief {
            p,
            scratch,
            support,
            touched,
        } = k;
        // The prediction, on the states it reaches alone (`scratch` is zero elsewhere), then
        // those states in ascending order, so that every sum below adds the same terms in
        // the same order as a pass over every state.
        touched.clear();
        for &s in support.iter() {
            let w = p[s as usize];
            for &(s2, t) in &self.next[self.at(a, s)] {
                let x = &mut scratch[s2 as usize];
                if *x == 0.0 {
                    touched.push(s2);
                }
                *x += w * t;
            }
        }
        touched.sort_unstable();
        touched.dedup();
        let mut sum = 0.0;
        if *o != NONE {
            for &s2 in touched.iter() {
                let x = &mut scratch[s2 as usize];
                *x *= self.tables.observation(a, s2 as usize, *o as usize);
                sum += *x;
            }
        }
        if sum > 0.0 {
            touched.iter().for_each(|&s2| scratch[s2 as usize] /= sum);
        }
        // The old belief becomes the zeroed scratch.
        support.iter().for_each(|&s| p[s as usize] = 0.0);
        std::mem::swap(p, scratch);
        support.clear();
        support.extend(touched.iter().copied().filter(|&s2| p[s2 as usize] > 0.0));
    }
    /// QMDP's action at the belief, `argmax_a sum_s b(s) Q_MDP(s, a)` among `legal` (none at
    /// discount 1, where the relaxation has no values).
    fn preferred_actions(
        &self,
        k: &FileBelief,
        _known: &(),
        legal: &[ActionId],
        out: &mut Vec<ActionId>,
    ) {
        out.clear();
        let (Some(m), false) = (self.mdp(), k.p.is_empty()) else {
            return;
        };
        let best = (legal.iter().copied())
            .map(|a| (a, k.expect(&m.q, a)))
            .fold(None, |b: Option<(ActionId, f64)>, (a, v)| match b {
                Some((_, bv)) if bv >= v => b,
                _ => Some((a, v)),
            });
        out.extend(best.map(|(a, _)| a));
    }
    fn despot_upper_bound(&self, _known: &(), values: &[Value]) -> Option<f64> {
        self.mdp().map(|m| m.values[values[0] as usize])
    }
    /// The MDP's greedy action at the simulated state (`--rollout hidden-state`, the default
    /// rollout on a table model): the rollout of QMDP's leaf values.
    fn hidden_state_action<R: Rng + ?Sized>(
        &self,
        _k: &(),
        values: &[Value],
        legal: &[ActionId],
        _rng: &mut R,
    ) -> Option<ActionId> {
        let a = self.mdp()?.greedy[values[0] as usize];
        legal.contains(&a).then_some(a)
    }
    /// `sum_s b(s) E[R | s, a]` on the exact belief.
    fn summary_reward(&self, k: &FileBelief, a: ActionId) -> Option<f64> {
        let ns = self.tables.states.len();
        (k.p.len() == ns && self.mdp().is_some()).then(|| k.expect(&self.reward, a))
    }
    /// A state drawn from the exact belief (none before the belief is tracked).
    fn summary_values<R: Rng + ?Sized>(
        &self,
        k: &FileBelief,
        rng: &mut R,
    ) -> Option<((), Vec<Value>)> {
        if k.p.len() != self.tables.states.len() || self.mdp().is_none() {
            return None;
        }
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut last = None;
        for (s, &w) in k.p.iter().enumerate() {
            if w > 0.0 {
                acc += w;
                last = Some(s);
                if u < acc {
                    return Some(((), vec![s as Value]));
                }
            }
        }
        // Rounding left the sum below u: the last state in the support.
        last.map(|s| ((), vec![s as Value]))
    }
    fn reward_floor(&self, a: ActionId) -> Option<f64> {
        let ns = self.tables.states.len();
        Some(
            self.reward[a * ns..(a + 1) * ns]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min),
        )
    }
}
