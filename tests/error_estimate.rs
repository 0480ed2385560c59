//! `run.error_estimate`: the Richardson estimate from the case grid and the grid half as
//! fine is checked against a run on the grid twice as fine, which it has not seen.

use std::path::Path;
use std::process::Command;

#[path = "common/h5.rs"]
mod h5;

/// A scalar attribute of /steady.
fn attr(file: &Path, name: &str) -> f64 {
    h5::attr(file, "steady", name)
}

fn run(dir: &Path, name: &str, sets: &[&str]) -> (std::path::PathBuf, String) {
    let file = dir.join(name);
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vibrobed"));
    cmd.args(["run", "cases/paper-vb1.14.toml", "-q", "-o"])
        .arg(&file);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (file, String::from_utf8_lossy(&out.stdout).to_string())
}

#[test]
fn estimate_predicts_the_finer_grid() {
    let dir = tempfile::tempdir().unwrap();
    let (est, stdout) = run(
        dir.path(),
        "est.h5",
        &["grid.nr=8", "grid.nz=24", "run.error_estimate=true"],
    );
    assert!(
        stdout.contains("grid error estimate (vs 4 x 12)"),
        "{stdout}"
    );
    let (fine, _) = run(
        dir.path(),
        "fine.h5",
        &["grid.nr=16", "grid.nz=48", "run.error_estimate=false"],
    );
    // Omega* only: the eye on the 4 x 12 half grid is outside the asymptotic range (its
    // estimate is indicative, as the README says)
    let (h, ex, e) = (
        attr(&est, "omega"),
        attr(&est, "omega_extrapolated"),
        attr(&est, "omega_error"),
    );
    let h2 = attr(&fine, "omega");
    eprintln!("Omega*: 8x24 {h}, extrapolated {ex} +- {e}, 16x48 {h2}");
    // the extrapolation moves the answer toward the finer grid's
    assert!((ex - h2).abs() < (h - h2).abs());
    // second order: the error of h is about 4/3 of its distance to the finer answer
    let actual = 4.0 / 3.0 * (h - h2).abs();
    assert!(
        e > 0.4 * actual && e < 2.5 * actual,
        "estimated {e}, from the finer grid {actual}"
    );
}

#[test]
fn no_estimate_without_a_roll() {
    let dir = tempfile::tempdir().unwrap();
    let (file, stdout) = run(
        dir.path(),
        "elastic.h5",
        &[
            "grid.nr=8",
            "grid.nz=24",
            "run.error_estimate=true",
            "restitution.wall=1",
        ],
    );
    assert!(
        stdout.contains("no grid error estimate: no roll"),
        "{stdout}"
    );
    let f = hdf5::File::open(&file).unwrap();
    assert!(f.group("steady").unwrap().attr("omega_error").is_err());
}

/// On a stretched grid the estimate's half grid is the case's grid with pairs of cells
/// merged: its Omega* is that of a run on nr/2 x nz/2 cells with the ratios of the same
/// mapping (not the case's own ratios, which would be another grid), and the extrapolation
/// moves the answer toward a run on the grid twice as fine, of the same mapping again.
#[test]
fn stretched_estimate_merges_pairs_of_cells() {
    use vibrobed::discretization::spacing::Spacing;
    let dir = tempfile::tempdir().unwrap();
    let (r, z) = (0.7, 4.0);
    let ratios = |nr: usize, nz: usize| {
        [
            format!("grid.nr={nr}"),
            format!("grid.nz={nz}"),
            format!("grid.r_ratio={:?}", Spacing::ratio_on(r, 8, nr)),
            format!("grid.z_ratio={:?}", Spacing::ratio_on(z, 24, nz)),
        ]
    };
    let sets = |nr, nz, estimate: bool| {
        let mut s = ratios(nr, nz).to_vec();
        s.push(format!("run.error_estimate={estimate}"));
        s
    };
    fn refs(s: &[String]) -> Vec<&str> {
        s.iter().map(String::as_str).collect()
    }
    let (est, stdout) = run(dir.path(), "est.h5", &refs(&sets(8, 24, true)));
    assert!(
        stdout.contains("grid error estimate (vs 4 x 12)"),
        "{stdout}"
    );
    let (half, _) = run(dir.path(), "half.h5", &refs(&sets(4, 12, false)));
    let (fine, _) = run(dir.path(), "fine.h5", &refs(&sets(16, 48, false)));
    let (h, ex) = (attr(&est, "omega"), attr(&est, "omega_extrapolated"));
    let (h_half, h2) = (attr(&half, "omega"), attr(&fine, "omega"));
    eprintln!("Omega*: 8x24 {h}, 4x12 {h_half}, extrapolated {ex}, 16x48 {h2}");
    let richardson = h + (h - h_half) / 3.0;
    // the estimate's half-grid state is Newton's, the half run's the march's: they agree
    // to what the march's stopping residual leaves (Omega* to ~1e-7, tests/finish.rs)
    assert!(
        (ex - richardson).abs() < 1e-6 * h,
        "the estimate's extrapolation {ex}, from the merged grid's run {richardson}"
    );
    assert!((ex - h2).abs() < (h - h2).abs(), "{ex} {h} {h2}");
    // the case's own ratios on the half grid are another grid, with another answer
    let mut other = sets(4, 12, false);
    other[2] = format!("grid.r_ratio={r}");
    other[3] = format!("grid.z_ratio={z}");
    let (same_ratio, _) = run(dir.path(), "same_ratio.h5", &refs(&other));
    let h_same = attr(&same_ratio, "omega");
    assert!((h_same - h_half).abs() > 1e-6 * h, "{h_same} {h_half}");
}
