//! Coordinates for netCDF readers: HDF5 dimension scales (the high-level library's H5DS,
//! which hdf5-metno does not wrap), and the CF attributes `units` and `long_name` of every
//! array ([`layout::cf`](super::layout::cf)).
//!
//! A dimension scale is a 1-D dataset marked as one (`CLASS = "DIMENSION_SCALE"`); each
//! dimension of an array that it is attached to lists it (`DIMENSION_LIST`), and it lists
//! them back (`REFERENCE_LIST`). netCDF-4 readers (h5netcdf, netCDF-C) name the dimension
//! after the scale's dataset and look for it in the array's group or the group's parents,
//! which is why `/snapshots` and `/steady` hold hard links to the scales of `/grid`.

use std::ffi::{CString, c_char, c_uint};
use std::path::Path;

use hdf5::{Dataset, Location};
use hdf5_sys::h5::herr_t;
use hdf5_sys::h5i::hid_t;

use super::h5::write_string_attr;
use super::layout::cf;
use super::{Context, OutputError};

// The high-level library (libhdf5_hl), linked through hdf5-metno-sys's feature "hl".
unsafe extern "C" {
    fn H5DSset_scale(dsid: hid_t, dimname: *const c_char) -> herr_t;
    fn H5DSattach_scale(did: hid_t, dsid: hid_t, idx: c_uint) -> herr_t;
}

/// One H5DS call under hdf5-metno's lock (the library is not thread-safe).
fn call(
    path: &Path,
    what: impl FnOnce() -> String,
    f: impl FnOnce() -> herr_t,
) -> Result<(), OutputError> {
    let status = hdf5::sync::sync(f);
    if status < 0 {
        let what = what();
        Err(hdf5::Error::from(format!("{what} failed"))).ctx(path, || what)
    } else {
        Ok(())
    }
}

/// Marks the 1-D dataset `ds` as the dimension scale named `name`.
pub(super) fn set_scale(ds: &Dataset, path: &Path, name: &str) -> Result<(), OutputError> {
    let what = || format!("making {} a dimension scale", ds.name());
    let name = CString::new(name).map_err(|e| super::invalid(path, e.to_string()))?;
    call(path, what, || unsafe {
        H5DSset_scale(ds.id(), name.as_ptr())
    })
}

/// Attaches the dimension scales `scales` to the dimensions of `ds`, in order.
pub(super) fn attach(ds: &Dataset, path: &Path, scales: &[&Dataset]) -> Result<(), OutputError> {
    for (idx, scale) in scales.iter().enumerate() {
        let what = || {
            format!(
                "attaching {} to dimension {idx} of {}",
                scale.name(),
                ds.name()
            )
        };
        call(path, what, || unsafe {
            H5DSattach_scale(ds.id(), scale.id(), idx as c_uint)
        })?;
    }
    Ok(())
}

/// Writes the CF attributes `units` and `long_name` of the dataset `name` of `group`.
pub(super) fn describe(
    loc: &Location,
    path: &Path,
    group: &str,
    name: &str,
) -> Result<(), OutputError> {
    let (units, long_name) = cf(group, name)
        .ok_or_else(|| super::invalid(path, format!("no units for /{group}/{name}")))?;
    write_string_attr(loc, path, "units", units)?;
    write_string_attr(loc, path, "long_name", long_name)
}
