//! The steady state solved directly: Newton's method on the discrete steady equations
//! f(y) = 0, with the same right-hand side and the same exact (dual-number) Jacobian as
//! the time march, as a baseline for `vibrobed run --method newton`.
//!
//! f(y) = 0 alone is singular: the continuity rows are conservative, so
//! sum_i V_i f_{n,i} = 0 identically (V_i the cell volume over 2 pi), the Jacobian has that
//! left null vector, and the particle number is not fixed by f = 0 (the time march fixes it
//! by conserving the initial one). Here the continuity row of the first cell (j, i) = (0, 0)
//! is replaced by the mass constraint
//!
//!   F_0(y) = (2 pi sum_cells V n - N) / (2 pi V_0) = 0,
//!
//! divided by V_0 like the finite-volume row it replaces; its Jacobian row is dense over
//! the density unknowns, with entries V_i / V_0. The dropped row is implied by the others:
//! f_{n,0} = -sum_{i != 0} V_i f_{n,i} / V_0, so F = 0 is f = 0 at N particles.
//!
//! The dense row is not factorized: it would couple every density unknown in the LU and
//! ruin its fill. The Jacobian of F is a bordered matrix, J_F = A + e_0 d^T, where A is the
//! Jacobian of f with row 0 replaced by the unit row e_0^T (the stencil's pattern, as sparse
//! as the time march's iteration matrix) and d = c - e_0 the rest of the constraint row c.
//! Each factorization of A also solves A u = e_0 once; then J_F x = b is, by the
//! Sherman-Morrison formula,
//!
//! ```text
//! x = A^-1 b - u (d . A^-1 b) / (1 + d . u)
//! ```
//!
//! A is regular when the steady state's change with the particle number moves n_0, as it
//! does at the densest cell of the bed.
//!
//! Each iteration assembles the sparse Jacobian of f at the iterate, one dual-number JVP per
//! colour of the DSATUR column colouring of the stencil pattern that the time march uses
//! ([`ColouredJacobian`]; the constraint's unit row is written once and left alone),
//! factorizes A with faer's supernodal sparse LU (symbolic analysis once, the
//! columns ordered as the march's, [`ColumnOrder::for_grid`]; A has the march's pattern,
//! so a Newton finish takes the march's own symbolic LU, and a run's tries share one
//! [`Structure`]: at 10 x 36 the symbolic analysis had been 7% of the whole job) and takes
//! the Newton step with a backtracking line search on the scaled residual: halve the step
//! until the residual decreases, at most [`MAX_HALVINGS`] times, rejecting steps that leave
//! the physical states ([`check_state`]).

use crate::discretization::balances::Model;
use crate::discretization::colouring::{ColouredJacobian, compress_columns};
use crate::solver::linear_solver::LuHandle;
use crate::solver::ordering::ColumnOrder;
use crate::solver::shared::SharedAnalyses;
use crate::solver::sparse_lu::{NumericLu, SymbolicLu};
use crate::solver::steady::{check_state, weighted_residual};
use faer::MatMut;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use std::f64::consts::PI;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Most halvings of a Newton step before the line search gives up.
pub const MAX_HALVINGS: usize = 10;

/// A factorization is used again for the next step (a chord step) while the last full step
/// cut the merit by at least this factor; a chord step that does worse is redone with a
/// fresh Jacobian.
pub const REUSE_CONTRACTION: f64 = 0.5;

/// Relative error of the particle number below which the mass constraint counts as held.
pub const MASS_TOL: f64 = 1e-12;

/// Sufficient decrease of the line search: accept a step length `lambda` when the merit
/// falls to at most (1 - ARMIJO lambda) of its value.
const ARMIJO: f64 = 1e-4;

