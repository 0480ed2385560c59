//! `vibrobed info FILE`: the facts of a run file, read through [`OutputFile`] into one
//! record ([`Info`]), printed as readable text ([`info`]) or as one JSON object for
//! scripts ([`info_json`], `--json`).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::format::{energy, num};
use super::reader::{OutputFile, StoredSteady};
use super::{OutputError, SteadyInfo};
use crate::discretization::balances::EnergyFractions;

/// The facts `vibrobed info` gives about a file. In JSON, a value the file does not have
/// (no rows, no formation time, no drift, no estimate) is `null`, as is a NaN.
#[derive(Clone, Debug, Serialize)]
pub struct Info {
    pub file: String,
    /// The case's name (`None`: the case attribute names none).
    pub case: Option<String>,
    pub closure: String,
    /// The program version that wrote the file.
    pub version: String,
    /// The layout version (`None`: the file does not say).
    pub format: Option<String>,
    /// Whether the run finished writing the file.
    pub complete: bool,
    pub grid: Grid,
    pub series: SeriesFacts,
    pub snapshots: Snapshots,
    pub steady: Steady,
}

#[derive(Clone, Debug, Serialize)]
pub struct Grid {
    pub nr: usize,
    pub nz: usize,
    /// The wall column's width over the axis column's, and the top row's height over the
    /// bottom row's (`/grid`'s attributes; 1, 1: uniform).
    pub r_ratio: f64,
    pub z_ratio: f64,
}

/// `/series`: the rows every column has, their first and last time and the last residual.
#[derive(Clone, Debug, Serialize)]
pub struct SeriesFacts {
    pub rows: usize,
    pub t_first: Option<f64>,
    pub t_last: Option<f64>,
    pub residual_last: Option<f64>,
    /// Each column's stored length, when they differ (a run killed while appending a row).
    pub lengths: Option<BTreeMap<&'static str, usize>>,
}

/// `/snapshots`: how many complete ones, and their first and last time.
#[derive(Clone, Debug, Serialize)]
pub struct Snapshots {
    pub count: usize,
    pub t_first: Option<f64>,
    pub t_last: Option<f64>,
}

/// `/steady`, as far as the file has it.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "state", rename_all = "lowercase")]
// one per file read: the size of the complete variant does not matter
#[allow(clippy::large_enum_variant)]
pub enum Steady {
    /// No `/steady`: the run is going, or was killed.
    None,
    /// `/steady` lacks these attributes: the run died while writing it.
    Incomplete { missing: Vec<&'static str> },
    /// How the run ended.
    Complete(Ended),
}

/// A complete `/steady`: its attributes ([`SteadyInfo`]), with the drift of a run that did
/// not converge.
#[derive(Clone, Debug, Serialize)]
pub struct Ended {
    pub converged: bool,
    /// The failure's class, `none` when the run converged (`/steady@failure`).
    pub failure: String,
    pub reason: String,
    pub residual: f64,
    pub time: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    pub eye_r: f64,
    pub eye_z: f64,
    pub omega: f64,
    pub max_speed_ratio: f64,
    /// When Omega* first reached 90% of its steady value (`None`: not defined).
    pub formation_time: Option<f64>,
    /// How still Omega* was over the last half of a run that did not converge.
    pub drift: Option<Drift>,
    /// The grid error estimate, when the run made one.
    pub estimate: Option<Estimate>,
    /// Set when Newton's method found the steady state (a Newton finish of the march).
    pub newton_finish: Option<NewtonFinish>,
    /// The energy budget of the final state, the terms as fractions of the base's input
    /// (none in a file of format 3).
    pub energy: Option<EnergyFractions>,
    /// The initial state: `column`, `rest` or `file`, and why (none in files of earlier
    /// versions).
    pub start: Option<crate::output::layout::StartInfo>,
}

/// Where Newton's method started from, and how many iterations it took.
#[derive(Clone, Debug, Serialize)]
pub struct NewtonFinish {
    pub from_time: f64,
    pub from_residual: f64,
    pub iterations: usize,
    /// When the steady state is that of Newton's method alongside the march (from the
    /// initial state): where the march took it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alongside: Option<TakenAlongside>,
}

/// The march's time and residual where it took the steady state of the solve alongside it,
/// and the cosine between its rate there and its way to that state.
#[derive(Clone, Debug, Serialize)]
pub struct TakenAlongside {
    pub taken_time: f64,
    pub taken_residual: f64,
    pub heading: f64,
    /// `"alongside"` or `"before"` the march (`/steady@finish_solved`).
    pub solved: &'static str,
}

/// The largest relative change of Omega* from its last value, from time `from` on.
#[derive(Clone, Debug, Serialize)]
pub struct Drift {
    pub from: f64,
    pub relative: f64,
}

/// The grid error estimate ([`crate::diagnostics::estimate::Estimate`]).
#[derive(Clone, Debug, Serialize)]
pub struct Estimate {
    /// The coarse grid, e.g. `"5x18"`.
    pub coarse_grid: String,
    pub eye_r_extrapolated: f64,
    pub eye_z_extrapolated: f64,
    pub omega_extrapolated: f64,
    pub eye_r_error: f64,
    pub eye_z_error: f64,
    pub omega_error: f64,
}

impl Info {
    /// Reads the facts of the file at `path`.
    pub fn read(path: &Path) -> Result<Info, OutputError> {
        let file = OutputFile::open(path)?;
        let (nr, nz) = file.dims();
        let stored = file.grid()?;
        let series = file.series()?;
        let rows = series.rows();
        let snapshots = file.snapshot_times()?;
        let steady = match file.steady()? {
            StoredSteady::Absent => Steady::None,
            StoredSteady::Incomplete { missing } => Steady::Incomplete { missing },
            StoredSteady::Complete(s) => Steady::Complete(ended(&s, &series.time, &series.omega)),
        };
        Ok(Info {
            file: path.display().to_string(),
            case: file.case_name()?,
            closure: file.closure()?,
            version: file.version()?,
            format: file.format()?,
            complete: file.complete()?,
            grid: Grid {
                nr,
                nz,
                r_ratio: stored.r_ratio,
                z_ratio: stored.z_ratio,
            },
            series: SeriesFacts {
                rows,
                t_first: series.time.first().copied(),
                t_last: series.time.last().copied(),
                residual_last: series.residual.last().copied(),
                lengths: series
                    .lengths
                    .iter()
                    .any(|&(_, n)| n != rows)
                    .then(|| series.lengths.iter().copied().collect()),
            },
            snapshots: Snapshots {
                count: snapshots.len(),
                t_first: snapshots.first().copied(),
                t_last: snapshots.last().copied(),
            },
            steady,
        })
    }

