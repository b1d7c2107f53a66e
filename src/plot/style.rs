//! One look per line across every Figure 4 (Rock Sample, its time panels, CDAP, MOS): the
//! colour names the planner, the marker shape its belief or search setting, a filled marker
//! the smart (preferred-action) rollout, a dashed line a fresh tree every step. A look is a
//! function of the line's planner and settings alone, never of its place in a record, so a
//! reader follows one planner from panel to panel and from figure to figure.
//!
//! | colour | planner |
//! |---|---|
//! | blue | POMCP |
//! | vermillion | OO-POMCP |
//! | bluish green | FV-POMCP |
//! | reddish purple | DESPOT |
//! | sky blue | AR-DESPOT |
//! | orange | OO-DESPOT |
//! | yellow | OO-AR-DESPOT |
//! | greys | MOS's baselines (Known, Random) |
//!
//! | marker | setting |
//! |---|---|
//! | circle | the planner's own defaults (POMCP: the rescue; FV-POMCP: every object apart) |
//! | square | a UCB constant of the line's own, FV-POMCP's factors of 2 or 4 and more, MOS's first sensor |
//! | diamond | POMCP's reference deprivation rule, FV-POMCP's global backup |
//! | cross (×) | POMCP's weighted filter |
//! | down triangle | MOS's second sensor, FV-POMCP's factors of 3 |
//!
//! The reference runs are hollow black up-triangles drawn beneath the lines.

use super::{draw_err, font, LegendEntry};
use crate::error::Result;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// A marker's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mark {
    Circle,
    Square,
    Diamond,
    Cross,
    TriangleDown,
    /// The reference runs' (always hollow, black).
    TriangleUp,
}

/// How one line is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Look {
    pub color: RGBColor,
    pub mark: Mark,
    pub filled: bool,
    pub dashed: bool,
}

/// The planner's colour (Okabe-Ito's palette, the yellow darkened to show on white); an
/// unknown name gets black.
pub(crate) fn planner_color(name: &str) -> RGBColor {
    match name {
        "POMCP" => RGBColor(0, 114, 178),
        "OO-POMCP" => RGBColor(213, 94, 0),
        "FV-POMCP" => RGBColor(0, 158, 115),
        "DESPOT" => RGBColor(204, 121, 167),
        "AR-DESPOT" => RGBColor(86, 180, 233),
        "OO-DESPOT" => RGBColor(230, 159, 0),
        "OO-AR-DESPOT" => RGBColor(204, 187, 68),
        "Known" => RGBColor(60, 60, 60),
        "Random" => RGBColor(150, 150, 150),
        _ => RGBColor(0, 0, 0),
    }
}

/// The shape for a line's settings text (its label after the planner's name).
pub(crate) fn mark_for(settings: &str) -> Mark {
    if settings.contains("weighted filter") {
        Mark::Cross
    } else if settings.contains("reference rule") || settings.contains("global backup") {
        Mark::Diamond
    } else if settings.contains("sensor .90") || settings.contains("factors of 3") {
        Mark::TriangleDown
    } else if settings.contains("c = ")
        || settings.contains("factors of")
        || settings.contains("sensor")
    {
        Mark::Square
    } else {
        Mark::Circle
    }
}

/// The look of a line: `planner` as [`planner_color`] names it, `settings` as [`mark_for`]
/// reads it.
pub(crate) fn look(planner: &str, settings: &str, smart: bool, reuse: bool) -> Look {
    Look {
        color: planner_color(planner),
        mark: mark_for(settings),
        filled: smart,
        dashed: !reuse,
    }
}

/// The look of the reference runs.
pub(crate) const REFERENCE: Look = Look {
    color: RGBColor(0, 0, 0),
    mark: Mark::TriangleUp,
    filled: false,
    dashed: false,
};

/// The marker of `look` at `at`, `r` pixels across its half: a plotters element, drawn by
/// `draw_series` in chart coordinates or by `DrawingArea::draw` in pixels.
pub(crate) struct Marker<C> {
    at: C,
    look: Look,
    r: i32,
}

/// [`Marker`] at `at`.
pub(crate) fn marker<C>(at: C, look: Look, r: i32) -> Marker<C> {
    Marker { at, look, r }
}

impl<'a, C> PointCollection<'a, C> for &'a Marker<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for Marker<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> std::result::Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let (r, look) = (self.r, self.look);
        let stroke = look.color.stroke_width(2);
        let fill = if look.filled {
            look.color.filled()
        } else {
            WHITE.filled()
        };
        let at = |pts: &[(i32, i32)]| -> Vec<BackendCoord> {
            pts.iter().map(|&(dx, dy)| (x + dx, y + dy)).collect()
        };
        let d = r + r / 3;
        let shape: Vec<(i32, i32)> = match look.mark {
            Mark::Circle => {
                backend.draw_circle((x, y), r as u32, &fill, true)?;
                return backend.draw_circle((x, y), r as u32, &stroke, false);
            }
            Mark::Cross => {
                let thick = look.color.stroke_width(3);
                backend.draw_line((x - r, y - r), (x + r, y + r), &thick)?;
                return backend.draw_line((x - r, y + r), (x + r, y - r), &thick);
            }
            Mark::Square => vec![(-r, -r), (r, -r), (r, r), (-r, r)],
            Mark::Diamond => vec![(0, -d), (d, 0), (0, d), (-d, 0)],
            Mark::TriangleDown => vec![(-r, -r), (r, -r), (0, r)],
            Mark::TriangleUp => vec![(-r, r), (r, r), (0, -r)],
        };
        backend.fill_polygon(at(&shape), &fill)?;
        let mut closed = shape.clone();
        closed.push(shape[0]);
        backend.draw_path(at(&closed), &stroke)
    }
}

