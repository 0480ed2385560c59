//! Initial states: the isothermal barometric state at rest, and the quiescent elastic-wall
//! column (the ew = 1 steady state of the same case, solved on a single radial cell).

use crate::equations::Model;
use crate::grid::Grid;
use crate::integrate::{Observer, Outcome, Settings, integrate};

/// Packing fraction the barometric start may reach at the base.
const START_PACKING: f64 = 0.3;

/// Isothermal barometric state at rest: T = max(2 Vb^2, T_min), n proportional to
/// exp(-z / T), scaled so that the grid holds exactly `particles`. T_min keeps the base no
/// denser than a packing fraction of 0.3 (or 1.2 times the bed's mean packing when that is
/// larger), so dense beds and narrow cells start from a state the closures can take.
pub fn rest(model: &Model, particles: f64) -> Vec<f64> {
    let g = &model.grid;
    let area = std::f64::consts::PI * g.radius * g.radius;
    let n_mean = particles / (area * g.height);
    let n_cap = (START_PACKING * 6.0 / std::f64::consts::PI).max(1.2 * n_mean);
    // base density of the dilute barometric profile at temperature t; decreasing in t
    let n_base = |t: f64| particles / (area * t * (1.0 - (-g.height / t).exp()));
    let mut t0 = 2.0 * model.physics.vb.powi(2);
    if n_base(t0) > n_cap {
        let (mut lo, mut hi) = (t0, t0);
        while n_base(hi) > n_cap && hi < 1e12 {
            hi *= 2.0;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if n_base(mid) > n_cap {
                lo = mid
            } else {
                hi = mid
            }
        }
        t0 = hi;
    }
    let mut y = vec![0.0; g.unknowns()];
    for j in 0..g.nz {
        for i in 0..g.nr {
            y[g.n_index(j, i)] = (-g.z_centre(j) / t0).exp();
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

/// Copy a one-cell-wide column onto every radial cell of `grid`, at rest.
pub fn broadcast_column(column: &[f64], grid: &Grid) -> Vec<f64> {
    let nz = grid.nz;
    let mut y = vec![0.0; grid.unknowns()];
    for j in 0..nz {
        for i in 0..grid.nr {
            y[grid.n_index(j, i)] = column[j];
            y[grid.t_index(j, i)] = column[nz + j];
        }
    }
    y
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
