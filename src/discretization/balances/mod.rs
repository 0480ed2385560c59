//! The semi-discrete balances (2.3)-(2.5) on the staggered grid: dy/dt = f(y)
//! (docs/model.md#discrete-balances).
//!
//! Finite volumes in the axisymmetric r-z plane. Mass is advanced in conservative form
//! (fluxes n u through faces), so the particle number is conserved to round-off. Momentum
//! and energy are advanced per unit mass / per particle (the conservative forms minus u or
//! 3T/2 times the continuity equation): the same steady states, with u and T as unknowns.
//!
//! [`Model::rhs`] evaluates, in order: the unpacked fields and the closure at every cell,
//! the rates of strain and the stresses ([`strain`]), the continuity equation (here), the
//! momentum equations of both directions ([`momentum`]) and the energy equation
//! ([`energy`]). Work arrays live where [`Grid`] says: cells at [`Grid::cell`], faces of a
//! direction (boundaries included) at [`Grid::face`], corners at [`Grid::corner`].
//! [`Model::energy_budget`] (`budget.rs`) sums the energy equation's own terms over the bed:
//! where the energy goes, with dE/dt from the right-hand side (docs/model.md#energy-budget).

mod budget;
mod energy;
mod momentum;
mod strain;

pub use budget::{EnergyBudget, EnergyFractions};

use crate::discretization::grid::{AlongR, AlongZ, Dir, Direction, Field, Grid, PerDir};
use crate::discretization::metric::{Metric, Uniform};
use crate::discretization::operators::donor_limited;
use crate::model::closure::{Transport, blended_transport};
use crate::model::{Physics, Regularization};
use crate::scalar::Real;
use std::sync::{Arc, OnceLock};

/// Extra, state-independent terms for verification by manufactured solutions: a rate added
/// to each semi-discrete equation and heat fluxes added at the boundaries. Physical runs
/// have none.
pub trait Forcing: Send + Sync + std::fmt::Debug {
    /// Added to d(field)/dt at the unknown's location (r, z): a cell centre for n and T,
    /// a face centre for u_r and u_z.
    fn rate(&self, field: Field, r: f64, z: f64) -> f64;
    /// Added to the energy flux into the bed through the base, at radius r.
    fn base_heat_in(&self, _r: f64) -> f64 {
        0.0
    }
    /// Added to the energy flux into the bed through the sidewall, at height z.
    fn wall_heat_in(&self, _z: f64) -> f64 {
        0.0
    }
    /// Added to the energy flux into the bed through the top (otherwise adiabatic), at r.
    fn top_heat_in(&self, _r: f64) -> f64 {
        0.0
    }
}

/// Grid plus physics: the right-hand side of the semi-discrete system.
#[derive(Clone, Debug)]
pub struct Model {
    pub grid: Grid,
    pub physics: Physics,
    /// Manufactured-solution terms (None in physical runs).
    pub forcing: Option<Arc<dyn Forcing>>,
    /// The near-vacuum regularization, from the bed's mean density unless a test opts out.
    pub regularization: Regularization,
    /// The Jacobian's structural non-zeros, probed once (`Model::sparsity`) and shared by
    /// the clones of this model (the march and a Newton finish use the same pattern).
    pattern: Arc<OnceLock<Vec<(usize, usize)>>>,
    /// The closure homotopy of the column start's continuation (`run::continuation`):
    /// Some(s) takes the coefficients (1 - s) Jenkins + s Garzo-Dufty
    /// ([`crate::model::closure::blended_transport`]) in place of `physics.closure`'s.
    /// None (every run) leaves the closure alone. Set by [`Model::with_closure_blend`].
    closure_blend: Option<f64>,
}

/// Fields unpacked from the state vector, with boundary faces filled in (zero normal
/// velocity).
pub struct Fields<S> {
    /// Number density at cells.
    pub n: Vec<S>,
    /// Temperature at cells.
    pub t: Vec<S>,
    /// Normal velocity on every face of each direction.
    pub u: PerDir<Vec<S>>,
}

