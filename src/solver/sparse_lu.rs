//! faer's supernodal sparse LU with a column ordering of our choice.
//!
//! faer's `factorize_symbolic_lu` always orders the columns by COLAMD, and its
//! `SymbolicLu` cannot be built with another permutation (its fields are private). This
//! module drives the same public lower-level steps as `factorize_symbolic_lu` does on its
//! supernodal path (the column elimination tree, its postorder, the column counts of the
//! Cholesky factor of A^T A, the supernodal symbolic LU) with a given column order, and
//! the numeric factorization and the solves as `SymbolicLu::factorize_numeric_lu` and
//! `LuRef::solve_in_place_with_conj` do, with the row pivoting of the numeric
//! factorization. With the COLAMD order ([`SymbolicLu::colamd`]) it is faer's LU of the
//! row-equilibrated matrix.
//!
//! Rows are equilibrated before the factorization: each row of A is scaled by the power of
//! two nearest below the inverse of its largest magnitude, D A x = D b, which is exact in
//! floating point. Partial pivoting picks the largest entry of each column, and our
//! Jacobians' rows differ by orders of magnitude (a continuity row carries densities, an
//! energy row temperatures times densities, and cells of the near-vacuum under the lid
//! carry almost nothing), so unscaled it pivots off the diagonal where a neighbouring row
//! merely has larger units. faer's supernodal LU builds each supernode's rows from the
//! pivots actually taken, so those pivots cost fill. Equilibrated, the 40 x 144 Newton
//! finish's factorizations took 0.15 s instead of 0.19 s, and the 128 x 256 run's peak
//! memory fell from 1.70 to 1.38-1.41 GiB.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::{Perm, PermRef};
use faer::reborrow::ReborrowMut;
use faer::sparse::linalg::lu::supernodal::{
    SupernodalLu, SymbolicSupernodalLu, factorize_supernodal_numeric_lu,
    factorize_supernodal_numeric_lu_scratch, factorize_supernodal_symbolic_lu,
    factorize_supernodal_symbolic_lu_scratch, solve_in_place_scratch,
};
use faer::sparse::linalg::{LuError, colamd, qr};
use faer::sparse::{FaerError, SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// The symbolic LU of a square pattern with a fixed column order.
#[derive(Debug, Clone)]
pub struct SymbolicLu {
    supernodal: SymbolicSupernodalLu<usize>,
    col_perm: Perm<usize>,
    /// The pattern of A^T, and for each of its entries the index of that entry in A's.
    transpose: SymbolicSparseColMat<usize>,
    from_a: Vec<usize>,
    /// The pattern's number of entries, n.
    nnz: usize,
    n: usize,
    /// The column counts of the Cholesky factor of A^T A in the column order: the bound of
    /// each column's entries in L and in U.
    col_counts: Vec<usize>,
}

/// The numeric LU of a matrix with the pattern of a [`SymbolicLu`], its row pivoting and
/// its scratch.
pub struct NumericLu {
    lu: SupernodalLu<usize, f64>,
    row_fwd: Vec<usize>,
    row_inv: Vec<usize>,
    /// The power of two each row of A is scaled by: the factors are those of D A.
    row_scale: Vec<f64>,
    /// The values of D A, and of its transpose.
    values: Vec<f64>,
    transpose_values: Vec<f64>,
    scratch: MemBuffer,
}

impl SymbolicLu {
    /// The symbolic LU of `a` whose k-th eliminated column is `order[k]`.
    pub fn new(a: SymbolicSparseColMatRef<'_, usize>, order: &[usize]) -> Result<Self, FaerError> {
        let n = a.ncols();
        assert_eq!(a.nrows(), n, "a square pattern");
        assert_eq!(order.len(), n, "an order of every column");
        let mut inverse = vec![0; n];
        for (k, &c) in order.iter().enumerate() {
            inverse[c] = k;
        }
        let col_perm = Perm::new_checked(order.into(), inverse.into(), n);
        let (transpose, from_a) = transpose(a);
        let req = StackReq::any_of(&[
            qr::col_etree_scratch::<usize>(n, n),
            qr::postorder_scratch::<usize>(n),
            qr::column_counts_aat_scratch::<usize>(n, n),
            factorize_supernodal_symbolic_lu_scratch::<usize>(n, n),
        ]);
        let mut mem = MemBuffer::try_new(req).map_err(|_| FaerError::OutOfMemory)?;
        let mut etree = vec![0usize; n];
        let etree = qr::col_etree(
            a,
            Some(col_perm.as_ref()),
            &mut etree,
            MemStack::new(&mut mem),
        );
        let mut post = vec![0usize; n];
        qr::postorder(&mut post, etree, MemStack::new(&mut mem));
        let mut col_counts = vec![0usize; n];
        let mut min_col = vec![0usize; n];
        qr::column_counts_ata(
            &mut col_counts,
            &mut min_col,
            transpose.as_ref(),
            Some(col_perm.as_ref()),
            etree,
            &post,
            MemStack::new(&mut mem),
        );
        let supernodal = factorize_supernodal_symbolic_lu(
            a,
            Some(col_perm.as_ref()),
            &min_col,
            etree,
            &col_counts,
            MemStack::new(&mut mem),
            Default::default(),
        )?;
        Ok(Self {
            supernodal,
            col_perm,
            transpose,
            from_a,
            nnz: a.compute_nnz(),
            n,
            col_counts,
        })
    }

    /// The symbolic LU of `a` with faer's COLAMD order (that of `factorize_symbolic_lu`).
    pub fn colamd(a: SymbolicSparseColMatRef<'_, usize>) -> Result<Self, FaerError> {
        Self::new(a, &colamd_order(a)?)
    }

    /// The column order: the k-th eliminated column is `order()[k]`.
    pub fn order(&self) -> &[usize] {
        self.col_perm.as_ref().arrays().0
    }

    /// The bound of the entries of L + U from A^T A's Cholesky factor (without the
    /// diagonal counted twice).
    pub fn fill_bound(&self) -> usize {
        2 * self.col_counts.iter().sum::<usize>() - self.n
    }

    /// The flops of a Cholesky factorization of A^T A in the column order (the sum of the
    /// squares of its column counts): an estimate of the cost of the numeric LU.
    pub fn flop_estimate(&self) -> f64 {
        self.col_counts.iter().map(|&c| (c as f64).powi(2)).sum()
    }

    /// Numeric factors for this pattern, not yet factorized, with their scratch.
    pub fn numeric(&self) -> NumericLu {
        let req = StackReq::any_of(&[
            factorize_supernodal_numeric_lu_scratch::<usize, f64>(
                &self.supernodal,
                Default::default(),
            ),
            solve_in_place_scratch::<usize, f64>(self.n, 1, Par::Seq),
        ]);
        NumericLu {
            lu: SupernodalLu::new(),
            row_fwd: vec![0; self.n],
            row_inv: vec![0; self.n],
            row_scale: vec![1.0; self.n],
            values: Vec::new(),
            transpose_values: vec![0.0; self.nnz],
            scratch: MemBuffer::new(req),
        }
    }

    /// Factorize `a` (the pattern of this symbolic LU) into `numeric`.
    pub fn factorize(
        &self,
        numeric: &mut NumericLu,
        a: SparseColMatRef<'_, usize, f64>,
    ) -> Result<(), LuError> {
        assert_eq!(a.compute_nnz(), self.nnz, "the pattern of the symbolic LU");
        equilibrate_rows(a, &mut numeric.row_scale, &mut numeric.values);
        for (t, &k) in numeric.transpose_values.iter_mut().zip(&self.from_a) {
            *t = numeric.values[k];
        }
        let a = SparseColMatRef::new(a.symbolic(), &numeric.values);
        let at = SparseColMatRef::new(self.transpose.as_ref(), &numeric.transpose_values);
        factorize_supernodal_numeric_lu(
            &mut numeric.row_fwd,
            &mut numeric.row_inv,
            &mut numeric.lu,
            a,
            at,
            self.col_perm.as_ref(),
            &self.supernodal,
            Par::Seq,
            MemStack::new(&mut numeric.scratch),
            Default::default(),
        )
    }

    /// Overwrite `rhs` with A^-1 rhs (A^-T rhs if `transpose`) by the factors `numeric`:
    /// (D A)^-1 (D rhs), or D (D A)^-T rhs.
    pub fn solve_in_place(
        &self,
        numeric: &mut NumericLu,
        mut rhs: MatMut<'_, f64>,
        transpose: bool,
    ) {
        let scale = |rhs: &mut MatMut<'_, f64>, d: &[f64]| {
            for j in 0..rhs.ncols() {
                for (i, &d) in d.iter().enumerate() {
                    rhs[(i, j)] *= d;
                }
            }
        };
        if !transpose {
            scale(&mut rhs, &numeric.row_scale);
        }
        self.solve_scaled(numeric, rhs.rb_mut(), transpose);
        if transpose {
            scale(&mut rhs, &numeric.row_scale);
        }
    }

    /// Overwrite `rhs` with (D A)^-1 rhs ((D A)^-T rhs if `transpose`).
    fn solve_scaled(&self, numeric: &mut NumericLu, rhs: MatMut<'_, f64>, transpose: bool) {
        let row_perm = PermRef::new_checked(&numeric.row_fwd, &numeric.row_inv, self.n);
        let stack = MemStack::new(&mut numeric.scratch);
        let (lu, col_perm) = (&numeric.lu, self.col_perm.as_ref());
        if transpose {
            lu.solve_transpose_in_place_with_conj(
                row_perm,
                col_perm,
                Conj::No,
                rhs,
                Par::Seq,
                stack,
            );
        } else {
            lu.solve_in_place_with_conj(row_perm, col_perm, Conj::No, rhs, Par::Seq, stack);
        }
    }
}

