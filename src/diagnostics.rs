//! Diagnostics of a state, defined once: cell-centred fields, the Stokes stream function of
//! the mass flux, the roll's eye and sense, the mean-flow energy and max |u| / sqrt(T).

use crate::closure::{packing, pressure};
use crate::equations::Model;
use crate::output::FieldSet;
use ndarray::Array2;

/// Fields of a state as written to files: cell-centred, indexed [z, r], plus the face
/// velocities (boundary faces included, where they are zero).
pub fn field_set(model: &Model, y: &[f64]) -> FieldSet {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let fl = model.fields(y);
    let e = model.physics.restitution;
    let eta = Array2::from_shape_fn((nz, nr), |(j, i)| packing(fl.n[g.cell(j, i)]));
    let temperature = Array2::from_shape_fn((nz, nr), |(j, i)| fl.t[g.cell(j, i)]);
    let pressure = Array2::from_shape_fn((nz, nr), |(j, i)| {
        pressure(fl.n[g.cell(j, i)], fl.t[g.cell(j, i)], e)
    });
    let u_r_faces = Array2::from_shape_vec((nz, nr + 1), fl.u_r_faces.clone()).expect("shape");
    let u_z_faces = Array2::from_shape_vec((nz + 1, nr), fl.u_z_faces.clone()).expect("shape");
    let u_r = Array2::from_shape_fn((nz, nr), |(j, i)| {
        0.5 * (u_r_faces[[j, i]] + u_r_faces[[j, i + 1]])
    });
    let u_z = Array2::from_shape_fn((nz, nr), |(j, i)| {
        0.5 * (u_z_faces[[j, i]] + u_z_faces[[j + 1, i]])
    });
    FieldSet {
        eta,
        temperature,
        pressure,
        u_r,
        u_z,
        u_r_faces,
        u_z_faces,
    }
}

/// Stokes stream function of the mass flux n u at the cell corners [g, f]:
/// psi = integral_0^r r' n u_z dr' along each axial face row, so that
/// n u_z = (1/r) d psi/dr and n u_r = -(1/r) d psi/dz.
pub fn stream_function(model: &Model, y: &[f64]) -> Array2<f64> {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let fl = model.fields(y);
    let mut psi = Array2::zeros((nz + 1, nr + 1));
    for gz in 1..nz {
        let mut acc = 0.0;
        for i in 0..nr {
            let n_face = 0.5 * (fl.n[g.cell(gz - 1, i)] + fl.n[g.cell(gz, i)]);
            acc += g.r_centre(i) * g.dr * n_face * fl.u_z_faces[gz * nr + i];
            psi[[gz, i + 1]] = acc;
        }
    }
    psi
}

/// The convection roll: where the stream function peaks, which way it turns, and how fast.
#[derive(Clone, Copy, Debug)]
pub struct Roll {
    /// Eye position (r*, z*): the extremum of the stream function, located to sub-cell
    /// accuracy by a parabola through the corner values around the extreme corner.
    pub eye_r: f64,
    pub eye_z: f64,
    /// The stream function at the extreme corner; positive for up at the axis and down at
    /// the wall.
    pub psi: f64,
    /// Angular velocity Omega* of the roll at the eye: half the azimuthal vorticity
    /// du_r/dz - du_z/dr, interpolated from the corners; positive for the usual roll.
    pub omega: f64,
    /// max |u| / sqrt(T) over the grid.
    pub max_speed_ratio: f64,
}

/// Below this max |u| / sqrt(T) a state counts as at rest (the steady residual leaves
/// velocities of this order in a resting column).
pub const AT_REST: f64 = 1e-6;

impl Roll {
    /// "up at the axis, down at the wall", the reverse, or no flow.
    pub fn direction(&self) -> &'static str {
        if self.max_speed_ratio < AT_REST {
            "none (the bed is at rest)"
        } else if self.psi > 0.0 {
            "up at the axis, down at the sidewall"
        } else if self.psi < 0.0 {
            "down at the axis, up at the sidewall"
        } else {
            "no flow"
        }
    }
}

