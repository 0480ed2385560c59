//! Killed, interrupted and resumed runs: a SIGKILL leaves a readable file holding every
//! snapshot written before it (or, the moment the file appears, only its partial file), Ctrl-C (SIGINT) stops cleanly with the file marked not
//! converged, `--resume` reaches the uninterrupted steady state, and the same input gives
//! the same file.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

#[path = "common/h5.rs"]
mod h5;
use h5::{attr, read};
use vibrobed::solver::schedule::SnapshotSchedule;

const CASE: &str = "cases/paper-vb1.14.toml";
const SETS: [&str; 4] = ["--set", "grid.nr=16", "--set", "grid.nz=32"];

fn vibrobed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
}

fn start(file: &Path, extra: &[&str]) -> Child {
    vibrobed()
        .args(["run", CASE, "-q", "--force", "-o"])
        .arg(file)
        .args(SETS)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// A small deterministic generator for the kill moments.
fn moments(n: usize, max: f64) -> Vec<f64> {
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            0.15 * max + 0.7 * max * (x % 10_000) as f64 / 10_000.0
        })
        .collect()
}

/// Seconds from `t0` until `file` exists, polled every millisecond (or until the run has
/// ended without it).
fn appearance(file: &Path, child: &mut Child, t0: Instant) -> f64 {
    while !file.exists() && child.try_wait().unwrap().is_none() {
        std::thread::sleep(Duration::from_millis(1));
    }
    t0.elapsed().as_secs_f64()
}

#[test]
fn sigkill_leaves_every_snapshot_written_before_it() {
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("reference.h5");
    // the kill moments are taken from when the file appears (after the column start) to
    // the end, in the reference run, and each kill waits for its own file first: on a
    // loaded machine the column start's time varies, and a kill before the file exists
    // checks nothing
    let t0 = Instant::now();
    let mut child = start(&reference, &["--set", "run.snapshot_every=2"]);
    let appeared = appearance(&reference, &mut child, t0);
    let status = child.wait().unwrap();
    let full = t0.elapsed().as_secs_f64() - appeared;
    assert!(status.success());
    let ref_time = read(&reference, "snapshots/time");
    let ref_t = read(&reference, "snapshots/T");
    let cells = 16 * 32;
    let mut checked = 0;
    for (k, at) in moments(5, full).into_iter().enumerate() {
        let file = dir.path().join(format!("killed-{k}.h5"));
        let mut child = start(&file, &["--set", "run.snapshot_every=2"]);
        appearance(&file, &mut child, Instant::now());
        std::thread::sleep(Duration::from_secs_f64(at));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        if !file.exists() {
            continue; // killed before the file was created (during the initial column)
        }
        // vibrobed's reader opens every killed file: a kill while `/steady` was being
        // written (SWMR mode ended) leaves HDF5's open-for-writing marks, which it clears
        // as `h5clear -s` does; a loaded machine lands a kill there now and then
        if let Err(e) = vibrobed::output::OutputFile::open(&file) {
            panic!("kill {k} at {at:.2} s: vibrobed cannot read the file: {e}");
        }
        let time = read(&file, "snapshots/time");
        let temp = read(&file, "snapshots/T");
        assert!(
            temp.len() >= time.len() * cells,
            "kill {k} at {at:.2} s: fields shorter than times"
        );
        assert!(time.len() <= ref_time.len());
        // every snapshot recorded is exactly the uninterrupted run's
        assert_eq!(time[..], ref_time[..time.len()], "kill {k}");
        assert_eq!(
            temp[..time.len() * cells],
            ref_t[..time.len() * cells],
            "kill {k}"
        );
        assert!(read(&file, "series/residual").iter().all(|v| v.is_finite()));
        eprintln!(
            "kill {k} at {at:.2} s of {full:.2} s: {} snapshots intact",
            time.len()
        );
        checked += 1;
    }
    // every kill comes after its file exists
    assert_eq!(checked, 5, "only {checked} of 5 kills hit a written file");
}

