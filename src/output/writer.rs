//! The incremental [`Writer`] of a run file (layout and crash safety: [`crate::output`]).

use std::path::{Path, PathBuf};

use hdf5::{Dataset, File};
use ndarray::Array2;

use super::h5::{check_shape, varlen, write_scalar_attr, write_string_attr};
use super::layout::{
    self, ESTIMATE_ATTRS, FORMAT_VERSION, GRID, GRID_R, GRID_R_FACES, GRID_Z, GRID_Z_FACES, Meta,
    N_SERIES, N_SNAPSHOT, SERIES, SERIES_CHUNK, SERIES_NAMES, SNAPSHOT_FIELDS, SNAPSHOT_TIME_CHUNK,
    SNAPSHOTS, STEADY, STEADY_ATTRS, STEADY_FIELDS, SeriesRow, SteadyInfo, TIME, root, steady_attr,
    steady_shapes,
};
use super::{Context, OutputError, invalid, not_vibrobed, xdmf};
use crate::diagnostics::FieldSet;

/// Incremental writer of one output file (see the module documentation of
/// [`crate::output`]).
pub struct Writer {
    path: PathBuf,
    file: File,
    nr: usize,
    nz: usize,
    series: [Dataset; N_SERIES],
    n_series: usize,
    snapshot_time: Dataset,
    snapshot_fields: [Dataset; N_SNAPSHOT],
    /// Times of the snapshots written so far: their number, and the XDMF index.
    snapshot_times: Vec<f64>,
    /// Whether /steady has been written (for the XDMF index).
    has_steady: bool,
}

fn set_complete(file: &File, path: &Path, value: u8) -> Result<(), OutputError> {
    file.attr(root::COMPLETE)
        .and_then(|a| a.write_scalar(&value))
        .ctx(path, || {
            format!("setting attribute {} = {value}", root::COMPLETE)
        })
}

/// Refuses a path that [`Writer::create`] cannot or may not create, naming what is wrong.
fn check_new_path(path: &Path, force: bool) -> Result<(), OutputError> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match std::fs::metadata(parent) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(OutputError::NotADirectory {
                path: path.to_path_buf(),
                dir: parent.to_path_buf(),
            });
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(OutputError::MissingDirectory {
                path: path.to_path_buf(),
                dir: parent.to_path_buf(),
            });
        }
        Err(source) => {
            return Err(OutputError::Io {
                path: path.to_path_buf(),
                context: format!("cannot inspect directory {}", parent.display()),
                source,
            });
        }
    }
    if let Ok(m) = std::fs::metadata(path) {
        if m.is_dir() {
            return Err(OutputError::IsADirectory {
                path: path.to_path_buf(),
            });
        }
        if !force {
            return Err(OutputError::Exists {
                path: path.to_path_buf(),
            });
        }
    }
    Ok(())
}

