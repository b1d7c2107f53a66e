//! The bound figure: both terms of each variant against `n`, per `|C|`, log axes.

use super::{draw_err, font, series_color, Figure};
use crate::error::{Error, Result};
use crate::experiment::bound::{BoundRecord, BoundRow, VariantAt};
use crate::model::partition::Partition;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The bound figure from a bound record with many `n` per factorisation.
#[derive(Debug)]
pub struct BoundFigure<'a> {
    /// The record.
    pub record: &'a BoundRecord,
}

type Pick = fn(&BoundRow) -> Option<VariantAt>;

impl BoundFigure<'_> {
    fn partitions(&self) -> Vec<Partition> {
        let mut v: Vec<Partition> = Vec::new();
        for r in &self.record.rows {
            if let Some(p) = &r.partition {
                if !v.contains(p) {
                    v.push(p.clone());
                }
            }
        }
        v
    }
}

impl Figure for BoundFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1800, 680)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let rows = &self.record.rows;
        if rows.is_empty() {
            return Err(Error::invalid("bound figure", "the record has no rows"));
        }
        let h = rows[0].horizon.map_or("-".into(), |h| h.to_string());
        let eps = self.record.params.target_error;
        let plug = rows
            .iter()
            .find(|r| r.plug_in)
            .and_then(|r| r.r_hat_samples);
        let title = format!(
            "Theorem 1 against n (H = {h}, delta = {}; max over {} instances){}{}",
            self.record.params.delta,
            rows[0].instances,
            plug.map_or(String::new(), |k| format!(
                "; plug-in: R_hat from {k} samples at every n"
            )),
            eps.map_or(String::new(), |e| format!(
                "; circles: smallest n with bound <= {e}"
            ))
        );
        let root = root.titled(&title, font(24.0)).map_err(draw_err)?;
        let variants: [(&str, Pick); 3] = [
            ("Eq. (7) verbatim (not valid for M_C)", |r| Some(r.paper)),
            ("Eq. (7), horizon-H range (not valid for M_C)", |r| {
                r.paper_finite
            }),
            ("per-factor (not valid for M_C)", |r| r.per_factor),
        ];
        let (n_lo, n_hi) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
            (a.min(r.n as f64), b.max(r.n as f64))
        });
        let mut y_lo = f64::INFINITY;
        let mut y_hi: f64 = 0.0;
        for r in rows {
            for (_, pick) in &variants {
                if let Some(v) = pick(r) {
                    for x in [v.terms.complexity, v.terms.range, v.terms.total] {
                        if x > 0.0 {
                            y_lo = y_lo.min(x);
                            y_hi = y_hi.max(x);
                        }
                    }
                }
            }
        }
        super::axis("samples n", (n_lo, n_hi), true)?;
        super::axis("bound term", (y_lo * 0.8, y_hi * 1.25), true)?;
        let parts = self.partitions();
        let areas = root.split_evenly((1, 3));
        for (k, ((name, pick), area)) in variants.iter().zip(&areas).enumerate() {
            let mut chart = ChartBuilder::on(area)
                .caption(*name, font(21.0))
                .margin(14)
                .x_label_area_size(56)
                .y_label_area_size(76)
                .build_cartesian_2d(
                    (n_lo..n_hi).log_scale(),
                    (y_lo * 0.8..y_hi * 1.25).log_scale(),
                )
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc("samples n")
                .y_desc("bound term")
                .x_label_formatter(&|x| format!("{x:.0e}"))
                .y_label_formatter(&|y| super::tick(*y))
                .label_style(font(16.0))
                .axis_desc_style(font(18.0))
                .light_line_style(BLACK.mix(0.05))
                .draw()
                .map_err(draw_err)?;
            if let Some(e) = eps {
                chart
                    .draw_series(LineSeries::new(
                        [(n_lo, e), (n_hi, e)],
                        BLACK.mix(0.35).stroke_width(1),
                    ))
                    .map_err(draw_err)?;
            }
            for p in &parts {
                let color = series_color(p.len() - 1);
                let pts: Vec<(f64, VariantAt)> = rows
                    .iter()
                    .filter(|r| r.partition.as_ref() == Some(p))
                    .filter_map(|r| pick(r).map(|v| (r.n as f64, v)))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                chart
                    .draw_series(LineSeries::new(
                        pts.iter().map(|(n, v)| (*n, v.terms.total)),
                        color.stroke_width(3),
                    ))
                    .map_err(draw_err)?
                    .label(format!("|C| = {}: total", p.len()))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
                    });
                chart
                    .draw_series(DashedLineSeries::new(
                        pts.iter().map(|(n, v)| (*n, v.terms.range)),
                        8,
                        5,
                        color.stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                if pts[0].1.terms.complexity > 0.0 {
                    chart
                        .draw_series(DashedLineSeries::new(
                            pts.iter().map(|(n, v)| (*n, v.terms.complexity)),
                            2,
                            4,
                            color.stroke_width(2),
                        ))
                        .map_err(draw_err)?;
                }
                if let (Some(e), Some(n_star)) = (eps, pts[0].1.n_for_target) {
                    let x = n_star as f64;
                    if x >= n_lo && x <= n_hi {
                        chart
                            .draw_series(std::iter::once(Circle::new((x, e), 7, color.filled())))
                            .map_err(draw_err)?;
                    }
                }
            }
            if k == 0 {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .label_font(font(15.0))
                    .background_style(WHITE.mix(0.9))
                    .border_style(BLACK.mix(0.4))
                    .draw()
                    .map_err(draw_err)?;
            }
            if k == 1 {
                // A key for the line styles.
                let style = [
                    ("solid: total", 0),
                    ("dashed: range term", 1),
                    ("dotted: complexity 2R_hat", 2),
                ];
                for (i, (t, _)) in style.iter().enumerate() {
                    area.draw(&Text::new(*t, (110, 70 + 22 * i as i32), font(15.0)))
                        .map_err(draw_err)?;
                }
            }
        }
        Ok(())
    }
}
