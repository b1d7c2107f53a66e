//! The calibration figure: the exceedance rate of `c x bound` against `c`, per factorisation, at
//! the validation's largest `n`, with Clopper-Pearson 95% intervals and `delta` marked. A form
//! whose curve stays at 0 down to small `c` has that much slack; a form valid at `delta` must
//! be at most `delta` (up to its interval) at `c = 1`.

use super::{draw_err, font, series_color, Figure};
use crate::error::{Error, Result};
use crate::experiment::validate::{ValidateRecord, ValidateRow, Variant};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The calibration figure of a validation record.
#[derive(Debug)]
pub struct CalibrationFigure<'a> {
    /// The record.
    pub record: &'a ValidateRecord,
}

const LEGEND_H: u32 = 110;

impl CalibrationFigure<'_> {
    /// The rows drawn: each partition's row at the largest `n`.
    fn rows(&self) -> Vec<&ValidateRow> {
        let r = self.record;
        let n = r.rows.iter().map(|x| x.n).max().unwrap_or(0);
        r.params
            .partitions
            .iter()
            .filter_map(|p| r.rows.iter().find(|x| &x.partition == p && x.n == n))
            .collect()
    }
}

impl Figure for CalibrationFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let p = self.rows().len().max(1);
        let cols = if p > 1 { 2 } else { 1 };
        (
            760 * cols as u32,
            80 + 520 * p.div_ceil(cols) as u32 + LEGEND_H,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let rows = self.rows();
        let Some(first) = rows.first() else {
            return Err(Error::invalid(
                "calibration figure",
                "the record has no rows",
            ));
        };
        let delta = self.record.params.delta;
        let title = format!(
            "Exceedance of c x bound against c (n = {}, H = {}, {} trials; dotted: delta = {delta})",
            first.n, self.record.params.horizon, self.record.params.trials
        );
        let root = root.titled(&title, font(24.0)).map_err(draw_err)?;
        let (panels, legend) = root.split_vertically(root.dim_in_pixel().1 - LEGEND_H);
        let cols = if rows.len() > 1 { 2 } else { 1 };
        let areas = panels.split_evenly((rows.len().div_ceil(cols), cols));
        let grid = &crate::experiment::validate::CALIBRATION_GRID;
        let (c_lo, c_hi) = (grid[0] * 0.8, grid[grid.len() - 1] * 1.25);
        for (row, area) in rows.iter().zip(&areas) {
            let caption = format!("|C| = {} ({})", row.factors, row.partition);
            let mut chart = ChartBuilder::on(area)
                .caption(caption, font(21.0))
                .margin(14)
                .margin_right(40)
                .x_label_area_size(52)
                .y_label_area_size(74)
                .build_cartesian_2d((c_lo..c_hi).log_scale(), -0.02..1.02)
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc("c (the bound scaled by c)")
                .y_desc("share of trials exceeded")
                .x_labels(8)
                .x_label_formatter(&|x| super::tick(*x))
                .label_style(font(15.0))
                .axis_desc_style(font(17.0))
                .light_line_style(BLACK.mix(0.05))
                .draw()
                .map_err(draw_err)?;
            chart
                .draw_series(DashedLineSeries::new(
                    [(c_lo, delta), (c_hi, delta)],
                    2,
                    4,
                    BLACK.stroke_width(2),
                ))
                .map_err(draw_err)?;
            for (i, v) in Variant::ALL.iter().enumerate() {
                let Some(cov) = row.joint.coverage_of(*v) else {
                    continue;
                };
                let color = series_color(i);
                let trials = cov.trials.max(1) as f64;
                let pts: Vec<(f64, f64)> = cov
                    .calibration
                    .grid
                    .iter()
                    .map(|&(c, k, _)| (c, k as f64 / trials))
                    .collect();
                let style = color.stroke_width(if v.valid_for_joint_class() { 3 } else { 2 });
                if v.valid_for_joint_class() {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), style))
                        .map_err(draw_err)?;
                } else {
                    chart
                        .draw_series(DashedLineSeries::new(pts.clone(), 7, 5, style))
                        .map_err(draw_err)?;
                }
                chart
                    .draw_series(cov.calibration.grid.iter().map(|&(c, _, [lo, hi])| {
                        PathElement::new(vec![(c, lo), (c, hi)], color.stroke_width(1))
                    }))
                    .map_err(draw_err)?;
            }
        }
        let entries: Vec<super::LegendEntry> = Variant::ALL
            .iter()
            .enumerate()
            .map(|(i, v)| (v.label(), series_color(i), 3, !v.valid_for_joint_class()))
            .collect();
        super::legend_strip(&legend, &entries, 3)?;
        Ok(())
    }
}
