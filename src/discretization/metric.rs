//! The distances, weights and metric factors the balances use, behind one trait
//! (docs/model.md#grid-and-state). The balances are written once over a [`Metric`]; there
//! are two:
//!
//! - [`Grid`] itself, which looks them up in the tables its [`Spacing`]s precomputed (any
//!   grid, stretched or not);
//! - [`Uniform`], which computes them from dr and dz as the balances did before grids could
//!   stretch: on a uniform grid [`crate::discretization::balances::Model::rhs`] uses it,
//!   so that every result is the same to the bit and costs what it did (a table lookup per
//!   face and cell, where the uniform code multiplied, took 5-6% more instructions in the
//!   residual and the Jacobian).
//!
//! Both give the same numbers on a uniform grid (the tables hold exactly 1/2, h, 2 h, and
//! the products the uniform code formed); `tests` below checks it.
//!
//! [`Spacing`]: crate::discretization::spacing::Spacing

use crate::discretization::grid::{Dir, Grid};
use crate::discretization::operators::{mean, weighted4};
use crate::scalar::Real;

/// What the balances ask of the grid's geometry. Indices are along the direction: cell k,
/// face k (the lower face of cell k).
pub trait Metric: Sync {
    /// The width of cell k along d.
    fn width(&self, d: Dir, k: usize) -> f64;
    /// From the centre below interior face k to the centre above it.
    fn gap(&self, d: Dir, k: usize) -> f64;
    /// From face k - 1 to face k + 1 (centred differences between faces along d).
    fn face_span(&self, d: Dir, k: usize) -> f64;
    /// From centre k - 1 to centre k + 1, mirrored beyond the walls (centred differences
    /// of values that sit at the centres along d).
    fn span(&self, d: Dir, k: usize) -> f64;
    /// The radius of the centre of cell column i.
    fn r_centre(&self, i: usize) -> f64;
    /// The radius the hoop term of radial face f divides by (docs/model.md#hoop-term).
    fn hoop_radius(&self, f: usize) -> f64;
    /// Where the boundary face at the lower or upper end along d lies from the centre next
    /// to it, over the distance from that centre to the next (1/2 on a uniform spacing).
    fn boundary_reach(&self, d: Dir, upper: bool) -> f64;
    /// The value at interior face k along d from the cells below and above it, linearly.
    fn interpolate<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S;
    /// The value at interior face k along d of a coefficient that may jump between the
    /// cells below and above it: the harmonic mean with the weights of
    /// [`Metric::interpolate`], 1 / (w_down / down + w_up / up), which the smaller value
    /// bounds (it is at most twice it on a uniform spacing) and which agrees with the
    /// linear value to second order where the coefficient is smooth. Zero where the two
    /// values differ in sign or one is zero.
    fn harmonic<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        if down.value() * up.value() > 0.0 {
            down * up / self.interpolate(d, k, up, down)
        } else {
            S::zero()
        }
    }
    /// (1/m) d(m a)/dx over cell k along d from the values on its faces
    /// ([`Grid::cell_difference`]).
    fn cell_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S;
    /// (1/m) d(m a)/dx over the control volume of face k along d from the values in its
    /// cells ([`Grid::face_difference`]).
    fn face_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S;
    /// A cell field at interior corner (j, i) from its values in the four cells of
    /// [`Grid::cells_around_corner`], bilinearly.
    fn at_corner<S: Real>(&self, j: usize, i: usize, values: [S; 4]) -> S;
    /// The other direction's face field at interior face (j, i) of direction d from its
    /// values on the four faces of [`Grid::faces_around`] ([`Grid::around_weights`]).
    fn around_face<S: Real>(&self, d: Dir, j: usize, i: usize, values: [S; 4]) -> S;
}

/// The mean of four values as the uniform code took it: summed in order, then a quarter.
#[inline(always)]
fn mean_of_four<S: Real>(v: [S; 4]) -> S {
    (v[0] + v[1] + v[2] + v[3]) * 0.25
}

impl Metric for Grid {
    #[inline]
    fn width(&self, d: Dir, k: usize) -> f64 {
        Grid::width(self, d, k)
    }
    #[inline]
    fn gap(&self, d: Dir, k: usize) -> f64 {
        Grid::gap(self, d, k)
    }
    #[inline]
    fn face_span(&self, d: Dir, k: usize) -> f64 {
        self.spacing(d).face_span(k)
    }
    #[inline]
    fn span(&self, d: Dir, k: usize) -> f64 {
        self.spacing(d).span(k)
    }
    #[inline]
    fn r_centre(&self, i: usize) -> f64 {
        Grid::r_centre(self, i)
    }
    #[inline]
    fn hoop_radius(&self, f: usize) -> f64 {
        Grid::hoop_radius(self, f)
    }
    #[inline]
    fn boundary_reach(&self, d: Dir, upper: bool) -> f64 {
        self.spacing(d).boundary_reach(upper).unwrap_or(0.5)
    }
    #[inline]
    fn interpolate<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        Grid::interpolate(self, d, k, down, up)
    }
    #[inline]
    fn cell_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        Grid::cell_difference(self, d, k, down, up)
    }
    #[inline]
    fn face_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        Grid::face_difference(self, d, k, down, up)
    }
    #[inline(always)]
    fn at_corner<S: Real>(&self, j: usize, i: usize, values: [S; 4]) -> S {
        weighted4([0, 1, 2, 3], self.corner_weights(j, i), |k| values[k])
    }
    #[inline(always)]
    fn around_face<S: Real>(&self, d: Dir, j: usize, i: usize, values: [S; 4]) -> S {
        weighted4([0, 1, 2, 3], self.around_weights(d, j, i), |k| values[k])
    }
}

