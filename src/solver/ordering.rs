//! The column ordering of the sparse LU of a matrix on the grid: a geometric nested
//! dissection, a band (the unknowns by position along the grid's longer side), or faer's
//! COLAMD.
//!
//! Every unknown has a position on the staggered grid in half-cell units ([`positions`]):
//! a cell (j, i) at (2j + 1, 2i + 1), a radial face (j, f) at (2j + 1, 2f), an axial face
//! (g, i) at (2g, 2i + 1). The matrix couples unknowns at most [`reach`] apart along each
//! axis (measured from its pattern: 2 half cells for the stencil). The LU with partial
//! pivoting (faer's supernodal LU, à la SuperLU) eliminates the columns in the order given
//! and its fill lies within the Cholesky factor of A^T A, whose graph reaches twice as far
//! as A's. [`nested_dissection`] splits the bounding box of the unknowns across its longer
//! side by a strip one A^T A reach wide, so that no column on one side shares a row of A
//! with a column on the other, orders the two halves first (recursively), the strip last,
//! and a block of at most [`LEAF`] unknowns by position. Separators one A reach wide do not
//! separate A^T A, and their fill is 2.5 times as large.
//!
//! On the Fig. 9 case's BDF iteration matrix (`examples/lu_ordering.rs`) nested dissection
//! factorized 40 x 144 about 15% and 128 x 256 about 20% faster than COLAMD, with 35-40%
//! less factor memory (the triangular solves, memory bound, are faster by about as much as
//! the memory allows); on grids 20 cells wide or narrower COLAMD was faster, so
//! [`ColumnOrder::for_grid`] took COLAMD there until 2026-12-24. Since then it takes the
//! band ([`band`]) there: the same example factorized with it as fast as with COLAMD or
//! faster on every narrow grid tried (10 x 24, 10 x 36, the half grids 5 x 12 and 5 x 18,
//! 12 x 24, 20 x 72, 16 x 200, 20 x 200, 23 x 100, 40 x 10: 0-15% faster, with 0-30% less
//! factor memory, except 20 x 200: the same time, 40% more memory), and its order costs a
//! sort where faer's COLAMD took 6 ms at 10 x 24, 10 ms at 10 x 36, 39 ms at 20 x 72 and
//! 115 ms at 20 x 200, more than three numeric factorizations each, on the critical path
//! of every run (the march and the solve alongside it wait for the shared analysis). At
//! 24 x 24 and 32 x 32 the band was 20-50% slower than either, and on the narrow grids
//! near square 10-20% slower, where nested dissection was as fast as COLAMD: those
//! ([`BAND_ASPECT`]) are dissected.
//!
//! METIS nested dissection (`METIS_NodeND` through `metis-sys` 0.3, which builds its
//! vendored C with the C compiler alone) was tried on 2026-12-18 in the same example and not
//! kept. On the graph of A + A^T it factorized 40 x 144 six times slower than the geometric
//! dissection (its separators do not separate A^T A); on A^T A, postordered by the column
//! elimination tree, with one vertex per unknown or per cell, it tied at 40 x 144
//! (0.119-0.125 against 0.119-0.122 s, solves 7.1-7.7 against 7.1-7.4 ms) and was 1-5%
//! slower at 128 x 256 (1.71-1.81 against 1.62-1.73 s), with 20-50% more factor memory
//! (79-100 against 66 MiB, 807-818 against 684 MiB), and 30% slower than COLAMD at 10 x 36; its
//! order also took 0.5-1.8 s to compute at 128 x 256 against 0.1 s.

use crate::discretization::grid::{Field, Grid};
use crate::solver::sparse_lu::SymbolicLu;
use faer::sparse::{FaerError, SymbolicSparseColMatRef};

/// Grids narrower than this many cells (along r or z) are ordered as a band: on the Fig. 9
/// case's iteration matrix COLAMD factorized 10 x 36, 20 x 72, 16 x 200 and 20 x 200
/// 10-30% faster than nested dissection, and the band as fast as COLAMD; nested dissection
/// was 10-20% faster on 24 x 24, 24 x 72, 24 x 200, 32 x 32 and wider grids
/// (`examples/lu_ordering.rs`).
pub const MIN_WIDTH: usize = 24;

/// A narrow grid is ordered as a band only if its longer side is at least this many times
/// its shorter: on grids near square the band factorized 10-20% slower than COLAMD and
/// nested dissection (16 x 16, 20 x 20, 23 x 23; nested dissection as fast as COLAMD or
/// faster), at 1.5 and beyond as fast as COLAMD or faster (16 x 24, 12 x 24, 16 x 32,
/// 20 x 40, 10 x 16) and faster than nested dissection (`examples/lu_ordering.rs`).
pub const BAND_ASPECT: f64 = 1.5;

