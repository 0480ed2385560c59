//! Benchmarks of the pieces of the solver on the paper's Fig. 9 case on the uniform grid
//! (`cases/paper-vb1.14-uniform.toml`, 10 x 36, the paper cases' grid until 2026-12-22):
//!
//! - `residual/NRxNZ`: one evaluation of the right-hand side `Model::rhs::<f64>`;
//! - `jacobian/NRxNZ`: one assembly of the sparse Jacobian by the rhs op's
//!   `jacobian_inplace` (the DSATUR colouring, one dual-number JVP per colour);
//! - `lu/ORDER/NRxNZ`: one numeric sparse LU factorization (faer's supernodal LU, through
//!   `vibrobed::solver::linear_solver::SupernodalLu`, the solver the runs use) of the BDF
//!   iteration matrix `I - c J` with `c = h alpha = 10`, its symbolic analysis done once
//!   beforehand, as the BDF does, with the columns ordered by COLAMD (`colamd`) or by the
//!   geometric nested dissection of `vibrobed::solver::ordering` (`nd`), or as its band
//!   (`band`, the runs' order on grids under 24 cells wide);
//! - `lu_solve/ORDER/NRxNZ`: one solve by those factors (the two triangular solves);
//! - `run/10x36`: a whole `integrate` from the initial column state to steady state;
//! - `job/10x36`: the whole job of `vibrobed run cases/paper-vb1.14-uniform.toml`: the column
//!   start, the march, the HDF5 file, and the error estimate's second solve on 5 x 18 (the
//!   answer within 1% in eye and Omega*).
//!
//! All on the steady-state-like initial column state of the case, at its grid 10x36 and at
//! 20x72 and 40x144. Run with `cargo bench --bench solver`.

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use diffsol::matrix::sparsity::MatrixSparsity;
use diffsol::{
    FaerContext, FaerSparseMat, FaerVec, LinearSolver, Matrix, MatrixCommon, NonLinearOp,
    NonLinearOpJacobian, OdeEquations, Op, Vector,
};
use std::cell::Cell;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use vibrobed::discretization::balances::Model;
use vibrobed::discretization::jacobian::sparsity_pattern;
use vibrobed::model::case::Case;
use vibrobed::run::{initial_state, model_of, settings};
use vibrobed::solver::linear_solver::SupernodalLu;
use vibrobed::solver::march::{Silent, integrate};
use vibrobed::solver::ordering::ColumnOrder;
use vibrobed::solver::profile::Recorder;
use vibrobed::solver::system::OdeSystem;

type M = FaerSparseMat<f64>;
type V = FaerVec<f64>;

const CASE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/cases/paper-vb1.14-uniform.toml"
);

/// The grids (nr, nz); the first is the case's own.
const GRIDS: [(usize, usize); 3] = [(10, 36), (20, 72), (40, 144)];

/// The coefficient c = h alpha of the BDF iteration matrix I - c J that is factorized.
const C_BDF: f64 = 10.0;

/// One grid of the case, with its initial state.
struct Setup {
    label: String,
    case: Case,
    model: Model,
    y0: Vec<f64>,
    t0: f64,
}

fn setup(nr: usize, nz: usize, default: bool) -> Setup {
    let sets: Vec<String> = if default {
        Vec::new()
    } else {
        vec![format!("grid.nr={nr}"), format!("grid.nz={nz}")]
    };
    let case = Case::load(Path::new(CASE), &sets).expect("load paper-vb1.14-uniform");
    // the model exactly as `vibrobed run` builds it
    let model = model_of(&case);
    assert_eq!((model.grid.nr, model.grid.nz), (nr, nz), "grid of the case");
    let (y0, t0) = initial_state(&case, &model).expect("initial column state");
    Setup {
        label: format!("{nr}x{nz}"),
        case,
        model,
        y0,
        t0,
    }
}

fn setups() -> Vec<Setup> {
    GRIDS
        .iter()
        .enumerate()
        .map(|(k, &(nr, nz))| setup(nr, nz, k == 0))
        .collect()
}

/// Relative size of the difference of two vectors.
fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let diff = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
    let size = b.iter().map(|y| y * y).sum::<f64>();
    (diff / size.max(f64::MIN_POSITIVE)).sqrt()
}

