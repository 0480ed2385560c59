//! The summary of a sweep (`vibrobed sweep`): one row per point, as `summary.csv`
//! and `summary.h5`, both rewritten (atomically) as each point finishes.
//!
//! Layout of `summary.h5`: root attributes `kind = "vibrobed sweep summary"`, `keys`
//! (the varied keys, one per line) and `points`; under `/values/<key>` each point's value as
//! a string and, when every value of the key is a number, `/numeric/<key>` (f64); then
//! `converged` (u8), `omega`, `eye_r`, `eye_z`, `max_speed_ratio`, `formation_time` (-1:
//! none), `omega_extrapolated` (NaN: no estimate), `omega_error` (-1: no estimate),
//! `wall_seconds` (f64), `steps` (u64), `file`, `started_from`, `reason` (strings).
//! Omega*, the eye and max |u|/sqrt(T) are NaN for a point that failed before it had a
//! state. [`crate::output::reader::read_summary`] reads it back.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::anyhow;
use hdf5::types::VarLenUnicode;

use super::format;

/// The root attribute that marks a summary, and its value.
pub const KIND_ATTR: &str = "kind";
pub const KIND: &str = "vibrobed sweep summary";
/// Root attributes: the varied keys (one per line) and the number of points.
pub const KEYS: &str = "keys";
pub const POINTS: &str = "points";
/// Groups of the varied values: as strings, and as numbers where all are.
pub const VALUES: &str = "values";
pub const NUMERIC: &str = "numeric";
/// The columns.
pub const CONVERGED: &str = "converged";
pub const OMEGA: &str = "omega";
pub const EYE_R: &str = "eye_r";
pub const EYE_Z: &str = "eye_z";
pub const MAX_SPEED_RATIO: &str = "max_speed_ratio";
pub const FORMATION_TIME: &str = "formation_time";
pub const OMEGA_EXTRAPOLATED: &str = "omega_extrapolated";
pub const OMEGA_ERROR: &str = "omega_error";
pub const WALL_SECONDS: &str = "wall_seconds";
pub const STEPS: &str = "steps";
pub const STARTED_FROM: &str = "started_from";
pub const FILE: &str = "file";
pub const REASON: &str = "reason";
/// The columns of the CSV table after the varied keys, in its order.
pub const CSV_COLUMNS: [&str; 13] = [
    CONVERGED,
    OMEGA,
    EYE_R,
    EYE_Z,
    MAX_SPEED_RATIO,
    FORMATION_TIME,
    OMEGA_EXTRAPOLATED,
    OMEGA_ERROR,
    WALL_SECONDS,
    STEPS,
    STARTED_FROM,
    FILE,
    REASON,
];

/// What one point of a sweep gave: one row of its summary.
#[derive(Clone, Debug)]
pub struct PointResult {
    /// Position in the table (the first key varies fastest).
    pub index: usize,
    /// (key, value) of every varied key.
    pub values: Vec<(String, String)>,
    pub file: PathBuf,
    pub converged: bool,
    /// Steady Omega*, eye and max |u|/sqrt(T); NaN when the run failed before it had a
    /// state (e.g. its initial column did not converge).
    pub omega: f64,
    pub eye_r: f64,
    pub eye_z: f64,
    pub max_speed_ratio: f64,
    /// Roll formation time, or None (no roll, not converged, or started with the roll).
    pub formation_time: Option<f64>,
    /// With `run.error_estimate`: the extrapolated Omega* and the estimated error of
    /// `omega`.
    pub omega_extrapolated: Option<f64>,
    pub omega_error: Option<f64>,
    pub wall_seconds: f64,
    pub steps: usize,
    /// The file the point started from (continuation), if any.
    pub started_from: Option<PathBuf>,
    /// [`crate::output::STEADY_REACHED`] or why not.
    pub reason: String,
}

impl PointResult {
    fn started_from_text(&self) -> String {
        self.started_from
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    }
}

