//! # The experiment runner: units, snapshots, resume, shards and merge
//!
//! Every long computation (estimate, validate, plan, and the figures' sweeps through them) is
//! an [`Experiment`]: a list of units in a canonical order, each computed from the master seed
//! and its own coordinates alone. [`run`] owns everything around the units, once:
//!
//! - the record header (kind, schema, crate version, RNG, seed) and `complete`,
//!   `units_done` and `units_total`;
//! - a snapshot after every finished unit, written atomically, so an interrupt loses at most
//!   the units in flight;
//! - `--resume`: units already in an earlier record of the same experiment are kept (plan
//!   also takes a record with fewer trials, and adds the missing ones);
//! - the progress bar;
//! - **shards**: `--shard I/N` runs units `u` with `u mod N = I` (round robin, so the costly
//!   units of a sweep spread over the shards). Because a unit's random numbers come from
//!   streams keyed by its coordinates, a shard's results are the ones the unsharded run would
//!   have computed for the same units.
//!
//! [`merge`] joins the records of shards `0..N` of one run into the record the unsharded run
//! writes, bit for bit: the results in canonical order, the summary recomputed from them.
//! It refuses shards of different runs (another seed, parameters or instances), a shard given
//! twice, a missing or unfinished shard, and records of another kind.

use crate::error::{Error, Result};
use crate::io::{check_finite, progress_bar, write_json_atomic, write_json_snapshot, Header};
use rayon::prelude::*;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::fmt;
use std::path::Path;
use std::str::FromStr;
use std::sync::Mutex;

/// A deterministic slice of a run's units: those `u` with `u mod count = index`.
///
/// ```
/// use rademacher::experiment::runner::Shard;
///
/// let s: Shard = "1/4".parse().unwrap();
/// assert!(s.holds(1) && s.holds(5) && !s.holds(4));
/// let err = "4/4".parse::<Shard>().unwrap_err().to_string();
/// assert!(err.contains("0 <= I < N = 4"), "{err}");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// `I`, in `0..count`.
    pub index: usize,
    /// `N`, at least 1.
    pub count: usize,
}

