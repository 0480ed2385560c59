//! Time integration with diffsol's BDF and faer's sparse LU, until steady state.
//!
//! [`Equations`] owns the model and implements diffsol's `OdeEquations` (rhs, its exact
//! Jacobian through dual numbers with diffsol's graph colouring over our stencil sparsity,
//! and the initial state). [`integrate`] owns the solver: it steps, checks the invariants
//! after every step, and reports each step and each snapshot time to an [`Observer`].

use crate::discretization::balances::Model;
use crate::discretization::jacobian::{jvp, sparsity_pattern};
use crate::solver::linear_solver::SupernodalLu;
use crate::solver::steady::{MAX_PACKING, check_state, fastest};
use diffsol::{
    ConstantOp, FaerContext, FaerSparseMat, FaerVec, JacobianColoring, Matrix, NonLinearOp,
    NonLinearOpJacobian, OdeBuilder, OdeEquations, OdeEquationsRef, OdeSolverMethod, Op,
    ParameterisedOp, UnitCallable, Vector, VectorCommon, matrix::sparsity::MatrixSparsity,
};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::Instant;

type M = FaerSparseMat<f64>;
type V = FaerVec<f64>;

/// Newton convergence factor of each BDF step (diffsol default 0.2). Near steady state the
/// right-hand side is the stiffest rate times the Newton error, so a loose Newton test
/// leaves a residual floor above `run.steady_tol` in the dilute top of the bed.
pub const NEWTON_TOLERANCE: f64 = 1e-3;

/// Wall nanoseconds in Jacobian assembly (coloured dual-number probing) of this process.
pub static JACOBIAN_NANOS: AtomicU64 = AtomicU64::new(0);

/// Counters of the work done.
#[derive(Clone, Copy, Debug, Default)]
pub struct Work {
    pub rhs_evaluations: usize,
    pub jacobian_evaluations: usize,
}

/// The ODE system dy/dt = f(y) as diffsol sees it.
pub struct Equations {
    pub model: Model,
    y0: Vec<f64>,
    sparsity: <M as Matrix>::Sparsity,
    coloring: JacobianColoring<M>,
    ctx: FaerContext,
    nonzeros: usize,
    rhs_calls: Cell<usize>,
    jac_calls: Cell<usize>,
}

