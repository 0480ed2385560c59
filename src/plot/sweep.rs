//! Parameter sweeps: Omega* and the eye against the swept parameter.

use std::path::Path;

use plotters::prelude::*;

use super::axis::{Axis, positive_ratio};
use super::canvas::{
    Area, NOT_CONVERGED, Occupancy, PANEL_TOP, PlotError, chart_on, draw_legend, draw_line,
    draw_mesh, draw_title, input_error, palette, render,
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
        if len != n {
            return Err(input_error(
                path,
                format!("sweep: '{name}' has {len} values but x has {n}"),
            ));
        }
    }
    for (name, v) in [("omega", s.omega), ("eye_r", s.eye_r), ("eye_z", s.eye_z)] {
        if !v
            .iter()
            .zip(s.x)
            .any(|(v, x)| v.is_finite() && x.is_finite())
        {
            return Err(input_error(
                path,
                format!("sweep: '{name}' has no finite values"),
            ));
        }
    }
    let lin_x = Axis::fit(s.x.iter().copied(), false, false)
        .ok_or_else(|| input_error(path, "sweep: x has no finite values"))?;
    let all_positive = s.x.iter().all(|x| !x.is_finite() || *x > 0.0);
    let x_axis = match Axis::fit(s.x.iter().copied(), true, false) {
        Some(a) if all_positive && positive_ratio(s.x.iter().copied()) > 100.0 => a,
        _ => lin_x,
    };
    let mut order: Vec<usize> = (0..n).filter(|k| s.x[*k].is_finite()).collect();
    order.sort_by(|a, b| s.x[*a].total_cmp(&s.x[*b]));
    let omega_axis = Axis::fit(s.omega.iter().copied(), false, true).expect("checked above");
    let eye_axis =
        Axis::fit(s.eye_r.iter().chain(s.eye_z).copied(), false, true).expect("checked above");
    let any_unconverged = order.iter().any(|k| !s.converged[*k]);

    render(path, SWEEP_SIZE, |root| {
        draw_title(root, &s.title, 14)?;
        let body = root.clone().shrink(
            (0, PANEL_TOP as i32),
            (SWEEP_SIZE.0, SWEEP_SIZE.1 - PANEL_TOP),
        );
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
            let mut chart = chart_on(area, x_axis, y_axis, None)?;
            draw_mesh(&mut chart, &s.parameter, y_desc)?;
            let mut occupied = Occupancy::new(x_axis, y_axis);
            for (k, (label, v)) in lines.iter().enumerate() {
                let colour = palette(2 * p + k);
                let pts = order
                    .iter()
                    .map(|i| (v[*i].is_finite()).then_some((s.x[*i], v[*i])));
                let style = colour.mix(0.6).stroke_width(2);
                draw_line(&mut chart, &mut occupied, pts, style, None)?;
                let filled = colour.filled();
                chart
                    .draw_series(
                        order
                            .iter()
                            .filter(|i| v[**i].is_finite() && s.converged[**i])
                            .map(|i| Circle::new((s.x[*i], v[*i]), 6, filled)),
                    )?
                    .label(*label)
                    .legend(move |(x, y)| Circle::new((x + 12, y), 6, filled));
                let hollow = NOT_CONVERGED.stroke_width(2);
                for i in order
                    .iter()
                    .filter(|i| v[**i].is_finite() && !s.converged[**i])
                {
                    let c = (s.x[*i], v[*i]);
                    chart.draw_series([
                        Circle::new(c, 6, WHITE.filled()),
                        Circle::new(c, 6, hollow),
                    ])?;
                }
            }
            if any_unconverged {
                let hollow = NOT_CONVERGED.stroke_width(2);
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                    .label("not converged")
                    .legend(move |(x, y)| Circle::new((x + 12, y), 6, hollow));
            }
            let entries = lines.len() + usize::from(any_unconverged);
            draw_legend(&mut chart, occupied.corner(entries))?;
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
