//! Order of accuracy of the whole discretization by the method of manufactured solutions.
//!
//! Smooth fields n, T, u_r, u_z (non-zero velocities) that satisfy the boundary conditions
//! built into the discretization (impenetrable, free-slip walls; symmetry at the axis) are
//! made a steady solution of the continuous equations (docs/model.md#balances, in the
//! per-unit-mass form of docs/model.md#discrete-balances) by a forcing: minus the continuous right-hand side at the exact fields,
//! plus boundary heat fluxes that make up the difference between the exact fields' normal
//! heat flux and the model's base, sidewall and (adiabatic) top conditions. The continuous
//! operator is evaluated here independently of the discrete code: the exact fields are
//! analytic functions of (r, z), and every derivative (of the fields, of the transport
//! coefficients through the crate's closures, of the stresses and heat fluxes as composite
//! functions) is exact to round-off through nested forward-mode dual numbers.
//!
//! Each run starts from the exact fields at the unknowns and integrates to steady state;
//! the steady state's L2 error against the exact fields must fall at second order on three
//! grids for every field and both closures. The model is the one a run builds, with the
//! near-vacuum regularization at the manufactured density's mean (docs/model.md#near-vacuum);
//! the manufactured density stays far above its density scales, so the continuous operator
//! (which divides by n itself) is the regularized one to (eps / n)^2 ~ 1e-11.

use std::f64::consts::PI;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};
use std::sync::Arc;
use std::time::Instant;
use vibrobed::discretization::balances::{Forcing, Model};
use vibrobed::discretization::grid::{Dir, Field, Grid};
use vibrobed::model::Regularization;
use vibrobed::model::boundary::{base_flux_in, wall_flux_in};
use vibrobed::model::closure::{Closure, Transport};
use vibrobed::model::{Losses, Physics, WallContact};
use vibrobed::scalar::Real;
use vibrobed::solver::march::{Finish, Settings, Silent, integrate};
use vibrobed::solver::schedule::SnapshotSchedule;

// ---------------------------------------------------------------------------------------
// Nested forward-mode dual numbers: D<f64> carries one derivative, D<D<f64>> two.
// ---------------------------------------------------------------------------------------

/// What the manufactured fields need beyond [`Real`]: the trigonometric functions.
trait Num: Real {
    fn sin(self) -> Self;
    fn cos(self) -> Self;
}

impl Num for f64 {
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
}

/// `v + d epsilon` over any [`Num`], so that duals nest.
#[derive(Clone, Copy, Debug)]
struct D<T> {
    v: T,
    d: T,
}

impl<T: Num> D<T> {
    /// The independent variable x (derivative 1).
    fn var(x: T) -> Self {
        D {
            v: x,
            d: T::cst(1.0),
        }
    }
    /// A quantity independent of the variable.
    fn fixed(x: T) -> Self {
        D { v: x, d: T::zero() }
    }
}

