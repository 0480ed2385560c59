//! What is solved: the case, the physics parameters, the closures and the boundary fluxes.

pub mod boundary;
pub mod case;
pub mod closure;
pub mod regularization;

pub use regularization::Regularization;

use closure::Closure;

/// The parameters of the physics, dimensionless.
#[derive(Clone, Debug)]
pub struct Physics {
    pub closure: Closure,
    /// Particle-particle restitution e.
    pub restitution: f64,
    /// Base restitution eb.
    pub restitution_base: f64,
    /// Sidewall restitution ew.
    pub restitution_wall: f64,
    /// Root-mean-square base velocity Vb*.
    pub vb: f64,
    /// Prefactor F of the boundary energy fluxes (1 = kinetic theory, 2 = paper's text).
    pub flux_factor: f64,
    /// The number of particles N: with the grid's radius and height, the bed's mean
    /// density, the scale of the near-vacuum regularization.
    pub particles: f64,
    /// L of the rarefied-gas limit of the viscosities, in particle diameters
    /// (docs/model.md#rarefied-viscosity): mu and lambda carry 1 / (1 + lambda_mfp / L).
    /// None: the paper's closures as they are.
    pub mean_free_path_limit: Option<f64>,
}

/// A lossy-wall Jenkins bed for unit tests.
#[cfg(test)]
impl Physics {
    pub(crate) fn for_tests() -> Self {
        Physics {
            closure: Closure::Jenkins,
            restitution: 0.9,
            restitution_base: 0.9,
            restitution_wall: 0.7,
            vb: 1.2,
            flux_factor: 1.0,
            particles: 700.0,
            mean_free_path_limit: None,
        }
    }
}
