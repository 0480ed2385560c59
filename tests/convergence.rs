//! The grid-convergence study: errors against the Richardson-extrapolated answer fall
//! with refinement at about the discretization's order.

use std::path::Path;
use vibrobed::model::case::Case;
use vibrobed::studies::convergence::study;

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

/// The command writes its tables where it runs, with each run's peak heap: a few MiB at
/// least, and more on the finer grid.
#[test]
fn command_reports_peak_heap_per_grid() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("output")).unwrap();
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper-vb1.14.toml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .current_dir(dir.path())
        .arg("convergence")
        .arg(&case)
        .args(["--grids", "4x8,8x16,16x32", "--jobs", "2"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv =
        std::fs::read_to_string(dir.path().join("output/paper-vb1.14-convergence.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == "peak_heap_mib").unwrap();
    let peaks: Vec<f64> = lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect();
    assert_eq!(peaks.len(), 3);
    assert!(peaks.iter().all(|&p| p > 0.1), "{peaks:?}");
    assert!(peaks[2] > peaks[0], "{peaks:?}");
    assert!(
        dir.path()
            .join("output/paper-vb1.14-convergence.md")
            .is_file()
    );
}
