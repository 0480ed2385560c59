//! The grid-convergence study: the answers of the grids it judges approach an independent
//! reference, extrapolated from two finer grids that the judged study does not use, at
//! about the discretization's order; and the study's own Richardson extrapolation from the
//! judged grids lands nearer that reference than its finest grid does.

use std::path::Path;
use vibrobed::model::case::Case;
use vibrobed::studies::convergence::{GridRun, study};

/// Cell averages, on an nr x nz grid, of a field on a grid `factor` times finer in each
/// direction (annular cells: each fine cell weighted by its radius).
fn restrict(fine: &[f64], factor: usize, nr: usize, nz: usize) -> Vec<f64> {
    let nr_fine = nr * factor;
    let mut out = vec![0.0; nr * nz];
    for j in 0..nz {
        for i in 0..nr {
            let (mut s, mut w) = (0.0, 0.0);
            for a in 0..factor {
                for b in 0..factor {
                    let (jf, i_f) = (j * factor + a, i * factor + b);
                    let r = i_f as f64 + 0.5;
                    s += r * fine[jf * nr_fine + i_f];
                    w += r;
                }
            }
            out[j * nr + i] = s / w;
        }
    }
    out
}

/// Relative L2 difference of `a` from `b` on an nr x nz grid (weighted by radius).
fn l2(a: &[f64], b: &[f64], nr: usize) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let r = (k % nr) as f64 + 0.5;
        num += r * (x - y).powi(2);
        den += r * y.powi(2);
    }
    (num / den).sqrt()
}

/// eta and T of a point, restricted to the nr x nz grid (a multiple of it).
fn fields_on(p: &GridRun, nr: usize, nz: usize) -> [Vec<f64>; 2] {
    let factor = p.nr / nr;
    assert_eq!(
        (factor * nr, factor * nz),
        (p.nr, p.nz),
        "{}x{}",
        p.nr,
        p.nz
    );
    [
        restrict(&p.eta, factor, nr, nz),
        restrict(&p.temperature, factor, nr, nz),
    ]
}

/// The Fig. 9 case on the uniform grid.
const UNIFORM: &str = "cases/paper-vb1.14-uniform.toml";

/// The judged grids: 4 x 8 and 8 x 16 (and 4 x 8 again at another integrator tolerance).
const JUDGED: [(usize, usize); 2] = [(4, 8), (8, 16)];
/// The reference: Richardson (order 2) from 12 x 24 and 24 x 48, finer than either judged
/// grid and run separately; both restrict onto the 4 x 8 cells, where the fields are compared.
const REFERENCE: [(usize, usize); 2] = [(12, 24), (24, 48)];

/// Least observed order of the eta and T errors from 4 x 8 to 8 x 16.
const FIELD_ORDER: f64 = 1.7;

