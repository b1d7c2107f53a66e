//! # Figure 4 on Multi-Object Search: return against the number of objects
//!
//! `analysis/fig4-mos.json` defines the conditions (OO-POMCP, POMCP with extra particles per
//! planning cycle, OO-POMCP with each noisy sensor, Known and Random), the object counts and
//! the maps. A *point* is one condition at one object count on one map: one `rademacher plan`
//! run of `trials_per_map` episodes, written to `results/fig4-mos/<point>.json` after every
//! trial (resumable, shardable). Points run fewest objects first.
//!
//! The score is the undiscounted cumulative reward, as in the paper. A condition's value at
//! an object count pools the trials of every map (mean ± SE over all of them), so each point
//! of the figure is `trials_per_map x maps` episodes. After every point the summary
//! `results/fig4-mos.json`, the table `results/fig4-mos.md` and the figure are rewritten.

use super::fig4::BudgetUnit;
use super::paired::{self, Paired, PointTrials};
use super::{check_name, LineSearch};
use crate::domains::spec::{MosSpec, PlanDomain};
use crate::error::{Error, Result};
use crate::experiment::plan::PlanParams;
use crate::io::{read_json, Header};
use crate::planner::episode::Baseline;
use crate::planner::{Budget, Knowledge, PlannerKind, Rollout, SearchParams};
use serde::{Deserialize, Serialize};

/// The sweep's name.
pub const NAME: &str = "fig4-mos";
/// The MOS scaling study's name (ours): the same machinery, drawn as times and memory.
pub const SCALING: &str = "scaling-mos";
/// The scan of the UCB1 constant behind `fig4-mos`'s (ours): a line per constant.
pub const UCB_SCAN: &str = "mos-ucb";
/// The same scan for `fig4-mos`'s POMCP line.
pub const UCB_SCAN_POMCP: &str = "mos-ucb-pomcp";
/// The UCB1 scans, drawn with the planner and the seed in the title.
pub const UCB_SCANS: [&str; 2] = [UCB_SCAN, UCB_SCAN_POMCP];
/// MOS at equal decision time per step (`"budget": "ms"`).
pub const TIME: &str = "fig4-mos-time";
/// The sweeps.
pub const SWEEPS: [&str; 5] = [NAME, SCALING, UCB_SCAN, UCB_SCAN_POMCP, TIME];
/// Schema version of the summary record.
pub const SCHEMA_VERSION: u32 = 1;

/// One line of the figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MosCondition {
    /// The legend's label.
    pub label: String,
    /// A short name for file names.
    pub stem: String,
    /// The planner (for Random: unused).
    pub planner: PlannerKind,
    /// Known or Random, if a baseline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<Baseline>,
    /// The sensor `(accuracy, sigma)`.
    pub sensor: (f64, f64),
    /// Keep the subtree under the real step (default: yes; FV-POMCP needs no).
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub reuse: bool,
    /// Its search settings, each in place of the definition's.
    #[serde(flatten)]
    pub search: LineSearch,
}

fn yes() -> bool {
    true
}

fn is_yes(b: &bool) -> bool {
    *b
}

/// True when the budget is counted in simulations (serde's default test).
pub fn is_sims(u: &BudgetUnit) -> bool {
    *u == BudgetUnit::Sims
}

/// The reduced scale for `--quick`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MosQuick {
    /// Trials per map and point.
    pub trials_per_map: usize,
    /// Object counts.
    pub objects: Vec<usize>,
    /// Maps.
    pub maps: Vec<String>,
    /// Simulations per step.
    pub sims: u64,
    /// Most steps per episode.
    pub steps: usize,
}

