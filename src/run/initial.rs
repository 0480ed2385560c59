//! Initial states: the isothermal barometric state at rest, and the quiescent elastic-wall
//! column (the ew = 1 steady state of the same case, solved on a single radial cell).

use crate::discretization::balances::Model;
use crate::discretization::grid::{Dir, Grid};
use crate::model::boundary::base_flux_in;
use crate::model::case::RANDOM_CLOSE_PACKING;
use crate::model::closure::packing;
use crate::solver::march::{Observer, Outcome, Settings, integrate};
use std::f64::consts::PI;

/// The root of `f` in [a, b], where f(a) and f(b) have opposite signs, by regula falsi
/// with the Illinois modification: bracketing like bisection, but superlinear, so ~10
/// evaluations instead of bisection's 40 for the same 1e-12 in x.
#[cfg(test)]
fn bracketed_root(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (fa, fb) = (f(a), f(b));
    root_between(f, (a, fa), (b, fb))
}

/// [`bracketed_root`] with f already evaluated at the ends of the bracket.
fn root_between(
    f: impl Fn(f64) -> f64,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
) -> f64 {
    let mut side = 0;
    for _ in 0..100 {
        if (b - a).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs())) {
            break;
        }
        let c = (a * fb - b * fa) / (fb - fa);
        // fall back to bisection if the secant leaves the bracket (round-off)
        let c = if c > a.min(b) && c < a.max(b) {
            c
        } else {
            0.5 * (a + b)
        };
        let fc = f(c);
        if fc == 0.0 {
            return c;
        }
        if (fc > 0.0) == (fb > 0.0) {
            (b, fb) = (c, fc);
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            (a, fa) = (c, fc);
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (a + b)
}

/// d(eta Z)/d eta = Z + eta dZ/deta for the equation of state (2.39) with the
/// Carnahan-Starling contact value (2.13), Z = 1 + 2 (1 + e) eta g0: in closed form
/// 1 + (1 + e) eta (4 - eta) / (1 - eta)^4, one division where the compressibility and a
/// difference quotient of it took three (the isothermal column's slope is evaluated some
/// 500,000 times per start).
fn column_stiffness(eta: f64, e: f64) -> f64 {
    let one_m2 = (1.0 - eta) * (1.0 - eta);
    1.0 + (1.0 + e) * eta * (4.0 - eta) / (one_m2 * one_m2)
}

/// The isothermal hydrostatic column at temperature `t`: n(z) on `z` (increasing), from
/// d(n T Z(eta))/dz = -n with the equation of state (2.39), base density chosen so that
/// the column holds `per_area` particles per unit base area (trapezoidal rule on a fine
/// sub-grid, RK4 in z).
///
/// `hint`, a base density near the one sought (that of a nearby temperature), narrows the
/// search for it: the bracket is grown from a tenth of an e-fold around ln `hint` until it
/// holds the root.
fn isothermal_column(
    t: f64,
    e: f64,
    height: f64,
    per_area: f64,
    z: &[f64],
    hint: Option<f64>,
) -> (f64, Vec<f64>) {
    // d ln n / dz = -1 / (T (Z + eta dZ/deta)) ([`column_stiffness`])
    let slope = |n: f64| -1.0 / (t * column_stiffness(packing(n), e));
    let steps = 400;
    let dz = height / steps as f64;
    let profile = |n0: f64| -> Vec<f64> {
        let mut out = Vec::with_capacity(steps + 1);
        let mut ln = n0.ln();
        out.push(n0);
        for _ in 0..steps {
            let f = |l: f64| slope(l.exp());
            let k1 = f(ln);
            let k2 = f(ln + 0.5 * dz * k1);
            let k3 = f(ln + 0.5 * dz * k2);
            let k4 = f(ln + dz * k3);
            ln += dz / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            out.push(ln.exp());
        }
        out
    };
    let mass = |p: &[f64]| dz * (p.iter().sum::<f64>() - 0.5 * (p[0] + p[steps]));
    // ln n0 between a dilute base and random close packing; at either end of the bracket
    // when the column holds too little or too much there
    let (lo, hi) = (
        (per_area / height * 1e-3).ln(),
        (RANDOM_CLOSE_PACKING * 6.0 / PI).ln(),
    );
    let excess = |x: f64| mass(&profile(x.exp())) - per_area;
    // the bracket: from a tenth of an e-fold around the hint, four times wider until the
    // excess changes sign or the bracket reaches the ends
    let (mut a, mut b) = match hint {
        Some(h) if h > 0.0 => {
            let h = h.ln().clamp(lo, hi);
            ((h - 0.05).max(lo), (h + 0.05).min(hi))
        }
        _ => (lo, hi),
    };
    let (mut fa, mut fb) = (excess(a), excess(b));
    while fb < 0.0 && b < hi || fa > 0.0 && a > lo {
        let w = 4.0 * (b - a);
        if fb < 0.0 {
            (a, fa) = (b, fb);
            b = (b + w).min(hi);
            fb = excess(b);
        } else {
            (b, fb) = (a, fa);
            a = (a - w).max(lo);
            fa = excess(a);
        }
    }
    // b = hi where even a packed base holds too little, a = lo where a dilute one holds too
    // much
    let ln_n0 = if fb <= 0.0 {
        b
    } else if fa >= 0.0 {
        a
    } else {
        root_between(excess, (a, fa), (b, fb))
    };
    let p = profile(ln_n0.exp());
    // interpolate ln n, floored at the smallest positive double: in a cold column n
    // underflows to 0 above the base, and ln 0 = -inf would make the interpolation 0 * inf
    let ln_p: Vec<f64> = p.iter().map(|&n| n.max(f64::MIN_POSITIVE).ln()).collect();
    let values = z
        .iter()
        .map(|&zz| {
            let x = (zz / dz).clamp(0.0, steps as f64);
            let k = (x.floor() as usize).min(steps - 1);
            let w = x - k as f64;
            (ln_p[k] * (1.0 - w) + ln_p[k + 1] * w).exp()
        })
        .collect();
    (p[0], values)
}

