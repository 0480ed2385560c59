//! Richardson extrapolation, the one implementation: the grid-error estimate of a run
//! (`run.error_estimate`, [`Estimate`]) and the extrapolated answers of the convergence
//! study (`vibrobed convergence`) both use [`richardson`]; the output file's record of a
//! run holds an [`Estimate`].

/// The discretization's order of accuracy: the order the error estimate assumes.
pub const ORDER: f64 = 2.0;

/// The Richardson correction of a quantity computed by a scheme of order `order`, from its
/// value `fine` on a grid and `coarse` on the grid half as fine: `(fine - coarse) / (2^order
/// - 1)`, the estimated error of `fine` (with its sign), which `fine + correction` removes.
pub fn correction(fine: f64, coarse: f64, order: f64) -> f64 {
    (fine - coarse) / (2f64.powf(order) - 1.0)
}

/// The Richardson-extrapolated value `fine + (fine - coarse) / (2^order - 1)` (see
/// [`correction`]).
pub fn richardson(fine: f64, coarse: f64, order: f64) -> f64 {
    fine + correction(fine, coarse, order)
}

/// Richardson estimate of the grid error of the roll's scalars, from this grid and the one
/// half as fine: for a second-order scheme the error of the answer f_h is about
/// (f_h - f_2h) / 3, and f_h + (f_h - f_2h) / 3 is the extrapolated value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The coarse grid (nr, nz).
    pub coarse: (usize, usize),
    /// Extrapolated eye and Omega*.
    pub eye_r: f64,
    pub eye_z: f64,
    pub omega: f64,
    /// Estimated error (absolute) of this grid's eye and Omega*.
    pub eye_r_error: f64,
    pub eye_z_error: f64,
    pub omega_error: f64,
}

impl Estimate {
    /// From this grid's (eye_r, eye_z, omega) and the coarse grid's, at [`ORDER`].
    pub fn richardson(coarse: (usize, usize), fine: [f64; 3], half: [f64; 3]) -> Estimate {
        let d = [0, 1, 2].map(|k| correction(fine[k], half[k], ORDER));
        Estimate {
            coarse,
            eye_r: fine[0] + d[0],
            eye_z: fine[1] + d[1],
            omega: fine[2] + d[2],
            eye_r_error: d[0].abs(),
            eye_z_error: d[1].abs(),
            omega_error: d[2].abs(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_order_divides_by_three() {
        assert_eq!(2f64.powf(ORDER) - 1.0, 3.0);
        let (fine, coarse) = (1.0 + 0.01, 1.0 + 0.04);
        assert!((richardson(fine, coarse, ORDER) - 1.0).abs() < 1e-15);
        assert_eq!(correction(fine, coarse, ORDER), (fine - coarse) / 3.0);
        // first order: the error halves, the correction is the whole difference
        assert!((richardson(1.1, 1.2, 1.0) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn estimate_of_the_roll() {
        let e = Estimate::richardson((5, 18), [10.0, 3.0, 0.02], [9.4, 3.3, 0.017]);
        assert_eq!(e.coarse, (5, 18));
        assert!((e.eye_r - 10.2).abs() < 1e-12 && (e.eye_r_error - 0.2).abs() < 1e-12);
        assert!((e.eye_z - 2.9).abs() < 1e-12 && (e.eye_z_error - 0.1).abs() < 1e-12);
        assert!((e.omega - 0.021).abs() < 1e-12 && (e.omega_error - 0.001).abs() < 1e-12);
    }
}
