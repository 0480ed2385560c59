//! The convection roll: the Stokes stream function of the mass flux, the roll's eye, sense
//! and angular velocity Omega*, its formation time and how still it has become.

use super::fields::max_speed_ratio;
use crate::discretization::balances::Model;
use crate::discretization::grid::Dir;
use ndarray::Array2;

/// Stokes stream function of the mass flux n u at the cell corners [g, f]:
/// psi = integral_0^r r' n u_z dr' along each axial face row, so that
/// n u_z = (1/r) d psi/dr and n u_r = -(1/r) d psi/dz.
///
/// While the bed settles or expands, each row carries a net vertical flux, and psi so
/// defined would not vanish at the wall. That uniform part (the row's mean flux, which
/// contributes psi_R (r / R)^2) is removed, so psi is the circulation on top of the
/// vertical compaction flow and vanishes on every boundary; in a steady state the net flux
/// is zero and nothing is removed.
pub fn stream_function(model: &Model, y: &[f64]) -> Array2<f64> {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let fl = model.fields(y);
    let mut psi = Array2::zeros((nz + 1, nr + 1));
    let rz = g.spacing(Dir::R);
    for gz in 1..nz {
        let mut acc = 0.0;
        for i in 0..nr {
            let n_face = g.interpolate(Dir::Z, gz, fl.n[g.cell(gz - 1, i)], fl.n[g.cell(gz, i)]);
            acc += g.r_centre(i) * rz.width(i) * n_face * fl.u.z[g.face(Dir::Z, gz, i)];
            psi[[gz, i + 1]] = acc;
        }
        for f in 1..=nr {
            psi[[gz, f]] -= acc * (g.r_face(f) / g.radius).powi(2);
        }
    }
    psi
}

/// The convection roll: where the stream function peaks, which way it turns, and how fast.
#[derive(Clone, Copy, Debug)]
pub struct Roll {
    /// Eye position (r*, z*): the extremum of the stream function, located to sub-cell
    /// accuracy as the peak of its bicubic interpolant around the extreme corner.
    pub eye_r: f64,
    pub eye_z: f64,
    /// The stream function at the extreme corner; positive for up at the axis and down at
    /// the wall.
    pub psi: f64,
    /// Angular velocity Omega* of the roll at the eye: half the azimuthal vorticity
    /// du_r/dz - du_z/dr, bicubically interpolated from the corners; positive for the usual
    /// roll.
    pub omega: f64,
    /// max |u| / sqrt(T) over the grid.
    pub max_speed_ratio: f64,
}

/// Below this max |u| / sqrt(T) a state counts as at rest (the steady residual leaves
/// velocities of this order in a resting column).
pub const AT_REST: f64 = 1e-6;

impl Roll {
    /// "up at the axis, down at the wall", the reverse, or no flow.
    pub fn direction(&self) -> &'static str {
        if self.max_speed_ratio < AT_REST {
            "none (the bed is at rest)"
        } else if self.psi > 0.0 {
            "up at the axis, down at the sidewall"
        } else if self.psi < 0.0 {
            "down at the axis, up at the sidewall"
        } else {
            "no flow"
        }
    }
}

/// Lagrange interpolation weights at `x` on the `len` unit-spaced nodes `x0, x0 + 1, ...`.
fn lagrange_weights(x: f64, x0: usize, len: usize) -> [f64; 4] {
    let mut w = [0.0; 4];
    for (i, wi) in w.iter_mut().enumerate().take(len) {
        let xi = (x0 + i) as f64;
        *wi = (0..len)
            .filter(|&k| k != i)
            .map(|k| (x - (x0 + k) as f64) / (xi - (x0 + k) as f64))
            .product();
    }
    w
}

/// First node and number of nodes of the local cubic stencil around `x` on `n` nodes
/// (fewer than four nodes: all of them).
fn stencil(x: f64, n: usize) -> (usize, usize) {
    let len = n.min(4);
    let first = (x.floor() as isize - 1).clamp(0, (n - len) as isize) as usize;
    (first, len)
}

