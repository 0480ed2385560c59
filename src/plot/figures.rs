//! `vibrobed plot FILE`: the figures of a run file or of a sweep summary, as PNGs next to
//! the file. Reads the HDF5 layout of [`crate::output`] and [`crate::studies::sweep`] and hands
//! plain data to [`crate::plot`].
//!
//! For a run `<stem>.h5`: `<stem>-field.png` (eta with the mean velocity and the eye, as
//! the paper's Figs 9-10), `<stem>-knudsen.png` (the local Knudsen number), and
//! `<stem>-profiles.png` (eta and T against z* at chosen radii, Figs 4-7) of the final
//! state (`/steady`, or the last snapshot of an unfinished run), and `<stem>-startup.png`
//! (Omega*(t), the eye's path and eta_wall - eta_axis at z* = 1, 3, 5). For a sweep
//! `summary.h5`, per combination of the other keys: `summary-<key>....png` (Omega* and the
//! eye against the first varied key, Figs 13 and 15) and `summary-<key>...-axis-profiles.png`
//! (eta and T on the axis of every converged point, Fig. 3).

use crate::diagnostics::{AT_REST, CONTRAST_HEIGHTS, EMPTY_FRACTION};
use crate::output::read_last_state;
use crate::plot::{self, FieldMap, Profile, Profiles, Startup, SweepPlot};
use anyhow::{Context, Result, anyhow, bail};
use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};

/// Write the figures of `file`; returns the PNGs written. `radii`: r* of the vertical
/// profiles (default: the axis cell, mid-radius and the cell at the wall).
pub fn plot_file(file: &Path, radii: &[f64]) -> Result<Vec<PathBuf>> {
    if crate::studies::sweep::is_summary(file) {
        return plot_summary(file);
    }
    plot_run(file, radii)
}

fn png(file: &Path, suffix: &str) -> PathBuf {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    file.with_file_name(format!("{stem}-{suffix}.png"))
}

fn read_vec(f: &hdf5::File, name: &str) -> Result<Vec<f64>> {
    f.dataset(name)
        .and_then(|d| d.read_raw())
        .with_context(|| format!("reading /{name}"))
}

fn attr_f64(g: &hdf5::Group, name: &str) -> Option<f64> {
    g.attr(name).ok().and_then(|a| a.read_scalar().ok())
}

