//! Reading an output file in the tests (shared by the test files that include it with
//! `#[path = "common/h5.rs"] mod h5;`).

// each including test file uses what it needs
#![allow(dead_code)]

use std::path::Path;

/// Opens a run file read-only. SWMR read, as a reader must for a file that a run is
/// writing or that a killed run left (the files are in the latest HDF5 format).
fn open(file: &Path) -> hdf5::File {
    hdf5::File::open_as(file, hdf5::OpenMode::ReadSWMR).unwrap()
}

/// A whole f64 dataset, e.g. `"series/omega"`.
pub fn read(file: &Path, name: &str) -> Vec<f64> {
    open(file).dataset(name).unwrap().read_raw().unwrap()
}

/// A scalar f64 attribute of a group, e.g. `("steady", "omega")`.
pub fn attr(file: &Path, group: &str, name: &str) -> f64 {
    open(file)
        .group(group)
        .unwrap()
        .attr(name)
        .unwrap()
        .read_scalar()
        .unwrap()
}

/// Whether a group has the attribute, e.g. `("grid", "z_ratio")`.
pub fn has_attr(file: &Path, group: &str, name: &str) -> bool {
    open(file)
        .group(group)
        .unwrap()
        .attr_names()
        .unwrap()
        .iter()
        .any(|n| n == name)
}

/// A scalar string attribute of a group, e.g. `("steady", "reason")`.
pub fn attr_str(file: &Path, group: &str, name: &str) -> String {
    open(file)
        .group(group)
        .unwrap()
        .attr(name)
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap()
        .as_str()
        .to_string()
}
