//! The `vibrobed` command line: a thin front end over the library.

use clap::{Args, Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use vibrobed::model::case::Case;
use vibrobed::run::{Report, RunError, RunOptions, default_output, run};

#[derive(Parser)]
#[command(
    name = "vibrobed",
    version,
    about = "Convection in vertically vibrated granular beds"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options that `run` and `sweep` share.
#[derive(Args)]
struct CaseOptions {
    /// Override a case key, e.g. --set restitution.wall=0.8 (repeatable; for a sweep, of
    /// every point).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// No progress bar (run) or line per finished point (sweep).
    #[arg(short, long)]
    quiet: bool,
    /// Overwrite existing output files.
    #[arg(long)]
    force: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case to steady state and write its HDF5 file.
    Run {
        /// The case file (TOML).
        #[arg(required_unless_present = "resume")]
        case: Option<PathBuf>,
        /// Continue a killed or interrupted run from the last state in its file (by the
        /// march: a resumed run continues the file's series).
        #[arg(long, value_name = "FILE", conflicts_with_all = ["case", "output", "sets", "force", "method"])]
        resume: Option<PathBuf>,
        /// Output file (default: output/<case name>.h5).
        #[arg(short, long)]
        output: Option<PathBuf>,
        #[command(flatten)]
        common: CaseOptions,
        /// How to find the steady state: march in time (bdf) or solve the steady equations
        /// directly (newton, the baseline).
        #[arg(long, value_enum, default_value = "bdf")]
        method: vibrobed::run::Method,
        /// Trace every step on stderr and end the summary with where the time went
        /// (Jacobians, LU factorizations, triangular solves, output).
        #[arg(long)]
        profile: bool,
        /// A continuation step: start from FILE's steady state if FILE holds a converged
        /// run, else from the case's own run.initial (as a sweep's point whose predecessor
        /// did not converge). The lines of `sweep --continuation --plan` use it.
        #[arg(long, value_name = "FILE", conflicts_with = "resume")]
        continue_from: Option<PathBuf>,
    },
    /// Run a case over a product of parameter values, in parallel: one HDF5 file per point
    /// and a summary table (summary.csv, summary.h5) in output/<case>-sweep/.
    Sweep {
        /// The case file (TOML).
        #[arg(required_unless_present = "collect")]
        case: Option<PathBuf>,
        /// A key and its values, e.g. --vary restitution.wall=1.0,0.9,0.8 (repeatable: the
        /// product of all is run; the first key varies fastest).
        #[arg(
            long,
            value_name = "KEY=V1,V2,...",
            required_unless_present = "collect"
        )]
        vary: Vec<vibrobed::studies::sweep::Vary>,
        /// Points run at once (each run is single-threaded).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Start each point from the steady state of the one before it along the first
        /// --vary key (parameter continuation).
        #[arg(long)]
        continuation: bool,
        /// Directory of the point files and the summary (default output/<case>-sweep).
        #[arg(short, long, conflicts_with = "plan")]
        output: Option<PathBuf>,
        /// Do not run: write the points to DIR as a plan for a scheduler (a case file per
        /// point, jobs.txt for GNU parallel, slurm.sh for a Slurm job array).
        #[arg(long, value_name = "DIR", conflicts_with = "jobs")]
        plan: Option<PathBuf>,
        /// Build DIR/summary.csv and summary.h5 from the point files of the plan in DIR.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["case", "vary", "continuation", "output", "plan", "jobs", "sets"])]
        collect: Option<PathBuf>,
        #[command(flatten)]
        common: CaseOptions,
    },
    /// Write the figures of a run file (field map, Knudsen map, profiles, start-up; with
    /// --movie an animated GIF of its snapshots) or of a sweep summary (Omega* and the eye
    /// against the varied key) as PNGs beside it.
    Plot {
        /// A run's HDF5 file, or a sweep's summary.h5.
        file: PathBuf,
        /// Radii r* of the vertical profiles (default: axis, mid-radius, wall).
        #[arg(long = "r", value_delimiter = ',', value_name = "R1,R2,...")]
        radii: Vec<f64>,
        /// Also write <stem>-movie.gif: the packing fraction and mean velocity of every
        /// snapshot, with the time and the eye's path so far.
        #[arg(long)]
        movie: bool,
    },
    /// Print a summary of an output file (also while its run writes it).
    Info {
        file: PathBuf,
        /// The same facts as one JSON object, for scripts.
        #[arg(long)]
        json: bool,
    },
    /// The rightmost eigenvalues of the Jacobian at the file's steady state (shift-invert
    /// Arnoldi; the zero mode of mass conservation dropped): a table, "stable" or
    /// "unstable", and /stability written into the file. Exit 0 when stable, 1 when
    /// unstable or the eigensolver failed, 2 for a file without a converged /steady.
    Stability {
        file: PathBuf,
        /// How many eigenvalues (a complex pair counts two).
        #[arg(long, default_value_t = 10)]
        count: usize,
    },
    /// Compare two output files: the largest relative difference of every dataset and
    /// attribute (wall times left out); exit 0 when all are within --tol, 1 otherwise.
    Diff {
        a: PathBuf,
        b: PathBuf,
        /// Largest relative difference that counts as equal.
        #[arg(long, default_value_t = 1e-12)]
        tol: f64,
        /// Leave out datasets or attributes of this name (repeatable).
        #[arg(long, value_name = "NAME")]
        ignore: Vec<String>,
        /// List every compared entry, not only those above --tol.
        #[arg(long)]
        all: bool,
    },
    /// Compare runs over a band of heights: max |u_z|/sqrt(T), the roll's eye and Omega*,
    /// and the medians of T and eta over the first (reference) file's, cell by cell; or,
    /// with --particles, each run averaged onto a particle simulation's ring bins and held
    /// to its data.
    Band {
        /// The reference run, then the runs compared with it (same grid); with
        /// --particles, the runs alone.
        #[arg(required = true, num_args = 1..)]
        files: Vec<PathBuf>,
        /// Particle data on ring bins (CSV, as `cargo run --release --example particles`
        /// writes it): the reference instead of the first file.
        #[arg(long, value_name = "BINS.csv")]
        particles: Option<PathBuf>,
        /// The band of heights z*, lower and upper, one argument: --z 1.5,10.
        #[arg(
            long,
            value_delimiter = ',',
            num_args = 1,
            default_value = "1.5,10",
            value_name = "LOW,HIGH"
        )]
        z: Vec<f64>,
        /// With --particles: the height, in the particles' coordinates, of the runs' z = 0.
        /// 0.5 puts the model's base at the plane of the centres of spheres touching the
        /// base, where kinetic theory evaluates its boundary fluxes.
        #[arg(long, default_value_t = 0.0, requires = "particles", value_name = "D")]
        base_offset: f64,
    },
    /// Grid and tolerance convergence: cost and error of each answer against the
    /// Richardson-extrapolated one; writes output/<case>-convergence.csv and .md.
    Convergence {
        /// The case file (TOML).
        case: PathBuf,
        /// Grids, each twice as fine as the one before, e.g. 8x16,16x32,32x64.
        #[arg(long, value_delimiter = ',', default_value = "6x12,12x24,24x48")]
        grids: Vec<String>,
        /// Integrator tolerances to try on the finest grid but one, e.g. 1e-4,1e-6.
        #[arg(long, value_delimiter = ',')]
        rtol: Vec<f64>,
        /// Runs at once (each is single-threaded; memory grows with the finest grid).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Override a case key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

/// Counts heap bytes per thread, so `vibrobed convergence` can report each run's peak.
#[global_allocator]
static ALLOCATOR: vibrobed::memory::Tracking = vibrobed::memory::Tracking;

fn main() -> ExitCode {
    ALLOCATOR.installed();
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            case,
            resume,
            output,
            common,
            method,
            profile,
            continue_from,
        } => {
            // Ctrl-C: finish the current step, write the state, mark the file not converged
            let _ = ctrlc::set_handler(|| {
                vibrobed::run::INTERRUPT.store(true, std::sync::atomic::Ordering::Relaxed);
            });
            let result = (|| match (case, resume) {
                (_, Some(file)) => vibrobed::run::resume(
                    &file,
                    &RunOptions {
                        quiet: common.quiet,
                        profile,
                        ..RunOptions::new(file.clone())
                    },
                ),
                (Some(case), None) => {
                    let mut case = Case::load(&case, &common.sets)?;
                    if let Some(from) = &continue_from
                        && !vibrobed::studies::sweep::continue_from(&mut case, from)
                    {
                        eprintln!(
                            "note: --continue-from {}: no converged run there; starting from run.initial = {}",
                            from.display(),
                            case.run.initial
                        );
                    }
                    let output = output.unwrap_or_else(|| default_output(&case));
                    run(
                        &case,
                        &RunOptions {
                            output,
                            force: common.force,
                            quiet: common.quiet,
                            method,
                            profile,
                        },
                    )
                }
                (None, None) => unreachable!("clap requires CASE or --resume"),
            })();
            match result {
                Ok(report) => summary(&report, profile),
                Err(e) => failed(&e),
            }
        }
        Command::Convergence {
            case,
            grids,
            rtol,
            jobs,
            sets,
        } => convergence(&case, &grids, &rtol, jobs, &sets),
        Command::Sweep {
            case,
            vary,
            jobs,
            continuation,
            output,
            plan,
            collect,
            common,
        } => match (case, collect) {
            (_, Some(dir)) => {
                let result = vibrobed::studies::sweep::collect(&dir);
                sweep_summary(result)
            }
            (Some(case), None) => {
                let target = match plan {
                    Some(dir) => Target::Plan(dir),
                    None => Target::Run { output, jobs },
                };
                sweep(&case, &vary, target, continuation, common)
            }
            (None, None) => unreachable!("clap requires CASE or --collect"),
        },
        Command::Band {
            files,
            z,
            particles,
            base_offset,
        } => {
            let band = match z[..] {
                [low, high] if low.is_finite() && high.is_finite() && low < high => (low, high),
                _ => {
                    let given: Vec<String> = z.iter().map(|v| v.to_string()).collect();
                    eprintln!(
                        "error: --z = {}: the band is two heights LOW,HIGH in one argument, LOW < HIGH (e.g. --z 1.5,10)",
                        given.join(",")
                    );
                    return ExitCode::from(2);
                }
            };
            let compared = match &particles {
                Some(p) => vibrobed::studies::particles::compare_with_particles(
                    p,
                    &files,
                    band,
                    base_offset,
                ),
                None => vibrobed::studies::band::compare(&files, band),
            };
            match compared {
                Ok(text) => {
                    let _ = write!(std::io::stdout(), "{text}");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Diff {
            a,
            b,
            tol,
            ignore,
            all,
        } => diff(&a, &b, tol, &ignore, all),
        Command::Plot { file, radii, movie } => {
            use vibrobed::plot::figures::{plot_file, plot_movie};
            if movie && vibrobed::output::reader::is_summary(&file) {
                eprintln!(
                    "error: --movie: {} is a sweep summary, which has no snapshots; a movie is of a run's file",
                    file.display()
                );
                return ExitCode::from(2);
            }
            let written = plot_file(&file, &radii).and_then(|mut w| {
                if movie {
                    w.push(plot_movie(&file)?);
                }
                Ok(w)
            });
            match written {
                Ok(written) => {
                    for w in written {
                        let _ = writeln!(std::io::stdout(), "written: {}", w.display());
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(1)
                }
            }
        }
        Command::Stability { file, count } => {
            match vibrobed::run::stability::stability(&file, count) {
                Ok(report) => {
                    let _ = write!(
                        std::io::stdout(),
                        "{}",
                        vibrobed::run::stability::text(&report, &file)
                    );
                    if report.stability.stable {
                        ExitCode::SUCCESS
                    } else {
                        ExitCode::from(1)
                    }
                }
                Err(e) => failed(&e),
            }
        }
        Command::Info { file, json } => match if json {
            vibrobed::output::info_json(&file).map(|j| j + "\n")
        } else {
            vibrobed::output::info(&file)
        } {
            Ok(text) => {
                let _ = write!(std::io::stdout(), "{text}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
    }
}

/// Print an error and give its exit code.
fn failed(e: &RunError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(e.exit_code())
}

/// The last lines of a run: where the file is, residual, steps, wall time, the roll, the
/// energy budget of the final state (and with `--profile`, where the time went).
fn summary(report: &Report, profile: bool) -> ExitCode {
    let o = &report.outcome;
    let status = vibrobed::output::reason(o.failure.as_ref());
    let r = &report.roll;
    let roll = if r.max_speed_ratio < vibrobed::diagnostics::AT_REST {
        format!(
            "none: the bed is at rest (max |u|/sqrt(T) = {:.1e})",
            r.max_speed_ratio
        )
    } else {
        format!(
            "{} (eye at r* = {:.2}, z* = {:.2}, Omega* = {:.4}; max |u|/sqrt(T) = {:.3})",
            r.direction(),
            r.eye_r,
            r.eye_z,
            r.omega,
            r.max_speed_ratio
        )
    };
    // a start refused before its rates mean anything (e.g. packed above the maximum) has no
    // residual to show
    let residual = if o.residual.is_finite() {
        format!("{:.3e}", o.residual)
    } else {
        "not evaluated".to_string()
    };
    // the opt-in corrections (docs/model.md#rarefied-viscosity, #exact-losses, #wall-contact,
    // #vertical-conduction), when on
    let ph = &report.model.physics;
    let mut corrections = Vec::new();
    if let Some(l) = ph.mean_free_path_limit {
        corrections.push(format!("rarefied-viscosity limit L = {l:.3}"));
    }
    if ph.losses == vibrobed::model::Losses::Exact {
        corrections.push("exact inelastic losses".to_string());
    }
    if ph.wall_contact == vibrobed::model::WallContact::ContactTheorem {
        corrections.push("contact-theorem walls".to_string());
    }
    if let Some(l) = ph.vertical_conduction_limit {
        corrections.push(format!("vertical-conduction limit L_z = {l:.3}"));
    }
    let model_line = if corrections.is_empty() {
        String::new()
    } else {
        format!("  model     {}\n", corrections.join(", "))
    };
    let text = format!(
        "{}: {status}\n  file      {}\n  grid      {}\n{model_line}  residual  {residual} (steady_tol {:.1e}) at t = {:.4e}\n  steps     {} ({} Jacobians, {} LU factorizations)\n  wall      {:.2} s, peak memory {}\n  roll      {roll}\n",
        report.case_name,
        report.path.display(),
        grid_text(&report.model.grid),
        report.steady_tol,
        o.time,
        o.steps,
        o.profile.jacobians,
        o.profile.factorizations,
        o.wall_seconds,
        peak_memory(),
    );
    let formation = match report.formation_time {
        Some(t) => format!("  formation Omega* reached 90% of its steady value at t* = {t:.4e}\n"),
        None => String::new(),
    };
    let finish = match o.newton_finish.filter(|_| o.converged()) {
        Some(f) if f.alongside.is_some() => {
            let c = f.alongside.expect("matched");
            format!(
                "  finish    Newton's method from the start (t = {:.4e}, residual {:.2e}), {} the march: {} iterations; taken at t = {:.4e} (residual {:.2e}), the march heading toward it (cosine {:.2})\n",
                f.from_time,
                f.from_residual,
                c.solved(),
                f.iterations,
                c.time,
                c.residual,
                c.heading
            )
        }
        Some(f) => format!(
            "  finish    Newton's method from the state at t = {:.4e} (residual {:.2e}): {} iterations{}\n",
            f.from_time,
            f.from_residual,
            f.iterations,
            if f.tries > 1 {
                format!(", try {}", f.tries)
            } else {
                String::new()
            }
        ),
        None => String::new(),
    };
    let drift = match report.roll_drift {
        Some((from, drift)) => format!(
            "  drift     Omega* stayed within {drift:.1e} (relative) of its last value from t = {from:.4e} (the last half of the run)\n"
        ),
        None => String::new(),
    };
    let estimate = match &report.estimate {
        Ok(e) => format!(
            "  accuracy  grid error estimate (vs {} x {}): eye r* +- {:.3}, z* +- {:.3}, Omega* +- {:.1e} ({:.1}%); extrapolated: eye ({:.2}, {:.2}), Omega* = {:.4}\n",
            e.coarse.0,
            e.coarse.1,
            e.eye_r_error,
            e.eye_z_error,
            e.omega_error,
            100.0 * e.omega_error / r.omega.abs(),
            e.eye_r,
            e.eye_z,
            e.omega
        ),
        Err(why) if report.error_estimate_requested => {
            format!("  accuracy  no grid error estimate: {why}\n")
        }
        Err(_) => String::new(),
    };
    let energy = format!(
        "  energy    {}\n",
        vibrobed::output::format::energy(&report.energy.fractions())
    );
    let start = format!(
        "  start     {}\n",
        vibrobed::output::info::start_text(&report.start)
    );
    let note = if report.reduced {
        "  model     elastic sidewall and a radially uniform start: solved on one radial column (exact)\n"
    } else {
        ""
    };
    let profile = if profile {
        let estimate = if report.estimate_alongside {
            "; the error estimate made alongside the march"
        } else {
            ""
        };
        format!(
            "  profile   main solve: {}{estimate}\n",
            o.profile.breakdown(o.wall_seconds)
        )
    } else {
        String::new()
    };
    // a closed stdout (e.g. piped into head) is not an error of the run
    let _ = write!(
        std::io::stdout(),
        "{text}{start}{formation}{finish}{drift}{estimate}{energy}{note}{profile}"
    );
    if o.converged() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// The summary's grid line: "10 x 24 cells, 926 unknowns, stretched: r_ratio 0.7 (wall
/// column / axis column), z_ratio 4 (top row / bottom row)" (the wording of `vibrobed
/// info`), or "..., uniform": a case's `grid.nr` and `grid.nz` set on the command line
/// keep the case's ratios, and this says so.
fn grid_text(g: &vibrobed::discretization::grid::Grid) -> String {
    use vibrobed::discretization::grid::Dir;
    let stretched =
        vibrobed::output::info::stretching(g.spacing(Dir::R).ratio(), g.spacing(Dir::Z).ratio());
    let shape = format!("{} x {} cells, {} unknowns", g.nr, g.nz, g.unknowns());
    if stretched.is_empty() {
        format!("{shape}, uniform")
    } else {
        format!("{shape}{stretched}")
    }
}

/// Peak resident memory of this process (Linux), for the summary.
fn peak_memory() -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|k| k.parse::<f64>().ok())
            })
        })
        .map(|kb| format!("{:.0} MiB", kb / 1024.0))
        .unwrap_or_else(|| "unknown".into())
}

/// `vibrobed convergence`: run the study and write its tables.
fn convergence(
    case: &std::path::Path,
    grids: &[String],
    rtols: &[f64],
    jobs: usize,
    sets: &[String],
) -> ExitCode {
    let case = match Case::load(case, sets) {
        Ok(c) => c,
        Err(e) => return failed(&e.into()),
    };
    let mut parsed = Vec::new();
    for g in grids {
        match g
            .split_once('x')
            .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)))
        {
            Some((nr, nz)) if nr >= 2 && nz >= 2 => parsed.push((nr, nz)),
            _ => {
                eprintln!("error: --grids {g}: expected NRxNZ with both >= 2, e.g. 8x16");
                return ExitCode::from(2);
            }
        }
    }
    if let Err(e) = vibrobed::studies::convergence::check_grids(&parsed) {
        return failed(&RunError::Input(e));
    }
    let study = match vibrobed::studies::convergence::study(&case, &parsed, rtols, jobs) {
        Ok(s) => s,
        Err(e) => return failed(&RunError::Runtime(e)),
    };
    let dir = std::path::Path::new("output");
    let csv = dir.join(format!("{}-convergence.csv", case.name));
    let md = dir.join(format!("{}-convergence.md", case.name));
    let markdown = study.markdown(&case.name);
    for (path, text) in [(&csv, study.csv()), (&md, markdown.clone())] {
        if let Err(e) = std::fs::write(path, text) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::from(1);
        }
    }
    let png = dir.join(format!("{}-convergence.png", case.name));
    if let Err(e) = study.work_precision_png(&png, &case.name) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let _ = write!(
        std::io::stdout(),
        "{markdown}\nwritten: {}, {} and {}\n",
        csv.display(),
        md.display(),
        png.display()
    );
    ExitCode::SUCCESS
}