/// Settings of one Newton solve.
#[derive(Clone, Debug)]
pub struct NewtonOptions {
    /// Converged when `Model::scaled_residual` of f falls below this (and the particle
    /// number holds to [`MASS_TOL`]).
    pub tol: f64,
    /// Most Newton iterations (Jacobians) before the solve stops as failed.
    pub max_iterations: usize,
    /// The particle number N the steady state holds.
    pub particles: f64,
    /// Give up when an accepted step cuts the merit by less than this factor (1: never):
    /// a Newton finish that must be damped is not near its solution, and the march is
    /// the cheaper way on.
    pub min_contraction: f64,
    /// Stop (failed, "cancelled") before the next iteration once this is set: a solve
    /// alongside the march that the march no longer needs.
    pub cancel: Option<Arc<AtomicBool>>,
}

impl NewtonOptions {
    /// Tolerance 1e-8 (the default `run.steady_tol`), at most 50 iterations.
    pub fn new(particles: f64) -> Self {
        Self {
            tol: 1e-8,
            max_iterations: 50,
            particles,
            min_contraction: 1.0,
            cancel: None,
        }
    }
}

/// The end of a Newton solve.
#[derive(Clone, Debug)]
pub struct NewtonOutcome {
    /// The last accepted iterate (the steady state when converged).
    pub y: Vec<f64>,
    /// `Model::scaled_residual` of f at `y`.
    pub residual: f64,
    /// Newton steps taken (accepted).
    pub iterations: usize,
    /// Jacobian assemblies.
    pub jacobians: usize,
    /// Numeric LU factorizations.
    pub factorizations: usize,
    pub wall_seconds: f64,
    /// `None` when converged; otherwise why the solve stopped.
    pub failure: Option<String>,
}

impl NewtonOutcome {
    pub fn converged(&self) -> bool {
        self.failure.is_none()
    }

    /// No iteration taken: `y0`, stopped for `why`.
    pub fn failed(y0: &[f64], why: String) -> Self {
        NewtonOutcome {
            failure: Some(why),
            ..Self::unstarted(y0)
        }
    }

    /// No iteration taken yet, at `y0`.
    fn unstarted(y0: &[f64]) -> Self {
        NewtonOutcome {
            y: y0.to_vec(),
            residual: f64::NAN,
            iterations: 0,
            jacobians: 0,
            factorizations: 0,
            wall_seconds: 0.0,
            failure: None,
        }
    }
}

/// What the constrained system's Jacobian needs of the grid and the stencil alone: its
/// pattern, its colouring and its symbolic LU. A run's Newton tries share one, and the
/// symbolic LU can be the march's own (the same pattern, [`Structure::new`]).
pub struct Structure {
    /// The continuity row replaced by the mass constraint.
    row: usize,
    /// The coloured assembly of J_f, row `row` left out.
    jacobian: ColouredJacobian,
    /// Pattern of A in compressed columns: that of J_f (row `row` holds only its diagonal
    /// entry, the others are stored zeros).
    symbolic: SymbolicSparseColMat<usize>,
    /// The position of A's entry (row, row) among the pattern's.
    unit: usize,
    /// The border: d = c - e_row over the unknowns (the constraint row without its diagonal).
    border: Vec<f64>,
    lu: Arc<SymbolicLu>,
    /// Whether `lu` was not analysed here: the one [`Structure::new`] was given, or one
    /// another solver analysed ([`Structure::sharing`]).
    pub shared: bool,
}

impl Structure {
    /// The structure of `model`'s constrained Jacobian; its symbolic LU is `lu` when
    /// `lu` gives one for its pattern (the march's, [`LuHandle::symbolic_for`]), else
    /// computed here in the march's column order.
    pub fn new(model: &Model, lu: Option<&LuHandle>) -> Result<Self, String> {
        Self::build(model, lu, None)
    }

    /// The structure with its symbolic LU and colouring taken from `shared` (or analysed
    /// there, for the run's other solvers).
    pub fn sharing(model: &Model, shared: &SharedAnalyses) -> Result<Self, String> {
        Self::build(model, None, Some(shared))
    }

