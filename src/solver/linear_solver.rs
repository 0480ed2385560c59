//! Sparse LU for the BDF iteration matrix, always with faer's supernodal factorization.
//!
//! diffsol's `FaerSparseLU` takes faer's default choice between the simplicial and the
//! supernodal numeric LU. On our grids faer picks the simplicial one, which measured 4.5
//! times slower at 12 x 24 and 15 times slower at 48 x 96 than the supernodal one (see
//! `benches/solver.rs`), and factorizations are most of a run's time. This is the same
//! solver with the supernodal factorization forced. It implements `diffsol-la`'s
//! `LinearSolver`, which diffsol lifts to its own solver trait.

use crate::solver::profile::Recorder;
use diffsol::{FaerContext, FaerSparseMat, FaerVec, Matrix, MatrixCommon};
use diffsol_la::LinearOp;
use diffsol_la::error::{LaError, LinearSolverError};
use diffsol_la::linear_solver::LinearSolver;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::lu::{
    LuRef, LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu,
};
use faer::{Conj, Par};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Instant;

struct Factors {
    a: FaerSparseMat<f64>,
    symbolic: SymbolicLu<usize>,
    /// The numeric factors of `a` and their scratch: `None` once released
    /// ([`LuHandle::release`]), until the next solve factorizes `a` again.
    numeric: Option<(NumericLu<usize, f64>, MemBuffer)>,
    solve_scratch: MemBuffer,
}

impl Factors {
    /// Factorize `a` into `numeric`, recorded in `profile`.
    fn factorize(&mut self, profile: &Recorder) {
        let start = Instant::now();
        let (numeric, scratch) = self.numeric.get_or_insert_with(|| {
            let req = self
                .symbolic
                .factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default());
            (NumericLu::new(), MemBuffer::new(req))
        });
        self.symbolic
            .factorize_numeric_lu(
                numeric,
                self.a.inner()[0].rb(),
                Par::Seq,
                MemStack::new(scratch),
                Default::default(),
            )
            .expect("numeric LU");
        profile.timed(start, |p, s| {
            p.factorizations += 1;
            p.factor_seconds += s;
        });
    }
}

/// Sparse LU with the supernodal numeric factorization (faer), for `diffsol::Bdf`. It
/// records its factorizations and solves in its run's profile.
#[derive(Default)]
pub struct SupernodalLu {
    factors: Rc<RefCell<Option<Factors>>>,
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
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_lu(a.inner()[0].symbolic(), params)
            .expect("symbolic LU of the stencil");
        let solve_scratch = MemBuffer::new(
            symbolic
                .solve_in_place_scratch::<f64>(1, Par::Seq)
                .or(symbolic.solve_transpose_in_place_scratch::<f64>(1, Par::Seq)),
        );
        *self.factors.borrow_mut() = Some(Factors {
            a,
            symbolic,
            numeric: None,
            solve_scratch,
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
        f.factorize(&self.profile);
    }

    fn solve_in_place(&self, x: &mut FaerVec<f64>) -> Result<(), LaError> {
        self.solve(x, false)
    }

    fn solve_transpose_in_place(&self, x: &mut FaerVec<f64>) -> Result<(), LaError> {
        self.solve(x, true)
    }
}

impl SupernodalLu {
    /// A solver that records into `profile`.
    pub fn recording(profile: Recorder) -> Self {
        SupernodalLu {
            factors: Rc::default(),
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
            solve_scratch,
            ..
        } = f;
        let numeric = &numeric.as_ref().expect("factorized above").0;
        let lu = LuRef::new_unchecked(symbolic, numeric);
        let mut data = diffsol::Vector::inner_mut(x).rb_mut();
        for col in 0..data.ncols() {
            let rhs = data.rb_mut().col_mut(col).as_mat_mut();
            let stack = MemStack::new(solve_scratch);
            if transpose {
                lu.solve_transpose_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
            } else {
                lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
            }
        }
        self.profile.timed(start, |p, s| {
            p.solves += 1;
            p.solve_seconds += s;
        });
        Ok(())
    }
}
