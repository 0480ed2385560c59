//! The staggered (MAC) r-z grid: where every quantity lives, and the layout of the state
//! vector (docs/model.md#grid-and-state).
//!
//! Positions are (j, i): j counts along z, i along r. Cells (j, i), j < nz, i < nr, carry n
//! and T at their centres. The faces of direction d are numbered like the cells whose lower
//! side (along d) they are: radial face (j, i) sits at r = r_face(i), i = 0..=nr, axial
//! face (j, i) at z = z_face(j), j = 0..=nz. Corners (j, i) sit at (z_face(j), r_face(i)).
//! Boundary faces carry zero normal velocity and are no unknowns, so the state is
//! [n (nz nr) | T (nz nr) | u_r on interior radial faces (nz (nr-1)) | u_z on interior
//! axial faces ((nz-1) nr)]. The axis is the radial face i = 0, of zero area.
//!
//! Work arrays of the balances hold every face of a direction, boundaries included, at
//! [`Grid::face`]; cell arrays at [`Grid::cell`]; corner arrays at [`Grid::corner`]. Each
//! direction is a [`Spacing`] (uniform, or widths in geometric progression) whose
//! distances and weights are precomputed; the grid adds the radial metric. The balances
//! take every distance, weight and metric factor from a
//! [`Metric`](crate::discretization::metric::Metric): the grid's tables ([`Grid::width`],
//! [`Grid::gap`], [`Grid::interpolate`], [`Grid::cell_difference`],
//! [`Grid::face_difference`], ...) or, on a uniform grid, the same numbers computed from dr
//! and dz. A stretched grid changes the grid, not the balances.

pub use crate::discretization::spacing::Spacing;
use crate::scalar::Real;

/// Which field an unknown belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    Density,
    Temperature,
    RadialVelocity,
    AxialVelocity,
}

impl Field {
    /// The velocity component of direction d.
    pub fn velocity(d: Dir) -> Field {
        match d {
            Dir::R => Field::RadialVelocity,
            Dir::Z => Field::AxialVelocity,
        }
    }
}

/// A direction of the r-z plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    R,
    Z,
}

impl Dir {
    /// Both directions, r first: every sum over directions runs in this order.
    pub const BOTH: [Dir; 2] = [Dir::R, Dir::Z];

    /// The other direction of the plane.
    #[inline]
    pub fn other(self) -> Dir {
        match self {
            Dir::R => Dir::Z,
            Dir::Z => Dir::R,
        }
    }

    /// The index of position (j, i) along this direction.
    #[inline]
    pub fn along(self, j: usize, i: usize) -> usize {
        match self {
            Dir::R => i,
            Dir::Z => j,
        }
    }

    /// Position (j, i) moved by one toward larger coordinates along this direction.
    #[inline]
    pub fn up(self, j: usize, i: usize) -> (usize, usize) {
        match self {
            Dir::R => (j, i + 1),
            Dir::Z => (j + 1, i),
        }
    }

    /// Position (j, i) moved by one toward smaller coordinates (the index along this
    /// direction must be positive).
    #[inline]
    pub fn down(self, j: usize, i: usize) -> (usize, usize) {
        match self {
            Dir::R => (j, i - 1),
            Dir::Z => (j - 1, i),
        }
    }
}

/// A direction known at compile time: code generic over it is compiled once per
/// direction, with every `match` on the direction folded away (the balances' hot loops).
pub trait Direction {
    const DIR: Dir;
}

/// The radial direction as a type.
pub struct AlongR;
/// The axial direction as a type.
pub struct AlongZ;

impl Direction for AlongR {
    const DIR: Dir = Dir::R;
}
impl Direction for AlongZ {
    const DIR: Dir = Dir::Z;
}

/// One value per direction, indexed by [`Dir`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PerDir<T> {
    pub r: T,
    pub z: T,
}

impl<T> PerDir<T> {
    /// The value of each direction, from a function of the direction.
    pub fn from_fn(mut f: impl FnMut(Dir) -> T) -> Self {
        PerDir {
            r: f(Dir::R),
            z: f(Dir::Z),
        }
    }
}

