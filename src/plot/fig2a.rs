//! Figure 2a: `R_hat` against horizon; below each panel, the same with each training set's
//! estimate divided by its factor's reward range, and below that by its reward's standard
//! deviation (`crate::experiment::normalise`).

use super::{draw_err, font, series_color, Figure};
use crate::error::Result;
use crate::model::partition::Partition;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a panel: the factorisation and `(H, mean, standard error)` points.
pub type Line = (Partition, Vec<(usize, f64, f64)>);

/// Which of a column's rows.
type Pick = fn(&Fig2aColumn) -> &Vec<Line>;

/// One column of Figure 2a: a record's lines in each of its three rows.
#[derive(Debug, Clone)]
pub struct Fig2aColumn {
    /// The record's title (its supremum mode).
    pub title: String,
    /// The largest horizon.
    pub h_max: usize,
    /// `max_{i,a} R_hat_{i,a}`.
    pub raw: Vec<Line>,
    /// `max_{i,a} R_hat_{i,a} / B_i`.
    pub by_range: Vec<Line>,
    /// `max_{i,a} R_hat_{i,a} / sd_{i,a}`.
    pub by_sd: Vec<Line>,
}

/// Figure 2a from one column per supremum mode (either may be absent).
#[derive(Debug, Clone)]
pub struct Fig2a {
    /// The columns.
    pub columns: Vec<Fig2aColumn>,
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

impl Figure for Fig2a {
    fn size(&self) -> (u32, u32) {
        (700 * self.columns.len().max(1) as u32, 1740)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let rows: [(Pick, &str, &str); 3] = [
            (|c| &c.raw, "", "R_hat (max over factor, action)"),
            (
                |c| &c.by_range,
                ", divided by B_i",
                "max over (i, a) of R_hat_{i,a} / B_i",
            ),
            (
                |c| &c.by_sd,
                ", divided by sd_{i,a}",
                "max over (i, a) of R_hat_{i,a} / sd_{i,a}",
            ),
        ];
        let cols = self.columns.len().max(1);
        let areas = root.split_evenly((3, cols));
        for (r, (lines, suffix, y_desc)) in rows.iter().enumerate() {
            let all: Vec<Vec<Line>> = self.columns.iter().map(|c| lines(c).clone()).collect();
            let y_max = top(&all);
            for (j, c) in self.columns.iter().enumerate() {
                let title = if r == 0 {
                    c.title.clone()
                } else {
                    format!("{}{suffix}", c.title.split(" (").next().unwrap_or(&c.title))
                };
                panel(
                    &areas[r * cols + j],
                    &title,
                    y_desc,
                    lines(c),
                    c.h_max as f64,
                    y_max,
                )?;
            }
        }
        Ok(())
    }
}
