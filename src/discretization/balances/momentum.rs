//! The momentum balance (2.4) per unit mass, on the interior faces of one direction
//! (docs/model.md#discrete-balances).
//!
//! For the velocity component u_d on its faces:
//! du_d/dt = (div sigma)_d / n - g_d - (u . grad) u_d, with
//! (div sigma)_r = (1/r) d(r s_rr)/dr - s_tt/r + d s_rz/dz and
//! (div sigma)_z = (1/r) d(r s_rz)/dr + d s_zz/dz. The normal stress is differenced between
//! the face's two cells, the shear stress between the face's two corners; the hoop term
//! takes the face mean of s_tt, so that the pressure part of the radial force is exactly
//! -dP/dr. n is the mean inertial density of the two cells, and the advection is centred,
//! with mirror ghosts across the walls (free slip) and the axis (symmetry).

use super::strain::Stress;
use super::{Fields, Model};
use crate::discretization::grid::{Dir, Direction};
use crate::discretization::operators::{mean, mean4};
use crate::scalar::Real;

impl Model {
    /// Gravity per unit inertial mass at a face between cells of densities `a` and `b`,
    /// whose inertial density is `n_face`: 1 in the paper's model, whatever the densities.
    /// With the rarefied-viscosity limit, the weight of what the cells carry over their
    /// inertia, mean(carried) / n_face: 1 - O((eps / n)^2) where n >> eps, and vanishing in a
    /// cell the bed has emptied below the inertia floor. There the limited viscosity, of
    /// order eps, can no longer hold the cell against a weight it does not have
    /// (docs/model.md#rarefied-viscosity).
    fn weight<S: Real>(&self, a: S, b: S, n_face: S) -> S {
        if self.physics.mean_free_path_limit.is_none() {
            return S::cst(1.0);
        }
        let reg = &self.regularization;
        mean(reg.carried_density(a), reg.carried_density(b)) / n_face
    }

    /// The momentum equation of the velocity component of direction `D`.
    pub(super) fn momentum<S: Real, D: Direction>(
        &self,
        fl: &Fields<S>,
        stress: &Stress<S>,
        inertial: &[S],
        dy: &mut [S],
    ) {
        let d = D::DIR;
        let g = &self.grid;
        let t = d.other();
        let u = &fl.u;
        g.for_each_interior_face(d, |j, i| {
            let (down, up) = g.cells_beside(d, j, i);
            let k = d.along(j, i);
            let normal = g.face_difference(d, k, stress.normal[d][down], stress.normal[d][up]);
            let force = if d == Dir::R {
                normal - mean(stress.hoop[up], stress.hoop[down]) / g.r_face(i)
            } else {
                normal
            };
            let (jt, it) = t.up(j, i);
            let tangential = g.cell_difference(
                t,
                t.along(j, i),
                stress.shear[g.corner(j, i)],
                stress.shear[g.corner(jt, it)],
            );
            let force = force + tangential;
            let n_face = mean(inertial[up], inertial[down]);

            // (u . grad) u_d: along d between the neighbouring faces of d (zero on the
            // boundary faces), across it with a mirror ghost beyond the boundary; `across`
            // is first the other velocity component at the face, then its term
            let own = u[d][g.face(d, j, i)];
            let across = mean4(g.faces_around(d, j, i), |(a, b)| u[t][g.face(t, a, b)]);
            let (ju, iu) = d.up(j, i);
            let (jd, id) = d.down(j, i);
            let along =
                own * (u[d][g.face(d, ju, iu)] - u[d][g.face(d, jd, id)]) / (g.spacing(d) * 2.0);
            let m = t.along(j, i);
            let above = if m + 1 < g.count(t) {
                let (ja, ia) = t.up(j, i);
                u[d][g.face(d, ja, ia)]
            } else {
                own
            };
            let below = if m > 0 {
                let (jb, ib) = t.down(j, i);
                u[d][g.face(d, jb, ib)]
            } else {
                own
            };
            let across = across * (above - below) / (g.spacing(t) * 2.0);
            let advection = along + across;
            let acceleration = force / n_face;
            // gravity along -z
            let acceleration = if d == Dir::Z {
                acceleration - self.weight(fl.n[up], fl.n[down], n_face)
            } else {
                acceleration
            };
            dy[g.velocity_index(d, j, i)] = acceleration - advection;
        });
    }
}