impl Equations {
    pub fn new(model: Model, y0: Vec<f64>) -> Self {
        let ctx = FaerContext::default();
        let n = model.grid.unknowns();
        let pattern = sparsity_pattern(&model);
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
            rhs_calls: Cell::new(0),
            jac_calls: Cell::new(0),
        }
    }

    pub fn work(&self) -> Work {
        Work {
            rhs_evaluations: self.rhs_calls.get(),
            jacobian_evaluations: self.jac_calls.get(),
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
    eqn: &'a Equations,
}
pub struct Init<'a> {
    eqn: &'a Equations,
}
trait EqnRef {
    fn eqn(&self) -> &Equations;
}
impl EqnRef for Equations {
    fn eqn(&self) -> &Equations {
        self
    }
}
impl EqnRef for Rhs<'_> {
    fn eqn(&self) -> &Equations {
        self.eqn
    }
}
impl EqnRef for Init<'_> {
    fn eqn(&self) -> &Equations {
        self.eqn
    }
}
impl_op!(Equations);
impl_op!(Rhs<'_>);
impl_op!(Init<'_>);

fn slice(v: &V) -> &[f64] {
    v.inner().col_as_slice(0)
}
fn slice_mut(v: &mut V) -> &mut [f64] {
    v.inner_mut().col_as_slice_mut(0)
}

impl NonLinearOp for Rhs<'_> {
    fn call_inplace(&self, x: &V, _t: f64, y: &mut V) {
        self.eqn.rhs_calls.set(self.eqn.rhs_calls.get() + 1);
        self.eqn.model.rhs(slice(x), slice_mut(y));
    }
}

impl NonLinearOpJacobian for Rhs<'_> {
    fn jac_mul_inplace(&self, x: &V, _t: f64, v: &V, y: &mut V) {
        jvp(&self.eqn.model, slice(x), slice(v), slice_mut(y));
    }
    fn jacobian_inplace(&self, x: &V, t: f64, y: &mut M) {
        self.eqn.jac_calls.set(self.eqn.jac_calls.get() + 1);
        let start = Instant::now();
        self.eqn.coloring.jacobian_inplace(self, x, t, y);
        JACOBIAN_NANOS.fetch_add(start.elapsed().as_nanos() as u64, Relaxed);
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

impl<'a> OdeEquationsRef<'a> for Equations {
    type Mass = ParameterisedOp<'a, UnitCallable<M>>;
    type Rhs = Rhs<'a>;
    type Root = ParameterisedOp<'a, UnitCallable<M>>;
    type Init = Init<'a>;
    type Out = ParameterisedOp<'a, UnitCallable<M>>;
    type Reset = ParameterisedOp<'a, UnitCallable<M>>;
}

impl OdeEquations for Equations {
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

/// Settings of one integration.
#[derive(Clone, Debug)]
pub struct Settings {
    pub t_end: f64,
    pub steady_tol: f64,
    pub snapshot_every: f64,
    pub rtol: f64,
    /// Most steps before the run stops as failed.
    pub max_steps: usize,
}

/// What the observer sees after every accepted step.
#[derive(Clone, Copy, Debug)]
pub struct StepInfo {
    pub time: f64,
    pub step_size: f64,
    pub residual: f64,
    pub steps: usize,
    pub wall_seconds: f64,
}

/// Hooks of the time loop: output writers and progress bars.
pub trait Observer {
    /// After every accepted step.
    fn step(&mut self, _info: &StepInfo, _y: &[f64]) -> anyhow::Result<()> {
        Ok(())
    }
    /// At every snapshot time.
    fn snapshot(&mut self, _time: f64, _y: &[f64]) -> anyhow::Result<()> {
        Ok(())
    }
    /// Whether the initial state is a snapshot (not when continuing a file that has it).
    fn snapshot_initial_state(&self) -> bool {
        true
    }
    /// Checked after every step: stop the run (e.g. on Ctrl-C).
    fn interrupted(&self) -> bool {
        false
    }
}

/// An observer that does nothing.
pub struct Silent;
impl Observer for Silent {}

/// Why a run stopped before steady state.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Failure {
    #[error(
        "not converged: reached t_end = {t_end} with residual {residual:.3e} (steady_tol {tol:.1e})"
    )]
    NotConverged { t_end: f64, residual: f64, tol: f64 },
    #[error(
        "the integrator failed at t = {time:.6}: {message} (step size collapse or Newton failure)"
    )]
    Solver { time: f64, message: String },
    #[error("negative {what} {value:.3e} at t = {time:.6} in cell (z = {z:.2}, r = {r:.2})")]
    Negative {
        what: &'static str,
        value: f64,
        time: f64,
        z: f64,
        r: f64,
    },
    #[error(
        "packing fraction {eta:.3} above the maximum {MAX_PACKING} at t = {time:.6} in cell (z = {z:.2}, r = {r:.2})"
    )]
    Overpacked { eta: f64, time: f64, z: f64, r: f64 },
    #[error("non-finite value at t = {time:.6} in unknown {index}")]
    NonFinite { time: f64, index: usize },
    #[error("output: {0}")]
    Observer(String),
    #[error(
        "step budget exhausted: {steps} steps reached t = {time:.6} with step size {step:.3e} (the steps stay small; raise run.max_steps or refine the grid)"
    )]
    StepBudget { steps: usize, time: f64, step: f64 },
    #[error("Newton's method failed: {0}")]
    Newton(String),
    #[error("interrupted at t = {time:.6}")]
    Interrupted { time: f64 },
}

/// The end of an integration.
#[derive(Debug)]
pub struct Outcome {
    pub y: Vec<f64>,
    pub time: f64,
    pub residual: f64,
    pub steps: usize,
    pub wall_seconds: f64,
    pub work: Work,
    pub lu_factorizations: usize,
    /// `None` when steady state was reached.
    pub failure: Option<Failure>,
}

impl Outcome {
    pub fn converged(&self) -> bool {
        self.failure.is_none()
    }
}

