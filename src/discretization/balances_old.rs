#![allow(dead_code)]
//! The semi-discrete balances (2.3)-(2.5) on the staggered grid: dy/dt = f(y).
//!
//! Finite volumes in the axisymmetric r-z plane. Mass is advanced in conservative form
//! (fluxes n u through faces), so the particle number is conserved to round-off. Momentum
//! and energy are advanced per unit mass / per particle (the conservative forms minus u or
//! 3T/2 times the continuity equation): the same steady states, with u and T as unknowns.
//!
//! Location conventions: `n`, `t`, `stress_rr`... live at cell centres `[j * nr + i]`;
//! `u_r_faces[j * (nr + 1) + f]` on radial faces including the boundary faces (zero);
//! `u_z_faces[g * nr + i]` on axial faces including the base and the top (zero);
//! corner quantities `[g * (nr + 1) + f]`.

use crate::discretization::grid::{Field, Grid};
use crate::discretization::scalar::Real;
use crate::model::Physics;
use crate::model::boundary::{base_flux_in, extrapolate_to_face, wall_flux_in};
use crate::model::closure::Transport;
use std::sync::Arc;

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
    /// Density scale eps of the vacuum regularization (0: none); see [`Model::effective_density`].
    pub vacuum_density: f64,
    /// Density floor of the per-particle equations (0: none); see [`Model::inertial_density`].
    pub inertia_floor: f64,
    /// Density scale of the smooth positive part of the cell densities that the mass fluxes
    /// carry (0: none): an integration error that takes a nearly empty cell a little below
    /// zero cannot make it a source, or be amplified by the donor cap (which assumes
    /// positive cells), and the flux out of an empty cell vanishes with it. Where n >> this
    /// scale (1e-12 of the mean density) the positive part is n to relative order
    /// (scale / n)^2. The fluxes stay face fluxes, so N is conserved exactly.
    pub flux_floor: f64,
}

/// (n + sqrt(n^2 + 4 eps^2)) / 2: n where n >> eps, eps where |n| << eps, and ~eps^2 / |n|
/// where n << -eps; n itself when eps = 0.
#[inline]
fn smooth_floor<S: Real>(n: S, eps: f64) -> S {
    if eps > 0.0 {
        (n + (n * n + 4.0 * eps * eps).sqrt()) * 0.5
    } else {
        n
    }
}

#[inline]
fn mean<S: Real>(a: S, b: S) -> S {
    (a + b) * 0.5
}

/// The arithmetic mean `m` of two positive cell values, capped smoothly at twice the cell
/// value `d`: `m` itself where m <= d, else d (1 + x / sqrt(1 + x^2)) with x = m / d - 1,
/// which is the mean to O(x^3), joins it smoothly (C2) at x = 0 and stays below 2 d.
#[inline]
fn capped_mean<S: Real>(m: S, d: S) -> S {
    if m.value() <= d.value() {
        m
    } else {
        let x = m / d - 1.0;
        d * (x / (x * x + 1.0).sqrt() + 1.0)
    }
}

/// Face value of a positive cell field carried by a normal velocity `u` from the cell
/// `lower` (smaller index) toward `upper` when u > 0: the arithmetic mean, capped smoothly
/// at twice the donor cell (the one the flow leaves), see [`capped_mean`]. Where neighbours
/// are close this is the (second-order) mean; at a free surface or in the dilute top the
/// outflow of a nearly empty cell vanishes with it, so no cell is emptied below zero, while
/// inflow into it is not held back.
///
/// The cap used to be min(mean, 2 donor): its kink, where neighbouring cells differ by a
/// factor 3, sits inside the bed wherever the density scale height is about one cell
/// (dz = 1.25 and T ~ 1: weak drives, strong dissipation), and the BDF's Newton iterations
/// chattered across it (e = 0.7 with eb = 0.91 crawled at steps of a few time units).
#[inline]
fn donor_limited<S: Real>(lower: S, upper: S, u: S) -> S {
    let donor = if u.value() >= 0.0 { lower } else { upper };
    capped_mean(mean(lower, upper), donor)
}