/// Vertex offset, in units of the spacing, of the parabola through (-1, a), (0, b), (1, c);
/// 0 when the three points do not bracket an extremum.
fn parabola_vertex(a: f64, b: f64, c: f64) -> f64 {
    let curvature = a - 2.0 * b + c;
    if curvature == 0.0 {
        return 0.0;
    }
    (0.5 * (a - c) / curvature).clamp(-0.5, 0.5)
}

/// Azimuthal vorticity du_r/dz - du_z/dr at the interior corners [g, f] (zero on the
/// boundary corners, where free slip and symmetry make the shear vanish).
pub fn vorticity(model: &Model, y: &[f64]) -> Array2<f64> {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let fl = model.fields(y);
    let ur = |j: usize, f: usize| fl.u_r_faces[j * (nr + 1) + f];
    let uz = |gz: usize, i: usize| fl.u_z_faces[gz * nr + i];
    let mut w = Array2::zeros((nz + 1, nr + 1));
    for gz in 1..nz {
        for f in 1..nr {
            w[[gz, f]] = (ur(gz, f) - ur(gz - 1, f)) / g.dz - (uz(gz, f) - uz(gz, f - 1)) / g.dr;
        }
    }
    w
}

pub fn roll(model: &Model, y: &[f64]) -> Roll {
    let g = &model.grid;
    let psi = stream_function(model, y);
    let mut best = (0usize, 0usize, 0.0f64);
    for gz in 1..g.nz {
        for f in 1..g.nr {
            let v = psi[[gz, f]];
            if v.abs() > best.2.abs() {
                best = (gz, f, v);
            }
        }
    }
    let (gz, f, v) = best;
    let max_speed_ratio = max_speed_ratio(model, y);
    if v == 0.0 || max_speed_ratio < AT_REST {
        return Roll {
            eye_r: 0.0,
            eye_z: 0.0,
            psi: v,
            omega: 0.0,
            max_speed_ratio,
        };
    }
    // sub-cell: parabolas through the neighbouring corners (boundary corners hold psi = 0)
    let dr_off = parabola_vertex(psi[[gz, f - 1]], v, psi[[gz, f + 1]]);
    let dz_off = parabola_vertex(psi[[gz - 1, f]], v, psi[[gz + 1, f]]);
    let eye_r = g.r_face(f) + dr_off * g.dr;
    let eye_z = g.z_face(gz) + dz_off * g.dz;
    // bilinear interpolation of the corner vorticity at the eye
    let w = vorticity(model, y);
    let (fr, fz) = (f as f64 + dr_off, gz as f64 + dz_off);
    let (f0, g0) = (fr.floor() as usize, fz.floor() as usize);
    let (tr, tz) = (fr - f0 as f64, fz - g0 as f64);
    let at = |a: usize, b: usize| w[[a.min(g.nz), b.min(g.nr)]];
    let vort = (1.0 - tz) * ((1.0 - tr) * at(g0, f0) + tr * at(g0, f0 + 1))
        + tz * ((1.0 - tr) * at(g0 + 1, f0) + tr * at(g0 + 1, f0 + 1));
    Roll {
        eye_r,
        eye_z,
        psi: v,
        omega: 0.5 * vort,
        max_speed_ratio,
    }
}

/// Kinetic energy of the mean flow, 2 pi sum (1/2) n |u|^2 r dr dz (units m g d).
pub fn mean_flow_energy(model: &Model, y: &[f64]) -> f64 {
    let g = &model.grid;
    let f = field_set(model, y);
    let mut s = 0.0;
    for j in 0..g.nz {
        for i in 0..g.nr {
            let n = y[g.n_index(j, i)];
            s += 0.5 * n * (f.u_r[[j, i]].powi(2) + f.u_z[[j, i]].powi(2)) * g.volume(i);
        }
    }
    s * 2.0 * std::f64::consts::PI
}

/// Largest face speed relative to the local thermal speed sqrt(T).
pub fn max_speed_ratio(model: &Model, y: &[f64]) -> f64 {
    let g = &model.grid;
    let s = model.scales(y);
    (2 * g.cells()..g.unknowns())
        .map(|k| y[k].abs() / s[k])
        .fold(0.0, f64::max)
}