/// The isothermal temperature at which the base's energy input balances the collisional
/// cooling of the isothermal hydrostatic column (both from the case's closure), found in
/// ln T by a bracketing root finder; None when no balance exists (e = eb = 1: nothing dissipates).
fn balanced_temperature(model: &Model, per_area: f64) -> Option<f64> {
    let p = &model.physics;
    let g = &model.grid;
    let z: Vec<f64> = (0..g.nz).map(|j| g.z_centre(j)).collect();
    // each column's base density is the hint for the next
    let last_base = std::cell::Cell::new(None);
    let imbalance = |t: f64| {
        let (n_base, n) =
            isothermal_column(t, p.restitution, g.height, per_area, &z, last_base.get());
        last_base.set(Some(n_base));
        let input = base_flux_in(
            n_base,
            t,
            p.vb,
            p.restitution_base,
            p.base_flux_factor(),
            p.wall_contact,
        );
        let gamma: Vec<f64> = n.iter().map(|&n| p.closure_transport(n, t).gamma).collect();
        let cooling = g.spacing(Dir::Z).integrate(&gamma);
        input - cooling
    };
    let vb2 = p.vb * p.vb;
    let (lo, hi) = ((1e-4 * vb2).ln(), (1e4 * vb2).ln());
    let (at_lo, at_hi) = (imbalance(lo.exp()), imbalance(hi.exp()));
    if at_lo <= 0.0 || at_hi >= 0.0 {
        return None;
    }
    Some(root_between(|x| imbalance(x.exp()), (lo, at_lo), (hi, at_hi)).exp())
}

/// The start at rest: the isothermal hydrostatic column (dense equation of state) at the
/// temperature that balances the base's energy input against the bed's collisional cooling,
/// scaled so that the grid holds exactly `particles`. Starting from an energy balance avoids
/// the violent collapse (and the vacuum it opens) of a bed started too hot, and the dense
/// equation of state keeps the base below random close packing. Where no balance exists
/// (nothing dissipates), T = 2 Vb^2.
pub fn rest(model: &Model, particles: f64) -> Vec<f64> {
    let g = &model.grid;
    let per_area = particles / (PI * g.radius * g.radius);
    let t0 = balanced_temperature(model, per_area).unwrap_or(2.0 * model.physics.vb.powi(2));
    let z: Vec<f64> = (0..g.nz).map(|j| g.z_centre(j)).collect();
    let (_, column) =
        isothermal_column(t0, model.physics.restitution, g.height, per_area, &z, None);
    let mut y = vec![0.0; g.unknowns()];
    for j in 0..g.nz {
        for i in 0..g.nr {
            y[g.n_index(j, i)] = column[j];
            y[g.t_index(j, i)] = t0;
        }
    }
    let scale = particles / model.particles(&y);
    for v in &mut y[..g.cells()] {
        *v *= scale;
    }
    y
}

/// The same model on one radial cell with an elastic sidewall: the quiescent column.
pub fn column_model(model: &Model) -> Model {
    let mut physics = model.physics.clone();
    physics.restitution_wall = 1.0;
    Model::new(model.grid.column(), physics).with_regularization(model.regularization)
}

/// Copy a one-cell-wide column state (n, T, u_z) onto every radial cell of `grid`:
/// a radially uniform state, u_r = 0.
pub fn broadcast_column(column: &[f64], grid: &Grid) -> Vec<f64> {
    let nz = grid.nz;
    let mut y = vec![0.0; grid.unknowns()];
    for j in 0..nz {
        for i in 0..grid.nr {
            y[grid.n_index(j, i)] = column[j];
            y[grid.t_index(j, i)] = column[nz + j];
        }
    }
    if column.len() == 3 * nz - 1 {
        for gz in 1..nz {
            for i in 0..grid.nr {
                y[grid.u_z_face_index(gz, i)] = column[2 * nz + gz - 1];
            }
        }
    }
    y
}

