//! `vibrobed sweep`: the summary table, parameter continuation, the formation time, the
//! product of several `--vary`, and bad input. Small grids (6 x 12) so each point takes
//! well under a second.

use std::path::Path;
use std::process::{Command, Output};

#[path = "common/h5.rs"]
mod h5;
use h5::{attr, read};

fn vibrobed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .args(args)
        .output()
        .expect("vibrobed runs")
}

const SMALL: [&str; 4] = ["--set", "grid.nr=6", "--set", "grid.nz=12"];

/// The CSV as (header, rows of cells); quoted cells are not used by these tests' values.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn col<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let k = header.iter().position(|h| h == name).unwrap();
    &row[k]
}

/// The ew sweep with continuation: the table, the paper's ew trend, and that each point
/// really started from its neighbour's steady state and still reached the same steady state
/// as from the column start.
#[test]
fn wall_sweep_with_continuation() {
    let dir = tempfile::tempdir().unwrap();
    let cont = dir.path().join("cont");
    let fresh = dir.path().join("fresh");
    let values = "restitution.wall=1.0,0.8,0.6";
    let mut args = vec![
        "sweep",
        "cases/paper-vb1.14.toml",
        "--vary",
        values,
        "--continuation",
        "-q",
        "-o",
        cont.to_str().unwrap(),
    ];
    args.extend(SMALL);
    let out = vibrobed(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let (h, rows) = csv(&cont.join("summary.csv"));
    assert_eq!(rows.len(), 3);
    let ew: Vec<&str> = rows
        .iter()
        .map(|r| col(&h, r, "restitution.wall"))
        .collect();
    assert_eq!(ew, ["1.0", "0.8", "0.6"]);
    let omega: Vec<f64> = rows
        .iter()
        .map(|r| col(&h, r, "omega").parse().unwrap())
        .collect();
    for r in &rows {
        assert_eq!(col(&h, r, "converged"), "1", "{r:?}");
    }
    // ew = 1: no flow and no formation time; lower ew: a stronger roll, up at the axis
    assert_eq!(omega[0], 0.0);
    assert_eq!(col(&h, &rows[0], "formation_time"), "");
    assert!(0.0 < omega[1] && omega[1] < omega[2], "{omega:?}");

    // continuation: point k's first snapshot is point k-1's steady state
    for k in 1..3 {
        let from = col(&h, &rows[k], "started_from");
        assert_eq!(from, col(&h, &rows[k - 1], "file"));
        let this = Path::new(col(&h, &rows[k], "file"));
        let first = read(this, "snapshots/eta");
        let steady = read(Path::new(from), "steady/eta");
        for (a, b) in first.iter().zip(&steady) {
            assert!((a - b).abs() <= 1e-13 * b, "{a} vs {b}");
        }
    }

    // the formation time is reported for a point that starts quiescent (ew = 0.8 from
    // ew = 1) and not for one that starts with a roll at least half as strong as its own
    for r in &rows[1..] {
        let file = Path::new(col(&h, r, "file"));
        let first = read(file, "series/omega")[0];
        let steady = attr(file, "steady", "omega");
        let formation = col(&h, r, "formation_time");
        if first / steady >= 0.5 {
            assert_eq!(formation, "", "{r:?}");
        } else {
            assert!(formation.parse::<f64>().unwrap() > 0.0, "{r:?}");
        }
    }
    assert_ne!(col(&h, &rows[1], "formation_time"), "");

    // the HDF5 summary holds the same table
    let sum = cont.join("summary.h5");
    assert_eq!(read(&sum, "numeric/restitution.wall"), [1.0, 0.8, 0.6]);
    let h5_omega = read(&sum, "omega");
    for (a, b) in h5_omega.iter().zip(&omega) {
        assert!((a - b).abs() <= 1e-6 * b.abs(), "{a} vs {b}");
    }

    // the same points from the column start reach the same steady states
    let mut args = vec![
        "sweep",
        "cases/paper-vb1.14.toml",
        "--vary",
        "restitution.wall=0.8,0.6",
        "--jobs",
        "2",
        "-q",
        "-o",
        fresh.to_str().unwrap(),
    ];
    args.extend(SMALL);
    let out = vibrobed(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (h2, rows2) = csv(&fresh.join("summary.csv"));
    for (r2, r) in rows2.iter().zip(&rows[1..]) {
        assert_eq!(col(&h2, r2, "started_from"), "");
        let a: f64 = col(&h2, r2, "omega").parse().unwrap();
        let b: f64 = col(&h, r, "omega").parse().unwrap();
        assert!((a - b).abs() < 1e-4 * b, "{a} vs {b}");
    }
}

/// The formation time reported in the summary and in /steady is where the Omega* series
/// first crosses 90% of the steady value (read off the series here, independently of the
/// code that computes it), measured from the initial state at t = 0.
#[test]
fn formation_time_from_the_series() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.h5");
    let mut args = vec![
        "run",
        "cases/paper-vb1.14.toml",
        "-q",
        "-o",
        file.to_str().unwrap(),
    ];
    args.extend(SMALL);
    let out = vibrobed(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t = read(&file, "series/time");
    let w = read(&file, "series/omega");
    let steady = attr(&file, "steady", "omega");
    let reported = attr(&file, "steady", "formation_time");
    assert!(steady > 0.0);
    let k = w.iter().position(|&x| x >= 0.9 * steady).unwrap();
    assert!(k > 0, "the roll must form after the start");
    assert!(
        t[k - 1] <= reported && reported <= t[k],
        "reported {reported}, crossing between {} and {}",
        t[k - 1],
        t[k]
    );
    assert!(reported < attr(&file, "steady", "time"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("formation"), "{stdout}");

    // the radial contrast at z* = 1, 3, 5 is recorded, and at steady state the bed is
    // denser at the (dissipative) wall than on the axis
    for z in ["1", "3", "5"] {
        let c = read(&file, &format!("series/eta_contrast_z{z}"));
        assert_eq!(c.len(), t.len());
        assert!(c[0].abs() < 1e-10, "the column start is uniform: {}", c[0]);
        assert!(*c.last().unwrap() > 0.0, "z* = {z}: {}", c.last().unwrap());
    }
}

/// Two keys: the full product, the first key varying fastest.
#[test]
fn product_of_two_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("p");
    let out = vibrobed(&[
        "sweep",
        "cases/paper-vb1.14.toml",
        "--vary",
        "restitution.wall=0.9,0.7",
        "--vary",
        "drive.vb=1.14,1.54",
        "-q",
        "--set",
        "grid.nr=4",
        "--set",
        "grid.nz=8",
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (h, rows) = csv(&out_dir.join("summary.csv"));
    let pairs: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (col(&h, r, "restitution.wall"), col(&h, r, "drive.vb")))
        .collect();
    assert_eq!(
        pairs,
        [
            ("0.9", "1.14"),
            ("0.7", "1.14"),
            ("0.9", "1.54"),
            ("0.7", "1.54")
        ]
    );
    for r in &rows {
        assert!(Path::new(col(&h, r, "file")).is_file());
    }
}

#[test]
fn bad_sweep_input_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("bad");
    for (vary, names) in [
        ("restitution.wal=0.9,0.8", "wal"),
        ("restitution.wall=0.9,1.5", "restitution.wall"),
        ("restitution.wall", "--vary"),
    ] {
        let out = vibrobed(&[
            "sweep",
            "cases/paper-vb1.14.toml",
            "--vary",
            vary,
            "-o",
            out_dir.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{vary}: {err}");
        assert!(err.contains(names), "{vary}: {err}");
        let errors = err.lines().filter(|l| l.starts_with("error")).count();
        assert_eq!(errors, 1, "{vary}: one error line: {err}");
        let left = std::fs::read_dir(&out_dir).map(|d| d.count()).unwrap_or(0);
        assert_eq!(left, 0, "{vary}: no files");
    }
}
