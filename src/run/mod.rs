//! One run of a case, end to end: the initial state, the time loop with its output writer
//! and progress bar hung on it as an observer, and the steady state written at the end.

pub mod continuation;
pub mod initial;
mod observer;
pub mod stability;

pub use observer::INTERRUPT;
use observer::{Interruptible, RunObserver, progress_bar, write_behind};

use crate::diagnostics::estimate::Estimate;
use crate::diagnostics::{
    CONTRAST_HEIGHTS, Roll, eta_contrast, field_set, formation_time, formed_before,
    mean_flow_energy, roll, roll_drift,
};
use crate::discretization::balances::{EnergyBudget, Model};
use crate::discretization::grid::{Dir, Grid};
use crate::discretization::restrict::restrict;
use crate::model::case::{Case, Initial};
use crate::output::layout::StartInfo;
use crate::output::{Meta, SeriesRow, SteadyInfo, Writer, read_last_state};
use crate::solver::march::{
    Alongside, Failure, Outcome, Settings, Silent, integrate, integrate_alongside,
};
use crate::solver::schedule::SnapshotSchedule;
use anyhow::{Context, Result, anyhow, bail};
use std::path::{Path, PathBuf};

/// Where and how a run writes.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub output: PathBuf,
    /// Overwrite an existing output file.
    pub force: bool,
    /// No progress bar.
    pub quiet: bool,
    pub method: Method,
    /// Print a trace line per step (time, step size, LU factorizations, Newton iterations)
    /// on stderr; the profile itself is always in the report.
    pub profile: bool,
}

impl RunOptions {
    /// Write to `output` (not over an existing file), quietly, by the BDF march.
    pub fn new(output: PathBuf) -> Self {
        RunOptions {
            output,
            force: false,
            quiet: true,
            method: Method::Bdf,
            profile: false,
        }
    }
}

/// How the steady state is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// March the unsteady equations in time with BDF until they stop changing.
    Bdf,
    /// Solve the discrete steady equations directly by Newton's method (with the mass
    /// constraint), from the same initial state: the baseline the time march is measured
    /// against.
    Newton,
}

/// What a run reports at the end.
pub struct Report {
    pub case_name: String,
    /// The case's steady-state tolerance.
    pub steady_tol: f64,
    /// The run was solved on one radial column (elastic wall, uniform start).
    pub reduced: bool,
    pub path: PathBuf,
    pub outcome: Outcome,
    pub roll: Roll,
    /// The grid-error estimate (`run.error_estimate`), or why there is none.
    pub estimate: Result<Estimate, String>,
    /// The case asked for the estimate.
    pub error_estimate_requested: bool,
    /// The estimate was made on the thread of the Newton solve alongside the march, while
    /// the march went on (of that solve's steady state, which the march took).
    pub estimate_alongside: bool,
    /// How long after the initial state Omega* first reached 90% of its steady value
    /// (converged runs with a roll).
    pub formation_time: Option<f64>,
    /// For a run that did not converge but has a roll: since when, and by how much at most
    /// (relative), Omega* has differed from its last value ([`roll_drift`]).
    pub roll_drift: Option<(f64, f64)>,
    /// The energy budget of the final state (docs/model.md#energy-budget).
    pub energy: EnergyBudget,
    /// The initial state the run started from.
    pub start: StartInfo,
    pub model: Model,
}

/// One `/series` row of a state.
fn series_row(model: &Model, time: f64, residual: f64, y: &[f64]) -> SeriesRow {
    series_row_with(model, time, residual, y, &roll(model, y))
}

/// [`series_row`] with the state's roll given.
fn series_row_with(model: &Model, time: f64, residual: f64, y: &[f64], r: &Roll) -> SeriesRow {
    SeriesRow {
        time,
        residual,
        mass: model.particles(y),
        mean_flow_energy: mean_flow_energy(model, y),
        eye_r: r.eye_r,
        eye_z: r.eye_z,
        omega: r.omega,
        eta_contrast: CONTRAST_HEIGHTS.map(|z| eta_contrast(model, y, z)),
        energy: model.energy_budget(y),
    }
}

/// Default output path: `output/<case name>.h5`.
pub fn default_output(case: &Case) -> PathBuf {
    Path::new("output").join(format!("{}.h5", case.name))
}

/// The model of a case, with its near-vacuum regularization.
pub fn model_of(case: &Case) -> Model {
    Model::new(Grid::for_case(case), case.physics())
}

