//! The Garzo-Dufty coefficients against an independent transcription (issue #11).
//!
//! `gd99` below is written from the GD_99 kinetic-theory code of the MFIX project (its
//! `GT_PDE_GD` for the pressure, viscosities, conductivity and density-gradient heat flux,
//! `CALC_GD_99_ENERGY_DISSIPATION_SS` for the zeroth- and first-order cooling), in MFIX's
//! arrangement and variables, not from this crate's code: it computes its own packing
//! fraction, contact value and d chi / d phi, calls nothing of the crate, and keeps MFIX's
//! own forms where they differ in arrangement from the crate's (the bulk viscosity as
//! (4/5)(32/pi) phi^2 ..., nu0 = (96/5) phi sqrt(T/pi), c_D's (4/15) lambda phi chi, the
//! density-gradient term (p/3 + (2/3) phi (1+e)(chi + phi chi')) c of mue_k). One place
//! departs from MFIX on purpose: its mue_k has phi dchi/dphi where Garzo & Dufty (1999)
//! have phi d ln chi/dphi (in (1 + phi ...) zeta0 kappa_k and in (1 + (phi/2) ...)); this
//! transcription has the logarithmic form, as the crate does.
//!
//! The crate's coefficients must agree with it to 1e-12 (relative) on a table of packing
//! fractions and restitutions; each slip the crate has had or could take (the OCR's
//! (p + 1) in c_D, a constant -19 in (2.38), MFIX's phi dchi/dphi) is shown to be caught
//! by that tolerance. At e = 1 the coefficients are also held to Enskog's closed forms.

use std::f64::consts::PI;
use vibrobed::model::closure::{Closure, Transport};

/// The table: packing fractions, restitutions, and a temperature per row.
const ETAS: [f64; 5] = [0.001, 0.05, 0.2, 0.35, 0.5];
const ES: [f64; 5] = [0.7, 0.8, 0.91, 0.97, 1.0];
const TS: [f64; 5] = [0.4, 1.0, 1.9, 2.3, 5.0];
const TOL: f64 = 1e-12;

/// Deliberate departures, to show the table would catch them.
#[derive(Clone, Copy, Default)]
struct Slips {
    /// (p + 1) in c_D, as the paper's OCR text of (2.36) has it.
    p_plus_one: bool,
    /// A constant -19 in (2.38) where the text and MFIX have -19e.
    constant_19: bool,
    /// MFIX's phi dchi/dphi in mue_k where Garzo & Dufty have phi d ln chi/dphi.
    mfix_dchi: bool,
}

/// The seven coefficients, in the crate's dimensional convention (m = d = 1).
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    pressure: f64,
    mu: f64,
    lambda: f64,
    kappa: f64,
    mu_e: f64,
    gamma: f64,
    gamma_div: f64,
}

