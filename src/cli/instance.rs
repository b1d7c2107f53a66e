//! `rademacher instance`: generate one toy instance and write it as JSON.

use super::args::{count, seed, ModelArgs};
use crate::domains::line_sense::LineSense;
use crate::io::write_json_atomic;
use crate::rng::{stream, Purpose};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `rademacher instance`.
#[derive(Debug, Args)]
pub struct InstanceArgs {
    /// Master seed; instance INDEX of a run with this seed is the one written.
    #[arg(long, default_value_t = 1, value_parser = seed)]
    pub seed: u64,
    /// Which instance of the seed's sequence (0 is the first an `estimate` run uses).
    #[arg(long, default_value_t = 0, value_parser = count, allow_negative_numbers = true)]
    pub index: usize,
    /// Output file (`-` for stdout).
    #[arg(long, value_name = "FILE", default_value = "-")]
    pub out: PathBuf,
    /// Write the instance in Cassandra's .pomdp format to FILE (`-` for stdout) instead of
    /// JSON: its joint model's reachable states, every action, the expected rewards. For
    /// SARSOP, pomdp-solve and the like.
    #[arg(long, value_name = "FILE", conflicts_with = "out")]
    pub pomdp_out: Option<PathBuf>,
    /// With --pomdp-out: write Rock Sample RS(M,N) instead of the toy (the standard layout for
    /// 7,8 and 11,11, else the one drawn from --seed).
    #[arg(long, value_name = "M,N", requires = "pomdp_out")]
    pub rocksample: Option<String>,
    /// Model parameters.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Run `rademacher instance`.
pub fn run(a: InstanceArgs) -> Result<()> {
    if a.model.instance.is_some() {
        anyhow::bail!("--instance cannot be used with `instance`: it writes a new instance; use --seed and --index");
    }
    if let Some(path) = &a.pomdp_out {
        return write_pomdp(&a, path);
    }
    crate::io::check_output(&a.out)?;
    let gen = a.model.gen_params()?;
    let inst = LineSense::generate(
        &gen,
        &mut stream(a.seed, Purpose::Instance, &[a.index as u64]),
    )?;
    if a.out.as_os_str() == "-" {
        crate::io::print_json(&inst)?;
    } else {
        write_json_atomic(&a.out, &inst)?;
        eprintln!(
            "wrote {} (n = {}, L = {}, start = {}, R_max = {:.4})",
            a.out.display(),
            inst.objects,
            inst.locations,
            inst.start,
            inst.reward_range()
        );
    }
    Ok(())
}

/// `instance --pomdp-out`: the toy instance, or RS(M,N), as a .pomdp file.
fn write_pomdp(a: &InstanceArgs, path: &std::path::Path) -> Result<()> {
    use crate::domains::pomdp_file::write;
    use crate::model::object::JointModel;
    use std::sync::Arc;
    crate::io::check_output(path)?;
    let text = match &a.rocksample {
        Some(size) => {
            let (m, n) = super::plan::parse_size(size)?;
            let rs = crate::domains::rock_sample::RockSample::new(m, n, false, a.seed)?;
            write(&JointModel::new(Arc::new(rs)))?
        }
        None => {
            let gen = a.model.gen_params()?;
            let inst = LineSense::generate(
                &gen,
                &mut stream(a.seed, Purpose::Instance, &[a.index as u64]),
            )?;
            write(&JointModel::new(Arc::new(inst)))?
        }
    };
    crate::io::write::write_bytes(path, text.as_bytes(), true)?;
    if path.as_os_str() != "-" {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