impl Shard {
    /// Shard `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Self> {
        if count == 0 {
            return Err(Error::range(
                "shard count N",
                0,
                "at least 1 (as in --shard I/N)",
            ));
        }
        if index >= count {
            return Err(Error::range(
                "shard index I",
                index,
                format!("0 <= I < N = {count} (as in --shard I/N)"),
            ));
        }
        Ok(Self { index, count })
    }

    /// Whether unit `u` belongs to this shard.
    pub fn holds(&self, u: usize) -> bool {
        u % self.count == self.index
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = Error;
    fn from_str(text: &str) -> Result<Self> {
        let bad = || {
            Error::invalid(
                "--shard",
                format!("'{text}' is not I/N: allowed two whole numbers with 0 <= I < N, like 0/4"),
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let i: usize = i.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(i, n)
    }
}

/// How far a record got.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Every unit of the run (or of the shard) is done.
    pub complete: bool,
    /// Units finished.
    pub units_done: usize,
    /// Units in the run (or in the shard).
    pub units_total: usize,
}

/// A long computation as a list of units.
/// ```
/// use rademacher::experiment::estimate::{EstimateParams, EstimateRun, SupMode};
/// use rademacher::experiment::runner::Experiment;
/// use rademacher::domains::spec::DomainSpec;
/// use rademacher::domains::line_sense::GenParams;
/// use rademacher::experiment::estimate::generate_instances;
/// use rademacher::model::partition::Partition;
/// use rademacher::rademacher::SigmaMode;
///
/// let gen = GenParams::default();
/// let params = EstimateParams {
///     samples: 10,
///     sigma: SigmaMode::MonteCarlo { draws: 50 },
///     sup: SupMode::Exact { max_nodes: 1_000_000 },
///     horizons: vec![0, 1],
///     partitions: vec![Partition::canonical(4, 1).unwrap(), Partition::canonical(4, 4).unwrap()],
///     instances: 2,
///     generation: Some(gen.clone()),
///     instance_file: None,
///     reward_scale: Default::default(),
/// };
/// let specs: Vec<DomainSpec> =
///     generate_instances(&gen, 2, 1).unwrap().into_iter().map(DomainSpec::Toy).collect();
/// let run = EstimateRun::new(&params, &specs, 1).unwrap();
/// assert_eq!(run.units(), 2 * 2 * 2); // instances x factorisations x horizons
/// let unit = run.run_unit(0).unwrap(); // from the seed and its coordinates alone
/// assert_eq!(run.position(&unit), Some(0));
/// ```
pub trait Experiment: Sync {
    /// One finished unit, as the record stores it.
    type Unit: Clone + Send + Sync + Serialize + DeserializeOwned;
    /// The record written to JSON.
    type Record: Serialize + DeserializeOwned + Sync;
    /// The record's `kind`.
    const KIND: &'static str;
    /// The record's schema version.
    const SCHEMA: u32;

    /// The master seed.
    fn seed(&self) -> u64;
    /// Units in the whole run.
    fn units(&self) -> usize;
    /// Compute unit `u` (0-based, canonical order), from the seed and its coordinates only.
    fn run_unit(&self, u: usize) -> Result<Self::Unit>;
    /// The canonical position of a stored unit, or `None` if it is not one of this run's.
    fn position(&self, unit: &Self::Unit) -> Option<usize>;
    /// Run units one at a time (each is parallel inside), rather than in parallel.
    fn sequential(&self) -> bool {
        false
    }
    /// The record of these units (in canonical order).
    fn record(
        &self,
        header: Header,
        progress: Progress,
        shard: Option<Shard>,
        units: Vec<Self::Unit>,
    ) -> Self::Record;
    /// Check that `rec` is a record of this very run (kind, schema, seed, parameters and
    /// instances), and give its shard and units; `what` names it in errors.
    fn open(
        &self,
        rec: &Self::Record,
        what: &str,
    ) -> Result<(Option<Shard>, bool, Vec<Self::Unit>)>;
    /// [`Experiment::open`] for `--resume`. A run whose units are independent repetitions
    /// (plan's trials) may accept a record of the same run with fewer of them, and extend it
    /// (then it reports the record as not complete for this run).
    fn open_resume(&self, rec: &Self::Record) -> Result<(Option<Shard>, bool, Vec<Self::Unit>)> {
        self.open(rec, "--resume")
    }
}

/// Where and how a run reports.
#[derive(Debug)]
pub struct RunOptions<'a, R> {
    /// Write the record here after every finished unit.
    pub json: Option<&'a Path>,
    /// A record of an interrupted run of the same experiment (and shard).
    pub resume: Option<&'a R>,
    /// Only this shard's units.
    pub shard: Option<Shard>,
    /// Hide the progress bar.
    pub quiet: bool,
}

impl<R> Default for RunOptions<'_, R> {
    fn default() -> Self {
        Self {
            json: None,
            resume: None,
            shard: None,
            quiet: false,
        }
    }
}

/// Check a header against the kind, schema and seed an experiment expects.
pub fn check_header<E: Experiment>(exp: &E, header: &Header, what: &str) -> Result<()> {
    if header.kind != E::KIND || header.schema_version != E::SCHEMA {
        return Err(Error::invalid(
            what,
            format!(
                "holds a '{}' record of schema {}, expected '{}' of schema {}",
                header.kind,
                header.schema_version,
                E::KIND,
                E::SCHEMA
            ),
        ));
    }
    if header.seed != exp.seed() {
        return Err(Error::invalid(
            what,
            format!(
                "was written with seed {}, this run has seed {}",
                header.seed,
                exp.seed()
            ),
        ));
    }
    Ok(())
}

