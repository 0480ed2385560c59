//! The XDMF index beside a run file (`X.xdmf` beside `X.h5`), rewritten by the
//! [`crate::output::Writer`] after every snapshot and after `/steady`, so ParaView opens the
//! snapshots as a time series on the r-z grid, and `/steady` as a grid of its own.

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

/// Path of the XDMF index of the HDF5 file `h5`.
pub fn path_of(h5: &Path) -> PathBuf {
    h5.with_extension("xdmf")
}

/// The index's text; `h5` is the HDF5 file's name, which the index refers to relative to
/// its own folder.
pub fn text(h5: &str, index: &Index) -> String {
    let (nr, nz) = (index.nr, index.nz);
    let mut x = String::from(
        "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n<Domain>\n",
    );
    let geometry = format!(
        "<Topology TopologyType=\"2DRectMesh\" Dimensions=\"{} {}\"/>\n<Geometry GeometryType=\"VXVY\">\n<DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/{GRID}/{GRID_R_FACES}</DataItem>\n<DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/{GRID}/{GRID_Z_FACES}</DataItem>\n</Geometry>\n",
        nz + 1,
        nr + 1,
        nr + 1,
        nz + 1
    );
    x.push_str(&format!(
        "<Grid Name=\"{SNAPSHOTS}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
    ));
    let k_all = index.snapshot_times.len();
    for (k, t) in index.snapshot_times.iter().enumerate() {
        x.push_str(&format!(
            "<Grid Name=\"snapshot {k}\" GridType=\"Uniform\">\n<Time Value=\"{t:e}\"/>\n{geometry}"
        ));
        for name in SNAPSHOT_FIELDS {
            x.push_str(&format!(
                "<Attribute Name=\"{name}\" AttributeType=\"Scalar\" Center=\"Cell\">\n<DataItem ItemType=\"HyperSlab\" Dimensions=\"1 {nz} {nr}\" Type=\"HyperSlab\">\n<DataItem Dimensions=\"3 3\" Format=\"XML\">{k} 0 0 1 1 1 1 {nz} {nr}</DataItem>\n<DataItem Dimensions=\"{k_all} {nz} {nr}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/{SNAPSHOTS}/{name}</DataItem>\n</DataItem>\n</Attribute>\n"
            ));
        }
        x.push_str("</Grid>\n");
    }
    x.push_str("</Grid>\n");
    if index.has_steady {
        x.push_str(&format!(
            "<Grid Name=\"{STEADY}\" GridType=\"Uniform\">\n{geometry}"
        ));
        // the cell-centred fields (the face velocities are on other grids)
        let cells = STEADY_FIELDS
            .into_iter()
            .zip(steady_shapes(nz, nr))
            .filter(|&(_, shape)| shape == (nz, nr));
        for (name, _) in cells {
            x.push_str(&format!(
                "<Attribute Name=\"{name}\" AttributeType=\"Scalar\" Center=\"Cell\">\n<DataItem Dimensions=\"{nz} {nr}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:/{STEADY}/{name}</DataItem>\n</Attribute>\n"
            ));
        }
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

    /// The text, byte for byte, as the writer wrote it before the index had a module of its
    /// own (`xdmf_golden.xdmf`).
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
