//! The `vibrobed` binary: a run to steady state writes the documented file; bad input is
//! refused with a message naming the key and leaves no file.

use std::process::Command;

fn vibrobed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

#[test]
fn run_writes_documented_layout_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("vb.h5");
    let out = vibrobed()
        .args(["run", "cases/paper-vb1.14.toml", "--quiet", "-o"])
        .arg(&file)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", stderr_of(&out));
    assert!(stdout.contains("steady state reached"), "{stdout}");
    assert!(
        stdout.contains("up at the axis, down at the sidewall"),
        "{stdout}"
    );
    assert!(stdout.contains(&file.display().to_string()), "{stdout}");
    // the grid line: n and T in the 240 cells, u_r on the 9 x 24 interior radial faces, u_z
    // on the 10 x 23 interior axial ones
    assert!(
        stdout.contains(&format!(
            "\n  grid      10 x 24 cells, {} unknowns, stretched: r_ratio 0.7 (wall column / axis column), z_ratio 4 (top row / bottom row)\n",
            2 * 240 + 9 * 24 + 10 * 23
        )),
        "{stdout}"
    );

    let h5 = hdf5::File::open(&file).unwrap();
    // the case's grid: 10 x 24, the top row 4 times as tall as the bottom one, the wall
    // column 0.7 times as wide as the axis column
    let (nr, nz) = (10, 24);
    assert_eq!(h5.dataset("grid/r").unwrap().shape(), vec![nr]);
    assert_eq!(h5.dataset("grid/z_faces").unwrap().shape(), vec![nz + 1]);
    let z: Vec<f64> = h5.dataset("grid/z_faces").unwrap().read_raw().unwrap();
    let r: Vec<f64> = h5.dataset("grid/r_faces").unwrap().read_raw().unwrap();
    let z_ratio = (z[nz] - z[nz - 1]) / (z[1] - z[0]);
    let r_ratio = (r[nr] - r[nr - 1]) / (r[1] - r[0]);
    assert!((z_ratio - 4.0).abs() < 1e-9, "{z_ratio}");
    assert!((r_ratio - 0.7).abs() < 1e-9, "{r_ratio}");
    assert!((z[nz] - 30.0).abs() < 1e-12 && (r[nr] - 14.5).abs() < 1e-12);
    for name in ["eta", "T", "P", "u_r", "u_z", "Kn"] {
        assert_eq!(
            h5.dataset(&format!("steady/{name}")).unwrap().shape(),
            vec![nz, nr],
            "{name}"
        );
    }
    assert_eq!(
        h5.dataset("steady/u_r_faces").unwrap().shape(),
        vec![nz, nr + 1]
    );
    assert_eq!(
        h5.dataset("steady/u_z_faces").unwrap().shape(),
        vec![nz + 1, nr]
    );
    let k = h5.dataset("snapshots/time").unwrap().shape()[0];
    assert!(k >= 2);
    for name in ["eta", "T", "u_r", "u_z", "Kn"] {
        let shape = h5.dataset(&format!("snapshots/{name}")).unwrap().shape();
        assert_eq!(shape, vec![k, nz, nr], "{name}");
    }
    let rows = h5.dataset("series/time").unwrap().shape();
    for name in [
        "eta_contrast_z1",
        "eta_contrast_z3",
        "eta_contrast_z5",
        "omega",
    ] {
        let shape = h5.dataset(&format!("series/{name}")).unwrap().shape();
        assert_eq!(shape, rows, "{name}");
    }
    let steady = h5.group("steady").unwrap();
    let converged: i64 = steady.attr("converged").unwrap().read_scalar().unwrap();
    assert_eq!(converged, 1);
    // the case asks for the grid-error estimate; the roll forms after the start
    let coarse: hdf5::types::VarLenUnicode = steady
        .attr("estimate_coarse_grid")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!(coarse.as_str(), "5x12");
    for name in [
        "omega_error",
        "omega_extrapolated",
        "formation_time",
        "max_speed_ratio",
    ] {
        let v: f64 = steady.attr(name).unwrap().read_scalar().unwrap();
        assert!(v > 0.0, "{name} = {v}");
    }
    assert!(stdout.contains("grid error estimate"), "{stdout}");
    let mass: Vec<f64> = h5.dataset("series/mass").unwrap().read_raw().unwrap();
    assert!(mass.iter().all(|m| (m / 700.0 - 1.0).abs() < 1e-10));
    let eta: Vec<f64> = h5.dataset("steady/eta").unwrap().read_raw().unwrap();
    assert!(eta.iter().all(|e| e.is_finite() && *e > 0.0 && *e < 0.65));
    drop(h5);

    // the XDMF index beside the file lists every snapshot and the steady grid
    let xdmf = std::fs::read_to_string(file.with_extension("xdmf")).unwrap();
    assert_eq!(xdmf.matches("<Grid Name=\"snapshot ").count(), k);
    assert!(xdmf.contains("<Grid Name=\"steady\""));
    assert!(xdmf.contains("vb.h5:/snapshots/T") && xdmf.contains("vb.h5:/grid/r_faces"));
    assert_eq!(
        xdmf.matches("<Grid").count(),
        xdmf.matches("</Grid>").count()
    );
    assert!(xdmf.trim_end().ends_with("</Xdmf>"));

    let info = vibrobed().arg("info").arg(&file).output().unwrap();
    assert!(info.status.success());
    let info = String::from_utf8_lossy(&info.stdout);
    assert!(info.contains("paper-vb1.14"), "{info}");
    for line in ["roll:", "formation:", "estimate:"] {
        assert!(info.contains(line), "{line}: {info}");
    }

    // an existing file is not overwritten without --force
    let before = std::fs::metadata(&file).unwrap().modified().unwrap();
    let again = vibrobed()
        .args(["run", "cases/paper-vb1.14.toml", "-q", "-o"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(
        stderr_of(&again).contains("--force"),
        "{}",
        stderr_of(&again)
    );
    assert_eq!(
        std::fs::metadata(&file).unwrap().modified().unwrap(),
        before
    );
}

/// The summary names the grid it ran on, with the ratios the grid has: those of a
/// stretched case's own grid when only its size is set, none on a uniform one.
#[test]
fn the_summary_names_the_grid_and_its_ratios() {
    let dir = tempfile::tempdir().unwrap();
    let grid_line = |case: &str, sets: &[&str]| {
        let file = dir.path().join("g.h5");
        let mut cmd = vibrobed();
        cmd.args(["run", case, "--force", "-o"]).arg(&file);
        for s in ["grid.nr=4", "grid.nz=8", "run.error_estimate=false"]
            .iter()
            .chain(sets)
        {
            cmd.args(["--set", s]);
        }
        let out = cmd.output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        stdout
            .lines()
            .find(|l| l.starts_with("  grid "))
            .unwrap_or_else(|| panic!("no grid line in {stdout}"))
            .to_string()
    };
    // 4 x 8: 2 * 32 cell unknowns, 3 * 8 radial and 4 * 7 axial interior faces
    let unknowns = 2 * 32 + 3 * 8 + 4 * 7;
    assert_eq!(
        grid_line("cases/paper-vb1.14-uniform.toml", &[]),
        format!("  grid      4 x 8 cells, {unknowns} unknowns, uniform")
    );
    assert_eq!(
        grid_line("cases/paper-vb1.14.toml", &[]),
        format!(
            "  grid      4 x 8 cells, {unknowns} unknowns, stretched: r_ratio 0.7 (wall column / axis column), z_ratio 4 (top row / bottom row)"
        )
    );
    assert_eq!(
        grid_line(
            "cases/paper-vb1.14.toml",
            &["grid.z_ratio=1", "grid.r_ratio=0.35"]
        ),
        format!(
            "  grid      4 x 8 cells, {unknowns} unknowns, stretched: r_ratio 0.35 (wall column / axis column), z_ratio 1 (top row / bottom row)"
        )
    );
}

/// `--resume` continues the file's march: with `--method` it is refused (exit 2, both
/// flags named) and the file is left as it was, where it used to be marched on and the
/// method silently dropped.
#[test]
fn resume_refuses_a_method() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("vb.h5");
    let out = vibrobed()
        .args([
            "run",
            "cases/paper-vb1.14.toml",
            "-q",
            "--set",
            "run.max_steps=5",
            "-o",
        ])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr_of(&out));
    let before = std::fs::read(&file).unwrap();
    for method in ["newton", "bdf"] {
        let out = vibrobed()
            .args(["run", "-q", "--resume"])
            .arg(&file)
            .args(["--method", method])
            .output()
            .unwrap();
        let err = stderr_of(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("--resume") && err.contains("--method"),
            "{err}"
        );
        assert_eq!(std::fs::read(&file).unwrap(), before, "--method {method}");
    }
}