/// How the columns of the sparse LU of a matrix on the grid are ordered.
#[derive(Clone, Debug, Default)]
pub enum ColumnOrder {
    /// faer's COLAMD, as its `factorize_symbolic_lu` orders.
    #[default]
    Colamd,
    /// [`nested_dissection`] of the unknowns at these positions ([`positions`]).
    NestedDissection(Vec<(usize, usize)>),
    /// [`band`] of the unknowns at these positions.
    Band(Vec<(usize, usize)>),
}

impl ColumnOrder {
    /// The order for a matrix on `grid`: nested dissection, or the band on a grid narrower
    /// than [`MIN_WIDTH`] whose longer side is at least [`BAND_ASPECT`] times its shorter.
    pub fn for_grid(grid: &Grid) -> Self {
        let (short, long) = (grid.nr.min(grid.nz), grid.nr.max(grid.nz));
        if short < MIN_WIDTH && long as f64 >= BAND_ASPECT * short as f64 {
            ColumnOrder::Band(positions(grid))
        } else {
            Self::nested_dissection(grid)
        }
    }

    /// Nested dissection on `grid`, whatever its size.
    pub fn nested_dissection(grid: &Grid) -> Self {
        ColumnOrder::NestedDissection(positions(grid))
    }

    /// The symbolic LU of `a` (square, its unknowns numbered as the grid's) in this order.
    pub fn symbolic_lu(
        &self,
        a: SymbolicSparseColMatRef<'_, usize>,
    ) -> Result<SymbolicLu, FaerError> {
        match self {
            ColumnOrder::Colamd => SymbolicLu::colamd(a),
            ColumnOrder::NestedDissection(positions) => {
                assert_eq!(positions.len(), a.ncols(), "a matrix on the grid");
                let pattern: Vec<(usize, usize)> = (0..a.ncols())
                    .flat_map(|c| a.row_idx_of_col_raw(c).iter().map(move |&r| (r, c)))
                    .collect();
                SymbolicLu::new(a, &nested_dissection(positions, &pattern))
            }
            ColumnOrder::Band(positions) => {
                assert_eq!(positions.len(), a.ncols(), "a matrix on the grid");
                SymbolicLu::new(a, &band(positions))
            }
        }
    }
}

/// The position (z, r) of every unknown of `grid` in half-cell units, in the numbering of
/// [`Grid::locate`](crate::discretization::grid::Grid::locate).
pub fn positions(grid: &Grid) -> Vec<(usize, usize)> {
    (0..grid.unknowns())
        .map(|k| match grid.locate(k) {
            (Field::Density | Field::Temperature, j, i) => (2 * j + 1, 2 * i + 1),
            (Field::RadialVelocity, j, f) => (2 * j + 1, 2 * f),
            (Field::AxialVelocity, g, i) => (2 * g, 2 * i + 1),
        })
        .collect()
}

/// Blocks of at most this many unknowns are not split further.
pub const LEAF: usize = 64;

/// The reach (along z, along r) of a matrix with `pattern` (row, column) whose unknowns
/// are at `positions`: the largest distance along each axis of two coupled unknowns.
pub fn reach(positions: &[(usize, usize)], pattern: &[(usize, usize)]) -> (usize, usize) {
    pattern.iter().fold((0, 0), |(z, r), &(row, col)| {
        let (a, b) = (positions[row], positions[col]);
        (z.max(a.0.abs_diff(b.0)), r.max(a.1.abs_diff(b.1)))
    })
}

/// The column order of the unknowns at `positions` as a band: by position along the longer
/// side of their bounding box first, across it second (a leaf of [`nested_dissection`]
/// that holds them all). Its fill lies within a band of the width of the shorter side.
pub fn band(positions: &[(usize, usize)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..positions.len()).collect();
    sort_along(&mut order, positions);
    order
}

/// The column order (the k-th column eliminated is `order[k]`) of a square matrix with
/// `pattern` whose unknowns are at `positions`, by nested dissection with separators of
/// A^T A's graph.
pub fn nested_dissection(positions: &[(usize, usize)], pattern: &[(usize, usize)]) -> Vec<usize> {
    let (z, r) = reach(positions, pattern);
    nested_dissection_with(positions, (2 * z, 2 * r), LEAF)
}

/// [`nested_dissection`] with separating strips `width` (along z, along r) wide and blocks
/// of at most `leaf` unknowns left whole: any two unknowns on the two sides of a strip are
/// more than its width apart.
pub fn nested_dissection_with(
    positions: &[(usize, usize)],
    width: (usize, usize),
    leaf: usize,
) -> Vec<usize> {
    let mut order = Vec::with_capacity(positions.len());
    dissect(
        (0..positions.len()).collect(),
        positions,
        width,
        leaf.max(1),
        &mut order,
    );
    order
}

