//! The steady-state measure and the checks of a state (docs/model.md#steady-state).
//!
//! A state is steady when the mass-weighted root mean square of its rates, each relative
//! to the unknown's own scale, falls below `run.steady_tol`; the same scales set the
//! integrator's absolute tolerances. After every step the state must stay physical.

use crate::discretization::balances::Model;
use crate::discretization::grid::{Dir, Field};
use crate::discretization::operators::mean;
use crate::model::closure::packing;
use crate::solver::march::Failure;

/// Largest packing fraction a state may reach before the run is stopped.
pub const MAX_PACKING: f64 = 0.65;

impl Model {
    /// Characteristic size of each unknown for scaling: n, T themselves and sqrt(T) at the
    /// face for velocities.
    pub fn scales(&self, y: &[f64]) -> Vec<f64> {
        let g = &self.grid;
        let nc = g.cells();
        let mut s = vec![0.0; y.len()];
        for c in 0..nc {
            s[c] = self.effective_density(y[c]).abs();
            s[nc + c] = y[nc + c].abs();
        }
        for d in Dir::BOTH {
            for (j, i) in g.interior_faces(d) {
                let (down, up) = g.cells_beside(d, j, i);
                let tf = mean(y[nc + down], y[nc + up]);
                s[g.velocity_index(d, j, i)] = tf.abs().sqrt();
            }
        }
        s
    }

    /// Mass carried by each unknown's control volume (over 2 pi): n V at cells (for n and
    /// T), the face mean of n times the face's control volume for velocities, n the
    /// carried density (docs/model.md#near-vacuum): a cell the bed has emptied, where the
    /// integrator's error leaves n a few 1e-11 of the mean either side of zero, weighs
    /// what it holds (1e-12 of the mean at n = 0, less below), not the effective
    /// density's floor of 1e-9, so that the heating rate of its temperature (divided by
    /// the inertia floor, and meaningless) cannot hold the verdict above
    /// `run.steady_tol` once the bed itself has settled.
    pub fn masses(&self, y: &[f64]) -> Vec<f64> {
        let g = &self.grid;
        let nc = g.cells();
        let n: Vec<f64> = y[..nc]
            .iter()
            .map(|&n| self.regularization.carried_density(n).abs())
            .collect();
        let mut m = vec![0.0; y.len()];
        for (j, i) in g.cell_positions() {
            let c = g.cell(j, i);
            m[c] = n[c] * g.volume(j, i);
            m[nc + c] = m[c];
        }
        for d in Dir::BOTH {
            for (j, i) in g.interior_faces(d) {
                let (down, up) = g.cells_beside(d, j, i);
                m[g.velocity_index(d, j, i)] = mean(n[down], n[up]) * g.face_volume(d, j, i);
            }
        }
        m
    }

    /// The steady-state measure: the mass-weighted root mean square of f_i / scale_i, i.e.
    /// the relative rate of change per unit time sqrt(d/g), averaged over the particles.
    /// Weighting by mass keeps the nearly empty top of the bed, where the rates are fastest
    /// and hydrodynamics least meaningful, from dominating the verdict.
    pub fn scaled_residual(&self, y: &[f64], dy: &[f64]) -> f64 {
        weighted_residual(&self.scales(y), &self.masses(y), dy)
    }
}

/// The steady measure of the rates `dy` with given `scales` and `masses`
/// ([`Model::scaled_residual`] with those of its own state).
pub fn weighted_residual(scales: &[f64], masses: &[f64], dy: &[f64]) -> f64 {
    let total: f64 = masses.iter().sum();
    let sum: f64 = dy
        .iter()
        .zip(scales)
        .zip(masses)
        .map(|((d, s), m)| m * (d / s).powi(2))
        .sum();
    (sum / total).sqrt()
}

/// Where a state changes fastest relative to its own scale, and the density there against
/// the bed's mean: the place a step-size collapse or a stall comes from, e.g. "T at
/// (z = 24.38, r = 7.25), where the density is 3.1e-6 of the mean". A place the bed has
/// nearly emptied points at a wisp of gas the dilute viscosity holds up (README, "When a
/// run fails"), not at the bed.
pub fn fastest(model: &Model, y: &[f64]) -> String {
    let mut dy = vec![0.0; y.len()];
    model.rhs(y, &mut dy);
    let s = model.scales(y);
    let k = (0..y.len())
        .filter(|&k| (dy[k] / s[k]).is_finite())
        .max_by(|&a, &b| (dy[a] / s[a]).abs().total_cmp(&(dy[b] / s[b]).abs()))
        .unwrap_or(0);
    format!(
        "{}, where the density is {:.1e} of the mean",
        place(model, k),
        relative_density(model, y, k)
    )
}

/// The density at unknown k (its cell's, or the mean of a face's two cells) over the
/// bed's mean.
fn relative_density(model: &Model, y: &[f64], k: usize) -> f64 {
    let (down, up) = model.grid.cells_of_unknown(k);
    mean(y[down], y[up]) / model.mean_density()
}

