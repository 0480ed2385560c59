//! Time integration with diffsol's BDF and faer's sparse LU, until steady state.
//!
//! [`integrate`] owns the solver of an [`OdeSystem`]: it steps, checks the invariants
//! after every step, and reports each step and each snapshot time to an [`Observer`]
//! (output writers and progress bars hang on it). The run's [`Profile`] comes back in
//! its [`Outcome`].

use crate::discretization::balances::Model;
use crate::discretization::colouring::{parallel_assembly, serial_jacobians};
use crate::discretization::grid::Field;
pub use crate::model::case::Finish;
use crate::solver::linear_solver::SupernodalLu;
use crate::solver::newton::{
    NewtonOptions, NewtonOutcome, Structure, solve_steady, solve_steady_with,
};
use crate::solver::ordering::ColumnOrder;
use crate::solver::profile::{Profile, Recorder};
use crate::solver::schedule::SnapshotSchedule;
use crate::solver::shared::SharedAnalyses;
use crate::solver::steady::{MAX_PACKING, check_state, fastest, held_by};
use crate::solver::system::{M, OdeSystem, slice};
use diffsol::{OdeBuilder, OdeSolverMethod, OdeSolverState};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Instant;

/// Newton convergence factor of each BDF step when the march itself must reach the steady
/// state (diffsol's default is 0.2). Near steady state the right-hand side is the
/// stiffest rate times the Newton error, so a loose Newton test leaves a residual floor
/// above `run.steady_tol` in the dilute top of the bed.
pub const NEWTON_TOLERANCE: f64 = 1e-3;

/// Newton convergence factor of the BDF steps while a Newton finish is still to come
/// (diffsol's default). Those steps only record the start-up: their Newton error is
/// controlled well inside the step's own error (the formation time moves by ~0.2% against
/// [`NEWTON_TOLERANCE`]), and they take 1.5 instead of 3.8 triangular solves a step. The
/// residual floor this leaves does not matter to a Newton finish; once tries have failed
/// ([`TIGHT_AFTER_FAILED_TRIES`]), the march goes on with [`NEWTON_TOLERANCE`], as it may
/// have to reach the steady state itself.
pub const START_NEWTON_TOLERANCE: f64 = 0.2;

/// The most a BDF step may grow at once (diffsol's default 2). A step grows only when the
/// error estimate allows twice it (diffsol's dead zone), and each growth is an iteration
/// matrix that [`crate::solver::linear_solver`] may have to factorize: in the start-up,
/// where the error allows far more, growing 2x at a time cost a factorization per doubling
/// from h ~ 1e-5 to 0.1.
pub const MAX_STEP_GROWTH: f64 = 10.0;

/// After a BDF step whose Newton iteration failed to converge and was cut shorter, the
/// next steps stay below this fraction of the length that failed; the bound grows by
/// [`NEWTON_CAP_RELAX`] with every step after (docs/model.md#time-integration).
///
/// diffsol proposes each step from the error estimate alone, up to [`MAX_STEP_GROWTH`]
/// times the last. In a bed with a vigorous roll (max |u| / sqrt(T) ~ 0.4, many
/// Garzo-Dufty beds of the random suite) the error allows ten times a step whose Newton
/// iteration cannot converge: the march cycled through a step that converged, one ten times
/// longer that failed twice (a fresh Jacobian, then a cut by 0.3, and again), and so on,
/// 1.5 LU factorizations and 4.4 triangular solves a step (seed 1's bed 29 of the random
/// suite: 4596 LUs in 3155 steps, 30 s); with the bound 0.5 and 3 (1703 in 3620 steps,
/// 15 s). A march without such failures never meets the bound (the paper cases take the
/// same steps to the bit).
pub const NEWTON_CAP_FRACTION: f64 = 0.5;

/// Growth of the [`NEWTON_CAP_FRACTION`] bound per step: it doubles in about seven steps,
/// as a slowing bed allows longer steps. 1.05 (14 steps) took fewer factorizations over the
/// random suite's Garzo-Dufty beds (30,090 against 38,045, seeds 1-10 on 10 x 36) but lost
/// two more of its marginal beds, whose dense layers are 20 times thinner than a cell.
pub const NEWTON_CAP_RELAX: f64 = 1.1;

/// The bound on the BDF step that Newton failures leave ([`NEWTON_CAP_FRACTION`]): none
/// until a step fails.
#[derive(Clone, Copy, Debug)]
pub struct NewtonCap {
    limit: f64,
}

impl Default for NewtonCap {
    fn default() -> Self {
        Self {
            limit: f64::INFINITY,
        }
    }
}

impl NewtonCap {
    /// The most the step after one of length `h` may grow (diffsol's
    /// `maximum_timestep_growth`): [`MAX_STEP_GROWTH`], or less where that would pass the
    /// bound, but never below 1 (diffsol's error control may still shorten it).
    pub fn growth(&self, h: f64) -> f64 {
        (self.limit / h).clamp(1.0, MAX_STEP_GROWTH)
    }

    /// Account for a step tried at length `tried` and taken at length `taken`, whose Newton
    /// iteration failed (at least once) or not. A failure at the tried length that left a
    /// shorter step sets the bound; anything else relaxes it.
    pub fn after_step(&mut self, tried: f64, taken: f64, failed: bool) {
        if failed && taken < 0.99 * tried {
            self.limit = NEWTON_CAP_FRACTION * tried;
        } else {
            self.limit *= NEWTON_CAP_RELAX;
        }
    }
}

/// The first BDF step is at least this long (in sqrt(d/g)). diffsol's `bdf_state` picks its
/// first step by a nonstiff estimate (Hairer, Norsett and Wanner II.4.2) and takes the
/// problem's h0 only for its sign; on the Fig. 9 bed that estimate is 2e-5 at 40 x 144 and
/// 1e-4 at 10 x 36, and the march spent its first three factorizations growing out of it.
/// The error test still judges the first step: one that is too long is redone shorter.
///
/// A stiff bed's cost is chaotic in its first step (its late march may sit on the Newton
/// tolerance's residual floor just above `run.steady_tol` for long or short): with 1e-3
/// the hard cases e = 0.7 and e = eb = 0.7 on 12 x 24 take 2108 and 1035 steps, against 522
/// and 259 without the floor (and 456 and 253 with 3e-3; 401 and 252 with 1e-3 since the
/// bound on the steps after a Newton failure, [`NEWTON_CAP_FRACTION`]). 3e-3 was not
/// taken: it makes the start-up record three times less accurate than the tight march's
/// (`tests/finish.rs`), and 128 x 256 took 14 LUs and 51 s with it against 13 and 45-47 s.
pub const INITIAL_STEP: f64 = 1e-3;

