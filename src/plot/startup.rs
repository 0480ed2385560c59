//! The start-up of the roll: Omega*(t), the eye's path in the box, and extra series.

use std::path::Path;

use plotters::prelude::*;

use super::axis::{Axis, NonPositive, Num, extent, fmt_num};
use super::canvas::{
    Area, PANEL_FRAME, PANEL_TOP, Panel, PlotError, check_box, check_finite, check_len, in_box,
    input_error, line_style, palette, render_figure, segments, viridis,
};

/// The start-up of the roll: Omega*(t), the eye's path, and optional extra series.
pub struct Startup<'a> {
    pub title: String,
    pub time: &'a [f64],
    /// Omega* at each time; NaN means "no roll yet".
    pub omega: &'a [f64],
    pub eye_r: &'a [f64],
    pub eye_z: &'a [f64],
    /// Extent of the box, for the eye's path.
    pub radius: f64,
    pub height: f64,
    /// Drawn as a vertical dashed line.
    pub formation_time: Option<f64>,
    /// 90 % of it is drawn as a horizontal dashed line.
    pub steady_omega: Option<f64>,
    /// Extra series against time, e.g. ("η_wall - η_axis at z* = 1", values); a third panel.
    pub extra: Vec<(String, &'a [f64])>,
}

const TIME_DESC: &str = "time t* = t √(g / d)";
const STARTUP_WIDTH: u32 = 1200;
const STARTUP_LEFT: u32 = 740;

fn startup_size(with_extra: bool) -> (u32, u32) {
    (STARTUP_WIDTH, if with_extra { 960 } else { 680 })
}

/// The box's chart within `area`: physical aspect, centred.
fn box_area<'b>(area: &Area<'b>, radius: f64, height: f64, caption_h: u32) -> Area<'b> {
    let (w, h) = area.dim_in_pixel();
    let (frame_w, frame_h) = (PANEL_FRAME.0, PANEL_FRAME.1 + caption_h);
    let avail_w = f64::from(w.saturating_sub(frame_w + 10));
    let avail_h = f64::from(h.saturating_sub(frame_h + 10));
    let s = (avail_w / radius).min(avail_h / height);
    let pw = (s * radius).round().max(40.0) as u32;
    let ph = (s * height).round().max(40.0) as u32;
    let (cw, ch) = (pw + frame_w, ph + frame_h);
    area.clone().shrink(
        ((w.saturating_sub(cw)) / 2, (h.saturating_sub(ch)) / 2),
        (cw, ch),
    )
}

/// The points (t, v) of a series against time, missing where v is not finite or t not `t_ok`.
fn against_time<'v>(
    time: &'v [f64],
    v: &'v [f64],
    t_ok: impl Fn(f64) -> bool + 'v,
) -> impl Iterator<Item = Option<(f64, f64)>> + 'v {
    time.iter()
        .zip(v)
        .map(move |(t, v)| (t_ok(*t) && v.is_finite()).then_some((*t, *v)))
}