/// Fields unpacked from the state vector, with boundary faces filled in.
pub struct Fields<S> {
    pub n: Vec<S>,
    pub t: Vec<S>,
    pub u_r_faces: Vec<S>,
    pub u_z_faces: Vec<S>,
}

impl Model {
    pub fn new(grid: Grid, physics: Physics) -> Self {
        Self {
            grid,
            physics,
            forcing: None,
            vacuum_density: 0.0,
            inertia_floor: 0.0,
            flux_floor: 0.0,
        }
    }

    /// The same model with the inertia floor and the flux floor (see the fields).
    pub fn with_floors(mut self, inertia: f64, flux: f64) -> Self {
        self.inertia_floor = inertia;
        self.flux_floor = flux;
        self
    }

    /// The same model with the vacuum regularization at density scale `eps`.
    pub fn with_vacuum_density(mut self, eps: f64) -> Self {
        self.vacuum_density = eps;
        self
    }

    /// The density that the momentum and energy equations (per particle) divide by:
    /// (n + sqrt(n^2 + 4 eps^2)) / 2 with eps the inertia floor, or n without one.
    ///
    /// A cell that holds less than eps (a millionth of the bed's mean density) responds to
    /// forces and heating as if it held eps: its velocity and temperature rates stay
    /// bounded, where with 1/n they grow without bound as the cell empties (and change sign
    /// if the integrator's error takes n below zero), the stiffness that made the near-empty
    /// top of dense beds and weak drives stall the steps. Where n >> eps the accelerations
    /// and heating rates change by the relative amount (eps / n)^2: 1e-10 in Omega* of the
    /// Fig. 9 case. The conservative continuity equation does not see it: N is exact.
    #[inline]
    pub fn inertial_density<S: Real>(&self, n: S) -> S {
        smooth_floor(n, self.inertia_floor)
    }

    /// The density that the steady-state measure (scales and masses), the integrator's
    /// tolerances, the packing check and the output diagnostics use:
    /// n_eff = (n + sqrt(n^2 + 4 eps^2)) / 2, smooth and positive, equal to n to relative
    /// order (eps/n)^2, with eps the vacuum density (a billionth of the mean). The nearly
    /// empty top of a bed holds densities many orders below the mean, where the
    /// integrator's absolute error can take n through zero; the equations themselves use
    /// [`Model::inertial_density`] and the flux floor instead.
    #[inline]
    pub fn effective_density<S: Real>(&self, n: S) -> S {
        if self.vacuum_density > 0.0 {
            let e2 = 4.0 * self.vacuum_density * self.vacuum_density;
            (n + (n * n + e2).sqrt()) * 0.5
        } else {
            n
        }
    }

    /// The same model with manufactured-solution terms.
    pub fn with_forcing(mut self, forcing: Arc<dyn Forcing>) -> Self {
        self.forcing = Some(forcing);
        self
    }

    /// Add the forcing's rates to dy, and return nothing when there is none.
    fn add_forcing<S: Real>(&self, dy: &mut [S]) {
        let Some(forcing) = &self.forcing else { return };
        let g = &self.grid;
        for (k, d) in dy.iter_mut().enumerate() {
            let (field, a, b) = g.locate(k);
            let (r, z) = match field {
                Field::Density | Field::Temperature => (g.r_centre(b), g.z_centre(a)),
                Field::RadialVelocity => (g.r_face(b), g.z_centre(a)),
                Field::AxialVelocity => (g.r_centre(b), g.z_face(a)),
            };
            *d += S::cst(forcing.rate(field, r, z));
        }
    }

    /// Unpack the state; boundary-face velocities are zero, densities are effective ones.
    pub fn fields<S: Real>(&self, y: &[S]) -> Fields<S> {
        let g = &self.grid;
        let (nr, nz, nc) = (g.nr, g.nz, g.cells());
        let mut u_r_faces = vec![S::zero(); nz * (nr + 1)];
        for j in 0..nz {
            for f in 1..nr {
                u_r_faces[j * (nr + 1) + f] = y[g.u_r_face_index(j, f)];
            }
        }
        let mut u_z_faces = vec![S::zero(); (nz + 1) * nr];
        for gz in 1..nz {
            for i in 0..nr {
                u_z_faces[gz * nr + i] = y[g.u_z_face_index(gz, i)];
            }
        }
        Fields {
            n: y[..nc].to_vec(),
            t: y[nc..2 * nc].to_vec(),
            u_r_faces,
            u_z_faces,
        }
    }

