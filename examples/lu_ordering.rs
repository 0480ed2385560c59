//! The column ordering of the sparse LU: faer's COLAMD against the geometric nested
//! dissection of `vibrobed::solver::ordering` and its band, on the BDF iteration matrix
//! I - c J (c = 10) of the Fig. 9 case (paper-vb1.14) at its initial column state, as
//! `benches/solver.rs` builds it.
//!
//! For each grid and ordering: the time of the symbolic analysis, the bound of the
//! entries of L + U (the Cholesky factor of A^T A), the heap the numeric factors hold, the
//! time of one numeric factorization and of one triangular solve (medians), and the
//! residual ||A x - b|| / ||b|| of a solve.
//!
//! `cargo run --release --example lu_ordering -- 10x36 40x144 128x256`

use diffsol::matrix::sparsity::MatrixSparsity;
use diffsol::{
    FaerSparseMat, FaerVec, Matrix, MatrixCommon, NonLinearOpJacobian, OdeEquations, Op, Vector,
};
use faer::MatMut;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::reborrow::Reborrow;
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::lu::{LuSymbolicParams, NumericLu, factorize_symbolic_lu};
use faer::{Conj, Par};
use std::path::Path;
use std::time::Instant;
use vibrobed::model::case::Case;
use vibrobed::run::{initial_state, model_of};
use vibrobed::solver::ordering::{LEAF, band, nested_dissection_with, positions, reach};
use vibrobed::solver::sparse_lu::SymbolicLu;
use vibrobed::solver::system::OdeSystem;

#[global_allocator]
static ALLOCATOR: vibrobed::memory::Tracking = vibrobed::memory::Tracking;

type M = FaerSparseMat<f64>;
type V = FaerVec<f64>;

const CASE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/paper-vb1.14.toml");
const C_BDF: f64 = 10.0;

/// I - c J at the case's initial state on nr x nz.
fn iteration_matrix(nr: usize, nz: usize) -> (M, vibrobed::discretization::balances::Model) {
    let sets = vec![
        format!("grid.nr={nr}"),
        format!("grid.nz={nz}"),
        "run.error_estimate=false".to_string(),
    ];
    let case = Case::load(Path::new(CASE), &sets).expect("load paper-vb1.14");
    let model = model_of(&case);
    let (y0, _) = initial_state(&case, &model).expect("initial column state");
    let eqn = OdeSystem::new(model.clone(), y0.clone(), Default::default());
    let rhs = eqn.rhs();
    let ctx = *rhs.context();
    let n = rhs.nstates();
    let x = V::from_slice(&y0, ctx);
    let j_sparsity = rhs.jacobian_sparsity().expect("sparse Jacobian");
    let mut jac = M::new_from_sparsity(n, n, Some(j_sparsity.clone()), ctx);
    rhs.jacobian_inplace(&x, 0.0, &mut jac);
    let diagonal = <<M as Matrix>::Sparsity as MatrixSparsity<M>>::new_diagonal(n);
    let sparsity =
        MatrixSparsity::<M>::union(diagonal, j_sparsity.as_ref()).expect("union of sparsities");
    let identity = M::from_diagonal(&V::from_element(n, 1.0, ctx));
    let mut matrix = M::new_from_sparsity(n, n, Some(sparsity), ctx);
    matrix.scale_add_and_assign(&identity, -C_BDF, &jac);
    (matrix, model)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn probe(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| (k as f64 * 0.618_034).fract() - 0.5)
        .collect()
}

fn residual(a: SparseColMatRef<'_, usize, f64>, x: &[f64], b: &[f64]) -> f64 {
    let mut ax = vec![0.0; b.len()];
    for (j, &xj) in x.iter().enumerate() {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            ax[i] += v * xj;
        }
    }
    let num: f64 = ax.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum();
    let den: f64 = b.iter().map(|q| q * q).sum();
    (num / den).sqrt()
}

/// One way to factorize and solve A.
trait Method {
    fn factorize(&mut self, a: SparseColMatRef<'_, usize, f64>);
    fn solve(&mut self, x: &mut [f64]);
}

/// The wrapper of `vibrobed::solver::sparse_lu` with an order.
struct Ours {
    symbolic: SymbolicLu,
    numeric: vibrobed::solver::sparse_lu::NumericLu,
}

impl Method for Ours {
    fn factorize(&mut self, a: SparseColMatRef<'_, usize, f64>) {
        self.symbolic
            .factorize(&mut self.numeric, a)
            .expect("numeric LU");
    }
    fn solve(&mut self, x: &mut [f64]) {
        let n = x.len();
        self.symbolic.solve_in_place(
            &mut self.numeric,
            MatMut::from_column_major_slice_mut(x, n, 1),
            false,
        );
    }
}

/// faer's own `factorize_symbolic_lu` (COLAMD), as `SupernodalLu` uses it.
struct Faer {
    symbolic: faer::sparse::linalg::lu::SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    scratch: MemBuffer,
}

impl Method for Faer {
    fn factorize(&mut self, a: SparseColMatRef<'_, usize, f64>) {
        self.symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                a,
                Par::Seq,
                MemStack::new(&mut self.scratch),
                Default::default(),
            )
            .expect("numeric LU");
    }
    fn solve(&mut self, x: &mut [f64]) {
        let n = x.len();
        let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(&self.symbolic, &self.numeric);
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(x, n, 1),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
    }
}

struct Row {
    name: String,
    method: Box<dyn Method>,
    symbolic_s: f64,
    fill: Option<(usize, f64)>,
    factor_bytes: usize,
    factor_s: Vec<f64>,
    solve_s: Vec<f64>,
    residual: f64,
}

