//! Parameter sweeps: `vibrobed sweep CASE --vary KEY=V1,V2,...` runs every point of the
//! product of the varied values, in parallel, one output file per point, and writes a
//! summary table (CSV and HDF5, [`crate::output::summary`]) that is rewritten, atomically,
//! as each point finishes.
//!
//! With `continuation`, the points are chained along the first varied key: each point
//! starts from the steady state of the one before it in that key's order (the paper's
//! parameter continuation), the first from the case's own initial state. A point whose
//! predecessor did not converge starts from the case's own initial state.

use crate::model::case::Case;
use crate::output::summary::write_summary;
pub use crate::output::summary::{PointResult, csv_text};
use crate::run::{RunError, RunOptions, run};
use anyhow::anyhow;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Mutex;

/// One `--vary KEY=V1,V2,...`.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    pub key: String,
    pub values: Vec<String>,
}

impl FromStr for Vary {
    type Err = String;
    fn from_str(arg: &str) -> Result<Self, String> {
        let (key, values) = arg.split_once('=').ok_or_else(|| {
            format!("--vary {arg}: expected KEY=V1,V2,... e.g. restitution.wall=1.0,0.8")
        })?;
        let key = key.trim().to_string();
        let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
        if key.is_empty() || values.iter().any(|v| v.is_empty()) {
            return Err(format!(
                "--vary {arg}: expected KEY=V1,V2,... with a key and no empty value"
            ));
        }
        Ok(Vary { key, values })
    }
}

/// How a sweep runs.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Directory of the point files and the summary (created if missing; its parent must
    /// exist).
    pub dir: PathBuf,
    /// Points run at once.
    pub jobs: usize,
    /// Start each point from its neighbour's steady state (along the first varied key).
    pub continuation: bool,
    /// Overwrite existing point files and summary.
    pub force: bool,
    /// Overrides applied to every point before the varied keys.
    pub sets: Vec<String>,
    /// No per-point progress lines.
    pub quiet: bool,
}

/// One point of a sweep.
#[derive(Clone, Debug)]
pub struct Point {
    /// Position in the table (the first key varies fastest).
    pub index: usize,
    /// (key, value) of every varied key.
    pub values: Vec<(String, String)>,
    pub case: Case,
    pub file: PathBuf,
}

/// The finished sweep.
#[derive(Clone, Debug)]
pub struct Summary {
    pub keys: Vec<String>,
    pub results: Vec<PointResult>,
    pub csv: PathBuf,
    pub h5: PathBuf,
}

impl Summary {
    pub fn all_converged(&self) -> bool {
        self.results.iter().all(|r| r.converged)
    }
}

pub use crate::output::format::slug;

/// Default sweep directory: `output/<case name>-sweep`.
pub fn default_dir(case: &Case) -> PathBuf {
    Path::new("output").join(format!("{}-sweep", case.name))
}

/// Every point of the product, each case loaded and checked (bad values are input errors
/// before anything runs).
pub fn plan(
    case_path: &Path,
    varies: &[Vary],
    opts: &SweepOptions,
) -> Result<Vec<Point>, RunError> {
    let input = RunError::Input;
    if varies.is_empty() {
        return Err(input(anyhow!(
            "sweep: give at least one --vary KEY=V1,V2,..."
        )));
    }
    for (k, v) in varies.iter().enumerate() {
        if varies[..k].iter().any(|w| w.key == v.key) {
            return Err(input(anyhow!("--vary {}: the key is varied twice", v.key)));
        }
        if opts.continuation && v.key == "run.initial" {
            return Err(input(anyhow!(
                "--vary run.initial cannot be combined with --continuation, which sets it"
            )));
        }
    }
    let total: usize = varies.iter().map(|v| v.values.len()).product();
    let mut points = Vec::with_capacity(total);
    for index in 0..total {
        // mixed radix, the first key fastest
        let mut rest = index;
        let mut values = Vec::with_capacity(varies.len());
        for v in varies {
            values.push((v.key.clone(), v.values[rest % v.values.len()].clone()));
            rest /= v.values.len();
        }
        let mut sets = opts.sets.clone();
        sets.extend(values.iter().map(|(k, v)| format!("{k}={v}")));
        let case = Case::load(case_path, &sets).map_err(|e| {
            let which: Vec<String> = values.iter().map(|(k, v)| format!("{k}={v}")).collect();
            input(anyhow!("sweep point {}: {e}", which.join(" ")))
        })?;
        let name: Vec<String> = values
            .iter()
            .map(|(k, v)| format!("{}={}", slug(k), slug(v)))
            .collect();
        let file = opts
            .dir
            .join(format!("{}-{}.h5", case.name, name.join("-")));
        points.push(Point {
            index,
            values,
            case,
            file,
        });
    }
    Ok(points)
}

