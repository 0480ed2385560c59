//! HDF5 output of a run: one file per run, written incrementally and flushed
//! after every write so that a killed run leaves a readable file.
//!
//! # File layout (format version [`FORMAT_VERSION`])
//!
//! All arrays are `f64`, dimensionless, and 2-D fields are indexed `[z, r]`
//! (`nz = /grid/z` length, `nr = /grid/r` length).
//!
//! Root attributes:
//! - `case` (string): the resolved case, as TOML text;
//! - `version` (string): the program version that wrote the file;
//! - `closure` (string): the constitutive closure used;
//! - `format` (string): the layout version, [`FORMAT_VERSION`];
//! - `complete` (`u8`): `0` while the run is going, set to `1` by
//!   [`Writer::finish`]. A file with `complete = 0` whose writer is gone was
//!   killed or crashed; everything flushed before that point is still readable.
//!
//! Groups and datasets:
//! - `/grid/r` (nr), `/grid/z` (nz): cell centres; `/grid/r_faces` (nr+1),
//!   `/grid/z_faces` (nz+1): cell faces.
//! - `/series/time`, `/series/residual`, `/series/mass`,
//!   `/series/mean_flow_energy`, `/series/eye_r`, `/series/eye_z`,
//!   `/series/omega`, `/series/eta_contrast_z1`, `_z3`, `_z5` (eta_wall - eta_axis
//!   at z* = 1, 3, 5): 1-D, chunked, unlimited maximum length, one
//!   value per row appended by [`Writer::append_series`]. All of them always
//!   have the same length: every dataset is resized before any is written.
//!   Their fill value is NaN, so a row cut short by a crash shows as NaN
//!   rather than as a plausible zero.
//! - `/snapshots/time` (k) and `/snapshots/eta`, `/snapshots/T`,
//!   `/snapshots/u_r`, `/snapshots/u_z`, `/snapshots/Kn` (local Knudsen number) (k, nz, nr): chunked one snapshot per
//!   chunk, unlimited along k. [`Writer::write_snapshot`] writes (and
//!   flushes) the fields first and extends `/snapshots/time` last, so
//!   **the length of `/snapshots/time` is the number of complete snapshots**:
//!   a field dataset may be one entry longer after a crash, and a reader
//!   must trust `/snapshots/time`, never the field datasets' length.
//! - `/steady/eta`, `/steady/T`, `/steady/P`, `/steady/u_r`, `/steady/u_z`,
//!   `/steady/Kn` (nz, nr), `/steady/u_r_faces` (nz, nr+1), `/steady/u_z_faces` (nz+1, nr):
//!   the final state, written by [`Writer::write_steady`], with attributes
//!   `converged` (`u8`, 1 or 0), `residual` (f64), `time` (f64), `steps`
//!   (`u64`), `wall_seconds` (f64), `eye_r`, `eye_z`, `omega` (f64: the roll's
//!   eye and angular velocity there), `max_speed_ratio` (max |u| / sqrt(T)),
//!   `formation_time` (how long after the initial state Omega* first reached 90%
//!   of its steady value; -1 when there is no roll or the run did not converge),
//!   with `run.error_estimate` also `estimate_coarse_grid` (string, e.g. `"5x18"`),
//!   `eye_r_extrapolated`, `eye_z_extrapolated`, `omega_extrapolated`,
//!   `eye_r_error`, `eye_z_error`, `omega_error` (f64: Richardson values and
//!   estimated absolute errors, see [`Estimate`](crate::studies::estimate::Estimate)), and last `reason` (string: why
//!   the run stopped, `"steady state reached"` or the failure). The attributes are written
//!   after the datasets (and removed before an existing `/steady` is
//!   overwritten), so `/steady` is complete only when all its attributes are
//!   present; [`read_last_state`] ignores an incomplete `/steady`.
//!
//! # Crash safety
//!
//! Every public write method ends with `H5Fflush`. A process killed between
//! two writes (even with SIGKILL) leaves a file holding every row and snapshot
//! written before. The file uses the default (earliest) HDF5 format, which
//! has no "file is open" superblock flag, so such a file reopens without
//! `h5clear`. A kill *during* a flush can in principle still damage the
//! file: plain HDF5 (without SWMR) does not order its metadata writes.
//!
//! HDF5 1.10+ locks files: while a run is writing, other processes cannot
//! open its file unless they set `HDF5_USE_FILE_LOCKING=FALSE`. HDF5 opens
//! files without `O_CLOEXEC`, so a child process spawned while a file is open
//! inherits it, and its lock, for the child's lifetime.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use hdf5::types::{VarLenAscii, VarLenUnicode};
use hdf5::{Dataset, File, Group, H5Type, Location};
use ndarray::Array2;

use crate::diagnostics::FieldSet;
use crate::studies::estimate::Estimate;

/// Version of the file layout described in the module documentation.
pub const FORMAT_VERSION: &str = "2";

/// The `reason` of a run that reached steady state.
pub const STEADY_REACHED: &str = "steady state reached";

/// Why a run stopped, as `/steady`'s `reason`, the sweep summary and the run's last lines
/// say it: [`STEADY_REACHED`], or the failure.
pub fn reason(failure: Option<&impl std::fmt::Display>) -> String {
    match failure {
        None => STEADY_REACHED.to_string(),
        Some(f) => f.to_string(),
    }
}

/// Number of `/series` datasets.
const N_SERIES: usize = 10;
const SERIES: [&str; N_SERIES] = [
    "time",
    "residual",
    "mass",
    "mean_flow_energy",
    "eye_r",
    "eye_z",
    "omega",
    "eta_contrast_z1",
    "eta_contrast_z3",
    "eta_contrast_z5",
];
/// Number of `/snapshots` fields.
const N_SNAPSHOT: usize = 5;
const SNAPSHOT_FIELDS: [&str; N_SNAPSHOT] = ["eta", "T", "u_r", "u_z", "Kn"];
const STEADY_FIELDS: [&str; 8] = [
    "eta",
    "T",
    "P",
    "u_r",
    "u_z",
    "u_r_faces",
    "u_z_faces",
    "Kn",
];
const STEADY_ATTRS: [&str; 11] = [
    "converged",
    "residual",
    "time",
    "steps",
    "wall_seconds",
    "eye_r",
    "eye_z",
    "omega",
    "max_speed_ratio",
    "formation_time",
    "reason",
];
/// Rows per chunk of the `/series` datasets (4 KiB chunks).
const SERIES_CHUNK: usize = 512;
/// Entries per chunk of `/snapshots/time`.
const SNAPSHOT_TIME_CHUNK: usize = 64;

