//! # A model of your own from tables
//!
//! An object-factored domain given as arrays, for a user who has a model but no Rust: the
//! Python package's `TabularModel`, and `--model FILE` on the command line (the same arrays as
//! JSON). With `n` objects, `A` actions, object `j`'s `d_j` values and `z_j` readings:
//!
//! | field | shape | meaning |
//! |---|---|---|
//! | `discount` | | `γ` in `[0, 1)` |
//! | `shared_reward` | `[A]` | the reward of `a` that the factors of `M_C` split evenly |
//! | `prior` | `[n][d_j]` | object `j`'s prior (the objects independent) |
//! | `transition` | `[n][A][d_j][d_j]` | `T_j(v' \| v, a)` |
//! | `observation` | `[n][A][d_j][z_j]` | `O_j(z \| v', a)`, given the value after `a` |
//! | `reward` | `[n][A][d_j]` | what object `j` earns for `a`, given its value before `a` |
//! | `actions` | `[A]`, optional | action names |
//!
//! The state is the objects' values: the known part is absent (a fixed known part is the
//! same model). Every object gives its own reading after every action, so the joint reading
//! is the tuple of the objects' readings and its likelihood is the product of theirs
//! (Eq. (1)'s factored update holds by construction). An object that an action does not
//! inform gets an observation row that puts all its mass on one reading. The reward of
//! `(s, a)` is `shared_reward[a] + Σ_j reward[j][a][v_j]`, and `M_C`'s factor of group `G`
//! earns `shared_reward[a] / |C| + Σ_{j ∈ G} reward[j][a][v_j]`, the crate's split.
//!
//! A reading is stored as a number in mixed radix: object `j`'s digit is its reading plus one
//! (0: no reading from it), so that the readings of disjoint groups add.
//!
//! Every array is checked when the model is made: shapes, probabilities in `[0, 1]` whose
//! rows sum to 1 within `1e-6`, finite rewards. An error names the array and the index
//! (`transition[1][2, 0, :] sums to 0.9`), as the Python arguments are indexed.

use crate::domains::pomdp_file::PomdpTables;
use crate::error::{Error, Result};
use crate::model::object::{ObjectDomain, Value, MAX_OBJECTS};
use crate::model::{ActionId, ObjectHints};
use serde::{Deserialize, Serialize};

/// How far a probability row may sum from 1.
pub const ROW_TOLERANCE: f64 = 1e-6;
/// The most values an object may take.
const MAX_VALUES: usize = 1 << 16;

/// The arrays of a tabular model, as given (module docs: shapes and meaning).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TabularSpec {
    /// `γ` in `[0, 1]`.
    pub discount: f64,
    /// `[A]`: the reward the factors split evenly.
    pub shared_reward: Vec<f64>,
    /// `[n][d_j]`: each object's prior.
    pub prior: Vec<Vec<f64>>,
    /// `[n][A][d_j][d_j]`: `T_j(v' | v, a)`.
    pub transition: Vec<Vec<Vec<Vec<f64>>>>,
    /// `[n][A][d_j][z_j]`: `O_j(z | v', a)`.
    pub observation: Vec<Vec<Vec<Vec<f64>>>>,
    /// `[n][A][d_j]`: object `j`'s reward for `a` at its value before `a`.
    pub reward: Vec<Vec<Vec<f64>>>,
    /// `[A]`: action names (default `a0`, `a1`, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actions: Option<Vec<String>>,
}

impl TabularSpec {
    /// A `.pomdp` file's tables as a model of one object, the whole state: the start vector its
    /// prior, `T` and `O` its rows, `E[R | s, a]` its reward, and no shared reward. Refused
    /// when the model, with the copies a run makes of it, would not fit the memory ceiling
    /// ([`TabularSpec::run_bytes`]).
    pub fn from_pomdp(t: &PomdpTables) -> Result<Self> {
        let (ns, na, no) = t.sizes();
        let numbers = na as f64 * ns as f64 * (ns + no + 1) as f64 + ns as f64;
        crate::limits::Limits::current().memory(
            "the .pomdp file's model, its copies and its record",
            "its states, actions and observations",
            Self::run_bytes(numbers),
        )?;
        let per_action = |f: &dyn Fn(usize, usize) -> Vec<f64>| -> Vec<Vec<Vec<f64>>> {
            (0..na)
                .map(|a| (0..ns).map(|s| f(a, s)).collect())
                .collect()
        };
        Ok(Self {
            discount: t.discount,
            shared_reward: vec![0.0; na],
            prior: vec![t.start.clone()],
            transition: vec![per_action(&|a, s| {
                (0..ns).map(|s2| t.transition(a, s, s2)).collect()
            })],
            observation: vec![per_action(&|a, s2| {
                (0..no).map(|o| t.observation(a, s2, o)).collect()
            })],
            reward: vec![(0..na)
                .map(|a| (0..ns).map(|s| t.expected_reward(a, s)).collect())
                .collect()],
            actions: Some(t.actions.clone()),
        })
    }

