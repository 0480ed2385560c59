//! Running `vibrobed run` in the tests (shared by the test files that include it with
//! `#[path = "common/run.rs"] mod run;`).

// each including test file uses what it needs
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

/// Runs `vibrobed run CASE -q -o FILE ARGS...`, asserts that it succeeded (showing its
/// stderr if not) and returns what it printed (the summary).
pub fn run_case(case: &str, file: &Path, args: &[&str]) -> String {
    run_case_env(case, file, args, &[])
}

/// [`run_case`] with environment variables set, e.g. `RAYON_NUM_THREADS=1` for a run on
/// one thread (no Newton solve alongside the march).
pub fn run_case_env(case: &str, file: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .envs(env.iter().copied())
        .args(["run", case, "-q", "-o"])
        .arg(file)
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "vibrobed run {case} {args:?}:\n{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// `--set` for each of `sets`.
pub fn sets<'a>(sets: &[&'a str]) -> Vec<&'a str> {
    sets.iter().flat_map(|s| ["--set", s]).collect()
}
