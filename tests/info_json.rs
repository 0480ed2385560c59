//! `vibrobed info FILE --json`: one JSON object whose facts are the file's, read here
//! straight from the HDF5 file (attributes and datasets), for a converged run with the
//! grid error estimate and for one stopped by its step budget (with the drift).

use std::path::Path;
use std::process::Command;

use serde_json::Value;

#[path = "common/h5.rs"]
mod h5;
use h5::{attr, attr_str, has_attr, read};
#[path = "common/info.rs"]
mod info;
use info::info_json;
use vibrobed::output::layout::{ENERGY_ATTRS, ESTIMATE_ATTRS};

const CASE: &str = "cases/paper-vb1.14.toml";
const SMALL: [&str; 4] = ["--set", "grid.nr=6", "--set", "grid.nz=12"];

fn vibrobed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
}

fn run(file: &Path, extra: &[&str]) {
    let out = vibrobed()
        .args(["run", CASE, "-q", "-o"])
        .arg(file)
        .args(SMALL)
        .args(extra)
        .output()
        .unwrap();
    assert!(file.exists(), "{}", String::from_utf8_lossy(&out.stderr));
}

fn f64_of(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {v}"))
}

/// The facts every file has: the root attributes, the grid, the series and snapshots.
fn check_common(file: &Path, v: &Value) {
    assert_eq!(v["file"], file.display().to_string());
    let case = attr_str(file, "/", "case");
    let name: toml::Table = case.parse().unwrap();
    assert_eq!(v["case"], name["name"].as_str().unwrap());
    assert_eq!(v["closure"], attr_str(file, "/", "closure"));
    assert_eq!(v["version"], attr_str(file, "/", "version"));
    assert_eq!(v["format"], attr_str(file, "/", "format"));
    assert_eq!(v["complete"], attr(file, "/", "complete") == 1.0);
    assert_eq!(v["grid"]["nr"], read(file, "grid/r").len());
    assert_eq!(v["grid"]["nz"], read(file, "grid/z").len());
    for key in ["r_ratio", "z_ratio"] {
        // /grid's attribute, absent (1) on a uniform grid
        let stored = if has_attr(file, "grid", key) {
            attr(file, "grid", key)
        } else {
            1.0
        };
        assert_eq!(f64_of(&v["grid"], key), stored, "{key}");
    }
    let time = read(file, "series/time");
    let s = &v["series"];
    assert_eq!(s["rows"], time.len());
    assert_eq!(f64_of(s, "t_first"), time[0]);
    assert_eq!(f64_of(s, "t_last"), *time.last().unwrap());
    assert_eq!(
        f64_of(s, "residual_last"),
        *read(file, "series/residual").last().unwrap()
    );
    assert!(s["lengths"].is_null());
    let snapshots = read(file, "snapshots/time");
    let k = &v["snapshots"];
    assert_eq!(k["count"], snapshots.len());
    assert_eq!(f64_of(k, "t_first"), snapshots[0]);
    assert_eq!(f64_of(k, "t_last"), *snapshots.last().unwrap());
}

/// `/steady`'s attributes.
fn check_steady(file: &Path, steady: &Value) {
    assert_eq!(steady["state"], "complete");
    assert_eq!(
        steady["converged"],
        attr(file, "steady", "converged") == 1.0
    );
    assert_eq!(steady["reason"], attr_str(file, "steady", "reason"));
    assert_eq!(steady["steps"], attr(file, "steady", "steps") as u64);
    for key in [
        "residual",
        "time",
        "wall_seconds",
        "eye_r",
        "eye_z",
        "omega",
        "max_speed_ratio",
    ] {
        assert_eq!(f64_of(steady, key), attr(file, "steady", key), "{key}");
    }
    let formation = attr(file, "steady", "formation_time");
    if formation >= 0.0 {
        assert_eq!(f64_of(steady, "formation_time"), formation);
    } else {
        assert!(steady["formation_time"].is_null());
    }
    // the energy budget: the input, and the rest as fractions of it
    let energy = &steady["energy"];
    let keys = [
        "base_input",
        "wall_loss",
        "collisional_dissipation",
        "viscous_heating",
        "pressure_work",
        "advection",
        "inertia_floor",
        "rate",
        "imbalance",
    ];
    for (key, name) in keys.into_iter().zip(ENERGY_ATTRS) {
        assert_eq!(f64_of(energy, key), attr(file, "steady", name), "{key}");
    }
}

/// On a stretched grid (its estimate on the merged pairs of cells, 3 x 6).
#[test]
fn converged_run_with_its_error_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("estimate.h5");
    let stretched = ["--set", "grid.r_ratio=0.5", "--set", "grid.z_ratio=4"];
    run(&file, &stretched);
    let v = info_json(&file);
    check_common(&file, &v);
    assert_eq!(attr(&file, "grid", "z_ratio"), 4.0);
    assert_eq!(f64_of(&v["grid"], "r_ratio"), 0.5);
    let out = vibrobed().arg("info").arg(&file).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("6 x 12, stretched: r_ratio 0.5 (wall column / axis column), z_ratio 4"),
        "{text}"
    );
    let steady = &v["steady"];
    check_steady(&file, steady);
    assert_eq!(steady["converged"], true);
    assert!(steady["drift"].is_null());
    let e = &steady["estimate"];
    assert_eq!(
        e["coarse_grid"],
        attr_str(&file, "steady", "estimate_coarse_grid")
    );
    assert_eq!(e["coarse_grid"], "3x6");
    for key in ESTIMATE_ATTRS {
        assert_eq!(f64_of(e, key), attr(&file, "steady", key), "{key}");
    }
}

#[test]
fn run_out_of_steps_with_its_drift() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("short.h5");
    let budget = [
        "--set",
        "run.error_estimate=false",
        "--set",
        "run.max_steps=100",
        "--set",
        "run.initial=rest",
        // marched only: a Newton finish would reach steady state within the budget
        "--set",
        "run.finish=march",
        // on the uniform grid, whose file has no ratios (the case's are 4 and 0.7)
        "--set",
        "grid.z_ratio=1",
        "--set",
        "grid.r_ratio=1",
    ];
    run(&file, &budget);
    let v = info_json(&file);
    check_common(&file, &v);
    assert!(!has_attr(&file, "grid", "z_ratio") && !has_attr(&file, "grid", "r_ratio"));
    let steady = &v["steady"];
    check_steady(&file, steady);
    assert_eq!(steady["converged"], false);
    assert!(steady["estimate"].is_null());
    // the drift, recomputed from the series: over rows with t >= (t_first + t_last) / 2,
    // the largest |Omega* / Omega*_last - 1|
    let (time, omega) = (read(&file, "series/time"), read(&file, "series/omega"));
    let from = 0.5 * (time[0] + time.last().unwrap());
    let last = *omega.last().unwrap();
    let drift = time
        .iter()
        .zip(&omega)
        .filter(|(t, _)| **t >= from)
        .map(|(_, w)| ((w - last) / last).abs())
        .fold(0.0, f64::max);
    let d = &steady["drift"];
    assert_eq!(f64_of(d, "from"), from);
    assert_eq!(f64_of(d, "relative"), drift);
    assert!(drift > 0.0);

    // the text says the same
    let out = vibrobed().arg("info").arg(&file).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("converged:    0 (no)"), "{text}");
    assert!(text.contains("drift:"), "{text}");
}
