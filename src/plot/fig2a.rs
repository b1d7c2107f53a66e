//! Figure 2a: `R_hat` against horizon; below each panel, the same with each training set's
//! estimate divided by its factor's reward range.

use super::{draw_err, font, series_color, Figure};
use crate::error::Result;
use crate::experiment::estimate::{normalised_summary, EstimateRecord};
use crate::model::partition::Partition;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Figure 2a from one record per supremum mode (either may be absent).
pub struct Fig2a<'a> {
    /// Panels: title and record.
    pub panels: Vec<(String, &'a EstimateRecord)>,
}

/// One line of a panel: the factorisation and `(H, mean, standard error)` points.
type Line = (Partition, Vec<(usize, f64, f64)>);

fn raw_lines(rec: &EstimateRecord) -> Vec<Line> {
    rec.params
        .partitions
        .iter()
        .map(|p| {
            let pts = rec
                .summary
                .iter()
                .filter(|s| &s.partition == p)
                .map(|s| (s.horizon, s.r_hat_max_mean, s.std_err))
                .collect();
            (p.clone(), pts)
        })
        .collect()
}

fn normalised_lines(rec: &EstimateRecord) -> Vec<Line> {
    let rows = normalised_summary(rec);
    rec.params
        .partitions
        .iter()
        .map(|p| {
            let pts = rows
                .iter()
                .filter(|r| &r.partition == p)
                .map(|r| (r.horizon, r.mean, r.std_err))
                .collect();
            (p.clone(), pts)
        })
        .collect()
}

fn top(lines: &[Vec<Line>]) -> f64 {
    lines
        .iter()
        .flatten()
        .flat_map(|(_, pts)| pts.iter().map(|&(_, m, se)| m + se))
        .fold(0.0, f64::max)
        * 1.08
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_desc: &str,
    lines: &[Line],
    h_max: f64,
    y_max: f64,
) -> Result<()> {
    super::axis("horizon", (-0.25, h_max + 0.25), false)?;
    super::axis(y_desc, (0.0, y_max.max(1e-9)), false)?;
    let mut chart = ChartBuilder::on(area)
        .caption(title, font(22.0))
        .margin(18)
        .x_label_area_size(56)
        .y_label_area_size(72)
        .build_cartesian_2d(-0.25..h_max + 0.25, 0.0..y_max.max(1e-9))
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("horizon H")
        .y_desc(y_desc)
        .x_labels(h_max as usize + 1)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .label_style(font(18.0))
        .axis_desc_style(font(20.0))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(draw_err)?;
    for (i, (p, pts)) in lines.iter().enumerate() {
        let color = series_color(p.len() - 1);
        // Offset the lines slightly so error bars do not overlap.
        let dx = (i as f64 - (lines.len() as f64 - 1.0) / 2.0) * 0.04;
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|&(h, m, _)| (h as f64 + dx, m)),
                color.stroke_width(3),
            ))
            .map_err(draw_err)?
            .label(format!("|C| = {} ({p})", p.len()))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
        chart
            .draw_series(pts.iter().map(|&(h, m, se)| {
                ErrorBar::new_vertical(h as f64 + dx, m - se, m, m + se, color.stroke_width(2), 10)
            }))
            .map_err(draw_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(font(17.0))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

impl Figure for Fig2a<'_> {
    fn size(&self) -> (u32, u32) {
        (700 * self.panels.len().max(1) as u32, 1180)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let raw: Vec<Vec<Line>> = self.panels.iter().map(|(_, r)| raw_lines(r)).collect();
        let norm: Vec<Vec<Line>> = self
            .panels
            .iter()
            .map(|(_, r)| normalised_lines(r))
            .collect();
        let (raw_max, norm_max) = (top(&raw), top(&norm));
        let areas = root.split_evenly((2, self.panels.len().max(1)));
        let (upper, lower) = areas.split_at(self.panels.len());
        for (j, (title, rec)) in self.panels.iter().enumerate() {
            let h_max = rec.params.horizons.iter().copied().max().unwrap_or(0) as f64;
            panel(
                &upper[j],
                title,
                "R_hat (max over factor, action)",
                &raw[j],
                h_max,
                raw_max,
            )?;
            panel(
                &lower[j],
                &format!(
                    "{}, divided by B_i",
                    title.split(" (").next().unwrap_or(title)
                ),
                "max over (i, a) of R_hat_{i,a} / B_i",
                &norm[j],
                h_max,
                norm_max,
            )?;
        }
        Ok(())
    }
}
