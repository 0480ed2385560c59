//! Where the energy goes (docs/model.md#energy-budget), in the file a run writes: at the
//! steady state of the Fig. 9 case the budget closes to round-off (both closures) and the
//! summary prints it; through the start-up the terms, integrated over the series, give
//! the change of the fluctuation energy computed here from the stored fields.

use std::path::Path;

use vibrobed::output::OutputFile;
use vibrobed::output::reader::EnergySeries;

const CASE: &str = "cases/paper-vb1.14.toml";
/// The Fig. 9 case on the uniform 10 x 36 grid, where the start-up's numbers below were
/// measured.
const UNIFORM: &str = "cases/paper-vb1.14-uniform.toml";
const STEADY_TOL: f64 = 1e-8;

#[path = "common/run.rs"]
mod runs;

/// Runs the Fig. 9 case `case` (without the error estimate's second solve) into `file`
/// with `extra` settings; its summary.
fn run(case: &str, file: &Path, extra: &[&str]) -> String {
    let args: Vec<&str> = ["--set", "run.error_estimate=false"]
        .into_iter()
        .chain(extra.iter().copied())
        .collect();
    runs::run_case(case, file, &args)
}

/// E = 2 pi sum r_i dr_i dz_j (3/2) n T of stored fields (n = 6 eta / pi), from the file's
/// grid: the cell centres' radii and the widths between the stored faces (the case's grid
/// is stretched toward the base and the wall).
fn stored_energy(file: &OutputFile, eta: &ndarray::Array2<f64>, t: &ndarray::Array2<f64>) -> f64 {
    let grid = file.grid().unwrap();
    let mut e = 0.0;
    for ((j, i), eta) in eta.indexed_iter() {
        let n = eta * 6.0 / std::f64::consts::PI;
        let dr = grid.r_faces[i + 1] - grid.r_faces[i];
        let dz = grid.z_faces[j + 1] - grid.z_faces[j];
        e += grid.r[i] * dr * dz * 1.5 * n * t[[j, i]];
    }
    e * 2.0 * std::f64::consts::PI
}

/// The sum of the terms of dE/dt at row k, less those named in `drop`.
fn terms(s: &EnergySeries, k: usize, drop: &str) -> f64 {
    [
        ("base_input", s.base_input[k]),
        ("wall_loss", -s.wall_loss[k]),
        ("collisional_dissipation", -s.collisional_dissipation[k]),
        ("viscous_heating", s.viscous_heating[k]),
        ("pressure_work", s.pressure_work[k]),
        ("advection", s.advection[k]),
        ("inertia_floor", s.inertia_floor[k]),
    ]
    .into_iter()
    .filter(|(name, _)| *name != drop)
    .map(|(_, v)| v)
    .sum()
}

#[test]
fn the_steady_budget_closes_to_round_off_and_is_printed() {
    let dir = tempfile::tempdir().unwrap();
    // one run marched to the steady tolerance, one ended by the Newton finish (the
    // default), whose /steady is Newton's state and not the series' last row
    for (closure, finish) in [("jenkins", "newton"), ("garzo-dufty", "march")] {
        let path = dir.path().join(format!("{closure}.h5"));
        let summary = run(
            CASE,
            &path,
            &[
                "--set",
                &format!("model.closure={closure}"),
                "--set",
                &format!("run.finish={finish}"),
            ],
        );
        let file = OutputFile::open(&path).unwrap();
        let steady = file.steady().unwrap();
        let info = steady.complete().unwrap();
        assert!(info.converged);
        let f = info.energy.unwrap();
        eprintln!("{closure}: {f:?}");
        // the budget closes to round-off, and the bed is steady to its tolerance
        assert!(f.imbalance.abs() < 1e-10, "{closure}: {f:?}");
        assert!(f.rate.abs() < STEADY_TOL, "{closure}: {f:?}");
        let out = f.wall_loss + f.collisional_dissipation
            - f.viscous_heating
            - f.pressure_work
            - f.advection
            - f.inertia_floor;
        assert!((out + f.rate - f.imbalance - 1.0).abs() < 1e-12, "{out}");
        // the wall takes a share that drives the roll, the collisions most of the rest;
        // the mean flow's heating and work are small and nearly cancel
        assert!(f.wall_loss > 0.2 && f.wall_loss < 0.4, "{f:?}");
        assert!(f.collisional_dissipation > 0.6, "{f:?}");
        assert!(f.viscous_heating > 0.0 && f.viscous_heating < 0.01, "{f:?}");
        assert!((f.viscous_heating + f.pressure_work).abs() < 0.1 * f.viscous_heating);
        // printed in the summary as the attributes say
        let line = summary
            .lines()
            .find(|l| l.starts_with("  energy    input"))
            .unwrap_or_else(|| panic!("no energy line in\n{summary}"));
        let wall = format!("wall {:.1}%", 100.0 * f.wall_loss);
        assert!(line.contains(&wall), "{line} lacks {wall}");
        assert!(
            line.contains(&format!("imbalance {:.1e}", f.imbalance)),
            "{line}"
        );

        // marched, /steady's budget is the last row's, whose E is that of the stored fields
        let s = file.series().unwrap().energy.unwrap();
        let last = s.base_input.len() - 1;
        if finish == "march" {
            assert_eq!(f.base_input, s.base_input[last]);
            assert_eq!(f.wall_loss, s.wall_loss[last] / s.base_input[last]);
            let state = file.last_state().unwrap();
            let e = stored_energy(&file, &state.fields.eta, &state.fields.temperature);
            let stored = s.fluctuation_energy[last];
            assert!((e - stored).abs() < 1e-12 * e, "{e} vs {stored}");
        } else {
            assert!(
                info.newton_finish.is_some(),
                "{closure}: not a Newton finish"
            );
        }
        // and every row of the series closes to round-off
        for k in 0..=last {
            let scale = s.base_input[k].abs() + s.collisional_dissipation[k];
            let gap = s.fluctuation_energy_rate[k] - terms(&s, k, "");
            assert!(gap.abs() < 1e-12 * scale, "row {k}: {gap:e} of {scale:e}");
            assert_eq!(gap, s.imbalance[k], "row {k}");
        }
    }
}