#[test]
fn errors_fall_with_refinement() {
    // on uniform grids (the shipped case's stretched mapping converges as fast, README
    // "Stretched grids", but its coarse grids are already within the reference's own
    // uncertainty in the eye's height, so that it cannot be judged against this reference)
    let case = Case::load(Path::new(UNIFORM), &[]).unwrap();
    let s = study(&case, &JUDGED, &[1e-4], 2).unwrap();
    eprintln!("{}", s.markdown("paper-vb1.14 (judged)"));
    assert_eq!(s.points.len(), 3);
    assert!(s.points.iter().all(|p| p.converged));
    // the reference, independent of the judged runs (the steady state does not depend on
    // the integrator's tolerance, checked below, so it runs at the looser one)
    let loose = Case::load(Path::new(UNIFORM), &["run.rtol=1e-4".to_string()]).unwrap();
    let reference = study(&loose, &REFERENCE, &[], 2).unwrap();
    eprintln!("{}", reference.markdown("paper-vb1.14 (reference)"));
    assert!(reference.points.iter().all(|p| p.converged));
    // its scalars, extrapolated here (not by the study under test) with order 2, and their
    // own error estimate
    let (r1, r2) = (&reference.points[1], &reference.points[0]);
    let scalars = |p: &GridRun| [p.eye_r, p.eye_z, p.omega];
    let exact: [f64; 3] = std::array::from_fn(|q| {
        let (f, c) = (scalars(r1)[q], scalars(r2)[q]);
        f + (f - c) / 3.0
    });
    let uncertainty: [f64; 3] =
        std::array::from_fn(|q| ((scalars(r1)[q] - scalars(r2)[q]) / 3.0 / exact[q]).abs());
    // its fields on the 4 x 8 cells
    let (nr, nz) = JUDGED[0];
    let [eta1, t1] = fields_on(r1, nr, nz);
    let [eta2, t2] = fields_on(r2, nr, nz);
    let extrapolate = |f: &[f64], c: &[f64]| -> Vec<f64> {
        f.iter().zip(c).map(|(x, y)| x + (x - y) / 3.0).collect()
    };
    let ref_fields = [extrapolate(&eta1, &eta2), extrapolate(&t1, &t2)];

    let names = ["eye r", "eye z", "Omega", "eta", "T"];
    let errors: Vec<[f64; 5]> = s.points[..2]
        .iter()
        .map(|p| {
            let f = fields_on(p, nr, nz);
            let sc = scalars(p);
            [
                ((sc[0] - exact[0]) / exact[0]).abs(),
                ((sc[1] - exact[1]) / exact[1]).abs(),
                ((sc[2] - exact[2]) / exact[2]).abs(),
                l2(&f[0], &ref_fields[0], nr),
                l2(&f[1], &ref_fields[1], nr),
            ]
        })
        .collect();
    for (p, e) in s.points.iter().zip(&errors) {
        eprintln!(
            "{}x{} against the reference: {}",
            p.nr,
            p.nz,
            names
                .iter()
                .zip(e)
                .map(|(n, v)| format!("{n} {v:.2e}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    eprintln!(
        "reference uncertainty: eye r {:.1e}, eye z {:.1e}, Omega {:.1e}",
        uncertainty[0], uncertainty[1], uncertainty[2]
    );
    let (coarse, fine) = (&errors[0], &errors[1]);
    // the reference is much better than what it judges
    for q in 0..3 {
        assert!(
            uncertainty[q] < 0.2 * fine[q],
            "{}: reference uncertainty {:.2e} against the judged error {:.2e}",
            names[q],
            uncertainty[q],
            fine[q]
        );
    }
    // eta and T: second order (observed order at least FIELD_ORDER between the judged
    // grids, 1.94 today; a first-order error at the boundaries gives 1.5-1.6)
    for q in [3, 4] {
        let order = (coarse[q] / fine[q]).log2();
        assert!(
            order >= FIELD_ORDER,
            "{}: {:.3e} -> {:.3e}, observed order {order:.2}",
            names[q],
            coarse[q],
            fine[q]
        );
    }
    // the eye's r and Omega*: at least first order (2.1 and 1.7 today)
    for q in [0, 2] {
        assert!(
            fine[q] < 0.5 * coarse[q],
            "{}: {:.3e} -> {:.3e}",
            names[q],
            coarse[q],
            fine[q]
        );
    }
    // the eye's z converges non-monotonically (README, "Accuracy"): only closer
    assert!(
        fine[1] < coarse[1],
        "eye z: {:.3e} -> {:.3e}",
        coarse[1],
        fine[1]
    );
    // the study's Richardson extrapolation from the judged grids is nearer the reference
    // than its finest grid, for Omega* (the answer the error estimate is trusted for)
    let extrapolated = ((s.exact[2] - exact[2]) / exact[2]).abs();
    assert!(
        extrapolated < 0.5 * fine[2],
        "Omega*: the judged study extrapolates to {} ({extrapolated:.2e} off), its finest grid is {:.2e} off",
        s.exact[2],
        fine[2]
    );
    // the steady state does not depend on the integrator's tolerance
    let (a, b) = (&s.points[0], &s.points[2]);
    assert_eq!((a.nr, b.nr), (4, 4));
    assert!(
        (a.omega - b.omega).abs() < 1e-4 * a.omega.abs(),
        "{} vs {}",
        a.omega,
        b.omega
    );
    assert!(!s.csv().is_empty() && s.csv().lines().count() == 4);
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
/// least, and more on the finer grid (two grids, the fewest it takes: the suite's time went
/// to the independent reference above).
#[test]
fn command_reports_peak_heap_per_grid() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("output")).unwrap();
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper-vb1.14.toml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .current_dir(dir.path())
        .arg("convergence")
        .arg(&case)
        .args(["--grids", "4x8,8x16", "--jobs", "2"])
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
    assert_eq!(peaks.len(), 2);
    assert!(peaks.iter().all(|&p| p > 0.1), "{peaks:?}");
    assert!(peaks[1] > peaks[0], "{peaks:?}");
    assert!(
        dir.path()
            .join("output/paper-vb1.14-convergence.md")
            .is_file()
    );
}
