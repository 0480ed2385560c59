//! Linear stability of a steady state: the rightmost eigenvalues of the Jacobian
//! J = df/dy of the semi-discrete system dy/dt = f(y), by shift-invert Arnoldi on the
//! sparse LU of J - s I (`vibrobed stability FILE`).
//!
//! # Method
//!
//! J is assembled sparse (the stencil's pattern, one dual-number JVP per colour, as the
//! Newton finish does) and J - s I factorized once per shift s with faer's supernodal
//! sparse LU. Arnoldi builds an orthonormal Krylov basis V of (J - s I)^-1, with classical
//! Gram-Schmidt done twice, and the eigenvalues theta of the small Hessenberg matrix H
//! (faer's dense eigen solver) give Ritz values lambda = s + 1 / theta of J.
//!
//! Why this finds the rightmost eigenvalues: for a real shift s > 0 the Krylov space of
//! (J - s I)^-1 is that of the Cayley transform C = (J - s I)^-1 (J + s I) = I + 2 s (J - s
//! I)^-1, which maps the left half plane into the unit disk and the right half plane out of
//! it; the eigenvalues near the imaginary axis with |lambda| up to about s map to the edge
//! of the spectrum of C and converge first, and the stiff part of the spectrum (the fast
//! relaxation of the rarefied top, rates of 10^4 and more) maps to a cluster at mu = 1,
//! theta = 0, that Arnoldi leaves alone. No single shift is right for every scale: an
//! eigenvalue with |lambda| >> s maps close to that cluster and converges slowly, and the
//! slow approach to steady state of a bed (rates of 10^-3 and less) crowds at theta = -1/s
//! when s is much larger than it. So the shift adapts: s = 1 first (the unit rate
//! sqrt(g/d), the scale of the bed's own dynamics: an unstable eigenvalue of that order or
//! slower is outside the disk of C and found), then, as long as a pass leaves Ritz values
//! that have not converged well inside |lambda| < s (within s / [`SHIFT_STEP`]) and to the
//! right of the `count`-th eigenvalue found so far, a pass at s = the smallest |lambda| of
//! them: the cluster is resolved there, and a slower one still shows as the next cluster.
//! At most [`MAX_PASSES`]; the converged pairs of every pass are merged. (In the Fig. 9
//! bed the rightmost eigenvalues are -5e-4 +- 3e-4 i and a geometric ladder of slower
//! modes below: s = 1 alone converges to eigenvalues near -0.2 and leaves the ladder as an
//! unresolved cluster at theta = -1.)
//! Each pass extends the basis until the `count` rightmost converged Ritz values stop
//! changing (checked every [`CHECK_EVERY`] vectors), at most [`MAX_KRYLOV`] vectors: no
//! restarts, since the LU solves are cheap against the grid's size and a basis of a few
//! hundred vectors costs little memory.
//!
//! # Scaling
//!
//! The eigenproblem is solved for the relative perturbations: J~ = D^-1 J D with D the
//! unknowns' own scales of the steady measure ([`Model::scales`]: n, with the near-vacuum
//! floor of 10^-6 of the mean density; T; sqrt(T) for the velocities), a similarity that
//! keeps the eigenvalues. Unscaled, the densities of the near-empty top (10^-12 of the
//! mean) against temperatures of order 10 make J - s I so badly scaled that its LU solves
//! lose most of their digits: on the 6 x 12 Fig. 9 bed the slowest modes came out with
//! residuals of 10^-3 of |lambda| (the eigenvalues themselves still right to 8 digits),
//! and s = 1 could not resolve them at all; scaled, the first pass finds them with
//! residuals of 10^-15. Residuals, the stability tolerance and the spectrum's scale
//! ||J~||_1 are those of J~.
//!
//! A Ritz pair counts as converged when Arnoldi's residual estimate, |h_(k+1,k) y_k| times
//! ||(J - s I) v_(k+1)|| over |theta| (the residual of J's eigenproblem, not of the
//! inverse's), is below [`RITZ_TOL`] times max(|lambda|, s). Every reported pair is then
//! verified directly: ||J v - lambda v|| / ||v||, J v by dual-number JVPs of the
//! right-hand side (not through the assembled matrix or the LU).
//!
//! # The zero mode
//!
//! The continuity rows are conservative: sum_i V_i f_(n,i) = 0 for every state (V_i the
//! cell volume), so w = (V on the densities, 0 elsewhere) is a left null vector of J and J
//! has the eigenvalue 0: a change of the particle number moves the steady state along the
//! family of steady states of other N, and nothing brings it back. That mode is not a
//! stability property. The perturbations that conserve N, w . x = 0, form an invariant
//! subspace of J (w . J x = 0 for every x) and of (J - s I)^-1 (w . x = -w . b / s = 0
//! when w . b = 0), holding every eigenvalue but that zero. Arnoldi runs in it: its start
//! vector and every new basis vector are projected onto w^perp, so the zero mode never
//! appears. [`Stability::null_residual`] reports ||J^T w|| / (||J||_1 ||w||), the check
//! that w is a left null vector (round-off; with the scaling, w D and J~).
//!
//! # Where a mode lives
//!
//! A mode's dominant unknown is where its relative perturbation |v~_k| = |v_k| / scale_k
//! peaks (the scales above). A mode of the
//! near-empty top of the bed is named there (its density perturbation is large against the
//! density there, however small in absolute terms), while the bulk's modes, whose
//! perturbation in the top is as small as the density there, are not.