/// Through the start-up (from the initial column to t* = 5, as the roll forms), E falls
/// by 14% as the wall starts to take its share. The terms of dE/dt, integrated over the
/// series by the trapezoid rule, give E(t) - E(0), with E(0) from the stored initial
/// snapshot, to the trapezoid rule's error over the 52 BDF steps (1e-4 to 0.36 long),
/// which is not round-off: 6e-4 of the change (the tolerance 1e-3), where dropping any of
/// the five main terms leaves at least 10 times the tolerance. That error is -h^3 f''/12
/// per step: with f'' from the rate's second differences, so corrected, the integral
/// gives the change to 3e-6 (the tolerance 3e-5).
///
/// That needs each step's state to solve its BDF equations closely: the march to the end
/// (`run.finish = "march"`) solves them to its tight Newton factor (1e-3). Under the
/// default Newton finish the start-up takes diffsol's 0.2, and the corrected integral then
/// misses by 4e-5 of the change (6e-6 of E itself), the Newton error of its steps.
#[test]
fn the_start_up_budget_integrates_to_the_change_of_the_stored_energy() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fig9.h5");
    run(UNIFORM, &path, &["--set", "run.finish=\"march\""]);
    let file = OutputFile::open(&path).unwrap();
    let series = file.series().unwrap();
    let s = series.energy.as_ref().unwrap();
    let t = &series.time;
    assert_eq!(file.snapshot_times().unwrap()[0], 0.0);
    let initial = file.snapshot(0).unwrap();
    let e0 = stored_energy(&file, &initial.eta, &initial.temperature);
    let b = t.iter().position(|&t| t >= 5.0).unwrap();
    let change = s.fluctuation_energy[b] - e0;
    assert!(change < -0.1 * e0, "E {e0} -> {}", s.fluctuation_energy[b]);

    // from t = 0 to the first row at the first row's rate (t[0] = 1e-4), then trapezoids;
    // `corrected` subtracts each step's h^3 f''/12
    let integral = |drop: &str, corrected: bool| {
        let f: Vec<f64> = (0..=b).map(|k| terms(s, k, drop)).collect();
        let mut sum = t[0] * f[0];
        for k in 0..b {
            let h = t[k + 1] - t[k];
            sum += 0.5 * (f[k] + f[k + 1]) * h;
            if corrected && k > 0 {
                let h0 = t[k] - t[k - 1];
                let second = 2.0 * ((f[k + 1] - f[k]) / h - (f[k] - f[k - 1]) / h0) / (h0 + h);
                sum -= h.powi(3) * second / 12.0;
            }
        }
        sum
    };
    let (plain, corrected) = (integral("", false) - change, integral("", true) - change);
    eprintln!(
        "E(0) = {e0}, E({}) - E(0) = {change}; the integral less the change: {plain:e} (trapezoid), {corrected:e} (corrected)",
        t[b]
    );
    let tol = 1e-3 * change.abs();
    assert!(plain.abs() < tol, "{plain:e} >= {tol:e}");
    assert!(corrected.abs() < 3e-5 * change.abs(), "{corrected:e}");
    for drop in [
        "base_input",
        "wall_loss",
        "collisional_dissipation",
        "viscous_heating",
        "pressure_work",
    ] {
        let without = integral(drop, false) - change;
        eprintln!("without {drop}: {without:e}");
        assert!(without.abs() > 10.0 * tol, "without {drop}: {without:e}");
    }
}
