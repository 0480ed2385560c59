//! Sparse LU for the BDF iteration matrix, always with faer's supernodal factorization.
//!
//! diffsol's `FaerSparseLU` takes faer's default choice between the simplicial and the
//! supernodal numeric LU. On our grids faer picks the simplicial one, which measured 4.5
//! times slower at 12 x 24 and 15 times slower at 48 x 96 than the supernodal one (see
//! `benches/solver.rs`), and factorizations are most of a run's time. This is the same
//! solver with the supernodal factorization forced, driven through
//! [`crate::solver::sparse_lu`] so that its columns can be ordered by geometric nested
//! dissection ([`ColumnOrder`]; the march orders by [`ColumnOrder::for_grid`]). It
//! implements `diffsol-la`'s `LinearSolver`, which diffsol lifts to its own solver trait.
//!
//! A factorization is kept while it serves. diffsol asks for a new iteration matrix
//! I - c J whenever the step size changes by more than 30%; when only c changed (the same
//! J, c within a factor [`REUSE_RATIO`] of the factorized c0), the solver keeps the factors
//! of I - c0 J and scales their solution by 2 / (1 + c / c0), as CVODE does between its
//! setups. The Newton iteration of the step then contracts a little slower, and diffsol
//! refreshes J (and so this solver the factors) if it stops converging. On the Fig. 9 case
//! this took the march from 16 factorizations to 6.

use crate::solver::ordering::ColumnOrder;
use crate::solver::profile::Recorder;
use crate::solver::shared::SharedAnalyses;
use crate::solver::sparse_lu::{NumericLu, SymbolicLu};
use diffsol::{FaerContext, FaerSparseMat, FaerVec, Matrix, MatrixCommon};
use diffsol_la::LinearOp;
use diffsol_la::error::{LaError, LinearSolverError};
use diffsol_la::linear_solver::LinearSolver;
use faer::reborrow::{Reborrow, ReborrowMut};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

struct Factors {
    /// The iteration matrix diffsol asked for last, I - c J.
    a: FaerSparseMat<f64>,
    /// The values of the matrix `numeric` factors, I - c0 J (the pattern of `a`).
    factored: Vec<f64>,
    /// Whether each stored entry of `a` is on the diagonal.
    diagonal: Vec<bool>,
    /// The scale of a solve by the factors of I - c0 J for the matrix I - c J with the same
    /// J: 2 / (1 + c / c0), 1 when `a` itself is factorized (see [`reuse`]).
    gamma: f64,
    symbolic: Arc<SymbolicLu>,
    /// The numeric factors of `a` and their scratch: `None` once released
    /// ([`LuHandle::release`]), until the next solve factorizes `a` again.
    numeric: Option<NumericLu>,
}

impl Factors {
    /// Factorize `a` into `numeric`, recorded in `profile`.
    fn factorize(&mut self, profile: &Recorder) {
        let start = Instant::now();
        let numeric = self.numeric.get_or_insert_with(|| self.symbolic.numeric());
        self.symbolic
            .factorize(numeric, self.a.inner()[0].rb())
            .expect("numeric LU");
        self.factored.clear();
        self.factored.extend_from_slice(self.a.inner()[0].val());
        self.gamma = 1.0;
        profile.timed(start, |p, s| {
            p.factorizations += 1;
            p.factor_seconds += s;
        });
    }
}

/// Sparse LU with the supernodal numeric factorization (faer), for `diffsol::Bdf`, its
/// columns in a [`ColumnOrder`] (COLAMD by default). It records its factorizations and
/// solves in its run's profile.
#[derive(Default)]
pub struct SupernodalLu {
    factors: Rc<RefCell<Option<Factors>>>,
    order: ColumnOrder,
    /// The symbolic LU shared with the run's other solvers ([`SupernodalLu::sharing`]).
    shared: Option<Arc<SharedAnalyses>>,
    profile: Recorder,
}

/// A handle on a [`SupernodalLu`] that diffsol owns: [`LuHandle::release`] frees its
/// numeric factors (most of its memory) while something else needs the memory, e.g. the
/// Newton finish's own factorization; the next solve factorizes the same matrix again.
#[derive(Clone)]
pub struct LuHandle(Rc<RefCell<Option<Factors>>>);