impl Writer {
    /// Creates the file. Refuses an existing path unless `force`; the parent
    /// directory must exist (error otherwise, naming it). Writes the root
    /// attributes (`complete = 0`) and `/grid`, creates the empty extendable
    /// datasets, and flushes.
    pub fn create(path: &Path, force: bool, meta: &Meta) -> Result<Writer, OutputError> {
        let nr = meta.r.len();
        let nz = meta.z.len();
        if nr == 0 || nz == 0 {
            return Err(invalid(
                path,
                format!("empty grid (nr = {nr}, nz = {nz}); nothing to write"),
            ));
        }
        for (name, faces, cells, n) in [
            (GRID_R_FACES, &meta.r_faces, nr, "nr"),
            (GRID_Z_FACES, &meta.z_faces, nz, "nz"),
        ] {
            if faces.len() != cells + 1 {
                return Err(invalid(
                    path,
                    format!(
                        "{name} has {} entries, expected {n} + 1 = {}",
                        faces.len(),
                        cells + 1
                    ),
                ));
            }
        }
        // Validate the strings before touching the file system.
        let strings = [
            (root::CASE, &meta.case_toml),
            (root::VERSION, &meta.version),
            (root::CLOSURE, &meta.closure),
        ];
        for (what, s) in strings {
            varlen(path, what, s)?;
        }
        check_new_path(path, force)?;

        let file = if force {
            File::create(path)
        } else {
            File::create_excl(path)
        }
        .ctx(path, || "creating the file".into())?;

        for (name, s) in strings {
            write_string_attr(&file, path, name, s)?;
        }
        write_string_attr(&file, path, root::FORMAT, FORMAT_VERSION)?;
        write_scalar_attr(&file, path, root::COMPLETE, &0u8)?;

        let grid = file
            .create_group(GRID)
            .ctx(path, || format!("creating /{GRID}"))?;
        for (name, data) in [
            (GRID_R, &meta.r),
            (GRID_Z, &meta.z),
            (GRID_R_FACES, &meta.r_faces),
            (GRID_Z_FACES, &meta.z_faces),
        ] {
            grid.new_dataset_builder()
                .with_data(data.as_slice())
                .create(name)
                .ctx(path, || format!("writing /{GRID}/{name}"))?;
        }

        let series_group = file
            .create_group(SERIES)
            .ctx(path, || format!("creating /{SERIES}"))?;
        // extendable along the first axis, NaN where a crash left a hole
        let extendable = |group: &hdf5::Group, name: &str, chunk: &[usize], rest: &[usize]| {
            let shape: Vec<hdf5::Extent> = std::iter::once(hdf5::Extent::resizable(0))
                .chain(rest.iter().map(|&n| n.into()))
                .collect();
            group
                .new_dataset::<f64>()
                .chunk(chunk)
                .fill_value(f64::NAN)
                .shape(shape)
                .create(name)
                .ctx(path, || format!("creating {}/{name}", group.name()))
        };
        let series: Vec<Dataset> = SERIES_NAMES
            .iter()
            .map(|name| extendable(&series_group, name, &[SERIES_CHUNK], &[]))
            .collect::<Result<_, _>>()?;
        let snapshots = file
            .create_group(SNAPSHOTS)
            .ctx(path, || format!("creating /{SNAPSHOTS}"))?;
        let snapshot_time = extendable(&snapshots, TIME, &[SNAPSHOT_TIME_CHUNK], &[])?;
        let snapshot_fields: Vec<Dataset> = SNAPSHOT_FIELDS
            .iter()
            .map(|name| extendable(&snapshots, name, &[1, nz, nr], &[nz, nr]))
            .collect::<Result<_, _>>()?;

        let writer = Writer {
            path: path.to_path_buf(),
            file,
            nr,
            nz,
            series: series
                .try_into()
                .expect("one dataset per series name was created"),
            n_series: 0,
            snapshot_time,
            snapshot_fields: snapshot_fields
                .try_into()
                .expect("one dataset per snapshot field was created"),
            snapshot_times: Vec::new(),
            has_steady: false,
        };
        writer.flush()?;
        Ok(writer)
    }

