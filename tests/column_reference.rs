//! Tests of the independent 1-D reference solver for the elastic-wall column
//! (`tests/common/column1d.rs`). Every check is against a closed form, a conservation
//! law or a literature limit, never against the solver's own earlier output.

#[path = "common/column1d.rs"]
mod column1d;

use column1d::{
    ColumnParams, ColumnProfile, RefClosure, SolverOptions, solve_column, solve_column_with,
};
use std::f64::consts::PI;

const CLOSURES: [RefClosure; 2] = [RefClosure::Jenkins, RefClosure::GarzoDufty];

/// The paper's bed (N = 700, R = 14.5, L = 30, e = eb = 0.91) at base velocity `vb`.
fn paper_case(particles: f64, vb: f64, closure: RefClosure) -> ColumnParams {
    ColumnParams {
        particles,
        radius: 14.5,
        height: 30.0,
        e: 0.91,
        eb: 0.91,
        vb,
        closure,
        flux_factor: 1.0,
    }
}

/// Altitudes in [0, L] that avoid the solver's grid nodes (so interpolation is exercised).
fn probe_altitudes(height: f64, count: usize) -> impl Iterator<Item = f64> {
    (0..=count).map(move |k| {
        let z = height * (k as f64 + 0.3719) / (count as f64 + 1.0);
        if k == 0 { 0.0 } else { z }
    })
}

fn max_relative_difference(a: &ColumnProfile, b: &ColumnProfile, height: f64) -> (f64, f64) {
    probe_altitudes(height, 2000).fold((0.0_f64, 0.0_f64), |(de, dt), z| {
        (
            de.max((a.eta_at(z) / b.eta_at(z) - 1.0).abs()),
            dt.max((a.temperature_at(z) / b.temperature_at(z) - 1.0).abs()),
        )
    })
}

/// Composite Simpson rule for f on [0, l] with `intervals` (even) sub-intervals.
fn simpson(l: f64, intervals: usize, f: impl Fn(f64) -> f64) -> f64 {
    assert!(intervals.is_multiple_of(2));
    let h = l / intervals as f64;
    let inner: f64 = (1..intervals)
        .map(|k| if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h))
        .sum();
    h / 3.0 * (f(0.0) + inner + f(l))
}

// -----------------------------------------------------------------------------------
// Closed-form isothermal column (e = 1), coded here independently of column1d.rs
// -----------------------------------------------------------------------------------

/// Exact isothermal hydrostatics T d(n Z)/dz = -n with the Carnahan-Starling Z of
/// (2.13), (2.39): z(eta) = T [ln(eta0/eta) + Phi(eta0) - Phi(eta)], where
/// Phi(eta) = Z(eta) + 2 (1+e) int g0 d eta = Z + 2 (1+e) [1/(4(1-eta)^2) + 1/(2(1-eta))].
/// The particle number fixes eta0 through P(0) - P(L) = N / (pi R^2).
struct IsothermalColumn {
    temperature: f64,
    e: f64,
    eta0: f64,
}

impl IsothermalColumn {
    fn z_eos(eta: f64, e: f64) -> f64 {
        1.0 + 2.0 * (1.0 + e) * eta * (2.0 - eta) / (2.0 * (1.0 - eta).powi(3))
    }

    fn phi(eta: f64, e: f64) -> f64 {
        let w = 1.0 - eta;
        Self::z_eos(eta, e) + 2.0 * (1.0 + e) * (1.0 / (4.0 * w * w) + 1.0 / (2.0 * w))
    }

    /// Altitude at which the packing fraction has fallen from eta0 to eta.
    fn altitude(t: f64, e: f64, eta0: f64, eta: f64) -> f64 {
        t * ((eta0 / eta).ln() + Self::phi(eta0, e) - Self::phi(eta, e))
    }

