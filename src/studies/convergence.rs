//! Grid and tolerance convergence of a case: run it on a sequence of grids (each twice as
//! fine as the one before) and at several integrator tolerances, and report the cost and
//! the error of every answer against the Richardson-extrapolated one.
//!
//! Scalars (eye position, Omega*, max |u| / sqrt(T)) are extrapolated from the two finest
//! grids with the order observed on the three finest (or 2, the discretization's order, if
//! fewer grids or an unclear order). Fields (eta, T) are compared on each grid's cells
//! with the finest two grids restricted to it (volume averages of the nested finer cells),
//! extrapolated with order 2.
//!
//! A stretched case (`grid.r_ratio`, `grid.z_ratio`) is studied on grids of its own
//! mapping: each grid's ratios are those the case's mapping has on that many cells
//! ([`Spacing::ratio_on`]), so that the grids are nested, each cell of one the union of
//! four of the next, as on uniform grids.
//!
//! [`Spacing::ratio_on`]: crate::discretization::spacing::Spacing::ratio_on

use crate::diagnostics::estimate::{ORDER, richardson};
use crate::diagnostics::{max_speed_ratio, roll};
use crate::discretization::balances::Model;
use crate::discretization::colouring::serial_jacobians;
use crate::discretization::grid::Dir;
use crate::discretization::spacing::Spacing;
use crate::model::case::Case;
use crate::run::{initial_state, model_of, settings};
use crate::solver::march::{Silent, integrate};
use anyhow::{Result, bail};
use rayon::prelude::*;
use std::fmt::Write;
use std::time::Instant;

/// One run of the study.
#[derive(Clone, Debug)]
pub struct GridRun {
    pub nr: usize,
    pub nz: usize,
    /// The grid's ratios (1, 1: uniform).
    pub r_ratio: f64,
    pub z_ratio: f64,
    pub rtol: f64,
    pub unknowns: usize,
    pub converged: bool,
    pub steps: usize,
    pub jacobians: usize,
    pub factorizations: usize,
    pub wall_seconds: f64,
    /// Peak heap of the run in MiB (NaN when the counting allocator is not installed).
    pub peak_heap_mib: f64,
    pub eye_r: f64,
    pub eye_z: f64,
    pub omega: f64,
    pub max_speed: f64,
    /// Cell-centred eta and T, [j * nr + i].
    pub eta: Vec<f64>,
    pub temperature: Vec<f64>,
    /// The cells' volumes over 2 pi, [j * nr + i].
    pub volumes: Vec<f64>,
}

impl GridRun {
    /// "10x36", with the ratios of a stretched grid: "10x36 (r 0.5, z 8)".
    pub fn label(&self) -> String {
        let grid = format!("{}x{}", self.nr, self.nz);
        if self.r_ratio == 1.0 && self.z_ratio == 1.0 {
            grid
        } else {
            format!("{grid} (r {:.3}, z {:.3})", self.r_ratio, self.z_ratio)
        }
    }
}

/// The ratios (r, z) of the case's mapping on an nr x nz grid.
fn ratios_on(case: &Case, nr: usize, nz: usize) -> (f64, f64) {
    let g = &case.grid;
    (
        Spacing::ratio_on(g.r_ratio, g.nr as usize, nr),
        Spacing::ratio_on(g.z_ratio, g.nz as usize, nz),
    )
}

