//! Interpolation operators of the staggered grid: means, weighted sums of four values, and
//! the donor-capped face value the mass and energy fluxes carry. The weights, distances and
//! difference operators come from the grid ([`Grid::interpolate`], [`Grid::corner_weights`],
//! [`Grid::cell_difference`], [`Grid::face_difference`]).
//!
//! [`Grid::interpolate`]: crate::discretization::grid::Grid::interpolate
//! [`Grid::corner_weights`]: crate::discretization::grid::Grid::corner_weights
//! [`Grid::cell_difference`]: crate::discretization::grid::Grid::cell_difference
//! [`Grid::face_difference`]: crate::discretization::grid::Grid::face_difference

use crate::scalar::Real;

/// The mean of two neighbours: a face value from its two cells.
#[inline]
pub fn mean<S: Real>(a: S, b: S) -> S {
    (a + b) * 0.5
}

/// The mean of `f` at four places, summed in the order given (z-major around a corner or
/// a face): the value at a cell centre from its four corners, which it lies midway between.
#[inline(always)]
pub fn mean4<S: Real, I: Copy>(at: [I; 4], f: impl Fn(I) -> S) -> S {
    (f(at[0]) + f(at[1]) + f(at[2]) + f(at[3])) * 0.25
}

/// `f` at four places weighted by `w`, summed in the order given: a bilinear interpolation
/// with the grid's weights. With every weight 1/4 it is [`mean4`] bit for bit (a product by
/// a power of 2 is exact).
#[inline(always)]
pub fn weighted4<S: Real, I: Copy>(at: [I; 4], w: [f64; 4], f: impl Fn(I) -> S) -> S {
    f(at[0]) * w[0] + f(at[1]) * w[1] + f(at[2]) * w[2] + f(at[3]) * w[3]
}

/// The arithmetic mean `m` of two positive cell values, capped smoothly at twice the cell
/// value `d`: `m` itself where m <= d, else d (1 + x / sqrt(1 + x^2)) with x = m / d - 1,
/// which is the mean to O(x^3), joins it smoothly (C2) at x = 0 and stays below 2 d.
#[inline]
pub fn capped_mean<S: Real>(m: S, d: S) -> S {
    if m.value() <= d.value() {
        m
    } else {
        let x = m / d - 1.0;
        d * (x / (x * x + 1.0).sqrt() + 1.0)
    }
}

/// Face value of a positive cell field carried by a normal velocity `u` from the cell
/// `lower` (smaller index) toward `upper` when u > 0: `face`, the two cells' value
/// interpolated linearly to the face ([`Grid::interpolate`], the arithmetic mean on a
/// uniform grid), capped smoothly at twice the donor cell (the one the flow leaves), see
/// [`capped_mean`]. Where neighbours
/// are close this is the (second-order) interpolation; at a free surface or in the dilute top the
/// outflow of a nearly empty cell vanishes with it, so no cell is emptied below zero, while
/// inflow into it is not held back.
///
/// The cap used to be min(mean, 2 donor): its kink, where neighbouring cells differ by a
/// factor 3, sits inside the bed wherever the density scale height is about one cell
/// (dz = 1.25 and T ~ 1: weak drives, strong dissipation), and the BDF's Newton iterations
/// chattered across it (e = 0.7 with eb = 0.91 crawled at steps of a few time units).
#[inline]
pub fn donor_limited<S: Real>(lower: S, upper: S, face: S, u: S) -> S {
    let donor = if u.value() >= 0.0 { lower } else { upper };
    capped_mean(face, donor)
}
