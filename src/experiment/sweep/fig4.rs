//! # Figure 4's planner sweeps: Rock Sample against simulations, CDAP against pedestrians
//!
//! `analysis/NAME.json` (`fig4-rocksample`, `fig4-cdap`) defines a grid: every *series*
//! (domain and size, planner, tree and rollout knowledge, tree reuse) at every simulation
//! budget, and for CDAP at every pedestrian count, is a *point*: one `rademacher plan` run of
//! `trials` episodes, written to `results/NAME/<point>.json` after every finished trial
//! (resumable, shardable). Points run cheapest first (budget, then pedestrians), so an
//! interrupted sweep has its small points done.
//!
//! After every finished point the summary record `results/NAME.json`, the markdown table
//! `results/NAME.md` and the figure are rewritten from the point records. Rock Sample's figure
//! has a panel per domain and size with simulations on x; CDAP's a panel per budget with
//! pedestrians on x. A point's reference (Silver's POMCP, mean ± SE over its runs, from
//! the definition) is matched by domain, size, rollout and budget, and compared with the
//! combined standard error `sqrt(SE1^2 + SE2^2)`.

use super::paired::{self, Paired, PointTrials};
use super::{check_name, Context};
use crate::domains::rock_ceiling::full_information_ceiling;
use crate::domains::rock_sample::RockSample;
use crate::error::{Error, Result};
use crate::experiment::plan::{self, CdapSpec, PlanDomain, PlanParams, PlanRecord};
use crate::experiment::runner::RunOptions;
use crate::io::{read_json, write_json_atomic, Header};
use crate::planner::{Budget, Deprivation, Filter, Knowledge, PlannerKind, Rollout, SearchParams};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The Rock Sample sweep's name, its definition's stem and its results' stem.
pub const NAME: &str = "fig4-rocksample";
/// The CDAP sweep's name.
pub const CDAP: &str = "fig4-cdap";
/// The scaling study's name: CDAP against pedestrians, drawn as times and memory.
pub const SCALING: &str = "scaling";
/// CDAP at equal decision time per step (`"budget": "ms"`).
pub const CDAP_TIME: &str = "fig4-cdap-time";
/// The sweeps.
pub const SWEEPS: [&str; 4] = [NAME, CDAP, SCALING, CDAP_TIME];

/// Whether a sweep's x axis is the number of pedestrians.
pub fn on_pedestrians(name: &str) -> bool {
    name == CDAP || name == SCALING || name == CDAP_TIME
}

/// Schema version of the summary record.
pub const SCHEMA_VERSION: u32 = 1;

/// One line of the figure: everything of a plan run but the budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Series {
    /// `rocksample`, `joint-rocksample` or `cdap`.
    pub domain: PlanDomain,
    /// Rock Sample's grid side and rocks (absent for CDAP).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<(usize, usize)>,
    /// The planner.
    pub planner: PlannerKind,
    /// Tree knowledge.
    pub tree: Knowledge,
    /// Rollout knowledge.
    pub rollout: Rollout,
    /// Keep the subtree under the real step (false: the reference's fresh tree every step).
    pub reuse: bool,
    /// UCB1 constant for this line (default: the definition's `ucb`); named in the stem and
    /// the label when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ucb: Option<f64>,
    /// POMCP's deprivation rule for this line (default: our rescue, which every committed
    /// point ran under); `reference` adds `-ref` to the stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_deprivation: Option<Deprivation>,
    /// POMCP's belief filter for this line (default: the reference's exact one); the
    /// weighted filter adds `-weighted` to the stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<Filter>,
}

/// The stem suffix of a POMCP line's belief: `-ref` for the reference's deprivation rule,
/// `-weighted` for the weighted filter (nothing for the rescue and the exact filter, the
/// committed points' settings).
pub fn belief_stem(rule: Option<Deprivation>, filter: Option<Filter>) -> String {
    let rule = match rule {
        Some(Deprivation::Reference) => "-ref",
        _ => "",
    };
    let filter = match filter {
        Some(Filter::Weighted { .. }) => "-weighted",
        _ => "",
    };
    format!("{filter}{rule}")
}