/// The CSV text of a summary.
pub fn csv_text(keys: &[String], rows: &[PointResult]) -> String {
    let mut s = String::new();
    let quote = |x: &str| {
        if x.contains([',', '"', '\n']) {
            format!("\"{}\"", x.replace('"', "\"\"").replace('\n', " "))
        } else {
            x.to_string()
        }
    };
    let _ = writeln!(
        s,
        "{},{}",
        keys.iter().map(|k| quote(k)).collect::<Vec<_>>().join(","),
        CSV_COLUMNS.join(",")
    );
    let num = format::csv;
    for r in rows {
        let vals: Vec<String> = r.values.iter().map(|(_, v)| quote(v)).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{:.3},{},{},{},{}",
            vals.join(","),
            u8::from(r.converged),
            num(r.omega),
            num(r.eye_r),
            num(r.eye_z),
            num(r.max_speed_ratio),
            r.formation_time.map(num).unwrap_or_default(),
            r.omega_extrapolated.map(num).unwrap_or_default(),
            r.omega_error.map(num).unwrap_or_default(),
            r.wall_seconds,
            r.steps,
            quote(&r.started_from_text()),
            quote(&r.file.display().to_string()),
            quote(&r.reason),
        );
    }
    s
}

/// Write both summary files, each to a temporary name renamed over the old one, so a
/// reader never sees half a table.
pub fn write_summary(
    keys: &[String],
    rows: &[PointResult],
    csv: &Path,
    h5: &Path,
) -> anyhow::Result<()> {
    let tmp = csv.with_extension("csv.tmp");
    std::fs::write(&tmp, csv_text(keys, rows))
        .and_then(|_| std::fs::rename(&tmp, csv))
        .map_err(|e| anyhow!("cannot write {}: {e}", csv.display()))?;
    let tmp = h5.with_extension("h5.tmp");
    write_summary_h5(keys, rows, &tmp)
        .map_err(|e| anyhow!("cannot write {}: {e}", h5.display()))?;
    std::fs::rename(&tmp, h5).map_err(|e| anyhow!("cannot write {}: {e}", h5.display()))?;
    Ok(())
}