impl Model {
    /// The model of `physics` on `grid`, with the near-vacuum regularization of the bed's
    /// mean density N / (pi R^2 L).
    pub fn new(grid: Grid, physics: Physics) -> Self {
        let mut model = Self {
            grid,
            physics,
            forcing: None,
            regularization: Regularization::NONE,
            pattern: Arc::default(),
            closure_blend: None,
        };
        model.regularization = Regularization::for_mean_density(model.mean_density());
        model
    }

    /// The bed's mean number density N / (pi R^2 L), the scale of the near-vacuum
    /// regularization.
    pub fn mean_density(&self) -> f64 {
        let g = &self.grid;
        self.physics.particles / (std::f64::consts::PI * g.radius.powi(2) * g.height)
    }

    /// The same model with another regularization (tests of the bare equations use
    /// [`Regularization::NONE`]).
    pub fn with_regularization(mut self, regularization: Regularization) -> Self {
        self.regularization = regularization;
        self.pattern = Arc::default();
        self
    }

    /// The same model with the closure homotopy at `s` (see `closure_blend`): the
    /// coefficients (1 - s) Jenkins + s Garzo-Dufty, whatever `physics.closure` says.
    pub fn with_closure_blend(mut self, s: f64) -> Self {
        self.closure_blend = Some(s);
        self.pattern = Arc::default();
        self
    }

    /// The closure homotopy's parameter, if the model has one.
    pub fn closure_blend(&self) -> Option<f64> {
        self.closure_blend
    }

    /// The same model with manufactured-solution terms.
    pub fn with_forcing(mut self, forcing: Arc<dyn Forcing>) -> Self {
        self.forcing = Some(forcing);
        self.pattern = Arc::default();
        self
    }

    /// The structural non-zeros (row, column) of the Jacobian
    /// ([`crate::discretization::jacobian::sparsity_pattern`]), probed on first use and kept
    /// (a probe costs 4 K^2 dual evaluations of the right-hand side).
    pub fn sparsity(&self) -> &[(usize, usize)] {
        self.pattern
            .get_or_init(|| crate::discretization::jacobian::sparsity_pattern(self))
    }

    /// The density of the steady measure and the diagnostics:
    /// [`Regularization::effective_density`].
    #[inline]
    pub fn effective_density<S: Real>(&self, n: S) -> S {
        self.regularization.effective_density(n)
    }

    /// Add the forcing's rates to dy, and return nothing when there is none.
    fn add_forcing<S: Real>(&self, dy: &mut [S]) {
        let Some(forcing) = &self.forcing else { return };
        let g = &self.grid;
        for (k, d) in dy.iter_mut().enumerate() {
            let (field, a, b) = g.locate(k);
            let (r, z) = match field {
                Field::Density | Field::Temperature => (g.r_centre(b), g.z_centre(a)),
                Field::RadialVelocity => g.face_position(Dir::R, a, b),
                Field::AxialVelocity => g.face_position(Dir::Z, a, b),
            };
            *d += S::cst(forcing.rate(field, r, z));
        }
    }

    /// Unpack the state; boundary-face velocities are zero.
    pub fn fields<S: Real>(&self, y: &[S]) -> Fields<S> {
        let g = &self.grid;
        let nc = g.cells();
        Fields {
            n: y[..nc].to_vec(),
            t: y[nc..2 * nc].to_vec(),
            u: PerDir {
                r: self.face_velocities::<S, AlongR>(y),
                z: self.face_velocities::<S, AlongZ>(y),
            },
        }
    }

    /// The velocity of direction `D` on every face of that direction (zero on the
    /// boundary faces).
    fn face_velocities<S: Real, D: Direction>(&self, y: &[S]) -> Vec<S> {
        let (g, d) = (&self.grid, D::DIR);
        let mut faces = vec![S::zero(); g.face_slots(d)];
        g.for_each_interior_face(d, |j, i| {
            faces[g.face(d, j, i)] = y[g.velocity_index(d, j, i)];
        });
        faces
    }

