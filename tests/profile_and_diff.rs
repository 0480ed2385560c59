//! `vibrobed run --profile` (the per-run profile and its step trace) and `vibrobed diff`
//! (how far two output files are apart).

use std::process::Command;
use vibrobed::model::case::Case;
use vibrobed::run::{initial_state, model_of, settings};
use vibrobed::solver::march::{Silent, integrate};
#[path = "common/run.rs"]
mod runs;

fn vibrobed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
}

const COARSE: [&str; 6] = [
    "--set",
    "grid.nr=6",
    "--set",
    "grid.nz=12",
    "--set",
    "run.error_estimate=false",
];

/// `vibrobed run cases/paper-vb1.14-uniform.toml --quiet --profile ARGS -o FILE`.
fn run_profiled(file: &std::path::Path, args: &[&str]) -> std::process::Output {
    vibrobed()
        .args([
            "run",
            "cases/paper-vb1.14-uniform.toml",
            "--quiet",
            "--profile",
        ])
        .args(args)
        .arg("-o")
        .arg(file)
        .output()
        .unwrap()
}

/// The march of the Fig. 9 case with `sets`, in this process, from its initial state.
fn march_with(sets: &[&str]) -> vibrobed::solver::march::Outcome {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let case = Case::load("cases/paper-vb1.14-uniform.toml".as_ref(), &sets).unwrap();
    let model = model_of(&case);
    let (y0, t0) = initial_state(&case, &model).unwrap();
    integrate(&model, y0, t0, &settings(&case), &mut Silent)
}

/// The number after `label` in `text`, e.g. "LU factorizations 40" or "40 LU".
fn number_before(text: &str, label: &str) -> usize {
    let at = text
        .find(label)
        .unwrap_or_else(|| panic!("no {label:?} in {text}"));
    text[..at]
        .split_whitespace()
        .last()
        .and_then(|w| w.trim_start_matches('(').parse().ok())
        .unwrap_or_else(|| panic!("no number before {label:?} in {text}"))
}

#[test]
fn profile_traces_every_step_and_its_counts_agree_with_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.h5");
    let out = run_profiled(&file, &COARSE);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let trace: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("profile: step "))
        .collect();
    let steps_line = stdout.lines().find(|l| l.contains("  steps ")).unwrap();
    let steps = number_before(steps_line, "(");
    assert_eq!(trace.len(), steps, "one trace line per step:\n{stderr}");
    // the last trace line's LU count (a step's, or a Newton finish's after the last step),
    // the summary's and the profile line's are one count
    let last = stderr
        .lines()
        .rfind(|l| l.starts_with("profile: "))
        .unwrap();
    let last_lus: usize = last
        .replace(',', " ")
        .split_whitespace()
        .skip_while(|w| *w != "LUs")
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let profile = stdout.lines().find(|l| l.contains("  profile ")).unwrap();
    let lus_summary = number_before(steps_line, "LU factorizations");
    let lus_profile: usize = profile
        .split("LU factorizations ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(lus_summary, lus_profile, "{steps_line}\n{profile}");
    assert_eq!(last_lus, lus_summary, "{last}\n{steps_line}");
    // the case ends by a Newton finish (the default: the march's own try, or the solve
    // alongside it when the run has two threads), traced and summarized
    assert!(
        (last.starts_with("profile: Newton finish try ")
            || last.starts_with("profile: Newton alongside the march "))
            && last.ends_with("converged"),
        "{stderr}"
    );
    assert!(
        stdout.contains("  finish    Newton's method from"),
        "{stdout}"
    );
    assert!(lus_summary > 0 && lus_summary <= steps + 1, "{steps_line}");
}

/// Each run records its own profile: two runs at once on two threads count what each
/// counts alone (process-wide counters would add them up).
#[test]
fn profiles_are_per_run_when_runs_share_the_process() {
    let one = || march_with(&["grid.nr=4", "grid.nz=8", "run.error_estimate=false"]).profile;
    let alone = one();
    assert!(alone.factorizations > 0 && alone.jacobians > 0 && alone.solves > 0);
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(one);
        let b = s.spawn(one);
        (a.join().unwrap(), b.join().unwrap())
    });
    for p in [a, b] {
        assert_eq!(
            (p.factorizations, p.jacobians, p.solves, p.rhs_evaluations),
            (
                alone.factorizations,
                alone.jacobians,
                alone.solves,
                alone.rhs_evaluations
            )
        );
    }
}

