//! `rademacher figure`: run a figure's experiment from its definition and draw it.

use crate::experiment::figures::{
    fig4_mos, make, redraw, run_shard, Context, FIGURES, LONG_FIGURES, SHARDED,
};
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `rademacher figure`.
#[derive(Debug, Args)]
pub struct FigureArgs {
    /// fig2a, fig2a-equal, fig2b, fig2c, bound, validate, planner-error, or all (those seven);
    /// or fig4-rocksample, fig4-cdap, fig4-cdap-time, scaling, fig4-mos, fig4-mos-time, scaling-mos, mos-ucb, mos-ucb-pomcp (hours at full
    /// scale, never part of all).
    pub name: String,
    /// Redraw from existing result file(s) without recomputing (fig2a: sampled and/or exact).
    #[arg(long, value_name = "FILE")]
    pub from: Vec<PathBuf>,
    /// With --from: draw a record that is a shard or an unfinished run (fig2a), labelled
    /// partial in the panel title; without it such a record is refused.
    #[arg(long, requires = "from")]
    pub allow_partial: bool,
    /// A reduced scale, for a preview (results and figures go to quick/ subfolders).
    #[arg(long)]
    pub quick: bool,
    /// Recompute even when an up-to-date result exists.
    #[arg(long)]
    pub force: bool,
    /// Folder of the definitions and results.
    #[arg(long, value_name = "DIR", default_value = "analysis")]
    pub analysis: PathBuf,
    /// Folder of the figures.
    #[arg(long, value_name = "DIR", default_value = "figures")]
    pub figures: PathBuf,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// fig4-rocksample, fig4-cdap, fig4-cdap-time, scaling, fig4-mos, fig4-mos-time, scaling-mos, mos-ucb, mos-ucb-pomcp: redraw the summary, table and figure from the point records
    /// present, running nothing.
    #[arg(long)]
    pub no_run: bool,
    /// Run only shard I of N of the figure's sweeps (fig2a, fig2a-equal, validate; `all` means
    /// those three), into `NAME.shard-I-of-N.json`, and draw nothing; join the shards with
    /// `rademacher merge`, then run `figure` unsharded to draw.
    #[arg(long, value_name = "I/N", value_parser = super::args::shard, allow_hyphen_values = true)]
    pub shard: Option<crate::experiment::runner::Shard>,
}

/// Run `rademacher figure`.
pub fn run(a: FigureArgs) -> Result<()> {
    let names: Vec<&str> = match a.name.as_str() {
        "all" => FIGURES.to_vec(),
        n if FIGURES.contains(&n) || LONG_FIGURES.contains(&n) => vec![n],
        other => bail!(
            "figure '{other}' is unknown: allowed {}, all, {}",
            FIGURES.join(", "),
            LONG_FIGURES.join(", ")
        ),
    };
    let long = LONG_FIGURES.contains(&a.name.as_str());
    if !a.from.is_empty() && long {
        bail!(
            "--from does not apply to {}: it reuses every finished point record (--no-run redraws from them)",
            a.name
        );
    }
    if a.no_run && !long {
        bail!(
            "--no-run applies to {}; redraw other figures with --from FILE",
            LONG_FIGURES.join(", ")
        );
    }
    if !a.from.is_empty() && names.len() > 1 {
        bail!("--from redraws one figure; name it instead of 'all'");
    }
    let ctx = Context {
        analysis: a.analysis,
        figures: a.figures,
        quick: a.quick,
        force: a.force,
        quiet: a.quiet,
        shard: a.shard,
        allow_partial: a.allow_partial,
    };
    if a.shard.is_some() {
        if !a.from.is_empty() {
            bail!("--shard runs a sweep; --from only redraws: give one of them");
        }
        let names: Vec<&str> = if a.name == "all" {
            SHARDED.to_vec()
        } else {
            names
        };
        for name in names {
            for f in run_shard(name, &ctx)? {
                eprintln!("{name}: wrote {}", f.display());
            }
        }
        return Ok(());
    }
    for name in names {
        let t = std::time::Instant::now();
        let (png, svg) = if a.no_run && fig4_mos::SWEEPS.contains(&name) {
            fig4_mos::redraw(name, &ctx)?
        } else if a.no_run {
            crate::experiment::figures::fig4::redraw(name, &ctx)?
        } else if a.from.is_empty() {
            make(name, &ctx)?
        } else {
            redraw(name, &a.from, &ctx)?
        };
        eprintln!(
            "{name}: wrote {} and {} ({:.1} s)",
            png.display(),
            svg.display(),
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
