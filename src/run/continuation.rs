//! The quiescent elastic-wall column by continuation: the steady column solved directly
//! (Newton's method with the mass constraint, [`solve_steady`]) along a path of columns
//! from one the time march from rest reaches to the case's own, for a start where the
//! march from rest fails (issue #11: dense, lossy or weakly driven Garzo-Dufty beds).
//!
//! Routes, tried in this order until one arrives:
//!
//! - the closure homotopy (Garzo-Dufty cases): the coefficients (1 - s) Jenkins + s
//!   Garzo-Dufty ([`Model::with_closure_blend`]), s from 0 (the Jenkins column, marched
//!   from rest) to 1 (the case's closure itself);
//! - continuation in the restitutions: e and eb together from a nearly elastic bed
//!   ([`NEARLY_ELASTIC`], marched from rest) to the case's;
//! - continuation in the particle number from a tenth of the case's (marched from rest).
//!
//! Each is natural-parameter continuation in s in [0, 1] with a secant predictor: a step
//! that Newton's method does not finish is halved, down to [`MIN_STEP`]; a step finished in
//! a few iterations lets the next one double. The near-vacuum regularization stays the
//! case's column's along every path, so the end point is the case's column model exactly.
//!
//! [`spectrum`] gives the linear stability of a steady column: the eigenvalues of the
//! Jacobian restricted to the perturbations that keep the particle number, and where the
//! rightmost mode lives.

use crate::discretization::balances::Model;
use crate::discretization::grid::Field;
use crate::discretization::jacobian::jvp;
use crate::model::closure::Closure;
use crate::run::initial::{column_model, rest};
use crate::solver::march::{Settings, Silent, integrate};
use crate::solver::newton::{NewtonOptions, solve_steady};
use crate::solver::steady::check_state;

/// The restitutions e and eb the continuation in restitution starts from.
pub const NEARLY_ELASTIC: f64 = 0.99;

/// The first step in s.
pub const FIRST_STEP: f64 = 0.125;

/// The smallest step in s before a route gives up (a fold, or no solution on the path).
pub const MIN_STEP: f64 = 1.0 / 4096.0;

/// Most Newton iterations of one continuation step.
pub const STEP_ITERATIONS: usize = 30;

/// A step finished in at most this many Newton iterations lets the next one double.
const EASY_ITERATIONS: usize = 5;

/// The steady elastic-wall column found by continuation.
#[derive(Clone, Debug)]
pub struct ColumnStart {
    /// The column state (n, T of the nz cells, u_z of the nz - 1 interior faces) on
    /// `column_model(model)`.
    pub y: Vec<f64>,
    /// How it was found, for the run's `start` attribute, e.g. "closure homotopy".
    pub route: String,
    /// The steady measure of `y` (below the settings' steady tolerance).
    pub residual: f64,
    /// Continuation steps accepted (the polish of the start included).
    pub steps: usize,
    /// Newton solves tried along the route (the failed ones included).
    pub solves: usize,
    /// The routes tried before this one, and why each failed.
    pub failed_routes: Vec<String>,
}

/// One member of a family of columns: the model and the particle number it holds.
type Member = (Model, f64);

/// A path of columns from an easy one (s = 0) to the case's (s = 1).
struct Route {
    name: String,
    family: Box<dyn Fn(f64) -> Member>,
}

fn lerp(a: f64, b: f64, s: f64) -> f64 {
    a + s * (b - a)
}

/// The routes for the column of `model` holding `particles`, in the order they are tried.
fn routes(model: &Model, particles: f64) -> Vec<Route> {
    let col = column_model(model);
    let mut out = Vec::new();
    if model.physics.closure == Closure::GarzoDufty && model.closure_blend().is_none() {
        let c = col.clone();
        out.push(Route {
            name: "closure homotopy".into(),
            family: Box::new(move |s| {
                let m = if s < 1.0 {
                    c.clone().with_closure_blend(s)
                } else {
                    c.clone()
                };
                (m, particles)
            }),
        });
    }
    let p = &col.physics;
    if p.restitution < NEARLY_ELASTIC || p.restitution_base < NEARLY_ELASTIC {
        let (e0, eb0) = (
            p.restitution.max(NEARLY_ELASTIC),
            p.restitution_base.max(NEARLY_ELASTIC),
        );
        let c = col.clone();
        out.push(Route {
            name: format!("continuation in e and eb from {NEARLY_ELASTIC}"),
            family: Box::new(move |s| {
                if s >= 1.0 {
                    return (c.clone(), particles);
                }
                let mut physics = c.physics.clone();
                physics.restitution = lerp(e0, c.physics.restitution, s);
                physics.restitution_base = lerp(eb0, c.physics.restitution_base, s);
                let mut m =
                    Model::new(c.grid.clone(), physics).with_regularization(c.regularization);
                if let Some(b) = c.closure_blend() {
                    m = m.with_closure_blend(b);
                }
                (m, particles)
            }),
        });
    }
    let c = col;
    out.push(Route {
        name: "continuation in N from N/10".into(),
        family: Box::new(move |s| (c.clone(), particles * lerp(0.1, 1.0, s))),
    });
    out
}

