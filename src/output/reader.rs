//! The one reader of the output files. A run file ([`OutputFile`]) gives typed data: its
//! case and metadata, the grid, the series, the snapshots' times, how the run ended
//! (`/steady`'s attributes as a [`SteadyInfo`]) and the last state to continue from; a
//! sweep summary gives a [`StoredSummary`]. `run --resume` and `run.initial`
//! ([`read_last_state`]), `vibrobed plot`, `vibrobed info` and the sweep's summary all read
//! through it, and every error names the file and what is wrong.

use crate::solver::march::{AlongsideCheck, NewtonFinish};
use std::path::{Path, PathBuf};

use hdf5::types::VarLenUnicode;
use hdf5::{File, Group};
use ndarray::Array2;

use super::h5::{
    dataset_len, dataset_shape, has_attr, open_existing, read_1d, read_2d, read_num_attr,
    read_str_attr, require_dataset, require_group,
};
use super::layout::{
    ENERGY_ATTRS, ENERGY_SERIES_NAMES, ESTIMATE_ATTRS, GRID, GRID_R, GRID_R_FACES, GRID_R_RATIO,
    GRID_Z, GRID_Z_FACES, GRID_Z_RATIO, SERIES, SERIES_NAMES, SNAPSHOT_FIELDS, SNAPSHOTS, STEADY,
    STEADY_ATTRS, STEADY_FIELDS, StartInfo, SteadyInfo, TIME, energy_fractions, root, steady_attr,
    steady_shapes,
};
use super::summary::{self as names};
use super::{Context, OutputError, invalid};
use crate::diagnostics::FieldSet;
use crate::diagnostics::estimate::Estimate;

/// An open run file, its grid checked.
pub struct OutputFile {
    path: PathBuf,
    file: File,
    nr: usize,
    nz: usize,
}

/// The cell centres and faces of `/grid`, and its stretching.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredGrid {
    pub r: Vec<f64>,
    pub z: Vec<f64>,
    pub r_faces: Vec<f64>,
    pub z_faces: Vec<f64>,
    /// The width of the wall column over the axis column, and of the top row over the
    /// bottom row: the attributes `r_ratio`, `z_ratio` of `/grid`, 1 where absent.
    pub r_ratio: f64,
    pub z_ratio: f64,
}

/// The `/series` columns (see [`crate::output::SeriesRow`]), cut to the rows that every
/// column has.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub time: Vec<f64>,
    pub residual: Vec<f64>,
    pub mass: Vec<f64>,
    pub mean_flow_energy: Vec<f64>,
    pub eye_r: Vec<f64>,
    pub eye_z: Vec<f64>,
    pub omega: Vec<f64>,
    /// eta_wall - eta_axis at z* = 1, 3, 5.
    pub eta_contrast: [Vec<f64>; 3],
    /// The energy budget's columns (none in a file of format 3).
    pub energy: Option<EnergySeries>,
    /// The name and length of each dataset as stored, in the order of [`SERIES_NAMES`] and
    /// then [`ENERGY_SERIES_NAMES`]: they differ only in a file whose run was killed while
    /// appending a row.
    pub lengths: Vec<(&'static str, usize)>,
}

/// The energy budget's `/series` columns (format 4), in the order of
/// [`ENERGY_SERIES_NAMES`]; see [`crate::discretization::balances::EnergyBudget`].
#[derive(Clone, Debug, PartialEq)]
pub struct EnergySeries {
    pub fluctuation_energy: Vec<f64>,
    pub fluctuation_energy_rate: Vec<f64>,
    pub base_input: Vec<f64>,
    pub wall_loss: Vec<f64>,
    pub collisional_dissipation: Vec<f64>,
    pub viscous_heating: Vec<f64>,
    pub pressure_work: Vec<f64>,
    pub advection: Vec<f64>,
    pub inertia_floor: Vec<f64>,
    pub imbalance: Vec<f64>,
}

impl Series {
    /// The rows every column has.
    pub fn rows(&self) -> usize {
        self.time.len()
    }
}

