//! The paper's Fig. 9 case: conservation of N through a run with rolls, and the roll's
//! sense (up at the axis, down at the sidewall).

use std::path::Path;
use vibrobed::diagnostics;
use vibrobed::discretization::balances::Model;
use vibrobed::model::case::Case;
use vibrobed::run::{self, initial};
use vibrobed::solver::march::{Observer, StepInfo, integrate};

/// Tracks the particle number after every step.
struct MassTracker<'a> {
    model: &'a Model,
    initial: f64,
    worst: f64,
}

impl Observer for MassTracker<'_> {
    fn step(&mut self, _info: &StepInfo, y: &[f64]) -> anyhow::Result<()> {
        let drift = (self.model.particles(y) / self.initial - 1.0).abs();
        self.worst = self.worst.max(drift);
        Ok(())
    }
}

fn paper_case() -> Case {
    Case::load(Path::new("cases/paper-vb1.14.toml"), &[]).expect("case")
}

#[test]
fn paper_vb114_conserves_mass_and_convects_one_roll() {
    conserves_mass_and_convects_one_roll(paper_case());
}

#[test]
fn paper_vb114_with_garzo_dufty_convects_one_roll() {
    let sets = ["model.closure=garzo-dufty".to_string()];
    conserves_mass_and_convects_one_roll(
        Case::load(Path::new("cases/paper-vb1.14.toml"), &sets).expect("case"),
    );
}

fn conserves_mass_and_convects_one_roll(case: Case) {
    let model = run::model_of(&case);
    let (y0, t0) = run::initial_state(&case, &model).expect("initial column");
    // the initial column holds exactly N
    assert!((model.particles(&y0) / case.bed.particles - 1.0).abs() < 1e-12);
    let mut tracker = MassTracker {
        model: &model,
        initial: model.particles(&y0),
        worst: 0.0,
    };
    let out = integrate(&model, y0, t0, &run::settings(&case), &mut tracker);
    assert!(out.converged(), "{:?}", out.failure);
    assert!(out.residual < case.run.steady_tol);
    eprintln!("mass drift {:.2e} over {} steps", tracker.worst, out.steps);
    assert!(tracker.worst < 1e-10, "N drifted by {:e}", tracker.worst);

    // one roll: up near the axis, down near the sidewall, at low altitude
    let g = &model.grid;
    let f = diagnostics::field_set(&model, &out.y);
    let low = (0..g.nz).filter(|&j| g.z_centre(j) < 8.0);
    for j in low {
        let (axis, wall) = (f.u_z[[j, 0]], f.u_z[[j, g.nr - 1]]);
        if j > 0 {
            assert!(axis > 0.0, "u_z at the axis, z = {}: {axis}", g.z_centre(j));
            assert!(wall < 0.0, "u_z at the wall, z = {}: {wall}", g.z_centre(j));
        }
    }
    let roll = diagnostics::roll(&model, &out.y);
    assert!(roll.psi > 0.0, "stream function {}", roll.psi);
    assert!(roll.eye_r > 0.5 * g.radius, "eye at r = {}", roll.eye_r);
    assert!(roll.eye_z < 0.5 * g.height, "eye at z = {}", roll.eye_z);
    // mean speeds a few percent of the thermal speed
    let ratio = diagnostics::max_speed_ratio(&model, &out.y);
    assert!(ratio > 1e-3 && ratio < 0.5, "max |u| / sqrt(T) = {ratio}");
}

/// The column initial state on the full grid is radially uniform and at rest exactly.
#[test]
fn column_initial_state_is_uniform_and_at_rest() {
    let case = paper_case();
    let model = run::model_of(&case);
    let (y0, _) = run::initial_state(&case, &model).expect("initial column");
    let g = &model.grid;
    assert!(y0[2 * g.cells()..].iter().all(|&u| u == 0.0));
    for j in 0..g.nz {
        for i in 1..g.nr {
            assert_eq!(y0[g.n_index(j, i)], y0[g.n_index(j, 0)]);
        }
    }
    let col = initial::column_model(&model);
    assert_eq!(col.grid.nr, 1);
    assert_eq!(col.physics.restitution_wall, 1.0);
}

/// The paper's trend (its Figs 9-10, 13): a larger base amplitude weakens the roll's
/// angular velocity and lifts its eye; the roll keeps its sense.
#[test]
fn larger_amplitude_weakens_the_roll_and_lifts_the_eye() {
    let roll_at = |vb: f64| {
        let case = Case::load(
            Path::new("cases/paper-vb1.14.toml"),
            &[format!("drive.vb={vb}")],
        )
        .unwrap();
        let model = run::model_of(&case);
        let (y0, t0) = run::initial_state(&case, &model).unwrap();
        let out = integrate(
            &model,
            y0,
            t0,
            &run::settings(&case),
            &mut vibrobed::solver::march::Silent,
        );
        assert!(out.converged(), "Vb = {vb}: {:?}", out.failure);
        diagnostics::roll(&model, &out.y)
    };
    let (low, high) = (roll_at(1.14), roll_at(1.54));
    eprintln!("Vb 1.14: {low:?}\nVb 1.54: {high:?}");
    assert!(
        low.omega > 0.0 && high.omega > 0.0,
        "the usual sense has Omega* > 0"
    );
    assert!(
        high.omega < low.omega,
        "Omega* {} at 1.54 vs {} at 1.14",
        high.omega,
        low.omega
    );
    assert!(
        high.eye_z > low.eye_z,
        "eye at z = {} vs {}",
        high.eye_z,
        low.eye_z
    );
}

/// The paper's tests of what drives the roll (section 5.2): with elastic particles (e = 1)
/// or an elastic base (eb = 1) and the dissipative sidewall unchanged, the bed still
/// convects, with the usual sense.
#[test]
fn elastic_particles_or_base_still_convect() {
    for file in ["cases/paper-e1.toml", "cases/paper-eb1.toml"] {
        conserves_mass_and_convects_one_roll(Case::load(Path::new(file), &[]).expect(file));
    }
}
