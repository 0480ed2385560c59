//! The text of `vibrobed info FILE`: a readable summary of a run file, read through
//! [`OutputFile`].

use std::fmt::Write as _;
use std::path::Path;

use super::format::num;
use super::layout::SERIES_NAMES;
use super::reader::{OutputFile, StoredSteady};
use super::{OutputError, SteadyInfo};

/// What `vibrobed info FILE` prints: a readable multi-line summary of a file.
pub fn info(path: &Path) -> Result<String, OutputError> {
    let file = OutputFile::open(path)?;
    let (nr, nz) = file.dims();
    let case = file.case_name()?;
    let closure = file.closure()?;
    let version = file.version()?;
    let format = file.format()?.unwrap_or_else(|| "unknown".into());
    let complete = file.complete()?;

    let mut out = String::new();
    let w = &mut out;
    // Writing to a String cannot fail.
    let _ = writeln!(w, "file:        {}", path.display());
    let _ = writeln!(
        w,
        "case:        {}",
        case.unwrap_or_else(|| "(no name in the case attribute)".into())
    );
    let _ = writeln!(w, "closure:     {closure}");
    let _ = writeln!(w, "version:     {version} (file format {format})");
    let _ = writeln!(
        w,
        "complete:    {}",
        if complete {
            "yes"
        } else {
            "no (still running, or stopped without finishing)"
        }
    );
    let _ = writeln!(w, "grid:        nr x nz = {nr} x {nz}");

    let series = file.series()?;
    let rows = series.rows();
    if let (Some(t0), Some(t1), Some(residual)) = (
        series.time.first(),
        series.time.last(),
        series.residual.last(),
    ) {
        let _ = writeln!(
            w,
            "series:      {rows} rows, t = {} .. {}",
            num(*t0),
            num(*t1)
        );
        let _ = writeln!(w, "residual:    {} (last row)", num(*residual));
    } else {
        let _ = writeln!(w, "series:      0 rows");
    }
    if series.lengths.iter().any(|&n| n != rows) {
        let detail: Vec<String> = SERIES_NAMES
            .iter()
            .zip(series.lengths)
            .map(|(name, n)| format!("{name} {n}"))
            .collect();
        let _ = writeln!(
            w,
            "warning:     series lengths differ ({})",
            detail.join(", ")
        );
    }

    let snapshots = file.snapshot_times()?;
    if let (Some(t0), Some(t1)) = (snapshots.first(), snapshots.last()) {
        let k = snapshots.len();
        let _ = writeln!(w, "snapshots:   {k}, t = {} .. {}", num(*t0), num(*t1));
    } else {
        let _ = writeln!(w, "snapshots:   0");
    }

    match file.steady()? {
        StoredSteady::Absent => {
            let _ = writeln!(w, "steady:      none");
        }
        StoredSteady::Incomplete { missing } => {
            let _ = writeln!(
                w,
                "steady:      incomplete (missing attributes: {})",
                missing.join(", ")
            );
        }
        StoredSteady::Complete(s) => steady(w, &s, &series.time, &series.omega),
    }
    Ok(out)
}

/// The lines of a complete `/steady`; `time` and `omega` are the series, for the drift of a
/// run that did not converge.
fn steady(w: &mut String, s: &SteadyInfo, time: &[f64], omega: &[f64]) {
    let _ = writeln!(w, "steady:");
    let _ = writeln!(
        w,
        "  converged:    {} ({})",
        u8::from(s.converged),
        if s.converged { "yes" } else { "no" }
    );
    let _ = writeln!(w, "  reason:       {}", s.reason);
    let _ = writeln!(w, "  residual:     {}", num(s.residual));
    let _ = writeln!(w, "  time:         {}", num(s.time));
    let _ = writeln!(w, "  steps:        {}", s.steps);
    let _ = writeln!(w, "  wall_seconds: {}", num(s.wall_seconds));
    let _ = writeln!(
        w,
        "  roll:         eye ({}, {}), Omega* {}",
        num(s.eye_r),
        num(s.eye_z),
        num(s.omega)
    );
    if s.formation_time >= 0.0 {
        let _ = writeln!(w, "  formation:    t* = {}", num(s.formation_time));
    }
    if !s.converged
        && let Some((from, drift)) = crate::diagnostics::roll_drift(time, omega)
    {
        let _ = writeln!(
            w,
            "  drift:        Omega* within {} (relative) of its last value from t = {}",
            num(drift),
            num(from)
        );
    }
    if let Some(e) = &s.estimate {
        let _ = writeln!(
            w,
            "  estimate:     Omega* +- {} (extrapolated {})",
            num(e.omega_error),
            num(e.omega)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::Writer;
    use crate::output::testing::{NR, NZ, fields, files_shared, meta, row, write_run};

    #[test]
    fn text_of_a_finished_run() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        write_run(&path);
        let text = info(&path).unwrap();
        let expected = format!(
            "file:        {}
case:        test \"bed\"
closure:     garzo-dufty
version:     0.1.0 (file format 3)
complete:    yes
grid:        nr x nz = 4 x 3
series:      3 rows, t = 0 .. 1
residual:    0.01 (last row)
snapshots:   2, t = 0.25 .. 0.75
steady:
  converged:    1 (yes)
  reason:       steady state reached
  residual:     1e-9
  time:         12.5
  steps:        1234
  wall_seconds: 3.25
  roll:         eye (10.5, 3.5), Omega* 0.02
  formation:    t* = 10000
  estimate:     Omega* +- 0.001 (extrapolated 0.021)
",
            path.display()
        );
        assert_eq!(text, expected);
    }

    #[test]
    fn text_of_an_unfinished_run() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
        for i in 0..2 {
            w.append_series(&row(i)).unwrap();
        }
        w.write_snapshot(0.5, &fields(NR, NZ, 4.0)).unwrap();
        w.write_snapshot(1.5, &fields(NR, NZ, 5.0)).unwrap();
        drop(w);
        let text = info(&path).unwrap();
        assert!(text.contains("complete:    no"), "{text}");
        assert!(text.contains("series:      2 rows"), "{text}");
        assert!(text.contains("snapshots:   2, t = 0.5 .. 1.5"), "{text}");
        assert!(text.ends_with("steady:      none\n"), "{text}");

        // as if the run died while writing /steady
        let done = path.with_file_name("done.h5");
        write_run(&done);
        {
            let f = hdf5::File::open_rw(&done).unwrap();
            f.group("steady").unwrap().delete_attr("reason").unwrap();
        }
        let text = info(&done).unwrap();
        assert!(
            text.ends_with("steady:      incomplete (missing attributes: reason)\n"),
            "{text}"
        );
    }
}
