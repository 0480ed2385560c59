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
//! [`Grid::face`]; cell arrays at [`Grid::cell`]; corner arrays at [`Grid::corner`]. The
//! balances ask the grid for spacings and metric factors ([`Grid::spacing`],
//! [`Grid::face_metric`], [`Grid::centre_metric`]) instead of using dr and dz themselves.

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

/// A uniform cylindrical grid of nr x nz cells on [0, radius] x [0, height].
#[derive(Clone, Debug)]
pub struct Grid {
    pub nr: usize,
    pub nz: usize,
    pub radius: f64,
    pub height: f64,
    pub dr: f64,
    pub dz: f64,
}

impl Grid {
    pub fn new(nr: usize, nz: usize, radius: f64, height: f64) -> Self {
        Self {
            nr,
            nz,
            radius,
            height,
            dr: radius / nr as f64,
            dz: height / nz as f64,
        }
    }

    /// The grid of a case: `grid.nr` x `grid.nz` cells on the bed's radius and height.
    pub fn for_case(case: &crate::model::case::Case) -> Self {
        Self::new(
            case.grid.nr as usize,
            case.grid.nz as usize,
            case.bed.radius,
            case.bed.height,
        )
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

    /// Radius of the centre of cell column i.
    #[inline]
    pub fn r_centre(&self, i: usize) -> f64 {
        (i as f64 + 0.5) * self.dr
    }
    /// Radius of radial face f.
    #[inline]
    pub fn r_face(&self, f: usize) -> f64 {
        f as f64 * self.dr
    }
    #[inline]
    pub fn z_centre(&self, j: usize) -> f64 {
        (j as f64 + 0.5) * self.dz
    }
    #[inline]
    pub fn z_face(&self, g: usize) -> f64 {
        g as f64 * self.dz
    }
    /// Cell volume over 2 pi: r_i dr dz (exact for the annulus).
    #[inline]
    pub fn volume(&self, i: usize) -> f64 {
        self.r_centre(i) * self.dr * self.dz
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

    /// Width of a cell along d, and distance between neighbouring centres (uniform: dr, dz).
    #[inline]
    pub fn spacing(&self, d: Dir) -> f64 {
        match d {
            Dir::R => self.dr,
            Dir::Z => self.dz,
        }
    }

    /// Metric factor of the axisymmetric divergence at face index k along d: the radius
    /// r_face(k) along r, 1 along z.
    #[inline]
    pub fn face_metric(&self, d: Dir, k: usize) -> f64 {
        match d {
            Dir::R => self.r_face(k),
            Dir::Z => 1.0,
        }
    }

    /// Metric factor at cell-centre index k along d: r_centre(k) along r, 1 along z.
    #[inline]
    pub fn centre_metric(&self, d: Dir, k: usize) -> f64 {
        match d {
            Dir::R => self.r_centre(k),
            Dir::Z => 1.0,
        }
    }

    /// (1/m) d(m a)/dx over the cell of index k along d, from the values on its two faces:
    /// (a_up m_face(k+1) - a_down m_face(k)) / (m_centre(k) h). The finite-volume
    /// divergence along r and the axial derivative alike.
    #[inline]
    pub fn cell_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        (up * self.face_metric(d, k + 1) - down * self.face_metric(d, k))
            / (self.centre_metric(d, k) * self.spacing(d))
    }

    /// (1/m) d(m a)/dx at the face of index k along d, from the values in its two cells:
    /// (a_up m_centre(k) - a_down m_centre(k-1)) / (m_face(k) h).
    #[inline]
    pub fn face_difference<S: Real>(&self, d: Dir, k: usize, down: S, up: S) -> S {
        (up * self.centre_metric(d, k) - down * self.centre_metric(d, k - 1))
            / (self.face_metric(d, k) * self.spacing(d))
    }

    /// Volume (over 2 pi) of the control volume of interior face (j, i) of direction d:
    /// from centre to centre along d, the cell's extent across it.
    #[inline]
    pub fn face_volume(&self, d: Dir, _j: usize, i: usize) -> f64 {
        match d {
            Dir::R => self.r_face(i) * self.dr * self.dz,
            Dir::Z => self.volume(i),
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

    #[test]
    fn volumes_add_up_to_cylinder() {
        let g = Grid::new(7, 5, 2.0, 3.0);
        let v: f64 = (0..g.nz)
            .flat_map(|_| (0..g.nr).map(|i| g.volume(i)))
            .sum::<f64>()
            * 2.0
            * std::f64::consts::PI;
        assert!((v - std::f64::consts::PI * 4.0 * 3.0).abs() < 1e-12);
    }
}
