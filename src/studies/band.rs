//! A band of heights compared across runs (issue #14, README "The rarefied top of the
//! bed"): the quantities a particle simulation of the bed can be held to, from the steady
//! states of run files.
//!
//! ```text
//! vibrobed band REF.h5 RUN.h5 [RUN.h5 ...] [--z 1.5,10]
//! ```
//!
//! For every file: max |u_z| / sqrt(T) over the cells whose centres lie in the band (cell-
//! centred u_z, all radii), the roll's eye (r*, z*) and Omega* (the `roll` diagnostic: the
//! extremum of the Stokes stream function of the mass flux), and, for every file after the
//! first, the medians over the band's cells of its T and eta over the first file's, cell by
//! cell (so all files must share the grid). The first file is the reference: e.g. the
//! uncorrected model, whose own ratios to the particles a particle study measured; a ratio
//! near 1 then means "no worse than the reference".

use crate::diagnostics::{Roll, roll};
use crate::model::case::Case;
use crate::output::{OutputFile, StoredState, read_last_state};
use crate::run::{model_of, state_from_fields};
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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

/// A run file's last state, its case and how the tables name it.
pub(crate) struct Loaded {
    pub stored: StoredState,
    pub case: Case,
    /// The file's stem, with the rarefied-viscosity limit when the case sets one.
    pub name: String,
    /// Whether the run reached steady state.
    pub converged: bool,
}

/// Read a run file for the band's tables.
pub(crate) fn load(path: &Path) -> Result<Loaded> {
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
    let mut parts = Vec::new();
    match (
        case.model.mean_free_path_limit,
        case.model.mean_free_path_limit_per_layer,
    ) {
        (Some(l), _) => parts.push(format!("L = {l}")),
        (None, Some(a)) => parts.push(format!(
            "L = {:.3} = max({a} F, 1), F = {:.3}",
            case.mean_free_path_limit().unwrap_or_default(),
            case.layers()
        )),
        (None, None) => {}
    }
    if case.model.inelastic_losses == crate::model::Losses::Exact {
        parts.push("exact losses".to_string());
    }
    if case.model.wall_contact == crate::model::WallContact::ContactTheorem {
        parts.push("contact-theorem walls".to_string());
    }
    if let Some(k) = case.model.vertical_conduction_limit_ratio {
        parts.push(format!("L_z = {k} L"));
    }
    let name = if parts.is_empty() {
        stem
    } else {
        format!("{stem} ({})", parts.join(", "))
    };
    Ok(Loaded {
        stored,
        case,
        name,
        converged,
    })
}

fn measure(path: &Path, band: (f64, f64)) -> Result<Measured> {
    let shown = path.display().to_string();
    let Loaded {
        stored,
        case,
        name,
        converged,
    } = load(path)?;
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
pub fn median_ratio(a: &[f64], b: &[f64]) -> f64 {
    median(a.iter().zip(b).map(|(x, y)| x / y).collect())
}

/// The median of `q` (NaN when it is empty).
pub fn median(mut q: Vec<f64>) -> f64 {
    if q.is_empty() {
        return f64::NAN;
    }
    q.sort_by(f64::total_cmp);
    let m = q.len() / 2;
    if q.len() % 2 == 1 {
        q[m]
    } else {
        0.5 * (q[m - 1] + q[m])
    }
}

/// The comparison table (Markdown) of `files` over `band` = (z_low, z_high), the first
/// file the reference.
pub fn compare(files: &[PathBuf], band: (f64, f64)) -> Result<String> {
    if files.len() < 2 {
        bail!("band: a reference file and at least one run to compare with it");
    }
    let mut out = String::new();
    let runs = files
        .iter()
        .map(|p| measure(p, band))
        .collect::<Result<Vec<_>>>()?;
    let reference = &runs[0];
    writeln!(
        out,
        "over {} <= z* <= {}; ratios are each run's over {} cell by cell",
        band.0, band.1, reference.name
    )?;
    writeln!(
        out,
        "| run | grid | steady | max abs(u_z)/sqrt(T) | eye (r*, z*) | Omega* | median T / T_ref | median eta / eta_ref |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|")?;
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
        writeln!(
            out,
            "| {} | {} x {} | {} | {:.3} | ({:.2}, {:.2}) | {:.4} | {ratios} |",
            m.name,
            m.grid.0,
            m.grid.1,
            if m.converged { "yes" } else { "no" },
            m.max_uz_ratio,
            m.roll.eye_r,
            m.roll.eye_z,
            m.roll.omega,
        )?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::median_ratio;

    #[test]
    fn median_of_ratios() {
        assert_eq!(median_ratio(&[2.0, 3.0, 8.0], &[1.0, 1.0, 2.0]), 3.0);
        assert_eq!(median_ratio(&[1.0, 2.0], &[1.0, 1.0]), 1.5);
    }
}