fn plot_run(file: &Path, radii: &[f64]) -> Result<Vec<PathBuf>> {
    let state = read_last_state(file)?;
    let f = hdf5::File::open(file).with_context(|| format!("opening {}", file.display()))?;
    let r = read_vec(&f, "grid/r")?;
    let z = read_vec(&f, "grid/z")?;
    let r_faces = read_vec(&f, "grid/r_faces")?;
    let z_faces = read_vec(&f, "grid/z_faces")?;
    let (radius, height) = (
        *r_faces
            .last()
            .ok_or_else(|| anyhow!("empty /grid/r_faces"))?,
        *z_faces
            .last()
            .ok_or_else(|| anyhow!("empty /grid/z_faces"))?,
    );
    let name = crate::output::info(file)
        .ok()
        .and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("case:").map(|s| s.trim().to_string()))
        })
        .unwrap_or_else(|| file.display().to_string());
    let steady = f.group("steady").ok();
    let converged = steady
        .as_ref()
        .and_then(|g| g.attr("converged").ok())
        .and_then(|a| a.read_scalar::<u8>().ok())
        == Some(1);
    let what = if converged {
        "steady state".to_string()
    } else {
        format!("t* = {:.4e}, not converged", state.time)
    };
    let roll = steady.as_ref().and_then(|g| {
        let speed = attr_f64(g, "max_speed_ratio")?;
        (speed >= AT_REST).then(|| (attr_f64(g, "eye_r"), attr_f64(g, "eye_z")))
    });
    let eye = match roll {
        Some((Some(er), Some(ez))) => Some((er, ez)),
        _ => None,
    };
    let fields = &state.fields;
    let mut written = Vec::new();

    // no arrows in the near-empty top: the velocity of a cell that holds (almost) nothing
    // is not a flow (it carries no mass), and would set the arrows' scale
    let densest = fields.eta.iter().cloned().fold(0.0, f64::max);
    let flowing = |u: &ndarray::Array2<f64>| {
        let mut u = u.clone();
        u.zip_mut_with(&fields.eta, |u, &e| {
            if e < EMPTY_FRACTION * densest {
                *u = 0.0;
            }
        });
        u
    };
    let (u_r, u_z) = (flowing(&fields.u_r), flowing(&fields.u_z));
    let out = png(file, "field");
    plot::field_map(
        &out,
        &FieldMap {
            title: format!("{name}: {what}"),
            r: &r,
            z: &z,
            radius,
            height,
            colour: &fields.eta,
            colour_label: "packing fraction η".into(),
            log_colour: false,
            // a resting bed's residual velocities are noise, not flow
            velocity: roll.map(|_| (&u_r, &u_z)),
            eye,
        },
    )?;
    written.push(out);

    let out = png(file, "knudsen");
    plot::field_map(
        &out,
        &FieldMap {
            title: format!("{name}: local Knudsen number"),
            r: &r,
            z: &z,
            radius,
            height,
            colour: &fields.knudsen,
            colour_label: "Kn = λ / gradient length".into(),
            log_colour: true,
            velocity: None,
            eye,
        },
    )?;
    written.push(out);

    // vertical profiles at the cells nearest the chosen radii
    let default = [0.0, 0.5 * radius, radius];
    let chosen = if radii.is_empty() {
        &default[..]
    } else {
        radii
    };
    let mut columns: Vec<usize> = chosen
        .iter()
        .map(|&rr| {
            (0..r.len())
                .min_by(|&a, &b| (r[a] - rr).abs().total_cmp(&(r[b] - rr).abs()))
                .unwrap_or(0)
        })
        .collect();
    columns.dedup();
    let etas: Vec<Vec<f64>> = columns
        .iter()
        .map(|&i| fields.eta.column(i).to_vec())
        .collect();
    let temps: Vec<Vec<f64>> = columns
        .iter()
        .map(|&i| fields.temperature.column(i).to_vec())
        .collect();
    let out = png(file, "profiles");
    plot::profiles(
        &out,
        &Profiles {
            title: format!("{name}: vertical profiles, {what}"),
            z: &z,
            curves: columns
                .iter()
                .enumerate()
                .map(|(k, &i)| Profile {
                    label: format!("r* = {:.2}", r[i]),
                    eta: &etas[k],
                    temperature: &temps[k],
                })
                .collect(),
        },
    )?;
    written.push(out);

    // start-up: rows at rest (no roll yet) are gaps, not zeros
    let time = read_vec(&f, "series/time")?;
    if time.len() >= 2 {
        let at_rest = |k: usize, eye_r: &[f64], omega: &[f64]| eye_r[k] == 0.0 && omega[k] == 0.0;
        let omega_raw = read_vec(&f, "series/omega")?;
        let eye_r_raw = read_vec(&f, "series/eye_r")?;
        let eye_z_raw = read_vec(&f, "series/eye_z")?;
        let gap = |v: &[f64]| -> Vec<f64> {
            (0..v.len())
                .map(|k| {
                    if at_rest(k, &eye_r_raw, &omega_raw) {
                        f64::NAN
                    } else {
                        v[k]
                    }
                })
                .collect()
        };
        let (omega, eye_r, eye_z) = (gap(&omega_raw), gap(&eye_r_raw), gap(&eye_z_raw));
        if omega.iter().any(|w| w.is_finite()) {
            let contrasts: Vec<(String, Vec<f64>)> = CONTRAST_HEIGHTS
                .iter()
                .zip(["1", "3", "5"])
                .map(|(zh, tag)| {
                    read_vec(&f, &format!("series/eta_contrast_z{tag}"))
                        .map(|v| (format!("η_wall − η_axis at z* = {zh}"), v))
                })
                .collect::<Result<_>>()?;
            let formation = steady
                .as_ref()
                .and_then(|g| attr_f64(g, "formation_time"))
                .filter(|&t| t >= 0.0)
                .map(|t| t + state_start(&f));
            let steady_omega = steady
                .as_ref()
                .filter(|_| converged)
                .and_then(|g| attr_f64(g, "omega"));
            let out = png(file, "startup");
            plot::startup(
                &out,
                &Startup {
                    title: format!("{name}: start-up of the roll"),
                    time: &time,
                    omega: &omega,
                    eye_r: &eye_r,
                    eye_z: &eye_z,
                    radius,
                    height,
                    formation_time: formation,
                    steady_omega,
                    extra: contrasts
                        .iter()
                        .map(|(l, v)| (l.clone(), v.as_slice()))
                        .collect(),
                },
            )?;
            written.push(out);
        }
    }
    Ok(written)
}

/// Time of the first snapshot (the run's initial state): formation times are counted from
/// it.
fn state_start(f: &hdf5::File) -> f64 {
    f.dataset("snapshots/time")
        .ok()
        .and_then(|d| d.read_slice_1d::<f64, _>(0..1).ok())
        .and_then(|a| a.first().copied())
        .unwrap_or(0.0)
}

