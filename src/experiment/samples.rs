//! # Samples of `M_C` for the joint forms, written and read back
//!
//! `rademacher validate --export-samples FILE` writes the samples of `M_C` that trial 0 of
//! each row drew, per root action, with the stream key of its sign draws.
//! `rademacher bound --joint --samples FILE` reads such a file (or one a user writes in the
//! same format from their own data) and computes the joint forms from those samples: for a
//! file `validate` wrote, exactly the bounds of `validate`'s trial 0 at the same seed and sign
//! draws.
//!
//! A file (kind `joint-samples`) holds the instance it was drawn from, the horizon, and
//! groups: a partition and, per root action in action order, `n` samples
//! `{state, reward, obs, next}` (states as `{known, values}`, all objects of the domain) and an
//! optional `sign_key` (five integers: the coordinates of the sign stream under the header's
//! seed; without it, `bound --joint`'s own key for the partition, `n`, horizon and action).
//!
//! What the bound assumes of the samples, and what reading them checks:
//! - (A1) the states are drawn independently from the root belief: each state must have the
//!   initial known part and a positive prior weight;
//! - (A2) each `(next, obs, reward)` is drawn from `M_C` after the set's action: `next` must
//!   have positive transition probability, `obs` positive probability at `next`;
//! - (A3) the reward is the model's expected reward plus noise bounded by the model's noise
//!   bound (the toy's truncated noise; 0 for a model without noise), to 1e-9;
//! - (A4) every root action has a set, all sets have the same `n >= 1`.
//!
//! Independence (A1) cannot be checked from a file. A sample that fails a check is refused
//! in one line naming the group, action, sample and what is wrong.

use crate::bound::joint::{class_envelope, forms_over_actions, same_sample_rademacher, tightest};
use crate::domains::spec::DomainSpec;
use crate::error::{Error, Result};
use crate::experiment::bound::JointRow;
use crate::io::Header;
use crate::model::object::{Factorisation, ObjState, ObjectDomain, ProductModel, RewardScale};
use crate::model::partition::Partition;
use crate::model::{ActionId, Explicit, Pomdp};
use crate::rademacher::training::{keyed_training_set, Sample, TrainingSet, UnitKey};
use crate::rademacher::SignDraws;
use crate::rng::{stream, Purpose};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Schema version of `joint-samples` files.
pub const SCHEMA_VERSION: u32 = 1;
/// Their kind.
pub const KIND: &str = "joint-samples";

/// A file of samples of `M_C` (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointSamples {
    /// Version, kind, crate version, RNG, seed (the seed of the sign draws).
    #[serde(flatten)]
    pub header: Header,
    /// The instance the samples are of.
    pub instance: DomainSpec,
    /// The horizon of the trees.
    pub horizon: usize,
    /// One group per partition and sample size.
    pub groups: Vec<SampleGroup>,
}

/// The samples of one `M_C`: a set per root action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleGroup {
    /// The factorisation.
    pub partition: Partition,
    /// Per root action, in action order.
    pub sets: Vec<SampleSet>,
}

/// The samples of one root action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleSet {
    /// The root action.
    pub action: ActionId,
    /// The sign stream's coordinates (module docs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sign_key: Option<[u64; 5]>,
    /// The samples, `{state, reward, obs, next}`.
    pub samples: Vec<serde_json::Value>,
}

/// The key `bound --joint` draws its samples and signs of `(partition, n, horizon, action)`
/// under.
pub fn default_key(p: &Partition, n: usize, horizon: usize, a: ActionId) -> UnitKey {
    UnitKey::new([p.key(), n as u64, horizon as u64], u64::MAX, a)
}

/// The samples of `M_C` drawn under `keys(partition, n, action)` for every `(partition, n)`,
/// as a file; `keys` also becomes each set's `sign_key`.
pub fn export<D: ObjectDomain>(
    domain: &Arc<D>,
    instance: &DomainSpec,
    groups: &[(Partition, usize)],
    horizon: usize,
    seed: u64,
    keys: impl Fn(&Partition, usize, ActionId) -> UnitKey,
) -> Result<JointSamples> {
    let mut out = Vec::new();
    for (p, n) in groups {
        let product =
            ProductModel::new(&Factorisation::new(domain.clone(), p, RewardScale::Split)?);
        let sets = (0..product.num_actions())
            .map(|a| {
                let c = keys(p, *n, a);
                let ts = keyed_training_set(&product, seed, Purpose::Validation, *n, &c);
                let samples = ts
                    .samples
                    .iter()
                    .map(|s| {
                        serde_json::to_value(s).map_err(|e| {
                            Error::invalid(
                                "--export-samples",
                                format!("cannot write a sample: {e}"),
                            )
                        })
                    })
                    .collect::<Result<_>>()?;
                Ok(SampleSet {
                    action: a,
                    sign_key: Some(c.coords()),
                    samples,
                })
            })
            .collect::<Result<_>>()?;
        out.push(SampleGroup {
            partition: p.clone(),
            sets,
        });
    }
    Ok(JointSamples {
        header: Header::new(KIND, SCHEMA_VERSION, seed),
        instance: instance.clone(),
        horizon,
        groups: out,
    })
}

