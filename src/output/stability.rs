//! `/stability`: the rightmost eigenvalues of the Jacobian at `/steady`, written by
//! `vibrobed stability FILE` into the run's file ([`crate::solver::stability`]).
//!
//! Plain 1-D datasets along the dimension `mode` (a dimension scale `/stability/mode`:
//! 0, 1, ..., rightmost first), so h5py and xarray (`group="stability"`) read them as
//! they are: `eigenvalues_re`, `eigenvalues_im`, `mode_field` (strings: `density`,
//! `temperature`, `u_r`, `u_z`), `mode_z`, `mode_r` (where the mode's relative amplitude
//! peaks), `residual` (||J v - lambda v|| / ||v||); attributes `stable` (u8),
//! `dropped_zero_mode` (string), `spectrum_scale` (||J||_1), `null_residual`, `passes`
//! (string: the Arnoldi passes). An existing `/stability` is replaced.

use std::path::Path;
use std::str::FromStr;

use hdf5::File;
use hdf5::types::VarLenUnicode;

use super::claim::{Claim, Taken};
use super::h5::{clear_status_flags, write_scalar_attr, write_string_attr};
use super::layout::STABILITY;
use super::scales::{attach, describe, set_scale};
use super::{Context, OutputError, invalid};
use crate::solver::stability::{DROPPED_ZERO_MODE, Stability, field_name};

/// The dimension of the `/stability` datasets.
pub const MODE: &str = "mode";

/// The passes as one line, e.g. "s = 1: 60 vectors, 14 converged; s = 2.1e-3: ...".
pub fn passes_text(st: &Stability) -> String {
    st.passes
        .iter()
        .map(|p| {
            format!(
                "s = {:.3e}: {} vectors, {} converged",
                p.shift, p.krylov, p.converged
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Writes `st` as `/stability` of the run file `path`, replacing an existing one. Refuses
/// a file that a run is still writing.
pub fn write_stability(path: &Path, st: &Stability) -> Result<(), OutputError> {
    let _claim = match Claim::take(path)? {
        Taken::Claim(c) => c,
        Taken::Held => return Err(invalid(path, "a run is still writing it")),
    };
    let open = || {
        let mut b = File::with_options();
        b.with_fapl(|p| p.libver_v110().file_locking(false));
        b.open_rw(path)
    };
    let file = match open() {
        // the claim is ours, so no run is writing the file: the marks are a killed run's
        Err(e) if e.to_string().contains("already open for write") => {
            clear_status_flags(path)?;
            open()
        }
        opened => opened,
    }
    .ctx(path, || "opening for writing /stability".into())?;
    if file.link_exists(STABILITY) {
        file.unlink(STABILITY)
            .ctx(path, || format!("removing the old /{STABILITY}"))?;
    }
    let group = file
        .create_group(STABILITY)
        .ctx(path, || format!("creating /{STABILITY}"))?;
    let k = st.modes.len();
    let index: Vec<u32> = (0..k as u32).collect();
    let mode = group
        .new_dataset_builder()
        .with_data(&index)
        .create(MODE)
        .ctx(path, || format!("writing /{STABILITY}/{MODE}"))?;
    set_scale(&mode, path, MODE)?;
    describe(&mode, path, STABILITY, MODE)?;
    let column = |name: &str, values: Vec<f64>| -> Result<(), OutputError> {
        let ds = group
            .new_dataset_builder()
            .with_data(&values)
            .create(name)
            .ctx(path, || format!("writing /{STABILITY}/{name}"))?;
        attach(&ds, path, &[&mode])?;
        describe(&ds, path, STABILITY, name)
    };
    column("eigenvalues_re", st.modes.iter().map(|m| m.re).collect())?;
    column("eigenvalues_im", st.modes.iter().map(|m| m.im).collect())?;
    column("mode_z", st.modes.iter().map(|m| m.z).collect())?;
    column("mode_r", st.modes.iter().map(|m| m.r).collect())?;
    column("residual", st.modes.iter().map(|m| m.residual).collect())?;
    let fields: Vec<VarLenUnicode> = st
        .modes
        .iter()
        .map(|m| VarLenUnicode::from_str(field_name(m.field)).expect("ASCII names"))
        .collect();
    let ds = group
        .new_dataset_builder()
        .with_data(&fields)
        .create("mode_field")
        .ctx(path, || format!("writing /{STABILITY}/mode_field"))?;
    attach(&ds, path, &[&mode])?;
    describe(&ds, path, STABILITY, "mode_field")?;
    write_scalar_attr(&group, path, "stable", &u8::from(st.stable))?;
    write_string_attr(&group, path, "dropped_zero_mode", DROPPED_ZERO_MODE)?;
    write_scalar_attr(&group, path, "spectrum_scale", &st.scale)?;
    write_scalar_attr(&group, path, "null_residual", &st.null_residual)?;
    write_string_attr(&group, path, "passes", &passes_text(st))?;
    drop((ds, mode, group));
    file.flush().ctx(path, || "flushing the file".into())?;
    file.close().ctx(path, || "closing the file".into())
}
