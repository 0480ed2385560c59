//! The XDMF index beside a run file (`X.xdmf` beside `X.h5`), rewritten by the
//! [`crate::output::Writer`] after every snapshot and after `/steady`, so ParaView opens the
//! snapshots as a time series on the r-z grid, and `/steady` as a grid of its own.
//!
//! Each grid carries the cell-centred fields as scalars and the velocity as a vector `u`
//! = (u_r, u_z, 0): x is r and y is z on the 2-D rectilinear mesh. Its third component is
//! written as `0 * u_r + 0`, a positive zero of the same shape. A snapshot's field is a
//! hyperslab of the (k, nz, nr) dataset whose own dimensions are `nz nr`: with `1 nz nr`,
//! VTK's reader (ParaView's "Xdmf Reader") gave nr times as many values as the grid has
//! cells, and HDF5 errors.
//! `tests/readers.rs` reads every field of the index with VTK and compares it with the HDF5
//! file.

use std::path::{Path, PathBuf};

use super::OutputError;
use super::layout::{
    GRID, GRID_R_FACES, GRID_Z_FACES, SNAPSHOT_FIELDS, SNAPSHOTS, STEADY, STEADY_FIELDS,
    steady_shapes,
};

/// What the index lists.
pub struct Index<'a> {
    pub nr: usize,
    pub nz: usize,
    /// The times of the complete snapshots.
    pub snapshot_times: &'a [f64],
    /// Whether the file has `/steady`.
    pub has_steady: bool,
}

/// The name of the velocity vector in the index (from the datasets `u_r` and `u_z`).
pub const VELOCITY: &str = "u";

/// Path of the XDMF index of the HDF5 file `h5`.
pub fn path_of(h5: &Path) -> PathBuf {
    h5.with_extension("xdmf")
}

/// An HDF5 dataset of the given dimensions (`"nz nr"`, ...).
fn hdf(dims: &str, h5: &str, dataset: &str) -> String {
    format!(
        "<DataItem Dimensions=\"{dims}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/{dataset}</DataItem>\n"
    )
}

/// Snapshot `k` (of `k_all`) of the field `name`: an nz x nr hyperslab of its (k, nz, nr)
/// dataset.
fn slab(h5: &str, name: &str, k: usize, k_all: usize, nz: usize, nr: usize) -> String {
    format!(
        "<DataItem ItemType=\"HyperSlab\" Dimensions=\"{nz} {nr}\" Type=\"HyperSlab\">\n<DataItem Dimensions=\"3 3\" Format=\"XML\">{k} 0 0 1 1 1 1 {nz} {nr}</DataItem>\n{}</DataItem>\n",
        hdf(
            &format!("{k_all} {nz} {nr}"),
            h5,
            &format!("{SNAPSHOTS}/{name}")
        )
    )
}

fn scalar(name: &str, item: &str) -> String {
    format!(
        "<Attribute Name=\"{name}\" AttributeType=\"Scalar\" Center=\"Cell\">\n{item}</Attribute>\n"
    )
}

/// The vector (x, y, 0) of the items `x` and `y` (each nz x nr): XDMF's `,` interlaces.
fn vector(name: &str, x: &str, y: &str, nz: usize, nr: usize) -> String {
    format!(
        "<Attribute Name=\"{name}\" AttributeType=\"Vector\" Center=\"Cell\">\n<DataItem ItemType=\"Function\" Function=\"JOIN($0, $1, (0 * $0 + 0))\" Dimensions=\"{nz} {nr} 3\">\n{x}{y}</DataItem>\n</Attribute>\n"
    )
}

/// The index's text; `h5` is the HDF5 file's name, which the index refers to relative to
/// its own folder.
pub fn text(h5: &str, index: &Index) -> String {
    let (nr, nz) = (index.nr, index.nz);
    let mut x = String::from(
        "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n<Domain>\n",
    );
    let geometry = format!(
        "<Topology TopologyType=\"2DRectMesh\" Dimensions=\"{} {}\"/>\n<Geometry GeometryType=\"VXVY\">\n{}{}</Geometry>\n",
        nz + 1,
        nr + 1,
        hdf(&(nr + 1).to_string(), h5, &format!("{GRID}/{GRID_R_FACES}")),
        hdf(&(nz + 1).to_string(), h5, &format!("{GRID}/{GRID_Z_FACES}")),
    );
    x.push_str(&format!(
        "<Grid Name=\"{SNAPSHOTS}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
    ));
    let k_all = index.snapshot_times.len();
    for (k, t) in index.snapshot_times.iter().enumerate() {
        x.push_str(&format!(
            "<Grid Name=\"snapshot {k}\" GridType=\"Uniform\">\n<Time Value=\"{t:e}\"/>\n{geometry}"
        ));
        let field = |name| slab(h5, name, k, k_all, nz, nr);
        for name in SNAPSHOT_FIELDS {
            x.push_str(&scalar(name, &field(name)));
        }
        x.push_str(&vector(VELOCITY, &field("u_r"), &field("u_z"), nz, nr));
        x.push_str("</Grid>\n");
    }
    x.push_str("</Grid>\n");
    if index.has_steady {
        x.push_str(&format!(
            "<Grid Name=\"{STEADY}\" GridType=\"Uniform\">\n{geometry}"
        ));
        let field = |name| hdf(&format!("{nz} {nr}"), h5, &format!("{STEADY}/{name}"));
        // the cell-centred fields (the face velocities are on other grids)
        let cells = STEADY_FIELDS
            .into_iter()
            .zip(steady_shapes(nz, nr))
            .filter(|&(_, shape)| shape == (nz, nr));
        for (name, _) in cells {
            x.push_str(&scalar(name, &field(name)));
        }
        x.push_str(&vector(VELOCITY, &field("u_r"), &field("u_z"), nz, nr));
        x.push_str("</Grid>\n");
    }
    x.push_str("</Domain>\n</Xdmf>\n");
    x
}

/// Rewrites the index of the HDF5 file `h5` atomically: a temporary file renamed over the
/// old one.
pub fn write(h5: &Path, index: &Index) -> Result<(), OutputError> {
    let name = h5
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let target = path_of(h5);
    let tmp = target.with_extension("xdmf.tmp");
    std::fs::write(&tmp, text(&name, index))
        .and_then(|_| std::fs::rename(&tmp, &target))
        .map_err(|source| OutputError::Io {
            path: target.clone(),
            context: "writing the XDMF index".into(),
            source,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The text, byte for byte (`xdmf_golden.xdmf`): a snapshot's hyperslabs `nz nr`, and the
    /// vector `u` on both grids. Any change to it is to be checked with VTK
    /// (`tests/readers.rs`).
    #[test]
    fn text_of_two_snapshots_and_steady() {
        let index = Index {
            nr: 2,
            nz: 1,
            snapshot_times: &[0.0, 12.5],
            has_steady: true,
        };
        let golden = include_str!("xdmf_golden.xdmf");
        assert_eq!(text("run.h5", &index), golden);
        let none = Index {
            snapshot_times: &[],
            has_steady: false,
            ..index
        };
        assert!(text("run.h5", &none).ends_with(
            "<Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n</Grid>\n</Domain>\n</Xdmf>\n"
        ));
    }
}