/// The definition, `analysis/fig4-mos.json` (or `analysis/scaling-mos.json`,
/// `analysis/mos-ucb.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MosDef {
    /// `fig4-mos`, `scaling-mos` or `mos-ucb`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed.
    pub seed: u64,
    /// Trials per map and point.
    pub trials_per_map: usize,
    /// Shipped map names or map files.
    pub maps: Vec<String>,
    /// Object counts (x axis).
    pub objects: Vec<usize>,
    /// Simulations per step, or under `"budget": "ms"` milliseconds of decision time.
    pub sims: u64,
    /// What `sims` counts (default: simulations).
    #[serde(default, skip_serializing_if = "is_sims")]
    pub budget: BudgetUnit,
    /// Most steps per episode.
    pub steps: usize,
    /// Planning discount.
    pub gamma: f64,
    /// UCB1 constant.
    pub ucb: f64,
    /// Simulation depth.
    pub max_depth: usize,
    /// Tree knowledge.
    pub tree: Knowledge,
    /// Rollout knowledge.
    pub rollout: Rollout,
    /// The lines.
    pub conditions: Vec<MosCondition>,
    /// The reduced scale.
    pub quick: MosQuick,
}

/// One point of the summary: a condition at an object count, pooled over the maps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MosPoint {
    /// The condition (an index into the definition's).
    pub condition: usize,
    /// Objects.
    pub objects: usize,
    /// Trials finished over all maps, of `trials`.
    pub trials_done: usize,
    /// Trials wanted (per map times maps).
    pub trials: usize,
    /// Mean undiscounted return over the finished trials.
    pub mean: f64,
    /// Its standard error.
    pub se: f64,
    /// Mean episode length.
    pub steps_mean: f64,
    /// Mean planning time per step (a measurement).
    pub seconds_per_step: f64,
    /// Mean belief-update time per real step (a measurement).
    #[serde(default)]
    pub update_seconds_per_step: f64,
    /// Mean of the belief's largest memory, in bytes.
    #[serde(default)]
    pub belief_bytes: f64,
    /// Per map: `(map, mean, se, trials)`.
    pub per_map: Vec<(String, f64, f64, usize)>,
}

/// The summary record, `results/fig4-mos.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MosRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The definition it was made from.
    pub definition: MosDef,
    /// Whether every point has all its trials.
    pub complete: bool,
    /// The points with at least one trial, by condition then objects.
    pub points: Vec<MosPoint>,
    /// Each condition minus the first at each object count, trial by trial (not for
    /// `scaling-mos`).
    #[serde(default)]
    pub paired: Vec<Paired>,
}

impl MosRecord {
    /// The markdown table, a row per point.
    pub fn table(&self) -> String {
        let mut out = String::from("| condition | objects | trials | return (undiscounted) | steps | ms per step (planning + update) | per map |\n|---|---|---|---|---|---|---|\n");
        for p in &self.points {
            let maps: Vec<String> = (p.per_map.iter())
                .map(|(m, mean, se, _)| format!("{m} {mean:.0} ± {se:.0}"))
                .collect();
            out += &format!(
                "| {} | {} | {} | {:.0} ± {:.0} | {:.1} | {:.2} + {:.2} | {} |\n",
                self.definition.conditions[p.condition].label,
                p.objects,
                super::done_of(p.trials_done, p.trials),
                p.mean,
                p.se,
                p.steps_mean,
                1e3 * p.seconds_per_step,
                1e3 * p.update_seconds_per_step,
                maps.join("; ")
            );
        }
        if !self.paired.is_empty() {
            out += &paired::table(&self.paired, 0);
        }
        out
    }
}

/// The scale in use: `(trials per map, objects, maps, sims, steps)`.
pub fn scale(def: &MosDef, quick: bool) -> (usize, &[usize], &[String], u64, usize) {
    if quick {
        let q = &def.quick;
        (q.trials_per_map, &q.objects, &q.maps, q.sims, q.steps)
    } else {
        (
            def.trials_per_map,
            &def.objects,
            &def.maps,
            def.sims,
            def.steps,
        )
    }
}