/// What a route's continuation did.
struct Path {
    y: Vec<f64>,
    residual: f64,
    steps: usize,
    solves: usize,
}

/// Natural-parameter continuation along `family` from the marched state `y0` of its s = 0
/// member.
fn follow(family: &dyn Fn(f64) -> Member, y0: Vec<f64>, tol: f64) -> Result<Path, String> {
    let newton = |member: &Member, guess: &[f64]| {
        let opts = NewtonOptions {
            tol,
            max_iterations: STEP_ITERATIONS,
            particles: member.1,
            // the merit with the weights of the iterate may rise where the line search's
            // frozen weights fell: judged by the iteration limit only
            min_contraction: f64::INFINITY,
            cancel: None,
        };
        solve_steady(&member.0, guess, &opts)
    };
    let mut solves = 1;
    let first = newton(&family(0.0), &y0);
    if let Some(f) = first.failure {
        return Err(format!("the start's Newton polish failed: {f}"));
    }
    let (mut s, mut y, mut residual) = (0.0, first.y, first.residual);
    let mut previous: Option<(f64, Vec<f64>)> = None;
    let (mut ds, mut steps) = (FIRST_STEP, 1);
    while s < 1.0 {
        let next = (s + ds).min(1.0);
        let member = family(next);
        // the secant predictor, where it stays physical; else the last solution
        let mut guesses = Vec::new();
        if let Some((sp, yp)) = &previous {
            let w = (next - s) / (s - sp);
            let g: Vec<f64> = y.iter().zip(yp).map(|(a, b)| a + w * (a - b)).collect();
            if check_state(&member.0, &g, 0.0).is_none() {
                guesses.push(g);
            }
        }
        guesses.push(y.clone());
        let mut done = None;
        let mut why = String::new();
        for g in &guesses {
            solves += 1;
            let out = newton(&member, g);
            match out.failure {
                None => {
                    done = Some(out);
                    break;
                }
                Some(f) => why = f,
            }
        }
        match done {
            Some(out) => {
                previous = Some((s, std::mem::replace(&mut y, out.y)));
                (s, residual) = (next, out.residual);
                steps += 1;
                if out.iterations <= EASY_ITERATIONS {
                    ds = (2.0 * ds).min(0.5);
                }
            }
            None => {
                ds *= 0.5;
                if ds < MIN_STEP {
                    return Err(format!(
                        "stalled at s = {s:.6} (no step of {:.1e} or more converged; last: {why})",
                        2.0 * ds
                    ));
                }
            }
        }
    }
    Ok(Path {
        y,
        residual,
        steps,
        solves,
    })
}

/// The steady elastic-wall column of `model`'s bed holding `particles`, on
/// `column_model(model)`, found by the first route (see the module documentation) that
/// arrives; each route's start is marched from rest with `settings`, and every Newton solve
/// on the way is held to `settings.steady_tol`. Err lists every route and why it failed.
pub fn column_by_continuation(
    model: &Model,
    particles: f64,
    settings: &Settings,
) -> Result<ColumnStart, String> {
    by_routes(model, particles, settings, None)
}

/// The names of the routes [`column_by_continuation`] tries for `model`, in order.
pub fn route_names(model: &Model) -> Vec<String> {
    routes(model, 1.0).into_iter().map(|r| r.name).collect()
}

/// [`column_by_continuation`] by the one route called `name` (one of [`route_names`]).
pub fn column_by_route(
    model: &Model,
    particles: f64,
    settings: &Settings,
    name: &str,
) -> Result<ColumnStart, String> {
    by_routes(model, particles, settings, Some(name))
}

fn by_routes(
    model: &Model,
    particles: f64,
    settings: &Settings,
    only: Option<&str>,
) -> Result<ColumnStart, String> {
    let mut failed = Vec::new();
    let chosen = routes(model, particles)
        .into_iter()
        .filter(|r| only.is_none_or(|n| n == r.name));
    for route in chosen {
        let (m0, n0) = (route.family)(0.0);
        let marched = integrate(&m0, rest(&m0, n0), 0.0, settings, &mut Silent);
        if let Some(f) = marched.failure {
            failed.push(format!("{}: its start did not converge: {f}", route.name));
            continue;
        }
        match follow(&*route.family, marched.y, settings.steady_tol) {
            Ok(path) => {
                return Ok(ColumnStart {
                    y: path.y,
                    route: route.name,
                    residual: path.residual,
                    steps: path.steps,
                    solves: path.solves,
                    failed_routes: failed,
                });
            }
            Err(e) => failed.push(format!("{}: {e}", route.name)),
        }
    }
    Err(format!(
        "no continuation reached the column: {}",
        failed.join("; ")
    ))
}

