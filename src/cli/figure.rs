//! `rademacher figure`: run a figure's experiment from its definition and draw it.

use crate::figures::{find, names, Context, Figure, ALL};
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `rademacher figure`.
#[derive(Debug, Args)]
pub struct FigureArgs {
    /// fig2a, fig2a-equal, fig2b, fig2c, bound, validate, planner-error, or all (those seven,
    /// run, then every long figure below redrawn from its records, never run);
    /// or fig4-rocksample, fig4-rocksample-time, fig4-cdap, fig4-cdap-time, scaling, fig4-mos, fig4-mos-time, scaling-mos, mos-ucb, mos-ucb-pomcp (hours at full
    /// scale; `all` only redraws them).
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
    /// fig4-rocksample, fig4-rocksample-time, fig4-cdap, fig4-cdap-time, scaling, fig4-mos, fig4-mos-time, scaling-mos, mos-ucb, mos-ucb-pomcp: redraw the summary, table and figure from the point records
    /// present, running nothing.
    #[arg(long)]
    pub no_run: bool,
    /// Run only shard I of N of the figure's sweeps, and draw nothing. Every sweep shards: fig2a,
    /// fig2a-equal and validate by their units, and each Figure 4 definition, equal-time
    /// panel, scaling study and UCB scan by its points' trials, numbered across the points so
    /// that the shards are balanced by cost (`all`: every sweep of the paper). The records go
    /// beside the results as `NAME.shard-I-of-N.json`; `rademacher merge --figure NAME
    /// --shards N` joins them all, then `figure NAME` draws without running (the book,
    /// "Long runs: resume, shards and a cluster").
    #[arg(long, value_name = "I/N", value_parser = super::args::shard, allow_hyphen_values = true)]
    pub shard: Option<crate::experiment::runner::Shard>,
    /// With --shard: print the shard's units (each point's trials) and their estimated cost in
    /// one core's hours (measured where a record of the point holds trials, else modelled),
    /// and run nothing.
    #[arg(long, requires = "shard")]
    pub dry_run: bool,
}

/// Run `rademacher figure`.
pub fn run(a: FigureArgs) -> Result<()> {
    let all = a.name == "all";
    let figures: Vec<&dyn Figure> = if all && a.shard.is_some() {
        // Under --shard, `all` is every sweep of the paper, the long ones too.
        ALL.iter().copied().filter(|f| f.shards()).collect()
    } else if all {
        ALL.iter().copied().filter(|f| !f.long()).collect()
    } else {
        vec![find(&a.name).map_err(|_| {
            anyhow::anyhow!(
                "figure '{}' is unknown: allowed {}, all, {}",
                a.name,
                names(|f| !f.long()).join(", "),
                names(|f| f.long()).join(", ")
            )
        })?]
    };
    if !a.from.is_empty() && all {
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
    if let Some(shard) = a.shard {
        if !a.from.is_empty() {
            bail!("--shard runs a sweep; --from only redraws: give one of them");
        }
        if a.dry_run {
            for f in &figures {
                let lines = f.shard_plan(&ctx, shard)?;
                for (k, line) in lines.iter().enumerate() {
                    if k == 0 {
                        out!("{}: {line}", f.name());
                    } else {
                        out!("{line}");
                    }
                }
            }
            return Ok(());
        }
        for f in figures.iter().filter(|f| !all || f.shards()) {
            for file in f.run_shard(&ctx)? {
                eprintln!("{}: wrote {}", f.name(), file.display());
            }
        }
        return Ok(());
    }
    // Every drawing's place checked before any figure runs: a folder that cannot take them is
    // refused in one line, not after the work.
    let long = if all { names(|f| f.long()) } else { Vec::new() };
    for name in figures.iter().map(|f| f.name()).chain(long) {
        let stem = ctx.figure_stem(name);
        for ext in ["png", "svg"] {
            crate::io::check_output(&stem.with_extension(ext))?;
        }
    }
    for f in &figures {
        let t = std::time::Instant::now();
        let (png, svg) = if a.no_run {
            f.redraw(&ctx)?
        } else if a.from.is_empty() {
            f.make(&ctx)?
        } else {
            f.redraw_from(&a.from, &ctx)?
        };
        eprintln!(
            "{}: wrote {} and {} ({:.1} s)",
            f.name(),
            png.display(),
            svg.display(),
            t.elapsed().as_secs_f64()
        );
    }
    if all && a.from.is_empty() {
        redraw_long_figures(&ctx)?;
    }
    Ok(())
}

/// `figure all`'s second part: every hours-long figure redrawn from the records present, never
/// run. Each line says how to rerun it and what its points cost when they were recorded.
fn redraw_long_figures(ctx: &Context) -> Result<()> {
    for name in names(|f| f.long()) {
        let summary = ctx.results().join(format!("{name}.json"));
        if !summary.exists() && !ctx.results().join(name).is_dir() {
            eprintln!(
                "{name}: no records here; `rademacher figure {name}` runs it (hours at full scale)"
            );
            continue;
        }
        let (png, svg) = find(name)?.redraw(ctx)?;
        eprintln!(
            "{name}: redrawn from its records into {} and {}; rerun with `rademacher figure {name}` ({})",
            png.display(),
            svg.display(),
            recorded_cost(&summary)
        );
    }
    Ok(())
}

/// What a long figure's points cost when recorded: the sum over points of trials x steps x
/// (planning + update seconds per step), in one core's hours.
fn recorded_cost(summary: &std::path::Path) -> String {
    let Ok(v) = crate::io::read_json::<serde_json::Value>(summary, "a figure summary") else {
        return "its cost is not recorded".into();
    };
    let seconds: f64 = v["points"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|p| {
            let f = |k: &str| p[k].as_f64().unwrap_or(0.0);
            f("trials_done")
                * f("steps_mean")
                * (f("seconds_per_step") + f("update_seconds_per_step"))
        })
        .sum();
    let cost = if seconds >= 3600.0 {
        format!("{:.1} hours", seconds / 3600.0)
    } else {
        match (seconds / 60.0).ceil() {
            m if m <= 1.0 => "1 minute".into(),
            m => format!("{m:.0} minutes"),
        }
    };
    format!("about {cost} of one core's planning when recorded; the run skips finished points")
}
