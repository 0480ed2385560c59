//! Newton's method on the discrete steady equations (with the mass constraint in place of
//! one continuity row) against the time march to steady state: Newton converges from the
//! march's own quiescent start (cold) and from the marched state (hot), to the same state,
//! holds the particle number exactly, and finds the elastic-wall column at rest.

use std::path::Path;
use std::sync::OnceLock;
use vibrobed::discretization::balances::Model;
use vibrobed::discretization::grid::Field;
use vibrobed::model::case::Case;
use vibrobed::run::initial;
use vibrobed::run::{self, initial_state, model_of};
use vibrobed::solver::march::{Outcome, Silent, integrate};
use vibrobed::solver::newton::{NewtonOptions, NewtonOutcome, solve_steady};

/// The time march's steady tolerance and relative tolerance: at the default rtol = 1e-5 the
/// march does not hold a 1e-11 residual (it drifts back up to ~1e-9 by t_end).
const MARCH_STEADY_TOL: f64 = 1e-11;
const MARCH_RTOL: f64 = 1e-7;

/// Time-marched and Newton steady states agree to this, relative, per field.
const AGREEMENT: f64 = 1e-6;

/// paper-vb1.14, its quiescent column start, and the time march from it.
struct Marched {
    particles: f64,
    model: Model,
    y0: Vec<f64>,
    march: Outcome,
}

fn paper_vb114() -> &'static Marched {
    static CELL: OnceLock<Marched> = OnceLock::new();
    CELL.get_or_init(|| {
        let case = Case::load(Path::new("cases/paper-vb1.14.toml"), &[]).expect("case");
        let model = model_of(&case);
        let (y0, t0) = initial_state(&case, &model).expect("column start");
        let mut settings = run::settings(&case);
        settings.steady_tol = MARCH_STEADY_TOL;
        settings.rtol = MARCH_RTOL;
        // the march alone, so that Newton's answer is compared with an independent one
        settings.finish = vibrobed::solver::march::Finish::March;
        let march = integrate(&model, y0.clone(), t0, &settings, &mut Silent);
        assert!(march.converged(), "time march: {:?}", march.failure);
        Marched {
            particles: case.bed.particles,
            model,
            y0,
            march,
        }
    })
}

/// Most Newton iterations from the quiescent column (6 today).
const COLD_ITERATIONS: usize = 10;

/// Newton from the quiescent column that the march of [`paper_vb114`] starts from (shared by
/// the tests that check it).
fn cold_start() -> &'static NewtonOutcome {
    static CELL: OnceLock<NewtonOutcome> = OnceLock::new();
    CELL.get_or_init(|| {
        let m = paper_vb114();
        let out = solve_steady(&m.model, &m.y0, &options(m.particles, 1e-10));
        newton_record("the column (cold start)", &out);
        out
    })
}