use crate::discretization::balances::Model;
use crate::discretization::colouring::ColouredJacobian;
use crate::discretization::grid::{Dir, Field};
use crate::discretization::jacobian::jvp;
use faer::c64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::lu::{
    LuRef, LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, MatMut, Par};

/// Largest Krylov basis of one pass.
pub const MAX_KRYLOV: usize = 300;
/// The Ritz values are computed, and convergence checked, every this many basis vectors.
pub const CHECK_EVERY: usize = 10;
/// A Ritz pair is converged when its estimated residual is below this times
/// max(|lambda|, s).
pub const RITZ_TOL: f64 = 1e-10;
/// Steps of inverse iteration that clean each Ritz vector before it is verified.
pub const REFINE_STEPS: usize = 2;
/// A pair is reported when its direct residual ||J v - lambda v|| / ||v|| is below this
/// times max(|lambda|, s).
pub const VERIFY_TOL: f64 = 1e-6;
/// The first shift: the unit rate sqrt(g/d).
pub const FIRST_SHIFT: f64 = 1.0;
/// A pass is followed by one at a smaller shift when Ritz values that have not converged
/// lie within |lambda| < s / SHIFT_STEP (an unresolved cluster of slow eigenvalues).
pub const SHIFT_STEP: f64 = 3.0;
/// Most Arnoldi passes (shifts).
pub const MAX_PASSES: usize = 8;
/// An eigenvalue counts as unstable when its real part exceeds this times the spectrum's
/// scale ([`Stability::scale`]), or its own residual when that is larger.
pub const STABLE_TOL: f64 = 1e-12;

/// A real sparse square matrix in compressed columns, rows sorted, every diagonal entry
/// stored.
#[derive(Clone, Debug)]
pub struct Csc {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    pub values: Vec<f64>,
    /// Position in `values` of each column's diagonal entry.
    diag: Vec<usize>,
}

impl Csc {
    /// The n x n matrix of the entries (row, column, value); duplicates are summed, and
    /// the diagonal is stored (zero where no entry gives it).
    pub fn from_triplets(n: usize, entries: &[(usize, usize, f64)]) -> Self {
        let mut e: Vec<(usize, usize, f64)> = entries.to_vec();
        e.extend((0..n).map(|k| (k, k, 0.0)));
        e.sort_by_key(|&(r, c, _)| (c, r));
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(e.len());
        let mut values: Vec<f64> = Vec::with_capacity(e.len());
        let mut last = None;
        for (r, c, v) in e {
            assert!(r < n && c < n, "entry ({r}, {c}) outside {n} x {n}");
            if last == Some((r, c)) {
                *values.last_mut().expect("an entry before") += v;
                continue;
            }
            last = Some((r, c));
            row_idx.push(r);
            values.push(v);
            col_ptr[c + 1] += 1;
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        let diag = (0..n)
            .map(|c| {
                col_ptr[c]
                    + row_idx[col_ptr[c]..col_ptr[c + 1]]
                        .iter()
                        .position(|&r| r == c)
                        .expect("the diagonal is stored")
            })
            .collect();
        Csc {
            n,
            col_ptr,
            row_idx,
            values,
            diag,
        }
    }

    /// out = A x.
    pub fn matvec(&self, x: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (c, &xc) in x.iter().enumerate() {
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                out[self.row_idx[k]] += self.values[k] * xc;
            }
        }
    }