/// The column (n, T, u_z of one radial cell) of a radially uniform state, or None when the
/// state is not exactly uniform in r and free of radial flow.
pub fn uniform_column(y: &[f64], grid: &Grid) -> Option<Vec<f64>> {
    let nz = grid.nz;
    let mut col = vec![0.0; 3 * nz - 1];
    for j in 0..nz {
        col[j] = y[grid.n_index(j, 0)];
        col[nz + j] = y[grid.t_index(j, 0)];
        for i in 1..grid.nr {
            if y[grid.n_index(j, i)] != col[j] || y[grid.t_index(j, i)] != col[nz + j] {
                return None;
            }
        }
        if (1..grid.nr).any(|f| y[grid.u_r_face_index(j, f)] != 0.0) {
            return None;
        }
    }
    for gz in 1..nz {
        col[2 * nz + gz - 1] = y[grid.u_z_face_index(gz, 0)];
        if (1..grid.nr).any(|i| y[grid.u_z_face_index(gz, i)] != col[2 * nz + gz - 1]) {
            return None;
        }
    }
    Some(col)
}

/// Solve the elastic-wall column of `model` to steady state from rest.
pub fn solve_column(
    model: &Model,
    particles: f64,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Outcome {
    let col = column_model(model);
    let y0 = rest(&col, particles);
    integrate(&col, y0, 0.0, settings, observer)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::model::closure::compressibility;

    /// The closed form against a difference quotient of the closure's own compressibility.
    #[test]
    fn column_stiffness_is_the_derivative_of_eta_z() {
        for e in [0.5, 0.91, 1.0] {
            for eta in [0.0, 1e-4, 0.05, 0.2, 0.4, 0.6] {
                let h = 1e-6;
                let eta_z = |x: f64| x * compressibility(x, e);
                let quotient = (eta_z(eta + h) - eta_z(eta - h)) / (2.0 * h);
                let exact = column_stiffness(eta, e);
                assert!(
                    (exact - quotient).abs() < 1e-7 * exact,
                    "e {e}, eta {eta}: {exact} against {quotient}"
                );
            }
        }
    }

    /// The column holds the particles asked for and is in hydrostatic balance, and a hint,
    /// near or far, above or below, finds the same base density; at the ends a column that
    /// cannot hold them sits at the end of the bracket.
    #[test]
    fn isothermal_column_holds_its_particles_whatever_the_hint() {
        let (t, e, height) = (1.3, 0.91, 30.0);
        let z: Vec<f64> = (0..300).map(|j| (j as f64 + 0.5) * 0.1).collect();
        for per_area in [0.5, 5.0, 15.0] {
            let (base, n) = isothermal_column(t, e, height, per_area, &z, None);
            // mass by the midpoint rule on z (0.1 cells)
            let mass: f64 = n.iter().sum::<f64>() * 0.1;
            assert!((mass / per_area - 1.0).abs() < 2e-3, "{per_area}: {mass}");
            // d(n T Z)/dz = -n between neighbouring centres (to the O(dz^2) of the quotient)
            for j in 1..z.len() {
                let p = |n: f64| n * t * compressibility(packing(n), e);
                let lhs = (p(n[j]) - p(n[j - 1])) / 0.1;
                let rhs = -0.5 * (n[j] + n[j - 1]);
                assert!(
                    (lhs - rhs).abs() < 5e-3 * n[j - 1],
                    "{per_area} z {}: {lhs} {rhs}",
                    z[j]
                );
            }
            for hint in [base * 1e-6, base * 0.3, base * 0.999, base * 3.0, 1.2] {
                let (b, m) = isothermal_column(t, e, height, per_area, &z, Some(hint));
                assert!(
                    (b / base - 1.0).abs() < 1e-10,
                    "{per_area} hint {hint}: {b} {base}"
                );
                assert!((m[100] / n[100] - 1.0).abs() < 1e-9);
            }
        }
        // more than a packed column holds: the base at random close packing, with or without
        // a hint
        let packed = RANDOM_CLOSE_PACKING * 6.0 / PI;
        for hint in [None, Some(1e-3), Some(1.0)] {
            let (b, _) = isothermal_column(0.01, e, height, 1e3, &z, hint);
            assert!((b / packed - 1.0).abs() < 1e-12, "{hint:?}: {b}");
        }
    }

    #[test]
    fn bracketed_root_finds_roots_to_round_off() {
        let r = bracketed_root(|x| x.powi(3) - 2.0, 0.0, 5.0);
        assert!((r - 2f64.cbrt()).abs() < 1e-11, "{r}");
        // a steep, badly scaled function
        let r = bracketed_root(|x| (x - 0.3).exp() - 1.0, -20.0, 3.0);
        assert!((r - 0.3).abs() < 1e-11, "{r}");
        // a decreasing function
        let r = bracketed_root(|x| 1.0 - x, 0.0, 4.0);
        assert!((r - 1.0).abs() < 1e-11, "{r}");
    }
}