/// Solver settings of a case.
pub fn settings(case: &Case) -> Settings {
    Settings {
        t_end: case.run.t_end,
        steady_tol: case.run.steady_tol,
        snapshots: SnapshotSchedule::new(
            case.run.snapshot_every,
            case.run.snapshots_per_decade as u32,
        ),
        rtol: case.run.rtol,
        max_steps: case.run.max_steps as usize,
        finish: case.run.finish,
    }
}

/// The initial state of a run, where it came from, and whether the bed can be run at all.
#[derive(Debug)]
pub struct Start {
    pub y: Vec<f64>,
    pub time: f64,
    /// `column`, `rest` or `file`, and why when it is not the case's own `run.initial`.
    pub info: StartInfo,
    /// Set when the start shows the bed has no admissible state (its elastic-wall column
    /// packs above the maximum): the run writes `y` and this failure, and stops.
    pub failure: Option<Failure>,
}

impl Start {
    fn new(y: Vec<f64>, time: f64, kind: &str, note: String) -> Self {
        Start {
            y,
            time,
            info: StartInfo {
                kind: kind.into(),
                note,
            },
            failure: None,
        }
    }
}

/// The initial state vector and its time ([`start`], where a bed that cannot start is an
/// error).
pub fn initial_state(case: &Case, model: &Model) -> Result<(Vec<f64>, f64)> {
    let s = start(case, model)?;
    match s.failure {
        Some(f) => bail!("{f}"),
        None => Ok((s.y, s.time)),
    }
}

/// The initial state of `case` (`run.initial`). The column start marches the elastic-wall
/// column to steady state; when that march stalls, the column is solved by continuation
/// from an easier bed ([`continuation`]), and when that fails too the run starts from rest
/// (`info` says which, and why); when the column packs above the maximum the bed is
/// inadmissible (`failure`).
pub fn start(case: &Case, model: &Model) -> Result<Start> {
    match case.initial() {
        Initial::Rest => Ok(Start::new(
            initial::rest(model, case.bed.particles),
            0.0,
            "rest",
            String::new(),
        )),
        Initial::Column => {
            let out =
                initial::solve_column(model, case.bed.particles, &settings(case), &mut Silent);
            // quiescent: the column's residual vertical velocities (at the steady tolerance) are dropped
            let nz = model.grid.nz;
            let column = || initial::broadcast_column(&out.y[..2 * nz], &model.grid);
            match out.failure {
                None => Ok(Start::new(column(), 0.0, "column", String::new())),
                Some(f) if f.class() == "inadmissible" => Ok(Start {
                    failure: Some(Failure::InColumnStart(Box::new(f))),
                    ..Start::new(column(), 0.0, "column", String::new())
                }),
                Some(f) => Ok(
                    match continuation::column_by_continuation(
                        model,
                        case.bed.particles,
                        &settings(case),
                    ) {
                        Ok(c) => Start::new(
                            initial::broadcast_column(&c.y[..2 * nz], &model.grid),
                            0.0,
                            "continuation",
                            format!(
                                "the elastic-wall column by {}, where its march failed: {f}",
                                c.route
                            ),
                        ),
                        Err(why) => Start::new(
                            initial::rest(model, case.bed.particles),
                            0.0,
                            "rest",
                            format!(
                                "the elastic-wall column start failed: {f}; by continuation: {why}"
                            ),
                        ),
                    },
                ),
            }
        }
        Initial::File(path) => {
            let stored = read_last_state(&path)
                .with_context(|| format!("run.initial = {}", path.display()))?;
            let g = &model.grid;
            if stored.nr != g.nr || stored.nz != g.nz {
                bail!(
                    "run.initial = {}: the file's grid is {} x {}, the case's {} x {} (grid.nr x grid.nz must match)",
                    path.display(),
                    stored.nr,
                    stored.nz,
                    g.nr,
                    g.nz
                );
            }
            if let Some(d) = grid_mismatch(g, &stored.grid) {
                bail!(
                    "run.initial = {}: the file's {d} faces are not the case's (grid.r_ratio and grid.z_ratio must match, and the bed's size)",
                    path.display()
                );
            }
            Ok(Start::new(
                state_from_fields(g, &stored.fields),
                stored.time,
                "file",
                path.display().to_string(),
            ))
        }
    }
}

