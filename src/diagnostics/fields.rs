//! Fields of a state as users see them: cell-centred values, the Knudsen number, the
//! radial density contrast, the mean-flow energy and the flow speed.

use crate::discretization::balances::Model;
use crate::discretization::grid::{Dir, Field, Grid};
use crate::model::closure::{contact_value, packing, pressure};
use ndarray::Array2;

/// Cell-centred fields (nz, nr) plus face velocities.
#[derive(Clone, Debug)]
pub struct FieldSet {
    /// Solid volume fraction (nz, nr).
    pub eta: Array2<f64>,
    /// Granular temperature (nz, nr).
    pub temperature: Array2<f64>,
    /// Pressure (nz, nr).
    pub pressure: Array2<f64>,
    /// Cell-centred radial velocity (nz, nr).
    pub u_r: Array2<f64>,
    /// Cell-centred vertical velocity (nz, nr).
    pub u_z: Array2<f64>,
    /// Radial velocity on radial faces (nz, nr+1).
    pub u_r_faces: Array2<f64>,
    /// Vertical velocity on vertical faces (nz+1, nr).
    pub u_z_faces: Array2<f64>,
    /// Local Knudsen number (nz, nr), see [`crate::diagnostics::knudsen`].
    pub knudsen: Array2<f64>,
}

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
    let u_r_faces = Array2::from_shape_vec((nz, nr + 1), fl.u.r.clone()).expect("shape");
    let u_z_faces = Array2::from_shape_vec((nz + 1, nr), fl.u.z.clone()).expect("shape");
    let [u_r, u_z] = Dir::BOTH.map(|d| centre_velocity(g, d, &fl.u[d]));
    let knudsen = knudsen(model, y);
    FieldSet {
        eta,
        temperature,
        pressure,
        u_r,
        u_z,
        u_r_faces,
        u_z_faces,
        knudsen,
    }
}

/// The cell-centred velocity component of direction d, [z, r]: the mean of the two faces
/// of each cell across d (`faces` is a face array of d, boundaries included), the centre
/// being their midpoint.
fn centre_velocity(g: &Grid, d: Dir, faces: &[f64]) -> Array2<f64> {
    Array2::from_shape_fn((g.nz, g.nr), |(j, i)| {
        let (ju, iu) = d.up(j, i);
        0.5 * (faces[g.face(d, j, i)] + faces[g.face(d, ju, iu)])
    })
}

/// Heights z* at which the series record the radial density contrast
/// eta_wall - eta_axis (the paper's Figs 4-7 profiles are read at these heights).
pub const CONTRAST_HEIGHTS: [f64; 3] = [1.0, 3.0, 5.0];

/// eta_wall - eta_axis at height `z`: the packing fraction in the cell next to the sidewall
/// minus the one on the axis, each interpolated linearly in z between cell centres
/// (clamped to the first and last centre). Positive when the bed is denser at the wall, as
/// it is under a dissipative wall with the roll down there. Zero on a single column.
pub fn eta_contrast(model: &Model, y: &[f64], z: f64) -> f64 {
    let g = &model.grid;
    let x = g
        .spacing(Dir::Z)
        .centre_index(z)
        .clamp(0.0, (g.nz - 1) as f64);
    let j0 = (x.floor() as usize).min(g.nz.saturating_sub(2));
    let j1 = (j0 + 1).min(g.nz - 1);
    let t = x - j0 as f64;
    let eta_at = |i: usize| packing((1.0 - t) * y[g.n_index(j0, i)] + t * y[g.n_index(j1, i)]);
    eta_at(g.nr - 1) - eta_at(0)
}