    /// Divergence of a face-normal flux field at cell (j, i):
    /// (1/r) d(r F_r)/dr + dF_z/dz in finite-volume form.
    #[inline]
    fn divergence<S: Real, M: Metric>(
        &self,
        m: &M,
        flux: &PerDir<Vec<S>>,
        j: usize,
        i: usize,
    ) -> S {
        let g = &self.grid;
        let along = |d: Dir| {
            let (ju, iu) = d.up(j, i);
            m.cell_difference(
                d,
                d.along(j, i),
                flux[d][g.face(d, j, i)],
                flux[d][g.face(d, ju, iu)],
            )
        };
        along(Dir::R) + along(Dir::Z)
    }

    /// Face values of a positive cell field times the normal velocity, on every face (zero
    /// on the boundary faces, where the normal velocity is zero). See [`donor_limited`]:
    /// the linear interpolation to the face, capped at twice the cell the flow leaves.
    fn advective_fluxes<S: Real, M: Metric>(
        &self,
        m: &M,
        cell: &[S],
        fl: &Fields<S>,
    ) -> PerDir<Vec<S>> {
        PerDir {
            r: self.advective_flux::<S, AlongR, M>(m, cell, fl),
            z: self.advective_flux::<S, AlongZ, M>(m, cell, fl),
        }
    }

    /// [`Model::advective_fluxes`] through the faces of direction `D`.
    fn advective_flux<S: Real, D: Direction, M: Metric>(
        &self,
        m: &M,
        cell: &[S],
        fl: &Fields<S>,
    ) -> Vec<S> {
        let (g, d) = (&self.grid, D::DIR);
        let mut flux = vec![S::zero(); g.face_slots(d)];
        g.for_each_interior_face(d, |j, i| {
            let k = g.face(d, j, i);
            let u = fl.u[d][k];
            let (down, up) = g.cells_beside(d, j, i);
            let face = m.interpolate(d, d.along(j, i), cell[down], cell[up]);
            flux[k] = donor_limited(cell[down], cell[up], face, u) * u;
        });
        flux
    }

    /// Closure at every cell, with the viscosities limited by the mean free path when the
    /// case asks for it (docs/model.md#rarefied-viscosity). The limit sees the inertial
    /// density: a cell the regularization makes respond as if it held eps has the viscosity
    /// per particle of eps, not of its vanishing n.
    pub fn transport<S: Real>(&self, fl: &Fields<S>) -> Vec<Transport<S>> {
        let p = &self.physics;
        let reg = &self.regularization;
        fl.n.iter()
            .zip(&fl.t)
            .map(|(&n, &t)| {
                match self.closure_blend {
                    None => p.closure_transport(n, t),
                    Some(s) => {
                        blended_transport(n, t, p.restitution, s, p.jenkins_cooling_factor())
                    }
                }
                .with_mean_free_path_limit(reg.inertial_density(n), p.mean_free_path_limit)
            })
            .collect()
    }

    /// The right-hand side f(y) of dy/dt = f(y): the balances over the [`Uniform`] metric on
    /// a uniform grid, over the grid's tables otherwise (see [`Metric`]).
    pub fn rhs<S: Real>(&self, y: &[S], dy: &mut [S]) {
        match Uniform::of(&self.grid) {
            Some(uniform) => self.rhs_on(&uniform, y, dy),
            None => self.rhs_on(&self.grid, y, dy),
        }
    }

