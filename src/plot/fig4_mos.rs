//! Figure 4 on MOS: the undiscounted return against the number of objects, a line per
//! condition (dashed for the baselines), ± 1 SE bars, every point pooled over the maps.

use super::style::{draw_line, look, marked_legend_strip, Look, Mark};
use super::{axis, draw_err, font, series_color, Figure, LegendEntry};
use crate::error::{Error, Result};
use crate::experiment::sweep::mos::MosRecord;
use crate::planner::episode::Baseline;
use crate::planner::Rollout;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The figure.
#[derive(Debug)]
pub struct MosFigure<'a> {
    /// The summary record.
    pub record: &'a MosRecord,
}

const LEGEND_ROW: u32 = 26;

impl MosFigure<'_> {
    fn legend_h(&self) -> u32 {
        40 + LEGEND_ROW * self.record.definition.conditions.len().div_ceil(2) as u32
    }
}

impl Figure for MosFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 640 + self.legend_h())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let r = self.record;
        let def = &r.definition;
        if def.conditions.is_empty() {
            return Err(Error::invalid(
                "fig4-mos figure",
                "the definition has no condition",
            ));
        }
        let trials = r.points.first().map_or(0, |p| p.trials);
        use crate::experiment::sweep::mos::UCB_SCANS;
        let what = if UCB_SCANS.contains(&def.figure.as_str()) {
            let planner = def.conditions[0].planner.name();
            format!("MOS, {planner}, UCB1 c scan, seed {}", def.seed)
        } else if def.budget == crate::experiment::sweep::fig4::BudgetUnit::Ms {
            format!("MOS at {} ms per step", def.sims)
        } else {
            "MOS".to_string()
        };
        let title = format!(
            "{what}: undiscounted return (mean ± SE, {trials} trials per point, {} maps{})",
            r.points.first().map_or(0, |p| p.per_map.len()),
            if r.complete { "" } else { "; sweep incomplete" }
        );
        let root = root.titled(&title, font(20.0)).map_err(draw_err)?;
        let (area, legend) = root.split_vertically(root.dim_in_pixel().1 - self.legend_h());
        let mut xs: Vec<f64> = r.points.iter().map(|p| p.objects as f64).collect();
        if xs.is_empty() {
            xs = def.objects.iter().map(|&n| n as f64).collect();
        }
        let x_lo = xs.iter().cloned().fold(f64::INFINITY, f64::min) - 0.5;
        let x_hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + 0.5;
        let ys: Vec<f64> = (r.points.iter())
            .flat_map(|p| [p.mean - p.se, p.mean + p.se])
            .collect();
        let y_lo = ys.iter().cloned().fold(0.0, f64::min);
        let y_hi = ys.iter().cloned().fold(1.0, f64::max);
        let pad = 0.06 * (y_hi - y_lo);
        let (y_lo, y_hi) = (y_lo - pad, y_hi + pad);
        axis("objects", (x_lo, x_hi), false)?;
        axis("return", (y_lo, y_hi), false)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(14)
            .margin_right(30)
            .x_label_area_size(52)
            .y_label_area_size(74)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("objects")
            .y_desc("undiscounted return")
            .x_labels(((x_hi - x_lo).round() as usize + 1).min(17))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .label_style(font(15.0))
            .axis_desc_style(font(17.0))
            .light_line_style(BLACK.mix(0.05))
            .draw()
            .map_err(draw_err)?;
        // The UCB scans are lines of one planner told apart by colour; Figure 4's lines take
        // their planner's look, the same in every Figure 4.
        let scan = UCB_SCANS.contains(&def.figure.as_str());
        let mut entries: Vec<(LegendEntry, Option<Look>)> = Vec::new();
        for (i, c) in def.conditions.iter().enumerate() {
            let lk = if scan {
                Look {
                    color: series_color(i),
                    mark: Mark::Circle,
                    filled: true,
                    dashed: false,
                }
            } else {
                let name = match c.baseline {
                    Some(Baseline::Known) => "Known",
                    Some(Baseline::Random) => "Random",
                    None => c.search.planner_name(c.planner),
                };
                let fresh = !c.reuse || c.planner.is_despot() || c.baseline.is_some();
                look(name, &c.label, def.rollout == Rollout::Smart, !fresh)
            };
            let pts: Vec<(f64, f64, f64)> = (r.points.iter())
                .filter(|p| p.condition == i)
                .map(|p| (p.objects as f64, p.mean, p.se))
                .collect();
            draw_line(&mut chart, &pts, lk)?;
            entries.push(((c.label.clone(), lk.color, 2, lk.dashed), Some(lk)));
        }
        marked_legend_strip(&legend, &entries, 2)
    }
}