/// A corner field [g, f] at fractional corner indices (fr along r, fz along z): local
/// bicubic (tensor-product cubic Lagrange on the 4 x 4 nearest corners), fourth-order
/// accurate for a smooth field.
pub fn interpolate_corners(a: &Array2<f64>, fr: f64, fz: f64) -> f64 {
    let (nz1, nr1) = a.dim();
    interpolate_with(a, &Node::new(fr, nr1), &Node::new(fz, nz1))
}

/// A place along one direction of the corner grid and its cubic stencil's weights.
#[derive(Clone, Copy)]
struct Node {
    x: f64,
    first: usize,
    len: usize,
    weights: [f64; 4],
}

impl Node {
    fn new(x: f64, n: usize) -> Self {
        let (first, len) = stencil(x, n);
        Self {
            x,
            first,
            len,
            weights: lagrange_weights(x, first, len),
        }
    }
}

/// [`interpolate_corners`] with the weights of both directions given.
fn interpolate_with(a: &Array2<f64>, r: &Node, z: &Node) -> f64 {
    let mut v = 0.0;
    for (b, wzb) in z.weights.iter().enumerate().take(z.len) {
        for (c, wrc) in r.weights.iter().enumerate().take(r.len) {
            v += wzb * wrc * a[[z.first + b, r.first + c]];
        }
    }
    v
}

/// Where `sign * a` peaks near the corner (gz, f), in fractional corner indices: a search
/// on the bicubic interpolant over the two cells around the corner (17 x 17 samples), then
/// successive zooms (9 x 9 samples, each window as wide as the last spacing) to ~1e-6 of a
/// cell. The weights of a zoom's sample rows and columns are computed once each, not at
/// each of its samples (the same values: the eye search was half of a series row's cost).
pub(super) fn peak_of_interpolant(a: &Array2<f64>, gz: usize, f: usize, sign: f64) -> (f64, f64) {
    let (nz1, nr1) = a.dim();
    let (r_max, z_max) = ((nr1 - 1) as f64, (nz1 - 1) as f64);
    let (mut cr, mut cz, mut half) = (f as f64, gz as f64, 1.0);
    let mut samples = 16;
    while half > 1e-6 {
        let mut best = (f64::NEG_INFINITY, cr, cz);
        let step = 2.0 * half / samples as f64;
        let nodes = |c: f64, max: f64, n: usize| -> Vec<Node> {
            (0..=samples)
                .map(|p| Node::new((c - half + step * p as f64).clamp(0.0, max), n))
                .collect()
        };
        let (rs, zs) = (nodes(cr, r_max, nr1), nodes(cz, z_max, nz1));
        for r in &rs {
            for z in &zs {
                let v = sign * interpolate_with(a, r, z);
                if v > best.0 {
                    best = (v, r.x, z.x);
                }
            }
        }
        (cr, cz) = (best.1, best.2);
        half = step;
        samples = 8;
    }
    (cr, cz)
}

/// Azimuthal vorticity du_r/dz - du_z/dr at the interior corners [g, f] (zero on the
/// boundary corners, where free slip and symmetry make the shear vanish).
pub fn vorticity(model: &Model, y: &[f64]) -> Array2<f64> {
    let g = &model.grid;
    let (nr, nz) = (g.nr, g.nz);
    let u = model.fields(y).u;
    let mut w = Array2::zeros((nz + 1, nr + 1));
    for gz in 1..nz {
        for f in 1..nr {
            // du_r/dz and du_z/dr: each component differenced across the other direction
            let [a, b] = Dir::BOTH.map(|d| {
                let t = d.other();
                let (jd, id) = t.down(gz, f);
                (u[d][g.face(d, gz, f)] - u[d][g.face(d, jd, id)]) / g.gap(t, t.along(gz, f))
            });
            w[[gz, f]] = a - b;
        }
    }
    w
}

