//! What the tests of the output modules share: small records and fields with distinct
//! values, a whole run file, and the lock on HDF5 files.

use std::path::Path;

use ndarray::Array2;

use super::{Meta, SeriesRow, SteadyInfo, Writer};
use crate::diagnostics::FieldSet;
use crate::diagnostics::estimate::Estimate;
use crate::discretization::balances::EnergyBudget;

pub const NR: usize = 4;
pub const NZ: usize = 3;

/// A case whose top-level name has quotes, and a table with a name of its own.
pub fn meta(nr: usize, nz: usize) -> Meta {
    Meta {
        case_toml:
            "# resolved case\nname = \"test \\\"bed\\\"\"\n\n[grid]\nnr = 4\nname = \"inner\"\n"
                .into(),
        version: "0.1.0".into(),
        closure: "garzo-dufty".into(),
        r: (0..nr).map(|i| (i as f64 + 0.5) / nr as f64).collect(),
        z: (0..nz)
            .map(|j| (j as f64 + 0.5) * 2.0 / nz as f64)
            .collect(),
        r_faces: (0..=nr).map(|i| i as f64 / nr as f64).collect(),
        z_faces: (0..=nz).map(|j| j as f64 * 2.0 / nz as f64).collect(),
        r_ratio: 1.0,
        z_ratio: 1.0,
    }
}

/// Distinct values in every array, depending on `seed`.
pub fn fields(nr: usize, nz: usize, seed: f64) -> FieldSet {
    let f = |k: f64, shape: (usize, usize)| {
        Array2::from_shape_fn(shape, |(j, i)| {
            seed + k + 0.01 * j as f64 + 0.0001 * i as f64
        })
    };
    FieldSet {
        eta: f(1.0, (nz, nr)),
        temperature: f(2.0, (nz, nr)),
        pressure: f(3.0, (nz, nr)),
        u_r: f(4.0, (nz, nr)),
        u_z: f(5.0, (nz, nr)),
        u_r_faces: f(6.0, (nz, nr + 1)),
        u_z_faces: f(7.0, (nz + 1, nr)),
        knudsen: f(8.0, (nz, nr)),
    }
}

pub fn row(i: usize) -> SeriesRow {
    SeriesRow {
        time: i as f64 * 0.5,
        residual: 10f64.powi(-(i as i32)),
        mass: 1.0 + i as f64,
        mean_flow_energy: 0.1 * i as f64,
        eye_r: 1.0,
        eye_z: 2.0,
        omega: 0.01 * i as f64,
        eta_contrast: [0.1, 0.2 + i as f64, 0.3],
        energy: energy(i),
    }
}

/// An energy budget with distinct values, depending on `i`, whose imbalance is 0.5.
pub fn energy(i: usize) -> EnergyBudget {
    let x = i as f64;
    EnergyBudget {
        energy: 100.0 + x,
        base_input: 50.0 + x,
        wall_loss: 20.0,
        collisional_dissipation: 30.0,
        viscous_heating: 0.25,
        pressure_work: -0.125,
        advection: 0.0625,
        inertia_floor: 0.03125,
        rate: x + 0.25 - 0.125 + 0.0625 + 0.03125 + 0.5,
        ..Default::default()
    }
}

pub fn steady_info() -> SteadyInfo {
    SteadyInfo {
        converged: true,
        residual: 1e-9,
        time: 12.5,
        steps: 1234,
        wall_seconds: 3.25,
        eye_r: 10.5,
        eye_z: 3.5,
        omega: 0.02,
        max_speed_ratio: 0.03,
        formation_time: 1e4,
        reason: "steady state reached".into(),
        estimate: Some(Estimate::richardson(
            (2, 3),
            [10.0, 3.0, 0.02],
            [9.4, 3.3, 0.017],
        )),
        newton_finish: Some(crate::solver::march::NewtonFinish {
            from_time: 12.0,
            from_residual: 6e-3,
            iterations: 5,
            tries: 1,
            alongside: None,
        }),
        energy: Some(energy(2).fractions()),
        start: Some(crate::output::layout::StartInfo {
            kind: "column".into(),
            note: String::new(),
        }),
    }
}

/// The snapshots (times 0.25 and 0.75) and the steady fields of [`write_run`].
pub fn run_fields() -> [FieldSet; 3] {
    [10.0, 20.0, 30.0].map(|seed| fields(NR, NZ, seed))
}

/// A finished NR x NZ run file: the rows 0, 1, 2, two snapshots and /steady
/// ([`run_fields`], [`steady_info`]).
pub fn write_run(path: &Path) {
    let mut w = Writer::create(path, false, &meta(NR, NZ)).unwrap();
    for i in 0..3 {
        w.append_series(&row(i)).unwrap();
    }
    let [s1, s2, steady] = run_fields();
    w.write_snapshot(0.25, &s1).unwrap();
    w.write_snapshot(0.75, &s2).unwrap();
    w.write_steady(&steady, &steady_info()).unwrap();
    w.finish().unwrap();
}

/// HDF5 opens files without `O_CLOEXEC`, so a child process inherits
/// every HDF5 file open at the moment it is spawned, together with the
/// file's lock, and another test reopening its file then fails with
/// "unable to lock file". Tests that use files share this lock; the test
/// that spawns a child holds it exclusively ([`files_exclusive`]).
static FILES: std::sync::RwLock<()> = std::sync::RwLock::new(());

pub fn files_shared() -> std::sync::RwLockReadGuard<'static, ()> {
    FILES.read().unwrap_or_else(|e| e.into_inner())
}

pub fn files_exclusive() -> std::sync::RwLockWriteGuard<'static, ()> {
    FILES.write().unwrap_or_else(|e| e.into_inner())
}

/// Closes HDF5 files inherited from the parent process (see [`FILES`]),
/// which would otherwise stay locked for this child's lifetime. Protects
/// tests elsewhere in the crate that do not take [`FILES`]. Linux only.
pub fn close_inherited_hdf5_files() {
    use std::os::fd::{FromRawFd, OwnedFd, RawFd};
    let Ok(entries) = std::fs::read_dir("/proc/self/fd") else {
        return;
    };
    let fds: Vec<RawFd> = entries
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
        .filter(|fd| *fd > 2)
        .collect();
    for fd in fds {
        // The directory listing's own descriptor is closed by now, so
        // only descriptors that are still open resolve here.
        let Ok(target) = std::fs::read_link(format!("/proc/self/fd/{fd}")) else {
            continue;
        };
        if target.extension().is_some_and(|e| e == "h5") {
            // SAFETY: the descriptor is open, was inherited from the
            // parent, and nothing in this process owns it.
            drop(unsafe { OwnedFd::from_raw_fd(fd) });
        }
    }
}