impl<T> std::ops::Index<Dir> for PerDir<T> {
    type Output = T;
    #[inline]
    fn index(&self, d: Dir) -> &T {
        match d {
            Dir::R => &self.r,
            Dir::Z => &self.z,
        }
    }
}

impl<T> std::ops::IndexMut<Dir> for PerDir<T> {
    #[inline]
    fn index_mut(&mut self, d: Dir) -> &mut T {
        match d {
            Dir::R => &mut self.r,
            Dir::Z => &mut self.z,
        }
    }
}

/// A cylindrical grid of nr x nz cells on [0, radius] x [0, height], each direction a
/// [`Spacing`] (uniform, or widths in geometric progression), with the radial metric of the
/// axisymmetric finite volumes precomputed.
#[derive(Clone, Debug)]
pub struct Grid {
    pub nr: usize,
    pub nz: usize,
    pub radius: f64,
    pub height: f64,
    spacing: PerDir<Spacing>,
    /// The radial metric of each cell column and each radial face.
    radial_cells: Vec<RadialCell>,
    radial_faces: Vec<RadialFace>,
}

/// The radial metric of cell column i: its faces' radii and r_i w_i, the radial part of
/// its volume over 2 pi and the denominator of the radial finite-volume divergence.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RadialCell {
    inner: f64,
    outer: f64,
    measure: f64,
}

/// The radial metric of radial face f's control volume, from centre to centre: the two
/// centres' radii, their mean rbar_f (the face radius on a uniform grid) and rbar_f g_f, g_f
/// their distance.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RadialFace {
    below: f64,
    above: f64,
    mean: f64,
    measure: f64,
}

impl Grid {
    /// The uniform grid.
    pub fn new(nr: usize, nz: usize, radius: f64, height: f64) -> Self {
        Self::stretched(nr, nz, radius, height, 1.0, 1.0)
    }

    /// The grid whose wall column is `r_ratio` times as wide as the axis column and whose
    /// top row is `z_ratio` times as tall as the bottom row (1, 1: uniform).
    pub fn stretched(
        nr: usize,
        nz: usize,
        radius: f64,
        height: f64,
        r_ratio: f64,
        z_ratio: f64,
    ) -> Self {
        Self::of_spacings(
            Spacing::geometric(nr, radius, r_ratio),
            Spacing::geometric(nz, height, z_ratio),
        )
    }

    /// The grid of two spacings, radial and axial.
    pub fn of_spacings(r: Spacing, z: Spacing) -> Self {
        let (nr, nz) = (r.count(), z.count());
        let radial_cells = (0..nr)
            .map(|i| RadialCell {
                inner: r.face(i),
                outer: r.face(i + 1),
                measure: r.centre(i) * r.width(i),
            })
            .collect();
        let radial_faces = (0..=nr)
            .map(|f| {
                let mean = if r.is_uniform() || f == 0 || f == nr {
                    r.face(f)
                } else {
                    0.5 * (r.centre(f - 1) + r.centre(f))
                };
                RadialFace {
                    below: if f > 0 { r.centre(f - 1) } else { 0.0 },
                    above: if f < nr { r.centre(f) } else { r.length() },
                    mean,
                    measure: mean * r.gap(f),
                }
            })
            .collect();
        Self {
            nr,
            nz,
            radius: r.length(),
            height: z.length(),
            spacing: PerDir { r, z },
            radial_cells,
            radial_faces,
        }
    }

    /// The grid of a case: `grid.nr` x `grid.nz` cells on the bed's radius and height,
    /// stretched by `grid.r_ratio` and `grid.z_ratio`.
    pub fn for_case(case: &crate::model::case::Case) -> Self {
        Self::stretched(
            case.grid.nr as usize,
            case.grid.nz as usize,
            case.bed.radius,
            case.bed.height,
            case.grid.r_ratio,
            case.grid.z_ratio,
        )
    }

    /// Pairs of cells merged in both directions (nr, nz even): the half grid of the error
    /// estimate, whose faces are every other face of this one.
    pub fn coarsened(&self) -> Self {
        Self::of_spacings(self.spacing.r.coarsened(), self.spacing.z.coarsened())
    }

