//! HDF5 output of a run: one file per run, written incrementally and flushed
//! after every write so that a killed run leaves a readable file.
//!
//! - [`layout`]: the names of the groups, datasets and attributes below, the chunk sizes,
//!   and the records written ([`Meta`], [`SeriesRow`], [`SteadyInfo`]);
//! - [`writer`]: the [`Writer`] of a run file, and [`xdmf`] its ParaView index;
//! - [`reader`]: the one reader of the files, run files and sweep summaries
//!   (`run --resume`, `run.initial`, `vibrobed plot`, `vibrobed info`);
//! - [`info`](mod@info): `vibrobed info FILE` (text, or JSON with `--json`), with
//!   [`format`](mod@format) its numbers;
//! - [`summary`]: the sweep summary (`summary.csv`, `summary.h5`);
//! - `h5` (private): the HDF5 calls the writer and the reader share, with errors that name
//!   the file; `crash.rs` tests the crash safety below.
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
//! - `/series/fluctuation_energy`, `/series/fluctuation_energy_rate`,
//!   `/series/base_input`, `/series/wall_loss`, `/series/collisional_dissipation`,
//!   `/series/viscous_heating`, `/series/pressure_work`, `/series/advection`,
//!   `/series/inertia_floor`, `/series/energy_imbalance` (format 4): the energy budget of
//!   each row's state ([`EnergyBudget`](crate::discretization::balances::EnergyBudget),
//!   docs/model.md#energy-budget), written like the other series. A file of format 3 has
//!   none of them, and a run of format 3 resumed goes on without them.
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
//!   estimated absolute errors, see [`Estimate`](crate::diagnostics::estimate::Estimate)),
//!   `energy_base_input` and the rest of the final state's energy budget as fractions of
//!   it ([`layout::ENERGY_ATTRS`]; format 4), `finish` (string: `"newton"` when a Newton
//!   finish found the steady state, with `finish_from_time`, `finish_from_residual` (f64)
//!   and `finish_iterations` (u64), `time` being then the march's last time; `"march"`
//!   otherwise), and last `reason` (string: why
//!   the run stopped, `"steady state reached"` or the failure). The attributes are written
//!   after the datasets (and removed before an existing `/steady` is
//!   overwritten), so `/steady` is complete only when all its attributes are
//!   present; [`read_last_state`] ignores an incomplete `/steady`.
//!
//! # Coordinates (format 3)
//!
//! For netCDF readers (`xarray.open_dataset(path, group="steady", engine="h5netcdf")`):
//! `/grid/r`, `/grid/z`, `/grid/r_faces`, `/grid/z_faces`, `/series/time` and
//! `/snapshots/time` are HDF5 dimension scales, attached to every dimension of every array
//! (a `/series` column on `time`; a snapshot field on (`time`, `z`, `r`); a `/steady` field
//! on (`z` or `z_faces`, `r` or `r_faces`)). `/snapshots/r`, `/snapshots/z` and
//! `/steady/r`, `/steady/z`, `/steady/r_faces`, `/steady/z_faces` are hard links to the
//! scales of `/grid` (the same datasets under a second name), since netCDF looks for a
//! dimension in the array's own group or its parents. Every array has the CF attributes
//! `units` and `long_name` ([`layout::cf`]). Nothing of format 2 changed name or meaning.
//!
//! # The energy budget (format 4)
//!
//! Format 4 adds the energy budget's `/series` datasets and `/steady` attributes above;
//! nothing of format 3 changed name or meaning.
//!
//! # Crash safety, and reading a file while its run writes it (SWMR)
//!
//! Every public write method ends with `H5Fflush`. A process killed between two writes
//! (even with SIGKILL) leaves a file holding every row and snapshot written before.
//!
//! The file has the latest HDF5 format (libver bounds from v1.10), and the writer creates
//! every group, dataset and attribute of the time loop first and then starts HDF5's
//! single-writer/multiple-reader mode (SWMR): from there it only appends, and HDF5 orders
//! its metadata writes so that a reader that opens the file with SWMR read (`vibrobed
//! info`, `vibrobed plot`, h5py's `swmr=True`) sees a consistent file while the run writes
//! it, the series and the snapshots growing as they are flushed.
//! [`Writer::write_steady`] and [`Writer::finish`] end SWMR mode (close the file and open
//! it again) to create `/steady` and set the attributes; readers that open the file in
//! that moment wait for it ([`reader`]).
//!
//! The latest format marks a file open for writing in its superblock. A run killed during
//! SWMR writing leaves that mark: SWMR readers still open the file, plain readers (h5py
//! without `swmr=True`, ParaView) refuse it until `vibrobed run --resume` finishes it or
//! `h5clear -s` clears the mark. A run killed while it wrote `/steady` leaves a mark that
//! SWMR readers refuse too; the reader here clears it (after checking that no writer holds
//! the file's claim, below), so such a file reads like any killed run's.
//!
//! HDF5's own file lock is not used: a writer in SWMR mode gives it up. Instead a writer
//! holds a claim on its file (an open-file-description lock, `claim.rs`), so a second
//! `vibrobed run -o` the same file (even with `--force`) or a `--resume` of a run that is
//! still going is refused with "a run is still writing it".

use std::path::{Path, PathBuf};

mod claim;
#[cfg(test)]
mod crash;
pub mod diff;
pub mod format;
mod h5;
pub mod info;
pub mod layout;
pub mod reader;
mod scales;
pub mod stability;
pub mod summary;
#[cfg(test)]
pub(crate) mod testing;
pub mod writer;
pub mod xdmf;

pub use info::{info, info_json};
pub use layout::{FORMAT_VERSION, Meta, STEADY_REACHED, SeriesRow, SteadyInfo, reason};
pub use reader::{OutputFile, StoredState, read_last_state};
pub use writer::Writer;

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
