//! Python in the tests (shared by the test files that include it with
//! `#[path = "common/python.rs"] mod python;`): the check that the modules a test needs
//! import, and the plain message of a test that skips without them.

// each including test file uses what it needs
#![allow(dead_code)]

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output};

/// Why `python3` cannot import `modules`, or `None` when it can.
pub fn missing(modules: &[&str]) -> Option<String> {
    let import = format!("import {}", modules.join(", "));
    match Command::new("python3").args(["-c", &import]).output() {
        Err(e) => Some(format!("python3 cannot be run: {e}")),
        Ok(out) if out.status.success() => None,
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            let last = stderr.lines().last().unwrap_or("").trim().to_string();
            Some(format!("`python3 -c \"{import}\"` failed: {last}"))
        }
    }
}

/// Says plainly that `test` skipped and why: on the process's stderr itself, which the
/// test harness does not capture, so that it shows in every `cargo test`.
pub fn skipped(test: &str, why: &str) {
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: {why} (`pip install vtk h5py xarray h5netcdf`, as .ci/run does)"
    );
}

/// Runs `python3 script args...` in `dir` and returns its output.
pub fn run(script: &Path, args: &[&Path], dir: &Path) -> Output {
    Command::new("python3")
        .arg(script)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}