    /// [`Model::rhs`] with the distances and weights of `m`.
    fn rhs_on<S: Real, M: Metric>(&self, m: &M, y: &[S], dy: &mut [S]) {
        let g = &self.grid;
        let reg = &self.regularization;
        let fl = self.fields(y);
        let tr = self.transport(&fl);
        let strain = self.strain(m, &fl);
        let stress = self.stress(m, &tr, &strain);
        // the densities the mass fluxes carry and the boundary fluxes see, and those the
        // per-particle equations divide by (see `Regularization`)
        let carried: Vec<S> = fl.n.iter().map(|&n| reg.carried_density(n)).collect();
        let inertial: Vec<S> = fl.n.iter().map(|&n| reg.inertial_density(n)).collect();

        // ---- continuity (2.3), conservative ----
        let mass = self.advective_fluxes(m, &carried, &fl);
        g.for_each_cell(|j, i| {
            dy[g.n_index(j, i)] = -self.divergence(m, &mass, j, i);
        });
        // ---- momentum (2.4) on the interior faces of each direction ----
        self.momentum::<S, AlongR, M>(m, &fl, &stress, &inertial, dy);
        self.momentum::<S, AlongZ, M>(m, &fl, &stress, &inertial, dy);
        // ---- energy (2.5) per particle ----
        self.energy(m, &fl, &tr, &strain, &carried, &inertial, dy);
        self.add_forcing(dy);
    }

    /// The bed's fluctuation (thermal) energy E = 2 pi sum (3/2) n T r dr dz, the
    /// energy budget's `energy` without the budget's other terms.
    pub fn fluctuation_energy(&self, y: &[f64]) -> f64 {
        let g = &self.grid;
        let mut s = 0.0;
        g.for_each_cell(|j, i| {
            s += 1.5 * y[g.n_index(j, i)] * y[g.t_index(j, i)] * g.volume(j, i);
        });
        s * 2.0 * std::f64::consts::PI
    }