fn check_dir(opts: &SweepOptions, points: &[Point]) -> Result<(PathBuf, PathBuf), RunError> {
    let input = RunError::Input;
    let dir = &opts.dir;
    if dir.exists() && !dir.is_dir() {
        return Err(input(anyhow!(
            "-o {}: is a file, not a directory",
            dir.display()
        )));
    }
    if !dir.exists() {
        let parent = dir
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !parent.is_dir() {
            return Err(input(anyhow!(
                "-o {}: directory {} does not exist",
                dir.display(),
                parent.display()
            )));
        }
        std::fs::create_dir(dir)
            .map_err(|e| input(anyhow!("-o {}: cannot create it: {e}", dir.display())))?;
    }
    let csv = dir.join("summary.csv");
    let h5 = dir.join("summary.h5");
    if !opts.force {
        let existing: Vec<String> = points
            .iter()
            .map(|p| &p.file)
            .chain([&csv, &h5])
            .filter(|f| f.exists())
            .map(|f| f.display().to_string())
            .collect();
        if let Some(first) = existing.first() {
            return Err(input(anyhow!(
                "sweep output {first} exists ({} file(s) in {}); pass --force to overwrite",
                existing.len(),
                dir.display()
            )));
        }
    }
    Ok((csv, h5))
}

/// Run one point; failures of the run become a not-converged row.
fn run_point(point: &Point, from: Option<&Path>, opts: &SweepOptions) -> PointResult {
    let start = std::time::Instant::now();
    let mut case = point.case.clone();
    if let Some(f) = from {
        case.run.initial = f.display().to_string();
    }
    let result = run(
        &case,
        &RunOptions {
            force: opts.force,
            ..RunOptions::new(point.file.clone())
        },
    );
    let base = PointResult {
        index: point.index,
        values: point.values.clone(),
        file: point.file.clone(),
        converged: false,
        omega: f64::NAN,
        eye_r: f64::NAN,
        eye_z: f64::NAN,
        max_speed_ratio: f64::NAN,
        formation_time: None,
        omega_extrapolated: None,
        omega_error: None,
        wall_seconds: start.elapsed().as_secs_f64(),
        steps: 0,
        started_from: from.map(Path::to_path_buf),
        reason: String::new(),
    };
    match result {
        Ok(report) => {
            let o = &report.outcome;
            PointResult {
                converged: o.converged(),
                omega: report.roll.omega,
                eye_r: report.roll.eye_r,
                eye_z: report.roll.eye_z,
                max_speed_ratio: report.roll.max_speed_ratio,
                formation_time: report.formation_time,
                omega_extrapolated: report.estimate.as_ref().ok().map(|e| e.omega),
                omega_error: report.estimate.as_ref().ok().map(|e| e.omega_error),
                wall_seconds: o.wall_seconds,
                steps: o.steps,
                reason: crate::output::reason(o.failure.as_ref()),
                ..base
            }
        }
        Err(e) => PointResult {
            reason: format!("{e}"),
            ..base
        },
    }
}

/// Run the sweep.
pub fn sweep(case_path: &Path, varies: &[Vary], opts: &SweepOptions) -> Result<Summary, RunError> {
    let points = plan(case_path, varies, opts)?;
    let (csv, h5) = check_dir(opts, &points)?;
    let keys: Vec<String> = varies.iter().map(|v| v.key.clone()).collect();
    // chains along the first key when continuing, otherwise one point each
    let first = varies[0].values.len();
    let chains: Vec<Vec<&Point>> = if opts.continuation {
        points.chunks(first).map(|c| c.iter().collect()).collect()
    } else {
        points.iter().map(|p| vec![p]).collect()
    };
    let done: Mutex<Vec<PointResult>> = Mutex::new(Vec::new());
    let total = points.len();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|e| {
            RunError::Runtime(anyhow!("cannot start {} worker threads: {e}", opts.jobs))
        })?;
    let failure: Mutex<Option<String>> = Mutex::new(None);
    pool.install(|| {
        chains.par_iter().for_each(|chain| {
            let mut from: Option<PathBuf> = None;
            for p in chain {
                let r = run_point(p, from.as_deref(), opts);
                from = r.converged.then(|| r.file.clone());
                let mut all = done.lock().expect("no thread panicked holding the lock");
                if !opts.quiet {
                    let which: Vec<String> =
                        r.values.iter().map(|(k, v)| format!("{k}={v}")).collect();
                    let what = if r.converged {
                        format!(
                            "Omega* = {:.4}, eye ({:.2}, {:.2}), {:.2} s",
                            r.omega, r.eye_r, r.eye_z, r.wall_seconds
                        )
                    } else {
                        r.reason.clone()
                    };
                    eprintln!("[{}/{total}] {}: {what}", all.len() + 1, which.join(" "));
                }
                all.push(r);
                all.sort_by_key(|r| r.index);
                if let Err(e) = write_summary(&keys, &all, &csv, &h5) {
                    failure
                        .lock()
                        .expect("no thread panicked holding the lock")
                        .get_or_insert(format!("{e:#}"));
                }
            }
        });
    });
    if let Some(e) = failure.into_inner().expect("lock") {
        return Err(RunError::Runtime(anyhow!(e)));
    }
    Ok(Summary {
        keys,
        results: done.into_inner().expect("lock"),
        csv,
        h5,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vary_parses_and_refuses_empty_values() {
        let v: Vary = "restitution.wall=1.0, 0.9,0.8".parse().unwrap();
        assert_eq!(v.key, "restitution.wall");
        assert_eq!(v.values, ["1.0", "0.9", "0.8"]);
        for bad in ["restitution.wall", "=1,2", "drive.vb=1,,2", "drive.vb="] {
            let e = bad.parse::<Vary>().unwrap_err();
            assert!(e.contains("--vary"), "{bad}: {e}");
        }
    }
}