    /// The readable multi-line text of `vibrobed info`.
    pub fn text(&self) -> String {
        let mut out = String::new();
        let w = &mut out;
        // Writing to a String cannot fail.
        let _ = writeln!(w, "file:        {}", self.file);
        let case = self
            .case
            .as_deref()
            .unwrap_or("(no name in the case attribute)");
        let _ = writeln!(w, "case:        {case}");
        let _ = writeln!(w, "closure:     {}", self.closure);
        let format = self.format.as_deref().unwrap_or("unknown");
        let _ = writeln!(w, "version:     {} (file format {format})", self.version);
        let complete = if self.complete {
            "yes"
        } else {
            "no (still running, or stopped without finishing)"
        };
        let _ = writeln!(w, "complete:    {complete}");
        let g = &self.grid;
        let stretched = stretching(g.r_ratio, g.z_ratio);
        let _ = writeln!(w, "grid:        nr x nz = {} x {}{stretched}", g.nr, g.nz);

        let s = &self.series;
        if let (Some(t0), Some(t1), Some(residual)) = (s.t_first, s.t_last, s.residual_last) {
            let _ = writeln!(
                w,
                "series:      {} rows, t = {} .. {}",
                s.rows,
                num(t0),
                num(t1)
            );
            let _ = writeln!(w, "residual:    {} (last row)", num(residual));
        } else {
            let _ = writeln!(w, "series:      0 rows");
        }
        if let Some(lengths) = &s.lengths {
            let detail: Vec<String> = lengths
                .iter()
                .map(|(name, n)| format!("{name} {n}"))
                .collect();
            let _ = writeln!(
                w,
                "warning:     series lengths differ ({})",
                detail.join(", ")
            );
        }

        let k = &self.snapshots;
        if let (Some(t0), Some(t1)) = (k.t_first, k.t_last) {
            let _ = writeln!(
                w,
                "snapshots:   {}, t = {} .. {}",
                k.count,
                num(t0),
                num(t1)
            );
        } else {
            let _ = writeln!(w, "snapshots:   0");
        }

        match &self.steady {
            Steady::None => {
                let _ = writeln!(w, "steady:      none");
            }
            Steady::Incomplete { missing } => {
                let _ = writeln!(
                    w,
                    "steady:      incomplete (missing attributes: {})",
                    missing.join(", ")
                );
            }
            Steady::Complete(e) => ended_text(w, e),
        }
        out
    }
}

/// What `vibrobed info FILE` prints: a readable multi-line summary of a file.
pub fn info(path: &Path) -> Result<String, OutputError> {
    Ok(Info::read(path)?.text())
}

/// What `vibrobed info FILE --json` prints: the same facts as one JSON object ([`Info`]).
pub fn info_json(path: &Path) -> Result<String, OutputError> {
    let info = Info::read(path)?;
    // a record of strings, numbers and options always serializes
    Ok(serde_json::to_string_pretty(&info).unwrap_or_default())
}

/// A complete `/steady`; `time` and `omega` are the series, for the drift of a run that did
/// not converge.
fn ended(s: &SteadyInfo, time: &[f64], omega: &[f64]) -> Ended {
    let drift = if s.converged {
        None
    } else {
        // up to the state stored: a run that ran away stores an earlier one
        let kept = time.partition_point(|&t| t <= s.time).min(omega.len());
        crate::diagnostics::roll_drift(&time[..kept], &omega[..kept])
    };
    Ended {
        converged: s.converged,
        failure: crate::output::layout::failure_class(s.converged, &s.reason).to_string(),
        reason: s.reason.clone(),
        residual: s.residual,
        time: s.time,
        steps: s.steps,
        wall_seconds: s.wall_seconds,
        eye_r: s.eye_r,
        eye_z: s.eye_z,
        omega: s.omega,
        max_speed_ratio: s.max_speed_ratio,
        formation_time: (s.formation_time >= 0.0).then_some(s.formation_time),
        drift: drift.map(|(from, relative)| Drift { from, relative }),
        estimate: s.estimate.as_ref().map(|e| Estimate {
            coarse_grid: format!("{}x{}", e.coarse.0, e.coarse.1),
            eye_r_extrapolated: e.eye_r,
            eye_z_extrapolated: e.eye_z,
            omega_extrapolated: e.omega,
            eye_r_error: e.eye_r_error,
            eye_z_error: e.eye_z_error,
            omega_error: e.omega_error,
        }),
        newton_finish: s.newton_finish.map(|f| NewtonFinish {
            from_time: f.from_time,
            from_residual: f.from_residual,
            iterations: f.iterations,
            alongside: f.alongside.map(|c| TakenAlongside {
                taken_time: c.time,
                taken_residual: c.residual,
                heading: c.heading,
                solved: c.solved(),
            }),
        }),
        energy: s.energy,
        start: s.start.clone(),
    }
}

/// How a grid is stretched, as `info` and the run summary say it: ", stretched: r_ratio
/// 0.7 (wall column / axis column), z_ratio 4 (top row / bottom row)", or "" for a uniform
/// grid (both ratios 1).
pub fn stretching(r_ratio: f64, z_ratio: f64) -> String {
    if r_ratio == 1.0 && z_ratio == 1.0 {
        String::new()
    } else {
        format!(
            ", stretched: r_ratio {} (wall column / axis column), z_ratio {} (top row / bottom row)",
            num(r_ratio),
            num(z_ratio)
        )
    }
}

/// `column`, or e.g. `rest (the elastic-wall column start failed: ...)`.
pub fn start_text(s: &crate::output::layout::StartInfo) -> String {
    if s.note.is_empty() {
        s.kind.clone()
    } else {
        format!("{} ({})", s.kind, s.note)
    }
}

/// The lines of a complete `/steady`.
fn ended_text(w: &mut String, s: &Ended) {
    let _ = writeln!(w, "steady:");
    let _ = writeln!(
        w,
        "  converged:    {} ({})",
        u8::from(s.converged),
        if s.converged { "yes" } else { "no" }
    );
    if !s.converged {
        let _ = writeln!(w, "  failure:      {}", s.failure);
    }
    let _ = writeln!(w, "  reason:       {}", s.reason);
    if let Some(st) = &s.start {
        let _ = writeln!(w, "  start:        {}", start_text(st));
    }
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
    if let Some(t) = s.formation_time {
        let _ = writeln!(w, "  formation:    t* = {}", num(t));
    }
    if let Some(f) = &s.newton_finish {
        let _ = write!(
            w,
            "  finish:       Newton's method from t = {} (residual {}), {} iterations",
            num(f.from_time),
            num(f.from_residual),
            f.iterations
        );
        let _ = match &f.alongside {
            Some(c) => writeln!(
                w,
                ", {} the march; taken at t = {} (residual {}, heading cosine {})",
                c.solved,
                num(c.taken_time),
                num(c.taken_residual),
                num(c.heading)
            ),
            None => writeln!(w),
        };
    }
    if let Some(d) = &s.drift {
        let _ = writeln!(
            w,
            "  drift:        Omega* within {} (relative) of its last value from t = {}",
            num(d.relative),
            num(d.from)
        );
    }
    if let Some(e) = &s.estimate {
        let _ = writeln!(
            w,
            "  estimate:     Omega* +- {} (extrapolated {})",
            num(e.omega_error),
            num(e.omega_extrapolated)
        );
    }
    if let Some(e) = &s.energy {
        let _ = writeln!(w, "  energy:       {}", energy(e));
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
version:     0.1.0 (file format 4)
complete:    yes
grid:        nr x nz = 4 x 3
series:      3 rows, t = 0 .. 1
residual:    0.01 (last row)
snapshots:   2, t = 0.25 .. 0.75
steady:
  converged:    1 (yes)
  reason:       steady state reached
  start:        column
  residual:     1e-9
  time:         12.5
  steps:        1234
  wall_seconds: 3.25
  roll:         eye (10.5, 3.5), Omega* 0.02
  formation:    t* = 10000
  finish:       Newton's method from t = 12 (residual 0.006), 5 iterations
  estimate:     Omega* +- 0.001 (extrapolated 0.021)
  energy:       input 52: wall 38.5%, collisions 57.7%, viscous heating 0.481%, pressure work -0.240%, advection 0.120%, inertia floor 6.0e-2%; dE/dt 5.2e-2 and imbalance 9.6e-3 of the input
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
