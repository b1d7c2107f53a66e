//! The planner-error figure: per number of real steps `t`, the planners' root errors against
//! simulations, beside the bounds computed at the trials' own beliefs.

use super::{
    draw_err, font, legend_strip, log_log_chart, positive_range, series_color, Figure, LegendEntry,
};
use crate::bound::joint::JointForm;
use crate::error::{Error, Result};
use crate::experiment::planner_error::{PlannerErrorRecord, PlannerErrorRow};
use crate::planner::PlannerKind;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The planner-error figure.
#[derive(Debug)]
pub struct PlannerErrorFigure<'a> {
    /// The record.
    pub record: &'a PlannerErrorRecord,
}

const LEGEND_H: u32 = 100;
const PANEL_W: u32 = 640;

fn bernstein(x: &PlannerErrorRow) -> Option<f64> {
    x.joint.as_ref().and_then(|j| {
        j.iter()
            .find(|c| c.form == JointForm::Bernstein)
            .map(|c| c.bound_mean)
    })
}

type Pick = fn(&PlannerErrorRow) -> Option<f64>;

/// The bound lines: label, value, colour.
const BOUNDS: [(&str, Pick, usize); 3] = [
    (
        "Eq. (7), horizon-H range (not valid)",
        |x| Some(x.bounds.paper_finite.total),
        1,
    ),
    (
        "per-factor (not valid)",
        |x| Some(x.bounds.per_factor.total),
        2,
    ),
    ("joint, Bernstein (valid for n-sample means)", bernstein, 0),
];

impl PlannerErrorFigure<'_> {
    fn steps(&self) -> Vec<usize> {
        let mut s: Vec<usize> = self.record.rows.iter().map(|r| r.steps).collect();
        s.dedup();
        s
    }
}

impl Figure for PlannerErrorFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (PANEL_W * self.steps().len().max(1) as u32, 700 + LEGEND_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let r = self.record;
        if r.rows.is_empty() {
            return Err(Error::invalid(
                "planner-error figure",
                "the record has no rows",
            ));
        }
        let title = format!(
            "Planner error vs Theorem 1 at the trials' own beliefs (toy, unfactored, depth {}, {} trials per point)",
            r.params.horizon + 1,
            r.params.trials
        );
        let root = root.titled(&title, font(22.0)).map_err(draw_err)?;
        let (panels, legend) = root.split_vertically(root.dim_in_pixel().1 - LEGEND_H);
        let steps = self.steps();
        let n_range = positive_range(r.rows.iter().map(|x| x.n as f64));
        let y_range = positive_range(r.rows.iter().flat_map(|x| {
            let mut v = vec![x.error_mean, x.chosen_error_mean];
            v.extend(BOUNDS.iter().filter_map(|(_, pick, _)| pick(x)));
            v
        }));
        let mut entries: Vec<LegendEntry> = Vec::new();
        for (k, (area, &t)) in panels
            .split_evenly((1, steps.len()))
            .iter()
            .zip(&steps)
            .enumerate()
        {
            let caption = if t == 0 {
                "at the prior (t = 0)".to_string()
            } else {
                format!("after t = {t} real steps")
            };
            let mut chart = log_log_chart(
                area,
                Some(&caption),
                n_range,
                y_range,
                ("simulations n", "|Q_hat - Q*|, or bound"),
            )?;
            for (i, kind) in [PlannerKind::Pomcp, PlannerKind::OoPomcp]
                .iter()
                .enumerate()
            {
                let rows: Vec<_> = r
                    .rows
                    .iter()
                    .filter(|x| x.planner == *kind && x.steps == t)
                    .collect();
                if rows.is_empty() {
                    continue;
                }
                let color = if i == 0 { BLACK } else { series_color(3) };
                let name = if i == 0 { "POMCP" } else { "OO-POMCP" };
                let max_a: Vec<(f64, f64)> =
                    rows.iter().map(|x| (x.n as f64, x.error_mean)).collect();
                chart
                    .draw_series(LineSeries::new(max_a.clone(), color.stroke_width(3)))
                    .map_err(draw_err)?;
                chart
                    .draw_series(max_a.iter().map(|p| Circle::new(*p, 4, color.filled())))
                    .map_err(draw_err)?;
                chart
                    .draw_series(DashedLineSeries::new(
                        rows.iter().map(|x| (x.n as f64, x.chosen_error_mean)),
                        7,
                        5,
                        color.stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                if k == 0 {
                    entries.push((format!("{name}: mean of max_a error"), color, 3, false));
                    entries.push((format!("{name}: mean error, chosen action"), color, 2, true));
                }
            }
            // The bounds do not depend on the planner: draw them once per panel.
            let first = r.rows[0].planner;
            let rows: Vec<_> = r
                .rows
                .iter()
                .filter(|x| x.planner == first && x.steps == t)
                .collect();
            for (name, pick, c) in BOUNDS {
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter_map(|x| pick(x).map(|v| (x.n as f64, v)))
                    .collect();
                let color = series_color(c);
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(3)))
                    .map_err(draw_err)?;
                if k == 0 {
                    entries.push((name.to_string(), color, 3, false));
                }
            }
        }
        legend_strip(&legend, &entries, 3)
    }
}
