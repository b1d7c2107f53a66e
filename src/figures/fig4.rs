//! Figure 4 (Rock Sample, CDAP) and the scaling figure, drawn from their sweep records
//! ([`crate::experiment::sweep::fig4`]).

pub use crate::experiment::sweep::fig4::*;

use super::sweep::SweepPoint;
use super::Context;
use crate::error::Result;
use crate::experiment::sweep::paired::PointTrials;
use crate::io::Header;
use crate::plot::{render, Fig4Figure, ScalingFigure, ScalingPoint};
use std::path::PathBuf;

/// The points of sweep `name`, cheapest first, at the scale in use.
pub fn sweep_points(name: &str, ctx: &Context) -> Result<(u64, Vec<SweepPoint>)> {
    let def: Fig4Def = ctx.definition(name)?;
    check_def(name, &def)?;
    let dir = ctx.results().join(name);
    let order = points(name, &def, ctx.quick);
    let points = (order.iter())
        .map(|&(i, x)| {
            let s = &def.series[i];
            let peds = x.1.map_or(String::new(), |n| format!(", {n} pedestrians"));
            let what = format!("{name}: {}{peds} at {} simulations", s.label(), x.0);
            let trials = trials_of(&def, s, ctx.quick);
            Ok(SweepPoint {
                params: point_params(&def, s, x, trials)?,
                stem: dir.join(point_file(&def, s, x)),
                what,
            })
        })
        .collect::<Result<_>>()?;
    Ok((def.seed, points))
}

/// Rewrite sweep `name`'s summary, table and figure from the point records present (nothing
/// is run). A point's record is used if it was made from the current definition.
pub fn redraw(name: &str, ctx: &Context) -> Result<(PathBuf, PathBuf)> {
    let def: Fig4Def = ctx.definition(name)?;
    check_def(name, &def)?;
    let dir = ctx.results().join(name);
    let mut order = points(name, &def, ctx.quick);
    order.sort_by_key(|&(i, (sims, n))| (i, n, sims));
    let mut points = Vec::new();
    let mut paired_trials = Vec::new();
    let mut complete = true;
    for (i, x) in order {
        let s = &def.series[i];
        let file = format!("{}.json", point_file(&def, s, x));
        let trials = trials_of(&def, s, ctx.quick);
        let params = point_params(&def, s, x, trials)?;
        let rec = load_point(&dir.join(&file), &params, def.seed)?;
        let Some((rec, sum)) = rec.and_then(|r| r.summary.clone().map(|s| (r, s))) else {
            complete = false;
            continue;
        };
        complete &= rec.complete;
        paired_trials.push(PointTrials {
            series: i,
            sims: x.0,
            count: x.1,
            record: format!("{name}/{file}"),
            returns: (rec.trials.iter())
                .map(|t| (t.trial, t.discounted_return))
                .collect(),
        });
        points.push(Fig4Point {
            series: i,
            sims: x.0,
            pedestrians: x.1,
            record: format!("{name}/{file}"),
            trials_done: rec.units_done,
            trials,
            mean: sum.discounted_return_mean,
            se: sum.discounted_return_std_err,
            steps_mean: sum.steps_mean,
            sims_per_second_mean: sum.sims_per_second_mean,
            deprivations_total: sum.deprivations_total,
            update_seconds_per_step: sum.update_seconds_per_step_mean,
            seconds_per_step: sum.seconds_per_step_mean,
            belief_bytes: sum.belief_bytes_mean,
            z_vs_reference: None,
        });
    }
    let ceilings = ceilings(&def)?;
    let paired = match name {
        SCALING => Vec::new(),
        _ => comparisons(&def, &paired_trials, !on_pedestrians(name)),
    };
    let mut record = Fig4Record {
        header: Header::new(name, SCHEMA_VERSION, def.seed),
        definition: def,
        complete,
        points,
        ceilings,
        paired,
    };
    let z: Vec<Option<f64>> = (record.points.iter())
        .map(|p| {
            record.reference_of(p).map(|r| {
                let se = (p.se * p.se + r.se * r.se).sqrt();
                (p.mean - r.mean) / se
            })
        })
        .collect();
    for (p, z) in record.points.iter_mut().zip(z) {
        p.z_vs_reference = z;
    }
    write_summary(ctx, name, &record, &record.table())?;
    if name == SCALING {
        return render(&scaling_figure(&record), &ctx.figure_stem(name));
    }
    render(&Fig4Figure { record: &record }, &ctx.figure_stem(name))
}

/// The scaling study's figure from a CDAP sweep's summary: a line per series.
fn scaling_figure(record: &Fig4Record) -> ScalingFigure {
    let first = record.points.first();
    let title = format!(
        "Scaling with the number of pedestrians (CDAP, {} simulations per step, {} trials per point; slopes: fitted exponents)",
        first.map_or(0, |p| p.sims),
        first.map_or(0, |p| p.trials)
    );
    let lines = (record.definition.series.iter().enumerate())
        .map(|(i, s)| {
            let pts = (record.points.iter())
                .filter(|p| p.series == i)
                .filter_map(|p| {
                    p.pedestrians.map(|n| ScalingPoint {
                        objects: n,
                        seconds_per_step: p.seconds_per_step,
                        update_seconds_per_step: p.update_seconds_per_step,
                        belief_bytes: p.belief_bytes,
                    })
                })
                .collect();
            (s.label(), pts)
        })
        .collect();
    ScalingFigure {
        title,
        x_desc: "pedestrians".into(),
        lines,
    }
}