/// `summary.h5` (the layout in the module documentation).
fn write_summary_h5(keys: &[String], rows: &[PointResult], path: &Path) -> anyhow::Result<()> {
    let f = hdf5::File::create(path)?;
    let text = |s: &str| VarLenUnicode::from_str(s).map_err(|e| anyhow!("{e}"));
    f.new_attr::<VarLenUnicode>()
        .create(KIND_ATTR)?
        .write_scalar(&text(KIND)?)?;
    f.new_attr::<VarLenUnicode>()
        .create(KEYS)?
        .write_scalar(&text(&keys.join("\n"))?)?;
    f.new_attr::<u64>()
        .create(POINTS)?
        .write_scalar(&(rows.len() as u64))?;
    let values = f.create_group(VALUES)?;
    let numeric = f.create_group(NUMERIC)?;
    for (k, key) in keys.iter().enumerate() {
        let strings: Vec<VarLenUnicode> = rows
            .iter()
            .map(|r| text(&r.values[k].1))
            .collect::<anyhow::Result<_>>()?;
        values
            .new_dataset_builder()
            .with_data(&strings)
            .create(key.as_str())?;
        let nums: Option<Vec<f64>> = rows.iter().map(|r| r.values[k].1.parse().ok()).collect();
        if let Some(nums) = nums {
            numeric
                .new_dataset_builder()
                .with_data(&nums)
                .create(key.as_str())?;
        }
    }
    let col = |name: &str, get: &dyn Fn(&PointResult) -> f64| -> anyhow::Result<()> {
        let v: Vec<f64> = rows.iter().map(get).collect();
        f.new_dataset_builder().with_data(&v).create(name)?;
        Ok(())
    };
    let conv: Vec<u8> = rows.iter().map(|r| u8::from(r.converged)).collect();
    f.new_dataset_builder().with_data(&conv).create(CONVERGED)?;
    col(OMEGA, &|r| r.omega)?;
    col(EYE_R, &|r| r.eye_r)?;
    col(EYE_Z, &|r| r.eye_z)?;
    col(MAX_SPEED_RATIO, &|r| r.max_speed_ratio)?;
    col(FORMATION_TIME, &|r| r.formation_time.unwrap_or(-1.0))?;
    col(OMEGA_EXTRAPOLATED, &|r| {
        r.omega_extrapolated.unwrap_or(f64::NAN)
    })?;
    col(OMEGA_ERROR, &|r| r.omega_error.unwrap_or(-1.0))?;
    col(WALL_SECONDS, &|r| r.wall_seconds)?;
    let steps: Vec<u64> = rows.iter().map(|r| r.steps as u64).collect();
    f.new_dataset_builder().with_data(&steps).create(STEPS)?;
    let strings = |name: &str, get: &dyn Fn(&PointResult) -> String| -> anyhow::Result<()> {
        let v: Vec<VarLenUnicode> = rows
            .iter()
            .map(|r| text(&get(r)))
            .collect::<anyhow::Result<_>>()?;
        f.new_dataset_builder().with_data(&v).create(name)?;
        Ok(())
    };
    strings(FILE, &|r| r.file.display().to_string())?;
    strings(STARTED_FROM, &PointResult::started_from_text)?;
    strings(REASON, &|r| r.reason.clone())?;
    f.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point() -> PointResult {
        PointResult {
            index: 0,
            values: vec![("model.closure".into(), "garzo-dufty".into())],
            file: "a,b.h5".into(),
            converged: false,
            omega: f64::NAN,
            eye_r: 1.0,
            eye_z: 2.0,
            max_speed_ratio: 0.5,
            formation_time: None,
            omega_extrapolated: None,
            omega_error: None,
            wall_seconds: 1.5,
            steps: 3,
            started_from: None,
            reason: "step size collapsed, \"here\"".into(),
        }
    }

    #[test]
    fn csv_quotes_and_leaves_missing_values_empty() {
        let text = csv_text(&["model.closure".into()], &[point()]);
        let mut lines = text.lines();
        assert_eq!(
            lines.next().unwrap(),
            "model.closure,converged,omega,eye_r,eye_z,max_speed_ratio,formation_time,omega_extrapolated,omega_error,wall_seconds,steps,started_from,file,reason"
        );
        let line = lines.next().unwrap();
        assert!(line.starts_with("garzo-dufty,0,,1.000000e0,"), "{line}");
        assert!(line.contains("\"a,b.h5\""), "{line}");
        assert!(
            line.ends_with("\"step size collapsed, \"\"here\"\"\""),
            "{line}"
        );
    }

    #[test]
    fn summary_reads_back() {
        let _files = super::super::testing::files_shared();
        let dir = tempfile::tempdir().unwrap();
        let (csv, h5) = (
            dir.path().join("summary.csv"),
            dir.path().join("summary.h5"),
        );
        let done = PointResult {
            index: 1,
            values: vec![("model.closure".into(), "jenkins".into())],
            converged: true,
            omega: 0.02,
            eye_r: 10.5,
            eye_z: 3.5,
            max_speed_ratio: 0.03,
            reason: crate::output::STEADY_REACHED.into(),
            ..point()
        };
        write_summary(&["model.closure".into()], &[point(), done], &csv, &h5).unwrap();
        assert!(super::super::reader::is_summary(&h5));
        let s = super::super::reader::read_summary(&h5).unwrap();
        assert_eq!(s.keys, ["model.closure"]);
        assert_eq!(s.values, [["garzo-dufty", "jenkins"]]);
        assert_eq!(s.converged, [false, true]);
        assert!(s.omega[0].is_nan() && s.omega[1] == 0.02);
        assert_eq!(
            (s.eye_r[1], s.eye_z[1], s.max_speed_ratio[1]),
            (10.5, 3.5, 0.03)
        );
        assert_eq!(s.files, ["a,b.h5", "a,b.h5"]);
        assert!(!super::super::reader::is_summary(&csv));
    }
}
