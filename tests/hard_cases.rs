//! Hard cases: each run's outcome is pinned both ways by its entry in `common/hard.rs`.
//! A case listed as converging must reach steady state with the invariants held (N to
//! 1e-10, T > 0 and eta < 0.65 everywhere); a case listed as failing must fail, and for
//! its recorded cause (the `/steady` `reason` attribute, or the `error:` line of a run
//! that stops before writing a file), not for another one; a failing case that starts to
//! converge fails the test until the list is updated. No run writes a NaN or an infinity.
//!
//! The two that do not converge today: the narrow cell (no admissible steady state: the
//! column start packs above 0.65) and Garzo-Dufty at N = 2100 (its residual settles at
//! ~7e-7 and the march reaches t_end). The list runs a second time with the
//! rarefied-viscosity limit (`hard::RAREFIED`), against each entry's `rarefied` outcome:
//! there only the narrow cell fails.

#[path = "common/h5.rs"]
mod h5;
#[path = "common/hard.rs"]
mod hard;

use hard::{BASE, CASE, CASES, COLUMN_START, Cause, Expect, FINE, Hard, RAREFIED, Stage};
use std::path::Path;
use std::process::Command;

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
/// bed has emptied, where the integrator's absolute error may leave it slightly below zero
/// (the dense bed on 12 x 24: -1e-11 in the march that reaches steady state at t = 203,
/// -1.2e-9 in the one at t = 133 since the bound on steps after a Newton failure, 16
/// vacuum densities of 1e-9 n_mean each); a packing fraction below -1e-8 (135 vacuum
/// densities in the dense bed, a seventh of the run's own failure threshold of 1000) is a
/// failure.
fn invariants(file: &Path) -> Result<(), String> {
    let mass = h5::read(file, "series/mass");
    let m0 = mass[0];
    if let Some(m) = mass.iter().find(|m| (*m / m0 - 1.0).abs() >= 1e-10) {
        return Err(format!("mass drift: {m} against {m0}"));
    }
    if let Some(e) = h5::read(file, "steady/eta")
        .iter()
        .find(|&&e| !(e > -1e-8 && e < 0.65))
    {
        return Err(format!("eta = {e} out of (-1e-8, 0.65)"));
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

/// The reason a failed run recorded, checked against the stage it is expected at: the
/// `/steady` `reason` of its file (with `converged = 0`, repeated by the summary's first
/// line after the case name, and beginning with the `failure` attribute's class); a column
/// start's without [`COLUMN_START`].
fn recorded_reason(
    file: &Path,
    stdout: &str,
    stderr: &str,
    stage: &Stage,
) -> Result<String, String> {
    if !file.exists() {
        return Err(format!("no file written; stderr: {stderr}"));
    }
    let converged: u8 = hdf5::File::open(file)
        .and_then(|f| f.group("steady"))
        .and_then(|g| g.attr("converged"))
        .and_then(|a| a.read_scalar())
        .map_err(|e| format!("/steady converged: {e}"))?;
    if converged != 0 {
        return Err(format!("/steady converged = {converged} on exit 1"));
    }
    let reason = h5::attr_str(file, "steady", "reason");
    let first = stdout.lines().next().unwrap_or("");
    if first.split_once(": ").map(|(_, r)| r) != Some(reason.as_str()) {
        return Err(format!(
            "the summary's first line `{first}` does not give the recorded reason `{reason}`"
        ));
    }
    let class = h5::attr_str(file, "steady", "failure");
    if !reason.starts_with(&format!("{class}: ")) {
        return Err(format!("/steady failure = {class}, the reason: {reason}"));
    }
    match stage {
        Stage::ColumnStart => {
            let steps = h5::attr(file, "steady", "steps");
            let start = h5::attr_str(file, "steady", "start");
            if steps != 0.0 || start != "column" {
                return Err(format!(
                    "the run got past its column start: {steps} steps, start {start}"
                ));
            }
            Ok(reason.replacen(COLUMN_START, "", 1)).and_then(|r| {
                if r == reason {
                    Err(format!("not the column start's failure: {reason}"))
                } else {
                    Ok(r)
                }
            })
        }
        Stage::March { after } => {
            let time = h5::attr(file, "steady", "time");
            if time < *after {
                return Err(format!(
                    "stopped at t = {time}, before t = {after}: {reason}"
                ));
            }
            Ok(reason)
        }
    }
}

/// Whether `reason` is the expected cause: it begins with `begins` and names each of
/// `names`, in order, after that.
fn matches(reason: &str, cause: &Cause) -> bool {
    let Some(mut rest) = reason.strip_prefix(cause.begins) else {
        return false;
    };
    for name in cause.names {
        match rest.find(name) {
            Some(k) => rest = &rest[k + name.len()..],
            None => return false,
        }
    }
    true
}

/// Every hard case, with `extra` on top of its own overrides, against the outcome
/// `expect` picks from its entry.
fn check_list(extra: &[&str], expect: fn(&Hard) -> &Expect) {
    let dir = tempfile::tempdir().unwrap();
    let mut wrong = Vec::new();
    for (k, case) in CASES.iter().enumerate() {
        let file = dir.path().join(format!("hard-{k}.h5"));
        let sets: Vec<&str> = BASE.iter().chain(case.sets).chain(extra).copied().collect();
        let out = run(&sets, &file);
        let (stdout, stderr) = (
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
        );
        let text = format!("{stdout}{stderr}");
        let first = text.lines().next().unwrap_or("").to_string();
        eprintln!("{:32} exit {:?}: {first}", case.name, out.status.code());
        assert!(!text.contains("panicked"), "{}: {text}", case.name);
        let verdict: Result<(), String> = match (expect(case), out.status.code()) {
            (Expect::Converges, Some(0)) => invariants(&file),
            (Expect::Converges, Some(1)) => Err(format!(
                "converged before and fails now (if that is expected, make it \
                 Expect::Fails with its cause in tests/common/hard.rs): {text}"
            )),
            (Expect::Fails(_), Some(0)) => Err(format!(
                "is listed as failing but now reaches steady state: update \
                 tests/common/hard.rs (Expect::Converges) and the README's hard-case table \
                 ({first})"
            )),
            (Expect::Fails(cause), Some(1)) => {
                recorded_reason(&file, &stdout, &stderr, &cause.stage).and_then(|reason| {
                    if matches(&reason, cause) {
                        Ok(())
                    } else {
                        Err(format!(
                            "fails for another reason than the listed one (begins `{}`, \
                             names {:?}): `{reason}`; if the new cause is expected, update \
                             tests/common/hard.rs",
                            cause.begins, cause.names
                        ))
                    }
                })
            }
            (_, other) => Err(format!("exit {other:?}: {text}")),
        };
        if out.status.code() == Some(1)
            && let Some(line) = text.lines().find(|l| l.trim_start().starts_with("drift"))
        {
            check_drift(&file, line);
        }
        if file.exists() {
            finite_datasets(&file).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        }
        if let Err(e) = verdict {
            eprintln!("  WRONG: {e}");
            wrong.push(format!("{}: {e}", case.name));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn hard_cases_converge_or_fail_cleanly() {
    check_list(&[], |case| &case.expect);
}

/// The same list with the rarefied-viscosity limit (docs/model.md#rarefied-viscosity).
#[test]
fn hard_cases_with_the_rarefied_limit_converge_or_fail_cleanly() {
    check_list(RAREFIED, |case| &case.rarefied);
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

/// The bound on the steps after a Newton failure (`march::NewtonCap`) acts in the march:
/// the strong-dissipation case e = 0.7 on 12 x 24 fails Newton iterations on steps that
/// diffsol grew tenfold, and without the bound it took 2105 steps (73 LUs); with it 401
/// (101 LUs). Fewer than 1000 steps fails if the bound is not applied to the integrator.
#[test]
fn the_step_bound_after_newton_failures_shortens_the_strong_dissipation_march() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("e07.h5");
    let mut sets = BASE.to_vec();
    sets.push("restitution.particle=0.7");
    let out = run(&sets, &file);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    let steps: usize = stdout
        .lines()
        .find_map(|l| l.trim_start().strip_prefix("steps"))
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no steps line: {stdout}"));
    assert!(steps < 1000, "{steps} steps (2105 without the bound)");
    invariants(&file).unwrap();
}
