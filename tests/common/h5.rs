//! Reading an output file in the tests (shared by the test files that include it with
//! `#[path = "common/h5.rs"] mod h5;`).

// each including test file uses what it needs
#![allow(dead_code)]

use std::path::Path;

/// A whole f64 dataset, e.g. `"series/omega"`.
pub fn read(file: &Path, name: &str) -> Vec<f64> {
    hdf5::File::open(file)
        .unwrap()
        .dataset(name)
        .unwrap()
        .read_raw()
        .unwrap()
}

/// A scalar f64 attribute of a group, e.g. `("steady", "omega")`.
pub fn attr(file: &Path, group: &str, name: &str) -> f64 {
    hdf5::File::open(file)
        .unwrap()
        .group(group)
        .unwrap()
        .attr(name)
        .unwrap()
        .read_scalar()
        .unwrap()
}

/// A scalar string attribute of a group, e.g. `("steady", "reason")`.
pub fn attr_str(file: &Path, group: &str, name: &str) -> String {
    hdf5::File::open(file)
        .unwrap()
        .group(group)
        .unwrap()
        .attr(name)
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap()
        .as_str()
        .to_string()
}
