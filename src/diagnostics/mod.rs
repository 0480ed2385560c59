//! Diagnostics of a state, defined once: cell-centred fields, the Stokes stream function of
//! the mass flux, the roll's eye and sense, the mean-flow energy and max |u| / sqrt(T).

use crate::discretization::balances::Model;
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
    let (u_r, u_z) = centre_velocities(&u_r_faces, &u_z_faces);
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

/// Cell-centred (u_r, u_z), [z, r], as the means of the two faces of each cell.
fn centre_velocities(
    u_r_faces: &Array2<f64>,
    u_z_faces: &Array2<f64>,
) -> (Array2<f64>, Array2<f64>) {
    let (nz, nr) = (u_r_faces.nrows(), u_z_faces.ncols());
    let u_r = Array2::from_shape_fn((nz, nr), |(j, i)| {
        0.5 * (u_r_faces[[j, i]] + u_r_faces[[j, i + 1]])
    });
    let u_z = Array2::from_shape_fn((nz, nr), |(j, i)| {
        0.5 * (u_z_faces[[j, i]] + u_z_faces[[j + 1, i]])
    });
    (u_r, u_z)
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
    let x = ((z / g.dz) - 0.5).clamp(0.0, (g.nz - 1) as f64);
    let j0 = (x.floor() as usize).min(g.nz.saturating_sub(2));
    let j1 = (j0 + 1).min(g.nz - 1);
    let t = x - j0 as f64;
    let eta_at = |i: usize| packing((1.0 - t) * y[g.n_index(j0, i)] + t * y[g.n_index(j1, i)]);
    eta_at(g.nr - 1) - eta_at(0)
}

/// The local Knudsen number at the cell centres, indexed [z, r]: the mean free path
/// lambda = 1 / (sqrt(2) pi n g0(eta)) (Chapman & Cowling's dense-gas value, d = 1) over
/// the shorter of the two gradient lengths, T / |grad T| and n / |grad n|:
/// Kn = lambda max(|grad ln T|, |grad ln n|). Gradients are central differences between
/// neighbouring cells, one-sided at the boundaries. Hydrodynamics is trusted where
/// Kn << 1; the paper attributes its discrepancies at altitude to Kn approaching 1.
pub fn knudsen(model: &Model, y: &[f64]) -> Array2<f64> {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let n = |j: usize, i: usize| model.effective_density(y[g.n_index(j, i)]);
    let ln_n = Array2::from_shape_fn((nz, nr), |(j, i)| n(j, i).ln());
    let ln_t = Array2::from_shape_fn((nz, nr), |(j, i)| y[g.t_index(j, i)].max(1e-300).ln());
    // central difference of a cell field, one-sided at the ends; 0 along a single cell
    let slope = |a: &Array2<f64>, j: usize, i: usize, axial: bool| -> f64 {
        let (len, k, h) = if axial { (nz, j, g.dz) } else { (nr, i, g.dr) };
        if len < 2 {
            return 0.0;
        }
        let (lo, hi) = (k.saturating_sub(1), (k + 1).min(len - 1));
        let at = |m: usize| if axial { a[[m, i]] } else { a[[j, m]] };
        (at(hi) - at(lo)) / ((hi - lo) as f64 * h)
    };
    Array2::from_shape_fn((nz, nr), |(j, i)| {
        let nn = n(j, i);
        let lambda = 1.0 / (2f64.sqrt() * std::f64::consts::PI * nn * contact_value(packing(nn)));
        let grad = |a: &Array2<f64>| slope(a, j, i, false).hypot(slope(a, j, i, true));
        lambda * grad(&ln_t).max(grad(&ln_n))
    })
}

/// Stokes stream function of the mass flux n u at the cell corners [g, f]:
/// psi = integral_0^r r' n u_z dr' along each axial face row, so that
/// n u_z = (1/r) d psi/dr and n u_r = -(1/r) d psi/dz.
///
/// While the bed settles or expands, each row carries a net vertical flux, and psi so
/// defined would not vanish at the wall. That uniform part (the row's mean flux, which
/// contributes psi_R (r / R)^2) is removed, so psi is the circulation on top of the
/// vertical compaction flow and vanishes on every boundary; in a steady state the net flux
/// is zero and nothing is removed.
pub fn stream_function(model: &Model, y: &[f64]) -> Array2<f64> {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let fl = model.fields(y);
    let mut psi = Array2::zeros((nz + 1, nr + 1));
    for gz in 1..nz {
        let mut acc = 0.0;
        for i in 0..nr {
            let n_face = 0.5 * (fl.n[g.cell(gz - 1, i)] + fl.n[g.cell(gz, i)]);
            acc += g.r_centre(i) * g.dr * n_face * fl.u.z[gz * nr + i];
            psi[[gz, i + 1]] = acc;
        }
        for f in 1..=nr {
            psi[[gz, f]] -= acc * (g.r_face(f) / g.radius).powi(2);
        }
    }
    psi
}

