//! HDF5 access with errors that name the file and what is wrong: what the
//! [`Writer`](super::Writer) and the [`reader`](super::reader) share.

use std::ffi::CString;
use std::path::Path;
use std::str::FromStr;
use std::time::{Duration, Instant};

use hdf5::types::{VarLenAscii, VarLenUnicode};
use hdf5::{Dataset, File, Group, H5Type, Location, OpenMode};
use hdf5_sys::h5::hbool_t;
use hdf5_sys::h5f::{H5F_ACC_RDWR, H5Fclose, H5Fopen};
use hdf5_sys::h5p::H5Pset;
use ndarray::Array2;

use super::claim::{Claim, Taken};
use super::layout::GRID;
use super::{Context, OutputError, invalid, not_vibrobed};

// Reading.

/// Opens an existing file read-only, with errors that say what is wrong.
pub(super) fn open_existing(path: &Path) -> Result<File, OutputError> {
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
    // SWMR read: a file that a run is writing, or that a killed run left in SWMR mode,
    // opens only so; plain read for a file that SWMR cannot read. A run that is finishing
    // (writing /steady) holds the file for a moment: wait for it. A run killed while it
    // finished left its marks and no claim: clear them, once.
    let deadline = Instant::now() + FINISHING;
    let mut cleared = false;
    loop {
        // without HDF5's file lock, which the writer does not take either (its claim
        // keeps other writers out), and which an open file's readers must match
        let mut builder = File::with_options();
        builder.with_fapl(|p| p.file_locking(false));
        let opened = builder
            .open_as(path, OpenMode::ReadSWMR)
            .or_else(|_| builder.open(path));
        let source = match opened {
            Ok(file) => return Ok(file),
            Err(source) => source,
        };
        let text = source.to_string();
        let busy = text.contains("already open for write");
        if busy && !cleared && matches!(Claim::take(path), Ok(Taken::Claim(_))) {
            cleared = true;
            if clear_status_flags(path).is_ok() {
                continue;
            }
        }
        // a run between SWMR mode's end and its close (writing /steady) may leave the file
        // for a moment with its end of file ahead of what is on disk: wait for it too
        let settling = text.contains("truncated file");
        if (busy || settling) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
            continue;
        }
        let hint = if busy {
            "; is another program writing it? A writer that died leaves it so: `h5clear -s` \
             (HDF5's tools) clears its marks"
        } else {
            ""
        };
        return Err(OutputError::Open {
            path: path.to_path_buf(),
            source,
            hint: hint.to_string(),
        });
    }
}

/// How long a reader waits for a run to finish writing `/steady` and close its file.
const FINISHING: Duration = Duration::from_secs(3);

/// Clears the status flags that a writer that did not close the file (a killed run) left
/// in its superblock, as HDF5's `h5clear -s` does, so that it opens again. Only for a file
/// whose [`Claim`] no writer holds; HDF5's file lock keeps out any other program that has
/// the file open for writing.
pub(super) fn clear_status_flags(path: &Path) -> Result<(), OutputError> {
    let fapl = hdf5::plist::FileAccess::build()
        .libver_v110()
        .finish()
        .ctx(path, || "building a file access property list".into())?;
    let name = path
        .to_str()
        .and_then(|p| CString::new(p).ok())
        .ok_or_else(|| invalid(path, "the path cannot be passed to HDF5"))?;
    let opened = hdf5::sync::sync(|| unsafe {
        // the library's own name for what h5clear sets (H5F_ACS_CLEAR_STATUS_FLAGS_NAME)
        let mut clear: hbool_t = 1 as hbool_t;
        let property = c"clear_status_flags";
        if H5Pset(fapl.id(), property.as_ptr(), (&raw mut clear).cast()) < 0 {
            return false;
        }
        let id = H5Fopen(name.as_ptr(), H5F_ACC_RDWR, fapl.id());
        id >= 0 && H5Fclose(id) >= 0
    });
    if opened {
        Ok(())
    } else {
        Err(invalid(
            path,
            "cannot clear the marks of the writer that left it open (try `h5clear -s`)",
        ))
    }
}

pub(super) fn require_group(file: &File, path: &Path, name: &str) -> Result<Group, OutputError> {
    if !file.link_exists(name) {
        return Err(not_vibrobed(path, format!("no /{name}")));
    }
    file.group(name)
        .map_err(|_| not_vibrobed(path, format!("/{name} is not a group")))
}

pub(super) fn require_dataset(
    group: &Group,
    path: &Path,
    name: &str,
) -> Result<Dataset, OutputError> {
    let full = format!("{}/{name}", group.name());
    if !group.link_exists(name) {
        return Err(not_vibrobed(path, format!("no {full}")));
    }
    group
        .dataset(name)
        .map_err(|_| not_vibrobed(path, format!("{full} is not a dataset")))
}

/// Shape of a dataset, checked to have `ndim` dimensions.
pub(super) fn dataset_shape(
    ds: &Dataset,
    path: &Path,
    ndim: usize,
) -> Result<Vec<usize>, OutputError> {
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

pub(super) fn dataset_len(ds: &Dataset, path: &Path) -> Result<usize, OutputError> {
    Ok(dataset_shape(ds, path, 1)?[0])
}

/// A whole 1-D dataset.
pub(super) fn read_1d<T: H5Type>(ds: &Dataset, path: &Path) -> Result<Vec<T>, OutputError> {
    dataset_len(ds, path)?;
    ds.read_raw().ctx(path, || format!("reading {}", ds.name()))
}

pub(super) fn has_attr(loc: &Location, name: &str) -> bool {
    loc.attr_names()
        .map(|names| names.iter().any(|n| n == name))
        .unwrap_or(false)
}

pub(super) fn where_is(loc: &Location) -> String {
    let name = loc.name();
    if name == "/" {
        "root attribute".into()
    } else {
        format!("attribute of {name}")
    }
}

pub(super) fn read_str_attr(
    loc: &Location,
    path: &Path,
    name: &str,
) -> Result<String, OutputError> {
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

pub(super) fn read_num_attr<T: H5Type>(
    loc: &Location,
    path: &Path,
    name: &str,
) -> Result<T, OutputError> {
    if !has_attr(loc, name) {
        return Err(not_vibrobed(path, format!("no {} `{name}`", where_is(loc))));
    }
    loc.attr(name)
        .and_then(|a| a.read_scalar::<T>())
        .ctx(path, || format!("reading {} `{name}`", where_is(loc)))
}

pub(super) fn read_2d(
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
                "{} has shape {shape:?}, expected {expected:?} from /{GRID}",
                ds.name()
            ),
        ));
    }
    ds.read_2d::<f64>()
        .ctx(path, || format!("reading {}", ds.name()))
}

// Writing.

pub(super) fn check_shape(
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

pub(super) fn varlen(path: &Path, what: &str, s: &str) -> Result<VarLenUnicode, OutputError> {
    VarLenUnicode::from_str(s)
        .map_err(|e| invalid(path, format!("{what} cannot be stored as a string: {e}")))
}

pub(super) fn write_scalar_attr<T: H5Type>(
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

pub(super) fn write_string_attr(
    loc: &Location,
    path: &Path,
    name: &str,
    value: &str,
) -> Result<(), OutputError> {
    let v = varlen(path, &format!("attribute {name}"), value)?;
    write_scalar_attr(loc, path, name, &v)
}