    /// One radial cell over the whole radius, with this grid's axial spacing: the grid of
    /// the one-column model.
    pub fn column(&self) -> Self {
        Self::of_spacings(Spacing::uniform(1, self.radius), self.spacing.z.clone())
    }

    /// Both directions uniform.
    pub fn is_uniform(&self) -> bool {
        self.spacing.r.is_uniform() && self.spacing.z.is_uniform()
    }

    pub fn cells(&self) -> usize {
        self.nr * self.nz
    }
    /// Interior radial faces (unknown u_r).
    pub fn radial_faces(&self) -> usize {
        self.nz * (self.nr - 1)
    }
    /// Interior axial faces (unknown u_z).
    pub fn axial_faces(&self) -> usize {
        (self.nz - 1) * self.nr
    }
    pub fn unknowns(&self) -> usize {
        2 * self.cells() + self.radial_faces() + self.axial_faces()
    }

    /// Radius of the centre of cell column i (the midpoint of its faces).
    #[inline]
    pub fn r_centre(&self, i: usize) -> f64 {
        self.spacing.r.centre(i)
    }
    /// Radius of radial face f.
    #[inline]
    pub fn r_face(&self, f: usize) -> f64 {
        self.spacing.r.face(f)
    }
    #[inline]
    pub fn z_centre(&self, j: usize) -> f64 {
        self.spacing.z.centre(j)
    }
    #[inline]
    pub fn z_face(&self, g: usize) -> f64 {
        self.spacing.z.face(g)
    }
    /// Cell volume over 2 pi: r_i w_i h_j, exact for the annulus ((r_f+1^2 - r_f^2) / 2 = r_i w_i,
    /// the centre being the midpoint).
    #[inline]
    pub fn volume(&self, j: usize, i: usize) -> f64 {
        self.radial_cell(i).2 * self.spacing.z.width(j)
    }

    /// The radial metric of cell column i: (r_face(i), r_face(i+1), r_i w_i).
    #[inline]
    fn radial_cell(&self, i: usize) -> (f64, f64, f64) {
        let c = &self.radial_cells[i];
        (c.inner, c.outer, c.measure)
    }

    /// The radial metric of radial face f's control volume: (r_(f-1), r_f, rbar_f,
    /// rbar_f g_f).
    #[inline]
    fn radial_face(&self, f: usize) -> (f64, f64, f64, f64) {
        let c = &self.radial_faces[f];
        (c.below, c.above, c.mean, c.measure)
    }

    // ----- directions -----

    /// Cells along d: nr or nz.
    #[inline]
    pub fn count(&self, d: Dir) -> usize {
        match d {
            Dir::R => self.nr,
            Dir::Z => self.nz,
        }
    }

    /// The cells along d: faces, centres, widths, gaps, weights.
    #[inline]
    pub fn spacing(&self, d: Dir) -> &Spacing {
        &self.spacing[d]
    }

    /// Width of cell k along d.
    #[inline]
    pub fn width(&self, d: Dir, k: usize) -> f64 {
        self.spacing[d].width(k)
    }

    /// Distance between the centres beside interior face k along d.
    #[inline]
    pub fn gap(&self, d: Dir, k: usize) -> f64 {
        self.spacing[d].gap(k)
    }

    /// Weights (lower cell, upper cell) interpolating linearly to interior face k along d.
    #[inline]
    pub fn weights(&self, d: Dir, k: usize) -> (f64, f64) {
        self.spacing[d].weights(k)
    }