/// The Newton finish factorizes with the march's symbolic LU (its matrix has the march's
/// pattern): a run that ends by a Newton finish analyses its 2-D pattern once, and the
/// finish is the same to the bit as with an analysis of its own (`vibrobed diff --tol 0`
/// by hand; an analysis in the same column order gives the same factors).
#[test]
fn the_newton_finish_shares_the_marchs_symbolic_lu() {
    let out = march_with(&["grid.nr=6", "grid.nz=12", "run.error_estimate=false"]);
    assert!(out.converged(), "{:?}", out.failure);
    assert!(
        out.newton_finish.is_some(),
        "the run ends by a Newton finish"
    );
    assert_eq!(out.profile.symbolic_analyses, 1, "{:?}", out.profile);
}

fn run_to(file: &std::path::Path, extra: &[&str]) {
    let args: Vec<&str> = COARSE.iter().chain(extra).copied().collect();
    runs::run_case("cases/paper-vb1.14-uniform.toml", file, &args);
}

#[test]
fn diff_finds_equal_runs_equal_and_names_what_a_change_moved() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a.h5"),
        dir.path().join("b.h5"),
        dir.path().join("c.h5"),
    );
    run_to(&a, &[]);
    run_to(&b, &[]);
    run_to(&c, &["--set", "restitution.wall=0.6"]);
    // the same case twice: equal (wall times left out)
    let same = vibrobed().arg("diff").arg(&a).arg(&b).output().unwrap();
    let text = String::from_utf8_lossy(&same.stdout);
    assert!(same.status.success(), "{text}");
    assert!(text.contains("within --tol"), "{text}");
    // another wall restitution: the steady fields and the case text differ, exit 1
    let moved = vibrobed().arg("diff").arg(&a).arg(&c).output().unwrap();
    let text = String::from_utf8_lossy(&moved.stdout);
    assert_eq!(moved.status.code(), Some(1), "{text}");
    for entry in ["/steady/eta ", "/steady@omega ", "@case "] {
        assert!(text.contains(entry), "{entry} not listed:\n{text}");
    }
    // a large tolerance accepts the fields but not the case text (infinitely different)
    let loose = vibrobed()
        .arg("diff")
        .arg(&a)
        .arg(&c)
        .args(["--tol", "10"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&loose.stdout);
    assert_eq!(loose.status.code(), Some(1), "{text}");
    assert!(!text.contains("/steady/eta "), "{text}");
    assert!(text.contains("@case "), "{text}");
    // no such file: bad input
    let missing = vibrobed()
        .arg("diff")
        .arg(&a)
        .arg(dir.path().join("nope.h5"))
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nope.h5"));
}

/// `vibrobed band`: a run against itself has ratios 1 and its own speed twice; another
/// wall restitution changes the speed.
#[test]
fn band_compares_runs_cell_by_cell() {
    let dir = tempfile::tempdir().unwrap();
    let (a, c) = (dir.path().join("a.h5"), dir.path().join("c.h5"));
    run_to(&a, &[]);
    run_to(&c, &["--set", "restitution.wall=0.5"]);
    let out = vibrobed()
        .arg("band")
        .arg(&a)
        .arg(&a)
        .arg(&c)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| l.starts_with("| a ") || l.starts_with("| c "))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    assert_eq!(rows.len(), 3, "{text}");
    // columns: "", run, grid, steady, max, eye, Omega*, T ratio, eta ratio
    assert_eq!(rows[0][4], rows[1][4], "{text}");
    assert_eq!((rows[1][7], rows[1][8]), ("1.000", "1.000"), "{text}");
    assert_ne!(rows[2][4], rows[0][4], "{text}");
    let alone = vibrobed().arg("band").arg(&a).output().unwrap();
    assert_eq!(alone.status.code(), Some(2));
    // the band as the README writes it, LOW,HIGH in one argument, before or after the files
    for args in [["--z", "2,8"].as_slice(), &[]] {
        let mut cmd = vibrobed();
        cmd.arg("band").args(args).arg(&a).arg(&c);
        if args.is_empty() {
            cmd.args(["--z", "2,8"]);
        }
        let out = cmd.output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && text.starts_with("over 2 <= z* <= 8;"),
            "{text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // two arguments, or LOW >= HIGH: a clear error naming --z
    for z in [["2", "8"].as_slice(), &["8,2"]] {
        let out = vibrobed()
            .arg("band")
            .arg("--z")
            .args(z)
            .arg(&a)
            .arg(&c)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("--z") && err.contains("LOW,HIGH"), "{err}");
    }
}

