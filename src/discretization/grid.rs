//! The staggered (MAC) r-z grid and the layout of the state vector.
//!
//! Cells (j, i), j = 0..nz in z and i = 0..nr in r, carry n and T at their centres.
//! Radial faces (j, f), f = 0..=nr, sit at r = f dr; axial faces (g, i), g = 0..=nz, at
//! z = g dz. Boundary faces carry zero normal velocity and are no unknowns, so the state is
//! [n (nz nr) | T (nz nr) | u_r on interior radial faces (nz (nr-1)) | u_z on interior
//! axial faces ((nz-1) nr)]. The axis is the face f = 0 of zero area.

/// Which field an unknown belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    Density,
    Temperature,
    RadialVelocity,
    AxialVelocity,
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