/// The plan parameters of one point (an error names a condition whose settings do not fit
/// its planner).
pub fn point_params(
    def: &MosDef,
    c: &MosCondition,
    objects: usize,
    map: &str,
    quick: bool,
) -> Result<PlanParams> {
    let (trials, _, _, sims, steps) = scale(def, quick);
    let mut search = SearchParams::new(match def.budget {
        BudgetUnit::Sims => Budget::Sims(sims),
        BudgetUnit::Ms => Budget::Time(std::time::Duration::from_millis(sims)),
    });
    search.max_depth = Some(def.max_depth);
    search.tree = def.tree;
    search.rollout = def.rollout;
    search.reuse = c.reuse;
    c.search
        .apply(&mut search, def.ucb, c.planner, Some(objects))?;
    Ok(PlanParams {
        domain: PlanDomain::Mos(MosSpec {
            map: map.to_string(),
            objects,
            sensor_accuracy: c.sensor.0,
            sensor_sigma: c.sensor.1,
        }),
        baseline: c.baseline,
        gamma: def.gamma,
        planner: c.planner,
        search,
        steps,
        trials,
    })
}

/// Check a MOS definition before any point runs (one line naming the bad field).
pub fn check_def(name: &str, def: &MosDef) -> Result<()> {
    check_name(name, &def.figure)?;
    let bad = |d: &str| {
        Err(Error::invalid(
            format!("analysis/{name}.json"),
            d.to_string(),
        ))
    };
    if def.conditions.is_empty() || def.objects.is_empty() || def.maps.is_empty() {
        return bad("needs at least one condition, object count and map");
    }
    let mut stems: Vec<&str> = def.conditions.iter().map(|c| c.stem.as_str()).collect();
    stems.sort_unstable();
    stems.dedup();
    if stems.len() < def.conditions.len()
        || stems.iter().any(|s| s.is_empty() || s.contains(['/', '.']))
    {
        return bad("condition stems must be distinct, non-empty, without '/' or '.'");
    }
    Ok(())
}

/// The file-name stem of a map (its path's file stem).
pub fn map_stem(map: &str) -> String {
    let name = std::path::Path::new(map)
        .file_stem()
        .map_or(map.into(), |s| s.to_string_lossy().into_owned());
    name.replace(|c: char| !c.is_ascii_alphanumeric() && c != '-', "_")
}

/// The result file of one MOS point: condition, object count and map.
pub fn point_file(c: &MosCondition, objects: usize, map: &str) -> String {
    format!("{}-n{objects}-{}", c.stem, map_stem(map))
}

/// Trial keys of different maps never meet: a map's trials are keyed `map * PAIR_KEY + t`.
pub const PAIR_KEY: usize = 1 << 32;

/// Every condition minus the first, at each object count, over the (map, trial) pairs both
/// points have; then OO-DESPOT minus its DESPOT twin (the same sensor, baseline and DESPOT
/// settings), and FV-POMCP minus its OO-POMCP twin (the same sensor, baseline, reuse and UCB
/// constant), which the first (OO-POMCP) does not answer. The undiscounted return is the
/// sweep's score.
pub fn against_first(def: &MosDef, points: &[PointTrials]) -> Vec<Paired> {
    let c = &def.conditions;
    let twin = |a: &MosCondition, b: &MosCondition| {
        let same = (a.sensor, a.baseline, a.reuse) == (b.sensor, b.baseline, b.reuse);
        match (a.planner, b.planner) {
            (PlannerKind::Despot, PlannerKind::OoDespot) => {
                same && a.search.despot == b.search.despot
            }
            // FV-POMCP against the OO-POMCP that builds its tree afresh as it does, at the same
            // UCB constant, unless that is the first condition, already paired.
            (PlannerKind::OoPomcp, PlannerKind::FvPomcp) => {
                same && a.search.ucb == b.search.ucb && !std::ptr::eq(a, &c[0])
            }
            _ => false,
        }
    };
    let mut out = Vec::new();
    let mut pair = |a: Option<&PointTrials>, b: &PointTrials| {
        let n = b.count.unwrap_or(0);
        let a = a?;
        let what = format!(
            "{n} object{}: {} - {}",
            if n == 1 { "" } else { "s" },
            c[b.series].label,
            c[a.series].label
        );
        out.extend(paired::paired(what, a, b));
        Some(())
    };
    for b in points.iter().filter(|p| p.series > 0) {
        pair(
            points.iter().find(|a| a.series == 0 && a.count == b.count),
            b,
        );
    }
    for b in points.iter() {
        let a = (points.iter()).find(|a| a.count == b.count && twin(&c[a.series], &c[b.series]));
        pair(a, b);
    }
    out
}