/// `/steady` as found in a file.
#[derive(Clone, Debug, PartialEq)]
// one per file read: the size of the complete variant does not matter
#[allow(clippy::large_enum_variant)]
pub enum StoredSteady {
    /// No `/steady`: the run has not ended (or was killed).
    Absent,
    /// `/steady` lacks these attributes of [`STEADY_ATTRS`]: it was being written when the
    /// run died.
    Incomplete { missing: Vec<&'static str> },
    /// How the run ended.
    Complete(SteadyInfo),
}

impl StoredSteady {
    /// The attributes of a complete `/steady`.
    pub fn complete(&self) -> Option<&SteadyInfo> {
        match self {
            StoredSteady::Complete(info) => Some(info),
            _ => None,
        }
    }
}

/// The last state stored in a file, for continuing a run.
#[derive(Clone, Debug)]
pub struct StoredState {
    /// The fields (see [`OutputFile::last_state`] for what a snapshot lacks).
    pub fields: FieldSet,
    /// Simulation time of the state.
    pub time: f64,
    /// The `case` root attribute (resolved case TOML).
    pub case_toml: String,
    pub nr: usize,
    pub nz: usize,
    /// The file's `/grid`: the state lives on these cells.
    pub grid: StoredGrid,
}

/// Names of the missing parts of `/steady`, empty if it is complete.
fn steady_missing(steady: &Group) -> Vec<String> {
    let mut missing: Vec<String> = STEADY_FIELDS
        .into_iter()
        .filter(|n| !steady.link_exists(n))
        .map(|n| format!("/{STEADY}/{n}"))
        .collect();
    missing.extend(
        STEADY_ATTRS
            .into_iter()
            .filter(|a| !has_attr(steady, a))
            .map(|a| format!("attribute {a}")),
    );
    missing
}

/// The grid error estimate stored in `/steady`, if there is a whole one.
fn read_estimate(steady: &Group, path: &Path) -> Result<Option<Estimate>, OutputError> {
    let all = std::iter::once(steady_attr::ESTIMATE_COARSE_GRID).chain(ESTIMATE_ATTRS);
    if !all.into_iter().all(|a| has_attr(steady, a)) {
        return Ok(None);
    }
    let coarse = read_str_attr(steady, path, steady_attr::ESTIMATE_COARSE_GRID)?;
    let Some(coarse) = coarse
        .split_once('x')
        .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
    else {
        return Ok(None);
    };
    let mut v = [0.0; 6];
    for (x, name) in v.iter_mut().zip(ESTIMATE_ATTRS) {
        *x = read_num_attr(steady, path, name)?;
    }
    Ok(Some(Estimate {
        coarse,
        eye_r: v[0],
        eye_z: v[1],
        omega: v[2],
        eye_r_error: v[3],
        eye_z_error: v[4],
        omega_error: v[5],
    }))
}

/// The Newton finish of `/steady` (`finish = "newton"` and its attributes), if any.
fn read_newton_finish(steady: &Group, path: &Path) -> Result<Option<NewtonFinish>, OutputError> {
    use steady_attr as a;
    let newton = has_attr(steady, a::FINISH) && read_str_attr(steady, path, a::FINISH)? == "newton";
    let all = [
        a::FINISH_FROM_TIME,
        a::FINISH_FROM_RESIDUAL,
        a::FINISH_ITERATIONS,
    ];
    if !newton || !all.into_iter().all(|n| has_attr(steady, n)) {
        return Ok(None);
    }
    let taken = [
        a::FINISH_TAKEN_TIME,
        a::FINISH_TAKEN_RESIDUAL,
        a::FINISH_HEADING,
    ];
    let alongside = if taken.into_iter().all(|n| has_attr(steady, n)) {
        Some(AlongsideCheck {
            time: read_num_attr(steady, path, a::FINISH_TAKEN_TIME)?,
            residual: read_num_attr(steady, path, a::FINISH_TAKEN_RESIDUAL)?,
            heading: read_num_attr(steady, path, a::FINISH_HEADING)?,
            before: has_attr(steady, a::FINISH_SOLVED)
                && read_str_attr(steady, path, a::FINISH_SOLVED)? == "before",
        })
    } else {
        None
    };
    Ok(Some(NewtonFinish {
        from_time: read_num_attr(steady, path, a::FINISH_FROM_TIME)?,
        from_residual: read_num_attr(steady, path, a::FINISH_FROM_RESIDUAL)?,
        iterations: read_num_attr::<u64>(steady, path, a::FINISH_ITERATIONS)? as usize,
        tries: if alongside.is_some() { 0 } else { 1 },
        alongside,
    }))
}

/// The steady energy budget stored in `/steady`, if it has all of it (format 4).
fn read_energy(
    steady: &Group,
    path: &Path,
) -> Result<Option<crate::discretization::balances::EnergyFractions>, OutputError> {
    if !ENERGY_ATTRS.into_iter().all(|a| has_attr(steady, a)) {
        return Ok(None);
    }
    let mut v = [0.0; ENERGY_ATTRS.len()];
    for (x, name) in v.iter_mut().zip(ENERGY_ATTRS) {
        *x = read_num_attr(steady, path, name)?;
    }
    Ok(Some(energy_fractions(v)))
}

impl OutputFile {
    /// Opens a run file read-only and checks its `/grid`.
    pub fn open(path: &Path) -> Result<OutputFile, OutputError> {
        let file = open_existing(path)?;
        let grid = require_group(&file, path, GRID)?;
        let nr = dataset_len(&require_dataset(&grid, path, GRID_R)?, path)?;
        let nz = dataset_len(&require_dataset(&grid, path, GRID_Z)?, path)?;
        Ok(OutputFile {
            path: path.to_path_buf(),
            file,
            nr,
            nz,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Grid sizes `(nr, nz)`.
    pub fn dims(&self) -> (usize, usize) {
        (self.nr, self.nz)
    }

    /// The resolved case, as TOML text.
    pub fn case_toml(&self) -> Result<String, OutputError> {
        read_str_attr(&self.file, &self.path, root::CASE)
    }

    /// The case's name (see [`case_name`]).
    pub fn case_name(&self) -> Result<Option<String>, OutputError> {
        Ok(case_name(&self.case_toml()?))
    }

    pub fn closure(&self) -> Result<String, OutputError> {
        read_str_attr(&self.file, &self.path, root::CLOSURE)
    }

    /// The program version that wrote the file.
    pub fn version(&self) -> Result<String, OutputError> {
        read_str_attr(&self.file, &self.path, root::VERSION)
    }

    /// The layout version, if the file says.
    pub fn format(&self) -> Result<Option<String>, OutputError> {
        if has_attr(&self.file, root::FORMAT) {
            read_str_attr(&self.file, &self.path, root::FORMAT).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Whether the run finished writing the file.
    pub fn complete(&self) -> Result<bool, OutputError> {
        read_num_attr::<u8>(&self.file, &self.path, root::COMPLETE).map(|c| c == 1)
    }

    pub fn grid(&self) -> Result<StoredGrid, OutputError> {
        let grid = require_group(&self.file, &self.path, GRID)?;
        let read = |name| read_1d(&require_dataset(&grid, &self.path, name)?, &self.path);
        let ratio = |name| {
            if has_attr(&grid, name) {
                read_num_attr::<f64>(&grid, &self.path, name)
            } else {
                Ok(1.0)
            }
        };
        Ok(StoredGrid {
            r: read(GRID_R)?,
            z: read(GRID_Z)?,
            r_faces: read(GRID_R_FACES)?,
            z_faces: read(GRID_Z_FACES)?,
            r_ratio: ratio(GRID_R_RATIO)?,
            z_ratio: ratio(GRID_Z_RATIO)?,
        })
    }

    /// All the series, checked to exist and be 1-D before any is read; the energy
    /// budget's when the file has every one of them.
    pub fn series(&self) -> Result<Series, OutputError> {
        let group = require_group(&self.file, &self.path, SERIES)?;
        let has_energy = ENERGY_SERIES_NAMES
            .into_iter()
            .all(|name| group.link_exists(name));
        let names = SERIES_NAMES
            .into_iter()
            .chain(ENERGY_SERIES_NAMES.into_iter().filter(|_| has_energy));
        let mut datasets = Vec::new();
        let mut lengths = Vec::new();
        for name in names {
            let ds = require_dataset(&group, &self.path, name)?;
            lengths.push((name, dataset_len(&ds, &self.path)?));
            datasets.push(ds);
        }
        let rows = lengths.iter().map(|l| l.1).min().unwrap_or(0);
        let mut columns = Vec::with_capacity(datasets.len());
        for ds in &datasets {
            let mut v: Vec<f64> = read_1d(ds, &self.path)?;
            v.truncate(rows);
            columns.push(v);
        }
        let mut it = columns.into_iter();
        let mut next = || it.next().unwrap_or_default();
        Ok(Series {
            time: next(),
            residual: next(),
            mass: next(),
            mean_flow_energy: next(),
            eye_r: next(),
            eye_z: next(),
            omega: next(),
            eta_contrast: [next(), next(), next()],
            energy: has_energy.then(|| EnergySeries {
                fluctuation_energy: next(),
                fluctuation_energy_rate: next(),
                base_input: next(),
                wall_loss: next(),
                collisional_dissipation: next(),
                viscous_heating: next(),
                pressure_work: next(),
                advection: next(),
                inertia_floor: next(),
                imbalance: next(),
            }),
            lengths,
        })
    }

    /// The times of the complete snapshots (`/snapshots/time`: a field dataset may hold one
    /// more, cut short).
    pub fn snapshot_times(&self) -> Result<Vec<f64>, OutputError> {
        let snapshots = require_group(&self.file, &self.path, SNAPSHOTS)?;
        read_1d(&require_dataset(&snapshots, &self.path, TIME)?, &self.path)
    }

    /// How the run ended, as far as `/steady` says.
    pub fn steady(&self) -> Result<StoredSteady, OutputError> {
        if !self.file.link_exists(STEADY) {
            return Ok(StoredSteady::Absent);
        }
        let (g, path) = (&require_group(&self.file, &self.path, STEADY)?, &*self.path);
        let missing: Vec<&str> = STEADY_ATTRS
            .into_iter()
            .filter(|a| !has_attr(g, a))
            .collect();
        if !missing.is_empty() {
            return Ok(StoredSteady::Incomplete { missing });
        }
        use steady_attr as a;
        let f64_attr = |name| read_num_attr::<f64>(g, path, name);
        Ok(StoredSteady::Complete(SteadyInfo {
            converged: read_num_attr::<u8>(g, path, a::CONVERGED)? == 1,
            residual: f64_attr(a::RESIDUAL)?,
            time: f64_attr(a::TIME)?,
            steps: read_num_attr(g, path, a::STEPS)?,
            wall_seconds: f64_attr(a::WALL_SECONDS)?,
            reason: read_str_attr(g, path, a::REASON)?,
            eye_r: f64_attr(a::EYE_R)?,
            eye_z: f64_attr(a::EYE_Z)?,
            omega: f64_attr(a::OMEGA)?,
            max_speed_ratio: f64_attr(a::MAX_SPEED_RATIO)?,
            formation_time: f64_attr(a::FORMATION_TIME)?,
            estimate: read_estimate(g, path)?,
            newton_finish: read_newton_finish(g, path)?,
            energy: read_energy(g, path)?,
            start: if has_attr(g, a::START) {
                Some(StartInfo {
                    kind: read_str_attr(g, path, a::START)?,
                    note: if has_attr(g, a::START_NOTE) {
                        read_str_attr(g, path, a::START_NOTE)?
                    } else {
                        String::new()
                    },
                })
            } else {
                None
            },
        }))
    }

    /// The last state stored in the file, for continuing a run.
    ///
    /// Uses `/steady` if it is present and complete (all datasets and all
    /// attributes; `time` comes from its `time` attribute). Otherwise uses the
    /// last complete snapshot (the last entry of `/snapshots/time`); a snapshot
    /// does not store the pressure or the face velocities, so `pressure`,
    /// `u_r_faces` (nz, nr+1) and `u_z_faces` (nz+1, nr) are then arrays of
    /// zeros that the caller should recompute. Fails, naming the file and what
    /// is missing, if the file holds neither.
    pub fn last_state(&self) -> Result<StoredState, OutputError> {
        let (path, nr, nz) = (&*self.path, self.nr, self.nz);
        let case_toml = self.case_toml()?;
        let grid = self.grid()?;
        let state = |fields, time| StoredState {
            fields,
            time,
            case_toml: case_toml.clone(),
            nr,
            nz,
            grid: grid.clone(),
        };

        let mut steady_problem = None;
        if self.file.link_exists(STEADY) {
            let steady = require_group(&self.file, path, STEADY)?;
            let missing = steady_missing(&steady);
            if missing.is_empty() {
                let shapes = steady_shapes(nz, nr);
                let mut arrays = Vec::with_capacity(STEADY_FIELDS.len());
                for (name, shape) in STEADY_FIELDS.into_iter().zip(shapes) {
                    arrays.push(read_2d(&steady, path, name, shape)?);
                }
                let time: f64 = read_num_attr(&steady, path, steady_attr::TIME)?;
                let mut it = arrays.into_iter();
                let mut next = || it.next().unwrap_or_default();
                let fields = FieldSet {
                    eta: next(),
                    temperature: next(),
                    pressure: next(),
                    u_r: next(),
                    u_z: next(),
                    u_r_faces: next(),
                    u_z_faces: next(),
                    knudsen: next(),
                };
                return Ok(state(fields, time));
            }
            steady_problem = Some(missing.join(", "));
        }

        let why_not_steady = match &steady_problem {
            Some(m) => format!("/{STEADY} is incomplete (missing {m})"),
            None => format!("no /{STEADY}"),
        };
        let times = self.snapshot_times()?;
        let (k, Some(&time)) = (times.len(), times.last()) else {
            return Err(invalid(
                path,
                format!("no state to continue from: {why_not_steady} and no snapshots"),
            ));
        };
        Ok(state(self.snapshot(k - 1)?, time))
    }

    /// The fields of snapshot `k` (0-based, below the length of [`Self::snapshot_times`]).
    /// A snapshot does not store the pressure or the face velocities: `pressure`,
    /// `u_r_faces` (nz, nr+1) and `u_z_faces` (nz+1, nr) are arrays of zeros.
    pub fn snapshot(&self, k: usize) -> Result<FieldSet, OutputError> {
        let (path, nr, nz) = (&*self.path, self.nr, self.nz);
        let snapshots = require_group(&self.file, path, SNAPSHOTS)?;
        let mut arrays = Vec::with_capacity(SNAPSHOT_FIELDS.len());
        for name in SNAPSHOT_FIELDS {
            let ds = require_dataset(&snapshots, path, name)?;
            let shape = dataset_shape(&ds, path, 3)?;
            if shape[0] <= k || shape[1] != nz || shape[2] != nr {
                return Err(invalid(
                    path,
                    format!(
                        "{} has shape {shape:?}, expected at least [{}, {nz}, {nr}]",
                        ds.name(),
                        k + 1
                    ),
                ));
            }
            let arr = ds
                .read_slice_2d::<f64, _>((k, .., ..))
                .ctx(path, || format!("reading snapshot {k} of {}", ds.name()))?;
            arrays.push(arr);
        }
        let mut it = arrays.into_iter();
        let mut next = || it.next().unwrap_or_default();
        Ok(FieldSet {
            eta: next(),
            temperature: next(),
            u_r: next(),
            u_z: next(),
            knudsen: next(),
            pressure: Array2::zeros((nz, nr)),
            u_r_faces: Array2::zeros((nz, nr + 1)),
            u_z_faces: Array2::zeros((nz + 1, nr)),
        })
    }
}

/// The last state stored in a file, for continuing a run: [`OutputFile::last_state`].
pub fn read_last_state(path: &Path) -> Result<StoredState, OutputError> {
    OutputFile::open(path)?.last_state()
}

/// The name of a case from its TOML text: the top-level `name`, or else the `name` of the
/// first table (in key order) that has one; `None` for text that is not TOML.
pub fn case_name(toml: &str) -> Option<String> {
    let table: toml::Table = toml.parse().ok()?;
    let text = |v: &toml::Value| match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    if let Some(name) = table.get("name") {
        return Some(text(name));
    }
    table
        .values()
        .filter_map(|v| v.as_table()?.get("name"))
        .map(text)
        .next()
}

/// A sweep summary read back (for `vibrobed plot`).
#[derive(Clone, Debug)]
pub struct StoredSummary {
    pub keys: Vec<String>,
    /// Per key, the values as strings.
    pub values: Vec<Vec<String>>,
    pub converged: Vec<bool>,
    pub omega: Vec<f64>,
    pub eye_r: Vec<f64>,
    pub eye_z: Vec<f64>,
    pub max_speed_ratio: Vec<f64>,
    /// Each point's output file, as written by the sweep.
    pub files: Vec<String>,
}

/// Whether an HDF5 file is a sweep summary.
pub fn is_summary(path: &Path) -> bool {
    File::open(path)
        .ok()
        .and_then(|f| read_str_attr(&f, path, names::KIND_ATTR).ok())
        .is_some_and(|k| k == names::KIND)
}

/// Read a `summary.h5` (its layout: [`crate::output::summary`]).
pub fn read_summary(path: &Path) -> Result<StoredSummary, OutputError> {
    let f = open_existing(path)?;
    let keys: Vec<String> = read_str_attr(&f, path, names::KEYS)?
        .lines()
        .map(str::to_string)
        .collect();
    let root = f.as_group().ctx(path, || "opening /".into())?;
    let strings = |group: &Group, name: &str| -> Result<Vec<String>, OutputError> {
        let v: Vec<VarLenUnicode> = read_1d(&require_dataset(group, path, name)?, path)?;
        Ok(v.iter().map(|s| s.as_str().to_string()).collect())
    };
    let numbers = |name| read_1d::<f64>(&require_dataset(&root, path, name)?, path);
    let values_group = require_group(&f, path, names::VALUES)?;
    let values = keys
        .iter()
        .map(|k| strings(&values_group, k))
        .collect::<Result<_, _>>()?;
    let converged: Vec<u8> = read_1d(&require_dataset(&root, path, names::CONVERGED)?, path)?;
    Ok(StoredSummary {
        files: strings(&root, names::FILE)?,
        max_speed_ratio: numbers(names::MAX_SPEED_RATIO)?,
        keys,
        values,
        converged: converged.iter().map(|&c| c == 1).collect(),
        omega: numbers(names::OMEGA)?,
        eye_r: numbers(names::EYE_R)?,
        eye_z: numbers(names::EYE_Z)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::testing::{
        NR, NZ, files_shared, meta, row, run_fields, steady_info, write_run,
    };
    use crate::output::writer::steady_arrays;
    use crate::output::{Writer, info};

    #[test]
    fn reads_back_what_was_written() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        write_run(&path);
        let m = meta(NR, NZ);
        let f = OutputFile::open(&path).unwrap();
        assert_eq!(f.path(), path);
        assert_eq!(f.dims(), (NR, NZ));
        assert_eq!(f.case_toml().unwrap(), m.case_toml);
        assert_eq!(f.case_name().unwrap().as_deref(), Some("test \"bed\""));
        assert_eq!(f.closure().unwrap(), "garzo-dufty");
        assert_eq!(f.version().unwrap(), "0.1.0");
        assert_eq!(f.format().unwrap().as_deref(), Some("4"));
        assert!(f.complete().unwrap());
        let grid = f.grid().unwrap();
        assert_eq!(
            (grid.r, grid.z, grid.r_faces, grid.z_faces),
            (m.r, m.z, m.r_faces, m.z_faces)
        );
        let s = f.series().unwrap();
        assert_eq!(s.rows(), 3);
        let names: Vec<&str> = SERIES_NAMES
            .into_iter()
            .chain(ENERGY_SERIES_NAMES)
            .collect();
        assert_eq!(
            s.lengths,
            names.into_iter().map(|n| (n, 3)).collect::<Vec<_>>()
        );
        let e = s.energy.as_ref().unwrap();
        for (i, r) in (0..3).map(|i| (i, row(i))) {
            let got = [
                s.time[i],
                s.residual[i],
                s.mass[i],
                s.mean_flow_energy[i],
                s.eye_r[i],
                s.eye_z[i],
                s.omega[i],
                s.eta_contrast[0][i],
                s.eta_contrast[1][i],
                s.eta_contrast[2][i],
            ];
            assert_eq!(got, r.values());
            let energy = [
                e.fluctuation_energy[i],
                e.fluctuation_energy_rate[i],
                e.base_input[i],
                e.wall_loss[i],
                e.collisional_dissipation[i],
                e.viscous_heating[i],
                e.pressure_work[i],
                e.advection[i],
                e.inertia_floor[i],
                e.imbalance[i],
            ];
            assert_eq!(energy, r.energy_values());
            assert_eq!(e.imbalance[i], 0.5);
        }
        assert_eq!(f.snapshot_times().unwrap(), [0.25, 0.75]);
        assert_eq!(f.steady().unwrap(), StoredSteady::Complete(steady_info()));

        let state = f.last_state().unwrap();
        assert_eq!((state.nr, state.nz), (NR, NZ));
        assert_eq!(state.time, 12.5);
        assert_eq!(state.case_toml, m.case_toml);
        let [_, _, steady] = run_fields();
        for (got, want) in steady_arrays(&state.fields)
            .into_iter()
            .zip(steady_arrays(&steady))
        {
            assert_eq!(got, want);
        }
    }

    #[test]
    fn foreign_files_give_errors_not_panics() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();

        let text = dir.path().join("notes.h5");
        std::fs::write(&text, "this is not HDF5\n").unwrap();
        let e1 = info(&text).unwrap_err();
        let e2 = read_last_state(&text).unwrap_err();
        for e in [&e1, &e2] {
            assert!(matches!(e, OutputError::Open { .. }), "{e:?}");
            assert!(e.to_string().contains("notes.h5"), "{e}");
        }
        assert!(!is_summary(&text));
        assert!(read_summary(&text).is_err());

        let missing = dir.path().join("missing.h5");
        let e = info(&missing).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("{} does not exist", missing.display())
        );

        // HDF5, but not ours.
        let foreign = dir.path().join("x.h5");
        {
            let f = File::create(&foreign).unwrap();
            f.new_dataset_builder()
                .with_data(&[1.0, 2.0][..])
                .create("data")
                .unwrap();
        }
        for e in [
            info(&foreign).unwrap_err(),
            read_last_state(&foreign).unwrap_err(),
        ] {
            assert_eq!(
                e.to_string(),
                format!(
                    "{} is not a vibrobed output file (no /grid)",
                    foreign.display()
                )
            );
        }
        let e = read_summary(&foreign).unwrap_err();
        assert!(e.to_string().contains("no root attribute `keys`"), "{e}");

        // Ours, damaged: /series/time removed, /grid/r made 2-D.
        let damaged = dir.path().join("damaged.h5");
        Writer::create(&damaged, false, &meta(NR, NZ))
            .unwrap()
            .finish()
            .unwrap();
        {
            let f = File::open_rw(&damaged).unwrap();
            f.unlink("series/time").unwrap();
        }
        let e = info(&damaged).unwrap_err();
        assert!(e.to_string().contains("no /series/time"), "{e}");
        {
            let f = File::open_rw(&damaged).unwrap();
            f.unlink("grid/r").unwrap();
            f.new_dataset_builder()
                .with_data(&Array2::<f64>::zeros((2, 2)))
                .create("grid/r")
                .unwrap();
        }
        for e in [
            info(&damaged).unwrap_err(),
            read_last_state(&damaged).unwrap_err(),
        ] {
            assert!(e.to_string().contains("/grid/r has 2 dimensions"), "{e}");
        }
    }

    #[test]
    fn case_name_parsing() {
        assert_eq!(case_name("name = \"a\"\n").as_deref(), Some("a"));
        assert_eq!(
            case_name("x = 1\nname='lit \"q\"'\n").as_deref(),
            Some("lit \"q\"")
        );
        assert_eq!(
            case_name("[case]\nname = \"nested\"\n").as_deref(),
            Some("nested")
        );
        assert_eq!(
            case_name("[grid]\nname = \"g\"\n").as_deref(),
            Some("g"),
            "falls back to a table's name"
        );
        assert_eq!(case_name("names = 1\nnr = 3\n"), None);
        assert_eq!(case_name("name = bare # not TOML\n"), None);
    }
}
