//! Whether a grid resolves a state's density profile where the bed's mass is.

use crate::discretization::balances::Model;
use crate::discretization::grid::Dir;

/// Faces whose mean density is at least this fraction of the densest cell's carry the
/// bed's mass; the dilute gas above them may fall off as fast as it likes.
pub const MASS_FRACTION: f64 = 1e-2;

/// The sharpest axial density drop of a state where the bed's mass is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// The density scale height |d ln n / dz|^-1 across the face, from the two cells.
    pub scale_height: f64,
    /// The distance between the two cell centres.
    pub cell_height: f64,
    /// Where: the face's height and radius.
    pub z: f64,
    pub r: f64,
    /// The number of axial cells whose uniform height is the scale height there (even,
    /// so that the grid-error estimate can halve it).
    pub nz: usize,
}

impl Resolution {
    /// Whether the density falls by more than a factor e from one cell to the next.
    pub fn under_resolved(&self) -> bool {
        self.scale_height < self.cell_height
    }
}

/// The axial face, among those where the bed's mass is ([`MASS_FRACTION`]), across which
/// the density falls by the largest factor, with its scale height; `None` for a grid of
/// one row or a state without mass.
pub fn sharpest_density_drop(model: &Model, y: &[f64]) -> Option<Resolution> {
    let g = &model.grid;
    let n: Vec<f64> = y[..g.cells()]
        .iter()
        .map(|&v| model.effective_density(v))
        .collect();
    let densest = n.iter().copied().fold(0.0, f64::max);
    let mut worst: Option<Resolution> = None;
    g.for_each_interior_face(Dir::Z, |j, i| {
        let (a, b) = g.cells_beside(Dir::Z, j, i);
        if 0.5 * (n[a] + n[b]) < MASS_FRACTION * densest {
            return;
        }
        let gap = g.gap(Dir::Z, j);
        let scale_height = gap / (n[b] / n[a]).ln().abs();
        if worst.is_none_or(|w| scale_height / gap < w.scale_height / w.cell_height) {
            let (r, z) = g.face_position(Dir::Z, j, i);
            let nz = (g.height / scale_height - 1e-9).ceil() as usize;
            worst = Some(Resolution {
                scale_height,
                cell_height: gap,
                z,
                r,
                nz: nz + nz % 2,
            });
        }
    });
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::grid::Grid;
    use crate::model::Physics;

    /// An exponential profile n = exp(-z / H) has the scale height H across every face,
    /// whatever the cell height: resolved when H exceeds it, and the suggested nz is the one
    /// whose cells are H high. A sharper drop where the gas holds less than a hundredth of
    /// the densest cell does not count.
    #[test]
    fn scale_height_of_an_exponential_profile() {
        let (nr, nz, height) = (4, 20, 20.0);
        let model = Model::new(Grid::new(nr, nz, 5.0, height), Physics::for_tests());
        let g = &model.grid;
        for (h, nz_needed) in [(2.5, 8), (0.4, 50)] {
            let mut y = vec![0.0; g.unknowns()];
            for (j, i) in g.cell_positions() {
                let z = g.z_centre(j);
                // above z = 12 (n < 1e-2 n_max when H = 2.5) the density falls 10 times faster
                let ln_n = -z.min(12.0) / h - (z - 12.0).max(0.0) * 10.0 / h;
                y[g.n_index(j, i)] = 0.5 * ln_n.exp();
                y[g.t_index(j, i)] = 1.0;
            }
            let res = sharpest_density_drop(&model, &y).expect("faces with mass");
            assert!((res.scale_height - h).abs() < 1e-9 * h, "{res:?}");
            assert_eq!(res.under_resolved(), h < 1.0, "{res:?}");
            assert_eq!(res.nz, nz_needed, "{res:?}");
        }
    }
}
