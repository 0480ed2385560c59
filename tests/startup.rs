//! The start-up, seen: the snapshots of the Fig. 9 case resolve the roll's formation
//! (log-spaced through the start-up, `run.snapshots_per_decade`), and with the key at 0
//! they are every `run.snapshot_every` from the start, as before.

use std::path::Path;

#[path = "common/h5.rs"]
mod h5;
use h5::{attr, read};

#[path = "common/run.rs"]
mod runs;

/// Run the Fig. 9 case (without the error estimate's second solve, which does not change
/// the run's file but for its estimate) with `extra` settings.
fn fig9(file: &Path, extra: &[&str]) {
    let args: Vec<&str> = ["--set", "run.error_estimate=false"]
        .into_iter()
        .chain(extra.iter().copied())
        .collect();
    runs::run_case("cases/paper-vb1.14.toml", file, &args);
}

/// The largest |u_z| of each snapshot.
fn speeds(file: &Path, snapshots: usize) -> Vec<f64> {
    let uz = read(file, "snapshots/u_z");
    let cells = uz.len() / snapshots;
    uz.chunks(cells)
        .map(|c| c.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        .collect()
}

#[test]
fn snapshots_resolve_the_roll_forming() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fig9.h5");
    fig9(&file, &[]);
    let time = read(&file, "snapshots/time");
    let formation = attr(&file, "steady", "formation_time");
    assert!(formation > 1.0, "formation time {formation}");
    let start = time[0];
    let forming: Vec<usize> = (0..time.len())
        .filter(|&k| time[k] > start && time[k] < start + formation)
        .collect();
    eprintln!(
        "{} snapshots in the start-up (0, {formation:.3}): {:?}",
        forming.len(),
        forming.iter().map(|&k| time[k]).collect::<Vec<_>>()
    );
    assert!(forming.len() >= 5, "{} snapshots", forming.len());
    // they show the roll growing: each flow differs from the one before, and the last is
    // many times faster than the first
    let speed = speeds(&file, time.len());
    for w in forming.windows(2) {
        let (a, b) = (speed[w[0]], speed[w[1]]);
        assert!((b - a).abs() > 1e-3 * b, "{:?}", (time[w[0]], time[w[1]]));
    }
    let (first, last) = (forming[0], forming[forming.len() - 1]);
    assert!(speed[last] > 10.0 * speed[first], "{speed:?}");
    // the default run ends by a Newton finish soon after the formation; marched to the end,
    // the start-up is the same (to what the default's loose Newton factor in the start-up
    // leaves: the formation within 1%, tests/finish.rs), then comes the uniform cadence: no
    // gap longer than it while the steps are shorter (later, one snapshot per step)
    let marched = dir.path().join("marched.h5");
    fig9(&marched, &["--set", "run.finish=march"]);
    let time = read(&marched, "snapshots/time");
    let formation_marched = attr(&marched, "steady", "formation_time");
    assert!((formation_marched / formation - 1.0).abs() < 1e-2);
    let early: Vec<f64> = time.iter().copied().filter(|&t| t < 100.0).collect();
    assert!(
        early.windows(2).all(|w| w[1] - w[0] <= 10.0 + 1e-9),
        "{early:?}"
    );
    assert!(early.len() > forming.len() + 5);

    // off: every run.snapshot_every from the start, none inside the start-up
    let off = dir.path().join("off.h5");
    fig9(
        &off,
        &[
            "--set",
            "run.snapshots_per_decade=0",
            "--set",
            "run.finish=march",
        ],
    );
    let t_off = read(&off, "snapshots/time");
    assert_eq!(t_off[..3], [0.0, 10.0, 20.0]);
    assert_eq!(attr(&off, "steady", "formation_time"), formation_marched);
    assert_eq!(read(&off, "steady/eta"), read(&marched, "steady/eta"));
}
