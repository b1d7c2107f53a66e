//! `rademacher merge`: join the shard records of one run into the unsharded run's record.

use crate::error::Error;
use crate::experiment::estimate::{self, EstimateRun};
use crate::experiment::plan::{self, PlanRun};
use crate::experiment::runner::{merge, Experiment};
use crate::experiment::validate::{self, ValidateRun};
use crate::io::{read_header, write_json_atomic};
use anyhow::{bail, Result};
use clap::Args;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `rademacher merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard records, every shard 0..N of one run (estimate, validate or plan), in any order.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Write the merged record to FILE (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: PathBuf,
}

fn load_all<R>(
    files: &[PathBuf],
    load: impl Fn(&Path) -> crate::error::Result<R>,
) -> Result<Vec<(String, R)>> {
    files
        .iter()
        .map(|p| Ok((p.display().to_string(), load(p)?)))
        .collect()
}

fn join<E: Experiment>(
    files: &[PathBuf],
    load: impl Fn(&Path) -> crate::error::Result<E::Record>,
    of_record: impl Fn(&E::Record) -> crate::error::Result<E>,
) -> Result<E::Record>
where
    E::Record: Serialize,
{
    let recs = load_all(files, load)?;
    let exp = of_record(&recs[0].1)?;
    Ok(merge(&exp, &recs)?)
}

fn write<T: Serialize + serde::de::DeserializeOwned>(path: &Path, rec: &T) -> Result<()> {
    if path.as_os_str() == "-" {
        crate::io::print_json(rec)?;
    } else {
        write_json_atomic(path, rec)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// Run `rademacher merge`.
pub fn run(a: MergeArgs) -> Result<()> {
    crate::io::check_output(&a.json)?;
    let first = &a.files[0];
    let kind = read_header(first)?.kind;
    match kind.as_str() {
        "estimate" => write(
            &a.json,
            &join(&a.files, estimate::load_record, EstimateRun::of_record)?,
        ),
        "validate" => write(
            &a.json,
            &join(&a.files, validate::load_record, ValidateRun::of_record)?,
        ),
        "plan" => {
            // A `.pomdp` path is as the run was given it, relative to the folder it ran in:
            // where that is not this folder, it is looked for beside the first shard record.
            // The file's digest still decides, and the merged record keeps the path as given.
            let beside = first.parent().map(Path::to_path_buf).unwrap_or_default();
            let of_record = |rec: &plan::PlanRecord| {
                let mut domain = rec.params.domain.clone();
                if let crate::domains::spec::PlanDomain::Pomdp(spec) = &mut domain {
                    let given = Path::new(&spec.file);
                    if given.is_relative() && !given.exists() && beside.join(given).exists() {
                        spec.file = beside.join(given).display().to_string();
                    }
                }
                let model = domain.build(rec.params.gamma, rec.header.seed)?;
                PlanRun::with_model(&rec.params, rec.header.seed, model)
            };
            write(&a.json, &join(&a.files, plan::load_record, of_record)?)
        }
        other => bail!(Error::invalid(
            format!("file {}", first.display()),
            format!("holds a '{other}' record: allowed estimate, validate or plan shards")
        )),
    }
}
