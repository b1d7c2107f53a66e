//! The validation figure: deviation quantiles against `n` with the bound curves.

use super::{draw_err, font, log_log_chart, positive_range, series_color, Figure};
use crate::bound::joint::JointForm;
use crate::error::{Error, Result};
use crate::experiment::validate::{ValidateRecord, ValidateRow, Variant};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The validation figure, a panel per factorisation.
#[derive(Debug)]
pub struct ValidateFigure<'a> {
    /// The record.
    pub record: &'a ValidateRecord,
}

type Series = (&'static str, fn(&ValidateRow) -> f64, RGBColor, u32, bool);

const JOINT: RGBColor = RGBColor(120, 120, 120);

/// A joint form's mean bound in a row.
fn coverage(row: &ValidateRow, form: JointForm) -> f64 {
    row.joint
        .coverage_of(Variant::Joint(form))
        .map_or(f64::NAN, |c| c.bound_mean)
}

const LEGEND_H: u32 = 110;

impl Figure for ValidateFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let p = self.record.params.partitions.len().max(1);
        let cols = if p > 1 { 2 } else { 1 };
        let rows = p.div_ceil(cols);
        (760 * cols as u32, 80 + 560 * rows as u32 + LEGEND_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let r = self.record;
        if r.rows.is_empty() {
            return Err(Error::invalid("validate figure", "the record has no rows"));
        }
        let title = format!(
            "Exact deviation of M_C's trees vs Theorem 1's variants (H = {}, {} trials, delta = {})",
            r.params.horizon, r.params.trials, r.params.delta
        );
        let root = root.titled(&title, font(24.0)).map_err(draw_err)?;
        let (panels, legend) = root.split_vertically(root.dim_in_pixel().1 - LEGEND_H);
        let p = r.params.partitions.len().max(1);
        let cols = if p > 1 { 2 } else { 1 };
        let areas = panels.split_evenly((p.div_ceil(cols), cols));
        let series: [Series; 9] = [
            (
                "mean joint deviation (Theorem 1's left side)",
                |x| x.joint.deviation_mean,
                BLACK,
                3,
                false,
            ),
            (
                "95th percentile of the joint deviation",
                |x| x.joint.deviation_p95,
                BLACK,
                2,
                true,
            ),
            (
                "mean per-factor deviation D",
                |x| x.deviation_mean,
                JOINT,
                3,
                false,
            ),
            (
                "Eq. (7) (not valid)",
                |x| x.bounds.paper.total,
                series_color(0),
                3,
                false,
            ),
            (
                "Eq. (7), horizon-H range (not valid)",
                |x| x.bounds.paper_finite.total,
                series_color(1),
                3,
                false,
            ),
            (
                "per-factor (not valid)",
                |x| x.bounds.per_factor.total,
                series_color(2),
                3,
                false,
            ),
            (
                "joint, worst range (valid)",
                |x| coverage(x, JointForm::WorstRange),
                series_color(3),
                3,
                true,
            ),
            (
                "joint, class range (valid)",
                |x| coverage(x, JointForm::ClassRange),
                series_color(4),
                3,
                true,
            ),
            (
                "joint, Bernstein (valid)",
                |x| coverage(x, JointForm::Bernstein),
                series_color(5),
                4,
                false,
            ),
        ];
        let n_range = positive_range(r.rows.iter().map(|x| x.n as f64));
        let y_range = positive_range(
            r.rows
                .iter()
                .flat_map(|row| series.iter().map(|(_, f, ..)| f(row)).collect::<Vec<_>>()),
        );
        for (part, area) in r.params.partitions.iter().zip(&areas) {
            let rows: Vec<&ValidateRow> = r.rows.iter().filter(|x| &x.partition == part).collect();
            let caption = format!("|C| = {} ({part})", part.len());
            let mut chart = log_log_chart(
                area,
                Some(&caption),
                n_range,
                y_range,
                ("samples n", "deviation / bound"),
            )?;
            for (i, (_, f, color, width, dashed)) in series.iter().enumerate() {
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .map(|x| (x.n as f64, f(x)))
                    .filter(|p| p.1 > 0.0)
                    .collect();
                let style = color.stroke_width(*width);
                if *dashed {
                    chart
                        .draw_series(DashedLineSeries::new(pts.clone(), 7, 5, style))
                        .map_err(draw_err)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), style))
                        .map_err(draw_err)?;
                }
                if i == 0 {
                    // The mean deviation, measured at each n.
                    chart
                        .draw_series(pts.iter().map(|p| Circle::new(*p, 4, BLACK.filled())))
                        .map_err(draw_err)?;
                }
            }
        }
        let entries: Vec<super::LegendEntry> = series
            .iter()
            .map(|(name, _, c, w, dashed)| (name.to_string(), *c, *w, *dashed))
            .collect();
        super::legend_strip(&legend, &entries, 3)?;
        Ok(())
    }
}
