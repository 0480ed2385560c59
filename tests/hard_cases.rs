//! Hard cases: each run either reaches steady state with the invariants held (N to 1e-10,
//! T > 0 and eta < 0.65 everywhere) or stops with an error that names the cause, and in
//! neither case writes a NaN or an infinity.
//!
//! Which cases converge is recorded below; a case that starts failing where it converged
//! before fails the test. Every run gets a budget of 1500 steps: the cases that do not
//! converge today (a dense bed, a weak drive, a narrow cell, Garzo-Dufty at N = 2100)
//! either fail early (Newton failure or step-size collapse, named) or crawl with small steps
//! until the budget stops them (named).

use std::path::Path;
use std::process::Command;

struct Hard {
    name: &'static str,
    sets: &'static [&'static str],
    /// Reaches steady state today (a regression if it stops doing so).
    converges: bool,
}

const CASES: &[Hard] = &[
    Hard {
        name: "dense bed N = 2800",
        sets: &["bed.particles=2800"],
        converges: false,
    },
    // The weak drive crawls: 95% of the (mass-weighted) residual is the density rates of the
    // dilute top (z > 14, 1e-12 to 1e-6 of the mean density), which drains only through
    // viscous flow (kinematic viscosity ~ 1/n); the residual decays on a time scale of
    // ~6000, 10x per ~1300 steps, while the steps stay at h ~ 5-10
    Hard {
        name: "weak drive Vb = 0.6",
        sets: &["drive.vb=0.6"],
        converges: false,
    },
    Hard {
        name: "strong drive Vb = 4",
        sets: &["drive.vb=4"],
        converges: true,
    },
    Hard {
        name: "strong dissipation e = 0.7",
        sets: &["restitution.particle=0.7"],
        converges: true,
    },
    Hard {
        name: "strong dissipation e = eb = 0.7",
        sets: &["restitution.particle=0.7", "restitution.base=0.7"],
        converges: true,
    },
    Hard {
        name: "very lossy wall ew = 0.2",
        sets: &["restitution.wall=0.2"],
        converges: true,
    },
    Hard {
        name: "elastic particles e = 1",
        sets: &["restitution.particle=1"],
        converges: true,
    },
    Hard {
        name: "tall box L = 60",
        sets: &["bed.height=60"],
        converges: true,
    },
    // N = 700 in R = 4 is 13.9 particles per unit base area: the steady elastic-wall column
    // of the independent 1-D solver (tests/common/column1d.rs) packs to eta = 0.76 at
    // z ~ 8, above the closures' limit, so there is no admissible steady state; the run
    // stops with the packing fraction named
    Hard {
        name: "narrow cell R = 4",
        sets: &["bed.radius=4"],
        converges: false,
    },
    Hard {
        name: "coarse grid 4 x 8",
        sets: &["grid.nr=4", "grid.nz=8"],
        converges: true,
    },
    // Garzo-Dufty at N = 2100: the density drop across one cell at the top of the dense
    // layer near the axis (z ~ 8.75) steepens until the steps collapse (t ~ 314 here, 652 on
    // 24 x 48). Not the density-gradient heat flux: mu_e has the Garzo-Dufty sign and size
    // (it only weakens isobaric conduction, see the closure's tests), and halving it makes
    // the collapse come earlier (t ~ 203), not later
    Hard {
        name: "Garzo-Dufty N = 2100",
        sets: &["model.closure=garzo-dufty", "bed.particles=2100"],
        converges: false,
    },
];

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

#[test]
fn hard_cases_converge_or_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    for (k, case) in CASES.iter().enumerate() {
        let file = dir.path().join(format!("hard-{k}.h5"));
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_vibrobed"));
        // a budget that every converging case meets with room to spare (they take < 600)
        cmd.args([
            "run",
            "cases/paper-vb1.14.toml",
            "-q",
            "--set",
            "run.max_steps=1500",
            // the grid these cases were tuned on, without the grid-error companion solve
            "--set",
            "grid.nr=12",
            "--set",
            "grid.nz=24",
            "--set",
            "run.error_estimate=false",
            "-o",
        ])
        .arg(&file);
        for s in case.sets {
            cmd.args(["--set", s]);
        }
        let out = cmd.output().unwrap();
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let first = text.lines().next().unwrap_or("").to_string();
        eprintln!("{:32} exit {:?}: {first}", case.name, out.status.code());
        assert!(!text.contains("panicked"), "{}: {text}", case.name);
        match out.status.code() {
            Some(0) => {
                let f = hdf5::File::open(&file).unwrap();
                let mass: Vec<f64> = f.dataset("series/mass").unwrap().read_raw().unwrap();
                let m0 = mass[0];
                assert!(
                    mass.iter().all(|m| (m / m0 - 1.0).abs() < 1e-10),
                    "{}: mass drift",
                    case.name
                );
                let eta: Vec<f64> = f.dataset("steady/eta").unwrap().read_raw().unwrap();
                let t: Vec<f64> = f.dataset("steady/T").unwrap().read_raw().unwrap();
                assert!(
                    eta.iter().all(|&e| e > 0.0 && e < 0.65),
                    "{}: eta out of range",
                    case.name
                );
                assert!(t.iter().all(|&t| t > 0.0), "{}: T <= 0", case.name);
            }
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
            }
            other => panic!("{}: exit {other:?}: {text}", case.name),
        }
        if file.exists() {
            finite_datasets(&file).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        }
    }
}

/// The fine grid of the hard-case list: too slow for CI, run with `--ignored`.
#[test]
#[ignore]
fn fine_grid_96_x_192_reaches_steady_state() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fine.h5");
    let out = Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .args([
            "run",
            "cases/paper-vb1.14.toml",
            "-q",
            "--set",
            "grid.nr=96",
            "--set",
            "grid.nz=192",
            "--set",
            "run.error_estimate=false",
            "-o",
        ])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    finite_datasets(&file).unwrap();
}
