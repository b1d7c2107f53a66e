//! # Joining shard records
//!
//! [`merge_files`] reads the shard records of one run (estimate, validate or plan), joins them
//! with [`runner::merge`] into the record the unsharded run writes, and writes it. `rademacher
//! merge FILE...` and `rademacher merge --figure NAME --shards N` (every point of a sweep) both
//! come here.

use crate::error::{Error, Result};
use crate::experiment::estimate::{self, EstimateRun};
use crate::experiment::plan::{self, PlanRecord, PlanRun};
use crate::experiment::runner::{self, Experiment};
use crate::experiment::validate::{self, ValidateRun};
use crate::io::{read_header, write_json_atomic};
use serde::Serialize;
use std::path::{Path, PathBuf};

fn join<E: Experiment>(
    files: &[PathBuf],
    load: impl Fn(&Path) -> Result<E::Record>,
    of_record: impl Fn(&E::Record) -> Result<E>,
) -> Result<E::Record> {
    let recs = files
        .iter()
        .map(|p| Ok((p.display().to_string(), load(p)?)))
        .collect::<Result<Vec<_>>>()?;
    let first = recs
        .first()
        .ok_or_else(|| Error::invalid("merge", "no shard records given"))?;
    let exp = of_record(&first.1)?;
    runner::merge(&exp, &recs)
}

fn write<T: Serialize + serde::de::DeserializeOwned>(path: &Path, rec: &T) -> Result<()> {
    if path.as_os_str() == "-" {
        crate::io::print_json(rec)
    } else {
        write_json_atomic(path, rec)
    }
}

/// The run a plan shard record belongs to. A `.pomdp` path is as the run was given it,
/// relative to the folder it ran in: where that is not this folder, it is looked for beside
/// the shard record (`beside`). The file's digest still decides, and the merged record keeps
/// the path as given.
fn plan_run(rec: &PlanRecord, beside: &Path) -> Result<PlanRun> {
    let mut domain = rec.params.domain.clone();
    if let crate::domains::spec::PlanDomain::Pomdp(spec) = &mut domain {
        let given = Path::new(&spec.file);
        if given.is_relative() && !given.exists() && beside.join(given).exists() {
            spec.file = beside.join(given).display().to_string();
        }
    }
    let model = domain.build(rec.params.gamma, rec.header.seed)?;
    PlanRun::with_model(&rec.params, rec.header.seed, model)
}

/// Join the shard records `files` (every shard `0..N` of one run, in any order) and write the
/// unsharded run's record to `out` (`-`: standard output). Nothing is written on a refusal.
pub fn merge_files(files: &[PathBuf], out: &Path) -> Result<()> {
    crate::io::check_output(out)?;
    let first = files
        .first()
        .ok_or_else(|| Error::invalid("merge", "no shard records given"))?;
    let kind = read_header(first)?.kind;
    match kind.as_str() {
        "estimate" => write(
            out,
            &join(files, estimate::load_record, EstimateRun::of_record)?,
        ),
        "validate" => write(
            out,
            &join(files, validate::load_record, ValidateRun::of_record)?,
        ),
        "plan" => {
            let beside = first.parent().map(Path::to_path_buf).unwrap_or_default();
            let merged = join(files, plan::load_record, |r| plan_run(r, &beside))?;
            write(out, &merged)
        }
        other => Err(Error::invalid(
            format!("file {}", first.display()),
            format!("holds a '{other}' record: allowed estimate, validate or plan shards"),
        )),
    }
}