impl LuHandle {
    pub fn release(&self) {
        if let Some(f) = self.0.borrow_mut().as_mut() {
            f.numeric = None;
        }
    }

    /// The symbolic LU of the iteration matrix, when its pattern is exactly the compressed
    /// columns `col_ptr`, `row_idx` (and so is another matrix's with that pattern, such as
    /// the Newton finish's Jacobian with its constraint's unit row).
    pub fn symbolic_for(&self, col_ptr: &[usize], row_idx: &[usize]) -> Option<Arc<SymbolicLu>> {
        let factors = self.0.borrow();
        let f = factors.as_ref()?;
        let pattern = f.a.inner()[0].symbolic();
        (pattern.col_ptr() == col_ptr
            && pattern.row_idx() == row_idx
            && pattern.col_nnz().is_none())
        .then(|| f.symbolic.clone())
    }
}

impl LinearSolver<FaerSparseMat<f64>> for SupernodalLu {
    fn set_sparsity<
        C: LinearOp<T = f64, V = FaerVec<f64>, M = FaerSparseMat<f64>, C = FaerContext>,
    >(
        &mut self,
        op: &C,
    ) {
        let a =
            FaerSparseMat::new_from_sparsity(op.nrows(), op.ncols(), op.sparsity(), *op.context());
        let pattern = a.inner()[0].symbolic();
        let (symbolic, analysed) = match &self.shared {
            Some(shared) => shared.symbolic_lu(pattern),
            None => self.order.symbolic_lu(pattern).map(|s| (Arc::new(s), true)),
        }
        .expect("symbolic LU of the stencil");
        if analysed {
            self.profile.update(|p| p.symbolic_analyses += 1);
        }
        let inner = &a.inner()[0];
        let diagonal = (0..inner.ncols())
            .flat_map(|j| inner.row_idx_of_col_raw(j).iter().map(move |&i| i == j))
            .collect();
        *self.factors.borrow_mut() = Some(Factors {
            a,
            factored: Vec::new(),
            diagonal,
            gamma: 1.0,
            symbolic,
            numeric: None,
        });
    }

    fn set_linearisation<
        C: LinearOp<T = f64, V = FaerVec<f64>, M = FaerSparseMat<f64>, C = FaerContext>,
    >(
        &mut self,
        op: &C,
    ) {
        let mut factors = self.factors.borrow_mut();
        let f = factors
            .as_mut()
            .expect("set_sparsity before set_linearisation");
        let start = Instant::now();
        op.matrix_inplace(&mut f.a);
        // the assembly of the iteration matrix counts with its factorization
        self.profile.timed(start, |p, s| p.factor_seconds += s);
        match (
            f.numeric.is_some(),
            reuse(&f.factored, f.a.inner()[0].val(), &f.diagonal),
        ) {
            (true, Some(ratio)) => f.gamma = chord_scale(ratio),
            _ => f.factorize(&self.profile),
        }
    }

    fn solve_in_place(&self, x: &mut FaerVec<f64>) -> Result<(), LaError> {
        self.solve(x, false)
    }

    fn solve_transpose_in_place(&self, x: &mut FaerVec<f64>) -> Result<(), LaError> {
        self.solve(x, true)
    }
}

impl SupernodalLu {
    /// A solver whose columns are ordered by `order`, recording into `profile`.
    pub fn new(order: ColumnOrder, profile: Recorder) -> Self {
        SupernodalLu {
            factors: Rc::default(),
            order,
            shared: None,
            profile,
        }
    }

    /// A solver that takes its symbolic LU from `shared` (analysed there once for the
    /// run's solvers), in `shared`'s column order.
    pub fn sharing(shared: Arc<SharedAnalyses>, profile: Recorder) -> Self {
        SupernodalLu {
            factors: Rc::default(),
            order: shared.order().clone(),
            shared: Some(shared),
            profile,
        }
    }

    /// A handle that can release the factors while diffsol owns the solver.
    pub fn handle(&self) -> LuHandle {
        LuHandle(self.factors.clone())
    }

