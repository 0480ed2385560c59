//! `vibrobed stability`: the rightmost eigenvalues of the Jacobian at a run's steady state
//! (src/solver/stability.rs), against the dense spectrum and against the decay of a
//! perturbed steady state in time.

use std::path::Path;
use std::process::Command;
use vibrobed::model::case::{Case, Finish};
use vibrobed::output::OutputFile;
use vibrobed::run::{initial, model_of, settings, state_from_fields};
use vibrobed::solver::march::{Observer, Silent, StepInfo, integrate};
use vibrobed::solver::newton::{NewtonOptions, solve_steady};
use vibrobed::solver::stability::{dense_spectrum, rightmost};

#[path = "common/run.rs"]
mod runs;

fn stability(file: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .arg("stability")
        .arg(file)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// The small Fig. 9 bed (6 x 12) to steady state, then `vibrobed stability`: stable, exit
/// 0, `/stability` readable and holding the printed eigenvalues, which are the rightmost
/// of the dense spectrum without its zero (to 1e-8); run again, it replaces `/stability`.
#[test]
fn small_fig9_bed_is_stable_and_matches_the_dense_spectrum() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("small.h5");
    runs::run_case(
        "cases/paper-vb1.14.toml",
        &file,
        &runs::sets(&["grid.nr=6", "grid.nz=12", "run.error_estimate=false"]),
    );
    let (code, stdout, stderr) = stability(&file, &["--count", "8"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains(": stable (8 rightmost"), "{stdout}");
    assert!(stdout.contains("dropped   the zero mode"), "{stdout}");
    let (code, _, _) = stability(&file, &["--count", "6"]);
    assert_eq!(code, 0);
    let h5 = hdf5::File::open(&file).unwrap();
    let g = h5.group("stability").unwrap();
    let re: Vec<f64> = g.dataset("eigenvalues_re").unwrap().read_raw().unwrap();
    let im: Vec<f64> = g.dataset("eigenvalues_im").unwrap().read_raw().unwrap();
    let z: Vec<f64> = g.dataset("mode_z").unwrap().read_raw().unwrap();
    let fields: Vec<hdf5::types::VarLenUnicode> =
        g.dataset("mode_field").unwrap().read_raw().unwrap();
    assert_eq!((re.len(), im.len(), z.len(), fields.len()), (6, 6, 6, 6));
    let stable: u8 = g.attr("stable").unwrap().read_scalar().unwrap();
    assert_eq!(stable, 1);
    assert!(
        fields
            .iter()
            .all(|f| ["density", "temperature", "u_r", "u_z"].contains(&f.as_str()))
    );
    assert!(re.iter().all(|&r| r < 0.0), "{re:?}");
    drop((g, h5));

    // the dense spectrum of the same Jacobian: its zero mode, then the same eigenvalues
    matches_dense_spectrum(&file, &re[..6], &im[..6], 1e-8);
}

/// The file's /steady state's dense spectrum (`dense_spectrum`) has its zero mode first,
/// then the eigenvalues (re, im), each to `tol` relative, beyond the dense eigensolver's
/// own round-off: a backward error of about eps ||J~|| moves a well-conditioned eigenvalue
/// by as much, which for the slowest modes of the 6 x 12 bed (|lambda| ~ 3e-4 against
/// ||J~||_1 = 5.6e4) is 2e-8 of |lambda|; ten times that, in absolute terms, is allowed.
fn matches_dense_spectrum(file: &Path, re: &[f64], im: &[f64], tol: f64) {
    let scale: f64 = hdf5::File::open(file)
        .unwrap()
        .group("stability")
        .unwrap()
        .attr("spectrum_scale")
        .unwrap()
        .read_scalar()
        .unwrap();
    let round_off = 10.0 * f64::EPSILON * scale;
    let stored = OutputFile::open(file).unwrap().last_state().unwrap();
    let case = Case::from_toml(&stored.case_toml, "dense", "dense", &[]).unwrap();
    let model = model_of(&case);
    let y = state_from_fields(&model.grid, &stored.fields);
    let mut dense = dense_spectrum(&model, &y).unwrap();
    dense.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    assert!(dense[0].norm() < 1e-9, "the zero mode: {:?}", dense[0]);
    for (k, d) in dense[1..=re.len()].iter().enumerate() {
        let err = ((re[k] - d.re).powi(2) + (im[k] - d.im).powi(2)).sqrt();
        assert!(
            err <= tol * d.norm() + round_off,
            "{k}: {} {} against {d:?}",
            re[k],
            im[k]
        );
    }
}

/// The Fig. 9 case on its paper grid (10 x 24 stretched, 926 unknowns; on the uniform
/// 10 x 36 the same holds, with the modes at -2.3e-4 +- 4.3e-4 i) is stable: its rightmost
/// eigenvalues, the slow relaxation of the near-empty top, are those of the dense
/// spectrum to 1e-7.
#[test]
fn fig9_case_on_its_paper_grid_is_stable() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fig9.h5");
    runs::run_case(
        "cases/paper-vb1.14.toml",
        &file,
        &runs::sets(&["run.error_estimate=false"]),
    );
    let (code, stdout, stderr) = stability(&file, &[]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stdout.contains("paper-vb1.14: stable (10 rightmost"),
        "{stdout}"
    );
    let h5 = hdf5::File::open(&file).unwrap();
    let g = h5.group("stability").unwrap();
    let re: Vec<f64> = g.dataset("eigenvalues_re").unwrap().read_raw().unwrap();
    let im: Vec<f64> = g.dataset("eigenvalues_im").unwrap().read_raw().unwrap();
    let z: Vec<f64> = g.dataset("mode_z").unwrap().read_raw().unwrap();
    let rows: Vec<f64> = h5.dataset("grid/z").unwrap().read_raw().unwrap();
    drop((g, h5));
    // the slowest modes live in the top row of cells
    let top = rows[rows.len() - 1];
    assert!(
        top > 28.0 && (z[0] - top).abs() < 1e-9,
        "{z:?}, top row at {top}"
    );
    eprintln!("rightmost: {:?} +- {:?} i", &re[..2], &im[..2]);
    // the dense solve of the unscaled J is accurate only to about eps ||J||_1 (4e-11 here):
    // 1e-7 of the eigenvalues
    matches_dense_spectrum(&file, &re[..10], &im[..10], 1e-7);
}

