//! The semi-discrete system as diffsol sees it: [`OdeSystem`] owns the model and
//! implements `OdeEquations` (the right-hand side, its exact Jacobian through dual numbers
//! with diffsol's graph colouring over the stencil's sparsity, and the initial state).

use crate::discretization::balances::Model;
use crate::discretization::jacobian::jvp;
use crate::solver::profile::Recorder;
use diffsol::{
    ConstantOp, FaerContext, FaerSparseMat, FaerVec, JacobianColoring, Matrix, NonLinearOp,
    NonLinearOpJacobian, OdeEquations, OdeEquationsRef, Op, ParameterisedOp, UnitCallable, Vector,
    VectorCommon, matrix::sparsity::MatrixSparsity,
};
use std::time::Instant;

pub(crate) type M = FaerSparseMat<f64>;
pub(crate) type V = FaerVec<f64>;

/// The ODE system dy/dt = f(y) as diffsol sees it.
pub struct OdeSystem {
    pub model: Model,
    y0: Vec<f64>,
    sparsity: <M as Matrix>::Sparsity,
    coloring: JacobianColoring<M>,
    ctx: FaerContext,
    nonzeros: usize,
    profile: Recorder,
}

impl OdeSystem {
    /// The system of `model` from `y0`, recording its evaluations in `profile`.
    pub fn new(model: Model, y0: Vec<f64>, profile: Recorder) -> Self {
        let ctx = FaerContext::default();
        let n = model.grid.unknowns();
        let pattern = model.sparsity().to_vec();
        let sparsity =
            <<M as Matrix>::Sparsity as MatrixSparsity<M>>::try_from_indices(n, n, pattern.clone())
                .expect("valid sparsity");
        let coloring = JacobianColoring::new(&sparsity, &pattern, ctx);
        Self {
            model,
            y0,
            sparsity,
            coloring,
            ctx,
            nonzeros: pattern.len(),
            profile,
        }
    }

    pub fn nonzeros(&self) -> usize {
        self.nonzeros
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
    fn jacobian_inplace(&self, x: &V, t: f64, y: &mut M) {
        let start = Instant::now();
        self.eqn.coloring.jacobian_inplace(self, x, t, y);
        self.eqn.profile.timed(start, |p, s| {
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