    fn solve(&self, x: &mut FaerVec<f64>, transpose: bool) -> Result<(), LaError> {
        let mut factors = self.factors.borrow_mut();
        let f = factors
            .as_mut()
            .ok_or(LinearSolverError::LuNotInitialized)?;
        if f.numeric.is_none() {
            f.factorize(&self.profile);
        }
        let start = Instant::now();
        let Factors {
            symbolic,
            numeric,
            gamma,
            ..
        } = f;
        let numeric = numeric.as_mut().expect("factorized above");
        let mut data = diffsol::Vector::inner_mut(x).rb_mut();
        for col in 0..data.ncols() {
            let rhs = data.rb_mut().col_mut(col).as_mat_mut();
            symbolic.solve_in_place(numeric, rhs, transpose);
        }
        if *gamma != 1.0 {
            for v in crate::solver::system::slice_mut(x).iter_mut() {
                *v *= *gamma;
            }
        }
        self.profile.timed(start, |p, s| {
            p.solves += 1;
            p.solve_seconds += s;
        });
        Ok(())
    }
}

/// The widest change of c that a factorization serves: the iteration matrix I - c J is
/// solved by the factors of I - c0 J (the same J) while c / c0 is in [1 / REUSE_RATIO,
/// REUSE_RATIO], where a Newton iteration contracts by at most 1/2 (see [`reuse`]). On the
/// Fig. 9 case 2.1 (at most 0.35) left 13 factorizations, 3 left 11, 4 as many with more
/// iterations.
pub const REUSE_RATIO: f64 = 3.0;

/// The scale of a solve by the factors of I - c0 J for I - c J, r = c / c0: the one
/// that makes the iteration contract fastest (see [`reuse`]).
fn chord_scale(r: f64) -> f64 {
    2.0 / (1.0 + r)
}