/// A deterministic vector with entries of both signs.
fn probe(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| (k as f64 * 0.618_034).fract() - 0.5)
        .collect()
}

/// The BDF equation F(x) = x - c f(x), whose Jacobian I - c J is assembled once (at `y0`)
/// and then handed out again and again without being recomputed, so that `set_linearisation`
/// of the LU times the numeric factorization (and a copy of the matrix) alone.
///
/// It is handed out in turn as it is and with its largest entry changed by 1e-9 relative:
/// for one matrix handed out twice the LU keeps its factors (the same J, c / c0 = 1) and
/// `set_linearisation` factorizes nothing.
struct IterationMatrix<'a> {
    eqn: &'a OdeSystem,
    c: f64,
    matrix: M,
    perturbed: M,
    sparsity: <M as Matrix>::Sparsity,
    turn: Cell<bool>,
}

impl<'a> IterationMatrix<'a> {
    fn new(eqn: &'a OdeSystem, y0: &[f64], c: f64) -> Self {
        let rhs = eqn.rhs();
        let ctx = *rhs.context();
        let n = rhs.nstates();
        let x = V::from_slice(y0, ctx);
        let j_sparsity = rhs.jacobian_sparsity().expect("sparse Jacobian");
        let mut jac = M::new_from_sparsity(n, n, Some(j_sparsity.clone()), ctx);
        rhs.jacobian_inplace(&x, 0.0, &mut jac);
        // the pattern of diffsol's BdfCallable without a mass matrix: diagonal union J
        let diagonal = <<M as Matrix>::Sparsity as MatrixSparsity<M>>::new_diagonal(n);
        let sparsity =
            MatrixSparsity::<M>::union(diagonal, j_sparsity.as_ref()).expect("union of sparsities");
        let identity = M::from_diagonal(&V::from_element(n, 1.0, ctx));
        let mut matrix = M::new_from_sparsity(n, n, Some(sparsity.clone()), ctx);
        matrix.scale_add_and_assign(&identity, -c, &jac);
        let mut perturbed = matrix.clone();
        let values = perturbed.inner_mut()[0].val_mut();
        let largest = (0..values.len())
            .max_by(|&a, &b| values[a].abs().total_cmp(&values[b].abs()))
            .expect("a non-empty matrix");
        values[largest] *= 1.0 + 1e-9;
        Self {
            eqn,
            c,
            matrix,
            perturbed,
            sparsity,
            turn: Cell::new(false),
        }
    }

    fn nonzeros(&self) -> usize {
        self.matrix.triplet_iter().0.count()
    }
}

impl Op for IterationMatrix<'_> {
    type T = f64;
    type V = V;
    type M = M;
    type C = FaerContext;
    fn context(&self) -> &FaerContext {
        self.matrix.context()
    }
    fn nstates(&self) -> usize {
        self.matrix.nrows()
    }
    fn nout(&self) -> usize {
        self.matrix.nrows()
    }
    fn nparams(&self) -> usize {
        0
    }
}

impl NonLinearOp for IterationMatrix<'_> {
    fn call_inplace(&self, x: &V, t: f64, y: &mut V) {
        self.eqn.rhs().call_inplace(x, t, y);
        y.axpy(1.0, x, -self.c);
    }
}

impl NonLinearOpJacobian for IterationMatrix<'_> {
    fn jac_mul_inplace(&self, x: &V, t: f64, v: &V, y: &mut V) {
        self.eqn.rhs().jac_mul_inplace(x, t, v, y);
        y.axpy(1.0, v, -self.c);
    }
    /// The matrix and its perturbed copy in turn, so that repeated `set_linearisation` is
    /// refactorization (of a matrix with the same pattern and nearly the same values).
    fn jacobian_inplace(&self, _x: &V, _t: f64, y: &mut M) {
        let perturbed = self.turn.replace(!self.turn.get());
        y.copy_from(if perturbed {
            &self.perturbed
        } else {
            &self.matrix
        });
    }
    fn jacobian_sparsity(&self) -> Option<<M as Matrix>::Sparsity> {
        Some(self.sparsity.clone())
    }
}

/// Solve with any of diffsol's linear solvers (the solve lives on a supertrait).
fn solve<L: LinearSolver<M>>(lu: &L, b: &mut V) {
    lu.solve_in_place(b).expect("LU solve");
}

