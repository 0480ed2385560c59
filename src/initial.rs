//! Initial states: the isothermal barometric state at rest, and the quiescent elastic-wall
//! column (the ew = 1 steady state of the same case, solved on a single radial cell).

use crate::boundary::base_flux_in;
use crate::case::RANDOM_CLOSE_PACKING;
use crate::closure::{compressibility, packing};
use crate::equations::Model;
use crate::grid::Grid;
use crate::integrate::{Observer, Outcome, Settings, integrate};
use std::f64::consts::PI;

/// The isothermal hydrostatic column at temperature `t`: n(z) on `z` (increasing), from
/// d(n T Z(eta))/dz = -n with the equation of state (2.39), base density chosen so that
/// the column holds `per_area` particles per unit base area (trapezoidal rule on a fine
/// sub-grid, RK4 in z).
fn isothermal_column(t: f64, e: f64, height: f64, per_area: f64, z: &[f64]) -> (f64, Vec<f64>) {
    // d ln n / dz = -1 / (T (Z + eta dZ/deta))
    let slope = |n: f64| {
        let eta = packing(n);
        let h = 1e-7;
        let dz_deta = (compressibility(eta + h, e) - compressibility(eta - h, e)) / (2.0 * h);
        -1.0 / (t * (compressibility(eta, e) + eta * dz_deta))
    };
    let steps = 400;
    let dz = height / steps as f64;
    let profile = |n0: f64| -> Vec<f64> {
        let mut out = Vec::with_capacity(steps + 1);
        let mut ln = n0.ln();
        out.push(n0);
        for _ in 0..steps {
            let f = |l: f64| slope(l.exp());
            let k1 = f(ln);
            let k2 = f(ln + 0.5 * dz * k1);
            let k3 = f(ln + 0.5 * dz * k2);
            let k4 = f(ln + dz * k3);
            ln += dz / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            out.push(ln.exp());
        }
        out
    };
    let mass = |p: &[f64]| dz * (p.iter().sum::<f64>() - 0.5 * (p[0] + p[steps]));
    // bisection on ln n0 between a dilute base and random close packing
    let (mut lo, mut hi) = (
        (per_area / height * 1e-3).ln(),
        (RANDOM_CLOSE_PACKING * 6.0 / PI).ln(),
    );
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if mass(&profile(mid.exp())) > per_area {
            hi = mid
        } else {
            lo = mid
        }
    }
    let p = profile(hi.exp());
    // interpolate ln n, floored at the smallest positive double: in a cold column n
    // underflows to 0 above the base, and ln 0 = -inf would make the interpolation 0 * inf
    let ln_p: Vec<f64> = p.iter().map(|&n| n.max(f64::MIN_POSITIVE).ln()).collect();
    let values = z
        .iter()
        .map(|&zz| {
            let x = (zz / dz).clamp(0.0, steps as f64);
            let k = (x.floor() as usize).min(steps - 1);
            let w = x - k as f64;
            (ln_p[k] * (1.0 - w) + ln_p[k + 1] * w).exp()
        })
        .collect();
    (p[0], values)
}