/// max |a - b| / max |b| over each field: density, temperature, velocities.
fn field_differences(model: &Model, a: &[f64], b: &[f64]) -> [(&'static str, f64); 3] {
    let g = &model.grid;
    let group = |k: usize| match g.locate(k).0 {
        Field::Density => 0,
        Field::Temperature => 1,
        Field::RadialVelocity | Field::AxialVelocity => 2,
    };
    let mut diff = [0.0f64; 3];
    let mut size = [0.0f64; 3];
    for k in 0..a.len() {
        let f = group(k);
        diff[f] = diff[f].max((a[k] - b[k]).abs());
        size[f] = size[f].max(b[k].abs());
    }
    [
        ("n", diff[0] / size[0]),
        ("T", diff[1] / size[1]),
        ("u", diff[2] / size[2]),
    ]
}

fn assert_agree(model: &Model, a: &[f64], b: &[f64], what: &str) {
    for (field, d) in field_differences(model, a, b) {
        eprintln!("{what}: {field} differs by {d:.2e} (relative)");
        assert!(d < AGREEMENT, "{what}: {field} differs by {d:.3e}");
    }
}

fn relative_mass_error(model: &Model, y: &[f64], particles: f64) -> f64 {
    (model.particles(y) / particles - 1.0).abs()
}

fn newton_record(what: &str, out: &NewtonOutcome) {
    eprintln!(
        "[timing] newton from {what}: {:.3} s wall, {} iterations, {} Jacobians, {} \
         factorizations, residual {:.2e}, {}",
        out.wall_seconds,
        out.iterations,
        out.jacobians,
        out.factorizations,
        out.residual,
        match &out.failure {
            None => "converged".to_string(),
            Some(f) => format!("FAILED: {f}"),
        }
    );
}

fn options(particles: f64, tol: f64) -> NewtonOptions {
    NewtonOptions {
        tol,
        max_iterations: 50,
        particles,
        min_contraction: 1.0,
        cancel: None,
    }
}

#[test]
fn newton_agrees_with_the_time_march_on_paper_vb114() {
    let m = paper_vb114();
    let march = &m.march;
    eprintln!(
        "[timing] time march from the column: {:.3} s wall, {} steps, {} Jacobians, {} \
         factorizations, residual {:.2e} at t = {:.3e}",
        march.wall_seconds,
        march.steps,
        march.profile.jacobians,
        march.profile.factorizations,
        march.residual,
        march.time
    );

    // cold start: Newton from the same quiescent column the march started from converges
    // (README, "The baseline": 6 iterations), to the march's state
    let cold = cold_start();
    assert!(
        cold.converged(),
        "Newton from the quiescent column did not converge: {:?}",
        cold.failure
    );
    // factorizations: the chord steps between them (an old factorization used again
    // while it cuts the residual at least twofold) cost no Jacobian and no LU
    assert!(
        cold.factorizations <= COLD_ITERATIONS && cold.iterations <= 4 * COLD_ITERATIONS,
        "cold start: {} iterations, {} factorizations (at most {COLD_ITERATIONS} expected)",
        cold.iterations,
        cold.factorizations
    );
    assert!(
        cold.residual < 1e-10,
        "cold start: residual {:.3e}",
        cold.residual
    );
    assert_agree(&m.model, &cold.y, &march.y, "cold-start Newton vs march");

    // hot start: from the time-marched state, Newton converges at once (quadratically),
    // which checks the Jacobian and the mass row; the tolerance is below the march's
    // residual and above the round-off floor (~1e-14) so that at least one step is taken
    let tol = 1e-13;
    assert!(march.residual > tol);
    let hot = solve_steady(&m.model, &march.y, &options(m.particles, tol));
    newton_record("the time-marched state", &hot);
    assert!(hot.converged(), "{:?}", hot.failure);
    assert!(
        (1..=3).contains(&hot.iterations),
        "{} iterations",
        hot.iterations
    );
    assert!(hot.residual < 1e-10, "residual {:.3e}", hot.residual);
    assert_eq!(hot.jacobians, hot.iterations);
    assert_eq!(hot.factorizations, hot.iterations);
    assert_agree(&m.model, &hot.y, &march.y, "hot-start Newton vs march");
}

#[test]
fn newton_holds_the_particle_number() {
    let m = paper_vb114();
    let nc = m.model.grid.cells();
    // a start holding 2 % too many particles: the mass row brings the number back exactly,
    // to the same steady state
    let mut start = m.march.y.clone();
    for n in &mut start[..nc] {
        *n *= 1.02;
    }
    assert!(relative_mass_error(&m.model, &start, m.particles) > 1e-2);
    let out = solve_steady(&m.model, &start, &options(m.particles, 1e-10));
    newton_record("the march state with 2 % more particles", &out);
    assert!(out.converged(), "{:?}", out.failure);
    let err = relative_mass_error(&m.model, &out.y, m.particles);
    eprintln!("particle number off by {err:.2e} (relative)");
    assert!(err < 1e-12, "particle number off by {err:.3e}");
    assert_agree(&m.model, &out.y, &m.march.y, "Newton (2 % start) vs march");

    // and a different particle number is reached exactly: a different steady state
    let other = 1.01 * m.particles;
    let out = solve_steady(&m.model, &m.march.y, &options(other, 1e-10));
    newton_record("the march state toward 1.01 N", &out);
    assert!(out.converged(), "{:?}", out.failure);
    let err = relative_mass_error(&m.model, &out.y, other);
    assert!(err < 1e-12, "particle number off by {err:.3e}");

    // the cold start (which converges: see the test above) holds it too
    let cold = cold_start();
    assert!(cold.converged(), "cold start: {:?}", cold.failure);
    let err = relative_mass_error(&m.model, &cold.y, m.particles);
    assert!(err < 1e-12, "cold start: particle number off by {err:.3e}");
}

#[test]
fn newton_finds_the_elastic_wall_column_at_rest() {
    let case = Case::load(Path::new("cases/column-n700.toml"), &[]).expect("case");
    let model = model_of(&case);
    let particles = case.bed.particles;
    let y0 = initial::rest(&model, particles);
    let out = solve_steady(&model, &y0, &options(particles, 1e-10));
    newton_record("rest, column-n700", &out);
    assert!(out.converged(), "{:?}", out.failure);
    let g = &model.grid;
    let y = &out.y;
    let err = relative_mass_error(&model, y, particles);
    assert!(err < 1e-12, "particle number off by {err:.3e}");
    // at rest: every velocity negligible against the thermal speed of its face
    let mut speed: f64 = 0.0;
    for j in 0..g.nz {
        for f in 1..g.nr {
            let t = 0.5 * (y[g.t_index(j, f - 1)] + y[g.t_index(j, f)]);
            speed = speed.max(y[g.u_r_face_index(j, f)].abs() / t.sqrt());
        }
    }
    for gz in 1..g.nz {
        for i in 0..g.nr {
            let t = 0.5 * (y[g.t_index(gz - 1, i)] + y[g.t_index(gz, i)]);
            speed = speed.max(y[g.u_z_face_index(gz, i)].abs() / t.sqrt());
        }
    }
    // radially uniform: every cell as its row's axis cell
    let mut spread: f64 = 0.0;
    for j in 0..g.nz {
        let (n0, t0) = (y[g.n_index(j, 0)], y[g.t_index(j, 0)]);
        for i in 1..g.nr {
            spread = spread
                .max((y[g.n_index(j, i)] / n0 - 1.0).abs())
                .max((y[g.t_index(j, i)] / t0 - 1.0).abs());
        }
    }
    eprintln!("column: max |u| / sqrt(T) = {speed:.2e}, radial spread {spread:.2e}");
    assert!(speed < 1e-10, "max |u| / sqrt(T) = {speed:.3e}");
    assert!(spread < 1e-10, "radial spread {spread:.3e}");

    // the same column as the time march solves it (one radial cell, from rest)
    let mut settings = run::settings(&case);
    settings.steady_tol = MARCH_STEADY_TOL;
    settings.rtol = MARCH_RTOL;
    let column = initial::solve_column(&model, particles, &settings, &mut Silent);
    assert!(column.converged(), "{:?}", column.failure);
    let marched = initial::broadcast_column(&column.y, g);
    let [(_, dn), (_, dt), _] = field_differences(&model, y, &marched);
    eprintln!("column: Newton vs the one-cell march: n {dn:.2e}, T {dt:.2e}");
    assert!(dn < AGREEMENT && dt < AGREEMENT, "n {dn:.3e}, T {dt:.3e}");
}