/// Writes the start-up of the roll: Omega*(t), the eye's path in the box, and the extra series.
pub fn startup(path: &Path, s: &Startup) -> Result<(), PlotError> {
    let n = s.time.len();
    if n == 0 {
        return Err(input_error(path, "startup: time is empty"));
    }
    let mut series = vec![("omega", s.omega), ("eye_r", s.eye_r), ("eye_z", s.eye_z)];
    series.extend(s.extra.iter().map(|(name, v)| (name.as_str(), *v)));
    for (name, v) in &series {
        let what = format!("startup: series '{name}'");
        check_len(path, &what, v.len(), "time", n)?;
    }
    check_box(path, s.radius, s.height)?;
    // Log time if the positive times span more than two decades; t <= 0 is then left out.
    let t_fit = Axis::fit_span(s.time.iter().copied(), 100.0, NonPositive::Skip);
    let log_time = t_fit.is_some_and(|a| a.log);
    let t_ok = move |t: f64| t.is_finite() && (!log_time || t > 0.0);
    for (name, v) in &series {
        let what = format!("startup: series '{name}'");
        check_finite(path, &what, v, s.time, t_ok)?;
    }
    let t_axis = t_fit.ok_or_else(|| input_error(path, "startup: time has no usable values"))?;
    // Linear time starts at the first time, without a margin.
    let t_axis = match extent(s.time.iter().copied(), false) {
        Some((lo, _)) if !log_time => Axis { lo, ..t_axis },
        _ => t_axis,
    };
    let target = s.steady_omega.filter(|w| w.is_finite()).map(|w| 0.9 * w);
    // The values of a series at usable times.
    let values = |v| against_time(s.time, v, t_ok).flatten().map(|(_, v)| v);
    let omega_axis =
        Axis::fit(values(s.omega).chain(target), false, true).expect("checked above: finite omega");
    let formation = s.formation_time.filter(|t| t_axis.contains(*t));
    let extra_axis = if s.extra.is_empty() {
        None
    } else {
        Axis::fit(s.extra.iter().flat_map(|(_, v)| values(v)), false, false)
    };
    let size = startup_size(extra_axis.is_some());

    render_figure(path, size, &s.title, |_, body| {
        let (left, right) = body.split_horizontally(STARTUP_LEFT);
        let (omega_area, extra_area) = if extra_axis.is_some() {
            let (a, b) = left.split_vertically((size.1 - PANEL_TOP) / 2);
            (a, Some(b))
        } else {
            (left, None)
        };

        // Omega*(t).
        let omega_desc = "Ω* (angular velocity at the eye)";
        let mut panel = Panel::new(
            &omega_area,
            (t_axis, omega_axis),
            None,
            TIME_DESC,
            omega_desc,
        )?;
        panel.line(
            against_time(s.time, s.omega, t_ok),
            line_style(palette(0)),
            Some("Ω*"),
        )?;
        if let Some(tf) = formation {
            let label = format!("roll formed, t* = {}", fmt_num(tf, Num::Value));
            let (from, to) = ((tf, omega_axis.lo), (tf, omega_axis.hi));
            panel.dashed(from, to, line_style(palette(3)), Some(&label))?;
        }
        if let Some(w) = target {
            let label = format!("90% of steady Ω* = {}", fmt_num(w, Num::Value));
            let (from, to) = ((t_axis.lo, w), (t_axis.hi, w));
            panel.dashed(from, to, line_style(palette(7)), Some(&label))?;
        }
        panel.legend(1 + usize::from(formation.is_some()) + usize::from(target.is_some()))?;

        // Extra series.
        if let (Some(area), Some(y_axis)) = (&extra_area, extra_axis) {
            let mut panel = Panel::new(area, (t_axis, y_axis), None, TIME_DESC, "")?;
            for (k, (label, v)) in s.extra.iter().enumerate() {
                panel.line(
                    against_time(s.time, v, t_ok),
                    line_style(palette(k + 1)),
                    Some(label),
                )?;
            }
            panel.legend(s.extra.len())?;
        }

        // The eye's path, coloured by time.
        let caption_h = 34;
        let area = box_area(&right, s.radius, s.height, caption_h);
        let mut panel = Panel::new(
            &area,
            (Axis::lin(0.0, s.radius), Axis::lin(0.0, s.height)),
            Some("eye of the roll (dark: early, light: late)"),
            "r / d",
            "z / d",
        )?;
        let path_pts: Vec<Option<(f64, f64, f64)>> = (0..n)
            .map(|k| {
                let (t, r, z) = (s.time[k], s.eye_r[k], s.eye_z[k]);
                (t_ok(t) && in_box((r, z), s.radius, s.height)).then_some((t, r, z))
            })
            .collect();
        let present: Vec<(f64, f64, f64)> = path_pts.iter().flatten().copied().collect();
        // Colour by time from the eye's first appearance (dark) to its last (light; the
        // palest yellow is left out, it would not show on white).
        let (f0, f1) = match (present.first(), present.last()) {
            (Some(a), Some(b)) => (t_axis.frac(a.0), t_axis.frac(b.0)),
            _ => (0.0, 1.0),
        };
        let colour_of = |t: f64| {
            let f = if f1 > f0 {
                (t_axis.frac(t) - f0) / (f1 - f0)
            } else {
                1.0
            };
            viridis(0.85 * f)
        };
        for seg in segments(path_pts.iter().copied()) {
            let rz: Vec<(f64, f64)> = seg.iter().map(|p| (p.1, p.2)).collect();
            panel.occupied.add_polyline(&rz);
            panel.chart.draw_series(seg.windows(2).map(|w| {
                PathElement::new(
                    vec![(w[0].1, w[0].2), (w[1].1, w[1].2)],
                    colour_of(w[1].0).stroke_width(3),
                )
            }))?;
        }
        if let (Some(first), Some(last)) = (present.first(), present.last()) {
            let start = format!("start, t* = {}", fmt_num(first.0, Num::Value));
            let end = format!("end, t* = {}", fmt_num(last.0, Num::Value));
            panel.circles([(first.1, first.2)], 7, BLACK.stroke_width(2), &start)?;
            panel.circles([(last.1, last.2)], 7, palette(3).filled(), &end)?;
            panel.legend(2)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::super::testing::{Out, dark_pixels, load};
    use super::*;
    use image::RgbImage;

    fn startup_data() -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let time: Vec<f64> = (0..400).map(|k| 0.5 * 1.02f64.powi(k)).collect();
        // NaN (no roll) before t* = 20.
        let after_20 = |f: fn(f64) -> f64| -> Vec<f64> {
            time.iter()
                .map(|t| if *t < 20.0 { f64::NAN } else { f(*t) })
                .collect()
        };
        let omega = after_20(|t| 0.02 * (1.0 - (-(t - 20.0) / 300.0).exp()));
        let eye_r = after_20(|t| 3.0 + 3.5 * (1.0 - (-t / 500.0).exp()));
        let eye_z = after_20(|t| 16.0 - 5.0 * (1.0 - (-t / 800.0).exp()));
        (time, omega, eye_r, eye_z)
    }

    /// A start-up in a 12.5 x 25 box, without formation time, steady Omega* or extra series.
    fn history<'a>(
        title: &str,
        time: &'a [f64],
        omega: &'a [f64],
        eye_r: &'a [f64],
        eye_z: &'a [f64],
    ) -> Startup<'a> {
        Startup {
            title: title.into(),
            time,
            omega,
            eye_r,
            eye_z,
            radius: 12.5,
            height: 25.0,
            formation_time: None,
            steady_omega: None,
            extra: vec![],
        }
    }

    #[test]
    fn startup_skips_missing_omega_and_adds_a_panel_for_extra_series() {
        let out = Out::new("startup");
        let (time, omega, eye_r, eye_z) = startup_data();
        let contrast: Vec<f64> = time
            .iter()
            .map(|t| 0.1 * (1.0 - (-t / 200.0).exp()))
            .collect();
        let mut s = Startup {
            formation_time: Some(20.0),
            steady_omega: Some(0.0199),
            ..history("start-up", &time, &omega, &eye_r, &eye_z)
        };
        let path = out.path("startup.png");
        startup(&path, &s).unwrap();
        assert_eq!(load(&path).dimensions(), startup_size(false));
        s.extra = vec![("η_wall - η_axis at z* = 1".into(), &contrast)];
        let path = out.path("startup_extra.png");
        startup(&path, &s).unwrap();
        let img = load(&path);
        assert_eq!(img.dimensions(), startup_size(true));
        assert!(dark_pixels(&img, 0..1200, 0..40) > 100, "no title text");

        // Linear time from t = 0 (a short run).
        let lin: Vec<f64> = (0..100).map(|k| k as f64).collect();
        let s_lin = Startup {
            time: &lin,
            omega: &omega[..100],
            eye_r: &eye_r[..100],
            eye_z: &eye_z[..100],
            extra: vec![],
            ..s
        };
        let s_lin = Startup {
            omega: &omega[300..],
            eye_r: &eye_r[300..],
            eye_z: &eye_z[300..],
            ..s_lin
        };
        startup(&out.path("startup_linear.png"), &s_lin).unwrap();

        let nan = vec![f64::NAN; time.len()];
        let none = history("x", &time, &nan, &eye_r, &eye_z);
        let err = startup(&out.path("none.png"), &none).unwrap_err();
        assert!(err.to_string().contains("'omega'"), "{err}");
        let short = Startup {
            omega: &omega[..3],
            ..none
        };
        let err = startup(&out.path("short.png"), &short).unwrap_err();
        assert!(err.to_string().contains("'omega' has 3 values"), "{err}");
    }

    /// Pixels of exactly colour `c` (plotters' lines are not anti-aliased).
    fn count_colour(img: &RgbImage, c: RGBColor) -> usize {
        img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count()
    }

    #[test]
    fn missing_omega_is_a_gap_not_a_line_to_zero() {
        let out = Out::new("startup_gap");
        // A linear time axis (less than two decades), the NaN half on the left.
        let time: Vec<f64> = (0..200).map(|k| f64::from(k) + 10.0).collect();
        let mut omega = vec![f64::NAN; 200];
        omega[100..].fill(1.0);
        let eye: Vec<f64> = vec![5.0; 200];
        let s = history("gap", &time, &omega, &eye, &eye);
        let path = out.path("gap.png");
        startup(&path, &s).unwrap();
        let gap = count_colour(&load(&path), palette(0));
        // The same history with zeros instead of NaN: a line along the bottom and a step.
        let mut zeros = omega.clone();
        zeros[..100].fill(0.0);
        let path = out.path("zeros.png");
        startup(&path, &Startup { omega: &zeros, ..s }).unwrap();
        let zero = count_colour(&load(&path), palette(0));
        // The plot is ~620 px wide and the line 2 px thick: ~620 px of line for half of it.
        assert!(gap > 400, "{gap} line pixels");
        assert!(zero > gap + 800, "{zero} with zeros vs {gap} with NaN");
    }

    #[test]
    fn log_time_leaves_out_t_zero() {
        let out = Out::new("startup_t0");
        let (mut time, omega, eye_r, eye_z) = startup_data();
        time[0] = 0.0;
        let s = Startup {
            formation_time: Some(0.0),
            ..history("t = 0 first", &time, &omega, &eye_r, &eye_z)
        };
        startup(&out.path("t0.png"), &s).unwrap();
    }
}
