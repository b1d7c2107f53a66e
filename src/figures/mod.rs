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
pub mod sweep;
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
        Err(self.no_shards())
    }

    /// Join the shard records of its sweeps that `--shard I/N` wrote for `I = 0..n-1` into the
    /// unsharded run's records; returns them. Default: it has no sweep to shard.
    fn merge_shards(&self, _ctx: &Context, _n: usize) -> Result<Vec<PathBuf>> {
        Err(self.no_shards())
    }

    /// What shard `s` of its sweeps would run, and what it would cost, as lines to print
    /// (`--dry-run`). Default: it has no sweep to shard.
    fn shard_plan(&self, _ctx: &Context, _s: runner::Shard) -> Result<Vec<String>> {
        Err(self.no_shards())
    }

    /// The refusal of a figure without sweeps to shard.
    fn no_shards(&self) -> Error {
        Error::invalid(
            "--shard",
            format!(
                "figure {} has no sweep to shard: allowed {} (merge their shards, then run the rest unsharded)",
                self.name(),
                names(|f| f.shards()).join(", "),
            ),
        )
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
    &Sweep::new(fig4::NAME, fig4::sweep_points, fig4::redraw),
    &Sweep::new(fig4::CDAP, fig4::sweep_points, fig4::redraw),
    &Sweep::new(fig4::CDAP_TIME, fig4::sweep_points, fig4::redraw),
    &Sweep::new(fig4::RS_TIME, fig4::sweep_points, fig4::redraw),
    &Sweep::new(fig4_mos::TIME, fig4_mos::sweep_points, fig4_mos::redraw),
    &Sweep::new(fig4::SCALING, fig4::sweep_points, fig4::redraw),
    &Sweep::new(fig4_mos::NAME, fig4_mos::sweep_points, fig4_mos::redraw),
    &Sweep::new(fig4_mos::SCALING, fig4_mos::sweep_points, fig4_mos::redraw),
    &Sweep::new(fig4_mos::UCB_SCAN, fig4_mos::sweep_points, fig4_mos::redraw),
    &Sweep::new(
        fig4_mos::UCB_SCAN_POMCP,
        fig4_mos::sweep_points,
        fig4_mos::redraw,
    ),
];

/// The points of a sweep, and the seed they run at.
type Points = fn(&str, &Context) -> Result<(u64, Vec<sweep::SweepPoint>)>;

/// A sweep of plan runs as a figure (Figure 4 and its MOS, CDAP and scaling studies): hours
/// at full scale, so `figure all` only redraws it; it shards ([`sweep`]), and `--no-run`
/// redraws it from the point records present.
#[derive(Debug)]
pub struct Sweep {
    name: &'static str,
    points: Points,
    redraw: fn(&str, &Context) -> Result<Drawn>,
}

impl Sweep {
    /// The sweep `name` of the points `points` gives, drawn by `redraw`.
    pub const fn new(
        name: &'static str,
        points: Points,
        redraw: fn(&str, &Context) -> Result<Drawn>,
    ) -> Self {
        Self {
            name,
            points,
            redraw,
        }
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
        let (seed, points) = (self.points)(self.name, ctx)?;
        let files = sweep::run_sweep(self.name, ctx, seed, &points, self.redraw)?;
        Ok((files[0].clone(), files[1].clone()))
    }
    fn redraw(&self, ctx: &Context) -> Result<Drawn> {
        (self.redraw)(self.name, ctx)
    }
    fn shards(&self) -> bool {
        true
    }
    fn run_shard(&self, ctx: &Context) -> Result<Vec<PathBuf>> {
        let (seed, points) = (self.points)(self.name, ctx)?;
        sweep::run_sweep(self.name, ctx, seed, &points, self.redraw)
    }
    fn merge_shards(&self, ctx: &Context, n: usize) -> Result<Vec<PathBuf>> {
        sweep::merge_shards(&(self.points)(self.name, ctx)?.1, n)
    }
    fn shard_plan(&self, ctx: &Context, s: runner::Shard) -> Result<Vec<String>> {
        let (seed, points) = (self.points)(self.name, ctx)?;
        sweep::shard_plan(&points, s, seed)
    }
}

/// Join a runner sweep's shards `0..n` (`STEM.shard-I-of-n.json` in the results folder) into
/// `STEM.json`, for each of `stems`; a missing shard is refused before anything is written.
fn merge_runner_shards(ctx: &Context, stems: &[String], n: usize) -> Result<Vec<PathBuf>> {
    let mut plan = Vec::new();
    for stem in stems {
        let files: Vec<PathBuf> = (0..n)
            .map(|i| ctx.results().join(format!("{stem}.shard-{i}-of-{n}.json")))
            .collect();
        if let Some(m) = files.iter().find(|f| !f.exists()) {
            return Err(Error::invalid(
                format!("merge of {stem}"),
                format!(
                    "{} is missing: every shard 0..{n} must have run",
                    m.display()
                ),
            ));
        }
        plan.push((files, ctx.results().join(format!("{stem}.json"))));
    }
    let mut out = Vec::new();
    for (files, to) in plan {
        crate::experiment::merge::merge_files(&files, &to)?;
        out.push(to);
    }
    Ok(out)
}

/// A runner sweep's shard: its units of each stem's run, `(stem, held, total)`.
fn runner_shard_plan(held: &[(String, usize, usize)], s: runner::Shard) -> Vec<String> {
    let mut lines = vec![format!(
        "shard {s}: {} units in all; their cost is not modelled here (these sweeps take minutes on 2 cores)",
        held.iter().map(|h| h.1).sum::<usize>()
    )];
    for (stem, mine, total) in held {
        lines.push(format!("  {stem}: {mine} of {total} units"));
    }
    lines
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
    fn merge_shards(&self, ctx: &Context, n: usize) -> Result<Vec<PathBuf>> {
        let name = self.0;
        merge_runner_shards(
            ctx,
            &[format!("{name}-sampled"), format!("{name}-exact")],
            n,
        )
    }
    fn shard_plan(&self, ctx: &Context, s: runner::Shard) -> Result<Vec<String>> {
        let name = self.0;
        let [sampled, exact] = fig2a_units(name, ctx)?;
        let held = |u: usize| (0..u).filter(|&k| s.holds(k)).count();
        Ok(runner_shard_plan(
            &[
                (format!("{name}-sampled"), held(sampled), sampled),
                (format!("{name}-exact"), held(exact), exact),
            ],
            s,
        ))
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
    fn merge_shards(&self, ctx: &Context, n: usize) -> Result<Vec<PathBuf>> {
        merge_runner_shards(ctx, &["validate".to_string()], n)
    }
    fn shard_plan(&self, ctx: &Context, s: runner::Shard) -> Result<Vec<String>> {
        let units = validate_units(ctx)?;
        let held = (0..units).filter(|&k| s.holds(k)).count();
        Ok(runner_shard_plan(&[("validate".into(), held, units)], s))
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
