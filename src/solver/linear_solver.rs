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
use std::time::Instant;

struct Factors {
    a: FaerSparseMat<f64>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factor_scratch: MemBuffer,
    solve_scratch: RefCell<MemBuffer>,
}

/// Sparse LU with the supernodal numeric factorization (faer), for `diffsol::Bdf`. It
/// records its factorizations and solves in its run's profile.
#[derive(Default)]
pub struct SupernodalLu {
    factors: Option<Factors>,
    profile: Recorder,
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
        let factor_scratch = MemBuffer::new(
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
        );
        let solve_scratch = RefCell::new(MemBuffer::new(
            symbolic
                .solve_in_place_scratch::<f64>(1, Par::Seq)
                .or(symbolic.solve_transpose_in_place_scratch::<f64>(1, Par::Seq)),
        ));
        self.factors = Some(Factors {
            a,
            symbolic,
            numeric: NumericLu::new(),
            factor_scratch,
            solve_scratch,
        });
    }

    fn set_linearisation<
        C: LinearOp<T = f64, V = FaerVec<f64>, M = FaerSparseMat<f64>, C = FaerContext>,
    >(
        &mut self,
        op: &C,
    ) {
        let f = self
            .factors
            .as_mut()
            .expect("set_sparsity before set_linearisation");
        let start = Instant::now();
        op.matrix_inplace(&mut f.a);
        f.symbolic
            .factorize_numeric_lu(
                &mut f.numeric,
                f.a.inner()[0].rb(),
                Par::Seq,
                MemStack::new(&mut f.factor_scratch),
                Default::default(),
            )
            .expect("numeric LU");
        self.profile.timed(start, |p, s| {
            p.factorizations += 1;
            p.factor_seconds += s;
        });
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
            factors: None,
            profile,
        }
    }

    fn solve(&self, x: &mut FaerVec<f64>, transpose: bool) -> Result<(), LaError> {
        let f = self
            .factors
            .as_ref()
            .ok_or(LinearSolverError::LuNotInitialized)?;
        let start = Instant::now();
        let lu = LuRef::new_unchecked(&f.symbolic, &f.numeric);
        let mut scratch = f.solve_scratch.borrow_mut();
        let mut data = diffsol::Vector::inner_mut(x).rb_mut();
        for col in 0..data.ncols() {
            let rhs = data.rb_mut().col_mut(col).as_mat_mut();
            let stack = MemStack::new(&mut scratch);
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