/// The failure of a run as its file records it: a stall in a state whose density profile
/// the grid does not resolve where the mass is becomes `under-resolved`, naming the nz
/// that would.
pub fn diagnose(model: &Model, failure: Failure, y: &[f64]) -> Failure {
    if !failure.is_stall() {
        return failure;
    }
    match crate::diagnostics::resolution::sharpest_density_drop(model, y) {
        Some(r) if r.under_resolved() => Failure::UnderResolved {
            scale_height: r.scale_height,
            cell_height: r.cell_height,
            z: r.z,
            r: r.r,
            nz: r.nz,
            cause: Box::new(failure),
        },
        _ => failure,
    }
}

/// The direction ("radial" or "axial") whose stored faces differ from the grid's by more
/// than round-off, if any.
fn grid_mismatch(g: &Grid, stored: &crate::output::reader::StoredGrid) -> Option<&'static str> {
    let differ = |a: &[f64], b: &[f64], scale: f64| {
        a.len() != b.len() || a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-12 * scale)
    };
    if differ(g.spacing(Dir::R).faces(), &stored.r_faces, g.radius) {
        Some("radial")
    } else if differ(g.spacing(Dir::Z).faces(), &stored.z_faces, g.height) {
        Some("axial")
    } else {
        None
    }
}

/// Inverse of [`field_set`]: the state vector from stored fields.
pub fn state_from_fields(g: &Grid, f: &crate::diagnostics::FieldSet) -> Vec<f64> {
    let mut y = vec![0.0; g.unknowns()];
    for (j, i) in g.cell_positions() {
        y[g.n_index(j, i)] = f.eta[[j, i]] * 6.0 / std::f64::consts::PI;
        y[g.t_index(j, i)] = f.temperature[[j, i]];
    }
    for d in Dir::BOTH {
        let faces = match d {
            Dir::R => &f.u_r_faces,
            Dir::Z => &f.u_z_faces,
        };
        for (j, i) in g.interior_faces(d) {
            y[g.velocity_index(d, j, i)] = faces[[j, i]];
        }
    }
    y
}

/// Why a run could not be done: bad input (nothing was written) or a failure at run time.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The user's input is wrong: exit code 2, no file written.
    #[error("{0:#}")]
    Input(anyhow::Error),
    /// Something failed while running: exit code 1.
    #[error("{0:#}")]
    Runtime(anyhow::Error),
}

impl RunError {
    /// The process exit code of this error: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            RunError::Input(_) => 2,
            RunError::Runtime(_) => 1,
        }
    }
}

impl From<crate::model::case::CaseError> for RunError {
    fn from(e: crate::model::case::CaseError) -> Self {
        RunError::Input(e.into())
    }
}

fn check_output_path(path: &Path, force: bool) -> Result<(), RunError> {
    if path.exists() && !force {
        return Err(RunError::Input(anyhow!(
            "output file {} exists; pass --force to overwrite it",
            path.display()
        )));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if dir.exists() && !dir.is_dir() {
            return Err(RunError::Input(anyhow!(
                "-o {}: {} is a file, not a directory",
                path.display(),
                dir.display()
            )));
        }
        if !dir.is_dir() {
            return Err(RunError::Input(anyhow!(
                "-o {}: directory {} does not exist",
                path.display(),
                dir.display()
            )));
        }
        if std::fs::metadata(dir)
            .map(|m| m.permissions().readonly())
            .unwrap_or(false)
        {
            return Err(RunError::Input(anyhow!(
                "-o {}: directory {} is not writable",
                path.display(),
                dir.display()
            )));
        }
    }
    if path.is_dir() {
        return Err(RunError::Input(anyhow!(
            "-o {}: is a directory, not a file",
            path.display()
        )));
    }
    Ok(())
}

