//! The incremental [`Writer`] of a run file (layout, crash safety and SWMR:
//! [`crate::output`]).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hdf5::{Dataset, File, FileBuilder, Group};
use ndarray::Array2;

use super::claim::{Claim, Taken};
use super::h5::{check_shape, clear_status_flags, varlen, write_scalar_attr, write_string_attr};
use super::layout::{
    self, ENERGY_ATTRS, ENERGY_SERIES_NAMES, ESTIMATE_ATTRS, FORMAT_VERSION, GRID, GRID_R,
    GRID_R_FACES, GRID_R_RATIO, GRID_Z, GRID_Z_FACES, GRID_Z_RATIO, Meta, N_SNAPSHOT, SERIES,
    SERIES_CHUNK, SERIES_NAMES, SNAPSHOT_FIELDS, SNAPSHOT_TIME_CHUNK, SNAPSHOTS, STEADY,
    STEADY_ATTRS, STEADY_FIELDS, SeriesRow, SteadyInfo, TIME, root, steady_attr, steady_scales,
    steady_shapes,
};
use super::scales::{attach, describe, set_scale};
use super::{Context, OutputError, invalid, not_vibrobed, xdmf};
use crate::diagnostics::FieldSet;

/// The names of the `/series` datasets in the order [`Appended`] holds them: those of
/// every format, then the energy budget's (format 4).
fn series_names() -> impl Iterator<Item = &'static str> {
    SERIES_NAMES.into_iter().chain(ENERGY_SERIES_NAMES)
}

/// A snapshot's fields in the order of [`SNAPSHOT_FIELDS`].
fn snapshot_arrays(f: &FieldSet) -> [&ndarray::Array2<f64>; 5] {
    [&f.eta, &f.temperature, &f.u_r, &f.u_z, &f.knudsen]
}

/// The datasets a run appends to.
struct Appended {
    /// The `/series` datasets in the order of [`series_names`]: without the energy
    /// budget's in a file of format 3.
    series: Vec<Dataset>,
    snapshot_time: Dataset,
    snapshot_fields: [Dataset; N_SNAPSHOT],
}

impl Appended {
    fn open(file: &File, path: &Path) -> Result<Appended, OutputError> {
        let open = |group: &str, name: &str| -> Result<Dataset, OutputError> {
            file.dataset(&format!("{group}/{name}"))
                .map_err(|_| not_vibrobed(path, format!("no /{group}/{name}")))
        };
        let all = |group, names: &[&str]| -> Result<Vec<Dataset>, OutputError> {
            names.iter().map(|name| open(group, name)).collect()
        };
        let mut series = all(SERIES, &SERIES_NAMES)?;
        if let Ok(energy) = all(SERIES, &ENERGY_SERIES_NAMES) {
            series.extend(energy);
        }
        Ok(Appended {
            series,
            snapshot_time: open(SNAPSHOTS, TIME)?,
            snapshot_fields: all(SNAPSHOTS, &SNAPSHOT_FIELDS)?
                .try_into()
                .expect("one dataset per snapshot field"),
        })
    }
}

/// An open file and the datasets a run appends to.
struct Open {
    file: File,
    data: Appended,
}

impl Open {
    fn new(file: File, path: &Path) -> Result<Open, OutputError> {
        let data = Appended::open(&file, path)?;
        Ok(Open { file, data })
    }
}

/// Incremental writer of one output file (see the module documentation of
/// [`crate::output`]).
pub struct Writer {
    path: PathBuf,
    /// The open file and its datasets; `None` only inside [`Writer::end_swmr`].
    open: Option<Open>,
    nr: usize,
    nz: usize,
    n_series: usize,
    /// Times of the snapshots written so far: their number, and the XDMF index.
    snapshot_times: Vec<f64>,
    /// The XDMF of each snapshot written so far ([`xdmf::snapshot_block`]).
    xdmf_blocks: Vec<String>,
    /// When the XDMF index was last rewritten, and the least wall time between two
    /// rewrites for snapshots ([`XDMF_INTERVAL`]).
    xdmf_written: Option<Instant>,
    xdmf_interval: Duration,
    /// Whether /steady has been written (for the XDMF index).
    has_steady: bool,
    /// Whether the file is in SWMR write mode: readers may open it (SWMR read) while the
    /// run appends. Ended before `/steady` is written.
    swmr: bool,
    /// No other writer takes the file while this one lives.
    _claim: Claim,
}

