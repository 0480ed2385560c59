//! Parameter sweeps: `vibrobed sweep CASE --vary KEY=V1,V2,...` runs every point of the
//! product of the varied values, in parallel, one output file per point, and writes a
//! summary table (CSV and HDF5, [`crate::output::summary`]) that is rewritten, atomically,
//! as each point finishes.
//!
//! With `continuation`, the points are chained along the first varied key: each point
//! starts from the steady state of the one before it in that key's order (the paper's
//! parameter continuation), the first from the case's own initial state. A point whose
//! predecessor did not converge starts from the case's own initial state.
//!
//! On a scheduler instead: [`write_plan`] (`--plan DIR`) writes the same points as one
//! resolved case file each, `jobs.txt` (a `vibrobed run` line per point, or per chain with
//! `--continuation`, for GNU parallel) and `slurm.sh` (a Slurm job array over its lines);
//! [`collect`] (`--collect DIR`) builds the summary table from the point files the jobs
//! wrote, the same table the sweep writes.

use crate::discretization::colouring::serial_jacobians;
use crate::model::case::Case;
use crate::output::reader::{OutputFile, StoredSteady};
use crate::output::summary::write_summary;
pub use crate::output::summary::{PointResult, csv_text};
use crate::run::{RunError, RunOptions, run};
use anyhow::anyhow;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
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

/// Create the sweep's directory if needed, and refuse (without `force`) to overwrite the
/// point files, the summary or `extra` files in it.
fn check_dir(
    opts: &SweepOptions,
    points: &[Point],
    extra: &[PathBuf],
) -> Result<(PathBuf, PathBuf), RunError> {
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
            .chain(extra)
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

/// Which point a row is of: its place in the table, its values and its file.
struct RowId {
    index: usize,
    values: Vec<(String, String)>,
    file: PathBuf,
}

impl From<&Point> for RowId {
    fn from(p: &Point) -> Self {
        RowId {
            index: p.index,
            values: p.values.clone(),
            file: p.file.clone(),
        }
    }
}

/// The row of a point that has no result (yet): no roll, no steps, and `reason`.
fn empty_row(point: &RowId, started_from: Option<PathBuf>, reason: String) -> PointResult {
    PointResult {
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
        wall_seconds: 0.0,
        steps: 0,
        started_from,
        reason,
    }
}

/// Start `case` from the steady state in `from` when `from` holds a converged run, as a
/// continuation step does; otherwise (no file, not converged) the case keeps its own
/// `run.initial`, as a sweep's point whose predecessor did not converge. Returns whether
/// it starts from `from`.
pub fn continue_from(case: &mut Case, from: &Path) -> bool {
    let converged = OutputFile::open(from)
        .and_then(|f| f.steady())
        .is_ok_and(|s| s.complete().is_some_and(|i| i.converged));
    if converged {
        case.run.initial = from.display().to_string();
    }
    converged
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
        wall_seconds: start.elapsed().as_secs_f64(),
        ..empty_row(&point.into(), from.map(Path::to_path_buf), String::new())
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
    let (csv, h5) = check_dir(opts, &points, &[])?;
    let keys: Vec<String> = varies.iter().map(|v| v.key.clone()).collect();
    let chains = chains(&points, varies, opts.continuation);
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
                let r = serial_jacobians(|| run_point(p, from.as_deref(), opts));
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

/// The order the points run in: chains along the first key when continuing (each point
/// starts from the one before it), otherwise one point each.
fn chains<'p>(points: &'p [Point], varies: &[Vary], continuation: bool) -> Vec<Vec<&'p Point>> {
    if continuation {
        let first = varies[0].values.len();
        points.chunks(first).map(|c| c.iter().collect()).collect()
    } else {
        points.iter().map(|p| vec![p]).collect()
    }
}

/// The files of a plan in its directory.
pub const PLAN_FILE: &str = "plan.toml";
pub const JOBS_FILE: &str = "jobs.txt";
pub const SLURM_FILE: &str = "slurm.sh";
/// `kind` of a plan file.
const PLAN_KIND: &str = "vibrobed sweep plan";

/// `plan.toml`: what [`collect`] needs to know of the points.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanFile {
    kind: String,
    keys: Vec<String>,
    continuation: bool,
    points: Vec<PlannedPoint>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlannedPoint {
    values: Vec<String>,
    /// The resolved case file, the output file and the job's stderr.
    case: PathBuf,
    file: PathBuf,
    log: PathBuf,
    /// With continuation: the point file it starts from when that converged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    after: Option<PathBuf>,
}

/// A written plan.
#[derive(Clone, Debug)]
pub struct Plan {
    pub dir: PathBuf,
    pub points: usize,
    /// Lines of `jobs.txt`: points, or chains with continuation.
    pub jobs: usize,
    pub jobs_file: PathBuf,
    pub slurm_file: PathBuf,
}