/// The exact row equilibration of `a`: `scale[i]` the power of two 2^-e with 2^e <= max_j
/// |a_ij| < 2^(e+1) (1 for a row of zeros or of non-finite entries, clamped to the normal
/// range), and `values` those of D A.
fn equilibrate_rows(a: SparseColMatRef<'_, usize, f64>, scale: &mut [f64], values: &mut Vec<f64>) {
    let mut largest = vec![0.0_f64; a.nrows()];
    for j in 0..a.ncols() {
        for (&i, v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            largest[i] = largest[i].max(v.abs());
        }
    }
    for (d, m) in scale.iter_mut().zip(&largest) {
        *d = if m.is_finite() && *m > 0.0 {
            (-m.log2().floor()).clamp(-1000.0, 1000.0).exp2()
        } else {
            1.0
        };
    }
    values.clear();
    values.resize(a.val().len(), 0.0);
    for j in 0..a.ncols() {
        for (k, &i) in a.col_range(j).zip(a.row_idx_of_col_raw(j)) {
            values[k] = a.val()[k] * scale[i];
        }
    }
}

/// faer's COLAMD column order of `a` (the k-th eliminated column is `order[k]`).
fn colamd_order(a: SymbolicSparseColMatRef<'_, usize>) -> Result<Vec<usize>, FaerError> {
    let (m, n) = (a.nrows(), a.ncols());
    let mut fwd = vec![0usize; n];
    let mut inv = vec![0usize; n];
    let mut mem = MemBuffer::try_new(colamd::order_scratch::<usize>(m, n, a.compute_nnz()))
        .map_err(|_| FaerError::OutOfMemory)?;
    colamd::order(
        &mut fwd,
        &mut inv,
        a,
        Default::default(),
        MemStack::new(&mut mem),
    )?;
    Ok(fwd)
}