#[test]
fn sigint_stops_cleanly_and_resume_reaches_the_same_steady_state() {
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("reference.h5");
    // both runs go to a tight residual: two states that each meet steady_tol differ by
    // about steady_tol times the slowest relaxation time
    // (rtol 1e-7: at the default 1e-5 the march can stall just above 1e-10 and reach t_end;
    // without the error estimate's second solve, so that half way is in the time loop)
    let tight = [
        "--set",
        "run.steady_tol=1e-10",
        "--set",
        "run.rtol=1e-7",
        "--set",
        "run.error_estimate=false",
    ];
    let t0 = Instant::now();
    assert!(start(&reference, &tight).wait().unwrap().success());
    let full = t0.elapsed();

    let file = dir.path().join("interrupted.h5");
    let mut child = start(&file, &tight);
    // interrupt a third of the way through the reference's series, by the rows on disk
    // (half the reference's wall time interrupted a run that ran faster than the reference
    // on a loaded machine after it had converged), and no sooner than a quarter of its time
    let rows_then = read(&reference, "series/time").len() / 3;
    let t1 = Instant::now();
    loop {
        let rows = vibrobed::output::OutputFile::open(&file)
            .and_then(|f| f.series())
            .map_or(0, |s| s.rows());
        if (rows >= rows_then && t1.elapsed() >= full / 4) || t1.elapsed() > 20 * full {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let status = child.wait().unwrap();
    assert_eq!(
        status.code(),
        Some(1),
        "an interrupted run is not converged"
    );
    assert_eq!(attr(&file, "steady", "converged") as i64, 0);
    let rows = read(&file, "series/time").len();

    let out = vibrobed()
        .args(["run", "-q", "--resume"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(attr(&file, "steady", "converged") as i64, 1);
    let time = read(&file, "series/time");
    assert!(time.len() > rows, "the series is appended to");
    assert!(
        time.windows(2).all(|w| w[1] > w[0]),
        "series time increases across the resume"
    );
    // the resumed run continued the snapshot schedule of the interrupted one (the case's
    // defaults, counted from its start at t = 0): every snapshot is on it
    let schedule = SnapshotSchedule::new(10.0, 10).starting_at(0.0);
    for t in read(&file, "snapshots/time") {
        assert_eq!(
            schedule.last_until(t),
            t,
            "snapshot at t = {t} is off the schedule"
        );
    }
    for field in ["steady/eta", "steady/T", "steady/u_z"] {
        let (a, b) = (read(&file, field), read(&reference, field));
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            diff <= 1e-6 * scale,
            "{field}: max difference {diff:e} (scale {scale:e})"
        );
    }
}

#[test]
fn same_input_gives_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.h5"), dir.path().join("b.h5"));
    for f in [&a, &b] {
        assert!(
            start(f, &["--set", "grid.nr=8", "--set", "grid.nz=16"])
                .wait()
                .unwrap()
                .success()
        );
    }
    for name in [
        "series/time",
        "series/residual",
        "series/mass",
        "series/mean_flow_energy",
        "snapshots/time",
        "snapshots/eta",
        "snapshots/u_r",
        "steady/T",
        "steady/u_z_faces",
    ] {
        let (x, y) = (read(&a, name), read(&b, name));
        assert!(
            x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()) && x.len() == y.len(),
            "{name}"
        );
    }
    for key in ["residual", "time", "steps"] {
        assert_eq!(
            attr(&a, "steady", key).to_bits(),
            attr(&b, "steady", key).to_bits(),
            "{key}"
        );
    }
}

/// A run killed the moment its file appears in the directory (under its partial name or
/// its own) leaves at its own name nothing or a file that a SWMR reader opens: a file
/// takes its name only once it is in SWMR write mode. A file created at its own name and
/// killed at once would still be being laid out, and no reader would open it.
#[test]
fn a_kill_as_the_file_appears_leaves_no_unreadable_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut named = 0;
    for k in 0..6 {
        let name = format!("early-{k}.h5");
        let file = dir.path().join(&name);
        let mut child = start(&file, &[]);
        let deadline = Instant::now() + Duration::from_secs(30);
        while Instant::now() < deadline
            && !std::fs::read_dir(dir.path())
                .unwrap()
                .any(|e| e.unwrap().file_name().to_string_lossy().starts_with(&name))
        {
            std::thread::sleep(Duration::from_micros(50));
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        if file.exists() {
            named += 1;
            // opens for a SWMR reader, its layout there
            assert!(read(&file, "series/time").iter().all(|t| t.is_finite()));
        } else {
            // killed while it was being built: only the partial file is left
            let partial = format!("{name}.partial.");
            assert!(
                std::fs::read_dir(dir.path()).unwrap().any(|e| e
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with(&partial)),
                "kill {k}: neither {name} nor its partial file"
            );
        }
    }
    eprintln!("{named} of 6 killed runs had their file named");
}
