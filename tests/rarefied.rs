//! The rarefied-viscosity limit in the discrete model (docs/model.md#rarefied-viscosity):
//! where it is evaluated and what it does to a cell the bed has emptied. The factor itself
//! is checked in closed form by the closure's unit tests (`src/model/closure/mod.rs`), the
//! limited Jacobian by those of `src/discretization/jacobian.rs`, and the limited model's
//! order of accuracy by `tests/manufactured.rs`.

use std::path::Path;
use vibrobed::discretization::balances::Model;
use vibrobed::discretization::grid::Grid;
use vibrobed::model::Physics;
use vibrobed::model::case::Case;
use vibrobed::model::closure::{Closure, rarefaction_factor};

const LIMIT: f64 = 2.5;

/// The physics of the Fig. 9 case, with `sets` on top.
fn physics(sets: &[&str]) -> Physics {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Case::load(Path::new("cases/paper-vb1.14.toml"), &sets)
        .expect("the Fig. 9 case")
        .physics()
}

/// A bed at rest on 3 x 6 cells whose two top rows the bed has emptied (n = 0 exactly),
/// isothermal, every velocity zero.
fn emptied_top(model: &Model) -> Vec<f64> {
    let g = &model.grid;
    let mut y = vec![0.0; g.unknowns()];
    for (j, i) in g.cell_positions() {
        y[g.n_index(j, i)] = if j + 2 < g.nz {
            0.3 * (-g.z_centre(j) / 1.5).exp()
        } else {
            0.0
        };
        y[g.t_index(j, i)] = 1.5;
    }
    y
}

/// The limit sees the inertial density: an emptied cell (n = 0) has the viscosity of a
/// cell holding the inertia floor eps, mu_dilute x factor(eps), not none; its weight
/// vanishes, so at rest its vertical velocity does not change (without the limit it falls
/// at -1, held only by the unlimited dilute viscosity once it moves). In the bed, where
/// n >> eps, the weight is 1 to (eps / n)^2: the rates at rest, which see no viscosity, are
/// those of the paper's model there.
#[test]
fn an_emptied_cell_keeps_the_floor_viscosity_and_has_no_weight() {
    let grid = Grid::new(3, 6, 3.0, 6.0);
    let paper = Model::new(grid.clone(), physics(&[]));
    let limited = Model::new(grid, physics(&["model.mean_free_path_limit=2.5"]));
    assert_eq!(limited.physics.mean_free_path_limit, Some(LIMIT));
    let g = &paper.grid;
    let y = emptied_top(&paper);
    let eps = limited.regularization.inertia;
    let tr = limited.transport(&limited.fields(&y));
    let bare = Closure::Jenkins.transport(0.0, 1.5, limited.physics.restitution);
    let top = g.cell(g.nz - 1, 1);
    let want = bare.mu * rarefaction_factor(eps, LIMIT);
    assert!(
        want > 0.0 && (tr[top].mu / want - 1.0).abs() < 1e-14,
        "{}",
        tr[top].mu
    );

    let (mut paper_rate, mut limited_rate) = (vec![0.0; y.len()], vec![0.0; y.len()]);
    paper.rhs(&y, &mut paper_rate);
    limited.rhs(&y, &mut limited_rate);
    for i in 0..g.nr {
        // between the two emptied rows
        let k = g.u_z_face_index(g.nz - 1, i);
        assert_eq!(paper_rate[k], -1.0);
        assert!(limited_rate[k].abs() < 1e-5, "{}", limited_rate[k]);
        // inside the bed: the weight is 1 to (eps / n)^2
        for gz in 1..g.nz - 2 {
            let k = g.u_z_face_index(gz, i);
            let n = y[g.n_index(gz, i)];
            let d = (limited_rate[k] - paper_rate[k]).abs();
            assert!(
                d < 2.0 * (eps / n).powi(2),
                "face ({gz}, {i}): {d}, eps / n {}",
                eps / n
            );
        }
    }
}

#[path = "common/run.rs"]
mod run;

/// The shipped rarefied cases: the model the run solves is the one their keys name, and
/// the summary says so. L is a F with F = N / ((2 / sqrt 3) pi R^2), computed here from
/// the case's numbers, L_z is 5 L, the walls take the contact theorem's density and the
/// losses are exact; the paper's case has none of these and no such line.
#[test]
fn the_rarefied_cases_solve_the_shipped_correction_and_say_so() {
    use vibrobed::model::{Losses, WallContact};
    let case = Case::load(Path::new("cases/paper-vb1.14-rarefied.toml"), &[]).unwrap();
    let (n, r) = (case.bed.particles, case.bed.radius);
    let layers = n / (2.0 / 3f64.sqrt() * std::f64::consts::PI * r * r);
    let p = case.physics();
    let l = p.mean_free_path_limit.expect("a limit");
    assert!((l - 2.2 * layers).abs() < 1e-12 && l > 1.0, "{l}");
    let lz = p.vertical_conduction_limit.expect("a vertical limit");
    assert!((lz - 5.0 * l).abs() < 1e-12, "{lz}");
    for p in [
        p,
        Case::load(Path::new("cases/paper-vb1.54-rarefied.toml"), &[])
            .unwrap()
            .physics(),
    ] {
        assert!((p.mean_free_path_limit.unwrap() - 2.2 * layers).abs() < 1e-12);
        assert!((p.vertical_conduction_limit.unwrap() - 11.0 * layers).abs() < 1e-12);
        assert_eq!(p.losses, Losses::Exact);
        assert_eq!(p.wall_contact, WallContact::ContactTheorem);
    }

    let dir = tempfile::tempdir().unwrap();
    let summary = run::run_case(
        "cases/paper-vb1.14-rarefied.toml",
        &dir.path().join("r.h5"),
        &run::sets(&["run.error_estimate=false"]),
    );
    let line = format!(
        "  model     rarefied-viscosity limit L = {l:.3}, exact inelastic losses, \
         contact-theorem walls, vertical-conduction limit L_z = {lz:.3}\n"
    );
    assert!(summary.contains(&line), "{summary}");
    let paper = run::run_case(
        "cases/paper-vb1.14.toml",
        &dir.path().join("p.h5"),
        &run::sets(&["run.error_estimate=false"]),
    );
    assert!(!paper.contains("  model     "), "{paper}");
}
