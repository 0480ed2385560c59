//! The momentum balance (2.4) per unit mass, on the interior faces of one direction
//! (docs/model.md#discrete-balances).
//!
//! For the velocity component u_d on its faces:
//! du_d/dt = (div sigma)_d / n - g_d - (u . grad) u_d, with
//! (div sigma)_r = (1/r) d(r s_rr)/dr - s_tt/r + d s_rz/dz and
//! (div sigma)_z = (1/r) d(r s_rz)/dr + d s_zz/dz. The normal stress is differenced between
//! the face's two cells, the shear stress between the face's two corners, each over the
//! face's control volume (from centre to centre along the face's direction); the hoop term
//! takes the face mean of s_tt over that volume's mean radius, so that the pressure part of
//! the radial force is exactly -dP/dr (docs/model.md#hoop-term). n is the inertial density
//! of the two cells interpolated to the face, and the advection is centred (differences over
//! the distance between the neighbours), with mirror ghosts across the walls (free slip) and
//! the axis (symmetry).

use super::strain::Stress;
use super::{Fields, Model};
use crate::discretization::grid::{Dir, Direction};
use crate::discretization::metric::Metric;
use crate::discretization::operators::mean;
use crate::scalar::Real;

impl Model {
    /// Gravity per unit inertial mass at face k along d between cells of densities `a`
    /// (below) and `b` (above), whose inertial density is `n_face` (interpolated to the
    /// face): 1 in the paper's model, whatever the densities. With the
    /// rarefied-viscosity limit, the weight of what the cells carry over their inertia,
    /// carried(face) / n_face, interpolated alike: 1 - O((eps / n)^2) where n >> eps, and vanishing in a
    /// cell the bed has emptied below the inertia floor. There the limited viscosity, of
    /// order eps, can no longer hold the cell against a weight it does not have
    /// (docs/model.md#rarefied-viscosity).
    fn weight<S: Real, M: Metric>(&self, m: &M, d: Dir, k: usize, a: S, b: S, n_face: S) -> S {
        if self.physics.mean_free_path_limit.is_none() {
            return S::cst(1.0);
        }
        let reg = &self.regularization;
        let carried = (reg.carried_density(a), reg.carried_density(b));
        m.interpolate(d, k, carried.0, carried.1) / n_face
    }

    /// The momentum equation of the velocity component of direction `D`.
    pub(super) fn momentum<S: Real, D: Direction, M: Metric>(
        &self,
        m: &M,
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
            let normal = m.face_difference(d, k, stress.normal[d][down], stress.normal[d][up]);
            // the hoop term over the face's control volume (centre to centre): the trapezoid
            // rule for sigma_tt over the radius there, by the volume's mean radius
            let force = if d == Dir::R {
                normal - mean(stress.hoop[up], stress.hoop[down]) / m.hoop_radius(i)
            } else {
                normal
            };
            let (jt, it) = t.up(j, i);
            let tangential = m.cell_difference(
                t,
                t.along(j, i),
                stress.shear[g.corner(j, i)],
                stress.shear[g.corner(jt, it)],
            );
            let force = force + tangential;
            let n_face = m.interpolate(d, k, inertial[down], inertial[up]);

            // (u . grad) u_d: along d between the neighbouring faces of d (zero on the
            // boundary faces), across it with a mirror ghost beyond the boundary; `across`
            // is first the other velocity component at the face, then its term
            let own = u[d][g.face(d, j, i)];
            let around = g.faces_around(d, j, i).map(|(a, b)| u[t][g.face(t, a, b)]);
            let across = m.around_face(d, j, i, around);
            let (ju, iu) = d.up(j, i);
            let (jd, id) = d.down(j, i);
            let along =
                own * (u[d][g.face(d, ju, iu)] - u[d][g.face(d, jd, id)]) / m.face_span(d, k);
            let mt = t.along(j, i);
            let above = if mt + 1 < g.count(t) {
                let (ja, ia) = t.up(j, i);
                u[d][g.face(d, ja, ia)]
            } else {
                own
            };
            let below = if mt > 0 {
                let (jb, ib) = t.down(j, i);
                u[d][g.face(d, jb, ib)]
            } else {
                own
            };
            let across = across * (above - below) / m.span(t, mt);
            let advection = along + across;
            let acceleration = force / n_face;
            // gravity along -z
            let acceleration = if d == Dir::Z {
                acceleration - self.weight(m, d, k, fl.n[down], fl.n[up], n_face)
            } else {
                acceleration
            };
            dy[g.velocity_index(d, j, i)] = acceleration - advection;
        });
    }
}