    fn build(
        model: &Model,
        lu: Option<&LuHandle>,
        shared: Option<&SharedAnalyses>,
    ) -> Result<Self, String> {
        let g = &model.grid;
        let n = g.unknowns();
        let cells = g.cells();
        let row = g.n_index(0, 0);
        let mut pattern: Vec<(usize, usize)> = model.sparsity().to_vec();
        pattern.push((row, row));
        let mut border = vec![0.0; n];
        for (c, b) in border.iter_mut().enumerate().take(cells) {
            *b = g.volume(c / g.nr, c % g.nr) / g.volume(0, 0);
        }
        border[row] = 0.0;
        pattern.sort_unstable_by_key(|&(r, c)| (c, r));
        pattern.dedup();
        let (col_ptr, row_idx) = compress_columns(n, &pattern);
        let given = lu.and_then(|h| h.symbolic_for(&col_ptr, &row_idx));
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let failed = |e| format!("symbolic LU of the Jacobian pattern failed: {e:?}");
        let (lu, shared_lu) = match (given, shared) {
            (Some(lu), _) => (lu, true),
            (None, Some(sh)) => {
                let (lu, analysed) = sh.symbolic_lu(symbolic.as_ref()).map_err(failed)?;
                (lu, !analysed)
            }
            (None, None) => {
                let lu = ColumnOrder::for_grid(g)
                    .symbolic_lu(symbolic.as_ref())
                    .map_err(failed)?;
                (Arc::new(lu), false)
            }
        };
        let (col_ptr, row_idx) = (symbolic.col_ptr(), symbolic.row_idx());
        let jacobian = match shared {
            Some(sh) => ColouredJacobian::with_classes(
                col_ptr,
                row_idx,
                Some(row),
                &sh.colours(col_ptr, row_idx),
            ),
            None => ColouredJacobian::new(col_ptr, row_idx, Some(row)),
        };
        let unit = pattern
            .iter()
            .position(|&rc| rc == (row, row))
            .expect("the unit entry is in the pattern");
        Ok(Self {
            row,
            jacobian,
            symbolic,
            unit,
            border,
            lu,
            shared: shared_lu,
        })
    }
}

/// The constrained steady system F(y) = 0 and its sparse Jacobian.
struct SteadySystem<'a> {
    model: &'a Model,
    particles: f64,
    structure: &'a Structure,
    /// The values of A: J_f with the unit row in row `row`.
    values: Vec<f64>,
    /// u = A^-1 e_row of the current factorization.
    u: Vec<f64>,
    /// 1 + d . u of the current factorization.
    pivot: f64,
    numeric: NumericLu,
}

impl<'a> SteadySystem<'a> {
    fn new(model: &'a Model, particles: f64, structure: &'a Structure) -> Self {
        let n = model.grid.unknowns();
        // the unit row, which the assembly leaves as it is
        let mut values = vec![0.0; structure.symbolic.row_idx().len()];
        values[structure.unit] = 1.0;
        Self {
            model,
            particles,
            structure,
            values,
            u: vec![0.0; n],
            pivot: 1.0,
            numeric: structure.lu.numeric(),
        }
    }

    /// Relative error of the particle number.
    fn mass_error(&self, y: &[f64]) -> f64 {
        (self.model.particles(y) - self.particles).abs() / self.particles
    }

    /// The constraint row's value: (2 pi sum V n - N) / (2 pi V_0).
    fn constraint(&self, y: &[f64]) -> f64 {
        (self.model.particles(y) - self.particles) / (2.0 * PI * self.model.grid.volume(0, 0))
    }

    /// Assemble A at `y` into `values`: J_f with the unit row in row `row`.
    fn assemble(&mut self, y: &[f64]) {
        self.structure
            .jacobian
            .assemble(self.model, y, &mut self.values);
    }