/// What `vibrobed sweep` does with its points.
enum Target {
    /// Run them, `jobs` at a time, into `output` (default output/<case>-sweep).
    Run {
        output: Option<PathBuf>,
        jobs: usize,
    },
    /// Write them as a plan into the directory.
    Plan(PathBuf),
}

/// `vibrobed sweep`: run the points and print the summary table, or write their plan.
fn sweep(
    case_path: &std::path::Path,
    vary: &[vibrobed::studies::sweep::Vary],
    target: Target,
    continuation: bool,
    common: CaseOptions,
) -> ExitCode {
    let _ = ctrlc::set_handler(|| {
        vibrobed::run::INTERRUPT.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let case = match Case::load(case_path, &common.sets) {
        Ok(c) => c,
        Err(e) => return failed(&e.into()),
    };
    let (dir, jobs) = match &target {
        Target::Run { output, jobs } => (
            output
                .clone()
                .unwrap_or_else(|| vibrobed::studies::sweep::default_dir(&case)),
            *jobs,
        ),
        Target::Plan(dir) => (dir.clone(), 1),
    };
    let opts = vibrobed::studies::sweep::SweepOptions {
        dir,
        jobs,
        continuation,
        force: common.force,
        sets: common.sets,
        quiet: common.quiet,
    };
    if let Target::Plan(_) = target {
        return match vibrobed::studies::sweep::write_plan(case_path, vary, &opts) {
            Ok(plan) => {
                let _ = writeln!(
                    std::io::stdout(),
                    "planned {} points as {} jobs in {}\n  GNU parallel: parallel < {}\n  Slurm:        sbatch {}\n  then:         vibrobed sweep --collect {}",
                    plan.points,
                    plan.jobs,
                    plan.dir.display(),
                    plan.jobs_file.display(),
                    plan.slurm_file.display(),
                    plan.dir.display()
                );
                ExitCode::SUCCESS
            }
            Err(e) => failed(&e),
        };
    }
    sweep_summary(vibrobed::studies::sweep::sweep(case_path, vary, &opts))
}

/// Print a sweep's (or a collected plan's) table and where it was written; exit 0 when every
/// point reached steady state.
fn sweep_summary(result: Result<vibrobed::studies::sweep::Summary, RunError>) -> ExitCode {
    match result {
        Ok(summary) => {
            let text = vibrobed::studies::sweep::csv_text(&summary.keys, &summary.results);
            let converged = summary.results.iter().filter(|r| r.converged).count();
            let _ = write!(
                std::io::stdout(),
                "{text}\n{converged} of {} points reached steady state\nwritten: {} and {}\n",
                summary.results.len(),
                summary.csv.display(),
                summary.h5.display()
            );
            if summary.all_converged() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(e) => failed(&e),
    }
}

/// `vibrobed diff`: print the entries above `tol` (or all) and the largest difference.
fn diff(
    a: &std::path::Path,
    b: &std::path::Path,
    tol: f64,
    ignore: &[String],
    all: bool,
) -> ExitCode {
    if tol.is_nan() || tol < 0.0 {
        eprintln!("error: --tol {tol}: must be a number >= 0");
        return ExitCode::from(2);
    }
    let entries = match vibrobed::output::diff::diff(a, b, ignore) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut text = String::new();
    for e in entries.iter().filter(|e| all || e.relative > tol) {
        let note = if e.note.is_empty() {
            String::new()
        } else {
            format!(" ({})", e.note)
        };
        text.push_str(&format!("{:<40} {:.3e}{note}\n", e.path, e.relative));
    }
    let worst = vibrobed::output::diff::largest(&entries);
    let verdict = if worst <= tol { "within" } else { "above" };
    text.push_str(&format!(
        "{} entries compared; largest relative difference {worst:.3e}, {verdict} --tol {tol:.1e}\n",
        entries.len()
    ));
    let _ = write!(std::io::stdout(), "{text}");
    if worst <= tol {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