/// c / c0 when `new` is I - c J and `old` is I - c0 J for one J (their off-identity parts
/// proportional, to round-off) and the ratio within [`REUSE_RATIO`]; else `None`.
///
/// A BDF step with the factors of A0 = I - c0 J for A = I - c J, r = c / c0, solves
/// A x = b by x = gamma A0^-1 b (the chord iteration of CVODE for a changed step size).
/// Since A = r A0 + (1 - r) I, the iteration's error operator is ((1 - r) / (1 + r))
/// (I - 2 A0^-1) for gamma = 2 / (1 + r), and for a J whose eigenvalues have no positive
/// real part the eigenvalues of A0^-1 lie in the disc |mu - 1/2| <= 1/2: each Newton
/// iteration contracts by |1 - r| / (1 + r), 1/3 for a doubled or halved step.
fn reuse(old: &[f64], new: &[f64], diagonal: &[bool]) -> Option<f64> {
    if old.len() != new.len() || old.is_empty() {
        return None;
    }
    let off = |v: f64, d: bool| if d { v - 1.0 } else { v };
    let (mut num, mut den, mut scale) = (0.0, 0.0, 0.0f64);
    for ((&o, &n), &d) in old.iter().zip(new).zip(diagonal) {
        let (o, n) = (off(o, d), off(n, d));
        num += o * n;
        den += o * o;
        scale = scale.max(n.abs());
    }
    if den == 0.0 {
        return None;
    }
    let ratio = num / den;
    if !(1.0 / REUSE_RATIO..=REUSE_RATIO).contains(&ratio) {
        return None;
    }
    let same_j = old
        .iter()
        .zip(new)
        .zip(diagonal)
        .all(|((&o, &n), &d)| (off(n, d) - ratio * off(o, d)).abs() <= 1e-12 * scale);
    same_j.then_some(ratio)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 x 3 pattern stored by columns with its diagonal, and J on it.
    fn pattern() -> (Vec<f64>, Vec<bool>) {
        // columns: (0,0) (1,0) | (0,1) (1,1) (2,1) | (1,2) (2,2)
        let j = vec![-4.0, 1.0, 2.0, -3.0, 0.5, -1.0, -2.0];
        let diagonal = vec![true, false, false, true, false, false, true];
        (j, diagonal)
    }

    fn iteration_matrix(j: &[f64], diagonal: &[bool], c: f64) -> Vec<f64> {
        j.iter()
            .zip(diagonal)
            .map(|(&v, &d)| if d { 1.0 - c * v } else { -c * v })
            .collect()
    }

    #[test]
    fn the_ratio_of_two_step_sizes_is_recovered_for_one_jacobian() {
        let (j, d) = pattern();
        let old = iteration_matrix(&j, &d, 0.1);
        for ratio in [0.34, 0.5, 1.0, 2.0, 2.99] {
            let new = iteration_matrix(&j, &d, 0.1 * ratio);
            let got = reuse(&old, &new, &d).expect("same J, ratio in range");
            assert!((got - ratio).abs() < 1e-12, "{got} for {ratio}");
        }
        // beyond the range, or with another J, the matrix is factorized
        assert_eq!(reuse(&old, &iteration_matrix(&j, &d, 0.31), &d), None);
        assert_eq!(reuse(&old, &iteration_matrix(&j, &d, 0.03), &d), None);
        let mut other = j.clone();
        other[4] *= 1.0 + 1e-6;
        assert_eq!(reuse(&old, &iteration_matrix(&other, &d, 0.2), &d), None);
    }

    /// The scaled chord iteration x += gamma A0^-1 (b - A x) for A = I - r c0 J, with the
    /// factors of A0 = I - c0 J, on a non-normal J whose eigenvalues run from -1e-2 to
    /// -1e5 (stiff, as the bed's): its error falls asymptotically by |1 - r| / (1 + r) per
    /// iteration, the closed form of [`reuse`], and the iteration with gamma = 1 (the
    /// factors used as they are) does not converge on the stiff modes.
    #[test]
    fn a_kept_factorization_contracts_as_its_closed_form_says() {
        // upper triangular: eigenvalues on the diagonal, coupled above it
        let j = [
            [-1e5, 3e3, 10.0, 1.0],
            [0.0, -2e2, 40.0, 2.0],
            [0.0, 0.0, -3.0, 0.5],
            [0.0, 0.0, 0.0, -1e-2],
        ];
        let c0 = 0.05;
        let matrix = |c: f64| {
            let mut a = [[0.0; 4]; 4];
            for i in 0..4 {
                for k in 0..4 {
                    a[i][k] = f64::from(u8::from(i == k)) - c * j[i][k];
                }
            }
            a
        };
        // A0 is upper triangular: back substitution is its exact solve
        let a0 = matrix(c0);
        let solve0 = |b: [f64; 4]| {
            let mut x = [0.0; 4];
            for i in (0..4).rev() {
                let s: f64 = (i + 1..4).map(|k| a0[i][k] * x[k]).sum();
                x[i] = (b[i] - s) / a0[i][i];
            }
            x
        };
        let rate = |r: f64, gamma: f64| {
            let a = matrix(r * c0);
            // the solution is 0 for b = 0: the iterate is the error
            let mut e = [1.0, -1.0, 1.0, 1.0];
            let norm = |v: &[f64; 4]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let (mut before, n) = (0.0, 200);
            for it in 0..n {
                let mut ae = [0.0; 4];
                for i in 0..4 {
                    ae[i] = (0..4).map(|k| a[i][k] * e[k]).sum();
                }
                let d = solve0(ae);
                for i in 0..4 {
                    e[i] -= gamma * d[i];
                }
                if it == n - 51 {
                    before = norm(&e);
                }
            }
            (norm(&e) / before).powf(1.0 / 50.0)
        };
        for r in [1.0 / 3.0, 0.5, 2.0, 3.0_f64] {
            let bound = (1.0 - r).abs() / (1.0 + r);
            let measured = rate(r, chord_scale(r));
            assert!(
                (measured - bound).abs() < 0.01 * bound,
                "r {r}: {measured}, {bound}"
            );
            assert!(
                rate(r, 1.0) > 0.99 * (1.0 - r).abs().min(1.0),
                "r {r} unscaled"
            );
        }
    }
}
