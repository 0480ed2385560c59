//! The grid-convergence study: errors against the Richardson-extrapolated answer fall
//! with refinement at about the discretization's order.

use std::path::Path;
use vibrobed::case::Case;
use vibrobed::convergence::study;

#[test]
fn errors_fall_with_refinement() {
    let case = Case::load(Path::new("cases/paper-vb1.14.toml"), &[]).unwrap();
    let s = study(&case, &[(4, 8), (8, 16), (16, 32)], &[1e-4], 2).unwrap();
    eprintln!("{}", s.markdown("paper-vb1.14"));
    assert_eq!(s.points.len(), 4);
    assert!(s.points.iter().all(|p| p.converged));
    // eta and T: second-order-like decrease from 4x8 to 8x16
    for q in [4, 5] {
        let (coarse, fine) = (s.errors[0][q], s.errors[1][q]);
        assert!(fine < 0.5 * coarse, "field {q}: {coarse:e} -> {fine:e}");
    }
    // the eye and Omega* get closer to the extrapolation
    for q in [0, 1, 2] {
        assert!(
            s.errors[1][q] < s.errors[0][q],
            "scalar {q}: {:?}",
            s.errors
        );
    }
    // the steady state does not depend on the integrator's tolerance
    let (a, b) = (&s.points[1], &s.points[3]);
    assert_eq!((a.nr, b.nr), (8, 8));
    assert!(
        (a.omega - b.omega).abs() < 1e-4 * a.omega.abs(),
        "{} vs {}",
        a.omega,
        b.omega
    );
    assert!(!s.csv().is_empty() && s.csv().lines().count() == 5);
}

#[test]
fn grids_must_double() {
    let case = Case::load(Path::new("cases/paper-vb1.14.toml"), &[]).unwrap();
    let e = study(&case, &[(4, 8), (6, 12)], &[], 1)
        .err()
        .expect("refused");
    assert!(e.to_string().contains("twice"), "{e}");
}
