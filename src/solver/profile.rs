//! Where a run's time goes: counts and wall time of the pieces of the time loop, recorded
//! per run (each run owns its [`Recorder`]) and returned in its outcome.

use std::cell::Cell;
use std::rc::Rc;
use std::time::Instant;

/// The work of one integration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Profile {
    /// Right-hand side evaluations (f64; the Jacobian's dual evaluations not counted).
    pub rhs_evaluations: usize,
    /// Jacobian assemblies (coloured dual-number probing).
    pub jacobians: usize,
    pub jacobian_seconds: f64,
    /// Numeric LU factorizations, with the assembly of the iteration matrix.
    pub factorizations: usize,
    pub factor_seconds: f64,
    /// Symbolic LU analyses (the march's, and a Newton finish's when it cannot take the
    /// march's).
    pub symbolic_analyses: usize,
    /// Triangular solves with the factors.
    pub solves: usize,
    pub solve_seconds: f64,
    /// Wall time inside the integrator's steps (all of the above and its own work).
    pub step_seconds: f64,
    /// Wall time in the observer (output file, progress bar).
    pub observer_seconds: f64,
    /// Wall time in the tries of a Newton finish (their Jacobians and factorizations are
    /// counted above).
    pub newton_finish_seconds: f64,
}

impl Profile {
    /// The breakdown as one line of text, e.g. for `vibrobed run --profile`.
    pub fn breakdown(&self, wall_seconds: f64) -> String {
        format!(
            "run wall {:.3} s, BDF steps {:.3} s (Jacobians {} in {:.3} s, LU factorizations {} in {:.3} s, {} solves in {:.3} s), observer {:.3} s, Newton finish {:.3} s, {} rhs evaluations",
            wall_seconds,
            self.step_seconds,
            self.jacobians,
            self.jacobian_seconds,
            self.factorizations,
            self.factor_seconds,
            self.solves,
            self.solve_seconds,
            self.observer_seconds,
            self.newton_finish_seconds,
            self.rhs_evaluations
        )
    }
}

/// A run's profile while it is recorded: shared by the equations, the linear solver and
/// the time loop of one run (one thread).
#[derive(Clone, Debug, Default)]
pub struct Recorder(Rc<Cell<Profile>>);

impl Recorder {
    /// Change the profile.
    pub fn update(&self, f: impl FnOnce(&mut Profile)) {
        let mut p = self.0.get();
        f(&mut p);
        self.0.set(p);
    }

    /// Add the wall time since `since` with `f` (which also counts what it likes).
    pub fn timed(&self, since: Instant, f: impl FnOnce(&mut Profile, f64)) {
        let seconds = since.elapsed().as_secs_f64();
        self.update(|p| f(p, seconds));
    }

    /// The profile so far.
    pub fn get(&self) -> Profile {
        self.0.get()
    }
}
