//! Garzo & Dufty (1999) closure, paper (2.18)-(2.38), written with the packing fraction
//! phi = eta and chi = g0 (the paper's G in that section is n g0, its "eta" in (2.23) and
//! (2.29) is n; see docs/model.md#garzo-dufty-closure).
//!
//! The first-order cooling zeta_U (2.35)-(2.38) multiplies div u and so vanishes at rest.
//! Implemented form (docs/model.md#first-order-cooling):
//!
//! ```text
//! zeta_U = -(1 - e)(p - 1) + (5/32)(1 - e^2)(1 + 3c/64) chi c_D,
//! c_D    = [2/45 alpha (6 phi chi) + (p - 1)(2/3 - e) c]
//!        / [zeta0/2 + nu_r + (5c/64)(1 + 3c/64) chi (1 - e^2)],
//! nu_r   = (1+e)/48 chi [128 - 96e + 15e^2 - 15e^3 + (c/64)(15e^3 - 15e^2 + 498e - 434)],
//! alpha  = (3/8)(1+e)[(1-e)(5e^2 + 4e - 1) + (c/12)(159e + 3e^2 - 19e - 15e^3)],
//! ```
//!
//! all in the reduced units of nu0 (the paper's 1/nu0 prefactors are absorbed by writing
//! the cooling as gamma = (3/2) n T (nu0 zeta0 + zeta_U div u)), and pi G = pi n chi = 6 phi chi.
//! The OCR of (2.36) reads (p + 1) in c_D; the code has (p - 1) = 2 (1 + e) phi chi, as
//! the GD_99 energy dissipation of the MFIX project (`CALC_GD_99_ENERGY_DISSIPATION_SS`)
//! has it: the first-order cooling is a collisional-transfer effect, every term of zeta_U
//! is then proportional to phi chi, and zeta_U vanishes as n -> 0, as it must (the dilute,
//! Boltzmann-limit cooling has no div u term). With (p + 1), c_D kept a dilute part
//! 2 (2/3 - e) c / (...) and zeta_U tended to +2.1e-4 at e = 0.91 in the empty gas.
//! alpha (2.38) has "159e + 3e^2 - 19e - 15e^3" as the paper's text and MFIX's GD_99 both
//! have it (the term is -19e, not a constant -19; at e = 1 either is multiplied by c = 0).

use super::{Transport, contact_value, dln_contact_value, packing};
use crate::scalar::Real;
use std::f64::consts::PI;

/// Restitution-only constants of the closure.
struct Constants {
    c: f64,
}

impl Constants {
    fn new(e: f64) -> Self {
        // (2.24): the fourth cumulant of the homogeneous cooling state
        let c =
            32.0 * (1.0 - e) * (1.0 - 2.0 * e * e) / (81.0 - 17.0 * e + 30.0 * e * e * (1.0 - e));
        Self { c }
    }
}

