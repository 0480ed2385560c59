//! Boundary energy fluxes (2.40)-(2.44) and the reconstruction of boundary-face values.
//!
//! With s = T + Vb^2, the energy flux into the bed through the vibrating base is
//! F sqrt(2/pi) n g0 [2 Vb^2 sqrt(s) - (1 - eb) s^(3/2)] and through the sidewall
//! -F sqrt(2/pi) n g0 (1 - ew) T^(3/2). F = `model.boundary_flux_factor` (1 by default:
//! kinetic theory for a flat wall; 2 is the paper's OCR text read literally, see docs/model.md#boundary-fluxes).

use crate::model::closure::{contact_value, packing};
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
pub fn base_flux_in<S: Real>(n: S, temperature: S, vb: f64, eb: f64, factor: f64) -> S {
    let s = temperature + vb * vb;
    let g0 = contact_value(packing(n));
    let sqrt_s = s.sqrt();
    n * g0 * (sqrt_s * (2.0 * vb * vb) - s * sqrt_s * (1.0 - eb)) * (factor * (2.0 / PI).sqrt())
}

/// Energy flux into the bed through the sidewall (2.43), per unit area: a loss.
#[inline]
pub fn wall_flux_in<S: Real>(n: S, temperature: S, ew: f64, factor: f64) -> S {
    let g0 = contact_value(packing(n));
    -(n * g0 * temperature * temperature.sqrt()) * (factor * (2.0 / PI).sqrt() * (1.0 - ew))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dilute_nearly_elastic_wall_loss_is_kinetic_theory() {
        // sqrt(2/pi)(1 - e) n T^(3/2) for a dilute gas on a flat wall
        let (n, t, ew): (f64, f64, f64) = (1e-9, 2.0, 0.9);
        let want = -(2.0 / PI).sqrt() * (1.0 - ew) * n * t.powf(1.5);
        assert!((wall_flux_in(n, t, ew, 1.0) / want - 1.0).abs() < 1e-8);
        assert_eq!(wall_flux_in(0.3, 2.0, 1.0, 1.0), 0.0);
    }

    #[test]
    fn base_flux_vanishes_at_the_elastic_balance_temperature() {
        // 2 Vb^2 = (1 - eb) s  <=>  s = 2 Vb^2 / (1 - eb)
        let (vb, eb) = (1.14, 0.91);
        let t = 2.0 * vb * vb / (1.0 - eb) - vb * vb;
        assert!(base_flux_in(0.1, t, vb, eb, 1.0).abs() < 1e-12);
        assert!(base_flux_in(0.1, 0.5 * t, vb, eb, 1.0) > 0.0);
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