impl Coefficients {
    fn named(&self) -> [(&'static str, f64); 7] {
        [
            ("pressure", self.pressure),
            ("mu", self.mu),
            ("lambda", self.lambda),
            ("kappa", self.kappa),
            ("mu_e", self.mu_e),
            ("gamma", self.gamma),
            ("gamma_div", self.gamma_div),
        ]
    }
}

fn of_crate(t: Transport<f64>) -> Coefficients {
    Coefficients {
        pressure: t.pressure,
        mu: t.mu,
        lambda: t.lambda,
        kappa: t.kappa,
        mu_e: t.mu_e,
        gamma: t.gamma,
        gamma_div: t.gamma_div,
    }
}

/// GD_99 as MFIX writes it, at number density `n`, temperature `temp`, restitution `e`,
/// with unit particle mass and diameter (so MFIX's ROP_s is n and its Theta_m is T).
fn gd99(n: f64, temp: f64, e: f64, slips: Slips) -> Coefficients {
    let ep = PI * n / 6.0; // EP_s, the solids volume fraction
    // Carnahan-Starling contact value and its derivative, d chi/d phi = (5 - 2 phi) / (2 (1 - phi)^4)
    let chi = (2.0 - ep) / (2.0 * (1.0 - ep).powi(3));
    let dchi = (5.0 - 2.0 * ep) / (2.0 * (1.0 - ep).powi(4));
    // phi d ln chi / d phi (Garzo & Dufty), or MFIX's phi d chi / d phi
    let ep_dchi = if slips.mfix_dchi {
        ep * dchi
    } else {
        ep * dchi / chi
    };
    let sqrt_t_pi = (temp / PI).sqrt();
    let e2 = e * e;
    let e3 = e2 * e;

    let press_star = 1.0 + 2.0 * (1.0 + e) * ep * chi;
    let c_star = 32.0 * (1.0 - e) * (1.0 - 2.0 * e2) / (81.0 - 17.0 * e + 30.0 * e2 * (1.0 - e));
    let zeta0_star = 5.0 / 12.0 * chi * (1.0 - e2) * (1.0 + 3.0 / 32.0 * c_star);

    // shear and bulk viscosity
    let nu_eta_star = chi * (1.0 - 0.25 * (1.0 - e) * (1.0 - e)) * (1.0 - c_star / 64.0);
    let bulk_star = 4.0 / 5.0 * (32.0 / PI) * ep * ep * chi * (1.0 + e) * (1.0 - c_star / 32.0);
    let eta_k_star = (1.0 - 2.0 / 5.0 * (1.0 + e) * (1.0 - 3.0 * e) * ep * chi)
        / (nu_eta_star - 0.5 * zeta0_star);
    let eta_star = eta_k_star * (1.0 + 4.0 / 5.0 * ep * chi * (1.0 + e)) + 3.0 / 5.0 * bulk_star;
    let eta0 = 5.0 * sqrt_t_pi / 16.0;

    // conductivity
    let kappa0 = 15.0 / 4.0 * eta0;
    let nu_kappa_star = chi / 3.0
        * (1.0 + e)
        * (1.0 + 33.0 / 16.0 * (1.0 - e) + (19.0 - 3.0 * e) / 1024.0 * c_star);
    let kappa_k_star = 2.0 / 3.0
        * (1.0
            + 0.5 * (1.0 + press_star) * c_star
            + 3.0 / 5.0
                * ep
                * chi
                * (1.0 + e)
                * (1.0 + e)
                * (2.0 * e - 1.0 + (0.5 * (1.0 + e) - 5.0 / (3.0 * (1.0 + e))) * c_star))
        / (nu_kappa_star - 2.0 * zeta0_star);
    let kappa_star = kappa_k_star * (1.0 + 6.0 / 5.0 * ep * chi * (1.0 + e))
        + 256.0 / 25.0 * (ep * ep / PI) * chi * (1.0 + e) * (1.0 + 7.0 / 32.0 * c_star);

    // heat flux down the density gradient; MFIX's Kphi_s = Theta kappa0 qmu_star / n
    let qmu_k_star = 2.0
        * ((1.0 + ep_dchi) * zeta0_star * kappa_k_star
            + (press_star / 3.0 + 2.0 / 3.0 * ep * (1.0 + e) * (chi + ep * dchi)) * c_star
            - 4.0 / 5.0
                * ep
                * chi
                * (1.0 + 0.5 * ep_dchi)
                * (1.0 + e)
                * (e * (1.0 - e) + 0.25 * (4.0 / 3.0 + e * (1.0 - e)) * c_star))
        / (2.0 * nu_kappa_star - 3.0 * zeta0_star);
    let qmu_star = qmu_k_star * (1.0 + 6.0 / 5.0 * ep * chi * (1.0 + e));

    // cooling: zeroth order nu0 zeta0*, first order zeta1 div u
    let nu0 = 96.0 / 5.0 * ep * sqrt_t_pi;
    let nu_gamma_star = (1.0 + e) / 48.0
        * chi
        * (128.0 - 96.0 * e + 15.0 * e2 - 15.0 * e3
            + c_star / 64.0 * (15.0 * e3 - 15.0 * e2 + 498.0 * e - 434.0));
    let nineteen = if slips.constant_19 { 19.0 } else { 19.0 * e };
    let lambda_num = 3.0 / 8.0
        * ((1.0 - e) * (5.0 * e2 + 4.0 * e - 1.0)
            + c_star / 12.0 * (159.0 * e + 3.0 * e2 - nineteen - 15.0 * e3))
        * (1.0 + e);
    let p_term = if slips.p_plus_one {
        press_star + 1.0
    } else {
        press_star - 1.0
    };
    let cd = (4.0 / 15.0 * lambda_num * ep * chi + p_term * (2.0 / 3.0 - e) * c_star)
        / (0.5 * zeta0_star
            + nu_gamma_star
            + 5.0 * c_star / 64.0 * (1.0 + 3.0 * c_star / 64.0) * chi * (1.0 - e2));
    let zeta1 = -(1.0 - e) * (press_star - 1.0)
        + 5.0 / 32.0 * (1.0 - e2) * (1.0 + 3.0 * c_star / 64.0) * chi * cd;

    Coefficients {
        pressure: n * temp * press_star,
        mu: eta0 * eta_star,
        lambda: eta0 * bulk_star,
        kappa: kappa0 * kappa_star,
        mu_e: temp * kappa0 * qmu_star / n,
        // MFIX's EDT_s = (3/2) n nu0 zeta0* and EDvel_s = (3/2) n zeta1, each times Theta
        gamma: 1.5 * n * nu0 * zeta0_star * temp,
        gamma_div: 1.5 * n * zeta1 * temp,
    }
}

/// |a - b| over |b|; an exact zero must be matched exactly.
fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        if a == 0.0 { 0.0 } else { f64::INFINITY }
    } else {
        (a - b).abs() / b.abs()
    }
}