/// Transport coefficients of the Garzo-Dufty closure.
pub fn transport<S: Real>(n: S, temperature: S, e: f64) -> Transport<S> {
    let Constants { c } = Constants::new(e);
    let phi = packing(n);
    let chi = contact_value(phi);
    let dlnchi = dln_contact_value(phi);
    let sqrt_t = temperature.sqrt();
    let eta0 = sqrt_t * (5.0 / (16.0 * PI.sqrt()));
    let kappa0 = eta0 * (15.0 / 4.0);
    let nu0 = n * temperature / eta0;
    let zeta0 = chi * ((5.0 / 12.0) * (1.0 - e * e) * (1.0 + 3.0 * c / 32.0));
    let phichi = phi * chi;
    // p = 1 + 2 (1 + e) phi chi (p - 1 kept apart: it carries the first-order cooling, and
    // as 1 + tiny - 1 it would lose its digits in the dilute gas), and phi d ln p / d phi
    let p_m1 = phichi * (2.0 * (1.0 + e));
    let p = p_m1 + 1.0;
    let phi_dlnp = phichi * (dlnchi * phi + 1.0) * (2.0 * (1.0 + e)) / p;
    let nu_eta = chi * ((1.0 - 0.25 * (1.0 - e) * (1.0 - e)) * (1.0 - c / 64.0));
    let nu_k =
        chi * ((1.0 + e) / 3.0 * (1.0 + 33.0 * (1.0 - e) / 16.0 + (19.0 - 3.0 * e) * c / 1024.0));
    // viscosities
    let lambda_s = phi * phichi * (128.0 / (5.0 * PI) * (1.0 + e) * (1.0 - c / 32.0));
    let mu_k =
        (S::cst(1.0) - phichi * (0.4 * (1.0 + e) * (1.0 - 3.0 * e))) / (nu_eta - zeta0 * 0.5);
    let mu_s = mu_k * (phichi * (0.8 * (1.0 + e)) + 1.0) + lambda_s * 0.6;
    // conductivity
    let bracket_k = phichi
        * ((1.0 + e) * (1.0 + e) * 0.6)
        * (S::cst(2.0 * e - 1.0) + S::cst(c * ((1.0 + e) / 2.0 - 5.0 / (3.0 * (1.0 + e)))))
        + (p + 1.0) * (c / 2.0)
        + 1.0;
    let kappa_k = bracket_k * (2.0 / 3.0) / (nu_k - zeta0 * 2.0);
    let kappa_s = kappa_k * (phichi * (1.2 * (1.0 + e)) + 1.0)
        + phi * phichi * (256.0 / (25.0 * PI) * (1.0 + e) * (1.0 + 7.0 * c / 32.0));
    // density-gradient heat flux
    let mue_k = ((dlnchi * phi + 1.0) * zeta0 * kappa_k + p * (phi_dlnp + 1.0) * (c / 3.0)
        - phichi
            * (dlnchi * phi * 0.5 + 1.0)
            * (0.8 * (1.0 + e) * (e * (1.0 - e) + (4.0 / 3.0 + e * (1.0 - e)) * c / 4.0)))
        * 2.0
        / (nu_k * 2.0 - zeta0 * 3.0);
    let mue_s = mue_k * (phichi * (1.2 * (1.0 + e)) + 1.0);
    // first-order cooling zeta_U (see the module documentation)
    let nu_r = chi
        * ((1.0 + e) / 48.0
            * (128.0 - 96.0 * e + 15.0 * e * e - 15.0 * e.powi(3)
                + c / 64.0 * (15.0 * e.powi(3) - 15.0 * e * e + 498.0 * e - 434.0)));
    let alpha = 3.0 / 8.0
        * (1.0 + e)
        * ((1.0 - e) * (5.0 * e * e + 4.0 * e - 1.0)
            + c / 12.0 * (159.0 * e + 3.0 * e * e - 19.0 * e - 15.0 * e.powi(3)));
    let c_d = (phichi * (2.0 / 45.0 * alpha * 6.0) + p_m1 * ((2.0 / 3.0 - e) * c))
        / (zeta0 * 0.5 + nu_r + chi * (5.0 * c / 64.0 * (1.0 + 3.0 * c / 64.0) * (1.0 - e * e)));
    let zeta_u =
        p_m1 * (-(1.0 - e)) + chi * c_d * (5.0 / 32.0 * (1.0 - e * e) * (1.0 + 3.0 * c / 64.0));
    let nt = n * temperature;
    Transport {
        pressure: nt * p,
        mu: eta0 * mu_s,
        lambda: eta0 * lambda_s,
        kappa: kappa0 * kappa_s,
        mu_e: temperature * kappa0 * mue_s / n,
        gamma: nt * nu0 * zeta0 * 1.5,
        gamma_div: nt * zeta_u * 1.5,
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::rel;
    use super::*;

    #[test]
    fn dilute_elastic_limit_is_chapman_enskog() {
        let t = 0.8;
        let c = transport(1e-9, t, 1.0);
        assert!(rel(c.mu, 5.0 / 16.0 * (t / PI).sqrt()) < 1e-7);
        assert!(rel(c.kappa, 75.0 / 64.0 * (t / PI).sqrt()) < 1e-7);
        assert!(c.mu_e.abs() < 1e-12);
    }

    #[test]
    fn elastic_limit_has_no_cooling_nor_mu_e() {
        let c = transport(0.7, 1.3, 1.0);
        assert!(c.gamma.abs() < 1e-15);
        assert!(c.mu_e.abs() < 1e-15, "mu_e {}", c.mu_e);
        assert!(c.gamma_div.abs() < 1e-15, "zeta_U {}", c.gamma_div);
        let c = transport(0.7, 1.3, 0.9);
        assert!(c.gamma > 0.0 && c.mu_e > 0.0);
    }

    /// The density-gradient heat flux -mu_e grad n (mu_e > 0 for e < 1) carries heat down
    /// the density gradient, out of a dense layer into the dilute gas above it. At fixed
    /// pressure grad n = -(n / T) grad T / (1 + phi dln p/dphi), so conduction and mu_e
    /// together act as kappa_eff = kappa - mu_e n / (T (1 + phi dln p/dphi)). It stays
    /// positive (0.90 kappa or more at e = 0.91, 0.64 kappa at e = 0.7, over 0 < eta < 0.64):
    /// mu_e weakens conduction but never makes it anti-diffusive, so it cannot by itself
    /// drive a runaway at a dense surface (the Garzo-Dufty N = 2100 hard case collapses
    /// earlier, not later, with mu_e halved).
    #[test]
    fn mu_e_weakens_but_never_reverses_isobaric_conduction() {
        let t = 1.3;
        for (e, floor) in [(0.5, 0.38), (0.7, 0.64), (0.91, 0.90), (0.99, 0.98)] {
            for k in 0..64 {
                let eta = 1e-4 + 0.01 * k as f64;
                let n = eta * 6.0 / PI;
                let c = transport(n, t, e);
                let p = |n: f64| super::super::pressure(n, t, e) / (n * t);
                let h = 1e-6 * n;
                let n_dlnp = n * (p(n + h).ln() - p(n - h).ln()) / (2.0 * h);
                let kappa_eff = c.kappa - c.mu_e * n / (t * (1.0 + n_dlnp));
                assert!(c.mu_e > 0.0, "e {e} eta {eta}: mu_e {}", c.mu_e);
                assert!(
                    kappa_eff > floor * c.kappa,
                    "e {e} eta {eta}: kappa_eff / kappa = {}",
                    kappa_eff / c.kappa
                );
            }
        }
    }

    /// The first-order cooling is collisional: both terms of zeta_U carry p - 1 or phi chi,
    /// so zeta_U vanishes as n -> 0, linearly (zeta_U / eta tends to a finite slope), for
    /// every e. With the OCR's (p + 1) in c_D it tended to a constant instead (+2.1e-4 at
    /// e = 0.91, 8.6e-3 at e = 0.3), a cooling by expansion of the empty gas.
    #[test]
    fn first_order_cooling_vanishes_in_the_dilute_limit() {
        let t = 1.3;
        // zeta_U itself: the closure returns gamma_div = (3/2) n T zeta_U
        let zeta_u = |eta: f64, e: f64| {
            let n = eta * 6.0 / PI;
            transport(n, t, e).gamma_div / (1.5 * n * t)
        };
        for e in [0.3, 0.5, 0.7, 0.8, 0.91, 0.97, 0.99] {
            let dense = zeta_u(0.1, e);
            assert!(dense < 0.0, "e {e}: zeta_U(eta = 0.1) = {dense}");
            let dilute = zeta_u(1e-10, e);
            assert!(
                dilute.abs() < 1e-8 * dense.abs(),
                "e {e}: zeta_U(eta = 1e-10) = {dilute:e} against {dense:e} at eta = 0.1"
            );
            let (s10, s8) = (dilute / 1e-10, zeta_u(1e-8, e) / 1e-8);
            assert!(
                rel(s10, s8) < 1e-6,
                "e {e}: zeta_U / eta {s10} at 1e-10, {s8} at 1e-8"
            );
        }
    }

    #[test]
    fn pressure_matches_equation_of_state() {
        let c = transport(0.8, 1.1, 0.91);
        assert!(rel(c.pressure, super::super::pressure(0.8, 1.1, 0.91)) < 1e-14);
    }

    /// Values from `tests/data/closure_point.py`, an independent transcription of the equations in docs/model.md#garzo-dufty-closure and #first-order-cooling.
    #[test]
    fn one_point_by_hand() {
        let c = transport(0.6, 1.9, 0.91);
        let expect = super::super::tests_point::GARZO_DUFTY;
        for (name, got, want) in [
            ("P", c.pressure, expect[0]),
            ("mu", c.mu, expect[1]),
            ("lambda", c.lambda, expect[2]),
            ("kappa", c.kappa, expect[3]),
            ("gamma", c.gamma, expect[4]),
            ("mu_e", c.mu_e, expect[5]),
            ("gamma_div", c.gamma_div, expect[6]),
        ] {
            assert!(rel(got, want) < 1e-9, "{name}: {got} vs {want}");
        }
    }
}
