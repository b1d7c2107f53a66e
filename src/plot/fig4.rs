//! Figure 4's planner sweeps: Rock Sample's discounted return against simulations or
//! milliseconds per step (log2 axis),
//! a panel per domain and size, with the reference runs as hollow black triangles and their
//! ± 1 SE bars beneath the lines and each panel's full-information ceiling dotted; CDAP's
//! against pedestrians, a panel per budget. A line per series, ± 1 SE bars, in the look
//! [`super::style`] gives its planner and settings in every Figure 4; the legend names each
//! line once.

use super::style::{draw_line, look, marked_legend_strip, marker, Look, REFERENCE};
use super::{axis, draw_err, font, Figure, LegendEntry};
use crate::error::{Error, Result};
use crate::experiment::sweep::fig4::Series;
use crate::experiment::sweep::fig4::{Fig4Point, Fig4Record};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The figure.
#[derive(Debug)]
pub struct Fig4Figure<'a> {
    /// The summary record.
    pub record: &'a Fig4Record,
}

const PANEL_W: u32 = 620;
const LEGEND_ROW: u32 = 26;
/// The ceiling's grey.
const CEILING: RGBColor = RGBColor(110, 110, 110);

/// A series' look: its planner's colour, its settings' marker, filled for the smart rollout,
/// dashed without reuse.
pub(super) fn series_look(s: &Series) -> Look {
    look(
        s.search.planner_name(s.planner),
        &s.settings(),
        s.rollout == crate::planner::Rollout::Smart,
        s.reuse,
    )
}

