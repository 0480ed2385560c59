//! The rarefied-viscosity limit in the discrete model (docs/model.md#rarefied-viscosity):
//! where it is evaluated, what it does to a cell the bed has emptied, and its exact
//! Jacobian. The factor itself is checked in closed form by the closure's unit tests
//! (`src/model/closure/mod.rs`), and the limited model's order of accuracy by
//! `tests/manufactured.rs`.

use vibrobed::discretization::balances::Model;
use vibrobed::discretization::grid::Grid;
use vibrobed::discretization::jacobian::{jvp, probe_state, sparsity_pattern};
use vibrobed::model::Physics;
use vibrobed::model::closure::{Closure, rarefaction_factor};

const LIMIT: f64 = 2.5;

fn physics(closure: Closure, limit: Option<f64>) -> Physics {
    Physics {
        closure,
        restitution: 0.9,
        restitution_base: 0.85,
        restitution_wall: 0.7,
        vb: 1.2,
        flux_factor: 1.0,
        particles: 700.0,
        mean_free_path_limit: limit,
    }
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
    let paper = Model::new(grid.clone(), physics(Closure::Jenkins, None));
    let limited = Model::new(grid, physics(Closure::Jenkins, Some(LIMIT)));
    let g = &paper.grid;
    let y = emptied_top(&paper);
    let eps = limited.regularization.inertia;
    let tr = limited.transport(&limited.fields(&y));
    let bare = Closure::Jenkins.transport(0.0, 1.5, 0.9);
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

/// The limited model's Jacobian: its sparsity pattern is what column-by-column probing
/// finds (the limit is pointwise, so the stencil does not grow), and the dual-number
/// directional derivative agrees with central differences, both closures.
#[test]
fn limited_jacobian_is_exact_with_the_same_stencil() {
    for closure in [Closure::Jenkins, Closure::GarzoDufty] {
        let grid = Grid::new(5, 6, 3.0, 4.0);
        let model = Model::new(grid.clone(), physics(closure, Some(LIMIT)));
        let paper = Model::new(grid, physics(closure, None));
        let pattern = sparsity_pattern(&model);
        assert_eq!(pattern, sparsity_pattern(&paper), "{closure:?}");
        let x = probe_state(&model);
        let nu = x.len();
        let mut brute = Vec::new();
        let (mut v, mut out) = (vec![0.0; nu], vec![0.0; nu]);
        for col in 0..nu {
            v[col] = 1.0;
            jvp(&model, &x, &v, &mut out);
            v[col] = 0.0;
            brute.extend((0..nu).filter(|&r| out[r] != 0.0).map(|r| (r, col)));
        }
        brute.sort_unstable_by_key(|&(r, c)| (c, r));
        assert_eq!(pattern, brute, "{closure:?}");

        let v: Vec<f64> = (0..nu)
            .map(|k| (k as f64 * 0.37).sin() * x[k].abs().max(0.05))
            .collect();
        let mut d = vec![0.0; nu];
        jvp(&model, &x, &v, &mut d);
        let h = 1e-6;
        let shifted = |s: f64| -> Vec<f64> {
            let y: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + s * h * b).collect();
            let mut f = vec![0.0; nu];
            model.rhs(&y, &mut f);
            f
        };
        let (fp, fm) = (shifted(1.0), shifted(-1.0));
        for k in 0..nu {
            let fd = (fp[k] - fm[k]) / (2.0 * h);
            assert!(
                (d[k] - fd).abs() <= 1e-5 * (1.0 + fd.abs()),
                "{closure:?} row {k}: {} vs {fd}",
                d[k]
            );
        }
    }
}