/// The metric of a uniform grid, computed from its cell sizes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uniform {
    dr: f64,
    dz: f64,
}

impl Uniform {
    /// The metric of `grid` when both its directions are uniform.
    pub fn of(grid: &Grid) -> Option<Uniform> {
        grid.is_uniform().then(|| Uniform {
            dr: grid.radius / grid.nr as f64,
            dz: grid.height / grid.nz as f64,
        })
    }

    #[inline]
    fn h(&self, d: Dir) -> f64 {
        match d {
            Dir::R => self.dr,
            Dir::Z => self.dz,
        }
    }

    #[inline]
    fn r_face(&self, f: usize) -> f64 {
        f as f64 * self.dr
    }
}

impl Metric for Uniform {
    #[inline]
    fn width(&self, d: Dir, _k: usize) -> f64 {
        self.h(d)
    }
    #[inline]
    fn gap(&self, d: Dir, _k: usize) -> f64 {
        self.h(d)
    }
    #[inline]
    fn face_span(&self, d: Dir, _k: usize) -> f64 {
        self.h(d) * 2.0
    }
    #[inline]
    fn span(&self, d: Dir, _k: usize) -> f64 {
        self.h(d) * 2.0
    }
    #[inline]
    fn r_centre(&self, i: usize) -> f64 {
        (i as f64 + 0.5) * self.dr
    }
    #[inline]
    fn hoop_radius(&self, f: usize) -> f64 {
        self.r_face(f)
    }
    #[inline]
    fn boundary_reach(&self, _d: Dir, _upper: bool) -> f64 {
        0.5
    }
    #[inline]
    fn interpolate<S: Real>(&self, _d: Dir, _k: usize, down: S, up: S) -> S {
        mean(down, up)
    }
    #[inline]
    fn cell_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        match d {
            Dir::R => {
                (up * self.r_face(k + 1) - down * self.r_face(k)) / (self.r_centre(k) * self.dr)
            }
            Dir::Z => (up - down) / self.dz,
        }
    }
    #[inline]
    fn face_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        match d {
            Dir::R => {
                (up * self.r_centre(k) - down * self.r_centre(k - 1)) / (self.r_face(k) * self.dr)
            }
            Dir::Z => (up - down) / self.dz,
        }
    }
    #[inline(always)]
    fn at_corner<S: Real>(&self, _j: usize, _i: usize, values: [S; 4]) -> S {
        mean_of_four(values)
    }
    #[inline(always)]
    fn around_face<S: Real>(&self, _d: Dir, _j: usize, _i: usize, values: [S; 4]) -> S {
        mean_of_four(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a uniform grid the tables give what the uniform metric computes, to the bit, for
    /// every index the balances use; on a stretched grid there is no uniform metric.
    #[test]
    fn uniform_metric_is_the_uniform_tables() {
        let g = Grid::new(10, 36, 14.5, 30.0);
        let u = Uniform::of(&g).expect("uniform");
        let values = [0.3, -1.7, 2.25, 1e-3];
        let (a, b) = (0.7312, -0.0421);
        for d in Dir::BOTH {
            let n = g.count(d);
            for k in 0..n {
                assert_eq!(Metric::width(&g, d, k), u.width(d, k));
                assert_eq!(Metric::span(&g, d, k), u.span(d, k));
                assert_eq!(
                    Metric::cell_difference(&g, d, k, a, b),
                    u.cell_difference(d, k, a, b)
                );
            }
            for k in 1..n {
                assert_eq!(Metric::gap(&g, d, k), u.gap(d, k));
                assert_eq!(Metric::face_span(&g, d, k), u.face_span(d, k));
                assert_eq!(
                    Metric::interpolate(&g, d, k, a, b),
                    u.interpolate(d, k, a, b)
                );
                assert_eq!(
                    Metric::face_difference(&g, d, k, a, b),
                    u.face_difference(d, k, a, b)
                );
            }
            for upper in [false, true] {
                assert_eq!(Metric::boundary_reach(&g, d, upper), 0.5);
            }
        }
        for i in 0..10 {
            assert_eq!(Metric::r_centre(&g, i), u.r_centre(i));
            assert_eq!(Metric::hoop_radius(&g, i), u.hoop_radius(i));
        }
        for (j, i) in [(1, 1), (7, 4), (35, 9)] {
            assert_eq!(
                Metric::at_corner(&g, j, i, values),
                u.at_corner(j, i, values)
            );
            for d in Dir::BOTH {
                let (jd, id) = if d == Dir::R { (j - 1, i) } else { (j, i - 1) };
                assert_eq!(
                    Metric::around_face(&g, d, jd, id, values),
                    u.around_face(d, jd, id, values)
                );
            }
        }
        assert_eq!(
            Uniform::of(&Grid::stretched(10, 36, 14.5, 30.0, 1.0, 2.0)),
            None
        );
    }
}
