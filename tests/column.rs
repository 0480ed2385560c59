//! The elastic-wall column: the 2-D finite-volume code against the independent 1-D
//! two-point boundary-value solver (tests/common/column1d.rs, sharing no code with it),
//! and the radially uniform steady state at rest; all with the model a run builds, near-
//! vacuum regularization included (docs/model.md#near-vacuum).

#[path = "common/column1d.rs"]
mod column1d;

use column1d::{ColumnParams, RefClosure, solve_column};
use vibrobed::discretization::balances::Model;
use vibrobed::discretization::grid::Grid;
use vibrobed::model::closure::Closure;
use vibrobed::model::{Losses, Physics, WallContact};
use vibrobed::run::initial;
use vibrobed::solver::march::{Finish, Settings, Silent, integrate};
use vibrobed::solver::schedule::SnapshotSchedule;

const PARTICLES: f64 = 700.0;
const RADIUS: f64 = 14.5;
const HEIGHT: f64 = 30.0;

/// The column's model as a run builds it (`vibrobed::run::model_of`): `Model::new`
/// regularizes the near vacuum at the bed's mean number density N / (pi R^2 L), so these
/// tests check the regularized model that runs (the test below holds it to `model_of`).
fn regularized(grid: Grid, physics: Physics) -> Model {
    Model::new(grid, physics)
}

fn physics(closure: Closure) -> Physics {
    Physics {
        closure,
        restitution: 0.91,
        restitution_base: 0.91,
        restitution_wall: 1.0,
        vb: 1.54,
        flux_factor: 1.0,
        particles: PARTICLES,
        mean_free_path_limit: None,
        losses: Losses::NearlyElastic,
        wall_contact: WallContact::Enskog,
        vertical_conduction_limit: None,
    }
}

fn settings(steady_tol: f64) -> Settings {
    Settings {
        t_end: 1e10,
        steady_tol,
        snapshots: SnapshotSchedule::uniform(1e12),
        rtol: 1e-6,
        max_steps: 100_000,
        finish: Finish::Newton,
    }
}

/// Run the 2-D code (nr radial cells) on the ew = 1 column to steady state.
fn steady(closure: Closure, nr: usize, nz: usize, steady_tol: f64) -> (Model, Vec<f64>) {
    let model = regularized(Grid::new(nr, nz, RADIUS, HEIGHT), physics(closure));
    let y0 = initial::rest(&model, PARTICLES);
    let out = integrate(&model, y0, 0.0, &settings(steady_tol), &mut Silent);
    assert!(out.converged(), "{:?}", out.failure);
    (model, out.y)
}

fn compare_with_reference(closure: Closure, reference: RefClosure) {
    let p = ColumnParams {
        particles: PARTICLES,
        radius: RADIUS,
        height: HEIGHT,
        e: 0.91,
        eb: 0.91,
        vb: 1.54,
        closure: reference,
        flux_factor: 1.0,
    };
    let exact = solve_column(&p).expect("reference column");
    let (model, y) = steady(closure, 2, 240, 1e-8);
    let g = &model.grid;
    let mut worst: f64 = 0.0;
    for j in 0..g.nz {
        let z = g.z_centre(j);
        if z > 10.0 {
            break;
        }
        for i in 0..g.nr {
            let eta = y[g.n_index(j, i)] * std::f64::consts::PI / 6.0;
            let t = y[g.t_index(j, i)];
            let de = (eta / exact.eta_at(z) - 1.0).abs();
            let dt = (t / exact.temperature_at(z) - 1.0).abs();
            worst = worst.max(de).max(dt);
        }
    }
    eprintln!("{closure:?}: worst relative difference for z <= 10: {worst:.2e}");
    assert!(worst < 5e-3, "{closure:?}: {worst}");
}

#[test]
fn jenkins_column_matches_one_dimensional_solve() {
    compare_with_reference(Closure::Jenkins, RefClosure::Jenkins);
}

#[test]
fn garzo_dufty_column_matches_one_dimensional_solve() {
    compare_with_reference(Closure::GarzoDufty, RefClosure::GarzoDufty);
}

