//! The energy balance (2.5) per particle, at cell centres (docs/model.md#discrete-balances).
//!
//! (3/2) n dT/dt = -div J + sigma:E - gamma - (3/2) n u . grad T, with the heat flux
//! J = -kappa grad T - (n mu_e) grad ln n on interior faces (the coefficients interpolated to
//! the face, the gradients over the distance between the two centres), the
//! boundary fluxes (2.40)-(2.44) on the base and the sidewall from the values reconstructed
//! on the boundary face (docs/model.md#boundary-fluxes), none through the axis or the top.

use super::strain::Strain;
use super::{Fields, Model};
use crate::discretization::grid::{AlongR, AlongZ, Dir, Direction, PerDir};
use crate::discretization::metric::Metric;
use crate::discretization::operators::mean4;
use crate::model::boundary::{base_flux_in, extrapolate_to_face, wall_flux_in};
use crate::model::closure::Transport;
use crate::scalar::Real;

impl Model {
    /// The heat flux J along +d through every face of each direction.
    pub(super) fn heat_fluxes<S: Real, M: Metric>(
        &self,
        m: &M,
        fl: &Fields<S>,
        tr: &[Transport<S>],
        carried: &[S],
    ) -> PerDir<Vec<S>> {
        // each cell's occupancy, which weighs the density-gradient flux (none without it)
        let reg = &self.regularization;
        let occupancy: Vec<S> = if self.physics.closure.has_density_gradient_flux() {
            fl.n.iter().map(|&n| reg.occupancy(n)).collect()
        } else {
            Vec::new()
        };
        // through the horizontal faces, the closure's coefficients limited by the mean free
        // path when the case asks for it, at the inertial density as the viscosities'
        // limit (docs/model.md#vertical-conduction)
        let vertical: Vec<Transport<S>>;
        let tr_z = match self.physics.vertical_conduction_limit {
            None => tr,
            Some(limit) => {
                vertical =
                    fl.n.iter()
                        .zip(tr)
                        .map(|(&n, t)| t.with_conduction_limit(reg.inertial_density(n), limit))
                        .collect();
                &vertical
            }
        };
        PerDir {
            r: self.heat_flux::<S, AlongR, M>(m, fl, tr, carried, &occupancy),
            z: self.heat_flux::<S, AlongZ, M>(m, fl, tr_z, carried, &occupancy),
        }
    }

    /// [`Model::heat_fluxes`] through the faces of direction `D`.
    fn heat_flux<S: Real, D: Direction, M: Metric>(
        &self,
        m: &M,
        fl: &Fields<S>,
        tr: &[Transport<S>],
        carried: &[S],
        occupancy: &[S],
    ) -> Vec<S> {
        let (g, d) = (&self.grid, D::DIR);
        let p = &self.physics;
        let forcing = self.forcing.as_ref();
        // n and T on the boundary face at the lower or upper end of line `line` along d
        let boundary_state = |line: usize, upper: bool| {
            let (c0, c1) = g.boundary_cells(d, line, upper);
            let reach = m.boundary_reach(d, upper);
            (
                extrapolate_to_face(carried[c0], c1.map(|c| carried[c]), reach),
                extrapolate_to_face(fl.t[c0], c1.map(|c| fl.t[c]), reach),
            )
        };
        let mut heat = vec![S::zero(); g.face_slots(d)];
        let with_mu_e = p.closure.has_density_gradient_flux();
        g.for_each_interior_face(d, |j, i| {
            let (a, b) = g.cells_beside(d, j, i);
            let k = d.along(j, i);
            let kappa = m.interpolate(d, k, tr[a].kappa, tr[b].kappa);
            let conduction = kappa * (fl.t[b] - fl.t[a]);
            heat[g.face(d, j, i)] = if with_mu_e {
                // mu_e grad n as (n mu_e) grad ln n: n mu_e ~ T kappa stays finite where
                // the gas empties, and across a face where n falls by decades the flux
                // goes as the log of the ratio, not as the ratio (the arithmetic mean of
                // mu_e ~ 1/n is the dilute side's). n mu_e at the face is the cells'
                // harmonic mean: it carries heat out of the cell whose density is higher,
                // and must vanish with that cell's n mu_e ~ T^(3/2), which the hot dilute
                // side's value in an arithmetic mean would not let it do: the flux drained
                // the cold surface of a dense layer below T = 0. It needs particles on
                // both sides: n mu_e tends to a constant as n -> 0, and into a cell the
                // bed has emptied, where ln n is the floor's, it would carry heat that the
                // inertia floor turns into a hot vacuum; so it is weighted by both cells'
                // occupancy, 1 - O((eps / n)^2) where they hold more than the inertia
                // floor, 1e-6 where one is empty (docs/model.md#near-vacuum)
                let nu = m.harmonic(d, k, tr[a].mu_e * fl.n[a], tr[b].mu_e * fl.n[b])
                    * occupancy[a]
                    * occupancy[b];
                -(conduction + nu * (carried[b].ln() - carried[a].ln())) / m.gap(d, k)
            } else {
                -conduction / m.gap(d, k)
            };
        });
        // the flux into the bed through each end of each line across d: J there is
        // +inflow at the lower end and -inflow at the upper end
        for line in 0..g.count(d.other()) {
            let (lower, upper) = match d {
                // axis: nothing crosses it; sidewall: the loss (2.43)
                Dir::R => {
                    let (n, t) = boundary_state(line, true);
                    let z = g.z_centre(line);
                    let wall = wall_flux_in(
                        n,
                        t,
                        p.restitution_wall,
                        p.wall_flux_factor(),
                        p.wall_contact,
                    ) + forcing.map_or(0.0, |f| f.wall_heat_in(z));
                    (None, wall)
                }
                // base: the energy input (2.40); top: adiabatic unless forced
                Dir::Z => {
                    let (n, t) = boundary_state(line, false);
                    let r = g.r_centre(line);
                    let base = base_flux_in(
                        n,
                        t,
                        p.vb,
                        p.restitution_base,
                        p.base_flux_factor(),
                        p.wall_contact,
                    ) + forcing.map_or(0.0, |f| f.base_heat_in(r));
                    let top = S::cst(forcing.map_or(0.0, |f| f.top_heat_in(r)));
                    (Some(base), top)
                }
            };
            let n = g.count(d);
            let (jl, il, ju, iu) = match d {
                Dir::R => (line, 0, line, n),
                Dir::Z => (0, line, n, line),
            };
            if let Some(lower) = lower {
                heat[g.face(d, jl, il)] = lower;
            }
            heat[g.face(d, ju, iu)] = -upper;
        }
        heat
    }

