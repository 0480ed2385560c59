//! `vibrobed plot FILE`: the figures of a run file or of a sweep summary, as PNGs next to
//! the file. Reads them through [`crate::output::reader`] and hands plain data to
//! [`crate::plot`].
//!
//! For a run `<stem>.h5`: `<stem>-field.png` (eta with the mean velocity and the eye, as
//! the paper's Figs 9-10), `<stem>-knudsen.png` (the local Knudsen number), and
//! `<stem>-profiles.png` (eta and T against z* at chosen radii, Figs 4-7) of the final
//! state (`/steady`, or the last snapshot of an unfinished run), and `<stem>-startup.png`
//! (Omega*(t), the eye's path and eta_wall - eta_axis at z* = 1, 3, 5); with `--movie` also
//! `<stem>-movie.gif` ([`plot_movie`]). For a sweep
//! `summary.h5`, per combination of the other keys: `summary-<key>....png` (Omega* and the
//! eye against the first varied key, Figs 13 and 15) and `summary-<key>...-axis-profiles.png`
//! (eta and T on the axis of every converged point, Fig. 3).

use super::axis::{Num, fmt_num};
use crate::diagnostics::FieldSet;
use crate::diagnostics::{AT_REST, CONTRAST_HEIGHTS, EMPTY_FRACTION};
use crate::output::reader::{OutputFile, StoredGrid, StoredSummary, is_summary, read_summary};
use crate::plot::{self, FieldMap, Profile, Profiles, Startup, SweepPlot};
use anyhow::{Result, anyhow, bail};
use ndarray::Array2;
use std::path::{Path, PathBuf};

/// Write the figures of `file`; returns the PNGs written. `radii`: r* of the vertical
/// profiles (default: the axis cell, mid-radius and the cell at the wall).
pub fn plot_file(file: &Path, radii: &[f64]) -> Result<Vec<PathBuf>> {
    if is_summary(file) {
        return plot_summary(file);
    }
    plot_run(file, radii)
}

fn png(file: &Path, suffix: &str) -> PathBuf {
    file.with_file_name(format!("{}-{suffix}.png", stem_of(file)))
}

/// The velocity (u_r, u_z) of `fields` without the near-empty top: the velocity of a cell
/// that holds (almost) nothing is not a flow (it carries no mass), and would set the
/// arrows' scale.
fn flowing(fields: &FieldSet) -> (Array2<f64>, Array2<f64>) {
    let densest = fields.eta.iter().cloned().fold(0.0, f64::max);
    let only_flow = |u: &Array2<f64>| {
        let mut u = u.clone();
        u.zip_mut_with(&fields.eta, |u, &e| {
            if e < EMPTY_FRACTION * densest {
                *u = 0.0;
            }
        });
        u
    };
    (only_flow(&fields.u_r), only_flow(&fields.u_z))
}

/// The box of a file: its radius and height, the last faces of its grid.
fn box_of(file: &Path, grid: &StoredGrid) -> Result<(f64, f64)> {
    let last = |v: &[f64], name: &str| {
        v.last()
            .copied()
            .ok_or_else(|| anyhow!("{}: empty /grid/{name}", file.display()))
    };
    Ok((
        last(&grid.r_faces, "r_faces")?,
        last(&grid.z_faces, "z_faces")?,
    ))
}

/// The case's name, or else the file's.
fn name_of(f: &OutputFile, file: &Path) -> String {
    f.case_name()
        .ok()
        .flatten()
        .unwrap_or_else(|| file.display().to_string())
}

/// `vibrobed plot FILE --movie`: `<stem>-movie.gif`, the packing fraction and the mean
/// velocity of every snapshot of a run file (one frame each, their time in the title), with
/// the eye's path up to the frame's time (from the series; none while the bed is at rest).
pub fn plot_movie(file: &Path) -> Result<PathBuf> {
    if is_summary(file) {
        bail!(
            "{}: a sweep summary has no snapshots; --movie is of a run's file",
            file.display()
        );
    }
    let f = OutputFile::open(file)?;
    let grid = f.grid()?;
    let (radius, height) = box_of(file, &grid)?;
    let name = name_of(&f, file);
    let times = f.snapshot_times()?;
    if times.is_empty() {
        bail!("{}: no snapshots to make a movie of", file.display());
    }
    let snapshots = (0..times.len())
        .map(|k| f.snapshot(k))
        .collect::<Result<Vec<_>, _>>()?;
    let velocities: Vec<_> = snapshots.iter().map(flowing).collect();
    let series = f.series()?;
    let eye: Vec<(f64, f64)> = (0..series.rows())
        .map(|k| {
            let at_rest = series.eye_r[k] == 0.0 && series.omega[k] == 0.0;
            if at_rest {
                (f64::NAN, f64::NAN)
            } else {
                (series.eye_r[k], series.eye_z[k])
            }
        })
        .collect();
    let frames: Vec<FieldMap> = times
        .iter()
        .zip(&snapshots)
        .zip(&velocities)
        .map(|((&t, s), (u_r, u_z))| {
            // the rows up to the snapshot's time (a snapshot is interpolated within a step)
            let rows = series.time.partition_point(|&ts| ts <= t);
            let path = &eye[..rows];
            FieldMap {
                title: format!("{name}: t* = {}", fmt_num(t, Num::Value)),
                r: &grid.r,
                z: &grid.z,
                r_faces: &grid.r_faces,
                z_faces: &grid.z_faces,
                radius,
                height,
                colour: &s.eta,
                colour_label: "packing fraction η".into(),
                log_colour: false,
                velocity: Some((u_r, u_z)),
                eye: path.last().copied().filter(|(r, _)| r.is_finite()),
                eye_path: path,
            }
        })
        .collect();
    let out = file.with_file_name(format!("{}-movie.gif", stem_of(file)));
    plot::movie(&out, &frames)?;
    Ok(out)
}

