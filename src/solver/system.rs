//! The semi-discrete system as diffsol sees it: [`OdeSystem`] owns the model and
//! implements `OdeEquations` (the right-hand side, its exact Jacobian and the initial
//! state).
//!
//! The Jacobian is assembled by our own [`ColouredJacobian`] (one dual-number JVP per
//! colour of a DSATUR colouring of the stencil's sparsity, gathered straight into the faer
//! matrix's values) rather than by diffsol's `JacobianColoring`, whose greedy colouring
//! needs 14% more colours, and so JVPs, per Jacobian (35 for 30 on the paper's grid).

use crate::discretization::balances::Model;
use crate::discretization::colouring::ColouredJacobian;
use crate::discretization::jacobian::jvp;
use crate::solver::profile::Recorder;
use crate::solver::shared::SharedAnalyses;
use diffsol::{
    ConstantOp, FaerContext, FaerSparseMat, FaerVec, Matrix, NonLinearOp, NonLinearOpJacobian,
    OdeEquations, OdeEquationsRef, Op, ParameterisedOp, UnitCallable, Vector, VectorCommon,
    matrix::sparsity::MatrixSparsity,
};
use std::rc::Rc;
use std::time::Instant;

pub(crate) type M = FaerSparseMat<f64>;
pub(crate) type V = FaerVec<f64>;

/// The ODE system dy/dt = f(y) as diffsol sees it. A clone shares the colouring (built
/// once: 0.17 s at 128 x 256), e.g. for a second integrator of the same march.
#[derive(Clone)]
pub struct OdeSystem {
    pub model: Model,
    y0: Vec<f64>,
    sparsity: <M as Matrix>::Sparsity,
    jacobian: Rc<ColouredJacobian>,
    ctx: FaerContext,
    nonzeros: usize,
    profile: Recorder,
}

impl OdeSystem {
    /// The system of `model` from `y0`, recording its evaluations in `profile`.
    pub fn new(model: Model, y0: Vec<f64>, profile: Recorder) -> Self {
        Self::build(model, y0, profile, None)
    }

    /// [`OdeSystem::new`] with the Jacobian's colouring taken from `shared` (or made there
    /// for the run's other solvers).
    pub fn sharing(model: Model, y0: Vec<f64>, profile: Recorder, shared: &SharedAnalyses) -> Self {
        Self::build(model, y0, profile, Some(shared))
    }

    fn build(
        model: Model,
        y0: Vec<f64>,
        profile: Recorder,
        shared: Option<&SharedAnalyses>,
    ) -> Self {
        let ctx = FaerContext::default();
        let n = model.grid.unknowns();
        let pattern = model.sparsity().to_vec();
        let sparsity =
            <<M as Matrix>::Sparsity as MatrixSparsity<M>>::try_from_indices(n, n, pattern.clone())
                .expect("valid sparsity");
        let (col_ptr, row_idx) = (sparsity.col_ptr(), sparsity.row_idx());
        let jacobian = Rc::new(match shared {
            Some(sh) => ColouredJacobian::with_classes(
                col_ptr,
                row_idx,
                None,
                &sh.colours(col_ptr, row_idx),
            ),
            None => ColouredJacobian::new(col_ptr, row_idx, None),
        });
        Self {
            model,
            y0,
            sparsity,
            jacobian,
            ctx,
            nonzeros: pattern.len(),
            profile,
        }
    }

    pub fn nonzeros(&self) -> usize {
        self.nonzeros
    }

    /// The colours of the Jacobian's colouring: dual-number JVPs per Jacobian.
    pub fn colours(&self) -> usize {
        self.jacobian.colours()
    }
}