    /// The value at interior face k along d interpolated linearly from the cells below
    /// (`down`) and above (`up`) it (their mean on a uniform spacing, to the bit).
    #[inline]
    pub fn interpolate<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        let (wd, wu) = self.weights(d, k);
        down * wd + up * wu
    }

    /// The radius the hoop term of radial face f divides by: the mean radius of the two
    /// centres beside it, the centre of its control volume (docs/model.md#hoop-term).
    #[inline]
    pub fn hoop_radius(&self, f: usize) -> f64 {
        self.radial_face(f).2
    }

    /// (1/m) d(m a)/dx over the cell of index k along d, from the values on its two faces,
    /// m the metric factor (r along r, 1 along z): (a_up m_face(k+1) - a_down m_face(k)) /
    /// (m_centre(k) w_k). The finite-volume divergence along r and the axial derivative
    /// alike.
    #[inline]
    pub fn cell_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        match d {
            Dir::R => {
                let (inner, outer, measure) = self.radial_cell(k);
                (up * outer - down * inner) / measure
            }
            Dir::Z => (up - down) / self.spacing.z.width(k),
        }
    }

    /// (1/m) d(m a)/dx over the control volume of face k along d (centre to centre), from
    /// the values in its two cells: (a_up m_centre(k) - a_down m_centre(k-1)) / (mbar_k g_k),
    /// mbar_k the mean of the two centres' metric (the face radius on a uniform grid).
    #[inline]
    pub fn face_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        match d {
            Dir::R => {
                let (below, above, _, measure) = self.radial_face(k);
                (up * above - down * below) / measure
            }
            Dir::Z => (up - down) / self.spacing.z.gap(k),
        }
    }

    /// Volume (over 2 pi) of the control volume of interior face (j, i) of direction d:
    /// from centre to centre along d, the cell's extent across it.
    #[inline]
    pub fn face_volume(&self, d: Dir, j: usize, i: usize) -> f64 {
        match d {
            Dir::R => self.radial_face(i).3 * self.spacing.z.width(j),
            Dir::Z => self.radial_cell(i).2 * self.spacing.z.gap(j),
        }
    }

    /// The interpolation weights of the four cells around interior corner (j, i), in the
    /// order of [`Grid::cells_around_corner`]: bilinear, 1/4 each on a uniform grid.
    #[inline]
    pub fn corner_weights(&self, j: usize, i: usize) -> [f64; 4] {
        let (zl, zu) = self.weights(Dir::Z, j);
        let (rl, ru) = self.weights(Dir::R, i);
        [zl * rl, zl * ru, zu * rl, zu * ru]
    }

    /// The interpolation weights of the four faces of [`Grid::faces_around`] to interior
    /// face (j, i) of direction d: linear along d between the two cells beside the face,
    /// the mean across it (the face lies midway between its cell's two faces there).
    #[inline]
    pub fn around_weights(&self, d: Dir, j: usize, i: usize) -> [f64; 4] {
        let (lo, up) = self.weights(d, d.along(j, i));
        match d {
            Dir::R => [0.5 * lo, 0.5 * up, 0.5 * lo, 0.5 * up],
            Dir::Z => [lo * 0.5, lo * 0.5, up * 0.5, up * 0.5],
        }
    }

    // ----- work arrays: cells, faces with boundaries, corners -----

    /// Slots of a face array of direction d, boundary faces included.
    #[inline]
    pub fn face_slots(&self, d: Dir) -> usize {
        match d {
            Dir::R => self.nz * (self.nr + 1),
            Dir::Z => (self.nz + 1) * self.nr,
        }
    }

    /// Slot of face (j, i) of direction d in a face array.
    #[inline]
    pub fn face(&self, d: Dir, j: usize, i: usize) -> usize {
        match d {
            Dir::R => j * (self.nr + 1) + i,
            Dir::Z => j * self.nr + i,
        }
    }

    /// Slots of a corner array.
    #[inline]
    pub fn corner_slots(&self) -> usize {
        (self.nz + 1) * (self.nr + 1)
    }

    /// Slot of corner (j, i) in a corner array.
    #[inline]
    pub fn corner(&self, j: usize, i: usize) -> usize {
        j * (self.nr + 1) + i
    }

    /// Interior faces of direction d, as positions (j, i).
    pub fn interior_faces(&self, d: Dir) -> impl Iterator<Item = (usize, usize)> + use<> {
        let (nr, nz) = (self.nr, self.nz);
        let (j0, i0) = match d {
            Dir::R => (0, 1),
            Dir::Z => (1, 0),
        };
        (j0..nz).flat_map(move |j| (i0..nr).map(move |i| (j, i)))
    }

    /// Call `f(j, i)` for every interior face of direction d, z-major (the loops of the
    /// balances: nested ranges, which optimize better than the iterator above).
    #[inline(always)]
    pub fn for_each_interior_face(&self, d: Dir, mut f: impl FnMut(usize, usize)) {
        let (j0, i0) = match d {
            Dir::R => (0, 1),
            Dir::Z => (1, 0),
        };
        for j in j0..self.nz {
            for i in i0..self.nr {
                f(j, i);
            }
        }
    }

    /// Call `f(j, i)` for every cell, z-major.
    #[inline(always)]
    pub fn for_each_cell(&self, mut f: impl FnMut(usize, usize)) {
        for j in 0..self.nz {
            for i in 0..self.nr {
                f(j, i);
            }
        }
    }

    /// Every cell, as positions (j, i), z-major.
    pub fn cell_positions(&self) -> impl Iterator<Item = (usize, usize)> + use<> {
        let (nr, nz) = (self.nr, self.nz);
        (0..nz).flat_map(move |j| (0..nr).map(move |i| (j, i)))
    }

    /// The two cells beside interior face (j, i) of direction d: below and above it along d.
    #[inline]
    pub fn cells_beside(&self, d: Dir, j: usize, i: usize) -> (usize, usize) {
        let (jd, id) = d.down(j, i);
        (self.cell(jd, id), self.cell(j, i))
    }

    /// The four faces of the other direction around interior face (j, i) of direction d,
    /// as positions, z-major: the faces whose mean is the other velocity component there.
    #[inline]
    pub fn faces_around(&self, d: Dir, j: usize, i: usize) -> [(usize, usize); 4] {
        match d {
            Dir::R => [(j, i - 1), (j, i), (j + 1, i - 1), (j + 1, i)],
            Dir::Z => [(j - 1, i), (j - 1, i + 1), (j, i), (j, i + 1)],
        }
    }

    /// The four cells around interior corner (j, i), z-major.
    #[inline]
    pub fn cells_around_corner(&self, j: usize, i: usize) -> [usize; 4] {
        [
            self.cell(j - 1, i - 1),
            self.cell(j - 1, i),
            self.cell(j, i - 1),
            self.cell(j, i),
        ]
    }

    /// The four corners of cell (j, i), z-major.
    #[inline]
    pub fn corners_of_cell(&self, j: usize, i: usize) -> [usize; 4] {
        [
            self.corner(j, i),
            self.corner(j, i + 1),
            self.corner(j + 1, i),
            self.corner(j + 1, i + 1),
        ]
    }

    /// The cells of the line `line` (a row j for d = R, a column i for d = Z) next to its
    /// upper (`upper`) or lower end along d: the boundary cell and, when there is one, the
    /// next cell in.
    #[inline]
    pub fn boundary_cells(&self, d: Dir, line: usize, upper: bool) -> (usize, Option<usize>) {
        let n = self.count(d);
        let (k0, k1) = if upper {
            (n - 1, (n > 1).then(|| n - 2))
        } else {
            (0, (n > 1).then_some(1))
        };
        let at = |k: usize| match d {
            Dir::R => self.cell(line, k),
            Dir::Z => self.cell(k, line),
        };
        (at(k0), k1.map(at))
    }

    /// Coordinates (r, z) of face (j, i) of direction d.
    #[inline]
    pub fn face_position(&self, d: Dir, j: usize, i: usize) -> (f64, f64) {
        match d {
            Dir::R => (self.r_face(i), self.z_centre(j)),
            Dir::Z => (self.r_centre(i), self.z_face(j)),
        }
    }

    // ----- state layout -----
    #[inline]
    pub fn cell(&self, j: usize, i: usize) -> usize {
        j * self.nr + i
    }
    #[inline]
    pub fn n_index(&self, j: usize, i: usize) -> usize {
        self.cell(j, i)
    }
    #[inline]
    pub fn t_index(&self, j: usize, i: usize) -> usize {
        self.cells() + self.cell(j, i)
    }
    /// Unknown of u_r on interior radial face (j, f), 1 <= f < nr.
    #[inline]
    pub fn u_r_face_index(&self, j: usize, f: usize) -> usize {
        2 * self.cells() + j * (self.nr - 1) + (f - 1)
    }
    /// Unknown of u_z on interior axial face (g, i), 1 <= g < nz.
    #[inline]
    pub fn u_z_face_index(&self, g: usize, i: usize) -> usize {
        2 * self.cells() + self.radial_faces() + (g - 1) * self.nr + i
    }

    /// Unknown of the velocity on interior face (j, i) of direction d.
    #[inline]
    pub fn velocity_index(&self, d: Dir, j: usize, i: usize) -> usize {
        match d {
            Dir::R => self.u_r_face_index(j, i),
            Dir::Z => self.u_z_face_index(j, i),
        }
    }

    /// Field and (z index, r index) of unknown k: cell (j, i), radial face (j, f) or axial
    /// face (g, i).
    pub fn locate(&self, k: usize) -> (Field, usize, usize) {
        let nc = self.cells();
        if k < nc {
            (Field::Density, k / self.nr, k % self.nr)
        } else if k < 2 * nc {
            let c = k - nc;
            (Field::Temperature, c / self.nr, c % self.nr)
        } else if k < 2 * nc + self.radial_faces() {
            let c = k - 2 * nc;
            (
                Field::RadialVelocity,
                c / (self.nr - 1),
                c % (self.nr - 1) + 1,
            )
        } else {
            let c = k - 2 * nc - self.radial_faces();
            (Field::AxialVelocity, c / self.nr + 1, c % self.nr)
        }
    }

    /// The two cells whose densities make the mass of unknown k's control volume: its own
    /// cell twice for a density or temperature, the cells beside its face for a velocity.
    pub fn cells_of_unknown(&self, k: usize) -> (usize, usize) {
        let (field, a, b) = self.locate(k);
        match field {
            Field::Density | Field::Temperature => (self.cell(a, b), self.cell(a, b)),
            Field::RadialVelocity => self.cells_beside(Dir::R, a, b),
            Field::AxialVelocity => self.cells_beside(Dir::Z, a, b),
        }
    }

    /// Index of the unknown of `field` at (a, b) in the numbering of [`Grid::locate`], if any.
    pub fn index_of(&self, field: Field, a: usize, b: usize) -> Option<usize> {
        match field {
            Field::Density if a < self.nz && b < self.nr => Some(self.n_index(a, b)),
            Field::Temperature if a < self.nz && b < self.nr => Some(self.t_index(a, b)),
            Field::RadialVelocity if a < self.nz && b >= 1 && b < self.nr => {
                Some(self.u_r_face_index(a, b))
            }
            Field::AxialVelocity if a >= 1 && a < self.nz && b < self.nr => {
                Some(self.u_z_face_index(a, b))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_inverts_index_of() {
        let g = Grid::new(3, 4, 1.0, 2.0);
        for k in 0..g.unknowns() {
            let (f, a, b) = g.locate(k);
            assert_eq!(g.index_of(f, a, b), Some(k));
        }
    }

    /// The cells of an unknown's control volume, by geometry: a cell unknown's own cell,
    /// and for a velocity the two cells whose centres lie either side of its face, one
    /// cell apart, on a uniform and on a stretched grid.
    #[test]
    fn the_cells_of_an_unknown_straddle_its_face() {
        for g in [
            Grid::new(3, 4, 1.0, 2.0),
            Grid::stretched(3, 4, 1.0, 2.0, 0.5, 3.0),
        ] {
            let centre = |c: usize| (g.r_centre(c % g.nr), g.z_centre(c / g.nr));
            for k in 0..g.unknowns() {
                let (f, a, b) = g.locate(k);
                let (down, up) = g.cells_of_unknown(k);
                match f {
                    Field::Density | Field::Temperature => {
                        assert_eq!((down, up), (g.cell(a, b), g.cell(a, b)))
                    }
                    Field::RadialVelocity | Field::AxialVelocity => {
                        let d = if f == Field::RadialVelocity {
                            Dir::R
                        } else {
                            Dir::Z
                        };
                        let (r, z) = g.face_position(d, a, b);
                        let ((r0, z0), (r1, z1)) = (centre(down), centre(up));
                        let (lo, at, hi, same) = match d {
                            Dir::R => (r0, r, r1, (z0, z1, z)),
                            Dir::Z => (z0, z, z1, (r0, r1, r)),
                        };
                        assert!(lo < at && at < hi, "unknown {k}: {lo} {at} {hi}");
                        assert!(same.0 == same.2 && same.1 == same.2, "unknown {k}");
                        assert_eq!(up - down, if d == Dir::R { 1 } else { g.nr });
                    }
                }
            }
        }
    }

    #[test]
    fn volumes_add_up_to_cylinder() {
        for g in [
            Grid::new(7, 5, 2.0, 3.0),
            Grid::stretched(7, 5, 2.0, 3.0, 0.5, 4.0),
        ] {
            let v: f64 = g.cell_positions().map(|(j, i)| g.volume(j, i)).sum::<f64>()
                * 2.0
                * std::f64::consts::PI;
            assert!((v - std::f64::consts::PI * 4.0 * 3.0).abs() < 1e-12);
        }
    }

    /// On a stretched grid every measure is that of its annulus: a cell's r w is
    /// (r_out^2 - r_in^2) / 2, a radial face's control volume runs from centre to centre,
    /// and the control volumes of the interior radial faces with the two half cells at the
    /// axis and the wall tile the radius.
    #[test]
    fn stretched_measures_are_those_of_the_annuli() {
        let g = Grid::stretched(6, 4, 14.5, 30.0, 0.5, 3.0);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        let annulus = |a: f64, b: f64| 0.5 * (b * b - a * a);
        for i in 0..g.nr {
            let v = g.volume(2, i) / g.width(Dir::Z, 2);
            assert!(close(v, annulus(g.r_face(i), g.r_face(i + 1))), "cell {i}");
        }
        let mut tiled = annulus(0.0, g.r_centre(0)) + annulus(g.r_centre(g.nr - 1), g.radius);
        for f in 1..g.nr {
            let v = g.face_volume(Dir::R, 1, f) / g.width(Dir::Z, 1);
            assert!(
                close(v, annulus(g.r_centre(f - 1), g.r_centre(f))),
                "face {f}"
            );
            assert!(close(g.hoop_radius(f) * g.gap(Dir::R, f), v));
            tiled += v;
        }
        assert!(close(tiled, annulus(0.0, g.radius)));
        // the merged grid keeps every other face; the column keeps the axial spacing
        let coarse = g.coarsened();
        assert_eq!((coarse.nr, coarse.nz), (3, 2));
        assert_eq!(coarse.r_face(1), g.r_face(2));
        assert_eq!(coarse.z_face(1), g.z_face(2));
        let column = g.column();
        assert_eq!((column.nr, column.r_face(1)), (1, 14.5));
        assert_eq!(column.spacing(Dir::Z), g.spacing(Dir::Z));
        // bilinear weights at a corner add up to 1 and reproduce the corner's coordinates
        let (j, i) = (2, 3);
        let w = g.corner_weights(j, i);
        assert!(close(w.iter().sum::<f64>(), 1.0));
        let cells = [(j - 1, i - 1), (j - 1, i), (j, i - 1), (j, i)];
        let at = |f: &dyn Fn(usize, usize) -> f64| -> f64 {
            cells.iter().zip(w).map(|(&(a, b), w)| w * f(a, b)).sum()
        };
        assert!(close(at(&|_, b| g.r_centre(b)), g.r_face(i)));
        assert!(close(at(&|a, _| g.z_centre(a)), g.z_face(j)));
    }

    /// The uniform grid's measures are the products of the uniform code, bit for bit.
    #[test]
    fn uniform_measures_are_the_products_of_dr_and_dz() {
        let g = Grid::new(10, 36, 14.5, 30.0);
        let (dr, dz) = (14.5 / 10.0, 30.0 / 36.0);
        for i in 0..10 {
            assert_eq!(g.volume(3, i), (i as f64 + 0.5) * dr * dr * dz);
            assert_eq!(g.face_volume(Dir::Z, 3, i), (i as f64 + 0.5) * dr * dr * dz);
        }
        for f in 1..10 {
            assert_eq!(g.hoop_radius(f), f as f64 * dr);
            assert_eq!(g.face_volume(Dir::R, 3, f), f as f64 * dr * dr * dz);
        }
        assert_eq!(g.corner_weights(2, 2), [0.25; 4]);
        assert_eq!(g.around_weights(Dir::R, 2, 2), [0.25; 4]);
    }
}
