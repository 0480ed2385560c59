//! The near-vacuum regularization (docs/model.md#near-vacuum).
//!
//! The top of a dense or weakly driven bed is nearly empty, and there the per-particle
//! momentum and energy equations are singular: a cell's acceleration and heating rate go
//! as 1/n. Three density scales, each a fixed fraction of the bed's mean density, keep
//! them finite without touching the conservative continuity equation (N stays exact):
//!
//! - the inertial density ([`Regularization::inertial_density`]): what the momentum and
//!   energy equations divide by;
//! - the carried density ([`Regularization::carried_density`]): the smooth positive part
//!   of a cell's density that the mass fluxes and the boundary fluxes see;
//! - the effective density ([`Regularization::effective_density`]): what the steady-state
//!   measure, the integrator's tolerances, the packing check and the diagnostics use.
//!
//! Each is (n + sqrt(n^2 + 4 eps^2)) / 2 at its own eps: n where n >> eps, eps where
//! |n| << eps, ~eps^2 / |n| where n << -eps.

use crate::scalar::Real;

/// The inertia floor, relative to the bed's mean density.
pub const INERTIA_FRACTION: f64 = 1e-6;
/// The density scale of the positive part carried by the mass fluxes, relative to the
/// bed's mean density.
pub const FLUX_FRACTION: f64 = 1e-12;
/// The density scale of the effective density, relative to the bed's mean density.
pub const VACUUM_FRACTION: f64 = 1e-9;

/// The three density scales of the regularization (absolute, per d^3); zero switches one
/// off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Regularization {
    /// eps of [`Regularization::inertial_density`].
    pub inertia: f64,
    /// eps of [`Regularization::carried_density`].
    pub flux: f64,
    /// eps of [`Regularization::effective_density`].
    pub vacuum: f64,
}

/// (n + sqrt(n^2 + 4 eps^2)) / 2; n itself when eps = 0.
#[inline]
pub fn smooth_floor<S: Real>(n: S, eps: f64) -> S {
    if eps > 0.0 {
        (n + (n * n + 4.0 * eps * eps).sqrt()) * 0.5
    } else {
        n
    }
}

impl Regularization {
    /// None at all: the bare equations, singular where a cell empties.
    pub const NONE: Regularization = Regularization {
        inertia: 0.0,
        flux: 0.0,
        vacuum: 0.0,
    };

    /// The regularization of a bed whose mean number density is `mean`: the fractions
    /// above of it. Every run uses this.
    pub fn for_mean_density(mean: f64) -> Self {
        Regularization {
            inertia: INERTIA_FRACTION * mean,
            flux: FLUX_FRACTION * mean,
            vacuum: VACUUM_FRACTION * mean,
        }
    }

    /// The density the momentum and energy equations (per particle) divide by.
    ///
    /// A cell that holds less than eps (a millionth of the bed's mean density) responds to
    /// forces and heating as if it held eps: its velocity and temperature rates stay
    /// bounded, where with 1/n they grow without bound as the cell empties (and change sign
    /// if the integrator's error takes n below zero). Where n >> eps the accelerations and
    /// heating rates change by the relative amount (eps / n)^2.
    #[inline]
    pub fn inertial_density<S: Real>(&self, n: S) -> S {
        smooth_floor(n, self.inertia)
    }

    /// The density the mass fluxes carry and the boundary fluxes see: an integration
    /// error that takes a nearly empty cell a little below zero cannot make it a source,
    /// or be amplified by the donor cap (which assumes positive cells), and the flux out
    /// of an empty cell vanishes with it. The fluxes stay face fluxes, so N is conserved
    /// exactly.
    #[inline]
    pub fn carried_density<S: Real>(&self, n: S) -> S {
        smooth_floor(n, self.flux)
    }

    /// How much of its inertia a cell of density n holds: carried / inertial density,
    /// 1 - O((eps_inertia / n)^2) where n >> eps_inertia, eps_flux / eps_inertia (1e-6)
    /// in a cell the bed has emptied, 1 without a regularization. It weighs the
    /// density-gradient heat flux through a face (docs/model.md#near-vacuum).
    #[inline]
    pub fn occupancy<S: Real>(&self, n: S) -> S {
        self.carried_density(n) / self.inertial_density(n)
    }

    /// The density of the steady-state measure, the integrator's tolerances, the packing
    /// check and the output diagnostics: smooth and positive, n to relative order
    /// (eps/n)^2, where the integrator's absolute error can take the raw n through zero.
    #[inline]
    pub fn effective_density<S: Real>(&self, n: S) -> S {
        if self.vacuum > 0.0 {
            let e2 = 4.0 * self.vacuum * self.vacuum;
            (n + (n * n + e2).sqrt()) * 0.5
        } else {
            n
        }
    }

    /// The most negative raw density a state may hold before it counts as negative on the
    /// scale of the bed (the integrator's absolute error in the vacuum): -1000 eps of the
    /// effective density, or 0 without a regularization.
    pub fn negative_density_floor(&self) -> f64 {
        if self.vacuum > 0.0 {
            -1e3 * self.vacuum
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_floor_is_n_far_above_the_floor_and_positive_below() {
        for &n in &[1e-3, 1e-2, 0.3] {
            let f: f64 = smooth_floor(n, 1e-6);
            // (n + sqrt(n^2 + 4 e^2)) / 2 = n (1 + (e / n)^2 + ...)
            let x2 = (1e-6 / n).powi(2);
            assert!((f / n - 1.0 - x2).abs() < 2.0 * x2 * x2 + 1e-15, "{n}: {f}");
        }
        for &n in &[0.0, -1e-9, -1.0, 1e-12] {
            let f: f64 = smooth_floor(n, 1e-6);
            assert!(f > 0.0 && f <= 1e-6 + n.max(0.0), "{n}: {f}");
        }
        assert_eq!(smooth_floor(-0.5, 0.0), -0.5);
    }
}
