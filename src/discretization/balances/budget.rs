//! The fluctuation-energy budget of a state (docs/model.md#energy-budget): where the
//! energy the base puts in goes.
//!
//! The total fluctuation energy is E = 2 pi sum_cells V (3/2) n T, and its rate of change
//! under the semi-discrete balances is, exactly,
//!
//! ```text
//! dE/dt = 2 pi sum V (3/2) (T dn/dt + n dT/dt)
//!       = base_input - wall_loss + lid_input
//!         - collisional_dissipation + viscous_heating + pressure_work
//!         + advection + inertia_floor + forcing
//! ```
//!
//! each term summed from the per-cell terms of the energy balance ([`Model::cell_energy`])
//! and the face fluxes it uses: the heat fluxes through interior faces telescope, leaving
//! the boundary fluxes; `advection` is what the discrete transport of n and T does not
//! conserve (zero where both face values are the means of their cells); `inertia_floor`
//! is the share of the heating the near-vacuum floor does not store. The imbalance, dE/dt
//! from the right-hand side less the sum, is round-off.

use super::Model;
use crate::discretization::grid::{Dir, Field};
use crate::discretization::metric::{Metric, Uniform};
use std::f64::consts::PI;

/// The fluctuation-energy budget of one state, in units of m g d (E) and m g d sqrt(g/d)
/// (the rates), over the whole bed (the 2 pi of the azimuth included). Losses are
/// positive numbers: dE/dt = [`EnergyBudget::sum`] + [`EnergyBudget::imbalance`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyBudget {
    /// E = 2 pi sum V (3/2) n T.
    pub energy: f64,
    /// dE/dt from the right-hand side: 2 pi sum V (3/2) (T dn/dt + n dT/dt).
    pub rate: f64,
    /// The heat flux into the bed through the vibrating base (docs/model.md#boundary-fluxes).
    pub base_input: f64,
    /// The heat flux out of the bed through the dissipative sidewall (>= 0).
    pub wall_loss: f64,
    /// The heat flux into the bed through the lid: zero (adiabatic) unless a verification
    /// forcing adds one. Nothing crosses the axis, a face of zero area.
    pub lid_input: f64,
    /// The collisional loss, 2 pi sum V (gamma + gamma_div div u).
    pub collisional_dissipation: f64,
    /// The viscous part of sigma:E, 2 pi sum V ((lambda - 2 mu/3)(div u)^2 + 2 mu E:E).
    pub viscous_heating: f64,
    /// The work of the pressure on the fluctuations, 2 pi sum V (-P div u).
    pub pressure_work: f64,
    /// What the discrete transport of n and T leaves over:
    /// 2 pi sum V (3/2) (T dn/dt - n u . grad T), the divergence of a flux in the
    /// continuum and exactly zero where the mass and T face values are the means of their
    /// cells; the donor cap and the flux floor make it non-zero.
    pub advection: f64,
    /// The heating the near-vacuum inertia floor does not store:
    /// 2 pi sum V (n / n_inertial - 1)(-div J + sigma:E - gamma - gamma_div div u),
    /// relative size (eps/n)^2 in a full cell, the whole heating of an emptied one.
    pub inertia_floor: f64,
    /// The verification forcing's rates, 2 pi sum V (3/2) (T f_n + n f_T): zero in a run.
    pub forcing: f64,
}

impl EnergyBudget {
    /// The sum of the terms, which dE/dt equals to round-off.
    pub fn sum(&self) -> f64 {
        self.base_input - self.wall_loss + self.lid_input - self.collisional_dissipation
            + self.viscous_heating
            + self.pressure_work
            + self.advection
            + self.inertia_floor
            + self.forcing
    }

    /// dE/dt less the sum of the terms: round-off.
    pub fn imbalance(&self) -> f64 {
        self.rate - self.sum()
    }

    /// The budget as fractions of the base's input.
    pub fn fractions(&self) -> EnergyFractions {
        let of = |x: f64| x / self.base_input;
        EnergyFractions {
            base_input: self.base_input,
            wall_loss: of(self.wall_loss),
            collisional_dissipation: of(self.collisional_dissipation),
            viscous_heating: of(self.viscous_heating),
            pressure_work: of(self.pressure_work),
            advection: of(self.advection),
            inertia_floor: of(self.inertia_floor),
            rate: of(self.rate),
            imbalance: of(self.imbalance()),
        }
    }
}

/// An [`EnergyBudget`] as fractions of the base's input, as `/steady` stores it and the
/// summary prints it:
///
/// ```text
/// 1 = wall_loss + collisional_dissipation - viscous_heating - pressure_work
///     - advection - inertia_floor + rate - imbalance
/// ```
///
/// where at steady state rate and imbalance are near zero.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EnergyFractions {
    /// The base's input itself (m g d sqrt(g/d)).
    pub base_input: f64,
    pub wall_loss: f64,
    pub collisional_dissipation: f64,
    pub viscous_heating: f64,
    pub pressure_work: f64,
    pub advection: f64,
    pub inertia_floor: f64,
    /// dE/dt.
    pub rate: f64,
    /// dE/dt less the sum of the terms.
    pub imbalance: f64,
}