fn report_grid(s: &Setup) {
    let eqn = OdeSystem::new(s.model.clone(), s.y0.clone(), Default::default());
    let n = s.model.grid.unknowns();
    let pattern = sparsity_pattern(&s.model);
    assert_eq!(pattern.len(), eqn.nonzeros());
    let iteration = IterationMatrix::new(&eqn, &s.y0, C_BDF);
    eprintln!(
        "[solver bench] grid {}: {} unknowns, {} Jacobian non-zeros ({:.1} per row), {} colours \
         (JVPs per Jacobian), {} non-zeros in I - c J",
        s.label,
        n,
        eqn.nonzeros(),
        eqn.nonzeros() as f64 / n as f64,
        eqn.colours(),
        iteration.nonzeros(),
    );
}

fn bench_residual(c: &mut Criterion, setups: &[Setup]) {
    let mut group = c.benchmark_group("residual");
    for s in setups {
        let mut dy = vec![0.0; s.y0.len()];
        group.bench_function(BenchmarkId::from_parameter(&s.label), |b| {
            b.iter(|| s.model.rhs::<f64>(black_box(&s.y0), black_box(&mut dy)))
        });
    }
    group.finish();
}

fn bench_jacobian(c: &mut Criterion, setups: &[Setup]) {
    let mut group = c.benchmark_group("jacobian");
    group.sample_size(50).sampling_mode(SamplingMode::Flat);
    for s in setups {
        let eqn = OdeSystem::new(s.model.clone(), s.y0.clone(), Default::default());
        let rhs = eqn.rhs();
        let ctx = *rhs.context();
        let n = rhs.nstates();
        let x = V::from_slice(&s.y0, ctx);
        let mut jac = M::new_from_sparsity(n, n, rhs.jacobian_sparsity(), ctx);
        // check the assembled matrix against a dual-number JVP before timing it
        rhs.jacobian_inplace(&x, 0.0, &mut jac);
        let v = V::from_vec(probe(n), ctx);
        let (mut jv, mut jv_dual) = (V::zeros(n, ctx), V::zeros(n, ctx));
        jac.gemv(1.0, &v, 0.0, &mut jv);
        rhs.jac_mul_inplace(&x, 0.0, &v, &mut jv_dual);
        let err = relative_difference(&jv.clone_as_vec(), &jv_dual.clone_as_vec());
        assert!(
            err < 1e-10,
            "{}: J v differs from the JVP by {err:.2e}",
            s.label
        );
        group.bench_function(BenchmarkId::from_parameter(&s.label), |b| {
            b.iter(|| rhs.jacobian_inplace(black_box(&x), 0.0, black_box(&mut jac)))
        });
    }
    group.finish();
}