/// Run the experiment's units (of `opts.shard`, if given), skipping those in `opts.resume`,
/// and write a snapshot after each one and the final record at the end.
pub fn run<E: Experiment>(exp: &E, opts: &RunOptions<'_, E::Record>) -> Result<E::Record> {
    let mine: Vec<usize> = (0..exp.units())
        .filter(|&u| opts.shard.is_none_or(|s| s.holds(u)))
        .collect();
    // Every check before any write: a shard with nothing to do, or an output that cannot be
    // written, is refused before the first unit runs.
    if let Some(s) = opts.shard {
        // N above the unit count leaves some shard empty, and such a split can never be
        // merged: refused for every I, not only for the empty shards.
        if mine.is_empty() || s.count > exp.units() {
            return Err(Error::range(
                "--shard",
                s,
                format!(
                    "a shard that holds a unit: this run has {} unit(s), so I < N <= {}",
                    exp.units(),
                    exp.units()
                ),
            ));
        }
    }
    if let Some(path) = opts.json {
        crate::io::check_output(path)?;
    }
    let mut slots: Vec<Option<E::Unit>> = vec![None; exp.units()];
    if let Some(prev) = opts.resume {
        let (shard, complete, units) = exp.open_resume(prev)?;
        if shard != opts.shard {
            let name =
                |s: Option<Shard>| s.map_or("the whole run".to_string(), |s| format!("shard {s}"));
            return Err(Error::invalid(
                "--resume",
                format!(
                    "the file holds {}, this run is {}",
                    name(shard),
                    name(opts.shard)
                ),
            ));
        }
        place_units(exp, &mut slots, units, opts.shard, "--resume")?;
        let held = slots.iter().flatten().count();
        if complete && held != mine.len() {
            return Err(Error::invalid(
                "--resume",
                format!(
                    "the file is marked complete but holds {held} of its {} unit(s)",
                    mine.len()
                ),
            ));
        }
    }
    let todo: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|&u| slots[u].is_none())
        .collect();
    let bar = progress_bar(mine.len() as u64, opts.quiet, E::KIND);
    bar.set_position((mine.len() - todo.len()) as u64);
    let record_of = |slots: &[Option<E::Unit>]| -> E::Record {
        let units: Vec<E::Unit> = slots.iter().flatten().cloned().collect();
        let progress = Progress {
            complete: units.len() == mine.len(),
            units_done: units.len(),
            units_total: mine.len(),
        };
        exp.record(
            Header::new(E::KIND, E::SCHEMA, exp.seed()),
            progress,
            opts.shard,
            units,
        )
    };
    let shared = Mutex::new(slots);
    let finish = |u: usize, unit: E::Unit| -> Result<()> {
        check_finite(&unit, &format!("unit {u} of the {} run", E::KIND))?;
        let mut slots = shared
            .lock()
            .map_err(|_| Error::invalid("run", "a worker panicked"))?;
        slots[u] = Some(unit);
        if let Some(path) = opts.json {
            write_json_snapshot(path, &record_of(&slots))?;
        }
        bar.inc(1);
        Ok(())
    };
    // An interrupt stops the run between units, and a unit it cut short is not kept.
    let unit = |u: usize| {
        crate::limits::check_interrupt()?;
        let done = exp.run_unit(u)?;
        crate::limits::check_interrupt()?;
        Ok::<_, Error>(done)
    };
    if exp.sequential() {
        for &u in &todo {
            finish(u, unit(u)?)?;
        }
    } else {
        todo.par_iter().try_for_each(|&u| finish(u, unit(u)?))?;
    }
    bar.finish_and_clear();
    let slots = shared
        .into_inner()
        .map_err(|_| Error::invalid("run", "a worker panicked"))?;
    let record = record_of(&slots);
    // The atomic write checks finiteness itself; without a file, check here.
    match opts.json {
        Some(path) => write_json_atomic(path, &record)?,
        None => check_finite(&record, &format!("the {} record", E::KIND))?,
    }
    Ok(record)
}

/// How much of its run a loaded record holds, once its structure is checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Coverage {
    /// Units the record holds.
    pub held: usize,
    /// Units of the whole run.
    pub total: usize,
    /// The shard it is, if any.
    pub shard: Option<Shard>,
}

impl Coverage {
    /// Whether this is the whole, finished run.
    pub fn whole(&self) -> bool {
        self.shard.is_none() && self.held == self.total
    }

    /// A label for a partial record (`partial: 3 of 10 units`, with its shard), `None` when whole.
    pub fn partial_label(&self) -> Option<String> {
        (!self.whole()).then(|| {
            format!(
                "partial: {} of {} units{}",
                self.held,
                self.total,
                self.shard.map_or(String::new(), |s| format!(", shard {s}"))
            )
        })
    }
}