/// The model these tests build is the one `vibrobed run` builds for the same column
/// (`cases/column-n700.toml`): the same physics and the same near-vacuum regularization.
#[test]
fn the_tests_build_the_model_a_run_builds() {
    use vibrobed::model::case::Case;
    let sets = ["grid.nr=8".to_string(), "grid.nz=24".to_string()];
    let case = Case::load(std::path::Path::new("cases/column-n700.toml"), &sets).unwrap();
    let run = vibrobed::run::model_of(&case);
    let ours = regularized(Grid::new(8, 24, RADIUS, HEIGHT), physics(Closure::Jenkins));
    let describe = |m: &Model| {
        let (g, p) = (&m.grid, &m.physics);
        format!(
            "{} x {} cells on {} x {}; {:?} e {} eb {} ew {} Vb {} F {}",
            g.nr,
            g.nz,
            g.radius,
            g.height,
            p.closure,
            p.restitution,
            p.restitution_base,
            p.restitution_wall,
            p.vb,
            p.flux_factor,
        )
    };
    assert_eq!(describe(&ours), describe(&run));
    let (o, r) = (ours.regularization, run.regularization);
    for (what, a, b) in [
        ("vacuum density", o.vacuum, r.vacuum),
        ("inertia floor", o.inertia, r.inertia),
        ("flux floor", o.flux, r.flux),
    ] {
        assert!(a > 0.0, "{what}: {a}");
        assert!(
            (a / b - 1.0).abs() < 1e-12,
            "{what}: {a:e} here, {b:e} in a run"
        );
    }
}

/// ew = 1: the steady state is radially uniform and motionless, on a grid with many radial
/// cells (a hoop-term sign slip would drive flow near the axis here). The vertical settling
/// flow of the start-up decays with the residual, so the run goes to a tight tolerance.
#[test]
fn elastic_wall_column_stays_uniform_and_at_rest() {
    for closure in [Closure::Jenkins, Closure::GarzoDufty] {
        let (model, y) = steady(closure, 8, 24, 1e-13);
        let g = &model.grid;
        let mut max_u: f64 = 0.0;
        for k in 2 * g.cells()..g.unknowns() {
            let (_, a, _) = g.locate(k);
            let t = y[g.t_index(a.min(g.nz - 1), 0)];
            max_u = max_u.max(y[k].abs() / t.sqrt());
        }
        let mut spread: f64 = 0.0;
        for j in 0..g.nz {
            for i in 1..g.nr {
                for (a, b) in [
                    (g.n_index(j, i), g.n_index(j, 0)),
                    (g.t_index(j, i), g.t_index(j, 0)),
                ] {
                    spread = spread.max((y[a] / y[b] - 1.0).abs());
                }
            }
        }
        eprintln!("{closure:?}: max |u|/sqrt(T) = {max_u:.2e}, radial spread {spread:.2e}");
        assert!(max_u < 1e-10, "{closure:?}: max |u|/sqrt(T) = {max_u}");
        assert!(spread < 1e-12, "{closure:?}: radial spread {spread}");
    }
}

/// Model only what a case needs: with an elastic wall and a uniform start the run is
/// solved on one radial column, and gives the full grid's profiles.
#[test]
fn elastic_wall_run_on_one_column_matches_the_full_grid() {
    use vibrobed::model::case::Case;
    use vibrobed::run::{RunOptions, run};
    let dir = tempfile::tempdir().unwrap();
    let solve = |reduce: bool| {
        let sets = [
            "run.initial=rest".to_string(),
            "run.steady_tol=1e-12".to_string(),
            format!("run.reduce={reduce}"),
        ];
        let case = Case::load(std::path::Path::new("cases/column-n700.toml"), &sets).unwrap();
        let output = dir.path().join(format!("reduce-{reduce}.h5"));
        let report = run(&case, &RunOptions::new(output)).unwrap();
        assert!(report.outcome.converged());
        assert_eq!(report.reduced, reduce);
        (report.model, report.outcome.y)
    };
    let (model, full) = solve(false);
    let (_, column) = solve(true);
    assert_eq!(full.len(), column.len());
    let g = &model.grid;
    let mut worst: f64 = 0.0;
    for j in 0..g.nz {
        for i in 0..g.nr {
            for k in [g.n_index(j, i), g.t_index(j, i)] {
                worst = worst.max((column[k] / full[k] - 1.0).abs());
            }
        }
    }
    eprintln!("one column vs full grid: {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
}