    /// Divergence of a face-normal flux field at cell (j, i):
    /// (1/r) d(r F_r)/dr + dF_z/dz in finite-volume form.
    #[inline]
    fn divergence<S: Real>(&self, radial: &[S], axial: &[S], j: usize, i: usize) -> S {
        let g = &self.grid;
        let nr = g.nr;
        let fr = (radial[j * (nr + 1) + i + 1] * g.r_face(i + 1)
            - radial[j * (nr + 1) + i] * g.r_face(i))
            / (g.r_centre(i) * g.dr);
        let fz = (axial[(j + 1) * nr + i] - axial[j * nr + i]) / g.dz;
        fr + fz
    }

    /// Face values of a positive cell field times the normal velocity, on every face (zero
    /// on the boundary faces, where the normal velocity is zero). See [`donor_limited`]:
    /// the arithmetic mean, capped at twice the cell the flow leaves.
    fn advective_fluxes<S: Real>(&self, cell: &[S], fl: &Fields<S>) -> (Vec<S>, Vec<S>) {
        let g = &self.grid;
        let (nr, nz) = (g.nr, g.nz);
        let mut radial = vec![S::zero(); nz * (nr + 1)];
        for j in 0..nz {
            for f in 1..nr {
                let k = j * (nr + 1) + f;
                let u = fl.u_r_faces[k];
                radial[k] = donor_limited(cell[g.cell(j, f - 1)], cell[g.cell(j, f)], u) * u;
            }
        }
        let mut axial = vec![S::zero(); (nz + 1) * nr];
        for gz in 1..nz {
            for i in 0..nr {
                let k = gz * nr + i;
                let u = fl.u_z_faces[k];
                axial[k] = donor_limited(cell[g.cell(gz - 1, i)], cell[g.cell(gz, i)], u) * u;
            }
        }
        (radial, axial)
    }

    /// Closure at every cell.
    pub fn transport<S: Real>(&self, fl: &Fields<S>) -> Vec<Transport<S>> {
        let p = &self.physics;
        fl.n.iter()
            .zip(&fl.t)
            .map(|(&n, &t)| p.closure.transport(n, t, p.restitution))
            .collect()
    }