fn run_grid(case: &Case, nr: usize, nz: usize, rtol: f64) -> Result<GridRun> {
    let mut sets = vec![
        format!("grid.nr={nr}"),
        format!("grid.nz={nz}"),
        format!("run.rtol={rtol}"),
        // the study is the error estimate
        "run.error_estimate=false".to_string(),
    ];
    let (r_ratio, z_ratio) = ratios_on(case, nr, nz);
    for (key, ratio) in [("grid.r_ratio", r_ratio), ("grid.z_ratio", z_ratio)] {
        if ratio != 1.0 {
            sets.push(format!("{key}={ratio:?}"));
        }
    }
    let mut table: toml::Table = toml::from_str(&case.to_toml())?;
    crate::model::case::apply_overrides(&mut table, &sets)?;
    let text = toml::to_string(&table)?;
    let case = Case::from_toml(&text, "convergence", &case.name, &[])?;
    let start = Instant::now();
    let live = crate::memory::live();
    crate::memory::reset_peak();
    let model: Model = model_of(&case);
    let (y0, t0) = initial_state(&case, &model)?;
    let out = integrate(&model, y0, t0, &settings(&case), &mut Silent);
    let wall = start.elapsed().as_secs_f64();
    let peak_heap_mib =
        crate::memory::peak_since_reset(live).map_or(f64::NAN, |b| b as f64 / (1024.0 * 1024.0));
    let r = roll(&model, &out.y);
    let g = &model.grid;
    let eta = (0..g.cells())
        .map(|c| crate::model::closure::packing(model.effective_density(out.y[c])))
        .collect();
    let temperature = out.y[g.cells()..2 * g.cells()].to_vec();
    let volumes = g.cell_positions().map(|(j, i)| g.volume(j, i)).collect();
    Ok(GridRun {
        nr,
        nz,
        r_ratio: g.spacing(Dir::R).ratio(),
        z_ratio: g.spacing(Dir::Z).ratio(),
        rtol,
        unknowns: g.unknowns(),
        converged: out.converged(),
        steps: out.steps,
        jacobians: out.profile.jacobians,
        factorizations: out.profile.factorizations,
        wall_seconds: wall,
        peak_heap_mib,
        eye_r: r.eye_r,
        eye_z: r.eye_z,
        omega: r.omega,
        max_speed: max_speed_ratio(&model, &out.y),
        eta,
        temperature,
        volumes,
    })
}

/// Volume averages of a field on a grid `factor` times finer in each direction (whose
/// cells' volumes are `volumes`), on the nr x nz cells that each hold factor^2 of them.
fn restrict(
    fine: &[f64],
    volumes: &[f64],
    nr_fine: usize,
    factor: usize,
    nr: usize,
    nz: usize,
) -> Vec<f64> {
    let mut out = vec![0.0; nr * nz];
    for j in 0..nz {
        for i in 0..nr {
            let mut s = 0.0;
            let mut w = 0.0;
            for a in 0..factor {
                for b in 0..factor {
                    let k = (j * factor + a) * nr_fine + i * factor + b;
                    s += volumes[k] * fine[k];
                    w += volumes[k];
                }
            }
            out[j * nr + i] = s / w;
        }
    }
    out
}

/// Relative L2 difference of `a` from `b`, weighted by the cells' `volumes`.
fn l2(a: &[f64], b: &[f64], volumes: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for ((x, y), v) in a.iter().zip(b).zip(volumes) {
        num += v * (x - y).powi(2);
        den += v * y.powi(2);
    }
    (num / den).sqrt()
}

/// The study's result.
pub struct Study {
    /// The grid runs first (as many as `grids`), then the tolerance runs.
    pub points: Vec<GridRun>,
    pub grids: usize,
    /// Extrapolated eye_r, eye_z, omega, max_speed and the order used for each.
    pub exact: [f64; 4],
    pub order: [f64; 4],
    /// Per grid point (same order as `points`), errors of the scalars and of eta, T.
    pub errors: Vec<[f64; 6]>,
}

fn scalars(p: &GridRun) -> [f64; 4] {
    [p.eye_r, p.eye_z, p.omega, p.max_speed]
}

/// Check that `grids` can make a study: at least two, each twice as fine as the one before.
pub fn check_grids(grids: &[(usize, usize)]) -> Result<()> {
    if grids.len() < 2 {
        bail!("--grids: at least two grids are needed for an error estimate");
    }
    for w in grids.windows(2) {
        if w[1].0 != 2 * w[0].0 || w[1].1 != 2 * w[0].1 {
            bail!(
                "--grids: each grid must be twice as fine as the one before ({}x{} then {}x{})",
                w[0].0,
                w[0].1,
                w[1].0,
                w[1].1
            );
        }
    }
    Ok(())
}