/// The linear stability of a steady state `y` of `model`.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// Every eigenvalue (re, im) of the Jacobian restricted to the perturbations that keep
    /// the particle number (the zero eigenvalue of the conservation law removed), rightmost
    /// first.
    pub eigenvalues: Vec<(f64, f64)>,
    /// Where the rightmost mode is largest relative to each unknown's scale (n and T
    /// relative, u against sqrt(T)): the field and the unknown's height.
    pub mode_field: Field,
    pub mode_height: f64,
    /// The fraction of the rightmost mode's scaled norm in n, T and the velocities.
    pub mode_split: [f64; 3],
    /// The smallest singular value of the constrained Jacobian J_F (mass row in place of the
    /// first continuity row) relative to its largest: near zero at a fold.
    pub conditioning: f64,
}

/// The Jacobian's spectrum at `y`, densely (small grids: the column).
///
/// The continuity rows sum with the cell volumes to zero, V^T J = 0, so the perturbations
/// with V . dn = 0 form an invariant subspace and J has one zero eigenvalue besides J's on
/// it. The subspace is parametrized by every unknown but n_0 (dn_0 = -sum V_i dn_i / V_0);
/// the restricted operator drops row 0.
pub fn spectrum(model: &Model, y: &[f64]) -> Result<Spectrum, String> {
    let g = &model.grid;
    let n = y.len();
    let nc = g.cells();
    let v0 = g.volume(0, 0);
    let weight = |c: usize| g.volume(c / g.nr, c % g.nr) / v0;
    // the full Jacobian, column by column
    let mut jac = faer::Mat::<f64>::zeros(n, n);
    let mut seed = vec![0.0; n];
    let mut out = vec![0.0; n];
    for k in 0..n {
        seed[k] = 1.0;
        jvp(model, y, &seed, &mut out);
        seed[k] = 0.0;
        for r in 0..n {
            jac[(r, k)] = out[r];
        }
    }
    // B: the basis of the invariant subspace, column k - 1 for unknown k >= 1; in the
    // unknowns relative to their scales (S^-1 J S, the same eigenvalues): the densities
    // span orders of magnitude, and unscaled the eigenvalues of this far from normal matrix
    // are lost to round-off
    let scales = model.scales(y);
    let mut reduced = faer::Mat::<f64>::zeros(n - 1, n - 1);
    for k in 1..n {
        for r in 1..n {
            let mut v = jac[(r, k)];
            if k < nc {
                v -= jac[(r, 0)] * weight(k);
            }
            reduced[(r - 1, k - 1)] = v * scales[k] / scales[r];
        }
    }
    let eig = reduced
        .eigen()
        .map_err(|e| format!("dense eigen decomposition failed: {e:?}"))?;
    let s = eig.S();
    let u = eig.U();
    let mut order: Vec<usize> = (0..n - 1).collect();
    order.sort_by(|&a, &b| s[b].re.total_cmp(&s[a].re));
    let eigenvalues = order.iter().map(|&k| (s[k].re, s[k].im)).collect();
    // the rightmost mode in the full unknowns, scaled
    let top = order[0];
    let mut w = vec![0.0; n];
    let mut dn0 = faer::c64::new(0.0, 0.0);
    for k in 1..n {
        let c = u[(k - 1, top)];
        if k < nc {
            dn0 -= c * (weight(k) * scales[k]);
        }
        w[k] = c.norm();
    }
    w[0] = dn0.norm() / scales[0];
    let total: f64 = w.iter().map(|x| x * x).sum();
    let mut split = [0.0; 3];
    for (k, x) in w.iter().enumerate() {
        let slot = match g.locate(k).0 {
            Field::Density => 0,
            Field::Temperature => 1,
            _ => 2,
        };
        split[slot] += x * x / total;
    }
    let k = (0..n).max_by(|&a, &b| w[a].total_cmp(&w[b])).unwrap_or(0);
    let (field, a, _) = g.locate(k);
    let height = match field {
        Field::Density | Field::Temperature => g.z_centre(a),
        _ => g.z_face(a),
    };
    // the constrained Jacobian's conditioning
    let mut jf = jac.clone();
    for c in 0..n {
        jf[(0, c)] = if c < nc { weight(c) } else { 0.0 };
    }
    for r in 0..n {
        for c in 0..n {
            jf[(r, c)] *= scales[c] / if r == 0 { scales[0] } else { scales[r] };
        }
    }
    let sv = jf
        .singular_values()
        .map_err(|e| format!("singular values failed: {e:?}"))?;
    let conditioning = sv[sv.len() - 1] / sv[0];
    Ok(Spectrum {
        eigenvalues,
        mode_field: field,
        mode_height: height,
        mode_split: split,
        conditioning,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::case::Case;
    use crate::run::initial::solve_column;
    use crate::run::{model_of, settings};

    /// The paper's Fig. 9 case file with a bed's (N, R*, L*, e, eb, ew, Vb*), Garzo-Dufty.
    fn case(b: [f64; 7]) -> Case {
        let mut sets = crate::model::case::bed_overrides(b);
        sets.push("model.closure=\"garzo-dufty\"".into());
        sets.push("run.error_estimate=false".into());
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper-vb1.14.toml");
        Case::load(&path, &sets).expect("case")
    }

    /// The largest difference of two states relative to the unknowns' scales.
    fn scaled_difference(model: &Model, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(model.scales(a))
            .map(|((x, y), s)| ((x - y) / s).abs())
            .fold(0.0, f64::max)
    }

    /// Where the march from rest reaches the column (the Fig. 9 bed with Garzo-Dufty), the
    /// continuation (the closure homotopy from the Jenkins column) finds the same state,
    /// and the spectrum there: stable, the conservation law's zero eigenvalue removed.
    #[test]
    fn continuation_finds_the_marched_column() {
        let c = case([700.0, 14.5, 30.0, 0.91, 0.91, 0.68, 1.14]);
        let (model, set) = (model_of(&c), settings(&c));
        let marched = solve_column(&model, 700.0, &set, &mut Silent);
        assert!(marched.converged(), "{:?}", marched.failure);
        let found = column_by_continuation(&model, 700.0, &set).expect("continuation");
        assert_eq!(found.route, "closure homotopy");
        assert!(found.failed_routes.is_empty());
        let col = column_model(&model);
        let d = scaled_difference(&col, &marched.y, &found.y);
        assert!(d < 1e-6, "scaled difference {d:e}");
        let sp = spectrum(&col, &found.y).expect("spectrum");
        assert_eq!(sp.eigenvalues.len(), found.y.len() - 1);
        let (re, _) = sp.eigenvalues[0];
        assert!(re < 0.0 && re > -1.0, "rightmost eigenvalue {re:e}");
    }

    /// Two of issue #11's Garzo-Dufty beds whose column the march from rest does not reach:
    /// the continuation returns a steady column (below the steady tolerance, by the column
    /// model's own measure) holding N to 1e-10, with a physical density everywhere.
    #[test]
    fn continuation_reaches_columns_the_march_does_not() {
        for b in [
            [300.0, 12.908, 56.513, 0.78, 0.746, 0.955, 0.607],
            [743.0, 20.247, 38.398, 0.71, 0.662, 0.698, 0.888],
        ] {
            let c = case(b);
            let (model, set) = (model_of(&c), settings(&c));
            let found = column_by_continuation(&model, b[0], &set).expect("continuation");
            let col = column_model(&model);
            let mut f = vec![0.0; found.y.len()];
            col.rhs(&found.y, &mut f);
            let residual = col.scaled_residual(&found.y, &f);
            assert!(residual < set.steady_tol, "{b:?}: residual {residual:e}");
            let n = col.particles(&found.y);
            assert!(((n - b[0]) / b[0]).abs() < 1e-10, "{b:?}: N = {n}");
            assert!(check_state(&col, &found.y, 0.0).is_none(), "{b:?}");
            assert!(
                found.route.starts_with("continuation in e"),
                "{}",
                found.route
            );
        }
    }

    /// The closure homotopy's ends are the two closures.
    #[test]
    fn blend_ends_are_the_closures() {
        use crate::model::closure::blended_transport;
        for (n, t) in [(1e-6, 0.7), (0.3, 1.9), (1.0, 0.4)] {
            let j = Closure::Jenkins.transport(n, t, 0.8);
            let g = Closure::GarzoDufty.transport(n, t, 0.8);
            let (a, b) = (
                blended_transport(n, t, 0.8, 0.0, 1.0),
                blended_transport(n, t, 0.8, 1.0, 1.0),
            );
            assert_eq!(
                (a.kappa, a.mu, a.gamma, a.mu_e),
                (j.kappa, j.mu, j.gamma, j.mu_e)
            );
            assert_eq!(
                (b.kappa, b.mu, b.gamma, b.mu_e),
                (g.kappa, g.mu, g.gamma, g.mu_e)
            );
        }
    }
}
