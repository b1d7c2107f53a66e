//! The planner-error figure: per number of real steps `t`, the planners' root errors against
//! simulations, beside the bounds computed at the trials' own beliefs.

use super::{
    axis, draw_err, font, legend_strip, log_log_chart, positive_range, series_color, Figure,
    LegendEntry,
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

/// The planner-error figure of FV-POMCP (`planner-error-fv`): per number of real steps `t`, the
/// bias of each planner's root value at the optimal action (top, with 95% intervals) and its
/// spread (bottom, with the joint-class Bernstein bound), against simulations. A line per
/// planner, and per FV-POMCP factor count.
#[derive(Debug)]
pub struct PlannerBiasFigure<'a> {
    /// The record.
    pub record: &'a PlannerErrorRecord,
}

impl PlannerBiasFigure<'_> {
    /// The lines in record order: name, and their rows.
    fn lines(&self) -> Vec<(String, Vec<&PlannerErrorRow>)> {
        let mut out: Vec<(String, Vec<&PlannerErrorRow>)> = Vec::new();
        for row in &self.record.rows {
            let name = row.line();
            match out.iter_mut().find(|(n, _)| *n == name) {
                Some((_, rows)) => rows.push(row),
                None => out.push((name, vec![row])),
            }
        }
        out
    }
}

impl Figure for PlannerBiasFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let panels = PlannerErrorFigure {
            record: self.record,
        }
        .steps()
        .len()
        .max(1) as u32;
        (PANEL_W * panels, 1200 + LEGEND_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let r = self.record;
        if r.rows.is_empty() {
            return Err(Error::invalid(
                "planner-error-fv figure",
                "the record has no rows",
            ));
        }
        let title = format!(
            "Root value at the optimal action against Q* (toy, unfactored, depth {}, {} trials per point): bias (top) and spread (bottom)",
            r.params.horizon + 1,
            r.params.trials
        );
        let root = root.titled(&title, font(22.0)).map_err(draw_err)?;
        let (panels, legend) = root.split_vertically(root.dim_in_pixel().1 - LEGEND_H);
        let steps = PlannerErrorFigure { record: r }.steps();
        let lines = self.lines();
        let n_range = positive_range(r.rows.iter().map(|x| x.n as f64));
        let x_hi = if n_range.1 > n_range.0 {
            n_range.1
        } else {
            n_range.0 * 10.0
        };
        // The bias axis: every interval, and 0.
        let half = |e: &(f64, f64, usize)| 1.96 * e.1 / (e.2 as f64).sqrt();
        let (b_lo, b_hi) = (r.rows.iter())
            .filter_map(|x| x.optimal_error.as_ref())
            .fold((0.0f64, 0.0f64), |(lo, hi), e| {
                (lo.min(e.0 - half(e)), hi.max(e.0 + half(e)))
            });
        let pad = 0.05 * (b_hi - b_lo).max(1e-9);
        let (b_lo, b_hi) = axis("bias", (b_lo - pad, b_hi + pad), false)?;
        let sd_range = positive_range(r.rows.iter().flat_map(|x| {
            [x.optimal_error.map(|e| e.1), bernstein(x)]
                .into_iter()
                .flatten()
        }));
        // POMCP black and OO-POMCP pink, as in planner-error; then the FV-POMCP lines (blue is
        // the bound's).
        const PALETTE: [usize; 6] = [3, 1, 2, 4, 5, 7];
        let color = |i: usize| match i {
            0 => BLACK,
            i => series_color(PALETTE[(i - 1) % PALETTE.len()]),
        };
        let mut entries: Vec<LegendEntry> = Vec::new();
        let (top, bottom) = panels.split_vertically(panels.dim_in_pixel().1 / 2);
        let tops = top.split_evenly((1, steps.len()));
        let bottoms = bottom.split_evenly((1, steps.len()));
        for (k, &t) in steps.iter().enumerate() {
            let caption = if t == 0 {
                "at the prior (t = 0)".to_string()
            } else {
                format!("after t = {t} real steps")
            };
            axis("simulations n", (n_range.0, x_hi), true)?;
            let mut chart = ChartBuilder::on(&tops[k])
                .caption(&caption, font(21.0))
                .margin(14)
                .margin_right(40)
                .x_label_area_size(52)
                .y_label_area_size(74)
                .build_cartesian_2d((n_range.0..x_hi).log_scale(), b_lo..b_hi)
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc("simulations n")
                .y_desc("bias: mean of Q_hat(a*) - Q*(a*)")
                .x_labels(6)
                .x_label_formatter(&|x| format!("{x:.0}"))
                .label_style(font(15.0))
                .axis_desc_style(font(17.0))
                .light_line_style(BLACK.mix(0.05))
                .draw()
                .map_err(draw_err)?;
            chart
                .draw_series(LineSeries::new(
                    [(n_range.0, 0.0), (x_hi, 0.0)],
                    BLACK.mix(0.4).stroke_width(1),
                ))
                .map_err(draw_err)?;
            let mut spread = log_log_chart(
                &bottoms[k],
                None,
                n_range,
                sd_range,
                (
                    "simulations n",
                    "spread: SD of Q_hat(a*) - Q*(a*), or bound",
                ),
            )?;
            for (i, (name, rows)) in lines.iter().enumerate() {
                let rows: Vec<_> = rows.iter().filter(|x| x.steps == t).collect();
                let c = color(i);
                let pts: Vec<(f64, (f64, f64, usize))> = (rows.iter())
                    .filter_map(|x| x.optimal_error.map(|e| (x.n as f64, e)))
                    .collect();
                chart
                    .draw_series(LineSeries::new(
                        pts.iter().map(|(n, e)| (*n, e.0)),
                        c.stroke_width(3),
                    ))
                    .map_err(draw_err)?;
                chart
                    .draw_series(pts.iter().map(|(n, e)| {
                        ErrorBar::new_vertical(*n, e.0 - half(e), e.0, e.0 + half(e), c.filled(), 8)
                    }))
                    .map_err(draw_err)?;
                spread
                    .draw_series(LineSeries::new(
                        pts.iter().map(|(n, e)| (*n, e.1)),
                        c.stroke_width(3),
                    ))
                    .map_err(draw_err)?;
                if k == 0 {
                    entries.push((name.clone(), c, 3, false));
                }
            }
            // The joint-class bound does not depend on the planner: once per panel.
            let first = r.rows[0].line();
            let bound: Vec<(f64, f64)> = (r.rows.iter())
                .filter(|x| x.line() == first && x.steps == t)
                .filter_map(|x| bernstein(x).map(|v| (x.n as f64, v)))
                .collect();
            spread
                .draw_series(DashedLineSeries::new(
                    bound,
                    7,
                    5,
                    series_color(0).stroke_width(2),
                ))
                .map_err(draw_err)?;
            if k == 0 {
                entries.push((
                    "joint, Bernstein: covers n-sample means of fixed joint trees, FV-POMCP's class (no theorem for UCT)".into(),
                    series_color(0),
                    2,
                    true,
                ));
            }
        }
        legend_strip(&legend, &entries, 3)
    }
}
