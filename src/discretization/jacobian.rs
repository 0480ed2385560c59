//! The Jacobian of the semi-discrete system: exact directional derivatives with dual
//! numbers, and its sparsity pattern found from the stencil.
//!
//! The stencil reaches at most `REACH` cells or faces in each direction. Probing once with
//! one dual evaluation per "box colour" (field, j mod K, i mod K), K = 2 REACH + 1, gives
//! every structural non-zero: within a colour, the seeded unknowns are K apart, so each row
//! that responds has exactly one candidate column. This costs 4 K^2 evaluations whatever
//! the grid size, where probing column by column costs one vector per unknown.

use crate::discretization::balances::Model;
use crate::discretization::grid::Field;
use crate::scalar::{Dual, Real};
use rayon::prelude::*;

/// How far (in cell or face indices, diagonals included) an unknown influences the
/// right-hand side: one. The unit test below compares the probed pattern with a
/// column-by-column probe on grids large enough for a longer reach to alias, and fails
/// (the probe finds no candidate column) with a reach of 0.
pub const REACH: usize = 1;
const K: usize = 2 * REACH + 1;

/// J(x) v, exactly, by one evaluation in dual numbers.
pub fn jvp(model: &Model, x: &[f64], v: &[f64], out: &mut [f64]) {
    let xd: Vec<Dual> = x.iter().zip(v).map(|(&a, &b)| Dual::new(a, b)).collect();
    let mut yd = vec![Dual::zero(); x.len()];
    model.rhs(&xd, &mut yd);
    for (o, y) in out.iter_mut().zip(&yd) {
        *o = y.d;
    }
}

/// A generic interior state for probing: positive n and T, non-zero velocities, so that no
/// entry of the Jacobian vanishes by accident.
pub fn probe_state(model: &Model) -> Vec<f64> {
    let g = &model.grid;
    let nbar = 0.05;
    (0..g.unknowns())
        .map(|k| {
            let s = ((k as f64) * 0.7548776662).fract();
            match g.locate(k).0 {
                Field::Density => nbar * (1.0 + s),
                Field::Temperature => 1.0 + s,
                _ => 0.1 * (s - 0.45),
            }
        })
        .collect()
}

/// The dense Jacobian at `x` column by column, one JVP per unit vector: the reference
/// that the coloured assemblies are checked against.
#[cfg(test)]
pub(crate) fn column_by_column(model: &Model, x: &[f64]) -> Vec<Vec<f64>> {
    let nu = x.len();
    let mut v = vec![0.0; nu];
    (0..nu)
        .map(|col| {
            let mut out = vec![0.0; nu];
            v[col] = 1.0;
            jvp(model, x, &v, &mut out);
            v[col] = 0.0;
            out
        })
        .collect()
}