/// Effort where the mass is: a cell whose density is below this fraction of the densest
/// cell's is integrated to the accuracy of a cell at this fraction. Its density to an
/// absolute error of rtol times the fraction's density (not to its own relative one: a
/// cell of 1e-14 of the bed would otherwise set the step while the gas under the lid
/// drains or sinks), its T and the velocities beside it to rtol times their scale
/// times (fraction density / their density): what they carry, not what they are, is
/// controlled.
pub const ERROR_FLOOR: f64 = 1e-6;

/// The integrator's absolute tolerances of each unknown for a march from `y0` (see
/// [`ERROR_FLOOR`]): n and T relative to themselves, u relative to sqrt(T) at its face,
/// loosened where the bed holds nearly nothing; T floored at 1e-3 of the coldest cell's
/// and u at the coldest cell's sqrt(T).
pub fn absolute_tolerances(model: &Model, y0: &[f64], rtol: f64) -> Vec<f64> {
    let g = &model.grid;
    let nc = g.cells();
    let scales = model.scales(y0);
    let floor_t = y0[nc..2 * nc].iter().cloned().fold(f64::INFINITY, f64::min);
    let n: Vec<f64> = y0[..nc]
        .iter()
        .map(|&v| model.effective_density(v).abs())
        .collect();
    let floor_n = ERROR_FLOOR * n.iter().cloned().fold(0.0, f64::max);
    // how much less than the floor a control volume's density is (at least 1)
    let loose = |density: f64| (floor_n / density).max(1.0);
    scales
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            let (field, a, b) = g.locate(k);
            let s = match field {
                Field::Density => s.max(floor_n),
                Field::Temperature => s.max(1e-3 * floor_t) * loose(n[g.cell(a, b)]),
                Field::RadialVelocity | Field::AxialVelocity => {
                    let (down, up) = g.cells_of_unknown(k);
                    s.max(floor_t.sqrt()) * loose(0.5 * (n[down] + n[up]))
                }
            };
            rtol * s
        })
        .collect()
}

/// Settings of one integration.
#[derive(Clone, Debug)]
pub struct Settings {
    pub t_end: f64,
    pub steady_tol: f64,
    /// When snapshots are written (its origin, if unset, is the start of the integration).
    pub snapshots: SnapshotSchedule,
    pub rtol: f64,
    /// Most steps before the run stops as failed.
    pub max_steps: usize,
    /// How the approach to steady state ends.
    pub finish: Finish,
}

/// A Newton finish is tried once the march's residual is this fraction of its peak (and
/// again each time it falls by this factor more, after a failed try).
pub const HANDOVER_DROP: f64 = 0.1;

/// Most iterations of a Newton finish: from a state past the start-up it converges in about
/// ten (most of the later ones chord steps, which cost no factorization), and a try that
/// needs more is better left to the march.
pub const FINISH_ITERATIONS: usize = 30;

/// One try of a Newton finish, as the observer sees it.
#[derive(Clone, Debug)]
pub struct NewtonTry {
    /// Which try (1, 2, ...).
    pub number: usize,
    /// The march's time it started from.
    pub time: f64,
    pub iterations: usize,
    /// LU factorizations of the run so far, this try's included.
    pub factorizations: usize,
    /// `None` when it converged (and was kept), else why not.
    pub failure: Option<String>,
    /// The solve alongside the march ([`Alongside`]), from the initial state at `time`.
    pub alongside: bool,
    /// That solve ran before the march ([`Alongside::first`]).
    pub before: bool,
}

/// A try of the Newton finish stops as soon as a step with a fresh Jacobian leaves more
/// than this fraction of the merit: damped steps mean the march's state is not yet in
/// Newton's fast basin. It was 0.5 until 2026-12-22: on the paper cases' stretched grid
/// refined (40 x 96 to 64 x 128) the first try's first step leaves 0.56-0.57 and then
/// converges in 10-11 iterations, where stopping it cost a second try a decade later and
/// 30 more march steps (40 x 144: 3.3 s against 5.3 s); the uniform grids from 20 x 72 to
/// 128 x 256 are bit for bit the same, and the random suite's outcomes too (seeds 1-5,
/// both closures, on 10 x 36 and on the stretched 10 x 24), for 1-4% more LUs.
pub const FINISH_CONTRACTION: f64 = 0.6;

/// A Newton solve from the march's initial state on another core, while the march records
/// the start-up: when the march would try its Newton finish ([`HANDOVER_DROP`]), it takes
/// this solve's steady state instead, if that converged and the march is heading toward
/// it ([`ALONGSIDE_HEADING`]); otherwise it tries its own finish as before. On one run that
/// has the machine's two cores the finish's factorizations then overlap the record (the
/// Fig. 9 job on its stretched 10 x 24: medians 0.087-0.100 s against 0.096-0.115 s;
/// 40 x 144 with its estimate: 2.1 s against 3.3-3.5 s; README "Speed"). The march waits for the solve at that step, so that a run's outcome does not
/// depend on which thread was faster; the solve is cancelled when the march ends first.
pub struct Alongside {
    result: Mutex<Option<NewtonOutcome>>,
    done: Condvar,
    cancel: Arc<AtomicBool>,
    /// The symbolic LU and colouring of the Jacobian's pattern, analysed once for the
    /// march and the solve (None for an outcome given, [`Alongside::given`]).
    shared: Option<Arc<SharedAnalyses>>,
    /// Whether the solve ran before the march ([`Alongside::first`]), not beside it.
    before: bool,
}

/// The march takes the steady state of the solve alongside it only when its own rate of
/// change points toward that state: the cosine between f(y) and y* - y, in the steady
/// measure's weights at the march's state (each unknown relative to its scale, weighted by
/// mass), at least this. On the Fig. 9 case it is 0.91 at the hand-over (t* = 12.4, the
/// march's state still 8% from the steady one); toward the steady states of the same bed
/// with ew = 0.6, 0.72 or 0.8 it is 0.94, 0.86 and 0.28: the test tells a state of another
/// bed only when it is far, and the march's state at the hand-over is too far from the
/// steady state to tell more (as it is for the Newton finish from it).
pub const ALONGSIDE_HEADING: f64 = 0.5;

/// The solve before the march ([`Alongside::first`]) gives up once a step with a fresh
/// Jacobian leaves more than this fraction of the merit: there the march waits for it, and
/// each of its factorizations costs seconds (at 128 x 256 ~2.5 s). From the column start
/// of the paper's case the worst such step leaves 0.66 (the first, halved once; 64 x 128
/// and 128 x 256 alike); a solve that must be damped again and again is not converging.
pub const FIRST_CONTRACTION: f64 = 0.9;

