//! # The sweeps behind the long figures
//!
//! A sweep is a definition file (`analysis/NAME.json`), one result file per point and a
//! record that gathers them: Figure 4's Rock Sample, CDAP and scaling sweeps ([`fig4`]) and
//! the Multi-Object Search sweeps ([`mos`]), with their paired comparisons ([`paired`]).
//! [`Context`] says where definitions, results and figures live and how to run; the figures
//! layer (`crate::figures`) draws from the records these write.

pub mod fig4;
pub mod mos;
pub mod paired;

use crate::error::{Error, Result};
use crate::experiment::runner::Shard;
use crate::io::read_json;
use crate::model::partition::Partition;
use crate::planner::despot::{DespotLower, DespotParams};
use crate::planner::fv::{FvBackup, FvParams};
use crate::planner::{Deprivation, Filter, PlannerKind, SearchParams};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A line's own search settings, each in place of the sweep's default when given. A Figure 4
/// series and a MOS condition both embed it (flattened, so a definition writes the fields
/// beside the line's others).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LineSearch {
    /// POMCP: perturbed particles added per planning cycle (default: the reference's sims/16).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transforms: Option<usize>,
    /// POMCP: tries per wanted transform (default: the reference's 1000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform_attempts: Option<usize>,
    /// UCB1 constant for this line (default: the definition's `ucb`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ucb: Option<f64>,
    /// POMCP's deprivation rule (default: our rescue, which every committed point ran under).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_deprivation: Option<Deprivation>,
    /// POMCP's belief filter (default: the reference's exact one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<Filter>,
    /// A DESPOT line's parameters (default: the reference's, `K = 500`, `xi = 0.95`,
    /// `lambda = 0`); only for the DESPOT planners.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub despot: Option<DespotParams>,
    /// An FV-POMCP line's factors and backup (default: every object apart, each factor its
    /// own reward); only for FV-POMCP.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fv: Option<FvLine>,
}

/// A sweep line's FV-POMCP factors: the objects in consecutive groups of about `group` (the
/// `ceil(n / group)` groups of the canonical partition, as equal as can be, so one setting
/// serves every object count), each of weight 1, backed up by `backup`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FvLine {
    /// Objects per factor, at least 1 (1: every object apart).
    #[serde(default = "one")]
    pub group: usize,
    /// What each factor tree backs up.
    #[serde(default)]
    pub backup: FvBackup,
}

fn one() -> usize {
    1
}

impl Default for FvLine {
    fn default() -> Self {
        Self {
            group: 1,
            backup: FvBackup::Factor,
        }
    }
}

impl FvLine {
    /// FV-POMCP's parameters over `objects` objects.
    pub fn params(&self, objects: usize) -> Result<FvParams> {
        if self.group == 0 {
            return Err(Error::range("fv group", 0, "at least 1 object per factor"));
        }
        let factors = objects.div_ceil(self.group);
        FvParams::new(&Partition::canonical(objects, factors)?, None, self.backup)
    }
}

impl LineSearch {
    /// Set these on `search` for a line of `planner`, with `ucb` the definition's constant, on
    /// a domain of `objects` objects (`None`: not object-factored). An FV-POMCP line on a
    /// domain without objects, or FV settings on another planner's line, is refused.
    pub fn apply(
        &self,
        search: &mut SearchParams,
        ucb: f64,
        planner: PlannerKind,
        objects: Option<usize>,
    ) -> Result<()> {
        search.ucb = self.ucb.unwrap_or(ucb);
        search.transforms = self.transforms;
        search.transform_attempts = self.transform_attempts;
        // Every committed sweep point ran under our rescue from deprivation; a line opts in
        // to the reference's rule with "on_deprivation": "reference".
        search.on_deprivation = self.on_deprivation.unwrap_or(Deprivation::Rescue);
        search.filter = self.filter.unwrap_or_default();
        // A line that names DESPOT's parameters for another planner is refused by the run
        // (`PlannerKind::check_params`).
        // Every committed DESPOT point ran the rollout lower bound (ours), the default then; a
        // line opts in to the reference's trivial bound with "despot": {..., "lower": "trivial"}.
        search.despot = match (planner.is_despot(), self.despot) {
            (true, d) => Some(d.unwrap_or(DespotParams {
                lower: DespotLower::Rollout,
                ..DespotParams::default()
            })),
            (false, d) => d,
        };
        search.fv = match (planner, self.fv, objects) {
            (PlannerKind::FvPomcp, line, Some(n)) => Some(line.unwrap_or_default().params(n)?),
            (PlannerKind::FvPomcp, _, None) => {
                return Err(Error::invalid(
                    "planner",
                    "FV-POMCP needs an object-factored domain",
                ))
            }
            (p, Some(_), _) => {
                return Err(Error::invalid(
                    "fv",
                    format!("applies to fv-pomcp lines, not {}", p.name()),
                ))
            }
            (_, None, _) => None,
        };
        Ok(())
    }