    /// Factorize the assembled A, and solve A u = e_row for the border.
    fn factorize(&mut self) -> Result<(), String> {
        let a = SparseColMatRef::new(self.structure.symbolic.as_ref(), &self.values);
        self.structure
            .lu
            .factorize(&mut self.numeric, a)
            .map_err(|e| format!("the Jacobian is singular (sparse LU: {e:?})"))?;
        let mut u = std::mem::take(&mut self.u);
        u.fill(0.0);
        u[self.structure.row] = 1.0;
        self.solve_a(&mut u);
        self.pivot = 1.0 + dot(&self.structure.border, &u);
        self.u = u;
        if !(self.pivot.is_finite() && self.pivot.abs() > 1e-12) {
            return Err(format!(
                "the Jacobian with the mass constraint is singular (border pivot {:.3e})",
                self.pivot
            ));
        }
        Ok(())
    }

    /// Overwrite `b` with A^-1 b.
    fn solve_a(&mut self, b: &mut [f64]) {
        let n = b.len();
        self.structure.lu.solve_in_place(
            &mut self.numeric,
            MatMut::from_column_major_slice_mut(b, n, 1),
            false,
        );
    }

    /// Overwrite `b` with J_F^-1 b (the bordered solve) with the current factorization.
    fn solve(&mut self, b: &mut [f64]) -> Result<(), String> {
        self.solve_a(b);
        let s = dot(&self.structure.border, b) / self.pivot;
        for (x, u) in b.iter_mut().zip(&self.u) {
            *x -= s * u;
        }
        if let Some(k) = b.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "the Jacobian is numerically singular: the Newton step is not finite (unknown {k})"
            ));
        }
        Ok(())
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A state's residual and merit.
struct Eval {
    f: Vec<f64>,
    residual: f64,
    mass_error: f64,
    /// The scales and masses of the steady measure at this state.
    scales: Vec<f64>,
    masses: Vec<f64>,
}

impl Eval {
    fn new(sys: &SteadySystem, y: &[f64]) -> Self {
        let mut f = vec![0.0; y.len()];
        sys.model.rhs(y, &mut f);
        let (scales, masses) = (sys.model.scales(y), sys.model.masses(y));
        Self {
            residual: weighted_residual(&scales, &masses, &f),
            f,
            mass_error: sys.mass_error(y),
            scales,
            masses,
        }
    }
    /// The line search's merit: the scaled residual of f and the relative mass error.
    fn merit(&self) -> f64 {
        self.residual.hypot(self.mass_error)
    }
    /// The merit of another state with this state's weights. The scaled residual's own
    /// weights move with the state (a density's scale is the density), so that a Newton
    /// step, which lowers every fixed weighting of |F| at first, may raise it through
    /// cells of almost no mass whose density it changes by orders of magnitude; the line
    /// search judges steps with the weights frozen at the iterate.
    fn frozen_merit(&self, other: &Eval) -> f64 {
        weighted_residual(&self.scales, &self.masses, &other.f).hypot(other.mass_error)
    }
}

/// Solve f(y) = 0 holding `opts.particles` by Newton's method from `y0`.
pub fn solve_steady(model: &Model, y0: &[f64], opts: &NewtonOptions) -> NewtonOutcome {
    solve_steady_with(model, y0, opts, None)
}