/// One line of `(x, mean, se)` points in `look`: the line, its ± 1 SE bars and its markers.
pub(crate) fn draw_line<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    pts: &[(f64, f64, f64)],
    look: Look,
) -> Result<()> {
    let line = pts.iter().map(|p| (p.0, p.1));
    let stroke = look.color.stroke_width(2);
    if look.dashed {
        chart.draw_series(DashedLineSeries::new(line, 8, 5, stroke))
    } else {
        chart.draw_series(LineSeries::new(line, stroke))
    }
    .map_err(draw_err)?;
    chart
        .draw_series(pts.iter().map(|&(x, m, se)| {
            ErrorBar::new_vertical(x, m - se, m, m + se, look.color.stroke_width(1), 8)
        }))
        .map_err(draw_err)?;
    chart
        .draw_series(pts.iter().map(|&(x, m, _)| marker((x, m), look, 5)))
        .map_err(draw_err)?;
    Ok(())
}

/// A legend in its own strip, entries in `columns` columns, each a line sample with its
/// marker, if any, at the sample's middle.
pub(crate) fn marked_legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(LegendEntry, Option<Look>)],
    columns: usize,
) -> Result<()> {
    let (w, _) = area.dim_in_pixel();
    let col_w = (w as i32 - 40) / columns.max(1) as i32;
    for (i, ((label, color, width, dashed), mark)) in entries.iter().enumerate() {
        let x = 30 + (i % columns) as i32 * col_w;
        let y = 18 + (i / columns) as i32 * 26;
        let style = color.stroke_width(*width);
        if *dashed {
            for k in 0..4 {
                area.draw(&PathElement::new(
                    vec![(x + 10 * k, y), (x + 10 * k + 6, y)],
                    style,
                ))
                .map_err(draw_err)?;
            }
        } else {
            area.draw(&PathElement::new(vec![(x, y), (x + 36, y)], style))
                .map_err(draw_err)?;
        }
        if let Some(look) = mark {
            area.draw(&marker((x + 18, y), *look, 6))
                .map_err(draw_err)?;
        }
        area.draw(&Text::new(label.clone(), (x + 46, y - 9), font(16.0)))
            .map_err(draw_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair of distinct lines that share a Figure 4 panel in the committed definitions
    /// differs in colour, shape, fill or dash; and a line's look does not depend on the record
    /// it is drawn from (the same planner and settings in two figures look the same).
    #[test]
    fn lines_of_a_panel_are_told_apart_and_a_line_looks_the_same_everywhere() {
        use crate::experiment::sweep::fig4::Fig4Def;
        let mut seen: std::collections::BTreeMap<String, String> = Default::default();
        for name in [
            "fig4-rocksample",
            "fig4-rocksample-time",
            "fig4-cdap",
            "fig4-cdap-time",
        ] {
            let path = format!("{}/analysis/{name}.json", env!("CARGO_MANIFEST_DIR"));
            let def: Fig4Def =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let mut panels: std::collections::BTreeMap<String, Vec<(String, String)>> =
                Default::default();
            for s in &def.series {
                let key = format!("{:?}", super::super::fig4::series_look(s));
                let line = s.line_name();
                let was = seen.insert(line.clone(), key.clone());
                assert!(
                    was.is_none_or(|w| w == key),
                    "{line} looks different in {name}"
                );
                panels.entry(s.panel()).or_default().push((line, key));
            }
            for (panel, lines) in panels {
                for (i, a) in lines.iter().enumerate() {
                    for b in &lines[i + 1..] {
                        assert!(
                            a.0 == b.0 || a.1 != b.1,
                            "{name} {panel}: {} and {} look alike",
                            a.0,
                            b.0
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn shapes_follow_the_settings() {
        assert_eq!(mark_for("smart rollout, rescue"), Mark::Circle);
        assert_eq!(mark_for("smart rollout, c = 5, rescue"), Mark::Square);
        assert_eq!(mark_for("legal rollout, reference rule"), Mark::Diamond);
        assert_eq!(
            mark_for("legal rollout, weighted filter, reference rule"),
            Mark::Cross
        );
        assert_eq!(mark_for("OO-POMCP, sensor .95/.5"), Mark::Square);
        assert_eq!(mark_for("OO-POMCP, sensor .90/1.0"), Mark::TriangleDown);
    }
}