macro_rules! impl_op {
    ($t:ty) => {
        impl Op for $t {
            type T = f64;
            type V = V;
            type M = M;
            type C = FaerContext;
            fn context(&self) -> &FaerContext {
                &self.eqn().ctx
            }
            fn nstates(&self) -> usize {
                self.eqn().y0.len()
            }
            fn nout(&self) -> usize {
                self.eqn().y0.len()
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    };
}

pub struct Rhs<'a> {
    eqn: &'a OdeSystem,
}
pub struct Init<'a> {
    eqn: &'a OdeSystem,
}
trait EqnRef {
    fn eqn(&self) -> &OdeSystem;
}
impl EqnRef for OdeSystem {
    fn eqn(&self) -> &OdeSystem {
        self
    }
}
impl EqnRef for Rhs<'_> {
    fn eqn(&self) -> &OdeSystem {
        self.eqn
    }
}
impl EqnRef for Init<'_> {
    fn eqn(&self) -> &OdeSystem {
        self.eqn
    }
}
impl_op!(OdeSystem);
impl_op!(Rhs<'_>);
impl_op!(Init<'_>);

pub(crate) fn slice(v: &V) -> &[f64] {
    v.inner().col_as_slice(0)
}
pub(crate) fn slice_mut(v: &mut V) -> &mut [f64] {
    v.inner_mut().col_as_slice_mut(0)
}

impl NonLinearOp for Rhs<'_> {
    fn call_inplace(&self, x: &V, _t: f64, y: &mut V) {
        self.eqn.profile.update(|p| p.rhs_evaluations += 1);
        self.eqn.model.rhs(slice(x), slice_mut(y));
    }
}

impl NonLinearOpJacobian for Rhs<'_> {
    fn jac_mul_inplace(&self, x: &V, _t: f64, v: &V, y: &mut V) {
        jvp(&self.eqn.model, slice(x), slice(v), slice_mut(y));
    }
    fn jacobian_inplace(&self, x: &V, _t: f64, y: &mut M) {
        let start = Instant::now();
        let eqn = self.eqn;
        let [matrix] = y.inner_mut().as_mut_slice() else {
            panic!("a batch of Jacobians");
        };
        // the scatter indices are positions in the rhs op's own pattern
        assert!(
            matrix.symbolic().col_ptr() == eqn.sparsity.col_ptr(),
            "a Jacobian of another pattern"
        );
        eqn.jacobian
            .assemble(&eqn.model, slice(x), matrix.val_mut());
        eqn.profile.timed(start, |p, s| {
            p.jacobians += 1;
            p.jacobian_seconds += s;
        });
    }
    fn jacobian_sparsity(&self) -> Option<<M as Matrix>::Sparsity> {
        Some(self.eqn.sparsity.clone())
    }
}

impl ConstantOp for Init<'_> {
    fn call_inplace(&self, _t: f64, y: &mut V) {
        slice_mut(y).copy_from_slice(&self.eqn.y0);
    }
}

impl<'a> OdeEquationsRef<'a> for OdeSystem {
    type Mass = ParameterisedOp<'a, UnitCallable<M>>;
    type Rhs = Rhs<'a>;
    type Root = ParameterisedOp<'a, UnitCallable<M>>;
    type Init = Init<'a>;
    type Out = ParameterisedOp<'a, UnitCallable<M>>;
    type Reset = ParameterisedOp<'a, UnitCallable<M>>;
}

impl OdeEquations for OdeSystem {
    fn rhs(&self) -> Rhs<'_> {
        Rhs { eqn: self }
    }
    fn mass(&self) -> Option<<Self as OdeEquationsRef<'_>>::Mass> {
        None
    }
    fn init(&self) -> Init<'_> {
        Init { eqn: self }
    }
    fn set_params(&mut self, _p: &V) {}
    fn get_params(&self, _p: &mut V) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::grid::Grid;
    use crate::discretization::jacobian::{column_by_column, probe_state};
    use crate::model::Physics;
    use crate::model::closure::Closure;
    use diffsol::MatrixCommon;

    /// The coloured Jacobian of the rhs op is, entry by entry, the Jacobian assembled
    /// column by column (one JVP per unit vector) at a generic state of a small stretched
    /// grid, every stored entry written and every non-zero stored; and it is counted once
    /// in the profile.
    #[test]
    fn coloured_jacobian_equals_the_column_by_column_one() {
        let physics = Physics {
            closure: Closure::GarzoDufty,
            ..Physics::for_tests()
        };
        let model = Model::new(Grid::stretched(5, 7, 3.0, 4.0, 0.5, 3.0), physics);
        let y = probe_state(&model);
        let profile = Recorder::default();
        let eqn = OdeSystem::new(model, y.clone(), profile.clone());
        let rhs = eqn.rhs();
        let ctx = *rhs.context();
        let n = y.len();
        let mut jac = M::new_from_sparsity(n, n, rhs.jacobian_sparsity(), ctx);
        // stale values that an entry left unwritten would keep
        jac.inner_mut()[0].val_mut().fill(f64::NAN);
        rhs.jacobian_inplace(&V::from_slice(&y, ctx), 0.0, &mut jac);
        assert_eq!(profile.get().jacobians, 1);
        let columns = column_by_column(&eqn.model, &y);
        let matrix = &jac.inner()[0];
        let (col_ptr, row_idx) = (matrix.symbolic().col_ptr(), matrix.symbolic().row_idx());
        let values = matrix.val();
        let mut stored = 0;
        for (c, exact) in columns.iter().enumerate() {
            for p in col_ptr[c]..col_ptr[c + 1] {
                let (got, want) = (values[p], exact[row_idx[p]]);
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs(),
                    "entry ({}, {c}): {got:e} vs {want:e}",
                    row_idx[p]
                );
                stored += usize::from(want != 0.0);
            }
        }
        let nonzero: usize = columns.iter().flatten().filter(|d| **d != 0.0).count();
        assert_eq!(stored, nonzero, "non-zeros outside the pattern");
        // the colours do share columns (27 colours for 128 unknowns)
        assert!(
            eqn.colours() < n / 4,
            "{} colours for {n} unknowns",
            eqn.colours()
        );
    }
}
