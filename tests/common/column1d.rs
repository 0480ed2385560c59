//! Independent reference solver for the steady elastic-wall column.
//!
//! With elastic sidewalls (ew = 1) the steady state of the vibrated bed is radially
//! uniform and at rest, so the hydrodynamic equations (2.3)-(2.5) reduce to a 1-D
//! two-point boundary-value problem in the altitude z (dimensionless units of
//! docs/model.md#units: m = d = g = 1, packing fraction eta = pi n / 6):
//!
//! * hydrostatic balance, (2.4) at rest: dP/dz = -n, with P = n T Z(eta) of (2.39);
//! * energy balance, (2.5) at rest: dJ/dz = -gamma;
//! * heat-flux law (2.9): J = -kappa dT/dz - mu_e dn/dz (J > 0 upwards);
//! * vibrating base (2.41): J(0) = F sqrt(2/pi) n g0 [2 Vb^2 s^(1/2) - (1 - eb) s^(3/2)],
//!   s = T + Vb^2, with n, T and g0 the values at z = 0 (the ODE state there, so no
//!   face reconstruction is involved);
//! * adiabatic top: J(L) = 0;
//! * particle number: int_0^L n dz = N / (pi R^2).
//!
//! In the static state sigma:E = 0 and div u = 0, so the first-order Garzo-Dufty cooling
//! term zeta_U (2.35)-(2.38) does not enter and is not implemented here.
//!
//! Method: shooting. The state y = (ln n, ln T, J, M), with M(z) = int_0^z n dz carried
//! as an extra ODE component, is integrated from z = 0 to z = L with the classical
//! fourth-order Runge-Kutta method on a uniform grid (default step 0.01). The two
//! unknowns (ln n(0), ln T(0)) are found by a damped Newton iteration on the two
//! residuals (J(L) / J_scale, ln(M(L) / M_target)), with a finite-difference Jacobian.
//! The log variables keep n and T positive through the dilute top of the bed, where n
//! falls by orders of magnitude. The starting point is an isothermal barometric bed
//! whose temperature balances the base flux against the dilute dissipation.
//!
//! Both closures are transcribed here directly from the formulas of docs/model.md
//! (#jenkins-closure: (2.10)-(2.16); #garzo-dufty-closure: (2.18)-(2.34) in the
//! packing-fraction form of Garzo & Dufty 1999), and
//! this file shares no code with the main crate: it is meant to cross-check it. The
//! derivatives of g0 and of p* = Z that (2.34) and the hydrostatics need are analytic.
//!
//! Accuracy: the step error is fourth order, about 1e-12 relative in eta and T at the
//! default step for the paper's beds (N = 350-1050, Vb = 1.14 and 1.54), and the cubic
//! interpolation of [`ColumnProfile::eta_at`] adds below 1e-10.
//!
//! This file uses nothing beyond `std`.

#![allow(dead_code)]

use std::f64::consts::PI;

/// Which constitutive closure the reference solver uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RefClosure {
    /// Jenkins (1999), (2.10)-(2.16); mu_e = 0.
    Jenkins,
    /// Garzo & Dufty (1999), (2.18)-(2.34).
    GarzoDufty,
}

/// Physical inputs of the column (all dimensionless, docs/model.md#units).
#[derive(Clone, Debug)]
pub struct ColumnParams {
    /// Number of particles N.
    pub particles: f64,
    /// Cell radius R (the column cross-section is pi R^2).
    pub radius: f64,
    /// Cell height L.
    pub height: f64,
    /// Particle-particle restitution coefficient e.
    pub e: f64,
    /// Particle-base restitution coefficient eb.
    pub eb: f64,
    /// Root-mean-square base velocity Vb.
    pub vb: f64,
    /// Constitutive closure.
    pub closure: RefClosure,
    /// Boundary flux factor F of (2.41) (1 = kinetic theory, 2 = literal OCR text).
    pub flux_factor: f64,
}

/// Steady column profile on the solver's uniform grid.
#[derive(Clone, Debug)]
pub struct ColumnProfile {
    /// Altitudes z_k, uniform, from 0 to L.
    pub z: Vec<f64>,
    /// Number density n(z_k).
    pub n: Vec<f64>,
    /// Granular temperature T(z_k).
    pub temperature: Vec<f64>,
    /// Upward energy flux J(z_k).
    pub flux: Vec<f64>,
}