/// The convection roll: where the stream function peaks, which way it turns, and how fast.
#[derive(Clone, Copy, Debug)]
pub struct Roll {
    /// Eye position (r*, z*): the extremum of the stream function, located to sub-cell
    /// accuracy as the peak of its bicubic interpolant around the extreme corner.
    pub eye_r: f64,
    pub eye_z: f64,
    /// The stream function at the extreme corner; positive for up at the axis and down at
    /// the wall.
    pub psi: f64,
    /// Angular velocity Omega* of the roll at the eye: half the azimuthal vorticity
    /// du_r/dz - du_z/dr, bicubically interpolated from the corners; positive for the usual
    /// roll.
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

/// Lagrange interpolation weights at `x` on the `len` unit-spaced nodes `x0, x0 + 1, ...`.
fn lagrange_weights(x: f64, x0: usize, len: usize) -> [f64; 4] {
    let mut w = [0.0; 4];
    for (i, wi) in w.iter_mut().enumerate().take(len) {
        let xi = (x0 + i) as f64;
        *wi = (0..len)
            .filter(|&k| k != i)
            .map(|k| (x - (x0 + k) as f64) / (xi - (x0 + k) as f64))
            .product();
    }
    w
}

/// First node and number of nodes of the local cubic stencil around `x` on `n` nodes
/// (fewer than four nodes: all of them).
fn stencil(x: f64, n: usize) -> (usize, usize) {
    let len = n.min(4);
    let first = (x.floor() as isize - 1).clamp(0, (n - len) as isize) as usize;
    (first, len)
}

/// A corner field [g, f] at fractional corner indices (fr along r, fz along z): local
/// bicubic (tensor-product cubic Lagrange on the 4 x 4 nearest corners), fourth-order
/// accurate for a smooth field.
pub fn interpolate_corners(a: &Array2<f64>, fr: f64, fz: f64) -> f64 {
    let (nz1, nr1) = a.dim();
    let (r0, rl) = stencil(fr, nr1);
    let (z0, zl) = stencil(fz, nz1);
    let wr = lagrange_weights(fr, r0, rl);
    let wz = lagrange_weights(fz, z0, zl);
    let mut v = 0.0;
    for (b, wzb) in wz.iter().enumerate().take(zl) {
        for (c, wrc) in wr.iter().enumerate().take(rl) {
            v += wzb * wrc * a[[z0 + b, r0 + c]];
        }
    }
    v
}

/// Where `sign * a` peaks near the corner (gz, f), in fractional corner indices: a search
/// on the bicubic interpolant over the two cells around the corner (17 x 17 samples), then
/// successive zooms (9 x 9 samples, each window as wide as the last spacing) to ~1e-6 of a
/// cell.
fn peak_of_interpolant(a: &Array2<f64>, gz: usize, f: usize, sign: f64) -> (f64, f64) {
    let (nz1, nr1) = a.dim();
    let (r_max, z_max) = ((nr1 - 1) as f64, (nz1 - 1) as f64);
    let (mut cr, mut cz, mut half) = (f as f64, gz as f64, 1.0);
    let mut samples = 16;
    while half > 1e-6 {
        let mut best = (f64::NEG_INFINITY, cr, cz);
        let step = 2.0 * half / samples as f64;
        for p in 0..=samples {
            let x = (cr - half + step * p as f64).clamp(0.0, r_max);
            for q in 0..=samples {
                let y = (cz - half + step * q as f64).clamp(0.0, z_max);
                let v = sign * interpolate_corners(a, x, y);
                if v > best.0 {
                    best = (v, x, y);
                }
            }
        }
        (cr, cz) = (best.1, best.2);
        half = step;
        samples = 8;
    }
    (cr, cz)
}

/// Azimuthal vorticity du_r/dz - du_z/dr at the interior corners [g, f] (zero on the
/// boundary corners, where free slip and symmetry make the shear vanish).
pub fn vorticity(model: &Model, y: &[f64]) -> Array2<f64> {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let fl = model.fields(y);
    let ur = |j: usize, f: usize| fl.u.r[j * (nr + 1) + f];
    let uz = |gz: usize, i: usize| fl.u.z[gz * nr + i];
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
    // sub-cell: the peak of the bicubic interpolant of psi (boundary corners hold psi = 0)
    let (fr, fz) = peak_of_interpolant(&psi, gz, f, v.signum());
    let eye_r = fr * g.dr;
    let eye_z = fz * g.dz;
    // the corner vorticity (zero on the boundary: free slip and symmetry), interpolated
    // the same way
    let vort = interpolate_corners(&vorticity(model, y), fr, fz);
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
    // only the velocities: field_set would also compute the Knudsen field, every step
    let fl = model.fields(y);
    let u_r_faces = Array2::from_shape_vec((g.nz, g.nr + 1), fl.u.r).expect("shape");
    let u_z_faces = Array2::from_shape_vec((g.nz + 1, g.nr), fl.u.z).expect("shape");
    let (u_r, u_z) = centre_velocities(&u_r_faces, &u_z_faces);
    let mut s = 0.0;
    for j in 0..g.nz {
        for i in 0..g.nr {
            let n = y[g.n_index(j, i)];
            s += 0.5 * n * (u_r[[j, i]].powi(2) + u_z[[j, i]].powi(2)) * g.volume(i);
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
            match field {
                crate::discretization::grid::Field::RadialVelocity => {
                    held(g.cell(a, b - 1), g.cell(a, b))
                }
                _ => held(g.cell(a - 1, b), g.cell(a, b)),
            }
        })
        .map(|k| y[k].abs() / s[k])
        .fold(0.0, f64::max)
}

/// Fraction of the steady Omega* that defines the roll formation time.
pub const FORMATION_FRACTION: f64 = 0.9;

/// The roll formation time: when Omega*(t) first reaches [`FORMATION_FRACTION`] of its
/// steady value `steady` (same sign), interpolated linearly between the two series rows
/// that bracket the crossing. `None` when there is no roll (`steady` is zero or not
/// finite) or the series never gets there.
pub fn formation_time(time: &[f64], omega: &[f64], steady: f64) -> Option<f64> {
    if !steady.is_finite() || steady == 0.0 {
        return None;
    }
    let target = FORMATION_FRACTION;
    let frac = |w: f64| w / steady;
    let mut prev: Option<(f64, f64)> = None;
    for (&t, &w) in time.iter().zip(omega) {
        if !(t.is_finite() && w.is_finite()) {
            continue;
        }
        let x = frac(w);
        if x >= target {
            return Some(match prev {
                Some((t0, x0)) if x0 < target && x != x0 => {
                    t0 + (t - t0) * (target - x0) / (x - x0)
                }
                _ => t,
            });
        }
        prev = Some((t, x));
    }
    None
}

/// How still the roll has been at the end of a run: over the last half of the simulated
/// time (rows with t >= (t_first + t_last) / 2), the largest relative deviation of Omega*
/// from its last value, with the time the window starts. For a run that stops before its
/// residual is met (the near-empty top still draining, say), a small drift says the roll
/// itself is already steady. `None` without a roll or with fewer than two rows.
pub fn roll_drift(time: &[f64], omega: &[f64]) -> Option<(f64, f64)> {
    let rows: Vec<(f64, f64)> = time
        .iter()
        .zip(omega)
        .filter(|(t, w)| t.is_finite() && w.is_finite())
        .map(|(&t, &w)| (t, w))
        .collect();
    let (&(t_first, _), &(t_last, w_last)) = (rows.first()?, rows.last()?);
    if rows.len() < 2 || w_last == 0.0 || t_last <= t_first {
        return None;
    }
    let from = 0.5 * (t_first + t_last);
    let drift = rows
        .iter()
        .filter(|(t, _)| *t >= from)
        .map(|(_, w)| ((w - w_last) / w_last).abs())
        .fold(0.0, f64::max);
    Some((from, drift))
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::discretization::grid::Grid;
    use crate::model::Physics;

    fn model(nr: usize, nz: usize) -> Model {
        Model::new(Grid::new(nr, nz, 5.0, 20.0), Physics::for_tests())
    }

    #[test]
    fn roll_drift_over_the_last_half() {
        // Omega = 1 - exp(-t): over t in [5, 10] it deviates from its last value by at most
        // exp(-5) - exp(-10), relative to 1 - exp(-10)
        let time: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
        let omega: Vec<f64> = time.iter().map(|t| 1.0 - (-t).exp()).collect();
        let (from, drift) = roll_drift(&time, &omega).unwrap();
        assert!((from - 5.0).abs() < 1e-12, "{from}");
        let exact = ((-5f64).exp() - (-10f64).exp()) / (1.0 - (-10f64).exp());
        assert!((drift - exact).abs() < 1e-12, "{drift} vs {exact}");
        // no roll, or a single row: none
        assert!(roll_drift(&time, &vec![0.0; time.len()]).is_none());
        assert!(roll_drift(&[1.0], &[0.5]).is_none());
    }

    /// The speed of a face between two empty cells is not a flow speed; one full cell
    /// beside the face makes it one.
    #[test]
    fn max_speed_ratio_skips_faces_between_empty_cells() {
        let m = model(3, 4);
        let g = &m.grid;
        let mut y = vec![0.0; g.unknowns()];
        for c in 0..g.cells() {
            y[c] = 0.1;
            y[g.cells() + c] = 1.0;
        }
        // empty the top two rows, and blow on the face between them
        for i in 0..g.nr {
            y[g.n_index(2, i)] = 1e-9;
            y[g.n_index(3, i)] = 1e-9;
        }
        y[g.u_z_face_index(3, 1)] = 5.0;
        y[g.u_z_face_index(1, 1)] = 0.02;
        assert!((max_speed_ratio(&m, &y) - 0.02).abs() < 1e-12);
        // the face below the emptied rows touches a full cell: counted
        y[g.u_z_face_index(2, 1)] = 0.3;
        assert!((max_speed_ratio(&m, &y) - 0.3).abs() < 1e-12);
    }

    /// An isothermal barometric column n = n0 exp(-z / T): ln n is linear in z, so the
    /// differences are exact and Kn = lambda / T with lambda = 1 / (sqrt(2) pi n g0).
    #[test]
    fn knudsen_of_a_barometric_column() {
        let m = model(3, 16);
        let g = &m.grid;
        let (n0, t) = (0.4, 2.5);
        let mut y = vec![0.0; g.unknowns()];
        for j in 0..g.nz {
            for i in 0..g.nr {
                y[g.n_index(j, i)] = n0 * (-g.z_centre(j) / t).exp();
                y[g.t_index(j, i)] = t;
            }
        }
        let kn = knudsen(&m, &y);
        for j in 0..g.nz {
            let n = y[g.n_index(j, 0)];
            let eta = std::f64::consts::PI * n / 6.0;
            let g0 = (2.0 - eta) / (2.0 * (1.0 - eta).powi(3));
            let expected = 1.0 / (2f64.sqrt() * std::f64::consts::PI * n * g0 * t);
            for i in 0..g.nr {
                let rel = (kn[[j, i]] - expected).abs() / expected;
                assert!(rel < 1e-9, "cell ({j}, {i}): {} vs {expected}", kn[[j, i]]);
            }
        }
    }

    /// eta_wall - eta_axis from a density that is linear in r and z: the difference of the
    /// outermost and innermost cell centres, interpolated in z.
    #[test]
    fn contrast_of_a_linear_density() {
        let m = model(5, 10);
        let g = &m.grid;
        let mut y = vec![1.0; g.unknowns()];
        let n = |r: f64, z: f64| 0.3 + 0.02 * r - 0.01 * z;
        for j in 0..g.nz {
            for i in 0..g.nr {
                y[g.n_index(j, i)] = n(g.r_centre(i), g.z_centre(j));
            }
        }
        let (r_in, r_out) = (g.r_centre(0), g.r_centre(g.nr - 1));
        for z in [1.0, 3.0, 5.0, 7.3] {
            let expected = std::f64::consts::PI / 6.0 * (n(r_out, z) - n(r_in, z));
            let got = eta_contrast(&m, &y, z);
            assert!(
                (got - expected).abs() < 1e-13,
                "z = {z}: {got} vs {expected}"
            );
        }
        // below the first centre: clamped to it
        let first = std::f64::consts::PI / 6.0 * (n(r_out, g.z_centre(0)) - n(r_in, g.z_centre(0)));
        assert!((eta_contrast(&m, &y, 0.1) - first).abs() < 1e-13);
    }

    /// A bed settling uniformly (the same n u_z across each row) has no circulation: psi is
    /// zero everywhere, and in general it vanishes at the wall.
    #[test]
    fn uniform_settling_is_no_roll() {
        let m = model(6, 8);
        let g = &m.grid;
        let mut y = vec![0.0; g.unknowns()];
        for j in 0..g.nz {
            for i in 0..g.nr {
                y[g.n_index(j, i)] = 0.2;
                y[g.t_index(j, i)] = 1.0;
            }
        }
        for gz in 1..g.nz {
            for i in 0..g.nr {
                y[g.u_z_face_index(gz, i)] = -0.01 * gz as f64;
            }
        }
        let psi = stream_function(&m, &y);
        assert!(psi.iter().all(|p| p.abs() < 1e-15), "{psi:?}");
        // a non-uniform profile: a circulation, still zero at the wall
        for gz in 1..g.nz {
            for i in 0..g.nr {
                y[g.u_z_face_index(gz, i)] = 0.01 * (3.0 - i as f64);
            }
        }
        let psi = stream_function(&m, &y);
        assert!(psi.iter().any(|p| p.abs() > 1e-3));
        for gz in 0..=g.nz {
            assert!(psi[[gz, g.nr]].abs() < 1e-15);
        }
    }

    /// The interpolant is exact for cubics, and its peak is found to ~1e-6 of a cell.
    #[test]
    fn bicubic_interpolation_and_peak() {
        let cubic = |x: f64, y: f64| 1.0 + 0.3 * x - 0.2 * y * y + 0.01 * x.powi(3) * y;
        let a = Array2::from_shape_fn((9, 7), |(j, i)| cubic(i as f64, j as f64));
        for (x, y) in [(0.3, 0.2), (2.7, 4.4), (5.9, 7.95), (6.0, 8.0)] {
            let v = interpolate_corners(&a, x, y);
            assert!((v - cubic(x, y)).abs() < 1e-12, "({x}, {y}): {v}");
        }
        // a peak at (3.37, 4.61): -(x - 3.37)^2 - 2 (y - 4.61)^2 + 0.1 (x - 3.37)(y - 4.61)
        let bump = |x: f64, y: f64| {
            let (p, q) = (x - 3.37, y - 4.61);
            5.0 - p * p - 2.0 * q * q + 0.1 * p * q
        };
        let b = Array2::from_shape_fn((9, 7), |(j, i)| bump(i as f64, j as f64));
        let (x, y) = peak_of_interpolant(&b, 5, 3, 1.0);
        assert!(
            (x - 3.37).abs() < 1e-5 && (y - 4.61).abs() < 1e-5,
            "({x}, {y})"
        );
        let (x, y) = peak_of_interpolant(&b.mapv(|v| -v), 5, 3, -1.0);
        assert!(
            (x - 3.37).abs() < 1e-5 && (y - 4.61).abs() < 1e-5,
            "({x}, {y})"
        );
    }

    #[test]
    fn formation_time_of_an_exponential_rise() {
        // Omega = W (1 - exp(-t / tau)) reaches 0.9 W at t = tau ln 10
        let (w, tau) = (-0.02, 250.0);
        let time: Vec<f64> = (0..=4000).map(|k| k as f64).collect();
        let omega: Vec<f64> = time.iter().map(|t| w * (1.0 - (-t / tau).exp())).collect();
        let t90 = formation_time(&time, &omega, w).unwrap();
        assert!((t90 - tau * 10f64.ln()).abs() < 0.05, "{t90}");
    }

    #[test]
    fn formation_time_needs_a_roll_and_a_crossing() {
        let time = [0.0, 1.0, 2.0];
        assert_eq!(formation_time(&time, &[0.0, 0.0, 0.0], 0.0), None);
        assert_eq!(formation_time(&time, &[0.0, 0.1, 0.5], 1.0), None);
        // a roll of the wrong sign does not count; the crossing is interpolated
        let t = formation_time(&time, &[-1.0, 0.2, 1.0], 1.0).unwrap();
        assert!((t - 1.875).abs() < 1e-12, "{t}");
        // NaN rows are skipped
        let t = formation_time(&time, &[0.0, f64::NAN, 1.0], 1.0).unwrap();
        assert!((t - 1.8).abs() < 1e-12, "{t}");
    }
}
