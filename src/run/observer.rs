//! What a run hangs on its time loop: the output writer and the progress bar (with the
//! `--profile` trace), and the Ctrl-C flag.
//!
//! The writes go to the file on a thread of their own ([`write_behind`]): the time loop
//! computes each step's roll (its formation is judged from Omega*) and hands it with the
//! state, or a snapshot's state, to the writer, which computes the rest of the series row
//! (the energy budget above all), appends and flushes while the next step is computed. At
//! 10 x 36 the appends and flushes had been a sixth of the Fig. 9 job.

use super::series_row_with;
use crate::diagnostics::{AT_REST, FieldSet, Roll, field_set, formation_time, formed_before, roll};
use crate::discretization::balances::Model;
use crate::output::Writer;
use crate::run::initial;
use crate::solver::march::{NewtonTry, Observer, StepInfo};
use anyhow::Result;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

/// Set by the Ctrl-C handler of the command line: the run stops after its current step,
/// writes its state and marks the file not converged.
pub static INTERRUPT: AtomicBool = AtomicBool::new(false);

/// What the time loop hands the writer thread.
pub(super) enum Record {
    /// A step's state for its series row: time, residual, the state's roll and the
    /// full-grid state.
    Step(f64, f64, Roll, Vec<f64>),
    /// A snapshot's time and full-grid state.
    Snapshot(f64, Vec<f64>),
}

/// Records in flight at most: the time loop waits when the writer is this far behind.
const IN_FLIGHT: usize = 16;

/// The time loop's end of the writer thread: a bounded queue, and the writer's first error.
pub(super) struct Sink<'a> {
    queue: SyncSender<Record>,
    error: &'a Mutex<Option<String>>,
}

impl Record {
    /// The heap bytes it holds.
    fn heap_bytes(&self) -> usize {
        match self {
            Record::Step(.., y) | Record::Snapshot(_, y) => {
                y.capacity() * std::mem::size_of::<f64>()
            }
        }
    }
}

impl Sink<'_> {
    fn send(&self, r: Record) -> Result<()> {
        let bytes = r.heap_bytes();
        match self.queue.send(r) {
            // the state's bytes are the writer's now: it frees them (crate::memory)
            Ok(()) => {
                crate::memory::hand_over(bytes);
                Ok(())
            }
            // the writer stops receiving only after it failed, and it keeps its error first
            Err(_) => {
                let e = self.error.lock().expect("writer error lock").clone();
                Err(anyhow::anyhow!(
                    e.unwrap_or_else(|| "the output writer stopped".into())
                ))
            }
        }
    }
}