/// The label part of a POMCP line's belief: `, weighted filter` for that filter, then the
/// deprivation rule, `, reference rule` or `, rescue` (a line that names none ran under the
/// rescue); nothing for OO-POMCP, whose exact belief uses neither.
pub fn belief_label(
    planner: PlannerKind,
    rule: Option<Deprivation>,
    filter: Option<Filter>,
) -> String {
    if planner != PlannerKind::Pomcp {
        return String::new();
    }
    let mut out = String::new();
    if let Some(Filter::Weighted { .. }) = filter {
        out += ", weighted filter";
    }
    out += match rule {
        Some(Deprivation::Reference) => ", reference rule",
        _ => ", rescue",
    };
    out
}

impl Series {
    /// `rs11-11-pomcp-legal-reuse`, and the like.
    pub fn stem(&self) -> String {
        let planner = match self.planner {
            PlannerKind::Pomcp => "pomcp",
            PlannerKind::OoPomcp => "oo-pomcp",
        };
        let k = |t: &str| t.to_string();
        let tree = match self.tree {
            Knowledge::Legal => String::new(),
            Knowledge::Pure => k("-tree-pure"),
            Knowledge::Smart => k("-tree-smart"),
        };
        let ucb = self.ucb.map_or(String::new(), |c| format!("-c{c}"));
        let rule = belief_stem(self.on_deprivation, self.filter);
        format!(
            "{}-{planner}-{}{tree}-{}{ucb}{rule}",
            self.domain_stem(),
            rollout_name(self.rollout),
            if self.reuse { "reuse" } else { "noreuse" }
        )
    }

    fn domain_stem(&self) -> String {
        let (m, n) = self.size.unwrap_or_default();
        match self.domain {
            PlanDomain::JointRocksample => format!("jrs{m}-{n}"),
            PlanDomain::Rocksample => format!("rs{m}-{n}"),
            PlanDomain::Cdap => "cdap".into(),
            PlanDomain::Mos => "mos".into(),
            PlanDomain::Tiger => "tiger".into(),
        }
    }

    /// A label for legends and tables.
    pub fn label(&self) -> String {
        format!(
            "{} {}, {}",
            self.panel(),
            self.planner.name(),
            self.settings()
        )
    }

    /// The knowledge, reuse and UCB part of the label, e.g. `legal rollout, no reuse` or
    /// `smart rollout, c = 5` (the constant only where the line sets its own).
    pub fn settings(&self) -> String {
        format!(
            "{} rollout{}{}{}",
            rollout_name(self.rollout),
            if self.reuse { "" } else { ", no reuse" },
            self.ucb.map_or(String::new(), |c| format!(", c = {c}")),
            belief_label(self.planner, self.on_deprivation, self.filter)
        )
    }

    /// The domain and size, e.g. `RS(11,11)`.
    pub fn panel(&self) -> String {
        let (m, n) = self.size.unwrap_or_default();
        match self.domain {
            PlanDomain::JointRocksample => format!("Joint RS({m},{n})"),
            PlanDomain::Rocksample => format!("RS({m},{n})"),
            PlanDomain::Cdap => "CDAP".into(),
            PlanDomain::Mos => "MOS".into(),
            PlanDomain::Tiger => "Tiger".into(),
        }
    }
}

/// The short name of a rollout knowledge level, as point files spell it.
pub fn rollout_name(r: Rollout) -> &'static str {
    match r {
        Rollout::Pure => "pure",
        Rollout::Legal => "legal",
        Rollout::Smart => "smart",
        Rollout::HiddenState => "hidden-state",
    }
}

/// A reference point: Silver's POMCP, as published in the issue that asked for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Domain.
    pub domain: PlanDomain,
    /// Grid side and rocks.
    pub size: (usize, usize),
    /// Rollout knowledge (`smart` is the reference's preferred actions).
    pub rollout: Rollout,
    /// Simulations per step.
    pub sims: u64,
    /// Mean discounted return.
    pub mean: f64,
    /// Its standard error.
    pub se: f64,
    /// Runs behind it.
    pub runs: usize,
}

/// What a definition's `sims` count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BudgetUnit {
    /// Simulations per step (the default).
    #[default]
    Sims,
    /// Milliseconds of decision time per step: `plan --time-ms`, the belief update charged
    /// to it ([`Budget::Time`]). POMCP then holds [`crate::planner::TIMED_PARTICLES`]
    /// particles.
    Ms,
}

impl BudgetUnit {
    fn is_sims(&self) -> bool {
        *self == BudgetUnit::Sims
    }