fn set_complete(file: &File, path: &Path, value: u8) -> Result<(), OutputError> {
    file.attr(root::COMPLETE)
        .and_then(|a| a.write_scalar(&value))
        .ctx(path, || {
            format!("setting attribute {} = {value}", root::COMPLETE)
        })
}

/// Opening a file of this format: the latest file format (SWMR needs it), and no HDF5 file
/// lock, which a writer in SWMR mode gives up anyway (the [`Claim`] keeps other writers
/// out).
fn latest_format() -> FileBuilder {
    let mut b = File::with_options();
    b.with_fapl(|p| p.libver_v110().file_locking(false));
    b
}

/// Claims the file, or says that a run is writing it.
fn claim(path: &Path) -> Result<Claim, OutputError> {
    match Claim::take(path)? {
        Taken::Claim(c) => Ok(c),
        Taken::Held => Err(invalid(path, "a run is still writing it")),
    }
}

/// The XDMF index is rewritten whole (each snapshot's block names the snapshot count), so
/// it is rewritten once the snapshots not yet in it are 1 / XDMF_LAG of those that are (at
/// every snapshot while it lists fewer than 2 XDMF_LAG), and always with `/steady`: the text written over a
/// run stays within XDMF_LAG + 1 times the last index, where rewriting it at every
/// snapshot was quadratic (a hard case's 2044 snapshots: 10 of its 14 s). A killed run's
/// index may miss the last 1 / XDMF_LAG of its snapshots, which its HDF5 file holds.
pub const XDMF_LAG: usize = 16;

/// Nor is the index rewritten for snapshots more often than this (wall time), except for
/// the first snapshot; `/steady` rewrites it at once. Each rewrite replaces the file by a
/// rename, which on ext4 starts the new file's writeback: 0.4-0.7 ms, and the Fig. 9 run
/// writes 22 snapshots in its first 50 ms, while the march and the Newton solve alongside
/// it share the two cores with the writer. A killed run's index may also miss the
/// snapshots of its last XDMF_INTERVAL.
pub const XDMF_INTERVAL: Duration = Duration::from_millis(100);

/// The name a new file is built under next to `path`: `NAME.partial.PID`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".partial.{}", std::process::id()));
    path.with_file_name(name)
}