    /// The right-hand side f(y) of dy/dt = f(y).
    pub fn rhs<S: Real>(&self, y: &[S], dy: &mut [S]) {
        let g = &self.grid;
        let p = &self.physics;
        let (nr, nz, nc) = (g.nr, g.nz, g.cells());
        let (dr, dz) = (g.dr, g.dz);
        let fl = self.fields(y);
        let tr = self.transport(&fl);
        let (ur, uz) = (&fl.u_r_faces, &fl.u_z_faces);
        let ur_at = |j: usize, f: usize| ur[j * (nr + 1) + f];
        let uz_at = |gz: usize, i: usize| uz[gz * nr + i];

        // ---- rates of strain at cell centres ----
        let mut div = vec![S::zero(); nc];
        let mut e_rr = vec![S::zero(); nc];
        let mut e_tt = vec![S::zero(); nc];
        let mut e_zz = vec![S::zero(); nc];
        for j in 0..nz {
            for i in 0..nr {
                let c = g.cell(j, i);
                div[c] = self.divergence(ur, uz, j, i);
                e_rr[c] = (ur_at(j, i + 1) - ur_at(j, i)) / dr;
                e_tt[c] = mean(ur_at(j, i + 1), ur_at(j, i)) / g.r_centre(i);
                e_zz[c] = (uz_at(j + 1, i) - uz_at(j, i)) / dz;
            }
        }
        // ---- shear rate and shear stress at corners; zero on every boundary (free slip,
        //      axis symmetry) ----
        let mut e_rz = vec![S::zero(); (nz + 1) * (nr + 1)];
        let mut s_rz = vec![S::zero(); (nz + 1) * (nr + 1)];
        for gz in 1..nz {
            for f in 1..nr {
                let k = gz * (nr + 1) + f;
                let shear = ((ur_at(gz, f) - ur_at(gz - 1, f)) / dz
                    + (uz_at(gz, f) - uz_at(gz, f - 1)) / dr)
                    * 0.5;
                let mu = (tr[g.cell(gz - 1, f - 1)].mu
                    + tr[g.cell(gz - 1, f)].mu
                    + tr[g.cell(gz, f - 1)].mu
                    + tr[g.cell(gz, f)].mu)
                    * 0.25;
                e_rz[k] = shear;
                s_rz[k] = mu * shear * 2.0;
            }
        }
        // ---- normal stresses at cell centres ----
        let mut s_rr = vec![S::zero(); nc];
        let mut s_tt = vec![S::zero(); nc];
        let mut s_zz = vec![S::zero(); nc];
        for c in 0..nc {
            let iso = -tr[c].pressure + (tr[c].lambda - tr[c].mu * (2.0 / 3.0)) * div[c];
            let two_mu = tr[c].mu * 2.0;
            s_rr[c] = iso + two_mu * e_rr[c];
            s_tt[c] = iso + two_mu * e_tt[c];
            s_zz[c] = iso + two_mu * e_zz[c];
        }

        // ---- continuity (2.3), conservative ----
        // the densities the mass fluxes carry and the boundary fluxes see: their smooth
        // positive part (see `flux_floor`)
        let carried: Vec<S> =
            fl.n.iter()
                .map(|&n| smooth_floor(n, self.flux_floor))
                .collect();
        let (mass_r, mass_z) = self.advective_fluxes(&carried, &fl);
        // the densities the per-particle equations divide by (see `inertial_density`)
        let inertial: Vec<S> = fl.n.iter().map(|&n| self.inertial_density(n)).collect();
        for j in 0..nz {
            for i in 0..nr {
                dy[g.n_index(j, i)] = -self.divergence(&mass_r, &mass_z, j, i);
            }
        }

        // ---- radial momentum (2.4) on interior radial faces ----
        for j in 0..nz {
            for f in 1..nr {
                let (ci, cm) = (g.cell(j, f), g.cell(j, f - 1));
                let rf = g.r_face(f);
                // (1/r) d(r s_rr)/dr - s_tt/r: its pressure part is exactly -dP/dr
                let force = (s_rr[ci] * g.r_centre(f) - s_rr[cm] * g.r_centre(f - 1)) / (rf * dr)
                    - mean(s_tt[ci], s_tt[cm]) / rf
                    + (s_rz[(j + 1) * (nr + 1) + f] - s_rz[j * (nr + 1) + f]) / dz;
                let n_face = mean(inertial[ci], inertial[cm]);
                let u = ur_at(j, f);
                let w =
                    (uz_at(j, f - 1) + uz_at(j, f) + uz_at(j + 1, f - 1) + uz_at(j + 1, f)) * 0.25;
                // free slip at base and top: d u_r / dz = 0 there (mirror ghost)
                let up = if j + 1 < nz { ur_at(j + 1, f) } else { u };
                let down = if j > 0 { ur_at(j - 1, f) } else { u };
                let advection = u * (ur_at(j, f + 1) - ur_at(j, f - 1)) / (dr * 2.0)
                    + w * (up - down) / (dz * 2.0);
                dy[g.u_r_face_index(j, f)] = force / n_face - advection;
            }
        }

        // ---- axial momentum (2.4) on interior axial faces ----
        for gz in 1..nz {
            for i in 0..nr {
                let (cu, cd) = (g.cell(gz, i), g.cell(gz - 1, i));
                let force = (s_rz[gz * (nr + 1) + i + 1] * g.r_face(i + 1)
                    - s_rz[gz * (nr + 1) + i] * g.r_face(i))
                    / (g.r_centre(i) * dr)
                    + (s_zz[cu] - s_zz[cd]) / dz;
                let n_face = mean(inertial[cu], inertial[cd]);
                let w = uz_at(gz, i);
                let u = (ur_at(gz - 1, i) + ur_at(gz - 1, i + 1) + ur_at(gz, i) + ur_at(gz, i + 1))
                    * 0.25;
                // symmetry at the axis and free slip at the wall: d u_z / dr = 0 (mirror)
                let right = if i + 1 < nr { uz_at(gz, i + 1) } else { w };
                let left = if i > 0 { uz_at(gz, i - 1) } else { w };
                let advection = u * (right - left) / (dr * 2.0)
                    + w * (uz_at(gz + 1, i) - uz_at(gz - 1, i)) / (dz * 2.0);
                dy[g.u_z_face_index(gz, i)] = force / n_face - 1.0 - advection;
            }
        }

        // ---- energy (2.5) per particle ----
        // heat flux J = -kappa grad T - mu_e grad n through every face
        let conduct = |a: usize, b: usize, h: f64| -> S {
            let kappa = mean(tr[a].kappa, tr[b].kappa);
            let mu_e = mean(tr[a].mu_e, tr[b].mu_e);
            -(kappa * (fl.t[b] - fl.t[a]) + mu_e * (fl.n[b] - fl.n[a])) / h
        };
        let mut heat_r = vec![S::zero(); nz * (nr + 1)];
        for j in 0..nz {
            for f in 1..nr {
                heat_r[j * (nr + 1) + f] = conduct(g.cell(j, f - 1), g.cell(j, f), dr);
            }
            // sidewall: the loss (2.43) leaves through the outer face
            let (c0, c1) = (g.cell(j, nr - 1), (nr > 1).then(|| g.cell(j, nr - 2)));
            let n_w = extrapolate_to_face(carried[c0], c1.map(|c| carried[c]));
            let t_w = extrapolate_to_face(fl.t[c0], c1.map(|c| fl.t[c]));
            let extra = self
                .forcing
                .as_ref()
                .map_or(0.0, |f| f.wall_heat_in(g.z_centre(j)));
            heat_r[j * (nr + 1) + nr] =
                -wall_flux_in(n_w, t_w, p.restitution_wall, p.flux_factor) - extra;
        }
        let mut heat_z = vec![S::zero(); (nz + 1) * nr];
        for i in 0..nr {
            // base: the energy input (2.40) enters through the bottom face
            let (c0, c1) = (g.cell(0, i), (nz > 1).then(|| g.cell(1, i)));
            let n_b = extrapolate_to_face(carried[c0], c1.map(|c| carried[c]));
            let t_b = extrapolate_to_face(fl.t[c0], c1.map(|c| fl.t[c]));
            let (base_extra, top_extra) = self.forcing.as_ref().map_or((0.0, 0.0), |f| {
                (f.base_heat_in(g.r_centre(i)), f.top_heat_in(g.r_centre(i)))
            });
            heat_z[i] =
                base_flux_in(n_b, t_b, p.vb, p.restitution_base, p.flux_factor) + base_extra;
            // top: adiabatic unless forced (flux into the bed is -J_z there)
            heat_z[nz * nr + i] = S::cst(-top_extra);
            for gz in 1..nz {
                heat_z[gz * nr + i] = conduct(g.cell(gz - 1, i), g.cell(gz, i), dz);
            }
        }
        let (conv_r, conv_z) = self.advective_fluxes(&fl.t, &fl);
        for j in 0..nz {
            for i in 0..nr {
                let c = g.cell(j, i);
                let shear2 = (e_rz[j * (nr + 1) + i].powi(2)
                    + e_rz[j * (nr + 1) + i + 1].powi(2)
                    + e_rz[(j + 1) * (nr + 1) + i].powi(2)
                    + e_rz[(j + 1) * (nr + 1) + i + 1].powi(2))
                    * 0.25;
                let e_e = e_rr[c].powi(2) + e_tt[c].powi(2) + e_zz[c].powi(2) + shear2 * 2.0;
                // sigma:E = -P div u + (lambda - 2 mu / 3)(div u)^2 + 2 mu E:E
                let work = -tr[c].pressure * div[c]
                    + (tr[c].lambda - tr[c].mu * (2.0 / 3.0)) * div[c].powi(2)
                    + tr[c].mu * e_e * 2.0;
                let cooling = tr[c].gamma + tr[c].gamma_div * div[c];
                let heat = -self.divergence(&heat_r, &heat_z, j, i);
                // u . grad T = div(u T) - T div u
                let advection = self.divergence(&conv_r, &conv_z, j, i) - fl.t[c] * div[c];
                dy[g.t_index(j, i)] = (heat + work - cooling) / (inertial[c] * 1.5) - advection;
            }
        }
        self.add_forcing(dy);
    }