    /// `1000 sims` or `50 ms`.
    pub fn show(&self, x: u64) -> String {
        match self {
            BudgetUnit::Sims => format!("{x} sims"),
            BudgetUnit::Ms => format!("{x} ms"),
        }
    }

    /// The long form, for panel titles: `1000 simulations` or `50 ms per step`.
    pub fn long(&self, x: u64) -> String {
        match self {
            BudgetUnit::Sims => format!("{x} simulations"),
            BudgetUnit::Ms => format!("{x} ms per step"),
        }
    }
}

/// The reduced scale for `--quick`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig4Quick {
    /// Trials per point.
    pub trials: usize,
    /// Budgets.
    pub sims: Vec<u64>,
    /// CDAP: pedestrian counts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pedestrians: Vec<usize>,
}

/// The definition, `analysis/fig4-rocksample.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig4Def {
    /// Always `fig4-rocksample`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed.
    pub seed: u64,
    /// Trials per point.
    pub trials: usize,
    /// Budgets, in simulations per step, or under `"budget": "ms"` in milliseconds.
    pub sims: Vec<u64>,
    /// What `sims` counts (default: simulations).
    #[serde(default, skip_serializing_if = "BudgetUnit::is_sims")]
    pub budget: BudgetUnit,
    /// CDAP: pedestrian counts (x axis); empty for Rock Sample.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pedestrians: Vec<usize>,
    /// CDAP: sensor noise `(base, slope)` (default the standard 0.5, 0.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<(f64, f64)>,
    /// Discount.
    pub gamma: f64,
    /// UCB1 constant (the reference's: the reward range, 20).
    pub ucb: f64,
    /// Horizon accuracy (the depth and the episode length are `ceil(ln acc / ln gamma)`).
    pub accuracy: f64,
    /// The lines.
    pub series: Vec<Series>,
    /// The reference points.
    #[serde(default)]
    pub reference: Vec<Reference>,
    /// The reduced scale.
    pub quick: Fig4Quick,
}

/// One point of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig4Point {
    /// Its series (an index into the definition's).
    pub series: usize,
    /// Simulations per step.
    pub sims: u64,
    /// CDAP: pedestrians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pedestrians: Option<usize>,
    /// The point's plan record, relative to the results folder.
    pub record: String,
    /// Trials finished, of `trials`.
    pub trials_done: usize,
    /// Trials wanted.
    pub trials: usize,
    /// Mean discounted return over the finished trials.
    pub mean: f64,
    /// Its standard error.
    pub se: f64,
    /// Mean episode length.
    pub steps_mean: f64,
    /// Mean simulations per second (a measurement, over both threads' trials).
    pub sims_per_second_mean: f64,
    /// POMCP's deprivation events over all trials.
    pub deprivations_total: usize,
    /// Mean belief-update time per real step (a measurement).
    #[serde(default)]
    pub update_seconds_per_step: f64,
    /// Mean planning time per real step (a measurement).
    #[serde(default)]
    pub seconds_per_step: f64,
    /// Mean of the belief's largest memory, in bytes.
    #[serde(default)]
    pub belief_bytes: f64,
    /// The matching reference, if any: `(mean - reference) / combined SE`.
    pub z_vs_reference: Option<f64>,
}

impl Fig4Point {
    /// The mean decision time per real step: planning plus the belief update.
    pub fn decision_seconds(&self) -> f64 {
        self.seconds_per_step + self.update_seconds_per_step
    }
}

/// The summary record, `results/fig4-rocksample.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig4Record {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The definition it was made from.
    pub definition: Fig4Def,
    /// Whether every point has all its trials.
    pub complete: bool,
    /// The points run so far (at least one trial), in series then budget order.
    pub points: Vec<Fig4Point>,
    /// Rock Sample: each panel's full-information ceiling (exact; no policy beats it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ceilings: Vec<Ceiling>,
    /// Paired differences between points: OO-POMCP against POMCP, and (against simulations)
    /// each budget against the one before and the largest against the smallest.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub paired: Vec<Paired>,
}

/// A Rock Sample panel's full-information ceiling: the best expected discounted return of an
/// agent told the rocks, over the episode length ([`crate::domains::rock_ceiling`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ceiling {
    /// The panel, e.g. `Joint RS(11,11)`.
    pub panel: String,
    /// Steps per episode it is computed over.
    pub horizon: usize,
    /// The ceiling.
    pub value: f64,
}