/// Gives the file built at `building` its name `path`: replacing a file there only when
/// `force`, else by a hard link that fails if one has appeared since [`check_new_path`]
/// (a rename where the file system has no hard links).
fn publish(building: &Path, path: &Path, force: bool) -> Result<(), OutputError> {
    let io = |source| OutputError::Io {
        path: path.to_path_buf(),
        context: format!("giving {} its name", building.display()),
        source,
    };
    if !force {
        match std::fs::hard_link(building, path) {
            Ok(()) => {
                // the file has its name; a partial link left behind is only untidy
                let _ = std::fs::remove_file(building);
                return Ok(());
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                check_new_path(path, false)?;
                return Err(io(e));
            }
            Err(_) => {}
        }
    }
    std::fs::rename(building, path).map_err(io)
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

/// A new 1-D or (k, ...) dataset extendable along its first axis, NaN where a crash left a
/// hole, with its CF attributes.
fn extendable(
    group: &Group,
    path: &Path,
    name: &str,
    chunk: &[usize],
    rest: &[usize],
) -> Result<Dataset, OutputError> {
    let shape: Vec<hdf5::Extent> = std::iter::once(hdf5::Extent::resizable(0))
        .chain(rest.iter().map(|&n| n.into()))
        .collect();
    let group_name = group.name();
    let ds = group
        .new_dataset::<f64>()
        .chunk(chunk)
        .fill_value(f64::NAN)
        .shape(shape)
        .create(name)
        .ctx(path, || format!("creating {group_name}/{name}"))?;
    describe(&ds, path, group_name.trim_start_matches('/'), name)?;
    Ok(ds)
}

/// Hard links in `group` to the scales `names` of `/grid` that it lacks, so that netCDF
/// readers find the dimensions of the group's arrays in the group itself.
fn link_scales(group: &Group, path: &Path, names: &[&str]) -> Result<(), OutputError> {
    for name in names {
        if !group.link_exists(name) {
            group
                .link_hard(&format!("/{GRID}/{name}"), name)
                .ctx(path, || {
                    format!("linking {}/{name} to /{GRID}/{name}", group.name())
                })?;
        }
    }
    Ok(())
}

impl Writer {
    /// Creates the file. Refuses an existing path unless `force`, and a file that a run is
    /// writing even then; the parent directory must exist (error otherwise, naming it).
    /// Writes the root attributes (`complete = 0`) and `/grid`, creates the empty
    /// extendable datasets with their dimension scales, flushes, and starts SWMR write mode.
    ///
    /// All of that happens under a temporary name next to `path` ([`partial_path`]); the
    /// file takes its name only once it is in SWMR write mode, so that from the moment a
    /// file is at `path` a reader can open it, also after a kill. A run killed before
    /// leaves `NAME.partial.PID`, which no reader takes for a run file.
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

        // An existing file is claimed (refused while a run writes it) and replaced only
        // once the new one is ready
        let existing = if force && path.exists() {
            Some(claim(path)?)
        } else {
            None
        };
        let building = partial_path(path);
        let file = latest_format().create(&building).ctx(path, || {
            format!("creating the file (as {})", building.display())
        })?;
        let built = claim(&building).and_then(|claim| {
            Self::lay_out(file, path, nr, nz, meta, &strings, claim)
                .and_then(|writer| publish(&building, path, force).map(|()| writer))
        });
        if built.is_err() {
            let _ = std::fs::remove_file(&building);
        }
        drop(existing);
        built
    }

    /// The layout of a new file (see [`Writer::create`]), ending in SWMR write mode.
    fn lay_out(
        file: hdf5::File,
        path: &Path,
        nr: usize,
        nz: usize,
        meta: &Meta,
        strings: &[(&str, &String); 3],
        claim: Claim,
    ) -> Result<Writer, OutputError> {
        for &(name, s) in strings {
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
            let ds = grid
                .new_dataset_builder()
                .with_data(data.as_slice())
                .create(name)
                .ctx(path, || format!("writing /{GRID}/{name}"))?;
            set_scale(&ds, path, name)?;
            describe(&ds, path, GRID, name)?;
        }
        for (name, ratio) in [(GRID_R_RATIO, meta.r_ratio), (GRID_Z_RATIO, meta.z_ratio)] {
            if ratio != 1.0 {
                write_scalar_attr(&grid, path, name, &ratio)?;
            }
        }
        let scale = |name: &str| {
            grid.dataset(name)
                .ctx(path, || format!("opening /{GRID}/{name}"))
        };
        let (r, z) = (scale(GRID_R)?, scale(GRID_Z)?);

        let series_group = file
            .create_group(SERIES)
            .ctx(path, || format!("creating /{SERIES}"))?;
        let series: Vec<Dataset> = series_names()
            .map(|name| extendable(&series_group, path, name, &[SERIES_CHUNK], &[]))
            .collect::<Result<_, _>>()?;
        set_scale(&series[0], path, TIME)?;
        for ds in &series[1..] {
            attach(ds, path, &[&series[0]])?;
        }

        let snapshots = file
            .create_group(SNAPSHOTS)
            .ctx(path, || format!("creating /{SNAPSHOTS}"))?;
        let snapshot_time = extendable(&snapshots, path, TIME, &[SNAPSHOT_TIME_CHUNK], &[])?;
        set_scale(&snapshot_time, path, TIME)?;
        link_scales(&snapshots, path, &[GRID_Z, GRID_R])?;
        let snapshot_fields: Vec<Dataset> = SNAPSHOT_FIELDS
            .iter()
            .map(|name| extendable(&snapshots, path, name, &[1, nz, nr], &[nz, nr]))
            .collect::<Result<_, _>>()?;
        for ds in &snapshot_fields {
            attach(ds, path, &[&snapshot_time, &z, &r])?;
        }
        drop((series, snapshot_fields, snapshot_time, r, z, grid));

        let mut writer = Writer {
            path: path.to_path_buf(),
            open: Some(Open::new(file, path)?),
            nr,
            nz,
            n_series: 0,
            snapshot_times: Vec::new(),
            xdmf_blocks: Vec::new(),
            xdmf_written: None,
            xdmf_interval: XDMF_INTERVAL,
            has_steady: false,
            swmr: false,
            _claim: claim,
        };
        writer.flush()?;
        writer.start_swmr()?;
        Ok(writer)
    }

    /// Reopens an existing output file to continue its run (`vibrobed run --resume`):
    /// series and snapshots are appended after the rows already there, `complete` is set
    /// back to 0 until [`Writer::finish`]. Refuses a file that a run is still writing; a
    /// killed run's file (its SWMR flags still set) is taken over.
    pub fn open_append(path: &Path) -> Result<Writer, OutputError> {
        if !path.is_file() {
            return Err(OutputError::NotFound {
                path: path.to_path_buf(),
            });
        }
        let claim = claim(path)?;
        let file = match latest_format().open_rw(path) {
            // the claim is ours, so no run is writing the file: the marks are a killed run's
            Err(e) if e.to_string().contains("already open for write") => {
                clear_status_flags(path)?;
                latest_format().open_rw(path)
            }
            opened => opened,
        }
        .ctx(path, || "opening for appending".into())?;
        // files of format 1 and 2 have the earliest file format, which SWMR cannot use
        let swmr_able = super::h5::read_str_attr(&file, path, root::FORMAT)
            .is_ok_and(|f| f.parse::<u32>().is_ok_and(|f| f >= 3));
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
        drop(grid);
        let open = Open::new(file, path)?;
        // a kill during an append can leave one dataset a row longer: keep the common rows
        let n_series = open
            .data
            .series
            .iter()
            .map(|d| d.shape()[0])
            .min()
            .unwrap_or(0);
        let snapshot_times: Vec<f64> = open
            .data
            .snapshot_time
            .read_raw()
            .ctx(path, || format!("reading /{SNAPSHOTS}/{TIME}"))?;
        let has_steady = open.file.link_exists(STEADY);
        let mut w = Writer {
            path: path.to_path_buf(),
            open: Some(open),
            nr,
            nz,
            n_series,
            snapshot_times,
            xdmf_blocks: Vec::new(),
            xdmf_written: None,
            xdmf_interval: XDMF_INTERVAL,
            has_steady,
            swmr: false,
            _claim: claim,
        };
        set_complete(w.file(), path, 0)?;
        w.flush()?;
        if swmr_able {
            w.start_swmr()?;
        }
        Ok(w)
    }

    /// Starts SWMR write mode: from here on nothing is created in the file, only appended.
    fn start_swmr(&mut self) -> Result<(), OutputError> {
        self.file()
            .start_swmr()
            .ctx(&self.path, || "starting SWMR write mode".into())?;
        self.swmr = true;
        Ok(())
    }

    /// Ends SWMR write mode, to create `/steady` and set attributes: closes the file and
    /// opens it again for writing. Readers cannot open the file from here until it is
    /// closed (they wait: [`crate::output::reader`]).
    fn end_swmr(&mut self) -> Result<(), OutputError> {
        if !self.swmr {
            return Ok(());
        }
        let path = self.path.as_path();
        if let Some(Open { file, data }) = self.open.take() {
            drop(data);
            file.close()
                .ctx(path, || "closing the file after SWMR writing".into())?;
        }
        let file = latest_format()
            .open_rw(path)
            .ctx(path, || "opening the file again after SWMR writing".into())?;
        self.open = Some(Open::new(file, path)?);
        self.swmr = false;
        Ok(())
    }

    fn file(&self) -> &File {
        &self.handles().file
    }

    fn data(&self) -> &Appended {
        &self.handles().data
    }

    fn handles(&self) -> &Open {
        self.open
            .as_ref()
            .expect("the file is open outside Writer::end_swmr")
    }

    fn flush(&self) -> Result<(), OutputError> {
        self.file()
            .flush()
            .ctx(&self.path, || "flushing the file".into())
    }

    /// Appends one row to every `/series` dataset and flushes the file (in a file of
    /// format 3, resumed, to those it has: without the energy budget).
    pub fn append_series(&mut self, row: &SeriesRow) -> Result<(), OutputError> {
        self.append_series_rows(std::slice::from_ref(row))
    }

    /// Appends `rows` to every `/series` dataset, in order, and flushes the file once: what
    /// [`Writer::append_series`] of each does, at the cost of one (a run's writer thread
    /// takes the rows queued behind the time loop at once).
    pub fn append_series_rows(&mut self, rows: &[SeriesRow]) -> Result<(), OutputError> {
        let (i, k) = (self.n_series, rows.len());
        if k == 0 {
            return Ok(());
        }
        // Resize all first so the lengths stay equal; if a write fails the
        // next append resizes to the same length and overwrites these rows.
        for (ds, name) in self.data().series.iter().zip(series_names()) {
            ds.resize(i + k)
                .ctx(&self.path, || format!("extending /{SERIES}/{name}"))?;
        }
        let values: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| r.values().into_iter().chain(r.energy_values()).collect())
            .collect();
        for (j, (ds, name)) in self.data().series.iter().zip(series_names()).enumerate() {
            let column: Vec<f64> = values.iter().map(|v| v[j]).collect();
            ds.write_slice(&column[..], i..i + k).ctx(&self.path, || {
                format!("writing rows {i}-{} of /{SERIES}/{name}", i + k - 1)
            })?;
        }
        self.flush()?;
        self.n_series = i + k;
        Ok(())
    }

    /// Appends one snapshot (time and eta, T, u_r, u_z) and flushes. The
    /// fields are written and flushed before `/snapshots/time` is extended.
    pub fn write_snapshot(&mut self, time: f64, fields: &FieldSet) -> Result<(), OutputError> {
        self.write_snapshots(&[(time, fields)])
    }

    /// Appends the snapshots `snapshots` (time and fields, in order) with two flushes in
    /// all: what [`Writer::write_snapshot`] of each does, the fields of all written and
    /// flushed before `/snapshots/time` is extended by their times. Once a run's steps are
    /// longer than `run.snapshot_every` it writes a snapshot at every step, and their
    /// flushes, two each, had made the writer thread the slower of the two.
    pub fn write_snapshots(&mut self, snapshots: &[(f64, &FieldSet)]) -> Result<(), OutputError> {
        let (k, m) = (self.snapshot_times.len(), snapshots.len());
        if m == 0 {
            return Ok(());
        }
        let shape = (self.nz, self.nr);
        for (_, fields) in snapshots {
            for (arr, name) in snapshot_arrays(fields).iter().zip(SNAPSHOT_FIELDS) {
                check_shape(&self.path, &format!("snapshot field {name}"), arr, shape)?;
            }
        }
        for (field, (ds, name)) in self
            .data()
            .snapshot_fields
            .iter()
            .zip(SNAPSHOT_FIELDS)
            .enumerate()
        {
            ds.resize((k + m, self.nz, self.nr))
                .ctx(&self.path, || format!("extending /{SNAPSHOTS}/{name}"))?;
            for (j, (_, fields)) in snapshots.iter().enumerate() {
                let arr = snapshot_arrays(fields)[field];
                ds.write_slice(&arr.as_standard_layout(), (k + j, .., ..))
                    .ctx(&self.path, || {
                        format!("writing snapshot {} of /{SNAPSHOTS}/{name}", k + j)
                    })?;
            }
        }
        self.flush()?;
        let times: Vec<f64> = snapshots.iter().map(|(t, _)| *t).collect();
        self.data()
            .snapshot_time
            .resize(k + m)
            .ctx(&self.path, || format!("extending /{SNAPSHOTS}/{TIME}"))?;
        self.data()
            .snapshot_time
            .write_slice(&times[..], k..k + m)
            .ctx(&self.path, || {
                format!("writing entries {k}-{} of /{SNAPSHOTS}/{TIME}", k + m - 1)
            })?;
        self.flush()?;
        self.snapshot_times.extend(times);
        let listed = self.xdmf_blocks.len();
        let lagging = self.snapshot_times.len() >= listed + (listed / XDMF_LAG).max(1);
        let due = listed == 0
            || self
                .xdmf_written
                .is_none_or(|t| t.elapsed() >= self.xdmf_interval);
        if lagging && due {
            self.write_xdmf()
        } else {
            Ok(())
        }
    }

    /// Path of the XDMF index beside the HDF5 file.
    pub fn xdmf_path(&self) -> PathBuf {
        xdmf::path_of(&self.path)
    }

    /// Rewrites the XDMF index ([`xdmf`]) of the snapshots and `/steady` written so far.
    fn write_xdmf(&mut self) -> Result<(), OutputError> {
        let index = xdmf::Index {
            nr: self.nr,
            nz: self.nz,
            snapshot_times: &self.snapshot_times,
            has_steady: self.has_steady,
        };
        self.xdmf_written = Some(Instant::now());
        xdmf::write(&self.path, &index, &mut self.xdmf_blocks)
    }

    /// The least wall time between two rewrites of the XDMF index for snapshots
    /// ([`XDMF_INTERVAL`] unless set here).
    #[cfg(test)]
    pub(crate) fn set_xdmf_interval(&mut self, interval: Duration) {
        self.xdmf_interval = interval;
    }

    /// Writes (or overwrites, if called twice) the `/steady` group and its
    /// attributes, then flushes. Ends SWMR write mode first: `/steady`, its links to the
    /// scales of `/grid` and its attributes are created in a file no reader holds open.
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
        let reason = varlen(&self.path, "steady reason", &info.reason)?;
        self.end_swmr()?;
        let (path, file) = (self.path.as_path(), self.file());

        let group = if file.link_exists(STEADY) {
            let g = file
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
            file.create_group(STEADY)
                .ctx(path, || format!("creating /{STEADY}"))?
        };
        // files of format 1 and 2 have no scales
        let scaled = file
            .dataset(&format!("{GRID}/{GRID_R}"))
            .ctx(path, || format!("opening /{GRID}/{GRID_R}"))?
            .attr_names()
            .is_ok_and(|names| names.iter().any(|n| n == "CLASS"));
        if scaled {
            link_scales(&group, path, &[GRID_R, GRID_Z, GRID_R_FACES, GRID_Z_FACES])?;
        }
        let scales_of = |shape| -> Result<Vec<Dataset>, OutputError> {
            steady_scales(shape, nz, nr)
                .into_iter()
                .map(|name| {
                    file.dataset(&format!("{GRID}/{name}"))
                        .ctx(path, || format!("opening /{GRID}/{name}"))
                })
                .collect()
        };

        for ((arr, name), shape) in arrays.iter().zip(STEADY_FIELDS).zip(shapes) {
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
                Some(ds) => ds
                    .write(&view)
                    .ctx(path, || format!("writing /{STEADY}/{name}"))?,
                None => {
                    let ds = group
                        .new_dataset_builder()
                        .with_data(&view)
                        .create(name)
                        .ctx(path, || format!("writing /{STEADY}/{name}"))?;
                    if scaled {
                        let scales = scales_of(shape)?;
                        attach(&ds, path, &scales.iter().collect::<Vec<_>>())?;
                        describe(&ds, path, STEADY, name)?;
                    }
                }
            }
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
        match &info.newton_finish {
            Some(f) => {
                write_string_attr(&group, path, a::FINISH, "newton")?;
                write_scalar_attr(&group, path, a::FINISH_FROM_TIME, &f.from_time)?;
                write_scalar_attr(&group, path, a::FINISH_FROM_RESIDUAL, &f.from_residual)?;
                write_scalar_attr(&group, path, a::FINISH_ITERATIONS, &(f.iterations as u64))?;
                if let Some(c) = &f.alongside {
                    write_scalar_attr(&group, path, a::FINISH_TAKEN_TIME, &c.time)?;
                    write_scalar_attr(&group, path, a::FINISH_TAKEN_RESIDUAL, &c.residual)?;
                    write_scalar_attr(&group, path, a::FINISH_HEADING, &c.heading)?;
                    write_string_attr(&group, path, a::FINISH_SOLVED, c.solved())?;
                }
            }
            None => write_string_attr(&group, path, a::FINISH, "march")?,
        }
        if let Some(e) = &info.energy {
            for (name, v) in ENERGY_ATTRS.into_iter().zip(layout::energy_values(e)) {
                write_scalar_attr(&group, path, name, &v)?;
            }
        }
        write_string_attr(
            &group,
            path,
            a::FAILURE,
            layout::failure_class(info.converged, &info.reason),
        )?;
        if let Some(s) = &info.start {
            write_string_attr(&group, path, a::START, &s.kind)?;
            write_string_attr(&group, path, a::START_NOTE, &s.note)?;
        }
        // Last: its presence marks /steady as complete.
        write_scalar_attr(&group, path, a::REASON, &reason)?;
        self.flush()?;
        self.has_steady = true;
        self.write_xdmf()
    }

    /// Sets the root attribute `complete = 1` (after ending SWMR write mode), flushes and
    /// closes the file.
    pub fn finish(mut self) -> Result<(), OutputError> {
        self.end_swmr()?;
        let Writer { path, open, .. } = self;
        let Open { file, data } = open.expect("the file is open outside Writer::end_swmr");
        drop(data);
        set_complete(&file, &path, 1)?;
        file.flush().ctx(&path, || "flushing the file".into())?;
        file.close().ctx(&path, || "closing the file".into())
    }

    /// The rows written so far of the series `name` (e.g. `"omega"`), earlier runs' rows
    /// included when the file was reopened by [`Writer::open_append`].
    pub fn read_series(&self, name: &str) -> Result<Vec<f64>, OutputError> {
        let k = series_names()
            .position(|n| n == name)
            .filter(|&k| k < self.data().series.len())
            .ok_or_else(|| invalid(&self.path, format!("no series named {name}")))?;
        self.data().series[k]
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
#[path = "writer_tests.rs"]
mod tests;