    /// How many numbers its arrays hold.
    pub fn numbers(&self) -> f64 {
        let rows = |x: &Vec<Vec<Vec<Vec<f64>>>>| -> f64 {
            x.iter().flatten().flatten().map(|r| r.len() as f64).sum()
        };
        let reward: f64 = self.reward.iter().flatten().map(|r| r.len() as f64).sum();
        let prior: f64 = self.prior.iter().map(|r| r.len() as f64).sum();
        rows(&self.transition) + rows(&self.observation) + reward + prior
    }

    /// Peak memory of a run on a model of `numbers` numbers: the arrays, the domain's sparse
    /// rows, a copy, and the record's JSON text, which holds the arrays. 72 bytes a number,
    /// fitted to an estimate on a 4096-state `.pomdp` file (1.1 GB peak for 16.8 M numbers).
    pub fn run_bytes(numbers: f64) -> f64 {
        72.0 * numbers
    }
}

/// Check that `x` is finite, naming it.
fn finite(x: f64, name: impl FnOnce() -> String) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(Error::range(&name(), x, "a finite number"))
    }
}

/// Check a probability row: entries in `[0, 1]`, summing to 1 within [`ROW_TOLERANCE`].
fn row(p: &[f64], name: impl Fn() -> String) -> Result<()> {
    for (i, &x) in p.iter().enumerate() {
        if !(0.0..=1.0).contains(&x) {
            let n = name();
            let entry = format!("{}{i}]", n.strip_suffix(":]").unwrap_or(&n));
            return Err(Error::range(&entry, x, "a probability in [0, 1]"));
        }
    }
    let sum: f64 = p.iter().sum();
    if (sum - 1.0).abs() > ROW_TOLERANCE {
        return Err(Error::invalid(
            name(),
            format!("sums to {sum}, not 1 (within {ROW_TOLERANCE:e})"),
        ));
    }
    Ok(())
}

/// Check that `got` entries were given where `want` are needed.
fn shape(got: usize, want: usize, name: impl FnOnce() -> String, of: &str) -> Result<()> {
    if got == want {
        Ok(())
    } else {
        Err(Error::invalid(
            name(),
            format!("has {got} entries along this axis; {want} expected ({of})"),
        ))
    }
}

impl TabularSpec {
    /// Check every array (module docs), returning the sizes `(n, A)`.
    pub fn check(&self) -> Result<(usize, usize)> {
        // 1 is a table's legitimate discount (a finite-horizon problem): the planners then need
        // a finite depth and the bounds a horizon, which they ask for where they need it.
        crate::error::check_closed("discount", self.discount, 0.0, 1.0)?;
        let na = self.shared_reward.len();
        if na == 0 {
            return Err(Error::range("shared_reward length", 0, "at least 1 action"));
        }
        for (a, &r) in self.shared_reward.iter().enumerate() {
            finite(r, || format!("shared_reward[{a}]"))?;
        }
        let n = self.prior.len();
        if n == 0 || n > MAX_OBJECTS {
            return Err(Error::range(
                "prior length (the objects)",
                n,
                format!("1 to {MAX_OBJECTS} objects (a derived state holds at most {MAX_OBJECTS})"),
            ));
        }
        shape(
            self.transition.len(),
            n,
            || "transition".into(),
            "one per object, as prior",
        )?;
        shape(
            self.observation.len(),
            n,
            || "observation".into(),
            "one per object, as prior",
        )?;
        shape(
            self.reward.len(),
            n,
            || "reward".into(),
            "one per object, as prior",
        )?;
        if let Some(names) = &self.actions {
            shape(
                names.len(),
                na,
                || "actions".into(),
                "one per action, as shared_reward",
            )?;
        }
        for j in 0..n {
            let d = self.prior[j].len();
            if d == 0 || d > MAX_VALUES {
                return Err(Error::range(
                    &format!("prior[{j}] length"),
                    d,
                    format!("1 to {MAX_VALUES} values"),
                ));
            }
            row(&self.prior[j], || format!("prior[{j}][:]"))?;
            let (t, o, r) = (&self.transition[j], &self.observation[j], &self.reward[j]);
            shape(t.len(), na, || format!("transition[{j}]"), "one per action")?;
            shape(
                o.len(),
                na,
                || format!("observation[{j}]"),
                "one per action",
            )?;
            shape(r.len(), na, || format!("reward[{j}]"), "one per action")?;
            let readings = o[0].first().map_or(0, Vec::len);
            if readings == 0 {
                return Err(Error::range(
                    &format!("observation[{j}] readings"),
                    0,
                    "at least 1 reading",
                ));
            }
            for a in 0..na {
                shape(
                    t[a].len(),
                    d,
                    || format!("transition[{j}][{a}]"),
                    "one row per value",
                )?;
                shape(
                    o[a].len(),
                    d,
                    || format!("observation[{j}][{a}]"),
                    "one row per value",
                )?;
                shape(
                    r[a].len(),
                    d,
                    || format!("reward[{j}][{a}]"),
                    "one per value",
                )?;
                for v in 0..d {
                    let tn = || format!("transition[{j}][{a}, {v}, :]");
                    shape(t[a][v].len(), d, tn, "one per next value")?;
                    row(&t[a][v], tn)?;
                    let on = || format!("observation[{j}][{a}, {v}, :]");
                    shape(
                        o[a][v].len(),
                        readings,
                        on,
                        "one per reading, as row [0, 0]",
                    )?;
                    row(&o[a][v], on)?;
                    finite(r[a][v], || format!("reward[{j}][{a}, {v}]"))?;
                }
            }
        }
        Ok((n, na))
    }
}

