//! Rates of strain and stresses of the axisymmetric flow (docs/model.md#discrete-balances).
//!
//! E_rr = du_r/dr, E_tt = u_r/r, E_zz = du_z/dz and div u at cell centres; the shear rate
//! E_rz = (du_r/dz + du_z/dr)/2 at corners, zero on every boundary corner (free slip at the
//! walls, symmetry at the axis). The stress sigma = -P I + (lambda - 2 mu/3)(div u) I +
//! 2 mu E: its normal components at cell centres, its shear component at corners with the
//! viscosity interpolated bilinearly from the four surrounding cells (their mean on a
//! uniform grid). Differences of face velocities divide by the distance between the faces:
//! a cell's width along its own direction, the gap between centres across the other.

use super::{Fields, Model};
use crate::discretization::grid::{AlongR, AlongZ, Dir, Direction, PerDir};
use crate::discretization::metric::Metric;
use crate::discretization::operators::mean;
use crate::model::closure::Transport;
use crate::scalar::Real;

/// Rates of strain.
pub(super) struct Strain<S> {
    /// div u at cells.
    pub div: Vec<S>,
    /// The normal rates E_rr, E_zz at cells.
    pub normal: PerDir<Vec<S>>,
    /// The hoop rate E_tt = u_r / r at cells.
    pub hoop: Vec<S>,
    /// The shear rate E_rz at corners.
    pub shear: Vec<S>,
}

/// Stresses.
pub(super) struct Stress<S> {
    /// sigma_rr, sigma_zz at cells.
    pub normal: PerDir<Vec<S>>,
    /// sigma_tt at cells.
    pub hoop: Vec<S>,
    /// sigma_rz at corners.
    pub shear: Vec<S>,
}

impl Model {
    pub(super) fn strain<S: Real, M: Metric>(&self, m: &M, fl: &Fields<S>) -> Strain<S> {
        let g = &self.grid;
        let nc = g.cells();
        let u = &fl.u;
        let mut div = vec![S::zero(); nc];
        let mut normal = PerDir::from_fn(|_| vec![S::zero(); nc]);
        let mut hoop = vec![S::zero(); nc];
        // one pass over the cells: separate passes per rate cost more (in branch
        // mispredictions at their loop exits) than their arithmetic on the grids runs use
        g.for_each_cell(|j, i| {
            let c = g.cell(j, i);
            div[c] = self.divergence(m, u, j, i);
            let (out, inn) = (u.r[g.face(Dir::R, j, i + 1)], u.r[g.face(Dir::R, j, i)]);
            hoop[c] = mean(out, inn) / m.r_centre(i);
            normal.r[c] = self.normal_rate::<S, AlongR, M>(m, &u.r, j, i);
            normal.z[c] = self.normal_rate::<S, AlongZ, M>(m, &u.z, j, i);
        });
        let mut shear = vec![S::zero(); g.corner_slots()];
        for j in 1..g.nz {
            for i in 1..g.nr {
                // du_r/dz + du_z/dr: each component differenced across the other direction
                let across = |d: Dir| {
                    let t = d.other();
                    let (jd, id) = t.down(j, i);
                    (u[d][g.face(d, j, i)] - u[d][g.face(d, jd, id)]) / m.gap(t, t.along(j, i))
                };
                shear[g.corner(j, i)] = (across(Dir::R) + across(Dir::Z)) * 0.5;
            }
        }
        Strain {
            div,
            normal,
            hoop,
            shear,
        }
    }

    /// The normal rate of strain du_d/dx_d of direction `D` at cell (j, i), from the face
    /// velocities `u` of that direction.
    #[inline(always)]
    fn normal_rate<S: Real, D: Direction, M: Metric>(
        &self,
        m: &M,
        u: &[S],
        j: usize,
        i: usize,
    ) -> S {
        let (g, d) = (&self.grid, D::DIR);
        let (ju, iu) = d.up(j, i);
        (u[g.face(d, ju, iu)] - u[g.face(d, j, i)]) / m.width(d, d.along(j, i))
    }

    pub(super) fn stress<S: Real, M: Metric>(
        &self,
        m: &M,
        tr: &[Transport<S>],
        e: &Strain<S>,
    ) -> Stress<S> {
        let g = &self.grid;
        let nc = g.cells();
        let mut shear = vec![S::zero(); g.corner_slots()];
        for j in 1..g.nz {
            for i in 1..g.nr {
                let k = g.corner(j, i);
                let mu = m.at_corner(j, i, g.cells_around_corner(j, i).map(|c| tr[c].mu));
                shear[k] = mu * e.shear[k] * 2.0;
            }
        }
        let mut normal = PerDir::from_fn(|_| vec![S::zero(); nc]);
        let mut hoop = vec![S::zero(); nc];
        for c in 0..nc {
            let iso = -tr[c].pressure + (tr[c].lambda - tr[c].mu * (2.0 / 3.0)) * e.div[c];
            let two_mu = tr[c].mu * 2.0;
            for d in Dir::BOTH {
                normal[d][c] = iso + two_mu * e.normal[d][c];
            }
            hoop[c] = iso + two_mu * e.hoop[c];
        }
        Stress {
            normal,
            hoop,
            shear,
        }
    }
}
