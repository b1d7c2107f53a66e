//! # Figures from result JSON
//!
//! Every figure is drawn only from a result record (never from a live computation), to both a
//! PNG and an SVG of the same size. Fonts are the embedded DejaVu faces, registered once, so no
//! system font is needed.
//!
//! - [`Fig2a`]: `R_hat` against horizon, a line per `|C|`, standard-error bars, one panel per
//!   supremum mode, with rows normalised by reward range and by reward standard deviation.
//! - [`Heatmap`]: Figure 2b/2c, `f_pi(x)` per action and sample (mean over random trees) and its
//!   spread over trees, on colour scales shared with the sibling figure.
//! - [`BoundFigure`]: the bound's two terms against `n`, per `|C|`, log axes, `n*` marked.
//! - [`ValidateFigure`]: deviation quantiles against `n` with the bound curves, a panel per `|C|`.
//! - [`Fig4Figure`]: Figure 4 on Rock Sample, return against simulations with the reference runs.
//! - [`ScalingFigure`]: planning time, belief-update time and belief memory against objects.
//! - [`PlannerErrorFigure`]: POMCP's and OO-POMCP's root error against simulations, with the bounds.
//! - [`PlannerBiasFigure`]: the bias and spread of the root value at the optimal action, FV-POMCP's
//!   factor counts beside POMCP and OO-POMCP.
//!
//! ## References
//! - plotters 0.3 (`ChartBuilder`, `BitMapBackend`, `SVGBackend`).

mod bound;
mod calibration;
mod fig2a;
mod fig4;
mod fig4_mos;
mod heatmap;
mod planner_error;
mod scaling;
mod style;
mod validate;