/// The column orders the LU benches compare: faer's COLAMD, nested dissection (forced also
/// on the narrow grids where `ColumnOrder::for_grid`, the runs' choice, takes the band),
/// and the band.
fn orders(s: &Setup) -> [(&'static str, ColumnOrder); 3] {
    let positions = vibrobed::solver::ordering::positions(&s.model.grid);
    [
        ("colamd", ColumnOrder::Colamd),
        ("nd", ColumnOrder::nested_dissection(&s.model.grid)),
        ("band", ColumnOrder::Band(positions)),
    ]
}

fn bench_lu(c: &mut Criterion, setups: &[Setup]) {
    let mut group = c.benchmark_group("lu");
    // a factorization at 48x96 takes a few tenths of a second
    group
        .sample_size(20)
        .sampling_mode(SamplingMode::Flat)
        .measurement_time(Duration::from_secs(8));
    let mut solves = Vec::new();
    for s in setups {
        let eqn = OdeSystem::new(s.model.clone(), s.y0.clone(), Default::default());
        let op = IterationMatrix::new(&eqn, &s.y0, C_BDF);
        let ctx = *op.context();
        let n = op.nstates();
        let x = V::from_slice(&s.y0, ctx);
        for (name, order) in orders(s) {
            // symbolic analysis (ordering, elimination tree) once, as diffsol's BDF does
            let profile = Recorder::default();
            let mut lu = SupernodalLu::new(order, profile.clone());
            lu.set_problem(&op);
            // the matrix, its perturbed copy, the matrix again: each factorized (from the
            // matrix as it is, whatever the benches before left the turn at, so that the
            // check below is of the factors of the matrix it multiplies by)
            op.turn.set(false);
            for _ in 0..3 {
                lu.set_linearisation(&op, &x, 0.0);
            }
            assert_eq!(profile.get().factorizations, 3, "every call factorizes");
            // check the factorization: (I - c J) (I - c J)^-1 b = b, the product by dual JVP
            let b = V::from_vec(probe(n), ctx);
            let mut sol = b.clone();
            solve(&lu, &mut sol);
            let mut back = V::zeros(n, ctx);
            op.jac_mul_inplace(&x, 0.0, &sol, &mut back);
            let err = relative_difference(&back.clone_as_vec(), &b.clone_as_vec());
            assert!(
                err < 1e-6,
                "{} {name}: LU solve residual {err:.2e}",
                s.label
            );
            group.bench_function(BenchmarkId::new(name, &s.label), |bch| {
                bch.iter(|| lu.set_linearisation(&op, black_box(&x), 0.0))
            });
            solves.push((name, s.label.clone(), lu, b));
        }
    }
    group.finish();
    // one triangular solve (L and U, with the permutations) by the factors above
    let mut group = c.benchmark_group("lu_solve");
    group.sample_size(50).sampling_mode(SamplingMode::Flat);
    for (name, label, lu, b) in &solves {
        let mut sol = b.clone();
        group.bench_function(BenchmarkId::new(*name, label), |bch| {
            bch.iter(|| {
                sol.copy_from(b);
                solve(lu, black_box(&mut sol))
            })
        });
    }
    group.finish();
}

fn bench_run(c: &mut Criterion, s: &Setup) {
    let st = settings(&s.case);
    let out = integrate(&s.model, s.y0.clone(), s.t0, &st, &mut Silent);
    assert!(out.converged(), "{}: {:?}", s.label, out.failure);
    eprintln!(
        "[solver bench] run {}: steady state at t = {:.4} (residual {:.2e} < {:.0e}) in {} \
         steps, {} rhs evaluations, {} Jacobian evaluations, {} LU factorizations, {:.2} s",
        s.label,
        out.time,
        out.residual,
        st.steady_tol,
        out.steps,
        out.profile.rhs_evaluations,
        out.profile.jacobians,
        out.profile.factorizations,
        out.wall_seconds,
    );
    let mut group = c.benchmark_group("run");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs_f64(
            (10.0 * out.wall_seconds).clamp(1.0, 60.0),
        ));
    group.bench_function(BenchmarkId::from_parameter(&s.label), |b| {
        b.iter(|| integrate(&s.model, black_box(s.y0.clone()), s.t0, &st, &mut Silent))
    });
    group.finish();
}

fn bench_job(c: &mut Criterion, s: &Setup) {
    let dir = tempfile::tempdir().expect("temporary directory");
    let opts = vibrobed::run::RunOptions {
        force: true,
        ..vibrobed::run::RunOptions::new(dir.path().join("job.h5"))
    };
    let report = vibrobed::run::run(&s.case, &opts).expect("the job runs");
    assert!(report.outcome.converged(), "{:?}", report.outcome.failure);
    let e = report
        .estimate
        .as_ref()
        .expect("the case asks for the error estimate");
    eprintln!(
        "[solver bench] job {}: Omega* {:.5} +- {:.1e}, extrapolated {:.5}, {:.2} s",
        s.label, report.roll.omega, e.omega_error, e.omega, report.outcome.wall_seconds
    );
    let mut group = c.benchmark_group("job");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .measurement_time(Duration::from_secs_f64(
            (10.0 * report.outcome.wall_seconds).clamp(1.0, 60.0),
        ));
    group.bench_function(BenchmarkId::from_parameter(&s.label), |b| {
        b.iter(|| vibrobed::run::run(&s.case, &opts).expect("the job runs"))
    });
    group.finish();
}

fn solver(c: &mut Criterion) {
    let setups = setups();
    for s in &setups {
        report_grid(s);
    }
    bench_residual(c, &setups);
    bench_jacobian(c, &setups);
    bench_lu(c, &setups);
    bench_run(c, &setups[0]);
    bench_job(c, &setups[0]);
}

criterion_group!(benches, solver);
criterion_main!(benches);
