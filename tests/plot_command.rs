//! `vibrobed plot`: the figures of a run and of a sweep summary are written beside the
//! file as PNGs, and `--movie` a run's snapshots as an animated GIF (the drawing itself is
//! tested in `src/plot/`).

use std::path::Path;
use std::process::{Command, Output};

#[path = "common/gif.rs"]
mod gif;

fn vibrobed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .args(args)
        .output()
        .expect("vibrobed runs")
}

fn is_png(path: &Path) -> bool {
    std::fs::read(path)
        .map(|b| b.len() > 1000 && b.starts_with(b"\x89PNG\r\n\x1a\n"))
        .unwrap_or(false)
}

#[test]
fn run_and_sweep_figures() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bed.h5");
    let f = file.to_str().unwrap();
    let small = ["--set", "grid.nr=6", "--set", "grid.nz=12"];
    let mut args = vec!["run", "cases/paper-vb1.14.toml", "-q", "-o", f];
    args.extend(small);
    assert!(vibrobed(&args).status.success());
    let out = vibrobed(&["plot", f, "--r", "0.5,12"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for suffix in ["field", "knudsen", "profiles", "startup"] {
        let png = dir.path().join(format!("bed-{suffix}.png"));
        assert!(is_png(&png), "{}", png.display());
    }
    assert!(!dir.path().join("bed-movie.gif").exists());

    // --movie: a frame per snapshot, each with its own time in the title band
    let out = vibrobed(&["plot", f, "--movie"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let gif = dir.path().join("bed-movie.gif");
    let frames = gif::frames(&gif);
    let snapshots = hdf5::File::open(&file)
        .unwrap()
        .dataset("snapshots/time")
        .unwrap()
        .size();
    assert!(snapshots > 20, "{snapshots} snapshots");
    assert_eq!(frames.len(), snapshots);
    for (k, w) in frames.windows(2).enumerate() {
        let title_band = gif::differing(&w[0], &w[1], 0..w[0].width(), 0..50);
        assert!(title_band > 20, "frames {k} and {} have one time", k + 1);
    }
    assert_ne!(frames[1], frames[frames.len() - 1]);

    let sweep = dir.path().join("sweep");
    let mut args = vec![
        "sweep",
        "cases/paper-vb1.14.toml",
        "--vary",
        "restitution.wall=0.9,0.7",
        "-q",
        "-o",
        sweep.to_str().unwrap(),
    ];
    args.extend(small);
    assert!(vibrobed(&args).status.success());
    let summary = sweep.join("summary.h5");
    let out = vibrobed(&["plot", summary.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(is_png(&sweep.join("summary-restitution.wall.png")));
    let out = vibrobed(&["plot", summary.to_str().unwrap(), "--movie"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--movie") && err.contains("summary"), "{err}");
}

#[test]
fn a_file_that_is_not_ours_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let bogus = dir.path().join("bogus.h5");
    std::fs::write(&bogus, "not hdf5").unwrap();
    let out = vibrobed(&["plot", bogus.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bogus.h5"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no PNG");
}