/// Sparse probability rows `(index, p)` with `p > 0`, per object, action and value.
type Rows<T> = Vec<Vec<Vec<Vec<(T, f64)>>>>;

/// The entries with `p > 0` of every row of a `[n][A][d][..]` array, each index mapped by `f`.
fn sparse_rows<T>(table: &[Vec<Vec<Vec<f64>>>], f: impl Fn(usize) -> T + Copy) -> Rows<T> {
    let row = |r: &Vec<f64>| {
        (r.iter().enumerate())
            .filter(|(_, &p)| p > 0.0)
            .map(|(i, &p)| (f(i), p))
            .collect()
    };
    (table.iter())
        .map(|t| t.iter().map(|ta| ta.iter().map(row).collect()).collect())
        .collect()
}

/// A checked tabular model as an object-factored domain (module docs).
#[derive(Debug, Clone)]
pub struct Tabular {
    spec: TabularSpec,
    actions: usize,
    /// `(v', p)` with `p > 0`, per object, action and value.
    next: Rows<Value>,
    /// `(z, p)` with `p > 0`, per object, action and value after the action.
    reads: Rows<u64>,
    /// The readings an object can give after each action, ascending.
    space: Vec<Vec<Vec<u64>>>,
    /// Object `j`'s digit weight in a reading.
    weight: Vec<u64>,
    /// Object `j`'s digit radix (its readings plus one).
    radix: Vec<u64>,
    deterministic: bool,
}

impl Tabular {
    /// The domain of `spec`, after [`TabularSpec::check`].
    pub fn new(spec: TabularSpec) -> Result<Self> {
        let (n, na) = spec.check()?;
        let mut weight = Vec::with_capacity(n);
        let mut radix = Vec::with_capacity(n);
        let mut w: u64 = 1;
        for j in 0..n {
            let r = spec.observation[j][0][0].len() as u64 + 1;
            weight.push(w);
            radix.push(r);
            w = w.checked_mul(r).ok_or_else(|| {
                Error::invalid(
                    "observation",
                    format!("the joint reading of objects 0..={j} has more than 2^64 values; a reading must fit in 64 bits"),
                )
            })?;
        }
        let next: Rows<Value> = sparse_rows(&spec.transition, |v| v as Value);
        let reads: Rows<u64> = sparse_rows(&spec.observation, |z| z as u64);
        let space = reads
            .iter()
            .map(|rj| {
                rj.iter()
                    .map(|ra| {
                        let mut zs: Vec<u64> = ra.iter().flatten().map(|&(z, _)| z).collect();
                        zs.sort_unstable();
                        zs.dedup();
                        zs
                    })
                    .collect()
            })
            .collect();
        let deterministic = next.iter().flatten().flatten().all(|r| r.len() == 1);
        Ok(Self {
            spec,
            actions: na,
            next,
            reads,
            space,
            weight,
            radix,
            deterministic,
        })
    }

    /// The arrays it was made from.
    pub fn spec(&self) -> &TabularSpec {
        &self.spec
    }

    /// Object `j`'s reading in `o` (`None`: `o` holds none from it).
    pub fn reading_of(&self, o: u64, j: usize) -> Option<u64> {
        match (o / self.weight[j]) % self.radix[j] {
            0 => None,
            d => Some(d - 1),
        }
    }