/// The joint forms of every group of `file`, on `domain` (the model the user asked for; the
/// file's samples are checked against it), with `sigma_draws` sign draws at `delta`.
pub fn joint_rows_from<D: ObjectDomain>(
    domain: &Arc<D>,
    file: &JointSamples,
    what: &str,
    sigma_draws: usize,
    delta: f64,
    max_nodes: u64,
) -> Result<Vec<JointRow>> {
    let seed = file.header.seed;
    let h = file.horizon;
    if file.groups.is_empty() {
        return Err(Error::invalid(
            what,
            "holds no groups of samples: allowed at least one",
        ));
    }
    let mut rows = Vec::new();
    for (gi, g) in file.groups.iter().enumerate() {
        if let Some(first) = file.groups[..gi]
            .iter()
            .position(|e| e.partition == g.partition)
        {
            return Err(Error::invalid(
                what,
                format!(
                    "group {gi} repeats group {first}'s partition {}: allowed each partition once",
                    g.partition
                ),
            ));
        }
        let at = |detail: String| {
            Error::invalid(what, format!("group {gi} ({}): {detail}", g.partition))
        };
        if g.partition.objects() != domain.num_objects() {
            return Err(at(format!(
                "the partition covers {} objects, the model has {}",
                g.partition.objects(),
                domain.num_objects()
            )));
        }
        let product = ProductModel::new(&Factorisation::new(
            domain.clone(),
            &g.partition,
            RewardScale::Split,
        )?);
        let actions = product.num_actions();
        if g.sets.len() != actions {
            return Err(at(format!(
                "{} sets of samples; the model has {actions} root actions, one set each",
                g.sets.len()
            )));
        }
        let n = g.sets[0].samples.len();
        let mut per_action = Vec::with_capacity(actions);
        for (a, set) in g.sets.iter().enumerate() {
            if set.action != a {
                return Err(at(format!(
                    "set {a} is of action {}: allowed the sets in action order",
                    set.action
                )));
            }
            if set.samples.is_empty() || set.samples.len() != n {
                return Err(at(format!(
                    "action {a} has {} samples: allowed the same n >= 1 for every action ({n} for action 0)",
                    set.samples.len()
                )));
            }
            let ts = read_set(&product, domain, set, |k, d| {
                at(format!("action {a}, sample {k}: {d}"))
            })?;
            let key = set
                .sign_key
                .map_or_else(|| default_key(&g.partition, n, h, a), UnitKey::from_coords)
                .coords();
            let signs =
                SignDraws::monte_carlo(n, sigma_draws, &mut stream(seed, Purpose::Signs, &key))?;
            let env = class_envelope(&product, a, h, max_nodes)?;
            per_action.push((
                env,
                same_sample_rademacher(&product, &ts, h, &signs, max_nodes)?,
            ));
        }
        let forms = forms_over_actions(&per_action, delta)?;
        rows.push(JointRow {
            partition: g.partition.clone(),
            factors: g.partition.len(),
            horizon: h,
            n,
            tightest: tightest(&per_action, delta)?,
            per_action,
            forms,
        });
    }
    Ok(rows)
}

type State<D> = ObjState<<D as ObjectDomain>::Known>;

/// One action's samples, parsed and held to (A1)-(A3) of the module docs.
fn read_set<D: ObjectDomain>(
    m: &ProductModel<D>,
    domain: &Arc<D>,
    set: &SampleSet,
    err: impl Fn(usize, String) -> Error,
) -> Result<TrainingSet<State<D>, D::Obs>> {
    let objects = domain.num_objects();
    let everyone: Vec<usize> = (0..objects).collect();
    let noise = m.reward_noise().map_or(0.0, |n| n.bound);
    let (mut next_states, mut readings) = (Vec::new(), Vec::new());
    let mut samples = Vec::with_capacity(set.samples.len());
    for (k, v) in set.samples.iter().enumerate() {
        let s: Sample<State<D>, D::Obs> = serde_json::from_value(v.clone()).map_err(|e| {
            err(
                k,
                format!("not a sample of this model's states and readings ({e})"),
            )
        })?;
        for (what, st) in [("state", &s.state), ("next state", &s.next)] {
            if st.values().len() != objects {
                return Err(err(
                    k,
                    format!(
                        "the {what} lists {} objects, the model has {objects}",
                        st.values().len()
                    ),
                ));
            }
            if let Some(j) =
                (0..objects).find(|&j| st.values()[j] as usize >= domain.object_domain(j))
            {
                return Err(err(
                    k,
                    format!(
                        "the {what}'s object {j} is {}: allowed 0..{}",
                        st.values()[j],
                        domain.object_domain(j)
                    ),
                ));
            }
        }
        if *s.state.known() != domain.initial_known()
            || domain.prior_weight(&everyone, s.state.values()) <= 0.0
        {
            return Err(err(
                k,
                "the state is not in the support of the root belief (A1)".into(),
            ));
        }
        m.transitions(&s.state, set.action, &mut next_states);
        if !next_states.iter().any(|(x, p)| *x == s.next && *p > 0.0) {
            return Err(err(
                k,
                "the next state has probability 0 after this action (A2)".into(),
            ));
        }
        m.observations(set.action, &s.next, &mut readings);
        if !readings.iter().any(|(o, p)| *o == s.obs && *p > 0.0) {
            return Err(err(
                k,
                "the reading has probability 0 at the next state (A2)".into(),
            ));
        }
        let expected = m.expected_reward(&s.state, set.action);
        if !s.reward.is_finite() || (s.reward - expected).abs() > noise + 1e-9 {
            return Err(err(
                k,
                format!(
                "the reward {} is not the expected {expected} within the noise bound {noise} (A3)",
                s.reward
            ),
            ));
        }
        samples.push(s);
    }
    Ok(TrainingSet {
        factor: 0,
        action: set.action,
        samples,
    })
}

/// Read a `joint-samples` file: its header first (kind and schema), then the rest.
pub fn load(path: &std::path::Path) -> Result<JointSamples> {
    let header = crate::io::read_header(path)?;
    header.expect(path, KIND, SCHEMA_VERSION)?;
    crate::io::read_json(path, "a joint-samples file")
}
