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
use crate::plot::{
    render, BoundFigure, Fig2a, Heatmap, HeatmapData, PlannerBiasFigure, PlannerErrorFigure,
    ValidateFigure,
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

/// The files a figure is drawn into: its PNG and its SVG.
pub type Drawn = (PathBuf, PathBuf);

/// One figure: its name, how its experiment is run and its record written, and how it is
/// drawn from records. Each figure's file implements it; [`ALL`] lists them.
pub trait Figure: Sync {
    /// The name `rademacher figure NAME` takes, also the stem of its definition
    /// (`analysis/NAME.json`), its result and its drawing.
    fn name(&self) -> &'static str;

    /// Whether a full-scale run takes hours: `figure all` then only redraws it from the
    /// records present. Default: no.
    fn long(&self) -> bool {
        false
    }

    /// Run (or reuse, or resume) its experiment from the definition, write the record, and
    /// draw it.
    fn make(&self, ctx: &Context) -> Result<Drawn>;

    /// Draw it from result files the user names (`--from`), computing nothing. Default: not
    /// offered (a long figure redraws from its own records, [`Figure::redraw`]).
    fn redraw_from(&self, _from: &[PathBuf], _ctx: &Context) -> Result<Drawn> {
        Err(Error::invalid(
            "--from",
            format!(
                "it does not apply to {}, which reuses every finished point record (--no-run redraws from them)",
                self.name()
            ),
        ))
    }

    /// Draw it from the records present under the results folder, running nothing
    /// (`--no-run`). Default: not offered.
    fn redraw(&self, _ctx: &Context) -> Result<Drawn> {
        Err(Error::invalid(
            "--no-run",
            format!(
                "it applies to {} only; redraw other figures with --from FILE",
                names(|f| f.long()).join(", ")
            ),
        ))
    }

    /// Whether its sweep runs in shards ([`Figure::run_shard`]). Default: no.
    fn shards(&self) -> bool {
        false
    }

    /// Run one shard (`ctx.shard`) of its sweep, drawing nothing; returns the result files
    /// written, for `rademacher merge`. Default: it has no sweep to shard.
    fn run_shard(&self, _ctx: &Context) -> Result<Vec<PathBuf>> {
        Err(Error::invalid(
            "--shard",
            format!(
                "figure {} has no sweep to shard: allowed {} (merge their shards, then run the rest unsharded)",
                self.name(),
                names(|f| f.shards()).join(", "),
            ),
        ))
    }
}

/// Every figure: first those `figure all` makes, in its order, then the long ones it only
/// redraws.
pub static ALL: [&dyn Figure; 18] = [
    &Fig2aFigure("fig2a"),
    &Fig2aFigure("fig2a-equal"),
    &HeatmapFigure("fig2b"),
    &HeatmapFigure("fig2c"),
    &BoundRecordFigure,
    &ValidateRecordFigure,
    &PlannerErrorRecordFigure("planner-error"),
    &PlannerErrorRecordFigure("planner-error-fv"),
    &Sweep::new(fig4::NAME, fig4::make, fig4::redraw),
    &Sweep::new(fig4::CDAP, fig4::make, fig4::redraw),
    &Sweep::new(fig4::CDAP_TIME, fig4::make, fig4::redraw),
    &Sweep::new(fig4::RS_TIME, fig4::make, fig4::redraw),
    &Sweep::new(fig4_mos::TIME, fig4_mos::make, fig4_mos::redraw),
    &Sweep::new(fig4::SCALING, fig4::make, fig4::redraw),
    &Sweep::new(fig4_mos::NAME, fig4_mos::make, fig4_mos::redraw),
    &Sweep::new(fig4_mos::SCALING, fig4_mos::make, fig4_mos::redraw),
    &Sweep::new(fig4_mos::UCB_SCAN, fig4_mos::make, fig4_mos::redraw),
    &Sweep::new(fig4_mos::UCB_SCAN_POMCP, fig4_mos::make, fig4_mos::redraw),
];

/// A sweep of plan runs as a figure (Figure 4 and its MOS, CDAP and scaling studies): hours
/// at full scale, so `figure all` only redraws it; it shards, and `--no-run` redraws it from
/// the point records present.
#[derive(Debug)]
pub struct Sweep {
    name: &'static str,
    make: fn(&str, &Context) -> Result<Vec<PathBuf>>,
    redraw: fn(&str, &Context) -> Result<Drawn>,
}

impl Sweep {
    /// The sweep `name`, run point by point by `make` and drawn by `redraw`.
    pub const fn new(
        name: &'static str,
        make: fn(&str, &Context) -> Result<Vec<PathBuf>>,
        redraw: fn(&str, &Context) -> Result<Drawn>,
    ) -> Self {
        Self { name, make, redraw }
    }
}

impl Figure for Sweep {
    fn name(&self) -> &'static str {
        self.name
    }
    fn long(&self) -> bool {
        true
    }
    fn make(&self, ctx: &Context) -> Result<Drawn> {
        let files = (self.make)(self.name, ctx)?;
        Ok((files[0].clone(), files[1].clone()))
    }
    fn redraw(&self, ctx: &Context) -> Result<Drawn> {
        (self.redraw)(self.name, ctx)
    }
    fn shards(&self) -> bool {
        true
    }
    fn run_shard(&self, ctx: &Context) -> Result<Vec<PathBuf>> {
        (self.make)(self.name, ctx)
    }
}

