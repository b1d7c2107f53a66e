//! Figure 4 on Multi-Object Search and its scaling figure, drawn from their sweep records
//! ([`crate::experiment::sweep::mos`]).

pub use crate::experiment::sweep::mos::*;

use super::sweep::SweepPoint;
use super::Context;
use crate::error::Result;
use crate::experiment::sweep::fig4::{load_point, write_summary};
use crate::experiment::sweep::paired::PointTrials;
use crate::io::Header;
use crate::plot::{render, MosFigure, ScalingFigure, ScalingPoint};
use crate::stats::mean_se;
use std::path::PathBuf;

/// The points of sweep `name`, fewest objects first, at the scale in use.
pub fn sweep_points(name: &str, ctx: &Context) -> Result<(u64, Vec<SweepPoint>)> {
    let def: MosDef = ctx.definition(name)?;
    check_def(name, &def)?;
    let dir = ctx.results().join(name);
    let (_, objects, maps, _, _) = scale(&def, ctx.quick);
    let mut points = Vec::new();
    for &n in objects {
        for c in &def.conditions {
            for map in maps {
                points.push(SweepPoint {
                    params: point_params(&def, c, n, map, ctx.quick)?,
                    stem: dir.join(point_file(c, n, map)),
                    what: format!("{name}: {} with {n} objects on {map}", c.label),
                });
            }
        }
    }
    Ok((def.seed, points))
}

/// Rewrite the summary, table and figure from the point records present (nothing is run).
pub fn redraw(name: &str, ctx: &Context) -> Result<(PathBuf, PathBuf)> {
    let def: MosDef = ctx.definition(name)?;
    check_def(name, &def)?;
    let dir = ctx.results().join(name);
    let (per_map, objects, maps, _, _) = scale(&def, ctx.quick);
    let mut points = Vec::new();
    let mut trials_of = Vec::new();
    let mut complete = true;
    for (ci, c) in def.conditions.iter().enumerate() {
        for &n in objects {
            let (mut rows, mut keyed) = (Vec::new(), Vec::new());
            let (mut steps, mut secs, mut update, mut bytes) = (0.0, 0.0, 0.0, 0.0);
            for (mi, map) in maps.iter().enumerate() {
                let params = point_params(&def, c, n, map, ctx.quick)?;
                let file = dir.join(format!("{}.json", point_file(c, n, map)));
                let Some(rec) = load_point(&file, &params, def.seed)? else {
                    complete = false;
                    continue;
                };
                complete &= rec.complete;
                let (m, se) = mean_se(rec.trials.iter().map(|t| t.undiscounted_return));
                if !rec.trials.is_empty() {
                    rows.push((map.clone(), m, se, rec.trials.len()));
                }
                // Trial t on map m is keyed (m, t): it shares its start state with trial t of
                // every other condition on that map.
                keyed.extend(
                    (rec.trials.iter()).map(|t| (mi * PAIR_KEY + t.trial, t.undiscounted_return)),
                );
                steps += rec.trials.iter().map(|t| t.steps as f64).sum::<f64>();
                secs += rec.trials.iter().map(|t| t.seconds_per_step).sum::<f64>();
                update += (rec.trials.iter())
                    .map(|t| t.update_seconds / t.steps.max(1) as f64)
                    .sum::<f64>();
                bytes += rec
                    .trials
                    .iter()
                    .map(|t| t.belief_bytes as f64)
                    .sum::<f64>();
            }
            if keyed.is_empty() {
                continue;
            }
            let (mean, se) = mean_se(keyed.iter().map(|&(_, r)| r));
            let k = keyed.len() as f64;
            points.push(MosPoint {
                condition: ci,
                objects: n,
                trials_done: keyed.len(),
                trials: per_map * maps.len(),
                mean,
                se,
                steps_mean: steps / k,
                seconds_per_step: secs / k,
                update_seconds_per_step: update / k,
                belief_bytes: bytes / k,
                per_map: rows,
            });
            trials_of.push(PointTrials {
                series: ci,
                sims: def.sims,
                count: Some(n),
                record: format!("{}-n{n}", c.stem),
                returns: keyed,
            });
        }
    }
    let paired = if name == SCALING {
        Vec::new()
    } else {
        against_first(&def, &trials_of)
    };
    let record = MosRecord {
        header: Header::new(name, SCHEMA_VERSION, def.seed),
        definition: def,
        complete,
        points,
        paired,
    };
    write_summary(ctx, name, &record, &record.table())?;
    if name == SCALING {
        return render(&scaling_figure(&record), &ctx.figure_stem(name));
    }
    render(&MosFigure { record: &record }, &ctx.figure_stem(name))
}

/// The MOS scaling study's figure: a line per condition.
fn scaling_figure(record: &MosRecord) -> ScalingFigure {
    let first = record.points.first();
    let title = format!(
        "Scaling with the number of objects (MOS, {} simulations per step, {} trials per point; slopes: fitted exponents)",
        record.definition.sims,
        first.map_or(0, |p| p.trials)
    );
    let lines = (record.definition.conditions.iter().enumerate())
        .map(|(i, c)| {
            let pts = (record.points.iter().filter(|p| p.condition == i))
                .map(|p| ScalingPoint {
                    objects: p.objects,
                    seconds_per_step: p.seconds_per_step,
                    update_seconds_per_step: p.update_seconds_per_step,
                    belief_bytes: p.belief_bytes,
                })
                .collect();
            (c.label.clone(), pts)
        })
        .collect();
    ScalingFigure {
        title,
        x_desc: "objects".into(),
        lines,
    }
}
