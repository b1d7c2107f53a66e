//! `rademacher instance`: generate one toy instance and write it as JSON.

use super::args::{count, seed, ModelArgs};
use anyhow::Result;
use clap::Args;
use rademacher::domains::line_sense::LineSense;
use rademacher::io::write_json_atomic;
use rademacher::rng::{stream, Purpose};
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
    /// Model parameters.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Run `rademacher instance`.
pub fn run(a: InstanceArgs) -> Result<()> {
    if a.model.instance.is_some() {
        anyhow::bail!("--instance cannot be used with `instance`: it writes a new instance; use --seed and --index");
    }
    rademacher::io::check_output(&a.out)?;
    let gen = a.model.gen_params()?;
    let inst = LineSense::generate(
        &gen,
        &mut stream(a.seed, Purpose::Instance, &[a.index as u64]),
    )?;
    if a.out.as_os_str() == "-" {
        rademacher::io::print_json(&inst)?;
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