/// What holds the steady measure of a state up: the unknown whose mass-weighted term is
/// the largest, its share of the measure's square, and the density there against the
/// bed's mean, e.g. "72% of it from T at (z = 21.02, r = 17.94), where the density is
/// 4.4e-5 of the mean". A share from a place the bed has nearly emptied says the bed
/// itself has settled and a wisp of gas has not.
pub fn held_by(model: &Model, y: &[f64]) -> String {
    let mut dy = vec![0.0; y.len()];
    model.rhs(y, &mut dy);
    let (s, m) = (model.scales(y), model.masses(y));
    let terms: Vec<f64> = (0..y.len())
        .map(|k| m[k] * (dy[k] / s[k]).powi(2))
        .map(|t| if t.is_finite() { t } else { 0.0 })
        .collect();
    let total: f64 = terms.iter().sum();
    let Some(k) = (0..y.len()).max_by(|&a, &b| terms[a].total_cmp(&terms[b])) else {
        return "an empty state".to_string();
    };
    format!(
        "{:.0}% of it from {}, where the density is {:.1e} of the mean",
        100.0 * terms[k] / total.max(f64::MIN_POSITIVE),
        place(model, k),
        relative_density(model, y, k)
    )
}

/// Unknown k by field and place, e.g. "T at (z = 24.38, r = 7.25)".
fn place(model: &Model, k: usize) -> String {
    let g = &model.grid;
    let (field, a, b) = g.locate(k);
    let (name, (r, z)) = match field {
        Field::Density => ("n", (g.r_centre(b), g.z_centre(a))),
        Field::Temperature => ("T", (g.r_centre(b), g.z_centre(a))),
        Field::RadialVelocity => ("u_r", g.face_position(Dir::R, a, b)),
        Field::AxialVelocity => ("u_z", g.face_position(Dir::Z, a, b)),
    };
    format!("{name} at (z = {z:.2}, r = {r:.2})")
}

/// Check positivity and packing of a state.
pub fn check_state(model: &Model, y: &[f64], time: f64) -> Option<Failure> {
    let g = &model.grid;
    if let Some(index) = y.iter().position(|v| !v.is_finite()) {
        return Some(Failure::NonFinite { time, index });
    }
    // the raw density may dip below zero by the integrator's absolute error in the vacuum
    // (see Regularization::effective_density); a density that is negative on the scale of
    // the bed is a failure
    let floor = model.regularization.negative_density_floor();
    for (j, i) in g.cell_positions() {
        let (z, r) = (g.z_centre(j), g.r_centre(i));
        let n = y[g.n_index(j, i)];
        let t = y[g.t_index(j, i)];
        if n <= floor {
            return Some(Failure::Negative {
                what: "density",
                value: n,
                time,
                z,
                r,
            });
        }
        if t <= 0.0 {
            return Some(Failure::Negative {
                what: "temperature",
                value: t,
                time,
                z,
                r,
            });
        }
        let eta = packing(model.effective_density(n));
        if eta > MAX_PACKING {
            return Some(Failure::Overpacked { eta, time, z, r });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::grid::Grid;
    use crate::discretization::jacobian::probe_state;
    use crate::model::Physics;

    /// A settled bed under a vacuum whose temperature still drifts: the random suite's
    /// dense Garzo-Dufty bed (N = 2400, Vb* = 0.61) ended there, its emptied cells at
    /// n ~ -1e-10 n_mean (the integrator's error) heating at 3% per unit time and the bed
    /// itself at 1e-10. The vacuum carries no particles, so the verdict must be the bed's:
    /// steady. With the emptied cells weighed at the effective density's floor (1e-9 of
    /// the mean) the measure is 4e-7.
    #[test]
    fn a_drifting_vacuum_does_not_hold_the_steady_verdict() {
        let model = Model::new(Grid::new(4, 6, 3.0, 6.0), Physics::for_tests());
        let g = &model.grid;
        let mean = model.physics.particles / (std::f64::consts::PI * 9.0 * 6.0);
        let mut y = probe_state(&model);
        let mut dy = vec![0.0; y.len()];
        for (j, i) in g.cell_positions() {
            let (n, t) = (g.n_index(j, i), g.t_index(j, i));
            if j == 5 {
                y[n] = -1e-10 * mean;
                dy[t] = -0.03 * y[t];
            } else {
                dy[n] = 1e-10 * y[n];
                dy[t] = 1e-10 * y[t];
            }
        }
        let residual = model.scaled_residual(&y, &dy);
        assert!(
            residual < 1e-8,
            "the bed has settled, the measure is {residual:.2e}"
        );
        // and the bed's own rates still count in full
        for (j, i) in g.cell_positions() {
            if j < 5 {
                dy[g.t_index(j, i)] = 1e-6 * y[g.t_index(j, i)];
            }
        }
        let residual = model.scaled_residual(&y, &dy);
        assert!(
            residual > 5e-7,
            "the bed drifts at 1e-6, the measure is {residual:.2e}"
        );
    }
}