/// Structural non-zeros (row, column) of the Jacobian. The probes (one per field and box
/// colour) run on the rayon threads when the run has the machine
/// ([`crate::discretization::colouring::parallel_assembly`]); the sorted pattern is the
/// same either way.
pub fn sparsity_pattern(model: &Model) -> Vec<(usize, usize)> {
    let g = &model.grid;
    let x = probe_state(model);
    let nu = g.unknowns();
    let loc: Vec<(Field, usize, usize)> = (0..nu).map(|k| g.locate(k)).collect();
    let fields = [
        Field::Density,
        Field::Temperature,
        Field::RadialVelocity,
        Field::AxialVelocity,
    ];
    let probes: Vec<(Field, usize, usize)> = fields
        .iter()
        .flat_map(|&f| (0..K).flat_map(move |a0| (0..K).map(move |b0| (f, a0, b0))))
        .collect();
    let probe = |&(field, a0, b0): &(Field, usize, usize)| -> Vec<(usize, usize)> {
        let mut pattern = Vec::new();
        let mut v = vec![0.0; nu];
        let mut out = vec![0.0; nu];
        let mut any = false;
        for (k, &(f, a, b)) in loc.iter().enumerate() {
            let on = f == field && a % K == a0 && b % K == b0;
            v[k] = if on { 1.0 } else { 0.0 };
            any |= on;
        }
        if !any {
            return pattern;
        }
        jvp(model, &x, &v, &mut out);
        for (row, &d) in out.iter().enumerate() {
            if d == 0.0 {
                continue;
            }
            let (_, ar, br) = loc[row];
            // the seeded unknown of this colour nearest the row
            let nearest = |r: usize, c0: usize| -> Option<usize> {
                let off = (c0 + K - r % K) % K;
                let s = r as i64
                    + if off > REACH {
                        off as i64 - K as i64
                    } else {
                        off as i64
                    };
                (s >= 0).then_some(s as usize)
            };
            let col = nearest(ar, a0)
                .zip(nearest(br, b0))
                .and_then(|(a, b)| g.index_of(field, a, b))
                .expect("the stencil reaches further than jacobian::REACH");
            pattern.push((row, col));
        }
        pattern
    };
    let mut pattern: Vec<(usize, usize)> = if crate::discretization::colouring::parallel_assembly()
    {
        probes.par_iter().flat_map_iter(probe).collect()
    } else {
        probes.iter().flat_map(probe).collect()
    };
    pattern.sort_unstable_by_key(|&(r, c)| (c, r));
    pattern.dedup();
    pattern
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::grid::Grid;
    use crate::model::closure::Closure;
    use crate::model::{Losses, Physics};

    /// Every entry that a column-by-column probe finds is in the box-coloured pattern, and
    /// nothing else is: checked on small grids, both closures, with a lossy wall, with the
    /// rarefied-viscosity limit (pointwise: the same pattern as without it), and on
    /// stretched grids (the same stencil: the pattern of the uniform grid).
    #[test]
    fn box_coloured_pattern_equals_column_by_column_probe() {
        for (nr, nz, closure, limit, ratios) in [
            (5, 6, Closure::Jenkins, None, (1.0, 1.0)),
            (9, 3, Closure::GarzoDufty, None, (1.0, 1.0)),
            (2, 11, Closure::Jenkins, None, (1.0, 1.0)),
            (5, 6, Closure::Jenkins, Some(2.5), (1.0, 1.0)),
            (9, 3, Closure::GarzoDufty, Some(2.5), (1.0, 1.0)),
            (5, 6, Closure::Jenkins, None, (0.5, 4.0)),
            (9, 3, Closure::GarzoDufty, Some(2.5), (0.3, 1.0)),
            // grids wide and tall enough for any reach beyond REACH to alias
            (11, 12, Closure::GarzoDufty, None, (1.0, 1.0)),
            (12, 11, Closure::Jenkins, Some(2.5), (0.5, 3.0)),
        ] {
            let physics = Physics {
                closure,
                restitution_base: 0.8,
                mean_free_path_limit: limit,
                ..Physics::for_tests()
            };
            let grid = Grid::stretched(nr, nz, 3.0, 4.0, ratios.0, ratios.1);
            let model = Model::new(grid, physics.clone());
            let pattern = sparsity_pattern(&model);
            let paper = Physics {
                mean_free_path_limit: None,
                ..physics
            };
            let paper = Model::new(Grid::new(nr, nz, 3.0, 4.0), paper);
            assert_eq!(pattern, sparsity_pattern(&paper), "{nr} x {nz} {closure:?}");
            let x = probe_state(&model);
            let mut brute = Vec::new();
            for (col, out) in column_by_column(&model, &x).iter().enumerate() {
                brute.extend(
                    out.iter()
                        .enumerate()
                        .filter(|(_, d)| **d != 0.0)
                        .map(|(r, _)| (r, col)),
                );
            }
            assert_eq!(
                pattern, brute,
                "{nr} x {nz} {closure:?} {limit:?} {ratios:?}"
            );
        }
    }

    /// The dual-number directional derivative agrees with central differences, with and
    /// without the rarefied-viscosity limit, on a uniform and a stretched grid.
    #[test]
    fn jvp_matches_finite_differences() {
        for limit in [None, Some(2.5)] {
            jvp_matches_finite_differences_at(
                limit,
                (1.0, 1.0),
                Closure::GarzoDufty,
                Losses::NearlyElastic,
            );
        }
        jvp_matches_finite_differences_at(
            None,
            (0.5, 4.0),
            Closure::GarzoDufty,
            Losses::NearlyElastic,
        );
        jvp_matches_finite_differences_at(Some(2.5), (1.0, 1.0), Closure::Jenkins, Losses::Exact);
    }

    fn jvp_matches_finite_differences_at(
        limit: Option<f64>,
        ratios: (f64, f64),
        closure: Closure,
        losses: Losses,
    ) {
        let physics = Physics {
            closure,
            mean_free_path_limit: limit,
            losses,
            ..Physics::for_tests()
        };
        let model = Model::new(Grid::stretched(4, 5, 3.0, 4.0, ratios.0, ratios.1), physics);
        let x = probe_state(&model);
        let nu = x.len();
        let v: Vec<f64> = (0..nu)
            .map(|k| ((k as f64 * 0.37).sin()) * x[k].abs().max(0.05))
            .collect();
        let mut d = vec![0.0; nu];
        jvp(&model, &x, &v, &mut d);
        let h = 1e-6;
        let xp: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + h * b).collect();
        let xm: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a - h * b).collect();
        let (mut fp, mut fm) = (vec![0.0; nu], vec![0.0; nu]);
        model.rhs(&xp, &mut fp);
        model.rhs(&xm, &mut fm);
        for k in 0..nu {
            let fd = (fp[k] - fm[k]) / (2.0 * h);
            assert!(
                (d[k] - fd).abs() <= 1e-5 * (1.0 + fd.abs()),
                "{limit:?} row {k}: {} vs {fd}",
                d[k]
            );
        }
    }
}
