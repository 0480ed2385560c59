//! One run of a case, end to end: the initial state, the time loop with its output writer
//! and progress bar hung on it as an observer, and the steady state written at the end.

use crate::case::{Case, Initial};
use crate::diagnostics::{Roll, field_set, mean_flow_energy, roll};
use crate::equations::Model;
use crate::grid::Grid;
use crate::initial;
use crate::integrate::{Observer, Outcome, Settings, Silent, StepInfo, integrate};
use crate::output::{Meta, SeriesRow, SteadyInfo, Writer, read_last_state};
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Where and how a run writes.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub output: PathBuf,
    pub force: bool,
    pub quiet: bool,
}

/// What a run reports at the end.
pub struct Report {
    pub path: PathBuf,
    pub outcome: Outcome,
    pub roll: Roll,
    pub model: Model,
}

/// Default output path: `output/<case name>.h5`.
pub fn default_output(case: &Case) -> PathBuf {
    Path::new("output").join(format!("{}.h5", case.name))
}

/// Vacuum regularization density, relative to the bed's mean density.
pub const VACUUM_FRACTION: f64 = 1e-9;

/// The model of a case, with its vacuum regularization.
pub fn model_of(case: &Case) -> Model {
    let mean =
        case.bed.particles / (std::f64::consts::PI * case.bed.radius.powi(2) * case.bed.height);
    Model::new(case.grid(), case.physics()).with_vacuum_density(VACUUM_FRACTION * mean)
}

/// Solver settings of a case.
pub fn settings(case: &Case) -> Settings {
    Settings {
        t_end: case.run.t_end,
        steady_tol: case.run.steady_tol,
        snapshot_every: case.run.snapshot_every,
        rtol: case.run.rtol,
    }
}

/// The initial state vector and its time.
pub fn initial_state(case: &Case, model: &Model) -> Result<(Vec<f64>, f64)> {
    match case.initial() {
        Initial::Rest => Ok((initial::rest(model, case.bed.particles), 0.0)),
        Initial::Column => {
            let out =
                initial::solve_column(model, case.bed.particles, &settings(case), &mut Silent);
            if let Some(f) = out.failure {
                bail!("the elastic-wall column (initial state) did not converge: {f}");
            }
            Ok((initial::broadcast_column(&out.y, &model.grid), 0.0))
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
            Ok((state_from_fields(g, &stored.fields), stored.time))
        }
    }
}

/// Inverse of [`field_set`]: the state vector from stored fields.
pub fn state_from_fields(g: &Grid, f: &crate::output::FieldSet) -> Vec<f64> {
    let mut y = vec![0.0; g.unknowns()];
    for j in 0..g.nz {
        for i in 0..g.nr {
            y[g.n_index(j, i)] = f.eta[[j, i]] * 6.0 / std::f64::consts::PI;
            y[g.t_index(j, i)] = f.temperature[[j, i]];
        }
        for fr in 1..g.nr {
            y[g.u_r_face_index(j, fr)] = f.u_r_faces[[j, fr]];
        }
    }
    for gz in 1..g.nz {
        for i in 0..g.nr {
            y[g.u_z_face_index(gz, i)] = f.u_z_faces[[gz, i]];
        }
    }
    y
}

/// Writes the series and snapshots, and draws the progress bar.
struct RunObserver<'a> {
    model: &'a Model,
    writer: &'a mut Writer,
    bar: ProgressBar,
    log_start: Option<f64>,
    log_tol: f64,
}

const BAR_LENGTH: u64 = 1000;

impl Observer for RunObserver<'_> {
    fn step(&mut self, info: &StepInfo, y: &[f64]) -> Result<()> {
        self.writer.append_series(&SeriesRow {
            time: info.time,
            residual: info.residual,
            mass: self.model.particles(y),
            mean_flow_energy: mean_flow_energy(self.model, y),
        })?;
        // progress: log10 of the residual, from the first one toward the tolerance
        let lr = info.residual.max(1e-300).log10();
        let start = *self.log_start.get_or_insert(lr.max(self.log_tol + 1.0));
        let frac = ((start - lr) / (start - self.log_tol)).clamp(0.0, 1.0);
        self.bar.set_position((frac * BAR_LENGTH as f64) as u64);
        self.bar.set_message(format!(
            "t {:.4e}  dt {:.2e}  residual {:.2e}  steps {}",
            info.time, info.step_size, info.residual, info.steps
        ));
        Ok(())
    }
    fn snapshot(&mut self, time: f64, y: &[f64]) -> Result<()> {
        self.writer
            .write_snapshot(time, &field_set(self.model, y))?;
        Ok(())
    }
}

fn progress_bar(quiet: bool, tol: f64) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(BAR_LENGTH), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(BAR_LENGTH);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:30}}] residual to {tol:.0e} (log)  {{msg}}"
        ))
        .expect("template")
        .progress_chars("=> "),
    );
    bar
}

/// Run a case to steady state (or failure) and write its output file.
pub fn run(case: &Case, opts: &RunOptions) -> Result<Report> {
    let start = std::time::Instant::now();
    let path = &opts.output;
    if path.exists() && !opts.force {
        bail!(
            "output file {} exists; pass --force to overwrite it",
            path.display()
        );
    }
    if let Some(dir) = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty() && !d.is_dir())
    {
        bail!(
            "cannot write {}: directory {} does not exist",
            path.display(),
            dir.display()
        );
    }
    let model = model_of(case);
    let (y0, t0) = initial_state(case, &model)?;
    let g = &model.grid;
    let meta = Meta {
        case_toml: case.to_toml(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        closure: case.model.closure.name().to_string(),
        r: (0..g.nr).map(|i| g.r_centre(i)).collect(),
        z: (0..g.nz).map(|j| g.z_centre(j)).collect(),
        r_faces: (0..=g.nr).map(|f| g.r_face(f)).collect(),
        z_faces: (0..=g.nz).map(|k| g.z_face(k)).collect(),
    };
    let mut writer = Writer::create(path, opts.force, &meta)?;
    let bar = progress_bar(opts.quiet, case.run.steady_tol);
    let mut outcome = {
        let mut obs = RunObserver {
            model: &model,
            writer: &mut writer,
            bar: bar.clone(),
            log_start: None,
            log_tol: case.run.steady_tol.log10(),
        };
        integrate(&model, y0, t0, &settings(case), &mut obs)
    };
    bar.finish_and_clear();
    // the whole run, initial column included
    outcome.wall_seconds = start.elapsed().as_secs_f64();
    let reason = match &outcome.failure {
        None => "steady state reached".to_string(),
        Some(f) => f.to_string(),
    };
    writer.write_steady(
        &field_set(&model, &outcome.y),
        &SteadyInfo {
            converged: outcome.converged(),
            residual: outcome.residual,
            time: outcome.time,
            steps: outcome.steps as u64,
            wall_seconds: outcome.wall_seconds,
            reason,
        },
    )?;
    writer.finish()?;
    let roll = roll(&model, &outcome.y);
    Ok(Report {
        path: path.clone(),
        outcome,
        roll,
        model,
    })
}