    /// Reopens an existing output file to continue its run (`vibrobed run --resume`):
    /// series and snapshots are appended after the rows already there, `complete` is set
    /// back to 0 until [`Writer::finish`].
    pub fn open_append(path: &Path) -> Result<Writer, OutputError> {
        if !path.is_file() {
            return Err(OutputError::NotFound {
                path: path.to_path_buf(),
            });
        }
        let file = File::open_rw(path).ctx(path, || "opening for appending".into())?;
        let grid = file
            .group(GRID)
            .map_err(|_| not_vibrobed(path, format!("no /{GRID}")))?;
        let len = |name: &str| -> Result<usize, OutputError> {
            Ok(grid
                .dataset(name)
                .map_err(|_| not_vibrobed(path, format!("no /{GRID}/{name}")))?
                .shape()
                .first()
                .copied()
                .unwrap_or(0))
        };
        let (nr, nz) = (len(GRID_R)?, len(GRID_Z)?);
        let open = |group: &str, name: &str| -> Result<Dataset, OutputError> {
            file.dataset(&format!("{group}/{name}"))
                .map_err(|_| not_vibrobed(path, format!("no /{group}/{name}")))
        };
        let series: [Dataset; N_SERIES] = SERIES_NAMES
            .iter()
            .map(|name| open(SERIES, name))
            .collect::<Result<Vec<_>, _>>()?
            .try_into()
            .expect("one dataset per series name");
        // a kill during an append can leave one dataset a row longer: keep the common rows
        let n_series = series.iter().map(|d| d.shape()[0]).min().unwrap_or(0);
        let snapshot_time = open(SNAPSHOTS, TIME)?;
        let snapshot_times: Vec<f64> = snapshot_time
            .read_raw()
            .ctx(path, || format!("reading /{SNAPSHOTS}/{TIME}"))?;
        let has_steady = file.group(STEADY).is_ok();
        let snapshot_fields: [Dataset; N_SNAPSHOT] = SNAPSHOT_FIELDS
            .iter()
            .map(|name| open(SNAPSHOTS, name))
            .collect::<Result<Vec<_>, _>>()?
            .try_into()
            .expect("one dataset per snapshot field");
        let w = Writer {
            path: path.to_path_buf(),
            file,
            nr,
            nz,
            series,
            n_series,
            snapshot_time,
            snapshot_fields,
            snapshot_times,
            has_steady,
        };
        set_complete(&w.file, path, 0)?;
        w.flush()?;
        Ok(w)
    }

    fn flush(&self) -> Result<(), OutputError> {
        self.file
            .flush()
            .ctx(&self.path, || "flushing the file".into())
    }

    /// Appends one row to every `/series` dataset and flushes the file.
    pub fn append_series(&mut self, row: &SeriesRow) -> Result<(), OutputError> {
        let i = self.n_series;
        // Resize all first so the lengths stay equal; if a write fails the
        // next append resizes to the same length and overwrites this row.
        for (ds, name) in self.series.iter().zip(SERIES_NAMES) {
            ds.resize(i + 1)
                .ctx(&self.path, || format!("extending /{SERIES}/{name}"))?;
        }
        for ((ds, name), v) in self.series.iter().zip(SERIES_NAMES).zip(row.values()) {
            ds.write_slice(&[v][..], i..i + 1).ctx(&self.path, || {
                format!("writing row {i} of /{SERIES}/{name}")
            })?;
        }
        self.flush()?;
        self.n_series = i + 1;
        Ok(())
    }

    /// Appends one snapshot (time and eta, T, u_r, u_z) and flushes. The
    /// fields are written and flushed before `/snapshots/time` is extended.
    pub fn write_snapshot(&mut self, time: f64, fields: &FieldSet) -> Result<(), OutputError> {
        let shape = (self.nz, self.nr);
        let arrays = [
            &fields.eta,
            &fields.temperature,
            &fields.u_r,
            &fields.u_z,
            &fields.knudsen,
        ];
        for (arr, name) in arrays.iter().zip(SNAPSHOT_FIELDS) {
            check_shape(&self.path, &format!("snapshot field {name}"), arr, shape)?;
        }
        let k = self.snapshot_times.len();
        for ((ds, name), arr) in self.snapshot_fields.iter().zip(SNAPSHOT_FIELDS).zip(arrays) {
            ds.resize((k + 1, self.nz, self.nr))
                .ctx(&self.path, || format!("extending /{SNAPSHOTS}/{name}"))?;
            ds.write_slice(&arr.as_standard_layout(), (k, .., ..))
                .ctx(&self.path, || {
                    format!("writing snapshot {k} of /{SNAPSHOTS}/{name}")
                })?;
        }
        self.flush()?;
        self.snapshot_time
            .resize(k + 1)
            .ctx(&self.path, || format!("extending /{SNAPSHOTS}/{TIME}"))?;
        self.snapshot_time
            .write_slice(&[time][..], k..k + 1)
            .ctx(&self.path, || {
                format!("writing entry {k} of /{SNAPSHOTS}/{TIME}")
            })?;
        self.flush()?;
        self.snapshot_times.push(time);
        self.write_xdmf()
    }

