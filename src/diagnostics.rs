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

/// The convection roll: where the stream function peaks and which way it turns.
#[derive(Clone, Copy, Debug)]
pub struct Roll {
    /// Eye position (r*, z*), at the corner of largest |psi|.
    pub eye_r: f64,
    pub eye_z: f64,
    /// The stream function there; positive for up at the axis and down at the wall.
    pub psi: f64,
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
    Roll {
        eye_r: g.r_face(best.1),
        eye_z: g.z_face(best.0),
        psi: best.2,
        max_speed_ratio: max_speed_ratio(model, y),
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