/// Errors of reading or writing an output file. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output file exists and overwriting was not requested.
    #[error("output file {} exists; pass --force to overwrite it", .path.display())]
    Exists { path: PathBuf },
    /// The directory the file should be created in does not exist.
    #[error("cannot create {}: directory {} does not exist", .path.display(), .dir.display())]
    MissingDirectory { path: PathBuf, dir: PathBuf },
    /// The file's parent path exists but is not a directory.
    #[error("cannot create {}: {} is not a directory", .path.display(), .dir.display())]
    NotADirectory { path: PathBuf, dir: PathBuf },
    /// The output path is a directory.
    #[error("cannot create {}: it is a directory", .path.display())]
    IsADirectory { path: PathBuf },
    /// The file to read does not exist.
    #[error("{} does not exist", .path.display())]
    NotFound { path: PathBuf },
    /// HDF5 could not open the file (not HDF5, truncated, or locked).
    #[error("cannot open {} as an HDF5 file: {source}{hint}", .path.display())]
    Open {
        path: PathBuf,
        #[source]
        source: hdf5::Error,
        /// Extra advice (empty, or starting with "; ").
        hint: String,
    },
    /// The file is HDF5 but lacks part of the layout.
    #[error("{} is not a vibrobed output file ({what})", .path.display())]
    NotVibrobed { path: PathBuf, what: String },
    /// Inconsistent or invalid data (array shapes, metadata, file contents).
    #[error("{}: {what}", .path.display())]
    Invalid { path: PathBuf, what: String },
    /// An HDF5 call failed.
    #[error("{}: {context}: {source}", .path.display())]
    Hdf5 {
        path: PathBuf,
        context: String,
        #[source]
        source: hdf5::Error,
    },
    /// A file-system call failed.
    #[error("{}: {context}: {source}", .path.display())]
    Io {
        path: PathBuf,
        context: String,
        #[source]
        source: std::io::Error,
    },
}

/// Run metadata written once, when the file is created.
#[derive(Clone, Debug)]
pub struct Meta {
    /// The resolved case as TOML text.
    pub case_toml: String,
    /// Program version.
    pub version: String,
    /// Name of the closure.
    pub closure: String,
    /// Radial cell centres (nr).
    pub r: Vec<f64>,
    /// Vertical cell centres (nz).
    pub z: Vec<f64>,
    /// Radial faces (nr+1).
    pub r_faces: Vec<f64>,
    /// Vertical faces (nz+1).
    pub z_faces: Vec<f64>,
}

/// One row of the `/series` datasets.
#[derive(Clone, Copy, Debug)]
pub struct SeriesRow {
    pub time: f64,
    pub residual: f64,
    pub mass: f64,
    pub mean_flow_energy: f64,
    /// Roll eye position (r*, z*) and angular velocity Omega* there (NaN-free: 0 at rest).
    pub eye_r: f64,
    pub eye_z: f64,
    pub omega: f64,
    /// eta_wall - eta_axis at z* = 1, 3, 5 ([`crate::diagnostics::CONTRAST_HEIGHTS`]).
    pub eta_contrast: [f64; 3],
}

/// How a run ended; stored as attributes of `/steady`.
#[derive(Clone, Debug)]
pub struct SteadyInfo {
    pub converged: bool,
    pub residual: f64,
    pub time: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    /// Roll eye (r*, z*) and angular velocity Omega* at it.
    pub eye_r: f64,
    pub eye_z: f64,
    pub omega: f64,
    /// max |u| / sqrt(T) of the final state.
    pub max_speed_ratio: f64,
    /// When Omega* first reached 90% of its steady value, or -1 (no roll, or not
    /// converged).
    pub formation_time: f64,
    /// Why the run stopped: "steady state reached", or the failure.
    pub reason: String,
    /// The grid-error estimate (`run.error_estimate`), when one was made.
    pub estimate: Option<Estimate>,
}

/// Incremental writer of one output file (see the module documentation).
pub struct Writer {
    path: PathBuf,
    file: File,
    nr: usize,
    nz: usize,
    series: [Dataset; N_SERIES],
    n_series: usize,
    snapshot_time: Dataset,
    snapshot_fields: [Dataset; N_SNAPSHOT],
    n_snapshots: usize,
    /// Times of the snapshots written so far (for the XDMF index).
    snapshot_times: Vec<f64>,
    /// Whether /steady has been written (for the XDMF index).
    has_steady: bool,
}

/// Attaches the file path and a description to HDF5 errors.
trait Context<T> {
    fn ctx(self, path: &Path, context: impl FnOnce() -> String) -> Result<T, OutputError>;
}

impl<T> Context<T> for hdf5::Result<T> {
    fn ctx(self, path: &Path, context: impl FnOnce() -> String) -> Result<T, OutputError> {
        self.map_err(|source| OutputError::Hdf5 {
            path: path.to_path_buf(),
            context: context(),
            source,
        })
    }
}