impl Fig4Figure<'_> {
    fn cdap(&self) -> bool {
        !self.record.definition.pedestrians.is_empty()
    }
    /// Panels: per domain and size (Rock Sample), per budget (CDAP).
    fn panels(&self) -> Vec<String> {
        let mut v: Vec<String> = Vec::new();
        if self.cdap() {
            let mut sims: Vec<u64> = self.record.points.iter().map(|p| p.sims).collect();
            if sims.is_empty() {
                sims = self.record.definition.sims.clone();
            }
            sims.sort_unstable();
            sims.dedup();
            let unit = self.record.definition.budget;
            return sims.iter().map(|&s| unit.long(s)).collect();
        }
        for s in &self.record.definition.series {
            if !v.contains(&s.panel()) {
                v.push(s.panel());
            }
        }
        v
    }
    fn panel_of(&self, p: &Fig4Point) -> String {
        if self.cdap() {
            self.record.definition.budget.long(p.sims)
        } else {
            self.record.definition.series[p.series].panel()
        }
    }
    /// The x coordinate: pedestrians (CDAP), or log2 of the simulations (Rock Sample).
    fn x(&self, p: &Fig4Point) -> f64 {
        match p.pedestrians {
            Some(n) => n as f64,
            None => (p.sims as f64).log2(),
        }
    }
    /// Each line's name once, in the order of first appearance.
    fn line_names(&self) -> Vec<String> {
        let mut v: Vec<String> = Vec::new();
        for s in &self.record.definition.series {
            if !v.contains(&s.line_name()) {
                v.push(s.line_name());
            }
        }
        v
    }
    fn legend_h(&self) -> u32 {
        let rows = (self.line_names().len() + 2).div_ceil(2);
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
        let (lo, hi) = (r.points.iter()).fold((usize::MAX, 0), |(lo, hi), p| {
            (lo.min(p.trials), hi.max(p.trials))
        });
        let trials = match (lo, hi) {
            (usize::MAX, _) => def.trials.to_string(),
            (lo, hi) if lo == hi => lo.to_string(),
            (lo, hi) => format!("{lo} to {hi}"),
        };
        let (what, x_desc) = if self.cdap() {
            ("CDAP: discounted return against pedestrians", "pedestrians")
        } else if def.budget == crate::experiment::sweep::fig4::BudgetUnit::Ms {
            (
                "Rock Sample: discounted return against decision time",
                "ms per step",
            )
        } else {
            (
                "Rock Sample: discounted return against simulations",
                "simulations per step",
            )
        };
        let title = format!(
            "{what} (mean ± SE; {trials} trials per point{})",
            if r.complete { "" } else { "; sweep incomplete" }
        );
        let root = root.titled(&title, font(22.0)).map_err(draw_err)?;
        let (panels, legend) = root.split_vertically(root.dim_in_pixel().1 - self.legend_h());
        let xs: Vec<f64> = if self.cdap() {
            (r.points.iter().map(|p| self.x(p)))
                .chain(def.pedestrians.iter().map(|&n| n as f64))
                .collect()
        } else {
            (r.points.iter().map(|p| self.x(p)))
                .chain(def.sims.iter().map(|&s| (s as f64).log2()))
                .collect()
        };
        let x_lo = xs.iter().cloned().fold(f64::INFINITY, f64::min) - 0.5;
        let x_hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + 0.5;
        let ys: Vec<f64> = (r.points.iter())
            .flat_map(|p| [p.mean - p.se, p.mean + p.se])
            .chain(
                def.reference
                    .iter()
                    .flat_map(|q| [q.mean - q.se, q.mean + q.se]),
            )
            .chain(r.ceilings.iter().map(|c| c.value))
            .collect();
        let y_lo = ys.iter().cloned().fold(f64::INFINITY, f64::min).min(0.0);
        let y_hi = ys.iter().cloned().fold(1.0, f64::max) * 1.08;
        axis(x_desc, (x_lo, x_hi), false)?;
        axis("discounted return", (y_lo, y_hi), false)?;
        let cdap = self.cdap();
        let names = self.panels();
        let mut entries: Vec<(LegendEntry, Option<Look>)> = Vec::new();
        for line in self.line_names() {
            let s = def.series.iter().find(|s| s.line_name() == line);
            let lk = series_look(s.expect("a line name comes from a series"));
            entries.push(((line, lk.color, 2, lk.dashed), Some(lk)));
        }
        for (area, name) in panels.split_evenly((1, names.len())).iter().zip(&names) {
            let mut chart = ChartBuilder::on(area)
                .caption(name, font(21.0))
                .margin(14)
                .margin_right(30)
                .x_label_area_size(52)
                .y_label_area_size(64)
                .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc("discounted return")
                .x_labels(((x_hi - x_lo).round() as usize + 1).min(16))
                .x_label_formatter(&|x| {
                    if cdap {
                        format!("{x:.0}")
                    } else {
                        format!("{:.0}", x.exp2())
                    }
                })
                .label_style(font(15.0))
                .axis_desc_style(font(17.0))
                .light_line_style(BLACK.mix(0.05))
                .draw()
                .map_err(draw_err)?;
            for c in r.ceilings.iter().filter(|c| c.panel == *name) {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x_lo, c.value), (x_hi, c.value)],
                        3,
                        4,
                        CEILING.stroke_width(2),
                    ))
                    .map_err(draw_err)?;
            }
            // The reference beneath the lines, hollow, so it hides none of them.
            let refs: Vec<_> = (def.reference.iter())
                .filter(|q| {
                    def.series.iter().any(|s| {
                        s.panel() == *name && s.domain == q.domain && s.size == Some(q.size)
                    })
                })
                .collect();
            let rx = |q: &crate::experiment::sweep::fig4::Reference| (q.sims as f64).log2();
            chart
                .draw_series(refs.iter().map(|q| {
                    ErrorBar::new_vertical(
                        rx(q),
                        q.mean - q.se,
                        q.mean,
                        q.mean + q.se,
                        BLACK.stroke_width(1),
                        12,
                    )
                }))
                .map_err(draw_err)?;
            chart
                .draw_series(refs.iter().map(|q| marker((rx(q), q.mean), REFERENCE, 8)))
                .map_err(draw_err)?;
            let mine = (0..def.series.len()).filter(|&i| cdap || def.series[i].panel() == *name);
            for i in mine {
                let lk = series_look(&def.series[i]);
                let pts: Vec<(f64, f64, f64)> = (r.points.iter())
                    .filter(|p| p.series == i && self.panel_of(p) == *name)
                    .map(|p| (self.x(p), p.mean, p.se))
                    .collect();
                draw_line(&mut chart, &pts, lk)?;
            }
        }
        if !def.reference.is_empty() {
            entries.push((
                (
                    "reference (Silver's POMCP, legal tree): triangles; smart = preferred".into(),
                    BLACK,
                    1,
                    false,
                ),
                Some(REFERENCE),
            ));
        }
        if !r.ceilings.is_empty() {
            entries.push((
                (
                    "full-information ceiling (exact; no policy beats it)".into(),
                    CEILING,
                    2,
                    true,
                ),
                None,
            ));
        }
        marked_legend_strip(&legend, &entries, 2)
    }
}
