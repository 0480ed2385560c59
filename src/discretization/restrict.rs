//! A state carried to the grid half as fine ([`Grid::coarsened`]: pairs of cells merged,
//! every other face kept), as the start of the error estimate's second solve.
//!
//! Each coarse cell holds the particles of the (up to) four fine cells it merges: its
//! density is their volume-weighted mean, its T their mass-weighted mean (the fluctuation
//! energy they hold). A coarse face is a fine face (every other one); its velocity is the
//! area-weighted mean of the fine faces it spans (two for a coarse cell merged of two,
//! one at the end of an odd count). The result is a starting point: the second solve
//! finds the coarse grid's own steady state from it.

use crate::discretization::grid::{Dir, Grid};

/// The fine cells (index ranges along `d`) that coarse cell `k` of `coarse` merges: the
/// fine cells between the fine faces that bound it.
fn fine_span(fine: &Grid, coarse: &Grid, d: Dir, k: usize) -> std::ops::Range<usize> {
    let face = |g: &Grid, f: usize| match d {
        Dir::R => g.r_face(f),
        Dir::Z => g.z_face(f),
    };
    let find = |x: f64| {
        (0..=fine.count(d))
            .min_by(|&a, &b| {
                (face(fine, a) - x)
                    .abs()
                    .total_cmp(&(face(fine, b) - x).abs())
            })
            .unwrap_or(0)
    };
    find(face(coarse, k))..find(face(coarse, k + 1))
}

/// `y` (a state of `fine`) on `coarse`, which must be `fine.coarsened()` or share its
/// faces with a subset of `fine`'s.
pub fn restrict(fine: &Grid, coarse: &Grid, y: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; coarse.unknowns()];
    let rs: Vec<_> = (0..coarse.nr)
        .map(|i| fine_span(fine, coarse, Dir::R, i))
        .collect();
    let zs: Vec<_> = (0..coarse.nz)
        .map(|j| fine_span(fine, coarse, Dir::Z, j))
        .collect();
    for (jc, z) in zs.iter().enumerate() {
        for (ic, r) in rs.iter().enumerate() {
            let (mut volume, mut mass, mut energy) = (0.0, 0.0, 0.0);
            for j in z.clone() {
                for i in r.clone() {
                    let v = fine.volume(j, i);
                    let n = y[fine.n_index(j, i)];
                    volume += v;
                    mass += n * v;
                    energy += n * v * y[fine.t_index(j, i)];
                }
            }
            out[coarse.n_index(jc, ic)] = mass / volume;
            out[coarse.t_index(jc, ic)] = if mass > 0.0 {
                energy / mass
            } else {
                // no mass to weigh by: the plain mean
                let cells = z.clone().flat_map(|j| r.clone().map(move |i| (j, i)));
                let (s, c) = cells.fold((0.0, 0.0), |(s, c), (j, i)| {
                    (s + y[fine.t_index(j, i)], c + 1.0)
                });
                s / c
            };
        }
    }
    // u_r on coarse radial face (jc, fc) = fine face r.start of coarse column fc, over the
    // fine rows of coarse row jc, weighted by their height (the face area / 2 pi r)
    for (jc, z) in zs.iter().enumerate() {
        for fc in 1..coarse.nr {
            let f = rs[fc].start;
            let (mut s, mut a) = (0.0, 0.0);
            for j in z.clone() {
                let w = fine.width(Dir::Z, j);
                s += w * y[fine.u_r_face_index(j, f)];
                a += w;
            }
            out[coarse.u_r_face_index(jc, fc)] = s / a;
        }
    }
    // u_z on coarse axial face (gc, ic) = fine face z.start of coarse row gc, over the fine
    // columns of coarse column ic, weighted by their annulus areas
    for gc in 1..coarse.nz {
        let g = zs[gc].start;
        for (ic, r) in rs.iter().enumerate() {
            let (mut s, mut a) = (0.0, 0.0);
            for i in r.clone() {
                let w = fine.r_face(i + 1).powi(2) - fine.r_face(i).powi(2);
                s += w * y[fine.u_z_face_index(g, i)];
                a += w;
            }
            out[coarse.u_z_face_index(gc, ic)] = s / a;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The particle number and the fluctuation energy (sum of n T V) are conserved, and
    /// uniform velocities are carried exactly, on uniform and stretched grids.
    #[test]
    fn the_particles_and_a_uniform_temperature_are_kept() {
        for fine in [
            Grid::new(10, 36, 14.0, 60.0),
            Grid::stretched(10, 24, 14.0, 60.0, 0.7, 4.0),
            Grid::new(6, 14, 5.0, 9.0),
        ] {
            let coarse = fine.coarsened();
            let mut y = vec![0.0; fine.unknowns()];
            for j in 0..fine.nz {
                for i in 0..fine.nr {
                    y[fine.n_index(j, i)] =
                        0.3 * (-fine.z_centre(j) / 7.0).exp() * (1.0 + 0.1 * fine.r_centre(i));
                    y[fine.t_index(j, i)] = 2.5 + 0.05 * fine.z_centre(j) - 0.1 * fine.r_centre(i);
                }
            }
            for j in 0..fine.nz {
                for f in 1..fine.nr {
                    y[fine.u_r_face_index(j, f)] = 0.01;
                }
            }
            for g in 1..fine.nz {
                for i in 0..fine.nr {
                    y[fine.u_z_face_index(g, i)] = -0.02;
                }
            }
            let c = restrict(&fine, &coarse, &y);
            let particles = |g: &Grid, y: &[f64]| -> f64 {
                g.cell_positions()
                    .map(|(j, i)| g.volume(j, i) * y[g.n_index(j, i)])
                    .sum()
            };
            let (pf, pc) = (particles(&fine, &y), particles(&coarse, &c));
            assert!((pf - pc).abs() < 1e-12 * pf, "{pf} {pc}");
            let energy = |g: &Grid, y: &[f64]| -> f64 {
                g.cell_positions()
                    .map(|(j, i)| g.volume(j, i) * y[g.n_index(j, i)] * y[g.t_index(j, i)])
                    .sum()
            };
            let (ef, ec) = (energy(&fine, &y), energy(&coarse, &c));
            assert!((ef - ec).abs() < 1e-12 * ef, "{ef} {ec}");
            let faces = &c[2 * coarse.cells()..];
            let (radial, axial) = faces.split_at(coarse.radial_faces());
            assert!(radial.iter().all(|u| (u - 0.01).abs() < 1e-14));
            assert!(axial.iter().all(|u| (u + 0.02).abs() < 1e-14));
        }
    }
}