impl Alongside {
    /// One for a run of `model`, its solve still to be run ([`Alongside::solve`]).
    pub fn new(model: &Model) -> Self {
        let order = ColumnOrder::for_grid(&model.grid);
        Alongside {
            shared: Some(Arc::new(SharedAnalyses::new(order))),
            ..Self::empty()
        }
    }

    /// [`Alongside::new`] for a solve run before the march ([`Alongside::first`]).
    pub fn first_for(model: &Model) -> Self {
        Alongside {
            before: true,
            ..Self::new(model)
        }
    }

    fn empty() -> Self {
        Alongside {
            result: Mutex::new(None),
            done: Condvar::new(),
            cancel: Arc::new(AtomicBool::new(false)),
            shared: None,
            before: false,
        }
    }

    /// One whose solve has already ended with `outcome` (a solve done elsewhere, or a state
    /// a test hands the march).
    pub fn given(outcome: NewtonOutcome) -> Self {
        let a = Self::empty();
        *a.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
        a
    }

    /// Whether a run of `model` with `settings` gets a solve alongside: a Newton finish is
    /// to come, the Jacobian work may use the other core (one run has the machine, see
    /// [`parallel_assembly`]), and the grid is small enough for two factorizations at once
    /// (below [`RELEASE_FACTORS_ABOVE`] unknowns).
    pub fn wanted(model: &Model, settings: &Settings) -> bool {
        settings.finish == Finish::Newton
            && parallel_assembly()
            && model.grid.unknowns() < RELEASE_FACTORS_ABOVE
    }

    /// Whether a run of `model` with `settings` gets the solve before its march instead:
    /// a Newton finish is to come and the grid is too large for two factorizations at
    /// once ([`RELEASE_FACTORS_ABOVE`] unknowns and more), so the solve from the initial
    /// state runs first, its factors freed before the march allocates its own.
    pub fn first(model: &Model, settings: &Settings) -> bool {
        settings.finish == Finish::Newton && model.grid.unknowns() >= RELEASE_FACTORS_ABOVE
    }

    /// Newton's method from `y0` holding `particles`, to `tol`, on the calling thread (not
    /// the march's), its Jacobians assembled there alone (with the machine's threads before
    /// the march, [`Alongside::first`]); the outcome is kept for
    /// [`Alongside::wait`], also when the solve panics. Returns the steady state when the
    /// solve converged (a copy, for work the march may want with it).
    pub fn solve(&self, model: &Model, y0: &[f64], particles: f64, tol: f64) -> Option<Vec<f64>> {
        /// Hands a failed outcome to the march if the solve unwinds before it kept one.
        struct Kept<'a>(&'a Alongside, &'a [f64]);
        impl Drop for Kept<'_> {
            fn drop(&mut self) {
                let mut r = self.0.result.lock().unwrap_or_else(|e| e.into_inner());
                if r.is_none() {
                    let why = "the solve alongside the march panicked".to_string();
                    *r = Some(NewtonOutcome::failed(self.1, why));
                }
                self.0.done.notify_all();
            }
        }
        let kept = Kept(self, y0);
        let opts = NewtonOptions {
            tol,
            max_iterations: FINISH_ITERATIONS,
            particles,
            min_contraction: if self.before { FIRST_CONTRACTION } else { 1.0 },
            cancel: Some(self.cancel.clone()),
        };
        let work = || {
            let structure = match &self.shared {
                Some(shared) => Structure::sharing(model, shared),
                None => Structure::new(model, None),
            };
            match structure {
                Ok(s) => solve_steady_with(model, y0, &opts, Some(&s)),
                Err(why) => NewtonOutcome::failed(y0, why),
            }
        };
        // before the march the solve has the machine; beside it, its own thread
        let out = if self.before {
            work()
        } else {
            serial_jacobians(work)
        };
        let steady = out.converged().then(|| out.y.clone());
        *self.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(out);
        drop(kept);
        steady
    }

    /// The solve's outcome, once it has one.
    fn wait(&self) -> NewtonOutcome {
        let mut r = self.result.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(out) = r.take() {
                return out;
            }
            r = self.done.wait(r).unwrap_or_else(|e| e.into_inner());
        }
    }

    /// Stop the solve at its next iteration.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The flag [`Alongside::cancel`] sets, for work that follows the solve on its thread.
    pub fn cancelled(&self) -> &Arc<AtomicBool> {
        &self.cancel
    }
}

/// Newton's measure, like the march's, weighs cells by their mass: in the vacuum under the
/// lid it may settle on densities the march would not reach; a steady state whose lowest
/// density (of the first `cells` unknowns) is below the march's, and negative, is refused.
fn below_march(steady: &[f64], march: &[f64], cells: usize) -> bool {
    let lowest = |v: &[f64]| v[..cells].iter().copied().fold(f64::INFINITY, f64::min);
    lowest(steady) < lowest(march).min(0.0)
}

/// The cosine between the march's rate `f` = f(y) (the right-hand side the march has
/// already evaluated at `y`) and its way to `target`, target - y, in the steady measure's
/// weights at `y` (each unknown over its scale, weighted by mass).
pub fn heading(model: &Model, y: &[f64], f: &[f64], target: &[f64]) -> f64 {
    let (scales, masses) = (model.scales(y), model.masses(y));
    let (mut fd, mut ff, mut dd) = (0.0, 0.0, 0.0);
    for k in 0..y.len() {
        let w = masses[k] / (scales[k] * scales[k]);
        let d = target[k] - y[k];
        fd += w * f[k] * d;
        ff += w * f[k] * f[k];
        dd += w * d * d;
    }
    let c = fd / (ff.sqrt() * dd.sqrt());
    if c.is_finite() { c } else { 0.0 }
}

/// From this many unknowns on, the march's LU factors are freed while a Newton finish
/// holds its own (at 128 x 256 each takes most of a GiB); below, keeping them saves the
/// march a factorization after the finish (it marches on to complete the record) or a
/// failed try: at 40 x 144 (22856 unknowns) 0.2 s of 3.7, for 70 MiB more peak memory
/// (300 MiB). From here on, too, the solve from the initial state runs before the march,
/// not beside it ([`Alongside::first`]).
pub const RELEASE_FACTORS_ABOVE: usize = 50_000;

/// Most tries of the Newton finish in one run; after them the march goes on alone.
pub const FINISH_TRIES: usize = 3;

/// A march whose residual stops falling (a plateau above `run.steady_tol` while its steps
/// keep growing: the BDF's Newton tolerance leaves a floor) gets further tries, each once
/// its time has grown this factor since the last try, at most [`STALL_TRIES`] of them.
pub const STALL_TIME_FACTOR: f64 = 100.0;

