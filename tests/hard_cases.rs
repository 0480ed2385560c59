//! Hard cases: each run either reaches steady state with the invariants held (N to 1e-10,
//! T > 0 and eta < 0.65 everywhere) or stops with an error that names the cause, and in
//! neither case writes a NaN or an infinity.
//!
//! Which cases converge is recorded in `common/hard.rs`; a case that starts failing where it
//! converged before fails the test. The two that do not converge today fail early and
//! name the cause: the narrow cell (no admissible steady state: packing fraction) and
//! Garzo-Dufty at N = 2100 (step-size collapse).

#[path = "common/h5.rs"]
mod h5;
#[path = "common/hard.rs"]
mod hard;

use hard::{BASE, CASE, CASES, FINE};
use std::path::Path;
use std::process::Command;

/// Causes a failed run may name.
const CAUSES: &[&str] = &[
    "step size",
    "nonlinear solver",
    "negative temperature",
    "negative density",
    "packing fraction",
    "step budget",
    "not converged",
];

fn finite_datasets(file: &Path) -> Result<(), String> {
    let f = hdf5::File::open(file).map_err(|e| e.to_string())?;
    for group in ["series", "snapshots", "steady"] {
        let Ok(g) = f.group(group) else { continue };
        for name in g.member_names().map_err(|e| e.to_string())? {
            if let Ok(ds) = g.dataset(&name) {
                let v: Vec<f64> = ds.read_raw().map_err(|e| e.to_string())?;
                if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                    return Err(format!("/{group}/{name} holds {x}"));
                }
            }
        }
    }
    Ok(())
}

/// `vibrobed run` of the hard-case file with `sets` on top, writing `file`.
fn run(sets: &[&str], file: &Path) -> std::process::Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vibrobed"));
    cmd.args(["run", CASE, "-q", "-o"]).arg(file);
    for s in sets {
        cmd.args(["--set", s]);
    }
    cmd.output().unwrap()
}

/// The invariants of a converged run: the particle number to 1e-10 at every step, and
/// eta < 0.65 and T > 0 in every cell of the steady state, eta > 0 too except in cells the
/// bed has emptied, where the integrator's absolute error may leave it a few 1e-11 below
/// zero (the dense bed: -2e-11); a packing fraction below -1e-9 is a failure.
fn invariants(file: &Path) -> Result<(), String> {
    let mass = h5::read(file, "series/mass");
    let m0 = mass[0];
    if let Some(m) = mass.iter().find(|m| (*m / m0 - 1.0).abs() >= 1e-10) {
        return Err(format!("mass drift: {m} against {m0}"));
    }
    if let Some(e) = h5::read(file, "steady/eta")
        .iter()
        .find(|&&e| !(e > -1e-9 && e < 0.65))
    {
        return Err(format!("eta = {e} out of (-1e-9, 0.65)"));
    }
    if let Some(t) = h5::read(file, "steady/T").iter().find(|&&t| t <= 0.0) {
        return Err(format!("T = {t} <= 0"));
    }
    Ok(())
}

/// The `drift` line of a failed run ("Omega* stayed within D (relative) of its last value
/// from t = T") against the series: T is the middle of the series' time span and D the
/// largest |Omega* / Omega*_last - 1| from there on.
fn check_drift(file: &Path, line: &str) {
    let (time, omega) = (
        h5::read(file, "series/time"),
        h5::read(file, "series/omega"),
    );
    let words: Vec<&str> = line.split_whitespace().collect();
    let after = |w: &str| -> f64 {
        let k = words.iter().position(|x| *x == w).unwrap();
        words[k + 1].trim_end_matches(',').parse().unwrap()
    };
    let (drift, from) = (after("within"), after("="));
    let middle = 0.5 * (time[0] + time[time.len() - 1]);
    assert!(
        (from - middle).abs() <= 1e-4 * middle.abs(),
        "{line}: middle {middle}"
    );
    let last = omega[omega.len() - 1];
    let max = time
        .iter()
        .zip(&omega)
        .filter(|(t, _)| **t >= middle)
        .map(|(_, w)| (w / last - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        (drift - max).abs() <= 0.051 * max + 1e-15,
        "{line}: series say {max:e}"
    );
}

#[test]
fn hard_cases_converge_or_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    for (k, case) in CASES.iter().enumerate() {
        let file = dir.path().join(format!("hard-{k}.h5"));
        let sets: Vec<&str> = BASE.iter().chain(case.sets).copied().collect();
        let out = run(&sets, &file);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let first = text.lines().next().unwrap_or("").to_string();
        eprintln!("{:32} exit {:?}: {first}", case.name, out.status.code());
        assert!(!text.contains("panicked"), "{}: {text}", case.name);
        match out.status.code() {
            Some(0) => invariants(&file).unwrap_or_else(|e| panic!("{}: {e}", case.name)),
            Some(1) => {
                assert!(
                    !case.converges,
                    "{} converged before and fails now: {text}",
                    case.name
                );
                assert!(
                    CAUSES.iter().any(|c| first.contains(c) || text.contains(c)),
                    "{}: the failure names no cause: {text}",
                    case.name
                );
                if let Some(line) = text.lines().find(|l| l.trim_start().starts_with("drift")) {
                    check_drift(&file, line);
                }
            }
            other => panic!("{}: exit {other:?}: {text}", case.name),
        }
        if file.exists() {
            finite_datasets(&file).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        }
    }
}

/// The fine grid of the hard-case list: too slow for CI (~2 min), run with `--ignored`;
/// `cargo bench --bench hard_cases` times it.
#[test]
#[ignore]
fn fine_grid_96_x_192_reaches_steady_state() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fine.h5");
    let out = run(FINE, &file);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    invariants(&file).unwrap();
    finite_datasets(&file).unwrap();
}
