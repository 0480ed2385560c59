//! Parameter sweeps: `vibrobed sweep CASE --vary KEY=V1,V2,...` runs every point of the
//! product of the varied values, in parallel, one output file per point, and writes a
//! summary table (CSV and HDF5) that is rewritten, atomically, as each point finishes.
//!
//! With `continuation`, the points are chained along the first varied key: each point
//! starts from the steady state of the one before it in that key's order (the paper's
//! parameter continuation), the first from the case's own initial state. A point whose
//! predecessor did not converge starts from the case's own initial state.

use crate::model::case::Case;
use crate::run::{Method, RunError, RunOptions, run};
use anyhow::anyhow;
use hdf5::types::VarLenUnicode;
use rayon::prelude::*;
use std::fmt::Write as _;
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

/// What one point gave.
#[derive(Clone, Debug)]
pub struct PointResult {
    pub index: usize,
    pub values: Vec<(String, String)>,
    pub file: PathBuf,
    pub converged: bool,
    /// Steady Omega*, eye and max |u|/sqrt(T); NaN when the run failed before it had a
    /// state (e.g. its initial column did not converge).
    pub omega: f64,
    pub eye_r: f64,
    pub eye_z: f64,
    pub max_speed_ratio: f64,
    /// Roll formation time, or None (no roll, not converged, or started with the roll).
    pub formation_time: Option<f64>,
    /// With `run.error_estimate`: the extrapolated Omega* and the estimated error of
    /// `omega`.
    pub omega_extrapolated: Option<f64>,
    pub omega_error: Option<f64>,
    pub wall_seconds: f64,
    pub steps: usize,
    /// The file the point started from (continuation), if any.
    pub started_from: Option<PathBuf>,
    /// [`crate::output::STEADY_REACHED`] or why not.
    pub reason: String,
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

/// File-name-safe form of a value.
pub fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_' | '+') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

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
            output: point.file.clone(),
            force: opts.force,
            quiet: true,
            method: Method::Bdf,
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

fn opt(x: Option<f64>) -> f64 {
    x.unwrap_or(-1.0)
}

/// The CSV text of a summary.
pub fn csv_text(keys: &[String], rows: &[PointResult]) -> String {
    let mut s = String::new();
    let quote = |x: &str| {
        if x.contains([',', '"', '\n']) {
            format!("\"{}\"", x.replace('"', "\"\"").replace('\n', " "))
        } else {
            x.to_string()
        }
    };
    let _ = writeln!(
        s,
        "{},converged,omega,eye_r,eye_z,max_speed_ratio,formation_time,omega_extrapolated,omega_error,wall_seconds,steps,started_from,file,reason",
        keys.iter().map(|k| quote(k)).collect::<Vec<_>>().join(",")
    );
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x:.6e}")
        } else {
            String::new()
        }
    };
    for r in rows {
        let vals: Vec<String> = r.values.iter().map(|(_, v)| quote(v)).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{:.3},{},{},{},{}",
            vals.join(","),
            u8::from(r.converged),
            num(r.omega),
            num(r.eye_r),
            num(r.eye_z),
            num(r.max_speed_ratio),
            r.formation_time.map(num).unwrap_or_default(),
            r.omega_extrapolated.map(num).unwrap_or_default(),
            r.omega_error.map(num).unwrap_or_default(),
            r.wall_seconds,
            r.steps,
            quote(
                &r.started_from
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default()
            ),
            quote(&r.file.display().to_string()),
            quote(&r.reason),
        );
    }
    s
}

/// Write both summary files, each to a temporary name renamed over the old one, so a
/// reader never sees half a table.
fn write_summary(
    keys: &[String],
    rows: &[PointResult],
    csv: &Path,
    h5: &Path,
) -> anyhow::Result<()> {
    let tmp = csv.with_extension("csv.tmp");
    std::fs::write(&tmp, csv_text(keys, rows))
        .and_then(|_| std::fs::rename(&tmp, csv))
        .map_err(|e| anyhow!("cannot write {}: {e}", csv.display()))?;
    let tmp = h5.with_extension("h5.tmp");
    write_summary_h5(keys, rows, &tmp)
        .map_err(|e| anyhow!("cannot write {}: {e}", h5.display()))?;
    std::fs::rename(&tmp, h5).map_err(|e| anyhow!("cannot write {}: {e}", h5.display()))?;
    Ok(())
}