    /// eta at altitude z, by bisection in ln eta (z(eta) is monotone).
    fn eta_at_altitude(t: f64, e: f64, eta0: f64, z: f64) -> f64 {
        let (mut lo, mut hi) = ((1e-300_f64).ln(), eta0.ln());
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if Self::altitude(t, e, eta0, mid.exp()) > z {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (0.5 * (lo + hi)).exp()
    }

    fn new(p: &ColumnParams) -> Self {
        assert_eq!(p.e, 1.0);
        let vb2 = p.vb * p.vb;
        // J = 0 at the base: 2 Vb^2 s^(1/2) = (1 - eb) s^(3/2).
        let t = 2.0 * vb2 / (1.0 - p.eb) - vb2;
        let e = p.e;
        let mass = p.particles / (PI * p.radius * p.radius);
        let column_mass = |eta0: f64| {
            let eta_top = Self::eta_at_altitude(t, e, eta0, p.height);
            6.0 / PI * t * (eta0 * Self::z_eos(eta0, e) - eta_top * Self::z_eos(eta_top, e))
        };
        let (mut lo, mut hi) = (1e-12_f64, 0.9_f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if column_mass(mid) < mass {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        IsothermalColumn {
            temperature: t,
            e,
            eta0: 0.5 * (lo + hi),
        }
    }

    fn eta(&self, z: f64) -> f64 {
        Self::eta_at_altitude(self.temperature, self.e, self.eta0, z)
    }
}

/// Test 1: with elastic particles (e = 1) nothing dissipates in the bulk, J = 0, and
/// the column is isothermal at T0 = 2 Vb^2/(1 - eb) - Vb^2 with the exact dense
/// isothermal hydrostatic profile; a dilute bed is close to barometric.
#[test]
fn elastic_particles_give_the_closed_form_isothermal_column() {
    for closure in CLOSURES {
        for particles in [20.0, 700.0] {
            let p = ColumnParams {
                particles,
                radius: 14.5,
                height: 30.0,
                e: 1.0,
                eb: 0.5,
                vb: 1.14,
                closure,
                flux_factor: 1.0,
            };
            let profile = solve_column(&p).unwrap();
            let exact = IsothermalColumn::new(&p);
            let t0 = exact.temperature;
            let mut dt = 0.0_f64;
            let mut de = 0.0_f64;
            for z in probe_altitudes(p.height, 500) {
                dt = dt.max((profile.temperature_at(z) / t0 - 1.0).abs());
                de = de.max((profile.eta_at(z) / exact.eta(z) - 1.0).abs());
            }
            for (k, &t) in profile.temperature.iter().enumerate() {
                dt = dt.max((t / t0 - 1.0).abs());
                de = de.max((PI * profile.n[k] / 6.0 / exact.eta(profile.z[k]) - 1.0).abs());
            }
            eprintln!(
                "{closure:?} N = {particles}: T0 = {t0}, eta0 = {}, max |dT/T| = {dt:.2e}, \
                 max |d eta/eta| = {de:.2e}",
                exact.eta0
            );
            assert!(
                dt < 1e-8,
                "{closure:?} N = {particles}: T not constant ({dt:e})"
            );
            assert!(
                de < 1e-8,
                "{closure:?} N = {particles}: eta off the closed form ({de:e})"
            );

            if particles == 20.0 {
                // Barometric n0 exp(-z/T0) with the same particle number; the excluded
                // volume correction to ln n is about 8 (eta0 - eta(z)) plus the shift of
                // n0 it causes, so allow 16 eta0.
                let mass = p.particles / (PI * p.radius * p.radius);
                let n0 = mass / (t0 * (1.0 - (-p.height / t0).exp()));
                let eta0 = profile.eta_at(0.0);
                let mut worst = 0.0_f64;
                for z in probe_altitudes(p.height, 200) {
                    let barometric = PI / 6.0 * n0 * (-z / t0).exp();
                    worst = worst.max((profile.eta_at(z) / barometric - 1.0).abs());
                }
                eprintln!("  barometric: max rel. deviation {worst:.3e} (eta0 = {eta0:.3e})");
                assert!(
                    worst < 16.0 * eta0,
                    "dilute bed is not barometric: {worst:e}"
                );
            }
        }
    }
}

/// Test 2: particle number, base flux (2.41), adiabatic top, the integrated energy
/// balance, hydrostatics and the flux law (2.9) hold on the computed profiles.
#[test]
fn conservation_and_boundary_conditions_hold() {
    for closure in CLOSURES {
        for particles in [350.0, 700.0, 1050.0] {
            for vb in [1.14, 1.54] {
                for flux_factor in [1.0, 2.0] {
                    let p = ColumnParams {
                        flux_factor,
                        ..paper_case(particles, vb, closure)
                    };
                    let label = format!("{closure:?} N = {particles} Vb = {vb} F = {flux_factor}");
                    let prof = solve_column(&p).unwrap();
                    check_profile(&p, &prof, &label);
                }
            }
        }
    }
}

fn check_profile(p: &ColumnParams, prof: &ColumnProfile, label: &str) {
    let l = p.height;
    let mass = p.particles / (PI * p.radius * p.radius);

    // Particle number, by Simpson quadrature of the interpolated profile.
    let integral = simpson(l, 6000, |z| 6.0 / PI * prof.eta_at(z));
    assert!(
        (integral / mass - 1.0).abs() < 1e-8,
        "{label}: int n dz = {integral}, expected {mass}"
    );

    // Base flux (2.41), written out here, with n, T at z = 0.
    let (n0, t0) = (prof.n[0], prof.temperature[0]);
    let eta0 = PI * n0 / 6.0;
    let g0 = (2.0 - eta0) / (2.0 * (1.0 - eta0).powi(3));
    let s = t0 + p.vb * p.vb;
    let j_base = p.flux_factor
        * (2.0 / PI).sqrt()
        * n0
        * g0
        * (2.0 * p.vb * p.vb * s.sqrt() - (1.0 - p.eb) * s.powf(1.5));
    let j0 = prof.flux[0];
    assert!(j0 > 0.0, "{label}: base flux {j0} must heat the bed");
    assert!(
        (j0 / j_base - 1.0).abs() < 1e-12,
        "{label}: J(0) = {j0}, base formula {j_base}"
    );
    let j_top = *prof.flux.last().unwrap();
    assert!(
        (j_top / j0).abs() < 1e-8,
        "{label}: J(L)/J(0) = {}",
        j_top / j0
    );

    // Energy balance: the base input is dissipated in the bulk, int gamma dz = J(0).
    let gamma = |z: f64| {
        let n = 6.0 / PI * prof.eta_at(z);
        column1d::transport(p.closure, n, prof.temperature_at(z), p.e).gamma
    };
    let dissipated = simpson(l, 6000, gamma);
    assert!(
        (dissipated / j0 - 1.0).abs() < 1e-7,
        "{label}: int gamma dz = {dissipated}, J(0) = {j0}"
    );

    // Hydrostatics dP/dz = -n and flux law J = -kappa dT/dz - mu_e dn/dz at interior
    // nodes, with fourth-order central differences on the (uniform) node values.
    let h = prof.z[1] - prof.z[0];
    let d4 = |f: &dyn Fn(usize) -> f64, k: usize| {
        (f(k - 2) - 8.0 * f(k - 1) + 8.0 * f(k + 1) - f(k + 2)) / (12.0 * h)
    };
    let m = prof.z.len();
    for k in (2..m - 2).step_by(97) {
        let n = prof.n[k];
        let t = prof.temperature[k];
        let dp = d4(
            &|i| column1d::pressure(prof.n[i], prof.temperature[i], p.e),
            k,
        );
        assert!(
            (dp / -n - 1.0).abs() < 1e-7,
            "{label}: z = {}: dP/dz = {dp}, -n = {}",
            prof.z[k],
            -n
        );
        let dn = d4(&|i| prof.n[i], k);
        let dt = d4(&|i| prof.temperature[i], k);
        let tr = column1d::transport(p.closure, n, t, p.e);
        let j = -tr.kappa * dt - tr.mu_e * dn;
        assert!(
            ((j - prof.flux[k]) / j0).abs() < 1e-7,
            "{label}: z = {}: -kappa T' - mu_e n' = {j}, J = {}",
            prof.z[k],
            prof.flux[k]
        );
    }
}

/// Test 3: refining the step (and tightening Newton) moves eta and T by < 1e-6, and
/// interpolating a coarser profile reproduces the nodes of a finer one.
#[test]
fn solution_is_converged_in_the_step() {
    for closure in CLOSURES {
        for particles in [350.0, 700.0, 1050.0] {
            for vb in [1.14, 1.54] {
                let p = paper_case(particles, vb, closure);
                let default = solve_column(&p).unwrap();
                let fine = solve_column_with(
                    &p,
                    &SolverOptions {
                        max_step: 0.0025,
                        newton_tol: 1e-14,
                        ..SolverOptions::default()
                    },
                )
                .unwrap();
                let (de, dt) = max_relative_difference(&default, &fine, p.height);
                eprintln!("{closure:?} N = {particles} Vb = {vb}: d eta {de:.2e}, dT {dt:.2e}");
                assert!(de < 1e-6 && dt < 1e-6, "not converged: {de:e} {dt:e}");

                // Cubic interpolation of the default profile at the fine nodes.
                let mut worst = 0.0_f64;
                for (k, &z) in fine.z.iter().enumerate() {
                    worst = worst.max((default.eta_at(z) / (PI * fine.n[k] / 6.0) - 1.0).abs());
                    worst =
                        worst.max((default.temperature_at(z) / fine.temperature[k] - 1.0).abs());
                }
                assert!(worst < 1e-8, "interpolation error {worst:e}");
            }
        }
    }
    // The test can fail: a coarse step is visibly less accurate.
    let p = paper_case(1050.0, 1.14, RefClosure::Jenkins);
    let coarse = solve_column_with(
        &p,
        &SolverOptions {
            max_step: 1.0,
            ..SolverOptions::default()
        },
    )
    .unwrap();
    let (de, _) = max_relative_difference(&coarse, &solve_column(&p).unwrap(), p.height);
    assert!(de > 1e-6, "a unit step should not be converged ({de:e})");
}

/// Test 4: dilute limits (n -> 0) of the closures. Jenkins: mu -> 5 sqrt(T/pi)/16 and
/// kappa -> 75 sqrt(T/pi)/64 for every e. Garzo-Dufty: the same at e = 1; for e < 1
/// the limits are still density independent but differ from Jenkins; mu* then equals the
/// dilute Sonine result of Brey, Dufty, Kim & Santos (1998) 1 / (nu_eta* - zeta*/2).
#[test]
fn closures_have_the_dilute_limits() {
    let n = 1e-9;
    for t in [0.3, 2.0, 25.0] {
        let mu_dilute = 5.0 / 16.0 * (t / PI).sqrt();
        let kappa_dilute = 75.0 / 64.0 * (t / PI).sqrt();
        for e in [1.0, 0.91, 0.6] {
            let j = column1d::jenkins(n, t, e);
            assert!((j.mu / mu_dilute - 1.0).abs() < 1e-6, "Jenkins mu {}", j.mu);
            assert!(
                (j.kappa / kappa_dilute - 1.0).abs() < 1e-6,
                "Jenkins kappa {}",
                j.kappa
            );
            assert_eq!(j.mu_e, 0.0);
        }
        let gd = column1d::garzo_dufty(n, t, 1.0);
        assert!((gd.mu / mu_dilute - 1.0).abs() < 1e-6, "GD mu {}", gd.mu);
        assert!(
            (gd.kappa / kappa_dilute - 1.0).abs() < 1e-6,
            "GD kappa {}",
            gd.kappa
        );
        assert!(gd.mu_e.abs() < 1e-12, "GD mu_e at e = 1: {}", gd.mu_e);
        assert_eq!(gd.gamma, 0.0);

        for e in [0.91, 0.6] {
            let a = column1d::garzo_dufty(n, t, e);
            let b = column1d::garzo_dufty(n / 100.0, t, e);
            assert!((a.mu / b.mu - 1.0).abs() < 1e-7 && (a.kappa / b.kappa - 1.0).abs() < 1e-7);
            assert!((a.mu_e * n / (b.mu_e * n / 100.0) - 1.0).abs() < 1e-7);
            // Brey et al. (1998), d = 3: a2 = 16 (1-e)(1-2e^2) / (81 - 17e + 30 e^2 (1-e)),
            // nu_eta* = (3-e)(1+e)/4 (1 - a2/32), zeta* = (5/12)(1-e^2)(1 + 3 a2/16).
            let a2 = 16.0 * (1.0 - e) * (1.0 - 2.0 * e * e)
                / (81.0 - 17.0 * e + 30.0 * e * e * (1.0 - e));
            let nu_eta = (3.0 - e) * (1.0 + e) / 4.0 * (1.0 - a2 / 32.0);
            let zeta = 5.0 / 12.0 * (1.0 - e * e) * (1.0 + 3.0 * a2 / 16.0);
            let mu_brey = mu_dilute / (nu_eta - zeta / 2.0);
            assert!(
                (a.mu / mu_brey - 1.0).abs() < 1e-6,
                "GD mu {} vs {mu_brey}",
                a.mu
            );
            assert!(
                (a.mu / mu_dilute - 1.0).abs() > 0.01,
                "GD mu should differ from Jenkins"
            );
            assert!(
                (a.kappa / kappa_dilute - 1.0).abs() > 0.01,
                "GD kappa should differ"
            );
            // Dilute dissipation: Jenkins 4 sqrt(pi)(1-e) n^2 T^(3/2); Garzo-Dufty
            // (3/2) n T nu0 zeta* = 2 sqrt(pi)(1-e^2)(1 + 3 a2/16) n^2 T^(3/2).
            let jen = column1d::jenkins(n, t, e).gamma;
            let gamma_j = 4.0 * PI.sqrt() * (1.0 - e) * n * n * t.powf(1.5);
            let gamma_gd =
                2.0 * PI.sqrt() * (1.0 - e * e) * (1.0 + 3.0 * a2 / 16.0) * n * n * t.powf(1.5);
            assert!(
                (jen / gamma_j - 1.0).abs() < 1e-6,
                "Jenkins gamma {jen} vs {gamma_j}"
            );
            assert!(
                (a.gamma / gamma_gd - 1.0).abs() < 1e-6,
                "GD gamma {} vs {gamma_gd}",
                a.gamma
            );
        }
    }
}

/// The analytic derivatives used by the hydrostatics and by mue_k* (2.34) agree with
/// central differences.
#[test]
fn analytic_derivatives_match_finite_differences() {
    for eta in [1e-4_f64, 0.05, 0.2, 0.45, 0.6] {
        let d = 1e-5 * eta.min(0.1);
        let fd = ((column1d::g0(eta + d)).ln() - (column1d::g0(eta - d)).ln()) / (2.0 * d);
        let exact = column1d::dln_g0_deta(eta);
        assert!((fd / exact - 1.0).abs() < 1e-7, "dln g0: {fd} vs {exact}");
        for e in [1.0, 0.91] {
            let fd = (column1d::compressibility(eta + d, e)
                - column1d::compressibility(eta - d, e))
                / (2.0 * d);
            let exact = column1d::dcompressibility_deta(eta, e);
            assert!((fd / exact - 1.0).abs() < 1e-7, "dZ: {fd} vs {exact}");
        }
    }
}

/// Test 5: reference values for the record (N = 700), and the qualitative shape:
/// density falls with height and the bed cools above the base.
#[test]
fn print_reference_values() {
    for vb in [1.54, 1.14] {
        for closure in CLOSURES {
            let p = paper_case(700.0, vb, closure);
            let prof = solve_column(&p).unwrap();
            let mut line = format!("reference {closure:?} N = 700, Vb = {vb}:");
            for z in [0.0, 5.0, 10.0] {
                line += &format!(
                    "  z = {z}: eta = {:.8}, T = {:.8};",
                    prof.eta_at(z),
                    prof.temperature_at(z)
                );
            }
            eprintln!("{line}");
            assert!(prof.eta_at(0.0) > prof.eta_at(5.0) && prof.eta_at(5.0) > prof.eta_at(10.0));
            assert!(prof.temperature_at(5.0) < prof.temperature_at(0.0));
        }
    }
}