    /// The fluxes of a state's energy balance: the heat fluxes and the advective fluxes of
    /// T through every face.
    pub(super) fn energy_fluxes<S: Real, M: Metric>(
        &self,
        m: &M,
        fl: &Fields<S>,
        tr: &[Transport<S>],
        carried: &[S],
    ) -> EnergyFluxes<S> {
        EnergyFluxes {
            heat: self.heat_fluxes(m, fl, tr, carried),
            convected: self.advective_fluxes(m, &fl.t, fl),
        }
    }

    /// The terms of the energy balance of cell (j, i), per unit volume: what
    /// [`Model::energy`] combines into dT/dt and [`Model::energy_budget`] sums over the bed.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn cell_energy<S: Real, M: Metric>(
        &self,
        m: &M,
        fx: &EnergyFluxes<S>,
        fl: &Fields<S>,
        tr: &[Transport<S>],
        e: &Strain<S>,
        j: usize,
        i: usize,
    ) -> CellEnergy<S> {
        let g = &self.grid;
        let c = g.cell(j, i);
        let shear2 = mean4(g.corners_of_cell(j, i), |k| e.shear[k].powi(2));
        let e_e = e.normal.r[c].powi(2) + e.hoop[c].powi(2) + e.normal.z[c].powi(2) + shear2 * 2.0;
        // sigma:E = -P div u + (lambda - 2 mu / 3)(div u)^2 + 2 mu E:E
        let pressure_work = -tr[c].pressure * e.div[c];
        let bulk = (tr[c].lambda - tr[c].mu * (2.0 / 3.0)) * e.div[c].powi(2);
        let shear = tr[c].mu * e_e * 2.0;
        CellEnergy {
            conducted: -self.divergence(m, &fx.heat, j, i),
            pressure_work,
            viscous: bulk + shear,
            work: pressure_work + bulk + shear,
            cooling: tr[c].gamma + tr[c].gamma_div * e.div[c],
            // u . grad T = div(u T) - T div u
            advection: self.divergence(m, &fx.convected, j, i) - fl.t[c] * e.div[c],
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn energy<S: Real, M: Metric>(
        &self,
        m: &M,
        fl: &Fields<S>,
        tr: &[Transport<S>],
        e: &Strain<S>,
        carried: &[S],
        inertial: &[S],
        dy: &mut [S],
    ) {
        let g = &self.grid;
        let fx = self.energy_fluxes(m, fl, tr, carried);
        g.for_each_cell(|j, i| {
            let c = g.cell(j, i);
            let t = self.cell_energy(m, &fx, fl, tr, e, j, i);
            dy[g.t_index(j, i)] =
                (t.conducted + t.work - t.cooling) / (inertial[c] * 1.5) - t.advection;
        });
    }
}

/// The face fluxes of the energy balance ([`Model::energy_fluxes`]).
pub(super) struct EnergyFluxes<S> {
    /// The heat flux J along +d through every face of each direction, the boundary fluxes
    /// on the boundary faces ([`Model::heat_fluxes`]).
    pub heat: PerDir<Vec<S>>,
    /// T on each face times the normal velocity ([`Model::advective_fluxes`]).
    pub convected: PerDir<Vec<S>>,
}

/// The terms of one cell's energy balance, per unit volume ([`Model::cell_energy`]):
/// (3/2) n_inertial (dT/dt + u . grad T) = conducted + work - cooling.
pub(super) struct CellEnergy<S> {
    /// -div J.
    pub conducted: S,
    /// -P div u.
    pub pressure_work: S,
    /// The viscous part of sigma:E, (lambda - 2 mu / 3)(div u)^2 + 2 mu E:E.
    pub viscous: S,
    /// sigma:E = pressure_work + viscous, summed in the order the balance has always
    /// summed it (so that dT/dt is the same to the last bit).
    pub work: S,
    /// The collisional loss gamma + gamma_div div u.
    pub cooling: S,
    /// u . grad T = div(u T_face) - T div u.
    pub advection: S,
}