/// Layout of `summary.h5`: root attributes `kind = "vibrobed sweep summary"`, `keys`
/// (the varied keys, one per line) and `points`; under `/values/<key>` each point's value as
/// a string and, when every value of the key is a number, `/numeric/<key>` (f64); then
/// `converged` (u8), `omega`, `eye_r`, `eye_z`, `max_speed_ratio`, `formation_time` (-1:
/// none), `omega_extrapolated` (NaN: no estimate), `omega_error` (-1: no estimate),
/// `wall_seconds` (f64), `steps` (u64), `file`, `started_from`, `reason` (strings).
/// Omega*, the eye and max |u|/sqrt(T) are NaN for a point that failed before it had a
/// state.
fn write_summary_h5(keys: &[String], rows: &[PointResult], path: &Path) -> anyhow::Result<()> {
    let f = hdf5::File::create(path)?;
    let text = |s: &str| VarLenUnicode::from_str(s).map_err(|e| anyhow!("{e}"));
    f.new_attr::<VarLenUnicode>()
        .create("kind")?
        .write_scalar(&text("vibrobed sweep summary")?)?;
    f.new_attr::<VarLenUnicode>()
        .create("keys")?
        .write_scalar(&text(&keys.join("\n"))?)?;
    f.new_attr::<u64>()
        .create("points")?
        .write_scalar(&(rows.len() as u64))?;
    let values = f.create_group("values")?;
    let numeric = f.create_group("numeric")?;
    for (k, key) in keys.iter().enumerate() {
        let strings: Vec<VarLenUnicode> = rows
            .iter()
            .map(|r| text(&r.values[k].1))
            .collect::<anyhow::Result<_>>()?;
        values
            .new_dataset_builder()
            .with_data(&strings)
            .create(key.as_str())?;
        let nums: Option<Vec<f64>> = rows.iter().map(|r| r.values[k].1.parse().ok()).collect();
        if let Some(nums) = nums {
            numeric
                .new_dataset_builder()
                .with_data(&nums)
                .create(key.as_str())?;
        }
    }
    let col = |name: &str, v: Vec<f64>| -> anyhow::Result<()> {
        f.new_dataset_builder().with_data(&v).create(name)?;
        Ok(())
    };
    let conv: Vec<u8> = rows.iter().map(|r| u8::from(r.converged)).collect();
    f.new_dataset_builder()
        .with_data(&conv)
        .create("converged")?;
    col("omega", rows.iter().map(|r| r.omega).collect())?;
    col("eye_r", rows.iter().map(|r| r.eye_r).collect())?;
    col("eye_z", rows.iter().map(|r| r.eye_z).collect())?;
    col(
        "max_speed_ratio",
        rows.iter().map(|r| r.max_speed_ratio).collect(),
    )?;
    col(
        "formation_time",
        rows.iter().map(|r| opt(r.formation_time)).collect(),
    )?;
    col(
        "omega_extrapolated",
        rows.iter()
            .map(|r| r.omega_extrapolated.unwrap_or(f64::NAN))
            .collect(),
    )?;
    col(
        "omega_error",
        rows.iter().map(|r| opt(r.omega_error)).collect(),
    )?;
    col(
        "wall_seconds",
        rows.iter().map(|r| r.wall_seconds).collect(),
    )?;
    let steps: Vec<u64> = rows.iter().map(|r| r.steps as u64).collect();
    f.new_dataset_builder().with_data(&steps).create("steps")?;
    for (name, get) in [
        (
            "file",
            &(|r: &PointResult| r.file.display().to_string()) as &dyn Fn(&PointResult) -> String,
        ),
        ("started_from", &|r: &PointResult| {
            r.started_from
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default()
        }),
        ("reason", &|r: &PointResult| r.reason.clone()),
    ] {
        let v: Vec<VarLenUnicode> = rows
            .iter()
            .map(|r| text(&get(r)))
            .collect::<anyhow::Result<_>>()?;
        f.new_dataset_builder().with_data(&v).create(name)?;
    }
    f.flush()?;
    Ok(())
}

/// A sweep summary read back (for `vibrobed plot`).
#[derive(Clone, Debug)]
pub struct StoredSummary {
    pub keys: Vec<String>,
    /// Per key, the values as strings.
    pub values: Vec<Vec<String>>,
    pub converged: Vec<bool>,
    pub omega: Vec<f64>,
    pub eye_r: Vec<f64>,
    pub eye_z: Vec<f64>,
    pub max_speed_ratio: Vec<f64>,
    /// Each point's output file, as written by the sweep.
    pub files: Vec<String>,
}

/// Whether an HDF5 file is a sweep summary.
pub fn is_summary(path: &Path) -> bool {
    hdf5::File::open(path)
        .ok()
        .and_then(|f| f.attr("kind").ok())
        .and_then(|a| a.read_scalar::<VarLenUnicode>().ok())
        .is_some_and(|k| k.as_str() == "vibrobed sweep summary")
}

/// Read a `summary.h5`.
pub fn read_summary(path: &Path) -> anyhow::Result<StoredSummary> {
    let f = hdf5::File::open(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let keys: Vec<String> = f
        .attr("keys")?
        .read_scalar::<VarLenUnicode>()?
        .as_str()
        .lines()
        .map(str::to_string)
        .collect();
    let mut values = Vec::new();
    for k in &keys {
        let v: Vec<VarLenUnicode> = f.dataset(&format!("values/{k}"))?.read_raw()?;
        values.push(v.iter().map(|s| s.as_str().to_string()).collect());
    }
    let conv: Vec<u8> = f.dataset("converged")?.read_raw()?;
    let files: Vec<VarLenUnicode> = f.dataset("file")?.read_raw()?;
    Ok(StoredSummary {
        files: files.iter().map(|s| s.as_str().to_string()).collect(),
        max_speed_ratio: f.dataset("max_speed_ratio")?.read_raw()?,
        keys,
        values,
        converged: conv.iter().map(|&c| c == 1).collect(),
        omega: f.dataset("omega")?.read_raw()?,
        eye_r: f.dataset("eye_r")?.read_raw()?,
        eye_z: f.dataset("eye_z")?.read_raw()?,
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

    #[test]
    fn csv_quotes_and_leaves_missing_values_empty() {
        let r = PointResult {
            index: 0,
            values: vec![("model.closure".into(), "garzo-dufty".into())],
            file: "a,b.h5".into(),
            converged: false,
            omega: f64::NAN,
            eye_r: 1.0,
            eye_z: 2.0,
            max_speed_ratio: 0.5,
            formation_time: None,
            omega_extrapolated: None,
            omega_error: None,
            wall_seconds: 1.5,
            steps: 3,
            started_from: None,
            reason: "step size collapsed, \"here\"".into(),
        };
        let text = csv_text(&["model.closure".into()], &[r]);
        let line = text.lines().nth(1).unwrap();
        assert!(line.starts_with("garzo-dufty,0,,1.000000e0,"), "{line}");
        assert!(line.contains("\"a,b.h5\""), "{line}");
        assert!(
            line.ends_with("\"step size collapsed, \"\"here\"\"\""),
            "{line}"
        );
    }
}