/// A word for a POSIX shell: as it is when it is plain, else in single quotes.
fn shell_word(s: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_./=+-,:@%".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn shell_path(p: &Path) -> String {
    shell_word(&p.display().to_string())
}

/// Write `text` to a temporary file beside `path` and rename it into place.
fn write_atomically(path: &Path, text: &str) -> Result<(), RunError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            RunError::Runtime(anyhow!("cannot write {}: {e}", path.display()))
        })
}

/// `--plan DIR`: the sweep's points as a plan for a scheduler, in `opts.dir` (made
/// absolute, so the lines run from anywhere): a resolved case file per point
/// (`<point>.toml`), `jobs.txt` (one line per point, or per chain with continuation, each
/// a `vibrobed run` of the point's case file to its output file, its stderr to
/// `<point>.err`), `slurm.sh` (a job array over the lines) and `plan.toml` (for
/// [`collect`]). `jobs.txt` is written last. `vibrobed` is the running program.
pub fn write_plan(
    case_path: &Path,
    varies: &[Vary],
    opts: &SweepOptions,
) -> Result<Plan, RunError> {
    let input = RunError::Input;
    let dir = std::path::absolute(&opts.dir)
        .map_err(|e| input(anyhow!("--plan {}: {e}", opts.dir.display())))?;
    let opts = SweepOptions {
        dir: dir.clone(),
        ..opts.clone()
    };
    let points = plan(case_path, varies, &opts)?;
    let with = |p: &Point, ext: &str| p.file.with_extension(ext);
    let (jobs_file, slurm_file, plan_file) = (
        dir.join(JOBS_FILE),
        dir.join(SLURM_FILE),
        dir.join(PLAN_FILE),
    );
    let mut extra: Vec<PathBuf> = points
        .iter()
        .flat_map(|p| [with(p, "toml"), with(p, "err")])
        .collect();
    extra.extend([jobs_file.clone(), slurm_file.clone(), plan_file.clone()]);
    check_dir(&opts, &points, &extra)?;
    let program = std::env::current_exe()
        .map_err(|e| RunError::Runtime(anyhow!("cannot find the vibrobed program: {e}")))?;
    let mut planned = Vec::with_capacity(points.len());
    let mut lines = Vec::new();
    for chain in chains(&points, varies, opts.continuation) {
        let mut commands = Vec::with_capacity(chain.len());
        let mut after: Option<&Path> = None;
        for p in chain {
            let (case, log) = (with(p, "toml"), with(p, "err"));
            write_atomically(&case, &p.case.to_toml())?;
            let from = after
                .map(|f| format!(" --continue-from {}", shell_path(f)))
                .unwrap_or_default();
            // one thread, as a sweep's point and the Slurm task's one CPU: no Newton
            // solve alongside the march, so the same numbers as `vibrobed sweep`
            commands.push(format!(
                "RAYON_NUM_THREADS=1 {} run {} -o {} -q --force{from} 2> {}",
                shell_path(&program),
                shell_path(&case),
                shell_path(&p.file),
                shell_path(&log)
            ));
            planned.push(PlannedPoint {
                values: p.values.iter().map(|(_, v)| v.clone()).collect(),
                case,
                file: p.file.clone(),
                log,
                after: after.map(Path::to_path_buf),
            });
            after = Some(&p.file);
        }
        // a chain goes on after a point that did not converge: the next one then starts
        // from its own initial state (`--continue-from`), as in a sweep
        lines.push(commands.join(" ; "));
    }
    let plan = PlanFile {
        kind: PLAN_KIND.into(),
        keys: varies.iter().map(|v| v.key.clone()).collect(),
        continuation: opts.continuation,
        points: planned,
    };
    let text = toml::to_string(&plan)
        .map_err(|e| RunError::Runtime(anyhow!("cannot write {}: {e}", plan_file.display())))?;
    write_atomically(&plan_file, &text)?;
    let name = points
        .first()
        .map(|p| p.case.name.clone())
        .unwrap_or_default();
    let jobs_shown = shell_path(&jobs_file);
    let slurm = format!(
        "#!/bin/sh\n\
         # vibrobed sweep plan: a Slurm job array, task k runs line k + 1 of {JOBS_FILE}\n\
         #SBATCH --job-name={name}-sweep\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={out}\n\
         # add what your cluster asks for (--time, --partition, --account) here or to sbatch\n\
         set -eu\n\
         line=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" {jobs_shown})\n\
         if [ -z \"$line\" ]; then\n\
         \x20   echo \"no line $((SLURM_ARRAY_TASK_ID + 1)) in {jobs_shown}\" >&2\n\
         \x20   exit 2\n\
         fi\n\
         exec sh -c \"$line\"\n",
        last = lines.len() - 1,
        out = dir.join("slurm-%A_%a.out").display(),
    );
    write_atomically(&slurm_file, &slurm)?;
    write_atomically(&jobs_file, &(lines.join("\n") + "\n"))?;
    Ok(Plan {
        dir,
        points: points.len(),
        jobs: lines.len(),
        jobs_file,
        slurm_file,
    })
}

