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
use serde::de::DeserializeOwned;
use std::path::PathBuf;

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
