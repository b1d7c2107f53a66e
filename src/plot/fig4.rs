//! Figure 4 on Rock Sample: discounted return against simulations (log axis), a panel per
//! domain and size, a line per series with ± 1 SE bars, and the reference runs as black
//! triangles with their own ± 1 SE bars.

use super::{axis, draw_err, font, legend_strip, series_color, Figure, LegendEntry};
use crate::error::{Error, Result};
use crate::experiment::figures::fig4::Fig4Record;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The figure.
pub struct Fig4Figure<'a> {
    /// The summary record.
    pub record: &'a Fig4Record,
}

const PANEL_W: u32 = 620;
const LEGEND_ROW: u32 = 26;

impl Fig4Figure<'_> {
    fn panels(&self) -> Vec<String> {
        let mut v: Vec<String> = Vec::new();
        for s in &self.record.definition.series {
            if !v.contains(&s.panel()) {
                v.push(s.panel());
            }
        }
        v
    }
    fn legend_h(&self) -> u32 {
        let rows = self.record.definition.series.len().div_ceil(2) + 1;
        40 + LEGEND_ROW * rows as u32
    }
}

impl Figure for Fig4Figure<'_> {
    fn size(&self) -> (u32, u32) {
        (
            PANEL_W * self.panels().len().max(1) as u32,
            620 + self.legend_h(),
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let r = self.record;
        let def = &r.definition;
        if def.series.is_empty() {
            return Err(Error::invalid(
                "fig4 figure",
                "the definition has no series",
            ));
        }
        let trials = r.points.first().map_or(def.trials, |p| p.trials);
        let title = format!(
            "Rock Sample: discounted return against simulations (mean ± SE; {trials} trials per point{})",
            if r.complete { "" } else { "; sweep incomplete" }
        );
        let root = root.titled(&title, font(22.0)).map_err(draw_err)?;
        let (panels, legend) = root.split_vertically(root.dim_in_pixel().1 - self.legend_h());
        let sims: Vec<f64> = (r.points.iter().map(|p| p.sims as f64))
            .chain(def.sims.iter().map(|&s| s as f64))
            .collect();
        let x_lo = sims.iter().cloned().fold(f64::INFINITY, f64::min) / 1.5;
        let x_hi = sims.iter().cloned().fold(0.0, f64::max) * 1.5;
        let ys: Vec<f64> = (r.points.iter())
            .flat_map(|p| [p.mean - p.se, p.mean + p.se])
            .chain(
                def.reference
                    .iter()
                    .flat_map(|q| [q.mean - q.se, q.mean + q.se]),
            )
            .collect();
        let y_lo = ys.iter().cloned().fold(f64::INFINITY, f64::min).min(0.0);
        let y_hi = ys.iter().cloned().fold(1.0, f64::max) * 1.08;
        axis("simulations", (x_lo, x_hi), true)?;
        axis("discounted return", (y_lo, y_hi), false)?;
        let names = self.panels();
        let mut entries: Vec<LegendEntry> = Vec::new();
        for (area, name) in panels.split_evenly((1, names.len())).iter().zip(&names) {
            let mut chart = ChartBuilder::on(area)
                .caption(name, font(21.0))
                .margin(14)
                .margin_right(30)
                .x_label_area_size(52)
                .y_label_area_size(64)
                .build_cartesian_2d((x_lo..x_hi).log_scale(), y_lo..y_hi)
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc("simulations per step")
                .y_desc("discounted return")
                .x_label_formatter(&|x| format!("{x:.0}"))
                .label_style(font(15.0))
                .axis_desc_style(font(17.0))
                .light_line_style(BLACK.mix(0.05))
                .draw()
                .map_err(draw_err)?;
            let mine = (def.series.iter().enumerate()).filter(|(_, s)| s.panel() == *name);
            for (k, (i, s)) in mine.enumerate() {
                let color = series_color(k);
                let dashed = !s.reuse;
                let pts: Vec<(f64, f64, f64)> = (r.points.iter())
                    .filter(|p| p.series == i)
                    .map(|p| (p.sims as f64, p.mean, p.se))
                    .collect();
                if dashed {
                    chart
                        .draw_series(DashedLineSeries::new(
                            pts.iter().map(|p| (p.0, p.1)),
                            8,
                            5,
                            color.stroke_width(2),
                        ))
                        .map_err(draw_err)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(
                            pts.iter().map(|p| (p.0, p.1)),
                            color.stroke_width(3),
                        ))
                        .map_err(draw_err)?;
                }
                chart
                    .draw_series(pts.iter().map(|&(x, m, se)| {
                        ErrorBar::new_vertical(x, m - se, m, m + se, color.stroke_width(2), 8)
                    }))
                    .map_err(draw_err)?;
                entries.push((s.label(), color, if dashed { 2 } else { 3 }, dashed));
            }
            let refs: Vec<_> = (def.reference.iter())
                .filter(|q| {
                    def.series
                        .iter()
                        .any(|s| s.panel() == *name && s.domain == q.domain && s.size == q.size)
                })
                .collect();
            chart
                .draw_series(refs.iter().map(|q| {
                    ErrorBar::new_vertical(
                        q.sims as f64,
                        q.mean - q.se,
                        q.mean,
                        q.mean + q.se,
                        BLACK.stroke_width(2),
                        12,
                    )
                }))
                .map_err(draw_err)?;
            chart
                .draw_series(
                    refs.iter()
                        .map(|q| TriangleMarker::new((q.sims as f64, q.mean), 7, BLACK.filled())),
                )
                .map_err(draw_err)?;
        }
        entries.push((
            "reference (Silver's POMCP, legal tree): triangles; smart = preferred".into(),
            BLACK,
            2,
            false,
        ));
        legend_strip(&legend, &entries, 2)
    }
}