/// A file whose `/steady` is not a converged steady state is refused with exit 2 and a
/// line that says so; nothing is written.
#[test]
fn a_run_that_did_not_converge_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("short.h5");
    let out = Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .args(["run", "cases/paper-vb1.14.toml", "-q", "-o"])
        .arg(&file)
        .args(runs::sets(&[
            "grid.nr=4",
            "grid.nz=8",
            "run.error_estimate=false",
            "run.t_end=0.5",
            "run.initial=rest",
        ]))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let (code, stdout, stderr) = stability(&file, &[]);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(stderr.contains("did not converge"), "{stderr}");
    let h5 = hdf5::File::open(&file).unwrap();
    assert!(!h5.link_exists("stability"));
    let (code, _, stderr) = stability(&dir.path().join("missing.h5"), &[]);
    assert_eq!(code, 2, "{stderr}");
}

/// Records the scaled distance to a steady state at every step.
struct Distance<'a> {
    steady: &'a [f64],
    scales: &'a [f64],
    rows: Vec<(f64, f64)>,
}

impl Observer for Distance<'_> {
    fn step(&mut self, info: &StepInfo, y: &[f64]) -> anyhow::Result<()> {
        let d = y
            .iter()
            .zip(self.steady)
            .zip(self.scales)
            .map(|((a, b), s)| ((a - b) / s).powi(2))
            .sum::<f64>()
            .sqrt();
        self.rows.push((info.time, d));
        Ok(())
    }
}

/// The elastic-wall column (one radial cell) of the Fig. 3 case: its rightmost eigenvalue
/// is the decay rate of a perturbed steady state marched in time, fitted late in the
/// approach, to a few percent.
#[test]
fn column_decays_at_its_rightmost_eigenvalue() {
    let case = Case::load(Path::new("cases/column-n700.toml"), &[]).unwrap();
    let model = model_of(&case);
    let col = initial::column_model(&model);
    let out = initial::solve_column(&model, case.bed.particles, &settings(&case), &mut Silent);
    assert!(out.failure.is_none(), "{:?}", out.failure);
    let mut opts = NewtonOptions::new(case.bed.particles);
    opts.tol = 1e-13;
    let steady = solve_steady(&col, &out.y, &opts);
    assert!(steady.converged(), "{:?}", steady.failure);
    let ystar = steady.y;
    let st = rightmost(&col, &ystar, 4).unwrap();
    assert!(st.stable);
    // a real eigenvalue, its mode the density near the column's top
    assert_eq!(st.modes[0].im, 0.0, "{:?}", st.modes[0]);
    let lambda = st.modes[0].re;
    // perturb the temperatures (N is unchanged) and march back
    let g = &col.grid;
    let mut y0 = ystar.clone();
    for j in 0..g.nz {
        let k = g.t_index(j, 0);
        y0[k] *= 1.0 + 1e-3 * (1.0 + (j as f64 * 0.7).sin());
    }
    let scales = col.scales(&ystar);
    let mut s = settings(&case);
    s.finish = Finish::March;
    s.rtol = 1e-9;
    s.steady_tol = 1e-300;
    s.t_end = 25.0 / lambda.abs();
    let mut obs = Distance {
        steady: &ystar,
        scales: &scales,
        rows: Vec::new(),
    };
    let _ = integrate(&col, y0, 0.0, &s, &mut obs);
    let rows = obs.rows;
    let first = rows[0].1;
    // the fit over the late approach: distance from 1e-4 to 1e-6 of the start (the next
    // eigenvalue is 7% faster, so the fit is a little steeper than the slowest rate)
    let late: Vec<(f64, f64)> = rows
        .iter()
        .filter(|(_, d)| *d < 1e-4 * first && *d > 1e-6 * first)
        .map(|&(t, d)| (t, d.ln()))
        .collect();
    assert!(late.len() > 5, "{} rows in the late approach", late.len());
    let n = late.len() as f64;
    let (mt, md) = (
        late.iter().map(|r| r.0).sum::<f64>() / n,
        late.iter().map(|r| r.1).sum::<f64>() / n,
    );
    let slope = late.iter().map(|r| (r.0 - mt) * (r.1 - md)).sum::<f64>()
        / late.iter().map(|r| (r.0 - mt).powi(2)).sum::<f64>();
    println!("fitted {slope:e}, eigenvalue {lambda:e}");
    assert!(
        (slope / lambda - 1.0).abs() < 0.03,
        "fitted decay rate {slope:e} against the rightmost eigenvalue {lambda:e}"
    );
}