/// The pattern of A^T in compressed columns (rows sorted), and for each of its entries the
/// index of that entry among A's.
fn transpose(a: SymbolicSparseColMatRef<'_, usize>) -> (SymbolicSparseColMat<usize>, Vec<usize>) {
    let (m, n) = (a.nrows(), a.ncols());
    let mut col_ptr = vec![0usize; m + 1];
    for j in 0..n {
        for &i in a.row_idx_of_col_raw(j) {
            col_ptr[i + 1] += 1;
        }
    }
    for i in 0..m {
        col_ptr[i + 1] += col_ptr[i];
    }
    let nnz = col_ptr[m];
    let mut next = col_ptr.clone();
    let mut row_idx = vec![0usize; nnz];
    let mut from_a = vec![0usize; nnz];
    for j in 0..n {
        for (k, &i) in a.col_range(j).zip(a.row_idx_of_col_raw(j)) {
            row_idx[next[i]] = j;
            from_a[next[i]] = k;
            next[i] += 1;
        }
    }
    (
        SymbolicSparseColMat::new_checked(n, m, col_ptr, None, row_idx),
        from_a,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::MemBuffer;
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::linalg::lu::{LuRef, LuSymbolicParams, factorize_symbolic_lu};

    /// An unsymmetric matrix on an nx x ny grid: each unknown coupled to its eight
    /// neighbours with pseudo-random values, the diagonal small enough that partial
    /// pivoting swaps rows.
    fn matrix(nx: usize, ny: usize) -> (SymbolicSparseColMat<usize>, Vec<f64>) {
        let n = nx * ny;
        let mut col_ptr = vec![0];
        let (mut row_idx, mut values) = (Vec::new(), Vec::new());
        let mut seed = 0.3_f64;
        for c in 0..n {
            let (x, y) = (c % nx, c / nx);
            for yy in y.saturating_sub(1)..(y + 2).min(ny) {
                for xx in x.saturating_sub(1)..(x + 2).min(nx) {
                    seed = (seed * 997.0 + 0.123).fract();
                    let r = yy * nx + xx;
                    row_idx.push(r);
                    values.push(if r == c { 0.1 * seed } else { seed - 0.5 });
                }
            }
            col_ptr.push(row_idx.len());
        }
        (
            SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
            values,
        )
    }

    /// Replace each stored entry a_ij of the pattern by `f(i, j, a_ij)`.
    fn map_entries(
        pattern: &SymbolicSparseColMat<usize>,
        values: &mut [f64],
        f: impl Fn(usize, usize, f64) -> f64,
    ) {
        for j in 0..pattern.ncols() {
            for (k, &i) in pattern.col_range(j).zip(pattern.row_idx_of_col_raw(j)) {
                values[k] = f(i, j, values[k]);
            }
        }
    }

    fn residual(a: SparseColMatRef<'_, usize, f64>, x: &[f64], b: &[f64], t: bool) -> f64 {
        let mut ax = vec![0.0; b.len()];
        for j in 0..a.ncols() {
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                if t {
                    ax[j] += v * x[i];
                } else {
                    ax[i] += v * x[j];
                }
            }
        }
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let d: Vec<f64> = ax.iter().zip(b).map(|(p, q)| p - q).collect();
        norm(&d) / norm(b)
    }

    /// The componentwise backward error of x for A x = b (A^T x = b if `t`): max over rows
    /// of |A x - b|_i / (|A| |x| + |b|)_i, which row scaling leaves unchanged.
    fn backward_error(a: SparseColMatRef<'_, usize, f64>, x: &[f64], b: &[f64], t: bool) -> f64 {
        let (mut ax, mut size) = (
            vec![0.0; b.len()],
            b.iter().map(|v| v.abs()).collect::<Vec<_>>(),
        );
        for j in 0..a.ncols() {
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                let (row, col) = if t { (j, i) } else { (i, j) };
                ax[row] += v * x[col];
                size[row] += (v * x[col]).abs();
            }
        }
        (0..b.len())
            .map(|i| (ax[i] - b[i]).abs() / size[i])
            .fold(0.0, f64::max)
    }

    /// With COLAMD's order the factors are faer's own of the row-equilibrated matrix: the
    /// solution is the same to the bit as that of `factorize_symbolic_lu` and `LuRef` on
    /// D A x = D b, with D a power of two per row, the reciprocal of the row's largest
    /// magnitude rounded down to one (rows here scaled by 2^-3 .. 2^3 times up to 0.5).
    #[test]
    fn with_colamd_the_solve_is_faers_to_the_bit() {
        let (pattern, mut values) = matrix(17, 23);
        let n = pattern.ncols();
        map_entries(&pattern, &mut values, |i, _, v| {
            v * 2f64.powi((i % 7) as i32 - 3)
        });
        let a = SparseColMatRef::new(pattern.as_ref(), &values);
        let b: Vec<f64> = (0..n).map(|k| (k as f64 * 0.618).fract() - 0.5).collect();
        let mut largest = vec![0.0_f64; n];
        for j in 0..n {
            for (&i, v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                largest[i] = largest[i].max(v.abs());
            }
        }
        // the power of two 2^-e with 2^e <= largest < 2^(e+1), found by halving
        let d: Vec<f64> = largest
            .iter()
            .map(|&m| {
                let mut p = 1.0;
                while m * p >= 2.0 {
                    p *= 0.5;
                }
                while m * p < 1.0 {
                    p *= 2.0;
                }
                p
            })
            .collect();
        let mut scaled = values.clone();
        map_entries(&pattern, &mut scaled, |i, _, v| v * d[i]);
        let da = SparseColMatRef::new(pattern.as_ref(), &scaled);
        let ours = SymbolicLu::colamd(pattern.as_ref()).expect("symbolic LU");
        let mut numeric = ours.numeric();
        ours.factorize(&mut numeric, a).expect("numeric LU");
        let mut x = b.clone();
        ours.solve_in_place(
            &mut numeric,
            MatMut::from_column_major_slice_mut(&mut x, n, 1),
            false,
        );

        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_lu(pattern.as_ref(), params).expect("symbolic LU");
        assert_eq!(symbolic.col_perm().arrays().0, ours.order());
        let mut mem = MemBuffer::new(
            symbolic
                .factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default())
                .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq)),
        );
        let mut faer_numeric = faer::sparse::linalg::lu::NumericLu::new();
        symbolic
            .factorize_numeric_lu(
                &mut faer_numeric,
                da,
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .expect("numeric LU");
        let mut y: Vec<f64> = b.iter().zip(&d).map(|(b, d)| b * d).collect();
        LuRef::new_unchecked(&symbolic, &faer_numeric).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut y, n, 1),
            Par::Seq,
            MemStack::new(&mut mem),
        );
        assert_eq!(x, y);
        assert!(residual(a, &x, &b, false) < 1e-12);
    }

    /// Any column order gives the solution of A x = b and A^T x = b, also when the values
    /// change and the same symbolic LU is factorized again.
    #[test]
    fn any_order_solves_the_system_and_its_transpose() {
        let (pattern, mut values) = matrix(13, 11);
        let n = pattern.ncols();
        let b: Vec<f64> = (0..n).map(|k| (k as f64 * 0.377).fract() - 0.5).collect();
        let orders: [Vec<usize>; 3] = [
            (0..n).collect(),
            (0..n).rev().collect(),
            (0..n).map(|k| (k * 37) % n).collect(),
        ];
        for order in &orders {
            let symbolic = SymbolicLu::new(pattern.as_ref(), order).expect("symbolic LU");
            assert_eq!(symbolic.order(), order.as_slice());
            let mut numeric = symbolic.numeric();
            for round in 0..2 {
                if round == 1 {
                    values.iter_mut().for_each(|v| *v = 1.0 - *v);
                }
                let a = SparseColMatRef::new(pattern.as_ref(), &values);
                symbolic.factorize(&mut numeric, a).expect("numeric LU");
                for transpose in [false, true] {
                    let mut x = b.clone();
                    let rhs = MatMut::from_column_major_slice_mut(&mut x, n, 1);
                    symbolic.solve_in_place(&mut numeric, rhs, transpose);
                    let r = residual(a, &x, &b, transpose);
                    assert!(r < 1e-12, "order {:?}..: residual {r:e}", &order[..3]);
                }
            }
        }
    }

    /// Rows scaled by powers of ten (as a Jacobian's rows carry different units) over a
    /// diagonally dominant matrix: equilibrated, partial pivoting keeps every pivot on the
    /// diagonal, so the row order of the factors is the column order; unscaled it swaps rows
    /// toward the rows of larger units.
    #[test]
    fn equilibrated_rows_pivot_on_the_diagonal() {
        let (pattern, mut values) = matrix(12, 10);
        let n = pattern.ncols();
        map_entries(&pattern, &mut values, |i, j, v| {
            (if i == j { 9.0 } else { v }) * 10f64.powi((i % 5) as i32 * 2 - 4)
        });
        let a = SparseColMatRef::new(pattern.as_ref(), &values);
        let symbolic = SymbolicLu::colamd(pattern.as_ref()).expect("symbolic LU");
        let mut numeric = symbolic.numeric();
        symbolic.factorize(&mut numeric, a).expect("numeric LU");
        assert!(
            numeric.row_scale.iter().any(|&d| d != 1.0),
            "the rows are scaled"
        );
        assert_eq!(
            numeric.row_fwd,
            symbolic.order(),
            "the pivots are the diagonal's"
        );
        let b: Vec<f64> = (0..n).map(|k| (k as f64 * 0.377).fract() - 0.5).collect();
        for transpose in [false, true] {
            let mut x = b.clone();
            let rhs = MatMut::from_column_major_slice_mut(&mut x, n, 1);
            symbolic.solve_in_place(&mut numeric, rhs, transpose);
            let r = backward_error(a, &x, &b, transpose);
            assert!(r < 1e-14, "transpose {transpose}: backward error {r:e}");
        }
    }
}
