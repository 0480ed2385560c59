//! Parameter sweeps: Omega* and the eye against the swept parameter.

use std::path::Path;

use plotters::prelude::*;

use super::axis::{Axis, NonPositive};
use super::canvas::{
    Area, NOT_CONVERGED, Panel, PlotError, check_finite, check_len, input_error, palette,
    render_figure,
};

/// A parameter sweep: Omega* and the eye against the parameter (like Figs 13, 15).
pub struct SweepPlot<'a> {
    pub title: String,
    /// Name of the parameter, with units, for the x axis.
    pub parameter: String,
    pub x: &'a [f64],
    pub omega: &'a [f64],
    pub eye_r: &'a [f64],
    pub eye_z: &'a [f64],
    /// Non-converged points are drawn hollow and grey.
    pub converged: &'a [bool],
}

const SWEEP_SIZE: (u32, u32) = (1200, 640);

/// Writes Omega* and the eye (r*, z*) against the swept parameter.
pub fn sweep(path: &Path, s: &SweepPlot) -> Result<(), PlotError> {
    let n = s.x.len();
    if n == 0 {
        return Err(input_error(path, "sweep: x is empty"));
    }
    let lens = [
        ("omega", s.omega.len()),
        ("eye_r", s.eye_r.len()),
        ("eye_z", s.eye_z.len()),
        ("converged", s.converged.len()),
    ];
    for (name, len) in lens {
        check_len(path, &format!("sweep: '{name}'"), len, "x", n)?;
    }
    for (name, v) in [("omega", s.omega), ("eye_r", s.eye_r), ("eye_z", s.eye_z)] {
        check_finite(path, &format!("sweep: '{name}'"), v, s.x, f64::is_finite)?;
    }
    // A log x axis if the (all positive) values span more than two decades.
    let x_axis = Axis::fit_span(s.x.iter().copied(), 100.0, NonPositive::Linear)
        .ok_or_else(|| input_error(path, "sweep: x has no finite values"))?;
    let mut order: Vec<usize> = (0..n).filter(|k| s.x[*k].is_finite()).collect();
    order.sort_by(|a, b| s.x[*a].total_cmp(&s.x[*b]));
    let omega_axis = Axis::fit(s.omega.iter().copied(), false, true).expect("checked above");
    let eye_axis =
        Axis::fit(s.eye_r.iter().chain(s.eye_z).copied(), false, true).expect("checked above");
    let any_unconverged = order.iter().any(|k| !s.converged[*k]);

    render_figure(path, SWEEP_SIZE, &s.title, |_, body| {
        let (left, right) = body.split_horizontally(SWEEP_SIZE.0 / 2);
        type Lines<'l> = Vec<(&'l str, &'l [f64])>;
        let panels: [(&Area, Axis, &str, Lines); 2] = [
            (
                &left,
                omega_axis,
                "Ω* (angular velocity at the eye)",
                vec![("Ω*", s.omega)],
            ),
            (
                &right,
                eye_axis,
                "eye of the roll / d",
                vec![("eye r*", s.eye_r), ("eye z*", s.eye_z)],
            ),
        ];
        for (p, (area, y_axis, y_desc, lines)) in panels.into_iter().enumerate() {
            let mut panel = Panel::new(area, (x_axis, y_axis), None, &s.parameter, y_desc)?;
            let hollow = NOT_CONVERGED.stroke_width(2);
            for (k, (label, v)) in lines.iter().enumerate() {
                let colour = palette(2 * p + k);
                let pts = order
                    .iter()
                    .map(|i| (v[*i].is_finite()).then_some((s.x[*i], v[*i])));
                panel.line(pts, colour.mix(0.6).stroke_width(2), None)?;
                let at = |converged: bool| {
                    order
                        .iter()
                        .filter(move |i| v[**i].is_finite() && s.converged[**i] == converged)
                        .map(|i| (s.x[*i], v[*i]))
                };
                panel.circles(at(true), 6, colour.filled(), label)?;
                for c in at(false) {
                    panel.chart.draw_series([
                        Circle::new(c, 6, WHITE.filled()),
                        Circle::new(c, 6, hollow),
                    ])?;
                }
            }
            if any_unconverged {
                panel.circles([], 6, hollow, "not converged")?;
            }
            panel.legend(lines.len() + usize::from(any_unconverged))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::super::testing::{Out, load};
    use super::*;

    #[test]
    fn sweep_marks_unconverged_points_and_skips_nan() {
        let out = Out::new("sweep");
        let x = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0];
        let omega = [0.0, 0.004, 0.01, f64::NAN, 0.021, 0.025, 0.027];
        let eye_r = [f64::NAN, 5.0, 5.5, 6.0, 6.2, 6.3, 6.4];
        let eye_z = [f64::NAN, 9.0, 10.0, 11.0, 11.5, 11.8, 12.0];
        let converged = [true, true, true, true, false, true, false];
        let s = SweepPlot {
            title: "sweep".into(),
            parameter: "dimensionless acceleration Γ".into(),
            x: &x,
            omega: &omega,
            eye_r: &eye_r,
            eye_z: &eye_z,
            converged: &converged,
        };
        let path = out.path("sweep.png");
        sweep(&path, &s).unwrap();
        assert_eq!(load(&path).dimensions(), SWEEP_SIZE);
        let nan = [f64::NAN; 7];
        let err = sweep(&out.path("nan.png"), &SweepPlot { eye_z: &nan, ..s }).unwrap_err();
        assert!(err.to_string().contains("'eye_z'"), "{err}");
    }
}
