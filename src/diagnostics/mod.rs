//! Diagnostics of a state, defined once: cell-centred fields, the Stokes stream function of
//! the mass flux, the roll's eye and sense, the mean-flow energy and max |u| / sqrt(T).

pub mod estimate;
mod fields;
pub mod resolution;
mod roll;

pub use fields::*;
pub use roll::*;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::balances::Model;
    use ndarray::Array2;
    use roll::peak_of_interpolant;

    use crate::discretization::grid::{Dir, Grid};
    use crate::model::Physics;

    fn model(nr: usize, nz: usize) -> Model {
        Model::new(Grid::new(nr, nz, 5.0, 20.0), Physics::for_tests())
    }

    /// The same bed on a grid refined toward the base and the wall.
    fn stretched(nr: usize, nz: usize) -> Model {
        let grid = Grid::stretched(nr, nz, 5.0, 20.0, 0.5, 3.0);
        Model::new(grid, Physics::for_tests())
    }

    /// A roll of known eye and Omega*, on a uniform and a stretched grid: n = n0 and the
    /// mass flux of the stream function psi = A r^2 (R - r)^2 z^2 (L - z)^2 (n u_z =
    /// psi_r / r, n u_r = -psi_z / r at the faces), whose eye is (R/2, L/2) with
    /// Omega* = A R L^2 (R^2 + L^2) / (16 n0). The eye found in corner indices and mapped
    /// through a stretched grid's own mapping lands there as on the uniform grid (within
    /// 0.002 on 12 x 24, Omega* within 0.4%; mapped as if uniform, the stretched grid's eye
    /// would sit at r* = 2.04).
    #[test]
    fn eye_and_omega_of_a_known_roll() {
        let (radius, height, n0, a) = (5.0, 20.0, 0.2, 1e-8);
        let psi_r = |r: f64, z: f64| {
            a * 2.0 * r * (radius - r) * (radius - 2.0 * r) * (z * (height - z)).powi(2)
        };
        let psi_z = |r: f64, z: f64| {
            a * (r * (radius - r)).powi(2) * 2.0 * z * (height - z) * (height - 2.0 * z)
        };
        let omega = a * radius * height.powi(2) * (radius.powi(2) + height.powi(2)) / (16.0 * n0);
        for m in [model(12, 24), stretched(12, 24)] {
            let g = &m.grid;
            let mut y = vec![0.0; g.unknowns()];
            for (j, i) in g.cell_positions() {
                y[g.n_index(j, i)] = n0;
                y[g.t_index(j, i)] = 1.0;
            }
            for (j, f) in g.interior_faces(Dir::R) {
                let (r, z) = (g.r_face(f), g.z_centre(j));
                y[g.u_r_face_index(j, f)] = -psi_z(r, z) / (n0 * r);
            }
            for (gz, i) in g.interior_faces(Dir::Z) {
                let (r, z) = (g.r_centre(i), g.z_face(gz));
                y[g.u_z_face_index(gz, i)] = psi_r(r, z) / (n0 * r);
            }
            let roll = roll(&m, &y);
            let uniform = g.is_uniform();
            assert!(
                (roll.eye_r - 2.5).abs() < 0.01 && (roll.eye_z - 10.0).abs() < 0.01,
                "uniform {uniform}: eye ({}, {})",
                roll.eye_r,
                roll.eye_z
            );
            assert!(
                (roll.omega / omega - 1.0).abs() < 0.01,
                "uniform {uniform}: Omega* {} against {omega}",
                roll.omega
            );
        }
    }

    #[test]
    fn roll_drift_over_the_last_half() {
        // Omega = 1 - exp(-t): over t in [5, 10] it deviates from its last value by at most
        // exp(-5) - exp(-10), relative to 1 - exp(-10)
        let time: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
        let omega: Vec<f64> = time.iter().map(|t| 1.0 - (-t).exp()).collect();
        let (from, drift) = roll_drift(&time, &omega).unwrap();
        assert!((from - 5.0).abs() < 1e-12, "{from}");
        let exact = ((-5f64).exp() - (-10f64).exp()) / (1.0 - (-10f64).exp());
        assert!((drift - exact).abs() < 1e-12, "{drift} vs {exact}");
        // no roll, or a single row: none
        assert!(roll_drift(&time, &vec![0.0; time.len()]).is_none());
        assert!(roll_drift(&[1.0], &[0.5]).is_none());
    }

    /// The speed of a face between two empty cells is not a flow speed; one full cell
    /// beside the face makes it one.
    #[test]
    fn max_speed_ratio_skips_faces_between_empty_cells() {
        let m = model(3, 4);
        let g = &m.grid;
        let mut y = vec![0.0; g.unknowns()];
        for c in 0..g.cells() {
            y[c] = 0.1;
            y[g.cells() + c] = 1.0;
        }
        // empty the top two rows, and blow on the face between them
        for i in 0..g.nr {
            y[g.n_index(2, i)] = 1e-9;
            y[g.n_index(3, i)] = 1e-9;
        }
        y[g.u_z_face_index(3, 1)] = 5.0;
        y[g.u_z_face_index(1, 1)] = 0.02;
        assert!((max_speed_ratio(&m, &y) - 0.02).abs() < 1e-12);
        // the face below the emptied rows touches a full cell: counted
        y[g.u_z_face_index(2, 1)] = 0.3;
        assert!((max_speed_ratio(&m, &y) - 0.3).abs() < 1e-12);
    }

    /// An isothermal barometric column n = n0 exp(-z / T): ln n is linear in z, so the
    /// differences are exact and Kn = lambda / T with lambda = 1 / (sqrt(2) pi n g0).
    #[test]
    fn knudsen_of_a_barometric_column() {
        for m in [model(3, 16), stretched(3, 16)] {
            knudsen_of_a_barometric_column_on(&m);
        }
    }

    fn knudsen_of_a_barometric_column_on(m: &Model) {
        let g = &m.grid;
        let (n0, t) = (0.4, 2.5);
        let mut y = vec![0.0; g.unknowns()];
        for j in 0..g.nz {
            for i in 0..g.nr {
                y[g.n_index(j, i)] = n0 * (-g.z_centre(j) / t).exp();
                y[g.t_index(j, i)] = t;
            }
        }
        let kn = knudsen(m, &y);
        for j in 0..g.nz {
            let n = y[g.n_index(j, 0)];
            let eta = std::f64::consts::PI * n / 6.0;
            let g0 = (2.0 - eta) / (2.0 * (1.0 - eta).powi(3));
            let expected = 1.0 / (2f64.sqrt() * std::f64::consts::PI * n * g0 * t);
            for i in 0..g.nr {
                let rel = (kn[[j, i]] - expected).abs() / expected;
                assert!(rel < 1e-9, "cell ({j}, {i}): {} vs {expected}", kn[[j, i]]);
            }
        }
    }

    /// eta_wall - eta_axis from a density that is linear in r and z: the difference of the
    /// outermost and innermost cell centres, interpolated in z.
    #[test]
    fn contrast_of_a_linear_density() {
        for m in [model(5, 10), stretched(5, 10)] {
            contrast_of_a_linear_density_on(&m);
        }
    }

    fn contrast_of_a_linear_density_on(m: &Model) {
        let g = &m.grid;
        let mut y = vec![1.0; g.unknowns()];
        let n = |r: f64, z: f64| 0.3 + 0.02 * r - 0.01 * z;
        for j in 0..g.nz {
            for i in 0..g.nr {
                y[g.n_index(j, i)] = n(g.r_centre(i), g.z_centre(j));
            }
        }
        let (r_in, r_out) = (g.r_centre(0), g.r_centre(g.nr - 1));
        for z in [1.0, 3.0, 5.0, 7.3] {
            let expected = std::f64::consts::PI / 6.0 * (n(r_out, z) - n(r_in, z));
            let got = eta_contrast(m, &y, z);
            assert!(
                (got - expected).abs() < 1e-13,
                "z = {z}: {got} vs {expected}"
            );
        }
        // below the first centre: clamped to it
        let first = std::f64::consts::PI / 6.0 * (n(r_out, g.z_centre(0)) - n(r_in, g.z_centre(0)));
        assert!((eta_contrast(m, &y, 0.1 * g.z_centre(0)) - first).abs() < 1e-13);
    }

    /// A bed settling uniformly (the same n u_z across each row) has no circulation: psi is
    /// zero everywhere, and in general it vanishes at the wall.
    #[test]
    fn uniform_settling_is_no_roll() {
        for m in [model(6, 8), stretched(6, 8)] {
            uniform_settling_is_no_roll_on(&m);
        }
    }

    fn uniform_settling_is_no_roll_on(m: &Model) {
        let g = &m.grid;
        let mut y = vec![0.0; g.unknowns()];
        for j in 0..g.nz {
            for i in 0..g.nr {
                y[g.n_index(j, i)] = 0.2;
                y[g.t_index(j, i)] = 1.0;
            }
        }
        for gz in 1..g.nz {
            for i in 0..g.nr {
                y[g.u_z_face_index(gz, i)] = -0.01 * gz as f64;
            }
        }
        let psi = stream_function(m, &y);
        assert!(psi.iter().all(|p| p.abs() < 1e-15), "{psi:?}");
        // a non-uniform profile: a circulation, still zero at the wall
        for gz in 1..g.nz {
            for i in 0..g.nr {
                y[g.u_z_face_index(gz, i)] = 0.01 * (3.0 - i as f64);
            }
        }
        let psi = stream_function(m, &y);
        assert!(psi.iter().any(|p| p.abs() > 1e-3));
        for gz in 0..=g.nz {
            assert!(psi[[gz, g.nr]].abs() < 1e-15);
        }
    }

    /// The interpolant is exact for cubics, and its peak is found to ~1e-6 of a cell.
    #[test]
    fn bicubic_interpolation_and_peak() {
        let cubic = |x: f64, y: f64| 1.0 + 0.3 * x - 0.2 * y * y + 0.01 * x.powi(3) * y;
        let a = Array2::from_shape_fn((9, 7), |(j, i)| cubic(i as f64, j as f64));
        for (x, y) in [(0.3, 0.2), (2.7, 4.4), (5.9, 7.95), (6.0, 8.0)] {
            let v = interpolate_corners(&a, x, y);
            assert!((v - cubic(x, y)).abs() < 1e-12, "({x}, {y}): {v}");
        }
        // a peak at (3.37, 4.61): -(x - 3.37)^2 - 2 (y - 4.61)^2 + 0.1 (x - 3.37)(y - 4.61)
        let bump = |x: f64, y: f64| {
            let (p, q) = (x - 3.37, y - 4.61);
            5.0 - p * p - 2.0 * q * q + 0.1 * p * q
        };
        let b = Array2::from_shape_fn((9, 7), |(j, i)| bump(i as f64, j as f64));
        let (x, y) = peak_of_interpolant(&b, 5, 3, 1.0);
        assert!(
            (x - 3.37).abs() < 1e-5 && (y - 4.61).abs() < 1e-5,
            "({x}, {y})"
        );
        let (x, y) = peak_of_interpolant(&b.mapv(|v| -v), 5, 3, -1.0);
        assert!(
            (x - 3.37).abs() < 1e-5 && (y - 4.61).abs() < 1e-5,
            "({x}, {y})"
        );
    }

    #[test]
    fn formation_time_of_an_exponential_rise() {
        // Omega = W (1 - exp(-t / tau)) reaches 0.9 W at t = tau ln 10
        let (w, tau) = (-0.02, 250.0);
        let time: Vec<f64> = (0..=4000).map(|k| k as f64).collect();
        let omega: Vec<f64> = time.iter().map(|t| w * (1.0 - (-t / tau).exp())).collect();
        let t90 = formation_time(&time, &omega, w).unwrap();
        assert!((t90 - tau * 10f64.ln()).abs() < 0.05, "{t90}");
    }

    #[test]
    fn formation_time_needs_a_roll_and_a_crossing() {
        let time = [0.0, 1.0, 2.0];
        assert_eq!(formation_time(&time, &[0.0, 0.0, 0.0], 0.0), None);
        assert_eq!(formation_time(&time, &[0.0, 0.1, 0.5], 1.0), None);
        // a roll of the wrong sign does not count; the crossing is interpolated
        let t = formation_time(&time, &[-1.0, 0.2, 1.0], 1.0).unwrap();
        assert!((t - 1.875).abs() < 1e-12, "{t}");
        // NaN rows are skipped
        let t = formation_time(&time, &[0.0, f64::NAN, 1.0], 1.0).unwrap();
        assert!((t - 1.8).abs() < 1e-12, "{t}");
    }

    /// A series that starts at half the steady Omega* or more (after NaN rows) had its roll
    /// before it started; one that starts below it, or of the other sign, did not.
    #[test]
    fn formed_before_reads_the_first_finite_row() {
        assert!(formed_before(&[f64::NAN, 0.6, 1.0], 1.0));
        assert!(formed_before(&[0.5, 1.0], 1.0));
        assert!(!formed_before(&[0.49, 1.0], 1.0));
        assert!(!formed_before(&[-0.8, 1.0], 1.0));
        assert!(!formed_before(&[], 1.0));
    }
}