/// Run the grids (at the case's rtol) and the tolerances (at the finest grid but one).
pub fn study(case: &Case, grids: &[(usize, usize)], rtols: &[f64], jobs: usize) -> Result<Study> {
    check_grids(grids)?;
    let base = grids[grids.len().saturating_sub(2)];
    let mut specs: Vec<(usize, usize, f64)> =
        grids.iter().map(|&(r, z)| (r, z, case.run.rtol)).collect();
    specs.extend(rtols.iter().map(|&t| (base.0, base.1, t)));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()?;
    let points: Vec<GridRun> = pool.install(|| {
        specs
            .par_iter()
            // each on a fresh thread, so that every run's peak heap includes the per-thread
            // buffers (e.g. the 16 MiB matrix-multiply pages) a run in its own process has
            .map(|&(r, z, t)| {
                std::thread::scope(|s| {
                    // runs that share the machine assemble their Jacobians serially
                    s.spawn(|| match jobs {
                        0 | 1 => run_grid(case, r, z, t),
                        _ => serial_jacobians(|| run_grid(case, r, z, t)),
                    })
                    .join()
                    .unwrap_or_else(|_| bail!("the {r}x{z} run panicked"))
                })
            })
            .collect::<Result<Vec<_>>>()
    })?;
    let ng = grids.len();
    let (f1, f2) = (scalars(&points[ng - 1]), scalars(&points[ng - 2]));
    let mut exact = [0.0; 4];
    let mut order = [ORDER; 4];
    for q in 0..4 {
        if ng >= 3 {
            let f3 = scalars(&points[ng - 3])[q];
            let ratio = (f3 - f2[q]) / (f2[q] - f1[q]);
            if ratio.is_finite() && ratio > 1.0 {
                order[q] = ratio.log2().clamp(0.5, 4.0);
            }
        }
        exact[q] = richardson(f1[q], f2[q], order[q]);
    }
    let (fine, medium) = (&points[ng - 1], &points[ng - 2]);
    let errors = points
        .iter()
        .map(|p| {
            let mut e = [0.0; 6];
            for q in 0..4 {
                e[q] = ((scalars(p)[q] - exact[q]) / exact[q]).abs();
            }
            for (k, (pf, mf, pp)) in [
                (&fine.eta, &medium.eta, &p.eta),
                (&fine.temperature, &medium.temperature, &p.temperature),
            ]
            .into_iter()
            .enumerate()
            {
                if p.nr > fine.nr || fine.nr % p.nr != 0 {
                    e[4 + k] = f64::NAN;
                    continue;
                }
                let (fv, mv) = (&fine.volumes, &medium.volumes);
                if p.nr == fine.nr && p.nz == fine.nz {
                    // the finest grid: its error estimate |fine - medium| / 3 on the medium cells
                    let a = restrict(pf, fv, fine.nr, 2, medium.nr, medium.nz);
                    let ext: Vec<f64> = a
                        .iter()
                        .zip(mf)
                        .map(|(&x, &y)| richardson(x, y, ORDER))
                        .collect();
                    e[4 + k] = l2(&a, &ext, mv);
                    continue;
                }
                let a = restrict(pf, fv, fine.nr, fine.nr / p.nr, p.nr, p.nz);
                let b = restrict(mf, mv, medium.nr, medium.nr / p.nr, p.nr, p.nz);
                let ext: Vec<f64> = a
                    .iter()
                    .zip(&b)
                    .map(|(&x, &y)| richardson(x, y, ORDER))
                    .collect();
                e[4 + k] = l2(pp, &ext, &p.volumes);
            }
            e
        })
        .collect();
    Ok(Study {
        points,
        grids: ng,
        exact,
        order,
        errors,
    })
}

impl Study {
    /// The work-precision diagram (PNG): relative error of the eye and Omega* against wall
    /// time, one point per grid, with the 1% line.
    pub fn work_precision_png(
        &self,
        path: &std::path::Path,
        case: &str,
    ) -> Result<(), crate::plot::PlotError> {
        let grid = &self.points[..self.grids];
        let wall: Vec<f64> = grid.iter().map(|p| p.wall_seconds).collect();
        let labels: Vec<String> = grid.iter().map(GridRun::label).collect();
        let errors: Vec<Vec<f64>> = (0..3)
            .map(|q| self.errors[..self.grids].iter().map(|e| e[q]).collect())
            .collect();
        let series = ["eye r*", "eye z*", "Ω*"]
            .iter()
            .zip(&errors)
            .map(|(label, e)| crate::plot::WorkSeries {
                label: label.to_string(),
                wall_seconds: &wall,
                error: e,
                point_labels: labels.clone(),
            })
            .collect();
        crate::plot::work_precision(
            path,
            &crate::plot::WorkPrecision {
                title: format!("{case}: error against wall time"),
                series,
                tolerance: Some(0.01),
            },
        )
    }