/// Check a record that a command reads as input (`bound --from`, `figure --from`): it is a
/// record of the run its own parameters name, its units are unique and the run's, and, unless
/// `allow_partial`, it is the whole finished run rather than a shard or an interrupted run.
pub fn check_input<E: Experiment>(
    exp: &E,
    rec: &E::Record,
    what: &str,
    allow_partial: bool,
) -> Result<Coverage> {
    let (shard, complete, units) = exp.open(rec, what)?;
    let mut slots: Vec<Option<E::Unit>> = vec![None; exp.units()];
    place_units(exp, &mut slots, units, shard, what)?;
    let held = slots.iter().flatten().count();
    let mine = (0..exp.units())
        .filter(|&u| shard.is_none_or(|s| s.holds(u)))
        .count();
    if complete && held != mine {
        return Err(Error::invalid(
            what,
            format!("is marked complete but holds {held} of its {mine} unit(s)"),
        ));
    }
    let cov = Coverage {
        held,
        total: exp.units(),
        shard,
    };
    if let Some(label) = cov.partial_label().filter(|_| !allow_partial) {
        return Err(Error::invalid(
            what,
            format!(
                "is not a whole finished run ({label}); merge the shards or resume the run, or pass --allow-partial to use it labelled as partial"
            ),
        ));
    }
    Ok(cov)
}

/// Put a record's units in their canonical slots, refusing a unit that is not one of this run's
/// (or of `shard`'s), and a unit given twice (two trials with one index).
fn place_units<E: Experiment>(
    exp: &E,
    slots: &mut [Option<E::Unit>],
    units: Vec<E::Unit>,
    shard: Option<Shard>,
    what: &str,
) -> Result<()> {
    for unit in units {
        let u = exp.position(&unit).ok_or_else(|| {
            Error::invalid(
                what,
                "holds a unit that is not one of this run's (its coordinates are outside the parameters)",
            )
        })?;
        if let Some(s) = shard.filter(|s| !s.holds(u)) {
            return Err(Error::invalid(
                what,
                format!("holds unit {u}, which is not shard {s}'s"),
            ));
        }
        if slots[u].is_some() {
            return Err(Error::invalid(
                what,
                format!("holds unit {u} twice (units and trial indices must be unique)"),
            ));
        }
        slots[u] = Some(unit);
    }
    Ok(())
}

/// Join the records of shards `0..N` of one run (`names` label them in errors) into the record
/// of the unsharded run.
pub fn merge<E: Experiment>(exp: &E, shards: &[(String, E::Record)]) -> Result<E::Record> {
    let mut count = None;
    let mut seen: Vec<Option<String>> = Vec::new();
    let mut slots: Vec<Option<E::Unit>> = vec![None; exp.units()];
    for (name, rec) in shards {
        let (shard, complete, units) = exp.open(rec, name)?;
        // Shards of another version of the crate may have computed their units otherwise.
        let version = serde_json::to_value(rec)
            .ok()
            .and_then(|v| v["crate_version"].as_str().map(str::to_string))
            .unwrap_or_default();
        if version != crate::CRATE_VERSION {
            return Err(Error::invalid(
                name.as_str(),
                format!(
                    "was written by rademacher {version}: allowed shards of this version, {}, only",
                    crate::CRATE_VERSION
                ),
            ));
        }
        let shard = shard.ok_or_else(|| {
            Error::invalid(
                name.as_str(),
                "is not a shard's record (it has no 'shard' field)",
            )
        })?;
        match count {
            None => {
                count = Some(shard.count);
                seen = vec![None; shard.count];
            }
            Some(n) if n != shard.count => {
                return Err(Error::invalid(
                    name.as_str(),
                    format!("is shard {shard}, the other files are shards of {n}"),
                ))
            }
            _ => {}
        }
        if let Some(first) = &seen[shard.index] {
            return Err(Error::invalid(
                name.as_str(),
                format!("is shard {shard} again (also in {first})"),
            ));
        }
        if !complete {
            return Err(Error::invalid(
                name.as_str(),
                format!("shard {shard} is unfinished; resume it with --resume before merging"),
            ));
        }
        seen[shard.index] = Some(name.clone());
        place_units(exp, &mut slots, units, Some(shard), name)?;
    }
    let n = count.ok_or_else(|| Error::invalid("merge", "no shard records given"))?;
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(Error::invalid(
            "merge",
            format!("shard {missing}/{n} is missing; give every shard 0..{n} of the run"),
        ));
    }
    if let Some(u) = slots.iter().position(Option::is_none) {
        return Err(Error::invalid(
            "merge",
            format!("unit {u} is in no shard; the shard records are incomplete"),
        ));
    }
    let units: Vec<E::Unit> = slots.into_iter().flatten().collect();
    let total = units.len();
    Ok(exp.record(
        Header::new(E::KIND, E::SCHEMA, exp.seed()),
        Progress {
            complete: true,
            units_done: total,
            units_total: total,
        },
        None,
        units,
    ))
}