/// The isothermal temperature at which the base's energy input balances the collisional
/// cooling of the isothermal hydrostatic column (both from the case's closure), found by
/// bisection in ln T; None when no balance exists (e = eb = 1: nothing dissipates).
fn balanced_temperature(model: &Model, per_area: f64) -> Option<f64> {
    let p = &model.physics;
    let g = &model.grid;
    let z: Vec<f64> = (0..g.nz).map(|j| g.z_centre(j)).collect();
    let imbalance = |t: f64| {
        let (n_base, n) = isothermal_column(t, p.restitution, g.height, per_area, &z);
        let input = base_flux_in(n_base, t, p.vb, p.restitution_base, p.flux_factor);
        let cooling: f64 = n
            .iter()
            .map(|&n| p.closure.transport(n, t, p.restitution).gamma)
            .sum::<f64>()
            * g.dz;
        input - cooling
    };
    let vb2 = p.vb * p.vb;
    let (mut lo, mut hi) = ((1e-4 * vb2).ln(), (1e4 * vb2).ln());
    if imbalance(lo.exp()) <= 0.0 || imbalance(hi.exp()) >= 0.0 {
        return None;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if imbalance(mid.exp()) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    Some((0.5 * (lo + hi)).exp())
}

/// The start at rest: the isothermal hydrostatic column (dense equation of state) at the
/// temperature that balances the base's energy input against the bed's collisional cooling,
/// scaled so that the grid holds exactly `particles`. Starting from an energy balance avoids
/// the violent collapse (and the vacuum it opens) of a bed started too hot, and the dense
/// equation of state keeps the base below random close packing. Where no balance exists
/// (nothing dissipates), T = 2 Vb^2.
pub fn rest(model: &Model, particles: f64) -> Vec<f64> {
    let g = &model.grid;
    let per_area = particles / (PI * g.radius * g.radius);
    let t0 = balanced_temperature(model, per_area).unwrap_or(2.0 * model.physics.vb.powi(2));
    let z: Vec<f64> = (0..g.nz).map(|j| g.z_centre(j)).collect();
    let (_, column) = isothermal_column(t0, model.physics.restitution, g.height, per_area, &z);
    let mut y = vec![0.0; g.unknowns()];
    for j in 0..g.nz {
        for i in 0..g.nr {
            y[g.n_index(j, i)] = column[j];
            y[g.t_index(j, i)] = t0;
        }
    }
    let scale = particles / model.particles(&y);
    for v in &mut y[..g.cells()] {
        *v *= scale;
    }
    y
}

/// The same model on one radial cell with an elastic sidewall: the quiescent column.
pub fn column_model(model: &Model) -> Model {
    let g = &model.grid;
    let mut physics = model.physics.clone();
    physics.restitution_wall = 1.0;
    Model::new(Grid::new(1, g.nz, g.radius, g.height), physics)
        .with_vacuum_density(model.vacuum_density)
}

/// Copy a one-cell-wide column state (n, T, u_z) onto every radial cell of `grid`:
/// a radially uniform state, u_r = 0.
pub fn broadcast_column(column: &[f64], grid: &Grid) -> Vec<f64> {
    let nz = grid.nz;
    let mut y = vec![0.0; grid.unknowns()];
    for j in 0..nz {
        for i in 0..grid.nr {
            y[grid.n_index(j, i)] = column[j];
            y[grid.t_index(j, i)] = column[nz + j];
        }
    }
    if column.len() == 3 * nz - 1 {
        for gz in 1..nz {
            for i in 0..grid.nr {
                y[grid.u_z_face_index(gz, i)] = column[2 * nz + gz - 1];
            }
        }
    }
    y
}

/// The column (n, T, u_z of one radial cell) of a radially uniform state, or None when the
/// state is not exactly uniform in r and free of radial flow.
pub fn uniform_column(y: &[f64], grid: &Grid) -> Option<Vec<f64>> {
    let nz = grid.nz;
    let mut col = vec![0.0; 3 * nz - 1];
    for j in 0..nz {
        col[j] = y[grid.n_index(j, 0)];
        col[nz + j] = y[grid.t_index(j, 0)];
        for i in 1..grid.nr {
            if y[grid.n_index(j, i)] != col[j] || y[grid.t_index(j, i)] != col[nz + j] {
                return None;
            }
        }
        if (1..grid.nr).any(|f| y[grid.u_r_face_index(j, f)] != 0.0) {
            return None;
        }
    }
    for gz in 1..nz {
        col[2 * nz + gz - 1] = y[grid.u_z_face_index(gz, 0)];
        if (1..grid.nr).any(|i| y[grid.u_z_face_index(gz, i)] != col[2 * nz + gz - 1]) {
            return None;
        }
    }
    Some(col)
}

/// Solve the elastic-wall column of `model` to steady state from rest.
pub fn solve_column(
    model: &Model,
    particles: f64,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Outcome {
    let col = column_model(model);
    let y0 = rest(&col, particles);
    integrate(&col, y0, 0.0, settings, observer)
}
