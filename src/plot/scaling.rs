//! The scaling study: against the number of objects (log-log), per planner, the planning time
//! per real step, the belief-update time per real step, and the belief's memory, each line
//! labelled with its fitted exponent (the slope of `ln y` on `ln n`).

use super::{draw_err, font, legend_strip, log_log_chart, positive_range, series_color};
use super::{Figure, LegendEntry};
use crate::error::{Error, Result};
use crate::experiment::sweep::fig4::log_log_slope;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One point of a line: the number of objects and the three measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalingPoint {
    /// Objects (pedestrians, MOS objects).
    pub objects: usize,
    /// Mean planning time per real step, seconds.
    pub seconds_per_step: f64,
    /// Mean belief-update time per real step, seconds.
    pub update_seconds_per_step: f64,
    /// Mean of the belief's largest memory, bytes.
    pub belief_bytes: f64,
}

/// The figure: a title, the x axis's name, and a labelled line per planner.
#[derive(Debug)]
pub struct ScalingFigure {
    /// The title.
    pub title: String,
    /// What the objects are (the x axis).
    pub x_desc: String,
    /// `(label, points)` per planner.
    pub lines: Vec<(String, Vec<ScalingPoint>)>,
}

const PANEL_W: u32 = 620;
const LEGEND_H: u32 = 120;

type Pick = fn(&ScalingPoint) -> f64;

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

impl Figure for ScalingFigure {
    fn size(&self) -> (u32, u32) {
        (PANEL_W * PANELS.len() as u32, 620 + LEGEND_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let all = || self.lines.iter().flat_map(|(_, pts)| pts.iter());
        if all().next().is_none() {
            return Err(Error::invalid("scaling figure", "the record has no points"));
        }
        let root = root.titled(&self.title, font(22.0)).map_err(draw_err)?;
        let (panels, legend) = root.split_vertically(root.dim_in_pixel().1 - LEGEND_H);
        let n_range = positive_range(all().map(|p| p.objects as f64));
        let mut entries: Vec<LegendEntry> = Vec::new();
        for (area, (caption, unit, pick)) in
            panels.split_evenly((1, PANELS.len())).iter().zip(PANELS)
        {
            let y_range = positive_range(all().map(pick));
            if !(y_range.0.is_finite() && y_range.1 > 0.0) {
                continue;
            }
            let mut chart =
                log_log_chart(area, Some(caption), n_range, y_range, (&self.x_desc, unit))?;
            for (i, (label, pts)) in self.lines.iter().enumerate() {
                let line: Vec<(f64, f64)> =
                    pts.iter().map(|p| (p.objects as f64, pick(p))).collect();
                let color = series_color(i);
                chart
                    .draw_series(LineSeries::new(line.clone(), color.stroke_width(3)))
                    .map_err(draw_err)?;
                chart
                    .draw_series(line.iter().map(|p| Circle::new(*p, 4, color.filled())))
                    .map_err(draw_err)?;
                let slope = log_log_slope(&line).map_or("-".into(), |k| format!("{k:.2}"));
                entries.push((
                    format!("{label}: {caption}, slope {slope}"),
                    color,
                    3,
                    false,
                ));
            }
        }
        legend_strip(&legend, &entries, 2)
    }
}