/// The worst relative difference of the crate from `gd99` with `slips` over the table,
/// with where it is (a NaN counts as the worst).
fn worst_over_table(slips: Slips) -> (f64, String) {
    let mut worst = (0.0, String::new());
    for (k, &eta) in ETAS.iter().enumerate() {
        for &e in &ES {
            let n = 6.0 * eta / PI;
            let t = TS[k];
            let got = of_crate(Closure::GarzoDufty.transport(n, t, e));
            let want = gd99(n, t, e, slips);
            for ((name, g), (_, w)) in got.named().into_iter().zip(want.named()) {
                let r = rel(g, w);
                if r.is_nan() || r > worst.0 {
                    worst = (r, format!("{name} at eta {eta}, e {e}: {g:e} vs {w:e}"));
                }
            }
        }
    }
    worst
}

#[test]
fn coefficients_agree_with_the_mfix_transcription_on_the_table() {
    let mut table = String::from("zeta_U and mu_e / sqrt(T) of the transcription:\n");
    for &e in &ES {
        table += &format!("e = {e:4}:");
        for (k, &eta) in ETAS.iter().enumerate() {
            let (n, t) = (6.0 * eta / PI, TS[k]);
            let c = gd99(n, t, e, Slips::default());
            let zeta_u = c.gamma_div / (1.5 * n * t);
            table += &format!("  {eta}: {zeta_u:10.3e} {:9.3e}", c.mu_e / t.sqrt());
        }
        table += "\n";
    }
    eprint!("{table}");
    let (worst, at) = worst_over_table(Slips::default());
    eprintln!("worst relative difference {worst:e} ({at})");
    assert!(worst < TOL, "{worst:e}: {at}");
}

/// The table has the power to see each slip: with it, the transcription differs from the
/// crate by far more than the tolerance somewhere on the table.
#[test]
fn the_table_catches_each_slip() {
    for (name, slips) in [
        (
            "(p + 1) in c_D",
            Slips {
                p_plus_one: true,
                ..Slips::default()
            },
        ),
        (
            "constant -19 in (2.38)",
            Slips {
                constant_19: true,
                ..Slips::default()
            },
        ),
        (
            "phi dchi/dphi in mue_k",
            Slips {
                mfix_dchi: true,
                ..Slips::default()
            },
        ),
    ] {
        let (worst, at) = worst_over_table(slips);
        eprintln!("{name}: {worst:e} ({at})");
        assert!(worst > 1e3 * TOL, "{name} not seen: {worst:e} ({at})");
    }
}