/// A particle CSV of ring bins (as `examples/particles.rs` writes it).
fn write_bins(path: &std::path::Path, b: &vibrobed::studies::particles::Bins) {
    let mut text =
        String::from("ir,iz,r_lo,r_hi,z_lo,z_hi,samples,n,eta,u_r,u_theta,u_z,T,u_z_lab\n");
    for i in 0..b.r_faces.len() - 1 {
        for j in 0..b.z_faces.len() - 1 {
            let eta = b.eta[[j, i]];
            text += &format!(
                "{i},{j},{},{},{},{},1,{},{eta:e},0,0,{:e},{:e},0\n",
                b.r_faces[i],
                b.r_faces[i + 1],
                b.z_faces[j],
                b.z_faces[j + 1],
                eta * 6.0 / std::f64::consts::PI,
                b.u_z[[j, i]],
                b.temperature[[j, i]],
            );
        }
    }
    std::fs::write(path, text).unwrap();
}

/// `vibrobed band --particles`: a run's own fields written as particle bins (rings of 1 d
/// from the axis, the last to R = 14.5, rows of 1 d) give ratios 1, its own speed and
/// eye (distance 0); another wall restitution does not; a CSV without T is refused and
/// the message names the column; the particles' temperature diagonal, where the CSV has
/// it, is reported after the table.
#[test]
fn band_holds_runs_to_particle_bins() {
    use vibrobed::studies::particles::{Bins, bin_cells};
    let dir = tempfile::tempdir().unwrap();
    let (a, c) = (dir.path().join("a.h5"), dir.path().join("c.h5"));
    run_to(&a, &[]);
    run_to(&c, &["--set", "restitution.wall=0.5"]);
    let mut r_faces: Vec<f64> = (0..14).map(|k| k as f64).collect();
    r_faces.push(14.5);
    let z_faces: Vec<f64> = (0..=30).map(|k| k as f64).collect();
    let like = Bins {
        eta: ndarray::Array2::zeros((30, 14)),
        temperature: ndarray::Array2::zeros((30, 14)),
        u_z: ndarray::Array2::zeros((30, 14)),
        axes: None,
        r_faces,
        z_faces,
    };
    let stored = vibrobed::output::read_last_state(&a).unwrap();
    let f = &stored.fields;
    let own = bin_cells(
        &stored.grid.r_faces,
        &stored.grid.z_faces,
        &f.eta,
        &f.temperature,
        &f.u_z,
        &like,
    );
    let csv = dir.path().join("bins.csv");
    write_bins(&csv, &own);
    // `vibrobed band --particles CSV OPTIONS RUNS...`
    let band = |csv: &std::path::Path, options: &[&str], runs: &[&std::path::Path]| {
        vibrobed()
            .args(["band", "--particles"])
            .arg(csv)
            .args(options)
            .args(runs)
            .output()
            .unwrap()
    };
    let out = band(&csv, &[], &[&a, &c]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let row = |name: &str| -> Vec<String> {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("| {name} ")))
            .unwrap_or_else(|| panic!("no row {name} in\n{text}"));
        line.split('|').map(|c| c.trim().to_string()).collect()
    };
    // columns: "", run, steady, max, rms, eye, eye distance, T ratio, eta ratio
    let (p, ra, rc) = (row("particles"), row("a"), row("c"));
    assert_eq!((&ra[3], &ra[5]), (&p[3], &p[5]), "{text}");
    assert_eq!(ra[2], "yes", "{text}");
    // a row that matches the particles': rms of the difference, eye distance, T, eta
    let matched =
        |r: &[String]| [4, 6, 7, 8].map(|k| r[k].clone()) == ["0.000", "0.00", "1.000", "1.000"];
    assert!(matched(&ra), "{text}");
    // these bins have no temperature diagonal, so no anisotropy line; with T_r = T_theta
    // = T_z = T (an isotropic gas) the line gives ratios of 1 and a share of 0
    assert!(!text.contains("particles' temperature"), "{text}");
    let iso = dir.path().join("iso.csv");
    let with_axes: String = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .enumerate()
        .map(|(k, line)| match k {
            0 => format!("{line},T_r,T_theta,T_z\n"),
            _ => {
                let t = line.split(',').nth(12).unwrap();
                format!("{line},{t},{t},{t}\n")
            }
        })
        .collect();
    std::fs::write(&iso, with_axes).unwrap();
    let out = band(&iso, &[], &[&a]);
    let iso_text = String::from_utf8_lossy(&out.stdout);
    assert!(
        iso_text.contains(
            "T_z / T = 1.000, T_r / T = 1.000, T_theta / T = 1.000; T_r / T_theta = 1.000 in the ring at the sidewall; n (T_z - T), which an isotropic pressure lacks, carries 0.000 of the weight above"
        ),
        "{iso_text}"
    );
    assert_ne!(p[4], "0.000", "{text}");
    assert_ne!(rc[3], p[3], "{text}");
    assert_ne!(rc[4], "0.000", "{text}");
    assert_ne!(rc[6], "0.00", "{text}");
    // --base-offset D holds a run whose z = 0 sits at the particles' z = D: bins made from
    // run a with its cells raised by 0.5 are matched exactly with the offset, not without
    let raised: Vec<f64> = stored.grid.z_faces.iter().map(|z| z + 0.5).collect();
    let own_raised = bin_cells(
        &stored.grid.r_faces,
        &raised,
        &f.eta,
        &f.temperature,
        &f.u_z,
        &like,
    );
    let raised_csv = dir.path().join("raised.csv");
    write_bins(&raised_csv, &own_raised);
    let band_row = |options: &[&str]| -> Vec<String> {
        let out = band(&raised_csv, options, &[&a]);
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(out.status.success(), "{text}");
        let line = text.lines().find(|l| l.starts_with("| a ")).expect("row a");
        line.split('|').map(|c| c.trim().to_string()).collect()
    };
    let with = band_row(&["--base-offset", "0.5"]);
    assert!(matched(&with), "{with:?}");
    // without it the 1 d bins see the run's 2.5 d cells half a diameter off: the bins that
    // straddle a cell edge differ, and so does the field's rms
    let without = band_row(&[]);
    assert_ne!(without[4], "0.000", "{without:?}");
    let bad = dir.path().join("bad.csv");
    let no_t = std::fs::read_to_string(&csv)
        .unwrap()
        .replacen(",T,", ",temp,", 1);
    std::fs::write(&bad, no_t).unwrap();
    let refused = band(&bad, &[], &[&a]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("no column 'T'"),
        "{}",
        String::from_utf8_lossy(&refused.stderr)
    );
}

/// The march's first step is `march::INITIAL_STEP` long, not diffsol's nonstiff estimate of
/// the first step (1e-4 on the Fig. 9 bed at 10 x 36), which the march took three
/// factorizations to grow out of.
#[test]
fn the_first_step_is_the_initial_step() {
    use vibrobed::solver::march::INITIAL_STEP;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("h.h5");
    let out = run_profiled(&file, &["--set", "run.error_estimate=false"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let first = stderr
        .lines()
        .find(|l| l.starts_with("profile: step 1 "))
        .unwrap_or_else(|| panic!("no first step in\n{stderr}"));
    let words: Vec<&str> = first.split_whitespace().collect();
    let after = |label: &str| -> f64 {
        let k = words.iter().position(|w| *w == label).unwrap();
        words[k + 1].parse().unwrap()
    };
    let (t, h) = (after("t"), after("h"));
    // the trace prints 5 digits
    assert!((t / INITIAL_STEP - 1.0).abs() < 1e-4, "{first}");
    assert!(h >= INITIAL_STEP * (1.0 - 1e-4), "{first}");
}
