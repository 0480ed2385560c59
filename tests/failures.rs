//! Every failure a diagnosis (issue #11): the class word that begins a failed run's
//! reason and is its `/steady@failure`, and the start a run falls back to when its
//! elastic-wall column start stalls.

#[path = "common/h5.rs"]
mod h5;
#[path = "common/run.rs"]
mod run;

use std::path::Path;
use std::process::{Command, Output};

/// `vibrobed run CASE -q -o FILE --set ...`, whatever its exit.
fn run_case(case: &str, sets: &[&str], file: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .args(["run", case, "-o"])
        .arg(file)
        .args(run::sets(sets))
        .output()
        .unwrap()
}

/// A bed of the random suite (`cargo bench --bench probe`) from its table row, N, R*, L*,
/// e, eb, ew, Vb* as the row prints them (so that the run is the suite's), with `extra`
/// keys on top.
fn run_suite_bed(case: &str, row: [f64; 7], extra: &[&str], file: &Path) -> Output {
    let bed = vibrobed::model::case::bed_overrides(row);
    let sets: Vec<&str> = extra
        .iter()
        .copied()
        .chain(bed.iter().map(String::as_str))
        .collect();
    run_case(case, &sets, file)
}

/// A column start cut short by its step budget stalls; the run then starts from rest, says
/// so in its summary and in `/steady@start` / `start_note`, and (with the same budget)
/// stalls too: class `stalled`, the fastest unknown named with the density there (that of
/// the file's state), a complete file.
#[test]
fn a_stalled_column_start_falls_back_to_rest() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("budget.h5");
    let out = run_case(
        "cases/paper-vb1.14-uniform.toml",
        &[
            "run.max_steps=10",
            "run.error_estimate=false",
            "grid.nr=6",
            "grid.nz=12",
        ],
        &file,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert_eq!(h5::attr_str(&file, "steady", "start"), "rest");
    let note = h5::attr_str(&file, "steady", "start_note");
    assert!(
        note.starts_with(
            "the elastic-wall column start failed: stalled: step budget exhausted: 10 steps"
        ),
        "{note}"
    );
    assert_eq!(h5::attr_str(&file, "steady", "failure"), "stalled");
    let reason = h5::attr_str(&file, "steady", "reason");
    assert!(
        reason.starts_with("stalled: step budget exhausted: 10 steps")
            && reason.contains("fastest-changing unknown: "),
        "{reason}"
    );
    assert!(
        stdout.contains("\n  start     rest (the elastic-wall column start failed: stalled: "),
        "{stdout}"
    );
    assert_eq!(h5::attr(&file, "/", "complete"), 1.0);
    let (said, state) = density_where_fastest(&file, &reason);
    assert!(
        (said / state - 1.0).abs() < 0.06,
        "{said} against {state}: {reason}"
    );
}

/// The density the reason gives at its fastest-changing unknown ("... at (z = Z, r = R),
/// where the density is D of the mean"), and the one of the file's last state there: the
/// mean of the cells nearest (Z, R) (one for a cell's unknown, two for a face's) over the
/// state's own mean density, its particles over the cylinder's volume.
fn density_where_fastest(file: &Path, reason: &str) -> (f64, f64) {
    let tail = reason
        .split("fastest-changing unknown: ")
        .nth(1)
        .unwrap_or_else(|| panic!("no fastest unknown in {reason}"));
    let number = |after: &str, before: &str| -> f64 {
        let s = tail.split(after).nth(1).unwrap();
        s[..s.find(before).unwrap()].trim().parse().unwrap()
    };
    let (z, r) = (number("(z = ", ","), number("r = ", ")"));
    let said = number("where the density is ", " of the mean");
    let eta = h5::read(file, "steady/eta");
    let (zc, rc) = (h5::read(file, "steady/z"), h5::read(file, "steady/r"));
    let (zf, rf) = (
        h5::read(file, "steady/z_faces"),
        h5::read(file, "steady/r_faces"),
    );
    let nr = rc.len();
    let cell = |j: usize, i: usize| -> f64 {
        std::f64::consts::PI * (rf[i + 1].powi(2) - rf[i].powi(2)) * (zf[j + 1] - zf[j])
    };
    let (mut mass, mut volume) = (0.0, 0.0);
    let mut cells = Vec::new();
    for (j, zj) in zc.iter().enumerate() {
        for (i, ri) in rc.iter().enumerate() {
            mass += eta[j * nr + i] * cell(j, i);
            volume += cell(j, i);
            cells.push(((zj - z).hypot(ri - r), eta[j * nr + i]));
        }
    }
    let nearest = cells.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
    let near: Vec<f64> = cells
        .iter()
        .filter(|c| c.0 <= nearest + 0.02)
        .map(|c| c.1)
        .collect();
    assert!(near.len() <= 2, "{near:?} near (z = {z}, r = {r})");
    let here = near.iter().sum::<f64>() / near.len() as f64;
    (said, here / (mass / volume))
}

