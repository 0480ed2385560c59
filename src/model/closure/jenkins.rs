//! Jenkins closure, paper (2.10)-(2.16). Here G = eta g0 and P is the pressure (2.39).

use super::{Transport, compressibility, contact_value, packing, pressure};
use crate::scalar::Real;
use std::f64::consts::PI;

/// Transport coefficients of Jenkins' closure; mu_e = 0 and no div-u cooling.
pub fn transport<S: Real>(n: S, temperature: S, e: f64) -> Transport<S> {
    let eta = packing(n);
    let g = eta * contact_value(eta);
    let p = pressure(n, temperature, e);
    let sqrt_t = temperature.sqrt();
    let sqrt_pi = PI.sqrt();
    let one_4g = g * 4.0 + 1.0;
    // n / G = 6 / (pi g0) stays finite as n -> 0; the 1/G terms are written with it, so
    // that an empty cell (n = 0) gives the dilute limits instead of 0 / 0
    let n_over_g = contact_value(eta).recip() * (6.0 / PI);
    // (2.10): M = 1 + (9 pi / 32) (1 + 5 / (12 G))^2, and M G P = G P + (9 pi / 32)
    // (G + 5/12)^2 P / G with P / G = T Z n / G
    let p_over_g = n_over_g * temperature * compressibility(eta, e);
    let mgp = g * p + (g + 5.0 / 12.0).powi(2) * p_over_g * (9.0 * PI / 32.0);
    let kappa = mgp * 4.0 / (one_4g * sqrt_t * sqrt_pi);
    // (2.11)
    let gamma = g * p * sqrt_t * (24.0 * (1.0 - e)) / (one_4g * sqrt_pi);
    // (2.12)
    let lambda = n * g * sqrt_t * (8.0 / (3.0 * sqrt_pi));
    // (2.14): (sqrt(pi)/6) n sqrt(T) [5 / (16 G) + 1 + (4/5)(1 + 12/pi) G]
    let mu = sqrt_t
        * (n_over_g * (5.0 / 16.0) + n * g * (0.8 * (1.0 + 12.0 / PI)) + n)
        * (sqrt_pi / 6.0);
    Transport {
        pressure: p,
        mu,
        lambda,
        kappa,
        mu_e: S::zero(),
        gamma,
        gamma_div: S::zero(),
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::rel;
    use super::*;

    /// The dilute limits of mu and kappa, approached as n -> 0 and taken at n = 0 exactly
    /// (an empty cell: the 1/G terms are written with n / G, so no 0 / 0).
    #[test]
    fn dilute_limits() {
        let t = 2.3;
        for (n, tol) in [(1e-8, 1e-6), (0.0, 1e-12)] {
            let c = transport(n, t, 0.91);
            let mu = 5.0 / 16.0 * (t / PI).sqrt();
            assert!(rel(c.mu, mu) < tol, "n = {n}: mu {}", c.mu);
            let kappa = 75.0 / 64.0 * (t / PI).sqrt();
            assert!(rel(c.kappa, kappa) < tol, "n = {n}: kappa {}", c.kappa);
            assert!(c.lambda < 1e-7 && c.gamma < 1e-7 && c.pressure < 1e-7);
        }
    }

    #[test]
    fn elastic_limit_has_no_cooling() {
        let c = transport(0.5, 1.7, 1.0);
        assert_eq!(c.gamma, 0.0);
        assert!(transport(0.5, 1.7, 0.9).gamma > 0.0);
    }

    /// Values from `tests/data/closure_point.py`, an independent transcription of the equations in docs/model.md#jenkins-closure.
    #[test]
    fn one_point_by_hand() {
        let c = transport(0.6, 1.9, 0.91);
        let expect = super::super::tests_point::JENKINS;
        for (name, got, want) in [
            ("P", c.pressure, expect[0]),
            ("mu", c.mu, expect[1]),
            ("lambda", c.lambda, expect[2]),
            ("kappa", c.kappa, expect[3]),
            ("gamma", c.gamma, expect[4]),
        ] {
            assert!(rel(got, want) < 1e-12, "{name}: {got} vs {want}");
        }
    }
}