/// Read a summary record, checking its kind and schema version.
pub fn load_record(name: &str, path: &std::path::Path) -> Result<MosRecord> {
    let header = crate::io::read_header(path)?;
    header.expect(path, name, SCHEMA_VERSION)?;
    read_json(path, &format!("a {name} record"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn def(labels: &[&str]) -> MosDef {
        let mut d: MosDef = serde_json::from_str(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/analysis/fig4-mos.json"
            ))
            .unwrap(),
        )
        .unwrap();
        d.conditions.truncate(labels.len());
        for (c, l) in d.conditions.iter_mut().zip(labels) {
            c.label = l.to_string();
        }
        d
    }

    fn point(series: usize, n: usize, returns: &[(usize, f64)]) -> PointTrials {
        PointTrials {
            series,
            sims: 1,
            count: Some(n),
            record: format!("c{series}-n{n}"),
            returns: returns.to_vec(),
        }
    }

    /// Brute force: the pairs are matched by key within an object count, never across counts or
    /// maps, and the difference is later minus first.
    #[test]
    fn each_condition_is_paired_with_the_first_at_its_object_count() {
        let d = def(&["A", "B"]);
        let k = PAIR_KEY;
        let points = [
            point(0, 1, &[(0, 1.0), (1, 2.0), (k, 10.0), (k + 1, 20.0)]),
            point(0, 2, &[(0, 100.0), (1, 100.0)]),
            // B at 1 object lacks map 0's trial 1 and has map 1's trials, keyed apart from map 0's.
            point(1, 1, &[(0, 4.0), (k, 12.0), (k + 1, 23.0)]),
            point(1, 2, &[(0, 101.0), (1, 103.0)]),
        ];
        let rows = against_first(&d, &points);
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].what, "1 object: B - A");
        assert_eq!(rows[0].pairs, 3);
        let diffs = [3.0, 2.0, 3.0];
        let mean = diffs.iter().sum::<f64>() / 3.0;
        let var = diffs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0;
        assert!((rows[0].diff - mean).abs() < 1e-12);
        assert!((rows[0].se - (var / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(
            (rows[1].what.as_str(), rows[1].pairs),
            ("2 objects: B - A", 2)
        );
        assert!((rows[1].diff - 2.0).abs() < 1e-12);
    }

    /// OO-DESPOT is paired with its DESPOT twin as well as with the first condition, and not
    /// with a DESPOT line of other settings.
    #[test]
    fn oo_despot_is_paired_with_its_despot_twin() {
        let mut d = def(&["A", "DESPOT", "OO-DESPOT", "DESPOT K = 50"]);
        for (c, p) in d.conditions.iter_mut().zip([
            PlannerKind::OoPomcp,
            PlannerKind::Despot,
            PlannerKind::OoDespot,
            PlannerKind::Despot,
        ]) {
            c.planner = p;
            c.baseline = None;
            c.sensor = (1.0, 0.0);
            c.search = LineSearch::default();
        }
        d.conditions[3].label = "DESPOT K = 50".into();
        d.conditions[3].search.despot = Some(crate::planner::despot::DespotParams {
            scenarios: 50,
            ..Default::default()
        });
        let returns = |x: f64| [(0, x), (1, x + 1.0), (2, x + 3.0)];
        let points: Vec<PointTrials> = (0..4).map(|i| point(i, 2, &returns(i as f64))).collect();
        let rows: Vec<String> = against_first(&d, &points)
            .into_iter()
            .map(|r| r.what)
            .collect();
        assert_eq!(
            rows,
            [
                "2 objects: DESPOT - A",
                "2 objects: OO-DESPOT - A",
                "2 objects: DESPOT K = 50 - A",
                "2 objects: OO-DESPOT - DESPOT"
            ]
        );
    }
}
