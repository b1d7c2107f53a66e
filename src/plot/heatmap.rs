//! Figure 2b/2c: `f_pi(x)` per action and sample, mean and spread over random trees.

use super::{draw_err, font, Figure};
use crate::error::Result;
use crate::model::partition::Partition;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

/// `f_pi(x)` for `samples_per_action` samples of each action, each on `trees` random trees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatmapData {
    /// The factorisation.
    pub partition: Partition,
    /// The factor whose training sets are shown.
    pub factor: usize,
    /// Horizon of the trees.
    pub horizon: usize,
    /// Action names, one per row.
    pub actions: Vec<String>,
    /// Samples per action (columns).
    pub samples_per_action: usize,
    /// Random trees per sample.
    pub trees: usize,
    /// `values[a][j][t]`: `f` of tree `t` on sample `j` of action `a`.
    pub values: Vec<Vec<Vec<f64>>>,
}

impl HeatmapData {
    /// Check the shape: one row per action, `samples_per_action` cells per row, `trees` values
    /// per cell (at least one), and at most 10000 actions and samples.
    pub fn check(&self) -> Result<()> {
        let bad = |detail: String| Err(crate::error::Error::invalid("the heatmap data", detail));
        if !(1..=10_000).contains(&self.samples_per_action)
            || !(1..=10_000).contains(&self.actions.len())
        {
            return bad(format!(
                "{} samples x {} actions: allowed 1 to 10000 of each",
                self.samples_per_action,
                self.actions.len()
            ));
        }
        if self.trees == 0 || self.values.len() != self.actions.len() {
            return bad(format!(
                "{} rows of values for {} actions and {} trees: allowed one row per action, at least one tree",
                self.values.len(),
                self.actions.len(),
                self.trees
            ));
        }
        for (a, row) in self.values.iter().enumerate() {
            if row.len() != self.samples_per_action || row.iter().any(|c| c.len() != self.trees) {
                return bad(format!(
                    "row {a} does not hold {} samples of {} trees each",
                    self.samples_per_action, self.trees
                ));
            }
        }
        Ok(())
    }

    /// Mean over trees of cell `(a, j)`.
    pub fn mean(&self, a: usize, j: usize) -> f64 {
        let v = &self.values[a][j];
        v.iter().sum::<f64>() / v.len() as f64
    }

    /// Standard deviation over trees of cell `(a, j)`.
    pub fn sd(&self, a: usize, j: usize) -> f64 {
        let v = &self.values[a][j];
        let m = self.mean(a, j);
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0).max(1.0)).sqrt()
    }

    fn cells(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.actions.len()).flat_map(move |a| (0..self.samples_per_action).map(move |j| (a, j)))
    }

    /// `(min, max)` of the cell means.
    pub fn mean_range(&self) -> (f64, f64) {
        self.cells()
            .map(|(a, j)| self.mean(a, j))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    }

    /// Largest cell spread.
    pub fn sd_max(&self) -> f64 {
        self.cells().map(|(a, j)| self.sd(a, j)).fold(0.0, f64::max)
    }

    /// Mean over cells of the spread over trees.
    pub fn sd_mean(&self) -> f64 {
        let n = (self.actions.len() * self.samples_per_action) as f64;
        self.cells().map(|(a, j)| self.sd(a, j)).sum::<f64>() / n
    }
}

/// A heatmap figure: `data`, on colour scales shared with every grid in `scale_with`.
#[derive(Debug)]
pub struct Heatmap<'a> {
    /// Title.
    pub title: String,
    /// The grid drawn.
    pub data: &'a HeatmapData,
    /// Grids whose ranges the colour scales include (the sibling figure's).
    pub scale_with: Vec<&'a HeatmapData>,
}

impl Heatmap<'_> {
    fn scales(&self) -> ((f64, f64), f64) {
        let all = std::iter::once(self.data).chain(self.scale_with.iter().copied());
        let mut mean = (f64::INFINITY, f64::NEG_INFINITY);
        let mut sd: f64 = 0.0;
        for d in all {
            let (lo, hi) = d.mean_range();
            mean = (mean.0.min(lo), mean.1.max(hi));
            sd = sd.max(d.sd_max());
        }
        if mean.1 <= mean.0 {
            mean.1 = mean.0 + 1.0;
        }
        (mean, sd.max(1e-9))
    }
}

