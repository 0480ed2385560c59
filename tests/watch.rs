//! Watching a run: while `vibrobed run` writes its file, `vibrobed info` (many times) and
//! h5py in SWMR mode (one file handle, refreshed, as the README shows) read it, and see
//! the series grow; once the run ends the file is complete and holds at least every row
//! seen.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "common/info.rs"]
mod info;
#[path = "common/python.rs"]
mod python;
use info::info_json as info;

fn vibrobed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
}

/// At least three different lengths, never shrinking.
fn grew(what: &str, rows: &[u64]) {
    assert!(
        rows.windows(2).all(|w| w[1] >= w[0]),
        "{what}: the series shrank: {rows:?}"
    );
    let mut distinct = rows.to_vec();
    distinct.dedup();
    assert!(
        distinct.len() >= 3,
        "{what} saw the series grow only through {distinct:?}"
    );
}

#[test]
fn info_and_h5py_read_the_series_while_the_run_writes_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("watched.h5");
    // a few seconds of writing: a finer grid than the other tests', no error estimate.
    // 24 x 48 took 1 s since the march got faster, and h5py, started with the file,
    // then saw as few as three lengths (fewer under a loaded test run): 36 x 72, 2.7 s
    let mut run = vibrobed()
        .args(["run", "cases/paper-vb1.14.toml", "-q", "-o"])
        .arg(&file)
        .args(["--set", "grid.nr=36", "--set", "grid.nz=72"])
        .args(["--set", "run.error_estimate=false"])
        // marched to the end: a Newton finish would stop it before h5py sees much
        .args(["--set", "run.finish=march"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // the file appears once the initial column is solved
    let start = Instant::now();
    while !file.exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "no file");
        assert!(
            run.try_wait().unwrap().is_none(),
            "the run ended before writing"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let h5py = match python::missing(&["h5py"]) {
        None => Some(
            Command::new("python3")
                .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/watch_series.py"))
                .arg(&file)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap(),
        ),
        Some(why) => {
            python::skipped("the h5py half of info_and_h5py_read_the_series_...", &why);
            None
        }
    };

    let mut rows = Vec::new();
    while run.try_wait().unwrap().is_none() {
        let v = info(&file);
        if v["complete"] == false {
            rows.push(v["series"]["rows"].as_u64().unwrap());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(run.wait().unwrap().success());
    eprintln!("vibrobed info saw {} polls: {rows:?}", rows.len());
    grew("vibrobed info", &rows);

    let end = info(&file);
    assert_eq!(end["complete"], true);
    let total = end["series"]["rows"].as_u64().unwrap();
    assert!(rows.iter().all(|&n| n <= total));

    if let Some(child) = h5py {
        let out = child.wait_with_output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "h5py:\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let seen: Vec<u64> = stdout.lines().map(|l| l.trim().parse().unwrap()).collect();
        eprintln!("h5py saw {seen:?}");
        grew("h5py (swmr=True)", &seen);
        assert!(seen.iter().all(|&n| n <= total));
    }
}