    /// The largest column sum of |a_ij|.
    pub fn norm1(&self) -> f64 {
        (0..self.n)
            .map(|c| {
                self.values[self.col_ptr[c]..self.col_ptr[c + 1]]
                    .iter()
                    .map(|v| v.abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    }

    /// ||A^T w||.
    fn transpose_norm(&self, w: &[f64]) -> f64 {
        (0..self.n)
            .map(|c| {
                (self.col_ptr[c]..self.col_ptr[c + 1])
                    .map(|k| self.values[k] * w[self.row_idx[k]])
                    .sum::<f64>()
                    .powi(2)
            })
            .sum::<f64>()
            .sqrt()
    }
}

/// The sparse LU of A - s I.
struct ShiftedLu {
    n: usize,
    lu: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    scratch: MemBuffer,
}

impl ShiftedLu {
    fn new(a: &Csc, shift: f64) -> Result<Self, String> {
        let n = a.n;
        let symbolic =
            SymbolicSparseColMat::new_checked(n, n, a.col_ptr.clone(), None, a.row_idx.clone());
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let lu = factorize_symbolic_lu(symbolic.as_ref(), params)
            .map_err(|e| format!("symbolic LU of the Jacobian pattern failed: {e:?}"))?;
        let mut values = a.values.clone();
        for &d in &a.diag {
            values[d] -= shift;
        }
        let mut factor_scratch =
            MemBuffer::new(lu.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()));
        let mut numeric = NumericLu::new();
        lu.factorize_numeric_lu(
            &mut numeric,
            SparseColMatRef::new(symbolic.as_ref(), &values),
            Par::Seq,
            MemStack::new(&mut factor_scratch),
            Default::default(),
        )
        .map_err(|e| format!("J - {shift:e} I is singular (sparse LU: {e:?})"))?;
        let scratch = MemBuffer::new(lu.solve_in_place_scratch::<f64>(1, Par::Seq));
        Ok(Self {
            n,
            lu,
            numeric,
            scratch,
        })
    }

    /// b <- (A - s I)^-1 b.
    fn solve(&mut self, b: &mut [f64]) {
        let lu = LuRef::new_unchecked(&self.lu, &self.numeric);
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, self.n, 1),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// An eigenvalue of J, its eigenvector and its residual ||J v - lambda v|| / ||v||.
#[derive(Clone, Debug)]
pub struct Eigenpair {
    pub value: c64,
    pub vector: Vec<c64>,
    pub residual: f64,
}

/// One Arnoldi pass: its shift, basis size and converged pairs.
#[derive(Clone, Debug)]
pub struct Pass {
    pub shift: f64,
    pub krylov: usize,
    pub converged: usize,
}

/// What the eigensolver needs of the operator: the sparse matrix (for the LU) and its
/// product with a vector (for the verification; the model's is by dual numbers).
pub struct Operator<'a> {
    pub matrix: &'a Csc,
    pub apply: &'a dyn Fn(&[f64], &mut [f64]),
    /// A left null vector to deflate: the eigenproblem is solved in the perturbations
    /// orthogonal to it (an invariant subspace of A, holding every eigenvalue but the 0 of
    /// this null vector).
    pub deflate: Option<&'a [f64]>,
}

/// Options of [`eigenpairs`].
#[derive(Clone, Debug)]
pub struct Options {
    pub count: usize,
    /// The shifts to use; empty: [`FIRST_SHIFT`], then one adapted to what it found.
    pub shifts: Vec<f64>,
    pub max_krylov: usize,
}

impl Options {
    pub fn new(count: usize) -> Self {
        Options {
            count,
            shifts: Vec::new(),
            max_krylov: MAX_KRYLOV,
        }
    }
}

/// The `opts.count` rightmost eigenpairs of the operator (sorted by real part, then
/// imaginary part, descending), and the passes that found them.
pub fn eigenpairs(op: &Operator, opts: &Options) -> Result<(Vec<Eigenpair>, Vec<Pass>), String> {
    let n = op.matrix.n;
    if opts.count == 0 {
        return Ok((Vec::new(), Vec::new()));
    }
    let mut found: Vec<Eigenpair> = Vec::new();
    let mut passes = Vec::new();
    let mut shifts = opts.shifts.clone();
    let adaptive = shifts.is_empty();
    if adaptive {
        shifts.push(FIRST_SHIFT);
    }
    let mut k = 0;
    while k < shifts.len() {
        let s = shifts[k];
        let (pairs, krylov, unconverged) = pass(op, s, opts.count, opts.max_krylov.min(n))?;
        passes.push(Pass {
            shift: s,
            krylov,
            converged: pairs.len(),
        });
        merge(&mut found, pairs);
        k += 1;
        if !adaptive || k >= MAX_PASSES {
            continue;
        }
        // an unresolved cluster of slow eigenvalues: Ritz values well inside |lambda| < s
        // that have not converged, to the right of the count-th found so far
        let bound = if found.len() >= opts.count {
            found[opts.count - 1].value.re
        } else {
            f64::NEG_INFINITY
        };
        let next = unconverged
            .iter()
            .filter(|l| l.norm() < s / SHIFT_STEP && l.re > bound)
            .map(|l| l.norm())
            .fold(f64::INFINITY, f64::min);
        if next.is_finite() && next > 0.0 {
            shifts.push(next);
        }
    }
    found.truncate(opts.count);
    Ok((found, passes))
}

/// Merge `new` pairs into `found`, one of each eigenvalue (the smaller residual), sorted.
fn merge(found: &mut Vec<Eigenpair>, new: Vec<Eigenpair>) {
    for p in new {
        let same = found.iter().position(|q| {
            (q.value - p.value).norm() <= 1e-7 * q.value.norm().max(p.value.norm()).max(1e-300)
        });
        match same {
            Some(i) if found[i].residual > p.residual => found[i] = p,
            Some(_) => {}
            None => found.push(p),
        }
    }
    found.sort_by(|a, b| {
        b.value
            .re
            .total_cmp(&a.value.re)
            .then(b.value.im.total_cmp(&a.value.im))
    });
}

/// The Ritz values and vectors (in the basis) of the k x k Hessenberg matrix.
fn ritz(h: &[Vec<f64>], k: usize) -> Result<(Vec<c64>, Mat<c64>), String> {
    let m = Mat::<f64>::from_fn(k, k, |i, j| h[j].get(i).copied().unwrap_or(0.0));
    let e = m
        .eigen()
        .map_err(|e| format!("the Hessenberg matrix's eigenproblem failed: {e:?}"))?;
    let values = (0..k).map(|i| e.S()[i]).collect();
    Ok((values, e.U().to_owned()))
}

/// One Arnoldi pass at shift `s`: its verified converged pairs and its basis size.
fn pass(
    op: &Operator,
    s: f64,
    count: usize,
    max_krylov: usize,
) -> Result<(Vec<Eigenpair>, usize, Vec<c64>), String> {
    let a = op.matrix;
    let n = a.n;
    let mut lu = ShiftedLu::new(a, s)?;
    let project = |x: &mut [f64]| {
        if let Some(w) = op.deflate {
            let c = dot(w, x) / dot(w, w);
            for (xi, wi) in x.iter_mut().zip(w) {
                *xi -= c * wi;
            }
        }
    };
    // a deterministic start with every unknown in it
    let mut v0: Vec<f64> = (0..n)
        .map(|k| ((k as f64 + 1.0) * 0.754_877_666_246_692_7).fract() - 0.5)
        .collect();
    project(&mut v0);
    let n0 = norm(&v0);
    v0.iter_mut().for_each(|x| *x /= n0);
    let mut basis = vec![v0];
    let mut h: Vec<Vec<f64>> = Vec::new();
    let mut previous: Vec<c64> = Vec::new();
    let mut tmp = vec![0.0; n];
    let max_k = max_krylov.min(if op.deflate.is_some() { n - 1 } else { n });
    let mut chosen: Vec<(c64, Vec<c64>)> = Vec::new();
    let mut unconverged: Vec<c64> = Vec::new();
    for j in 0..max_k {
        let mut x = basis[j].clone();
        lu.solve(&mut x);
        project(&mut x);
        let mut col = vec![0.0; j + 2];
        for _ in 0..2 {
            for (i, v) in basis.iter().enumerate() {
                let c = dot(v, &x);
                col[i] += c;
                x.iter_mut().zip(v).for_each(|(xi, vi)| *xi -= c * vi);
            }
        }
        project(&mut x);
        let beta = norm(&x);
        let scale = norm(&col[..=j]);
        col[j + 1] = beta;
        h.push(col);
        let k = j + 1;
        let breakdown = beta.is_nan() || beta <= 1e-13 * scale;
        if !breakdown {
            x.iter_mut().for_each(|xi| *xi /= beta);
            basis.push(x);
        }
        if !(k % CHECK_EVERY == 0 || k == max_k || breakdown) {
            continue;
        }
        unconverged.clear();
        // ||(A - s I) v_(k+1)||: the residual estimate of A's eigenproblem
        let t = if breakdown {
            0.0
        } else {
            a.matvec(&basis[k], &mut tmp);
            tmp.iter_mut().zip(&basis[k]).for_each(|(y, v)| *y -= s * v);
            norm(&tmp)
        };
        let (theta, u) = ritz(&h, k)?;
        let mut conv: Vec<(c64, usize)> = Vec::new();
        for (i, th) in theta.iter().enumerate() {
            if th.norm() == 0.0 {
                continue;
            }
            let lambda = c64::new(s, 0.0) + c64::new(1.0, 0.0) / th;
            let ynorm = (0..k).map(|r| u[(r, i)].norm_sqr()).sum::<f64>().sqrt();
            let est = if breakdown {
                0.0
            } else {
                beta * u[(k - 1, i)].norm() / ynorm * t / th.norm()
            };
            if est <= RITZ_TOL * lambda.norm().max(s) {
                conv.push((lambda, i));
            } else {
                unconverged.push(lambda);
            }
        }
        conv.sort_by(|a, b| b.0.re.total_cmp(&a.0.re).then(b.0.im.total_cmp(&a.0.im)));
        let wanted: Vec<c64> = conv.iter().take(count).map(|c| c.0).collect();
        let settled = wanted.len() >= count.min(max_k)
            && wanted.len() == previous.len()
            && wanted
                .iter()
                .zip(&previous)
                .all(|(a, b)| (a - b).norm() <= 1e-9 * a.norm().max(s));
        if settled || k == max_k || breakdown {
            // the Ritz vectors of the wanted and a few more (the merge sorts them out)
            chosen = conv
                .iter()
                .take(2 * count + 2)
                .map(|&(lambda, i)| {
                    let mut v = vec![c64::new(0.0, 0.0); n];
                    for (r, b) in basis.iter().take(k).enumerate() {
                        let c = u[(r, i)];
                        v.iter_mut().zip(b).for_each(|(vi, bi)| *vi += c * *bi);
                    }
                    (lambda, v)
                })
                .collect();
            break;
        }
        previous = wanted;
    }
    let krylov = h.len();
    let pairs = chosen
        .into_iter()
        .map(|(value, mut vector)| {
            // the Arnoldi relation holds for the LU's solves, which are exact only to the
            // round-off times the condition of J - s I: the Ritz vector carries that error
            // in the fast directions, where J multiplies it by |lambda_fast| >> |lambda|.
            // Steps of inverse iteration with the same factors damp those directions by
            // |lambda - s| / |lambda_fast - s| each (the eigenvalue itself is already
            // accurate)
            for _ in 0..REFINE_STEPS {
                let (mut re, mut im): (Vec<f64>, Vec<f64>) =
                    vector.iter().map(|c| (c.re, c.im)).unzip();
                for part in [&mut re, &mut im] {
                    lu.solve(part);
                    project(part);
                }
                let scale = re
                    .iter()
                    .zip(&im)
                    .map(|(a, b)| a * a + b * b)
                    .sum::<f64>()
                    .sqrt();
                for (v, (a, b)) in vector.iter_mut().zip(re.iter().zip(&im)) {
                    *v = c64::new(a / scale, b / scale);
                }
            }
            let residual = residual(op.apply, value, &vector);
            Eigenpair {
                value,
                vector,
                residual,
            }
        })
        // verified by the direct residual
        .filter(|p| p.residual <= VERIFY_TOL * p.value.norm().max(s))
        .collect();
    Ok((pairs, krylov, unconverged))
}

/// ||A v - lambda v|| / ||v|| with A v by `apply` on the real and imaginary parts.
pub fn residual(apply: &dyn Fn(&[f64], &mut [f64]), lambda: c64, v: &[c64]) -> f64 {
    let n = v.len();
    let (re, im): (Vec<f64>, Vec<f64>) = v.iter().map(|c| (c.re, c.im)).unzip();
    let (mut ar, mut ai) = (vec![0.0; n], vec![0.0; n]);
    apply(&re, &mut ar);
    apply(&im, &mut ai);
    let mut sum = 0.0;
    for k in 0..n {
        let r = ar[k] - (lambda.re * re[k] - lambda.im * im[k]);
        let i = ai[k] - (lambda.re * im[k] + lambda.im * re[k]);
        sum += r * r + i * i;
    }
    let vn: f64 = v.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
    sum.sqrt() / vn
}

/// The sparse Jacobian of the model at `y`: the stencil's pattern with the whole diagonal,
/// one JVP per colour of its DSATUR column colouring.
pub fn jacobian(model: &Model, y: &[f64]) -> Csc {
    let n = model.grid.unknowns();
    let mut pattern: Vec<(usize, usize)> = model.sparsity().to_vec();
    pattern.extend((0..n).map(|k| (k, k)));
    pattern.sort_unstable_by_key(|&(r, c)| (c, r));
    pattern.dedup();
    let mut a = Csc::from_triplets(
        n,
        &pattern
            .iter()
            .map(|&(r, c)| (r, c, 0.0))
            .collect::<Vec<_>>(),
    );
    ColouredJacobian::new(&a.col_ptr, &a.row_idx, None).assemble(model, y, &mut a.values);
    a
}

/// A mode of the steady state: its eigenvalue, where it lives and how well it is solved.
#[derive(Clone, Debug)]
pub struct Mode {
    pub re: f64,
    pub im: f64,
    /// The field of the unknown where the relative amplitude |v_k| / scale_k peaks.
    pub field: Field,
    /// Height and radius of that unknown (its cell centre or face centre).
    pub z: f64,
    pub r: f64,
    /// ||J~ v~ - lambda v~|| / ||v~|| in the relative perturbations (module doc).
    pub residual: f64,
}

/// The rightmost eigenvalues of a steady state, without the zero mode of mass
/// conservation.
#[derive(Clone, Debug)]
pub struct Stability {
    /// Rightmost first.
    pub modes: Vec<Mode>,
    /// The Arnoldi passes.
    pub passes: Vec<Pass>,
    /// ||J~||_1 of the scaled Jacobian, the scale of the spectrum (the largest |lambda| is
    /// at most this).
    pub scale: f64,
    /// ||J^T w|| / (||J||_1 ||w||), w the cell volumes on the densities: that the dropped
    /// zero mode's left null vector is one (round-off).
    pub null_residual: f64,
    /// All real parts below the stability tolerance (see [`Stability::unstable`]).
    pub stable: bool,
}

impl Stability {
    /// Whether `mode` counts as growing: its real part above [`STABLE_TOL`] times the
    /// spectrum's scale, or above its own residual when that is larger.
    pub fn unstable(&self, mode: &Mode) -> bool {
        mode.re > (STABLE_TOL * self.scale).max(mode.residual)
    }
}

/// What is dropped from the spectrum, for the output.
pub const DROPPED_ZERO_MODE: &str = "lambda = 0 of mass conservation (left eigenvector: the cell volumes on the densities); eigenvalues computed in the perturbations that conserve N";

/// The field's name in the output.
pub fn field_name(f: Field) -> &'static str {
    match f {
        Field::Density => "density",
        Field::Temperature => "temperature",
        Field::RadialVelocity => "u_r",
        Field::AxialVelocity => "u_z",
    }
}

/// The `count` rightmost eigenvalues of J at `y`, the zero mode of mass conservation
/// dropped, each with the place of its mode and its residual.
pub fn rightmost(model: &Model, y: &[f64], count: usize) -> Result<Stability, String> {
    let g = &model.grid;
    let n = g.unknowns();
    if y.len() != n {
        return Err(format!("the state has {} unknowns, the grid {n}", y.len()));
    }
    // the relative perturbations: J~ = D^-1 J D, D the unknowns' own scales
    let d: Vec<f64> = model.scales(y).iter().map(|s| s.max(1e-300)).collect();
    let mut a = jacobian(model, y);
    for c in 0..n {
        for k in a.col_ptr[c]..a.col_ptr[c + 1] {
            a.values[k] *= d[c] / d[a.row_idx[k]];
        }
    }
    // w J = 0 is (w D) J~ = 0
    let mut w = vec![0.0; n];
    for (j, i) in g.cell_positions() {
        let k = g.n_index(j, i);
        w[k] = g.volume(j, i) * d[k];
    }
    let scale = a.norm1();
    let null_residual = a.transpose_norm(&w) / (scale * norm(&w));
    let apply = |x: &[f64], out: &mut [f64]| {
        let dx: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a * b).collect();
        jvp(model, y, &dx, out);
        out.iter_mut().zip(&d).for_each(|(o, b)| *o /= b);
    };
    let op = Operator {
        matrix: &a,
        apply: &apply,
        deflate: Some(&w),
    };
    let (pairs, passes) = eigenpairs(&op, &Options::new(count))?;
    let modes = pairs
        .iter()
        .map(|p| {
            // the vector is of relative perturbations already
            let k = (0..n)
                .max_by(|&a, &b| p.vector[a].norm().total_cmp(&p.vector[b].norm()))
                .expect("unknowns");
            let (field, a, b) = g.locate(k);
            let (r, z) = match field {
                Field::Density | Field::Temperature => (g.r_centre(b), g.z_centre(a)),
                Field::RadialVelocity => g.face_position(Dir::R, a, b),
                Field::AxialVelocity => g.face_position(Dir::Z, a, b),
            };
            Mode {
                re: p.value.re,
                im: p.value.im,
                field,
                z,
                r,
                residual: p.residual,
            }
        })
        .collect();
    let mut out = Stability {
        modes,
        passes,
        scale,
        null_residual,
        stable: true,
    };
    out.stable = !out.modes.iter().any(|m| out.unstable(m));
    Ok(out)
}

/// Every eigenvalue of J at `y`, by the dense eigensolver: for checks on small grids.
pub fn dense_spectrum(model: &Model, y: &[f64]) -> Result<Vec<c64>, String> {
    let a = jacobian(model, y);
    let n = a.n;
    let mut m = Mat::<f64>::zeros(n, n);
    for c in 0..n {
        for k in a.col_ptr[c]..a.col_ptr[c + 1] {
            m[(a.row_idx[k], c)] = a.values[k];
        }
    }
    m.eigenvalues()
        .map_err(|e| format!("dense eigenproblem failed: {e:?}"))
}

#[cfg(test)]
#[path = "stability_tests.rs"]
mod tests;