/// The d chi/d phi of the transcription against a central difference of its chi.
#[test]
fn transcription_contact_value_derivative() {
    let chi = |p: f64| (2.0 - p) / (2.0 * (1.0 - p).powi(3));
    for &p in &[0.001, 0.05, 0.2, 0.35, 0.5] {
        let h = 1e-6;
        let fd = (chi(p + h) - chi(p - h)) / (2.0 * h);
        let exact = (5.0 - 2.0 * p) / (2.0 * (1.0 - p).powi(4));
        assert!(rel(fd, exact) < 1e-8, "phi {p}: {fd} vs {exact}");
    }
}

/// At e = 1 the Garzo-Dufty coefficients are Enskog's, in the first Sonine approximation,
/// written out: with eta0 = (5/16) sqrt(T/pi) and kappa0 = (15/4) eta0,
///
/// ```text
/// mu     = eta0   [ 1/chi + (16/5) phi + (64/25)(1 + 12/pi) phi^2 chi ]
/// kappa  = kappa0 [ 1/chi + (24/5) phi + (144/25)(1 + 32/(9 pi)) phi^2 chi ]
/// lambda = eta0 (256 / (5 pi)) phi^2 chi,   P = n T (1 + 4 phi chi),
/// ```
///
/// no cooling of either order and no density-gradient heat flux; the same as the Jenkins
/// closure at e = 1; and in the dilute limit mu = (5/16) sqrt(T/pi), kappa = (75/64)
/// sqrt(T/pi), the Chapman-Enskog values.
#[test]
fn elastic_limit_is_enskog() {
    for (k, &eta) in ETAS.iter().enumerate() {
        let t = TS[k];
        let n = 6.0 * eta / PI;
        let chi = (2.0 - eta) / (2.0 * (1.0 - eta).powi(3));
        let eta0 = 5.0 / 16.0 * (t / PI).sqrt();
        let kappa0 = 15.0 / 4.0 * eta0;
        let pc = eta * eta * chi;
        let mu = eta0 * (1.0 / chi + 16.0 / 5.0 * eta + 64.0 / 25.0 * (1.0 + 12.0 / PI) * pc);
        let kappa =
            kappa0 * (1.0 / chi + 24.0 / 5.0 * eta + 144.0 / 25.0 * (1.0 + 32.0 / (9.0 * PI)) * pc);
        let lambda = eta0 * 256.0 / (5.0 * PI) * pc;
        let pressure = n * t * (1.0 + 4.0 * eta * chi);
        let gd = Closure::GarzoDufty.transport(n, t, 1.0);
        for (name, got, want) in [
            ("mu", gd.mu, mu),
            ("kappa", gd.kappa, kappa),
            ("lambda", gd.lambda, lambda),
            ("pressure", gd.pressure, pressure),
        ] {
            assert!(rel(got, want) < 1e-13, "eta {eta}: {name} {got} vs {want}");
        }
        assert_eq!(
            (gd.gamma, gd.gamma_div, gd.mu_e),
            (0.0, 0.0, 0.0),
            "eta {eta}"
        );
        let jenkins = Closure::Jenkins.transport(n, t, 1.0);
        for (name, a, b) in [
            ("mu", gd.mu, jenkins.mu),
            ("kappa", gd.kappa, jenkins.kappa),
            ("lambda", gd.lambda, jenkins.lambda),
            ("pressure", gd.pressure, jenkins.pressure),
        ] {
            assert!(rel(a, b) < 1e-13, "eta {eta}: {name} {a} vs Jenkins {b}");
        }
    }
    for t in [0.4, 2.3] {
        let dilute = Closure::GarzoDufty.transport(1e-12, t, 1.0);
        assert!(rel(dilute.mu, 5.0 / (16.0 * PI.sqrt()) * t.sqrt()) < 1e-11);
        assert!(rel(dilute.kappa, 75.0 / (64.0 * PI.sqrt()) * t.sqrt()) < 1e-11);
    }
}