impl ColumnProfile {
    /// Packing fraction eta = pi n / 6 at altitude z (clamped to [0, L]).
    ///
    /// Cubic Lagrange interpolation of ln n on the four nearest grid points.
    pub fn eta_at(&self, z: f64) -> f64 {
        PI / 6.0 * self.n_at(z)
    }

    /// Number density at altitude z (clamped to [0, L]); cubic interpolation of ln n.
    pub fn n_at(&self, z: f64) -> f64 {
        self.interpolate_log(&self.n, z)
    }

    /// Granular temperature at altitude z (clamped to [0, L]); cubic interpolation of ln T.
    pub fn temperature_at(&self, z: f64) -> f64 {
        self.interpolate_log(&self.temperature, z)
    }

    /// Energy flux at altitude z (clamped to [0, L]); cubic interpolation of J.
    pub fn flux_at(&self, z: f64) -> f64 {
        let (idx, w) = self.stencil(z);
        idx.iter()
            .zip(w.iter())
            .map(|(&k, &wk)| wk * self.flux[k])
            .sum()
    }

    /// exp of the cubic interpolant of ln(values) at z. Where a stencil value has
    /// underflowed to 0 (the far dilute top of a very cold bed) the values themselves are
    /// interpolated instead, clamped at 0.
    fn interpolate_log(&self, values: &[f64], z: f64) -> f64 {
        let (idx, w) = self.stencil(z);
        if idx.iter().any(|&k| values[k] <= 0.0) {
            let v: f64 = idx
                .iter()
                .zip(w.iter())
                .map(|(&k, &wk)| wk * values[k])
                .sum();
            return v.max(0.0);
        }
        let log: f64 = idx
            .iter()
            .zip(w.iter())
            .map(|(&k, &wk)| wk * values[k].ln())
            .sum();
        log.exp()
    }

    /// Four grid indices around z and their cubic Lagrange weights.
    fn stencil(&self, z: f64) -> ([usize; 4], [f64; 4]) {
        let m = self.z.len();
        assert!(m >= 4, "profile needs at least four grid points");
        let z = z.clamp(self.z[0], self.z[m - 1]);
        // Interval [z_i, z_{i+1}] containing z.
        let i = match self.z.partition_point(|&zk| zk <= z) {
            0 => 0,
            p => (p - 1).min(m - 2),
        };
        let start = i.saturating_sub(1).min(m - 4);
        let idx = [start, start + 1, start + 2, start + 3];
        let mut w = [1.0; 4];
        for (a, wa) in w.iter_mut().enumerate() {
            for (b, &kb) in idx.iter().enumerate() {
                if a != b {
                    *wa *= (z - self.z[kb]) / (self.z[idx[a]] - self.z[kb]);
                }
            }
        }
        (idx, w)
    }
}

/// Numerical controls of the reference solver.
#[derive(Clone, Debug)]
pub struct SolverOptions {
    /// Largest Runge-Kutta step in z (the grid is uniform, ceil(L / max_step) steps).
    pub max_step: f64,
    /// Newton stops when the residual norm falls below this.
    pub newton_tol: f64,
    /// Newton iteration limit.
    pub max_newton_iterations: usize,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_step: 0.01,
            newton_tol: 1e-13,
            max_newton_iterations: 100,
        }
    }
}

/// Solves the steady column with the default [`SolverOptions`].
pub fn solve_column(p: &ColumnParams) -> Result<ColumnProfile, String> {
    solve_column_with(p, &SolverOptions::default())
}

/// Solves the steady column with explicit numerical controls.
///
/// Newton starts from an isothermal barometric guess. If that fails
/// (dense or strongly driven beds, where the isothermal guess is poor), the solver
/// continues in the particle number: it solves a smaller bed N / 2^k from its own guess
/// and grows N back geometrically, predicting each start by secant extrapolation in ln N.
pub fn solve_column_with(p: &ColumnParams, opts: &SolverOptions) -> Result<ColumnProfile, String> {
    validate(p, opts)?;
    let target = Column::new(p, opts, p.particles);
    let x = match newton(&target, target.initial_guess(), opts) {
        Ok(x) => x,
        Err(direct) => continue_in_particles(p, opts)
            .map_err(|cont| format!("{direct}; continuation in N failed too: {cont}"))?,
    };
    target
        .shoot(x, true)
        .map(|(_, profile)| profile.expect("recorded profile"))
}