pub use bound::BoundFigure;
pub use calibration::CalibrationFigure;
pub use fig2a::{Fig2a, Fig2aColumn, Line as Fig2aLine};
pub use fig4::Fig4Figure;
pub use fig4_mos::MosFigure;
pub use heatmap::{Heatmap, HeatmapData};
pub use planner_error::{PlannerBiasFigure, PlannerErrorFigure};
pub use scaling::{ScalingFigure, ScalingPoint};
pub use validate::ValidateFigure;

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// A figure that can be drawn on any plotters backend.
/// ```
/// use plotters::coord::Shift;
/// use plotters::prelude::*;
/// use rademacher::plot::{render, Figure};
///
/// struct Blank;
/// impl Figure for Blank {
///     fn size(&self) -> (u32, u32) {
///         (120, 80)
///     }
///     fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> rademacher::Result<()> {
///         root.fill(&WHITE)
///             .map_err(|e| rademacher::Error::invalid("drawing", e.to_string()))
///     }
/// }
/// let dir = std::env::temp_dir().join(format!("rademacher-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let (png, svg) = render(&Blank, &dir.join("blank")).unwrap();
/// assert!(png.exists() && svg.exists());
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub trait Figure {
    /// Size in pixels `(width, height)`.
    fn size(&self) -> (u32, u32);
    /// Draw on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

static FONTS: Once = Once::new();

/// Register the embedded DejaVu fonts as `sans-serif` (idempotent).
pub fn register_fonts() {
    FONTS.call_once(|| {
        // These are well-formed TrueType files shipped inside the dejavu crate.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

pub(crate) fn draw_err<E: std::fmt::Debug>(e: E) -> Error {
    Error::invalid("figure", format!("drawing failed: {e:?}"))
}

/// Render `fig` to `stem.png` and `stem.svg`; returns both paths. Both are drawn to temporary
/// files first and renamed into place together (the [output policy](crate::io::write)), so a
/// drawing that fails leaves the old PNG and SVG byte for byte as they were.
pub fn render<F: Figure>(fig: &F, stem: &Path) -> Result<(PathBuf, PathBuf)> {
    register_fonts();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    crate::io::write::write_together(&[png.clone(), svg.clone()], |tmp| {
        {
            let root = BitMapBackend::new(tmp[0], fig.size()).into_drawing_area();
            root.fill(&WHITE).map_err(draw_err)?;
            fig.draw(&root)?;
            root.present().map_err(draw_err)?;
        }
        let root = SVGBackend::new(tmp[1], fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        fig.draw(&root)?;
        root.present().map_err(draw_err)
    })?;
    Ok((png, svg))
}

/// Colour of the `i`-th series (|C| = i + 1): a colour-blind-safe qualitative palette
/// (Okabe-Ito's eight, the yellow darkened to show on white), repeating after eight.
pub(crate) fn series_color(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(230, 159, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(86, 180, 233),
        RGBColor(213, 94, 0),
        RGBColor(0, 0, 0),
        RGBColor(204, 187, 68),
    ];
    C[i % C.len()]
}

pub(crate) fn font(size: f64) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

/// One legend entry: label, colour, line width, dashed.
pub(crate) type LegendEntry = (String, RGBColor, u32, bool);

/// A legend in its own strip, entries in `columns` columns, so it never covers data.
pub(crate) fn legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    columns: usize,
) -> Result<()> {
    let plain: Vec<(LegendEntry, Option<style::Look>)> =
        entries.iter().map(|e| (e.clone(), None)).collect();
    style::marked_legend_strip(area, &plain, columns)
}

/// Largest magnitude an axis end may have: a result beyond it is not a plausible number (its
/// record was edited or corrupted), and plotters' tick search does not end on such ranges.
pub const MAX_AXIS: f64 = 1e15;

/// Check an axis range before a chart is built: finite ends within [`MAX_AXIS`], and for a log
/// axis positive ends at most 30 decades apart.
pub(crate) fn axis(name: &str, (lo, hi): (f64, f64), log: bool) -> Result<(f64, f64)> {
    let bad =
        |why: &str| {
            Err(Error::invalid(
                format!("the {name} axis"),
                format!(
                "values from {lo:e} to {hi:e} {why}; allowed finite values within ±{MAX_AXIS:e}{}",
                if log { ", positive, at most 30 decades apart" } else { "" }
            ),
            ))
        };
    if !(lo.is_finite() && hi.is_finite()) || lo.abs() > MAX_AXIS || hi.abs() > MAX_AXIS {
        return bad("cannot be drawn");
    }
    if log && (lo <= 0.0 || hi / lo > 1e30) {
        return bad("cannot be drawn on a log axis");
    }
    Ok((lo, hi))
}

/// A compact tick label for a log axis.
pub(crate) fn tick(v: f64) -> String {
    if v > 0.0 && v < 0.01 {
        format!("{v:.0e}")
    } else if v >= 10.0 {
        format!("{v:.0}")
    } else if v >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// The positive range `(min, max)` of some values (for log axes).
pub(crate) fn positive_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)))
}

/// A log-log chart of values against sample sizes `n` in `[n_lo, n_hi]`, with its mesh drawn.
pub(crate) type LogLog<'a, DB> = ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// Build and mesh a log-log chart: `n` on x, values in `y` (padded) on y.
pub(crate) fn log_log_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: Option<&str>,
    (n_lo, n_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
    (x_desc, y_desc): (&str, &str),
) -> Result<LogLog<'a, DB>> {
    let x_hi = if n_hi > n_lo { n_hi } else { n_lo * 10.0 };
    axis(x_desc, (n_lo, x_hi), true)?;
    axis(y_desc, (y_lo * 0.7, y_hi * 1.4), true)?;
    let mut b = ChartBuilder::on(area);
    if let Some(c) = caption {
        b.caption(c, font(21.0));
    }
    let mut chart = b
        .margin(14)
        .margin_right(40)
        .x_label_area_size(52)
        .y_label_area_size(74)
        .build_cartesian_2d(
            (n_lo..x_hi).log_scale(),
            (y_lo * 0.7..y_hi * 1.4).log_scale(),
        )
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(6)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| tick(*y))
        .label_style(font(15.0))
        .axis_desc_style(font(17.0))
        .light_line_style(BLACK.mix(0.05))
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}