/// The ceilings of the definition's Rock Sample panels, in panel order. Joint RS shares its
/// layout and its ceiling with RS of the same size (checks are worth nothing to an agent told
/// the rocks), so each size and horizon is computed once.
pub fn ceilings(def: &Fig4Def) -> Result<Vec<Ceiling>> {
    let mut out: Vec<Ceiling> = Vec::new();
    let mut done: Vec<((usize, usize), usize, f64)> = Vec::new();
    for s in &def.series {
        let (PlanDomain::Rocksample | PlanDomain::JointRocksample, Some(size)) = (s.domain, s.size)
        else {
            continue;
        };
        if out.iter().any(|c| c.panel == s.panel()) {
            continue;
        }
        let horizon = point_params(def, s, (1, None), 1).steps;
        let value = match done.iter().find(|d| (d.0, d.1) == (size, horizon)) {
            Some(d) => d.2,
            None => {
                let mut rs = RockSample::new(size.0, size.1, false, def.seed)?;
                rs.set_gamma(def.gamma)?;
                let v = full_information_ceiling(&rs, horizon)?;
                done.push((size, horizon, v));
                v
            }
        };
        out.push(Ceiling {
            panel: s.panel(),
            horizon,
            value,
        });
    }
    Ok(out)
}

impl Fig4Record {
    /// The reference matching a point, if the definition has one.
    pub fn reference_of(&self, p: &Fig4Point) -> Option<&Reference> {
        let s = &self.definition.series[p.series];
        self.definition.reference.iter().find(|r| {
            r.domain == s.domain
                && Some(r.size) == s.size
                && r.rollout == s.rollout
                && r.sims == p.sims
        })
    }

