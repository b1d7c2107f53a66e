//! The options every long run shares (`estimate`, `validate`, `plan`): where its record goes,
//! resuming, progress and shards, and what happens to the record after the run.

use crate::experiment::runner::{RunOptions, Shard};
use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Record, resume, progress and shard options.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Write the JSON record to FILE (`-` for stdout), rewritten after every finished unit.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Continue the interrupted run recorded in FILE (written back there unless --json is given).
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Run only shard I of N (units u with u mod N = I; plan's units are its trials); join the
    /// shards with `rademacher merge`.
    #[arg(long, value_name = "I/N", value_parser = super::args::shard, allow_hyphen_values = true)]
    pub shard: Option<Shard>,
}

impl RunArgs {
    /// Whether the record goes to standard output (`--json -`).
    pub fn to_stdout(&self) -> bool {
        self.json.as_deref().is_some_and(|p| p.as_os_str() == "-")
    }

    /// The file the record is written to after every unit: `--json`, else the `--resume` file;
    /// none when it goes to standard output.
    pub fn record_path(&self) -> Option<PathBuf> {
        (self.json.clone())
            .filter(|_| !self.to_stdout())
            .or_else(|| self.resume.clone())
    }

    /// Check the output path, read the record to resume from with `load`, and run `f` with the
    /// options that say where the record goes.
    pub fn run<R>(
        &self,
        load: fn(&Path) -> crate::Result<R>,
        f: impl FnOnce(&RunOptions<R>) -> crate::Result<R>,
    ) -> Result<R> {
        if let Some(p) = &self.json {
            crate::io::check_output(p)?;
        }
        let resume = match &self.resume {
            Some(p) => Some(load(p).context("--resume")?),
            None => None,
        };
        let path = self.record_path();
        Ok(f(&RunOptions {
            json: path.as_deref(),
            resume: resume.as_ref(),
            shard: self.shard,
            quiet: self.quiet,
        })?)
    }

    /// After the run: the record as JSON on standard output (`--json -`), or `table` and the
    /// path it was written to.
    pub fn finish<R: Serialize + serde::de::DeserializeOwned>(
        &self,
        record: &R,
        table: impl FnOnce(&R) -> Result<()>,
    ) -> Result<()> {
        if self.to_stdout() {
            return Ok(crate::io::print_json(record)?);
        }
        table(record)?;
        if let Some(p) = self.record_path() {
            eprintln!("wrote {}", p.display());
        }
        Ok(())
    }
}