    /// Object `j`'s reading `z` placed into a joint reading.
    fn digit(&self, j: usize, z: u64) -> u64 {
        (z + 1) * self.weight[j]
    }

    /// Every combination of the group's objects' entries, the first object's varying
    /// slowest: `(placed reading, product of weights)`.
    fn product<'e>(
        &self,
        group: &[usize],
        entries: impl Fn(usize, usize) -> &'e [(u64, f64)],
        out: &mut Vec<(u64, f64)>,
    ) {
        out.clear();
        out.push((0, 1.0));
        for (i, &j) in group.iter().enumerate() {
            let e = entries(i, j);
            let prev = std::mem::take(out);
            out.extend(
                prev.iter()
                    .flat_map(|&(o, p)| e.iter().map(move |&(z, q)| (o + self.digit(j, z), p * q))),
            );
        }
    }
}

impl ObjectDomain for Tabular {
    type Known = ();
    type Obs = u64;

    fn num_objects(&self) -> usize {
        self.spec.prior.len()
    }
    fn object_domain(&self, j: usize) -> usize {
        self.spec.prior[j].len()
    }
    fn num_actions(&self) -> usize {
        self.actions
    }
    fn discount(&self) -> f64 {
        self.spec.discount
    }
    fn action_name(&self, a: ActionId) -> String {
        match &self.spec.actions {
            Some(names) => names[a].clone(),
            None => format!("a{a}"),
        }
    }
    fn initial_known(&self) {}
    fn object_prior(&self, j: usize) -> Vec<f64> {
        self.spec.prior[j].clone()
    }
    fn known_step(&self, _k: &(), _a: ActionId) {}
    fn object_transition(
        &self,
        _k: &(),
        a: ActionId,
        j: usize,
        v: Value,
        out: &mut Vec<(Value, f64)>,
    ) {
        out.clone_from(&self.next[j][a][v as usize]);
    }
    fn deterministic(&self) -> bool {
        self.deterministic
    }
    fn shared_reward(&self, _k: &(), a: ActionId) -> f64 {
        self.spec.shared_reward[a]
    }
    fn group_reward(&self, _k: &(), a: ActionId, group: &[usize], values: &[Value]) -> f64 {
        group
            .iter()
            .zip(values)
            .map(|(&j, &v)| self.spec.reward[j][a][v as usize])
            .sum()
    }
    /// The tightest range of the sum: per action, the shared share plus each object's least
    /// (greatest) reward, then the least (greatest) over actions.
    fn reward_bounds(&self, group: &[usize], factors: usize) -> (f64, f64) {
        (0..self.actions).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            let share = self.spec.shared_reward[a] / factors.max(1) as f64;
            let (l, h) = group.iter().fold((share, share), |(l, h), &j| {
                let r = &self.spec.reward[j][a];
                let min = r.iter().copied().fold(f64::INFINITY, f64::min);
                let max = r.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (l + min, h + max)
            });
            (lo.min(l), hi.max(h))
        })
    }
    fn observations(
        &self,
        _next: &(),
        a: ActionId,
        group: &[usize],
        values: &[Value],
        out: &mut Vec<(u64, f64)>,
    ) {
        self.product(group, |i, j| &self.reads[j][a][values[i] as usize], out);
    }
    fn observation_space(&self, a: ActionId, group: &[usize]) -> Vec<u64> {
        let ones: Vec<Vec<(u64, f64)>> = group
            .iter()
            .map(|&j| self.space[j][a].iter().map(|&z| (z, 1.0)).collect())
            .collect();
        let mut out = Vec::new();
        self.product(group, |i, _| &ones[i], &mut out);
        out.into_iter().map(|(o, _)| o).collect()
    }
    fn observation_count(&self, a: ActionId, group: &[usize]) -> u64 {
        group
            .iter()
            .map(|&j| self.space[j][a].len() as u64)
            .product()
    }
    fn merge(&self, a: u64, b: u64) -> u64 {
        a + b
    }
    fn no_reading(&self) -> u64 {
        0
    }
    fn object_likelihood(&self, _next: &(), a: ActionId, o: &u64, j: usize, v: Value) -> f64 {
        match self.reading_of(*o, j) {
            Some(z) => self.spec.observation[j][a][v as usize][z as usize],
            None => 1.0,
        }
    }
}

/// No search hints; the reading splits by object.
impl ObjectHints for Tabular {
    type Summary = ();

    fn group_reading(&self, _a: ActionId, group: &[usize], o: &u64) -> Option<u64> {
        Some(
            group
                .iter()
                .filter_map(|&j| self.reading_of(*o, j).map(|z| self.digit(j, z)))
                .sum(),
        )
    }
}

#[cfg(test)]
mod tests;