    /// Path of the XDMF index beside the HDF5 file.
    pub fn xdmf_path(&self) -> PathBuf {
        xdmf::path_of(&self.path)
    }

    /// Rewrites the XDMF index ([`xdmf`]) of the snapshots and `/steady` written so far.
    fn write_xdmf(&self) -> Result<(), OutputError> {
        let index = xdmf::Index {
            nr: self.nr,
            nz: self.nz,
            snapshot_times: &self.snapshot_times,
            has_steady: self.has_steady,
        };
        xdmf::write(&self.path, &index)
    }

    /// Writes (or overwrites, if called twice) the `/steady` group and its
    /// attributes, then flushes.
    pub fn write_steady(
        &mut self,
        fields: &FieldSet,
        info: &SteadyInfo,
    ) -> Result<(), OutputError> {
        let (nz, nr) = (self.nz, self.nr);
        let arrays = steady_arrays(fields);
        let shapes = steady_shapes(nz, nr);
        for ((arr, name), shape) in arrays.iter().zip(STEADY_FIELDS).zip(shapes) {
            check_shape(&self.path, &format!("steady field {name}"), arr, shape)?;
        }
        let path = self.path.as_path();
        let reason = varlen(path, "steady reason", &info.reason)?;

        let group = if self.file.link_exists(STEADY) {
            let g = self
                .file
                .group(STEADY)
                .ctx(path, || format!("opening /{STEADY}"))?;
            // Mark /steady incomplete while it is being overwritten.
            let present = g
                .attr_names()
                .ctx(path, || format!("listing /{STEADY} attributes"))?;
            for name in STEADY_ATTRS {
                if present.iter().any(|n| n == name) {
                    g.delete_attr(name)
                        .ctx(path, || format!("removing /{STEADY} attribute {name}"))?;
                }
            }
            self.flush()?;
            g
        } else {
            self.file
                .create_group(STEADY)
                .ctx(path, || format!("creating /{STEADY}"))?
        };

        for (arr, name) in arrays.iter().zip(STEADY_FIELDS) {
            let view = arr.as_standard_layout();
            let existing = if group.link_exists(name) {
                let ds = group
                    .dataset(name)
                    .ctx(path, || format!("opening /{STEADY}/{name}"))?;
                if ds.shape() == [arr.nrows(), arr.ncols()] {
                    Some(ds)
                } else {
                    group
                        .unlink(name)
                        .ctx(path, || format!("removing /{STEADY}/{name}"))?;
                    None
                }
            } else {
                None
            };
            match existing {
                Some(ds) => ds.write(&view),
                None => group
                    .new_dataset_builder()
                    .with_data(&view)
                    .create(name)
                    .map(|_| ()),
            }
            .ctx(path, || format!("writing /{STEADY}/{name}"))?;
        }

        use steady_attr as a;
        write_scalar_attr(&group, path, a::CONVERGED, &u8::from(info.converged))?;
        write_scalar_attr(&group, path, a::RESIDUAL, &info.residual)?;
        write_scalar_attr(&group, path, a::TIME, &info.time)?;
        write_scalar_attr(&group, path, a::STEPS, &info.steps)?;
        write_scalar_attr(&group, path, a::WALL_SECONDS, &info.wall_seconds)?;
        write_scalar_attr(&group, path, a::EYE_R, &info.eye_r)?;
        write_scalar_attr(&group, path, a::EYE_Z, &info.eye_z)?;
        write_scalar_attr(&group, path, a::OMEGA, &info.omega)?;
        write_scalar_attr(&group, path, a::MAX_SPEED_RATIO, &info.max_speed_ratio)?;
        write_scalar_attr(&group, path, a::FORMATION_TIME, &info.formation_time)?;
        if let Some(e) = &info.estimate {
            let coarse = format!("{}x{}", e.coarse.0, e.coarse.1);
            write_string_attr(&group, path, a::ESTIMATE_COARSE_GRID, &coarse)?;
            for (name, v) in ESTIMATE_ATTRS.into_iter().zip(layout::estimate_values(e)) {
                write_scalar_attr(&group, path, name, &v)?;
            }
        }
        // Last: its presence marks /steady as complete.
        write_scalar_attr(&group, path, a::REASON, &reason)?;
        self.flush()?;
        self.has_steady = true;
        self.write_xdmf()
    }