/// Append the order of `set` to `order`: its halves' first, then its strip; a leaf by
/// position.
fn dissect(
    mut set: Vec<usize>,
    positions: &[(usize, usize)],
    width: (usize, usize),
    leaf: usize,
    order: &mut Vec<usize>,
) {
    match split(&set, positions, width, leaf) {
        None => {
            sort_along(&mut set, positions);
            order.extend_from_slice(&set);
        }
        Some([left, right, strip]) => {
            dissect(left, positions, width, leaf, order);
            dissect(right, positions, width, leaf, order);
            order.extend_from_slice(&strip);
        }
    }
}

/// The extent (lowest, highest) of `set` along z and along r.
fn extents(set: &[usize], positions: &[(usize, usize)]) -> [(usize, usize); 2] {
    set.iter().fold([(usize::MAX, 0); 2], |[z, r], &k| {
        let (pz, pr) = positions[k];
        [(z.0.min(pz), z.1.max(pz)), (r.0.min(pr), r.1.max(pr))]
    })
}

/// Sort `set` by position along its longer side first (a band as wide as its shorter side).
fn sort_along(set: &mut [usize], positions: &[(usize, usize)]) {
    let [z, r] = extents(set, positions);
    if r.1 - r.0 > z.1 - z.0 {
        set.sort_unstable_by_key(|&k| (positions[k].1, positions[k].0, k));
    } else {
        set.sort_unstable_by_key(|&k| (positions[k], k));
    }
}