fn ours(name: &str, a: SparseColMatRef<'_, usize, f64>, order: Option<&[usize]>) -> Row {
    let start = Instant::now();
    let symbolic = match order {
        Some(o) => SymbolicLu::new(a.symbolic(), o),
        None => SymbolicLu::colamd(a.symbolic()),
    }
    .expect("symbolic LU");
    let symbolic_s = start.elapsed().as_secs_f64();
    let fill = Some((symbolic.fill_bound(), symbolic.flop_estimate()));
    let numeric = symbolic.numeric();
    row(
        name,
        Box::new(Ours { symbolic, numeric }),
        symbolic_s,
        fill,
        a,
    )
}

fn faer_row(a: SparseColMatRef<'_, usize, f64>) -> Row {
    let params = LuSymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        ..Default::default()
    };
    let start = Instant::now();
    let symbolic = factorize_symbolic_lu(a.symbolic(), params).expect("symbolic LU");
    let symbolic_s = start.elapsed().as_secs_f64();
    let scratch = MemBuffer::new(
        symbolic
            .factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq)),
    );
    let method = Faer {
        symbolic,
        numeric: NumericLu::new(),
        scratch,
    };
    row("faer colamd", Box::new(method), symbolic_s, None, a)
}

/// The first factorization (its heap) and solve (its residual) of `method`.
fn row(
    name: &str,
    mut method: Box<dyn Method>,
    symbolic_s: f64,
    fill: Option<(usize, f64)>,
    a: SparseColMatRef<'_, usize, f64>,
) -> Row {
    let before = vibrobed::memory::live();
    method.factorize(a);
    let factor_bytes = (vibrobed::memory::live() - before).max(0) as usize;
    let b = probe(a.nrows());
    let mut x = b.clone();
    method.solve(&mut x);
    Row {
        name: name.into(),
        method,
        symbolic_s,
        fill,
        factor_bytes,
        factor_s: Vec::new(),
        solve_s: Vec::new(),
        residual: residual(a, &x, &b),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let grids: Vec<(usize, usize)> = if args.is_empty() {
        vec![(10, 36), (40, 144), (128, 256)]
    } else {
        args.iter()
            .map(|a| {
                let (r, z) = a.split_once('x').expect("NRxNZ");
                (r.parse().expect("nr"), z.parse().expect("nz"))
            })
            .collect()
    };
    for (nr, nz) in grids {
        let (matrix, model) = iteration_matrix(nr, nz);
        let a = matrix.inner()[0].rb();
        let n = a.ncols();
        let pos = positions(&model.grid);
        let pattern = model.sparsity();
        let (rz, rr) = reach(&pos, pattern);
        let reps = (2_000_000 / n).clamp(5, 50);
        println!(
            "grid {nr} x {nz}: {n} unknowns, {} entries in I - c J, reach of A (z, r) = ({rz}, {rr}) \
             half cells, {reps} repetitions",
            a.compute_nnz()
        );
        // warm up (faer's first factorization in a process allocates for good)
        drop(faer_row(a));
        let mut rows = vec![faer_row(a), ours("colamd", a, None)];
        let t = Instant::now();
        let order = band(&pos);
        let order_s = t.elapsed().as_secs_f64();
        let mut row = ours("band", a, Some(&order));
        row.symbolic_s += order_s;
        rows.push(row);
        // the leaf sizes of the nested dissection (LEAVES=16,64,...; the library's by default)
        let leaves: Vec<usize> = std::env::var("LEAVES").map_or(vec![LEAF], |v| {
            v.split(',')
                .map(|l| l.parse().expect("a leaf size"))
                .collect()
        });
        for leaf in leaves {
            let t = Instant::now();
            let order = nested_dissection_with(&pos, (2 * rz, 2 * rr), leaf);
            let order_s = t.elapsed().as_secs_f64();
            let mut row = ours(&format!("nd, leaf {leaf}"), a, Some(&order));
            row.symbolic_s += order_s;
            rows.push(row);
        }
        // the timings interleaved, so that the machine's drift spreads over every method
        let b = probe(n);
        let mut x = b.clone();
        for _ in 0..reps {
            for r in &mut rows {
                let t = Instant::now();
                r.method.factorize(a);
                r.factor_s.push(t.elapsed().as_secs_f64());
                for _ in 0..3 {
                    x.copy_from_slice(&b);
                    let t = Instant::now();
                    r.method.solve(&mut x);
                    r.solve_s.push(t.elapsed().as_secs_f64());
                }
            }
        }
        println!(
            "  {:<16} {:>10} {:>12} {:>9} {:>10} {:>17} {:>17} {:>8}",
            "ordering",
            "symbolic s",
            "L+U bound",
            "flops",
            "factor MiB",
            "factor s min/med",
            "solve ms min/med",
            "residual"
        );
        for r in rows {
            let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
            println!(
                "  {:<16} {:>10.4} {:>12} {:>9} {:>10.1} {:>8.4}/{:<8.4} {:>8.3}/{:<8.3} {:>8.1e}",
                r.name,
                r.symbolic_s,
                r.fill.map_or("-".into(), |f| f.0.to_string()),
                r.fill.map_or("-".into(), |f| format!("{:.2e}", f.1)),
                r.factor_bytes as f64 / (1 << 20) as f64,
                min(&r.factor_s),
                median(r.factor_s.clone()),
                1e3 * min(&r.solve_s),
                1e3 * median(r.solve_s.clone()),
                r.residual
            );
        }
    }
}