    /// Sets the root attribute `complete = 1`, flushes and closes the file.
    pub fn finish(self) -> Result<(), OutputError> {
        let Writer {
            path,
            file,
            series,
            snapshot_time,
            snapshot_fields,
            ..
        } = self;
        drop(series);
        drop(snapshot_time);
        drop(snapshot_fields);
        set_complete(&file, &path, 1)?;
        file.flush().ctx(&path, || "flushing the file".into())?;
        file.close().ctx(&path, || "closing the file".into())
    }

    /// The rows written so far of the series `name` (e.g. `"omega"`), earlier runs' rows
    /// included when the file was reopened by [`Writer::open_append`].
    pub fn read_series(&self, name: &str) -> Result<Vec<f64>, OutputError> {
        let k = SERIES_NAMES
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| invalid(&self.path, format!("no series named {name}")))?;
        self.series[k]
            .read_slice_1d::<f64, _>(0..self.n_series)
            .map(|a| a.to_vec())
            .ctx(&self.path, || format!("reading /{SERIES}/{name}"))
    }

    /// Time of the first snapshot (the run's initial state), if one was written.
    pub fn first_snapshot_time(&self) -> Option<f64> {
        self.snapshot_times.first().copied()
    }

    /// The path of the file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The fields of `/steady`, in the order of [`STEADY_FIELDS`].
