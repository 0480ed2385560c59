//! `vibrobed stability FILE`: the rightmost eigenvalues of the Jacobian at a run's
//! `/steady` state ([`crate::solver::stability`]), printed as a table and written into the
//! file as `/stability` ([`crate::output::stability`]).

use super::{RunError, state_from_fields, stored_case};
use crate::output::OutputFile;
use crate::output::reader::StoredSteady;
use crate::solver::stability::{Stability, field_name, rightmost};
use anyhow::anyhow;
use std::path::Path;

/// What `vibrobed stability` found and wrote.
pub struct StabilityReport {
    pub case_name: String,
    pub stability: Stability,
    pub wall_seconds: f64,
}

/// Reads the case and the converged `/steady` state of `path`, computes the `count`
/// rightmost eigenvalues there and writes them as `/stability` (replacing one that is
/// there). Bad input (exit code 2): a file that cannot be read, has no complete converged
/// `/steady`, or whose case does not rebuild its grid; a failure of the eigensolver or
/// of the write is a runtime error.
pub fn stability(path: &Path, count: usize) -> Result<StabilityReport, RunError> {
    let start = std::time::Instant::now();
    let input = |e: anyhow::Error| RunError::Input(anyhow!("{}: {e:#}", path.display()));
    if count == 0 {
        return Err(RunError::Input(anyhow!(
            "--count 0: at least one eigenvalue"
        )));
    }
    let (case, model, y) = {
        let file = OutputFile::open(path).map_err(|e| RunError::Input(e.into()))?;
        match file.steady().map_err(|e| RunError::Input(e.into()))? {
            StoredSteady::Absent => {
                return Err(input(anyhow!(
                    "no /steady: the run has not finished (or was killed); resume it first"
                )));
            }
            StoredSteady::Incomplete { missing } => {
                return Err(input(anyhow!(
                    "/steady is incomplete (missing {}): the run died while writing it",
                    missing.join(", ")
                )));
            }
            StoredSteady::Complete(info) if !info.converged => {
                return Err(input(anyhow!(
                    "/steady is not a steady state: the run did not converge ({})",
                    info.reason
                )));
            }
            StoredSteady::Complete(_) => {}
        }
        let stored = file.last_state().map_err(|e| RunError::Input(e.into()))?;
        let (case, model) = stored_case(path, &stored).map_err(|e| input(anyhow!("{e}")))?;
        let y = state_from_fields(&model.grid, &stored.fields);
        (case, model, y)
    };
    let st = rightmost(&model, &y, count).map_err(|e| {
        RunError::Runtime(anyhow!("{}: the eigensolver failed: {e}", path.display()))
    })?;
    crate::output::stability::write_stability(path, &st)
        .map_err(|e| RunError::Runtime(e.into()))?;
    Ok(StabilityReport {
        case_name: case.name.clone(),
        stability: st,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

/// The printed report: verdict, the dropped mode, the table, the passes.
pub fn text(report: &StabilityReport, path: &Path) -> String {
    let st = &report.stability;
    let verdict = if st.stable { "stable" } else { "unstable" };
    let mut s = format!(
        "{}: {verdict} ({} rightmost eigenvalues of the Jacobian at /steady)\n",
        report.case_name,
        st.modes.len()
    );
    s.push_str(&format!(
        "  dropped   the zero mode of mass conservation (lambda = 0, left eigenvector w the cell volumes on the densities; ||J~^T w~|| = {:.1e} relative): eigenvalues of the perturbations that conserve N\n",
        st.null_residual
    ));
    s.push_str(&format!(
        "  {:>12} {:>12}  {:<12} {:>8} {:>8} {:>10}\n",
        "re", "im", "field", "z", "r", "residual"
    ));
    for m in &st.modes {
        let flag = if st.unstable(m) { "  growing" } else { "" };
        s.push_str(&format!(
            "  {:>12.4e} {:>12.4e}  {:<12} {:>8.3} {:>8.3} {:>10.2e}{flag}\n",
            m.re,
            m.im,
            field_name(m.field),
            m.z,
            m.r,
            m.residual
        ));
    }
    s.push_str(&format!(
        "  tolerance growing when re > max({:.0e} ||J~||_1, residual); J~ = D^-1 J D (D: each unknown's scale), ||J~||_1 = {:.3e}\n",
        crate::solver::stability::STABLE_TOL,
        st.scale
    ));
    s.push_str(&format!(
        "  arnoldi   {}\n",
        crate::output::stability::passes_text(st)
    ));
    s.push_str(&format!(
        "  written   /stability in {} ({:.2} s)\n",
        path.display(),
        report.wall_seconds
    ));
    s
}
