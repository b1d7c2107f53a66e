//! `rademacher merge`: join the shard records of one run into the unsharded run's record, or
//! (`--figure NAME --shards N`) every record of a figure's sharded sweeps at once.

use crate::experiment::merge::merge_files;
use crate::figures::{find, Context, ALL};
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `rademacher merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard records, every shard 0..N of one run (estimate, validate or plan), in any
    /// order.
    #[arg(
        value_name = "FILE",
        required_unless_present = "figure",
        conflicts_with = "figure"
    )]
    pub files: Vec<PathBuf>,
    /// Write the merged record to FILE (`-` for stdout).
    #[arg(long, value_name = "FILE", required_unless_present = "figure")]
    pub json: Option<PathBuf>,
    /// Join every shard record of figure NAME's sweeps (`all`: every sharded figure's), as
    /// `figure NAME --shard I/N` wrote them for I = 0..N-1, into the records the unsharded run
    /// writes, beside them; then `figure NAME` draws without running.
    #[arg(
        long,
        value_name = "NAME",
        requires = "shards",
        conflicts_with = "json"
    )]
    pub figure: Option<String>,
    /// With --figure: the N of the shards.
    #[arg(long, value_name = "N", value_parser = super::args::count)]
    pub shards: Option<usize>,
    /// With --figure: the reduced scale's records (`figure --quick`).
    #[arg(long, requires = "figure")]
    pub quick: bool,
    /// With --figure: the folder of the definitions and results.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "analysis",
        requires = "figure"
    )]
    pub analysis: PathBuf,
}

/// Run `rademacher merge`.
pub fn run(a: MergeArgs) -> Result<()> {
    let (Some(name), Some(n)) = (&a.figure, a.shards) else {
        let out = a
            .json
            .as_deref()
            .expect("clap requires --json without --figure");
        merge_files(&a.files, out)?;
        if out.as_os_str() != "-" {
            eprintln!("wrote {}", out.display());
        }
        return Ok(());
    };
    if n == 0 {
        bail!("--shards = 0 is out of range: allowed at least 1");
    }
    let ctx = Context {
        analysis: a.analysis.clone(),
        figures: PathBuf::from("figures"),
        quick: a.quick,
        force: false,
        quiet: true,
        shard: None,
        allow_partial: false,
    };
    let figures: Vec<_> = if name == "all" {
        ALL.iter().copied().filter(|f| f.shards()).collect()
    } else {
        vec![find(name)?]
    };
    for f in figures {
        let written = f.merge_shards(&ctx, n)?;
        eprintln!(
            "{}: merged {} record(s) from {n} shards",
            f.name(),
            written.len()
        );
    }
    Ok(())
}