/// Run (or resume, or reuse) a sweep's points in order, each `(params, record file, what)`,
/// redrawing the figure with `redraw` after each; returns the figure's files, or under
/// `--shard` the shard records written (and draws nothing).
fn run_sweep(
    name: &str,
    ctx: &Context,
    seed: u64,
    points: Vec<(crate::experiment::plan::PlanParams, PathBuf, String)>,
    redraw: fn(&str, &Context) -> Result<Drawn>,
) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (params, file, what) in points {
        written.push(crate::experiment::sweep::fig4::run_point(
            &params, seed, &file, ctx, &what,
        )?);
        if ctx.shard.is_none() {
            redraw(name, ctx)?;
        }
    }
    if ctx.shard.is_some() {
        return Ok(written);
    }
    let (png, svg) = redraw(name, ctx)?;
    Ok(vec![png, svg])
}

/// The names of the figures that `keep` keeps, in [`ALL`]'s order.
pub fn names(keep: impl Fn(&dyn Figure) -> bool) -> Vec<&'static str> {
    ALL.iter().filter(|f| keep(**f)).map(|f| f.name()).collect()
}

/// The figure named `name`.
pub fn find(name: &str) -> Result<&'static dyn Figure> {
    ALL.iter()
        .copied()
        .find(|f| f.name() == name)
        .ok_or_else(|| {
            Error::range(
                "figure",
                name,
                format!(
                    "one of {}, all, {}",
                    names(|f| !f.long()).join(", "),
                    names(|f| f.long()).join(", ")
                ),
            )
        })
}

/// Make the figure named `name` ([`Figure::make`]).
pub fn make(name: &str, ctx: &Context) -> Result<Drawn> {
    find(name)?.make(ctx)
}

/// Redraw the figure named `name` from the result files `from` ([`Figure::redraw_from`]).
pub fn redraw(name: &str, from: &[PathBuf], ctx: &Context) -> Result<Drawn> {
    find(name)?.redraw_from(from, ctx)
}

/// The one result file a figure redrawn `--from` takes.
fn one<'a>(name: &str, from: &'a [PathBuf]) -> Result<&'a PathBuf> {
    match from {
        [p] => Ok(p),
        _ => Err(Error::invalid(
            "--from",
            format!("figure {name} takes one result file, {} given", from.len()),
        )),
    }
}

/// Figure 2a and its equal-scale variant: the sampled and exact estimate records.
struct Fig2aFigure(&'static str);

impl Figure for Fig2aFigure {
    fn name(&self) -> &'static str {
        self.0
    }
    fn make(&self, ctx: &Context) -> Result<Drawn> {
        use crate::experiment::normalise::{normalisation_record, normalisation_table};
        let name = self.0;
        let (s, e) = fig2a_like_records(name, ctx)?;
        let tables = vec![normalisation_table(&s)?, normalisation_table(&e)?];
        let norm = normalisation_record(name, s.header.seed, tables);
        write_json_atomic(
            &ctx.results().join(format!("{name}-normalised.json")),
            &norm,
        )?;
        draw_fig2a(&[s, e], &norm.tables, &ctx.figure_stem(name))
    }
    fn redraw_from(&self, from: &[PathBuf], ctx: &Context) -> Result<Drawn> {
        let name = self.0;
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
        draw_fig2a_labelled(&recs, &ctx.figure_stem(name))
    }
    fn shards(&self) -> bool {
        true
    }
    fn run_shard(&self, ctx: &Context) -> Result<Vec<PathBuf>> {
        let name = self.0;
        fig2a_like_records(name, ctx)?;
        Ok(vec![
            ctx.sweep_result(&format!("{name}-sampled")),
            ctx.sweep_result(&format!("{name}-exact")),
        ])
    }
}