    /// Total particle number N = 2 pi sum n r dr dz.
    pub fn particles(&self, y: &[f64]) -> f64 {
        let g = &self.grid;
        let mut s = 0.0;
        for j in 0..g.nz {
            for i in 0..g.nr {
                s += y[g.n_index(j, i)] * g.volume(i);
            }
        }
        s * 2.0 * std::f64::consts::PI
    }

    /// Characteristic size of each unknown for scaling: n, T themselves and sqrt(T) at the
    /// face for velocities.
    pub fn scales(&self, y: &[f64]) -> Vec<f64> {
        let g = &self.grid;
        let nc = g.cells();
        let mut s = vec![0.0; y.len()];
        for c in 0..nc {
            s[c] = self.effective_density(y[c]).abs();
            s[nc + c] = y[nc + c].abs();
        }
        for j in 0..g.nz {
            for f in 1..g.nr {
                let tf = mean(y[g.t_index(j, f - 1)], y[g.t_index(j, f)]);
                s[g.u_r_face_index(j, f)] = tf.abs().sqrt();
            }
        }
        for gz in 1..g.nz {
            for i in 0..g.nr {
                let tf = mean(y[g.t_index(gz - 1, i)], y[g.t_index(gz, i)]);
                s[g.u_z_face_index(gz, i)] = tf.abs().sqrt();
            }
        }
        s
    }

