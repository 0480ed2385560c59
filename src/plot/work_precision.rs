//! Work-precision diagrams: relative error against wall time, log-log.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::{Axis, Num, fmt_num};
use super::canvas::{
    LABEL_SIZE, LEGEND_SIZE, Panel, PlotError, check_len, font, input_error, palette, render_figure,
};

/// A work-precision diagram: relative error against wall time, log-log.
pub struct WorkPrecision<'a> {
    pub title: String,
    pub series: Vec<WorkSeries<'a>>,
    /// Optional tolerance (relative, e.g. 0.01), drawn as a dashed line labelled "1%".
    pub tolerance: Option<f64>,
}

/// One quantity of a work-precision diagram (eye r*, eye z*, Omega*, ...).
pub struct WorkSeries<'a> {
    pub label: String,
    pub wall_seconds: &'a [f64],
    /// Relative error; non-positive and NaN points are skipped.
    pub error: &'a [f64],
    /// Label of each point, e.g. its grid "24x48"; empty for no labels.
    pub point_labels: Vec<String>,
}

const WORK_SIZE: (u32, u32) = (1000, 720);

/// The outline of marker shape `k` (circle, triangle, square, diamond, ...) in pixels
/// around its centre.
fn marker_outline(k: usize) -> Vec<(i32, i32)> {
    match k % 4 {
        0 => (0..16)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::PI / 8.0;
                (
                    (6.0 * a.cos()).round() as i32,
                    (6.0 * a.sin()).round() as i32,
                )
            })
            .collect(),
        1 => vec![(0, -7), (7, 5), (-7, 5)],
        2 => vec![(-5, -5), (5, -5), (5, 5), (-5, 5)],
        _ => vec![(0, -7), (7, 0), (0, 7), (-7, 0)],
    }
}

