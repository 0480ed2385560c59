//! Boundary energy fluxes (2.40)-(2.44) and the reconstruction of boundary-face values.
//!
//! With s = T + Vb^2, the energy flux into the bed through the vibrating base is
//! F sqrt(2/pi) n_c [2 Vb^2 sqrt(s) - (1 - eb) s^(3/2)] and through the sidewall
//! -F sqrt(2/pi) n_c (1 - ew) T^(3/2), n_c the density at contact: the paper's n g0, or
//! that of the contact theorem ([`WallContact`]). F = `model.boundary_flux_factor` (1 by default:
//! kinetic theory for a flat wall; 2 is the paper's OCR text read literally, see docs/model.md#boundary-fluxes).

use crate::model::WallContact;
use crate::scalar::Real;
use std::f64::consts::PI;

/// Value of a positive cell field on the boundary face next to cell `a0`, from the two
/// cells nearest the boundary (`a1` one further in): second-order extrapolation of
/// ln a, a0 (a0 / a1)^s, which stays positive. `s` is the face's distance from the first
/// centre over the distance between the two centres, w0 / (w0 + w1) for cells of widths
/// w0, w1: 1/2 (a square root) on a uniform grid. With one cell only, the cell value.
#[inline]
pub fn extrapolate_to_face<S: Real>(a0: S, a1: Option<S>, s: f64) -> S {
    match a1 {
        Some(a1) if s == 0.5 => a0 * (a0 / a1).sqrt(),
        Some(a1) => a0 * ((a0 / a1).ln() * s).exp(),
        None => a0,
    }
}

/// Energy flux into the bed through the vibrating base (2.40), per unit area.
#[inline]
pub fn base_flux_in<S: Real>(
    n: S,
    temperature: S,
    vb: f64,
    eb: f64,
    factor: f64,
    contact: WallContact,
) -> S {
    let s = temperature + vb * vb;
    let sqrt_s = s.sqrt();
    contact.density(n)
        * (sqrt_s * (2.0 * vb * vb) - s * sqrt_s * (1.0 - eb))
        * (factor * (2.0 / PI).sqrt())
}

/// Energy flux into the bed through the sidewall (2.43), per unit area: a loss.
#[inline]
pub fn wall_flux_in<S: Real>(
    n: S,
    temperature: S,
    ew: f64,
    factor: f64,
    contact: WallContact,
) -> S {
    -(contact.density(n) * temperature * temperature.sqrt())
        * (factor * (2.0 / PI).sqrt() * (1.0 - ew))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dilute_nearly_elastic_wall_loss_is_kinetic_theory() {
        // sqrt(2/pi)(1 - e) n T^(3/2) for a dilute gas on a flat wall
        let (n, t, ew): (f64, f64, f64) = (1e-9, 2.0, 0.9);
        let want = -(2.0 / PI).sqrt() * (1.0 - ew) * n * t.powf(1.5);
        assert!((wall_flux_in(n, t, ew, 1.0, WallContact::Enskog) / want - 1.0).abs() < 1e-8);
        assert_eq!(wall_flux_in(0.3, 2.0, 1.0, 1.0, WallContact::Enskog), 0.0);
    }

    #[test]
    fn base_flux_vanishes_at_the_elastic_balance_temperature() {
        // 2 Vb^2 = (1 - eb) s  <=>  s = 2 Vb^2 / (1 - eb)
        let (vb, eb) = (1.14, 0.91);
        let t = 2.0 * vb * vb / (1.0 - eb) - vb * vb;
        assert!(base_flux_in(0.1, t, vb, eb, 1.0, WallContact::Enskog).abs() < 1e-12);
        assert!(base_flux_in(0.1, 0.5 * t, vb, eb, 1.0, WallContact::Enskog) > 0.0);
    }

    /// The contact theorem: the density at a hard wall times T is the elastic gas's
    /// pressure, n T (1 + 4 eta g0) with Carnahan-Starling's g0 (Jenkins' P at e = 1); it
    /// is Enskog's n g0 in the dilute limit and above it in a dense gas, where the
    /// fluxes scale with it.
    #[test]
    fn contact_theorem_density_is_the_elastic_pressure_over_t() {
        use crate::model::closure::pressure;
        let t = 2.5;
        for n in [1e-6, 0.05, 0.3, 0.9] {
            let want = pressure(n, t, 1.0) / t;
            let got = WallContact::ContactTheorem.density(n);
            assert!((got / want - 1.0).abs() < 1e-13, "n {n}: {got} {want}");
            let ratio = |f: f64| f / wall_flux_in(n, t, 0.7, 1.0, WallContact::Enskog);
            let wall = wall_flux_in(n, t, 0.7, 1.0, WallContact::ContactTheorem);
            let base = base_flux_in(n, t, 1.14, 0.9, 1.0, WallContact::ContactTheorem)
                / base_flux_in(n, t, 1.14, 0.9, 1.0, WallContact::Enskog);
            assert!((ratio(wall) - base).abs() < 1e-13);
            assert!((ratio(wall) - got / WallContact::Enskog.density(n)).abs() < 1e-13);
        }
        let dilute = WallContact::ContactTheorem.density(1e-9) / WallContact::Enskog.density(1e-9);
        assert!((dilute - 1.0).abs() < 1e-8);
        assert!(WallContact::ContactTheorem.density(0.3) > 1.1 * WallContact::Enskog.density(0.3));
    }

    #[test]
    fn extrapolation_is_exact_for_exponentials() {
        // a(x) = exp(-x): cells at x = 0.5, 1.5, face at 0
        let a = extrapolate_to_face((-0.5f64).exp(), Some((-1.5f64).exp()), 0.5);
        assert!((a - 1.0).abs() < 1e-14);
        // unequal cells of widths 1 and 3: centres at 0.5 and 2.5, s = 1 / 4
        let a = extrapolate_to_face((-0.5f64).exp(), Some((-2.5f64).exp()), 0.25);
        assert!((a - 1.0).abs() < 1e-14, "{a}");
    }
}
