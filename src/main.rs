//! The `vibrobed` command line: a thin front end over the library.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use vibrobed::case::Case;
use vibrobed::run::{RunOptions, default_output, run};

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

#[derive(Subcommand)]
enum Command {
    /// Run a case to steady state and write its HDF5 file.
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output file (default: output/<case name>.h5).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Override a case key, e.g. --set restitution.wall=0.8 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// No progress bar.
        #[arg(short, long)]
        quiet: bool,
        /// Overwrite an existing output file.
        #[arg(long)]
        force: bool,
    },
    /// Print a summary of an output file.
    Info { file: PathBuf },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            case,
            output,
            sets,
            quiet,
            force,
        } => {
            let case = match Case::load(&case, &sets) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            let output = output.unwrap_or_else(|| default_output(&case));
            let opts = RunOptions {
                output,
                force,
                quiet,
            };
            match run(&case, &opts) {
                Ok(report) => {
                    let o = &report.outcome;
                    let status = match &o.failure {
                        None => "steady state reached".to_string(),
                        Some(f) => f.to_string(),
                    };
                    println!("{}: {status}", case.name);
                    println!("  file      {}", report.path.display());
                    println!(
                        "  residual  {:.3e} (steady_tol {:.1e}) at t = {:.4e}",
                        o.residual, case.run.steady_tol, o.time
                    );
                    println!(
                        "  steps     {} ({} Jacobians, {} LU factorizations)",
                        o.steps, o.work.jacobian_evaluations, o.lu_factorizations
                    );
                    println!("  wall      {:.2} s", o.wall_seconds);
                    let r = &report.roll;
                    if r.max_speed_ratio < vibrobed::diagnostics::AT_REST {
                        println!(
                            "  roll      none: the bed is at rest (max |u|/sqrt(T) = {:.1e})",
                            r.max_speed_ratio
                        );
                    } else {
                        println!(
                            "  roll      {} (eye near r* = {:.2}, z* = {:.2}; max |u|/sqrt(T) = {:.3})",
                            r.direction(),
                            r.eye_r,
                            r.eye_z,
                            r.max_speed_ratio
                        );
                    }
                    if o.converged() {
                        ExitCode::SUCCESS
                    } else {
                        ExitCode::from(1)
                    }
                }
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(1)
                }
            }
        }
        Command::Info { file } => match vibrobed::output::info(&file) {
            Ok(text) => {
                print!("{text}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
    }
}