fn meta(case: &Case, g: &Grid) -> Meta {
    Meta {
        case_toml: case.to_toml(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        closure: case.model.closure.name().to_string(),
        r: g.spacing(Dir::R).centres().to_vec(),
        z: g.spacing(Dir::Z).centres().to_vec(),
        r_faces: g.spacing(Dir::R).faces().to_vec(),
        z_faces: g.spacing(Dir::Z).faces().to_vec(),
        r_ratio: g.spacing(Dir::R).ratio(),
        z_ratio: g.spacing(Dir::Z).ratio(),
    }
}

/// Run a case to steady state (or failure) and write its output file.
pub fn run(case: &Case, opts: &RunOptions) -> Result<Report, RunError> {
    let clock = std::time::Instant::now();
    check_output_path(&opts.output, opts.force)?;
    let model = model_of(case);
    // the start (a column, 1-D) on this thread while the other probes the 2-D Jacobian's
    // sparsity, which the march and a Newton solve need first (at 10 x 36 a third of the
    // start's time)
    let begun = if crate::discretization::colouring::parallel_assembly() {
        rayon::join(
            || start(case, &model),
            || {
                model.sparsity();
            },
        )
        .0
    } else {
        start(case, &model)
    };
    let begun = begun.map_err(|e| {
        if matches!(case.initial(), Initial::File(_)) {
            RunError::Input(e)
        } else {
            RunError::Runtime(e)
        }
    })?;
    let meta = meta(case, &model.grid);
    let create =
        || Writer::create(&opts.output, opts.force, &meta).map_err(|e| RunError::Input(e.into()));
    let Start {
        y: y0,
        time: t0,
        info,
        failure,
    } = begun;
    if let Some(f) = failure {
        return refuse(case, model, create()?, y0, t0, f, info, clock);
    }
    match opts.method {
        Method::Bdf => march(case, model, create, y0, t0, opts, false, clock, info),
        Method::Newton => newton(case, model, create()?, y0, t0, clock, info),
    }
}

/// A bed whose start shows it cannot be run (e.g. its column packs above the maximum):
/// the start as the only snapshot and series row, and `/steady` with the failure.
#[allow(clippy::too_many_arguments)]
fn refuse(
    case: &Case,
    model: Model,
    mut writer: Writer,
    y0: Vec<f64>,
    t0: f64,
    failure: Failure,
    info: StartInfo,
    start: std::time::Instant,
) -> Result<Report, RunError> {
    let runtime = |e: anyhow::Error| RunError::Runtime(e);
    writer
        .write_snapshot(t0, &field_set(&model, &y0))
        .map_err(|e| runtime(e.into()))?;
    let mut dy = vec![0.0; y0.len()];
    model.rhs(&y0, &mut dy);
    let residual = model.scaled_residual(&y0, &dy);
    writer
        .append_series(&series_row(&model, t0, reportable(residual), &y0))
        .map_err(|e| runtime(e.into()))?;
    let outcome = Outcome {
        y: y0,
        time: t0,
        residual,
        steps: 0,
        wall_seconds: start.elapsed().as_secs_f64(),
        profile: Default::default(),
        failure: Some(failure),
        newton_finish: None,
    };
    finish(case, model, writer, outcome, false, info, None)
}

/// `--method newton`: the initial state as the first snapshot, Newton's steady state as the
/// last snapshot, one series row, and /steady.
fn newton(
    case: &Case,
    model: Model,
    mut writer: Writer,
    y0: Vec<f64>,
    t0: f64,
    start: std::time::Instant,
    info: StartInfo,
) -> Result<Report, RunError> {
    let runtime = |e: anyhow::Error| RunError::Runtime(e);
    writer
        .write_snapshot(t0, &field_set(&model, &y0))
        .map_err(|e| runtime(e.into()))?;
    let mut opts = crate::solver::newton::NewtonOptions::new(case.bed.particles);
    opts.tol = case.run.steady_tol;
    let n = crate::solver::newton::solve_steady(&model, &y0, &opts);
    let mut f0 = vec![0.0; y0.len()];
    model.rhs(&y0, &mut f0);
    let newton_finish = n.converged().then(|| crate::solver::march::NewtonFinish {
        from_time: t0,
        from_residual: model.scaled_residual(&y0, &f0),
        iterations: n.iterations,
        tries: 1,
        alongside: None,
    });
    let failure = n.failure.clone().map(crate::solver::march::Failure::Newton);
    let y = if failure.is_none() {
        n.y.clone()
    } else {
        y0.clone()
    };
    let outcome = Outcome {
        y,
        time: t0,
        residual: n.residual,
        steps: n.iterations,
        wall_seconds: start.elapsed().as_secs_f64(),
        profile: crate::solver::profile::Profile {
            jacobians: n.jacobians,
            factorizations: n.factorizations,
            ..Default::default()
        },
        failure,
        newton_finish,
    };
    if outcome.converged() {
        writer
            .write_snapshot(t0, &field_set(&model, &outcome.y))
            .map_err(|e| runtime(e.into()))?;
    }
    writer
        .append_series(&series_row(
            &model,
            t0,
            reportable(outcome.residual),
            &outcome.y,
        ))
        .map_err(|e| runtime(e.into()))?;
    finish(case, model, writer, outcome, false, info, None)
}

/// The case a file stores and its model, checked against the grid of the file's state
/// `stored` (named after the file's stem, as `vibrobed run` names a case); Err says what
/// does not match.
pub(crate) fn stored_case(
    path: &Path,
    stored: &crate::output::StoredState,
) -> Result<(Case, Model), String> {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let case = Case::from_toml(&stored.case_toml, &path.display().to_string(), &stem, &[])
        .map_err(|e| format!("the stored case is not valid: {e}"))?;
    let model = model_of(&case);
    let g = &model.grid;
    if stored.nr != g.nr || stored.nz != g.nz {
        return Err(format!(
            "the file's grid {} x {} does not match its case's {} x {}",
            stored.nr, stored.nz, g.nr, g.nz
        ));
    }
    if let Some(d) = grid_mismatch(g, &stored.grid) {
        return Err(format!("the file's {d} faces are not those of its case"));
    }
    Ok((case, model))
}

/// Continue a killed or interrupted run from the last state its file holds, appending to
/// the same series and snapshots.
/// Only `quiet` and `profile` of `opts` apply: the file is the output.
pub fn resume(path: &Path, opts: &RunOptions) -> Result<Report, RunError> {
    let start = std::time::Instant::now();
    let input = |e: anyhow::Error| RunError::Input(e);
    let stored =
        read_last_state(path).map_err(|e| input(anyhow!("--resume {}: {e}", path.display())))?;
    let (case, model) = stored_case(path, &stored)
        .map_err(|e| input(anyhow!("--resume {}: {e}", path.display())))?;
    let g = &model.grid;
    let mut fields = stored.fields;
    // a snapshot stores cell-centred velocities only: rebuild the face values from them,
    // interpolated linearly to the faces
    if fields.u_r_faces.iter().all(|&v| v == 0.0) && fields.u_r.iter().any(|&v| v != 0.0) {
        for d in Dir::BOTH {
            let (centres, faces) = match d {
                Dir::R => (&fields.u_r, &mut fields.u_r_faces),
                Dir::Z => (&fields.u_z, &mut fields.u_z_faces),
            };
            for (j, i) in g.interior_faces(d) {
                let (jd, id) = d.down(j, i);
                faces[[j, i]] = g.interpolate(d, d.along(j, i), centres[[jd, id]], centres[[j, i]]);
            }
        }
    }
    let y0 = state_from_fields(g, &fields);
    if let Some(f) = crate::solver::steady::check_state(&model, &y0, stored.time) {
        return Err(input(anyhow!(
            "--resume {}: its last state is unusable: {f}",
            path.display()
        )));
    }
    let writer = Writer::open_append(path).map_err(|e| input(e.into()))?;
    let info = StartInfo {
        kind: "file".into(),
        note: format!(
            "resumed from the file's own last state at t = {}",
            stored.time
        ),
    };
    march(
        &case,
        model,
        || Ok(writer),
        y0,
        stored.time,
        opts,
        true,
        start,
        info,
    )
}

/// The time loop with its observer, then the steady group and the summary; `writer` opens
/// the output file (after the solve alongside has started: creating the file takes ~10 ms
/// on the Fig. 9 case, which the solve spends on the other core).
#[allow(clippy::too_many_arguments)]
fn march(
    case: &Case,
    model: Model,
    writer: impl FnOnce() -> Result<Writer, RunError>,
    y0: Vec<f64>,
    t0: f64,
    opts: &RunOptions,
    resumed: bool,
    start: std::time::Instant,
    info: StartInfo,
) -> Result<Report, RunError> {
    let bar = progress_bar(opts.quiet, case.run.steady_tol);
    // model only what the case needs: an elastic wall keeps a uniform bed uniform
    let column = (case.run.reduce && model.physics.restitution_wall == 1.0)
        .then(|| initial::uniform_column(&y0, &model.grid))
        .flatten();
    let reduced = column.is_some();
    let mut settings = settings(case);
    // Newton's method from the start on the other core while the march records the
    // start-up (not for a march on one column: the 2-D solve would be of no use to it)
    let alongside =
        (!reduced && Alongside::wanted(&model, &settings)).then(|| Alongside::new(&model));
    // on a grid too large for two factorizations at once, the same solve before the march
    let first = (!reduced && alongside.is_none() && Alongside::first(&model, &settings))
        .then(|| solve_first(&model, &y0, case.run.steady_tol, &bar));
    let solve_first = first.is_some();
    let alongside = alongside.or(first);
    let marched = std::thread::scope(|scope| {
        let solve = if let Some(a) = alongside.as_ref().filter(|_| !solve_first) {
            let (model, y, particles) = (&model, y0.clone(), model.particles(&y0));
            // once the solve has converged, the error estimate of its steady state follows
            // on its thread, ready for the finish should the march take that state; a
            // panic in either is its failure (the march then tries its own finish, the
            // finish makes its own estimate), not the run's; their heap is counted with
            // the run's where the run is counted (memory::Account)
            let account = crate::memory::current();
            Some(scope.spawn(move || {
                let work = || {
                    let solve = || a.solve(model, &y, particles, case.run.steady_tol);
                    let steady = std::panic::catch_unwind(std::panic::AssertUnwindSafe(solve))
                        .ok()
                        .flatten()?;
                    let cancel = a.cancelled();
                    let estimate = || early_estimate(case, model, &steady, cancel);
                    let e = std::panic::catch_unwind(std::panic::AssertUnwindSafe(estimate));
                    Some((steady, e.ok().flatten()?))
                };
                match &account {
                    Some(acc) => crate::memory::joined(acc, work),
                    None => work(),
                }
            }))
        } else {
            None
        };
        let mut writer = match writer() {
            Ok(w) => w,
            Err(e) => {
                if let Some(a) = &alongside {
                    a.cancel();
                }
                return Err(e);
            }
        };
        // a resumed run continues the schedule of the run it resumes, counted from its start
        if resumed {
            settings.snapshots.origin = writer.first_snapshot_time();
        }
        let (outcome, written) = write_behind(&model, &mut writer, |sink| {
            let mut obs = RunObserver {
                model: &model,
                sink,
                bar: bar.clone(),
                log_start: None,
                log_tol: case.run.steady_tol.log10(),
                resumed,
                reduced,
                trace: opts.profile,
                omega: Vec::new(),
                steady_roll: None,
            };
            match column {
                Some(c) => {
                    let col_model = initial::column_model(&model);
                    let mut out = integrate(&col_model, c, t0, &settings, &mut obs);
                    out.y = initial::broadcast_column(&out.y, &model.grid);
                    out
                }
                None => {
                    integrate_alongside(&model, y0, t0, &settings, &mut obs, alongside.as_ref())
                }
            }
        });
        let estimated = solve.and_then(|h| h.join().ok().flatten());
        Ok((outcome, writer, written, estimated))
    });
    let (mut outcome, writer, written, estimated) =
        marched.inspect_err(|_| bar.finish_and_clear())?;
    // a write that failed stopped the march with the writer's error (the next send failed);
    // one that failed after the march's last record fails the run the same way
    if let Err(e) = written
        && outcome.failure.is_none()
    {
        outcome.failure = Some(Failure::Observer(e.to_string()));
    }
    bar.finish_and_clear();
    // the whole run, initial column included
    outcome.wall_seconds = start.elapsed().as_secs_f64();
    finish(case, model, writer, outcome, reduced, info, estimated)
}

/// The solve of [`Alongside`] run before the march ([`Alongside::first`]), on the run's
/// thread, its factors freed when it returns (on a thread of its own they stayed in that
/// thread's heap arena while the march allocated its own: 128 x 256 peaked at 1552 MiB
/// against 1354 MiB); Ctrl-C stops it at its next iteration (the march then stops after
/// its first step, the file holding the initial state).
fn solve_first(model: &Model, y0: &[f64], tol: f64, bar: &indicatif::ProgressBar) -> Alongside {
    use std::sync::atomic::{AtomicBool, Ordering};
    let a = Alongside::first_for(model);
    bar.set_message("Newton's method from the initial state, before the march (a large grid)");
    bar.tick();
    let done = AtomicBool::new(false);
    std::thread::scope(|scope| {
        scope.spawn(|| {
            while !done.load(Ordering::Relaxed) {
                if INTERRUPT.load(Ordering::Relaxed) {
                    a.cancel();
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        });
        // a panic in the solve is its failure (kept by `solve`), not the run's
        let solve = || a.solve(model, y0, model.particles(y0), tol);
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(solve));
        done.store(true, Ordering::Relaxed);
    });
    a
}

/// `run.error_estimate`: solve the case again, in memory, on the grid half as fine (pairs
/// of cells merged: on a stretched grid, every other face of the case's grid), and compare
/// the roll's eye and Omega*. The estimate needs the half grid's steady state, not its
/// start-up: Newton's method from the case's steady state carried to the half grid
/// ([`restrict`]) finds it in a few iterations; should it not converge, the half grid is
/// marched from its own initial state as the case was.
fn estimate_error(case: &Case, grid: &Grid, y: &[f64], fine: &Roll) -> Result<Estimate, String> {
    let half = HalfGrid::of(case, grid);
    let steady = match half.newton(grid, y, None) {
        Some(steady) => steady,
        None => {
            let (coarse, model) = (&half.case, &half.model);
            let (y0, t0) = initial_state(coarse, model).map_err(|e| format!("{e:#}"))?;
            let out = integrate(model, y0, t0, &settings(coarse), &mut Interruptible);
            if let Some(f) = out.failure {
                let (nr, nz) = half.cells();
                return Err(format!("the {nr} x {nz} grid did not converge: {f}"));
            }
            out.y
        }
    };
    half.estimate(fine, &steady)
}

/// [`estimate_error`] of the steady state `y` of the solve alongside the march, on that
/// solve's thread while the march goes on: None when the case asks for no estimate, `y`
/// has no roll, the half grid's Newton solve does not converge (the finish then makes the
/// estimate as usual, marching the half grid) or `cancel` is set (the march has ended
/// without taking `y`).
fn early_estimate(
    case: &Case,
    model: &Model,
    y: &[f64],
    cancel: &std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> Option<Result<Estimate, String>> {
    let fine = roll(model, y);
    if !case.run.error_estimate
        || fine.max_speed_ratio < crate::diagnostics::AT_REST
        || cancel.load(std::sync::atomic::Ordering::Relaxed)
    {
        return None;
    }
    let half = HalfGrid::of(case, &model.grid);
    let steady = crate::discretization::colouring::serial_jacobians(|| {
        half.newton(&model.grid, y, Some(cancel.clone()))
    })?;
    Some(half.estimate(&fine, &steady))
}

/// The grid of the error estimate: the case's grid with pairs of cells merged.
struct HalfGrid {
    case: Case,
    model: Model,
}

impl HalfGrid {
    fn of(case: &Case, grid: &Grid) -> Self {
        let half = grid.coarsened();
        let mut coarse = case.clone();
        coarse.grid.nr /= 2;
        coarse.grid.nz /= 2;
        coarse.grid.r_ratio = half.spacing(Dir::R).ratio();
        coarse.grid.z_ratio = half.spacing(Dir::Z).ratio();
        coarse.run.error_estimate = false;
        let model = Model::new(half, coarse.physics());
        HalfGrid {
            case: coarse,
            model,
        }
    }

    fn cells(&self) -> (usize, usize) {
        (self.case.grid.nr as usize, self.case.grid.nz as usize)
    }

    /// Newton's method from the steady state `y` of the case's grid `grid` carried here;
    /// None unless it converged to a state without negative densities.
    fn newton(
        &self,
        grid: &Grid,
        y: &[f64],
        cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    ) -> Option<Vec<f64>> {
        let start = restrict(grid, &self.model.grid, y);
        let opts = crate::solver::newton::NewtonOptions {
            tol: self.case.run.steady_tol,
            max_iterations: crate::solver::march::FINISH_ITERATIONS,
            particles: self.case.bed.particles,
            min_contraction: crate::solver::march::FINISH_CONTRACTION,
            cancel,
        };
        let newton = crate::solver::newton::solve_steady(&self.model, &start, &opts);
        // as in the Newton finish: a state with negative densities in the vacuum is refused
        let cells = self.model.grid.cells();
        let admissible = newton.y[..cells].iter().all(|&n| n >= 0.0);
        (newton.converged() && admissible).then_some(newton.y)
    }

    /// The estimate from the case's roll `fine` and this grid's steady state.
    fn estimate(&self, fine: &Roll, steady: &[f64]) -> Result<Estimate, String> {
        let (nr, nz) = self.cells();
        let half = roll(&self.model, steady);
        if half.max_speed_ratio < crate::diagnostics::AT_REST {
            return Err(format!("no roll on the {nr} x {nz} grid"));
        }
        Ok(Estimate::richardson(
            (nr, nz),
            [fine.eye_r, fine.eye_z, fine.omega],
            [half.eye_r, half.eye_z, half.omega],
        ))
    }
}

/// A residual that can be written: a run that failed before one was computed (e.g. the
/// integrator could not be built) records -1, never a NaN and never a plausible 0.
fn reportable(residual: f64) -> f64 {
    if residual.is_finite() { residual } else { -1.0 }
}

/// Write /steady and close the file. `estimated`: a steady state and its error estimate,
/// made while the march went on (used when it is the outcome's state, to the bit).
fn finish(
    case: &Case,
    model: Model,
    mut writer: Writer,
    mut outcome: Outcome,
    reduced: bool,
    info: StartInfo,
    estimated: Option<(Vec<f64>, Result<Estimate, String>)>,
) -> Result<Report, RunError> {
    let runtime = |e: anyhow::Error| RunError::Runtime(e);
    outcome.failure = outcome.failure.map(|f| diagnose(&model, f, &outcome.y));
    let reason = crate::output::reason(outcome.failure.as_ref());
    let roll = roll(&model, &outcome.y);
    let energy = model.energy_budget(&outcome.y);
    let residual = reportable(outcome.residual);
    let has_roll = roll.max_speed_ratio >= crate::diagnostics::AT_REST;
    let mut estimate_alongside = false;
    let estimate = if !case.run.error_estimate {
        Err("not requested (run.error_estimate = false)".to_string())
    } else if !outcome.converged() {
        Err("the run did not converge".to_string())
    } else if !has_roll {
        Err("no roll to estimate".to_string())
    } else {
        match estimated {
            Some((steady, e)) if steady == outcome.y => {
                estimate_alongside = true;
                e
            }
            _ => {
                let start = std::time::Instant::now();
                let e = estimate_error(case, &model.grid, &outcome.y, &roll);
                outcome.wall_seconds += start.elapsed().as_secs_f64();
                e
            }
        }
    };
    let formation = if outcome.converged() && has_roll {
        let time = writer.read_series("time").map_err(|e| runtime(e.into()))?;
        let omega = writer.read_series("omega").map_err(|e| runtime(e.into()))?;
        // measured from the initial state (a continuation starts at the earlier run's time)
        let start = writer
            .first_snapshot_time()
            .or(time.first().copied())
            .unwrap_or(0.0);
        // not defined for a run that starts with the roll already there (a continuation)
        formation_time(&time, &omega, roll.omega)
            .filter(|_| !formed_before(&omega, roll.omega))
            .map(|t| t - start)
    } else {
        None
    };
    let drift = if !outcome.converged() && has_roll {
        let time = writer.read_series("time").map_err(|e| runtime(e.into()))?;
        let omega = writer.read_series("omega").map_err(|e| runtime(e.into()))?;
        // up to the state reported: a run that ran away reports an earlier one
        let kept = time
            .partition_point(|&t| t <= outcome.time)
            .min(omega.len());
        roll_drift(&time[..kept], &omega[..kept])
    } else {
        None
    };
    writer
        .write_steady(
            &field_set(&model, &outcome.y),
            &SteadyInfo {
                converged: outcome.converged(),
                residual,
                time: outcome.time,
                steps: outcome.steps as u64,
                wall_seconds: outcome.wall_seconds,
                eye_r: roll.eye_r,
                eye_z: roll.eye_z,
                omega: roll.omega,
                max_speed_ratio: roll.max_speed_ratio,
                formation_time: formation.unwrap_or(-1.0),
                reason,
                estimate: estimate.clone().ok(),
                newton_finish: outcome.newton_finish.filter(|_| outcome.converged()),
                energy: Some(energy.fractions()),
                start: Some(info.clone()),
            },
        )
        .map_err(|e| runtime(e.into()))?;
    let path = writer.path().to_path_buf();
    writer.finish().map_err(|e| runtime(e.into()))?;
    Ok(Report {
        case_name: case.name.clone(),
        steady_tol: case.run.steady_tol,
        reduced,
        path,
        outcome,
        roll,
        formation_time: formation,
        roll_drift: drift,
        energy,
        estimate,
        error_estimate_requested: case.run.error_estimate,
        estimate_alongside,
        start: info,
        model,
    })
}