fn stem_of(file: &Path) -> String {
    file.file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default()
}

fn plot_run(file: &Path, radii: &[f64]) -> Result<Vec<PathBuf>> {
    let f = OutputFile::open(file)?;
    let state = f.last_state()?;
    let grid = f.grid()?;
    let (r, z) = (&grid.r, &grid.z);
    let (radius, height) = box_of(file, &grid)?;
    let name = name_of(&f, file);
    // how the run ended, when /steady says it all
    let steady = f.steady()?.complete().cloned();
    let converged = steady.as_ref().is_some_and(|s| s.converged);
    let what = if converged {
        "steady state".to_string()
    } else {
        format!("t* = {:.4e}, not converged", state.time)
    };
    let eye = steady
        .as_ref()
        .filter(|s| s.max_speed_ratio >= AT_REST)
        .map(|s| (s.eye_r, s.eye_z));
    let fields = &state.fields;
    let mut written = Vec::new();

    let (u_r, u_z) = flowing(fields);
    let out = png(file, "field");
    plot::field_map(
        &out,
        &FieldMap {
            title: format!("{name}: {what}"),
            r,
            z,
            r_faces: &grid.r_faces,
            z_faces: &grid.z_faces,
            radius,
            height,
            colour: &fields.eta,
            colour_label: "packing fraction η".into(),
            log_colour: false,
            // a resting bed's residual velocities are noise, not flow
            velocity: eye.map(|_| (&u_r, &u_z)),
            eye,
            eye_path: &[],
        },
    )?;
    written.push(out);

    let out = png(file, "knudsen");
    plot::field_map(
        &out,
        &FieldMap {
            title: format!("{name}: local Knudsen number"),
            r,
            z,
            r_faces: &grid.r_faces,
            z_faces: &grid.z_faces,
            radius,
            height,
            colour: &fields.knudsen,
            colour_label: "Kn = λ / gradient length".into(),
            log_colour: true,
            velocity: None,
            eye,
            eye_path: &[],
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
            z,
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
    let series = f.series()?;
    let time = &series.time;
    if time.len() >= 2 {
        let at_rest = |k: usize| series.eye_r[k] == 0.0 && series.omega[k] == 0.0;
        let gap = |v: &[f64]| -> Vec<f64> {
            (0..v.len())
                .map(|k| if at_rest(k) { f64::NAN } else { v[k] })
                .collect()
        };
        let (omega, eye_r, eye_z) = (gap(&series.omega), gap(&series.eye_r), gap(&series.eye_z));
        if omega.iter().any(|w| w.is_finite()) {
            let contrasts: Vec<(String, &[f64])> = CONTRAST_HEIGHTS
                .iter()
                .zip(&series.eta_contrast)
                .map(|(zh, v)| (format!("η_wall − η_axis at z* = {zh}"), v.as_slice()))
                .collect();
            // formation times are counted from the first snapshot (the run's initial state)
            let start = f
                .snapshot_times()
                .ok()
                .and_then(|t| t.first().copied())
                .unwrap_or(0.0);
            let formation = steady
                .as_ref()
                .map(|s| s.formation_time)
                .filter(|&t| t >= 0.0)
                .map(|t| t + start);
            let steady_omega = steady.as_ref().filter(|_| converged).map(|s| s.omega);
            let out = png(file, "startup");
            plot::startup(
                &out,
                &Startup {
                    title: format!("{name}: start-up of the roll"),
                    time,
                    omega: &omega,
                    eye_r: &eye_r,
                    eye_z: &eye_z,
                    radius,
                    height,
                    formation_time: formation,
                    steady_omega,
                    extra: contrasts,
                },
            )?;
            written.push(out);
        }
    }
    Ok(written)
}

fn plot_summary(file: &Path) -> Result<Vec<PathBuf>> {
    let s = read_summary(file)?;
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
    let kind = s.keys.join(", ");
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
            crate::output::format::slug(first)
        } else {
            crate::output::format::slug(&format!("{first}-{label}"))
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
    s: &StoredSummary,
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
        let Some((state, zz)) = OutputFile::open(&point)
            .and_then(|f| Ok((f.last_state()?, f.grid()?.z)))
            .ok()
        else {
            return Ok(None);
        };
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
        format!("{}-axis-profiles", crate::output::format::slug(first))
    } else {
        crate::output::format::slug(&format!("{first}-{label}-axis-profiles"))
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
