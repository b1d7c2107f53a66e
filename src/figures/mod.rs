//! # Experiments behind the figures
//!
//! Each figure has one definition file, `analysis/NAME.json`, holding every parameter and the
//! seed. Running a figure runs its experiment, writes the result JSON under `analysis/results/`
//! and draws `figures/NAME.png` and `figures/NAME.svg` from that JSON alone.
//!
//! - A result that is complete and was made from the same definition is reused; an incomplete
//!   one (an interrupted run) is resumed; anything else is recomputed. `force` recomputes.
//! - `quick` runs the definition's reduced scale into `analysis/results/quick/` and
//!   `figures/quick/`, so a preview never overwrites the full-scale results.

pub mod fig4;
pub mod fig4_mos;
mod heatmap;

pub use heatmap::heatmap_data;

pub use crate::experiment::sweep::{check_name, Context};

use crate::domains::line_sense::{GenParams, RewardScale};
use crate::domains::spec::DomainSpec;
use crate::error::{Error, Result};
use crate::experiment::bound::{
    from_estimate, BoundParams, BoundRecord, SCHEMA_VERSION as BOUND_SCHEMA,
};
use crate::experiment::estimate::{
    self, generate_instances, EstimateParams, EstimateRecord, RunOptions, SupMode,
};
use crate::experiment::planner_error::{self, PlannerErrorParams, PlannerErrorRecord};
use crate::experiment::runner::{self};
use crate::experiment::validate::{self, ValidateParams, ValidateRecord};
use crate::io::{read_json, write_json_atomic, Header};
use crate::model::partition::Partition;
use crate::planner::PlannerKind;
use crate::plot::{
    render, BoundFigure, Fig2a, Heatmap, HeatmapData, PlannerErrorFigure, ValidateFigure,
};
use crate::policy_tree::TreeDistribution;
use crate::rademacher::SigmaMode;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

mod fig2a;
mod heatmap_figure;
mod theory;

pub use fig2a::*;
pub use heatmap_figure::*;
pub use theory::*;

/// The figures, in the order `all` makes them.
pub const FIGURES: [&str; 7] = [
    "fig2a",
    "fig2a-equal",
    "fig2b",
    "fig2c",
    "bound",
    "validate",
    "planner-error",
];

/// Figures that take hours and are made only by name, never by `all`.
pub const LONG_FIGURES: [&str; 9] = [
    fig4::NAME,
    fig4::CDAP,
    fig4::CDAP_TIME,
    fig4_mos::TIME,
    fig4::SCALING,
    fig4_mos::NAME,
    fig4_mos::SCALING,
    fig4_mos::UCB_SCAN,
    fig4_mos::UCB_SCAN_POMCP,
];

/// The figures whose sweeps shard (the others are drawn from these results, or run in
/// seconds).
pub const SHARDED: [&str; 3] = ["fig2a", "fig2a-equal", "validate"];

/// Run one shard (`ctx.shard`) of a figure's sweeps, drawing nothing; returns the result files
/// written, for `rademacher merge`.
pub fn run_shard(name: &str, ctx: &Context) -> Result<Vec<PathBuf>> {
    match name {
        "fig2a" | "fig2a-equal" => {
            fig2a_like_records(name, ctx)?;
            Ok(vec![
                ctx.sweep_result(&format!("{name}-sampled")),
                ctx.sweep_result(&format!("{name}-exact")),
            ])
        }
        "validate" => {
            validate_record(ctx)?;
            Ok(vec![ctx.sweep_result("validate")])
        }
        n if fig4::SWEEPS.contains(&n) => fig4::make(n, ctx),
        n if fig4_mos::SWEEPS.contains(&n) => fig4_mos::make(n, ctx),
        other => Err(Error::invalid(
            "--shard",
            format!(
                "figure {other} has no sweep to shard: allowed {}, {} (merge their shards, then run the rest unsharded)",
                SHARDED.join(", "),
                LONG_FIGURES.join(", ")
            ),
        )),
    }
}