    /// A sweep against pedestrians: a table per budget, a row per count, a column per series,
    /// and beside them, for each POMCP line that has an OO-POMCP twin, the paired OO-POMCP -
    /// POMCP z and the ratio of their decision times per step (planning plus update) (`None`
    /// for other sweeps). A point short of its trials says how many it has.
    pub fn pivot(&self) -> Option<String> {
        let def = &self.definition;
        if def.pedestrians.is_empty() {
            return None;
        }
        let point = |i: usize, sims: u64, n: usize| {
            (self.points.iter())
                .find(|p| p.series == i && p.sims == sims && p.pedestrians == Some(n))
        };
        // POMCP's belief in a word: rescue, reference, weighted (under the reference rule).
        let short = |s: &Series| match (s.filter, s.on_deprivation) {
            (Some(Filter::Weighted { .. }), Some(Deprivation::Reference)) => "weighted",
            (Some(Filter::Weighted { .. }), _) => "weighted, rescue",
            (_, Some(Deprivation::Reference)) => "reference",
            _ => "rescue",
        };
        let name = |s: &Series| match s.planner {
            PlannerKind::Pomcp => format!("POMCP ({})", short(s)),
            p => p.name().to_string(),
        };
        // (POMCP line, its OO-POMCP twin) pairs.
        let twins: Vec<(usize, usize)> = (0..def.series.len())
            .flat_map(|i| (0..def.series.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| pomcp_twin(&def.series[i], &def.series[j]))
            .collect();
        // The budgets and counts of the points present (a quick run's are not the
        // definition's), in the definition's order when none are.
        let present = |f: fn(&Fig4Point) -> Option<u64>, all: Vec<u64>| {
            let mut v: Vec<u64> = self.points.iter().filter_map(f).collect();
            v.sort_unstable();
            v.dedup();
            if v.is_empty() {
                all
            } else {
                v
            }
        };
        let budgets = present(|p| Some(p.sims), def.sims.clone());
        let counts = present(
            |p| p.pedestrians.map(|n| n as u64),
            def.pedestrians.iter().map(|&n| n as u64).collect(),
        );
        let mut out = String::new();
        for &sims in &budgets {
            let mut head = format!("{} per step\n\n| pedestrians |", def.budget.show(sims));
            let mut rule = String::from("|---|");
            for s in &def.series {
                head += &format!(" {} |", name(s));
                rule += "---|";
            }
            for &(i, _) in &twins {
                head += &format!(" z, {0} | time, {0} / OO |", short(&def.series[i]));
                rule += "---|---|";
            }
            out += &format!("{head}\n{rule}\n");
            for n in counts.iter().map(|&n| n as usize) {
                out += &format!("| {n} |");
                for i in 0..def.series.len() {
                    out += &match point(i, sims, n) {
                        None => " - |".to_string(),
                        Some(p) if p.trials_done < p.trials => {
                            format!(
                                " {:.1} ± {:.1} ({} of {}) |",
                                p.mean, p.se, p.trials_done, p.trials
                            )
                        }
                        Some(p) => format!(" {:.1} ± {:.1} |", p.mean, p.se),
                    };
                }
                for &(i, j) in &twins {
                    let z = point(i, sims, n).zip(point(j, sims, n)).and_then(|(a, b)| {
                        (self.paired.iter())
                            .find(|c| c.a == a.record && c.b == b.record)
                            .and_then(|c| c.z)
                    });
                    out += &z.map_or(" - |".into(), |z| format!(" {z:+.1} |"));
                    let ratio = point(i, sims, n)
                        .zip(point(j, sims, n))
                        .map(|(a, b)| a.decision_seconds() / b.decision_seconds())
                        .filter(|r| r.is_finite());
                    out += &ratio.map_or(" - |".into(), |r| format!(" {r:.2} |"));
                }
                out += "\n";
            }
            out += "\n";
        }
        Some(out)
    }

    /// The markdown table of the points, a row per point (after the pivot, for a sweep
    /// against pedestrians).
    pub fn table(&self) -> String {
        let mut out = self.pivot().map_or(String::new(), |p| p + "\n");
        out += &String::from(
            "| series | budget | trials | discounted return | reference | z (combined SE) | steps | sims/s | ms per step (planning + update) | deprivations |\n|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for p in &self.points {
            let s = &self.definition.series[p.series];
            let reference = self
                .reference_of(p)
                .map_or("-".to_string(), |r| format!("{:.2} ± {:.2}", r.mean, r.se));
            let z = p.z_vs_reference.map_or("-".into(), |z| format!("{z:+.1}"));
            let peds = p
                .pedestrians
                .map_or(String::new(), |n| format!(", pedestrians = {n}"));
            out += &format!(
                "| {}{peds} | {} | {}{} | {:.2} ± {:.2} | {reference} | {z} | {:.1} | {:.0} | {:.2} + {:.2} | {} |\n",
                s.label(),
                self.definition.budget.show(p.sims),
                p.trials_done,
                if p.trials_done < p.trials {
                    format!(" of {}", p.trials)
                } else {
                    String::new()
                },
                p.mean,
                p.se,
                p.steps_mean,
                p.sims_per_second_mean,
                1e3 * p.seconds_per_step,
                1e3 * p.update_seconds_per_step,
                p.deprivations_total
            );
        }
        if !self.ceilings.is_empty() {
            let each: Vec<String> = (self.ceilings.iter())
                .map(|c| format!("{} {:.2} ({} steps)", c.panel, c.value, c.horizon))
                .collect();
            out += &format!(
                "\nFull-information ceilings (exact expected return of an agent told the rocks; no policy beats them): {}.\n",
                each.join(", ")
            );
        }
        if !self.paired.is_empty() {
            out += &paired::table(&self.paired, 2);
        }
        out
    }
}

/// The plan parameters of one point (`pedestrians` for CDAP).
pub fn point_params(
    def: &Fig4Def,
    s: &Series,
    (sims, pedestrians): At,
    trials: usize,
) -> PlanParams {
    let mut search = SearchParams::new(match def.budget {
        BudgetUnit::Sims => Budget::Sims(sims),
        BudgetUnit::Ms => Budget::Time(std::time::Duration::from_millis(sims)),
    });
    search.ucb = s.ucb.unwrap_or(def.ucb);
    search.accuracy = def.accuracy;
    search.tree = s.tree;
    search.rollout = s.rollout;
    search.reuse = s.reuse;
    // Every committed Figure 4 point ran under our rescue from deprivation; a series opts in
    // to the reference's rule with "on_deprivation": "reference".
    search.on_deprivation = s.on_deprivation.unwrap_or(Deprivation::Rescue);
    search.filter = s.filter.unwrap_or_default();
    let (noise_base, noise_slope) = def.noise.unwrap_or((0.5, 0.1));
    PlanParams {
        domain: s.domain,
        size: s.size,
        cdap: pedestrians.map(|pedestrians| CdapSpec {
            pedestrians,
            noise_base,
            noise_slope,
        }),
        mos: None,
        baseline: None,
        gamma: def.gamma,
        planner: s.planner,
        steps: search.depth_limit(def.gamma),
        search,
        trials,
    }
}

/// Check a Figure 4 definition before any point runs (one line naming the bad field).
pub fn check_def(name: &str, def: &Fig4Def) -> Result<()> {
    check_name(name, &def.figure)?;
    let file = format!("analysis/{name}.json");
    if def.series.is_empty() || def.sims.is_empty() {
        return Err(Error::invalid(
            file,
            "needs at least one series and one budget",
        ));
    }
    let cdap = on_pedestrians(name);
    for s in &def.series {
        let ok = match s.domain {
            PlanDomain::Rocksample | PlanDomain::JointRocksample => !cdap && s.size.is_some(),
            PlanDomain::Cdap => cdap && s.size.is_none(),
            PlanDomain::Tiger | PlanDomain::Mos => false,
        };
        if !ok {
            return Err(Error::invalid(
                file,
                format!(
                    "series '{}' does not belong here: allowed {}",
                    s.stem(),
                    if cdap {
                        "cdap series without a size"
                    } else {
                        "rocksample or joint-rocksample series with a size"
                    }
                ),
            ));
        }
    }
    if cdap == def.pedestrians.is_empty() {
        return Err(Error::invalid(
            file,
            "lists pedestrian counts if and only if it is the CDAP sweep",
        ));
    }
    Ok(())
}

/// Where a point is: simulations, and pedestrians for CDAP.
pub type At = (u64, Option<usize>);

/// A sweep's points in run order (cheapest first): `(series, (sims, pedestrians))`.
pub fn points(name: &str, def: &Fig4Def, quick: bool) -> (usize, Vec<(usize, At)>) {
    let (trials, budgets, peds) = if quick {
        (def.quick.trials, &def.quick.sims, &def.quick.pedestrians)
    } else {
        (def.trials, &def.sims, &def.pedestrians)
    };
    let peds: Vec<Option<usize>> = if on_pedestrians(name) {
        peds.iter().map(|&n| Some(n)).collect()
    } else {
        vec![None]
    };
    let mut out = Vec::new();
    for &sims in budgets {
        for &n in &peds {
            out.extend((0..def.series.len()).map(|i| (i, (sims, n))));
        }
    }
    (trials, out)
}

/// The result file of one point: series stem, budget and, for CDAP, pedestrians.
pub fn point_file(def: &Fig4Def, s: &Series, (sims, peds): At) -> String {
    let unit = match def.budget {
        BudgetUnit::Sims => "",
        BudgetUnit::Ms => "ms",
    };
    match peds {
        Some(n) => format!("{}-{sims}{unit}-n{n}", s.stem()),
        None => format!("{}-{sims}{unit}", s.stem()),
    }
}

/// A point record's file name: `STEM.json`, or `STEM.shard-I-of-N.json` under `--shard`.
pub(crate) fn point_record_name(stem: &str, ctx: &Context) -> String {
    match ctx.shard {
        Some(sh) => format!("{stem}.shard-{}-of-{}.json", sh.index, sh.count),
        None => format!("{stem}.json"),
    }
}

/// Run (or resume, or reuse) one point's plan record at `path`: a finished record made from
/// `params` and `seed` (and this shard) is kept, an unfinished one resumed, one with fewer
/// trials but otherwise the same grown (so raising a definition's `trials` keeps the trials
/// done), anything else rerun (always under `--force`). `what` is said before a run unless
/// quiet.
pub(crate) fn run_point(
    params: &PlanParams,
    seed: u64,
    path: &std::path::Path,
    ctx: &Context,
    what: &str,
) -> Result<PathBuf> {
    let previous = if !ctx.force && path.exists() {
        plan::load_record(path)
            .ok()
            .filter(|r| r.params.grows_to(params) && r.header.seed == seed && r.shard == ctx.shard)
    } else {
        None
    };
    if (previous.as_ref()).is_none_or(|r| r.params != *params || !r.complete) {
        if !ctx.quiet {
            eprintln!("{what}");
        }
        plan::run(
            params,
            seed,
            &RunOptions {
                json: Some(path),
                resume: previous.as_ref(),
                shard: ctx.shard,
                quiet: ctx.quiet,
            },
        )?;
    }
    Ok(path.to_path_buf())
}

/// A whole-run point record at `path` made from `params` and `seed`, if there is one.
pub(crate) fn load_point(
    path: &std::path::Path,
    params: &PlanParams,
    seed: u64,
) -> Option<PlanRecord> {
    path.exists()
        .then(|| plan::load_record(path).ok())
        .flatten()
        .filter(|r| r.params == *params && r.header.seed == seed && r.shard.is_none())
}

/// Write a sweep's summary record `results/NAME.json` (atomically) and its markdown table
/// `results/NAME.md`.
pub(crate) fn write_summary<R: Serialize + serde::de::DeserializeOwned>(
    ctx: &Context,
    name: &str,
    record: &R,
    table: &str,
) -> Result<()> {
    write_json_atomic(&ctx.results().join(format!("{name}.json")), record)?;
    let path = ctx.results().join(format!("{name}.md"));
    crate::io::write::write_bytes(&path, table.as_bytes(), true)
}

/// The least-squares slope of `ln y` on `ln x` over the points with both positive: the
/// exponent `k` of `y ~ x^k` (`None` for fewer than two such points).
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = (points.iter())
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let (mx, my) = logs
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let sxx: f64 = logs.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    let sxy: f64 = logs.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Read a summary record of sweep `name`, checking its kind and schema version.
pub fn load_record(name: &str, path: &std::path::Path) -> Result<Fig4Record> {
    let header = crate::io::read_header(path)?;
    header.expect(path, name, SCHEMA_VERSION)?;
    read_json(path, &format!("a {name} record"))
}

/// Whether `a` is a POMCP twin of the OO-POMCP series `b`: the same line in everything but
/// the planner and POMCP's belief (the deprivation rule and the filter, which OO-POMCP's
/// exact belief does not use).
pub fn pomcp_twin(a: &Series, b: &Series) -> bool {
    a.planner == PlannerKind::Pomcp
        && Series {
            planner: PlannerKind::OoPomcp,
            on_deprivation: b.on_deprivation,
            filter: b.filter,
            ..a.clone()
        } == *b
}

/// A point's place in a comparison label: the budget, and the pedestrians when there are.
pub fn at(sims: u64, peds: Option<usize>) -> String {
    match peds {
        Some(1) => format!("{sims} sims, 1 pedestrian"),
        Some(n) => format!("{sims} sims, {n} pedestrians"),
        None => format!("{sims} sims"),
    }
}

/// Every planner and budget comparison among `points` (see the module notes).
pub fn comparisons(def: &Fig4Def, points: &[PointTrials], by_budget: bool) -> Vec<Paired> {
    let mut out = Vec::new();
    let series = &def.series;
    for b in points.iter() {
        let s = &series[b.series];
        if s.planner != PlannerKind::OoPomcp {
            continue;
        }
        let twins = (points.iter())
            .filter(|a| pomcp_twin(&series[a.series], s) && (a.sims, a.count) == (b.sims, b.count));
        for a in twins {
            let pomcp = &series[a.series];
            let what = format!(
                "{}, {}, {}: OO-POMCP - POMCP{}",
                s.panel(),
                s.settings(),
                at(b.sims, b.count),
                super::fig4::belief_label(pomcp.planner, pomcp.on_deprivation, pomcp.filter)
            );
            out.extend(paired::paired(what, a, b));
        }
    }
    if !by_budget {
        return out;
    }
    for (i, s) in series.iter().enumerate() {
        let mut mine: Vec<&PointTrials> = points.iter().filter(|p| p.series == i).collect();
        mine.sort_by_key(|p| p.sims);
        let mut pairs: Vec<(&PointTrials, &PointTrials)> =
            mine.windows(2).map(|w| (w[0], w[1])).collect();
        if mine.len() > 2 {
            pairs.push((mine[0], mine[mine.len() - 1]));
        }
        for (a, b) in pairs {
            let what = format!("{}: {} - {} sims", s.label(), b.sims, a.sims);
            out.extend(paired::paired(what, a, b));
        }
    }
    out
}