impl Model {
    /// The energy budget of the state `y` ([`EnergyBudget`]), with its own evaluation of
    /// the right-hand side for dE/dt.
    pub fn energy_budget(&self, y: &[f64]) -> EnergyBudget {
        let mut dy = vec![0.0; y.len()];
        self.rhs(y, &mut dy);
        self.energy_budget_with_rates(y, &dy)
    }

    /// The energy budget of the state `y` whose rates f(y) are `dy` (from [`Model::rhs`]),
    /// over the metric [`Model::rhs`] uses.
    pub fn energy_budget_with_rates(&self, y: &[f64], dy: &[f64]) -> EnergyBudget {
        match Uniform::of(&self.grid) {
            Some(uniform) => self.energy_budget_on(&uniform, y, dy),
            None => self.energy_budget_on(&self.grid, y, dy),
        }
    }

    fn energy_budget_on<M: Metric>(&self, m: &M, y: &[f64], dy: &[f64]) -> EnergyBudget {
        let g = &self.grid;
        let reg = &self.regularization;
        let fl = self.fields(y);
        let tr = self.transport(&fl);
        let strain = self.strain(m, &fl);
        let carried: Vec<f64> = fl.n.iter().map(|&n| reg.carried_density(n)).collect();
        let inertial: Vec<f64> = fl.n.iter().map(|&n| reg.inertial_density(n)).collect();
        let mass = self.advective_fluxes(m, &carried, &fl);
        let fx = self.energy_fluxes(m, &fl, &tr, &carried);
        let mut b = EnergyBudget::default();
        g.for_each_cell(|j, i| {
            let c = g.cell(j, i);
            let v = g.volume(j, i) * 2.0 * PI;
            let (n, t) = (fl.n[c], fl.t[c]);
            let (dn, dt) = (dy[g.n_index(j, i)], dy[g.t_index(j, i)]);
            let terms = self.cell_energy(m, &fx, &fl, &tr, &strain, j, i);
            b.energy += v * 1.5 * n * t;
            b.rate += v * 1.5 * (t * dn + n * dt);
            b.collisional_dissipation += v * terms.cooling;
            b.viscous_heating += v * terms.viscous;
            b.pressure_work += v * terms.pressure_work;
            let heating = terms.conducted + terms.work - terms.cooling;
            b.inertia_floor += v * (n - inertial[c]) / inertial[c] * heating;
            let transported = -self.divergence(m, &mass, j, i);
            b.advection += v * 1.5 * (t * transported - n * terms.advection);
            if let Some(f) = &self.forcing {
                let (r, z) = (g.r_centre(i), g.z_centre(j));
                let (f_n, f_t) = (
                    f.rate(Field::Density, r, z),
                    f.rate(Field::Temperature, r, z),
                );
                b.forcing += v * 1.5 * (t * f_n + n * f_t);
            }
        });
        // the boundary faces: J is along +r or +z, so +inflow at the base and -inflow at
        // the sidewall and the lid; the face areas over 2 pi are R dz and r_i dr
        for j in 0..g.nz {
            let area = g.r_face(g.nr) * g.width(Dir::Z, j) * 2.0 * PI;
            b.wall_loss += area * fx.heat.r[g.face(Dir::R, j, g.nr)];
        }
        for i in 0..g.nr {
            let area = g.r_centre(i) * g.width(Dir::R, i) * 2.0 * PI;
            b.base_input += area * fx.heat.z[g.face(Dir::Z, 0, i)];
            b.lid_input -= area * fx.heat.z[g.face(Dir::Z, g.nz, i)];
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::grid::Grid;
    use crate::discretization::jacobian::probe_state;
    use crate::model::Physics;
    use crate::model::closure::Closure;

    /// A model of a dissipative wall, regularized at a mean density such that some cells
    /// of `state` sit below the inertia floor.
    fn model(closure: Closure, limit: Option<f64>) -> Model {
        let mut physics = Physics::for_tests();
        physics.closure = closure;
        physics.mean_free_path_limit = limit;
        physics.restitution_wall = 0.7;
        Model::new(Grid::new(5, 7, 3.0, 6.0), physics)
    }

    /// A generic state far from steady: positive n and T with gradients both ways, an
    /// emptied cell and a nearly empty one, and velocities through every face.
    fn state(m: &Model) -> Vec<f64> {
        let g = &m.grid;
        let mut y = probe_state(m);
        y[g.n_index(6, 1)] = 1e-14;
        y[g.n_index(6, 2)] = -1e-15;
        y[g.n_index(5, 4)] *= 1e-3;
        y
    }

    #[test]
    fn the_budget_closes_at_a_state_far_from_steady() {
        let cases = [Closure::Jenkins, Closure::GarzoDufty]
            .into_iter()
            .flat_map(|c| [(c, None), (c, Some(2.5))]);
        for (closure, limit) in cases {
            let mut m = model(closure, limit);
            if limit.is_some() {
                // with exact losses too (docs/model.md#exact-losses)
                m.physics.losses = crate::model::Losses::Exact;
            }
            let y = state(&m);
            let b = m.energy_budget(&y);
            let scale = b.base_input.abs() + b.wall_loss + b.collisional_dissipation;
            assert!(
                b.imbalance().abs() < 1e-13 * scale,
                "{closure:?} {limit:?}: imbalance {:e} of {scale:e}: {b:?}",
                b.imbalance()
            );
            // far from steady, every term is there
            for (name, v) in [
                ("rate", b.rate),
                ("base", b.base_input),
                ("wall", b.wall_loss),
                ("dissipation", b.collisional_dissipation),
                ("viscous", b.viscous_heating),
                ("pressure", b.pressure_work),
                ("advection", b.advection),
                ("floor", b.inertia_floor),
            ] {
                assert!(
                    v.abs() > 1e-6 * scale,
                    "{closure:?} {limit:?}: {name} = {v:e}"
                );
            }
            assert!(b.wall_loss > 0.0 && b.collisional_dissipation > 0.0);
            assert_eq!((b.lid_input, b.forcing), (0.0, 0.0));
            // dropping any one term leaves an imbalance far above round-off
            let dropped = EnergyBudget {
                pressure_work: 0.0,
                ..b
            };
            assert!(dropped.imbalance().abs() > 1e-6 * scale);
        }
    }

    /// Exact losses scale the budget's three loss terms at a given state by their closed-form
    /// factors: the base input by (1 + eb) / 2, the sidewall loss by (1 + ew) / 2 and, for
    /// Jenkins, the collisional dissipation by (1 + e) / 2 (Garzo-Dufty's unchanged); the
    /// rest of the budget is the paper model's.
    #[test]
    fn exact_losses_scale_the_budget_by_one_plus_e_over_two() {
        for closure in [Closure::Jenkins, Closure::GarzoDufty] {
            let paper = model(closure, Some(2.5));
            let mut exact = model(closure, Some(2.5));
            exact.physics.losses = crate::model::Losses::Exact;
            let y = state(&paper);
            let (a, b) = (paper.energy_budget(&y), exact.energy_budget(&y));
            let p = &paper.physics;
            let half = |e: f64| 0.5 * (1.0 + e);
            let close = |x: f64, want: f64| (x / want - 1.0).abs() < 1e-12;
            assert!(
                close(b.base_input, a.base_input * half(p.restitution_base)),
                "{closure:?}"
            );
            assert!(
                close(b.wall_loss, a.wall_loss * half(p.restitution_wall)),
                "{closure:?}"
            );
            let cooling = match closure {
                Closure::Jenkins => half(p.restitution),
                Closure::GarzoDufty => 1.0,
            };
            assert!(
                close(
                    b.collisional_dissipation,
                    a.collisional_dissipation * cooling
                ),
                "{closure:?}"
            );
            assert!(close(b.viscous_heating, a.viscous_heating), "{closure:?}");
        }
    }

    /// Without the donor cap and the regularization the discrete transport conserves the
    /// energy exactly: where n and T fall along the flow through every face, the donor is
    /// the larger cell, both face values are the means of their cells, and the advection
    /// term is round-off.
    #[test]
    fn advection_conserves_energy_where_the_face_values_are_means() {
        let m =
            model(Closure::Jenkins, None).with_regularization(crate::model::Regularization::NONE);
        let g = &m.grid;
        let mut y = probe_state(&m);
        for (j, i) in g.cell_positions() {
            let (r, z) = (g.r_centre(i), g.z_centre(j));
            y[g.n_index(j, i)] = 0.3 * (1.0 - 0.05 * r - 0.03 * z);
            y[g.t_index(j, i)] = 1.5 - 0.05 * r - 0.04 * z;
        }
        for u in &mut y[2 * g.cells()..] {
            *u = u.abs() + 0.01;
        }
        let b = m.energy_budget(&y);
        let scale = b.wall_loss + b.collisional_dissipation;
        assert!(
            b.advection.abs() < 1e-13 * scale,
            "advection {:e} of {scale:e}",
            b.advection
        );
        assert_eq!(b.inertia_floor, 0.0);
        assert!(b.imbalance().abs() < 1e-13 * scale, "{b:?}");
        // a cell a tenth as dense as its neighbours is the smaller donor of its outflow
        // faces, where the cap holds the face value below the mean
        y[g.n_index(3, 2)] *= 0.1;
        let capped = m.energy_budget(&y);
        assert!(capped.advection.abs() > 1e-5 * scale, "{capped:?}");
        assert!(capped.imbalance().abs() < 1e-13 * scale, "{capped:?}");
    }
}