/// `run.initial` of a stored case (TOML).
fn stored_initial(case_toml: &str) -> Option<String> {
    let table: toml::Table = case_toml.parse().ok()?;
    let initial = table.get("run")?.as_table()?.get("initial")?;
    initial.as_str().map(str::to_string)
}

/// The `error: ...` line a job left in its stderr file, if any.
fn job_error(log: &Path) -> Option<String> {
    let text = std::fs::read_to_string(log).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix("error: "))
        .map(str::to_string)
}

/// The row of a planned point from what its job left: the output file's `/steady`, the
/// error it printed, or why there is neither. `after_converged`: the point it continues
/// from reached steady state.
fn collected_row(point: &RowId, planned: &PlannedPoint, after_converged: bool) -> PointResult {
    let started_from = planned.after.clone().filter(|_| after_converged);
    if let Some(e) = job_error(&planned.log) {
        return empty_row(point, started_from, e);
    }
    let file = &planned.file;
    if !file.exists() {
        return empty_row(point, None, format!("not run: no {}", file.display()));
    }
    let stored = OutputFile::open(file).and_then(|f| Ok((f.steady()?, f.case_toml()?)));
    let (steady, case_toml) = match stored {
        Ok(s) => s,
        Err(e) => return empty_row(point, None, format!("unreadable: {e}")),
    };
    let StoredSteady::Complete(s) = steady else {
        let why = format!(
            "not finished: {} has no complete /steady (still running, or killed: `vibrobed run --resume` continues it)",
            file.display()
        );
        return empty_row(point, None, why);
    };
    // the point started from the file its case names, when that is its predecessor's
    let initial = stored_initial(&case_toml);
    let started_from = planned
        .after
        .clone()
        .filter(|a| initial.as_deref() == Some(&*a.display().to_string()));
    PointResult {
        converged: s.converged,
        omega: s.omega,
        eye_r: s.eye_r,
        eye_z: s.eye_z,
        max_speed_ratio: s.max_speed_ratio,
        formation_time: (s.formation_time >= 0.0).then_some(s.formation_time),
        omega_extrapolated: s.estimate.as_ref().map(|e| e.omega),
        omega_error: s.estimate.as_ref().map(|e| e.omega_error),
        wall_seconds: s.wall_seconds,
        steps: s.steps as usize,
        ..empty_row(point, started_from, s.reason)
    }
}

/// `--collect DIR`: the summary of a plan's points from the files its jobs wrote, as
/// `summary.csv` and `summary.h5` in DIR: the table the sweep writes for the same points. A
/// point not run, not finished or failed before it wrote a file is a row with the reason
/// (its wall time 0).
pub fn collect(dir: &Path) -> Result<Summary, RunError> {
    let input = RunError::Input;
    let plan_file = dir.join(PLAN_FILE);
    let text = std::fs::read_to_string(&plan_file).map_err(|e| {
        input(anyhow!(
            "--collect {}: cannot read {}: {e} (write a plan with `vibrobed sweep CASE --vary ... --plan DIR`)",
            dir.display(),
            plan_file.display()
        ))
    })?;
    let plan: PlanFile = toml::from_str(&text)
        .ok()
        .filter(|p: &PlanFile| p.kind == PLAN_KIND)
        .ok_or_else(|| {
            input(anyhow!(
                "--collect {}: {} is not a vibrobed sweep plan",
                dir.display(),
                plan_file.display()
            ))
        })?;
    let mut results: Vec<PointResult> = Vec::with_capacity(plan.points.len());
    for (index, planned) in plan.points.iter().enumerate() {
        if planned.values.len() != plan.keys.len() {
            return Err(input(anyhow!(
                "--collect {}: point {index} of {} has {} values for {} keys",
                dir.display(),
                plan_file.display(),
                planned.values.len(),
                plan.keys.len()
            )));
        }
        let point = RowId {
            index,
            values: plan
                .keys
                .iter()
                .cloned()
                .zip(planned.values.clone())
                .collect(),
            file: planned.file.clone(),
        };
        let after_converged = planned
            .after
            .as_ref()
            .is_some_and(|a| results.iter().any(|r| &r.file == a && r.converged));
        results.push(collected_row(&point, planned, after_converged));
    }
    let (csv, h5) = (dir.join("summary.csv"), dir.join("summary.h5"));
    write_summary(&plan.keys, &results, &csv, &h5).map_err(RunError::Runtime)?;
    Ok(Summary {
        keys: plan.keys,
        results,
        csv,
        h5,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words_are_quoted_when_they_need_it() {
        assert_eq!(shell_word("/a/b-c_1.h5"), "/a/b-c_1.h5");
        assert_eq!(shell_word("/a b/c"), "'/a b/c'");
        assert_eq!(shell_word("it's"), "'it'\\''s'");
        assert_eq!(shell_word(""), "''");
    }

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