/// A heatmap panel: its caption, the value of cell `(a, j)`, and its colour range.
type Panel<'a> = (&'a str, Box<dyn Fn(usize, usize) -> f64 + 'a>, f64, f64);

fn color(v: f64, lo: f64, hi: f64) -> RGBColor {
    ViridisRGB::get_color_normalized(v.clamp(lo, hi), lo, hi)
}

impl Figure for Heatmap<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        self.data.check()?;
        let ((lo, hi), sd_hi) = self.scales();
        let root = root.titled(&self.title, font(24.0)).map_err(draw_err)?;
        let rows = root.split_evenly((2, 1));
        let d = self.data;
        let panels: [Panel; 2] = [
            (
                "mean of f over trees",
                Box::new(|a, j| d.mean(a, j)),
                lo,
                hi,
            ),
            (
                "spread of f over trees (sd)",
                Box::new(|a, j| d.sd(a, j)),
                0.0,
                sd_hi,
            ),
        ];
        for ((label, value, lo, hi), area) in panels.iter().zip(&rows) {
            super::axis(label, (*lo, *hi), false)?;
            let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 - 150);
            let mut chart = ChartBuilder::on(&main)
                .caption(*label, font(20.0))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(110)
                // A segmented range over 0..=n-1 has one segment per value; the last one ends
                // at `SegmentValue::Last`.
                .build_cartesian_2d(
                    (0..d.samples_per_action as i32 - 1).into_segmented(),
                    (0..d.actions.len() as i32 - 1).into_segmented(),
                )
                .map_err(draw_err)?;
            let names = d.actions.clone();
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("sample")
                .x_label_formatter(&|v| match v {
                    SegmentValue::CenterOf(j) => format!("{}", j + 1),
                    _ => String::new(),
                })
                .y_label_formatter(&move |v| match v {
                    SegmentValue::CenterOf(a) => {
                        names.get(*a as usize).cloned().unwrap_or_default()
                    }
                    _ => String::new(),
                })
                .label_style(font(16.0))
                .axis_desc_style(font(18.0))
                .draw()
                .map_err(draw_err)?;
            let (cols, rows_n) = (d.samples_per_action as i32, d.actions.len() as i32);
            let end = |v: i32, n: i32| {
                if v + 1 == n {
                    SegmentValue::Last
                } else {
                    SegmentValue::Exact(v + 1)
                }
            };
            chart
                .draw_series(d.cells().map(|(a, j)| {
                    let (a, j) = (a as i32, j as i32);
                    Rectangle::new(
                        [
                            (SegmentValue::Exact(j), SegmentValue::Exact(a)),
                            (end(j, cols), end(a, rows_n)),
                        ],
                        color(value(a as usize, j as usize), *lo, *hi).filled(),
                    )
                }))
                .map_err(draw_err)?;
            // The colour bar.
            let mut cb = ChartBuilder::on(&bar)
                .margin_top(44)
                .margin_bottom(56)
                .margin_right(12)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..1.0, *lo..*hi)
                .map_err(draw_err)?;
            cb.configure_mesh()
                .disable_mesh()
                .disable_x_axis()
                .y_labels(6)
                .y_label_formatter(&|v| format!("{v:.2}"))
                .label_style(font(15.0))
                .draw()
                .map_err(draw_err)?;
            let steps = 100;
            cb.draw_series((0..steps).map(|s| {
                let y0 = lo + (hi - lo) * s as f64 / steps as f64;
                let y1 = lo + (hi - lo) * (s + 1) as f64 / steps as f64;
                Rectangle::new(
                    [(0.0, y0), (1.0, y1)],
                    color((y0 + y1) / 2.0, *lo, *hi).filled(),
                )
            }))
            .map_err(draw_err)?;
        }
        Ok(())
    }
}