/// [`solve_steady`] with the structure of the Jacobian given (built here if `None`).
pub fn solve_steady_with(
    model: &Model,
    y0: &[f64],
    opts: &NewtonOptions,
    structure: Option<&Structure>,
) -> NewtonOutcome {
    let start = Instant::now();
    let mut out = NewtonOutcome::unstarted(y0);
    let finish = |mut out: NewtonOutcome, failure: Option<String>| {
        out.failure = failure;
        out.wall_seconds = start.elapsed().as_secs_f64();
        out
    };
    let n = model.grid.unknowns();
    if y0.len() != n {
        let msg = format!("the initial state has {} unknowns, the grid {n}", y0.len());
        return finish(out, Some(msg));
    }
    if !(opts.particles.is_finite() && opts.particles > 0.0) {
        let msg = format!("particles = {} is not a positive number", opts.particles);
        return finish(out, Some(msg));
    }
    if let Some(f) = check_state(model, y0, 0.0) {
        return finish(out, Some(format!("the initial state is not physical: {f}")));
    }
    let built;
    let structure = match structure {
        Some(s) => s,
        None => match Structure::new(model, None) {
            Ok(s) => {
                built = s;
                &built
            }
            Err(e) => return finish(out, Some(e)),
        },
    };
    let mut sys = SteadySystem::new(model, opts.particles, structure);
    let mut y = y0.to_vec();
    let mut eval = Eval::new(&sys, &y);
    let mut step = vec![0.0; n];
    // whether the next step uses the current factorization again (a chord step)
    let mut reuse = false;
    loop {
        out.residual = eval.residual;
        if !eval.residual.is_finite() {
            out.y = y;
            let msg = "the residual is not finite at the initial state".to_string();
            return finish(out, Some(msg));
        }
        if eval.residual < opts.tol && eval.mass_error <= MASS_TOL {
            out.y = y;
            return finish(out, None);
        }
        if opts
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            out.y = y;
            let msg = format!("cancelled after {} iterations", out.iterations);
            return finish(out, Some(msg));
        }
        if out.iterations >= opts.max_iterations {
            let msg = format!(
                "iteration limit: {} Newton iterations left the residual at {:.3e} (tol {:.1e}), \
                 particle number off by {:.1e} relative",
                out.iterations, eval.residual, opts.tol, eval.mass_error
            );
            out.y = y;
            return finish(out, Some(msg));
        }
        let chord = reuse;
        if !chord {
            sys.assemble(&y);
            out.jacobians += 1;
            out.factorizations += 1;
            if let Err(e) = sys.factorize() {
                out.y = y;
                let msg = format!("Newton iteration {}: {e}", out.iterations + 1);
                return finish(out, Some(msg));
            }
        }
        // -F(y): f with the constraint in the replaced row
        for (s, f) in step.iter_mut().zip(&eval.f) {
            *s = -f;
        }
        step[sys.structure.row] = -sys.constraint(&y);
        if let Err(e) = sys.solve(&mut step) {
            out.y = y;
            let msg = format!("Newton iteration {}: {e}", out.iterations + 1);
            return finish(out, Some(msg));
        }
        // backtracking on the merit, inside the physical states
        let merit = eval.merit();
        let mut lambda = 1.0;
        let mut accepted = None;
        let mut last_rejection = String::new();
        for _ in 0..=MAX_HALVINGS {
            let trial: Vec<f64> = y.iter().zip(&step).map(|(a, d)| a + lambda * d).collect();
            if let Some(f) = check_state(model, &trial, 0.0) {
                last_rejection = format!("not physical ({f})");
            } else {
                let e = Eval::new(&sys, &trial);
                let m = eval.frozen_merit(&e);
                if m.is_finite() && e.merit().is_finite() && m <= (1.0 - ARMIJO * lambda) * merit {
                    accepted = Some((trial, e));
                    break;
                }
                last_rejection = format!(
                    "residual {:.3e}, mass error {:.1e}, against {:.3e}, {:.1e}",
                    e.residual, e.mass_error, eval.residual, eval.mass_error
                );
            }
            lambda *= 0.5;
        }
        // a chord step must do as well as the step that earned it, else it is redone with
        // a fresh Jacobian at the same iterate
        let contraction = accepted.as_ref().map(|(_, e)| e.merit() / merit);
        let good = |c: Option<f64>| c.is_some_and(|c| lambda == 1.0 && c <= REUSE_CONTRACTION);
        if chord && !good(contraction) {
            reuse = false;
            continue;
        }
        reuse = good(contraction);
        match accepted {
            Some((trial, e)) => {
                y = trial;
                eval = e;
                out.iterations += 1;
                let c = contraction.unwrap_or(1.0);
                if !chord && c > opts.min_contraction {
                    out.residual = eval.residual;
                    out.y = y;
                    let msg = format!(
                        "Newton iteration {}: the merit fell only by a factor {c:.2} (step length {lambda}); not near the solution",
                        out.iterations
                    );
                    return finish(out, Some(msg));
                }
            }
            None => {
                let msg = format!(
                    "Newton iteration {}: no decrease of the residual {:.3e} (tol {:.1e}) along \
                     the Newton step down to {MAX_HALVINGS} halvings; at step length 2^-{MAX_HALVINGS}: \
                     {last_rejection}",
                    out.iterations + 1,
                    eval.residual,
                    opts.tol
                );
                out.y = y;
                return finish(out, Some(msg));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::grid::Grid;
    use crate::discretization::jacobian::{jvp, probe_state};
    use crate::model::Physics;
    use crate::model::closure::Closure;

    fn model() -> Model {
        let physics = Physics {
            closure: Closure::GarzoDufty,
            restitution_base: 0.8,
            ..Physics::for_tests()
        };
        Model::new(Grid::new(5, 6, 3.0, 4.0), physics)
    }

    /// The premise: the continuity rows weighted by the cell volumes sum to zero, on a
    /// uniform and on a stretched grid (the particle number's rate, 2 pi sum V dn/dt, is
    /// zero to round-off).
    #[test]
    fn volume_weighted_continuity_rows_cancel() {
        let stretched = Model::new(Grid::stretched(5, 6, 3.0, 4.0, 0.4, 5.0), model().physics);
        for model in [model(), stretched] {
            let g = &model.grid;
            let y = probe_state(&model);
            let mut f = vec![0.0; y.len()];
            model.rhs(&y, &mut f);
            let (mut sum, mut size) = (0.0, 0.0);
            for j in 0..g.nz {
                for i in 0..g.nr {
                    let term = g.volume(j, i) * f[g.n_index(j, i)];
                    sum += term;
                    size += term.abs();
                }
            }
            assert!(size > 0.0);
            assert!(sum.abs() < 1e-14 * size, "{sum:e} of {size:e}");
        }
    }

    /// The coloured assembly is the dual-number Jacobian with the unit row in row 0, and
    /// the bordered solve inverts the Jacobian with the dense mass row: J_F x = b, J_F v
    /// computed independently from a JVP with row 0 replaced by the constraint's gradient.
    #[test]
    fn bordered_solve_inverts_the_jacobian_with_the_mass_row() {
        let model = model();
        let g = &model.grid;
        let y = probe_state(&model);
        let structure = Structure::new(&model, None).expect("structure");
        let mut sys = SteadySystem::new(&model, 1.0, &structure);
        sys.assemble(&y);
        let n = y.len();
        let row = structure.row;
        let j_f = |v: &[f64]| {
            let mut out = vec![0.0; n];
            jvp(&model, &y, v, &mut out);
            out[row] = (0..g.cells())
                .map(|c| g.volume(c / g.nr, c % g.nr) / g.volume(0, 0) * v[c])
                .sum();
            out
        };
        // the assembled A: J_f off row 0, the unit row in row 0
        let v: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
        let mut av = vec![0.0; n];
        let (col_ptr, row_idx) = (structure.symbolic.col_ptr(), structure.symbolic.row_idx());
        for c in 0..n {
            for p in col_ptr[c]..col_ptr[c + 1] {
                av[row_idx[p]] += sys.values[p] * v[c];
            }
        }
        let mut exact = j_f(&v);
        exact[row] = v[row];
        for k in 0..n {
            assert!(
                (av[k] - exact[k]).abs() <= 1e-12 * (1.0 + exact[k].abs()),
                "A row {k}: {} vs {}",
                av[k],
                exact[k]
            );
        }
        // the bordered solve
        sys.factorize().expect("regular");
        let b: Vec<f64> = (0..n).map(|k| (k as f64 * 0.91).cos()).collect();
        let mut x = b.clone();
        sys.solve(&mut x).expect("solve");
        let back = j_f(&x);
        let size = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..n {
            assert!(
                (back[k] - b[k]).abs() <= 1e-9 * size,
                "J_F x - b in row {k}: {} vs {}",
                back[k],
                b[k]
            );
        }
    }
}
