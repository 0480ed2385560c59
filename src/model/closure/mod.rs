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

    /// Whether the heat flux has a density-gradient part (mu_e != 0).
    pub fn has_density_gradient_flux(self) -> bool {
        matches!(self, Closure::GarzoDufty)
    }

    /// All coefficients at one point.
    pub fn transport<S: Real>(self, n: S, temperature: S, e: f64) -> Transport<S> {
        match self {
            Closure::Jenkins => jenkins::transport(n, temperature, e),
            Closure::GarzoDufty => garzo_dufty::transport(n, temperature, e),
        }
    }
}

/// The closure homotopy of the column start's continuation (`run::continuation`):
/// every coefficient (1 - s) Jenkins + s Garzo-Dufty, s in [0, 1]; at s = 0 and s = 1 the
/// two closures' values (the pressure is the same in both), Jenkins' cooling times
/// `jenkins_cooling` ([`crate::model::Physics::jenkins_cooling_factor`]). Not a case key.
pub fn blended_transport<S: Real>(
    n: S,
    temperature: S,
    e: f64,
    s: f64,
    jenkins_cooling: f64,
) -> Transport<S> {
    let a = jenkins::transport(n, temperature, e).with_cooling_factor(jenkins_cooling);
    let b = garzo_dufty::transport(n, temperature, e);
    let mix = |x: S, y: S| x * (1.0 - s) + y * s;
    Transport {
        pressure: mix(a.pressure, b.pressure),
        mu: mix(a.mu, b.mu),
        lambda: mix(a.lambda, b.lambda),
        kappa: mix(a.kappa, b.kappa),
        mu_e: mix(a.mu_e, b.mu_e),
        gamma: mix(a.gamma, b.gamma),
        gamma_div: mix(a.gamma_div, b.gamma_div),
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

impl<S: Real> Transport<S> {
    /// The same coefficients with the collisional cooling (gamma and gamma_div) times
    /// `factor`; at 1 the values untouched, bit for bit (docs/model.md#exact-losses).
    pub fn with_cooling_factor(self, factor: f64) -> Self {
        if factor == 1.0 {
            return self;
        }
        Transport {
            gamma: self.gamma * factor,
            gamma_div: self.gamma_div * factor,
            ..self
        }
    }

    /// The same coefficients with the shear and bulk viscosities limited by the mean free
    /// path (docs/model.md#rarefied-viscosity): both times
    /// [`rarefaction_factor`]`(n, L)` = 1 / (1 + lambda / L) with `limit` = Some(L), in
    /// particle diameters. With `None` (the paper's model) nothing changes: the same
    /// values, bit for bit. Everything else (pressure, conduction, cooling) is the
    /// closure's. `n` is the density the mean free path is taken at.
    pub fn with_mean_free_path_limit(self, n: S, limit: Option<f64>) -> Self {
        let Some(limit) = limit else { return self };
        let f = rarefaction_factor(n, limit);
        Transport {
            mu: self.mu * f,
            lambda: self.lambda * f,
            ..self
        }
    }
}

impl<S: Real> Transport<S> {
    /// The same coefficients with the heat flux's, kappa and mu_e, times
    /// [`rarefaction_factor`]`(n, L)` = 1 / (1 + lambda / L), `limit` = L in particle
    /// diameters (docs/model.md#vertical-conduction); the model takes these for the
    /// vertical heat flux only.
    pub fn with_conduction_limit(self, n: S, limit: f64) -> Self {
        let f = rarefaction_factor(n, limit);
        Transport {
            kappa: self.kappa * f,
            mu_e: self.mu_e * f,
            ..self
        }
    }
}

/// The mean free path lambda = 1 / (sqrt(2) pi n g0(eta)) (Chapman & Cowling's dense-gas
/// value, d = 1); infinite at n = 0.
#[inline]
pub fn mean_free_path<S: Real>(n: S) -> S {
    (n * contact_value(packing(n)) * (std::f64::consts::SQRT_2 * PI)).recip()
}

/// 1 / (1 + lambda / L), written as x / (1 + x) with x = L / lambda = sqrt(2) pi n g0 L,
/// so that it is finite (zero) at n = 0: about 1 - lambda / L in the dense bed
/// (lambda << L), about L / lambda, proportional to n, in the dilute limit.
#[inline]
pub fn rarefaction_factor<S: Real>(n: S, limit: f64) -> S {
    let x = n * contact_value(packing(n)) * (std::f64::consts::SQRT_2 * PI * limit);
    x / (x + 1.0)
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

    /// Every coefficient of a transport, as bits.
    fn bits(t: &Transport<f64>) -> [u64; 7] {
        [
            t.pressure,
            t.mu,
            t.lambda,
            t.kappa,
            t.mu_e,
            t.gamma,
            t.gamma_div,
        ]
        .map(f64::to_bits)
    }

    const CLOSURES: [Closure; 2] = [Closure::Jenkins, Closure::GarzoDufty];

    /// Without a limit (the paper's model, the default) the transport is the closure's own,
    /// bit for bit, in values and in dual-number derivatives.
    #[test]
    fn no_limit_is_the_closure_bit_for_bit() {
        use crate::scalar::Dual;
        for closure in CLOSURES {
            for (n, t) in [(1e-9, 0.3), (0.02, 1.7), (0.6, 2.2), (1.1, 0.9)] {
                let c = closure.transport(n, t, 0.91);
                assert_eq!(bits(&c.with_mean_free_path_limit(n, None)), bits(&c));
                let (nd, td) = (Dual::new(n, 1.0), Dual::new(t, -0.3));
                let d = closure.transport(nd, td, 0.91);
                let l = d.with_mean_free_path_limit(nd, None);
                for (a, b) in [(l.mu, d.mu), (l.lambda, d.lambda), (l.kappa, d.kappa)] {
                    assert_eq!(
                        (a.v.to_bits(), a.d.to_bits()),
                        (b.v.to_bits(), b.d.to_bits())
                    );
                }
            }
        }
    }

    /// The factor against 1 / (1 + lambda / L) with lambda = 1 / (sqrt(2) pi n g0) written
    /// out, its limits, and its dual-number derivative against a central difference.
    #[test]
    fn rarefaction_factor_closed_form() {
        use crate::scalar::Dual;
        let limit = 2.5;
        for k in 0..=40 {
            // eta from 5e-11 to 0.5
            let n = 1e-10 * 10f64.powf(k as f64 * 0.25);
            let eta = PI * n / 6.0;
            let g0 = (2.0 - eta) / (2.0 * (1.0 - eta).powi(3));
            let lambda = 1.0 / (2f64.sqrt() * PI * n * g0);
            assert!(rel(mean_free_path(n), lambda) < 1e-14, "n = {n}");
            let f = rarefaction_factor(n, limit);
            assert!(rel(f, 1.0 / (1.0 + lambda / limit)) < 1e-13, "n = {n}: {f}");
            let h = 1e-6 * n;
            let fd =
                (rarefaction_factor(n + h, limit) - rarefaction_factor(n - h, limit)) / (2.0 * h);
            let dual = rarefaction_factor(Dual::new(n, 1.0), limit);
            assert!(rel(dual.d, fd) < 1e-7, "n = {n}: d/dn {} vs {fd}", dual.d);
        }
        // empty: exactly 0; dilute: L / lambda; dense: 1 - lambda / L
        assert_eq!(rarefaction_factor(0.0, limit), 0.0);
        let n = 1e-9;
        let x = limit / mean_free_path(n);
        assert!(rel(rarefaction_factor(n, limit), x) < 2.0 * x);
        let n = 1.0;
        let x = mean_free_path(n) / limit;
        assert!((1.0 - rarefaction_factor(n, limit) - x).abs() < 2.0 * x * x);
    }

    /// With the limit, the shear and bulk viscosities, and nothing else, carry the factor;
    /// in the dilute limit mu -> mu_dilute L / lambda -> 0 with mu / n bounded, tending to
    /// mu_dilute sqrt(2) pi L (g0 -> 1), for both closures (mu_dilute is the closure's own
    /// limit: (5/16) sqrt(T / pi) for Jenkins, that over nu_eta - zeta0 / 2 for
    /// Garzo-Dufty at e < 1); an empty cell has no viscosity.
    #[test]
    fn limited_viscosity_vanishes_with_the_density_per_particle_bounded() {
        let (t, limit) = (2.3, 2.5);
        let jenkins_dilute = 5.0 / 16.0 * (t / PI).sqrt();
        assert!(rel(Closure::Jenkins.transport(0.0, t, 0.91).mu, jenkins_dilute) < 1e-14);
        for closure in CLOSURES {
            let mu_dilute = closure.transport(0.0, t, 0.91).mu;
            let per_particle = mu_dilute * 2f64.sqrt() * PI * limit;
            for n in [1e-3, 0.05, 0.4, 0.9] {
                let c = closure.transport(n, t, 0.91);
                let l = c.with_mean_free_path_limit(n, Some(limit));
                let f = rarefaction_factor(n, limit);
                assert!(rel(l.mu, c.mu * f) < 1e-15 && rel(l.lambda, c.lambda * f) < 1e-15);
                let rest = |b: [u64; 7]| [b[0], b[3], b[4], b[5], b[6]];
                assert_eq!(rest(bits(&l)), rest(bits(&c)), "{closure:?} n = {n}");
            }
            for (n, tol) in [(1e-6, 1e-4), (1e-9, 1e-7)] {
                let l = closure
                    .transport(n, t, 0.91)
                    .with_mean_free_path_limit(n, Some(limit));
                assert!(
                    rel(l.mu / n, per_particle) < tol,
                    "{closure:?} n = {n}: mu / n = {} vs {per_particle}",
                    l.mu / n
                );
                assert!(
                    l.lambda / n < 1e-6,
                    "{closure:?} n = {n}: lambda {}",
                    l.lambda
                );
            }
        }
        let empty = Closure::Jenkins
            .transport(0.0, t, 0.91)
            .with_mean_free_path_limit(0.0, Some(limit));
        assert_eq!((empty.mu, empty.lambda), (0.0, 0.0));
    }

    #[test]
    fn pressure_is_ideal_gas_when_dilute() {
        let p = pressure(1e-9, 2.0, 0.9);
        assert!(rel(p, 2e-9) < 1e-8);
    }
}