impl<T: Num> Add for D<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        D {
            v: self.v + o.v,
            d: self.d + o.d,
        }
    }
}
impl<T: Num> Sub for D<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        D {
            v: self.v - o.v,
            d: self.d - o.d,
        }
    }
}
impl<T: Num> Mul for D<T> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        D {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
        }
    }
}
impl<T: Num> Div for D<T> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        D {
            v: q,
            d: (self.d - q * o.d) / o.v,
        }
    }
}
impl<T: Num> Neg for D<T> {
    type Output = Self;
    fn neg(self) -> Self {
        D {
            v: -self.v,
            d: -self.d,
        }
    }
}
impl<T: Num> Add<f64> for D<T> {
    type Output = Self;
    fn add(self, o: f64) -> Self {
        D {
            v: self.v + o,
            d: self.d,
        }
    }
}
impl<T: Num> Sub<f64> for D<T> {
    type Output = Self;
    fn sub(self, o: f64) -> Self {
        D {
            v: self.v - o,
            d: self.d,
        }
    }
}
impl<T: Num> Mul<f64> for D<T> {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        D {
            v: self.v * o,
            d: self.d * o,
        }
    }
}
impl<T: Num> Div<f64> for D<T> {
    type Output = Self;
    fn div(self, o: f64) -> Self {
        D {
            v: self.v / o,
            d: self.d / o,
        }
    }
}
impl<T: Num> AddAssign for D<T> {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<T: Num> SubAssign for D<T> {
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<T: Num> Real for D<T> {
    fn cst(v: f64) -> Self {
        D::fixed(T::cst(v))
    }
    fn value(self) -> f64 {
        self.v.value()
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        D {
            v: s,
            d: self.d / (s * 2.0),
        }
    }
    fn ln(self) -> Self {
        D {
            v: self.v.ln(),
            d: self.d / self.v,
        }
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        D {
            v: e,
            d: self.d * e,
        }
    }
    fn powi(self, k: i32) -> Self {
        let p = self.v.powi(k - 1);
        D {
            v: p * self.v,
            d: self.d * p * k as f64,
        }
    }
}

impl<T: Num> Num for D<T> {
    fn sin(self) -> Self {
        D {
            v: self.v.sin(),
            d: self.d * self.v.cos(),
        }
    }
    fn cos(self) -> Self {
        D {
            v: self.v.cos(),
            d: -(self.d * self.v.sin()),
        }
    }
}

/// Value and (d/dr, d/dz) of a scalar field at (r, z).
fn grad<S: Num>(f: fn(D<S>, D<S>) -> D<S>, r: S, z: S) -> (S, S, S) {
    let a = f(D::var(r), D::fixed(z));
    let b = f(D::fixed(r), D::var(z));
    (a.v, a.d, b.d)
}

// ---------------------------------------------------------------------------------------
// The manufactured fields on 0 <= r <= R, 0 <= z <= L.
// ---------------------------------------------------------------------------------------

const RADIUS: f64 = 4.0;
const HEIGHT: f64 = 6.0;
/// Amplitudes of the radial and axial velocities.
const U: f64 = 0.25;
const W: f64 = 0.3;

fn cos_r<S: Num>(r: S, k: f64) -> S {
    (r * (k * PI / RADIUS)).cos()
}
fn sin_r<S: Num>(r: S, k: f64) -> S {
    (r * (k * PI / RADIUS)).sin()
}
fn cos_z<S: Num>(z: S, k: f64) -> S {
    (z * (k * PI / HEIGHT)).cos()
}
fn sin_z<S: Num>(z: S, k: f64) -> S {
    (z * (k * PI / HEIGHT)).sin()
}

/// n in [0.06, 0.34]: even in r with zero slope at the axis; not separable.
fn density<S: Num>(r: S, z: S) -> S {
    let q = (r / RADIUS).powi(2);
    cos_r(r, 1.0) * 0.04 + cos_z(z, 1.0) * 0.1 + q * sin_z(z, 1.0) * 0.03 + 0.2
}

/// The volume mean of [`density`] over the cylinder (midpoint rule, r-weighted, on a grid
/// much finer than any test grid): 0.2 - 0.16 / pi^2 + 0.03 / pi = 0.1933 analytically.
fn mean_density() -> f64 {
    let (nr, nz) = (400, 400);
    let (dr, dz) = (RADIUS / nr as f64, HEIGHT / nz as f64);
    let (mut s, mut v) = (0.0, 0.0);
    for j in 0..nz {
        for i in 0..nr {
            let (r, z) = ((i as f64 + 0.5) * dr, (j as f64 + 0.5) * dz);
            s += r * density(r, z);
            v += r;
        }
    }
    s / v
}

/// The model a run builds for this bed (`vibrobed::run::model_of`): the near-vacuum
/// regularization scaled by the mean density, here the manufactured field's. Its inertia
/// floor (1e-6 of the mean, 1.9e-7) is 3e5 times below the least density (0.06), so the
/// regularized discrete operator approximates the continuous one (1/n) to (eps/n)^2 ~ 1e-11,
/// far below the discretization errors measured (1e-4 and more); a density field reaching
/// down toward eps would measure the regularization, not the order.
fn regularized(grid: Grid, physics: Physics) -> Model {
    let mean = mean_density();
    Model::new(grid, physics).with_regularization(Regularization::for_mean_density(mean))
}

/// T in [0.98, 2.6]: even in r with zero slope at the axis; non-zero normal slope at the
/// sidewall, the base and the top, so that the conduction flux crosses every boundary.
fn temperature<S: Num>(r: S, z: S) -> S {
    let q = (r / RADIUS).powi(2);
    cos_r(r, 1.0) * 0.3 + cos_z(z, 1.0) * 0.5 + q * (cos_z(z, 2.0) * 0.1 + 0.25)
        - z * (0.3 / HEIGHT)
        + 1.8
}

/// u_r: odd in r, zero at r = 0 and R, d u_r / dz = 0 at z = 0 and L.
fn radial_velocity<S: Num>(r: S, z: S) -> S {
    sin_r(r, 1.0) * (cos_z(z, 1.0) + cos_z(z, 2.0) * 0.4) * U
}

/// u_z: even in r, d u_z / dr = 0 at r = 0 and R, zero at z = 0 and L.
fn axial_velocity<S: Num>(r: S, z: S) -> S {
    (cos_r(r, 1.0) + cos_r(r, 2.0) * 0.3) * (sin_z(z, 1.0) + sin_z(z, 2.0) * 0.2) * W
}

/// Fields and their first derivatives at one point, with the closure there.
struct Local<S> {
    n: S,
    u: S,
    w: S,
    n_r: S,
    n_z: S,
    t_r: S,
    t_z: S,
    u_r: S,
    u_z: S,
    w_r: S,
    w_z: S,
    tr: Transport<S>,
    tr_z: Transport<S>,
}

#[derive(Clone, Debug)]
struct Exact {
    physics: Physics,
}

impl Exact {
    fn local<S: Num>(&self, r: S, z: S) -> Local<S> {
        let (n, n_r, n_z) = grad(density, r, z);
        let (t, t_r, t_z) = grad(temperature, r, z);
        let (u, u_r, u_z) = grad(radial_velocity, r, z);
        let (w, w_r, w_z) = grad(axial_velocity, r, z);
        let p = &self.physics;
        // the model's transport: the closure, with the viscosities limited by the mean
        // free path when the physics asks for it (docs/model.md#rarefied-viscosity), at n
        // itself (the model takes it at the inertial density, the same to (eps / n)^2)
        // (and Jenkins' cooling times (1 + e) / 2 with exact losses)
        let tr = p
            .closure_transport(n, t)
            .with_mean_free_path_limit(n, p.mean_free_path_limit);
        // the vertical heat flux's coefficients, limited when the physics asks for it
        // (docs/model.md#vertical-conduction)
        let tr_z = match p.vertical_conduction_limit {
            Some(l) => tr.with_conduction_limit(n, l),
            None => tr,
        };
        Local {
            n,
            u,
            w,
            n_r,
            n_z,
            t_r,
            t_z,
            u_r,
            u_z,
            w_r,
            w_z,
            tr,
            tr_z,
        }
    }