fn invalid(path: &Path, what: impl Into<String>) -> OutputError {
    OutputError::Invalid {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

fn not_vibrobed(path: &Path, what: impl Into<String>) -> OutputError {
    OutputError::NotVibrobed {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

fn check_shape(
    path: &Path,
    what: &str,
    arr: &Array2<f64>,
    expected: (usize, usize),
) -> Result<(), OutputError> {
    if arr.dim() == expected {
        Ok(())
    } else {
        Err(invalid(
            path,
            format!(
                "{what} has shape {:?}, expected {:?} from the grid (nz, nr)",
                arr.dim(),
                expected
            ),
        ))
    }
}

fn varlen(path: &Path, what: &str, s: &str) -> Result<VarLenUnicode, OutputError> {
    VarLenUnicode::from_str(s)
        .map_err(|e| invalid(path, format!("{what} cannot be stored as a string: {e}")))
}

fn write_scalar_attr<T: H5Type>(
    loc: &Location,
    path: &Path,
    name: &str,
    value: &T,
) -> Result<(), OutputError> {
    if loc
        .attr_names()
        .ctx(path, || "listing attributes".into())?
        .iter()
        .any(|n| n == name)
    {
        loc.delete_attr(name)
            .ctx(path, || format!("removing attribute {name}"))?;
    }
    loc.new_attr::<T>()
        .shape(())
        .create(name)
        .and_then(|a| a.write_scalar(value))
        .ctx(path, || format!("writing attribute {name}"))
}

fn write_string_attr(
    loc: &Location,
    path: &Path,
    name: &str,
    value: &str,
) -> Result<(), OutputError> {
    let v = varlen(path, &format!("attribute {name}"), value)?;
    write_scalar_attr(loc, path, name, &v)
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
        if meta.r_faces.len() != nr + 1 {
            return Err(invalid(
                path,
                format!(
                    "r_faces has {} entries, expected nr + 1 = {}",
                    meta.r_faces.len(),
                    nr + 1
                ),
            ));
        }
        if meta.z_faces.len() != nz + 1 {
            return Err(invalid(
                path,
                format!(
                    "z_faces has {} entries, expected nz + 1 = {}",
                    meta.z_faces.len(),
                    nz + 1
                ),
            ));
        }
        // Validate the strings before touching the file system.
        for (what, s) in [
            ("case", &meta.case_toml),
            ("version", &meta.version),
            ("closure", &meta.closure),
        ] {
            varlen(path, what, s)?;
        }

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

        let file = if force {
            File::create(path)
        } else {
            File::create_excl(path)
        }
        .ctx(path, || "creating the file".into())?;

        write_string_attr(&file, path, "case", &meta.case_toml)?;
        write_string_attr(&file, path, "version", &meta.version)?;
        write_string_attr(&file, path, "closure", &meta.closure)?;
        write_string_attr(&file, path, "format", FORMAT_VERSION)?;
        write_scalar_attr(&file, path, "complete", &0u8)?;

        let grid = file
            .create_group("grid")
            .ctx(path, || "creating /grid".into())?;
        for (name, data) in [
            ("r", &meta.r),
            ("z", &meta.z),
            ("r_faces", &meta.r_faces),
            ("z_faces", &meta.z_faces),
        ] {
            grid.new_dataset_builder()
                .with_data(data.as_slice())
                .create(name)
                .ctx(path, || format!("writing /grid/{name}"))?;
        }

        let series_group = file
            .create_group("series")
            .ctx(path, || "creating /series".into())?;
        let mut series = Vec::with_capacity(SERIES.len());
        for name in SERIES {
            let ds = series_group
                .new_dataset::<f64>()
                .chunk(SERIES_CHUNK)
                .fill_value(f64::NAN)
                .shape(0..)
                .create(name)
                .ctx(path, || format!("creating /series/{name}"))?;
            series.push(ds);
        }

        let snapshots = file
            .create_group("snapshots")
            .ctx(path, || "creating /snapshots".into())?;
        let snapshot_time = snapshots
            .new_dataset::<f64>()
            .chunk(SNAPSHOT_TIME_CHUNK)
            .fill_value(f64::NAN)
            .shape(0..)
            .create("time")
            .ctx(path, || "creating /snapshots/time".into())?;
        let mut snapshot_fields = Vec::with_capacity(SNAPSHOT_FIELDS.len());
        for name in SNAPSHOT_FIELDS {
            let ds = snapshots
                .new_dataset::<f64>()
                .chunk((1, nz, nr))
                .fill_value(f64::NAN)
                .shape((0.., nz, nr))
                .create(name)
                .ctx(path, || format!("creating /snapshots/{name}"))?;
            snapshot_fields.push(ds);
        }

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
            n_snapshots: 0,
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
            .group("grid")
            .map_err(|_| not_vibrobed(path, "no /grid"))?;
        let len = |name: &str| -> Result<usize, OutputError> {
            Ok(grid
                .dataset(name)
                .map_err(|_| not_vibrobed(path, format!("no /grid/{name}")))?
                .shape()
                .first()
                .copied()
                .unwrap_or(0))
        };
        let (nr, nz) = (len("r")?, len("z")?);
        let open = |group: &str, name: &str| -> Result<Dataset, OutputError> {
            file.dataset(&format!("{group}/{name}"))
                .map_err(|_| not_vibrobed(path, format!("no /{group}/{name}")))
        };
        let series: [Dataset; N_SERIES] = SERIES
            .iter()
            .map(|name| open("series", name))
            .collect::<Result<Vec<_>, _>>()?
            .try_into()
            .expect("one dataset per series name");
        // a kill during an append can leave one dataset a row longer: keep the common rows
        let n_series = series.iter().map(|d| d.shape()[0]).min().unwrap_or(0);
        let snapshot_time = open("snapshots", "time")?;
        let n_snapshots = snapshot_time.shape()[0];
        let snapshot_times: Vec<f64> = snapshot_time
            .read_raw()
            .ctx(path, || "reading /snapshots/time".into())?;
        let has_steady = file.group("steady").is_ok();
        let snapshot_fields: [Dataset; N_SNAPSHOT] = SNAPSHOT_FIELDS
            .iter()
            .map(|name| open("snapshots", name))
            .collect::<Result<Vec<_>, _>>()?
            .try_into()
            .expect("one dataset per snapshot field");
        file.attr("complete")
            .and_then(|a| a.write_scalar(&0u8))
            .ctx(path, || "setting attribute complete = 0".into())?;
        let w = Writer {
            path: path.to_path_buf(),
            file,
            nr,
            nz,
            series,
            n_series,
            snapshot_time,
            snapshot_fields,
            n_snapshots,
            snapshot_times,
            has_steady,
        };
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
        let values = [
            row.time,
            row.residual,
            row.mass,
            row.mean_flow_energy,
            row.eye_r,
            row.eye_z,
            row.omega,
            row.eta_contrast[0],
            row.eta_contrast[1],
            row.eta_contrast[2],
        ];
        // Resize all first so the lengths stay equal; if a write fails the
        // next append resizes to the same length and overwrites this row.
        for (ds, name) in self.series.iter().zip(SERIES) {
            ds.resize(i + 1)
                .ctx(&self.path, || format!("extending /series/{name}"))?;
        }
        for ((ds, name), v) in self.series.iter().zip(SERIES).zip(values) {
            ds.write_slice(&[v][..], i..i + 1)
                .ctx(&self.path, || format!("writing row {i} of /series/{name}"))?;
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
        let k = self.n_snapshots;
        for ((ds, name), arr) in self.snapshot_fields.iter().zip(SNAPSHOT_FIELDS).zip(arrays) {
            ds.resize((k + 1, self.nz, self.nr))
                .ctx(&self.path, || format!("extending /snapshots/{name}"))?;
            ds.write_slice(&arr.as_standard_layout(), (k, .., ..))
                .ctx(&self.path, || {
                    format!("writing snapshot {k} of /snapshots/{name}")
                })?;
        }
        self.flush()?;
        self.snapshot_time
            .resize(k + 1)
            .ctx(&self.path, || "extending /snapshots/time".into())?;
        self.snapshot_time
            .write_slice(&[time][..], k..k + 1)
            .ctx(&self.path, || {
                format!("writing entry {k} of /snapshots/time")
            })?;
        self.flush()?;
        self.n_snapshots = k + 1;
        self.snapshot_times.truncate(k);
        self.snapshot_times.push(time);
        self.write_xdmf()
    }

    /// Path of the XDMF index beside the HDF5 file.
    pub fn xdmf_path(&self) -> PathBuf {
        self.path.with_extension("xdmf")
    }

    /// Rewrite the XDMF index (atomically: a temporary file renamed over the old one), so
    /// ParaView opens the snapshots as a time series on the r-z grid, and /steady as a
    /// grid of its own.
    fn write_xdmf(&self) -> Result<(), OutputError> {
        let h5 = self
            .path
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let (nr, nz) = (self.nr, self.nz);
        let mut x = String::from(
            "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n<Domain>\n",
        );
        let geometry = format!(
            "<Topology TopologyType=\"2DRectMesh\" Dimensions=\"{} {}\"/>\n<Geometry GeometryType=\"VXVY\">\n<DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/grid/r_faces</DataItem>\n<DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/grid/z_faces</DataItem>\n</Geometry>\n",
            nz + 1,
            nr + 1,
            nr + 1,
            nz + 1
        );
        x.push_str(
            "<Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
        );
        for (k, t) in self.snapshot_times.iter().enumerate() {
            x.push_str(&format!("<Grid Name=\"snapshot {k}\" GridType=\"Uniform\">\n<Time Value=\"{t:e}\"/>\n{geometry}"));
            for name in SNAPSHOT_FIELDS {
                x.push_str(&format!(
                    "<Attribute Name=\"{name}\" AttributeType=\"Scalar\" Center=\"Cell\">\n<DataItem ItemType=\"HyperSlab\" Dimensions=\"1 {nz} {nr}\" Type=\"HyperSlab\">\n<DataItem Dimensions=\"3 3\" Format=\"XML\">{k} 0 0 1 1 1 1 {nz} {nr}</DataItem>\n<DataItem Dimensions=\"{} {nz} {nr}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/snapshots/{name}</DataItem>\n</DataItem>\n</Attribute>\n",
                    self.snapshot_times.len()
                ));
            }
            x.push_str("</Grid>\n");
        }
        x.push_str("</Grid>\n");
        if self.has_steady {
            x.push_str(&format!(
                "<Grid Name=\"steady\" GridType=\"Uniform\">\n{geometry}"
            ));
            for name in ["eta", "T", "P", "u_r", "u_z", "Kn"] {
                x.push_str(&format!(
                    "<Attribute Name=\"{name}\" AttributeType=\"Scalar\" Center=\"Cell\">\n<DataItem Dimensions=\"{nz} {nr}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/steady/{name}</DataItem>\n</Attribute>\n"
                ));
            }
            x.push_str("</Grid>\n");
        }
        x.push_str("</Domain>\n</Xdmf>\n");
        let target = self.xdmf_path();
        let tmp = target.with_extension("xdmf.tmp");
        std::fs::write(&tmp, x)
            .and_then(|_| std::fs::rename(&tmp, &target))
            .map_err(|source| OutputError::Io {
                path: target.clone(),
                context: "writing the XDMF index".into(),
                source,
            })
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

        let group = if self.file.link_exists("steady") {
            let g = self
                .file
                .group("steady")
                .ctx(path, || "opening /steady".into())?;
            // Mark /steady incomplete while it is being overwritten.
            let present = g
                .attr_names()
                .ctx(path, || "listing /steady attributes".into())?;
            for name in STEADY_ATTRS {
                if present.iter().any(|n| n == name) {
                    g.delete_attr(name)
                        .ctx(path, || format!("removing /steady attribute {name}"))?;
                }
            }
            self.flush()?;
            g
        } else {
            self.file
                .create_group("steady")
                .ctx(path, || "creating /steady".into())?
        };

        for (arr, name) in arrays.iter().zip(STEADY_FIELDS) {
            let view = arr.as_standard_layout();
            let existing = if group.link_exists(name) {
                let ds = group
                    .dataset(name)
                    .ctx(path, || format!("opening /steady/{name}"))?;
                if ds.shape() == [arr.nrows(), arr.ncols()] {
                    Some(ds)
                } else {
                    group
                        .unlink(name)
                        .ctx(path, || format!("removing /steady/{name}"))?;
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
            .ctx(path, || format!("writing /steady/{name}"))?;
        }

        write_scalar_attr(&group, path, "converged", &u8::from(info.converged))?;
        write_scalar_attr(&group, path, "residual", &info.residual)?;
        write_scalar_attr(&group, path, "time", &info.time)?;
        write_scalar_attr(&group, path, "steps", &info.steps)?;
        write_scalar_attr(&group, path, "wall_seconds", &info.wall_seconds)?;
        write_scalar_attr(&group, path, "eye_r", &info.eye_r)?;
        write_scalar_attr(&group, path, "eye_z", &info.eye_z)?;
        write_scalar_attr(&group, path, "omega", &info.omega)?;
        write_scalar_attr(&group, path, "max_speed_ratio", &info.max_speed_ratio)?;
        write_scalar_attr(&group, path, "formation_time", &info.formation_time)?;
        if let Some(e) = &info.estimate {
            let coarse = format!("{}x{}", e.coarse.0, e.coarse.1);
            write_string_attr(&group, path, "estimate_coarse_grid", &coarse)?;
            for (name, v) in [
                ("eye_r_extrapolated", e.eye_r),
                ("eye_z_extrapolated", e.eye_z),
                ("omega_extrapolated", e.omega),
                ("eye_r_error", e.eye_r_error),
                ("eye_z_error", e.eye_z_error),
                ("omega_error", e.omega_error),
            ] {
                write_scalar_attr(&group, path, name, &v)?;
            }
        }
        // Last: its presence marks /steady as complete.
        write_scalar_attr(&group, path, "reason", &reason)?;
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
        file.attr("complete")
            .and_then(|a| a.write_scalar(&1u8))
            .ctx(&path, || "setting attribute complete = 1".into())?;
        file.flush().ctx(&path, || "flushing the file".into())?;
        file.close().ctx(&path, || "closing the file".into())
    }

    /// The rows written so far of the series `name` (e.g. `"omega"`), earlier runs' rows
    /// included when the file was reopened by [`Writer::open_append`].
    pub fn read_series(&self, name: &str) -> Result<Vec<f64>, OutputError> {
        let k = SERIES
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| invalid(&self.path, format!("no series named {name}")))?;
        self.series[k]
            .read_slice_1d::<f64, _>(0..self.n_series)
            .map(|a| a.to_vec())
            .ctx(&self.path, || format!("reading /series/{name}"))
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

fn steady_arrays(fields: &FieldSet) -> [&Array2<f64>; 8] {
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

fn steady_shapes(nz: usize, nr: usize) -> [(usize, usize); 8] {
    [
        (nz, nr),
        (nz, nr),
        (nz, nr),
        (nz, nr),
        (nz, nr),
        (nz, nr + 1),
        (nz + 1, nr),
        (nz, nr),
    ]
}

// ---------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------

/// Opens an existing file read-only, with errors that say what is wrong.
fn open_existing(path: &Path) -> Result<File, OutputError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            return Err(invalid(path, "is a directory, not an output file"));
        }
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(OutputError::NotFound {
                path: path.to_path_buf(),
            });
        }
        Err(source) => {
            return Err(OutputError::Io {
                path: path.to_path_buf(),
                context: "cannot read".into(),
                source,
            });
        }
    }
    File::open(path).map_err(|source| {
        let hint = if source.to_string().contains("lock") {
            "; is a run still writing it? Set HDF5_USE_FILE_LOCKING=FALSE to read it anyway"
        } else {
            ""
        };
        OutputError::Open {
            path: path.to_path_buf(),
            source,
            hint: hint.to_string(),
        }
    })
}

fn require_group(file: &File, path: &Path, name: &str) -> Result<Group, OutputError> {
    if !file.link_exists(name) {
        return Err(not_vibrobed(path, format!("no /{name}")));
    }
    file.group(name)
        .map_err(|_| not_vibrobed(path, format!("/{name} is not a group")))
}

fn require_dataset(group: &Group, path: &Path, name: &str) -> Result<Dataset, OutputError> {
    let full = format!("{}/{name}", group.name());
    if !group.link_exists(name) {
        return Err(not_vibrobed(path, format!("no {full}")));
    }
    group
        .dataset(name)
        .map_err(|_| not_vibrobed(path, format!("{full} is not a dataset")))
}

/// Shape of a dataset, checked to have `ndim` dimensions.
fn dataset_shape(ds: &Dataset, path: &Path, ndim: usize) -> Result<Vec<usize>, OutputError> {
    let shape = ds
        .get_shape()
        .ctx(path, || format!("reading the shape of {}", ds.name()))?;
    if shape.len() != ndim {
        return Err(invalid(
            path,
            format!(
                "{} has {} dimensions, expected {ndim}",
                ds.name(),
                shape.len()
            ),
        ));
    }
    Ok(shape)
}

fn dataset_len(ds: &Dataset, path: &Path) -> Result<usize, OutputError> {
    Ok(dataset_shape(ds, path, 1)?[0])
}

/// Element `i` of a 1-D dataset (the caller checks `i` against its length).
fn read_at(ds: &Dataset, path: &Path, i: usize) -> Result<f64, OutputError> {
    let v = ds
        .read_slice_1d::<f64, _>(i..i + 1)
        .ctx(path, || format!("reading entry {i} of {}", ds.name()))?;
    v.first()
        .copied()
        .ok_or_else(|| invalid(path, format!("{} has no entry {i}", ds.name())))
}

fn has_attr(loc: &Location, name: &str) -> bool {
    loc.attr_names()
        .map(|names| names.iter().any(|n| n == name))
        .unwrap_or(false)
}

fn where_is(loc: &Location) -> String {
    let name = loc.name();
    if name == "/" {
        "root attribute".into()
    } else {
        format!("attribute of {name}")
    }
}

fn read_str_attr(loc: &Location, path: &Path, name: &str) -> Result<String, OutputError> {
    if !has_attr(loc, name) {
        return Err(not_vibrobed(path, format!("no {} `{name}`", where_is(loc))));
    }
    let attr = loc
        .attr(name)
        .ctx(path, || format!("opening {} `{name}`", where_is(loc)))?;
    if let Ok(s) = attr.read_scalar::<VarLenUnicode>() {
        return Ok(s.as_str().to_string());
    }
    if let Ok(s) = attr.read_scalar::<VarLenAscii>() {
        return Ok(s.as_str().to_string());
    }
    Err(invalid(
        path,
        format!("{} `{name}` is not a string", where_is(loc)),
    ))
}

fn read_num_attr<T: H5Type>(loc: &Location, path: &Path, name: &str) -> Result<T, OutputError> {
    if !has_attr(loc, name) {
        return Err(not_vibrobed(path, format!("no {} `{name}`", where_is(loc))));
    }
    loc.attr(name)
        .and_then(|a| a.read_scalar::<T>())
        .ctx(path, || format!("reading {} `{name}`", where_is(loc)))
}

/// Grid sizes `(nr, nz)` from `/grid/r` and `/grid/z`.
fn grid_dims(file: &File, path: &Path) -> Result<(usize, usize), OutputError> {
    let grid = require_group(file, path, "grid")?;
    let nr = dataset_len(&require_dataset(&grid, path, "r")?, path)?;
    let nz = dataset_len(&require_dataset(&grid, path, "z")?, path)?;
    Ok((nr, nz))
}

/// The value of the first `name = ...` key in TOML text, preferring the top
/// level (before any table header). Handles basic and literal strings.
fn case_name(toml: &str) -> Option<String> {
    let mut first_nested = None;
    let mut top_level = true;
    for line in toml.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            top_level = false;
            continue;
        }
        let Some(rest) = line.strip_prefix("name") else {
            continue;
        };
        let Some(value) = rest.trim_start().strip_prefix('=') else {
            continue;
        };
        let value = parse_toml_scalar(value.trim());
        if top_level {
            return Some(value);
        }
        first_nested.get_or_insert(value);
    }
    first_nested
}

fn parse_toml_scalar(value: &str) -> String {
    if let Some(rest) = value.strip_prefix('"') {
        let mut out = String::new();
        let mut chars = rest.chars();
        while let Some(c) = chars.next() {
            match c {
                '"' => break,
                '\\' => match chars.next() {
                    Some('n') => out.push('\n'),
                    Some('t') => out.push('\t'),
                    Some(other) => out.push(other),
                    None => break,
                },
                c => out.push(c),
            }
        }
        out
    } else if let Some(rest) = value.strip_prefix('\'') {
        rest.split('\'').next().unwrap_or_default().to_string()
    } else {
        value
            .split('#')
            .next()
            .unwrap_or_default()
            .trim()
            .to_string()
    }
}

/// Formats a number compactly, like C's `%g` with 6 significant digits.
fn num(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".into();
    }
    let exp = x.abs().log10().floor();
    if (-4.0..6.0).contains(&exp) {
        let decimals = (5.0 - exp).max(0.0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{x:.5e}");
        match s.split_once('e') {
            Some((mantissa, exp)) if mantissa.contains('.') => {
                let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
                format!("{mantissa}e{exp}")
            }
            _ => s,
        }
    }
}

/// What `vibrobed info FILE` prints: a readable multi-line summary of a file.
pub fn info(path: &Path) -> Result<String, OutputError> {
    let file = open_existing(path)?;
    let (nr, nz) = grid_dims(&file, path)?;
    let case = read_str_attr(&file, path, "case")?;
    let closure = read_str_attr(&file, path, "closure")?;
    let version = read_str_attr(&file, path, "version")?;
    let format = if has_attr(&file, "format") {
        read_str_attr(&file, path, "format")?
    } else {
        "unknown".into()
    };
    let complete: u8 = read_num_attr(&file, path, "complete")?;

    let mut out = String::new();
    let w = &mut out;
    // Writing to a String cannot fail.
    let _ = writeln!(w, "file:        {}", path.display());
    let _ = writeln!(
        w,
        "case:        {}",
        case_name(&case).unwrap_or_else(|| "(no name in the case attribute)".into())
    );
    let _ = writeln!(w, "closure:     {closure}");
    let _ = writeln!(w, "version:     {version} (file format {format})");
    let _ = writeln!(
        w,
        "complete:    {}",
        if complete == 1 {
            "yes"
        } else {
            "no (still running, or stopped without finishing)"
        }
    );
    let _ = writeln!(w, "grid:        nr x nz = {nr} x {nz}");

    // Series.
    let series = require_group(&file, path, "series")?;
    let mut lens = Vec::with_capacity(SERIES.len());
    for name in SERIES {
        let ds = require_dataset(&series, path, name)?;
        lens.push((name, dataset_len(&ds, path)?, ds));
    }
    let rows = lens.iter().map(|(_, n, _)| *n).min().unwrap_or(0);
    if rows == 0 {
        let _ = writeln!(w, "series:      0 rows");
    } else {
        let time = &lens[0].2;
        let (t0, t1) = (read_at(time, path, 0)?, read_at(time, path, rows - 1)?);
        let _ = writeln!(
            w,
            "series:      {rows} rows, t = {} .. {}",
            num(t0),
            num(t1)
        );
        let residual = read_at(&lens[1].2, path, rows - 1)?;
        let _ = writeln!(w, "residual:    {} (last row)", num(residual));
    }
    if lens.iter().any(|(_, n, _)| *n != rows) {
        let detail: Vec<String> = lens
            .iter()
            .map(|(name, n, _)| format!("{name} {n}"))
            .collect();
        let _ = writeln!(
            w,
            "warning:     series lengths differ ({})",
            detail.join(", ")
        );
    }

    // Snapshots.
    let snapshots = require_group(&file, path, "snapshots")?;
    let stime = require_dataset(&snapshots, path, "time")?;
    let k = dataset_len(&stime, path)?;
    if k == 0 {
        let _ = writeln!(w, "snapshots:   0");
    } else {
        let (t0, t1) = (read_at(&stime, path, 0)?, read_at(&stime, path, k - 1)?);
        let _ = writeln!(w, "snapshots:   {k}, t = {} .. {}", num(t0), num(t1));
    }

    // Steady state.
    if file.link_exists("steady") {
        let steady = require_group(&file, path, "steady")?;
        let missing: Vec<&str> = STEADY_ATTRS
            .into_iter()
            .filter(|a| !has_attr(&steady, a))
            .collect();
        if !missing.is_empty() {
            let _ = writeln!(
                w,
                "steady:      incomplete (missing attributes: {})",
                missing.join(", ")
            );
        } else {
            let converged: u8 = read_num_attr(&steady, path, "converged")?;
            let residual: f64 = read_num_attr(&steady, path, "residual")?;
            let time: f64 = read_num_attr(&steady, path, "time")?;
            let steps: u64 = read_num_attr(&steady, path, "steps")?;
            let wall: f64 = read_num_attr(&steady, path, "wall_seconds")?;
            let reason = read_str_attr(&steady, path, "reason")?;
            let _ = writeln!(w, "steady:");
            let _ = writeln!(
                w,
                "  converged:    {converged} ({})",
                if converged == 1 { "yes" } else { "no" }
            );
            let _ = writeln!(w, "  reason:       {reason}");
            let _ = writeln!(w, "  residual:     {}", num(residual));
            let _ = writeln!(w, "  time:         {}", num(time));
            let _ = writeln!(w, "  steps:        {steps}");
            let _ = writeln!(w, "  wall_seconds: {}", num(wall));
            let opt = |name: &str| -> Option<f64> {
                has_attr(&steady, name)
                    .then(|| read_num_attr::<f64>(&steady, path, name).ok())
                    .flatten()
            };
            if let (Some(r), Some(z), Some(o)) = (opt("eye_r"), opt("eye_z"), opt("omega")) {
                let _ = writeln!(
                    w,
                    "  roll:         eye ({}, {}), Omega* {}",
                    num(r),
                    num(z),
                    num(o)
                );
            }
            if let Some(t) = opt("formation_time").filter(|t| *t >= 0.0) {
                let _ = writeln!(w, "  formation:    t* = {}", num(t));
            }
            if converged == 0 {
                let series = |name: &str| -> Option<Vec<f64>> {
                    file.dataset(&format!("series/{name}"))
                        .ok()?
                        .read_raw()
                        .ok()
                };
                if let (Some(time), Some(omega)) = (series("time"), series("omega"))
                    && let Some((from, drift)) = crate::diagnostics::roll_drift(&time, &omega)
                {
                    let _ = writeln!(
                        w,
                        "  drift:        Omega* within {} (relative) of its last value from t = {}",
                        num(drift),
                        num(from)
                    );
                }
            }
            if let (Some(e), Some(x)) = (opt("omega_error"), opt("omega_extrapolated")) {
                let _ = writeln!(
                    w,
                    "  estimate:     Omega* +- {} (extrapolated {})",
                    num(e),
                    num(x)
                );
            }
        }
    } else {
        let _ = writeln!(w, "steady:      none");
    }
    Ok(out)
}

/// The last state stored in a file, for continuing a run.
#[derive(Clone, Debug)]
pub struct StoredState {
    /// The fields (see [`read_last_state`] for what a snapshot lacks).
    pub fields: FieldSet,
    /// Simulation time of the state.
    pub time: f64,
    /// The `case` root attribute (resolved case TOML).
    pub case_toml: String,
    pub nr: usize,
    pub nz: usize,
}

fn read_2d(
    group: &Group,
    path: &Path,
    name: &str,
    expected: (usize, usize),
) -> Result<Array2<f64>, OutputError> {
    let ds = require_dataset(group, path, name)?;
    let shape = dataset_shape(&ds, path, 2)?;
    if (shape[0], shape[1]) != expected {
        return Err(invalid(
            path,
            format!(
                "{} has shape {shape:?}, expected {expected:?} from /grid",
                ds.name()
            ),
        ));
    }
    ds.read_2d::<f64>()
        .ctx(path, || format!("reading {}", ds.name()))
}

/// Names of the missing parts of `/steady`, empty if it is complete.
fn steady_missing(steady: &Group) -> Vec<String> {
    let mut missing: Vec<String> = STEADY_FIELDS
        .into_iter()
        .filter(|n| !steady.link_exists(n))
        .map(|n| format!("/steady/{n}"))
        .collect();
    missing.extend(
        STEADY_ATTRS
            .into_iter()
            .filter(|a| !has_attr(steady, a))
            .map(|a| format!("attribute {a}")),
    );
    missing
}

/// The last state stored in a file, for continuing a run.
///
/// Uses `/steady` if it is present and complete (all datasets and all
/// attributes; `time` comes from its `time` attribute). Otherwise uses the
/// last complete snapshot (the last entry of `/snapshots/time`); a snapshot
/// does not store the pressure or the face velocities, so `pressure`,
/// `u_r_faces` (nz, nr+1) and `u_z_faces` (nz+1, nr) are then arrays of
/// zeros that the caller should recompute. Fails, naming the file and what
/// is missing, if the file holds neither.
pub fn read_last_state(path: &Path) -> Result<StoredState, OutputError> {
    let file = open_existing(path)?;
    let (nr, nz) = grid_dims(&file, path)?;
    let case_toml = read_str_attr(&file, path, "case")?;

    let mut steady_problem = None;
    if file.link_exists("steady") {
        let steady = require_group(&file, path, "steady")?;
        let missing = steady_missing(&steady);
        if missing.is_empty() {
            let shapes = steady_shapes(nz, nr);
            let mut arrays = Vec::with_capacity(STEADY_FIELDS.len());
            for (name, shape) in STEADY_FIELDS.into_iter().zip(shapes) {
                arrays.push(read_2d(&steady, path, name, shape)?);
            }
            let time: f64 = read_num_attr(&steady, path, "time")?;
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
            return Ok(StoredState {
                fields,
                time,
                case_toml,
                nr,
                nz,
            });
        }
        steady_problem = Some(missing.join(", "));
    }

    let why_not_steady = match &steady_problem {
        Some(m) => format!("/steady is incomplete (missing {m})"),
        None => "no /steady".to_string(),
    };
    let snapshots = require_group(&file, path, "snapshots")?;
    let stime = require_dataset(&snapshots, path, "time")?;
    let k = dataset_len(&stime, path)?;
    if k == 0 {
        return Err(invalid(
            path,
            format!("no state to continue from: {why_not_steady} and no snapshots"),
        ));
    }
    let time = read_at(&stime, path, k - 1)?;
    let mut arrays = Vec::with_capacity(SNAPSHOT_FIELDS.len());
    for name in SNAPSHOT_FIELDS {
        let ds = require_dataset(&snapshots, path, name)?;
        let shape = dataset_shape(&ds, path, 3)?;
        if shape[0] < k || shape[1] != nz || shape[2] != nr {
            return Err(invalid(
                path,
                format!(
                    "{} has shape {shape:?}, expected at least [{k}, {nz}, {nr}]",
                    ds.name()
                ),
            ));
        }
        let arr = ds.read_slice_2d::<f64, _>((k - 1, .., ..)).ctx(path, || {
            format!("reading snapshot {} of {}", k - 1, ds.name())
        })?;
        arrays.push(arr);
    }
    let mut it = arrays.into_iter();
    let mut next = || it.next().unwrap_or_default();
    let fields = FieldSet {
        eta: next(),
        temperature: next(),
        u_r: next(),
        u_z: next(),
        knudsen: next(),
        pressure: Array2::zeros((nz, nr)),
        u_r_faces: Array2::zeros((nz, nr + 1)),
        u_z_faces: Array2::zeros((nz + 1, nr)),
    };
    Ok(StoredState {
        fields,
        time,
        case_toml,
        nr,
        nz,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array3;

    fn meta(nr: usize, nz: usize) -> Meta {
        Meta {
            case_toml:
                "# resolved case\nname = \"test \\\"bed\\\"\"\n\n[grid]\nnr = 4\nname = \"inner\"\n"
                    .into(),
            version: "0.1.0".into(),
            closure: "garzo-dufty".into(),
            r: (0..nr).map(|i| (i as f64 + 0.5) / nr as f64).collect(),
            z: (0..nz)
                .map(|j| (j as f64 + 0.5) * 2.0 / nz as f64)
                .collect(),
            r_faces: (0..=nr).map(|i| i as f64 / nr as f64).collect(),
            z_faces: (0..=nz).map(|j| j as f64 * 2.0 / nz as f64).collect(),
        }
    }

    /// Distinct values in every array, depending on `seed`.
    fn fields(nr: usize, nz: usize, seed: f64) -> FieldSet {
        let f = |k: f64, shape: (usize, usize)| {
            Array2::from_shape_fn(shape, |(j, i)| {
                seed + k + 0.01 * j as f64 + 0.0001 * i as f64
            })
        };
        FieldSet {
            eta: f(1.0, (nz, nr)),
            temperature: f(2.0, (nz, nr)),
            pressure: f(3.0, (nz, nr)),
            u_r: f(4.0, (nz, nr)),
            u_z: f(5.0, (nz, nr)),
            u_r_faces: f(6.0, (nz, nr + 1)),
            u_z_faces: f(7.0, (nz + 1, nr)),
            knudsen: f(8.0, (nz, nr)),
        }
    }

    fn row(i: usize) -> SeriesRow {
        SeriesRow {
            time: i as f64 * 0.5,
            residual: 10f64.powi(-(i as i32)),
            mass: 1.0 + i as f64,
            mean_flow_energy: 0.1 * i as f64,
            eye_r: 1.0,
            eye_z: 2.0,
            omega: 0.01 * i as f64,
            eta_contrast: [0.1, 0.2 + i as f64, 0.3],
        }
    }

    fn steady_info() -> SteadyInfo {
        SteadyInfo {
            converged: true,
            residual: 1e-9,
            time: 12.5,
            steps: 1234,
            wall_seconds: 3.25,
            eye_r: 10.5,
            eye_z: 3.5,
            omega: 0.02,
            max_speed_ratio: 0.03,
            formation_time: 1e4,
            reason: "steady state reached".into(),
            estimate: Some(Estimate::richardson(
                (2, 3),
                [10.0, 3.0, 0.02],
                [9.4, 3.3, 0.017],
            )),
        }
    }

    fn str_attr(loc: &Location, name: &str) -> String {
        loc.attr(name)
            .unwrap()
            .read_scalar::<VarLenUnicode>()
            .unwrap()
            .as_str()
            .to_string()
    }

    fn series_len(path: &Path) -> usize {
        let file = File::open(path).unwrap();
        file.dataset("series/time").unwrap().shape()[0]
    }

    const NR: usize = 4;
    const NZ: usize = 3;

    /// HDF5 opens files without `O_CLOEXEC`, so a child process inherits
    /// every HDF5 file open at the moment it is spawned, together with the
    /// file's lock, and another test reopening its file then fails with
    /// "unable to lock file". Tests that use files share this lock; the test
    /// that spawns a child holds it exclusively.
    static FILES: std::sync::RwLock<()> = std::sync::RwLock::new(());

    fn files_shared() -> std::sync::RwLockReadGuard<'static, ()> {
        FILES.read().unwrap_or_else(|e| e.into_inner())
    }

    #[test]
    fn round_trip() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let m = meta(NR, NZ);
        let mut w = Writer::create(&path, false, &m).unwrap();
        assert_eq!(w.path(), path);
        for i in 0..3 {
            w.append_series(&row(i)).unwrap();
        }
        let s1 = fields(NR, NZ, 10.0);
        let s2 = fields(NR, NZ, 20.0);
        w.write_snapshot(0.25, &s1).unwrap();
        w.write_snapshot(0.75, &s2).unwrap();
        let steady = fields(NR, NZ, 30.0);
        w.write_steady(&steady, &steady_info()).unwrap();
        w.finish().unwrap();

        let file = File::open(&path).unwrap();
        assert_eq!(str_attr(&file, "case"), m.case_toml);
        assert_eq!(str_attr(&file, "version"), "0.1.0");
        assert_eq!(str_attr(&file, "closure"), "garzo-dufty");
        assert_eq!(str_attr(&file, "format"), FORMAT_VERSION);
        assert_eq!(
            file.attr("complete").unwrap().read_scalar::<u8>().unwrap(),
            1
        );

        for (name, data) in [
            ("r", &m.r),
            ("z", &m.z),
            ("r_faces", &m.r_faces),
            ("z_faces", &m.z_faces),
        ] {
            let ds = file.dataset(&format!("grid/{name}")).unwrap();
            assert_eq!(ds.shape(), [data.len()]);
            assert_eq!(&ds.read_raw::<f64>().unwrap(), data);
        }

        let rows: Vec<SeriesRow> = (0..3).map(row).collect();
        for name in SERIES {
            let ds = file.dataset(&format!("series/{name}")).unwrap();
            assert!(ds.is_chunked() && ds.is_resizable(), "{name}");
            assert_eq!(ds.space().unwrap().maxdims(), [None], "{name}");
            let expected: Vec<f64> = rows
                .iter()
                .map(|r| match name {
                    "time" => r.time,
                    "residual" => r.residual,
                    "mass" => r.mass,
                    "mean_flow_energy" => r.mean_flow_energy,
                    "eye_r" => r.eye_r,
                    "eye_z" => r.eye_z,
                    "omega" => r.omega,
                    "eta_contrast_z1" => r.eta_contrast[0],
                    "eta_contrast_z3" => r.eta_contrast[1],
                    "eta_contrast_z5" => r.eta_contrast[2],
                    other => panic!("series {other} not checked"),
                })
                .collect();
            assert_eq!(ds.read_raw::<f64>().unwrap(), expected, "{name}");
        }

        let st = file.dataset("snapshots/time").unwrap();
        assert!(st.is_resizable());
        assert_eq!(st.read_raw::<f64>().unwrap(), [0.25, 0.75]);
        for (name, get) in [
            (
                "eta",
                (|f: &FieldSet| f.eta.clone()) as fn(&FieldSet) -> Array2<f64>,
            ),
            ("T", |f| f.temperature.clone()),
            ("u_r", |f| f.u_r.clone()),
            ("u_z", |f| f.u_z.clone()),
        ] {
            let ds = file.dataset(&format!("snapshots/{name}")).unwrap();
            assert!(ds.is_resizable());
            assert_eq!(ds.shape(), [2, NZ, NR], "{name}");
            let a: Array3<f64> = ds.read().unwrap();
            assert_eq!(a.index_axis(ndarray::Axis(0), 0), get(&s1), "{name}");
            assert_eq!(a.index_axis(ndarray::Axis(0), 1), get(&s2), "{name}");
        }

        let g = file.group("steady").unwrap();
        for (name, arr) in STEADY_FIELDS.into_iter().zip(steady_arrays(&steady)) {
            let ds = g.dataset(name).unwrap();
            assert_eq!(ds.shape(), arr.shape(), "{name}");
            assert_eq!(&ds.read_2d::<f64>().unwrap(), arr, "{name}");
        }
        assert_eq!(g.dataset("u_r_faces").unwrap().shape(), [NZ, NR + 1]);
        assert_eq!(g.dataset("u_z_faces").unwrap().shape(), [NZ + 1, NR]);
        assert_eq!(g.attr("converged").unwrap().read_scalar::<u8>().unwrap(), 1);
        assert_eq!(
            g.attr("residual").unwrap().read_scalar::<f64>().unwrap(),
            1e-9
        );
        assert_eq!(g.attr("time").unwrap().read_scalar::<f64>().unwrap(), 12.5);
        assert_eq!(g.attr("steps").unwrap().read_scalar::<u64>().unwrap(), 1234);
        assert_eq!(
            g.attr("wall_seconds")
                .unwrap()
                .read_scalar::<f64>()
                .unwrap(),
            3.25
        );
        assert_eq!(str_attr(&g, "reason"), "steady state reached");
        drop(g);
        drop(file);

        let text = info(&path).unwrap();
        println!("{text}");
        assert!(text.contains("test \"bed\""), "{text}");
        assert!(text.contains("garzo-dufty"), "{text}");
        assert!(text.contains("complete:    yes"), "{text}");
        assert!(text.contains("nr x nz = 4 x 3"), "{text}");
        assert!(text.contains("series:      3 rows, t = 0 .. 1"), "{text}");
        assert!(text.contains("residual:    0.01 (last row)"), "{text}");
        assert!(text.contains("snapshots:   2, t = 0.25 .. 0.75"), "{text}");
        assert!(text.contains("converged:    1 (yes)"), "{text}");
        assert!(text.contains("steady state reached"), "{text}");
        assert!(text.contains("steps:        1234"), "{text}");

        let state = read_last_state(&path).unwrap();
        assert_eq!((state.nr, state.nz), (NR, NZ));
        assert_eq!(state.time, 12.5);
        assert_eq!(state.case_toml, m.case_toml);
        for (got, want) in steady_arrays(&state.fields)
            .into_iter()
            .zip(steady_arrays(&steady))
        {
            assert_eq!(got, want);
        }
    }

    #[test]
    fn write_steady_twice_overwrites() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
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
    fn wrong_shapes_are_errors() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");

        let mut bad = meta(NR, NZ);
        bad.r_faces.pop();
        let e = Writer::create(&path, false, &bad).err().unwrap();
        assert!(e.to_string().contains("r_faces has 4 entries"), "{e}");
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
    fn dropped_writer_leaves_readable_incomplete_file() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
        // No state yet: a clear error.
        {
            let e = read_last_state(&path).unwrap_err();
            assert!(e.to_string().contains("no /steady and no snapshots"), "{e}");
        }
        for i in 0..2 {
            w.append_series(&row(i)).unwrap();
        }
        let last = fields(NR, NZ, 5.0);
        w.write_snapshot(0.5, &fields(NR, NZ, 4.0)).unwrap();
        w.write_snapshot(1.5, &last).unwrap();
        drop(w);

        let file = File::open(&path).unwrap();
        assert_eq!(
            file.attr("complete").unwrap().read_scalar::<u8>().unwrap(),
            0
        );
        drop(file);
        let text = info(&path).unwrap();
        assert!(text.contains("complete:    no"), "{text}");
        assert!(text.contains("series:      2 rows"), "{text}");
        assert!(text.contains("snapshots:   2, t = 0.5 .. 1.5"), "{text}");
        assert!(text.contains("steady:      none"), "{text}");

        let state = read_last_state(&path).unwrap();
        assert_eq!(state.time, 1.5);
        assert_eq!(state.fields.eta, last.eta);
        assert_eq!(state.fields.temperature, last.temperature);
        assert_eq!(state.fields.u_r, last.u_r);
        assert_eq!(state.fields.u_z, last.u_z);
        assert_eq!(state.fields.pressure, Array2::<f64>::zeros((NZ, NR)));
        assert_eq!(state.fields.u_r_faces, Array2::<f64>::zeros((NZ, NR + 1)));
        assert_eq!(state.fields.u_z_faces, Array2::<f64>::zeros((NZ + 1, NR)));
    }

    #[test]
    fn incomplete_steady_falls_back_to_last_snapshot() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
        let snap = fields(NR, NZ, 1.0);
        w.write_snapshot(2.0, &snap).unwrap();
        w.write_steady(&fields(NR, NZ, 9.0), &steady_info())
            .unwrap();
        w.finish().unwrap();
        {
            // As if the run died while writing /steady.
            let f = File::open_rw(&path).unwrap();
            f.group("steady").unwrap().delete_attr("reason").unwrap();
        }
        let state = read_last_state(&path).unwrap();
        assert_eq!(state.time, 2.0);
        assert_eq!(state.fields.eta, snap.eta);
        let text = info(&path).unwrap();
        assert!(
            text.contains("incomplete (missing attributes: reason)"),
            "{text}"
        );
    }

    const CRASH_ENV: &str = "VIBROBED_OUTPUT_CRASH_CHILD_FILE";

    /// Child half of `killed_run_leaves_readable_file`: does nothing unless
    /// run by it, then writes some rows and aborts without any cleanup.
    #[test]
    fn crash_child() {
        let Some(path) = std::env::var_os(CRASH_ENV) else {
            return;
        };
        close_inherited_hdf5_files();
        let mut w = Writer::create(Path::new(&path), false, &meta(NR, NZ)).unwrap();
        for i in 0..5 {
            w.append_series(&row(i)).unwrap();
        }
        w.write_snapshot(0.5, &fields(NR, NZ, 1.0)).unwrap();
        w.write_snapshot(1.5, &fields(NR, NZ, 2.0)).unwrap();
        // No destructors, no atexit handlers: the HDF5 library never closes
        // the file, as after SIGKILL.
        std::process::abort();
    }

    /// Closes HDF5 files inherited from the parent process (see [`FILES`]),
    /// which would otherwise stay locked for this child's lifetime. Protects
    /// tests elsewhere in the crate that do not take [`FILES`]. Linux only.
    fn close_inherited_hdf5_files() {
        use std::os::fd::{FromRawFd, OwnedFd, RawFd};
        let Ok(entries) = std::fs::read_dir("/proc/self/fd") else {
            return;
        };
        let fds: Vec<RawFd> = entries
            .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
            .filter(|fd| *fd > 2)
            .collect();
        for fd in fds {
            // The directory listing's own descriptor is closed by now, so
            // only descriptors that are still open resolve here.
            let Ok(target) = std::fs::read_link(format!("/proc/self/fd/{fd}")) else {
                continue;
            };
            if target.extension().is_some_and(|e| e == "h5") {
                // SAFETY: the descriptor is open, was inherited from the
                // parent, and nothing in this process owns it.
                drop(unsafe { OwnedFd::from_raw_fd(fd) });
            }
        }
    }

    #[test]
    fn killed_run_leaves_readable_file() {
        let _files = FILES.write().unwrap_or_else(|e| e.into_inner());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("killed.h5");
        let module = module_path!()
            .split_once("::")
            .map_or(module_path!(), |(_, rest)| rest);
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                &format!("{module}::crash_child"),
                "--exact",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(CRASH_ENV, &path)
            .output()
            .unwrap();
        assert!(
            !out.status.success(),
            "child did not abort: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        assert!(path.exists());

        let text = info(&path).unwrap();
        assert!(text.contains("complete:    no"), "{text}");
        assert!(text.contains("series:      5 rows, t = 0 .. 2"), "{text}");
        assert!(text.contains("snapshots:   2, t = 0.5 .. 1.5"), "{text}");
        let state = read_last_state(&path).unwrap();
        assert_eq!(state.time, 1.5);
        assert_eq!(state.fields.eta, fields(NR, NZ, 2.0).eta);
    }

    #[test]
    fn case_name_parsing() {
        assert_eq!(case_name("name = \"a\"\n").as_deref(), Some("a"));
        assert_eq!(
            case_name("x = 1\nname='lit \"q\"'\n").as_deref(),
            Some("lit \"q\"")
        );
        assert_eq!(case_name("name = bare # c\n").as_deref(), Some("bare"));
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
    }

    #[test]
    fn number_formatting() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.0), "1");
        assert_eq!(num(0.1 + 0.2), "0.3");
        assert_eq!(num(12.300000000000002), "12.3");
        assert_eq!(num(123456.0), "123456");
        assert_eq!(num(1234567.0), "1.23457e6");
        assert_eq!(num(1e-9), "1e-9");
        assert_eq!(num(-2.5e-7), "-2.5e-7");
        assert_eq!(num(-0.00012), "-0.00012");
        assert_eq!(num(f64::NAN), "NaN");
    }
}