/// Continuation in the particle number from a bed small enough to solve directly.
fn continue_in_particles(p: &ColumnParams, opts: &SolverOptions) -> Result<[f64; 2], String> {
    let n_target = p.particles;
    let mut start = None;
    for k in 1..=30 {
        let nk = n_target * 0.5_f64.powi(k);
        let column = Column::new(p, opts, nk);
        if let Ok(x) = newton(&column, column.initial_guess(), opts) {
            start = Some((nk, x));
            break;
        }
    }
    let (mut n_cur, mut x_cur) = start.ok_or("no smaller bed could be solved directly")?;
    let mut previous: Option<(f64, [f64; 2])> = None;
    let mut ratio: f64 = 2.0;
    while n_cur < n_target {
        let n_next = (n_cur * ratio).min(n_target);
        let dlog = (n_next / n_cur).ln();
        let guess = match previous {
            Some((n_prev, x_prev)) => {
                let slope = (n_cur / n_prev).ln();
                [
                    x_cur[0] + (x_cur[0] - x_prev[0]) / slope * dlog,
                    x_cur[1] + (x_cur[1] - x_prev[1]) / slope * dlog,
                ]
            }
            None => [x_cur[0] + dlog, x_cur[1]],
        };
        match newton(&Column::new(p, opts, n_next), guess, opts) {
            Ok(x) => {
                previous = Some((n_cur, x_cur));
                n_cur = n_next;
                x_cur = x;
                ratio = (ratio * ratio).min(2.0);
            }
            Err(err) => {
                ratio = ratio.sqrt();
                if ratio < 1.0 + 1e-6 {
                    return Err(format!("stalled at N = {n_cur}: {err}"));
                }
            }
        }
    }
    Ok(x_cur)
}

/// Damped Newton iteration on the shooting residuals, from x = (ln n(0), ln T(0)).
fn newton(column: &Column, x0: [f64; 2], opts: &SolverOptions) -> Result<[f64; 2], String> {
    let mut x = x0;
    let mut r = column
        .residual(x)
        .map_err(|err| format!("starting point {x:?} failed: {err}"))?;
    for _ in 0..opts.max_newton_iterations {
        if norm(r) < opts.newton_tol {
            return Ok(x);
        }
        let jac = column.jacobian(x, r)?;
        let mut dx = solve2(jac, [-r[0], -r[1]])
            .ok_or_else(|| format!("singular shooting Jacobian at {x:?}"))?;
        // Limit the step to one e-fold in n(0) or T(0).
        let big = dx[0].abs().max(dx[1].abs());
        if big > 1.0 {
            dx = [dx[0] / big, dx[1] / big];
        }
        // Backtracking line search on the residual norm.
        let r_norm = norm(r);
        let mut step = 1.0;
        let mut accepted = None;
        while step > 1e-6 {
            let trial = [x[0] + step * dx[0], x[1] + step * dx[1]];
            match column.residual(trial) {
                Ok(rt) if norm(rt) < (1.0 - 1e-4 * step) * r_norm => {
                    accepted = Some((trial, rt));
                    break;
                }
                _ => step *= 0.5,
            }
        }
        match accepted {
            Some((xt, rt)) => {
                let moved = (xt[0] - x[0]).abs().max((xt[1] - x[1]).abs());
                x = xt;
                r = rt;
                // At round-off level the residual cannot decrease further.
                if moved < 1e-14 && norm(r) < 1e-10 {
                    return Ok(x);
                }
            }
            None if r_norm < 1e-10 => return Ok(x),
            None => {
                return Err(format!(
                    "Newton line search failed at {x:?}, residual {r:?}"
                ));
            }
        }
    }
    if norm(r) < opts.newton_tol {
        Ok(x)
    } else {
        Err(format!(
            "Newton did not converge in {} iterations, residual {r:?}",
            opts.max_newton_iterations
        ))
    }
}

