//! The comparison of issue #14 (README, "The rarefied top of the bed"): the quantities a
//! particle simulation of the bed can be held to, measured over a band of heights from the
//! steady states of run files.
//!
//!     cargo run --release --example compare_runs -- REF.h5 RUN.h5 [RUN.h5 ...] [--z 1.5,10]
//!
//! For every file: max |u_z| / sqrt(T) over the cells whose centres lie in the band (cell-
//! centred u_z, all radii), the roll's eye (r*, z*) and Omega* (the project's `roll`
//! diagnostic: the extremum of the Stokes stream function of the mass flux), and, for every
//! file after the first, the medians over the band's cells of its T and eta over the first
//! file's, cell by cell (so all files must share the grid). The first file is the
//! reference: the uncorrected model, whose own ratios to the particles the particle study
//! measured; a ratio near 1 then means "no worse than the reference".
//!
//! An example rather than a subcommand: it serves one study (a fixed band, a reference
//! run), it reads the files through the library's public reader like any other user
//! would, and `cargo test` keeps it compiling.

use anyhow::{Context, Result, bail};
use clap::Parser;
use std::path::{Path, PathBuf};
use vibrobed::diagnostics::{Roll, roll};
use vibrobed::model::case::Case;
use vibrobed::output::{OutputFile, read_last_state};
use vibrobed::run::{model_of, state_from_fields};

#[derive(Parser)]
#[command(about = "Compare steady states over a band of heights (issue #14)")]
struct Cli {
    /// The reference run (first) and the runs compared with it.
    #[arg(required = true, num_args = 2..)]
    files: Vec<PathBuf>,
    /// The band of heights z*, lower and upper.
    #[arg(long, value_delimiter = ',', num_args = 2, default_values_t = [1.5, 10.0])]
    z: Vec<f64>,
}

/// One file's steady state, cut to the band.
struct Measured {
    name: String,
    converged: bool,
    grid: (usize, usize),
    /// T and eta of the band's cells, in the same order for every file on the grid.
    temperature: Vec<f64>,
    eta: Vec<f64>,
    max_uz_ratio: f64,
    roll: Roll,
}

fn measure(path: &Path, band: (f64, f64)) -> Result<Measured> {
    let shown = path.display().to_string();
    let stored = read_last_state(path)?;
    let converged = OutputFile::open(path)?
        .steady()?
        .complete()
        .is_some_and(|s| s.converged);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let case = Case::from_toml(&stored.case_toml, &shown, &stem, &[])
        .with_context(|| format!("{shown}: the stored case"))?;
    let model = model_of(&case);
    let g = &model.grid;
    let f = &stored.fields;
    let (mut temperature, mut eta, mut max_uz_ratio) = (Vec::new(), Vec::new(), 0.0f64);
    for (j, i) in g.cell_positions() {
        let z = g.z_centre(j);
        if z < band.0 || z > band.1 {
            continue;
        }
        let t = f.temperature[[j, i]];
        temperature.push(t);
        eta.push(f.eta[[j, i]]);
        max_uz_ratio = max_uz_ratio.max(f.u_z[[j, i]].abs() / t.sqrt());
    }
    if temperature.is_empty() {
        bail!(
            "{shown}: no cell centre lies in {} <= z* <= {}",
            band.0,
            band.1
        );
    }
    let y = state_from_fields(g, f);
    let mut name = stem;
    if let Some(l) = case.model.mean_free_path_limit {
        name = format!("{name} (L = {l})");
    }
    Ok(Measured {
        name,
        converged,
        grid: (g.nr, g.nz),
        temperature,
        eta,
        max_uz_ratio,
        roll: roll(&model, &y),
    })
}

/// The median of the ratios a[k] / b[k].
fn median_ratio(a: &[f64], b: &[f64]) -> f64 {
    let mut q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x / y).collect();
    q.sort_by(f64::total_cmp);
    let m = q.len() / 2;
    if q.len() % 2 == 1 {
        q[m]
    } else {
        0.5 * (q[m - 1] + q[m])
    }
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let band = (cli.z[0], cli.z[1]);
    let runs = cli
        .files
        .iter()
        .map(|p| measure(p, band))
        .collect::<Result<Vec<_>>>()?;
    let reference = &runs[0];
    println!(
        "over {} <= z* <= {}; ratios are each run's over {} cell by cell",
        band.0, band.1, reference.name
    );
    println!(
        "| run | grid | steady | max abs(u_z)/sqrt(T) | eye (r*, z*) | Omega* | median T / T_ref | median eta / eta_ref |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for m in &runs {
        let ratios = if std::ptr::eq(m, reference) {
            "1 | 1".to_string()
        } else if m.grid != reference.grid {
            bail!(
                "{}: grid {:?} differs from the reference's {:?}",
                m.name,
                m.grid,
                reference.grid
            );
        } else {
            format!(
                "{:.3} | {:.3}",
                median_ratio(&m.temperature, &reference.temperature),
                median_ratio(&m.eta, &reference.eta)
            )
        };
        println!(
            "| {} | {} x {} | {} | {:.3} | ({:.2}, {:.2}) | {:.4} | {ratios} |",
            m.name,
            m.grid.0,
            m.grid.1,
            if m.converged { "yes" } else { "no" },
            m.max_uz_ratio,
            m.roll.eye_r,
            m.roll.eye_z,
            m.roll.omega,
        );
    }
    Ok(())
}
