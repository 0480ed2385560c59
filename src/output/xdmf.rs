//! The XDMF index beside a run file (`X.xdmf` beside `X.h5`), rewritten by the
//! [`crate::output::Writer`] as snapshots are added (at most
//! [`crate::output::writer::XDMF_LAG`]ths of them behind, and at most once every
//! [`crate::output::writer::XDMF_INTERVAL`]) and after `/steady`, so ParaView opens the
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
fn slab(h5: &str, name: &str, k: usize, nz: usize, nr: usize) -> String {
    let k_all = COUNT;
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

/// Where the number of snapshots stands in a [`snapshot_block`]: every block names the
/// extent of the snapshot datasets, which grows with each snapshot, so blocks are kept
/// with this mark and the count is put in when the index is written.
const COUNT: char = '\u{1}';

/// The XDMF of snapshot `k` at time `t`, with [`COUNT`] for the number of snapshots.
pub fn snapshot_block(h5: &str, k: usize, t: f64, nr: usize, nz: usize) -> String {
    let geometry = geometry(h5, nr, nz);
    let mut x = format!(
        "<Grid Name=\"snapshot {k}\" GridType=\"Uniform\">\n<Time Value=\"{t:e}\"/>\n{geometry}"
    );
    let field = |name| slab(h5, name, k, nz, nr);
    for name in SNAPSHOT_FIELDS {
        x.push_str(&scalar(name, &field(name)));
    }
    x.push_str(&vector(VELOCITY, &field("u_r"), &field("u_z"), nz, nr));
    x.push_str("</Grid>\n");
    x
}

fn geometry(h5: &str, nr: usize, nz: usize) -> String {
    format!(
        "<Topology TopologyType=\"2DRectMesh\" Dimensions=\"{} {}\"/>\n<Geometry GeometryType=\"VXVY\">\n{}{}</Geometry>\n",
        nz + 1,
        nr + 1,
        hdf(&(nr + 1).to_string(), h5, &format!("{GRID}/{GRID_R_FACES}")),
        hdf(&(nz + 1).to_string(), h5, &format!("{GRID}/{GRID_Z_FACES}")),
    )
}

/// The XDMF text of the file `h5` (its name, as the index refers to it): the snapshots as
/// a temporal collection, then `/steady` as a grid of its own.
pub fn text(h5: &str, index: &Index) -> String {
    let blocks: Vec<String> = index
        .snapshot_times
        .iter()
        .enumerate()
        .map(|(k, &t)| snapshot_block(h5, k, t, index.nr, index.nz))
        .collect();
    text_of_blocks(h5, index, &blocks)
}

/// [`text`] from the snapshots' blocks made before ([`snapshot_block`], one per snapshot
/// time of `index`): what a writer that adds one snapshot at a time uses, so that each
/// rewrite of the index copies the blocks instead of formatting them again.
pub fn text_of_blocks(h5: &str, index: &Index, blocks: &[String]) -> String {
    let (nr, nz) = (index.nr, index.nz);
    let mut x = String::from(
        "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n<Domain>\n",
    );
    x.push_str(&format!(
        "<Grid Name=\"{SNAPSHOTS}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
    ));
    let count = blocks.len().to_string();
    for block in blocks {
        let mut parts = block.split(COUNT);
        if let Some(first) = parts.next() {
            x.push_str(first);
        }
        for part in parts {
            x.push_str(&count);
            x.push_str(part);
        }
    }
    x.push_str("</Grid>\n");
    if index.has_steady {
        let geometry = geometry(h5, nr, nz);
        x.push_str(&format!(
            "<Grid Name=\"{STEADY}\" GridType=\"Uniform\">\n{geometry}"
        ));
        let field = |name| hdf(&format!("{nz} {nr}"), h5, &format!("{STEADY}/{name}"));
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

pub fn write(h5: &Path, index: &Index, blocks: &mut Vec<String>) -> Result<(), OutputError> {
    let name = h5
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let target = path_of(h5);
    let tmp = target.with_extension("xdmf.tmp");
    // blocks of the snapshots added since the last write
    for (k, &t) in index.snapshot_times.iter().enumerate().skip(blocks.len()) {
        blocks.push(snapshot_block(&name, k, t, index.nr, index.nz));
    }
    blocks.truncate(index.snapshot_times.len());
    std::fs::write(&tmp, text_of_blocks(&name, index, blocks))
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
