//! Kinetic-theory closures: equation of state and transport coefficients as pure functions of
//! the local number density `n`, granular temperature `T` and particle restitution `e`.
//!
//! Everything is dimensionless (m = d = g = 1), `eta = pi n / 6` is the packing fraction.
//! Both closures share the Carnahan-Starling contact value (2.13) and the pressure (2.39).

pub mod garzo_dufty;
pub mod jenkins;
#[cfg(test)]
mod tests_point;

use crate::scalar::Real;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which set of transport coefficients closes the balances (2.3)-(2.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Closure {
    /// Jenkins (2.10)-(2.16): no density-gradient heat flux.
    Jenkins,
    /// Garzo & Dufty (1999), (2.18)-(2.38).
    GarzoDufty,
}

impl Closure {
    pub fn name(self) -> &'static str {
        match self {
            Closure::Jenkins => "jenkins",
            Closure::GarzoDufty => "garzo-dufty",
        }
    }

    /// All coefficients at one point.
    pub fn transport<S: Real>(self, n: S, temperature: S, e: f64) -> Transport<S> {
        match self {
            Closure::Jenkins => jenkins::transport(n, temperature, e),
            Closure::GarzoDufty => garzo_dufty::transport(n, temperature, e),
        }
    }
}

/// The local closure: stress, heat flux and cooling coefficients.
#[derive(Clone, Copy, Debug)]
pub struct Transport<S> {
    /// Pressure P = n T Z (2.39).
    pub pressure: S,
    /// Shear viscosity mu.
    pub mu: S,
    /// Bulk viscosity lambda.
    pub lambda: S,
    /// Thermal conductivity kappa in J = -kappa grad T - mu_e grad n (2.9).
    pub kappa: S,
    /// Density-gradient coefficient mu_e (zero for Jenkins).
    pub mu_e: S,
    /// Collisional cooling in a state at rest (per unit volume).
    pub gamma: S,
    /// Coefficient of div u in the cooling: total cooling = gamma + gamma_div * div u.
    pub gamma_div: S,
}

/// Packing fraction eta = pi n / 6.
#[inline]
pub fn packing<S: Real>(n: S) -> S {
    n * (PI / 6.0)
}

/// Carnahan-Starling contact value g0 = (2 - eta) / (2 (1 - eta)^3), (2.13).
#[inline]
pub fn contact_value<S: Real>(eta: S) -> S {
    let one_m = S::cst(1.0) - eta;
    (S::cst(2.0) - eta) / (one_m.powi(3) * 2.0)
}

/// d ln g0 / d eta for the Carnahan-Starling form.
#[inline]
pub fn dln_contact_value<S: Real>(eta: S) -> S {
    (S::cst(1.0) - eta).recip() * 3.0 - (S::cst(2.0) - eta).recip()
}

/// Compressibility Z = 1 + 2 (1 + e) eta g0, so that P = n T Z (2.39).
#[inline]
pub fn compressibility<S: Real>(eta: S, e: f64) -> S {
    eta * contact_value(eta) * (2.0 * (1.0 + e)) + 1.0
}

/// Pressure P = n T Z(eta) (2.39).
#[inline]
pub fn pressure<S: Real>(n: S, temperature: S, e: f64) -> S {
    n * temperature * compressibility(packing(n), e)
}

#[cfg(test)]
pub(crate) mod test_support {
    /// Relative difference.
    pub fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::rel;
    use super::*;

    #[test]
    fn contact_value_limits() {
        assert_eq!(contact_value(0.0), 1.0);
        // eta = 0.5: (1.5) / (2 * 0.125) = 6
        assert!(rel(contact_value(0.5), 6.0) < 1e-14);
        let h = 1e-6;
        let eta = 0.37;
        let fd = (contact_value(eta + h).ln() - contact_value(eta - h).ln()) / (2.0 * h);
        assert!(rel(dln_contact_value(eta), fd) < 1e-8);
    }

    #[test]
    fn pressure_is_ideal_gas_when_dilute() {
        let p = pressure(1e-9, 2.0, 0.9);
        assert!(rel(p, 2e-9) < 1e-8);
    }
}