/// Most tries of the Newton finish on a stalled march, beyond [`FINISH_TRIES`].
pub const STALL_TRIES: usize = 2;

/// The march takes the tight Newton factor [`NEWTON_TOLERANCE`] after this many failed
/// tries of the Newton finish. A first failure is often an early hand-over that the next
/// try, a decade lower, repairs (at 128 x 256 the residual falls a decade below its peak at
/// t* = 1.9, before the roll has formed, and that try stops at a damped step: the second
/// converges); tightening after it cost that run 100 more triangular solves (272 against
/// 173) and 15% of its time. A march whose second try fails too may have to reach the
/// steady state by itself, and the tries on a plateau need the tight factor's lower floor
/// (`tests/finish.rs`, the stalled march, fails when the march tightens only after
/// three).
pub const TIGHT_AFTER_FAILED_TRIES: usize = 2;

/// A march whose residual has not fallen below 0.9 of its lowest value (nor risen above
/// 1 / 0.9 of its highest, as in the start-up) for this many steps is stalled, whatever
/// its step budget ([`Progress`]): a march that converges, however slowly, makes that
/// progress sooner (the slowest converging beds of the random suite take ~5000 steps in
/// all), while a
/// stalled one (the step size held at 1e-3 by a collapsing layer, a residual on a floor)
/// would otherwise spend its whole budget (20000 steps: minutes) before it says so. It
/// serves the column start most: its fallbacks (continuation, rest) take over after this
/// many steps.
pub const NO_PROGRESS_STEPS: usize = 2000;

/// A state whose thermal and mean-flow energy has grown to this many times its start's has
/// run away ([`Failure::RanAway`]). The drive sets the bed's energy: T stays of the order
/// of Vb^2 (the base heats a bed below 2 Vb^2 / (1 - eb) and cools one above), and over
/// the drives users sweep (Vb* 0.6-3) Vb^2 changes 25-fold, so a continuation from a
/// file stays far below this. A state that runs away (a near-empty cell's flow and T
/// growing without bound, the step size collapsing after it) passes it within steps.
pub const RUNAWAY_FACTOR: f64 = 1e6;

/// The bed's thermal and mean-flow energy, 2 pi sum ((3/2) n T + (1/2) n |u|^2) r dr dz.
fn bed_energy(model: &Model, y: &[f64]) -> f64 {
    model.fluctuation_energy(y) + crate::diagnostics::mean_flow_energy(model, y)
}

/// The march's record of progress for [`NO_PROGRESS_STEPS`]: its lowest residual (with
/// the time and step of it) and its highest.
#[derive(Clone, Copy, Debug)]
struct Progress {
    lowest: f64,
    lowest_time: f64,
    /// The step from which the march has made no progress.
    since: usize,
    highest: f64,
}

impl Progress {
    fn new(residual: f64, time: f64) -> Self {
        Self {
            lowest: residual,
            lowest_time: time,
            since: 0,
            highest: residual,
        }
    }

    /// Record the residual after step `steps` at `time`; the number of steps without
    /// progress when they have reached `limit`.
    fn stalled(&mut self, residual: f64, time: f64, steps: usize, limit: usize) -> Option<usize> {
        if residual < 0.9 * self.lowest {
            (self.lowest, self.lowest_time, self.since) = (residual, time, steps);
        } else if residual > self.highest / 0.9 {
            // still in the start-up: the residual grows as the roll forms
            self.highest = residual;
            self.since = steps;
        } else if steps - self.since >= limit {
            return Some(steps - self.since);
        }
        None
    }
}

/// How a run that converged by a Newton finish got there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonFinish {
    /// The march's time when Newton's method was started.
    pub from_time: f64,
    /// The march's residual there.
    pub from_residual: f64,
    /// Newton iterations of the successful try.
    pub iterations: usize,
    /// Tries, the successful one included (0: the solve alongside the march was taken).
    pub tries: usize,
    /// Set when the steady state is that of the solve alongside the march ([`Alongside`]):
    /// `from_time` is then the march's initial time.
    pub alongside: Option<AlongsideCheck>,
}

/// Where the march took the steady state of the solve alongside it: the march's time and
/// residual there, and the cosine between the march's rate and its way to that state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlongsideCheck {
    pub time: f64,
    pub residual: f64,
    pub heading: f64,
    /// The solve ran before the march ([`Alongside::first`]), not beside it.
    pub before: bool,
}

impl AlongsideCheck {
    /// When the solve ran, as the summary, `vibrobed info` and `/steady@finish_solved`
    /// say it: `"before"` or `"alongside"` (the march).
    pub fn solved(&self) -> &'static str {
        if self.before { "before" } else { "alongside" }
    }
}

/// What the observer sees after every accepted step.
#[derive(Clone, Copy, Debug)]
pub struct StepInfo {
    pub time: f64,
    pub step_size: f64,
    pub residual: f64,
    pub steps: usize,
    pub wall_seconds: f64,
    /// LU factorizations so far.
    pub factorizations: usize,
    /// Newton iterations of the BDF steps so far.
    pub newton_iterations: usize,
}

/// Hooks of the time loop: output writers and progress bars.
pub trait Observer {
    /// After every accepted step.
    fn step(&mut self, _info: &StepInfo, _y: &[f64]) -> anyhow::Result<()> {
        Ok(())
    }
    /// At every snapshot time.
    fn snapshot(&mut self, _time: f64, _y: &[f64]) -> anyhow::Result<()> {
        Ok(())
    }
    /// Whether the initial state is a snapshot (not when continuing a file that has it).
    fn snapshot_initial_state(&self) -> bool {
        true
    }
    /// Checked after every step: stop the run (e.g. on Ctrl-C).
    fn interrupted(&self) -> bool {
        false
    }
    /// After each try of a Newton finish.
    fn newton_try(&mut self, _try: &NewtonTry) {}
    /// Whether what has been observed so far is the record the run must keep before it
    /// may stop at `steady` (found by a Newton finish): e.g. the roll's formation.
    fn record_complete(&mut self, _steady: &[f64]) -> bool {
        true
    }
}

/// An observer that does nothing.
pub struct Silent;
impl Observer for Silent {}

