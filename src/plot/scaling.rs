//! The scaling study: against the number of objects (log-log), per planner, the planning time
//! per real step, the belief-update time per real step, and the belief's memory, each line
//! labelled with its fitted exponent (the slope of `ln y` on `ln n`).

use super::{draw_err, font, legend_strip, log_log_chart, positive_range, series_color};
use super::{Figure, LegendEntry};
use crate::error::{Error, Result};
use crate::experiment::figures::fig4::{log_log_slope, Fig4Point, Fig4Record};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The figure.
pub struct ScalingFigure<'a> {
    /// The summary record (a CDAP sweep over pedestrians).
    pub record: &'a Fig4Record,
}

const PANEL_W: u32 = 620;
const LEGEND_H: u32 = 120;

type Pick = fn(&Fig4Point) -> f64;

const PANELS: [(&str, &str, Pick); 3] = [
    ("planning time per real step", "seconds", |p| {
        p.seconds_per_step
    }),
    ("belief update per real step", "seconds", |p| {
        p.update_seconds_per_step
    }),
    ("belief memory (largest in the episode)", "bytes", |p| {
        p.belief_bytes
    }),
];

impl Figure for ScalingFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (PANEL_W * PANELS.len() as u32, 620 + LEGEND_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let r = self.record;
        let def = &r.definition;
        let pts = |i: usize, pick: Pick| -> Vec<(f64, f64)> {
            (r.points.iter())
                .filter(|p| p.series == i)
                .filter_map(|p| p.pedestrians.map(|n| (n as f64, pick(p))))
                .collect()
        };
        if r.points.is_empty() {
            return Err(Error::invalid("scaling figure", "the record has no points"));
        }
        let sims = r.points[0].sims;
        let title = format!(
            "Scaling with the number of pedestrians (CDAP, {sims} simulations per step, {} trials per point; slopes: fitted exponents)",
            r.points[0].trials
        );
        let root = root.titled(&title, font(22.0)).map_err(draw_err)?;
        let (panels, legend) = root.split_vertically(root.dim_in_pixel().1 - LEGEND_H);
        let n_range = positive_range(
            r.points
                .iter()
                .filter_map(|p| p.pedestrians.map(|n| n as f64)),
        );
        let mut entries: Vec<LegendEntry> = Vec::new();
        for (area, (caption, unit, pick)) in
            panels.split_evenly((1, PANELS.len())).iter().zip(PANELS)
        {
            let y_range = positive_range(r.points.iter().map(pick));
            if !(y_range.0.is_finite() && y_range.1 > 0.0) {
                continue;
            }
            let mut chart =
                log_log_chart(area, Some(caption), n_range, y_range, ("pedestrians", unit))?;
            for (i, s) in def.series.iter().enumerate() {
                let line = pts(i, pick);
                let color = series_color(i);
                chart
                    .draw_series(LineSeries::new(line.clone(), color.stroke_width(3)))
                    .map_err(draw_err)?;
                chart
                    .draw_series(line.iter().map(|p| Circle::new(*p, 4, color.filled())))
                    .map_err(draw_err)?;
                let slope = log_log_slope(&line).map_or("-".into(), |k| format!("{k:.2}"));
                entries.push((
                    format!("{}: {caption}, slope {slope}", s.label()),
                    color,
                    3,
                    false,
                ));
            }
        }
        legend_strip(&legend, &entries, 2)
    }
}
