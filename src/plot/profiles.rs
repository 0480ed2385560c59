//! Vertical profiles: eta against z* and T* against z*, side by side.

use std::path::Path;

use super::axis::{Axis, NonPositive};
use super::canvas::{
    Panel, PlotError, check_finite, check_len, input_error, line_style, palette, render_figure,
};

/// Vertical profiles: eta against z* and T* against z*, one line per curve.
pub struct Profiles<'a> {
    pub title: String,
    /// Heights z* shared by all curves.
    pub z: &'a [f64],
    pub curves: Vec<Profile<'a>>,
}

/// One profile, e.g. at one radius.
pub struct Profile<'a> {
    /// Legend entry, e.g. "r* = 0.5".
    pub label: String,
    /// Packing fraction at each z (NaN: gap).
    pub eta: &'a [f64],
    /// Temperature T* at each z (NaN or non-positive on a log axis: gap).
    pub temperature: &'a [f64],
}

impl<'a> Profile<'a> {
    /// The two series of the profile, named as in the errors.
    fn series(&self) -> [(&'static str, &'a [f64]); 2] {
        [("eta", self.eta), ("temperature", self.temperature)]
    }
}

const PROFILES_SIZE: (u32, u32) = (1200, 720);

/// Writes eta against z* and T* against z*, side by side, one line per curve.
pub fn profiles(path: &Path, p: &Profiles) -> Result<(), PlotError> {
    if p.z.is_empty() {
        return Err(input_error(path, "profiles: z is empty"));
    }
    if p.curves.is_empty() {
        return Err(input_error(path, "profiles: there are no curves"));
    }
    let n = p.z.len();
    for c in &p.curves {
        for (name, v) in c.series() {
            let what = format!("profile '{}': {name}", c.label);
            check_len(path, &what, v.len(), "z", n)?;
        }
    }
    let z_axis = Axis::fit(p.z.iter().copied(), false, true)
        .ok_or_else(|| input_error(path, "profiles: z has no finite values"))?;
    for c in &p.curves {
        for (name, v) in c.series() {
            let what = format!("profile '{}': {name}", c.label);
            check_finite(path, &what, v, p.z, f64::is_finite)?;
        }
    }
    let eta_axis = Axis::fit(
        p.curves.iter().flat_map(|c| c.eta.iter().copied()),
        false,
        true,
    )
    .expect("checked above: finite eta");
    // A log T axis if the positive temperatures span more than a decade.
    let t_axis = Axis::fit_span(
        p.curves.iter().flat_map(|c| c.temperature.iter().copied()),
        10.0,
        NonPositive::Skip,
    )
    .expect("checked above: finite T");

    render_figure(path, PROFILES_SIZE, &p.title, |_, body| {
        let (left, right) = body.split_horizontally(PROFILES_SIZE.0 / 2);
        let panels = [
            (&left, eta_axis, "packing fraction η", true),
            (&right, t_axis, "granular temperature T* = T / (g d)", false),
        ];
        for (area, x_axis, x_desc, is_eta) in panels {
            let mut panel = Panel::new(area, (x_axis, z_axis), None, x_desc, "z / d")?;
            for (k, c) in p.curves.iter().enumerate() {
                let values = if is_eta { c.eta } else { c.temperature };
                let pts = values
                    .iter()
                    .zip(p.z)
                    .map(|(v, z)| (x_axis.contains(*v) && z.is_finite()).then_some((*v, *z)));
                panel.line(pts, line_style(palette(k)), Some(&c.label))?;
            }
            if is_eta {
                panel.legend(p.curves.len())?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::super::testing::{Out, dark_pixels, load};
    use super::*;

    #[test]
    fn profiles_draw_two_panels_and_reject_empty_or_nan_curves() {
        let out = Out::new("profiles");
        let z: Vec<f64> = (0..60).map(|j| (j as f64 + 0.5) * 25.0 / 60.0).collect();
        let eta: Vec<Vec<f64>> = [0.5, 6.0, 12.0]
            .iter()
            .map(|r| {
                z.iter()
                    .map(|z| 0.55 * (-((z - 9.0 - 0.2 * r) / 5.0).powi(2)).exp() + 0.01)
                    .collect()
            })
            .collect();
        let mut temp: Vec<Vec<f64>> = [0.5, 6.0, 12.0]
            .iter()
            .map(|r| {
                z.iter()
                    .map(|z| 30.0 * (-z / 4.0).exp() + 0.2 + 0.01 * r * z)
                    .collect()
            })
            .collect();
        temp[1][30] = f64::NAN;
        let p = Profiles {
            title: "profiles".into(),
            z: &z,
            curves: (0..3)
                .map(|k| Profile {
                    label: format!("r* = {}", [0.5, 6.0, 12.0][k]),
                    eta: &eta[k],
                    temperature: &temp[k],
                })
                .collect(),
        };
        let path = out.path("profiles.png");
        profiles(&path, &p).unwrap();
        let img = load(&path);
        assert_eq!(img.dimensions(), PROFILES_SIZE);
        assert!(dark_pixels(&img, 0..1200, 0..40) > 100, "no title text");

        let empty = Profiles {
            title: "x".into(),
            z: &z,
            curves: vec![],
        };
        let err = profiles(&out.path("empty.png"), &empty).unwrap_err();
        assert!(err.to_string().contains("no curves"), "{err}");
        let nan = vec![f64::NAN; z.len()];
        let bad = Profiles {
            title: "x".into(),
            z: &z,
            curves: vec![Profile {
                label: "r* = 3".into(),
                eta: &nan,
                temperature: &temp[0],
            }],
        };
        let err = profiles(&out.path("nan.png"), &bad).unwrap_err();
        assert!(err.to_string().contains("'r* = 3': eta"), "{err}");
        let short = Profiles {
            title: "x".into(),
            z: &z[..10],
            curves: vec![Profile {
                label: "r* = 4".into(),
                eta: &eta[0],
                temperature: &temp[0],
            }],
        };
        let err = profiles(&out.path("short.png"), &short).unwrap_err();
        assert!(err.to_string().contains("'r* = 4'"), "{err}");
    }
}