fn validate(p: &ColumnParams, opts: &SolverOptions) -> Result<(), String> {
    let positive = [
        ("particles", p.particles),
        ("radius", p.radius),
        ("height", p.height),
        ("vb", p.vb),
        ("flux_factor", p.flux_factor),
        ("max_step", opts.max_step),
        ("newton_tol", opts.newton_tol),
    ];
    for (name, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} = {v}: must be finite and > 0"));
        }
    }
    if !(p.e > 0.0 && p.e <= 1.0) {
        return Err(format!("e = {}: must lie in (0, 1]", p.e));
    }
    if !(p.eb >= 0.0 && p.eb <= 1.0) {
        return Err(format!("eb = {}: must lie in [0, 1]", p.eb));
    }
    if p.e == 1.0 && p.eb == 1.0 {
        return Err("e = eb = 1: nothing dissipates, there is no steady state".into());
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Equation of state (used by both closures)
// ---------------------------------------------------------------------------------------

/// Carnahan-Starling contact value g0(eta), (2.13).
pub fn g0(eta: f64) -> f64 {
    (2.0 - eta) / (2.0 * (1.0 - eta).powi(3))
}

/// d ln g0 / d eta = 3/(1 - eta) - 1/(2 - eta), from (2.13).
pub fn dln_g0_deta(eta: f64) -> f64 {
    3.0 / (1.0 - eta) - 1.0 / (2.0 - eta)
}

/// Compressibility factor Z = 1 + 2 (1 + e) eta g0, (2.39); also the Garzo-Dufty p* (2.31).
pub fn compressibility(eta: f64, e: f64) -> f64 {
    1.0 + 2.0 * (1.0 + e) * eta * g0(eta)
}

/// dZ/d eta = 2 (1 + e) g0 (1 + eta d ln g0 / d eta).
pub fn dcompressibility_deta(eta: f64, e: f64) -> f64 {
    2.0 * (1.0 + e) * g0(eta) * (1.0 + eta * dln_g0_deta(eta))
}

/// Pressure P = n T Z(eta), (2.39).
pub fn pressure(n: f64, t: f64, e: f64) -> f64 {
    n * t * compressibility(PI * n / 6.0, e)
}

// ---------------------------------------------------------------------------------------
// Closures
// ---------------------------------------------------------------------------------------

/// Transport coefficients and the static dissipation rate at one state (n, T).
#[derive(Clone, Copy, Debug)]
pub struct Transport {
    /// Thermal conductivity kappa.
    pub kappa: f64,
    /// Density-gradient coefficient mu_e of the heat flux (2.9).
    pub mu_e: f64,
    /// mu_e n, the coefficient of d ln n / dz in the heat flux; finite as n -> 0.
    pub mu_e_n: f64,
    /// Collisional dissipation rate per unit volume gamma (static part, div u = 0).
    pub gamma: f64,
    /// Shear viscosity mu.
    pub mu: f64,
    /// Bulk viscosity lambda.
    pub lambda: f64,
}

/// Transport coefficients of the chosen closure at number density n, temperature t.
pub fn transport(closure: RefClosure, n: f64, t: f64, e: f64) -> Transport {
    match closure {
        RefClosure::Jenkins => jenkins(n, t, e),
        RefClosure::GarzoDufty => garzo_dufty(n, t, e),
    }
}

/// Jenkins (1999) closure, (2.10)-(2.16), with G = eta g0 (2.12) and P from (2.39).
///
/// The 1/G terms of (2.11) and (2.16) are multiplied out (4 M G and n / G = 6 / (pi g0))
/// so that the coefficients stay finite in the extremely dilute top of a cold bed.
pub fn jenkins(n: f64, t: f64, e: f64) -> Transport {
    let eta = PI * n / 6.0;
    let chi = g0(eta);
    let big_g = eta * chi; // (2.12)
    let p = pressure(n, t, e); // (2.39)
    let sqrt_t = t.sqrt();
    let sqrt_pi = PI.sqrt();
    // P / G = T Z / (pi g0 / 6), finite as n -> 0.
    let p_over_g = t * compressibility(eta, e) * 6.0 / (PI * chi);
    // 4 M G P with M = 1 + (9 pi / 32) (1 + 5 / (12 G))^2, (2.11), multiplied out.
    let four_m_g_p = 4.0 * big_g * p + 9.0 * PI / 8.0 * (big_g + 5.0 / 12.0).powi(2) * p_over_g;
    let kappa = four_m_g_p / (sqrt_pi * (1.0 + 4.0 * big_g) * sqrt_t);
    Transport {
        kappa, // (2.10)
        mu_e: 0.0,
        mu_e_n: 0.0,
        gamma: 24.0 * (1.0 - e) * big_g * p * sqrt_t / (sqrt_pi * (1.0 + 4.0 * big_g)), // (2.14)
        lambda: 8.0 * n * big_g * sqrt_t / (3.0 * sqrt_pi),                             // (2.15)
        mu: sqrt_pi / 6.0
            * sqrt_t
            * (5.0 * 6.0 / (16.0 * PI * chi) + n + 0.8 * (1.0 + 12.0 / PI) * big_g * n), // (2.16)
    }
}

/// Garzo & Dufty (1999) closure, (2.18)-(2.34), written with phi = eta and chi = g0
/// (docs/model.md#garzo-dufty-closure: the paper's G there is n g0 and its "eta" in
/// (2.23), (2.29) is n).
///
/// gamma is the static cooling (3/2) n T nu0 zeta0, (2.22) and (2.28); the first-order
/// term zeta_U div u of (2.35) vanishes at rest and is not implemented.
pub fn garzo_dufty(n: f64, t: f64, e: f64) -> Transport {
    let phi = PI * n / 6.0;
    let chi = g0(phi);
    let dln_chi = dln_g0_deta(phi);
    let p = compressibility(phi, e); // p* (2.31)
    let dln_p = dcompressibility_deta(phi, e) / p;

    let eta0 = 5.0 / 16.0 * (t / PI).sqrt();
    let kappa0 = 15.0 * eta0 / 4.0;
    let nu0 = n * t / eta0; // (2.22)

    let c = 32.0 * (1.0 - e) * (1.0 - 2.0 * e * e) / (81.0 - 17.0 * e + 30.0 * e * e * (1.0 - e)); // (2.26)
    let zeta0 = 5.0 / 12.0 * chi * (1.0 - e * e) * (1.0 + 3.0 * c / 32.0); // (2.28)
    let nu_eta = chi * (1.0 - (1.0 - e).powi(2) / 4.0) * (1.0 - c / 64.0); // (2.27)
    let nu_k =
        chi / 3.0 * (1.0 + e) * (1.0 + 33.0 * (1.0 - e) / 16.0 + (19.0 - 3.0 * e) * c / 1024.0); // (2.32)
    let phi_chi = phi * chi;

    let lambda_s = 128.0 / (5.0 * PI) * phi * phi_chi * (1.0 + e) * (1.0 - c / 32.0); // (2.23)
    let mu_k = (1.0 - 0.4 * (1.0 + e) * (1.0 - 3.0 * e) * phi_chi) / (nu_eta - zeta0 / 2.0); // (2.25)
    let mu_s = mu_k * (1.0 + 0.8 * phi_chi * (1.0 + e)) + 0.6 * lambda_s; // (2.24)

    let kappa_k = 2.0 / 3.0
        * (1.0
            + (1.0 + p) * c / 2.0
            + 0.6
                * phi_chi
                * (1.0 + e).powi(2)
                * (2.0 * e - 1.0 + ((1.0 + e) / 2.0 - 5.0 / (3.0 * (1.0 + e))) * c))
        / (nu_k - 2.0 * zeta0); // (2.30)
    let kappa_s = kappa_k * (1.0 + 1.2 * phi_chi * (1.0 + e))
        + 256.0 / (25.0 * PI) * phi * phi_chi * (1.0 + e) * (1.0 + 7.0 * c / 32.0); // (2.29)

    let mue_k = 2.0 / (2.0 * nu_k - 3.0 * zeta0)
        * ((1.0 + phi * dln_chi) * zeta0 * kappa_k + p / 3.0 * (1.0 + phi * dln_p) * c
            - 0.8
                * phi_chi
                * (1.0 + 0.5 * phi * dln_chi)
                * (1.0 + e)
                * (e * (1.0 - e) + (4.0 / 3.0 + e * (1.0 - e)) * c / 4.0)); // (2.34)
    let mue_s = mue_k * (1.0 + 1.2 * phi_chi * (1.0 + e)); // (2.33)

    Transport {
        kappa: kappa0 * kappa_s,      // (2.18)
        mu_e: t * kappa0 * mue_s / n, // (2.21)
        mu_e_n: t * kappa0 * mue_s,
        gamma: 1.5 * n * t * nu0 * zeta0,
        mu: eta0 * mu_s,         // (2.19)
        lambda: eta0 * lambda_s, // (2.20)
    }
}

// ---------------------------------------------------------------------------------------
// Boundary condition
// ---------------------------------------------------------------------------------------

/// Energy flux into the bed through the vibrating base, (2.41):
/// F sqrt(2/pi) n g0 [2 Vb^2 s^(1/2) - (1 - eb) s^(3/2)], s = T + Vb^2.
pub fn base_flux(n: f64, t: f64, eb: f64, vb: f64, flux_factor: f64) -> f64 {
    let s = t + vb * vb;
    flux_factor
        * (2.0 / PI).sqrt()
        * n
        * g0(PI * n / 6.0)
        * (2.0 * vb * vb * s.sqrt() - (1.0 - eb) * s.powf(1.5))
}

// ---------------------------------------------------------------------------------------
// Shooting
// ---------------------------------------------------------------------------------------

/// ODE state: (ln n, ln T, J, M).
type State = [f64; 4];

struct Column {
    e: f64,
    eb: f64,
    vb: f64,
    flux_factor: f64,
    closure: RefClosure,
    height: f64,
    /// Target of int_0^L n dz = N / (pi R^2).
    mass: f64,
    steps: usize,
}

impl Column {
    /// The column of `p`, but holding `particles` particles.
    fn new(p: &ColumnParams, opts: &SolverOptions, particles: f64) -> Self {
        Column {
            e: p.e,
            eb: p.eb,
            vb: p.vb,
            flux_factor: p.flux_factor,
            closure: p.closure,
            height: p.height,
            mass: particles / (PI * p.radius * p.radius),
            steps: ((p.height / opts.max_step).ceil() as usize).max(8),
        }
    }

    /// dy/dz. With a = d ln n/dz and b = d ln T/dz, hydrostatics dP/dz = -n and the flux
    /// law J = -kappa dT/dz - mu_e dn/dz form the 2x2 linear system
    ///
    ///   [ T (Z + eta Z')   T Z     ] [a]   [ -1 ]
    ///   [ mu_e n           kappa T ] [b] = [ -J ]
    ///
    /// (the first row is dP/dz = -n divided by n).
    fn rhs(&self, y: &State) -> Result<State, String> {
        let n = y[0].exp();
        let t = y[1].exp();
        let j = y[2];
        let eta = PI * n / 6.0;
        // n may underflow to 0 in the far dilute top; the equations have a finite limit.
        if !(n.is_finite() && t.is_finite() && t > 0.0 && eta < 1.0) {
            return Err(format!("state left the physical range: n = {n}, T = {t}"));
        }
        let z_eos = compressibility(eta, self.e);
        let tr = transport(self.closure, n, t, self.e);
        let a11 = t * (z_eos + eta * dcompressibility_deta(eta, self.e));
        let a12 = t * z_eos;
        let a21 = tr.mu_e_n;
        let a22 = tr.kappa * t;
        let det = a11 * a22 - a12 * a21;
        if !(det.is_finite() && det > 0.0) {
            return Err(format!(
                "degenerate gradient system (det = {det}) at n = {n}, T = {t}"
            ));
        }
        let a = (-a22 + a12 * j) / det;
        let b = (a21 - a11 * j) / det;
        Ok([a, b, -tr.gamma, n])
    }

    /// Integrates from z = 0 with (ln n(0), ln T(0)) = x. Returns the residuals
    /// (J(L) / J_scale, ln(M(L) / M_target)) and, if `record`, the profile.
    fn shoot(
        &self,
        x: [f64; 2],
        record: bool,
    ) -> Result<([f64; 2], Option<ColumnProfile>), String> {
        let n0 = x[0].exp();
        let t0 = x[1].exp();
        if !(n0.is_finite() && t0.is_finite()) || PI * n0 / 6.0 >= 0.99 {
            return Err(format!("base state out of range: n = {n0}, T = {t0}"));
        }
        let j0 = base_flux(n0, t0, self.eb, self.vb, self.flux_factor);
        // Gross energy input through the base, always > 0: the scale of J.
        let j_scale = self.flux_factor
            * (2.0 / PI).sqrt()
            * n0
            * g0(PI * n0 / 6.0)
            * 2.0
            * self.vb
            * self.vb
            * (t0 + self.vb * self.vb).sqrt();
        let h = self.height / self.steps as f64;
        let mut y: State = [x[0], x[1], j0, 0.0];
        let mut profile = record.then(|| ColumnProfile {
            z: Vec::with_capacity(self.steps + 1),
            n: Vec::with_capacity(self.steps + 1),
            temperature: Vec::with_capacity(self.steps + 1),
            flux: Vec::with_capacity(self.steps + 1),
        });
        let push = |prof: &mut Option<ColumnProfile>, z: f64, y: &State| {
            if let Some(p) = prof.as_mut() {
                p.z.push(z);
                p.n.push(y[0].exp());
                p.temperature.push(y[1].exp());
                p.flux.push(y[2]);
            }
        };
        push(&mut profile, 0.0, &y);
        for k in 0..self.steps {
            y = self.rk4_step(&y, h)?;
            let z = if k + 1 == self.steps {
                self.height
            } else {
                (k + 1) as f64 * h
            };
            push(&mut profile, z, &y);
        }
        let r = [y[2] / j_scale, (y[3] / self.mass).ln()];
        if !(r[0].is_finite() && r[1].is_finite()) {
            return Err(format!("non-finite residual {r:?}"));
        }
        Ok((r, profile))
    }

    /// One classical fourth-order Runge-Kutta step.
    fn rk4_step(&self, y: &State, h: f64) -> Result<State, String> {
        let add = |y: &State, k: &State, c: f64| -> State {
            [
                y[0] + c * k[0],
                y[1] + c * k[1],
                y[2] + c * k[2],
                y[3] + c * k[3],
            ]
        };
        let k1 = self.rhs(y)?;
        let k2 = self.rhs(&add(y, &k1, h / 2.0))?;
        let k3 = self.rhs(&add(y, &k2, h / 2.0))?;
        let k4 = self.rhs(&add(y, &k3, h))?;
        let mut out = *y;
        for i in 0..4 {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok(out)
    }

    fn residual(&self, x: [f64; 2]) -> Result<[f64; 2], String> {
        self.shoot(x, false).map(|(r, _)| r)
    }

    /// Forward-difference Jacobian of the residual in (ln n0, ln T0).
    fn jacobian(&self, x: [f64; 2], r: [f64; 2]) -> Result<[[f64; 2]; 2], String> {
        let d = 1e-7;
        let mut jac = [[0.0; 2]; 2];
        for col in 0..2 {
            let mut xp = x;
            xp[col] += d;
            let rp = self.residual(xp)?;
            for row in 0..2 {
                jac[row][col] = (rp[row] - r[row]) / d;
            }
        }
        Ok(jac)
    }

    /// Isothermal barometric bed n = n0 exp(-z/T) whose temperature balances the base
    /// flux (2.41) against the dilute Jenkins dissipation gamma = 4 sqrt(pi) (1-e) n^2 T^(3/2)
    /// (2.14 with G -> pi n / 6, P -> n T), found by bisection. Returns (ln n0, ln T0).
    fn initial_guess(&self) -> [f64; 2] {
        let l = self.height;
        let vb2 = self.vb * self.vb;
        let n_base = |t: f64| self.mass / (t * (1.0 - (-l / t).exp()));
        let balance = |t: f64| {
            let s = t + vb2;
            let input = self.flux_factor
                * (2.0 / PI).sqrt()
                * (2.0 * vb2 * s.sqrt() - (1.0 - self.eb) * s.powf(1.5));
            // Both sides divided by n0.
            let loss = 2.0
                * PI.sqrt()
                * (1.0 - self.e)
                * n_base(t)
                * t.powf(2.5)
                * (1.0 - (-2.0 * l / t).exp());
            input - loss
        };
        let (mut lo, mut hi) = (1e-6_f64, 1e8_f64);
        if self.eb < 1.0 {
            hi = hi.min(2.0 * vb2 / (1.0 - self.eb) - vb2);
        }
        for _ in 0..200 {
            let mid = (lo * hi).sqrt();
            if balance(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let t0 = (lo * hi).sqrt();
        let n0 = n_base(t0).min(6.0 * 0.5 / PI);
        [n0.ln(), t0.ln()]
    }
}

fn norm(r: [f64; 2]) -> f64 {
    r[0].hypot(r[1])
}

/// Solves the 2x2 system a x = b by Cramer's rule.
fn solve2(a: [[f64; 2]; 2], b: [f64; 2]) -> Option<[f64; 2]> {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    Some([
        (b[0] * a[1][1] - a[0][1] * b[1]) / det,
        (a[0][0] * b[1] - a[1][0] * b[0]) / det,
    ])
}