    /// Total particle number N = 2 pi sum n r dr dz.
    pub fn particles(&self, y: &[f64]) -> f64 {
        let g = &self.grid;
        let mut s = 0.0;
        g.for_each_cell(|j, i| {
            s += y[g.n_index(j, i)] * g.volume(j, i);
        });
        s * 2.0 * std::f64::consts::PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::jacobian::probe_state;

    fn model() -> Model {
        Model::new(Grid::new(4, 6, 3.0, 6.0), Physics::for_tests())
    }

    /// A bed of uniform n and T holds (3/2) n T pi R^2 H of fluctuation energy, as the
    /// energy budget's own sum says too.
    #[test]
    fn fluctuation_energy_of_a_uniform_bed() {
        let m = model();
        let g = &m.grid;
        let (n, t) = (0.2, 1.7);
        let mut y = vec![0.0; g.unknowns()];
        g.for_each_cell(|j, i| {
            y[g.n_index(j, i)] = n;
            y[g.t_index(j, i)] = t;
        });
        let want = 1.5 * n * t * std::f64::consts::PI * g.radius.powi(2) * g.height;
        let e = m.fluctuation_energy(&y);
        assert!((e / want - 1.0).abs() < 1e-13, "{e} against {want}");
        assert!((m.energy_budget(&y).energy / e - 1.0).abs() < 1e-13);
    }

    /// The regularization changes the rates of a state with every cell well above it by
    /// its relative size squared only, and keeps the rates of a cell emptied to (or just
    /// below) zero finite, where 1/n makes them infinite.
    #[test]
    fn regularization_keeps_an_emptied_cell_finite_and_leaves_a_full_state_alone() {
        let bare = model().with_regularization(Regularization::NONE);
        let floored = model().with_regularization(Regularization::for_mean_density(0.05));
        let y = probe_state(&bare);
        let (mut a, mut b) = (vec![0.0; y.len()], vec![0.0; y.len()]);
        bare.rhs(&y, &mut a);
        floored.rhs(&y, &mut b);
        for (k, (x, z)) in a.iter().zip(&b).enumerate() {
            assert!(
                (x - z).abs() <= 1e-9 * (1.0 + x.abs()),
                "unknown {k}: {x} vs {z}"
            );
        }
        let g = &bare.grid;
        let mut empty = y.clone();
        empty[g.n_index(5, 1)] = 0.0;
        empty[g.n_index(5, 2)] = -1e-20;
        bare.rhs(&empty, &mut a);
        assert!(
            !a[g.t_index(5, 1)].is_finite(),
            "1/n at n = 0: {}",
            a[g.t_index(5, 1)]
        );
        // the radial face between the two emptied cells: its n_face is ~0 without the
        // floor, eps with it, against gravity-sized accelerations elsewhere
        let face = g.u_r_face_index(5, 2);
        assert!(a[face].abs() > 1e12, "unfloored acceleration {}", a[face]);
        floored.rhs(&empty, &mut b);
        assert!(b[face].abs() < 1e8, "floored acceleration {}", b[face]);
        let bad: Vec<_> = b
            .iter()
            .enumerate()
            .filter(|(_, v)| !v.is_finite())
            .map(|(k, v)| (g.locate(k), *v))
            .collect();
        assert!(bad.is_empty(), "finite with the floors: {bad:?}");
    }

    /// On a stretched grid, a bed at rest with a radially varying pressure feels exactly
    /// -dP/dr at every radial face, the pressure difference over the distance between the
    /// centres: the hoop term cancels the -P/r of (1/r) d(r sigma_rr)/dr over the face's
    /// control volume (docs/model.md#hoop-term). A radially uniform bed feels nothing.
    #[test]
    fn bed_at_rest_feels_minus_the_pressure_gradient_on_a_stretched_grid() {
        let grid = Grid::stretched(6, 4, 3.0, 6.0, 0.4, 3.0);
        let model =
            Model::new(grid, Physics::for_tests()).with_regularization(Regularization::NONE);
        let g = &model.grid;
        let e = model.physics.restitution;
        for radial in [true, false] {
            let mut y = vec![0.0; g.unknowns()];
            for (j, i) in g.cell_positions() {
                let r = g.r_centre(i);
                y[g.n_index(j, i)] = 0.05 * (1.0 + if radial { 0.3 * r } else { 0.0 });
                y[g.t_index(j, i)] = 1.3;
            }
            let mut dy = vec![0.0; y.len()];
            model.rhs(&y, &mut dy);
            for (j, f) in g.interior_faces(Dir::R) {
                let (a, b) = g.cells_beside(Dir::R, j, f);
                let p = |c: usize| crate::model::closure::pressure(y[c], 1.3, e);
                let n_face = g.interpolate(Dir::R, f, y[a], y[b]);
                let expected = -(p(b) - p(a)) / g.gap(Dir::R, f) / n_face;
                let got = dy[g.u_r_face_index(j, f)];
                assert!(
                    (got - expected).abs() <= 1e-12 * (1.0 + expected.abs()),
                    "face ({j}, {f}): {got} against {expected}"
                );
                if !radial {
                    assert!(got.abs() < 1e-12, "uniform bed, face ({j}, {f}): {got}");
                }
            }
        }
    }

    /// A Garzo-Dufty bed of restitution `e` on 4 x 6 cells of R = 3, L = 6, holding a mean
    /// density of 0.05, that of the probe state.
    fn garzo_dufty_model(e: f64) -> Model {
        let physics = Physics {
            closure: crate::model::closure::Closure::GarzoDufty,
            restitution: e,
            particles: 0.05 * std::f64::consts::PI * 9.0 * 6.0,
            ..Physics::for_tests()
        };
        Model::new(Grid::new(4, 6, 3.0, 6.0), physics)
    }

    /// The vertical conduction's limit (docs/model.md#vertical-conduction) scales only the
    /// heat flux through horizontal faces: the radial fluxes and the base's input are the
    /// unlimited model's bit for bit, and each interior vertical face carries
    /// -mean(kappa f)(T_up - T_down) / gap, f = 1 / (1 + lambda / L_z) in each cell at its
    /// inertial density (Jenkins; for Garzo-Dufty the mu_e flux is scaled too, so the
    /// vertical fluxes differ and the radial ones do not).
    #[test]
    fn vertical_conduction_limit_scales_only_the_vertical_flux() {
        use crate::model::closure::rarefaction_factor;
        let lz = 3.0;
        for plain in [model(), garzo_dufty_model(0.8)] {
            let limited = Model::new(
                plain.grid.clone(),
                Physics {
                    vertical_conduction_limit: Some(lz),
                    ..plain.physics.clone()
                },
            );
            let g = &plain.grid;
            let reg = plain.regularization;
            let y = probe_state(&plain);
            let fl = plain.fields(&y);
            let tr = plain.transport(&fl);
            let carried: Vec<f64> = fl.n.iter().map(|&n| reg.carried_density(n)).collect();
            let a = plain.heat_fluxes(g, &fl, &tr, &carried);
            let b = limited.heat_fluxes(g, &fl, &tr, &carried);
            assert_eq!(a.r, b.r, "radial fluxes");
            for i in 0..g.nr {
                let base = g.face(Dir::Z, 0, i);
                assert_eq!(a.z[base], b.z[base], "base input of column {i}");
            }
            let factor = |c: usize| rarefaction_factor(reg.inertial_density(fl.n[c]), lz);
            let mut faces = 0;
            for (j, i) in g.interior_faces(Dir::Z) {
                let (lo, up) = g.cells_beside(Dir::Z, j, i);
                let k = Dir::Z.along(j, i);
                let f = g.face(Dir::Z, j, i);
                assert!(factor(lo) < 0.95 && factor(up) < 0.95);
                if plain.physics.closure.has_density_gradient_flux() {
                    assert!(
                        (b.z[f] - a.z[f]).abs() > 1e-3 * a.z[f].abs(),
                        "face ({j}, {i})"
                    );
                } else {
                    let kappa = g.interpolate(
                        Dir::Z,
                        k,
                        tr[lo].kappa * factor(lo),
                        tr[up].kappa * factor(up),
                    );
                    let want = -kappa * (fl.t[up] - fl.t[lo]) / g.gap(Dir::Z, k);
                    assert!(
                        (b.z[f] - want).abs() <= 1e-13 * want.abs().max(1e-300),
                        "face ({j}, {i}): {} against {want}",
                        b.z[f]
                    );
                }
                faces += 1;
            }
            assert_eq!(faces, g.nr * (g.nz - 1));
        }
    }

    /// The density-gradient heat flux (n mu_e) grad ln n of Garzo-Dufty crosses a face in
    /// full between two cells that hold particles, and not into a cell the bed has emptied,
    /// where n mu_e would stay finite and ln n is the floor's: there only conduction is
    /// left (to the occupancy of the empty cell, 1e-6), where the unweighted flux would
    /// outweigh it.
    #[test]
    fn density_gradient_heat_flux_does_not_enter_an_emptied_cell() {
        let model = garzo_dufty_model(0.8);
        let g = &model.grid;
        let reg = model.regularization;
        let mut y = probe_state(&model);
        // rows 3 and up emptied to the integrator's error either side of zero: the bed's
        // surface between rows 2 and 3
        for (j, i) in g.cell_positions() {
            if j >= 3 {
                y[g.n_index(j, i)] = if (i + j) % 2 == 0 { 1e-14 } else { -1e-14 };
            }
        }
        let fl = model.fields(&y);
        let tr = model.transport(&fl);
        let carried: Vec<f64> = fl.n.iter().map(|&n| reg.carried_density(n)).collect();
        let heat = model.heat_fluxes(g, &fl, &tr, &carried);
        let (mut full, mut surface) = (0, 0);
        for (j, i) in g.interior_faces(Dir::Z) {
            let (a, b) = g.cells_beside(Dir::Z, j, i);
            let k = Dir::Z.along(j, i);
            let gap = g.gap(Dir::Z, k);
            let kappa = g.interpolate(Dir::Z, k, tr[a].kappa, tr[b].kappa);
            let conduction = -kappa * (fl.t[b] - fl.t[a]) / gap;
            let nu = g.harmonic(Dir::Z, k, tr[a].mu_e * fl.n[a], tr[b].mu_e * fl.n[b]);
            let density_part = -nu * (carried[b].ln() - carried[a].ln()) / gap;
            let got = heat.z[g.face(Dir::Z, j, i)];
            if j < 3 {
                full += 1;
                let expected = conduction + density_part;
                assert!(
                    (got - expected).abs() <= 1e-9 * density_part.abs(),
                    "face ({j}, {i}) in the bed: {got} against {expected}"
                );
            } else if j == 3 {
                surface += 1;
                assert!(
                    density_part.abs() > conduction.abs(),
                    "face ({j}, {i}): the unweighted flux {density_part} would dominate {conduction}"
                );
                assert!(
                    (got - conduction).abs() <= 1e-5 * density_part.abs(),
                    "face ({j}, {i}) at the surface: {got} against conduction {conduction}"
                );
            }
        }
        assert!(
            full > 0 && surface == g.nr,
            "{full} faces in the bed, {surface} at the surface"
        );
    }

    /// The density-gradient heat flux at the surface of a dense layer, from a cold dense
    /// cell into a hot dilute one, draws heat out of the cold cell; it must vanish with
    /// that cell's n mu_e (~ T^(3/2)), or it drains the cell below T = 0 (the random
    /// suite's dense, lossy Garzo-Dufty beds did, with the face taking the arithmetic
    /// mean, which the hot side's n mu_e keeps finite). The face's n mu_e is at most twice
    /// the smaller cell's, and the flux falls as T^(3/2) of the cold cell.
    #[test]
    fn density_gradient_heat_flux_vanishes_with_the_cold_side() {
        let model = garzo_dufty_model(0.75);
        let g = &model.grid;
        let reg = model.regularization;
        // the face between rows 2 (dense, cold) and 3 (dilute, hot) above axis column 1
        let (below, above) = ((2, 1), (3, 1));
        let face = g.face(Dir::Z, 3, 1);
        let density_part = |t_cold: f64| {
            let mut y = probe_state(&model);
            y[g.n_index(below.0, below.1)] = 0.4 * 6.0 / std::f64::consts::PI;
            y[g.t_index(below.0, below.1)] = t_cold;
            y[g.n_index(above.0, above.1)] = 1e-3 * 6.0 / std::f64::consts::PI;
            y[g.t_index(above.0, above.1)] = 5.0;
            let fl = model.fields(&y);
            let tr = model.transport(&fl);
            let carried: Vec<f64> = fl.n.iter().map(|&n| reg.carried_density(n)).collect();
            let heat = model.heat_fluxes(g, &fl, &tr, &carried);
            let (a, b) = (g.cell(below.0, below.1), g.cell(above.0, above.1));
            let gap = g.gap(Dir::Z, 3);
            let kappa = g.interpolate(Dir::Z, 3, tr[a].kappa, tr[b].kappa);
            let conduction = -kappa * (fl.t[b] - fl.t[a]) / gap;
            let (nu_a, nu_b) = (tr[a].mu_e * fl.n[a], tr[b].mu_e * fl.n[b]);
            let log_drop = (carried[b].ln() - carried[a].ln()).abs() / gap;
            (heat.z[face] - conduction, nu_a.min(nu_b) * log_drop)
        };
        let (warm, warm_bound) = density_part(0.1);
        assert!(
            warm > 0.0,
            "the flux runs up, out of the dense cell: {warm}"
        );
        assert!(
            warm <= 2.0 * warm_bound * (1.0 + 1e-12),
            "the flux {warm} exceeds twice the cold cell's {warm_bound}"
        );
        let (cold, cold_bound) = density_part(1e-3);
        assert!(
            cold <= 2.0 * cold_bound * (1.0 + 1e-12),
            "{cold} against {cold_bound}"
        );
        // T^(3/2) of the cold cell: 1e-3 of the flux for a hundredth of its temperature
        let ratio = cold / warm;
        assert!(
            (ratio / 1e-3 - 1.0).abs() < 0.1,
            "the flux fell by {ratio:.3e} for a hundredth of T"
        );
    }

    /// Model::new regularizes at the bed's mean density, so what tests build is what runs.
    #[test]
    fn new_models_are_regularized_at_the_mean_density() {
        let m = model();
        let mean = m.physics.particles / (std::f64::consts::PI * 9.0 * 6.0);
        assert_eq!(m.regularization, Regularization::for_mean_density(mean));
        assert!(m.regularization.inertia > 0.0);
    }
}