fn plot_summary(file: &Path) -> Result<Vec<PathBuf>> {
    let s = crate::studies::sweep::read_summary(file)?;
    let Some(first) = s.keys.first() else {
        bail!("{}: a sweep summary without keys", file.display())
    };
    let x_all: Vec<f64> = s.values[0]
        .iter()
        .map(|v| v.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            anyhow!(
                "{}: the first varied key {first} is not numeric; nothing to plot against",
                file.display()
            )
        })?;
    // one figure per combination of the other keys
    let n = x_all.len();
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for k in 0..n {
        let label: Vec<String> = (1..s.keys.len())
            .map(|q| format!("{}={}", s.keys[q], s.values[q][k]))
            .collect();
        let label = label.join(" ");
        match groups.iter_mut().find(|(l, _)| *l == label) {
            Some((_, v)) => v.push(k),
            None => groups.push((label, vec![k])),
        }
    }
    let kind: String = hdf5::File::open(file)
        .ok()
        .and_then(|f| f.attr("keys").ok())
        .and_then(|a| a.read_scalar::<VarLenUnicode>().ok())
        .map(|k| k.as_str().replace('\n', ", "))
        .unwrap_or_default();
    let mut written = Vec::new();
    for (label, idx) in &groups {
        let pick = |v: &[f64]| idx.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        // no roll, no eye: a gap rather than a point at the origin
        let eye = |v: &[f64]| -> Vec<f64> {
            idx.iter()
                .map(|&k| {
                    if s.max_speed_ratio[k] >= AT_REST {
                        v[k]
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        };
        let (x, omega, eye_r, eye_z) = (pick(&x_all), pick(&s.omega), eye(&s.eye_r), eye(&s.eye_z));
        let converged: Vec<bool> = idx.iter().map(|&k| s.converged[k]).collect();
        let suffix = if label.is_empty() {
            crate::studies::sweep::slug(first)
        } else {
            crate::studies::sweep::slug(&format!("{first}-{label}"))
        };
        let out = png(file, &suffix);
        // a sweep without any roll (e.g. columns with an elastic wall) has only profiles
        if eye_r.iter().all(|v| !v.is_finite()) {
            if let Some(out) = summary_profiles(file, &s, label, idx, first)? {
                written.push(out);
            }
            continue;
        }
        plot::sweep(
            &out,
            &SweepPlot {
                title: if label.is_empty() {
                    format!("sweep over {kind}")
                } else {
                    format!("sweep over {first}, {label}")
                },
                parameter: first.clone(),
                x: &x,
                omega: &omega,
                eye_r: &eye_r,
                eye_z: &eye_z,
                converged: &converged,
            },
        )?;
        written.push(out);
        if let Some(out) = summary_profiles(file, &s, label, idx, first)? {
            written.push(out);
        }
    }
    Ok(written)
}

/// The axis profiles (eta and T against z* in the cell column at the axis) of every
/// converged point of one group, overlaid, as the paper's Fig. 3 compares columns of
/// different N; `None` when the points' files are gone or their grids differ.
fn summary_profiles(
    file: &Path,
    s: &crate::studies::sweep::StoredSummary,
    label: &str,
    idx: &[usize],
    first: &str,
) -> Result<Option<PathBuf>> {
    let dir = file.parent().unwrap_or(Path::new("."));
    let mut z: Option<Vec<f64>> = None;
    let mut curves: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
    for &k in idx {
        if !s.converged[k] {
            continue;
        }
        // the point's file beside the summary (the sweep may have run from elsewhere)
        let Some(name) = Path::new(&s.files[k]).file_name() else {
            continue;
        };
        let point = dir.join(name);
        let Ok(state) = read_last_state(&point) else {
            return Ok(None);
        };
        let f = hdf5::File::open(&point)?;
        let zz = read_vec(&f, "grid/z")?;
        if z.as_ref().is_some_and(|z0| *z0 != zz) {
            return Ok(None);
        }
        z = Some(zz);
        curves.push((
            format!("{first} = {}", s.values[0][k]),
            state.fields.eta.column(0).to_vec(),
            state.fields.temperature.column(0).to_vec(),
        ));
    }
    let Some(z) = z else { return Ok(None) };
    let suffix = if label.is_empty() {
        format!("{}-axis-profiles", crate::studies::sweep::slug(first))
    } else {
        crate::studies::sweep::slug(&format!("{first}-{label}-axis-profiles"))
    };
    let out = png(file, &suffix);
    plot::profiles(
        &out,
        &Profiles {
            title: if label.is_empty() {
                "profiles on the axis".to_string()
            } else {
                format!("profiles on the axis, {label}")
            },
            z: &z,
            curves: curves
                .iter()
                .map(|(l, e, t)| Profile {
                    label: l.clone(),
                    eta: e,
                    temperature: t,
                })
                .collect(),
        },
    )?;
    Ok(Some(out))
}
