//! What a run hangs on its time loop: the output writer and the progress bar (with the
//! `--profile` trace), and the Ctrl-C flag.

use super::series_row;
use crate::diagnostics::{AT_REST, field_set, formation_time, formed_before, roll};
use crate::discretization::balances::Model;
use crate::output::Writer;
use crate::run::initial;
use crate::solver::march::{NewtonTry, Observer, StepInfo};
use anyhow::Result;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set by the Ctrl-C handler of the command line: the run stops after its current step,
/// writes its state and marks the file not converged.
pub static INTERRUPT: AtomicBool = AtomicBool::new(false);

/// Writes the series and snapshots, and draws the progress bar.
pub(super) struct RunObserver<'a> {
    pub(super) model: &'a Model,
    pub(super) writer: &'a mut Writer,
    pub(super) bar: ProgressBar,
    pub(super) log_start: Option<f64>,
    pub(super) log_tol: f64,
    pub(super) resumed: bool,
    /// The time loop runs on one radial column; states are broadcast to the full grid.
    pub(super) reduced: bool,
    /// Trace every step on stderr (`--profile`).
    pub(super) trace: bool,
    /// (time, Omega*) of every step so far: whether the roll's formation is recorded.
    pub(super) omega: Vec<(f64, f64)>,
    /// The roll of the steady state a Newton finish found, once it is offered.
    pub(super) steady_roll: Option<crate::diagnostics::Roll>,
}

impl RunObserver<'_> {
    fn full<'y>(&self, y: &'y [f64]) -> std::borrow::Cow<'y, [f64]> {
        if self.reduced {
            std::borrow::Cow::Owned(initial::broadcast_column(y, &self.model.grid))
        } else {
            std::borrow::Cow::Borrowed(y)
        }
    }
}

const BAR_LENGTH: u64 = 1000;

impl Observer for RunObserver<'_> {
    fn step(&mut self, info: &StepInfo, y: &[f64]) -> Result<()> {
        let y = &*self.full(y);
        let row = series_row(self.model, info.time, info.residual, y);
        self.omega.push((row.time, row.omega));
        self.writer.append_series(&row)?;
        // progress: log10 of the residual, from the first one toward the tolerance
        let lr = info.residual.max(1e-300).log10();
        let start = *self.log_start.get_or_insert(lr.max(self.log_tol + 1.0));
        let frac = ((start - lr) / (start - self.log_tol)).clamp(0.0, 1.0);
        self.bar.set_position((frac * BAR_LENGTH as f64) as u64);
        self.bar.set_message(format!(
            "t {:.4e}  dt {:.2e}  residual {:.2e}  steps {}",
            info.time, info.step_size, info.residual, info.steps
        ));
        if self.trace {
            self.bar.suspend(|| {
                eprintln!(
                    "profile: step {} t {:.4e} h {:.3e} LUs {} Newton iterations {}",
                    info.steps,
                    info.time,
                    info.step_size,
                    info.factorizations,
                    info.newton_iterations
                )
            });
        }
        Ok(())
    }
    fn snapshot_initial_state(&self) -> bool {
        !self.resumed
    }
    fn newton_try(&mut self, t: &NewtonTry) {
        if self.trace {
            let outcome = match &t.failure {
                None => "converged".to_string(),
                Some(why) => format!("failed: {why}"),
            };
            self.bar.suspend(|| {
                eprintln!(
                    "profile: Newton finish try {} from t {:.4e}: {} iterations, LUs {}, {outcome}",
                    t.number, t.time, t.iterations, t.factorizations
                )
            });
        }
    }
    /// Complete once the series holds the roll's formation (Omega* at 90% of its value at
    /// `steady`), or when there is no roll, or it was there from the start.
    fn record_complete(&mut self, steady: &[f64]) -> bool {
        // the march offers the same steady state after every step until this holds
        let r = match self.steady_roll {
            Some(r) => r,
            None => *self
                .steady_roll
                .insert(roll(self.model, &self.full(steady))),
        };
        if r.max_speed_ratio < AT_REST {
            return true;
        }
        let (time, omega): (Vec<f64>, Vec<f64>) = self.omega.iter().copied().unzip();
        formed_before(&omega, r.omega) || formation_time(&time, &omega, r.omega).is_some()
    }
    fn interrupted(&self) -> bool {
        INTERRUPT.load(Ordering::Relaxed)
    }
    fn snapshot(&mut self, time: f64, y: &[f64]) -> Result<()> {
        let y = &*self.full(y);
        self.writer
            .write_snapshot(time, &field_set(self.model, y))?;
        Ok(())
    }
}

pub(super) fn progress_bar(quiet: bool, tol: f64) -> ProgressBar {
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

/// No output, but Ctrl-C stops it.
pub(super) struct Interruptible;
impl Observer for Interruptible {
    fn interrupted(&self) -> bool {
        INTERRUPT.load(Ordering::Relaxed)
    }
}