/// Why a run stopped before steady state. Each reason begins with its class word
/// ([`Failure::class`]), e.g. `stalled: the integrator failed at t = ...`.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Failure {
    #[error(
        "t_end: not converged: reached t_end = {t_end} with residual {residual:.3e} (steady_tol {tol:.1e}); {held}"
    )]
    NotConverged {
        t_end: f64,
        residual: f64,
        tol: f64,
        /// Where the residual comes from ([`crate::solver::steady::held_by`]).
        held: String,
    },
    #[error(
        "stalled: the integrator failed at t = {time:.6}: {message} (step size collapse or Newton failure)"
    )]
    Solver { time: f64, message: String },
    #[error(
        "stalled: negative {what} {value:.3e} at t = {time:.6} in cell (z = {z:.2}, r = {r:.2})"
    )]
    Negative {
        what: &'static str,
        value: f64,
        time: f64,
        z: f64,
        r: f64,
    },
    #[error(
        "inadmissible: packing fraction {eta:.3} above the maximum {MAX_PACKING} at t = {time:.6} in cell (z = {z:.2}, r = {r:.2})"
    )]
    Overpacked { eta: f64, time: f64, z: f64, r: f64 },
    #[error("stalled: non-finite value at t = {time:.6} in unknown {index}")]
    NonFinite { time: f64, index: usize },
    /// The bed's energy passed [`RUNAWAY_FACTOR`] times its energy at the start: the state
    /// is no longer a bed's. The run keeps the state of its lowest residual.
    #[error(
        "stalled: the state ran away at t = {time:.6}: the bed's thermal and flow energy {energy:.3e} passed {RUNAWAY_FACTOR:.0e} times its start's {start:.3e} (residual {residual:.3e}); fastest-changing unknown: {fastest}; the state kept is that of the lowest residual, {best:.3e} at t = {best_time:.6}"
    )]
    RanAway {
        time: f64,
        energy: f64,
        start: f64,
        residual: f64,
        fastest: String,
        best: f64,
        best_time: f64,
    },
    #[error("interrupted: output: {0}")]
    Observer(String),
    #[error(
        "stalled: step budget exhausted: {steps} steps reached t = {time:.6} with step size {step:.3e}; fastest-changing unknown: {fastest} (the steps stay small; raise run.max_steps or refine the grid)"
    )]
    StepBudget {
        steps: usize,
        time: f64,
        step: f64,
        fastest: String,
    },
    #[error(
        "stalled: no progress: the residual has stayed above 0.9 of its lowest value {best:.3e} (at t = {best_time:.6}) and below its highest for {steps} steps, to t = {time:.6}; fastest-changing unknown: {fastest}"
    )]
    NoProgress {
        steps: usize,
        best: f64,
        best_time: f64,
        time: f64,
        fastest: String,
    },
    #[error("stalled: Newton's method failed: {0}")]
    Newton(String),
    #[error("interrupted: at t = {time:.6}")]
    Interrupted { time: f64 },
    /// A stall (`cause`) in a state whose density falls by more than a factor e from one
    /// cell to the next where the bed's mass is (see `diagnostics::resolution`).
    #[error(
        "under-resolved: the density scale height {scale_height:.3} at (z = {z:.2}, r = {r:.2}) is below the cell height {cell_height:.3} where the mass is (grid.nz = {nz} would resolve it); {cause}"
    )]
    UnderResolved {
        scale_height: f64,
        cell_height: f64,
        z: f64,
        r: f64,
        nz: usize,
        cause: Box<Failure>,
    },
    /// A failure of the elastic-wall column that starts the run, as the run reports it.
    #[error("{}", in_column_start(.0))]
    InColumnStart(Box<Failure>),
}

/// "class: in the elastic-wall column start: what happened".
fn in_column_start(f: &Failure) -> String {
    let text = f.to_string();
    let class = f.class();
    let what = text
        .strip_prefix(class)
        .and_then(|t| t.strip_prefix(": "))
        .unwrap_or(&text);
    format!("{class}: in the elastic-wall column (initial state): {what}")
}

impl Failure {
    /// The failure's class, the first word of its reason and the `failure` attribute of
    /// `/steady`: `inadmissible` (the bed packs above the maximum), `unstable`,
    /// `under-resolved`, `stalled` (step size collapse, step budget, a state that left the
    /// physical range), `interrupted` (by the user or a failed write), `t_end`.
    pub fn class(&self) -> &'static str {
        match self {
            Failure::NotConverged { .. } => "t_end",
            Failure::Solver { .. }
            | Failure::Negative { .. }
            | Failure::NonFinite { .. }
            | Failure::RanAway { .. }
            | Failure::StepBudget { .. }
            | Failure::NoProgress { .. }
            | Failure::Newton(_) => "stalled",
            Failure::Overpacked { .. } => "inadmissible",
            Failure::Observer(_) | Failure::Interrupted { .. } => "interrupted",
            Failure::UnderResolved { .. } => "under-resolved",
            Failure::InColumnStart(f) => f.class(),
        }
    }

    /// Whether the failure is the march's own (a stall): the kind a coarse grid can cause.
    pub fn is_stall(&self) -> bool {
        self.class() == "stalled"
    }
}

/// The end of an integration.
#[derive(Debug)]
pub struct Outcome {
    pub y: Vec<f64>,
    pub time: f64,
    pub residual: f64,
    pub steps: usize,
    pub wall_seconds: f64,
    /// Counts and times of the pieces of the time loop.
    pub profile: Profile,
    /// `None` when steady state was reached.
    pub failure: Option<Failure>,
    /// Set when a Newton finish reached the steady state (`y`; `time` is then the march's
    /// last time).
    pub newton_finish: Option<NewtonFinish>,
}

impl Outcome {
    pub fn converged(&self) -> bool {
        self.failure.is_none()
    }
}