    /// Mass carried by each unknown's control volume (over 2 pi): n V at cells, the face
    /// average of n times the face's control volume for velocities.
    pub fn masses(&self, y: &[f64]) -> Vec<f64> {
        let g = &self.grid;
        let nc = g.cells();
        let mut m = vec![0.0; y.len()];
        for j in 0..g.nz {
            for i in 0..g.nr {
                let c = g.cell(j, i);
                m[c] = self.effective_density(y[c]).abs() * g.volume(i);
                m[nc + c] = m[c];
            }
            for f in 1..g.nr {
                let n = mean(
                    m[g.cell(j, f - 1)] / g.volume(f - 1),
                    m[g.cell(j, f)] / g.volume(f),
                );
                m[g.u_r_face_index(j, f)] = n * g.r_face(f) * g.dr * g.dz;
            }
        }
        for gz in 1..g.nz {
            for i in 0..g.nr {
                let n = mean(m[g.cell(gz - 1, i)], m[g.cell(gz, i)]);
                m[g.u_z_face_index(gz, i)] = n;
            }
        }
        m
    }

    /// The steady-state measure: the mass-weighted root mean square of f_i / scale_i, i.e.
    /// the relative rate of change per unit time sqrt(d/g), averaged over the particles.
    /// Weighting by mass keeps the nearly empty top of the bed, where the rates are fastest
    /// and hydrodynamics least meaningful, from dominating the verdict.
    pub fn scaled_residual(&self, y: &[f64], dy: &[f64]) -> f64 {
        let s = self.scales(y);
        let m = self.masses(y);
        let total: f64 = m.iter().sum();
        let sum: f64 = dy
            .iter()
            .zip(&s)
            .zip(&m)
            .map(|((d, s), m)| m * (d / s).powi(2))
            .sum();
        (sum / total).sqrt()
    }
}