/// Figures 2b and 2c: the heatmaps.
struct HeatmapFigure(&'static str);

impl Figure for HeatmapFigure {
    fn name(&self) -> &'static str {
        self.0
    }
    fn make(&self, ctx: &Context) -> Result<Drawn> {
        draw_heatmap(&heatmap_record(self.0, ctx)?, &ctx.figure_stem(self.0))
    }
    fn redraw_from(&self, from: &[PathBuf], ctx: &Context) -> Result<Drawn> {
        let p = one(self.0, from)?;
        crate::io::read_header(p)?.expect(p, "heatmap", 1)?;
        draw_heatmap(&read_json(p, "a heatmap record")?, &ctx.figure_stem(self.0))
    }
}

/// Theorem 1's bounds against n.
struct BoundRecordFigure;

impl Figure for BoundRecordFigure {
    fn name(&self) -> &'static str {
        "bound"
    }
    fn make(&self, ctx: &Context) -> Result<Drawn> {
        let record = bound_record(ctx)?;
        render(&BoundFigure { record: &record }, &ctx.figure_stem("bound"))
    }
    fn redraw_from(&self, from: &[PathBuf], ctx: &Context) -> Result<Drawn> {
        let p = one("bound", from)?;
        crate::io::read_header(p)?.expect(p, "bound", BOUND_SCHEMA)?;
        let record: crate::experiment::bound::BoundRecord = read_json(p, "a bound record")?;
        record.check_consistent()?;
        render(&BoundFigure { record: &record }, &ctx.figure_stem("bound"))
    }
}

/// The bounds against the exact joint deviation.
struct ValidateRecordFigure;

impl Figure for ValidateRecordFigure {
    fn name(&self) -> &'static str {
        "validate"
    }
    fn make(&self, ctx: &Context) -> Result<Drawn> {
        draw_validate(&validate_record(ctx)?, &ctx.figure_stem("validate"))
    }
    fn redraw_from(&self, from: &[PathBuf], ctx: &Context) -> Result<Drawn> {
        let p = one("validate", from)?;
        let rec = validate::load_record(p)?;
        let exp = validate::ValidateRun::of_record(&rec)?;
        runner::check_input(&exp, &rec, &format!("--from {}", p.display()), false)?;
        draw_validate(&rec, &ctx.figure_stem("validate"))
    }
    fn shards(&self) -> bool {
        true
    }
    fn run_shard(&self, ctx: &Context) -> Result<Vec<PathBuf>> {
        validate_record(ctx)?;
        Ok(vec![ctx.sweep_result("validate")])
    }
}

/// A planner's real error against the bounds (`planner-error`), or FV-POMCP's bias and
/// spread at each factor count beside POMCP's and OO-POMCP's (`planner-error-fv`).
struct PlannerErrorRecordFigure(&'static str);

impl PlannerErrorRecordFigure {
    fn draw(&self, record: &PlannerErrorRecord, ctx: &Context) -> Result<Drawn> {
        let stem = ctx.figure_stem(self.0);
        match self.0 {
            "planner-error" => render(&PlannerErrorFigure { record }, &stem),
            _ => render(&PlannerBiasFigure { record }, &stem),
        }
    }
}

impl Figure for PlannerErrorRecordFigure {
    fn name(&self) -> &'static str {
        self.0
    }
    fn make(&self, ctx: &Context) -> Result<Drawn> {
        self.draw(&planner_error_record(ctx, self.0)?, ctx)
    }
    fn redraw_from(&self, from: &[PathBuf], ctx: &Context) -> Result<Drawn> {
        let p = one(self.0, from)?;
        crate::io::read_header(p)?.expect(p, "planner-error", planner_error::SCHEMA_VERSION)?;
        self.draw(&read_json(p, "a planner-error record")?, ctx)
    }
}