/// The first split of `set`: its unknowns left of the strip, right of it, and in it (the
/// strip sorted along its length), or `None` when `set` is a leaf.
fn split(
    set: &[usize],
    positions: &[(usize, usize)],
    width: (usize, usize),
    leaf: usize,
) -> Option<[Vec<usize>; 3]> {
    if set.len() <= leaf {
        return None;
    }
    let [z, r] = extents(set, positions);
    // split across r (a strip of constant r) if the block is wider than tall
    let across_r = r.1 - r.0 > z.1 - z.0;
    let ((lo, hi), w) = if across_r { (r, width.1) } else { (z, width.0) };
    let axis = |k: usize| {
        if across_r {
            positions[k].1
        } else {
            positions[k].0
        }
    };
    // the strip [s, s + w) across the middle; both sides keep unknowns
    let s = (lo + hi).div_ceil(2).checked_sub(w / 2)?;
    if s <= lo || s + w > hi {
        return None;
    }
    let mut parts: [Vec<usize>; 3] = Default::default();
    for &k in set {
        let c = axis(k);
        let side = if c < s {
            0
        } else if c >= s + w {
            1
        } else {
            2
        };
        parts[side].push(k);
    }
    sort_along(&mut parts[2], positions);
    Some(parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::balances::Model;
    use crate::model::Physics;

    #[test]
    fn the_order_is_a_permutation_whose_first_split_separates_the_columns() {
        for (nr, nz) in [(12, 20), (20, 8), (3, 4)] {
            let model = Model::new(Grid::new(nr, nz, 3.0, 6.0), Physics::for_tests());
            let pos = positions(&model.grid);
            let pattern = model.sparsity();
            let order = nested_dissection(&pos, pattern);
            let mut seen = vec![false; pos.len()];
            for &k in &order {
                assert!(!seen[k], "{nr} x {nz}: {k} twice");
                seen[k] = true;
            }
            assert!(seen.iter().all(|&s| s), "{nr} x {nz}: not all unknowns");
            if nr * nz < 20 {
                continue;
            }
            // the first split: no row of A has columns on both sides (A^T A separated),
            // and the order runs through the left side, the right side, then the strip
            let (z, r) = reach(&pos, pattern);
            let all: Vec<usize> = (0..pos.len()).collect();
            let [left, right, strip] = split(&all, &pos, (2 * z, 2 * r), LEAF).expect("a split");
            assert!(!left.is_empty() && !right.is_empty() && !strip.is_empty());
            let mut side = vec![2; pos.len()];
            left.iter().for_each(|&k| side[k] = 0);
            right.iter().for_each(|&k| side[k] = 1);
            let mut touches = vec![[false; 2]; pos.len()];
            for &(row, col) in pattern {
                if side[col] < 2 {
                    touches[row][side[col]] = true;
                }
            }
            assert!(
                touches.iter().all(|t| !(t[0] && t[1])),
                "{nr} x {nz}: a row couples both halves"
            );
            let sorted = |mut v: Vec<usize>| {
                v.sort_unstable();
                v
            };
            let (a, rest) = order.split_at(left.len());
            let (b, c) = rest.split_at(right.len());
            assert_eq!(sorted(a.to_vec()), sorted(left), "{nr} x {nz}: left first");
            assert_eq!(sorted(b.to_vec()), sorted(right), "{nr} x {nz}: right next");
            assert_eq!(c, strip.as_slice(), "{nr} x {nz}: strip last");
        }
    }

    /// The band is a permutation that runs along the longer side of the grid.
    #[test]
    fn the_band_runs_along_the_longer_side() {
        for (nr, nz, along_z) in [(10, 36, true), (40, 10, false), (1, 12, true)] {
            let grid = Grid::new(nr, nz, 3.0, 6.0);
            let pos = positions(&grid);
            let order = band(&pos);
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert!(sorted.iter().copied().eq(0..pos.len()), "{nr} x {nz}");
            let along = |k: usize| if along_z { pos[k].0 } else { pos[k].1 };
            assert!(
                order.windows(2).all(|w| along(w[0]) <= along(w[1])),
                "{nr} x {nz}: not along {}",
                if along_z { "z" } else { "r" }
            );
            assert!(matches!(ColumnOrder::for_grid(&grid), ColumnOrder::Band(_)));
        }
    }

    /// I - c J (c = 10) at a generic state solved with the grid's order (nested dissection
    /// on a grid wide enough for it or near square, the band on a narrow one) and with
    /// COLAMD: residuals as small, the same solution to round-off.
    #[test]
    fn the_grids_order_and_colamd_solve_alike() {
        for (nr, nz) in [(24, 26), (10, 30), (16, 18)] {
            let model = Model::new(Grid::new(nr, nz, 3.0, 6.0), Physics::for_tests());
            let order = ColumnOrder::for_grid(&model.grid);
            match (nr, &order) {
                (24 | 16, ColumnOrder::NestedDissection(_)) | (10, ColumnOrder::Band(_)) => {}
                _ => panic!("{nr} x {nz}: {order:?}"),
            }
            solves_alike(&model, order);
        }
    }

    fn solves_alike(model: &Model, order: ColumnOrder) {
        use crate::discretization::jacobian::{jvp, probe_state};
        use faer::MatMut;
        use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
        let grid = &model.grid;
        let n = grid.unknowns();
        let mut pattern = model.sparsity().to_vec();
        pattern.extend((0..n).map(|k| (k, k)));
        pattern.sort_unstable_by_key(|&(r, c)| (c, r));
        pattern.dedup();
        let mut col_ptr = vec![0];
        let mut values = Vec::with_capacity(pattern.len());
        let x = probe_state(model);
        let (mut seed, mut column) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            seed[c] = 1.0;
            jvp(model, &x, &seed, &mut column);
            seed[c] = 0.0;
            let rows = pattern.partition_point(|&(_, pc)| pc <= c);
            for &(r, _) in &pattern[col_ptr[c]..rows] {
                values.push(f64::from(u8::from(r == c)) - 10.0 * column[r]);
            }
            col_ptr.push(rows);
        }
        let row_idx = pattern.iter().map(|&(r, _)| r).collect();
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let a = SparseColMatRef::new(symbolic.as_ref(), &values);
        let b: Vec<f64> = (0..n).map(|k| (k as f64 * 0.618).fract() - 0.5).collect();
        let solve = |order: ColumnOrder| {
            let lu = order.symbolic_lu(symbolic.as_ref()).expect("symbolic LU");
            let mut numeric = lu.numeric();
            lu.factorize(&mut numeric, a).expect("numeric LU");
            let mut x = b.clone();
            lu.solve_in_place(
                &mut numeric,
                MatMut::from_column_major_slice_mut(&mut x, n, 1),
                false,
            );
            x
        };
        let (nd, colamd) = (solve(order), solve(ColumnOrder::Colamd));
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let residual = |x: &[f64]| {
            let mut r = b.clone();
            for (c, &xc) in x.iter().enumerate() {
                for (&i, &v) in a.row_idx_of_col_raw(c).iter().zip(a.val_of_col(c)) {
                    r[i] -= v * xc;
                }
            }
            norm(&r) / norm(&b)
        };
        let diff: Vec<f64> = nd.iter().zip(&colamd).map(|(p, q)| p - q).collect();
        let relative = norm(&diff) / norm(&colamd);
        // at this rough state the residuals are 6e-11 either way at 24 x 26 (the solutions'
        // difference, 8e-11, is as large), 7e-10 at 16 x 18
        let (r_nd, r_colamd) = (residual(&nd), residual(&colamd));
        let size = format!("{} x {}", grid.nr, grid.nz);
        let bound = if (grid.nr, grid.nz) == (16, 18) {
            1e-8
        } else {
            1e-10
        };
        assert!(
            r_nd < bound && r_nd < 2.0 * r_colamd,
            "{size}: residuals {r_nd:e}, {r_colamd:e}"
        );
        assert!(relative < 1e-9, "{size}: relative difference {relative:e}");
    }
}