/// Integrate from `y0` at `t0` until the scaled residual falls below the tolerance, the
/// end time is reached, or the state becomes unphysical.
pub fn integrate(
    model: &Model,
    y0: Vec<f64>,
    t0: f64,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Outcome {
    let start = Instant::now();
    let scales = model.scales(&y0);
    // absolute tolerances from the initial scales: n and T relative, u against sqrt(T)
    let floor_t = y0[model.grid.cells()..2 * model.grid.cells()]
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    // per-cell relative control of n, so that the dilute top of the bed (n falling by many
    // orders of magnitude) is integrated to relative accuracy and stays positive
    let nmin = 1e-14 * y0[..model.grid.cells()].iter().cloned().fold(0.0, f64::max);
    let g = &model.grid;
    let atol: Vec<f64> = scales
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            let s = match g.locate(k).0 {
                crate::discretization::grid::Field::Density => s.max(nmin),
                crate::discretization::grid::Field::Temperature => s.max(1e-3 * floor_t),
                _ => s.max(floor_t.sqrt()),
            };
            settings.rtol * s
        })
        .collect();
    // a start that is already unphysical (e.g. a bed that does not fit below the packing
    // limit) fails here with its cause, not as Newton failures of the first step
    if let Some(f) = check_state(model, &y0, t0) {
        return Outcome {
            y: y0,
            time: t0,
            residual: f64::NAN,
            steps: 0,
            wall_seconds: start.elapsed().as_secs_f64(),
            work: Work::default(),
            lu_factorizations: 0,
            failure: Some(f),
        };
    }
    let eqn = Equations::new(model.clone(), y0.clone());
    let fail =
        |y: Vec<f64>, time: f64, residual: f64, steps: usize, f: Failure, w: Work, lu| Outcome {
            y,
            time,
            residual,
            steps,
            wall_seconds: start.elapsed().as_secs_f64(),
            work: w,
            lu_factorizations: lu,
            failure: Some(f),
        };
    let mut problem = match OdeBuilder::<M>::new()
        .t0(t0)
        .h0(1e-3)
        .rtol(settings.rtol)
        .atol(atol)
        .build_from_eqn(eqn)
    {
        Ok(p) => p,
        Err(e) => {
            return fail(
                y0,
                t0,
                f64::NAN,
                0,
                Failure::Solver {
                    time: t0,
                    message: e.to_string(),
                },
                Work::default(),
                0,
            );
        }
    };
    problem.ode_options.max_number_timesteps = usize::MAX;
    problem.ode_options.min_timestep = 1e-12;
    problem.ode_options.nonlinear_solver_tolerance = NEWTON_TOLERANCE;
    let mut solver = match problem.bdf::<SupernodalLu>() {
        Ok(s) => s,
        Err(e) => {
            return fail(
                y0,
                t0,
                f64::NAN,
                0,
                Failure::Solver {
                    time: t0,
                    message: e.to_string(),
                },
                Work::default(),
                0,
            );
        }
    };
    let mut dy = vec![0.0; y0.len()];
    model.rhs(&y0, &mut dy);
    let mut residual = model.scaled_residual(&y0, &dy);
    let mut next_snapshot = t0;
    let profile = std::env::var_os("VIBROBED_PROFILE").is_some();
    let (mut step_nanos, mut observer_nanos) = (0u128, 0u128);
    let mut steps = 0;
    let lu = |s: &diffsol::Bdf<'_, Equations, SupernodalLu>| {
        s.get_statistics().number_of_linear_solver_setups
    };
    let initial = if observer.snapshot_initial_state() {
        observer.snapshot(t0, &y0)
    } else {
        Ok(())
    };
    if let Err(e) = initial {
        return fail(
            y0,
            t0,
            residual,
            0,
            Failure::Observer(e.to_string()),
            Work::default(),
            0,
        );
    }
    next_snapshot += settings.snapshot_every;
    // every exit of the time loop: the state to report, its time and residual, and why
    let (y_end, t_end, residual, failure) = loop {
        if residual < settings.steady_tol {
            let state = solver.state();
            break (slice(state.y).to_vec(), state.t, residual, None);
        }
        let (t_now, y_now) = {
            let s = solver.state();
            (s.t, slice(s.y).to_vec())
        };
        if t_now >= settings.t_end {
            let f = Failure::NotConverged {
                t_end: settings.t_end,
                residual,
                tol: settings.steady_tol,
            };
            break (y_now, t_now, residual, Some(f));
        }
        let step_start = Instant::now();
        let stepped = solver.step();
        step_nanos += step_start.elapsed().as_nanos();
        if profile {
            let st = solver.get_statistics();
            eprintln!(
                "profile: step {} t {:.4e} h {:.3e} LUs {} Newton iterations {}",
                steps + 1,
                solver.state().t,
                solver.state().h,
                st.number_of_linear_solver_setups,
                st.number_of_nonlinear_solver_iterations
            );
        }
        if let Err(e) = stepped {
            let f = Failure::Solver {
                time: t_now,
                message: format!("{e}; fastest-changing unknown: {}", fastest(model, &y_now)),
            };
            break (y_now, t_now, residual, Some(f));
        }
        steps += 1;
        let state = solver.state();
        let (time, h) = (state.t, state.h);
        let y = slice(state.y).to_vec();
        if let Some(f) = check_state(model, &y, time) {
            break (y_now, t_now, residual, Some(f));
        }
        // snapshots every `snapshot_every`; once a step spans several snapshot times, only
        // the last of them is written (the states in between are interpolants of one step)
        if next_snapshot <= time {
            let passed = ((time - next_snapshot) / settings.snapshot_every).floor();
            let ts = next_snapshot + passed * settings.snapshot_every;
            let ys = match solver.interpolate(ts) {
                Ok(v) => slice(&v).to_vec(),
                Err(_) => y.clone(),
            };
            if let Err(e) = observer.snapshot(ts, &ys) {
                break (y, time, residual, Some(Failure::Observer(e.to_string())));
            }
            next_snapshot = ts + settings.snapshot_every;
        }
        model.rhs(&y, &mut dy);
        let new_residual = model.scaled_residual(&y, &dy);
        if !new_residual.is_finite() {
            let index = dy.iter().position(|v| !v.is_finite()).unwrap_or(0);
            let f = Failure::NonFinite { time, index };
            break (y_now, t_now, residual, Some(f));
        }
        residual = new_residual;
        if steps >= settings.max_steps {
            let f = Failure::StepBudget {
                steps,
                time,
                step: h,
            };
            break (y, time, residual, Some(f));
        }
        if observer.interrupted() {
            let f = Failure::Interrupted { time };
            break (y, time, residual, Some(f));
        }
        let info = StepInfo {
            time,
            step_size: h,
            residual,
            steps,
            wall_seconds: start.elapsed().as_secs_f64(),
        };
        let observer_start = Instant::now();
        let observed = observer.step(&info, &y);
        observer_nanos += observer_start.elapsed().as_nanos();
        if let Err(e) = observed {
            break (y, time, residual, Some(Failure::Observer(e.to_string())));
        }
    };
    if profile {
        use crate::solver::linear_solver::{FACTOR_NANOS, SOLVE_NANOS, SOLVES};
        let secs = |c: &AtomicU64| c.load(Relaxed) as f64 * 1e-9;
        eprintln!(
            "profile: wall {:.2} s, BDF steps {:.2} s (Jacobians {:.2} s, LU factorizations {:.2} s, {} solves {:.2} s; process totals), observer {:.2} s, {} rhs evaluations",
            start.elapsed().as_secs_f64(),
            step_nanos as f64 * 1e-9,
            secs(&JACOBIAN_NANOS),
            secs(&FACTOR_NANOS),
            SOLVES.load(Relaxed),
            secs(&SOLVE_NANOS),
            observer_nanos as f64 * 1e-9,
            problem.eqn.work().rhs_evaluations
        );
    }
    Outcome {
        y: y_end,
        time: t_end,
        residual,
        steps,
        wall_seconds: start.elapsed().as_secs_f64(),
        work: problem.eqn.work(),
        lu_factorizations: lu(&solver),
        failure,
    }
}