/// The local Knudsen number at the cell centres, indexed [z, r]: the mean free path
/// lambda = 1 / (sqrt(2) pi n g0(eta)) (Chapman & Cowling's dense-gas value, d = 1) over
/// the shorter of the two gradient lengths, T / |grad T| and n / |grad n|:
/// Kn = lambda max(|grad ln T|, |grad ln n|). Gradients are differences between the
/// neighbouring cells over the distance between their centres, one-sided at the boundaries. Hydrodynamics is trusted where
/// Kn << 1; the paper attributes its discrepancies at altitude to Kn approaching 1.
pub fn knudsen(model: &Model, y: &[f64]) -> Array2<f64> {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let n = |j: usize, i: usize| model.effective_density(y[g.n_index(j, i)]);
    let ln_n = Array2::from_shape_fn((nz, nr), |(j, i)| n(j, i).ln());
    let ln_t = Array2::from_shape_fn((nz, nr), |(j, i)| y[g.t_index(j, i)].max(1e-300).ln());
    // central difference of a cell field along d, one-sided at the ends; 0 along a single
    // cell
    let slope = |a: &Array2<f64>, j: usize, i: usize, d: Dir| -> f64 {
        let (len, k) = (g.count(d), d.along(j, i));
        if len < 2 {
            return 0.0;
        }
        let (lo, hi) = (k.saturating_sub(1), (k + 1).min(len - 1));
        let at = |m: usize| match d {
            Dir::R => a[[j, m]],
            Dir::Z => a[[m, i]],
        };
        let s = g.spacing(d);
        let distance = if s.is_uniform() {
            (hi - lo) as f64 * s.width(0)
        } else {
            s.centre(hi) - s.centre(lo)
        };
        (at(hi) - at(lo)) / distance
    };
    Array2::from_shape_fn((nz, nr), |(j, i)| {
        let nn = n(j, i);
        let lambda = 1.0 / (2f64.sqrt() * std::f64::consts::PI * nn * contact_value(packing(nn)));
        let grad = |a: &Array2<f64>| slope(a, j, i, Dir::R).hypot(slope(a, j, i, Dir::Z));
        lambda * grad(&ln_t).max(grad(&ln_n))
    })
}

/// Kinetic energy of the mean flow, 2 pi sum (1/2) n |u|^2 r dr dz (units m g d).
pub fn mean_flow_energy(model: &Model, y: &[f64]) -> f64 {
    let g = &model.grid;
    // only the velocities: field_set would also compute the Knudsen field, every step
    let fl = model.fields(y);
    let [u_r, u_z] = Dir::BOTH.map(|d| centre_velocity(g, d, &fl.u[d]));
    let mut s = 0.0;
    for j in 0..g.nz {
        for i in 0..g.nr {
            let n = y[g.n_index(j, i)];
            s += 0.5 * n * (u_r[[j, i]].powi(2) + u_z[[j, i]].powi(2)) * g.volume(j, i);
        }
    }
    s * 2.0 * std::f64::consts::PI
}

/// Cells below this fraction of the densest cell's density count as empty: the velocity
/// of a cell that holds (almost) nothing carries no mass and is not a flow speed.
pub const EMPTY_FRACTION: f64 = 1e-4;

/// Largest face speed relative to the local thermal speed sqrt(T), over the faces whose
/// two cells are not both empty ([`EMPTY_FRACTION`]).
pub fn max_speed_ratio(model: &Model, y: &[f64]) -> f64 {
    let g = &model.grid;
    let s = model.scales(y);
    let n = &y[..g.cells()];
    let empty = EMPTY_FRACTION * n.iter().cloned().fold(0.0, f64::max);
    let held = |a: usize, b: usize| n[a].max(n[b]) >= empty;
    (2 * g.cells()..g.unknowns())
        .filter(|&k| {
            let (field, a, b) = g.locate(k);
            let d = if field == Field::RadialVelocity {
                Dir::R
            } else {
                Dir::Z
            };
            let (down, up) = g.cells_beside(d, a, b);
            held(down, up)
        })
        .map(|k| y[k].abs() / s[k])
        .fold(0.0, f64::max)
}