pub(super) fn steady_arrays(fields: &FieldSet) -> [&Array2<f64>; 8] {
    [
        &fields.eta,
        &fields.temperature,
        &fields.pressure,
        &fields.u_r,
        &fields.u_z,
        &fields.u_r_faces,
        &fields.u_z_faces,
        &fields.knudsen,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::testing::{NR, NZ, fields, files_shared, meta, row, steady_info, write_run};
    use crate::output::{info, read_last_state};

    fn series_len(path: &Path) -> usize {
        let file = File::open(path).unwrap();
        file.dataset("series/time").unwrap().shape()[0]
    }

    #[test]
    fn write_steady_twice_overwrites() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
        assert_eq!(w.path(), path);
        w.write_steady(&fields(NR, NZ, 1.0), &steady_info())
            .unwrap();
        let second = fields(NR, NZ, 2.0);
        let failed = SteadyInfo {
            converged: false,
            residual: 0.5,
            time: 3.0,
            steps: 7,
            wall_seconds: 0.5,
            eye_r: 0.0,
            eye_z: 0.0,
            omega: 0.0,
            max_speed_ratio: 0.0,
            formation_time: -1.0,
            reason: "solver diverged: NaN in T".into(),
            estimate: None,
        };
        w.write_steady(&second, &failed).unwrap();
        w.finish().unwrap();

        let state = read_last_state(&path).unwrap();
        assert_eq!(state.time, 3.0);
        assert_eq!(state.fields.pressure, second.pressure);
        assert_eq!(state.fields.u_z_faces, second.u_z_faces);
        let text = info(&path).unwrap();
        assert!(text.contains("converged:    0 (no)"), "{text}");
        assert!(text.contains("solver diverged: NaN in T"), "{text}");
    }

    #[test]
    fn refuses_to_overwrite_without_force() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
        w.append_series(&row(0)).unwrap();
        w.finish().unwrap();

        let err = Writer::create(&path, false, &meta(NR, NZ)).err().unwrap();
        assert!(matches!(err, OutputError::Exists { .. }), "{err:?}");
        let msg = err.to_string();
        assert_eq!(
            msg,
            format!(
                "output file {} exists; pass --force to overwrite it",
                path.display()
            )
        );
        // The refused attempt left the file alone.
        assert_eq!(series_len(&path), 1);

        let w = Writer::create(&path, true, &meta(NR, NZ)).unwrap();
        w.finish().unwrap();
        assert_eq!(series_len(&path), 0);
    }

    #[test]
    fn missing_parent_directory_is_a_clear_error() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let parent = dir.path().join("output");
        let path = parent.join("x.h5");
        let err = Writer::create(&path, false, &meta(NR, NZ)).err().unwrap();
        assert!(
            matches!(err, OutputError::MissingDirectory { .. }),
            "{err:?}"
        );
        assert_eq!(
            err.to_string(),
            format!(
                "cannot create {}: directory {} does not exist",
                path.display(),
                parent.display()
            )
        );
        assert!(!parent.exists());
    }

    #[test]
    fn wrong_shapes_are_errors() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");

        let mut bad = meta(NR, NZ);
        bad.r_faces.pop();
        let e = Writer::create(&path, false, &bad).err().unwrap();
        assert_eq!(
            e.to_string(),
            format!(
                "{}: r_faces has 4 entries, expected nr + 1 = 5",
                path.display()
            )
        );
        let mut bad = meta(NR, NZ);
        bad.z_faces.push(9.0);
        let e = Writer::create(&path, false, &bad).err().unwrap();
        assert!(
            e.to_string()
                .contains("z_faces has 5 entries, expected nz + 1 = 4"),
            "{e}"
        );
        assert!(!path.exists());

        let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
        let mut f = fields(NR, NZ, 0.0);
        f.temperature = Array2::zeros((NR, NZ));
        let e = w.write_snapshot(1.0, &f).unwrap_err();
        assert!(
            e.to_string()
                .contains("snapshot field T has shape (4, 3), expected (3, 4)"),
            "{e}"
        );
        let mut f = fields(NR, NZ, 0.0);
        f.u_r_faces = Array2::zeros((NZ, NR));
        let e = w.write_steady(&f, &steady_info()).unwrap_err();
        assert!(e.to_string().contains("steady field u_r_faces"), "{e}");
        // Nothing was written by the failed calls.
        let f = fields(NR, NZ, 0.0);
        w.write_snapshot(1.0, &f).unwrap();
        w.finish().unwrap();
        let file = File::open(&path).unwrap();
        assert_eq!(file.dataset("snapshots/eta").unwrap().shape(), [1, NZ, NR]);
        assert!(!file.link_exists("steady"));
    }

    #[test]
    fn transposed_input_is_written_in_z_r_order() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
        let mut f = fields(NR, NZ, 0.0);
        // Same logical (nz, nr) array, but stored column-major.
        let eta = f.eta.clone();
        f.eta = eta.t().as_standard_layout().into_owned().reversed_axes();
        assert!(!f.eta.is_standard_layout());
        w.write_snapshot(1.0, &f).unwrap();
        drop(w);
        assert_eq!(read_last_state(&path).unwrap().fields.eta, eta);
    }

    #[test]
    fn reopened_file_appends_after_its_rows() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        write_run(&path);
        let mut w = Writer::open_append(&path).unwrap();
        assert_eq!(w.read_series("time").unwrap(), [0.0, 0.5, 1.0]);
        assert_eq!(w.first_snapshot_time(), Some(0.25));
        w.append_series(&row(3)).unwrap();
        w.write_snapshot(2.0, &fields(NR, NZ, 0.0)).unwrap();
        assert_eq!(w.read_series("omega").unwrap(), [0.0, 0.01, 0.02, 0.03]);
        assert!(w.read_series("nonsense").is_err());
        drop(w);
        let text = info(&path).unwrap();
        assert!(text.contains("complete:    no"), "{text}");
        assert!(text.contains("snapshots:   3, t = 0.25 .. 2"), "{text}");
        let xdmf = std::fs::read_to_string(dir.path().join("run.xdmf")).unwrap();
        assert!(xdmf.contains("snapshot 2") && xdmf.contains("\"steady\""));
    }
}