/// Run `body` with a [`Sink`] whose records `writer` writes on a thread of its own, the
/// series and snapshots in order, each flushed. Returns what `body` returns and the first
/// error of the writer (after which it stops taking records: the next send fails with it).
pub(super) fn write_behind<R>(
    model: &Model,
    writer: &mut Writer,
    body: impl FnOnce(Sink<'_>) -> R,
) -> (R, Result<()>) {
    let mut write = |batch: Vec<Record>| -> Result<()> {
        // the batch's rows in one append and its snapshots in another, three flushes in all
        let (mut rows, mut snapshots) = (Vec::new(), Vec::new());
        for r in batch {
            match r {
                Record::Step(time, residual, roll, y) => {
                    rows.push(series_row_with(model, time, residual, &y, &roll))
                }
                Record::Snapshot(time, y) => snapshots.push((time, field_set(model, &y))),
            }
        }
        writer.append_series_rows(&rows)?;
        let snapshots: Vec<(f64, &FieldSet)> = snapshots.iter().map(|(t, f)| (*t, f)).collect();
        Ok(writer.write_snapshots(&snapshots)?)
    };
    records_behind(&mut write, body)
}

/// [`write_behind`] with the writing given: `write` takes the records on a thread of its
/// own, in order, in batches (all those queued when it is ready for more, up to
/// [`IN_FLIGHT`]), until one fails. Written one by one, with a flush for each row and two
/// for each snapshot, the records made the writer the slower of the two threads on long
/// runs of small grids, where a snapshot comes at every step (the strong-dissipation hard
/// case on 12 x 24, 2105 steps: 1.87 s of process wall then, 0.98 s in batches).
fn records_behind<R>(
    mut write: impl FnMut(Vec<Record>) -> Result<()> + Send,
    body: impl FnOnce(Sink<'_>) -> R,
) -> (R, Result<()>) {
    let error = Mutex::new(None);
    let kept = &error;
    std::thread::scope(|scope| {
        let (queue, records): (_, Receiver<Record>) = sync_channel(IN_FLIGHT);
        let written = scope.spawn(move || {
            // the receiver stays here until the error is kept: dropped with a failed
            // write, a send in between would fail without the error
            let mut result = Ok(());
            while let Ok(first) = records.recv() {
                let mut batch = vec![first];
                while batch.len() < IN_FLIGHT {
                    match records.try_recv() {
                        Ok(r) => batch.push(r),
                        Err(_) => break,
                    }
                }
                for r in &batch {
                    crate::memory::take_over(r.heap_bytes());
                }
                result = write(batch);
                if result.is_err() {
                    break;
                }
            }
            if let Err(e) = &result {
                *kept.lock().expect("writer error lock") = Some(e.to_string());
            }
            drop(records); // only now: after the error is kept
            result
        });
        let out = body(Sink {
            queue,
            error: &error,
        });
        (out, written.join().expect("the writer thread panicked"))
    })
}

/// Writes the series and snapshots, and draws the progress bar.
pub(super) struct RunObserver<'a> {
    pub(super) model: &'a Model,
    pub(super) sink: Sink<'a>,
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
        let y = self.full(y).into_owned();
        let r = roll(self.model, &y);
        self.omega.push((info.time, r.omega));
        self.sink
            .send(Record::Step(info.time, info.residual, r, y))?;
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
            let which = if t.before {
                "Newton before the march".to_string()
            } else if t.alongside {
                "Newton alongside the march".to_string()
            } else {
                format!("Newton finish try {}", t.number)
            };
            self.bar.suspend(|| {
                eprintln!(
                    "profile: {which} from t {:.4e}: {} iterations, LUs {}, {outcome}",
                    t.time, t.iterations, t.factorizations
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
        let y = self.full(y).into_owned();
        self.sink.send(Record::Snapshot(time, y))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::reader::OutputFile;
    use crate::output::testing::{NR, NZ, files_shared, meta, row};

    /// The writer thread writes every record handed to it, in order, before
    /// [`write_behind`] returns; a record sent after the queue is full waits for it.
    #[test]
    fn every_record_is_on_disk_in_order_when_the_writes_return() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let mut writer = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
        let physics = crate::model::Physics::for_tests();
        let grid = crate::discretization::grid::Grid::new(NR, NZ, 3.0, 4.0);
        let model = Model::new(grid, physics);
        let rows = 3 * IN_FLIGHT + 1;
        let y = initial::rest(&model, 100.0);
        let (sent, written) = write_behind(&model, &mut writer, |sink| {
            (0..rows).all(|i| sink.send(step(i, y.clone())).is_ok())
        });
        assert!(sent && written.is_ok(), "{written:?}");
        drop(writer);
        let series = OutputFile::open(&path).unwrap().series().unwrap();
        let expected: Vec<f64> = (0..rows).map(row_time).collect();
        assert_eq!(series.time, expected);
        assert_eq!(series.omega[rows - 1], row(rows - 1).omega);
        // the rest of each row is computed from the state on the writer's thread
        let mass = model.particles(&y);
        assert!(series.mass.iter().all(|&m| m == mass), "{:?}", series.mass);
    }

    /// A write that fails stops the writer: the send after it fails with the writer's own
    /// error, nothing after the failed record is written, and the error is returned.
    #[test]
    fn a_failed_write_stops_the_sends_with_its_error() {
        use std::sync::atomic::AtomicUsize;
        let calls = AtomicUsize::new(0);
        let write = |batch: Vec<Record>| {
            for r in batch {
                let Record::Step(time, ..) = r else {
                    unreachable!("steps only")
                };
                calls.fetch_add(1, Ordering::Relaxed);
                if time == row_time(5) {
                    anyhow::bail!("disk full at row 5")
                }
            }
            Ok(())
        };
        let (first_failure, written) = records_behind(write, |sink| {
            (0..200).find_map(|i| sink.send(step(i, Vec::new())).err().map(|e| (i, e)))
        });
        let (i, e) = first_failure.expect("a send fails once the writer stopped");
        assert!(i > 5, "the send of row {i} failed before row 5 was written");
        assert_eq!(e.to_string(), "disk full at row 5");
        assert_eq!(written.unwrap_err().to_string(), "disk full at row 5");
        assert_eq!(
            calls.load(Ordering::Relaxed),
            6,
            "rows 0-5 written, no more"
        );
    }

    fn row_time(i: usize) -> f64 {
        row(i).time
    }

    /// The record of step `i`: the time and roll of the test's row `i`, and the state `y`.
    fn step(i: usize, y: Vec<f64>) -> Record {
        let r = row(i);
        let roll = Roll {
            eye_r: r.eye_r,
            eye_z: r.eye_z,
            psi: 1.0,
            omega: r.omega,
            max_speed_ratio: 1.0,
        };
        Record::Step(r.time, r.residual, roll, y)
    }
}