/// A state that runs away: a sparse, lossy, weakly driven bed of the random suite with the
/// correction as the rarefied cases had it until 2026-12-25 (`cargo bench --bench probe --
/// --seed 12 --set model.mean_free_path_limit_per_layer=1.6 --set
/// model.inelastic_losses=exact`; with the shipped correction the bed converges), bed 26
/// on 12 x 24: N = 160 in R* = 15.7, ew = 0.354, Vb* = 0.99, L at its floor of 1), whose
/// near-empty top's flow and temperature grow without bound at t ~ 39, until the step size
/// collapses. The run says so (class `stalled`, "the state ran away") and keeps the state
/// of its lowest residual, the time and residual the reason names: a bed's state, nowhere
/// hotter than 2 Vb^2 / (1 - eb), above which the base cools the bed (the walls and
/// collisions only cool), with a roll of a bed's Omega*. The last state had T ~ 1e17 in
/// its top and Omega* ~ -4e8.
#[test]
fn a_state_that_runs_away_is_not_the_one_kept() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("runaway.h5");
    let (vb, eb) = (0.99, 0.678);
    let out = run_suite_bed(
        "cases/paper-vb1.14.toml",
        [160.0, 15.657, 48.539, 0.706, eb, 0.354, vb],
        &[
            "model.mean_free_path_limit_per_layer=1.6",
            "model.inelastic_losses=exact",
            "grid.nr=12",
            "grid.nz=24",
            "grid.z_ratio=1",
            "grid.r_ratio=1",
            "run.error_estimate=false",
        ],
        &file,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert_eq!(h5::attr_str(&file, "steady", "failure"), "stalled");
    let reason = h5::attr_str(&file, "steady", "reason");
    assert!(
        reason.starts_with("stalled: the state ran away at t = "),
        "{reason}"
    );
    let kept = reason
        .split_once("the state kept is that of the lowest residual, ")
        .expect(&reason)
        .1;
    let (residual, time) = kept.split_once(" at t = ").expect(kept);
    let (residual, time): (f64, f64) = (residual.parse().unwrap(), time.parse().unwrap());
    let stored = h5::attr(&file, "steady", "residual");
    assert!(
        (stored / residual - 1.0).abs() < 1e-3,
        "{stored} against {reason}"
    );
    assert!(
        (h5::attr(&file, "steady", "time") - time).abs() < 1e-5,
        "{reason}"
    );
    let hottest = h5::read(&file, "steady/T").into_iter().fold(0.0, f64::max);
    let balance = 2.0 * vb * vb / (1.0 - eb);
    assert!(hottest < balance, "T up to {hottest}, above {balance}");
    let omega = h5::attr(&file, "steady", "omega");
    assert!(omega.abs() < 0.1, "Omega* {omega}");
}

/// A run that reaches steady state records `failure = none` and its column start.
#[test]
fn a_converged_run_has_no_failure_class() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("ok.h5");
    let out = run_case(
        "cases/paper-vb1.14-uniform.toml",
        &["run.error_estimate=false", "grid.nr=6", "grid.nz=12"],
        &file,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(h5::attr_str(&file, "steady", "failure"), "none");
    assert_eq!(h5::attr_str(&file, "steady", "start"), "column");
    assert_eq!(h5::attr_str(&file, "steady", "start_note"), "");
}

/// `run.t_end` reached first: class `t_end`, and the reason says where the residual comes
/// from: the unknown with the largest share, its place, and the density there against the
/// mean (a bed still forming at t = 2: dense, not a near-vacuum).
#[test]
fn t_end_is_its_own_class() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("t_end.h5");
    let out = run_case(
        "cases/paper-vb1.14-uniform.toml",
        &[
            "run.error_estimate=false",
            "grid.nr=6",
            "grid.nz=12",
            "run.t_end=2",
        ],
        &file,
    );
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(h5::attr_str(&file, "steady", "failure"), "t_end");
    let reason = h5::attr_str(&file, "steady", "reason");
    assert!(
        reason.starts_with("t_end: not converged: reached t_end = 2 "),
        "{reason}"
    );
    let held = reason
        .split("); ")
        .nth(1)
        .expect("where the residual comes from");
    let (share, rest) = held.split_once("% of it from ").expect(held);
    let share: f64 = share.parse().expect(held);
    assert!(share > 0.0 && share <= 100.0, "{held}");
    let field = rest.split(' ').next().unwrap();
    assert!(["n", "T", "u_r", "u_z"].contains(&field), "{held}");
    let (_, density) = rest.split_once("where the density is ").expect(held);
    let density: f64 = density
        .trim_end_matches(" of the mean")
        .parse()
        .expect(held);
    assert!(
        density > 1e-3,
        "a forming bed's residual is where its particles are: {held}"
    );
}