    /// CSV: one row per run.
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "nr,nz,rtol,unknowns,converged,steps,jacobians,lu_factorizations,wall_seconds,peak_heap_mib,eye_r,eye_z,omega,max_u_over_sqrt_t,err_eye_r,err_eye_z,err_omega,err_max_u,err_l2_eta,err_l2_T,r_ratio,z_ratio\n",
        );
        for (p, e) in self.points.iter().zip(&self.errors) {
            let _ = writeln!(
                s,
                "{},{},{:e},{},{},{},{},{},{:.4},{:.2},{:.6},{:.6},{:.6e},{:.6e},{:.3e},{:.3e},{:.3e},{:.3e},{:.3e},{:.3e},{},{}",
                p.nr,
                p.nz,
                p.rtol,
                p.unknowns,
                p.converged as u8,
                p.steps,
                p.jacobians,
                p.factorizations,
                p.wall_seconds,
                p.peak_heap_mib,
                p.eye_r,
                p.eye_z,
                p.omega,
                p.max_speed,
                e[0],
                e[1],
                e[2],
                e[3],
                e[4],
                e[5],
                p.r_ratio,
                p.z_ratio
            );
        }
        s
    }

    /// Markdown table with the extrapolated values and observed orders.
    pub fn markdown(&self, case: &str) -> String {
        let mut s = format!("# Convergence of {case}\n\n");
        let _ = writeln!(
            s,
            "Richardson-extrapolated: eye r* = {:.4}, z* = {:.4}, Omega* = {:.5}, max |u|/sqrt(T) = {:.4} (orders {:.2}, {:.2}, {:.2}, {:.2}).\n",
            self.exact[0],
            self.exact[1],
            self.exact[2],
            self.exact[3],
            self.order[0],
            self.order[1],
            self.order[2],
            self.order[3]
        );
        s.push_str("| grid | rtol | unknowns | steps | Jacobians | LUs | wall s | peak heap MiB | err eye r | err eye z | err Omega | err max u | L2 eta | L2 T |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for (p, e) in self.points.iter().zip(&self.errors) {
            let _ = writeln!(
                s,
                "| {} | {:.0e} | {} | {} | {} | {} | {:.2} | {:.1} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} |",
                p.label(),
                p.rtol,
                p.unknowns,
                p.steps,
                p.jacobians,
                p.factorizations,
                p.wall_seconds,
                p.peak_heap_mib,
                e[0],
                e[1],
                e[2],
                e[3],
                e[4],
                e[5]
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::grid::Grid;

    /// A stretched case's study grids share its mapping: on its own grid the case's ratios,
    /// on the grid half as fine those of the merged pairs of cells, so each coarse cell is
    /// four fine ones and restriction with the fine volumes keeps the integral.
    #[test]
    fn study_grids_of_a_stretched_case_are_nested() {
        let text = std::fs::read_to_string("cases/paper-vb1.14.toml").unwrap();
        let sets = [
            "grid.nr=8".to_string(),
            "grid.nz=30".to_string(),
            "grid.r_ratio=0.5".to_string(),
            "grid.z_ratio=8".to_string(),
        ];
        let case = Case::from_toml(&text, "t", "t", &sets).unwrap();
        assert_eq!(ratios_on(&case, 8, 30), (0.5, 8.0));
        let fine = Grid::for_case(&case);
        let merged = fine.coarsened();
        let (r4, z15) = ratios_on(&case, 4, 15);
        let coarse = Grid::stretched(4, 15, case.bed.radius, case.bed.height, r4, z15);
        for d in [Dir::R, Dir::Z] {
            let (a, b) = (coarse.spacing(d).faces(), merged.spacing(d).faces());
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12), "{d:?}");
        }
        let volumes: Vec<f64> = fine
            .cell_positions()
            .map(|(j, i)| fine.volume(j, i))
            .collect();
        let field: Vec<f64> = (0..volumes.len())
            .map(|k| (k as f64 * 0.37).sin())
            .collect();
        let restricted = restrict(&field, &volumes, 8, 2, 4, 15);
        let total = |f: &[f64], v: &[f64]| f.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        let coarse_volumes: Vec<f64> = coarse
            .cell_positions()
            .map(|(j, i)| coarse.volume(j, i))
            .collect();
        let (a, b) = (total(&field, &volumes), total(&restricted, &coarse_volumes));
        assert!(
            (a - b).abs() < 1e-12 * volumes.iter().sum::<f64>(),
            "{a} {b}"
        );
    }
}