    /// sigma_rr, sigma_tt, sigma_zz, sigma_rz at (r, z).
    fn stress<S: Num>(&self, r: S, z: S) -> [S; 4] {
        let l = self.local(r, z);
        let div = l.u_r + l.u / r + l.w_z;
        let iso = -l.tr.pressure + (l.tr.lambda - l.tr.mu * (2.0 / 3.0)) * div;
        let two_mu = l.tr.mu * 2.0;
        [
            iso + two_mu * l.u_r,
            iso + two_mu * (l.u / r),
            iso + two_mu * l.w_z,
            l.tr.mu * (l.u_z + l.w_r),
        ]
    }

    /// Heat flux J = -kappa grad T - mu_e grad n at (r, z), its vertical component with the
    /// vertical conduction's coefficients.
    fn heat_flux<S: Num>(&self, r: S, z: S) -> [S; 2] {
        let l = self.local(r, z);
        [
            -(l.tr.kappa * l.t_r + l.tr.mu_e * l.n_r),
            -(l.tr_z.kappa * l.t_z + l.tr_z.mu_e * l.n_z),
        ]
    }

    /// The continuous right-hand sides of dn/dt, dT/dt, du_r/dt, du_z/dt at (r, z).
    fn rhs(&self, r: f64, z: f64) -> [f64; 4] {
        let l = self.local(r, z);
        // stresses and heat flux with their r- and z-derivatives (as composite functions)
        let s_r = self.stress(D::var(r), D::fixed(z));
        let s_z = self.stress(D::fixed(r), D::var(z));
        let j_r = self.heat_flux(D::var(r), D::fixed(z));
        let j_z = self.heat_flux(D::fixed(r), D::var(z));
        let [rr, tt, _, rz] = s_r.map(|s| s.v);
        let [d_rr_dr, _, _, d_rz_dr] = s_r.map(|s| s.d);
        let [_, _, d_zz_dz, d_rz_dz] = s_z.map(|s| s.d);

        // continuity: -(1/r) d(r n u_r)/dr - d(n u_z)/dz
        let dn = -(l.n * l.u / r + l.n_r * l.u + l.n * l.u_r + l.n_z * l.w + l.n * l.w_z);
        // radial momentum per unit mass: (1/r) d(r s_rr)/dr - s_tt/r + d s_rz/dz
        let force_r = (rr - tt) / r + d_rr_dr + d_rz_dz;
        let du = force_r / l.n - (l.u * l.u_r + l.w * l.u_z);
        // axial momentum: (1/r) d(r s_rz)/dr + d s_zz/dz - n
        let force_z = rz / r + d_rz_dr + d_zz_dz;
        let dw = force_z / l.n - 1.0 - (l.u * l.w_r + l.w * l.w_z);
        // energy per particle
        let div = l.u_r + l.u / r + l.w_z;
        let (e_rr, e_tt, e_zz, e_rz) = (l.u_r, l.u / r, l.w_z, (l.u_z + l.w_r) * 0.5);
        let e_e = e_rr * e_rr + e_tt * e_tt + e_zz * e_zz + 2.0 * e_rz * e_rz;
        let work = -l.tr.pressure * div
            + (l.tr.lambda - 2.0 / 3.0 * l.tr.mu) * div * div
            + 2.0 * l.tr.mu * e_e;
        let cooling = l.tr.gamma + l.tr.gamma_div * div;
        let div_j = j_r[0].v / r + j_r[0].d + j_z[1].d;
        let dt = (-div_j + work - cooling) / (1.5 * l.n) - (l.u * l.t_r + l.w * l.t_z);
        [dn, dt, du, dw]
    }
}

// ---------------------------------------------------------------------------------------
// The forcing, tabulated at the unknowns of one grid.
// ---------------------------------------------------------------------------------------

#[derive(Debug)]
struct Manufactured {
    grid: Grid,
    /// Rate added to each unknown, in the state numbering.
    rates: Vec<f64>,
    /// Heat fluxes added at the base and top (per cell column) and sidewall (per row).
    base: Vec<f64>,
    top: Vec<f64>,
    wall: Vec<f64>,
}

/// Index of the coordinate x among the grid's cell centres or faces `at` (the model asks
/// the forcing at the grid's own coordinates, so x is one of them exactly).
fn index_at(at: &[f64], x: f64) -> usize {
    let k = at.partition_point(|&c| c < x);
    assert!(k < at.len() && at[k] == x, "{x} is no grid coordinate");
    k
}

/// Location (r, z) of unknown k.
fn position(g: &Grid, k: usize) -> (Field, f64, f64) {
    let (field, a, b) = g.locate(k);
    let (r, z) = match field {
        Field::Density | Field::Temperature => (g.r_centre(b), g.z_centre(a)),
        Field::RadialVelocity => (g.r_face(b), g.z_centre(a)),
        Field::AxialVelocity => (g.r_centre(b), g.z_face(a)),
    };
    (field, r, z)
}

/// Value of the exact field at the location of unknown `field`.
fn exact_value(field: Field, r: f64, z: f64) -> f64 {
    match field {
        Field::Density => density(r, z),
        Field::Temperature => temperature(r, z),
        Field::RadialVelocity => radial_velocity(r, z),
        Field::AxialVelocity => axial_velocity(r, z),
    }
}

/// Sample the exact fields at the unknowns.
fn exact_state(g: &Grid) -> Vec<f64> {
    (0..g.unknowns())
        .map(|k| {
            let (field, r, z) = position(g, k);
            exact_value(field, r, z)
        })
        .collect()
}

impl Manufactured {
    fn new(exact: &Exact, grid: &Grid) -> Self {
        let g = grid;
        let p = &exact.physics;
        let mut rates: Vec<f64> = (0..g.unknowns())
            .map(|k| {
                let (field, r, z) = position(g, k);
                let f = exact.rhs(r, z);
                -match field {
                    Field::Density => f[0],
                    Field::Temperature => f[1],
                    Field::RadialVelocity => f[2],
                    Field::AxialVelocity => f[3],
                }
            })
            .collect();
        // solvability: the discrete integral of the mass source must vanish exactly
        let (mut sum, mut volume) = (0.0, 0.0);
        for j in 0..g.nz {
            for i in 0..g.nr {
                sum += rates[g.n_index(j, i)] * g.volume(j, i);
                volume += g.volume(j, i);
            }
        }
        for j in 0..g.nz {
            for i in 0..g.nr {
                rates[g.n_index(j, i)] -= sum / volume;
            }
        }
        // boundary heat fluxes: the exact normal flux minus the model's own formula at the
        // exact boundary values
        let base = (0..g.nr)
            .map(|i| {
                let r = g.r_centre(i);
                let jz = exact.heat_flux(r, 0.0)[1];
                let model = base_flux_in(
                    density(r, 0.0),
                    temperature(r, 0.0),
                    p.vb,
                    p.restitution_base,
                    p.base_flux_factor(),
                    p.wall_contact,
                );
                jz - model
            })
            .collect();
        let top = (0..g.nr)
            .map(|i| -exact.heat_flux(g.r_centre(i), HEIGHT)[1])
            .collect();
        let wall = (0..g.nz)
            .map(|j| {
                let z = g.z_centre(j);
                let jr = exact.heat_flux(RADIUS, z)[0];
                let model = wall_flux_in(
                    density(RADIUS, z),
                    temperature(RADIUS, z),
                    p.restitution_wall,
                    p.wall_flux_factor(),
                    p.wall_contact,
                );
                -jr - model
            })
            .collect();
        Self {
            grid: grid.clone(),
            rates,
            base,
            top,
            wall,
        }
    }
}

impl Forcing for Manufactured {
    fn rate(&self, field: Field, r: f64, z: f64) -> f64 {
        let g = &self.grid;
        let (sr, sz) = (g.spacing(Dir::R), g.spacing(Dir::Z));
        let (a, b) = match field {
            Field::Density | Field::Temperature => {
                (index_at(sz.centres(), z), index_at(sr.centres(), r))
            }
            Field::RadialVelocity => (index_at(sz.centres(), z), index_at(sr.faces(), r)),
            Field::AxialVelocity => (index_at(sz.faces(), z), index_at(sr.centres(), r)),
        };
        self.rates[g.index_of(field, a, b).expect("an unknown")]
    }
    fn base_heat_in(&self, r: f64) -> f64 {
        self.base[index_at(self.grid.spacing(Dir::R).centres(), r)]
    }
    fn top_heat_in(&self, r: f64) -> f64 {
        self.top[index_at(self.grid.spacing(Dir::R).centres(), r)]
    }
    fn wall_heat_in(&self, z: f64) -> f64 {
        self.wall[index_at(self.grid.spacing(Dir::Z).centres(), z)]
    }
}

// ---------------------------------------------------------------------------------------
// The test.
// ---------------------------------------------------------------------------------------

fn physics(closure: Closure) -> Physics {
    limited(closure, None)
}

/// [`physics`] with the rarefied-viscosity limit L = `limit`.
fn limited(closure: Closure, limit: Option<f64>) -> Physics {
    Physics {
        closure,
        restitution: 0.9,
        restitution_base: 0.9,
        restitution_wall: 0.8,
        vb: 1.0,
        flux_factor: 1.0,
        particles: 700.0,
        mean_free_path_limit: limit,
        losses: Losses::NearlyElastic,
        wall_contact: WallContact::Enskog,
        vertical_conduction_limit: None,
    }
}

/// [`limited`] with exact inelastic losses (docs/model.md#exact-losses).
fn exact_losses(closure: Closure, limit: Option<f64>) -> Physics {
    Physics {
        losses: Losses::Exact,
        ..limited(closure, limit)
    }
}

const FIELDS: [Field; 4] = [
    Field::Density,
    Field::Temperature,
    Field::RadialVelocity,
    Field::AxialVelocity,
];
const NAMES: [&str; 4] = ["n", "T", "u_r", "u_z"];

/// Relative volume-weighted L2 errors of the four fields of y against the exact fields:
/// each unknown weighted by its control volume (a cell's, or a face's from centre to
/// centre).
fn errors(g: &Grid, y: &[f64]) -> [f64; 4] {
    let mut err = [0.0; 4];
    let mut norm = [0.0; 4];
    for (k, &v) in y.iter().enumerate() {
        let (field, r, z) = position(g, k);
        let exact = exact_value(field, r, z);
        let slot = FIELDS.iter().position(|&f| f == field).unwrap();
        let (_, a, b) = g.locate(k);
        let volume = match field {
            Field::Density | Field::Temperature => g.volume(a, b),
            Field::RadialVelocity => g.face_volume(Dir::R, a, b),
            Field::AxialVelocity => g.face_volume(Dir::Z, a, b),
        };
        err[slot] += volume * (v - exact).powi(2);
        norm[slot] += volume * exact.powi(2);
    }
    std::array::from_fn(|s| (err[s] / norm[s]).sqrt())
}

/// Steady state of the forced model on an nr x nz grid stretched by `ratios` (r, z; 1, 1
/// uniform): its errors and a line of log.
fn steady_errors(
    physics: &Physics,
    nr: usize,
    nz: usize,
    ratios: (f64, f64),
) -> ([f64; 4], String) {
    let closure = physics.closure;
    let grid = Grid::stretched(nr, nz, RADIUS, HEIGHT, ratios.0, ratios.1);
    let exact = Exact {
        physics: physics.clone(),
    };
    let forcing = Manufactured::new(&exact, &grid);
    let model = regularized(grid.clone(), physics.clone()).with_forcing(Arc::new(forcing));
    let reg = model.regularization;
    assert!(reg.inertia > 0.0 && reg.flux > 0.0 && reg.vacuum > 0.0);
    let y0 = exact_state(&grid);
    let settings = Settings {
        t_end: 1e8,
        steady_tol: 1e-11,
        snapshots: SnapshotSchedule::uniform(1e12),
        rtol: 1e-7,
        max_steps: 100_000,
        // the manufactured sources need not conserve the particle number, which the Newton
        // finish holds fixed: the march alone is what is tested here
        finish: Finish::March,
    };
    let out = integrate(&model, y0, 0.0, &settings, &mut Silent);
    assert!(
        out.converged(),
        "{} {nr}x{nz}: {:?}",
        closure.name(),
        out.failure
    );
    let log = format!(
        "  {nr:>2}x{nz:<2}: {} steps to t = {:.1}, residual {:.1e}, {:.2} s\n",
        out.steps, out.time, out.residual, out.wall_seconds
    );
    (errors(&grid, &out.y), log)
}

fn second_order(physics: Physics) {
    second_order_on(physics, (1.0, 1.0));
}

/// The errors fall at second order on three grids, each twice as fine as the one before,
/// all with the end ratios `ratios` (r, z): a stretched grid's spacing varies smoothly, so
/// refinement keeps the order.
fn second_order_on(physics: Physics, ratios: (f64, f64)) {
    let closure = physics.closure;
    let start = Instant::now();
    let limit = match physics.mean_free_path_limit {
        Some(l) => format!(", viscosities limited at L = {l}"),
        None => String::new(),
    } + &match physics.vertical_conduction_limit {
        Some(l) => format!(", vertical conduction limited at L_z = {l}"),
        None => String::new(),
    } + if physics.wall_contact == WallContact::ContactTheorem {
        ", contact-theorem walls"
    } else {
        ""
    };
    let stretch = if ratios == (1.0, 1.0) {
        String::new()
    } else {
        format!(
            ", grids stretched (r_ratio {}, z_ratio {})",
            ratios.0, ratios.1
        )
    };
    let mut log = format!(
        "manufactured solution, {} closure{limit}{stretch}:\n",
        closure.name()
    );
    let grids = [(8, 12), (16, 24), (32, 48)];
    let mut errs = Vec::new();
    for &(nr, nz) in &grids {
        let (e, line) = steady_errors(&physics, nr, nz, ratios);
        errs.push(e);
        log += &line;
    }
    log += &format!(
        "  grid    {:>10} {:>10} {:>10} {:>10}\n",
        NAMES[0], NAMES[1], NAMES[2], NAMES[3]
    );
    let mut orders = Vec::new();
    for (k, (&(nr, nz), e)) in grids.iter().zip(&errs).enumerate() {
        let line: Vec<String> = e.iter().map(|v| format!("{v:10.3e}")).collect();
        log += &format!("  {nr:>2}x{nz:<2}   {}\n", line.join(" "));
        if k > 0 {
            let o: [f64; 4] = std::array::from_fn(|s| (errs[k - 1][s] / e[s]).log2());
            let line: Vec<String> = o.iter().map(|v| format!("{v:10.2}")).collect();
            log += &format!("  order   {}\n", line.join(" "));
            orders.push(o);
        }
    }
    log += &format!("  {:.1} s", start.elapsed().as_secs_f64());
    eprintln!("{log}");
    for (k, o) in orders.iter().enumerate() {
        for s in 0..4 {
            assert!(
                o[s] >= 1.8,
                "{}: order of {} between {:?} and {:?} is {:.2}",
                closure.name(),
                NAMES[s],
                grids[k],
                grids[k + 1],
                o[s]
            );
        }
    }
}

/// The manufactured fields satisfy the boundary conditions the discretization builds in,
/// and the nested duals agree with central differences.
#[test]
fn manufactured_fields_satisfy_the_boundary_conditions() {
    let exact = Exact {
        physics: physics(Closure::GarzoDufty),
    };
    let tiny = 1e-14;
    for k in 0..=20 {
        let r = RADIUS * k as f64 / 20.0;
        let z = HEIGHT * k as f64 / 20.0;
        // impenetrable walls
        assert!(radial_velocity(RADIUS, z).abs() < tiny);
        assert!(radial_velocity(0.0, z).abs() < tiny);
        assert!(axial_velocity(r, 0.0).abs() < tiny);
        assert!(axial_velocity(r, HEIGHT).abs() < tiny);
        // free slip: s_rz = 0 at base, top and sidewall
        for (rr, zz) in [(r, 0.0), (r, HEIGHT), (RADIUS, z)] {
            let l = exact.local(rr, zz);
            assert!((l.u_z + l.w_r).abs() < tiny, "shear at ({rr}, {zz})");
        }
        // axis: n, T, u_z even with zero slope, u_r odd (u_r(0) = 0 above)
        let l = exact.local(0.0, z);
        assert!(l.n_r.abs() < tiny && l.t_r.abs() < tiny && l.w_r.abs() < tiny);
        let h = 0.37;
        for f in [density, temperature, axial_velocity] {
            assert!((f(h, z) - f(-h, z)).abs() < tiny);
        }
        assert!((radial_velocity(h, z) + radial_velocity(-h, z)).abs() < tiny);
        // ranges
        for zz in [0.0, z, HEIGHT] {
            for rr in [0.0, r, RADIUS] {
                let (n, t) = (density(rr, zz), temperature(rr, zz));
                assert!((0.05..=0.4).contains(&n) && (0.9..=3.0).contains(&t));
            }
        }
    }
    // the mean density the regularization is scaled by, against its closed form
    let mean = 0.2 - 0.16 / (PI * PI) + 0.03 / PI;
    assert!(
        (mean_density() / mean - 1.0).abs() < 1e-5,
        "{}",
        mean_density()
    );
    // second derivatives through nested duals against central differences of first ones
    let (r, z) = (1.3, 2.1);
    let sr = exact.stress(D::var(r), D::fixed(z));
    let h = 1e-5;
    let (a, b) = (exact.stress(r + h, z), exact.stress(r - h, z));
    for s in 0..4 {
        let fd = (a[s] - b[s]) / (2.0 * h);
        assert!((sr[s].d - fd).abs() < 1e-7 * (1.0 + fd.abs()), "{s}: {fd}");
    }
}

#[test]
fn manufactured_solution_jenkins_second_order() {
    second_order(physics(Closure::Jenkins));
}

#[test]
fn manufactured_solution_garzo_dufty_second_order() {
    second_order(physics(Closure::GarzoDufty));
}

/// The rarefied-viscosity limit (docs/model.md#rarefied-viscosity) at L = 1: over the
/// manufactured densities (0.06 to 0.34, mean free paths 3.3 to 0.4) the factor runs from
/// 0.23 to 0.71, so the limited mu and lambda and their gradients are far from the
/// closure's; the exact forcing is built with the same limited coefficients.
#[test]
fn manufactured_solution_jenkins_rarefied_second_order() {
    let (lo, hi) = (0.06, 0.34);
    let f = |n: f64| vibrobed::model::closure::rarefaction_factor(n, 1.0);
    assert!(f(lo) < 0.25 && f(hi) > 0.7, "{} {}", f(lo), f(hi));
    second_order(limited(Closure::Jenkins, Some(1.0)));
}

/// Exact inelastic losses with the rarefied limit, the combination a case may ask for: the
/// base flux, the sidewall loss and Jenkins' cooling times (1 + e) / 2 (0.95, 0.9 and 0.95
/// here), in the forcing as in the model.
#[test]
fn manufactured_solution_exact_losses_second_order() {
    let p = exact_losses(Closure::Jenkins, Some(1.0));
    assert!((p.wall_flux_factor() - 0.9).abs() < 1e-15 && p.jenkins_cooling_factor() < 0.96);
    second_order(p);
    second_order(exact_losses(Closure::GarzoDufty, None));
}

/// Every correction at once, as the rarefied cases ask for them: the viscosities limited at
/// L = 1, exact losses, the contact theorem's density in the base flux and the sidewall
/// loss, and the vertical heat flux limited at L_z = 2, whose factor runs from 0.37 to
/// 0.83 over the manufactured densities while the radial flux keeps the closure's
/// coefficients; for Garzo-Dufty the limit takes mu_e's flux with kappa's.
#[test]
fn manufactured_solution_all_corrections_second_order() {
    let f = |n: f64| vibrobed::model::closure::rarefaction_factor(n, 2.0);
    assert!(f(0.06) < 0.4 && f(0.34) > 0.8, "{} {}", f(0.06), f(0.34));
    let contact = WallContact::ContactTheorem.density(0.3) / WallContact::Enskog.density(0.3);
    assert!(contact > 1.1, "{contact}");
    for closure in [Closure::Jenkins, Closure::GarzoDufty] {
        second_order(Physics {
            wall_contact: WallContact::ContactTheorem,
            vertical_conduction_limit: Some(2.0),
            ..exact_losses(closure, Some(1.0))
        });
    }
}

/// The same on grids refined toward the base (the top row 4 times the bottom row) and
/// toward the sidewall (the wall column half the axis column), as a stretched case's
/// grids are; Jenkins and Garzo-Dufty.
#[test]
fn manufactured_solution_stretched_grid_second_order() {
    second_order_on(physics(Closure::Jenkins), (0.5, 4.0));
    second_order_on(physics(Closure::GarzoDufty), (0.5, 4.0));
}