/// A sparse, lossy, weakly driven Garzo-Dufty bed of the random suite (`cargo bench
/// --bench probe -- --seed 2`, bed 24) whose elastic-wall column the march from rest does
/// not reach: it crawls through its 20000 steps (to t ~ 2100) while the gas under the lid
/// drains. The march is found stalled, the column is found by continuation in the
/// restitutions from a nearly elastic bed, the run starts from it, says so, and reaches
/// steady state. (Until 2026-12-21 this was seed 1's bed 9, whose column march collapsed
/// at t ~ 2070; with the density-gradient heat flux's harmonic face mean,
/// docs/model.md#discrete-balances, the march reaches that column itself.)
#[test]
fn a_column_the_march_misses_is_found_by_continuation() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("continued.h5");
    let out = run_suite_bed(
        "cases/paper-vb1.14-uniform.toml",
        [248.0, 13.732, 38.702, 0.707, 0.667, 0.546, 0.678],
        &["run.error_estimate=false", "model.closure=\"garzo-dufty\""],
        &file,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert_eq!(h5::attr_str(&file, "steady", "start"), "continuation");
    let note = h5::attr_str(&file, "steady", "start_note");
    assert!(
        note.starts_with("the elastic-wall column by continuation in e and eb from 0.99, where its march failed: stalled: "),
        "{note}"
    );
    assert!(
        stdout.contains("\n  start     continuation (the elastic-wall column by "),
        "{stdout}"
    );
    // the start holds the bed's N: the series' mass is N from its first row
    let mass = h5::read(&file, "series/mass");
    assert!((mass[0] / 248.0 - 1.0).abs() < 1e-9, "{}", mass[0]);
}

/// Effort where the mass is: a sparse, lossy, weakly driven bed of the random suite (bed
/// 30: N = 276, e = 0.72, Vb* = 0.68), whose atmosphere sinks slowly after the start. With
/// the densities of its near-empty top integrated to their own relative accuracy (1e-14 of
/// the densest cell's, the floor before) its steps stayed near 1e-3 for 20000 steps
/// (t = 34); weighed by what they carry, it converges in a few hundred.
#[test]
fn a_sparse_weak_bed_is_not_held_by_its_empty_top() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sparse.h5");
    let out = run_suite_bed(
        "cases/paper-vb1.14-uniform.toml",
        [276.0, 20.002, 49.318, 0.723, 0.747, 0.919, 0.675],
        &["run.error_estimate=false", "run.max_steps=2000"],
        &file,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(h5::attr(&file, "steady", "steps") < 1000.0, "{stdout}");
}

/// A bed packed above the maximum in its rest start (N = 3000 in R* = 8, weakly driven and
/// lossy, so that its isothermal rest column is cold) is
/// `inadmissible` at t = 0, before any rate is meaningful: its summary says the residual was
/// not evaluated, instead of printing the NaN of closures evaluated above close packing, and
/// its file holds no NaN either.
#[test]
fn an_overpacked_rest_start_is_inadmissible_without_a_nan() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("overpacked.h5");
    let out = run_case(
        "cases/paper-vb1.14-uniform.toml",
        &[
            "run.error_estimate=false",
            "run.initial=\"rest\"",
            "bed.particles=3000",
            "bed.radius=8",
            "restitution.particle=0.7",
            "restitution.base=0.7",
            "drive.vb=0.6",
            "grid.nr=6",
            "grid.nz=12",
        ],
        &file,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.starts_with("paper-vb1.14-uniform: inadmissible: packing fraction ")
            && stdout.contains(" at t = 0.000000 "),
        "{stdout}"
    );
    assert_eq!(h5::attr_str(&file, "steady", "failure"), "inadmissible");
    assert!(!stdout.contains("NaN"), "{stdout}");
    assert!(
        stdout.contains("\n  residual  not evaluated (steady_tol "),
        "{stdout}"
    );
}