/// Writes relative error against wall time, log-log, one series per quantity.
pub fn work_precision(path: &Path, w: &WorkPrecision) -> Result<(), PlotError> {
    if w.series.is_empty() {
        return Err(input_error(path, "work-precision: there are no series"));
    }
    let ok = |t: f64, e: f64| t.is_finite() && t > 0.0 && e.is_finite() && e > 0.0;
    for s in &w.series {
        let what = |name: &str| format!("work-precision series '{}': {name}", s.label);
        let n = s.wall_seconds.len();
        check_len(path, &what("error"), s.error.len(), "wall_seconds", n)?;
        if !s.point_labels.is_empty() {
            let len = s.point_labels.len();
            check_len(path, &what("point_labels"), len, "error", s.error.len())?;
        }
        if !s.wall_seconds.iter().zip(s.error).any(|(t, e)| ok(*t, *e)) {
            return Err(input_error(
                path,
                format!(
                    "work-precision series '{}' has no point with positive finite time and error",
                    s.label
                ),
            ));
        }
    }
    let points = |s: &WorkSeries| -> Vec<(f64, f64, usize)> {
        let mut p: Vec<_> = (0..s.error.len())
            .filter(|k| ok(s.wall_seconds[*k], s.error[*k]))
            .map(|k| (s.wall_seconds[k], s.error[k], k))
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    };
    let tolerance = w.tolerance.filter(|t| t.is_finite() && *t > 0.0);
    let x_axis = Axis::fit(
        w.series
            .iter()
            .flat_map(|s| points(s).into_iter().map(|p| p.0)),
        true,
        false,
    )
    .expect("checked above");
    let y_axis = Axis::fit(
        w.series
            .iter()
            .flat_map(|s| points(s).into_iter().map(|p| p.1))
            .chain(tolerance),
        true,
        false,
    )
    .expect("checked above");

    render_figure(path, WORK_SIZE, &w.title, |root, body| {
        let mut panel = Panel::new(
            body,
            (x_axis, y_axis),
            None,
            "wall time / s",
            "relative error",
        )?;
        if let Some(tol) = tolerance {
            let style = BLACK.mix(0.55).stroke_width(2);
            panel.dashed((x_axis.lo, tol), (x_axis.hi, tol), style, None)?;
            let (x, y) = panel.chart.backend_coord(&(x_axis.hi, tol));
            let text = fmt_num(100.0 * tol, Num::Tick) + "%";
            root.draw_text(
                &text,
                &font(LEGEND_SIZE)
                    .color(&BLACK.mix(0.7))
                    .pos(Pos::new(HPos::Right, VPos::Bottom)),
                (x - 6, y - 6),
            )?;
        }
        for (k, s) in w.series.iter().enumerate() {
            let colour = palette(k);
            let pts = points(s);
            let line = pts.iter().map(|p| Some((p.0, p.1)));
            panel.line(line, colour.stroke_width(2), None)?;
            let style = colour.filled();
            panel
                .chart
                .draw_series(pts.iter().map(|p| {
                    EmptyElement::at((p.0, p.1)) + Polygon::new(marker_outline(k), style)
                }))?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    let outline: Vec<_> = marker_outline(k)
                        .into_iter()
                        .map(|(dx, dy)| (x + 12 + dx, y + dy))
                        .collect();
                    Polygon::new(outline, style)
                });
        }
        // Point labels after all lines, so that no line crosses them; each in the first free
        // place around its point inside the plot area.
        let (area_x, area_y) = panel.chart.plotting_area().get_pixel_range();
        // Drawn point labels: box (x0, y0, x1, y1), text, and the pixel x of the point.
        let mut placed: Vec<(i32, i32, i32, i32, String, i32)> = vec![];
        for (k, s) in w.series.iter().enumerate() {
            if s.point_labels.is_empty() {
                continue;
            }
            let colour = palette(k);
            let label_style = font(LABEL_SIZE).color(&colour);
            for p in &points(s) {
                let text = &s.point_labels[p.2];
                if text.is_empty() {
                    continue;
                }
                let (px, py) = panel.chart.backend_coord(&(p.0, p.1));
                let (tw, th) = root.estimate_text_size(text, &label_style)?;
                let (tw, th) = (tw as i32, th as i32);
                // The same label already drawn at this x (the same run) is enough.
                if placed.iter().any(|q| q.4 == *text && (q.5 - px).abs() <= 3) {
                    continue;
                }
                let candidates = [
                    (px + 9, py - th - 6),
                    (px + 9, py + 6),
                    (px - 9 - tw, py - th - 6),
                    (px - 9 - tw, py + 6),
                ];
                let inside = |(x, y): (i32, i32)| {
                    x >= area_x.start + 2
                        && x + tw < area_x.end - 2
                        && y >= area_y.start + 2
                        && y + th < area_y.end - 2
                };
                let free = |(x, y): (i32, i32)| {
                    placed
                        .iter()
                        .all(|q| x + tw < q.0 || q.2 < x || y + th < q.1 || q.3 < y)
                };
                let Some((x, y)) = candidates
                    .iter()
                    .copied()
                    .find(|c| inside(*c) && free(*c))
                    .or_else(|| candidates.iter().copied().find(|c| inside(*c)))
                else {
                    continue;
                };
                root.draw_text(text, &label_style, (x, y))?;
                placed.push((x, y, x + tw, y + th, text.clone(), px));
            }
        }
        panel.legend(w.series.len())?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::super::testing::{Out, load};
    use super::*;

    #[test]
    fn work_precision_is_log_log_and_rejects_series_without_valid_points() {
        let out = Out::new("work_precision");
        let wall = [2.0, 9.0, 40.0, 170.0];
        let e_r = [0.08, 0.02, 0.005, 0.0012];
        let e_z = [0.05, 0.011, f64::NAN, 0.0008];
        let e_w = [0.2, 0.06, 0.015, 0.0];
        let labels: Vec<String> = ["12x24", "24x48", "48x96", "96x192"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let w = WorkPrecision {
            title: "work-precision".into(),
            series: vec![
                WorkSeries {
                    label: "eye r*".into(),
                    wall_seconds: &wall,
                    error: &e_r,
                    point_labels: labels.clone(),
                },
                WorkSeries {
                    label: "eye z*".into(),
                    wall_seconds: &wall,
                    error: &e_z,
                    point_labels: labels.clone(),
                },
                WorkSeries {
                    label: "Ω*".into(),
                    wall_seconds: &wall,
                    error: &e_w,
                    point_labels: labels.clone(),
                },
            ],
            tolerance: Some(0.01),
        };
        let path = out.path("work.png");
        work_precision(&path, &w).unwrap();
        assert_eq!(load(&path).dimensions(), WORK_SIZE);

        let bad = [0.0, -1.0, f64::NAN, 0.0];
        let w = WorkPrecision {
            title: "x".into(),
            series: vec![WorkSeries {
                label: "Ω*".into(),
                wall_seconds: &wall,
                error: &bad,
                point_labels: vec![],
            }],
            tolerance: None,
        };
        let err = work_precision(&out.path("bad.png"), &w).unwrap_err();
        assert!(err.to_string().contains("'Ω*'"), "{err}");
        let none = WorkPrecision {
            title: "x".into(),
            series: vec![],
            tolerance: None,
        };
        assert!(work_precision(&out.path("none.png"), &none).is_err());
    }
}