/// Make one figure (its experiment, result and drawing); returns the files drawn.
pub fn make(name: &str, ctx: &Context) -> Result<(PathBuf, PathBuf)> {
    let stem = ctx.figure_stem(name);
    match name {
        "fig2a" | "fig2a-equal" => {
            use crate::experiment::normalise::{normalisation_record, normalisation_table};
            let (s, e) = fig2a_like_records(name, ctx)?;
            let tables = vec![normalisation_table(&s)?, normalisation_table(&e)?];
            let norm = normalisation_record(name, s.header.seed, tables);
            write_json_atomic(
                &ctx.results().join(format!("{name}-normalised.json")),
                &norm,
            )?;
            draw_fig2a(&[s, e], &norm.tables, &stem)
        }
        "fig2b" | "fig2c" => draw_heatmap(&heatmap_record(name, ctx)?, &stem),
        "bound" => render(
            &BoundFigure {
                record: &bound_record(ctx)?,
            },
            &stem,
        ),
        "validate" => draw_validate(&validate_record(ctx)?, &stem),
        "planner-error" => render(
            &PlannerErrorFigure {
                record: &planner_error_record(ctx)?,
            },
            &stem,
        ),
        n if fig4::SWEEPS.contains(&n) => {
            let files = fig4::make(n, ctx)?;
            Ok((files[0].clone(), files[1].clone()))
        }
        n if fig4_mos::SWEEPS.contains(&n) => {
            let files = fig4_mos::make(n, ctx)?;
            Ok((files[0].clone(), files[1].clone()))
        }
        other => Err(Error::range(
            "figure",
            other,
            format!("one of {}, all", FIGURES.join(", ")),
        )),
    }
}

/// Redraw a figure from existing result files, without computing anything.
pub fn redraw(name: &str, from: &[PathBuf], ctx: &Context) -> Result<(PathBuf, PathBuf)> {
    let stem = ctx.figure_stem(name);
    let one = || -> Result<&PathBuf> {
        match from {
            [p] => Ok(p),
            _ => Err(Error::invalid(
                "--from",
                format!("figure {name} takes one result file, {} given", from.len()),
            )),
        }
    };
    match name {
        "fig2a" | "fig2a-equal" => {
            if from.is_empty() || from.len() > 2 {
                return Err(Error::invalid(
                    "--from",
                    format!("{name} takes one or two estimate records (sampled, exact)"),
                ));
            }
            let recs = from
                .iter()
                .map(|p| {
                    let rec = estimate::load_record(p)?;
                    let exp = estimate::EstimateRun::of_record(&rec)?;
                    let what = format!("--from {}", p.display());
                    let cov = runner::check_input(&exp, &rec, &what, ctx.allow_partial)?;
                    Ok((rec, cov.partial_label()))
                })
                .collect::<Result<Vec<_>>>()?;
            draw_fig2a_labelled(&recs, &stem)
        }
        "fig2b" | "fig2c" => {
            let p = one()?;
            let header = crate::io::read_header(p)?;
            header.expect(p, "heatmap", 1)?;
            draw_heatmap(&read_json(p, "a heatmap record")?, &stem)
        }
        "bound" => {
            let p = one()?;
            let header = crate::io::read_header(p)?;
            header.expect(p, "bound", BOUND_SCHEMA)?;
            render(
                &BoundFigure {
                    record: &read_json(p, "a bound record")?,
                },
                &stem,
            )
        }
        "validate" => {
            let p = one()?;
            let rec = validate::load_record(p)?;
            let exp = validate::ValidateRun::of_record(&rec)?;
            runner::check_input(&exp, &rec, &format!("--from {}", p.display()), false)?;
            draw_validate(&rec, &stem)
        }
        "planner-error" => {
            let p = one()?;
            let header = crate::io::read_header(p)?;
            header.expect(p, "planner-error", planner_error::SCHEMA_VERSION)?;
            render(
                &PlannerErrorFigure {
                    record: &read_json(p, "a planner-error record")?,
                },
                &stem,
            )
        }
        other => Err(Error::range(
            "figure",
            other,
            format!("one of {}", FIGURES.join(", ")),
        )),
    }
}