/// Integrate from `y0` at `t0` until the scaled residual falls below the tolerance, the
/// end time is reached, or the state becomes unphysical.
pub fn integrate(
    model: &Model,
    y0: Vec<f64>,
    t0: f64,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Outcome {
    integrate_alongside(model, y0, t0, settings, observer, None)
}

/// [`integrate`] with a Newton solve from `y0` running alongside ([`Alongside`]), which the
/// march cancels when it ends.
pub fn integrate_alongside(
    model: &Model,
    y0: Vec<f64>,
    t0: f64,
    settings: &Settings,
    observer: &mut dyn Observer,
    alongside: Option<&Alongside>,
) -> Outcome {
    /// Cancels the solve alongside on every way out, a panic's too.
    /// Not once the march has taken the solve's state: what follows the solve on its
    /// thread (the error estimate of that state) is then wanted to its end.
    struct CancelOnExit<'a>(std::cell::Cell<Option<&'a Alongside>>);
    impl Drop for CancelOnExit<'_> {
        fn drop(&mut self) {
            if let Some(a) = self.0.get() {
                a.cancel();
            }
        }
    }
    let cancel_on_exit = CancelOnExit(std::cell::Cell::new(alongside));
    let start = Instant::now();
    let atol = absolute_tolerances(model, &y0, settings.rtol);
    // a start that is already unphysical (e.g. a bed that does not fit below the packing
    // limit) fails here with its cause, not as Newton failures of the first step
    let recorder = Recorder::default();
    let fail = |y: Vec<f64>, time: f64, residual: f64, f: Failure| Outcome {
        y,
        time,
        residual,
        steps: 0,
        wall_seconds: start.elapsed().as_secs_f64(),
        profile: recorder.get(),
        failure: Some(f),
        newton_finish: None,
    };
    if let Some(f) = check_state(model, &y0, t0) {
        return fail(y0, t0, f64::NAN, f);
    }
    let solver_failure = |e: diffsol::error::DiffsolError| Failure::Solver {
        time: t0,
        message: e.to_string(),
    };
    // the march and the solve alongside analyse the pattern once between them
    let shared = alongside.and_then(|a| a.shared.clone());
    let eqn = match &shared {
        Some(sh) => OdeSystem::sharing(model.clone(), y0.clone(), recorder.clone(), sh),
        None => OdeSystem::new(model.clone(), y0.clone(), recorder.clone()),
    };
    let problem_with = |newton_tolerance: f64| {
        let eqn = eqn.clone();
        let mut problem = OdeBuilder::<M>::new()
            .t0(t0)
            .h0(INITIAL_STEP)
            .rtol(settings.rtol)
            .atol(atol.clone())
            .build_from_eqn(eqn)?;
        problem.ode_options.max_number_timesteps = usize::MAX;
        problem.ode_options.min_timestep = 1e-12;
        problem.ode_options.nonlinear_solver_tolerance = newton_tolerance;
        problem.ode_options.max_timestep_growth = Some(MAX_STEP_GROWTH);
        Ok::<_, diffsol::error::DiffsolError>(problem)
    };
    // a march that hands over to a Newton finish starts loose; the tight problem is built
    // once TIGHT_AFTER_FAILED_TRIES tries have failed (and lives as long as the solver
    // that borrows it)
    let loose = settings.finish == Finish::Newton;
    let first = if loose {
        START_NEWTON_TOLERANCE
    } else {
        NEWTON_TOLERANCE
    };
    let problem = match problem_with(first) {
        Ok(p) => p,
        Err(e) => return fail(y0, t0, f64::NAN, solver_failure(e)),
    };
    let tight_problem = std::cell::OnceCell::new();
    let order = ColumnOrder::for_grid(&model.grid);
    let linear_solver = match shared {
        Some(sh) => SupernodalLu::sharing(sh, recorder.clone()),
        None => SupernodalLu::new(order.clone(), recorder.clone()),
    };
    let mut factors = linear_solver.handle();
    let mut structure: Option<Result<Structure, String>> = None;
    let built = problem.bdf_state::<SupernodalLu>().and_then(|mut state| {
        let h = state.as_mut().h;
        *h = h.max(INITIAL_STEP);
        diffsol::Bdf::<_, _, _, diffsol::NoAug<_>>::new(&problem, state, linear_solver)
    });
    let mut solver = match built {
        Ok(s) => s,
        Err(e) => return fail(y0, t0, f64::NAN, solver_failure(e)),
    };
    let mut tight = !loose;
    let mut newton_cap = NewtonCap::default();
    let mut dy = vec![0.0; y0.len()];
    model.rhs(&y0, &mut dy);
    let mut residual = model.scaled_residual(&y0, &dy);
    let schedule = settings.snapshots.starting_at(t0);
    let mut next_snapshot = schedule.next_after(t0);
    let mut steps = 0;
    // the Newton finish: when to try next, how often it was tried, and its steady state
    // while the march goes on to complete the record
    let mut peak = residual;
    let mut progress = Progress::new(residual, t0);
    let mut tries = 0;
    let mut last_try = f64::INFINITY;
    let mut found: Option<(Vec<f64>, f64, NewtonFinish)> = None;
    let particles = model.particles(&y0);
    // the solve alongside, until the march takes (or refuses) its outcome
    let mut pending = alongside.filter(|_| settings.finish == Finish::Newton);
    let start_residual = residual;
    // the state of the lowest residual so far, which a run that runs away keeps
    let mut best = (residual, t0, y0.clone());
    let start_energy = bed_energy(model, &y0);
    let initial = if observer.snapshot_initial_state() {
        observer.snapshot(t0, &y0)
    } else {
        Ok(())
    };
    if let Err(e) = initial {
        return fail(y0, t0, residual, Failure::Observer(e.to_string()));
    }
    // every exit of the time loop: the state to report, its time and residual, and why
    let mut newton_finish = None;
    let (y_end, t_end, residual, failure) = loop {
        if residual < settings.steady_tol {
            let state = solver.state();
            break (slice(state.y).to_vec(), state.t, residual, None);
        }
        let (t_now, y_now) = {
            let s = solver.state();
            (s.t, slice(s.y).to_vec())
        };
        if t_now >= settings.t_end {
            let f = Failure::NotConverged {
                t_end: settings.t_end,
                residual,
                tol: settings.steady_tol,
                held: held_by(model, &y_now),
            };
            break (y_now, t_now, residual, Some(f));
        }
        let h_before = solver.state().h;
        let fails_before = solver.get_statistics().number_of_nonlinear_solver_fails;
        solver.config_mut().maximum_timestep_growth = newton_cap.growth(h_before);
        let step_start = Instant::now();
        let stepped = solver.step();
        recorder.timed(step_start, |p, s| p.step_seconds += s);
        if stepped.is_ok() {
            let failed = solver.get_statistics().number_of_nonlinear_solver_fails > fails_before;
            newton_cap.after_step(h_before, solver.state().t - t_now, failed);
        }
        if let Err(e) = stepped {
            let f = Failure::Solver {
                time: t_now,
                message: format!("{e}; fastest-changing unknown: {}", fastest(model, &y_now)),
            };
            break (y_now, t_now, residual, Some(f));
        }
        steps += 1;
        let state = solver.state();
        let (time, h) = (state.t, state.h);
        let y = slice(state.y).to_vec();
        if let Some(f) = check_state(model, &y, time) {
            break (y_now, t_now, residual, Some(f));
        }
        // snapshots on the schedule; once a step spans several snapshot times, only the
        // last of them is written (the states in between are interpolants of one step)
        if next_snapshot <= time {
            let ts = schedule.last_until(time);
            let ys = match solver.interpolate(ts) {
                Ok(v) => slice(&v).to_vec(),
                Err(_) => y.clone(),
            };
            if let Err(e) = observer.snapshot(ts, &ys) {
                break (y, time, residual, Some(Failure::Observer(e.to_string())));
            }
            next_snapshot = schedule.next_after(ts);
        }
        model.rhs(&y, &mut dy);
        let new_residual = model.scaled_residual(&y, &dy);
        if !new_residual.is_finite() {
            let index = dy.iter().position(|v| !v.is_finite()).unwrap_or(0);
            let f = Failure::NonFinite { time, index };
            break (y_now, t_now, residual, Some(f));
        }
        residual = new_residual;
        let energy = bed_energy(model, &y);
        if energy > RUNAWAY_FACTOR * start_energy {
            let f = Failure::RanAway {
                time,
                energy,
                start: start_energy,
                residual,
                fastest: fastest(model, &y),
                best: best.0,
                best_time: best.1,
            };
            let (r, t, y) = best;
            break (y, t, r, Some(f));
        }
        if residual < best.0 {
            best.2.copy_from_slice(&y);
            (best.0, best.1) = (residual, time);
        }
        if let Some(stalled) = progress.stalled(residual, time, steps, NO_PROGRESS_STEPS) {
            let f = Failure::NoProgress {
                steps: stalled,
                best: progress.lowest,
                best_time: progress.lowest_time,
                time,
                fastest: fastest(model, &y),
            };
            break (y, time, residual, Some(f));
        }
        if steps >= settings.max_steps {
            let f = Failure::StepBudget {
                steps,
                time,
                step: h,
                fastest: fastest(model, &y),
            };
            break (y, time, residual, Some(f));
        }
        if observer.interrupted() {
            let f = Failure::Interrupted { time };
            break (y, time, residual, Some(f));
        }
        let info = StepInfo {
            time,
            step_size: h,
            residual,
            steps,
            wall_seconds: start.elapsed().as_secs_f64(),
            factorizations: recorder.get().factorizations,
            newton_iterations: solver
                .get_statistics()
                .number_of_nonlinear_solver_iterations,
        };
        let observer_start = Instant::now();
        let observed = observer.step(&info, &y);
        recorder.timed(observer_start, |p, s| p.observer_seconds += s);
        if let Err(e) = observed {
            break (y, time, residual, Some(Failure::Observer(e.to_string())));
        }
        if settings.finish == Finish::Newton && found.is_none() {
            peak = peak.max(residual);
            let dropped = tries < FINISH_TRIES && residual <= HANDOVER_DROP * peak;
            let stalled = tries > 0
                && tries < FINISH_TRIES + STALL_TRIES
                && time >= STALL_TIME_FACTOR * last_try;
            let due = (dropped || stalled) && residual >= settings.steady_tol;
            if due && let Some(a) = pending.take() {
                let wait_start = Instant::now();
                let n = a.wait();
                recorder.timed(wait_start, |p, s| {
                    p.jacobians += n.jacobians;
                    p.factorizations += n.factorizations;
                    p.newton_finish_seconds += s;
                });
                let cos = n.converged().then(|| heading(model, &y, &dy, &n.y));
                let failure = match cos {
                    None => n.failure.clone(),
                    Some(_) if below_march(&n.y, &y, model.grid.cells()) => {
                        Some("a density below the march's in the vacuum".into())
                    }
                    Some(c) if c < ALONGSIDE_HEADING => Some(format!(
                        "the march is not heading toward it (cosine {c:.2} between its rate and its way there)"
                    )),
                    Some(_) => None,
                };
                observer.newton_try(&NewtonTry {
                    number: 0,
                    time: t0,
                    iterations: n.iterations,
                    factorizations: recorder.get().factorizations,
                    failure: failure.clone(),
                    alongside: true,
                    before: a.before,
                });
                if let (None, Some(heading)) = (failure, cos) {
                    cancel_on_exit.0.set(None);
                    let how = NewtonFinish {
                        from_time: t0,
                        from_residual: start_residual,
                        iterations: n.iterations,
                        tries: 0,
                        alongside: Some(AlongsideCheck {
                            time,
                            residual,
                            heading,
                            before: a.before,
                        }),
                    };
                    found = Some((n.y, n.residual, how));
                }
            }
            if due && found.is_none() {
                tries += 1;
                last_try = time;
                let opts = NewtonOptions {
                    tol: settings.steady_tol,
                    max_iterations: FINISH_ITERATIONS,
                    particles,
                    min_contraction: FINISH_CONTRACTION,
                    cancel: None,
                };
                let finish_start = Instant::now();
                // on a large grid the march's factors make room for Newton's (if Newton
                // fails, the march's next solve factorizes its matrix again)
                if y.len() >= RELEASE_FACTORS_ABOVE {
                    factors.release();
                }
                // the pattern, colouring and symbolic LU, built at the first try (the
                // symbolic LU the march's own) and kept for the next
                if structure.is_none() {
                    let s = Structure::new(model, Some(&factors));
                    if s.as_ref().is_ok_and(|s| !s.shared) {
                        recorder.update(|p| p.symbolic_analyses += 1);
                    }
                    structure = Some(s);
                }
                let n = match structure.as_ref().expect("built above") {
                    Ok(s) => solve_steady_with(model, &y, &opts, Some(s)),
                    Err(_) => solve_steady(model, &y, &opts),
                };
                recorder.timed(finish_start, |p, s| {
                    p.jacobians += n.jacobians;
                    p.factorizations += n.factorizations;
                    p.newton_finish_seconds += s;
                });
                // a steady state less physical in the vacuum than the march's is refused
                let refused = n.converged() && below_march(&n.y, &y, model.grid.cells());
                observer.newton_try(&NewtonTry {
                    number: tries,
                    time,
                    iterations: n.iterations,
                    factorizations: recorder.get().factorizations,
                    failure: if refused {
                        Some("a density below the march's in the vacuum".into())
                    } else {
                        n.failure.clone()
                    },
                    alongside: false,
                    before: false,
                });
                if n.converged() && !refused {
                    let how = NewtonFinish {
                        from_time: time,
                        from_residual: residual,
                        iterations: n.iterations,
                        tries,
                        alongside: None,
                    };
                    found = Some((n.y, n.residual, how));
                } else {
                    // a decade lower next time
                    peak = residual;
                    // and the march goes on to reach the steady state itself: with the
                    // tight Newton test, from the state and history it has now
                    if !tight && tries >= TIGHT_AFTER_FAILED_TRIES {
                        tight = true;
                        let rebuilt = problem_with(NEWTON_TOLERANCE)
                            .map(|p| tight_problem.get_or_init(|| p))
                            .and_then(|p| {
                                let ls = SupernodalLu::new(order.clone(), recorder.clone());
                                factors = ls.handle();
                                diffsol::Bdf::<_, _, _, diffsol::NoAug<_>>::new(
                                    p,
                                    solver.state_clone(),
                                    ls,
                                )
                            });
                        match rebuilt {
                            Ok(s) => solver = s,
                            Err(e) => {
                                let f = Failure::Solver {
                                    time,
                                    message: e.to_string(),
                                };
                                break (y, time, residual, Some(f));
                            }
                        }
                    }
                }
            }
        }
        if let Some((steady, steady_residual, how)) = &found
            && observer.record_complete(steady)
        {
            newton_finish = Some(*how);
            break (steady.clone(), time, *steady_residual, None);
        }
    };
    Outcome {
        y: y_end,
        time: t_end,
        residual,
        steps,
        wall_seconds: start.elapsed().as_secs_f64(),
        profile: recorder.get(),
        failure,
        newton_finish,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretization::grid::Grid;
    use crate::model::{Physics, Regularization};

    /// The bound after a Newton failure: none at first (diffsol's growth up to
    /// MAX_STEP_GROWTH); a step that failed at h = 20 and was taken at 1.8 holds the next
    /// ones below 10 (growth from 2: at most 5; from 12: none), the bound growing by
    /// NEWTON_CAP_RELAX a step after; a failure the fresh Jacobian cured (taken at the tried
    /// length) sets no bound.
    #[test]
    fn a_newton_failure_bounds_the_steps_after_it_and_the_bound_relaxes() {
        let mut cap = NewtonCap::default();
        assert_eq!(cap.growth(1e-3), MAX_STEP_GROWTH);
        assert_eq!(cap.growth(1e6), MAX_STEP_GROWTH);
        cap.after_step(2.0, 2.0, true);
        assert_eq!(
            cap.growth(2.0),
            MAX_STEP_GROWTH,
            "a cured failure sets no bound"
        );
        cap.after_step(20.0, 1.8, true);
        let bound = NEWTON_CAP_FRACTION * 20.0;
        assert!((cap.growth(2.0) - bound / 2.0).abs() < 1e-12);
        assert_eq!(cap.growth(12.0), 1.0, "never below 1");
        let mut steps = 0;
        while cap.growth(2.0) < MAX_STEP_GROWTH {
            cap.after_step(2.0, 2.0, false);
            steps += 1;
        }
        // from 10 to 20 (2 x MAX_STEP_GROWTH) at 1.1 a step: 8 steps
        let expected = ((2.0 * MAX_STEP_GROWTH / bound).ln() / NEWTON_CAP_RELAX.ln()).ceil();
        assert_eq!(steps as f64, expected);
        // a later failure sets the bound anew, also above the current one
        cap.after_step(40.0, 12.0, true);
        assert!((cap.growth(4.0) - NEWTON_CAP_FRACTION * 40.0 / 4.0).abs() < 1e-12);
    }

    /// The no-progress stop: a residual on a plateau (within 10% of its lowest) stops the
    /// march after the limit's steps counted from its last gain; one that keeps falling,
    /// however slowly (10% per 1000 steps), never does; a start-up whose residual grows as
    /// the roll forms restarts the count.
    #[test]
    fn a_plateau_stalls_after_the_limit_and_slow_progress_never_does() {
        let limit = 100;
        let mut plateau = Progress::new(1e-3, 0.0);
        let mut stalled = None;
        for step in 1..=1000 {
            // 20% gains to step 19 (1.44e-5), then a plateau within 10% of that
            let r = if step < 20 {
                1e-3 * 0.8f64.powi(step as i32)
            } else {
                1.4e-5
            };
            if let Some(k) = plateau.stalled(r, step as f64, step, limit) {
                stalled = Some((step, k));
                break;
            }
        }
        // the last gain (by 10% or more) at step 19; stalled 100 steps later
        assert_eq!(stalled, Some((119, limit)));
        assert_eq!(plateau.lowest_time, 19.0);

        let mut slow = Progress::new(1e-3, 0.0);
        for step in 1..=10_000 {
            let r = 1e-3 * 0.9f64.powf(step as f64 / 1000.0 * 1.01);
            assert_eq!(
                slow.stalled(r, step as f64, step, 2 * 1000),
                None,
                "step {step}"
            );
        }

        let mut startup = Progress::new(1e-3, 0.0);
        for step in 1..=150 {
            // flat for 90 steps, then growing by 20% a step for ten, then flat again
            let r = 1e-3 * 1.2f64.powi((step as i32 - 90).clamp(0, 10));
            let out = startup.stalled(r, step as f64, step, limit);
            assert_eq!(out, None, "step {step}");
        }
        assert_eq!(startup.since, 100);
    }

    /// The tolerances of a column whose density falls by a decade per cell, from 1 to
    /// 1e-11: a density at or above 1e-6 of the densest keeps rtol x n and its T rtol x T;
    /// below, the density's tolerance is rtol x 1e-6 and its T's rtol x T x 1e-6 / n, the
    /// velocity between two such cells likewise with their mean density.
    #[test]
    fn tolerances_weigh_each_unknown_by_what_it_carries() {
        let nz = 12;
        let model = Model::new(Grid::new(1, nz, 5.0, 12.0), Physics::for_tests())
            .with_regularization(Regularization::NONE);
        let g = &model.grid;
        let mut y = vec![0.0; g.unknowns()];
        for j in 0..nz {
            y[g.n_index(j, 0)] = 10f64.powi(-(j as i32));
            y[g.t_index(j, 0)] = 2.0;
        }
        let rtol = 1e-5;
        let atol = absolute_tolerances(&model, &y, rtol);
        for j in 0..nz {
            let n = 10f64.powi(-(j as i32));
            let (expect_n, expect_t) = if n >= ERROR_FLOOR {
                (rtol * n, rtol * 2.0)
            } else {
                (rtol * ERROR_FLOOR, rtol * 2.0 * ERROR_FLOOR / n)
            };
            let rel = |a: f64, b: f64| (a / b - 1.0).abs();
            assert!(
                rel(atol[g.n_index(j, 0)], expect_n) < 1e-12,
                "n of cell {j}"
            );
            assert!(
                rel(atol[g.t_index(j, 0)], expect_t) < 1e-12,
                "T of cell {j}"
            );
        }
        for gz in 1..nz {
            let mean = 0.5 * (10f64.powi(1 - gz as i32) + 10f64.powi(-(gz as i32)));
            let expect = rtol * 2f64.sqrt() * (ERROR_FLOOR / mean).max(1.0);
            let got = atol[g.u_z_face_index(gz, 0)];
            assert!(
                (got / expect - 1.0).abs() < 1e-12,
                "u_z of face {gz}: {got} {expect}"
            );
        }
    }
}