pub fn roll(model: &Model, y: &[f64]) -> Roll {
    let g = &model.grid;
    let psi = stream_function(model, y);
    let mut best = (0usize, 0usize, 0.0f64);
    for gz in 1..g.nz {
        for f in 1..g.nr {
            let v = psi[[gz, f]];
            if v.abs() > best.2.abs() {
                best = (gz, f, v);
            }
        }
    }
    let (gz, f, v) = best;
    let max_speed_ratio = max_speed_ratio(model, y);
    if v == 0.0 || max_speed_ratio < AT_REST {
        return Roll {
            eye_r: 0.0,
            eye_z: 0.0,
            psi: v,
            omega: 0.0,
            max_speed_ratio,
        };
    }
    // sub-cell: the peak of the bicubic interpolant of psi (boundary corners hold psi = 0)
    let (fr, fz) = peak_of_interpolant(&psi, gz, f, v.signum());
    // fractional corner indices to coordinates, on the grid's own mapping
    let eye_r = g.spacing(Dir::R).position(fr);
    let eye_z = g.spacing(Dir::Z).position(fz);
    // the corner vorticity (zero on the boundary: free slip and symmetry), interpolated
    // the same way
    let vort = interpolate_corners(&vorticity(model, y), fr, fz);
    Roll {
        eye_r,
        eye_z,
        psi: v,
        omega: 0.5 * vort,
        max_speed_ratio,
    }
}

/// Fraction of the steady Omega* that defines the roll formation time.
pub const FORMATION_FRACTION: f64 = 0.9;

/// The roll formation time: when Omega*(t) first reaches [`FORMATION_FRACTION`] of its
/// steady value `steady` (same sign), interpolated linearly between the two series rows
/// that bracket the crossing. `None` when there is no roll (`steady` is zero or not
/// finite) or the series never gets there.
pub fn formation_time(time: &[f64], omega: &[f64], steady: f64) -> Option<f64> {
    if !steady.is_finite() || steady == 0.0 {
        return None;
    }
    let target = FORMATION_FRACTION;
    let frac = |w: f64| w / steady;
    let mut prev: Option<(f64, f64)> = None;
    for (&t, &w) in time.iter().zip(omega) {
        if !(t.is_finite() && w.is_finite()) {
            continue;
        }
        let x = frac(w);
        if x >= target {
            return Some(match prev {
                Some((t0, x0)) if x0 < target && x != x0 => {
                    t0 + (t - t0) * (target - x0) / (x - x0)
                }
                _ => t,
            });
        }
        prev = Some((t, x));
    }
    None
}

/// Whether a series starts with the roll already there: its first Omega* is at least half
/// of the `steady` value (a continuation from a rolling state), so that no formation time
/// is defined for it.
pub fn formed_before(omega: &[f64], steady: f64) -> bool {
    omega
        .iter()
        .find(|w| w.is_finite())
        .is_some_and(|w| w / steady >= 0.5)
}

/// How still the roll has been at the end of a run: over the last half of the simulated
/// time (rows with t >= (t_first + t_last) / 2), the largest relative deviation of Omega*
/// from its last value, with the time the window starts. For a run that stops before its
/// residual is met (the near-empty top still draining, say), a small drift says the roll
/// itself is already steady. `None` without a roll or with fewer than two rows.
pub fn roll_drift(time: &[f64], omega: &[f64]) -> Option<(f64, f64)> {
    let rows: Vec<(f64, f64)> = time
        .iter()
        .zip(omega)
        .filter(|(t, w)| t.is_finite() && w.is_finite())
        .map(|(&t, &w)| (t, w))
        .collect();
    let (&(t_first, _), &(t_last, w_last)) = (rows.first()?, rows.last()?);
    if rows.len() < 2 || w_last == 0.0 || t_last <= t_first {
        return None;
    }
    let from = 0.5 * (t_first + t_last);
    let drift = rows
        .iter()
        .filter(|(t, _)| *t >= from)
        .map(|(_, w)| ((w - w_last) / w_last).abs())
        .fold(0.0, f64::max);
    Some((from, drift))
}