    /// The stem part of an FV-POMCP line's settings other than the defaults: `-g` objects per
    /// factor, `-global` for the global backup (nothing for the other planners).
    pub fn fv_stem(&self) -> String {
        let Some(f) = self.fv else {
            return String::new();
        };
        let group = if f.group == 1 {
            String::new()
        } else {
            format!("-g{}", f.group)
        };
        match f.backup {
            FvBackup::Factor => group,
            FvBackup::Global => group + "-global",
        }
    }

    /// The label part of an FV-POMCP line's factors and backup: `, every object apart` or
    /// `, factors of 2`, then `, global backup` where it backs up the global return (nothing
    /// for the other planners).
    pub fn fv_label(&self, planner: PlannerKind) -> String {
        if planner != PlannerKind::FvPomcp {
            return String::new();
        }
        let f = self.fv.unwrap_or_default();
        let mut out = match f.group {
            1 => ", every object apart".to_string(),
            g => format!(", factors of {g}"),
        };
        if f.backup == FvBackup::Global {
            out += ", global backup";
        }
        out
    }

    /// The stem part of a line's DESPOT settings other than the reference's: `-k` scenarios,
    /// `-xi`, `-l` lambda (nothing for the other planners).
    pub fn despot_stem(&self) -> String {
        let (Some(d), base) = (self.despot, DespotParams::default()) else {
            return String::new();
        };
        let mut out = String::new();
        if d.scenarios != base.scenarios {
            out += &format!("-k{}", d.scenarios);
        }
        if d.xi != base.xi {
            out += &format!("-xi{}", d.xi);
        }
        if d.lambda != base.lambda {
            out += &format!("-l{}", d.lambda);
        }
        if d.lower == DespotLower::Trivial {
            out += "-trivial";
        }
        out
    }

    /// A line's planner as a label names it: AR-DESPOT for DESPOT with `lambda > 0`.
    pub fn planner_name(&self, planner: PlannerKind) -> &'static str {
        planner.name_with(self.despot)
    }
}

/// Where definitions, results and figures live, and how to run.
#[derive(Debug, Clone)]
pub struct Context {
    /// Folder of the definition files.
    pub analysis: PathBuf,
    /// Folder of the rendered figures.
    pub figures: PathBuf,
    /// Reduced scale.
    pub quick: bool,
    /// Recompute even when an up-to-date result exists.
    pub force: bool,
    /// No progress bars.
    pub quiet: bool,
    /// Run only this shard of each sweep (into `NAME.shard-I-of-N.json`), and draw nothing.
    pub shard: Option<Shard>,
    /// Draw a `--from` record that is a shard or an unfinished run, labelled partial.
    pub allow_partial: bool,
}

impl Context {
    /// The result folder (`analysis/results`, or `analysis/results/quick`).
    pub fn results(&self) -> PathBuf {
        let r = self.analysis.join("results");
        if self.quick {
            r.join("quick")
        } else {
            r
        }
    }

    /// The figure stem (`figures/NAME`, or `figures/quick/NAME`).
    pub fn figure_stem(&self, name: &str) -> PathBuf {
        if self.quick {
            self.figures.join("quick").join(name)
        } else {
            self.figures.join(name)
        }
    }

    /// The result file `NAME.json` of a sweep, or `NAME.shard-I-of-N.json` under `--shard`.
    pub fn sweep_result(&self, name: &str) -> PathBuf {
        self.results().join(match self.shard {
            Some(s) => format!("{name}.shard-{}-of-{}.json", s.index, s.count),
            None => format!("{name}.json"),
        })
    }

    /// The definition file of figure `name`, `analysis/NAME.json`.
    pub fn definition<T: DeserializeOwned>(&self, name: &str) -> Result<T> {
        let path = self.analysis.join(format!("{name}.json"));
        read_json(&path, &format!("the definition of figure {name}"))
    }
}

/// Refuse a definition file whose `figure` field names another figure than the one asked.
pub fn check_name(name: &str, got: &str) -> Result<()> {
    if name != got {
        return Err(Error::invalid(
            format!("analysis/{name}.json"),
            format!("its \"figure\" field says '{got}'"),
        ));
    }
    Ok(())
}

/// The trials a point holds, as a table cell: `done`, or `done of total` while it is short.
pub(crate) fn done_of(done: usize, total: usize) -> String {
    if done < total {
        format!("{done} of {total}")
    } else {
        done.to_string()
    }
}
